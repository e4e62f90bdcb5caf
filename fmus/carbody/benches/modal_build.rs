//! Modal build of the default frame model (loaded case: frame, assembly, dense eigen + refinement,
//! attachment modes, stress coefficients, file). Target ≤ 5 s on the 2-core machine.
use criterion::{criterion_group, criterion_main, Criterion};
use carbody::{build_modal, BuildOptions, Case};
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("carbody");
    g.sample_size(10).measurement_time(Duration::from_secs(60)).warm_up_time(Duration::from_secs(1));
    for case in [Case::Loaded, Case::Empty] {
        let opts = BuildOptions::for_case(case);
        g.bench_function(format!("modal_build_{case:?}").to_lowercase(), |b| b.iter(|| build_modal(&opts, &mut |_| {}).expect("build")));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
