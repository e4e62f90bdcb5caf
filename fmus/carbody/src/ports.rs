//! The car body FMU's ports (docs/ports.md) and the modal-file points they sit on. The force
//! inputs and motion outputs are fixed by the rig; accelerations and stresses come from the file's measuring
//! points and gauges, so a user's own modal file brings its own outputs.
use crate::modal_file::{ModalFile, PointRole};

pub const ENDS: [&str; 2] = ["a", "b"];
/// Axis names by index (0 = x, 1 = y, 2 = z).
pub const AXES: [&str; 3] = ["x", "y", "z"];
/// The point of the longitudinal load bar that holds the B end (a contact point of the modal file).
pub const LOAD_BAR_POINT: &str = "load_bar";

/// A force input: the force on the body at `point` along axis `dir` [N].
#[derive(Clone, Debug, PartialEq)]
pub struct ForcePort {
    pub name: String,
    pub point: String,
    pub dir: usize,
    pub description: String,
}

/// A motion output at `point` along `dir`: displacement from the nominal geometry [m] or velocity [m/s].
#[derive(Clone, Debug, PartialEq)]
pub struct MotionPort {
    pub name: String,
    pub point: String,
    pub dir: usize,
    pub velocity: bool,
    pub description: String,
}

/// An acceleration output `acc.<point>` (or `acc.<point>.<axis>`) [m/s²].
#[derive(Clone, Debug, PartialEq)]
pub struct AccPort {
    pub name: String,
    pub point: String,
    pub dir: usize,
}

fn where_(point: &str) -> String {
    let (end, p) = point.split_once('.').unwrap_or(("", point));
    let end = if end == "a" { "A end" } else { "B end" };
    match p {
        "cp1" => format!("{end} center plate, rim point 1 (+x)"),
        "cp2" => format!("{end} center plate, rim point 2 (+y)"),
        "cp3" => format!("{end} center plate, rim point 3 (-x)"),
        "cp4" => format!("{end} center plate, rim point 4 (-y)"),
        "cp" => format!("{end} upper center plate center"),
        "sbl" => format!("{end} left side bearing (+y)"),
        "sbr" => format!("{end} right side bearing (-y)"),
        _ => point.to_string(),
    }
}

/// Force inputs in value-reference order: per end `cp1..4.Fz`, `cp.Fx`, `cp.Fy`, `sbl.Fz`, `sbl.Fx`, `sbr.Fz`,
/// `sbr.Fx`; then `coupler.F`.
pub fn force_ports() -> Vec<ForcePort> {
    let mut v = Vec::new();
    for e in ENDS {
        let mut add = |p: &str, dir: usize| {
            let point = format!("{e}.{p}");
            v.push(ForcePort {
                name: format!("{point}.F{}", AXES[dir]),
                description: format!(
                    "{}: force on the car body along {} (total, weight included)",
                    where_(&point),
                    AXES[dir]
                ),
                point,
                dir,
            });
        };
        for i in 1..=4 {
            add(&format!("cp{i}"), 2);
        }
        add("cp", 0);
        add("cp", 1);
        for sb in ["sbl", "sbr"] {
            add(sb, 2);
            add(sb, 0);
        }
    }
    v.push(ForcePort {
        name: "coupler.F".into(),
        point: "coupler".into(),
        dir: 0,
        description: "Coupler force on the car body at the A-end coupler, along x".into(),
    });
    v
}

/// Motion outputs in value-reference order: per end `cp1..4.z/vz`, `cp.x/y/vx/vy`, `sbl.z/vz/x/vx`,
/// `sbr.z/vz/x/vx`; then `coupler.x/v`.
pub fn motion_ports() -> Vec<MotionPort> {
    let mut v = Vec::new();
    let mut add = |point: String, dir: usize, velocity: bool, short: &str| {
        let what = if velocity { "velocity" } else { "displacement from the nominal geometry" };
        v.push(MotionPort {
            name: format!("{point}.{short}"),
            description: format!("{}: {what} along {}", where_(&point), AXES[dir]),
            point,
            dir,
            velocity,
        });
    };
    for e in ENDS {
        for i in 1..=4 {
            add(format!("{e}.cp{i}"), 2, false, "z");
            add(format!("{e}.cp{i}"), 2, true, "vz");
        }
        add(format!("{e}.cp"), 0, false, "x");
        add(format!("{e}.cp"), 1, false, "y");
        add(format!("{e}.cp"), 0, true, "vx");
        add(format!("{e}.cp"), 1, true, "vy");
        for sb in ["sbl", "sbr"] {
            add(format!("{e}.{sb}"), 2, false, "z");
            add(format!("{e}.{sb}"), 2, true, "vz");
            add(format!("{e}.{sb}"), 0, false, "x");
            add(format!("{e}.{sb}"), 0, true, "vx");
        }
    }
    add("coupler".into(), 0, false, "x");
    add("coupler".into(), 0, true, "v");
    v
}

/// Acceleration outputs from the file's measuring points, in file order.
pub fn acc_ports(file: &ModalFile) -> Vec<AccPort> {
    let mut v = Vec::new();
    for p in file.points.iter().filter(|p| p.role == PointRole::Measuring) {
        match p.direction.as_deref().and_then(|d| AXES.iter().position(|a| *a == d)) {
            Some(dir) => v.push(AccPort { name: format!("acc.{}", p.name), point: p.name.clone(), dir }),
            None => {
                for (dir, a) in AXES.iter().enumerate() {
                    v.push(AccPort { name: format!("acc.{}.{a}", p.name), point: p.name.clone(), dir });
                }
            }
        }
    }
    v
}

/// Everything the FMU's variable list depends on in a modal file: names and directions of the measuring
/// points and gauges. Two files with the same signature fit the same packaged FMU.
pub fn signature(file: &ModalFile) -> (Vec<AccPort>, Vec<String>) {
    (acc_ports(file), file.gauges.iter().map(|g| g.name.clone()).collect())
}

/// Checks that the file has every point the fixed ports need, as a contact point, and returns their indices.
pub fn check_points(file: &ModalFile) -> Result<(), String> {
    let mut needed: Vec<String> = force_ports().into_iter().map(|p| p.point).collect();
    needed.push(LOAD_BAR_POINT.into());
    needed.dedup();
    for n in needed {
        match file.points.iter().find(|p| p.name == n) {
            None => return Err(format!("modal file has no point '{n}' (the car body's ports need a.cp1..4, a.cp, a.sbl, a.sbr, the same for b, coupler and load_bar)")),
            Some(p) if p.role != PointRole::Contact => return Err(format!("modal file point '{n}' must have role contact")),
            Some(_) => {}
        }
    }
    Ok(())
}
