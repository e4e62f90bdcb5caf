//! S-N curves (in stress *ranges*), Miner damage, equivalent range, Goodman mean-stress
//! correction and pseudo-damage.
//!
//! A curve is piecewise log-linear: knees (S_k, N_k) with descending S, slope m_k below knee k,
//! slope m_0 above the first knee, optionally no damage below a cut-off range. Units are the
//! caller's (MPa for the codes' detail categories); N is in cycles.
//!
//! * EN 1993-1-9 detail category ΔσC (normal stress): m = 3 down to N_D = 5·10⁶
//!   (ΔσD = (2/5)^(1/3)·ΔσC), m = 5 down to the cut-off at N_L = 10⁸ (ΔσL = (5/100)^(1/5)·ΔσD),
//!   no damage below ΔσL. Categories 56 / 71 / 90 give ΔσL = 22.7 / 28.7 / 36.4 MPa.
//! * IIW (Hobbacher 2016) FAT class: m = 3 to the knee at 10⁷, m = 22 beyond, no cut-off.
//! * User curves: Basquin (one slope), bi-/tri-linear with or without a cut-off.
//! * Miner rules act below the first knee: as the curve says, elementary (slope m_0 continues,
//!   no cut-off), original (nothing below the knee), Haibach (slope 2·m_0 − 1, no cut-off).
use crate::rainflow::{Cycle, CycleSink};

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SnCurve {
    /// (range, cycles) at each knee, descending range; at least one (the reference point).
    pub knees: Vec<(f64, f64)>,
    /// `slopes[0]` above and down to the first knee's successor; `slopes[k]` below knee k.
    /// `slopes.len() == knees.len()`: slope k applies between knee k and knee k+1 (the last one
    /// down to the cut-off or zero); the slope above knee 0 is `slopes[0]`.
    pub slopes: Vec<f64>,
    /// Ranges below this do no damage.
    pub cutoff: Option<f64>,
}

/// How damage below the first knee is treated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MinerRule {
    Curve,
    Elementary,
    Original,
    Haibach,
}

impl std::str::FromStr for MinerRule {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "curve" => Ok(MinerRule::Curve),
            "elementary" => Ok(MinerRule::Elementary),
            "original" => Ok(MinerRule::Original),
            "haibach" => Ok(MinerRule::Haibach),
            _ => Err(format!("Miner rule '{s}': expected curve, elementary, original or haibach")),
        }
    }
}

impl SnCurve {
    /// Single slope through (s_ref, n_ref), no cut-off: N = n_ref·(s_ref/S)^m.
    pub fn basquin(s_ref: f64, n_ref: f64, m: f64) -> Self {
        SnCurve { knees: vec![(s_ref, n_ref)], slopes: vec![m], cutoff: None }
    }

    /// General multi-slope curve: reference (s_ref, n_ref) on the first segment of slope
    /// `slopes[0]`; the slope changes to `slopes[k]` at `knee_n[k-1]` cycles; optional cut-off at
    /// `cutoff_n` cycles (must be beyond the last knee).
    pub fn multi(
        s_ref: f64,
        n_ref: f64,
        slopes: &[f64],
        knee_n: &[f64],
        cutoff_n: Option<f64>,
    ) -> Result<Self, String> {
        if !(s_ref > 0.0 && n_ref > 0.0 && s_ref.is_finite() && n_ref.is_finite()) {
            return Err(format!("reference point ({s_ref}, {n_ref}) must be positive"));
        }
        if slopes.len() != knee_n.len() + 1 {
            return Err(format!("{} slopes need {} knees, got {}", slopes.len(), slopes.len() - 1, knee_n.len()));
        }
        if slopes.iter().any(|m| !(m.is_finite() && *m > 0.0)) {
            return Err("slopes must be positive".into());
        }
        let mut knees = vec![(s_ref, n_ref)];
        let mut last = n_ref;
        for (k, &n) in knee_n.iter().enumerate() {
            if !(n > last && n.is_finite()) {
                return Err(format!("knee at {n} cycles must lie beyond {last}"));
            }
            let (s0, n0) = *knees.last().unwrap();
            knees.push((s0 * (n0 / n).powf(1.0 / slopes[k]), n));
            last = n;
        }
        let mut c = SnCurve { knees, slopes: slopes.to_vec(), cutoff: None };
        if let Some(nl) = cutoff_n {
            if !(nl >= last && nl.is_finite()) {
                return Err(format!("cut-off at {nl} cycles must lie beyond the last knee ({last})"));
            }
            c.cutoff = Some(c.range_at(nl));
        }
        Ok(c)
    }

    /// EN 1993-1-9 normal-stress curve of detail category `dsc` (ΔσC at 2·10⁶), with cut-off.
    pub fn en1993(dsc: f64) -> Self {
        SnCurve::multi(dsc, 2e6, &[3.0, 5.0], &[5e6], Some(1e8)).expect("valid EN 1993-1-9 parameters")
    }

    /// EN 1993-1-9 shape without the cut-off (slope 5 continues), the conservative reading.
    pub fn en1993_no_cutoff(dsc: f64) -> Self {
        SnCurve::multi(dsc, 2e6, &[3.0, 5.0], &[5e6], None).expect("valid parameters")
    }

    /// IIW FAT class (range at 2·10⁶): m = 3 to 10⁷ cycles, m = 22 beyond, no cut-off.
    pub fn iiw(fat: f64) -> Self {
        SnCurve::multi(fat, 2e6, &[3.0, 22.0], &[1e7], None).expect("valid IIW parameters")
    }

    /// Range at the first knee below the reference (CAFL), if the curve has one.
    pub fn knee(&self) -> Option<(f64, f64)> {
        self.knees.get(1).copied()
    }

    /// Cycles to failure at range `s`; ∞ at or below a zero range and below the cut-off.
    pub fn cycles(&self, s: f64) -> f64 {
        if !(s > 0.0) || self.cutoff.is_some_and(|c| s < c) {
            return f64::INFINITY;
        }
        // Segment: the last knee whose range is ≥ s (or the first one, above the curve's top).
        let mut k = 0;
        while k + 1 < self.knees.len() && self.knees[k + 1].0 >= s {
            k += 1;
        }
        let (sk, nk) = self.knees[k];
        let m = if s > sk { self.slopes[0] } else { self.slopes[k] };
        let (sk, nk) = if s > sk { self.knees[0] } else { (sk, nk) };
        nk * (sk / s).powf(m)
    }

    /// Range at `n` cycles on the sloped segments (the cut-off is ignored).
    pub fn range_at(&self, n: f64) -> f64 {
        let mut k = 0;
        while k + 1 < self.knees.len() && self.knees[k + 1].1 <= n {
            k += 1;
        }
        let (sk, nk) = self.knees[k];
        let m = if n < nk { self.slopes[0] } else { self.slopes[k] };
        let (sk, nk) = if n < nk { self.knees[0] } else { (sk, nk) };
        sk * (nk / n).powf(1.0 / m)
    }

    /// The curve with damage below the first knee treated by `rule`.
    pub fn with_rule(&self, rule: MinerRule) -> SnCurve {
        let (s0, n0) = self.knees[0];
        let m0 = self.slopes[0];
        match (rule, self.knee()) {
            (MinerRule::Curve, _) => self.clone(),
            (MinerRule::Elementary, _) => SnCurve::basquin(s0, n0, m0),
            (MinerRule::Original, Some((sd, _))) => {
                SnCurve { knees: vec![(s0, n0)], slopes: vec![m0], cutoff: Some(sd) }
            }
            (MinerRule::Haibach, Some((sd, nd))) => {
                SnCurve { knees: vec![(s0, n0), (sd, nd)], slopes: vec![m0, 2.0 * m0 - 1.0], cutoff: None }
            }
            // Without a knee there is nothing below it to treat.
            (_, None) => self.clone(),
        }
    }
}

/// Goodman mean-stress correction: a cycle of range S and mean σm > 0 counts as
/// S / (1 − σm/σu); compressive means count as they are unless `compressive` is set.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Goodman {
    /// Ultimate tensile strength, same unit as the ranges.
    pub su: f64,
    #[serde(default)]
    pub compressive: bool,
}

impl Goodman {
    /// Equivalent zero-mean range; ∞ when the mean reaches σu.
    pub fn range(&self, range: f64, mean: f64) -> f64 {
        if mean <= 0.0 && !self.compressive {
            return range;
        }
        let f = 1.0 - mean / self.su;
        if f <= 0.0 {
            f64::INFINITY
        } else {
            range / f
        }
    }
}

/// Miner damage accumulator (a `CycleSink`): D = Σ n_i / N(S_i), Neumaier-compensated so a
/// 10⁹-cycle stream loses no digits.
#[derive(Debug, Clone)]
pub struct Damage {
    pub curve: SnCurve,
    pub goodman: Option<Goodman>,
    sum: f64,
    comp: f64,
    /// Σ count of cycles seen.
    pub cycles: f64,
}

impl Damage {
    pub fn new(curve: SnCurve, goodman: Option<Goodman>) -> Self {
        Damage { curve, goodman, sum: 0.0, comp: 0.0, cycles: 0.0 }
    }

    /// Damage of one cycle.
    pub fn of(&self, c: &Cycle) -> f64 {
        let s = match self.goodman {
            Some(g) => g.range(c.range, c.mean),
            None => c.range,
        };
        c.count / self.curve.cycles(s)
    }

    pub fn add(&mut self, d: f64) {
        let t = self.sum + d;
        if self.sum.abs() >= d.abs() {
            self.comp += (self.sum - t) + d;
        } else {
            self.comp += (d - t) + self.sum;
        }
        self.sum = t;
    }

    pub fn total(&self) -> f64 {
        self.sum + self.comp
    }
}

impl CycleSink for Damage {
    #[inline]
    fn cycle(&mut self, c: Cycle) {
        let d = self.of(&c);
        self.cycles += c.count;
        self.add(d);
    }
}

/// Miner damage of a set of cycles (correctly rounded sum).
pub fn damage(cycles: &[Cycle], curve: &SnCurve, goodman: Option<Goodman>) -> f64 {
    let d = Damage::new(curve.clone(), goodman);
    crate::rainflow::fsum(cycles.iter().map(|c| d.of(c)))
}

/// Constant-amplitude range that does damage `d` in `n_ref` cycles on `curve` (sloped segments;
/// for a single slope m this is (Σ n·S^m / n_ref)^(1/m)).
pub fn equivalent_range(d: f64, curve: &SnCurve, n_ref: f64) -> f64 {
    if d <= 0.0 {
        return 0.0;
    }
    curve.range_at(n_ref / d)
}

/// Pseudo-damage Σ n·S^m (Basquin with unit reference) for acceleration and force channels;
/// meaningful only as a ratio between two signals.
pub fn pseudo_damage(cycles: &[Cycle], m: f64) -> f64 {
    crate::rainflow::sum_n_s_m(cycles, m)
}

impl SnCurve {
    /// Parses a curve spec (the CLI's `--sn` and case files):
    /// `en1993:ΔσC` (EN 1993-1-9 with cut-off), `en1993-nocutoff:ΔσC`, `iiw:FAT`,
    /// `basquin:S_REF,N_REF,M`, or `curve:S_REF,N_REF,M1[/M2..],[N_KNEE1[/N_KNEE2..]],[N_CUTOFF]`
    /// (e.g. `curve:71,2e6,3/5,5e6,1e8` is EN 1993-1-9 category 71).
    pub fn parse(spec: &str) -> Result<SnCurve, String> {
        let (kind, args) =
            spec.split_once(':').ok_or_else(|| format!("S-N spec '{spec}': expected KIND:PARAMS (e.g. en1993:71)"))?;
        let num = |s: &str| -> Result<f64, String> {
            let v: f64 = s.trim().parse().map_err(|_| format!("S-N spec '{spec}': '{s}' is not a number"))?;
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(format!("S-N spec '{spec}': {v} must be positive"))
            }
        };
        let list = |s: &str| -> Result<Vec<f64>, String> {
            if s.trim().is_empty() {
                Ok(vec![])
            } else {
                s.split('/').map(num).collect()
            }
        };
        let parts: Vec<&str> = args.split(',').collect();
        match (kind.trim(), parts.as_slice()) {
            ("en1993", [c]) => Ok(SnCurve::en1993(num(c)?)),
            ("en1993-nocutoff", [c]) => Ok(SnCurve::en1993_no_cutoff(num(c)?)),
            ("iiw", [c]) => Ok(SnCurve::iiw(num(c)?)),
            ("basquin", [s, n, m]) => Ok(SnCurve::basquin(num(s)?, num(n)?, num(m)?)),
            ("curve", [s, n, m, rest @ ..]) if rest.len() <= 2 => {
                let knees = list(rest.first().copied().unwrap_or(""))?;
                let cut = match rest.get(1) {
                    Some(c) if !c.trim().is_empty() => Some(num(c)?),
                    _ => None,
                };
                SnCurve::multi(num(s)?, num(n)?, &list(m)?, &knees, cut).map_err(|e| format!("S-N spec '{spec}': {e}"))
            }
            _ => Err(format!(
                "S-N spec '{spec}': expected en1993:DSC, en1993-nocutoff:DSC, iiw:FAT, basquin:S,N,M or curve:S,N,M1/M2,NK1,NCUT"
            )),
        }
    }
}
