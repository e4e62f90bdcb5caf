//! Damage sums per channel and S-N curve (`railrig damage`): Miner damage on the curve with its
//! rule (and an optional Goodman correction), on the curve's first slope continued, and the
//! pseudo-damage Σ n·S^m.
use super::count;
use crate::error::FileError;
use crate::history::Opener;
use crate::rainflow::{Cycle, CycleSink, Residue};
use crate::sn::{equivalent_range, Damage, Goodman, MinerRule, SnCurve};

/// The damage sums of one channel on one S-N curve.
#[derive(Debug, Clone)]
pub struct CurveDamage {
    /// The curve's spec as given (before the Miner rule).
    pub spec: String,
    /// The curve with the Miner rule applied.
    pub curve: SnCurve,
    /// Miner damage on `curve` (with Goodman when given).
    pub damage: Damage,
    /// Miner damage with the first slope continued: no knee, no cut-off (with Goodman).
    pub single_slope: Damage,
    /// Σ count·range^m (no Goodman).
    pub pseudo: Damage,
}

impl CurveDamage {
    pub fn new(
        spec: impl Into<String>,
        curve: &SnCurve,
        rule: MinerRule,
        goodman: Option<Goodman>,
        pseudo_m: f64,
    ) -> Self {
        let curve = curve.with_rule(rule);
        CurveDamage {
            spec: spec.into(),
            damage: Damage::new(curve.clone(), goodman),
            single_slope: Damage::new(curve.with_rule(MinerRule::Elementary), goodman),
            pseudo: Damage::new(SnCurve::basquin(1.0, 1.0, pseudo_m), None),
            curve,
        }
    }

    /// The constant-amplitude range doing the same damage in `n_ref` cycles.
    pub fn equivalent_range(&self, n_ref: f64) -> f64 {
        equivalent_range(self.damage.total(), &self.curve, n_ref)
    }
}

impl CycleSink for CurveDamage {
    #[inline]
    fn cycle(&mut self, c: Cycle) {
        self.damage.cycle(c);
        self.single_slope.cycle(c);
        self.pseudo.cycle(c);
    }
}

/// Every curve of one channel.
struct Curves<'a>(&'a mut [CurveDamage]);

impl CycleSink for Curves<'_> {
    #[inline]
    fn cycle(&mut self, c: Cycle) {
        for d in self.0.iter_mut() {
            d.cycle(c);
        }
    }
}

/// How `damage` counts.
#[derive(Debug, Clone, Copy)]
pub struct DamageOptions {
    pub residue: Residue,
}

/// Result of `damage`: `curves[k]` are the sums of channel `sel[k]`, one per curve given.
#[derive(Debug, Clone)]
pub struct DamageResult {
    pub dt: f64,
    pub samples: u64,
    pub curves: Vec<Vec<CurveDamage>>,
}

/// Counts the channels `sel` of the record (gate 0) and sums the damage of channel `sel[k]` on
/// each of `curves[k]`, in one pass.
pub fn damage(
    open: &mut Opener,
    sel: &[usize],
    mut curves: Vec<Vec<CurveDamage>>,
    opts: &DamageOptions,
) -> Result<DamageResult, FileError> {
    assert_eq!(sel.len(), curves.len(), "curves for every selected channel");
    let mut src = open()?;
    let dt = src.dt();
    let mut sinks: Vec<Curves> = curves.iter_mut().map(|c| Curves(c)).collect();
    let samples = count(src.as_mut(), sel, 0.0, opts.residue, &mut sinks, |_, _| {})?;
    Ok(DamageResult { dt, samples, curves })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::history::{BlockSource, ChannelInfo, MemorySource, TimeHistory};
    use crate::rainflow::count;
    use crate::sn::{damage as miner, pseudo_damage};

    #[test]
    fn sums_per_channel_and_curve_equal_the_whole_cycle_lists() {
        let n = 200_000;
        let mut st = 3u64;
        let mut noise = move || {
            st = st.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (st >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let data: Vec<Vec<f64>> = [120.0, 40.0].iter().map(|a| (0..n).map(|_| a * noise() + 10.0).collect()).collect();
        let th =
            TimeHistory::new(0.002, vec![ChannelInfo::new("A", "MPa"), ChannelInfo::new("B", "MPa")], data).unwrap();
        let g = Some(Goodman { su: 400.0, compressive: false });
        let specs = ["en1993:71", "iiw:90"];
        let curves: Vec<Vec<CurveDamage>> = (0..2)
            .map(|_| {
                specs
                    .iter()
                    .map(|s| CurveDamage::new(*s, &SnCurve::parse(s).unwrap(), MinerRule::Haibach, g, 5.0))
                    .collect()
            })
            .collect();
        let mut open = || -> Result<Box<dyn BlockSource + '_>, FileError> { Ok(Box::new(MemorySource::new(&th))) };
        let res = damage(&mut open, &[1, 0], curves, &DamageOptions { residue: Residue::Repeat }).unwrap();
        assert_eq!(res.samples, n as u64);
        for (k, &c) in [1usize, 0].iter().enumerate() {
            let cyc = count(&th.data[c], 0.0, Residue::Repeat);
            for (d, spec) in res.curves[k].iter().zip(specs) {
                let curve = SnCurve::parse(spec).unwrap().with_rule(MinerRule::Haibach);
                let close =
                    |a: f64, b: f64| assert!((a - b).abs() <= 1e-12 * b.abs(), "channel {c} {spec}: {a} vs {b}");
                close(d.damage.total(), miner(&cyc, &curve, g));
                close(d.single_slope.total(), miner(&cyc, &curve.with_rule(MinerRule::Elementary), g));
                close(d.pseudo.total(), pseudo_damage(&cyc, 5.0));
                assert_eq!(d.damage.cycles, cyc.iter().map(|c| c.count).sum::<f64>());
                assert!(d.damage.total() > 0.0 && d.equivalent_range(2e6) > 0.0);
            }
        }
    }
}
