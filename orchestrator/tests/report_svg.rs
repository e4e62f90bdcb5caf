//! The report's SVG writer and page builder through the public API: log-axis ticks where the
//! decades are, one path per series and one legend entry per series, one bar per value, the
//! paper-like page with sections, plots and tables, and escaping.
use railrig::report::svg::{Axis, BarPlot, Figure, LinePlot, Map, Scale};
use railrig::report::{Report, Table};

/// The `attr="…"` values of every element `tag` whose class is `class`.
fn attrs(svg: &str, class: &str, attr: &str) -> Vec<String> {
    svg.split('<')
        .filter(|e| e.contains(&format!("class=\"{class}\"")))
        .filter_map(|e| {
            let k = e.find(&format!(" {attr}=\""))? + attr.len() + 3;
            Some(e[k..k + e[k..].find('"')?].to_string())
        })
        .collect()
}

#[test]
fn a_log_log_psd_plot() {
    let f: Vec<f64> = (1..=400).map(|k| k as f64 * 0.125).collect();
    let p1: Vec<f64> = f.iter().map(|f| 1e-2 / (1.0 + f * f)).collect();
    let p2: Vec<f64> = f.iter().map(|f| 2e-2 / (1.0 + f * f)).collect();
    let plot = LinePlot::new("PSD", Axis::log("frequency [Hz]"), Axis::log("PSD [MPa²/Hz]"))
        .series("target", &f, &p1)
        .series("response", &f, &p2);
    let svg = plot.to_svg();
    assert!(svg.starts_with("<svg") && svg.ends_with("</svg>"));
    // x from 0.125 to 50 Hz: decades 1e-1 … 1e2 fitted, labelled 1e-1, 1e0, 1e1, 1e2.
    let labels: Vec<String> = svg
        .split("class=\"tick-label\"")
        .skip(1)
        .map(|s| s[s.find('>').unwrap() + 1..s.find('<').unwrap()].to_string())
        .collect();
    for l in ["1e-1", "1e0", "1e1", "1e2", "1e-6", "1e-2"] {
        assert!(labels.iter().any(|x| x == l), "{l} missing in {labels:?}");
    }
    // Ticks are evenly spaced on a log axis: 1e0 sits a third of the way from 1e-1 to 1e2.
    let xs: Vec<f64> = attrs(&svg, "tick x-tick", "x1").iter().map(|v| v.parse().unwrap()).collect();
    assert_eq!(xs.len(), 4);
    let step = xs[1] - xs[0];
    assert!(xs.windows(2).all(|w| (w[1] - w[0] - step).abs() < 0.11), "{xs:?}");
    assert_eq!(attrs(&svg, "series", "data-name"), vec!["target", "response"]);
    assert_eq!(svg.matches("class=\"legend-item\"").count(), 2);
    let m = Map { scale: Scale::Log, lo: 0.1, hi: 100.0, p0: 0.0, p1: 300.0 };
    assert!((m.px(1.0).unwrap() - 100.0).abs() < 1e-9);
}

#[test]
fn long_series_are_reduced_and_bars_counted() {
    let y: Vec<f64> = (0..630_000).map(|i| (i as f64 * 1e-3).sin() * 50.0).collect();
    let svg = LinePlot::new("SZ121", Axis::linear("time [s]"), Axis::linear("σ [MPa]"))
        .sampled("response", 0.002, &y)
        .to_svg();
    assert!(svg.len() < 200_000, "a 630 000-sample series takes {} bytes", svg.len());
    let bars = BarPlot::new("damage per gauge", &["SH1", "SZ02", "SZ122", "SZ121"], Axis::log("damage [1]"))
        .group("test", &[8.66e-8, 4.63e-5, 2.95e-5, 5.73e-5])
        .group("D-P model", &[1.07e-9, 6.62e-5, 4.63e-5, 5.13e-5])
        .group("mass element model", &[1.97e-9, 5.98e-5, 3.25e-5])
        .to_svg();
    assert_eq!(bars.matches("class=\"bar\"").count(), 11);
    // On the log axis the 1e-9 … 1e-4 decades are fitted around the values.
    assert!(bars.contains(">1e-9<") && bars.contains(">1e-4<"));
}

#[test]
fn a_paper_like_page() {
    let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
    let page = Report::new("C70E <fatigue> test")
        .section("Compression (Table 2)")
        .table(
            Table::new(&["threshold [MPa]", "before [h]", "after [h]", "ratio"])
                .row(&["23", "44.1", "0.792", "1.80%"])
                .row(&["29", "44.1", "0.352", "0.80%"]),
        )
        .section("Error per pass")
        .plot(
            &LinePlot::new("RMS error per pass", Axis::linear("pass"), Axis::linear("RMS error [1]"))
                .series("AZN11", &[1.0, 2.0, 3.0], &[0.3, 0.12, 0.05])
                .dashed("limit", &[1.0, 3.0], &[0.06, 0.06]),
        )
        .plot(
            &LinePlot::new("B1", Axis::linear("t [s]"), Axis::linear("a [m/s²]"))
                .series("target", &t, &t)
                .series("achieved", &t, &t),
        )
        .text("x < y & z");
    assert_eq!(page.plots(), 2);
    let h = page.render();
    assert!(
        h.starts_with("<!DOCTYPE html>")
            && h.contains("<h1>C70E &lt;fatigue&gt; test</h1>")
            && h.contains("x &lt; y &amp; z")
    );
    assert_eq!(h.matches("<svg").count(), 2);
    assert_eq!(h.matches("<tr>").count(), 3);
    assert!(h.contains("stroke-dasharray"));
    let p = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("railrig_report.html");
    page.write(&p).unwrap();
    assert_eq!(std::fs::read_to_string(&p).unwrap(), h);
    assert!(page
        .write(std::path::Path::new("/nonexistent/dir/x.html"))
        .unwrap_err()
        .contains("/nonexistent/dir/x.html"));
}
