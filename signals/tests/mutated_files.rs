//! Property tests: mutated RPC III and CSV files give errors or data, never a panic; the reader
//! returns no more samples than the header promises.
use proptest::prelude::*;
use signals::{csvfile, rpc3, ChannelInfo, TimeHistory};
use std::path::{Path, PathBuf};

fn fixture() -> Vec<u8> {
    std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/rpc3/SignalExample.rsp")).unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("signals-prop-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// Mutations: byte flips, header-value rewrites, truncation, extension.
#[derive(Debug, Clone)]
enum Mutation {
    Flip(usize, u8),
    Value(usize, String),
    Truncate(usize),
    Append(usize),
}

fn mutation(len: usize) -> impl Strategy<Value = Mutation> {
    let values = prop_oneof![
        Just("0".to_string()),
        Just("-1".to_string()),
        Just("99999999999".to_string()),
        Just("1e308".to_string()),
        Just("NaN".to_string()),
        Just("".to_string()),
        Just("FLOATING_POINT".to_string()),
        Just("BINARY_IEEE_BIG_END".to_string()),
        "[ -~]{0,20}",
    ];
    prop_oneof![
        (0..len, any::<u8>()).prop_map(|(i, b)| Mutation::Flip(i, b)),
        (0..59usize, values).prop_map(|(r, v)| Mutation::Value(r, v)),
        (0..len).prop_map(Mutation::Truncate),
        (1..5000usize).prop_map(Mutation::Append),
    ]
}

fn apply(mut b: Vec<u8>, ms: &[Mutation]) -> Vec<u8> {
    for m in ms {
        match m {
            Mutation::Flip(i, v) => {
                if *i < b.len() {
                    b[*i] = *v;
                }
            }
            Mutation::Value(r, v) => {
                let o = r * 128 + 32;
                if o + 96 <= b.len() {
                    b[o..o + 96].fill(0);
                    b[o..o + v.len().min(96)].copy_from_slice(&v.as_bytes()[..v.len().min(96)]);
                }
            }
            Mutation::Truncate(n) => b.truncate(*n),
            Mutation::Append(n) => b.extend(std::iter::repeat_n(0x41, *n)),
        }
    }
    b
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn mutated_rpc3_errors_never_panics(ms in prop::collection::vec(mutation(29696), 1..4)) {
        let b = apply(fixture(), &ms);
        let p = tmp("m.rsp");
        std::fs::write(&p, &b).unwrap();
        match rpc3::read(&p) {
            Ok((th, _)) => {
                prop_assert!(th.len() as u64 <= (b.len() as u64) * 8);
                prop_assert_eq!(th.data.len(), th.channels.len());
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }

    #[test]
    fn mutated_csv_errors_never_panics(
        cut in 0usize..2000,
        flips in prop::collection::vec((0usize..2000, prop::sample::select(vec![b',', b'\n', b'x', b'"', b'-', b'.', b'e', b'[', b' ', b'9', 0u8, 0xff])), 0..6),
    ) {
        let th = TimeHistory::new(0.01, vec![ChannelInfo::new("a", "MPa"), ChannelInfo::new("b", "kN")],
            vec![(0..60).map(|i| i as f64 * 0.5).collect(), (0..60).map(|i| -(i as f64)).collect()]).unwrap();
        let p = tmp("m.csv");
        csvfile::write(&p, &th).unwrap();
        let mut b = std::fs::read(&p).unwrap();
        for (i, v) in flips {
            if i < b.len() { b[i] = v; }
        }
        b.truncate(cut.max(1));
        std::fs::write(&p, &b).unwrap();
        match csvfile::read(&p) {
            Ok(t) => prop_assert_eq!(t.data.len(), t.channels.len()),
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }
}

/// Reads a CSV through `CsvReader` (plain-line reader, the `csv` crate from the first other line)
/// or through the `csv` crate alone, in blocks of 7 rows.
fn read_csv_with(p: &std::path::Path, crate_only: bool) -> Result<Vec<Vec<u64>>, String> {
    use signals::BlockSource;
    let mut r = if crate_only { csvfile::CsvReader::open_crate_only(p) } else { csvfile::CsvReader::open(p) }
        .map_err(|e| e.to_string())?;
    let nc = r.channels().len();
    let mut data = vec![Vec::new(); nc];
    let mut block = vec![Vec::new(); nc];
    // NaN payloads and signs are not kept apart by the format: compare every NaN as one.
    let bits = |v: f64| if v.is_nan() { u64::MAX } else { v.to_bits() };
    while r.read_block(&mut block, 7).map_err(|e| e.to_string())? > 0 {
        for (d, b) in data.iter_mut().zip(&block) {
            d.extend(b.iter().map(|&v| bits(v)));
        }
    }
    Ok(data)
}

/// Cells the plain-line reader must take exactly as `str::parse::<f64>` does, or leave to the
/// `csv` crate: numbers in every spelling, words, quotes, blanks, comments, CR.
fn cell() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (-1e6f64..1e6).prop_map(|v| v.to_string()),
        2 => any::<f64>().prop_map(|v| format!("{v:e}")),
        3 => prop::sample::select(vec![
            "", "NaN", "nan", "inf", "-inf", "+infinity", "-NaN", "1.", ".5", "-.5e-3", "+1E+05", "1e", "1e+", ".", "-", "+", "1.e5",
            ".e5", "0x10", "1_0", " 3 ", "\t4", "\"5\"", "\"6,7\"", "8 9", "1e400", "-1e-400", "4.9e-324", "00012", "NaNx", "#9",
            "1\r", "2\u{a0}", "\u{b}3", "1e-07", "9007199254740993", "0.30000000000000004",
        ])
        .prop_map(str::to_string),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 600, ..ProptestConfig::default() })]

    /// Any file reads to the same values, or fails with the same message (file, line, column),
    /// through the plain-line reader as through the `csv` crate alone.
    #[test]
    fn csv_plain_lines_read_like_the_csv_crate(
        rows in prop::collection::vec(
            (
                prop_oneof![6 => prop::collection::vec(cell(), 2..=2), 1 => prop::collection::vec(cell(), 1..4)],
                prop_oneof![12 => Just("\n"), 2 => Just("\r\n"), 1 => Just("\n\n"), 1 => Just("\n# note\n"), 1 => Just("\r")],
            ),
            0..12,
        ),
        last_newline in any::<bool>(),
    ) {
        let mut text = String::from("time [s],a [MPa],b [kN]\n0,1,2\n0.01,3,4\n");
        for (i, (cells, end)) in rows.iter().enumerate() {
            let t = format!("{}", (i + 2) as f64 * 0.01);
            text.push_str(&t);
            for c in cells {
                text.push(',');
                text.push_str(c);
            }
            if i + 1 < rows.len() || last_newline {
                text.push_str(end);
            }
        }
        let p = tmp("diff.csv");
        std::fs::write(&p, &text).unwrap();
        prop_assert_eq!(read_csv_with(&p, false), read_csv_with(&p, true), "{:?}", text);
    }
}
