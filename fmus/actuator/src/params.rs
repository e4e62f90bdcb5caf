//! The actuator's parameters, declared once: [`PARAMS`] gives each one's FMI name, value reference, unit,
//! description and accessor, and the FMU's variable list, start values (= the vertical preset) and
//! initialisation all come from it.
use crate::controller::Mode;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    pub control: Mode,
    pub area: f64,
    pub stroke: f64,
    pub v_dead: f64,
    pub beta: f64,
    pub p_s: f64,
    pub p_t: f64,
    pub c_leak: f64,
    pub q_rated: f64,
    pub dp_rated: f64,
    pub f_valve: f64,
    pub zeta_valve: f64,
    pub dp_eps: f64,
    pub f_coulomb: f64,
    pub b_visc: f64,
    pub v_eps: f64,
    pub k_stop: f64,
    pub c_stop: f64,
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    pub kff: f64,
    pub kdp: f64,
    pub kpf: f64,
    pub kif: f64,
    pub f_d: f64,
    pub f_hp: f64,
    pub f_limit: f64,
    pub x_limit: f64,
    pub h_int: f64,
    pub kvf: f64,
}

/// What a parameter must satisfy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    Positive,
    NonNegative,
}

/// One real parameter: FMI declaration and accessor.
pub struct ParamDecl {
    pub name: &'static str,
    pub vr: u32,
    pub unit: &'static str,
    pub rule: Rule,
    /// Largest admissible value (the FMI `max`); the lower bound is 0 (`min`), exclusive for [`Rule::Positive`]
    /// (exactly 0 passes the declared range and is refused by [`Params::validate`], naming the parameter).
    pub max: f64,
    pub description: &'static str,
    pub get: fn(&Params) -> f64,
    pub set: fn(&mut Params, f64),
}

macro_rules! decl {
    ($name:literal, $vr:expr, $field:ident, $unit:literal, $rule:ident, $max:expr, $desc:literal) => {
        ParamDecl {
            name: $name,
            vr: $vr,
            unit: $unit,
            rule: Rule::$rule,
            max: $max,
            description: $desc,
            get: |p| p.$field,
            set: |p, x| p.$field = x,
        }
    };
}

/// Value reference of the Integer parameter `control` (0 open loop, 1 displacement, 2 force).
pub const VR_CONTROL: u32 = 100;

/// The real parameters (value references 101..). Each upper bound is a generous ceiling (docs/actuator.md,
/// "Parameter ranges"): about 1e3× the largest class preset rounded to a decade, dimensionless gains and
/// ratios at 100 (10 for `kvf`, whose 1 is full compensation), `h_int` at 1 s.
pub const PARAMS: &[ParamDecl] = &[
    decl!("A", 101, area, "m2", Positive, 100.0, "Piston area (double-ended cylinder, both sides)"),
    decl!("stroke", 102, stroke, "m", Positive, 10.0, "Half stroke: travel is -stroke..+stroke about mid-stroke"),
    decl!(
        "V_dead",
        103,
        v_dead,
        "m3",
        Positive,
        10.0,
        "Oil volume of a chamber with the piston at its end of stroke (dead stroke, manifold, hose)"
    ),
    decl!("beta", 104, beta, "Pa", Positive, 1e12, "Effective bulk modulus (oil, hoses, entrained air)"),
    decl!("p_s", 105, p_s, "Pa", Positive, 1e9, "Supply pressure"),
    decl!("p_t", 106, p_t, "Pa", NonNegative, 1e9, "Return (tank) pressure"),
    decl!("C_leak", 107, c_leak, "m3/(s.Pa)", NonNegative, 1e-8, "Cross-port leakage coefficient"),
    decl!("Q_rated", 108, q_rated, "m3/s", Positive, 100.0, "Valve rated flow at dp_rated"),
    decl!(
        "dp_rated",
        109,
        dp_rated,
        "Pa",
        Positive,
        1e10,
        "Total valve pressure drop (both metering edges) at which Q_rated is rated"
    ),
    decl!("f_valve", 110, f_valve, "Hz", Positive, 1e5, "Spool natural frequency"),
    decl!("zeta_valve", 111, zeta_valve, "1", Positive, 100.0, "Spool damping ratio"),
    decl!(
        "dp_eps",
        112,
        dp_eps,
        "Pa",
        Positive,
        1e8,
        "Smoothing pressure of the regularised square root in the orifice law"
    ),
    decl!("F_coulomb", 113, f_coulomb, "N", NonNegative, 1e8, "Coulomb friction (tanh-smoothed)"),
    decl!("b_visc", 114, b_visc, "N.s/m", NonNegative, 1e8, "Viscous friction"),
    decl!("v_eps", 115, v_eps, "m/s", Positive, 1.0, "Velocity scale of the Coulomb tanh"),
    decl!("k_stop", 116, k_stop, "N/m", NonNegative, 1e14, "End stop contact stiffness beyond +-stroke"),
    decl!("c_stop", 117, c_stop, "N.s/m", NonNegative, 1e10, "End stop contact damping"),
    decl!(
        "kp",
        118,
        kp,
        "1/s",
        NonNegative,
        1e5,
        "Displacement loop: proportional gain (rod speed per error, in units of v_max)"
    ),
    decl!("ki", 119, ki, "1/s2", NonNegative, 1e5, "Displacement loop: integral (reset) gain"),
    decl!("kd", 120, kd, "1", NonNegative, 100.0, "Displacement loop: derivative (rate) gain"),
    decl!("kff", 121, kff, "1", NonNegative, 100.0, "Displacement loop: velocity feed-forward (1 = ideal at no load)"),
    decl!(
        "kdp",
        122,
        kdp,
        "1",
        NonNegative,
        100.0,
        "Delta-p stabilisation: spool opening per (p_s - p_t) of high-passed dp"
    ),
    decl!("kpf", 123, kpf, "1", NonNegative, 1e4, "Force loop: proportional gain (spool opening per F_max of error)"),
    decl!("kif", 124, kif, "1/s", NonNegative, 1e5, "Force loop: integral gain"),
    decl!("f_d", 125, f_d, "Hz", Positive, 1e6, "Corner of the derivative and reference-rate filters"),
    decl!("f_hp", 126, f_hp, "Hz", Positive, 100.0, "Corner of the delta-p high pass"),
    decl!("F_limit", 127, f_limit, "N", Positive, 1e10, "Force limit: alarm bit 1 when |F| exceeds it"),
    decl!("x_limit", 128, x_limit, "m", Positive, 10.0, "Travel limit: alarm bit 2 when |x_meas| exceeds it"),
    decl!(
        "h_int",
        129,
        h_int,
        "s",
        Positive,
        1.0,
        "Largest internal integration step (RK4); a communication step is split evenly"
    ),
    decl!(
        "kvf",
        130,
        kvf,
        "1",
        NonNegative,
        10.0,
        "Force loop: rod-velocity compensation (1 = the flow the rod's motion displaces, at no load)"
    ),
];

impl Params {
    /// Checks every parameter; the error names the culprit and its value.
    pub fn validate(&self) -> Result<(), String> {
        for d in PARAMS {
            let x = (d.get)(self);
            let ok = x.is_finite()
                && x <= d.max
                && match d.rule {
                    Rule::Positive => x > 0.0,
                    Rule::NonNegative => x >= 0.0,
                };
            if !ok {
                let need = match d.rule {
                    Rule::Positive => "in (0, ",
                    Rule::NonNegative => "in [0, ",
                };
                return Err(format!("parameter '{}' = {x} {}: must be finite and {need}{:e}]", d.name, d.unit, d.max));
            }
        }
        if self.p_s <= self.p_t {
            return Err(format!("parameter 'p_s' = {} Pa must exceed 'p_t' = {} Pa", self.p_s, self.p_t));
        }
        if self.x_limit > self.stroke {
            return Err(format!("parameter 'x_limit' = {} m lies beyond 'stroke' = {} m", self.x_limit, self.stroke));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::Class;

    #[test]
    fn every_class_preset_lies_inside_the_declared_ranges() {
        for c in Class::ALL {
            let p = c.params();
            p.validate().unwrap_or_else(|e| panic!("{}: {e}", c.name()));
            for d in PARAMS {
                let x = (d.get)(&p);
                assert!((0.0..=d.max).contains(&x), "{} {} = {x} outside [0, {}]", c.name(), d.name, d.max);
            }
        }
    }

    #[test]
    fn a_value_above_the_ceiling_is_refused_naming_the_parameter() {
        for d in PARAMS {
            let mut p = Class::Vertical.params();
            (d.set)(&mut p, 2.0 * d.max);
            let e = p.validate().unwrap_err();
            assert!(e.contains(&format!("'{}'", d.name)), "{e}");
        }
    }
}
