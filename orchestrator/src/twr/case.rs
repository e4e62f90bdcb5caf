//! The TWR commands' view of a case file: the `[noise]` and `[limits]` tables (`tables`) read through the one
//! case-file schema (`crate::case`), which refuses unknown tables.
pub(crate) mod tables;

use self::tables::{LimitsCase, NoiseCase};
use super::TwrRunError;
use ::twr::excitation::NoiseSettings;
use ::twr::DriveLimits;
use std::path::Path;

/// The TWR tables of a case file.
#[derive(Debug, Clone, Default)]
pub struct TwrCase {
    pub(crate) noise: NoiseCase,
    pub(crate) limits: LimitsCase,
    /// Whether the file had a `[limits]` table (else the defaults apply).
    pub has_limits: bool,
}

impl TwrCase {
    pub fn read(path: &Path) -> Result<TwrCase, TwrRunError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| TwrRunError::Input(format!("case file {}: {e}", path.display())))?;
        Self::parse(&text).map_err(|e| TwrRunError::Input(format!("case file {}: {e}", path.display())))
    }

    pub(crate) fn parse(text: &str) -> Result<TwrCase, String> {
        // Through the one case-file schema (crate::case), which refuses unknown tables.
        let c = crate::case::CaseFile::parse(text)?;
        let has_limits = c.limits.is_some();
        Ok(TwrCase { noise: c.noise.unwrap_or_default(), limits: c.limits.unwrap_or_default(), has_limits })
    }

    /// Number of drives: from a list in `[noise]` (rms_m or names), else `drives`, else 6.
    pub(crate) fn n_drives(&self) -> Result<usize, String> {
        let n = &self.noise;
        let cands: Vec<(usize, &str)> =
            [(n.rms_m.len(), "rms_m"), (n.names.as_ref().map(Vec::len), "names"), (n.drives, "drives")]
                .into_iter()
                .filter_map(|(l, k)| l.map(|l| (l, k)))
                .collect();
        if let Some(w) = cands.windows(2).find(|w| w[0].0 != w[1].0) {
            return Err(format!("[noise]: {} gives {} drives, {} gives {}", w[0].1, w[0].0, w[1].1, w[1].0));
        }
        let n = cands.first().map_or(6, |c| c.0);
        if n == 0 {
            return Err("[noise]: at least one drive".into());
        }
        Ok(n)
    }

    pub fn drive_names(&self) -> Result<Vec<String>, String> {
        let n = self.n_drives()?;
        Ok(self.noise.names.clone().unwrap_or_else(|| (1..=n).map(|j| format!("u{j}")).collect()))
    }

    pub fn noise_settings(&self) -> Result<NoiseSettings, String> {
        let n = self.n_drives()?;
        let c = &self.noise;
        Ok(NoiseSettings {
            dt: c.dt,
            duration_s: c.duration_s,
            rms: c.rms_m.expand(n, "[noise] rms_m")?,
            f_lo: c.f_lo,
            f_hi: c.f_hi,
            edge_hz: c.edge_hz,
            pink_fraction: c.pink_fraction,
            ramp_s: c.ramp_s,
            seed: c.seed,
        })
    }

    /// Drive limits for `n` drives; force limits name response channels, resolved against `responses`.
    pub fn drive_limits(&self, n: usize, responses: &[String]) -> Result<DriveLimits, String> {
        let l = &self.limits;
        let mut force = Vec::new();
        for f in &l.force {
            let c = responses
                .iter()
                .position(|r| *r == f.channel)
                .ok_or_else(|| format!("[limits] force: no response channel named '{}'", f.channel))?;
            if !(f.max_n.is_finite() && f.max_n > 0.0) {
                return Err(format!("[limits] force on {}: max_n must be positive", f.channel));
            }
            force.push((c, f.max_n));
        }
        Ok(DriveLimits {
            disp: l.disp_m.expand(n, "[limits] disp_m")?,
            vel: l.vel_m_s.expand(n, "[limits] vel_m_s")?,
            force,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_lists() {
        let c = TwrCase::parse("[compress]\nguard_s = 1\n[noise]\nrms_m = [0.001, 0.002]\n").unwrap();
        assert_eq!(c.n_drives().unwrap(), 2);
        assert_eq!(c.drive_names().unwrap(), vec!["u1", "u2"]);
        let s = c.noise_settings().unwrap();
        assert_eq!(s.rms, vec![0.001, 0.002]);
        assert_eq!(s.dt, 0.002);
        let l = c.drive_limits(2, &[]).unwrap();
        assert_eq!(l.disp, vec![0.075, 0.075]);
        assert!(!c.has_limits);
    }

    #[test]
    fn rejects_bad_keys_and_counts() {
        assert!(TwrCase::parse("[noise]\nrms = 1\n").unwrap_err().contains("[noise]"));
        let c = TwrCase::parse("[noise]\nrms_m = [1e-3, 1e-3]\nnames = [\"a\"]\n").unwrap();
        assert!(c.n_drives().unwrap_err().contains("names"));
        let c = TwrCase::parse("[limits]\ndisp_m = [0.1, -1]\n").unwrap();
        assert!(c.drive_limits(2, &[]).unwrap_err().contains("positive"));
        let c = TwrCase::parse("[limits]\nforce = [{ channel = \"x.F\", max_n = 1e3 }]\n").unwrap();
        assert!(c.drive_limits(6, &["y.F".into()]).unwrap_err().contains("x.F"));
    }
}
