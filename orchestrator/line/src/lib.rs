//! `line`: reproducible synthetic revenue-service line data of a loaded C70E — the record the rig replicates.
//!
//! A vehicle on track, not actuators on dummy bolsters: the car body from a modal file (perturbed against
//! the rig's by default), two three-piece bogies with spring nests, friction wedges, centre plate and side
//! bearings, wheel–rail contact, on track irregularity synthesised from documented spectra, with isolated
//! events, curves with cant deficiency, a sectioned speed profile and coupler forces from train dynamics.
//! Output: the rig's measuring points at the output rate, streamed block by block (bounded memory for any
//! record length). Contract: docs/line.md. SI units; stresses in MPa.
pub mod body;
pub mod coupler;
pub mod params;
pub mod rng;
pub mod route;
pub mod spectra;
pub mod track;
pub mod vehicle;

use serde::{Deserialize, Serialize};
use signals::ChannelInfo;

pub use body::Perturbation;
pub use coupler::CouplerSettings;
pub use params::BogieParams;
pub use route::RouteSettings;
pub use track::TrackSettings;
pub use vehicle::VehicleSettings;

/// The `[line]` table of a case file (docs/case.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LineSettings {
    /// Output sample interval [s].
    pub dt: f64,
    /// Integrator sub-steps per output interval.
    pub substeps: usize,
    pub seed: u64,
    pub track: TrackSettings,
    pub route: RouteSettings,
    pub coupler: CouplerSettings,
    pub vehicle: VehicleSettings,
}

impl Default for LineSettings {
    fn default() -> Self {
        LineSettings {
            dt: 0.002,
            substeps: 5,
            seed: 1,
            track: TrackSettings::default(),
            route: RouteSettings::default(),
            coupler: CouplerSettings::default(),
            vehicle: VehicleSettings::default(),
        }
    }
}

impl LineSettings {
    /// From a `[line]` TOML table (unknown keys are errors that name them).
    pub fn from_toml(table: toml::Value) -> Result<LineSettings, String> {
        table.try_into().map_err(|e: toml::de::Error| format!("[line]: {}", e.message()))
    }

    fn check(&self) -> Result<(), String> {
        if !(self.dt.is_finite() && self.dt > 0.0 && self.dt <= 0.01) {
            return Err(format!("[line] dt = {} must lie in (0, 0.01] s", self.dt));
        }
        let h = self.dt / self.substeps.max(1) as f64;
        if self.substeps == 0 || h > 5e-4 {
            return Err(format!(
                "[line] dt / substeps = {h} s: the sub-step must be <= 0.5 ms (wheel–rail contact stability)"
            ));
        }
        self.route.check()?;
        self.coupler.check()?;
        Ok(())
    }
}

/// Output channels besides the vehicle's: coupler force, speed, distance.
const TAIL: [(&str, &str); 3] = [("FC", "N"), ("speed", "m/s"), ("distance", "m")];

/// Start of the car centre on the track grid [m]: the rear axle must sit on the grid.
const X0: f64 = 10.0;

/// The streaming generator: `next_block` yields consecutive samples of every channel.
pub struct Generator {
    s: LineSettings,
    vehicle: vehicle::Vehicle,
    track: track::Track,
    speed: route::Speed,
    curves: route::Curves,
    coupler: coupler::Coupler,
    channels: Vec<ChannelInfo>,
    samples: u64,
    a_y: f64,
    row: Vec<f64>,
    row_fc: f64,
    max_a_y: f64,
}

impl Generator {
    pub fn new(s: &LineSettings) -> Result<Generator, String> {
        s.check()?;
        let vehicle = vehicle::Vehicle::new(&s.vehicle)?;
        Self::with_vehicle(s, vehicle)
    }

    /// With a vehicle built elsewhere (tests that share one modal file).
    pub fn with_vehicle(s: &LineSettings, vehicle: vehicle::Vehicle) -> Result<Generator, String> {
        s.check()?;
        let track = track::Track::new(&s.track, s.seed)?;
        let mut channels: Vec<ChannelInfo> =
            vehicle.output_channels().into_iter().map(|(n, u)| ChannelInfo::new(n, u)).collect();
        channels.extend(TAIL.iter().map(|(n, u)| ChannelInfo::new(*n, *u)));
        Ok(Generator {
            speed: route::Speed::new(&s.route, s.seed, 0.0),
            curves: route::Curves::new(&s.route, s.seed),
            coupler: coupler::Coupler::new(&s.coupler, s.seed),
            s: s.clone(),
            vehicle,
            track,
            channels,
            samples: 0,
            a_y: 0.0,
            row: Vec::new(),
            row_fc: 0.0,
            max_a_y: 0.0,
        })
    }

    pub fn channels(&self) -> &[ChannelInfo] {
        &self.channels
    }

    pub fn dt(&self) -> f64 {
        self.s.dt
    }

    pub fn vehicle(&self) -> &vehicle::Vehicle {
        &self.vehicle
    }

    /// Appends the next `n` samples of every channel to `out` (one Vec per channel).
    pub fn next_block(&mut self, n: usize, out: &mut [Vec<f64>]) -> Result<(), String> {
        let dt = self.s.dt;
        let m = self.s.substeps;
        let h = dt / m as f64;
        let (lo, hi) = self.vehicle.axle_extent();
        for _ in 0..n {
            if self.samples > 0 {
                let (v0, x0) = (self.speed.v, self.speed.x);
                let acc = self.speed.step(dt);
                self.track.cover(X0 + x0 + lo - 2.0, X0 + self.speed.x + hi + 2.0);
                let (kappa, cant) = self.curves.at(x0);
                self.a_y = self.curves.lateral_acceleration(kappa, cant, v0);
                self.max_a_y = self.max_a_y.max(self.a_y.abs());
                let t = (self.samples - 1) as f64 * dt;
                let ramp = (t / 10.0).min(1.0);
                let fc = self.coupler.at(t, x0, v0) * ramp * ramp * (3.0 - 2.0 * ramp);
                self.row_fc = fc;
                for i in 0..m {
                    let tau = i as f64 * h;
                    self.vehicle.substep(
                        h,
                        X0 + x0 + v0 * tau + 0.5 * acc * tau * tau,
                        v0 + acc * tau,
                        &self.track,
                        self.a_y,
                        fc,
                    );
                }
            } else {
                self.track.cover(X0 + lo - 2.0, X0 + hi + 2.0);
            }
            self.row.clear();
            self.vehicle.outputs(dt, self.a_y, &mut self.row);
            self.row.push(self.row_fc);
            self.row.push(self.speed.v);
            self.row.push(self.speed.x);
            for (o, v) in out.iter_mut().zip(&self.row) {
                o.push(*v);
            }
            self.samples += 1;
        }
        if !self.vehicle.is_finite() {
            return Err(format!("the vehicle model diverged before t = {:.3} s", self.samples as f64 * dt));
        }
        Ok(())
    }

    pub fn summary_counts(&self) -> Counts {
        Counts {
            joints: self.track.counts.joints,
            switches: self.track.counts.switches,
            coupler_events: self.coupler.events,
            max_lateral_acceleration: self.max_a_y,
        }
    }
}

/// What the generated route held.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Counts {
    pub joints: u64,
    pub switches: u64,
    pub coupler_events: u64,
    /// Largest unbalanced lateral acceleration in a curve [m/s²].
    pub max_lateral_acceleration: f64,
}

/// Per-channel statistics of a generated record.
#[derive(Clone, Debug, Serialize)]
pub struct ChannelStats {
    pub name: String,
    pub unit: String,
    pub rms: f64,
    pub mean: f64,
    pub min: f64,
    pub max: f64,
}

/// Result of `generate`.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub samples: u64,
    pub dt: f64,
    pub duration_s: f64,
    pub distance_m: f64,
    pub mean_speed_kmh: f64,
    pub seed: u64,
    pub counts: Counts,
    pub channels: Vec<ChannelStats>,
}

/// Generates `samples` samples in blocks, handing each block to `sink` (channels in `Generator::channels`
/// order) and the number of samples done to `progress`.
pub fn generate(
    s: &LineSettings,
    samples: u64,
    sink: &mut dyn FnMut(&[ChannelInfo], &[&[f64]]) -> Result<(), String>,
    progress: &mut dyn FnMut(u64),
) -> Result<Summary, String> {
    let mut g = Generator::new(s)?;
    run(&mut g, samples, sink, progress)
}

/// `generate` on an existing generator.
pub fn run(
    g: &mut Generator,
    samples: u64,
    sink: &mut dyn FnMut(&[ChannelInfo], &[&[f64]]) -> Result<(), String>,
    progress: &mut dyn FnMut(u64),
) -> Result<Summary, String> {
    const BLOCK: usize = 4096;
    let nc = g.channels().len();
    let mut buf: Vec<Vec<f64>> = vec![Vec::with_capacity(BLOCK); nc];
    let (mut s1, mut s2, mut lo, mut hi) =
        (vec![0.0; nc], vec![0.0; nc], vec![f64::INFINITY; nc], vec![f64::NEG_INFINITY; nc]);
    let mut done = 0u64;
    while done < samples {
        let n = ((samples - done) as usize).min(BLOCK);
        buf.iter_mut().for_each(Vec::clear);
        g.next_block(n, &mut buf)?;
        for (c, b) in buf.iter().enumerate() {
            for &v in b {
                s1[c] += v;
                s2[c] += v * v;
                lo[c] = lo[c].min(v);
                hi[c] = hi[c].max(v);
            }
        }
        let refs: Vec<&[f64]> = buf.iter().map(Vec::as_slice).collect();
        sink(g.channels(), &refs)?;
        done += n as u64;
        progress(done);
    }
    let nn = samples.max(1) as f64;
    let channels = g
        .channels()
        .iter()
        .enumerate()
        .map(|(c, ch)| ChannelStats {
            name: ch.name.clone(),
            unit: ch.unit.clone(),
            rms: (s2[c] / nn).sqrt(),
            mean: s1[c] / nn,
            min: lo[c],
            max: hi[c],
        })
        .collect();
    let dur = samples.saturating_sub(1) as f64 * g.dt();
    let dist = g.speed.x;
    Ok(Summary {
        samples,
        dt: g.dt(),
        duration_s: dur,
        distance_m: dist,
        mean_speed_kmh: if dur > 0.0 { dist / dur * 3.6 } else { 0.0 },
        seed: g.s.seed,
        counts: g.summary_counts(),
        channels,
    })
}
