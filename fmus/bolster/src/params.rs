//! Parameters: declared once in [`TABLE`] (name, unit, default, admissible range, description). The FMI
//! variables, the XML start values, the binary's defaults and the validation messages all come from it.
use crate::laws;

pub const G: f64 = 9.80665;

/// What values a parameter admits; a violation is an fmi2Error naming the parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rule {
    Positive,
    NonNegative,
    /// Any finite value.
    Any,
    /// In `(0, max]`.
    UpTo(f64),
}

pub struct ParamDef {
    pub name: &'static str,
    pub unit: &'static str,
    pub default: f64,
    pub rule: Rule,
    pub desc: &'static str,
}

const fn p(name: &'static str, unit: &'static str, default: f64, rule: Rule, desc: &'static str) -> ParamDef {
    ParamDef { name, unit, default, rule, desc }
}

const MASS: f64 = 2500.0;
const LOAD: f64 = 42_400.0 * G;
const AIR_A: f64 = 0.4;

use Rule::*;
/// Order = index = value reference − [`crate::vr::PARAM0`].
pub const TABLE: [ParamDef; 31] = [
    p("mass", "kg", MASS, Positive, "Bolster mass"),
    p("inertia.roll", "kg.m2", 1400.0, Positive, "Roll inertia about the x axis through the plate center"),
    p("inertia.yaw", "kg.m2", 200.0, Positive, "Yaw inertia about the z axis through the plate center"),
    p("load", "N", LOAD, Positive, "Static vertical load of the car body on this bolster (body + cargo share, total)"),
    p("cp.r", "m", 0.1875, Positive, "Radius of the four center-plate rim points (on the +x, +y, -x, -y axes)"),
    p("cp.k", "N/m", 2.5e8, Positive, "Vertical stiffness of one center-plate rim point"),
    p("cp.c", "N.s/m", 4.0e4, NonNegative, "Vertical damping of one rim point (faded in with contact, never pulls)"),
    p(
        "cp.clearance",
        "m",
        1.0e-3,
        NonNegative,
        "Radial clearance of the upper plate in the bowl (center disc gap; 2 mm as built)",
    ),
    p("cp.kh", "N/m", 2.0e8, Positive, "Radial stiffness of the bowl rim once the clearance is closed"),
    p("cp.ch", "N.s/m", 7.0e4, NonNegative, "Radial damping of the bowl rim contact (faded in, never pulls)"),
    p("contact.eps", "m", 2.0e-5, Positive, "Smoothing length of the unilateral contact corners (C1 knee)"),
    p("sb.y", "m", 0.76, Positive, "Lateral position of the side bearings (+-)"),
    p("sb.k1", "N/m", 2.2e6, Positive, "Side bearing vertical stiffness up to the roller knee"),
    p("sb.k2", "N/m", 4.0e8, Positive, "Side bearing vertical stiffness once the rollers touch"),
    p("sb.d_knee", "m", 4.0e-3, Positive, "Side bearing compression at which the rollers touch"),
    p("sb.knee_width", "m", 5.0e-5, Positive, "Smoothing width of the roller knee"),
    p("sb.kx", "N/m", 3.5e6, NonNegative, "Side bearing longitudinal (shear) stiffness while in contact"),
    p("sb.c", "N.s/m", 1.0e4, NonNegative, "Side bearing vertical damping (faded in, never pulls)"),
    p("sb.d0", "m", 2.0e-3, NonNegative, "Side bearing installation compression at the nominal geometry"),
    p("air.k", "N/m", 1.0e6, Positive, "Vertical stiffness of one air spring"),
    p("air.kh", "N/m", 5.0e5, NonNegative, "Horizontal (shear) stiffness of one air spring"),
    p("air.c", "N.s/m", 1.0e4, NonNegative, "Vertical damping of one air spring"),
    p(
        "air.p",
        "Pa",
        (LOAD + MASS * G) / (2.0 * AIR_A),
        NonNegative,
        "Air spring gauge pressure at the nominal height (default: carries the default load there)",
    ),
    p("air.A", "m2", AIR_A, Positive, "Effective area of one air spring"),
    p("air.y", "m", 0.8, Positive, "Lateral position of the two air springs (+-)"),
    p(
        "air.z",
        "m",
        -0.3,
        Any,
        "Height of the air spring tops below the plate contact plane (lever of their shear force)",
    ),
    p("act.z.y", "m", 1.0, Positive, "Lateral position of the vertical actuators (zl at +y, zr at -y)"),
    p("act.y.z", "m", -0.2, Any, "Height of the lateral actuator attachment"),
    p("act.x.y", "m", 1.0, Positive, "Lateral position of the longitudinal actuators (xl at +y, xr at -y)"),
    p(
        "acc.z.y",
        "m",
        0.95,
        Any,
        "Lateral position of the vertical accelerometers (acc.zl at +y, acc.zr at -y; B1/B2, B4/B5)",
    ),
    p("solver.omega_h", "1", 0.05, UpTo(0.5), "Largest omega*h of the internal sub-steps (omega: stiffest mode bound)"),
];

/// Index into [`TABLE`] / the parameter vector.
pub mod ix {
    pub const MASS: usize = 0;
    pub const I_ROLL: usize = 1;
    pub const I_YAW: usize = 2;
    pub const LOAD: usize = 3;
    pub const CP_R: usize = 4;
    pub const CP_K: usize = 5;
    pub const CP_C: usize = 6;
    pub const CP_CLEAR: usize = 7;
    pub const CP_KH: usize = 8;
    pub const CP_CH: usize = 9;
    pub const EPS: usize = 10;
    pub const SB_Y: usize = 11;
    pub const SB_K1: usize = 12;
    pub const SB_K2: usize = 13;
    pub const SB_DK: usize = 14;
    pub const SB_WK: usize = 15;
    pub const SB_KX: usize = 16;
    pub const SB_C: usize = 17;
    pub const SB_D0: usize = 18;
    pub const AIR_K: usize = 19;
    pub const AIR_KH: usize = 20;
    pub const AIR_C: usize = 21;
    pub const AIR_P: usize = 22;
    pub const AIR_A: usize = 23;
    pub const AIR_Y: usize = 24;
    pub const AIR_Z: usize = 25;
    pub const ACT_Z_Y: usize = 26;
    pub const ACT_Y_Z: usize = 27;
    pub const ACT_X_Y: usize = 28;
    pub const ACC_Y: usize = 29;
    pub const OMEGA_H: usize = 30;
}
pub const N: usize = TABLE.len();

/// The parameters by name, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    pub m: f64,
    pub i_roll: f64,
    pub i_yaw: f64,
    pub load: f64,
    pub cp_r: f64,
    pub cp_k: f64,
    pub cp_c: f64,
    pub cp_clear: f64,
    pub cp_kh: f64,
    pub cp_ch: f64,
    pub eps: f64,
    pub sb_y: f64,
    pub sb_k1: f64,
    pub sb_k2: f64,
    pub sb_dk: f64,
    pub sb_wk: f64,
    pub sb_kx: f64,
    pub sb_c: f64,
    pub sb_d0: f64,
    pub air_k: f64,
    pub air_kh: f64,
    pub air_c: f64,
    pub air_p: f64,
    pub air_a: f64,
    pub air_y: f64,
    pub air_z: f64,
    pub act_z_y: f64,
    pub act_y_z: f64,
    pub act_x_y: f64,
    pub acc_y: f64,
    pub omega_h: f64,
}

impl Default for Params {
    fn default() -> Self {
        let mut v = [0.0; N];
        for (x, d) in v.iter_mut().zip(TABLE.iter()) {
            *x = d.default;
        }
        Params::from_values(&v).expect("defaults are valid")
    }
}

impl Params {
    /// Checks every value against its rule and the cross-parameter conditions; the error names the culprit.
    pub fn from_values(v: &[f64; N]) -> Result<Params, String> {
        for (x, d) in v.iter().zip(TABLE.iter()) {
            let ok = x.is_finite()
                && match d.rule {
                    Positive => *x > 0.0,
                    NonNegative => *x >= 0.0,
                    Any => true,
                    UpTo(max) => *x > 0.0 && *x <= max,
                };
            if !ok {
                let want = match d.rule {
                    Positive => "> 0".to_string(),
                    NonNegative => ">= 0".to_string(),
                    Any => "finite".to_string(),
                    UpTo(max) => format!("in (0, {max}]"),
                };
                return Err(format!("parameter '{}' = {x} {}: must be {want}", d.name, d.unit));
            }
        }
        use ix::*;
        if v[SB_K2] < v[SB_K1] {
            return Err(format!(
                "parameter 'sb.k2' = {} must be >= 'sb.k1' = {} (the rollers stiffen the bearing)",
                v[SB_K2], v[SB_K1]
            ));
        }
        if v[EPS] >= v[SB_DK] {
            return Err(format!("parameter 'contact.eps' = {} must be < 'sb.d_knee' = {}", v[EPS], v[SB_DK]));
        }
        Ok(Params {
            m: v[MASS],
            i_roll: v[I_ROLL],
            i_yaw: v[I_YAW],
            load: v[LOAD],
            cp_r: v[CP_R],
            cp_k: v[CP_K],
            cp_c: v[CP_C],
            cp_clear: v[CP_CLEAR],
            cp_kh: v[CP_KH],
            cp_ch: v[CP_CH],
            eps: v[EPS],
            sb_y: v[SB_Y],
            sb_k1: v[SB_K1],
            sb_k2: v[SB_K2],
            sb_dk: v[SB_DK],
            sb_wk: v[SB_WK],
            sb_kx: v[SB_KX],
            sb_c: v[SB_C],
            sb_d0: v[SB_D0],
            air_k: v[AIR_K],
            air_kh: v[AIR_KH],
            air_c: v[AIR_C],
            air_p: v[AIR_P],
            air_a: v[AIR_A],
            air_y: v[AIR_Y],
            air_z: v[AIR_Z],
            act_z_y: v[ACT_Z_Y],
            act_y_z: v[ACT_Y_Z],
            act_x_y: v[ACT_X_Y],
            acc_y: v[ACC_Y],
            omega_h: v[OMEGA_H],
        })
    }

    /// The values in [`TABLE`] order (inverse of [`Params::from_values`]).
    pub fn to_values(&self) -> [f64; N] {
        use ix::*;
        let mut v = [0.0; N];
        v[MASS] = self.m;
        v[I_ROLL] = self.i_roll;
        v[I_YAW] = self.i_yaw;
        v[LOAD] = self.load;
        v[CP_R] = self.cp_r;
        v[CP_K] = self.cp_k;
        v[CP_C] = self.cp_c;
        v[CP_CLEAR] = self.cp_clear;
        v[CP_KH] = self.cp_kh;
        v[CP_CH] = self.cp_ch;
        v[EPS] = self.eps;
        v[SB_Y] = self.sb_y;
        v[SB_K1] = self.sb_k1;
        v[SB_K2] = self.sb_k2;
        v[SB_DK] = self.sb_dk;
        v[SB_WK] = self.sb_wk;
        v[SB_KX] = self.sb_kx;
        v[SB_C] = self.sb_c;
        v[SB_D0] = self.sb_d0;
        v[AIR_K] = self.air_k;
        v[AIR_KH] = self.air_kh;
        v[AIR_C] = self.air_c;
        v[AIR_P] = self.air_p;
        v[AIR_A] = self.air_a;
        v[AIR_Y] = self.air_y;
        v[AIR_Z] = self.air_z;
        v[ACT_Z_Y] = self.act_z_y;
        v[ACT_Y_Z] = self.act_y_z;
        v[ACT_X_Y] = self.act_x_y;
        v[ACC_Y] = self.acc_y;
        v[OMEGA_H] = self.omega_h;
        v
    }

    /// Vertical rim force of one center-plate point at compression `d` (elastic part).
    pub fn rim(&self, d: f64) -> f64 {
        laws::knee(self.cp_k, self.eps, d)
    }
    /// Side bearing vertical elastic force at compression `d`.
    pub fn sb(&self, d: f64) -> f64 {
        laws::side_bearing(self.sb_k1, self.sb_k2, self.sb_dk, self.eps, self.sb_wk, d)
    }

    /// The static equilibrium these parameters imply (zero actuator forces, body at rest, symmetric load).
    pub fn rest(&self) -> Rest {
        // Body seat s: rims compressed by s, side bearings by d0 + s; 4 rim(s) + 2 sb(d0 + s) = load. The left
        // side is non-decreasing in s and 0 at s = -d0 (everything lifted), so bisection to the last ulp.
        let total = |s: f64| 4.0 * self.rim(s) + 2.0 * self.sb(self.sb_d0 + s);
        let mut lo = -self.sb_d0;
        let mut hi = self.load / (4.0 * self.cp_k) + self.eps + 1e-9;
        while total(hi) < self.load {
            hi = 2.0 * hi + 1e-6;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if total(mid) < self.load {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let seat = if self.load - total(lo) <= total(hi) - self.load { lo } else { hi };
        // Bolster: both air springs carry load + own weight: 2 (p A − k z) = load + m g.
        let z = (2.0 * self.air_p * self.air_a - self.load - self.m * G) / (2.0 * self.air_k);
        Rest { z, seat, body_z: z - seat }
    }
}

/// Static equilibrium: bolster height `z`, body seat compression `seat` (rim compression; side bearings are at
/// `sb.d0 + seat`), and the height of the body's contact points `body_z = z − seat` (all of them, the body sits
/// level).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rest {
    pub z: f64,
    pub seat: f64,
    pub body_z: f64,
}
