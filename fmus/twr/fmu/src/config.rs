//! The FMU's parameters: value references, declarations and the settings they make.
use fmi_export::{Io, ModelError, Var};
use twr::excitation::NoiseSettings;
use twr::frf::{Estimator, WelchSettings};
use twr::inverse::{InverseSettings, Regularisation};
use twr::iterate::{DriveLimits, IterSettings};

pub const N_DRIVES: usize = 6;
pub const MAX_RESPONSES: usize = 16;
/// Largest `noise.seed`: the Integer's own limit (any non-negative i32 seeds a stream).
pub const NOISE_SEED_MAX: i32 = i32::MAX;

/// Value references (docs/ports.md). Reals unless noted.
pub mod vr {
    pub const TIME: u32 = 0;
    /// `y1..y16`: 1..=16 (inputs)
    pub const Y1: u32 = 1;
    /// `u1..u6`: 20..=25, `u7`: 26 (outputs)
    pub const U1: u32 = 20;
    pub const U7: u32 = 26;
    pub const ERR_MAX: u32 = 27;
    /// `err1..err16`: 30..=45
    pub const ERR1: u32 = 30;
    pub const BETA: u32 = 46;
    /// Integer outputs
    pub const PHASE: u32 = 50;
    pub const ITERATION: u32 = 51;
    /// Alarm bits (see [`super::alarm`])
    pub const ALARM: u32 = 52;
    /// String parameters
    pub const TARGET: u32 = 60;
    pub const COUPLER_CHANNEL: u32 = 61;
    pub const FRF_FILE: u32 = 62;
    pub const LIMIT_FORCE_CHANNELS: u32 = 63;
    // Real parameters
    pub const SETTLE: u32 = 100;
    pub const NOISE_DURATION: u32 = 101;
    pub const NOISE_RMS: u32 = 102;
    pub const NOISE_F_LO: u32 = 103;
    pub const NOISE_F_HI: u32 = 104;
    pub const NOISE_EDGE: u32 = 105;
    pub const NOISE_PINK: u32 = 106;
    pub const NOISE_RAMP: u32 = 107;
    pub const FRF_ZETA: u32 = 110;
    pub const FRF_F_MIN: u32 = 111;
    pub const FRF_OVERLAP: u32 = 112;
    pub const INV_EPS: u32 = 120;
    pub const INV_KAPPA: u32 = 121;
    pub const INV_F_LO: u32 = 122;
    pub const INV_F_HI: u32 = 123;
    pub const INV_TAPER: u32 = 124;
    pub const ITER_ALPHA: u32 = 130;
    pub const ITER_BETA: u32 = 131;
    pub const ITER_TOL: u32 = 132;
    pub const ITER_BACKOFF_FACTOR: u32 = 133;
    pub const ITER_MIN_BETA: u32 = 134;
    pub const ITER_RAMP: u32 = 135;
    pub const LIMIT_DISP: u32 = 140;
    pub const LIMIT_VEL: u32 = 141;
    pub const LIMIT_FORCE_VERTICAL: u32 = 142;
    pub const LIMIT_FORCE_LATERAL: u32 = 143;
    // Integer parameters
    pub const NOISE_SEED: u32 = 150;
    pub const FRF_NFFT: u32 = 151;
    pub const FRF_ESTIMATOR: u32 = 152;
    pub const INV_REG: u32 = 153;
    pub const ITER_PASSES: u32 = 154;
    // Boolean parameters
    pub const ITER_BACKOFF: u32 = 160;
}

/// Bits of the `alarm` output: which limits the run has hit so far (latched). Bits 1–4 mean a drive was
/// built over the limit and backed off before it was played (the iteration goes on with a smaller β);
/// bit 8 a pass whose measured force exceeded its limit (the pass is rejected). Each rise is a warning.
pub mod alarm {
    use twr::iterate::LimitKind;
    pub const DISPLACEMENT: i32 = 1;
    pub const VELOCITY: i32 = 2;
    pub const FORCE_PREDICTED: i32 = 4;
    pub const FORCE_MEASURED: i32 = 8;
    pub fn bit(k: LimitKind) -> i32 {
        match k {
            LimitKind::Displacement => DISPLACEMENT,
            LimitKind::Velocity => VELOCITY,
            LimitKind::ForcePredicted => FORCE_PREDICTED,
            LimitKind::ForceMeasured => FORCE_MEASURED,
        }
    }
}

/// Paper Table 1: the 4 vertical actuators ±630 kN, the 2 lateral ones ±400 kN, both ±75 mm. In the drive
/// order (docs/design.md: A-left, A-right vertical, A lateral, B-left, B-right vertical, B lateral) the lateral
/// drives are u3 and u6; the velocity limit is the CLI's `[limits]` default (valves sized for
/// ≈ 0.4–0.5 m/s, docs/actuator.md `Q_rated`).
pub mod table1 {
    pub const DISP_M: f64 = 0.075;
    pub const VEL_M_S: f64 = 0.4;
    pub const FORCE_VERTICAL_N: f64 = 630e3;
    pub const FORCE_LATERAL_N: f64 = 400e3;
    /// Drive indices (0-based) of the lateral actuators: u3 and u6.
    pub const LATERAL_DRIVES: [usize; 2] = [2, 5];
}

/// Phase codes of the `phase` output.
pub mod phase {
    pub const IDENTIFY: i32 = 1;
    pub const ITERATE: i32 = 2;
    pub const DONE: i32 = 3;
}

/// Longest time a parameter may ask for [s]: settling, ramps and the noise record (10 h; the noise is also held
/// to `twr::excitation::MAX_NOISE_SAMPLES` at the step the host takes).
pub const MAX_SECONDS: f64 = 36_000.0;
/// Highest frequency a parameter may name [Hz] (far above any drive interval's Nyquist frequency).
pub const MAX_HZ: f64 = 1e5;

/// Declared `[min, max]` of the Real parameter `name`: physical bounds wide enough for any rig, narrow enough
/// that no product, division or sample count made of them overflows.
pub fn range(name: &str) -> (f64, f64) {
    match name {
        "settle" | "noise.ramp" | "iter.ramp" => (1e-6, MAX_SECONDS),
        "noise.duration" => (1e-3, MAX_SECONDS),
        "noise.rms" => (0.0, 10.0),
        "noise.f_lo" | "noise.f_hi" | "noise.edge" | "inv.f_lo" | "inv.f_hi" | "inv.taper" => (0.0, MAX_HZ),
        "frf.f_min" => (1e-6, MAX_HZ),
        "noise.pink" | "iter.backoff_factor" => (0.0, 1.0),
        "frf.zeta" => (1e-6, 1.0),
        "frf.overlap" => (0.0, 0.99),
        "inv.eps" => (0.0, 1e6),
        "inv.kappa" => (1.0, 1e16),
        "iter.alpha" | "iter.beta" | "iter.min_beta" => (0.0, 10.0),
        "iter.tol" => (0.0, 10.0),
        "limit.disp" => (1e-9, 10.0),
        "limit.vel" => (1e-9, 100.0),
        "limit.force_vertical" | "limit.force_lateral" => (1e-3, 1e9),
        // every Real parameter is listed above; a new one without a range fails this crate's tests
        _ => (f64::NEG_INFINITY, f64::INFINITY),
    }
}

pub fn variables() -> Vec<Var> {
    let it = IterSettings::default();
    let inv = InverseSettings::default();
    let mut v = vec![Var::time(vr::TIME)];
    for i in 0..MAX_RESPONSES {
        v.push(Var::real(&format!("y{}", i + 1), vr::Y1 + i as u32).input(0.0).describe(
            "Response channel (as the target's channel of the same position); unused beyond the target's count",
        ));
    }
    for j in 0..N_DRIVES {
        v.push(
            Var::real(&format!("u{}", j + 1), vr::U1 + j as u32)
                .output()
                .unit("m")
                .describe("Drive displacement (channel order of docs/design.md), sample for the coming step")
                .no_feedthrough(),
        );
    }
    v.push(
        Var::real("u7", vr::U7)
            .output()
            .unit("N")
            .describe("Coupler force from the target's coupler channel during passes (0 otherwise)")
            .no_feedthrough(),
    );
    v.push(
        Var::real("err_max", vr::ERR_MAX)
            .output()
            .describe("Worst RMS error (Eq. 6) of the last completed pass (0 before the first)")
            .no_feedthrough(),
    );
    for i in 0..MAX_RESPONSES {
        v.push(
            Var::real(&format!("err{}", i + 1), vr::ERR1 + i as u32)
                .output()
                .describe("RMS error (Eq. 6) of response i in the last completed pass")
                .no_feedthrough(),
        );
    }
    v.push(
        Var::real("beta", vr::BETA)
            .output()
            .describe("Update gain of the drive being played (alpha for pass 1)")
            .no_feedthrough(),
    );
    v.push(
        Var::integer("phase", vr::PHASE)
            .output()
            .describe("1 identification, 2 iteration passes, 3 done (drives 0)")
            .no_feedthrough(),
    );
    v.push(
        Var::integer("iteration", vr::ITERATION)
            .output()
            .describe("Pass being played (0 during identification; passes played when done)")
            .no_feedthrough(),
    );
    v.push(Var::integer("alarm", vr::ALARM).output().discrete().describe("Limit alarm bits, latched: 1 displacement, 2 velocity, 4 predicted force (a drive backed off before it was played), 8 measured force (pass rejected)").no_feedthrough());

    v.push(
        Var::string("target", vr::TARGET)
            .parameter("target.csv")
            .describe("Target file (.csv or RPC III), relative to resources/ or absolute; default: the bundled 4 s target on the rig's accelerometers"),
    );
    v.push(
        Var::string("coupler_channel", vr::COUPLER_CHANNEL)
            .parameter("FC")
            .describe("Target channel played as u7 (not a response target); absent: u7 = 0"),
    );
    v.push(
        Var::string("frf_file", vr::FRF_FILE)
            .parameter("")
            .describe("FRF file (.frf) to use instead of identifying; empty: identify first"),
    );
    v.push(Var::string("limit.force_channels", vr::LIMIT_FORCE_CHANNELS).parameter("").describe("Target channels measuring the actuator forces, comma-separated in drive order (u3 and u6 lateral, the others vertical; an empty entry skips a drive); empty: no force limits"));
    // Every Real parameter with its range (docs/ports.md): enforced by the export layer at initialisation.
    let real = |v: &mut Vec<Var>, name: &str, r: u32, start: f64, unit: &str, d: &str| {
        let (lo, hi) = range(name);
        let mut x = Var::real(name, r).parameter(start).min(lo).max(hi).describe(d);
        if !unit.is_empty() {
            x = x.unit(unit);
        }
        v.push(x);
    };
    real(
        &mut v,
        "settle",
        vr::SETTLE,
        10.0,
        "s",
        "Zero drive after the noise and after every pass, for the rig to come to rest",
    );
    real(&mut v, "noise.duration", vr::NOISE_DURATION, 600.0, "s", "Identification noise length");
    real(&mut v, "noise.rms", vr::NOISE_RMS, 1e-3, "m", "RMS displacement of each drive's noise");
    // one control band for the noise, the inverse and the errors (twr::ControlBand)
    real(&mut v, "noise.f_lo", vr::NOISE_F_LO, inv.f_lo, "Hz", "Noise band, lower edge");
    real(&mut v, "noise.f_hi", vr::NOISE_F_HI, inv.f_hi, "Hz", "Noise band, upper edge");
    real(&mut v, "noise.edge", vr::NOISE_EDGE, inv.taper_hz, "Hz", "Width of the band's cosine edges");
    real(&mut v, "noise.pink", vr::NOISE_PINK, 0.5, "", "Share of the noise variance that is pink (1/f)");
    real(&mut v, "noise.ramp", vr::NOISE_RAMP, 2.0, "s", "Cosine ramp in and out of the noise");
    real(
        &mut v,
        "frf.zeta",
        vr::FRF_ZETA,
        0.03,
        "",
        "Lowest modal damping expected (frame length: df <= zeta*f_min/2)",
    );
    real(&mut v, "frf.f_min", vr::FRF_F_MIN, 1.5, "Hz", "Lowest modal frequency expected");
    real(&mut v, "frf.overlap", vr::FRF_OVERLAP, 0.5, "", "Welch frame overlap");
    real(&mut v, "inv.eps", vr::INV_EPS, 1e-3, "", "Tikhonov epsilon (inv.reg = 1)");
    real(&mut v, "inv.kappa", vr::INV_KAPPA, 1e3, "", "Truncation: keep s >= s_max/kappa (inv.reg = 2)");
    real(&mut v, "inv.f_lo", vr::INV_F_LO, inv.f_lo, "Hz", "Control band, lower edge");
    real(&mut v, "inv.f_hi", vr::INV_F_HI, inv.f_hi, "Hz", "Control band, upper edge");
    real(&mut v, "inv.taper", vr::INV_TAPER, inv.taper_hz, "Hz", "Width of the control band's cosine edges");
    real(&mut v, "iter.alpha", vr::ITER_ALPHA, it.alpha, "", "Gain of the first drive (Eq. 3)");
    real(&mut v, "iter.beta", vr::ITER_BETA, it.beta, "", "Update gain (Eq. 4)");
    real(&mut v, "iter.tol", vr::ITER_TOL, it.tol, "", "Stop when the worst RMS error is below this");
    real(&mut v, "iter.backoff_factor", vr::ITER_BACKOFF_FACTOR, it.backoff_factor, "", "Factor on beta at a back-off");
    real(&mut v, "iter.min_beta", vr::ITER_MIN_BETA, it.min_beta, "", "Stop (stalled) below this beta");
    real(&mut v, "iter.ramp", vr::ITER_RAMP, it.ramp_s, "s", "Cosine ramp in and out of every drive");
    real(&mut v, "limit.disp", vr::LIMIT_DISP, table1::DISP_M, "m", "Peak drive displacement allowed (Table 1: 75 mm)");
    real(
        &mut v,
        "limit.vel",
        vr::LIMIT_VEL,
        table1::VEL_M_S,
        "m/s",
        "Peak drive velocity allowed (valves sized for about 0.4 m/s)",
    );
    real(
        &mut v,
        "limit.force_vertical",
        vr::LIMIT_FORCE_VERTICAL,
        table1::FORCE_VERTICAL_N,
        "N",
        "Peak force of the vertical actuators u1, u2, u4, u5 (Table 1: 630 kN), on their limit.force_channels",
    );
    real(
        &mut v,
        "limit.force_lateral",
        vr::LIMIT_FORCE_LATERAL,
        table1::FORCE_LATERAL_N,
        "N",
        "Peak force of the lateral actuators u3, u6 (Table 1: 400 kN), on their limit.force_channels",
    );
    v.push(
        Var::integer("noise.seed", vr::NOISE_SEED)
            .parameter(1)
            .min(0.0)
            .max(NOISE_SEED_MAX as f64)
            .describe("Seed of the noise (one stream per drive)"),
    );
    v.push(
        Var::integer("frf.nfft", vr::FRF_NFFT)
            .parameter(0)
            .min(0.0)
            .max(twr::frf::MAX_NFFT as f64)
            .describe("Welch frame length; 0: from frf.zeta and frf.f_min"),
    );
    v.push(
        Var::integer("frf.estimator", vr::FRF_ESTIMATOR)
            .parameter(1)
            .min(1.0)
            .max(4.0)
            .describe("1 H1, 2 H2, 3 Hv (Welch), 4 local polynomial method"),
    );
    v.push(
        Var::integer("inv.reg", vr::INV_REG)
            .parameter(1)
            .min(0.0)
            .max(2.0)
            .describe("0 plain pseudo-inverse, 1 Tikhonov, 2 truncation"),
    );
    v.push(
        Var::integer("iter.passes", vr::ITER_PASSES)
            .parameter(it.passes as i32)
            .min(1.0)
            .max(10_000.0)
            .describe("Maximum number of iteration passes"),
    );
    v.push(
        Var::boolean("iter.backoff", vr::ITER_BACKOFF)
            .parameter(it.backoff)
            .describe("Back off beta and return to the best drive on divergence"),
    );
    v
}

/// The settings the parameters make (checked where the library would only fail later).
#[derive(Debug, Clone)]
pub struct Config {
    pub target: String,
    pub coupler_channel: String,
    pub frf_file: String,
    /// `limit.force_channels` as given; resolved against the target by [`Config::resolve_forces`].
    pub force_channels: String,
    pub force_vertical: f64,
    pub force_lateral: f64,
    pub settle_s: f64,
    /// `dt` is set when the step size is known.
    pub noise: NoiseSettings,
    pub welch: WelchSettings,
    pub welch_zeta: f64,
    pub welch_f_min: f64,
    pub inverse: InverseSettings,
    pub iterate: IterSettings,
}

impl Config {
    pub fn from_io(io: &Io) -> Result<Config, ModelError> {
        let r = |v| io.real(v);
        let estimator = match io.integer(vr::FRF_ESTIMATOR) {
            1 => Estimator::H1,
            2 => Estimator::H2,
            3 => Estimator::Hv,
            4 => Estimator::Lpm,
            e => return Err(ModelError(format!("rr_twr: frf.estimator = {e}; use 1 (H1), 2 (H2), 3 (Hv) or 4 (LPM)"))),
        };
        let reg = match io.integer(vr::INV_REG) {
            0 => Regularisation::None,
            1 => Regularisation::Tikhonov { eps: r(vr::INV_EPS) },
            2 => Regularisation::Truncation { kappa: r(vr::INV_KAPPA) },
            e => {
                return Err(ModelError(format!("rr_twr: inv.reg = {e}; use 0 (none), 1 (Tikhonov) or 2 (truncation)")))
            }
        };
        let (seed, nfft, passes) = (io.integer(vr::NOISE_SEED), io.integer(vr::FRF_NFFT), io.integer(vr::ITER_PASSES));
        if !(0..=NOISE_SEED_MAX).contains(&seed) || nfft < 0 || passes < 1 {
            return Err(ModelError(format!(
                "rr_twr: need noise.seed >= 0 ({seed}), frf.nfft >= 0 ({nfft}), iter.passes >= 1 ({passes})"
            )));
        }
        if !(r(vr::SETTLE) > 0.0 && r(vr::NOISE_RAMP) > 0.0 && r(vr::ITER_RAMP) > 0.0) {
            return Err(ModelError(
                "rr_twr: settle, noise.ramp and iter.ramp must be > 0 (every drive starts and ends at 0)".into(),
            ));
        }
        let pos = |x: f64| x > 0.0 && x.is_finite();
        if !(pos(r(vr::FRF_ZETA))
            && pos(r(vr::FRF_F_MIN))
            && pos(r(vr::LIMIT_DISP))
            && pos(r(vr::LIMIT_VEL))
            && pos(r(vr::LIMIT_FORCE_VERTICAL))
            && pos(r(vr::LIMIT_FORCE_LATERAL)))
        {
            return Err(ModelError("rr_twr: frf.zeta, frf.f_min, limit.disp, limit.vel, limit.force_vertical and limit.force_lateral must be positive and finite".into()));
        }
        let limits = DriveLimits {
            disp: vec![r(vr::LIMIT_DISP); N_DRIVES],
            vel: vec![r(vr::LIMIT_VEL); N_DRIVES],
            force: Vec::new(),
        };
        Ok(Config {
            target: io.string(vr::TARGET).to_string(),
            coupler_channel: io.string(vr::COUPLER_CHANNEL).to_string(),
            frf_file: io.string(vr::FRF_FILE).to_string(),
            force_channels: io.string(vr::LIMIT_FORCE_CHANNELS).to_string(),
            force_vertical: r(vr::LIMIT_FORCE_VERTICAL),
            force_lateral: r(vr::LIMIT_FORCE_LATERAL),
            settle_s: r(vr::SETTLE),
            noise: NoiseSettings {
                dt: 0.0,
                duration_s: r(vr::NOISE_DURATION),
                rms: vec![r(vr::NOISE_RMS); N_DRIVES],
                f_lo: r(vr::NOISE_F_LO),
                f_hi: r(vr::NOISE_F_HI),
                edge_hz: r(vr::NOISE_EDGE),
                pink_fraction: r(vr::NOISE_PINK),
                ramp_s: r(vr::NOISE_RAMP),
                seed: seed as u64,
            },
            welch: WelchSettings {
                nfft: nfft as usize,
                overlap: r(vr::FRF_OVERLAP),
                window: twr::Window::Hann,
                estimator,
            },
            welch_zeta: r(vr::FRF_ZETA),
            welch_f_min: r(vr::FRF_F_MIN),
            inverse: InverseSettings {
                reg,
                f_lo: r(vr::INV_F_LO),
                f_hi: r(vr::INV_F_HI),
                taper_hz: r(vr::INV_TAPER),
                weights: Vec::new(),
            },
            iterate: IterSettings {
                alpha: r(vr::ITER_ALPHA),
                beta: r(vr::ITER_BETA),
                passes: passes as usize,
                tol: r(vr::ITER_TOL),
                backoff: io.boolean(vr::ITER_BACKOFF),
                backoff_factor: r(vr::ITER_BACKOFF_FACTOR),
                min_beta: r(vr::ITER_MIN_BETA),
                ramp_s: r(vr::ITER_RAMP),
                weights: Vec::new(),
                limits: Some(limits),
                band: twr::ControlBand { f_lo: r(vr::INV_F_LO), f_hi: r(vr::INV_F_HI), edge_hz: r(vr::INV_TAPER) },
                per_channel: false,
            },
        })
    }

    /// Sets the force limits from `limit.force_channels`: entry j names the target response measuring
    /// drive j's actuator force, limited to `limit.force_vertical` (j < 4) or `limit.force_lateral`.
    /// An unknown name, more than 6 entries or a name given twice is an error (said at initialisation).
    pub fn resolve_forces(&mut self, responses: &[signals::ChannelInfo]) -> Result<(), String> {
        let mut force = Vec::new();
        if !self.force_channels.trim().is_empty() {
            let names: Vec<&str> = self.force_channels.split(',').map(str::trim).collect();
            if names.len() > N_DRIVES {
                return Err(format!(
                    "rr_twr: limit.force_channels names {} channels, there are {N_DRIVES} drives",
                    names.len()
                ));
            }
            for (j, n) in names.iter().enumerate().filter(|(_, n)| !n.is_empty()) {
                let c = responses.iter().position(|ch| ch.name == *n).ok_or_else(|| {
                    format!(
                        "rr_twr: limit.force_channels: '{n}' is not a response channel of the target ({})",
                        responses.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ")
                    )
                })?;
                if force.iter().any(|(x, _)| *x == c) {
                    return Err(format!("rr_twr: limit.force_channels names '{n}' twice"));
                }
                force.push((
                    c,
                    if table1::LATERAL_DRIVES.contains(&j) { self.force_lateral } else { self.force_vertical },
                ));
            }
        }
        if let Some(l) = self.iterate.limits.as_mut() {
            l.force = force;
        }
        Ok(())
    }

    /// Welch settings at the step `h`: the resolution rule unless `frf.nfft` is given.
    pub fn welch_at(&self, h: f64) -> WelchSettings {
        let mut w = if self.welch.nfft == 0 {
            WelchSettings::for_resolution(h, self.welch_zeta, self.welch_f_min)
        } else {
            self.welch
        };
        w.overlap = self.welch.overlap;
        w.estimator = self.welch.estimator;
        w
    }
}
