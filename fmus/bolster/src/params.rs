//! Parameters: declared once in [`TABLE`] (name, unit, default, admissible range, description). The FMI
//! variables, the XML start values, the binary's defaults and the validation messages all come from it.
use crate::laws;

pub const G: f64 = 9.80665;

/// What values a parameter admits; a violation is an fmi2Error naming the parameter. Every rule has both
/// bounds: the upper one a generous ceiling (docs/bolster.md, "Parameters": about 1e3× the default rounded up
/// to a decade, lengths on the bolster within ±10 m), the lower one the model's own limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rule {
    /// In `(0, max]`: declared `min` 0, exactly 0 refused at initialisation naming the parameter.
    Positive(f64),
    /// In `[0, max]`.
    NonNegative(f64),
    /// In `[min, max]`.
    Range(f64, f64),
}

impl Rule {
    /// The bounds the rule puts on the value (the FMI `min`/`max` attributes).
    pub fn bounds(self) -> (f64, f64) {
        match self {
            Rule::Positive(max) | Rule::NonNegative(max) => (0.0, max),
            Rule::Range(lo, hi) => (lo, hi),
        }
    }
    /// Does `x` satisfy the rule?
    pub fn admits(self, x: f64) -> bool {
        let (lo, hi) = self.bounds();
        x.is_finite() && x >= lo && x <= hi && !(matches!(self, Rule::Positive(_)) && x == 0.0)
    }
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
/// Side bearing preload at rest, each: 4 500 lbf, the preload Miner Enterprises lists for its TCC-III-LT
/// constant-contact side bearing on (aluminium) coal cars, the open-top application closest to the C70E
/// gondola; below AAR M-948's ceiling of 85 % of a quarter of the body weight (14.8 t empty body: 30.8 kN).
const SB_PRELOAD: f64 = 4500.0 * 4.448_221_615;
/// Tangential stiffness of the plate face: Mindlin's ratio k_t/k_n = 2(1 − ν)/(2 − ν) = 0.824 (steel,
/// ν = 0.3) times the normal stiffness of the four rim points (4 × 2.5e8 N/m).
const CP_KT: f64 = 0.824 * 4.0 * 2.5e8;

use Rule::*;
/// Order = index = value reference − [`crate::vr::PARAM0`].
pub const TABLE: [ParamDef; 37] = [
    p("mass", "kg", MASS, Positive(1e7), "Bolster mass"),
    p("inertia.roll", "kg.m2", 1400.0, Positive(1e7), "Roll inertia about the x axis through the plate center"),
    p("inertia.yaw", "kg.m2", 200.0, Positive(1e6), "Yaw inertia about the z axis through the plate center"),
    p("load", "N", LOAD, Positive(1e9), "Static vertical load of the car body on this bolster (body + cargo share, total)"),
    p("cp.r", "m", 0.1875, Positive(10.0), "Radius of the four center-plate rim points (on the +x, +y, -x, -y axes)"),
    p("cp.k", "N/m", 2.5e8, Positive(1e12), "Vertical stiffness of one center-plate rim point"),
    p("cp.c", "N.s/m", 4.0e4, NonNegative(1e8), "Vertical damping of one rim point (faded in with contact, never pulls)"),
    p(
        "cp.clearance",
        "m",
        1.0e-3,
        NonNegative(0.1),
        "Radial clearance of the upper plate in the bowl (center disc gap; 2 mm as built)",
    ),
    p("cp.kh", "N/m", 2.0e8, Positive(1e12), "Radial stiffness of the bowl rim once the clearance is closed"),
    p("cp.ch", "N.s/m", 7.0e4, NonNegative(1e8), "Radial damping of the bowl rim contact (faded in, never pulls)"),
    p("contact.eps", "m", 2.0e-5, Positive(0.01), "Smoothing length of the unilateral contact corners (C1 knee)"),
    p("sb.y", "m", 0.76, Positive(10.0), "Lateral position of the side bearings (+-)"),
    p("sb.k1", "N/m", 2.2e6, Positive(1e10), "Side bearing vertical stiffness up to the roller knee"),
    p("sb.k2", "N/m", 4.0e8, Positive(1e12), "Side bearing vertical stiffness once the rollers touch"),
    p(
        "sb.travel",
        "m",
        4.0e-3,
        Positive(0.1),
        "Side bearing travel left to the roller stop in the installed state at rest (paper: 3-5 mm loaded)",
    ),
    p("sb.knee_width", "m", 5.0e-5, Positive(0.01), "Smoothing width of the roller knee"),
    p("sb.kx", "N/m", 3.5e6, Positive(1e10), "Side bearing longitudinal shear stiffness (in series with the face friction)"),
    p("sb.c", "N.s/m", 1.0e4, NonNegative(1e8), "Side bearing vertical damping (faded in, never pulls)"),
    p(
        "sb.preload",
        "N",
        SB_PRELOAD,
        Positive(1e8),
        "Vertical force of each side bearing in the installed state at rest (sets its installed compression)",
    ),
    p("air.k", "N/m", 1.0e6, Positive(1e10), "Vertical stiffness of one air spring"),
    p("air.kh", "N/m", 5.0e5, NonNegative(1e10), "Horizontal (shear) stiffness of one air spring"),
    p("air.c", "N.s/m", 1.0e4, NonNegative(1e8), "Vertical damping of one air spring"),
    p(
        "air.p",
        "Pa",
        (LOAD + MASS * G) / (2.0 * AIR_A),
        NonNegative(1e9),
        "Air spring gauge pressure at the nominal height (default: carries the default load there)",
    ),
    p("air.A", "m2", AIR_A, Positive(10.0), "Effective area of one air spring"),
    p("air.y", "m", 0.8, Positive(10.0), "Lateral position of the two air springs (+-)"),
    p(
        "air.z",
        "m",
        -0.3,
        Range(-10.0, 10.0),
        "Height of the air spring tops below the plate contact plane (lever of their shear force)",
    ),
    p("act.z.y", "m", 1.0, Positive(10.0), "Lateral position of the vertical actuators (zl at +y, zr at -y)"),
    p("act.y.z", "m", -0.2, Range(-10.0, 10.0), "Height of the lateral actuator attachment"),
    p("act.x.y", "m", 1.0, Positive(10.0), "Lateral position of the longitudinal actuators (xl at +y, xr at -y)"),
    p(
        "acc.z.y",
        "m",
        0.95,
        Range(-10.0, 10.0),
        "Lateral position of the vertical accelerometers (acc.zl at +y, acc.zr at -y; B1/B2, B4/B5)",
    ),
    p("solver.omega_h", "1", 0.05, Positive(0.5), "Largest omega*h of the internal sub-steps (omega: stiffest mode bound)"),
    p(
        "cp.mu",
        "1",
        0.15,
        Range(0.0, 1.0),
        "Coulomb friction coefficient of the upper plate on the bowl face (x and y)",
    ),
    p(
        "cp.kt",
        "N/m",
        CP_KT,
        Positive(1e12),
        "Pre-sliding (tangential) stiffness of the plate face, in series with its friction",
    ),
    p(
        "sb.mu",
        "1",
        0.15,
        Range(0.0, 1.0),
        "Coulomb friction coefficient of the side bearing caps on the body wear plates",
    ),
    p("sb.ky", "N/m", 3.5e6, Positive(1e10), "Side bearing lateral shear stiffness (in series with the face friction)"),
    p(
        "friction.v_reg",
        "m/s",
        1.0e-5,
        Positive(0.01),
        "Regularisation velocity of the Coulomb laws: slip speed at which the friction force is mu*N/sqrt(2)",
    ),
    p(
        "sb.shim",
        "m",
        0.0,
        Range(-0.01, 0.01),
        "Shim under both side bearings (+ raises them): set at installation so each carries sb.preload with sb.travel left on the assembled car at rest (the rig's rest solve sets it; 0 for a rigid, flat body)",
    ),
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
    pub const SB_TRAVEL: usize = 14;
    pub const SB_WK: usize = 15;
    pub const SB_KX: usize = 16;
    pub const SB_C: usize = 17;
    pub const SB_PRELOAD: usize = 18;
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
    pub const CP_MU: usize = 31;
    pub const CP_KT: usize = 32;
    pub const SB_MU: usize = 33;
    pub const SB_KY: usize = 34;
    pub const V_REG: usize = 35;
    pub const SB_SHIM: usize = 36;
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
    /// travel to the roller stop at rest [m]
    pub sb_travel: f64,
    pub sb_wk: f64,
    pub sb_kx: f64,
    pub sb_c: f64,
    /// force of each side bearing at rest [N]
    pub sb_preload: f64,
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
    pub cp_mu: f64,
    pub cp_kt: f64,
    pub sb_mu: f64,
    pub sb_ky: f64,
    pub v_reg: f64,
    /// shim under the side bearings [m] (+ raises them)
    pub sb_shim: f64,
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
            if !d.rule.admits(*x) {
                let want = match d.rule {
                    Positive(max) => format!("in (0, {max:e}]"),
                    NonNegative(max) => format!("in [0, {max:e}]"),
                    Range(lo, hi) => format!("in [{lo}, {hi}]"),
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
        if v[LOAD] <= 2.0 * v[SB_PRELOAD] {
            return Err(format!(
                "parameter 'sb.preload' = {} N: the two side bearings would carry all of 'load' = {} N (must be < load / 2)",
                v[SB_PRELOAD], v[LOAD]
            ));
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
            sb_travel: v[SB_TRAVEL],
            sb_wk: v[SB_WK],
            sb_kx: v[SB_KX],
            sb_c: v[SB_C],
            sb_preload: v[SB_PRELOAD],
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
            cp_mu: v[CP_MU],
            cp_kt: v[CP_KT],
            sb_mu: v[SB_MU],
            sb_ky: v[SB_KY],
            v_reg: v[V_REG],
            sb_shim: v[SB_SHIM],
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
        v[SB_TRAVEL] = self.sb_travel;
        v[SB_WK] = self.sb_wk;
        v[SB_KX] = self.sb_kx;
        v[SB_C] = self.sb_c;
        v[SB_PRELOAD] = self.sb_preload;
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
        v[CP_MU] = self.cp_mu;
        v[CP_KT] = self.cp_kt;
        v[SB_MU] = self.sb_mu;
        v[SB_KY] = self.sb_ky;
        v[V_REG] = self.v_reg;
        v[SB_SHIM] = self.sb_shim;
        v
    }

    /// Vertical rim force of one center-plate point at compression `d` (elastic part).
    pub fn rim(&self, d: f64) -> f64 {
        laws::knee(self.cp_k, self.eps, d)
    }
    /// Side bearing vertical elastic force at compression `d` (from its free length).
    pub fn sb(&self, d: f64) -> f64 {
        laws::side_bearing(self.sb_k1, self.sb_k2, self.sb_d_knee(), self.eps, self.sb_wk, d)
    }
    /// Side bearing compression in the installed state at rest: where the soft branch carries the preload.
    pub fn sb_rest_d(&self) -> f64 {
        laws::knee_inverse(self.sb_k1, self.eps, self.sb_preload)
    }
    /// Side bearing compression at which the rollers touch: the installed compression plus the travel.
    pub fn sb_d_knee(&self) -> f64 {
        self.sb_rest_d() + self.sb_travel
    }
    /// Body seat at rest: rim compression at which the four rim points carry the load less the two preloads.
    pub fn seat(&self) -> f64 {
        laws::knee_inverse(self.cp_k, self.eps, 0.25 * (self.load - 2.0 * self.sb_preload).max(0.0))
    }
    /// Side bearing compression at the nominal geometry (bolster and body contact points at 0): the shim the
    /// set-up at rest implies, so that compression = `sb_d0 + uz − body z` is `sb_rest_d` at rest.
    pub fn sb_d0(&self) -> f64 {
        self.sb_rest_d() - self.seat() + self.sb_shim
    }

    /// The static equilibrium these parameters imply (zero actuator forces, body at rest, symmetric load): the
    /// side bearings carry their preload (that is what the set-up at rest means), the rims the rest.
    pub fn rest(&self) -> Rest {
        let seat = self.seat();
        // Bolster: both air springs carry load + own weight: 2 (p A − k z) = load + m g.
        let z = (2.0 * self.air_p * self.air_a - self.load - self.m * G) / (2.0 * self.air_k);
        Rest { z, seat, body_z: z - seat }
    }
}

/// Static equilibrium: bolster height `z`, body seat compression `seat` (rim compression; side bearings are at
/// their installed compression `sb_rest_d`), and the height of the body's contact points `body_z = z − seat` (all of them, the body sits
/// level).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rest {
    pub z: f64,
    pub seat: f64,
    pub body_z: f64,
}
