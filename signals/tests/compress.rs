//! Synchronous compression on a synthetic record whose damaging content is known: bursts in
//! quiet noise below every gate.
use rand::{rngs::StdRng, Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use signals::compress::{self, ChannelGate, Options, Threshold};
use signals::preprocess::BandPass;
use signals::sn::SnCurve;
use signals::{ChannelInfo, TimeHistory};

const FS: f64 = 500.0;

struct Synthetic {
    th: TimeHistory,
    /// Union over channels of the burst intervals [s].
    burst_s: f64,
}

/// 5 channels (3 stress, 1 acceleration, 1 force), 1200 s at 500 Hz, 12 bursts of 3 s with a
/// per-channel delay of up to 0.1 s, in low-passed noise.
fn synthetic(seed: u64) -> Synthetic {
    let n = (1200.0 * FS) as usize;
    let mut rng = StdRng::seed_from_u64(seed);
    let noise_sd = [1.5, 1.5, 1.5, 0.1, 4.0];
    let amp = [30.0, 32.0, 34.0, 5.0, 150.0];
    let delay = [0.0, 0.04, 0.1, 0.06, 0.02];
    let mut bp = BandPass::new(n, 1.0 / FS, 0.0, 10.0, 2.0);
    let mut data: Vec<Vec<f64>> = Vec::new();
    for c in 0..5 {
        let nd = Normal::new(0.0, 1.0).unwrap();
        let mut x: Vec<f64> = (0..n).map(|_| nd.sample(&mut rng)).collect();
        bp.apply(&mut x);
        let sd = (x.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
        x.iter_mut().for_each(|v| *v *= noise_sd[c] / sd);
        data.push(x);
    }
    // Burst starts: one per 100 s slot, at a random place inside it.
    let mut union = 0.0;
    for k in 0..12 {
        let t0 = k as f64 * 100.0 + rng.random_range(5.0..90.0);
        let phi: f64 = rng.random_range(0.0..6.28);
        let dur = 3.0;
        union += dur + 0.1; // the delays stretch the union by the largest delay
        for c in 0..5 {
            let s0 = t0 + delay[c];
            for i in (s0 * FS) as usize..((s0 + dur) * FS) as usize {
                let t = i as f64 / FS - s0;
                // Flat top with 0.1 s cosine ramps.
                let env = (t / 0.1).min((dur - t) / 0.1).min(1.0);
                let env = 0.5 * (1.0 - (std::f64::consts::PI * env).cos());
                let w = std::f64::consts::TAU * t;
                data[c][i] += amp[c] * env * ((2.0 * w).sin() + 0.4 * (5.0 * w + phi).sin());
            }
        }
    }
    let ch = vec![
        ChannelInfo::new("SZ121", "MPa"),
        ChannelInfo::new("SZ02", "MPa"),
        ChannelInfo::new("SH1", "MPa"),
        ChannelInfo::new("AZN11", "m/s^2"),
        ChannelInfo::new("FC", "kN"),
    ];
    Synthetic { th: TimeHistory::new(1.0 / FS, ch, data).unwrap(), burst_s: union }
}

fn gates() -> Vec<ChannelGate> {
    vec![
        ChannelGate::stress(SnCurve::en1993(56.0)),
        ChannelGate::stress(SnCurve::en1993(71.0)),
        ChannelGate::stress(SnCurve::en1993(90.0)),
        ChannelGate::other(Threshold::Fraction(0.2), 5.0),
        ChannelGate::other(Threshold::Range(80.0), 5.0),
    ]
}

#[test]
fn bursts_are_kept_aligned_and_damage_is_retained() {
    let s = synthetic(42);
    let (out, rep) = compress::compress(&s.th, &gates(), &Options::default()).unwrap();
    let after_s = rep.duration_after_h * 3600.0;
    eprintln!(
        "duration {:.1} s -> {:.2} s (bursts {:.1} s), ratio {:.3} %",
        s.th.duration(),
        after_s,
        s.burst_s,
        100.0 * rep.ratio
    );
    assert!((after_s / s.burst_s - 1.0).abs() < 0.10, "compressed {after_s} s vs bursts {} s", s.burst_s);
    assert_eq!(out.len() as u64, rep.samples_after);

    for (c, r) in rep.channels.iter().enumerate() {
        eprintln!(
            "{}: thr {:.2}, retention {:?} (single slope {:?}), pseudo {:.4}, rms {:+.1} %",
            r.name,
            r.threshold_tensile,
            r.retention,
            r.retention_single_slope,
            r.pseudo_retention,
            100.0 * r.rms_change
        );
        if let Some(ret) = r.retention {
            assert!((0.99..=1.01).contains(&ret), "{}: damage retention {ret}", r.name);
            assert!(r.retention_single_slope.unwrap() <= 1.01);
        }
        // Extremes kept exactly.
        assert_eq!(r.max_after, r.max_before, "{} max", r.name);
        assert_eq!(r.min_after, r.min_before, "{} min", r.name);
        let omax = out.data[c].iter().cloned().fold(f64::MIN, f64::max);
        assert_eq!(omax, s.th.data[c].iter().cloned().fold(f64::MIN, f64::max));
    }
    // Thresholds: the EN 1993-1-9 cut-offs, and 20 % of the largest acceleration range.
    assert!((rep.channels[0].threshold_tensile - 22.66).abs() < 0.01);
    assert!((rep.channels[1].threshold_tensile - 28.73).abs() < 0.01);
    assert!((rep.channels[2].threshold_tensile - 36.42).abs() < 0.01);

    // Sample-exact alignment: in every kept segment and channel the cross-correlation of the
    // output with the original peaks at lag 0 (over the segment without its fades, which are
    // changed on purpose), and there the samples are the original ones bit for bit.
    let t = 10; // taper samples (0.02 s at 500 Hz)
    let mut covered = 0;
    let mut lag_checked = 0;
    for seg in &rep.segments {
        let (is, ie, os) = (seg.in_start as usize, seg.in_end as usize, seg.out_start as usize);
        let len = ie - is;
        covered += len;
        assert!(len > 2 * t, "segment {seg:?} shorter than its two fades");
        for c in 0..5 {
            let (is, len) = (is + t, len - 2 * t);
            let o = &out.data[c][os + t..os + t + len];
            let x = &s.th.data[c];
            let corr = |lag: i64| -> f64 {
                let mut num = 0.0;
                let (mut e1, mut e2) = (0.0, 0.0);
                for k in 0..len {
                    let j = is as i64 + k as i64 + lag;
                    if j < 0 || j as usize >= x.len() {
                        continue;
                    }
                    let v = x[j as usize];
                    num += o[k] * v;
                    e1 += o[k] * o[k];
                    e2 += v * v;
                }
                num / (e1 * e2).sqrt()
            };
            // A correlation peak needs enough samples to stand out of the noise (the record's
            // last segment can be the guard around the final sample, 5 samples without fades);
            // the bit-exact comparison below holds for every segment and implies lag 0.
            if len >= 32 {
                let best = (-20..=20).max_by(|&a, &b| corr(a).total_cmp(&corr(b))).unwrap();
                assert_eq!(best, 0, "segment {seg:?} channel {c}");
                lag_checked += 1;
            }
            assert_eq!(o, &x[is..is + len], "segment {seg:?} channel {c}");
        }
    }
    assert_eq!(covered, out.len());
    // Every burst's segment is long: at least one per burst and channel had its lag checked.
    assert!(lag_checked >= 12 * 5, "{lag_checked} lag checks");
}

#[test]
fn compressive_threshold_removes_more() {
    let s = synthetic(43);
    let base = compress::compress(&s.th, &gates(), &Options::default()).unwrap().1;
    let mut g = gates();
    for k in 0..3 {
        g[k].compressive = Some(Threshold::Range(200.0));
    }
    let r = compress::compress(&s.th, &g, &Options::default()).unwrap().1;
    assert_eq!(r.channels[0].threshold_compressive, 200.0);
    assert!(r.channels[0].cycles_retained < base.channels[0].cycles_retained);
    assert!(r.samples_after <= base.samples_after);
}

#[test]
fn table2_sweep() {
    let s = synthetic(44);
    let mut open = || -> Result<Box<dyn signals::BlockSource + '_>, signals::FileError> {
        Ok(Box::new(signals::history::MemorySource::new(&s.th)))
    };
    let opts = Options { repeats: 1534.0, ..Options::default() };
    let rows = compress::sweep(&mut open, &gates(), &opts, &[10.0, 22.7, 28.7, 36.4]).unwrap();
    eprintln!("{}", compress::sweep_table(&rows));
    for w in rows.windows(2) {
        assert!(w[1].after_h <= w[0].after_h);
    }
    // The sweep at each channel's own cut-off equals a real compression at that threshold.
    let mut g = gates();
    for k in 0..3 {
        g[k].tensile = Threshold::Range(28.7);
    }
    let r = compress::compress(&s.th, &g, &opts).unwrap().1;
    assert_eq!(r.samples_after as f64 * s.th.dt / 3600.0, rows[2].after_h);
    assert!((rows[2].test_time_h - 1534.0 * rows[2].after_h).abs() < 1e-9);
    // Below the cut-offs (10 MPa) more of the record is kept.
    assert!(rows[0].after_h > rows[1].after_h);
}

#[test]
fn sweep_kept_duration_never_grows_with_the_threshold() {
    for seed in [44, 45, 46] {
        let s = synthetic(seed);
        let mut open = || -> Result<Box<dyn signals::BlockSource + '_>, signals::FileError> {
            Ok(Box::new(signals::history::MemorySource::new(&s.th)))
        };
        let thr: Vec<f64> =
            vec![5.0, 10.0, 15.0, 20.0, 22.7, 25.0, 28.7, 32.0, 36.4, 45.0, 55.0, 70.0, 90.0, 120.0, 200.0];
        let rows = compress::sweep(&mut open, &gates(), &Options::default(), &thr).unwrap();
        eprintln!("seed {seed}\n{}", compress::sweep_table(&rows));
        for w in rows.windows(2) {
            assert!(
                w[1].after_h <= w[0].after_h,
                "seed {seed}: {} MPa keeps {} h, {} MPa keeps {} h",
                w[1].threshold,
                w[1].after_h,
                w[0].threshold,
                w[0].after_h
            );
        }
    }
}

#[test]
fn streamed_preprocessing_compresses_like_the_record_in_memory() {
    // The passes through a preprocessing pipeline (its worker thread, the band-pass skipped
    // outside what the plan and write passes use) give the compression of the preprocessed
    // record held in memory, bit for bit: output samples, segments and every report figure.
    use signals::preprocess::{Dezero, InvalidRule, Pipeline, Steps};
    use signals::{BlockSource, FileError};
    let mut s = synthetic(7);
    s.th.data[1][200_000] = f64::NAN;
    s.th.data[3][300_000] += 50.0; // a spike
    let steps = Steps {
        invalid: Some(InvalidRule::default()),
        dezero: Some(Dezero::Mean),
        band: Some((0.5, 40.0, 1.0)),
        resample_dt: None,
    };
    let (pre, _) = steps.apply(&s.th).unwrap();
    let (want, wrep) = compress::compress(&pre, &gates(), &Options::default()).unwrap();
    assert!(wrep.ratio < 0.2, "ratio {}: most of the record is cut, so most band-pass blocks are skipped", wrep.ratio);
    let p = Pipeline::new(&steps, &s.th.channels, s.th.dt, "memory").unwrap();
    let mut raw =
        || -> Result<Box<dyn BlockSource + '_>, FileError> { Ok(Box::new(signals::history::MemorySource::new(&s.th))) };
    let mut open = || p.open(&mut raw);
    let mut got: Vec<Vec<f64>> = Vec::new();
    let rep = compress::compress_stream(&mut open, &gates(), &Options::default(), &mut got).unwrap();
    assert!(got == want.data, "compressed samples differ");
    assert_eq!(rep.segments, wrep.segments);
    assert_eq!(format!("{rep:?}"), format!("{wrep:?}"), "reports differ");
    let pr = p.report().unwrap();
    assert_eq!(pr.removed.iter().map(|r| r.reason.as_str()).collect::<Vec<_>>(), ["nan", "spike"]);
}
