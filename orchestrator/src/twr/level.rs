//! Level-matched identification noise: independent noise per actuator whose RMS and spectral shape follow a
//! drive (the iteration's first drive U₁ = H₀⁺·Y from a small-level identification), so the rig is identified
//! at the amplitudes and frequencies the test will play. The rig is level dependent (the centre plate sticks
//! on its face at small amplitude and slides in its clearance at large, the side bearings reach their stops),
//! so an FRF identified with white noise at a fixed small level mispredicts the response to a line target's
//! drive, whose variance lies mostly at 0.5–3 Hz and is many times the small level.
//!
//! Shape per drive j: the periodogram of `u_j` smoothed over `smooth_hz`, normalised to unit power in the
//! control band, mixed with a white in-band part of share `floor` (so every line of the band stays excited
//! where U₁ has no content), then scaled to `scale · rms(u_j)` and, where needed, down to the limits.
use ::twr::excitation::{noise, NoiseSettings};
use ::twr::{ControlBand, DriveLimits};
use rustfft::num_complex::Complex64;
use rustfft::FftPlanner;

/// How the noise follows the drive.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub(crate) struct MatchSettings {
    /// Share of the variance in a white in-band part (0 … 1).
    pub(crate) floor: f64,
    /// Width of the moving average over the drive's periodogram [Hz].
    pub(crate) smooth_hz: f64,
    /// RMS of each noise drive relative to the drive's RMS.
    pub(crate) scale: f64,
    /// `Some(δ)`: the drives keep the cross-spectra of `u` (its bounce, pitch, roll and lateral patterns) with
    /// an independent part of δ times each drive's own spectrum added, so the MIMO estimate stays
    /// conditioned; `None`: independent drives.
    pub(crate) correlated: Option<f64>,
}

/// The noise and what it was scaled to.
#[derive(Debug, Clone)]
pub(crate) struct Matched {
    pub(crate) drives: Vec<Vec<f64>>,
    /// RMS asked for per drive [m] (`scale · rms(u_j)`, demeaned).
    pub(crate) rms_requested: Vec<f64>,
    /// Factor applied per drive to respect the limits (1 = the requested level).
    pub(crate) limit_scale: Vec<f64>,
}

fn rms(x: &[f64]) -> f64 {
    let m = x.iter().sum::<f64>() / x.len().max(1) as f64;
    (x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / x.len().max(1) as f64).sqrt()
}

/// Power per line of `x` at resolution `1/(len·dt)`, smoothed by a moving average of `smooth_hz`.
fn smoothed_periodogram(x: &[f64], dt: f64, smooth_hz: f64, planner: &mut FftPlanner<f64>) -> (f64, Vec<f64>) {
    let n = x.len();
    let mut buf: Vec<Complex64> = x.iter().map(|&v| Complex64::new(v, 0.0)).collect();
    planner.plan_fft_forward(n).process(&mut buf);
    let half = n / 2 + 1;
    let p: Vec<f64> = buf[..half].iter().map(|c| c.norm_sqr()).collect();
    let df = 1.0 / (n as f64 * dt);
    let w = ((smooth_hz / df / 2.0).round() as usize).max(0);
    // prefix sums for the moving average
    let mut cum = vec![0.0; half + 1];
    for (k, v) in p.iter().enumerate() {
        cum[k + 1] = cum[k] + v;
    }
    let s = (0..half)
        .map(|k| {
            let (a, b) = (k.saturating_sub(w), (k + w + 1).min(half));
            (cum[b] - cum[a]) / (b - a) as f64
        })
        .collect();
    (df, s)
}

/// Noise of `base.duration_s` at `base.dt` (band from `band`, ramps and seed from `base`) whose RMS and
/// spectral shape per drive follow `u` (`[drive][sample]` at `base.dt`).
pub(crate) fn matched_noise(
    u: &[Vec<f64>],
    base: &NoiseSettings,
    band: &ControlBand,
    m: &MatchSettings,
    limits: Option<&DriveLimits>,
) -> Result<Matched, String> {
    if u.is_empty() || u.iter().any(|x| x.len() < 16) {
        return Err("level-matched noise: the drive to follow is empty or shorter than 16 samples".into());
    }
    if !(0.0..=1.0).contains(&m.floor) || !(m.scale > 0.0 && m.scale.is_finite()) || !(m.smooth_hz >= 0.0) {
        return Err(format!(
            "level-matched noise: floor {} must be within 0…1, scale {} positive, smooth_hz {} ≥ 0",
            m.floor, m.scale, m.smooth_hz
        ));
    }
    // unit white in-band noise per drive: the random source (independent streams per drive, seeded)
    let white = NoiseSettings {
        rms: vec![1.0; u.len()],
        f_lo: band.f_lo.max(1e-3),
        f_hi: band.f_hi,
        edge_hz: band.edge_hz,
        pink_fraction: 0.0,
        ..base.clone()
    };
    let ex = noise(&white, None).map_err(|e| format!("level-matched noise: {e}"))?;
    let n = ex.drives[0].len();
    let dt = base.dt;
    let df_n = 1.0 / (n as f64 * dt);
    let mut planner = FftPlanner::new();
    let fwd = planner.plan_fft_forward(n);
    let inv = planner.plan_fft_inverse(n);
    let gain = |f: f64| band.gain(f);
    let ramp = ::twr::excitation::ramp(n, (base.ramp_s / dt).round() as usize);
    let mut out = Matched { drives: Vec::new(), rms_requested: Vec::new(), limit_scale: Vec::new() };
    let shaped: Vec<Vec<f64>> = match m.correlated {
        Some(delta) => correlated(u, &ex.drives, dt, band, m, delta, &mut planner)?,
        None => Vec::new(),
    };
    for (j, (uj, wj)) in u.iter().zip(&ex.drives).enumerate() {
        let (df_u, p) = smoothed_periodogram(uj, dt, m.smooth_hz, &mut planner);
        let in_band = |k: usize, df: f64| gain(k as f64 * df);
        let pu: f64 = p.iter().enumerate().map(|(k, v)| v * in_band(k, df_u)).sum();
        let pw: f64 = (0..p.len()).map(|k| in_band(k, df_u).powi(2)).sum();
        let shape2 = |f: f64| -> f64 {
            let x = f / df_u;
            let k = (x.floor() as usize).min(p.len() - 1);
            let k1 = (k + 1).min(p.len() - 1);
            let t = x - k as f64;
            let pk = (1.0 - t) * p[k] + t * p[k1];
            let g = gain(f);
            let shaped = if pu > 0.0 { pk * g / pu } else { 0.0 };
            (1.0 - m.floor) * shaped + m.floor * g * g / pw
        };
        let mut x: Vec<f64> = if let Some(x) = shaped.get(j) {
            x.iter().zip(&ramp).map(|(v, r)| v * r).collect()
        } else {
            let mut buf: Vec<Complex64> = wj.iter().map(|&v| Complex64::new(v, 0.0)).collect();
            fwd.process(&mut buf);
            for (k, b) in buf.iter_mut().enumerate() {
                let f = k.min(n - k) as f64 * df_n;
                let g = gain(f);
                // the white source's own spectrum is ∝ g: divide it out, put the shape in
                *b *= if g > 1e-6 { shape2(f).max(0.0).sqrt() / g } else { 0.0 };
            }
            inv.process(&mut buf);
            buf.iter().zip(&ramp).map(|(c, r)| c.re * r).collect()
        };
        let want = m.scale * rms(uj);
        let got = rms(&x);
        if !(got > 0.0) {
            return Err(format!("level-matched noise: drive {} has no content in the control band", j + 1));
        }
        x.iter_mut().for_each(|v| *v *= want / got);
        let mut s = 1.0f64;
        if let Some(l) = limits {
            let peak = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let vel = x.windows(2).fold(0.0f64, |a, w| a.max((w[1] - w[0]).abs())) / dt;
            let margin = 1.0 - ::twr::excitation::LIMIT_MARGIN;
            if let (Some(d), Some(v)) = (l.disp.get(j), l.vel.get(j)) {
                if peak > d * margin {
                    s = s.min(d * margin / peak);
                }
                if vel > v * margin {
                    s = s.min(v * margin / vel);
                }
            }
        }
        x.iter_mut().for_each(|v| *v *= s);
        out.drives.push(x);
        out.rms_requested.push(want);
        out.limit_scale.push(s);
    }
    Ok(out)
}

/// Drives whose cross-spectral matrix per line is `u`'s (smoothed, each drive normalised to unit band power)
/// plus `delta` times its diagonal and the white floor, made as `L·z` with `L` the Cholesky factor and `z` the
/// white source's independent spectra (the RMS is set by the caller).
fn correlated(
    u: &[Vec<f64>],
    white: &[Vec<f64>],
    dt: f64,
    band: &ControlBand,
    m: &MatchSettings,
    delta: f64,
    planner: &mut FftPlanner<f64>,
) -> Result<Vec<Vec<f64>>, String> {
    if !(delta.is_finite() && delta >= 0.0) {
        return Err(format!("level-matched noise: independent share {delta} must be ≥ 0"));
    }
    let nd = u.len();
    let mu = u[0].len();
    if u.iter().any(|x| x.len() != mu) {
        return Err("level-matched noise: the drive's channels differ in length".into());
    }
    let half_u = mu / 2 + 1;
    let df_u = 1.0 / (mu as f64 * dt);
    let spec: Vec<Vec<Complex64>> = u
        .iter()
        .map(|x| {
            let mut b: Vec<Complex64> = x.iter().map(|&v| Complex64::new(v, 0.0)).collect();
            planner.plan_fft_forward(mu).process(&mut b);
            b.truncate(half_u);
            b
        })
        .collect();
    let w = (m.smooth_hz / df_u / 2.0).round() as usize;
    let gain = |f: f64| band.gain(f);
    // smoothed, band-weighted cross-spectra C[j][l][k] through prefix sums
    let mut c = vec![vec![vec![Complex64::new(0.0, 0.0); half_u]; nd]; nd];
    for j in 0..nd {
        for l in 0..=j {
            let mut cum = vec![Complex64::new(0.0, 0.0); half_u + 1];
            for k in 0..half_u {
                cum[k + 1] = cum[k] + spec[j][k] * spec[l][k].conj() * gain(k as f64 * df_u);
            }
            for k in 0..half_u {
                let (a, b) = (k.saturating_sub(w), (k + w + 1).min(half_u));
                let v = (cum[b] - cum[a]) / (b - a) as f64;
                c[j][l][k] = v;
                c[l][j][k] = v.conj();
            }
        }
    }
    let power: Vec<f64> = (0..nd).map(|j| c[j][j].iter().map(|v| v.re).sum::<f64>()).collect();
    if let Some(j) = power.iter().position(|p| !(*p > 0.0)) {
        return Err(format!("level-matched noise: drive {} has no content in the control band", j + 1));
    }
    let pw: f64 = (0..half_u).map(|k| gain(k as f64 * df_u).powi(2)).sum();
    let n = white[0].len();
    let df_n = 1.0 / (n as f64 * dt);
    let z: Vec<Vec<Complex64>> = white
        .iter()
        .map(|x| {
            let mut b: Vec<Complex64> = x.iter().map(|&v| Complex64::new(v, 0.0)).collect();
            planner.plan_fft_forward(n).process(&mut b);
            b
        })
        .collect();
    let mut x = vec![vec![Complex64::new(0.0, 0.0); n]; nd];
    let mut s = vec![Complex64::new(0.0, 0.0); nd * nd];
    for k in 0..=n / 2 {
        let f = k as f64 * df_n;
        let g = gain(f);
        if g <= 1e-6 {
            continue;
        }
        let ku = ((f / df_u).round() as usize).min(half_u - 1);
        for j in 0..nd {
            for l in 0..nd {
                let mut v = c[j][l][ku] / (power[j] * power[l]).sqrt();
                if j == l {
                    v = v * (1.0 + delta);
                }
                v = v * ((1.0 - m.floor) / (1.0 + delta));
                if j == l {
                    v += Complex64::new(m.floor * g * g / pw, 0.0);
                }
                s[j * nd + l] = v;
            }
        }
        let lo = cholesky(&mut s, nd);
        for j in 0..nd {
            let mut v = Complex64::new(0.0, 0.0);
            for l in 0..=j {
                v += lo[j * nd + l] * z[l][k] / g;
            }
            x[j][k] = v;
            if k > 0 && k < n - k {
                x[j][n - k] = v.conj();
            }
        }
    }
    let inv = planner.plan_fft_inverse(n);
    Ok(x.into_iter()
        .map(|mut b| {
            inv.process(&mut b);
            b.iter().map(|c| c.re).collect()
        })
        .collect())
}

/// Lower Cholesky factor of a Hermitian positive semi-definite `n × n` matrix (row major); a pivot that is
/// not positive (a direction the drive does not excite) gives a zero column.
fn cholesky(a: &mut [Complex64], n: usize) -> Vec<Complex64> {
    let mut l = vec![Complex64::new(0.0, 0.0); n * n];
    for j in 0..n {
        let mut d = a[j * n + j].re;
        for k in 0..j {
            d -= l[j * n + k].norm_sqr();
        }
        if !(d > 1e-14 * a[j * n + j].re.abs().max(1e-300)) {
            continue;
        }
        let d = d.sqrt();
        l[j * n + j] = Complex64::new(d, 0.0);
        for i in j + 1..n {
            let mut v = a[i * n + j];
            for k in 0..j {
                v -= l[i * n + k] * l[j * n + k].conj();
            }
            l[i * n + j] = v / d;
        }
    }
    l
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base() -> NoiseSettings {
        NoiseSettings {
            dt: 0.002,
            duration_s: 200.0,
            rms: vec![5e-4],
            f_lo: 0.5,
            f_hi: 30.0,
            edge_hz: 0.5,
            pink_fraction: 0.0,
            ramp_s: 1.0,
            seed: 3,
        }
    }

    /// Band power of `x` in [a, b) Hz as a share of its total.
    fn share(x: &[f64], dt: f64, a: f64, b: f64) -> f64 {
        let mut p = FftPlanner::new();
        let (df, s) = smoothed_periodogram(x, dt, 0.0, &mut p);
        let tot: f64 = s.iter().sum();
        s.iter().enumerate().filter(|(k, _)| (*k as f64 * df) >= a && (*k as f64 * df) < b).map(|(_, v)| v).sum::<f64>()
            / tot
    }

    #[test]
    fn follows_the_drive_level_and_shape() {
        // two drives with their content at 1.5 and 2.1 Hz (2 mm RMS) and at 11 and 15.4 Hz (0.5 mm RMS)
        let dt = 0.002;
        let n = 30_000;
        let u: Vec<Vec<f64>> = [(2e-3, 1.5), (5e-4, 11.0)]
            .iter()
            .map(|&(a, f)| {
                (0..n)
                    .map(|k| {
                        let t = k as f64 * dt;
                        {
                            let w = 2.0 * std::f64::consts::PI * f * t;
                            a * 2f64.sqrt() * (0.8 * w.sin() + 0.6 * (1.4 * w).cos())
                        }
                    })
                    .collect()
            })
            .collect();
        let band = ControlBand { f_lo: 0.5, f_hi: 30.0, edge_hz: 0.5 };
        let m = MatchSettings { floor: 0.1, smooth_hz: 0.5, scale: 1.0, correlated: None };
        let out = matched_noise(&u, &base(), &band, &m, None).unwrap();
        for j in 0..2 {
            let r = rms(&out.drives[j][1000..out.drives[j].len() - 1000]);
            assert!((r / out.rms_requested[j] - 1.0).abs() < 0.02, "drive {j}: rms {r} vs {}", out.rms_requested[j]);
            assert!((out.rms_requested[j] / rms(&u[j]) - 1.0).abs() < 1e-12);
        }
        // the strong drive's noise has most of its power near its own lines, the white floor elsewhere
        let s0 = share(&out.drives[0], dt, 0.6, 3.0);
        assert!(s0 > 0.85, "share of drive 1's noise in 0.6–3 Hz: {s0}");
        let s1 = share(&out.drives[1], dt, 9.0, 20.0);
        assert!(s1 > 0.85, "share of drive 2's noise in 9–20 Hz: {s1}");
        // independent drives: correlation of the two noises small
        let c: f64 = out.drives[0].iter().zip(&out.drives[1]).map(|(a, b)| a * b).sum::<f64>()
            / (rms(&out.drives[0]) * rms(&out.drives[1]) * out.drives[0].len() as f64);
        assert!(c.abs() < 0.05, "correlation {c}");
    }

    #[test]
    fn correlated_drives_keep_the_drives_coherence() {
        // two drives in phase at 2 Hz (a bounce), a third independent at 5 Hz
        let dt = 0.002;
        let n = 30_000;
        let tone = |f: f64, a: f64, ph: f64| -> Vec<f64> {
            (0..n).map(|k| a * (2.0 * std::f64::consts::PI * f * k as f64 * dt + ph).sin()).collect()
        };
        let u = vec![tone(2.0, 1e-3, 0.0), tone(2.0, 2e-3, 0.0), tone(5.0, 1e-3, 1.0)];
        let band = ControlBand::default();
        let corr = |delta: Option<f64>| {
            let m = MatchSettings { floor: 0.01, smooth_hz: 0.5, scale: 1.0, correlated: delta };
            let out = matched_noise(&u, &base(), &band, &m, None).unwrap();
            let d = &out.drives;
            for j in 0..3 {
                let r = rms(&d[j]);
                assert!((r / out.rms_requested[j] - 1.0).abs() < 1e-9, "drive {j}: rms {r}");
            }
            let cc = |a: &[f64], b: &[f64]| {
                a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>() / (rms(a) * rms(b) * a.len() as f64)
            };
            (cc(&d[0], &d[1]), cc(&d[0], &d[2]))
        };
        let (c01, c02) = corr(Some(0.25));
        // in phase with an independent quarter on each diagonal: ρ ≈ 0.99/1.25 ≈ 0.79
        assert!(c01 > 0.7 && c01 < 0.9, "correlated: ρ(u1, u2) = {c01}");
        assert!(c02.abs() < 0.1, "correlated: ρ(u1, u3) = {c02}");
        let (c01, _) = corr(None);
        assert!(c01.abs() < 0.1, "independent: ρ(u1, u2) = {c01}");
    }

    #[test]
    fn limits_scale_down() {
        let n = 20_000;
        let u = vec![(0..n).map(|k| 0.02 * (k as f64 * 0.002 * 6.0).sin()).collect::<Vec<f64>>()];
        let band = ControlBand::default();
        let m = MatchSettings { floor: 0.0, smooth_hz: 0.2, scale: 1.0, correlated: None };
        let lim = DriveLimits { disp: vec![0.01], vel: vec![1.0], force: vec![] };
        let out = matched_noise(&u, &base(), &band, &m, Some(&lim)).unwrap();
        let peak = out.drives[0].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(peak <= 0.01 && peak > 0.0099, "peak {peak}");
        assert!(out.limit_scale[0] < 1.0);
    }
}
