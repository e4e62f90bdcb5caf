//! One streamed pass over a time-history file: Miner damage of the measuring points on their S-N
//! curves, the distance the record covers, and the rig's limit alarms — in bounded memory, so a
//! 44 h line record is read once.
use signals::rainflow::{Counter, Cycle, CycleSink, Residue};
use signals::sn::{Damage, SnCurve};
use signals::ChannelInfo;

/// Where the distance of a record comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum Distance {
    /// An odometer channel (unit km or m): last − first sample.
    Channel(String),
    /// A speed channel (unit km/h or m/s), integrated (trapezoid rule).
    Speed(String),
    /// Not from the record (the case's mean speed × duration, or nothing).
    None,
}

/// Which channels carry alarm bits and which force limits the response is checked against.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AlarmRule {
    /// Alarm channels by name; `None`: every channel named `alarm` or ending in `.alarm`
    /// (the actuator FMU's output as the master records it).
    pub channels: Option<Vec<String>>,
    /// (channel, largest allowed |value|) pairs, e.g. actuator forces \[N\].
    pub limits: Vec<(String, f64)>,
}

/// Meaning of the actuator FMU's alarm bits (docs/actuator.md); other bits are named by number.
pub(crate) const ALARM_BITS: [(i64, &str); 3] = [(1, "force limit"), (2, "travel limit"), (4, "end stop")];

/// Names of the bits set in `bits`.
pub(crate) fn alarm_names(bits: i64) -> Vec<String> {
    (0..63)
        .map(|k| 1i64 << k)
        .filter(|b| bits & b != 0)
        .map(|b| ALARM_BITS.iter().find(|(v, _)| *v == b).map_or(format!("bit {b}"), |(_, n)| n.to_string()))
        .collect()
}

/// A rise of alarm bits.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub(crate) struct AlarmEvent {
    pub(crate) t_s: f64,
    /// Bits that rose at this sample.
    pub(crate) bits: i64,
    pub(crate) what: Vec<String>,
}

/// Events listed per alarm channel (the counts cover all of them).
pub(crate) const MAX_EVENTS: usize = 100;

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AlarmChannel {
    pub channel: String,
    /// Rising edges of any bit.
    pub rises: u64,
    /// Union of every bit seen.
    pub(crate) bits_seen: i64,
    pub what: Vec<String>,
    /// Samples with any bit set, as time \[s\].
    pub active_s: f64,
    /// The first `MAX_EVENTS` rises.
    pub(crate) events: Vec<AlarmEvent>,
}

/// A limit channel's exceedance of its limit.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LimitCheck {
    pub channel: String,
    pub limit: f64,
    pub peak: f64,
    /// Stretches above the limit.
    pub exceedances: u64,
    pub over_s: f64,
    pub(crate) first_t_s: Option<f64>,
}

/// What one pass over a file found.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RecordScan {
    pub(crate) channels: Vec<ChannelInfo>,
    pub(crate) dt: f64,
    pub(crate) samples: u64,
    /// `damage[j][k]`: point j on curve k.
    pub(crate) damage: Vec<Vec<f64>>,
    /// Σ count of the cycles of point j.
    pub(crate) cycles: Vec<f64>,
    /// Distance covered [km] (None when `Distance::None`).
    pub(crate) distance_km: Option<f64>,
    pub(crate) alarms: Vec<AlarmChannel>,
    pub(crate) limits: Vec<LimitCheck>,
}

impl RecordScan {
    pub(crate) fn duration_s(&self) -> f64 {
        self.samples as f64 * self.dt
    }
}

/// A measuring point: channel name and the curves its damage is evaluated on.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Point {
    pub(crate) channel: String,
    pub(crate) curves: Vec<SnCurve>,
}

struct Sinks<'a>(&'a mut [Damage]);
impl CycleSink for Sinks<'_> {
    fn cycle(&mut self, c: Cycle) {
        for d in self.0.iter_mut() {
            d.cycle(c);
        }
    }
}

fn find(chans: &[ChannelInfo], name: &str, file: &str) -> Result<usize, String> {
    chans.iter().position(|c| c.name == name).ok_or_else(|| {
        format!(
            "{file}: no channel named '{name}' (channels: {})",
            chans.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ")
        )
    })
}

/// Is this channel an alarm channel under `rule`?
pub(crate) fn is_alarm(rule: &AlarmRule, name: &str) -> bool {
    match &rule.channels {
        Some(list) => list.iter().any(|n| n == name),
        None => name == "alarm" || name.ends_with(".alarm"),
    }
}

fn km_factor(unit: &str, speed: bool) -> Option<f64> {
    let u = unit.trim();
    if speed {
        match u {
            "km/h" | "kph" => Some(1.0 / 3600.0),
            "m/s" => Some(1e-3),
            _ => None,
        }
    } else {
        match u {
            "km" => Some(1.0),
            "m" => Some(1e-3),
            _ => None,
        }
    }
}

struct AlarmState {
    ch: usize,
    prev: i64,
    out: AlarmChannel,
}

struct LimitState {
    ch: usize,
    over: bool,
    out: LimitCheck,
}

/// Reads `src` to its end. `file` names it in errors. Damage is counted with `residue` (Repeat:
/// the residue closed by repetition, `signals::rainflow::close_by_repetition`: the damage one pass
/// adds to the drive played again and again).
pub(crate) fn scan(
    src: &mut dyn signals::BlockSource,
    file: &str,
    points: &[Point],
    residue: Residue,
    distance: &Distance,
    alarms: &AlarmRule,
) -> Result<RecordScan, String> {
    let chans = src.channels().to_vec();
    let dt = src.dt();
    let idx: Vec<usize> = points.iter().map(|p| find(&chans, &p.channel, file)).collect::<Result<_, _>>()?;
    let dist = match distance {
        Distance::Channel(n) | Distance::Speed(n) => {
            let c = find(&chans, n, file)?;
            let speed = matches!(distance, Distance::Speed(_));
            let f = km_factor(&chans[c].unit, speed).ok_or_else(|| {
                format!(
                    "{file}: {} channel '{n}' has unit '{}'; expected {}",
                    if speed { "speed" } else { "distance" },
                    chans[c].unit,
                    if speed { "km/h or m/s" } else { "km or m" }
                )
            })?;
            Some((c, f))
        }
        Distance::None => None,
    };
    let mut alarm_st: Vec<AlarmState> = Vec::new();
    if let Some(list) = &alarms.channels {
        for n in list {
            find(&chans, n, file)?;
        }
    }
    for (c, ch) in chans.iter().enumerate() {
        if is_alarm(alarms, &ch.name) {
            alarm_st.push(AlarmState {
                ch: c,
                prev: 0,
                out: AlarmChannel {
                    channel: ch.name.clone(),
                    rises: 0,
                    bits_seen: 0,
                    what: vec![],
                    active_s: 0.0,
                    events: vec![],
                },
            });
        }
    }
    let mut limit_st: Vec<LimitState> = alarms
        .limits
        .iter()
        .map(|(n, lim)| {
            Ok(LimitState {
                ch: find(&chans, n, file)?,
                over: false,
                out: LimitCheck {
                    channel: n.clone(),
                    limit: *lim,
                    peak: 0.0,
                    exceedances: 0,
                    over_s: 0.0,
                    first_t_s: None,
                },
            })
        })
        .collect::<Result<_, String>>()?;
    let mut counters: Vec<Counter> = points.iter().map(|_| Counter::new(0.0)).collect();
    let mut sinks: Vec<Vec<Damage>> =
        points.iter().map(|p| p.curves.iter().map(|c| Damage::new(c.clone(), None)).collect()).collect();
    let mut block = vec![Vec::new(); chans.len()];
    let mut n: u64 = 0;
    let (mut first, mut last, mut integral, mut prev_v) = (f64::NAN, f64::NAN, 0.0, f64::NAN);
    loop {
        let got = src.read_block(&mut block, 1 << 16).map_err(|e| e.to_string())?;
        if got == 0 {
            break;
        }
        for (k, &c) in idx.iter().enumerate() {
            if let Some(bad) = block[c].iter().position(|v| !v.is_finite()) {
                return Err(format!(
                    "{file}: channel {} holds a non-finite value at t = {} s (preprocess the record first)",
                    chans[c].name,
                    (n + bad as u64) as f64 * dt
                ));
            }
            counters[k].push(&block[c], &mut Sinks(&mut sinks[k]));
        }
        if let Some((c, f)) = dist {
            for &v in &block[c] {
                if !v.is_finite() {
                    continue;
                }
                if first.is_nan() {
                    first = v;
                }
                last = v;
                if prev_v.is_finite() {
                    integral += 0.5 * (prev_v + v) * dt * f;
                }
                prev_v = v;
            }
        }
        for a in &mut alarm_st {
            for (i, v) in block[a.ch].iter().enumerate() {
                let bits = if v.is_finite() { v.round() as i64 } else { 0 };
                let risen = bits & !a.prev;
                if risen != 0 {
                    a.out.rises += 1;
                    if a.out.events.len() < MAX_EVENTS {
                        a.out.events.push(AlarmEvent {
                            t_s: (n + i as u64) as f64 * dt,
                            bits: risen,
                            what: alarm_names(risen),
                        });
                    }
                }
                if bits != 0 {
                    a.out.active_s += dt;
                }
                a.out.bits_seen |= bits;
                a.prev = bits;
            }
        }
        for l in &mut limit_st {
            for (i, v) in block[l.ch].iter().enumerate() {
                let a = v.abs();
                if a > l.out.peak {
                    l.out.peak = a;
                }
                let over = a > l.out.limit;
                if over {
                    l.out.over_s += dt;
                    if !l.over {
                        l.out.exceedances += 1;
                        l.out.first_t_s.get_or_insert((n + i as u64) as f64 * dt);
                    }
                }
                l.over = over;
            }
        }
        n += got as u64;
    }
    if n == 0 {
        return Err(format!("{file}: the record has no samples"));
    }
    for (c, s) in counters.into_iter().zip(sinks.iter_mut()) {
        c.finish(residue, &mut Sinks(s));
    }
    let distance_km = dist.map(|(_, f)| match distance {
        Distance::Speed(_) => integral,
        _ => (last - first) * f,
    });
    for a in &mut alarm_st {
        a.out.what = alarm_names(a.out.bits_seen);
    }
    Ok(RecordScan {
        channels: chans,
        dt,
        samples: n,
        damage: sinks.iter().map(|s| s.iter().map(Damage::total).collect()).collect(),
        cycles: sinks.iter().map(|s| s.first().map_or(0.0, |d| d.cycles)).collect(),
        distance_km,
        alarms: alarm_st.into_iter().map(|a| a.out).collect(),
        limits: limit_st.into_iter().map(|l| l.out).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use signals::history::MemorySource;
    use signals::TimeHistory;

    fn th(dt: f64, cols: Vec<(&str, &str, Vec<f64>)>) -> TimeHistory {
        let ch = cols.iter().map(|(n, u, _)| ChannelInfo::new(*n, *u)).collect();
        TimeHistory::new(dt, ch, cols.into_iter().map(|c| c.2).collect()).unwrap()
    }

    #[test]
    fn constant_amplitude_damage_by_hand() {
        // 1000 full cycles of range 100 MPa on Basquin 100 MPa @ 1e6, m = 3: D = 1000 / 1e6.
        // A triangle wave 0 → 100 → 0 …: closed by repetition every peak-valley pair is a cycle.
        let x: Vec<f64> = (0..=2000).map(|i| if i % 2 == 0 { 0.0 } else { 100.0 }).collect();
        let h = th(0.01, vec![("SZ1", "MPa", x)]);
        let p =
            [Point { channel: "SZ1".into(), curves: vec![SnCurve::basquin(100.0, 1e6, 3.0), SnCurve::en1993(71.0)] }];
        let s =
            scan(&mut MemorySource::new(&h), "t", &p, Residue::Repeat, &Distance::None, &AlarmRule::default()).unwrap();
        assert!((s.damage[0][0] - 1e-3).abs() < 1e-15, "{}", s.damage[0][0]);
        // EN 1993-1-9 cat. 71: 100 MPa is above the knee: N = 2e6 (71/100)^3.
        let n = 2e6 * (71.0f64 / 100.0).powi(3);
        assert!((s.damage[0][1] - 1000.0 / n).abs() < 1e-12 * 1000.0 / n);
        assert_eq!(s.cycles[0], 1000.0);
        assert_eq!(s.samples, 2001);
    }

    fn pass_sum(x: &[f64], mode: Residue, m: f64) -> f64 {
        let mut cycles: Vec<Cycle> = Vec::new();
        let mut c = Counter::new(0.0);
        c.push(x, &mut cycles);
        c.finish(mode, &mut cycles);
        signals::rainflow::sum_n_s_m(&cycles, m)
    }

    #[test]
    fn residue_closure_equals_the_growth_of_a_repeated_record() {
        // Quantised (ties!) irregular signals of 30 seeds and lengths, so records end and start in
        // every combination of directions; the damage a pass adds to a long repeated record,
        // D(K + 1 copies) − D(K copies), is the pass's damage with the residue closed by repetition.
        for seed in 0..30u64 {
            let mut s = 12345 + 7919 * seed;
            let n = 1500 + 37 * seed as usize;
            let x: Vec<f64> = (0..n)
                .map(|i| {
                    s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                    let r = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                    (40.0 * r + 30.0 * (i as f64 * 0.013 + seed as f64).sin()).round()
                })
                .collect();
            let rep = |k: usize| -> Vec<f64> { (0..k).flat_map(|_| x.iter().copied()).collect() };
            let pass = pass_sum(&x, Residue::Repeat, 3.0);
            // Counted as the `rainflow` package counts (ASTM, residue as half cycles).
            let grow = pass_sum(&rep(21), Residue::Half, 3.0) - pass_sum(&rep(20), Residue::Half, 3.0);
            assert!((grow - pass).abs() <= 1e-9 * pass, "seed {seed}: {grow} vs {pass}");
        }
        // A triangle wave of equal ranges: 1000 cycles per pass, not 2000.
        let tri: Vec<f64> = (0..=2000).map(|i| if i % 2 == 0 { 0.0 } else { 100.0 }).collect();
        assert_eq!(pass_sum(&tri, Residue::Repeat, 0.0), 1000.0);
    }

    #[test]
    fn distance_from_odometer_or_speed() {
        let n = 3601;
        let v: Vec<f64> = vec![72.0; n]; // km/h for one hour at dt = 1 s
        let s_m: Vec<f64> = (0..n).map(|i| 20.0 * i as f64).collect(); // m
        let h = th(1.0, vec![("v", "km/h", v), ("s", "m", s_m), ("x", "MPa", vec![0.0; n])]);
        let a = AlarmRule::default();
        let d = scan(&mut MemorySource::new(&h), "t", &[], Residue::Repeat, &Distance::Speed("v".into()), &a).unwrap();
        assert!((d.distance_km.unwrap() - 72.0).abs() < 1e-9);
        let d =
            scan(&mut MemorySource::new(&h), "t", &[], Residue::Repeat, &Distance::Channel("s".into()), &a).unwrap();
        assert!((d.distance_km.unwrap() - 72.0).abs() < 1e-9);
        let e = scan(&mut MemorySource::new(&h), "t", &[], Residue::Repeat, &Distance::Channel("x".into()), &a)
            .unwrap_err();
        assert!(e.contains("unit 'MPa'"), "{e}");
        let e = scan(&mut MemorySource::new(&h), "t", &[], Residue::Repeat, &Distance::Channel("odo".into()), &a)
            .unwrap_err();
        assert!(e.contains("no channel named 'odo'") && e.contains("v, s, x"), "{e}");
    }

    #[test]
    fn alarms_and_limits_are_reported() {
        let alarm = vec![0.0, 0.0, 1.0, 1.0, 3.0, 0.0, 4.0, 4.0, 0.0, 0.0];
        let force = vec![0.0, 5.0, 11.0, 12.0, 3.0, -15.0, 0.0, 0.0, 0.0, 0.0];
        let h = th(0.5, vec![("act_zl.alarm", "", alarm), ("act_zl.F", "N", force)]);
        let rule = AlarmRule { channels: None, limits: vec![("act_zl.F".into(), 10.0)] };
        let s = scan(&mut MemorySource::new(&h), "t", &[], Residue::Half, &Distance::None, &rule).unwrap();
        let a = &s.alarms[0];
        assert_eq!((a.rises, a.bits_seen), (3, 7));
        assert_eq!(a.events.iter().map(|e| (e.t_s, e.bits)).collect::<Vec<_>>(), vec![(1.0, 1), (2.0, 2), (3.0, 4)]);
        assert_eq!(a.events[1].what, vec!["travel limit"]);
        assert_eq!(a.active_s, 2.5); // five samples with a bit set
        let l = &s.limits[0];
        assert_eq!((l.exceedances, l.peak, l.over_s, l.first_t_s), (2, 15.0, 1.5, Some(1.0)));
    }

    #[test]
    fn non_finite_damage_channels_are_refused() {
        let h = th(0.1, vec![("SZ1", "MPa", vec![0.0, 1.0, f64::NAN, 2.0])]);
        let p = [Point { channel: "SZ1".into(), curves: vec![SnCurve::en1993(71.0)] }];
        let e = scan(&mut MemorySource::new(&h), "f.csv", &p, Residue::Repeat, &Distance::None, &AlarmRule::default())
            .unwrap_err();
        assert!(e.contains("f.csv") && e.contains("SZ1") && e.contains("t = 0.2"), "{e}");
    }
}
