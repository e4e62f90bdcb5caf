//! `railrig compare A B`: response B against reference A per channel — RMS error over the full band
//! and the control band (mean removed), damage ratio per S-N curve, and with --html a page with the
//! time-history and PSD overlays (docs/fatigue.md "compare"; library `railrig::fatigue::compare`).
use anyhow::{anyhow, bail, Result};
use railrig::fatigue::compare::{self, Options};
use railrig::fatigue::html;
use signals::rainflow::Residue;
use signals::sn::SnCurve;
use signals::TimeHistory;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Reference (target) time history: RPC III (.rsp/.drv/.tim/.rpc) or CSV
    pub(crate) a: PathBuf,
    /// Response compared against it
    pub(crate) b: PathBuf,
    /// Channels to compare (default: every channel of A that B has, by name)
    #[arg(long, num_args = 1..)]
    pub(crate) channels: Vec<String>,
    /// Control band [Hz]
    #[arg(long, num_args = 2, value_names = ["LO", "HI"], default_values_t = [0.5, 30.0])]
    pub(crate) band: Vec<f64>,
    /// S-N curve of the damage ratio (repeatable; default basquin:1,1,3 and basquin:1,1,5)
    #[arg(long)]
    pub(crate) sn: Vec<String>,
    /// Residue treatment of the rainflow count: half, repeat, discard
    #[arg(long, default_value = "half")]
    pub(crate) residue: Residue,
    /// PSD frame length [samples] (default: from the record length, at most 8192)
    #[arg(long)]
    pub(crate) nfft: Option<usize>,
    /// Print the result as JSON (docs/json.md)
    #[arg(long)]
    pub(crate) json: bool,
    /// Write an HTML page with the overlays
    #[arg(long, value_name = "OUT.html")]
    pub(crate) html: Option<PathBuf>,
}

pub(crate) fn run(a: Args) -> Result<ExitCode> {
    let mut opts = Options { band: (a.band[0], a.band[1]), residue: a.residue, nfft: a.nfft, ..Options::default() };
    if !a.sn.is_empty() {
        opts.curves =
            a.sn.iter()
                .map(|s| SnCurve::parse(s).map(|c| (s.clone(), c)).map_err(|e| anyhow!("--sn: {e}")))
                .collect::<Result<_>>()?;
    }
    if let Some(n) = a.nfft {
        if n < 16 {
            bail!("--nfft {n}: a PSD frame needs at least 16 samples");
        }
    }
    let ta = TimeHistory::read(&a.a)?;
    let tb = TimeHistory::read(&a.b)?;
    let (na, nb) = (a.a.display().to_string(), a.b.display().to_string());
    let pairs = compare::channel_pairs(&ta, &tb, &a.channels, &na, &nb).map_err(anyhow::Error::msg)?;
    let cmp = compare::compare(&ta, &tb, &pairs, &opts).map_err(anyhow::Error::msg)?;
    if let Some(out) = &a.html {
        html::compare_report(&format!("{nb} against {na}"), &cmp, (&na, &ta), (&nb, &tb), &pairs)
            .write(out)
            .map_err(anyhow::Error::msg)?;
    }
    if a.json {
        let mut v = serde_json::to_value(&cmp)?;
        v["a"] = na.into();
        v["b"] = nb.into();
        v["html"] = a.html.as_ref().map(|p| p.display().to_string()).into();
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "{nb} against {na}: {} samples at {} s, control band {}–{} Hz, residue {:?}",
        cmp.samples, cmp.dt, cmp.band.0, cmp.band.1, cmp.residue
    );
    if cmp.samples_a != cmp.samples_b {
        println!(
            "(lengths differ: {} and {} samples; the first {} compared)",
            cmp.samples_a, cmp.samples_b, cmp.samples
        );
    }
    let curves: Vec<String> = opts.curves.iter().map(|(s, _)| format!("D ratio {s}")).collect();
    print!(
        "\n{:<18} {:>8} {:>12} {:>12} {:>12} {:>10}",
        "channel", "unit", "RMS error", "band error", "peak error", "RMS ratio"
    );
    for c in &curves {
        print!(" {c:>22}");
    }
    println!();
    for c in &cmp.channels {
        print!(
            "{:<18} {:>8} {:>11.3}% {:>11.3}% {:>11.3}% {:>10.4}",
            c.name,
            c.unit,
            100.0 * c.rms_error,
            100.0 * c.rms_error_band,
            100.0 * c.peak_error,
            c.rms_ratio
        );
        for d in &c.damage {
            print!(" {:>22.5}", d.ratio);
        }
        println!();
    }
    println!("\nworst RMS error {:.3} % (band {:.3} %)", 100.0 * cmp.worst_rms_error, 100.0 * cmp.worst_rms_error_band);
    if let Some(out) = &a.html {
        println!("HTML: {}", out.display());
    }
    Ok(ExitCode::SUCCESS)
}
