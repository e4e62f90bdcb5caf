//! Fatigue evaluation of a streamed multichannel record: one rainflow `Counter` per selected
//! channel, fed block by block, into per-channel sinks — the rainflow statistics of
//! `railrig rainflow` (`stats`) or the damage sums per S-N curve of `railrig damage` (`damage`).
//! Progress is reported by the source (`history::ProgressSource`, `file::open_with_progress`).
pub mod damage;
pub mod stats;

use crate::error::FileError;
use crate::history::BlockSource;
use crate::rainflow::{Counter, CycleSink, Residue};

pub use damage::{damage, CurveDamage, DamageOptions, DamageResult};
pub use stats::{rainflow, Bin, ChannelStats, RainflowOptions, RainflowResult, MAX_HISTOGRAM_BINS};

/// Samples per channel read at a time. Sinks see the cycles of one block channel by channel, so
/// this also fixes the order of interleaved per-cycle output (`railrig rainflow --cycles-csv`).
pub const BLOCK: usize = 1 << 16;

/// Counts the channels `sel` of `src` to its end: `sinks[k]` gets the cycles of channel `sel[k]`
/// (gate and residue as in `rainflow::Counter`); `each_block(block, n)` sees every block read
/// (all channels, `n` samples) before it is counted. Returns the samples per channel.
///
/// A NaN sample in a counted channel is an error naming the channel and the sample index: this driver counts
/// records as they are, and a dropout must be removed first (`preprocess`, `railrig compress
/// --remove-invalid`), not skipped silently.
pub fn count<S: CycleSink>(
    src: &mut dyn BlockSource,
    sel: &[usize],
    gate: f64,
    residue: Residue,
    sinks: &mut [S],
    mut each_block: impl FnMut(&[Vec<f64>], usize),
) -> Result<u64, FileError> {
    assert_eq!(sel.len(), sinks.len(), "one sink per selected channel");
    let nch = src.channels().len();
    if let Some(&c) = sel.iter().find(|&&c| c >= nch) {
        return Err(FileError::Invalid {
            path: String::new(),
            msg: format!("channel index {c} beyond the record's {nch} channels"),
        });
    }
    let mut counters: Vec<Counter> = sel.iter().map(|_| Counter::new(gate)).collect();
    let mut block = vec![Vec::with_capacity(BLOCK); nch];
    let mut n = 0u64;
    loop {
        let got = src.read_block(&mut block, BLOCK)?;
        if got == 0 {
            break;
        }
        for &c in sel {
            if let Some(i) = crate::history::first_sample(&block[c][..got], f64::is_nan) {
                return Err(FileError::Invalid {
                    path: format!("channel '{}'", src.channels()[c].name),
                    msg: format!(
                        "sample {} is NaN (a dropout): remove invalid samples first (preprocessing), counting does not skip them",
                        n + i as u64
                    ),
                });
            }
        }
        n += got as u64;
        each_block(&block, got);
        for ((k, &c), s) in counters.iter_mut().zip(sel).zip(sinks.iter_mut()) {
            k.push(&block[c], s);
        }
    }
    for (k, s) in counters.into_iter().zip(sinks.iter_mut()) {
        k.finish(residue, s);
    }
    Ok(n)
}
