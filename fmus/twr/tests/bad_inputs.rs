//! Bad inputs give clear errors or logged, handled conditions.
mod common;
use common::*;
use twr::frf::{estimate, Frf};
use twr::inverse::{invert, InverseSettings, Regularisation};
use twr::iterate::{Action, IterSettings, Iteration, Plant};
use twr::plant::ModalPlant;
use twr::{TwrError, C64};

fn exact_inverse(p: &ModalPlant) -> twr::Inverse {
    let frf = Frf::from_fn(DT, 4096, 6, 12, |f| p.frf(f));
    invert(&frf, &InverseSettings { reg: Regularisation::Tikhonov { eps: 1e-6 }, ..InverseSettings::default() })
        .unwrap()
}

#[test]
fn target_with_wrong_channel_count_is_an_error() {
    let p = plant();
    let inv = exact_inverse(&p);
    let t = history(band_noise(11, 20_000, 0.5, 20.0, 1.0, 2.0, 1));
    let e = Iteration::new(&inv, &t, IterSettings::default()).err().expect("must fail");
    assert!(e.to_string().contains("11 channels"), "{e}");
}

#[test]
fn target_at_another_rate_is_resampled_and_noted() {
    let p = plant();
    let inv = exact_inverse(&p);
    let u = band_noise(6, 40_000, 0.5, 20.0, 1e-3, 2.0, 2);
    let y = p.simulate(&u);
    // The same target at 400 Hz (band-limited resampling), to be iterated at 200 Hz.
    let y2: Vec<Vec<f64>> = y.iter().map(|c| signals::preprocess::resample(c, 80_000)).collect();
    let ch = (0..12).map(|i| signals::ChannelInfo::new(format!("y{i}"), "m/s^2")).collect();
    let t = signals::TimeHistory::new(DT / 2.0, ch, y2).unwrap();
    let mut it =
        Iteration::new(&inv, &t, IterSettings { passes: 3, beta: 1.0, ramp_s: 2.0, ..IterSettings::default() })
            .unwrap();
    assert!(it.notes.iter().any(|n| n.contains("resampled from 400")), "{:?}", it.notes);
    assert_eq!(it.target()[0].len(), 40_000);
    struct E<'a>(&'a ModalPlant);
    impl Plant for E<'_> {
        fn play(&mut self, d: &[Vec<f64>], _: f64) -> Result<Vec<Vec<f64>>, TwrError> {
            Ok(self.0.simulate(d))
        }
    }
    it.run(&mut E(&p), |_| {}).unwrap();
    assert!(it.best_score().unwrap() < 0.02, "{:?}", it.best_score());
}

#[test]
fn singular_frf_is_refused_unregularised_and_handled_regularised() {
    let p = plant();
    // Drive 2 duplicates drive 1: rank 5 on every line.
    let frf = Frf::from_fn(DT, 1024, 6, 12, |f| {
        let mut h = p.frf(f);
        for o in 0..12 {
            h[o * 6 + 1] = h[o * 6];
        }
        h
    });
    let e = invert(&frf, &InverseSettings { reg: Regularisation::None, ..InverseSettings::default() })
        .err()
        .expect("must fail");
    assert!(matches!(e, TwrError::Singular { .. }) && e.to_string().contains("regularisation"), "{e}");
    let inv =
        invert(&frf, &InverseSettings { reg: Regularisation::Truncation { kappa: 1e6 }, ..InverseSettings::default() })
            .unwrap();
    let k = (5.0 / frf.df()) as usize;
    assert_eq!(inv.rank[k], 5);
    assert!(inv.hp.iter().all(|z: &C64| z.re.is_finite() && z.im.is_finite()));
}

#[test]
fn correlated_drives_are_an_identification_error() {
    let p = plant();
    let (mut u, _) = noise_records(&p, 4, 1e-3, 0.0, 3);
    u[3] = u[0].clone();
    let y = p.simulate(&u);
    let e = estimate(&u, &y, DT, &welch()).err().expect("must fail");
    assert!(matches!(e, TwrError::Singular { .. }) && e.to_string().contains("correlated"), "{e}");
}

#[test]
fn nan_in_identification_record_skips_frames() {
    let p = plant();
    let (u, mut y) = noise_records(&p, 8, 1e-3, 0.0, 4);
    y[5][1000] = f64::NAN;
    let frf = estimate(&u, &y, DT, &welch()).unwrap();
    assert!(frf.skipped >= 1 && frf.averages + frf.skipped == 8, "{} + {}", frf.averages, frf.skipped);
}

#[test]
fn nan_in_a_response_is_rejected_and_reverted() {
    let p = plant();
    let inv = exact_inverse(&p);
    let t = history(p.simulate(&band_noise(6, 20_000, 0.5, 20.0, 1e-3, 2.0, 5)));
    let mut it = Iteration::new(&inv, &t, IterSettings { passes: 5, ramp_s: 2.0, ..IterSettings::default() }).unwrap();
    let y1 = p.simulate(it.drive());
    it.record(&y1).unwrap();
    let mut y2 = p.simulate(it.drive());
    y2[3][500] = f64::NAN;
    assert_eq!(it.record(&y2).unwrap(), None);
    let last = it.history.last().unwrap();
    assert_eq!(last.action, Action::Reverted);
    assert!(last.metrics.is_none() && last.notes.iter().any(|n| n.contains("NaN")), "{last:?}");
    // NaN at the first pass: nothing to return to — an error, not a panic.
    let mut it = Iteration::new(&inv, &t, IterSettings::default()).unwrap();
    let mut y = p.simulate(it.drive());
    y[0][0] = f64::NAN;
    assert!(matches!(it.record(&y), Err(TwrError::NonFinite(_))));
}

#[test]
fn frf_file_round_trip_and_corruption() {
    let p = plant();
    let (u, y) = noise_records(&p, 8, 1e-3, 0.01, 6);
    let frf = estimate(&u, &y, DT, &welch()).unwrap();
    let dir = std::env::temp_dir().join(format!("rr_twr_files_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("plant.frf");
    twr::files::write_frf(&path, &frf).unwrap();
    assert_eq!(twr::files::read_frf(&path).unwrap(), frf);
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() - 3]).unwrap();
    let e = twr::files::read_frf(&path).err().unwrap();
    assert!(e.to_string().contains("plant.frf") && e.to_string().contains("body"), "{e}");
    std::fs::write(&path, b"hello\n").unwrap();
    assert!(twr::files::read_frf(&path).err().unwrap().to_string().contains("not an FRF file"));
    assert!(twr::files::read_frf(&dir.join("missing.frf")).is_err());
    std::fs::remove_dir_all(&dir).ok();
}
