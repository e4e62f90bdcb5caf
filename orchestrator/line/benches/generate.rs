//! Generated line seconds per CPU second, one core (the generator is single-threaded): 60 s of the default
//! record (loaded C70E, FRA 4, 500 Hz, 5 sub-steps) into a null sink. Peer in the same run: the track alone
//! (irregularity and events for the same distance), to show what the vehicle costs.
use criterion::{criterion_group, criterion_main, Criterion};
use line::vehicle::Vehicle;
use line::{Generator, LineSettings};

fn bench(c: &mut Criterion) {
    let s = LineSettings::default();
    let proto = Vehicle::new(&s.vehicle).expect("vehicle");
    let seconds = 60.0;
    let n = (seconds / s.dt) as u64;
    let mut g = c.benchmark_group("line");
    g.sample_size(10);
    g.bench_function("generate_60s", |b| {
        b.iter(|| {
            let mut gen = Generator::with_vehicle(&s, proto.clone()).expect("generator");
            line::run(&mut gen, n, &mut |_, _| Ok(()), &mut |_| {}).expect("run")
        })
    });
    g.bench_function("track_only_60s", |b| {
        b.iter(|| {
            let mut t = line::track::Track::new(&s.track, s.seed).expect("track");
            // 60 s at ≈ 27 m/s: the distance the vehicle runs.
            let mut x = 0.0;
            while x < 1700.0 {
                x += 1.0;
                t.cover(x, x + 12.0);
            }
            t.at(x)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
