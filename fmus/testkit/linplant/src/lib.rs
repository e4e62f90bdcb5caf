//! `linplant`: a linear MIMO plant with a known answer — the test bench of TWR. The model type
//! [`LinPlant`] is exported as the `rr_linplant` FMU by the thin crate in fmus/testkit/linplant/fmu; this library
//! has no `fmi2*` symbols, so tests and tools that need the model or its analytic FRF natively link it
//! alongside any one FMU crate (docs/fmi-export.md, "one FMU per link").
//!
//! Six displacement drives `u1..u6` [m] excite `n_modes` lightly damped modes; the twelve outputs
//! `y1..y12` [m/s²] are modal acceleration sums (with direct feedthrough, as a displacement-driven rig):
//!
//! ```text
//! q̈_r = −ω_r²·q_r − 2ζω_r·q̇_r + Σ_j b_rj·u_j      y_i = Σ_r c_ir·q̈_r
//! ```
//!
//! The modal data follow from the parameters by the generator [`modal_data`] (documented in
//! docs/ports.md so Python can rebuild it): frequencies log-spaced over `[f1, f2]`, one damping `zeta`,
//! participations `b` and shapes `c` standard normal from `seed`. The input is held over each
//! communication step and each mode advanced by its exact ZOH solution, so for a fixed step `h` the
//! FMU *is* the discrete system `(A_d, B_d, C, D)`; [`Plant::frf`] is its frequency response in the
//! FMU's own convention (input held over a step → output at the step's end). No state crosses a step
//! except the modal state, which the FMU state blob carries.
use fmi_export::{DefaultExperiment, Io, Log, Model, ModelError, ModelInfo, Resources, StepOutcome, Var};
use twr::plant::{ModalPlant, Mode, PlantState};
use twr::C64;

pub const N_IN: usize = 6;
pub const N_OUT: usize = 12;
/// Largest `seed`: the Integer's own limit (the stream takes any non-negative i32, widened to u64).
pub const SEED_MAX: i32 = i32::MAX;
/// Upper bound of `n_modes` (keeps the generator's stream and the state small).
pub const MAX_MODES: i32 = 64;

/// Value references (docs/ports.md).
pub mod vr {
    pub const TIME: u32 = 0;
    /// `u1..u6`: 1..=6
    pub const U1: u32 = 1;
    /// `y1..y12`: 11..=22
    pub const Y1: u32 = 11;
    pub const F1: u32 = 30;
    pub const F2: u32 = 31;
    pub const ZETA: u32 = 32;
    /// Integer
    pub const SEED: u32 = 33;
    /// Integer
    pub const N_MODES: u32 = 34;
}

/// The parameters that define the plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    pub seed: u64,
    pub n_modes: usize,
    pub f1: f64,
    pub f2: f64,
    pub zeta: f64,
}

impl Default for Params {
    /// The reference plant of the TWR tests: 10 modes, 1.5–30 Hz, ζ = 3 %.
    fn default() -> Self {
        Params { seed: 7, n_modes: 10, f1: 1.5, f2: 30.0, zeta: 0.03 }
    }
}

/// splitmix64 (Steele, Lea & Flood 2014): the whole generator is these few lines, so any language can
/// reproduce the modal data bit for bit.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in (0, 1): the top 53 bits, centred in their cell (never 0, so ln is finite).
    fn uniform(&mut self) -> f64 {
        ((self.next() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
    }
    /// Standard normal by Box–Muller from two consecutive uniforms (cosine branch only).
    fn normal(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
    }
}

/// Modal data of the plant: `(modes, b[r][j], c[i][r])`. Frequencies `f_r = f1·(f2/f1)^(r/(n−1))`
/// (`f1` for one mode); then, from one splitmix64 stream seeded with `seed`, all `b` row by row
/// (mode-major) and then all `c` row by row (output-major), each a Box–Muller normal.
pub fn modal_data(p: &Params) -> (Vec<Mode>, Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let n = p.n_modes;
    let modes = (0..n)
        .map(|r| {
            let t = if n > 1 { r as f64 / (n - 1) as f64 } else { 0.0 };
            Mode { f_hz: p.f1 * (p.f2 / p.f1).powf(t), zeta: p.zeta }
        })
        .collect();
    let mut g = SplitMix(p.seed);
    let b = (0..n).map(|_| (0..N_IN).map(|_| g.normal()).collect()).collect();
    let c = (0..N_OUT).map(|_| (0..n).map(|_| g.normal()).collect()).collect();
    (modes, b, c)
}

/// The plant sampled at the communication step `h`.
#[derive(Debug, Clone)]
pub struct Plant {
    pub params: Params,
    pub modal: ModalPlant,
}

impl Plant {
    pub fn new(params: Params, h: f64) -> Result<Self, String> {
        if !(params.n_modes >= 1 && params.n_modes <= MAX_MODES as usize) {
            return Err(format!("rr_linplant: n_modes = {} must be within 1…{MAX_MODES}", params.n_modes));
        }
        if !(params.f1 > 0.0 && params.f2 >= params.f1 && params.f2.is_finite()) {
            return Err(format!("rr_linplant: need 0 < f1 ≤ f2, got f1 = {}, f2 = {}", params.f1, params.f2));
        }
        if !(h > 0.0 && params.f2 < 0.5 / h) {
            return Err(format!(
                "rr_linplant: f2 = {} Hz must lie below the Nyquist frequency {} Hz of the step {h} s",
                params.f2,
                0.5 / h
            ));
        }
        let (modes, b, c) = modal_data(&params);
        Ok(Plant { params, modal: ModalPlant::new(h, modes, b, c)? })
    }

    /// Exact frequency response at `f` Hz, row-major 12 × 6, from the drive held over a step to the
    /// output at the end of that step: `H(f) = z·C(zI − A_d)⁻¹B_d + D`, `z = e^{i2πfh}`, per mode
    /// `A_d = e^{Ah}`, `B_d = A⁻¹(A_d − I)·[0, 1]ᵀ·b_r`, `C = c_ir·[−ω_r², −2ζω_r]`, `D = Σ_r c_ir b_rj`.
    pub fn frf(&self, f: f64) -> Vec<C64> {
        self.modal.frf_end(f)
    }

    /// What the FMU outputs for drives `u[j][k]` played one per step from rest: `y[i][k]` = output
    /// after step k (at `t0 + (k+1)·h`).
    pub fn simulate(&self, u: &[Vec<f64>]) -> Vec<Vec<f64>> {
        self.modal.simulate_end(u)
    }
}

/// The FMU's model (exported as `rr_linplant` by fmus/testkit/linplant/fmu).
pub struct LinPlant {
    params: Params,
    /// Built at the first step (the step size fixes the discretisation); the FMU is fixed-step.
    plant: Option<(f64, Plant, PlantState)>,
    /// Modal state restored from an FMU state before the plant exists (applied when it is built).
    pending: Option<(f64, Vec<f64>)>,
}

fn params_of(io: &Io) -> Result<Params, ModelError> {
    let (seed, n) = (io.integer(vr::SEED), io.integer(vr::N_MODES));
    if !(0..=SEED_MAX).contains(&seed) || !(1..=MAX_MODES).contains(&n) {
        return Err(ModelError(format!(
            "rr_linplant: seed = {seed} must be ≥ 0 and n_modes = {n} within 1…{MAX_MODES}"
        )));
    }
    Ok(Params {
        seed: seed as u64,
        n_modes: n as usize,
        f1: io.real(vr::F1),
        f2: io.real(vr::F2),
        zeta: io.real(vr::ZETA),
    })
}

impl Model for LinPlant {
    const INFO: ModelInfo = ModelInfo {
        identifier: "rr_linplant",
        name: "rr_linplant",
        description:
            "RailRig test FMU: linear MIMO modal plant, 6 displacement drives to 12 accelerations, exact ZOH steps",
        author: "RailRig",
        version: env!("CARGO_PKG_VERSION"),
        variable_step: false,
        input_derivative_order: 0,
        max_output_derivative_order: 0,
        needs_resources: false,
        default_experiment: Some(DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            tolerance: None,
            step_size: Some(0.005),
        }),
        log_categories: &[],
    };

    fn variables(_res: &Resources) -> Result<Vec<Var>, ModelError> {
        let d = Params::default();
        let mut v = vec![Var::time(vr::TIME)];
        for j in 0..N_IN {
            v.push(
                Var::real(&format!("u{}", j + 1), vr::U1 + j as u32)
                    .input(0.0)
                    .unit("m")
                    .describe("Drive displacement, held over the step"),
            );
        }
        for i in 0..N_OUT {
            v.push(
                Var::real(&format!("y{}", i + 1), vr::Y1 + i as u32)
                    .output()
                    .unit("m/s2")
                    .describe("Acceleration at the end of the last step (0 at the start: at rest)")
                    .no_feedthrough(),
            );
        }
        v.push(Var::real("f1", vr::F1).parameter(d.f1).unit("Hz").min(0.0).max(1e4).describe("Lowest modal frequency"));
        v.push(
            Var::real("f2", vr::F2)
                .parameter(d.f2)
                .unit("Hz")
                .min(0.0)
                .max(1e4)
                .describe("Highest modal frequency (below Nyquist of the step)"),
        );
        v.push(
            Var::real("zeta", vr::ZETA)
                .parameter(d.zeta)
                .min(0.0)
                .max(1.0)
                .describe("Modal damping ratio of every mode"),
        );
        v.push(
            Var::integer("seed", vr::SEED)
                .parameter(d.seed as i32)
                .min(0.0)
                .max(SEED_MAX as f64)
                .describe("Seed of the splitmix64 stream of b and c (docs/ports.md)"),
        );
        v.push(
            Var::integer("n_modes", vr::N_MODES)
                .parameter(d.n_modes as i32)
                .min(1.0)
                .max(MAX_MODES as f64)
                .describe("Number of modes, log-spaced over f1..f2"),
        );
        Ok(v)
    }

    fn new(_res: &Resources, io: &Io) -> Result<Self, ModelError> {
        Ok(LinPlant { params: params_of(io).unwrap_or_default(), plant: None, pending: None })
    }

    fn initialize(&mut self, io: &mut Io, _log: &mut dyn Log) -> Result<(), ModelError> {
        self.params = params_of(io)?;
        // Check what can be checked before the step size is known.
        Plant::new(self.params, 0.25 / self.params.f2.max(f64::MIN_POSITIVE)).map_err(ModelError)?;
        for i in 0..N_OUT {
            io.set_real(vr::Y1 + i as u32, 0.0);
        }
        self.plant = None;
        Ok(())
    }

    fn step(&mut self, io: &mut Io, h: f64, _log: &mut dyn Log) -> Result<StepOutcome, ModelError> {
        if self.plant.as_ref().is_none_or(|(h0, _, _)| *h0 != h) {
            let p = Plant::new(self.params, h).map_err(ModelError)?;
            let mut st = PlantState::new(&p.modal);
            if let Some((hp, x)) = self.pending.take() {
                if hp != h || !st.set_from(&x) {
                    return Err(ModelError(format!(
                        "rr_linplant: restored state was for step {hp} s, this step is {h} s"
                    )));
                }
            }
            self.plant = Some((h, p, st));
        }
        let (_, p, st) = self.plant.as_mut().unwrap();
        let u: Vec<f64> = (0..N_IN).map(|j| io.real(vr::U1 + j as u32)).collect();
        let mut y = [0.0; N_OUT];
        st.step_end(&p.modal, &u, &mut y);
        for (i, v) in y.iter().enumerate() {
            io.set_real(vr::Y1 + i as u32, *v);
        }
        Ok(StepOutcome::Done)
    }

    /// `h` (0 before the first step) and the modal state `[q, q̇]` per mode.
    fn save(&self, out: &mut Vec<u8>) {
        let (h, x) = match (&self.plant, &self.pending) {
            (Some((h, _, st)), _) => (*h, st.to_vec()),
            (None, Some((h, x))) => (*h, x.clone()),
            (None, None) => (0.0, Vec::new()),
        };
        out.extend_from_slice(&h.to_le_bytes());
        for v in x {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }

    fn load(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        if bytes.len() < 8 || bytes.len() % 8 != 0 {
            return Err(ModelError(format!(
                "rr_linplant: model state of {} bytes is not h + modal state",
                bytes.len()
            )));
        }
        let v: Vec<f64> = bytes.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect();
        let (h, x) = (v[0], v[1..].to_vec());
        if h == 0.0 {
            if !x.is_empty() {
                return Err(ModelError("rr_linplant: state before the first step carries modal data".into()));
            }
            self.plant = None;
            self.pending = None;
            return Ok(());
        }
        if x.len() != 2 * self.params.n_modes {
            return Err(ModelError(format!(
                "rr_linplant: state holds {} modal values, n_modes = {} needs {}",
                x.len(),
                self.params.n_modes,
                2 * self.params.n_modes
            )));
        }
        self.plant = None;
        self.pending = Some((h, x));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generator_is_splitmix64() {
        // Reference values of splitmix64 seeded with 0 (Vigna's C reference).
        let mut g = SplitMix(0);
        assert_eq!(g.next(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(g.next(), 0x6E78_9E6A_A1B9_65F4);
    }

    /// The end-of-step FRF against a long sine run through the stepping code, at a resonance.
    #[test]
    fn frf_matches_a_steady_sine_response() {
        let h = 0.005;
        let p = Plant::new(Params::default(), h).unwrap();
        let f = p.modal.modes[0].f_hz;
        let n = 40_000; // 200 s: e^{-ζωt} ≈ 4e-25 of the transient left
        let u: Vec<Vec<f64>> = (0..N_IN)
            .map(|j| {
                (0..n)
                    .map(|k| if j == 2 { (2.0 * std::f64::consts::PI * f * k as f64 * h).cos() } else { 0.0 })
                    .collect()
            })
            .collect();
        let y = p.simulate(&u);
        let hk = p.frf(f);
        for i in 0..N_OUT {
            // After the transient: y_k = Re(H·e^{iωt_k}).
            let k = n - 37;
            let want = (hk[i * N_IN + 2] * C64::from_polar(1.0, 2.0 * std::f64::consts::PI * f * k as f64 * h)).re;
            assert!(
                (y[i][k] - want).abs() < 1e-9 * hk[i * N_IN + 2].norm().max(1.0),
                "output {i}: {} vs {want}",
                y[i][k]
            );
        }
    }
}
