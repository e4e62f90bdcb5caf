//! Self-contained HTML reports (docs/report.md): headings, paragraphs, tables and inline SVG plots
//! in one file, with inline CSS and no scripts, so a report opens offline in any browser and can
//! be archived beside the test's data.
//!
//! ```
//! use railrig::report::{Report, Table, svg::{Axis, LinePlot}};
//! let t = [0.0, 0.5, 1.0];
//! let html = Report::new("SZ121 replication")
//!     .section("Time history")
//!     .plot(&LinePlot::new("SZ121", Axis::linear("t [s]"), Axis::linear("σ [MPa]")).series("target", &t, &[0.0, 1.0, 0.0]))
//!     .table(Table::new(&["channel", "RMS error"]).row(&["SZ121", "4.1 %"]))
//!     .render();
//! assert!(html.contains("<svg"));
//! ```
pub mod svg;

use std::path::Path;
use svg::{escape, Figure};

/// A table: header row, body rows of text cells, optional caption. Cells that parse as numbers
/// are right-aligned.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    pub(crate) caption: Option<String>,
    pub(crate) headers: Vec<String>,
    pub(crate) rows: Vec<Vec<String>>,
}

impl Table {
    pub fn new(headers: &[impl AsRef<str>]) -> Self {
        Table { caption: None, headers: headers.iter().map(|h| h.as_ref().to_string()).collect(), rows: Vec::new() }
    }
    pub(crate) fn caption(mut self, c: impl Into<String>) -> Self {
        self.caption = Some(c.into());
        self
    }
    pub fn row(mut self, cells: &[impl AsRef<str>]) -> Self {
        self.rows.push(cells.iter().map(|c| c.as_ref().to_string()).collect());
        self
    }
    /// Adds a row in place (for loops).
    pub(crate) fn push(&mut self, cells: Vec<String>) {
        self.rows.push(cells);
    }

    fn to_html(&self) -> String {
        let mut o = String::from("<table>");
        if let Some(c) = &self.caption {
            o.push_str(&format!("<caption>{}</caption>", escape(c)));
        }
        o.push_str("<thead><tr>");
        for h in &self.headers {
            o.push_str(&format!("<th>{}</th>", escape(h)));
        }
        o.push_str("</tr></thead><tbody>");
        for r in &self.rows {
            o.push_str("<tr>");
            for c in r {
                let numeric = c.trim().trim_end_matches('%').trim().parse::<f64>().is_ok();
                o.push_str(&format!("<td{}>{}</td>", if numeric { r#" class="num""# } else { "" }, escape(c)));
            }
            o.push_str("</tr>");
        }
        o.push_str("</tbody></table>");
        o
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Block {
    Section(String),
    Text(String),
    Plot { title: String, svg: String },
    Table(Table),
}

/// An HTML report under construction (builder: every method takes and returns the report).
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    pub(crate) title: String,
    blocks: Vec<Block>,
}

const STYLE: &str = "body{font-family:sans-serif;margin:24px auto;max-width:1100px;color:#111;background:#fff}\
h1{font-size:24px;border-bottom:2px solid #1f77b4;padding-bottom:4px}h2{font-size:19px;margin-top:28px}\
figure{margin:12px 0}figcaption{font-size:13px;color:#444}\
table{border-collapse:collapse;margin:10px 0;font-size:13px}caption{text-align:left;font-weight:bold;padding:4px 0}\
th,td{border:1px solid #bbb;padding:3px 8px}th{background:#eef3f8}td.num{text-align:right;font-variant-numeric:tabular-nums}\
p{line-height:1.4}";

impl Report {
    pub fn new(title: impl Into<String>) -> Self {
        Report { title: title.into(), blocks: Vec::new() }
    }
    /// Starts a section (an `<h2>` heading).
    pub fn section(mut self, heading: impl Into<String>) -> Self {
        self.blocks.push(Block::Section(heading.into()));
        self
    }
    /// A paragraph of plain text (escaped).
    pub fn text(mut self, paragraph: impl Into<String>) -> Self {
        self.blocks.push(Block::Text(paragraph.into()));
        self
    }
    /// A plot, rendered to inline SVG now.
    pub fn plot(mut self, figure: &dyn Figure) -> Self {
        self.blocks.push(Block::Plot { title: figure.title().to_string(), svg: figure.to_svg() });
        self
    }
    pub fn table(mut self, table: Table) -> Self {
        self.blocks.push(Block::Table(table));
        self
    }
    /// Number of plots in the report.
    pub fn plots(&self) -> usize {
        self.blocks.iter().filter(|b| matches!(b, Block::Plot { .. })).count()
    }

    /// The whole page.
    pub fn render(&self) -> String {
        let mut o = format!(
            "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title><style>{STYLE}</style></head><body><h1>{}</h1>\n",
            escape(&self.title),
            escape(&self.title)
        );
        for b in &self.blocks {
            match b {
                Block::Section(h) => o.push_str(&format!("<h2>{}</h2>\n", escape(h))),
                Block::Text(t) => o.push_str(&format!("<p>{}</p>\n", escape(t))),
                Block::Plot { title, svg } => {
                    o.push_str(&format!("<figure>{svg}<figcaption>{}</figcaption></figure>\n", escape(title)))
                }
                Block::Table(t) => {
                    o.push_str(&t.to_html());
                    o.push('\n');
                }
            }
        }
        o.push_str("</body></html>\n");
        o
    }

    /// Writes the page; the error names the file.
    pub fn write(&self, path: &Path) -> Result<(), String> {
        signals::file::atomic::write_atomic(path, self.render().as_bytes())
            .map_err(|e| format!("report {}: {e}", path.display()))
    }
}

/// A number with `sig` significant digits, in exponent form outside 1e-3 … 1e6 (table cells).
pub(crate) fn num(v: f64, sig: usize) -> String {
    if v.is_nan() {
        return "–".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "∞".into() } else { "−∞".into() };
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    let sig = sig.max(1);
    if !(1e-3..1e6).contains(&a) {
        return format!("{v:.prec$e}", prec = sig - 1);
    }
    let decimals = (sig as i32 - 1 - a.log10().floor() as i32).max(0) as usize;
    format!("{v:.decimals$}")
}

#[cfg(test)]
mod tests {
    use super::svg::{Axis, BarPlot, LinePlot};
    use super::*;

    #[test]
    fn text_is_escaped_and_plots_are_inline() {
        let r = Report::new("a <b> & c")
            .section("x<y")
            .text("1 < 2")
            .plot(&LinePlot::new("p", Axis::linear("t"), Axis::linear("y")).series("s&t", &[0.0, 1.0], &[1.0, 2.0]))
            .plot(&BarPlot::new("b", &["SZ1", "SZ2"], Axis::log("D")).group("rig", &[1e-5, 3e-4]))
            .table(Table::new(&["a", "b"]).caption("c").row(&["x", "1.5"]));
        let h = r.render();
        assert!(h.contains("<h1>a &lt;b&gt; &amp; c</h1>") && h.contains("<p>1 &lt; 2</p>"));
        assert_eq!(h.matches("<svg").count(), 2);
        assert_eq!(r.plots(), 2);
        assert!(h.contains(r#"<td class="num">1.5</td>"#) && h.contains("<td>x</td>"));
        assert!(!h.contains("<script"));
    }

    #[test]
    fn numbers_for_tables() {
        assert_eq!(num(4281.4, 4), "4281");
        assert_eq!(num(0.0408, 3), "0.0408");
        assert_eq!(num(3.142e6, 4), "3.142e6");
        assert_eq!(num(8.66e-8, 3), "8.66e-8");
        assert_eq!(num(f64::NAN, 3), "–");
    }
}
