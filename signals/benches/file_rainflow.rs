//! File-to-result rainflow statistics (the work of `railrig rainflow FILE`: decoding, counting,
//! Σ n·S^m, histogram with the default bin, 20 largest cycles) against the in-memory kernel in
//! the same run: 10⁷ samples of white noise (σ = 30 MPa, float32 values so the RPC III file holds
//! exactly the signal counted in memory), as RPC III float32 and as CSV. One thread; pin it to
//! one core for the figures (`taskset -c 0 cargo bench -p signals --bench file_rainflow`).
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rand::{rngs::StdRng, SeedableRng};
use rand_distr::{Distribution, Normal};
use signals::fatigue::{rainflow, Bin, RainflowOptions};
use signals::history::MemorySource;
use signals::rainflow::{NoSink, Residue};
use signals::{BlockSource, ChannelInfo, FileError, TimeHistory};
use std::path::Path;

const N: usize = 10_000_000;

fn bench(c: &mut Criterion) {
    let mut rng = StdRng::seed_from_u64(7);
    let nd = Normal::new(0.0, 30.0).unwrap();
    let x: Vec<f64> = (0..N).map(|_| nd.sample(&mut rng) as f32 as f64).collect();
    let th = TimeHistory::new(0.002, vec![ChannelInfo::new("S", "MPa")], vec![x]).unwrap();
    let dir = std::env::temp_dir().join(format!("signals-file-rainflow-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (rsp, csv) = (dir.join("white.rsp"), dir.join("white.csv"));
    th.write(&rsp).unwrap();
    th.write(&csv).unwrap();
    let opts = RainflowOptions { gate: 0.0, residue: Residue::Half, bin: Bin::Auto, largest: 20 };
    let from_file = |p: &Path| {
        let mut open = || signals::file::open(p);
        rainflow(&mut open, &[0], &opts, &mut [NoSink]).unwrap()
    };
    let in_memory = || {
        let mut open = || -> Result<Box<dyn BlockSource + '_>, FileError> { Ok(Box::new(MemorySource::new(&th))) };
        rainflow(&mut open, &[0], &opts, &mut [NoSink]).unwrap()
    };
    // The three roads give the same statistics.
    assert_eq!(from_file(&rsp), in_memory());
    assert_eq!(from_file(&csv), in_memory());

    let mut g = c.benchmark_group("file_rainflow");
    g.sample_size(10).throughput(Throughput::Elements(N as u64));
    g.bench_function("kernel_cycles_vec", |b| {
        b.iter(|| signals::rainflow::count(&th.data[0], 0.0, Residue::Half).len())
    });
    g.bench_function("statistics_in_memory", |b| b.iter(in_memory));
    g.bench_function("rpc3_float32_file", |b| b.iter(|| from_file(&rsp)));
    g.bench_function("csv_file", |b| b.iter(|| from_file(&csv)));
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
