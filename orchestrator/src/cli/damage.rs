//! `railrig damage FILE --sn SPEC`: Miner damage per channel (rainflow, S-N curve, Miner rule,
//! optional Goodman correction), equivalent constant-amplitude range and pseudo-damage. The
//! counting and sums are `signals::fatigue::damage`; this file parses the arguments and prints.
use anyhow::{bail, Result};
use signals::fatigue::{CurveDamage, DamageOptions};
use signals::rainflow::Residue;
use signals::sn::{Goodman, MinerRule};
use signals::{BlockSource, FileError};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Time-history file: RPC III (.rsp/.drv/.tim/.rpc) or CSV (.csv)
    pub(crate) file: PathBuf,
    /// S-N curve: en1993:DSC, en1993-nocutoff:DSC, iiw:FAT, basquin:S,N,M, curve:S,N,M1/M2,NK,NCUT
    #[arg(long)]
    pub(crate) sn: Option<String>,
    /// Case file (TOML) with per-channel curves (docs/case.md)
    #[arg(long)]
    pub(crate) case: Option<PathBuf>,
    /// Channel (repeatable; default: all)
    #[arg(long)]
    pub(crate) channel: Vec<String>,
    /// Miner rule below the first knee: curve, elementary, original, haibach
    #[arg(long, default_value = "curve")]
    pub(crate) rule: MinerRule,
    /// Goodman mean-stress correction with this ultimate strength (channel unit)
    #[arg(long)]
    pub(crate) goodman: Option<f64>,
    /// Apply the Goodman correction to compressive means too
    #[arg(long)]
    pub(crate) goodman_compressive: bool,
    /// Reference cycles of the equivalent range
    #[arg(long, default_value_t = 2e6)]
    pub(crate) nref: f64,
    /// Exponent of the pseudo-damage Σ n·S^m
    #[arg(long, default_value_t = 5.0)]
    pub(crate) pseudo_m: f64,
    /// Residue treatment: half, repeat, discard
    #[arg(long, default_value = "half")]
    pub(crate) residue: Residue,
    /// Print the result as JSON (docs/json.md)
    #[arg(long)]
    pub(crate) json: bool,
}

pub(crate) fn run(a: Args) -> Result<ExitCode> {
    if a.sn.is_none() && a.case.is_none() {
        bail!("give --sn SPEC (e.g. en1993:71) or --case FILE");
    }
    if let Some(su) = a.goodman {
        if !(su > 0.0 && su.is_finite()) {
            bail!("--goodman must be a positive ultimate strength");
        }
    }
    if !(a.nref > 0.0 && a.pseudo_m > 0.0) {
        bail!("--nref and --pseudo-m must be positive");
    }
    let case = match &a.case {
        Some(p) => Some(super::compress::Case::read(p)?),
        None => None,
    };
    let probe = signals::file::open(&a.file)?;
    let chans = probe.channels().to_vec();
    drop(probe);
    if let Some(k) = &case {
        k.tables.check_channels(&chans).map_err(anyhow::Error::msg)?;
    }
    let sel = signals::history::select_channels(&chans, &a.channel, &a.file.display().to_string())?;
    let goodman = a.goodman.map(|su| Goodman { su, compressive: a.goodman_compressive });
    // Curve per channel: the case file's own, else --sn, else the case defaults.
    let curves: Vec<Vec<CurveDamage>> = sel
        .iter()
        .map(|&c| {
            let (spec, curve) =
                signals::case::damage_curve(&chans[c], case.as_ref().map(|k| &k.tables), a.sn.as_deref())
                    .map_err(anyhow::Error::msg)?;
            Ok(vec![CurveDamage::new(spec, &curve, a.rule, goodman, a.pseudo_m)])
        })
        .collect::<Result<_>>()?;
    let mut open = || -> Result<Box<dyn BlockSource>, FileError> {
        super::compress::open_with_progress(&a.file, "damage", a.json)
    };
    let res = signals::fatigue::damage(&mut open, &sel, curves, &DamageOptions { residue: a.residue })?;
    let (n, dt) = (res.samples, res.dt);
    let rows: Vec<serde_json::Value> = sel
        .iter()
        .zip(&res.curves)
        .map(|(&c, d)| {
            let d = &d[0];
            serde_json::json!({
                "name": chans[c].name, "unit": chans[c].unit, "sn": d.spec,
                "cycles": d.damage.cycles,
                "damage": d.damage.total(),
                "damage_single_slope": d.single_slope.total(),
                "equivalent_range": d.equivalent_range(a.nref),
                "pseudo_damage": d.pseudo.total(),
            })
        })
        .collect();
    if a.json {
        let v = serde_json::json!({
            "file": a.file.display().to_string(), "dt": dt, "samples": n, "duration_s": n as f64 * dt,
            "residue": a.residue, "rule": a.rule, "n_ref": a.nref, "pseudo_m": a.pseudo_m,
            "goodman": goodman, "channels": rows,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "{}: {} samples ({:.1} s), Miner rule {:?}, residue {:?}{}",
            a.file.display(),
            n,
            n as f64 * dt,
            a.rule,
            a.residue,
            goodman.map_or(String::new(), |g| format!(", Goodman σu = {}", g.su))
        );
        println!(
            "\n{:<16} {:>8} {:>22} {:>12} {:>12} {:>14} {:>14} {:>12}",
            "channel",
            "unit",
            "S-N",
            "cycles",
            "damage",
            "dmg 1-slope",
            format!("Δσeq@{:.0e}", a.nref),
            format!("Σn·S^{}", a.pseudo_m)
        );
        for r in &rows {
            println!(
                "{:<16} {:>8} {:>22} {:>12} {:>12.5e} {:>14.5e} {:>14.4} {:>12.5e}",
                r["name"].as_str().unwrap_or(""),
                r["unit"].as_str().unwrap_or(""),
                r["sn"].as_str().unwrap_or(""),
                r["cycles"],
                r["damage"].as_f64().unwrap_or(0.0),
                r["damage_single_slope"].as_f64().unwrap_or(0.0),
                r["equivalent_range"].as_f64().unwrap_or(0.0),
                r["pseudo_damage"].as_f64().unwrap_or(0.0)
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
