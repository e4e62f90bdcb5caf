//! The repository stands on its own: no git-tracked file cites material a reader of the repository does not
//! have (the design notes and reference notes it was planned from, tracker numbers, the folder beside the
//! checkout), and every relative link in the markdown docs leads to a file that exists. Contracts live in
//! docs/ (docs/design.md lists where each one is).
//!
//! The needles are assembled from pieces so that this file does not match itself; it is skipped anyway, as is
//! Cargo.lock (generated).

use std::path::{Path, PathBuf};
use std::process::Command;

const THIS_FILE: &str = "tests/tests/repo_self_contained.rs";

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("tests/ sits in the workspace root").to_path_buf()
}

/// Tracked files, relative to the workspace root.
fn tracked_files(root: &Path) -> Vec<String> {
    let out = Command::new("git")
        .arg("-C")
        .arg(root)
        .args(["ls-files", "-z"])
        .output()
        .unwrap_or_else(|e| panic!("cannot run `git ls-files` in {}: {e}", root.display()));
    assert!(out.status.success(), "`git ls-files` failed: {}", String::from_utf8_lossy(&out.stderr));
    out.stdout
        .split(|&b| b == 0)
        .filter(|p| !p.is_empty())
        .map(|p| String::from_utf8(p.to_vec()).expect("tracked path is UTF-8"))
        .collect()
}

/// Literal needles: the design notes file, the reference notes, the sibling folder.
fn literal_needles() -> Vec<String> {
    let design = ["DES", "IGN"].concat();
    let mut v = vec![
        format!("{design}.md"),
        format!("{design} \u{a7}"),
        format!("{design}\u{a7}"),
        ["..", "/", "shared"].concat(),
    ];
    for notes in ["physics", "cosim", "fmi", "signal-fatigue"] {
        for sep in ["-", " "] {
            v.push(format!("{notes}{sep}{}", ["no", "tes"].concat()));
        }
    }
    v
}

/// `[Ii]ssue #?[0-9]+`: a tracker number.
fn cites_tracker_number(line: &str) -> bool {
    let word = ["ss", "ue "].concat();
    let b = line.as_bytes();
    let mut from = 0;
    while let Some(k) = line[from..].find(&word) {
        let at = from + k;
        from = at + 1;
        if at == 0 || !matches!(b[at - 1], b'I' | b'i') {
            continue;
        }
        let mut j = at + word.len();
        if b.get(j) == Some(&b'#') {
            j += 1;
        }
        if b.get(j).is_some_and(u8::is_ascii_digit) {
            return true;
        }
    }
    false
}

fn cites_outside_material(line: &str, needles: &[String]) -> bool {
    needles.iter().any(|n| line.contains(n.as_str())) || cites_tracker_number(line)
}

#[test]
fn the_matcher_finds_what_it_must_and_nothing_else() {
    let needles = literal_needles();
    let design = ["DES", "IGN"].concat();
    let hits = [
        format!("see {design}.md for the frame"),
        format!("({design} \u{a7}2 order)"),
        format!("as {design}\u{a7}4 says"),
        format!("{}ssue 7; contract", "I"),
        format!("the {}ssue #12 table", "i"),
        format!("({}ssue 9, the master's half)", "i"),
        format!("from `{}/reference/paper.txt`", ["..", "/", "shared"].concat()),
        format!("(physics-{}tes \u{a7}3)", "no"),
        format!("the cosim {}tes' table", "no"),
    ];
    for h in &hits {
        assert!(cites_outside_material(h, &needles), "not caught: {h}");
    }
    let clean = [
        "pub const DESIGN_DB: f64 = 86.0;",
        "the design of the filter (docs/design.md, \"Coupling\")",
        "an issue with the solver",
        "issue #x is not a number",
        "../shard",
        "footnotes on physics",
    ];
    for c in clean {
        assert!(!cites_outside_material(c, &needles), "false hit: {c}");
    }
}

#[test]
fn no_tracked_file_cites_material_outside_the_repository() {
    let root = repo_root();
    let needles = literal_needles();
    let mut found = Vec::new();
    for path in tracked_files(&root) {
        if path == THIS_FILE || path == "Cargo.lock" || path.ends_with("/Cargo.lock") {
            continue;
        }
        // Tracked but deleted in the working tree (a move in progress): nothing to read.
        let Ok(bytes) = std::fs::read(root.join(&path)) else { continue };
        if bytes.contains(&0) {
            continue; // binary
        }
        let text = String::from_utf8_lossy(&bytes);
        for (n, line) in text.lines().enumerate() {
            if cites_outside_material(line, &needles) {
                found.push(format!("{path}:{}: {}", n + 1, line.trim()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "{} line(s) cite material a reader of the repository does not have; point into docs/ instead \
         (docs/design.md lists where each contract lives):\n{}",
        found.len(),
        found.join("\n")
    );
}

/// Link targets of a markdown text: inline `[text](target)` and reference definitions `[label]: target`,
/// outside fenced code blocks and inline code spans.
fn markdown_links(text: &str) -> Vec<(usize, String)> {
    let mut links = Vec::new();
    let mut fenced = false;
    for (n, raw) in text.lines().enumerate() {
        let trimmed = raw.trim_start();
        if trimmed.starts_with("```") || trimmed.starts_with("~~~") {
            fenced = !fenced;
            continue;
        }
        if fenced || raw.starts_with("    ") && !trimmed.starts_with(['-', '*', '|']) {
            continue;
        }
        let line = without_code_spans(raw);
        if let Some(rest) = line.trim_start().strip_prefix('[') {
            if let Some(close) = rest.find("]:") {
                let target = rest[close + 2..].split_whitespace().next().unwrap_or("");
                links.push((n + 1, target.trim_matches(['<', '>']).to_string()));
            }
        }
        let mut from = 0;
        while let Some(k) = line[from..].find("](") {
            let start = from + k + 2;
            let rest = &line[start..];
            let target = if let Some(inner) = rest.strip_prefix('<') {
                inner.split('>').next().unwrap_or("")
            } else {
                let end = rest.find([')', ' ']).unwrap_or(rest.len());
                &rest[..end]
            };
            links.push((n + 1, target.to_string()));
            from = start;
        }
    }
    links
}

fn without_code_spans(line: &str) -> String {
    let mut out = String::with_capacity(line.len());
    let mut in_code = false;
    for c in line.chars() {
        if c == '`' {
            in_code = !in_code;
        } else if !in_code {
            out.push(c);
        }
    }
    out
}

fn is_external(target: &str) -> bool {
    target.is_empty()
        || target.starts_with('#')
        || target.contains("://")
        || target.starts_with("mailto:")
        || target.starts_with("doi:")
}

#[test]
fn the_link_scanner_reads_inline_and_reference_links() {
    let text = "See [ports](ports.md#rr_bolster) and [a](<my file.md>), `[not](code.md)`.\n\
                ```\n[fenced](fenced.md)\n```\n[ref]: ../README.md \"title\"\n[web](https://example.org/x.md)\n";
    let got: Vec<String> = markdown_links(text).into_iter().map(|(_, t)| t).collect();
    assert_eq!(got, ["ports.md#rr_bolster", "my file.md", "../README.md", "https://example.org/x.md"]);
    assert!(is_external("https://example.org/x.md") && is_external("#frame") && !is_external("ports.md"));
}

#[test]
fn relative_markdown_links_in_the_docs_point_to_files_that_exist() {
    let root = repo_root();
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .expect("docs/ is readable")
        .map(|e| e.expect("docs/ entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.push(root.join("README.md"));
    docs.sort();
    assert!(docs.len() > 2, "no markdown docs found under {}", root.display());
    let mut broken = Vec::new();
    for doc in &docs {
        let text = std::fs::read_to_string(doc).unwrap_or_else(|e| panic!("{}: {e}", doc.display()));
        let dir = doc.parent().expect("a doc has a folder");
        for (line, target) in markdown_links(&text) {
            if is_external(&target) {
                continue;
            }
            let file = target.split('#').next().unwrap_or("");
            if !dir.join(file).exists() {
                let shown = doc.strip_prefix(&root).unwrap_or(doc).display().to_string();
                broken.push(format!("{shown}:{line}: ({target})"));
            }
        }
    }
    assert!(broken.is_empty(), "{} relative link(s) lead nowhere:\n{}", broken.len(), broken.join("\n"));
}
