//! One 0.25 ms communication step with the contacts closed (body at rest, preloaded) and chattering (bolster
//! rattling across the bowl clearance under a lateral force), both for the model core (`dynamics::advance`)
//! and through the export layer (`Instance::do_step`, which adds the layer's value-table access).
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use fmi_export::{Instance, Resources, Status};
use rr_bolster::dynamics::{self, Drive};
use rr_bolster::params::Params;
use rr_bolster::{input, vr, Bolster};

const H: f64 = 2.5e-4;

fn rest_drive(p: &Params) -> Drive {
    let r = p.rest();
    let mut d = Drive::default();
    d.cp_z = [r.body_z; 4];
    d.sb_z = [r.body_z; 2];
    // vertical actuators in displacement control: their oil column stiffness
    d.k[dynamics::ZL] = 7e8;
    d.k[dynamics::ZR] = 7e8;
    d.c[dynamics::ZL] = 2e5;
    d.c[dynamics::ZR] = 2e5;
    d
}

fn bench(c: &mut Criterion) {
    let p = Params::default();
    let mut d = rest_drive(&p);
    let r = p.rest();
    let n = dynamics::substeps(&p, &d, H).unwrap();
    let (mut q, mut v) = ([0.0, 0.0, r.z, 0.0, 0.0], [0.0; 5]);
    c.bench_function("core step, contacts closed", |b| {
        b.iter(|| black_box(dynamics::advance(&p, black_box(&d), &mut q, &mut v, H, n)))
    });
    // chattering: bolster moving at 0.2 m/s laterally, in and out of the 1 mm clearance every few steps
    d.f[dynamics::AY] = 2e4;
    let (mut q, mut v): ([f64; 5], [f64; 5]) = ([0.0, 0.0, r.z, 0.0, 0.0], [0.0, 0.2, 0.0, 0.0, 0.0]);
    c.bench_function("core step, rim chattering", |b| {
        b.iter(|| {
            if q[1].abs() > 1.5e-3 {
                q[1] = 0.0;
                v[1] = 0.2 * v[1].signum();
            }
            black_box(dynamics::advance(&p, black_box(&d), &mut q, &mut v, H, n))
        })
    });

    let mut inst = Instance::<Bolster>::new("bench", None, Resources::none(), None, false).unwrap();
    let ks = [input::act_k(dynamics::ZL), input::act_k(dynamics::ZR)].map(vr::input);
    assert_eq!(inst.set_real(&ks, &[7e8, 7e8]), Status::Ok);
    let xm = [input::act_xm(dynamics::ZL), input::act_xm(dynamics::ZR)].map(vr::input);
    assert_eq!(inst.set_real(&xm, &[r.z, r.z]), Status::Ok);
    assert_eq!(inst.enter_initialization_mode(), Status::Ok);
    assert_eq!(inst.exit_initialization_mode(), Status::Ok);
    let mut t = 0.0;
    c.bench_function("Instance::do_step, contacts closed", |b| {
        b.iter(|| {
            assert_eq!(inst.do_step(t, H, true), Status::Ok);
            t += H;
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
