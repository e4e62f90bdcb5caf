//! Modal build of the default frame model (frame, assembly, dense eigen + refinement, attachment modes, stress
//! coefficients, file), loaded and empty. Target ≤ 5 s on the 2-core machine. Ten samples (a build
//! takes seconds); run with `cargo bench -p carbody --bench modal_build -- --warm-up-time 1 --measurement-time 3`
//! (criterion then takes as long as ten builds need). The peer in the same run: the dense Cholesky factorisation
//! of the 1806 × 1806 mass matrix, the cheapest step every build performs.
use carbody::{build_modal, BuildOptions, Case};
use criterion::{criterion_group, criterion_main, Criterion};

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("carbody");
    g.sample_size(10);
    for case in [Case::Loaded, Case::Empty] {
        let opts = BuildOptions::for_case(case);
        g.bench_function(format!("modal_build_{case:?}").to_lowercase(), |b| {
            b.iter(|| build_modal(&opts, &mut |_| {}).expect("build"))
        });
    }
    let fr =
        carbody::frame::build(&carbody::frame::FrameParams::default(), &carbody::frame::CargoParams::LOADED).unwrap();
    let (_, m) = carbody::assemble::assemble(&fr.model).unwrap();
    g.bench_function("peer: dense Cholesky of M (1806 DOF)", |b| {
        b.iter(|| m.llt(faer::Side::Lower).map(|l| l.L()[(0, 0)]).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
