//! `Residue::Repeat` (`rainflow::close_by_repetition`): one pass counted with its residue closed by
//! repetition gives the cycles each pass adds to the record played again and again — ASTM E1049
//! rainflow of the record repeated K times minus K − 1 times. Checked against the project's own
//! ASTM counter (`Residue::Half`, bit-equal to the `rainflow` package, see rainflow.rs) on many
//! small and long records, and against the Python `rainflow` package itself (the project venv,
//! `bash scripts/setup-venv.sh`). Quantised records (int16 RPC III data) have equal ranges and
//! plateaus, the cases a residue closure can count twice.
use rand::{rngs::StdRng, Rng, SeedableRng};
use signals::rainflow::{self, Counter, Cycle, Residue};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::Command;

/// Σ count per (range, mean), exact: counts are multiples of ½ and the keys are bit patterns.
type Hist = BTreeMap<(u64, u64), f64>;

fn hist(cycles: &[Cycle]) -> Hist {
    let mut h = Hist::new();
    for c in cycles {
        *h.entry((c.range.to_bits(), c.mean.to_bits())).or_insert(0.0) += c.count;
    }
    h
}

fn one_pass(x: &[f64]) -> Vec<Cycle> {
    rainflow::count(x, 0.0, Residue::Repeat)
}

fn repeated(x: &[f64], k: usize) -> Vec<f64> {
    (0..k).flat_map(|_| x.iter().copied()).collect()
}

/// What the K-th copy adds to the ASTM count (half-cycle residue) of the record repeated.
fn growth(x: &[f64], k: usize) -> Hist {
    let mut h = hist(&rainflow::count(&repeated(x, k), 0.0, Residue::Half));
    for (key, n) in hist(&rainflow::count(&repeated(x, k - 1), 0.0, Residue::Half)) {
        *h.entry(key).or_insert(0.0) -= n;
    }
    h.retain(|_, n| *n != 0.0);
    h
}

fn describe(h: &Hist) -> Vec<(f64, f64, f64)> {
    h.iter().map(|(&(r, m), &n)| (f64::from_bits(r), f64::from_bits(m), n)).collect()
}

fn assert_same(name: &str, pass: &Hist, grow: &Hist) {
    assert!(
        pass == grow,
        "{name}: one pass {:?}\n  vs growth of the repeated record {:?}",
        describe(pass),
        describe(grow)
    );
}

/// +0.0 for −0.0 (rounding small negatives), so the Python text round trip keeps the bits.
fn q(v: f64) -> f64 {
    v + 0.0
}

fn white(rng: &mut StdRng, n: usize) -> Vec<f64> {
    (0..n).map(|_| rng.random::<f64>() * 200.0 - 100.0).collect()
}

/// Small integers: exact ties and plateaus everywhere.
fn small_ints(rng: &mut StdRng, n: usize) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(-4..=4) as f64).collect()
}

/// A random load quantised like int16 RPC III data: a sine of a random phase plus noise, rounded.
fn int16_like(rng: &mut StdRng, n: usize) -> Vec<f64> {
    let (ph, w) = (rng.random::<f64>() * 6.3, 0.01 + 0.05 * rng.random::<f64>());
    (0..n).map(|i| q((30.0 * (i as f64 * w + ph).sin() + 40.0 * (rng.random::<f64>() - 0.5)).round())).collect()
}

/// A record that starts with equal values repeated: a plateau and equal ranges (a ± b … ± b), then
/// a quantised random load.
fn equal_start(rng: &mut StdRng, n: usize) -> Vec<f64> {
    let a = rng.random_range(-3..=3) as f64;
    let b = rng.random_range(1..=5) as f64;
    let mut x = vec![a; rng.random_range(1..=3)];
    for k in 0..rng.random_range(2..=8) {
        x.push(if k % 2 == 0 { a + b } else { a });
        if rng.random_bool(0.3) {
            x.push(*x.last().unwrap());
        }
    }
    x.extend(small_ints(rng, n));
    x
}

#[test]
fn triangle_wave_of_n_cycles_is_n_cycles_per_pass() {
    for n in [1usize, 2, 3, 10, 1000] {
        // Ending where it starts (the joint is a plateau) and ending at the peak; either phase.
        for (lo, hi) in [(0.0, 100.0), (100.0, 0.0)] {
            for samples in [2 * n + 1, 2 * n] {
                let x: Vec<f64> = (0..samples).map(|i| if i % 2 == 0 { lo } else { hi }).collect();
                let c = one_pass(&x);
                let total: f64 = c.iter().map(|c| c.count).sum();
                assert_eq!(total, n as f64, "{n} cycles, {samples} samples starting at {lo}");
                assert!(c.iter().all(|c| c.range == 100.0 && c.mean == 50.0), "{n} cycles: {c:?}");
            }
        }
    }
    // Plateaus on every turning point do not change it.
    let x: Vec<f64> = (0..4000).map(|i| if (i / 2) % 2 == 0 { -7.0 } else { 7.0 }).collect();
    assert_eq!(one_pass(&x).iter().map(|c| c.count).sum::<f64>(), 1000.0);
}

#[test]
fn the_joint_keeps_the_peak_or_valley_where_the_record_ends_and_starts_in_opposite_directions() {
    // 5 → 0 → 10 → 5 → 0 → 10 …: one cycle 0–10 per pass; 10 is the peak at the joint and the
    // first 5 lies on the fall. (The fatpack joint keeps the 5 and drops the 10: range 5.)
    // 20 → 0 → 10 → 20 → 0 …: one cycle 0–20 per pass; 10 lies on the rise into the peak 20 at
    // the copy's start. (The fatpack joint keeps the 10 and drops the 20: range 10.)
    for (x, range, mean) in [(vec![5.0, 0.0, 10.0], 10.0, 5.0), (vec![20.0, 5.0, 0.0, 10.0], 20.0, 10.0)] {
        let c = one_pass(&x);
        assert_eq!(c.len(), 1, "{x:?}: {c:?}");
        assert_eq!((c[0].range, c[0].mean, c[0].count), (range, mean, 1.0), "{x:?}");
        assert_same(&format!("{x:?}"), &hist(&c), &growth(&x, 4));
    }
}

#[test]
fn equals_the_growth_of_the_repeated_record_for_random_and_quantised_records() {
    let mut rng = StdRng::seed_from_u64(20261222);
    for case in 0..3000 {
        // Short records reach every combination of end, start and joint directions.
        let n = if case % 10 == 0 { 500 + rng.random_range(0..1500) } else { rng.random_range(2..40) };
        let x = match case % 4 {
            0 => white(&mut rng, n),
            1 => small_ints(&mut rng, n),
            2 => int16_like(&mut rng, n),
            _ => equal_start(&mut rng, n),
        };
        let pass = hist(&one_pass(&x));
        // Steady from the second copy on: K = 3 and K = 9 give the same growth.
        assert_same(&format!("case {case} {x:?}"), &pass, &growth(&x, 3));
        if case % 50 == 0 {
            assert_same(&format!("case {case}, K = 9"), &pass, &growth(&x, 9));
        }
    }
}

#[test]
fn streamed_in_chunks_gives_the_same_pass() {
    let mut rng = StdRng::seed_from_u64(7);
    for _ in 0..200 {
        let n = rng.random_range(2..300);
        let x = equal_start(&mut rng, n);
        let whole = hist(&one_pass(&x));
        let mut k = Counter::new(0.0);
        let mut out = Vec::new();
        let mut rest = &x[..];
        while !rest.is_empty() {
            let (a, b) = rest.split_at(rng.random_range(1..=rest.len()));
            k.push(a, &mut out);
            rest = b;
        }
        k.finish(Residue::Repeat, &mut out);
        assert!(hist(&out) == whole);
    }
}

fn python() -> PathBuf {
    let py = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python");
    assert!(
        py.exists(),
        "{} is missing: run `bash scripts/setup-venv.sh` (it installs the `rainflow` package)",
        py.display()
    );
    py
}

/// For each record (one a line): the cycles, as (range, mean, Σ count), that the K-th copy adds to
/// the `rainflow` package's count of the record repeated.
const GROWTH_PY: &str = r#"
import sys
from collections import Counter
import rainflow

k = int(sys.argv[2])
def hist(seq):
    h = Counter()
    for rng, mean, n, _, _ in rainflow.extract_cycles(seq):
        h[(rng, mean)] += n
    return h
for j, line in enumerate(open(sys.argv[1])):
    x = [float(v) for v in line.split()]
    h = hist(x * k)
    h.subtract(hist(x * (k - 1)))
    for (rng, mean), n in sorted(h.items()):
        if n != 0:
            print(j, repr(rng), repr(mean), repr(n))
"#;

#[test]
fn equals_the_rainflow_package_on_the_record_repeated_k_minus_k_minus_1_times() {
    let mut rng = StdRng::seed_from_u64(1049);
    let mut records: Vec<Vec<f64>> = Vec::new();
    for case in 0..160 {
        let n = if case % 8 == 0 { 3000 } else { rng.random_range(2..60) };
        records.push(match case % 4 {
            0 => white(&mut rng, n),
            1 => small_ints(&mut rng, n),
            2 => int16_like(&mut rng, n),
            _ => equal_start(&mut rng, n),
        });
    }
    let dir = std::env::temp_dir().join(format!("signals_residue_py_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let input = dir.join("records.txt");
    // `{:?}` prints the shortest text that reads back to the same f64 (as Python's repr).
    let text: String =
        records.iter().map(|x| x.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(" ") + "\n").collect();
    std::fs::write(&input, text).unwrap();
    let k = 6;
    let o = Command::new(python()).args(["-c", GROWTH_PY, input.to_str().unwrap(), &k.to_string()]).output().unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert!(o.status.success(), "python: {}", String::from_utf8_lossy(&o.stderr));
    let mut py: Vec<Hist> = vec![Hist::new(); records.len()];
    for line in String::from_utf8(o.stdout).unwrap().lines() {
        let f: Vec<&str> = line.split(' ').collect();
        let (j, r, m, n): (usize, f64, f64, f64) =
            (f[0].parse().unwrap(), f[1].parse().unwrap(), f[2].parse().unwrap(), f[3].parse().unwrap());
        py[j].insert((r.to_bits(), m.to_bits()), n);
    }
    for (j, (x, theirs)) in records.iter().zip(&py).enumerate() {
        let mine = one_pass(x);
        assert_same(&format!("record {j} ({} samples)", x.len()), &hist(&mine), theirs);
        // The damage sum as the fatigue evaluation forms it (Σ n·S³, correctly rounded): n/½ terms
        // of ½·S³ each, all exact, so the sum is rounded once as `sum_n_s_m` rounds it.
        let terms = theirs.iter().flat_map(|(&(r, _), &n)| {
            assert!(n > 0.0 && (2.0 * n).fract() == 0.0, "record {j}: count {n}");
            std::iter::repeat_n(0.5 * f64::from_bits(r).powf(3.0), (2.0 * n) as usize)
        });
        let s3 = rainflow::fsum(terms);
        assert_eq!(rainflow::sum_n_s_m(&mine, 3.0).to_bits(), s3.to_bits(), "record {j}: Σ n·S³");
    }
}
