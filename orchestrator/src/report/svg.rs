//! A small SVG plot writer: line plots (linear or logarithmic axes, several series, legend) and
//! grouped bar plots, as self-contained `<svg>` elements for the HTML report. No scripting, no
//! external fonts or styles: a browser renders them as they are.
//!
//! Long series (a 0.35 h pass at 500 Hz has 630 000 samples) are reduced to a min/max envelope per
//! pixel column before writing, so every peak stays visible and a plot stays a few hundred kB.
use std::fmt::Write;
use std::sync::atomic::{AtomicU64, Ordering};

/// Series colours (the matplotlib "tab10" cycle).
const PALETTE: [&str; 10] =
    ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"];
/// Decades a fitted log axis spans at most (values below are clipped at the bottom).
pub(crate) const MAX_DECADES: f64 = 10.0;
/// Approximate width of one character of the 12 px sans-serif labels [px] (for layout only).
const CHAR_W: f64 = 6.8;

/// How an axis maps values to pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    Linear,
    /// Base-10 logarithmic; only positive values are drawn.
    Log,
}

/// One axis: label (with its unit), scale and an optional fixed range (else fitted to the data).
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub(crate) label: String,
    pub(crate) scale: Scale,
    pub(crate) range: Option<(f64, f64)>,
}

impl Axis {
    pub fn linear(label: impl Into<String>) -> Self {
        Axis { label: label.into(), scale: Scale::Linear, range: None }
    }
    pub fn log(label: impl Into<String>) -> Self {
        Axis { label: label.into(), scale: Scale::Log, range: None }
    }
    /// Fixes the range instead of fitting it to the data.
    #[cfg(test)]
    pub(crate) fn range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some((lo, hi));
        self
    }
}

/// One named data series of a line plot.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Series {
    pub(crate) name: String,
    pub(crate) x: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(crate) dashed: bool,
}

/// Anything the report can draw.
pub trait Figure {
    fn title(&self) -> &str;
    fn to_svg(&self) -> String;
}

/// A line plot with one or more series.
#[derive(Debug, Clone, PartialEq)]
pub struct LinePlot {
    pub(crate) title: String,
    pub(crate) x: Axis,
    pub(crate) y: Axis,
    pub(crate) series: Vec<Series>,
    pub(crate) width: f64,
    pub(crate) height: f64,
}

impl LinePlot {
    pub fn new(title: impl Into<String>, x: Axis, y: Axis) -> Self {
        LinePlot { title: title.into(), x, y, series: Vec::new(), width: 760.0, height: 340.0 }
    }
    /// Adds a solid series; `x` and `y` are paired up to the shorter length.
    pub fn series(mut self, name: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        let n = x.len().min(y.len());
        self.series.push(Series { name: name.into(), x: x[..n].to_vec(), y: y[..n].to_vec(), dashed: false });
        self
    }
    /// Adds a dashed series (e.g. a limit or a reference line).
    pub fn dashed(mut self, name: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        self = self.series(name, x, y);
        if let Some(s) = self.series.last_mut() {
            s.dashed = true;
        }
        self
    }
    /// A series sampled every `dt` seconds from t = 0 (time histories).
    pub fn sampled(self, name: impl Into<String>, dt: f64, y: &[f64]) -> Self {
        let t: Vec<f64> = (0..y.len()).map(|i| i as f64 * dt).collect();
        self.series(name, &t, y)
    }
}

/// A bar plot: one bar per category and group, groups side by side (e.g. damage per gauge for
/// line record, target and rig response).
#[derive(Debug, Clone, PartialEq)]
pub struct BarPlot {
    pub(crate) title: String,
    pub(crate) categories: Vec<String>,
    pub(crate) y: Axis,
    /// (group name, one value per category).
    pub(crate) groups: Vec<(String, Vec<f64>)>,
    pub(crate) width: f64,
    pub(crate) height: f64,
}

impl BarPlot {
    pub fn new(title: impl Into<String>, categories: &[impl AsRef<str>], y: Axis) -> Self {
        BarPlot {
            title: title.into(),
            categories: categories.iter().map(|c| c.as_ref().to_string()).collect(),
            y,
            groups: Vec::new(),
            width: 760.0,
            height: 340.0,
        }
    }
    /// Adds a group; missing values (fewer than categories) draw no bar.
    pub fn group(mut self, name: impl Into<String>, values: &[f64]) -> Self {
        self.groups.push((name.into(), values.to_vec()));
        self
    }
}

/// Escapes text for XML content and attribute values.
pub(crate) fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

/// A value-to-pixel map of one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Map {
    pub scale: Scale,
    pub lo: f64,
    pub hi: f64,
    pub p0: f64,
    pub p1: f64,
}

impl Map {
    /// Pixel of value `v` (None for non-finite values and for v ≤ 0 on a log axis).
    pub fn px(&self, v: f64) -> Option<f64> {
        let (a, b, v) = match self.scale {
            Scale::Linear => (self.lo, self.hi, v),
            Scale::Log => {
                if v.is_nan() || v <= 0.0 {
                    return None;
                }
                (self.lo.log10(), self.hi.log10(), v.log10())
            }
        };
        if !v.is_finite() {
            return None;
        }
        Some(self.p0 + (v - a) / (b - a) * (self.p1 - self.p0))
    }
}

/// The range an axis shows: its fixed range, else the data's (finite, and positive on a log
/// axis), widened by `pad` of the span on a linear axis and to whole decades on a log axis.
pub(crate) fn fit_range(axis: &Axis, values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    if let Some((lo, hi)) = axis.range {
        if hi > lo && (axis.scale == Scale::Linear || lo > 0.0) {
            return (lo, hi);
        }
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        if v.is_finite() && (axis.scale == Scale::Linear || v > 0.0) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    match axis.scale {
        Scale::Linear => {
            if !lo.is_finite() {
                return (0.0, 1.0);
            }
            if hi == lo {
                let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
                return (lo - d, hi + d);
            }
            let d = pad * (hi - lo);
            (lo - d, hi + d)
        }
        Scale::Log => {
            if !lo.is_finite() {
                return (1.0, 10.0);
            }
            let (a, b) = (lo.log10().floor(), hi.log10().ceil());
            let b = if b <= a { a + 1.0 } else { b };
            // At most MAX_DECADES: a PSD's numerical floor (1e-30 …) would flatten what matters.
            let a = a.max(b - MAX_DECADES);
            (10f64.powf(a), 10f64.powf(b))
        }
    }
}

/// Tick positions and labels of a linear axis: steps of 1, 2 or 5 · 10^k, about `target` ticks.
pub(crate) fn linear_ticks(lo: f64, hi: f64, target: usize) -> Vec<(f64, String)> {
    let span = hi - lo;
    if !(span > 0.0 && span.is_finite()) {
        return vec![(lo, format_tick(lo, 1.0))];
    }
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw * 0.999).unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last)
        .map(|k| {
            // k·step, snapped to zero so no "-0" or 1e-17 appears.
            let v = k as f64 * step;
            let v = if v.abs() < step * 1e-9 { 0.0 } else { v };
            (v, format_tick(v, step))
        })
        .collect()
}

/// Label of a linear tick at `v` for tick spacing `step`.
pub(crate) fn format_tick(v: f64, step: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs().max(step.abs());
    if !(1e-3..1e6).contains(&a) {
        let digits = ((a.log10().floor() - step.abs().log10().floor()).max(0.0) as usize).min(6);
        return format!("{v:.digits$e}");
    }
    let decimals = if step >= 1.0 { 0 } else { (-step.log10()).ceil().max(0.0) as usize };
    format!("{v:.decimals$}")
}

/// Major (labelled, one per decade) and minor (2…9 · 10^k) ticks of a log axis over [lo, hi].
pub(crate) fn log_ticks(lo: f64, hi: f64) -> (Vec<(f64, String)>, Vec<f64>) {
    let (a, b) = (lo.log10().ceil() as i32, hi.log10().floor() as i32);
    // Many decades: label every n-th one.
    let every = (((b - a) as f64 / 8.0).ceil() as i32).max(1);
    let major = (a..=b).filter(|k| (k - a) % every == 0).map(|k| (10f64.powi(k), format!("1e{k}"))).collect();
    let mut minor = Vec::new();
    if b - a <= 6 {
        for k in (lo.log10().floor() as i32)..=(hi.log10().ceil() as i32) {
            for m in 2..10 {
                let v = m as f64 * 10f64.powi(k);
                if v >= lo && v <= hi {
                    minor.push(v);
                }
            }
        }
    }
    (major, minor)
}

/// Min/max envelope: at most about 4 points per bucket of `buckets` equal x intervals (first,
/// min, max, last in sample order), so peaks survive the reduction. Non-finite y values are kept
/// as they are (they break the line).
pub(crate) fn envelope(x: &[f64], y: &[f64], buckets: usize) -> (Vec<f64>, Vec<f64>) {
    let n = x.len().min(y.len());
    if n <= 4 * buckets.max(1) {
        return (x[..n].to_vec(), y[..n].to_vec());
    }
    let per = n.div_ceil(buckets);
    let (mut ox, mut oy) = (Vec::with_capacity(4 * buckets), Vec::with_capacity(4 * buckets));
    for start in (0..n).step_by(per) {
        let end = (start + per).min(n);
        let seg = &y[start..end];
        if seg.iter().any(|v| !v.is_finite()) {
            ox.extend_from_slice(&x[start..end]);
            oy.extend_from_slice(seg);
            continue;
        }
        let (mut imin, mut imax) = (0, 0);
        for (i, v) in seg.iter().enumerate() {
            if *v < seg[imin] {
                imin = i;
            }
            if *v > seg[imax] {
                imax = i;
            }
        }
        let mut idx = vec![0, imin, imax, seg.len() - 1];
        idx.sort_unstable();
        idx.dedup();
        for i in idx {
            ox.push(x[start + i]);
            oy.push(seg[i]);
        }
    }
    (ox, oy)
}

static CLIP_ID: AtomicU64 = AtomicU64::new(0);

/// Margins of the plot area [px]: left (tick labels + axis label), right, top (title + legend),
/// bottom (tick labels + axis label).
struct Frame {
    w: f64,
    h: f64,
    left: f64,
    right: f64,
    top: f64,
    bottom: f64,
}

impl Frame {
    fn x0(&self) -> f64 {
        self.left
    }
    fn x1(&self) -> f64 {
        self.w - self.right
    }
    fn y0(&self) -> f64 {
        self.h - self.bottom
    }
    fn y1(&self) -> f64 {
        self.top
    }
}

/// Legend rows: (name, colour, dashed) laid out left to right, wrapping at `width`.
fn legend_layout(items: &[(String, &str, bool)], x0: f64, width: f64) -> Vec<(f64, usize)> {
    let mut pos = Vec::new();
    let (mut x, mut row) = (x0, 0usize);
    for (name, _, _) in items {
        let w = 30.0 + CHAR_W * name.chars().count() as f64 + 16.0;
        if x > x0 && x + w > x0 + width {
            x = x0;
            row += 1;
        }
        pos.push((x, row));
        x += w;
    }
    pos
}

fn legend_rows(items: &[(String, &str, bool)], x0: f64, width: f64) -> usize {
    legend_layout(items, x0, width).last().map_or(0, |(_, r)| r + 1)
}

fn draw_legend(o: &mut String, items: &[(String, &str, bool)], x0: f64, width: f64, y: f64) {
    let _ = write!(o, r#"<g class="legend" font-size="12">"#);
    for ((name, colour, dashed), (x, row)) in items.iter().zip(legend_layout(items, x0, width)) {
        let yy = y + row as f64 * 18.0;
        let dash = if *dashed { r#" stroke-dasharray="6,3""# } else { "" };
        let _ = write!(
            o,
            r#"<g class="legend-item"><line x1="{:.1}" y1="{yy:.1}" x2="{:.1}" y2="{yy:.1}" stroke="{colour}" stroke-width="2.5"{dash}/><text x="{:.1}" y="{:.1}">{}</text></g>"#,
            x,
            x + 24.0,
            x + 30.0,
            yy + 4.0,
            escape(name)
        );
    }
    o.push_str("</g>");
}

fn open_svg(o: &mut String, w: f64, h: f64, title: &str) {
    let _ = write!(
        o,
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{h:.0}" viewBox="0 0 {w:.0} {h:.0}" font-family="sans-serif" role="img"><title>{}</title><rect width="100%" height="100%" fill="#ffffff"/><text class="plot-title" x="{:.1}" y="20" font-size="15" font-weight="bold" text-anchor="middle">{}</text>"##,
        escape(title),
        w / 2.0,
        escape(title)
    );
}

/// Draws the x and y ticks, grid, frame and axis labels.
fn draw_axes(o: &mut String, f: &Frame, x: Option<(&Map, &Axis)>, ymap: &Map, ya: &Axis) {
    o.push_str(r##"<g class="axes" font-size="12" fill="#000000">"##);
    // x ticks (a bar plot writes its own category labels instead of a value axis).
    if let Some((xm, xa)) = x {
        let (major, minor) = ticks(xa.scale, xm.lo, xm.hi, ((f.x1() - f.x0()) / 90.0).max(2.0) as usize);
        for v in minor {
            if let Some(p) = xm.px(v) {
                let _ = write!(
                    o,
                    r##"<line class="minor-tick" x1="{p:.1}" y1="{:.1}" x2="{p:.1}" y2="{:.1}" stroke="#eeeeee"/>"##,
                    f.y0(),
                    f.y1()
                );
            }
        }
        for (v, label) in major {
            if let Some(p) = xm.px(v) {
                let _ = write!(
                    o,
                    r##"<line class="grid" x1="{p:.1}" y1="{:.1}" x2="{p:.1}" y2="{:.1}" stroke="#dddddd"/><line class="tick x-tick" x1="{p:.1}" y1="{:.1}" x2="{p:.1}" y2="{:.1}" stroke="#000000" data-value="{v}"/><text class="tick-label" x="{p:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
                    f.y0(),
                    f.y1(),
                    f.y0(),
                    f.y0() + 5.0,
                    f.y0() + 18.0,
                    escape(&label)
                );
            }
        }
    }
    // y ticks
    let (major, minor) = ticks(ya.scale, ymap.lo, ymap.hi, ((f.y0() - f.y1()) / 45.0).max(2.0) as usize);
    for v in minor {
        if let Some(p) = ymap.px(v) {
            let _ = write!(
                o,
                r##"<line class="minor-tick" x1="{:.1}" y1="{p:.1}" x2="{:.1}" y2="{p:.1}" stroke="#eeeeee"/>"##,
                f.x0(),
                f.x1()
            );
        }
    }
    for (v, label) in major {
        if let Some(p) = ymap.px(v) {
            let _ = write!(
                o,
                r##"<line class="grid" x1="{:.1}" y1="{p:.1}" x2="{:.1}" y2="{p:.1}" stroke="#dddddd"/><line class="tick y-tick" x1="{:.1}" y1="{p:.1}" x2="{:.1}" y2="{p:.1}" stroke="#000000" data-value="{v}"/><text class="tick-label" x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
                f.x0(),
                f.x1(),
                f.x0() - 5.0,
                f.x0(),
                f.x0() - 8.0,
                p + 4.0,
                escape(&label)
            );
        }
    }
    let _ = write!(
        o,
        r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="none" stroke="#000000"/>"##,
        f.x0(),
        f.y1(),
        f.x1() - f.x0(),
        f.y0() - f.y1()
    );
    if let Some((_, xa)) = x {
        let _ = write!(
            o,
            r#"<text class="axis-label" x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            (f.x0() + f.x1()) / 2.0,
            f.h - 8.0,
            escape(&xa.label)
        );
    }
    let cy = (f.y0() + f.y1()) / 2.0;
    let _ = write!(
        o,
        r#"<text class="axis-label" x="16" y="{cy:.1}" text-anchor="middle" transform="rotate(-90 16 {cy:.1})">{}</text>"#,
        escape(&ya.label)
    );
    o.push_str("</g>");
}

fn ticks(scale: Scale, lo: f64, hi: f64, target: usize) -> (Vec<(f64, String)>, Vec<f64>) {
    match scale {
        Scale::Linear => (linear_ticks(lo, hi, target), Vec::new()),
        Scale::Log => log_ticks(lo, hi),
    }
}

/// Widest tick label of a y axis [characters], for the left margin.
fn y_label_chars(scale: Scale, lo: f64, hi: f64) -> usize {
    ticks(scale, lo, hi, 6).0.iter().map(|(_, l)| l.chars().count()).max().unwrap_or(1)
}

impl Figure for LinePlot {
    fn title(&self) -> &str {
        &self.title
    }

    fn to_svg(&self) -> String {
        let (xlo, xhi) = fit_range(&self.x, self.series.iter().flat_map(|s| s.x.iter().copied()), 0.0);
        let (ylo, yhi) = fit_range(&self.y, self.series.iter().flat_map(|s| s.y.iter().copied()), 0.05);
        let items: Vec<(String, &str, bool)> = self
            .series
            .iter()
            .enumerate()
            .map(|(k, s)| (s.name.clone(), PALETTE[k % PALETTE.len()], s.dashed))
            .collect();
        let left = 34.0 + CHAR_W * y_label_chars(self.y.scale, ylo, yhi) as f64;
        let rows = legend_rows(&items, left, self.width - left - 16.0);
        let f =
            Frame { w: self.width, h: self.height, left, right: 16.0, top: 34.0 + 18.0 * rows as f64, bottom: 44.0 };
        let xm = Map { scale: self.x.scale, lo: xlo, hi: xhi, p0: f.x0(), p1: f.x1() };
        let ym = Map { scale: self.y.scale, lo: ylo, hi: yhi, p0: f.y0(), p1: f.y1() };
        let mut o = String::new();
        open_svg(&mut o, f.w, f.h, &self.title);
        draw_legend(&mut o, &items, f.x0(), f.x1() - f.x0(), 40.0);
        draw_axes(&mut o, &f, Some((&xm, &self.x)), &ym, &self.y);
        let id = CLIP_ID.fetch_add(1, Ordering::Relaxed);
        let _ = write!(
            o,
            r#"<clipPath id="rr-clip-{id}"><rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}"/></clipPath><g clip-path="url(#rr-clip-{id})">"#,
            f.x0(),
            f.y1(),
            f.x1() - f.x0(),
            f.y0() - f.y1()
        );
        let buckets = (f.x1() - f.x0()).max(1.0) as usize;
        for (k, s) in self.series.iter().enumerate() {
            let (x, y) = envelope(&s.x, &s.y, buckets);
            let mut d = String::new();
            let mut pen_down = false;
            for (a, b) in x.iter().zip(&y) {
                match (xm.px(*a), ym.px(*b)) {
                    (Some(px), Some(py)) => {
                        let _ = write!(d, "{}{px:.1},{py:.1}", if pen_down { " L" } else { " M" });
                        pen_down = true;
                    }
                    _ => pen_down = false,
                }
            }
            let dash = if s.dashed { r#" stroke-dasharray="6,3""# } else { "" };
            let _ = write!(
                o,
                r#"<path class="series" data-name="{}" d="{}" fill="none" stroke="{}" stroke-width="1.4" stroke-linejoin="round"{dash}/>"#,
                escape(&s.name),
                d.trim_start(),
                PALETTE[k % PALETTE.len()]
            );
        }
        o.push_str("</g></svg>");
        o
    }
}

impl Figure for BarPlot {
    fn title(&self) -> &str {
        &self.title
    }

    fn to_svg(&self) -> String {
        let values = self.groups.iter().flat_map(|(_, v)| v.iter().copied());
        let (mut ylo, yhi) = fit_range(
            &self.y,
            values.chain(std::iter::once(if self.y.scale == Scale::Linear { 0.0 } else { f64::NAN })),
            0.05,
        );
        if self.y.scale == Scale::Linear
            && self.y.range.is_none()
            && ylo < 0.0
            && self.groups.iter().all(|(_, v)| v.iter().all(|x| x.is_nan() || *x >= 0.0))
        {
            ylo = 0.0; // bars of non-negative values start at zero
        }
        let items: Vec<(String, &str, bool)> =
            self.groups.iter().enumerate().map(|(k, (n, _))| (n.clone(), PALETTE[k % PALETTE.len()], false)).collect();
        let left = 34.0 + CHAR_W * y_label_chars(self.y.scale, ylo, yhi) as f64;
        let rows = legend_rows(&items, left, self.width - left - 16.0);
        let longest = self.categories.iter().map(|c| c.chars().count()).max().unwrap_or(1) as f64;
        let slot = (self.width - left - 16.0) / self.categories.len().max(1) as f64;
        let rotate = CHAR_W * longest > slot - 4.0;
        let bottom = if rotate { 20.0 + CHAR_W * longest * 0.75 } else { 30.0 };
        let f = Frame {
            w: self.width,
            h: self.height + if rotate { bottom - 30.0 } else { 0.0 },
            left,
            right: 16.0,
            top: 34.0 + 18.0 * rows as f64,
            bottom,
        };
        let ym = Map { scale: self.y.scale, lo: ylo, hi: yhi, p0: f.y0(), p1: f.y1() };
        let mut o = String::new();
        open_svg(&mut o, f.w, f.h, &self.title);
        draw_legend(&mut o, &items, f.x0(), f.x1() - f.x0(), 40.0);
        draw_axes(&mut o, &f, None, &ym, &self.y);
        let ng = self.groups.len().max(1) as f64;
        let bar_w = (slot * 0.8 / ng).max(1.0);
        let base = match self.y.scale {
            Scale::Linear => ym.px(0.0f64.clamp(ylo, yhi)).unwrap_or(f.y0()),
            Scale::Log => f.y0(),
        };
        for (c, name) in self.categories.iter().enumerate() {
            let x_slot = f.x0() + c as f64 * slot;
            for (g, (gname, vals)) in self.groups.iter().enumerate() {
                let Some(v) = vals.get(c).copied() else { continue };
                let Some(py) = ym.px(v.clamp(ylo, yhi)) else { continue };
                let x = x_slot + slot * 0.1 + g as f64 * bar_w;
                let (top, h) = if py < base { (py, base - py) } else { (base, py - base) };
                let _ = write!(
                    o,
                    r#"<rect class="bar" x="{x:.1}" y="{top:.1}" width="{:.1}" height="{:.1}" fill="{}" data-group="{}" data-category="{}" data-value="{v}"><title>{}: {} = {v:.4e}</title></rect>"#,
                    bar_w * 0.92,
                    h.max(0.5),
                    PALETTE[g % PALETTE.len()],
                    escape(gname),
                    escape(name),
                    escape(name),
                    escape(gname)
                );
            }
            let cx = x_slot + slot / 2.0;
            let ty = f.y0() + 16.0;
            if rotate {
                let _ = write!(
                    o,
                    r#"<text class="category" x="{cx:.1}" y="{ty:.1}" font-size="12" text-anchor="end" transform="rotate(-45 {cx:.1} {ty:.1})">{}</text>"#,
                    escape(name)
                );
            } else {
                let _ = write!(
                    o,
                    r#"<text class="category" x="{cx:.1}" y="{ty:.1}" font-size="12" text-anchor="middle">{}</text>"#,
                    escape(name)
                );
            }
        }
        o.push_str("</svg>");
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_ticks_are_round_and_cover_the_range() {
        let t = linear_ticks(0.0, 10.0, 5);
        assert_eq!(t.iter().map(|(v, _)| *v).collect::<Vec<_>>(), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        assert_eq!(t[1].1, "2");
        let t = linear_ticks(-0.013, 0.021, 4);
        assert!(t.iter().any(|(v, l)| *v == 0.0 && l == "0"), "{t:?}");
        assert!(t.iter().all(|(v, _)| (-0.013..=0.021).contains(v)));
        assert_eq!(t.iter().find(|(v, _)| *v > 0.0).unwrap().1, "0.01");
        let t = linear_ticks(0.0, 3.2e7, 4);
        assert_eq!(t[1].1, "1e7");
    }

    #[test]
    fn log_ticks_one_per_decade() {
        let (major, minor) = log_ticks(1e-3, 1e2);
        assert_eq!(major.len(), 6);
        assert_eq!(major[0].1, "1e-3");
        assert_eq!(minor.len(), 5 * 8);
        let m = Map { scale: Scale::Log, lo: 1.0, hi: 100.0, p0: 0.0, p1: 200.0 };
        assert!((m.px(10.0).unwrap() - 100.0).abs() < 1e-12);
        assert!(m.px(0.0).is_none() && m.px(-1.0).is_none());
    }

    #[test]
    fn envelope_keeps_extremes_in_order() {
        let x: Vec<f64> = (0..100_000).map(|i| i as f64).collect();
        let mut y: Vec<f64> = x.iter().map(|t| (t * 0.001).sin()).collect();
        y[54_321] = 7.0;
        y[12_345] = -9.0;
        let (ex, ey) = envelope(&x, &y, 500);
        assert!(ex.len() <= 4 * 500 + 4);
        assert!(ex.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(ey.iter().cloned().fold(f64::MIN, f64::max), 7.0);
        assert_eq!(ey.iter().cloned().fold(f64::MAX, f64::min), -9.0);
    }

    #[test]
    fn fit_range_pads_linear_and_rounds_log_to_decades() {
        assert_eq!(fit_range(&Axis::log("p"), [2e-4, 3.0].into_iter(), 0.05), (1e-4, 10.0));
        let (a, b) = fit_range(&Axis::linear("y"), [0.0, 10.0].into_iter(), 0.05);
        assert!((a + 0.5).abs() < 1e-12 && (b - 10.5).abs() < 1e-12);
        assert_eq!(fit_range(&Axis::linear("y").range(-1.0, 1.0), [5.0].into_iter(), 0.05), (-1.0, 1.0));
        assert_eq!(fit_range(&Axis::log("y"), [-1.0, 0.0, f64::NAN].into_iter(), 0.0), (1.0, 10.0));
        assert_eq!(fit_range(&Axis::log("psd"), [1e-30, 5.0].into_iter(), 0.0), (1e-9, 10.0));
    }
}
