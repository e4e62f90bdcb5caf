//! CSV: exact round trip, streaming, and clear errors naming file and line.
use signals::{csvfile, BlockSource, ChannelInfo, FileError, TimeHistory};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("signals-csv-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[test]
fn round_trip_is_exact() {
    let n = 5000;
    let th = TimeHistory::new(
        0.002,
        vec![ChannelInfo::new("SZ121", "MPa"), ChannelInfo::new("AZN11", "m/s^2"), ChannelInfo::new("FC", "")],
        vec![
            (0..n).map(|i| (i as f64 * 0.37).sin() * 123.456789).collect(),
            (0..n).map(|i| 1e-300 * i as f64 - 5.0).collect(),
            (0..n).map(|i| if i == 7 { f64::NAN } else { i as f64 / 3.0 }).collect(),
        ],
    )
    .unwrap();
    let p = tmp("rt.csv");
    th.write(&p).unwrap();
    let back = TimeHistory::read(&p).unwrap();
    assert_eq!(back.channels, th.channels);
    assert_eq!(back.dt, 0.002);
    for c in 0..3 {
        for i in 0..n {
            let (a, b) = (back.data[c][i], th.data[c][i]);
            assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()), "ch{c}[{i}]");
        }
    }
    // Streaming in odd block sizes gives the same.
    let mut r = csvfile::CsvReader::open(&p).unwrap();
    let mut got = 0;
    let mut block = vec![Vec::new(); 3];
    loop {
        let k = r.read_block(&mut block, 333).unwrap();
        if k == 0 {
            break;
        }
        assert_eq!(block[0], th.data[0][got..got + k]);
        got += k;
    }
    assert_eq!(got, n);
}

fn err(text: &str) -> String {
    let p = tmp("bad.csv");
    std::fs::write(&p, text).unwrap();
    let e = csvfile::read(&p).unwrap_err();
    assert!(matches!(e, FileError::Csv { .. }), "{e}");
    e.to_string()
}

#[test]
fn bad_files_name_the_line() {
    let e = err("time [s],a [MPa]\n0,1\n0.1,2\n0.2,x\n");
    assert!(e.ends_with("bad.csv:4: CSV: column 'a': cannot parse 'x' as a number"), "{e}");
    let e = err("time [s],a [MPa]\n0,1\n0.1,2\n0.35,3\n");
    assert!(e.contains(":4: CSV: time 0.35 s breaks uniform sampling"), "{e}");
    let e = err("t,a\n0,1\n0.1,2\n");
    assert!(e.contains(":1: CSV: first column must be 'time [s]'"), "{e}");
    let e = err("time [s],a,a\n0,1,1\n0.1,2,2\n");
    assert!(e.contains("appears twice"), "{e}");
    let e = err("time [s],a\n0,1\n0.1,2,3\n");
    assert!(e.contains(":3: CSV:"), "{e}");
    let e = err("time [s],a\n0,1\n");
    assert!(e.contains("need at least two rows"), "{e}");
    let e = err("time [s],a\n0,1\n0,2\n");
    assert!(e.contains("not positive"), "{e}");
}

/// Every row of a CSV read in blocks of `block` rows, NaN compared as one value.
fn rows_bits(mut r: csvfile::CsvReader, block: usize) -> Result<Vec<Vec<u64>>, String> {
    let nc = r.channels().len();
    let mut data = vec![Vec::new(); nc];
    let mut out = vec![Vec::new(); nc];
    let bits = |v: f64| if v.is_nan() { u64::MAX } else { v.to_bits() };
    while r.read_block(&mut out, block).map_err(|e| e.to_string())? > 0 {
        for (d, o) in data.iter_mut().zip(&out) {
            d.extend(o.iter().map(|&v| bits(v)));
        }
    }
    Ok(data)
}

#[test]
fn long_file_reads_like_the_csv_crate_across_block_boundaries() {
    // ~9 MiB, so lines straddle the reader's 4 MiB blocks: LF and CRLF, blank lines, blanks
    // around cells, NaN and empty cells, exponents, long and short times; near the end a quoted
    // cell hands the rest of the file to the csv crate. Read by the plain-line reader and by
    // the crate alone: the same values, and the same error for a broken copy.
    let mut st = 11u64;
    let mut rnd = || {
        st = st.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        st >> 16
    };
    let mut text = String::from("time [s],a [MPa],b [kN]\n");
    let rows = 260_000;
    for i in 0..rows {
        let t = i as f64 * 0.002;
        let cell = |r: u64| match r % 16 {
            0 => "NaN".to_string(),
            1 => String::new(),
            2 => format!("{:e}", (r as f64 - 3e4) * 1.37e-3),
            3 => format!(" {}\t", r as f64 / 7.0),
            4 => format!("{}", -((r % 1000) as f64)),
            _ => format!("{}", ((r % 200_000) as f64 - 1e5) as f32 as f64 / 3.0),
        };
        let (a, b) = (cell(rnd()), cell(rnd()));
        let quoted = i == rows - 100;
        text.push_str(&format!("{t},{a},{}", if quoted { format!("\"{b}\"") } else { b }));
        text.push_str(match rnd() % 23 {
            0 => "\r\n",
            1 => "\n\n",
            _ => "\n",
        });
    }
    assert!(text.len() > 2 * (4 << 20), "{} bytes", text.len());
    let p = tmp("long.csv");
    std::fs::write(&p, &text).unwrap();
    for block in [1, 977, 1 << 16] {
        let plain = rows_bits(csvfile::CsvReader::open(&p).unwrap(), block).unwrap();
        let by_crate = rows_bits(csvfile::CsvReader::open_crate_only(&p).unwrap(), block).unwrap();
        assert_eq!(plain[0].len(), rows, "block {block}");
        assert!(plain == by_crate, "block {block}: the plain-line reader differs from the csv crate");
    }
    // A time that breaks the sampling past the first block boundary: the same message both ways.
    let t = 200_001.0 * 0.002;
    let (good, late) = (format!("\n{t},"), format!("{}", t + 0.001));
    let bad = text.replacen(&good, &format!("\n{late},"), 1);
    assert_ne!(bad, text);
    std::fs::write(&p, &bad).unwrap();
    let plain = rows_bits(csvfile::CsvReader::open(&p).unwrap(), 1 << 16).unwrap_err();
    let by_crate = rows_bits(csvfile::CsvReader::open_crate_only(&p).unwrap(), 1 << 16).unwrap_err();
    assert_eq!(plain, by_crate);
    assert!(plain.contains(&format!("time {late} s breaks uniform sampling")), "{plain}");
}
