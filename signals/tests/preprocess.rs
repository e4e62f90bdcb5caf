//! Preprocessing: invalid stretches (NaN, dropouts, Hampel spikes), de-zeroing, zero-phase FIR
//! band-pass, rational resampling — and that the stream gives the in-memory result bit for bit
//! however the record is chunked.
use rand::{rngs::StdRng, Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use signals::preprocess::{self, Dezero, InvalidRule, Pipeline, Steps};
use signals::{BlockSource, ChannelInfo, FileError, TimeHistory};
use std::f64::consts::TAU;

fn two_channels(n: usize) -> TimeHistory {
    let a: Vec<f64> =
        (0..n).map(|i| (TAU * 1.3 * i as f64 / 500.0).sin() * 10.0 + 0.01 * ((i * 7919) % 13) as f64).collect();
    let b: Vec<f64> =
        (0..n).map(|i| (TAU * 0.7 * i as f64 / 500.0).cos() * 3.0 + 0.02 * ((i * 104729) % 11) as f64).collect();
    TimeHistory::new(0.002, vec![ChannelInfo::new("a", "MPa"), ChannelInfo::new("b", "m/s^2")], vec![a, b]).unwrap()
}

/// Gaussian noise low-passed by a 5-pole moving average chain (smooth, like a measured stress).
fn smooth_noise(n: usize, seed: u64, sd: f64) -> Vec<f64> {
    let mut rng = StdRng::seed_from_u64(seed);
    let nd = Normal::new(0.0, sd).unwrap();
    let mut x: Vec<f64> = (0..n + 64).map(|_| nd.sample(&mut rng)).collect();
    for _ in 0..5 {
        let mut acc = 0.0;
        let w = 8;
        let y: Vec<f64> = (0..x.len())
            .map(|i| {
                acc += x[i];
                if i >= w {
                    acc -= x[i - w];
                }
                acc / w as f64
            })
            .collect();
        x = y;
    }
    x.split_off(64)
}

/// A source that hands out blocks of random sizes (never more than asked).
struct Chunked<'a> {
    th: &'a TimeHistory,
    pos: usize,
    rng: StdRng,
    max_chunk: usize,
}

impl BlockSource for Chunked<'_> {
    fn channels(&self) -> &[ChannelInfo] {
        &self.th.channels
    }
    fn dt(&self) -> f64 {
        self.th.dt
    }
    fn len_hint(&self) -> Option<u64> {
        None
    }
    fn read_block(&mut self, out: &mut [Vec<f64>], max: usize) -> Result<usize, FileError> {
        let n = self.rng.random_range(1..=self.max_chunk).min(max).min(self.th.len() - self.pos);
        for (o, d) in out.iter_mut().zip(&self.th.data) {
            o.clear();
            o.extend_from_slice(&d[self.pos..self.pos + n]);
        }
        self.pos += n;
        Ok(n)
    }
}

/// Streams `th` through the steps, the input chunked at random and read back in random block
/// sizes; three passes from one pipeline (the later ones replay what the first learned).
fn stream(th: &TimeHistory, steps: &Steps, seed: u64, max_chunk: usize) -> Vec<(TimeHistory, preprocess::StepsReport)> {
    let p = Pipeline::new(steps, &th.channels, th.dt, "chunked").unwrap();
    let mut rng = StdRng::seed_from_u64(seed);
    let mut passes = Vec::new();
    for pass in 0..3 {
        let s0: u64 = rng.random();
        let mut open = || -> Result<Box<dyn BlockSource + '_>, FileError> {
            Ok(Box::new(Chunked { th, pos: 0, rng: StdRng::seed_from_u64(s0), max_chunk }))
        };
        let mut s = p.open(&mut open).unwrap();
        let mut data = vec![Vec::new(); th.channels.len()];
        let mut blk = vec![Vec::new(); th.channels.len()];
        loop {
            let max = rng.random_range(1..=3 * max_chunk);
            if s.read_block(&mut blk, max).unwrap() == 0 {
                break;
            }
            for (d, b) in data.iter_mut().zip(&blk) {
                d.extend_from_slice(b);
            }
        }
        let dt = s.dt();
        drop(s);
        let rep = p.report().unwrap_or_else(|| panic!("report after pass {pass}"));
        passes.push((TimeHistory::new(dt, th.channels.clone(), data).unwrap(), rep));
    }
    passes
}

fn with_defects(n: usize) -> TimeHistory {
    let mut th = two_channels(n);
    th.data[0][1000] = f64::NAN; // NaN
    th.data[1][5000] += 500.0; // spike out and back
    for i in 9000..9400 {
        th.data[0][i] = 0.0; // dropout: 400 identical samples
    }
    th
}

#[test]
fn invalid_stretches_are_cut_from_all_channels() {
    let th = with_defects(20_000);
    let rule = InvalidRule { dropout_samples: 250, spike_k: 8.0, spike_half: 5, spike_floor: 0.0, margin: 5 };
    let (out, rep) = Steps { invalid: Some(rule), ..Default::default() }.apply(&th).unwrap();
    let got: Vec<(usize, usize, &str, &str)> =
        rep.removed.iter().map(|s| (s.start, s.end, s.reason.as_str(), s.channel.as_str())).collect();
    assert_eq!(got, vec![(995, 1006, "nan", "a"), (4995, 5006, "spike", "b"), (8995, 9405, "dropout", "a")]);
    assert_eq!(rep.removed_samples, 11 + 11 + 410);
    assert_eq!(rep.removed_by_channel, vec![("a".to_string(), 421), ("b".to_string(), 11)]);
    assert_eq!(out.len(), 20_000 - 432);
    // Alignment: sample 6000 of the input is sample 6000 − 22 of the output on both channels.
    assert_eq!(out.data[0][6000 - 22], th.data[0][6000]);
    assert_eq!(out.data[1][6000 - 22], th.data[1][6000]);
    assert!(out.data.iter().flatten().all(|v| v.is_finite()));
}

#[test]
fn hampel_finds_injected_spikes_and_leaves_clean_signals_alone() {
    let n = 1_000_000;
    let dt = 0.002;
    // Clean: smooth noise (σ ≈ 0.3 MPa after smoothing), a 40 Hz tone near the top of the band
    // and a slow swell; quantised to 0.01 like an int16 record, with the quantum as σ floor.
    let noise = smooth_noise(n, 3, 3.0);
    let clean: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 * dt;
            ((noise[i] + 2.0 * (TAU * 40.0 * t).sin() + 20.0 * (TAU * 0.05 * t).sin() * (TAU * 0.8 * t).sin()) * 100.0)
                .round()
                / 100.0
        })
        .collect();
    let th = TimeHistory::new(dt, vec![ChannelInfo::new("s", "MPa")], vec![clean.clone()]).unwrap();
    let rule = InvalidRule { dropout_samples: 0, spike_k: 8.0, spike_half: 5, spike_floor: 0.01, margin: 0 };
    let steps = Steps { invalid: Some(rule.clone()), ..Default::default() };
    let (out, rep) = steps.apply(&th).unwrap();
    assert!(rep.removed.is_empty(), "clean signal: {} stretches, first {:?}", rep.removed.len(), rep.removed.first());
    assert_eq!(out.data[0], clean);
    // Injected: single samples (10 to 100 σ) and pairs (30 to 100 σ), up and down, σ the robust σ of the
    // clean window, at random places 50 to 5000 samples apart: every one is found, nothing else.
    let mut rng = StdRng::seed_from_u64(11);
    let mut spiked = clean.clone();
    let mut want = Vec::new();
    let mut i = 100;
    while i < n - 100 {
        let len = if rng.random_bool(0.3) { 2 } else { 1 };
        // A pair is two outliers in one window: they shift the median and the MAD by a rank
        // each (Hampel's masking), so pairs get at least 30 σ (measured: pairs of 10–30 σ on the
        // 40 Hz flanks of this signal can hide each other).
        let lo = if len == 2 { 30.0 } else { 10.0 };
        let h: f64 = rng.random_range(lo..100.0) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let (med, sigma) = naive_hampel(&clean[i - 5..=i + 5], 0.01);
        for j in 0..len {
            spiked[i + j] = med + h * sigma;
            want.push(i + j);
        }
        i += rng.random_range(50..5000);
    }
    let th = TimeHistory::new(dt, vec![ChannelInfo::new("s", "MPa")], vec![spiked.clone()]).unwrap();
    let (_, rep) = steps.apply(&th).unwrap();
    let found: Vec<usize> = rep.removed.iter().flat_map(|s| s.start..s.end).collect();
    assert!(rep.removed.iter().all(|s| s.reason == "spike"));
    assert_eq!(found, want, "{} injected, {} found", want.len(), found.len());
    // The vectorised identifier equals the rule computed window by window with a sort, on
    // every sample of a noisier record (many marginal decisions at k = 3): the batch network
    // (half window 4) and the unrolled one of the default half window 5.
    let rough: Vec<f64> = smooth_noise(200_000, 5, 3.0)
        .iter()
        .zip(&spiked)
        .map(|(a, b)| ((a + 0.3 * b) * 100.0).round() / 100.0)
        .collect();
    for h in [4usize, 5] {
        let rule3 = InvalidRule { dropout_samples: 0, spike_k: 3.0, spike_half: h, spike_floor: 0.01, margin: 0 };
        let th = TimeHistory::new(dt, vec![ChannelInfo::new("s", "MPa")], vec![rough.clone()]).unwrap();
        let (_, rep) = Steps { invalid: Some(rule3), ..Default::default() }.apply(&th).unwrap();
        let found: Vec<usize> = rep.removed.iter().flat_map(|s| s.start..s.end).collect();
        let want: Vec<usize> = (h..rough.len() - h)
            .filter(|&i| {
                let (med, sigma) = naive_hampel(&rough[i - h..=i + h], 0.01);
                (rough[i] - med).abs() > 3.0 * sigma
            })
            .collect();
        assert!(want.len() > 100, "half window {h}: {} marginal decisions", want.len());
        assert_eq!(found, want, "half window {h}");
    }
}

/// Median and max(1.4826·MAD, floor) of a window, by sorting.
fn naive_hampel(w: &[f64], floor: f64) -> (f64, f64) {
    let mut s = w.to_vec();
    s.sort_by(f64::total_cmp);
    let med = s[s.len() / 2];
    let mut d: Vec<f64> = s.iter().map(|v| (v - med).abs()).collect();
    d.sort_by(f64::total_cmp);
    (med, (1.4826 * d[d.len() / 2]).max(floor))
}

#[test]
fn dezero_mean_and_static() {
    let mut th = two_channels(10_000);
    for v in th.data[0].iter_mut() {
        *v += 50.0;
    }
    let (m, rep) = Steps { dezero: Some(Dezero::Mean), ..Default::default() }.apply(&th).unwrap();
    let off = rep.offsets.unwrap();
    assert!(m.data.iter().all(|x| (x.iter().sum::<f64>() / x.len() as f64).abs() < 1e-12));
    assert_eq!(off[0], th.data[0].iter().fold(0.0, |a, b| a + b) / 10_000.0);
    // Static: the mean over the first 0.5 s (250 samples) is removed.
    let (s, rep) = Steps { dezero: Some(Dezero::Static { static_s: 0.5 }), ..Default::default() }.apply(&th).unwrap();
    let off = rep.offsets.unwrap();
    let expect = th.data[0][..250].iter().fold(0.0, |a, b| a + b) / 250.0;
    assert_eq!(off[0], expect);
    assert_eq!(s.data[0][3], th.data[0][3] - expect);
    assert_eq!(s.len(), th.len());
}

#[test]
fn bandpass_is_zero_phase_and_selective() {
    let n = 50_000;
    let dt = 0.002;
    // 5 Hz passes, 60 Hz and the 0.05 Hz drift are removed by a 0.5–30 Hz band (0.2 Hz edges).
    let keep: Vec<f64> = (0..n).map(|i| (TAU * 5.0 * i as f64 * dt).sin()).collect();
    let x: Vec<f64> = (0..n)
        .map(|i| keep[i] + 0.5 * (TAU * 60.0 * i as f64 * dt).sin() + 2.0 * (TAU * 0.05 * i as f64 * dt).sin())
        .collect();
    let th = TimeHistory::new(dt, vec![ChannelInfo::new("x", "MPa")], vec![x]).unwrap();
    let (y, rep) = Steps { band: Some((0.5, 30.0, 0.2)), ..Default::default() }.apply(&th).unwrap();
    let taps = rep.band_taps.unwrap();
    assert_eq!(y.len(), n);
    // Away from the ends (a filter length), the error is the design's: pass-band ripple on the
    // 5 Hz tone and stop-band leakage of the 60 Hz and 0.05 Hz ones, each ≤ δ = 1e-4 per unit
    // amplitude: ≤ (1 + 0.5 + 2)·δ.
    let delta = 10f64.powf(-preprocess::ATTENUATION_DB / 20.0);
    let err = (taps..n - taps).map(|i| (y.data[0][i] - keep[i]).abs()).fold(0.0, f64::max);
    assert!(err < 3.5 * delta, "max error {err:e}, δ = {delta:e}");
    // Zero phase: the peaks stay on their samples.
    let peak = |v: &[f64], a: usize| (a..a + 100).max_by(|&i, &j| v[i].total_cmp(&v[j])).unwrap();
    for a in [10_000, 20_000, 30_000] {
        assert_eq!(peak(&y.data[0], a), peak(&keep, a));
    }
}

#[test]
fn design_meets_its_band_edges() {
    // Taps from the design, then |H| on a dense grid: ≤ δ in the stop bands, within δ of 1 in
    // the pass band (Kaiser's formula for the length; δ = 10^(−A/20)).
    let dt = 0.002;
    let delta = 10f64.powf(-preprocess::ATTENUATION_DB / 20.0);
    for &(lo, hi, edge) in &[(0.5, 30.0, 0.5), (0.0, 40.0, 2.0), (2.0, 250.0, 1.0), (1.0, 20.0, 3.0)] {
        let (h, beta) = preprocess::design_band(dt, lo, hi, edge).unwrap().unwrap();
        assert_eq!(h.len() % 2, 1);
        assert!((beta - preprocess::kaiser_beta(preprocess::DESIGN_DB)).abs() < 1e-15);
        let mut worst_pass: f64 = 0.0;
        let mut worst_stop: f64 = 0.0;
        for k in 0..=25_000 {
            let f = k as f64 * 0.01;
            let g = preprocess::band_gain(&h, dt, f);
            if f >= lo && f <= hi.min(249.99) {
                worst_pass = worst_pass.max((g - 1.0).abs());
            } else if (lo > 0.0 && f <= lo - edge) || f >= hi + edge {
                worst_stop = worst_stop.max(g);
            }
        }
        assert!(
            worst_pass <= delta && worst_stop <= delta,
            "[{lo}, {hi}] edge {edge}: pass ripple {worst_pass:e}, stop {worst_stop:e}"
        );
    }
    // The whole band: no filter.
    assert!(preprocess::design_band(dt, 0.0, 300.0, 1.0).unwrap().is_none());
    assert!(preprocess::design_band(dt, 1.0, 0.5, 1.0).is_err());
    assert!(preprocess::design_band(dt, 0.5, 30.0, 0.0).is_err());
}

#[test]
fn stream_equals_memory_for_any_chunking() {
    // Every step at once, on a record with NaN, a dropout and spikes: 10 random chunkings (input
    // and output block sizes), each over three passes of one pipeline, equal the in-memory result
    // bit for bit (data and report).
    let th = with_defects(30_000);
    let all = [
        Steps {
            invalid: Some(InvalidRule::default()),
            dezero: Some(Dezero::Mean),
            band: Some((0.5, 40.0, 2.0)),
            resample_dt: Some(0.005),
        },
        Steps {
            invalid: Some(InvalidRule::default()),
            dezero: Some(Dezero::Static { static_s: 1.3 }),
            band: Some((0.0, 20.0, 4.0)),
            resample_dt: None,
        },
        Steps { invalid: Some(InvalidRule::default()), dezero: None, band: None, resample_dt: Some(0.001) },
    ];
    for steps in &all {
        let (want, wrep) = steps.apply(&th).unwrap();
        assert!(want.len() > 1000);
        for seed in 0..10 {
            let max_chunk = [2usize, 7, 300, 5000, 70_000][seed as usize % 5];
            for (pass, (got, rep)) in stream(&th, steps, seed, max_chunk).into_iter().enumerate() {
                assert_eq!(got.dt, want.dt);
                assert!(got.data == want.data, "{steps:?}: seed {seed} pass {pass}: data differ");
                assert_eq!(rep, wrep, "seed {seed} pass {pass}");
            }
        }
    }
}

#[test]
fn resample_poly_keeps_band_limited_signals() {
    // A 3 Hz sine at 500 Hz → 200 Hz equals the sine sampled at 200 Hz away from the ends (zero
    // padding at the ends, as scipy); the filter passes 3 Hz to its design ripple.
    let x: Vec<f64> = (0..5000).map(|i| (TAU * 3.0 * i as f64 / 500.0).sin()).collect();
    let th = TimeHistory::new(0.002, vec![ChannelInfo::new("x", "MPa")], vec![x]).unwrap();
    let (r, rep) = Steps { resample_dt: Some(0.005), ..Default::default() }.apply(&th).unwrap();
    assert_eq!(rep.resample, Some((2, 5)));
    assert_eq!((r.len(), r.dt, rep.samples_after), (2000, 0.005, 2000));
    let err = (100..1900).map(|i| (r.data[0][i] - (TAU * 3.0 * i as f64 / 200.0).sin()).abs()).fold(0.0, f64::max);
    assert!(err < 1e-3, "{err:e}");
    assert!(preprocess::resample_ratio(0.002, 0.0020001234567).is_err());
    assert_eq!(preprocess::resample_ratio(0.002, 0.004).unwrap(), (1, 2));
}

#[test]
fn bad_steps_are_refused_with_reasons() {
    let th = with_defects(10_000);
    let e = Steps { band: Some((0.5, 30.0, 2.0)), ..Default::default() }.apply(&th).unwrap_err();
    assert!(e.contains("not finite") && e.contains("invalid-stretch"), "{e}");
    let short = two_channels(100);
    let e = Steps { band: Some((0.5, 30.0, 0.5)), ..Default::default() }.apply(&short).unwrap_err();
    assert!(e.contains("shorter than the band-pass"), "{e}");
    let e = Steps { invalid: Some(InvalidRule { spike_half: 0, ..Default::default() }), ..Default::default() }
        .apply(&th)
        .unwrap_err();
    assert!(e.contains("spike_half"), "{e}");
}
