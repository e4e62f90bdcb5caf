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
