//! HTML pages of `railrig fatigue --html` and `railrig compare --html`, built with
//! [`crate::report`].
use super::compare::Comparison;
use super::evaluate::Evaluation;
use crate::report::svg::{Axis, BarPlot, LinePlot};
use crate::report::{num, Report, Table};
use signals::TimeHistory;

/// The comparison page: summary table, RMS error per channel, then per channel the time-history
/// and PSD overlays (`a` the reference, `b` the response, as compared).
pub fn compare_report(
    title: &str,
    cmp: &Comparison,
    a: (&str, &TimeHistory),
    b: (&str, &TimeHistory),
    pairs: &[(usize, usize)],
) -> Report {
    let mut t = Table::new(&["channel", "unit", "RMS A", "RMS B", "RMS error", "band RMS error", "peak error"])
        .caption(format!("RMS errors with the mean removed; control band {}–{} Hz", cmp.band.0, cmp.band.1));
    for c in &cmp.channels {
        t.push(vec![
            c.name.clone(),
            c.unit.clone(),
            num(c.rms_a, 4),
            num(c.rms_b, 4),
            num(c.rms_error, 4),
            num(c.rms_error_band, 4),
            num(c.peak_error, 4),
        ]);
    }
    let mut d = Table::new(&["channel", "S-N", "damage A", "damage B", "ratio B/A"])
        .caption(format!("Damage ratio (residue {:?})", cmp.residue));
    for c in &cmp.channels {
        for r in &c.damage {
            d.push(vec![c.name.clone(), r.sn.clone(), num(r.damage_a, 4), num(r.damage_b, 4), num(r.ratio, 4)]);
        }
    }
    let names: Vec<&str> = cmp.channels.iter().map(|c| c.name.as_str()).collect();
    let err = BarPlot::new("RMS error per channel", &names, Axis::linear("RMS error [1]"))
        .group("full band", &cmp.channels.iter().map(|c| c.rms_error).collect::<Vec<_>>())
        .group(
            format!("{}–{} Hz", cmp.band.0, cmp.band.1),
            &cmp.channels.iter().map(|c| c.rms_error_band).collect::<Vec<_>>(),
        );
    let mut r = Report::new(title)
        .text(format!("A = {} (reference), B = {}; {} samples at {} s compared.", a.0, b.0, cmp.samples, cmp.dt))
        .section("Summary")
        .table(t)
        .table(d)
        .plot(&err);
    for (c, &(i, j)) in cmp.channels.iter().zip(pairs) {
        let n = cmp.samples;
        let unit = if c.unit.is_empty() { String::new() } else { format!(" [{}]", c.unit) };
        r = r.section(format!("Channel {}", c.name)).plot(
            &LinePlot::new(
                format!("{}: time history", c.name),
                Axis::linear("time [s]"),
                Axis::linear(format!("{}{unit}", c.name)),
            )
            .sampled(format!("A: {}", a.0), cmp.dt, &a.1.data[i][..n])
            .sampled(format!("B: {}", b.0), cmp.dt, &b.1.data[j][..n]),
        );
        if let (Some(pa), Some(pb)) = (&c.psd_a, &c.psd_b) {
            let f = pa.freqs();
            let psd_unit = if c.unit.is_empty() { "1/Hz".to_string() } else { format!("{}²/Hz", c.unit) };
            r = r.plot(
                &LinePlot::new(
                    format!("{}: PSD (Welch, Δf = {} Hz)", c.name, num(pa.df, 3)),
                    Axis::log("frequency [Hz]"),
                    Axis::log(format!("PSD [{psd_unit}]")),
                )
                .series(format!("A: {}", a.0), &f[1..], &pa.psd[1..])
                .series(format!("B: {}", b.0), &f[1..], &pb.psd[1..]),
            );
        }
    }
    r
}

/// Whole passes without decimals.
fn passes(n: f64) -> String {
    if n.fract() == 0.0 && n.abs() < 1e15 {
        format!("{n:.0}")
    } else {
        num(n, 6)
    }
}

/// The fatigue evaluation page: mileage and test time, equivalent mileage per point, damage per
/// gauge, the blocks and the alarms.
pub fn fatigue_report(title: &str, e: &Evaluation) -> Report {
    let summary = Table::new(&["quantity", "value"])
        .row(&["target mileage [km]", &num(e.target_km, 4)])
        .row(&["passes", &passes(e.passes)])
        .row(&["nominal mileage [km]", &num(e.nominal_km, 4)])
        .row(&["test time [h]", &num(e.test_time_h, 4)])
        .row(&["playback speed", &num(e.speed, 3)])
        .row(&["least equivalent mileage [km]", &e.min_equivalent_km.map_or("–".into(), |v| num(v, 4))])
        .row(&["at point", e.min_point.as_deref().unwrap_or("–")])
        .row(&["alarm events per pass set", &e.alarm_events.to_string()]);
    let mut pts = Table::new(&[
        "point",
        "S-N",
        "code",
        "allowable D",
        "test damage",
        "equivalent km",
        "ratio",
        "life [km]",
        "utilisation",
    ])
    .caption("Equivalent mileage per measuring point");
    for p in &e.points {
        pts.push(vec![
            p.name.clone(),
            p.sn.clone(),
            p.code.unwrap_or("–").to_string(),
            p.allowable.map_or("–".into(), |v| num(v, 2)),
            num(p.test_damage, 4),
            num(p.equivalent_km, 4),
            num(p.mileage_ratio, 4),
            p.life_km.map_or("–".into(), |v| num(v, 4)),
            p.utilisation.map_or("–".into(), |v| num(v, 4)),
        ]);
    }
    let mut r = Report::new(title).section("Test").table(summary).section("Measuring points").table(pts);
    for b in &e.blocks {
        let names: Vec<&str> = b.channels.iter().map(|c| c.name.as_str()).collect();
        let mut bars = BarPlot::new(format!("{}: damage per gauge", b.name), &names, Axis::log("damage per pass [1]"))
            .group("line record", &b.channels.iter().map(|c| c.damage_line).collect::<Vec<_>>())
            .group("rig pass", &b.channels.iter().map(|c| c.damage_rig).collect::<Vec<_>>());
        if b.channels.iter().all(|c| c.damage_target.is_some()) {
            bars = bars.group(
                "compressed target",
                &b.channels.iter().map(|c| c.damage_target.unwrap_or(f64::NAN)).collect::<Vec<_>>(),
            );
        }
        let mut t = Table::new(&["point", "line", "target", "rig pass", "retention", "replication", "rig / line"])
            .caption(format!(
                "{}: {} km per pass ({}), {} passes, {} s per pass played",
                b.name,
                num(b.km_per_pass, 5),
                b.km_from,
                passes(b.passes),
                num(b.pass_time_s, 5)
            ));
        for c in &b.channels {
            let o = |v: Option<f64>| v.map_or("–".into(), |x| num(x, 4));
            t.push(vec![
                c.name.clone(),
                num(c.damage_line, 4),
                o(c.damage_target),
                num(c.damage_rig, 4),
                o(c.retention),
                o(c.replication),
                num(c.rig_over_line, 4),
            ]);
        }
        r = r.section(format!("Block {}", b.name)).table(t).plot(&bars);
        let mut al =
            Table::new(&["channel", "rises", "what", "active [s]", "first [s]"]).caption("Limit alarms in one pass");
        for a in &b.alarms {
            al.push(vec![
                a.channel.clone(),
                a.rises.to_string(),
                a.what.join(", "),
                num(a.active_s, 4),
                a.events.first().map_or("–".into(), |ev| num(ev.t_s, 5)),
            ]);
        }
        for l in &b.limits {
            al.push(vec![
                l.channel.clone(),
                l.exceedances.to_string(),
                format!("|x| > {}", num(l.limit, 4)),
                num(l.over_s, 4),
                l.first_t_s.map_or("–".into(), |t| num(t, 5)),
            ]);
        }
        if !al.rows.is_empty() {
            r = r.table(al);
        }
    }
    for n in &e.notes {
        r = r.text(n.clone());
    }
    r
}
