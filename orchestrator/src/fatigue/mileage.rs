//! Mileage, test time and life arithmetic of a fatigue test (docs/fatigue.md), free of files.
//!
//! A *block* is one line record (distance `km_per_pass` [km], damage `d_line[j]` per measuring
//! point j) and the rig response to its drive (damage `d_rig[j]` per pass, drive duration
//! `drive_s`), played `passes` times. A duty cycle mixes blocks (load states, lines) by their
//! share of the service kilometres w_i (Σ w_i = 1). Per measuring point j:
//!
//! * service damage per km: d_j = Σ_i w_i · d_line[i][j] / km_i
//! * test damage: D_j = Σ_i passes_i · d_rig[i][j]
//! * equivalent mileage: L_j = D_j / d_j; one block: passes · km · d_rig / d_line
//! * life: D_allow / d_j [km], the mileage at which the allowable Miner sum is reached in service
//!
//! Test time: passes · drive_s / speed + overhead, where `speed` is the playback-speed factor
//! (1 = real time, 0.5 = the drive played at half speed, twice as long).

/// One line record with the rig's response to its drive.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Block {
    pub(crate) name: String,
    /// Share of the service kilometres this block stands for (weights are normalised).
    pub(crate) share: f64,
    /// Distance of the line record [km].
    pub(crate) km_per_pass: f64,
    /// Damage of the uncompressed line record per measuring point.
    pub(crate) d_line: Vec<f64>,
    /// Damage of one rig pass per measuring point (residue closed by repetition).
    pub(crate) d_rig: Vec<f64>,
    /// Duration of one pass of the drive as recorded [s].
    pub(crate) drive_s: f64,
    /// Passes of this block in the test.
    pub(crate) passes: f64,
}

/// Passes of a block that stands for `share` of `target_km`: whole passes, rounded up.
pub(crate) fn passes_for(target_km: f64, share: f64, km_per_pass: f64) -> f64 {
    (target_km * share / km_per_pass).ceil()
}

/// Playback time of one pass [s]: drive duration over the playback-speed factor.
pub(crate) fn pass_time_s(drive_s: f64, speed: f64) -> f64 {
    drive_s / speed
}

/// What a test that reached (`passes`, `test_time_h`, `total_km`) implies per pass:
/// (km per pass, minutes per pass). The paper's 734 passes, 499.1 h, 3.142 million km give
/// 4281 km and 40.8 min.
#[cfg(test)]
pub(crate) fn per_pass(passes: f64, test_time_h: f64, total_km: f64) -> (f64, f64) {
    (total_km / passes, test_time_h * 60.0 / passes)
}

/// The figures of a duty cycle per measuring point.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub(crate) struct PointResult {
    /// Service damage per km.
    pub(crate) service_damage_per_km: f64,
    /// Miner sum accumulated in the test.
    pub(crate) test_damage: f64,
    /// Equivalent service mileage of the test [km].
    pub(crate) equivalent_km: f64,
    /// equivalent_km / nominal km (1 = the rig reproduced the line's damage).
    pub(crate) mileage_ratio: f64,
    /// Service life to the allowable Miner sum [km] (∞ without damage).
    pub(crate) life_km: f64,
    /// test_damage / allowable.
    pub(crate) utilisation: f64,
    /// Scale of every block's passes that would reach the target mileage on this point.
    pub(crate) passes_factor_for_target: f64,
}

/// Figures of the whole test.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub(crate) struct DutyResult {
    /// Σ passes · km per pass [km].
    pub(crate) nominal_km: f64,
    /// Σ passes.
    pub(crate) passes: f64,
    /// Σ passes · pass time + overhead [h].
    pub(crate) test_time_h: f64,
    pub(crate) points: Vec<PointResult>,
    /// Index of the point with the least equivalent mileage (None without points).
    pub(crate) min_point: Option<usize>,
}

/// Evaluates a duty cycle; `allowable[j]` is point j's allowable Miner sum.
pub(crate) fn evaluate(
    blocks: &[Block],
    allowable: &[f64],
    target_km: f64,
    speed: f64,
    overhead_h: f64,
) -> Result<DutyResult, String> {
    if blocks.is_empty() {
        return Err("a duty cycle needs at least one block".into());
    }
    if !(speed > 0.0 && speed.is_finite()) {
        return Err(format!("playback speed {speed} must be positive"));
    }
    let np = allowable.len();
    let wsum: f64 = blocks.iter().map(|b| b.share).sum();
    for b in blocks {
        if !(b.share > 0.0 && b.share.is_finite()) {
            return Err(format!("block {}: share {} must be positive", b.name, b.share));
        }
        if !(b.km_per_pass > 0.0 && b.km_per_pass.is_finite()) {
            return Err(format!("block {}: distance per pass {} km must be positive", b.name, b.km_per_pass));
        }
        if !(b.passes >= 0.0 && b.passes.is_finite()) {
            return Err(format!("block {}: passes {} must be ≥ 0", b.name, b.passes));
        }
        if b.d_line.len() != np || b.d_rig.len() != np {
            return Err(format!(
                "block {}: {} / {} damages for {np} measuring points",
                b.name,
                b.d_line.len(),
                b.d_rig.len()
            ));
        }
    }
    let nominal_km: f64 = blocks.iter().map(|b| b.passes * b.km_per_pass).sum();
    let passes: f64 = blocks.iter().map(|b| b.passes).sum();
    let test_time_h =
        blocks.iter().map(|b| b.passes * pass_time_s(b.drive_s, speed)).sum::<f64>() / 3600.0 + overhead_h;
    let points: Vec<PointResult> = (0..np)
        .map(|j| {
            let rate: f64 = blocks.iter().map(|b| b.share / wsum * b.d_line[j] / b.km_per_pass).sum();
            let test_damage: f64 = blocks.iter().map(|b| b.passes * b.d_rig[j]).sum();
            let equivalent_km = test_damage / rate;
            PointResult {
                service_damage_per_km: rate,
                test_damage,
                equivalent_km,
                mileage_ratio: equivalent_km / nominal_km,
                life_km: allowable[j] / rate,
                utilisation: test_damage / allowable[j],
                passes_factor_for_target: target_km / equivalent_km,
            }
        })
        .collect();
    let min_point = points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.equivalent_km.is_finite())
        .min_by(|a, b| a.1.equivalent_km.total_cmp(&b.1.equivalent_km))
        .map(|(j, _)| j);
    Ok(DutyResult { nominal_km, passes, test_time_h, points, min_point })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_test_per_pass() {
        let (km, min) = per_pass(734.0, 499.1, 3.142e6);
        assert_eq!(km.round(), 4281.0);
        assert!((min - 40.8).abs() < 0.05, "{min}");
        // 3.125 million km at 4281 km per pass: 730 passes (729.99 rounded up).
        assert_eq!(passes_for(3.125e6, 1.0, 4281.0), 730.0);
    }

    #[test]
    fn one_block_by_hand() {
        // 734 passes of a 4281 km record, rig damage per pass 80 % of the line's: 0.8 · 734 · 4281 km.
        let b = Block {
            name: "a".into(),
            share: 1.0,
            km_per_pass: 4281.0,
            d_line: vec![1e-3, 2e-3],
            d_rig: vec![8e-4, 2e-3],
            drive_s: 1267.2,
            passes: 734.0,
        };
        let r = evaluate(&[b], &[1.0, 0.5], 3.125e6, 0.5, 1.5).unwrap();
        assert_eq!(r.nominal_km, 734.0 * 4281.0);
        assert!((r.points[0].equivalent_km - 0.8 * 734.0 * 4281.0).abs() < 1e-6);
        assert!((r.points[1].equivalent_km - 734.0 * 4281.0).abs() < 1e-6);
        assert_eq!(r.min_point, Some(0));
        // Test time: 734 · 1267.2 s / 0.5 + 1.5 h.
        assert!((r.test_time_h - (734.0 * 1267.2 / 0.5 / 3600.0 + 1.5)).abs() < 1e-9);
        // Life: allowable / (d_line / km): 1 / (1e-3 / 4281) and 0.5 / (2e-3 / 4281).
        assert!((r.points[0].life_km - 4.281e6).abs() < 1e-3);
        assert!((r.points[1].life_km - 1.070_25e6).abs() < 1e-3);
        assert!((r.points[0].utilisation - 734.0 * 8e-4).abs() < 1e-12);
        assert!((r.points[1].utilisation - 734.0 * 2e-3 / 0.5).abs() < 1e-12);
    }

    #[test]
    fn duty_cycle_weighting_by_hand() {
        // Loaded 60 % of the km on a 1000 km line, empty 40 % on a 500 km line; one point.
        // Service damage per km = 0.6·2e-3/1000 + 0.4·1e-4/500 = 1.2e-6 + 8e-8 = 1.28e-6.
        let loaded = Block {
            name: "loaded".into(),
            share: 0.6,
            km_per_pass: 1000.0,
            d_line: vec![2e-3],
            d_rig: vec![1.9e-3],
            drive_s: 60.0,
            passes: 0.0,
        };
        let empty = Block {
            name: "empty".into(),
            share: 0.4,
            km_per_pass: 500.0,
            d_line: vec![1e-4],
            d_rig: vec![1.2e-4],
            drive_s: 30.0,
            passes: 0.0,
        };
        let target = 1e6;
        let mut blocks = vec![loaded, empty];
        for b in &mut blocks {
            b.passes = passes_for(target, b.share, b.km_per_pass);
        }
        assert_eq!((blocks[0].passes, blocks[1].passes), (600.0, 800.0));
        let r = evaluate(&blocks, &[1.0], target, 1.0, 0.0).unwrap();
        let p = &r.points[0];
        assert!((p.service_damage_per_km - 1.28e-6).abs() < 1e-18);
        // Test damage = 600·1.9e-3 + 800·1.2e-4 = 1.14 + 0.096 = 1.236.
        assert!((p.test_damage - 1.236).abs() < 1e-12);
        assert!((p.equivalent_km - 1.236 / 1.28e-6).abs() < 1e-3);
        assert_eq!(r.nominal_km, 600.0 * 1000.0 + 800.0 * 500.0);
        assert!((r.test_time_h - (600.0 * 60.0 + 800.0 * 30.0) / 3600.0).abs() < 1e-12);
        // Shares are normalised: 3 and 2 weigh like 0.6 and 0.4.
        let mut b2 = blocks.clone();
        b2[0].share = 3.0;
        b2[1].share = 2.0;
        assert!(
            (evaluate(&b2, &[1.0], target, 1.0, 0.0).unwrap().points[0].equivalent_km - p.equivalent_km).abs() < 1e-6
        );
    }

    #[test]
    fn bad_blocks_are_refused() {
        let b = Block {
            name: "a".into(),
            share: 1.0,
            km_per_pass: 0.0,
            d_line: vec![1.0],
            d_rig: vec![1.0],
            drive_s: 1.0,
            passes: 1.0,
        };
        assert!(evaluate(&[b.clone()], &[1.0], 1.0, 1.0, 0.0).unwrap_err().contains("distance"));
        assert!(evaluate(&[], &[1.0], 1.0, 1.0, 0.0).is_err());
        let b = Block { km_per_pass: 1.0, ..b };
        assert!(evaluate(&[b.clone()], &[1.0], 1.0, 0.0, 0.0).unwrap_err().contains("speed"));
        assert!(evaluate(&[b], &[1.0, 1.0], 1.0, 1.0, 0.0).unwrap_err().contains("measuring points"));
    }
}
