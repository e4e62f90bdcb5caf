//! Rainflow: the ASTM E1049 worked example, agreement with a literal port of the `rainflow`
//! package's algorithm (ties and plateaus included), chunk invariance and exact merges.
use rand::{rngs::StdRng, Rng, SeedableRng};
use signals::rainflow::{self, Counter, Cycle, Residue};

fn sorted(mut c: Vec<Cycle>) -> Vec<Cycle> {
    c.sort_by(|a, b| (a.i_start, a.i_end, a.count.to_bits()).cmp(&(b.i_start, b.i_end, b.count.to_bits())));
    c
}

/// `rainflow` 3.2.0 `extract_cycles` (iamlikeme, MIT), ported line by line as an oracle.
fn oracle(series: &[f64]) -> Vec<Cycle> {
    let mut rev: Vec<(u64, f64)> = Vec::new();
    if series.len() >= 2 {
        let (first, mut x) = (series[0], series[1]);
        let mut d_last = x - first;
        rev.push((0, first));
        let mut index = None;
        for (k, &x_next) in series[2..].iter().enumerate() {
            let idx = k as u64 + 1;
            index = Some(idx);
            if x_next == x {
                continue;
            }
            let d_next = x_next - x;
            if d_last * d_next < 0.0 {
                rev.push((idx, x));
            }
            x = x_next;
            d_last = d_next;
        }
        if let Some(i) = index {
            rev.push((i + 1, *series.last().unwrap()));
        }
    }
    let f = |a: (u64, f64), b: (u64, f64), n: f64| Cycle {
        range: (a.1 - b.1).abs(),
        mean: 0.5 * (a.1 + b.1),
        count: n,
        i_start: a.0,
        i_end: b.0,
    };
    let mut out = Vec::new();
    let mut pts: std::collections::VecDeque<(u64, f64)> = Default::default();
    for p in rev {
        pts.push_back(p);
        while pts.len() >= 3 {
            let n = pts.len();
            let (x1, x2, x3) = (pts[n - 3].1, pts[n - 2].1, pts[n - 1].1);
            let (xr, yr) = ((x3 - x2).abs(), (x2 - x1).abs());
            if xr < yr {
                break;
            } else if n == 3 {
                out.push(f(pts[0], pts[1], 0.5));
                pts.pop_front();
            } else {
                out.push(f(pts[n - 3], pts[n - 2], 1.0));
                let last = pts.pop_back().unwrap();
                pts.pop_back();
                pts.pop_back();
                pts.push_back(last);
            }
        }
    }
    while pts.len() > 1 {
        out.push(f(pts[0], pts[1], 0.5));
        pts.pop_front();
    }
    out
}

#[test]
fn astm_e1049_example_exact() {
    let x = [-2.0, 1.0, -3.0, 5.0, -1.0, 3.0, -4.0, 4.0, -2.0];
    let c = rainflow::count(&x, 0.0, Residue::Half);
    let h = rainflow::range_histogram(&c, 1.0);
    let nonzero: Vec<(f64, f64)> = h.into_iter().filter(|b| b.1 > 0.0).collect();
    // ASTM E1049-85 Table 4 (rainflow counting): 3: 0.5, 4: 1.5, 6: 0.5, 8: 1.0, 9: 0.5.
    assert_eq!(nonzero, vec![(3.0, 0.5), (4.0, 1.5), (6.0, 0.5), (8.0, 1.0), (9.0, 0.5)]);
    let full: Vec<&Cycle> = c.iter().filter(|c| c.count == 1.0).collect();
    assert_eq!(full.len(), 1);
    assert_eq!((full[0].range, full[0].mean, full[0].i_start, full[0].i_end), (4.0, 1.0, 4, 5));
    // Discarded residue leaves the one closed cycle; repetition closes the residue
    // [-2,1,-3,5,-4,4,-2] as fatpack 0.7.8 does: concatenate_reversals(res, res) then
    // find_rainflow_cycles gives (-2,1), (4,-3), (-4,5), i.e. ranges 3, 7, 9, plus the closed 4.
    assert_eq!(rainflow::count(&x, 0.0, Residue::Discard).len(), 1);
    let rep = rainflow::count(&x, 0.0, Residue::Repeat);
    let ranges: Vec<f64> = sorted(rep).iter().map(|c| c.range).collect();
    let mut r = ranges.clone();
    r.sort_by(f64::total_cmp);
    assert_eq!(r, vec![3.0, 4.0, 7.0, 9.0]);
}

fn white(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = StdRng::seed_from_u64(seed);
    (0..n).map(|_| rng.random::<f64>() * 2.0 - 1.0).collect()
}

/// Small integers: many exact ties and plateaus.
fn quantized(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = StdRng::seed_from_u64(seed);
    (0..n).map(|_| rng.random_range(-4..=4) as f64).collect()
}

#[test]
fn equals_rainflow_package_algorithm_including_ties_and_plateaus() {
    for seed in 0..20 {
        for x in [white(20_000, seed), quantized(20_000, seed)] {
            assert_eq!(sorted(rainflow::count(&x, 0.0, Residue::Half)), sorted(oracle(&x)), "seed {seed}");
        }
    }
    // Edge cases: plateaus at both ends, constant signal, three samples.
    for x in [vec![1.0, 1.0, 2.0, 2.0, 0.0, 0.0], vec![3.0; 10], vec![0.0, 1.0, 0.0], vec![0.0, 0.0, 1.0, 1.0]] {
        assert_eq!(sorted(rainflow::count(&x, 0.0, Residue::Half)), sorted(oracle(&x)), "{x:?}");
    }
}

fn random_cuts(rng: &mut StdRng, n: usize, max_pieces: usize) -> Vec<usize> {
    let k = rng.random_range(1..=max_pieces);
    let mut cuts: Vec<usize> = (0..k - 1).map(|_| rng.random_range(0..=n)).collect();
    cuts.push(0);
    cuts.push(n);
    cuts.sort();
    cuts
}

fn chunked(x: &[f64], cuts: &[usize], gate: f64, mode: Residue) -> Vec<Cycle> {
    let mut out = Vec::new();
    let mut c = Counter::new(gate);
    for w in cuts.windows(2) {
        c.push(&x[w[0]..w[1]], &mut out);
    }
    c.finish(mode, &mut out);
    out
}

/// Each piece counted on its own, then merged pairwise as a tree (map-reduce).
fn merged(x: &[f64], cuts: &[usize], gate: f64, mode: Residue) -> Vec<Cycle> {
    let mut out = Vec::new();
    let mut parts: Vec<Counter> = cuts
        .windows(2)
        .map(|w| {
            let mut c = Counter::starting_at(w[0] as u64, gate);
            c.push(&x[w[0]..w[1]], &mut out);
            c
        })
        .collect();
    while parts.len() > 1 {
        let mut next = Vec::new();
        let mut it = parts.into_iter();
        while let Some(mut a) = it.next() {
            if let Some(b) = it.next() {
                a.merge(b, &mut out);
            }
            next.push(a);
        }
        parts = next;
    }
    parts.pop().unwrap().finish(mode, &mut out);
    out
}

#[test]
fn chunk_invariance_1000_random_chunkings() {
    let mut rng = StdRng::seed_from_u64(7);
    let signals = [white(50_000, 1), quantized(50_000, 2)];
    for (s, x) in signals.iter().enumerate() {
        for mode in [Residue::Half, Residue::Repeat, Residue::Discard] {
            for gate in [0.0, 0.3] {
                let whole = sorted(rainflow::count(x, gate, mode));
                let trials = if mode == Residue::Half && gate == 0.0 { 1000 } else { 50 };
                for t in 0..trials {
                    let cuts = random_cuts(&mut rng, x.len(), 200);
                    assert_eq!(
                        sorted(chunked(x, &cuts, gate, mode)),
                        whole,
                        "signal {s} {mode:?} gate {gate} trial {t}"
                    );
                }
            }
        }
    }
}

#[test]
fn merges_of_independent_chunks_equal_whole_count() {
    let mut rng = StdRng::seed_from_u64(11);
    let signals = [white(50_000, 3), quantized(50_000, 4)];
    for (s, x) in signals.iter().enumerate() {
        for mode in [Residue::Half, Residue::Repeat, Residue::Discard] {
            let whole = sorted(rainflow::count(x, 0.0, mode));
            let trials = if mode == Residue::Half { 1000 } else { 100 };
            for t in 0..trials {
                let cuts = random_cuts(&mut rng, x.len(), 64);
                assert_eq!(sorted(merged(x, &cuts, 0.0, mode)), whole, "signal {s} {mode:?} trial {t} cuts {cuts:?}");
            }
        }
    }
}

#[test]
fn hysteresis_gate_removes_small_reversals() {
    // A 10-unit square-ish wave with ±0.1 ripple at each level: gate 0.5 must give the count of
    // the ripple-free extremes sequence (same ranges and counts; indices differ).
    let mut x = Vec::new();
    let mut clean = Vec::new();
    for k in 0..100 {
        let base = if k % 2 == 0 { 0.0 } else { 10.0 };
        x.extend_from_slice(&[base, base + 0.1, base - 0.1]);
        clean.push(if k == 0 {
            0.0
        } else if k % 2 == 0 {
            -0.1
        } else {
            10.1
        });
    }
    let key = |c: Vec<Cycle>| {
        let mut v: Vec<(u64, u64)> = c.iter().map(|c| (c.range.to_bits(), c.count.to_bits())).collect();
        v.sort();
        v
    };
    let gated = rainflow::count(&x, 0.5, Residue::Half);
    assert!(gated.iter().all(|c| c.range > 9.0), "{gated:?}");
    assert_eq!(key(gated), key(rainflow::count(&clean, 0.0, Residue::Half)));
    assert!(rainflow::count(&x, 0.0, Residue::Half).iter().any(|c| c.range < 1.0));
}
