//! RPC III: the real nCode file against its stored statistics, byte-exact round trips, and clear
//! errors for broken files.
use signals::rpc3::{self, DataType, Endian, Padding, WriteOptions};
use signals::{BlockSource, ChannelInfo, FileError, TimeHistory};
use std::path::{Path, PathBuf};

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/rpc3/SignalExample.rsp")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("signals-rpc3-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// Agreement to `digits` significant digits.
fn close(a: f64, b: f64, digits: i32) -> bool {
    (a - b).abs() <= 0.5 * 10f64.powi(1 - digits) * b.abs().max(1e-300)
}

#[test]
fn ncode_fixture_matches_stored_statistics() {
    let (th, h) = rpc3::read(&fixture()).unwrap();
    assert_eq!(th.channels.len(), 5);
    assert_eq!(th.len(), 2048);
    assert_eq!(th.dt, 0.004);
    assert_eq!(th.channels[1], ChannelInfo::new("ACC_76zGlob", "m/s^2"));
    assert_eq!(h.num_header_blocks, 18);
    for c in 0..5 {
        let stat: Vec<f64> = h
            .get(&format!("NCODE_STAT1_CHAN_{}", c + 1))
            .unwrap()
            .split(',')
            .map(|s| s.trim().parse().unwrap())
            .collect();
        let scale: f64 = h.get(&format!("SCALE.CHAN_{}", c + 1)).unwrap().trim().parse().unwrap();
        let x = &th.data[c];
        let n = x.len() as f64;
        let max = x.iter().cloned().fold(f64::MIN, f64::max);
        let min = x.iter().cloned().fold(f64::MAX, f64::min);
        let mean = x.iter().sum::<f64>() / n;
        let std = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        let rms = (x.iter().map(|v| v * v).sum::<f64>() / n).sqrt();
        // nCode computed its statistics from the data before int16 quantisation: its stored
        // max is 32768·SCALE, one count above what int16 can hold (the file has 32767), and its
        // min sits within half a step of the decoded one. So the decoded statistics differ from
        // nCode's by the quantisation noise: e uniform in ±SCALE/2 (σ_e = SCALE/√12),
        // uncorrelated with the signal, moves the mean, std and rms of n samples each by a
        // random amount of sd σ_e/√n (for the std: cov(x, e)/σ_x). Mean and rms are ≫ that
        // sd here and agree to 6 significant digits; the std of channel 4 (9.13, σ_e/√n =
        // 3.0e-5) cannot: its deviation is −8.6e-5 (2.9 sd). Every statistic is held to 4 sd of
        // this model, and mean and rms to 6 significant digits as well.
        assert_eq!((max / scale).round(), 32767.0, "ch{c}: decoded max is not the int16 ceiling");
        assert!(close(stat[0], 32768.0 * scale, 6), "ch{c} stored max {} vs 32768·SCALE {}", stat[0], 32768.0 * scale);
        assert!((min - stat[1]).abs() <= 0.5 * scale, "ch{c} min {min} vs {} (half a step {})", stat[1], 0.5 * scale);
        let sd = scale / (12.0 * n).sqrt();
        for (what, mine, theirs) in [("mean", mean, stat[2]), ("std", std, stat[3]), ("rms", rms, stat[4])] {
            let z = (mine - theirs) / sd;
            assert!(z.abs() <= 4.0, "ch{c} {what}: {mine} vs nCode {theirs}: {z:.2} sd of the quantisation noise");
        }
        assert!(close(mean, stat[2], 6), "ch{c} mean {mean} vs {}", stat[2]);
        assert!(close(rms, stat[4], 6), "ch{c} rms {rms} vs {}", stat[4]);
    }
}

#[test]
fn ncode_fixture_round_trips_byte_exact() {
    let (th, h) = rpc3::read(&fixture()).unwrap();
    let out = tmp("fixture_copy.rsp");
    rpc3::write_with_header(&out, &th, &WriteOptions::int16(), Some(&h)).unwrap();
    assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(fixture()).unwrap());
}

fn synthetic(n: usize, nch: usize) -> TimeHistory {
    let data = (0..nch)
        .map(|c| (0..n).map(|i| (i as f64 * 0.013 * (c + 1) as f64).sin() * 100.0 + c as f64 * 7.0).collect())
        .collect();
    let ch = (0..nch).map(|c| ChannelInfo::new(format!("ch{c}"), "MPa")).collect();
    TimeHistory::new(0.002, ch, data).unwrap()
}

#[test]
fn write_read_write_is_byte_exact_for_every_variant() {
    // 5000 samples: not a whole number of frames or groups, so the last group is padded.
    let th = synthetic(5000, 3);
    for dt in [DataType::Int16, DataType::Float32] {
        for endian in [Endian::Little, Endian::Big] {
            for padding in [Padding::LastValue, Padding::Zero] {
                let opts = WriteOptions {
                    data_type: dt,
                    endian,
                    padding,
                    pts_per_frame: 512,
                    pts_per_group: 1024,
                    ..WriteOptions::int16()
                };
                let a = tmp("a.rsp");
                let b = tmp("b.rsp");
                rpc3::write(&a, &th, &opts).unwrap();
                let (back, h) = rpc3::read(&a).unwrap();
                // The record ends inside a frame: FRAMES counts whole frames and the true length
                // comes back from its own key.
                assert_eq!(back.len(), 5000);
                assert_eq!(h.get("FRAMES").map(str::trim), Some("10"));
                assert_eq!(h.get(rpc3::SAMPLES_KEY).map(str::trim), Some("5000"));
                for c in 0..3 {
                    let tol = if dt == DataType::Int16 {
                        h.get(&format!("SCALE.CHAN_{}", c + 1)).unwrap().trim().parse::<f64>().unwrap() * 0.5
                    } else {
                        1e-4
                    };
                    for i in 0..5000 {
                        assert!((back.data[c][i] - th.data[c][i]).abs() <= tol);
                    }
                }
                rpc3::write_with_header(&b, &back, &opts, Some(&h)).unwrap();
                assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap(), "{dt:?} {endian:?} {padding:?}");
            }
        }
    }
}

#[test]
fn sample_count_survives_round_trip() {
    for n in [1usize, 101, 1023, 1024, 1025, 2048, 3001] {
        let th = synthetic(n, 2);
        for opts in [WriteOptions::float32(), WriteOptions::int16()] {
            let a = tmp("count.rsp");
            rpc3::write(&a, &th, &opts).unwrap();
            let (back, h) = rpc3::read(&a).unwrap();
            assert_eq!(back.len(), n, "{n} samples, {:?}", opts.data_type);
            // Whole frames on disk (what other RPC III readers see), the key only when needed.
            let frames: usize = h.get("FRAMES").unwrap().trim().parse().unwrap();
            assert_eq!(frames, n.div_ceil(1024));
            assert_eq!(h.get(rpc3::SAMPLES_KEY).is_some(), n % 1024 != 0, "{n}");
            assert_eq!(std::fs::metadata(&a).unwrap().len() as usize % 512, 0);
            if opts.data_type == DataType::Float32 {
                for c in 0..2 {
                    assert!(back.data[c].iter().zip(&th.data[c]).all(|(b, x)| *b == *x as f32 as f64));
                }
            }
        }
    }
    // The key must agree with FRAMES: 101 samples claimed with FRAMES = 2 (needs 1025..=2048).
    let th = synthetic(1500, 1);
    let a = tmp("count_bad.rsp");
    rpc3::write(&a, &th, &WriteOptions::float32()).unwrap();
    let mut b = std::fs::read(&a).unwrap();
    set_record(&mut b, rpc3::SAMPLES_KEY, "101");
    let e = err_of(&b, "count_bad2.rsp");
    assert!(e.contains("RAILRIG_SAMPLES: 101 samples do not fit FRAMES = 2"), "{e}");
    set_record(&mut b, rpc3::SAMPLES_KEY, "x");
    let e = err_of(&b, "count_bad3.rsp");
    assert!(e.contains("cannot parse value 'x'"), "{e}");
}

#[test]
fn streaming_reader_blocks_equal_whole_read() {
    let th = synthetic(10_000, 2);
    let a = tmp("stream.rsp");
    rpc3::write(&a, &th, &WriteOptions::float32()).unwrap();
    let whole = TimeHistory::read(&a).unwrap();
    let mut r = rpc3::Rpc3Reader::open(&a).unwrap();
    let mut got = vec![Vec::new(); 2];
    let mut block = vec![Vec::new(); 2];
    while r.read_block(&mut block, 777).unwrap() > 0 {
        assert!(block[0].len() <= 777);
        for c in 0..2 {
            got[c].extend_from_slice(&block[c]);
        }
    }
    assert_eq!(got, whole.data);
}

fn err_of(bytes: &[u8], name: &str) -> String {
    let p = tmp(name);
    std::fs::write(&p, bytes).unwrap();
    match rpc3::Rpc3Reader::open(&p) {
        Ok(_) => panic!("{name}: accepted"),
        Err(e) => {
            assert!(matches!(e, FileError::Rpc3 { .. } | FileError::Io { .. }));
            e.to_string()
        }
    }
}

fn set_record(bytes: &mut [u8], key: &str, value: &str) {
    for r in 0..bytes.len() / 128 {
        let rec = &mut bytes[r * 128..(r + 1) * 128];
        let k: Vec<u8> = rec[..32].iter().cloned().take_while(|&b| b != 0).collect();
        if k == key.as_bytes() {
            rec[32..].fill(0);
            rec[32..32 + value.len()].copy_from_slice(value.as_bytes());
            return;
        }
    }
    panic!("no key {key}");
}

#[test]
fn broken_files_give_clear_errors() {
    let good = std::fs::read(fixture()).unwrap();
    let e = err_of(&good[..good.len() - 100], "trunc.rsp");
    assert!(e.contains("truncated") && e.contains("29596"), "{e}");
    let e = err_of(&good[..300], "tiny.rsp");
    assert!(e.contains("shorter than one 512-byte header block"), "{e}");
    let mut b = good.clone();
    set_record(&mut b, "NUM_HEADER_BLOCKS", "9000");
    let e = err_of(&b, "bighead.rsp");
    assert!(e.contains("NUM_HEADER_BLOCKS = 9000"), "{e}");
    let mut b = good.clone();
    set_record(&mut b, "FORMAT", "BINARY_VAX");
    let e = err_of(&b, "format.rsp");
    assert!(e.contains("key FORMAT: unknown value 'BINARY_VAX'"), "{e}");
    let mut b = good.clone();
    set_record(&mut b, "CHANNELS", "6");
    let e = err_of(&b, "channels.rsp");
    assert!(e.contains("the header implies"), "{e}");
    let mut b = good.clone();
    set_record(&mut b, "PTS_PER_GROUP", "1000");
    let e = err_of(&b, "ppg.rsp");
    assert!(e.contains("PTS_PER_GROUP = 1000"), "{e}");
    let mut b = good.clone();
    set_record(&mut b, "DELTA_T", "abc");
    let e = err_of(&b, "dt.rsp");
    assert!(e.contains("key DELTA_T: cannot parse value 'abc'"), "{e}");
    let mut b = good.clone();
    set_record(&mut b, "NUM_PARAMS", "100");
    let e = err_of(&b, "params.rsp");
    assert!(e.contains("NUM_PARAMS = 100 does not fit"), "{e}");
    let mut b = good.clone();
    b.extend_from_slice(&[0; 512]);
    let e = err_of(&b, "long.rsp");
    assert!(e.contains("the header implies 29696"), "{e}");
    let e = err_of(b"hello world, this is not an RPC file at all".repeat(20).as_slice(), "text.rsp");
    assert!(e.contains("not an RPC III file"), "{e}");
}
