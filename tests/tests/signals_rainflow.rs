//! Cross-tool check of `signals::rainflow` on seeded 10⁶-sample signals (white, and low-passed at
//! 30 Hz at 500 Hz) against the Python `rainflow` package (half-cycle residue) and fatpack
//! (residue closed by repetition): identical cycles, counts and Σ n·S^m, bit for bit.
use rand::{rngs::StdRng, SeedableRng};
use rand_distr::{Distribution, Normal};
use signals::preprocess::BandPass;
use signals::rainflow::{self, Cycle, Residue};
use std::process::Command;

fn white(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = StdRng::seed_from_u64(seed);
    let nd = Normal::new(0.0, 30.0).unwrap();
    (0..n).map(|_| nd.sample(&mut rng)).collect()
}

fn lowpass30(n: usize, seed: u64) -> Vec<f64> {
    let mut x = white(n, seed);
    // 30 Hz at 500 Hz, 2 Hz cosine edge.
    BandPass::new(n, 1.0 / 500.0, 0.0, 30.0, 2.0).apply(&mut x);
    x
}

fn read_f64(p: &std::path::Path) -> Vec<f64> {
    std::fs::read(p).unwrap().chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().unwrap())).collect()
}

fn check(name: &str, x: &[f64]) {
    let py = railrig_tests::require_python();
    let dir = tempfile::tempdir().unwrap();
    let sig = dir.path().join(format!("{name}.f64"));
    std::fs::write(&sig, x.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>()).unwrap();
    let prefix = dir.path().join(name);
    let script = railrig_tests::workspace_root().join("tests/python/signals_rainflow.py");
    let st = Command::new(&py).arg(&script).arg(&sig).arg(&prefix).status().unwrap();
    assert!(st.success(), "python failed");
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(prefix.with_extension("json")).unwrap()).unwrap();

    // rainflow package: the same cycles (range, mean, count, indices), bit for bit.
    let mine = rainflow::count(x, 0.0, Residue::Half);
    let key = |c: &Cycle| (c.i_start, c.i_end, c.count.to_bits(), c.range.to_bits(), c.mean.to_bits());
    let mut a: Vec<_> = mine.iter().map(key).collect();
    let theirs: Vec<Cycle> = read_f64(&prefix.with_extension("rainflow.f64"))
        .chunks_exact(5)
        .map(|r| Cycle { range: r[0], mean: r[1], count: r[2], i_start: r[3] as u64, i_end: r[4] as u64 })
        .collect();
    let mut b: Vec<_> = theirs.iter().map(key).collect();
    a.sort();
    b.sort();
    assert_eq!(a.len(), b.len(), "{name}: number of cycles");
    assert!(a == b, "{name}: cycles differ from the rainflow package");
    let s = rainflow::Summary::of(&mine);
    let r = &j["rainflow"];
    assert_eq!(s.full, r["full"].as_u64().unwrap());
    assert_eq!(s.half, r["half"].as_u64().unwrap());
    assert_eq!(rainflow::sum_n_s_m(&mine, 3.0), f64::from_bits(r["sum3"].as_u64().unwrap()), "{name}: Σ n·S³");
    assert_eq!(rainflow::sum_n_s_m(&mine, 5.0), f64::from_bits(r["sum5"].as_u64().unwrap()), "{name}: Σ n·S⁵");

    // fatpack with the residue closed by repetition: the same ranges, counts and sums.
    let rep = rainflow::count(x, 0.0, Residue::Repeat);
    let mut mr: Vec<u64> = rep.iter().map(|c| c.range.to_bits()).collect();
    let mut fr: Vec<u64> = read_f64(&prefix.with_extension("fatpack.f64")).iter().map(|v| v.to_bits()).collect();
    mr.sort();
    fr.sort();
    let f = &j["fatpack"];
    let closed = f["closed"].as_u64().unwrap();
    assert_eq!(rainflow::count(x, 0.0, Residue::Discard).len() as u64, closed, "{name}: closed cycles");
    assert_eq!(s.full, closed, "{name}: rainflow full cycles = fatpack closed cycles");
    assert_eq!(s.half + 1, f["residue_points"].as_u64().unwrap(), "{name}: residue points");
    assert!(mr == fr, "{name}: repeated-residue ranges differ from fatpack ({} vs {})", mr.len(), fr.len());
    assert_eq!(rainflow::sum_n_s_m(&rep, 3.0), f64::from_bits(f["sum3"].as_u64().unwrap()), "{name}: fatpack Σ S³");
    assert_eq!(rainflow::sum_n_s_m(&rep, 5.0), f64::from_bits(f["sum5"].as_u64().unwrap()), "{name}: fatpack Σ S⁵");
    eprintln!(
        "{name}: {} full + {} half cycles (rainflow), {} closed + {} residue cycles (fatpack)",
        s.full, s.half, closed, f["residue_cycles"]
    );
}

#[test]
fn white_noise_1e6_equals_rainflow_and_fatpack() {
    check("white", &white(1_000_000, 20260101));
}

#[test]
fn lowpass_30hz_1e6_equals_rainflow_and_fatpack() {
    check("lowpass", &lowpass30(1_000_000, 20260102));
}
