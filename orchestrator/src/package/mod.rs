//! `railrig package`: builds every FMU crate (`fmus/*` with crate type `cdylib`) in release mode and writes one
//! `<modelIdentifier>.fmu` per crate.
//!
//! Where modelDescription.xml comes from: the packager dlopens the freshly built shared library and calls its
//! `railrig_fmu_describe` (exported by `fmi_export::export_fmu!`) with the crate's `resources/` folder. The XML
//! is thus written by the very binary that goes into the archive, from the model's own declarations and data, so
//! GUID, value references and start values cannot drift from the code (the binary recomputes the GUID from its
//! resources at fmi2Instantiate and refuses a mismatch). The alternative, linking every FMU crate into `railrig`,
//! would tie the CLI to each model crate and rebuild it whenever a model changes.
pub mod archive;
pub(crate) mod html;
pub mod inspect;

use anyhow::{anyhow, bail, Context, Result};
use modeldesc::ModelDescription;
use std::path::{Path, PathBuf};
use std::process::Command;

/// An FMU crate of the workspace.
#[derive(Debug, Clone)]
pub(crate) struct FmuCrate {
    /// Cargo package name (e.g. `rr_msd`).
    pub(crate) package: String,
    /// Library target name (the `.so` is `lib<lib_name>.so`); must equal the modelIdentifier.
    pub(crate) lib_name: String,
    pub(crate) manifest_dir: PathBuf,
}

impl FmuCrate {
    /// The crate's `resources/` folder, copied into the FMU and handed to the model at packaging time.
    pub(crate) fn resources_dir(&self) -> Option<PathBuf> {
        let d = self.manifest_dir.join("resources");
        d.is_dir().then_some(d)
    }
}

/// One written FMU.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Packaged {
    pub model_identifier: String,
    pub path: PathBuf,
    pub bytes: u64,
    pub guid: String,
    pub variables: usize,
    pub entries: Vec<String>,
}

fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".into())
}

/// The workspace root: the nearest ancestor of `start` whose Cargo.toml has a `[workspace]` table.
pub fn find_workspace_root(start: &Path) -> Option<PathBuf> {
    let mut d = start.canonicalize().ok()?;
    loop {
        let toml = d.join("Cargo.toml");
        if std::fs::read_to_string(&toml).is_ok_and(|t| t.lines().any(|l| l.trim() == "[workspace]")) {
            return Some(d);
        }
        if !d.pop() {
            return None;
        }
    }
}

/// Cargo metadata of the workspace: the target directory and the FMU crates (members under `fmus/` with a
/// `cdylib` target that depend on `fmi-export`; a cdylib crate without the export layer is not an FMU yet).
pub(crate) fn discover(root: &Path) -> Result<(PathBuf, Vec<FmuCrate>)> {
    let out = Command::new(cargo())
        .args(["metadata", "--no-deps", "--format-version", "1", "--offline"])
        .current_dir(root)
        .output()
        .or_else(|_| {
            Command::new(cargo()).args(["metadata", "--no-deps", "--format-version", "1"]).current_dir(root).output()
        })
        .context("running cargo metadata")?;
    if !out.status.success() {
        bail!("cargo metadata failed: {}", String::from_utf8_lossy(&out.stderr));
    }
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).context("parsing cargo metadata")?;
    let target = PathBuf::from(meta["target_directory"].as_str().ok_or_else(|| anyhow!("no target_directory"))?);
    let fmus_dir = root.join("fmus");
    let mut crates = Vec::new();
    for p in meta["packages"].as_array().into_iter().flatten() {
        let manifest = PathBuf::from(p["manifest_path"].as_str().unwrap_or_default());
        let dir = manifest.parent().map(Path::to_path_buf).unwrap_or_default();
        let uses_layer = p["dependencies"].as_array().is_some_and(|d| d.iter().any(|d| d["name"] == "fmi-export"));
        if !dir.starts_with(&fmus_dir) || !uses_layer {
            continue;
        }
        for t in p["targets"].as_array().into_iter().flatten() {
            let is_cdylib = t["crate_types"].as_array().is_some_and(|a| a.iter().any(|k| k == "cdylib"));
            if is_cdylib {
                crates.push(FmuCrate {
                    package: p["name"].as_str().unwrap_or_default().to_string(),
                    lib_name: t["name"].as_str().unwrap_or_default().replace('-', "_"),
                    manifest_dir: dir.clone(),
                });
            }
        }
    }
    crates.sort_by(|a, b| a.package.cmp(&b.package));
    Ok((target, crates))
}

/// `cargo build --release -p ...` for the given crates.
pub(crate) fn build_release(root: &Path, crates: &[FmuCrate]) -> Result<()> {
    if crates.is_empty() {
        return Ok(());
    }
    let mut cmd = Command::new(cargo());
    cmd.args(["build", "--release", "--lib"]).current_dir(root);
    for c in crates {
        cmd.args(["-p", &c.package]);
    }
    let st = cmd.status().context("running cargo build --release")?;
    if !st.success() {
        bail!("cargo build --release of the FMU crates failed ({st})");
    }
    Ok(())
}

/// Loads the built library and asks it for its modelDescription.xml. The library is loaded from a private copy:
/// a process that already loaded a library of the same path (and could not unload it) would otherwise get the
/// old image back from dlopen.
pub fn describe(lib: &Path, resources: Option<&Path>) -> Result<String> {
    static SEQ: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = SEQ.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let copy = std::env::temp_dir().join(format!("railrig-describe-{}-{n}.so", std::process::id()));
    std::fs::copy(lib, &copy).with_context(|| format!("copying {} to {}", lib.display(), copy.display()))?;
    let r = describe_loaded(&copy, resources);
    let _ = std::fs::remove_file(&copy);
    r.with_context(|| format!("describing {}", lib.display()))
}

fn describe_loaded(lib: &Path, resources: Option<&Path>) -> Result<String> {
    type Describe = unsafe extern "C" fn(*const std::ffi::c_char, *mut u8, usize, *mut usize) -> std::ffi::c_int;
    // SAFETY: loading one of our own FMU libraries; its initialisers are Rust's and have no side effects.
    let lib_handle = unsafe { libloading::Library::new(lib) }.with_context(|| format!("loading {}", lib.display()))?;
    let f: libloading::Symbol<Describe> = unsafe { lib_handle.get(b"railrig_fmu_describe\0") }.with_context(|| {
        format!("{} has no railrig_fmu_describe (not built with fmi_export::export_fmu!?)", lib.display())
    })?;
    let res = resources
        .map(|p| std::ffi::CString::new(p.as_os_str().as_encoded_bytes()).context("resources path contains NUL"))
        .transpose()?;
    let res_ptr = res.as_ref().map_or(std::ptr::null(), |c| c.as_ptr());
    let mut len = 0usize;
    let mut buf: Vec<u8> = Vec::new();
    let code = loop {
        // SAFETY: the size protocol of fmi_export::abi::describe; `buf` has `buf.len()` writable bytes.
        let code = unsafe { f(res_ptr, buf.as_mut_ptr(), buf.len(), &mut len) };
        if code == 2 {
            bail!("railrig_fmu_describe refused its arguments");
        }
        if len <= buf.len() {
            buf.truncate(len);
            break code;
        }
        buf = vec![0; len];
    };
    let text = String::from_utf8(buf).context("model description is not UTF-8")?;
    if code != 0 {
        bail!("{}: {text}", lib.display());
    }
    Ok(text)
}

/// Builds all FMU crates of the workspace at `root` and writes their FMUs into `out_dir`.
pub fn package_all(root: &Path, out_dir: &Path) -> Result<Vec<Packaged>> {
    package_selected(root, out_dir, None)
}

/// As [`package_all`], restricted to the named packages when `only` is given.
pub fn package_selected(root: &Path, out_dir: &Path, only: Option<&[&str]>) -> Result<Vec<Packaged>> {
    let (target, mut crates) = discover(root)?;
    if let Some(names) = only {
        for n in names {
            if !crates.iter().any(|c| c.package == *n) {
                bail!("{n} is not an FMU crate of {}", root.display());
            }
        }
        crates.retain(|c| names.contains(&c.package.as_str()));
    }
    if crates.is_empty() {
        bail!("no FMU crates (cdylib under fmus/ using fmi-export) in {}", root.display());
    }
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    // One cargo invocation per FMU crate, each packaged right after its build: building several together would
    // unify features across them (an FMU crate linking another FMU crate's model with `default-features = false`
    // would get that crate's fmi2* symbols too), and a later build may replace the earlier crate's .so.
    let mut written = Vec::new();
    for c in &crates {
        build_release(root, std::slice::from_ref(c))?;
        written.push(package_one(c, &target.join("release").join(format!("lib{}.so", c.lib_name)), out_dir)?);
    }
    Ok(written)
}

/// Writes `<out_dir>/<modelIdentifier>.fmu` for one crate from its built library.
pub(crate) fn package_one(c: &FmuCrate, lib: &Path, out_dir: &Path) -> Result<Packaged> {
    package_one_with(c, lib, out_dir, c.resources_dir().as_deref())
}

/// The car body FMU crate, whose variables come from its modal file.
pub(crate) const CARBODY_PACKAGE: &str = "rr_carbody";

/// `railrig package --modal FILE`: builds `rr_carbody` and writes `<out_dir>/rr_carbody.fmu` with `modal` as
/// its `resources/modal.json`, so the FMU's measuring points, gauges and modes are the user's. The file is read
/// and checked first (docs/modal-file.md), so a bad file fails here with the reader's message rather than at
/// instantiation.
pub fn package_carbody_with_modal(root: &Path, out_dir: &Path, modal: &Path) -> Result<Packaged> {
    let file = carbody::ModalFile::read(modal).with_context(|| format!("modal file {}", modal.display()))?;
    carbody::ports::check_points(&file).map_err(|e| anyhow!("modal file {}: {e}", modal.display()))?;
    carbody::dynamics::System::new(&file, &carbody::dynamics::Settings::default())
        .map_err(|e| anyhow!("modal file {}: {e}", modal.display()))?;
    let (target, crates) = discover(root)?;
    let c = crates
        .into_iter()
        .find(|c| c.package == CARBODY_PACKAGE)
        .ok_or_else(|| anyhow!("{CARBODY_PACKAGE} is not an FMU crate of {}", root.display()))?;
    // The crate's other resources (if any) plus the user's modal file, staged in a private folder.
    let stage = std::env::temp_dir().join(format!("railrig-modal-{}", std::process::id()));
    let res = stage.join("resources");
    let _ = std::fs::remove_dir_all(&stage);
    std::fs::create_dir_all(&res).with_context(|| format!("creating {}", res.display()))?;
    if let Some(own) = c.resources_dir() {
        for (rel, bytes) in archive::read_tree(&own)? {
            let p = res.join(&rel);
            if let Some(d) = p.parent() {
                std::fs::create_dir_all(d)?;
            }
            std::fs::write(&p, bytes)?;
        }
    }
    std::fs::copy(modal, res.join("modal.json")).with_context(|| format!("copying {}", modal.display()))?;
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let r = build_release(root, std::slice::from_ref(&c)).and_then(|_| {
        package_one_with(&c, &target.join("release").join(format!("lib{}.so", c.lib_name)), out_dir, Some(&res))
    });
    let _ = std::fs::remove_dir_all(&stage);
    r
}

/// As [`package_one`] with the resources taken from `res` (copied into the FMU and given to the model).
pub(crate) fn package_one_with(c: &FmuCrate, lib: &Path, out_dir: &Path, res: Option<&Path>) -> Result<Packaged> {
    write_fmu(&c.package, &c.lib_name, lib, out_dir, res)
}

/// Writes `<out_dir>/<id>.fmu` from a built library `lib` whose modelIdentifier must be `lib_name`, with the
/// resources in `res`; `label` names the FMU in errors.
fn write_fmu(label: &str, lib_name: &str, lib: &Path, out_dir: &Path, res: Option<&Path>) -> Result<Packaged> {
    let res = res.map(Path::to_path_buf);
    let xml = describe(lib, res.as_deref())?;
    let md = ModelDescription::parse(&xml).map_err(|e| anyhow!("{label}: generated XML does not parse: {e}"))?;
    let problems = md.check();
    if !problems.is_empty() {
        let list: Vec<String> = problems.iter().map(|v| v.to_string()).collect();
        bail!("{label}: generated model description breaks the standard:\n  {}", list.join("\n  "));
    }
    let cs = md.co_simulation.as_ref().ok_or_else(|| anyhow!("{label}: no CoSimulation element"))?;
    let id = cs.model_identifier.clone();
    if id != lib_name {
        bail!("{label}: modelIdentifier '{id}' differs from the library name '{lib_name}'");
    }
    let so = std::fs::read(lib).with_context(|| format!("reading {}", lib.display()))?;
    let mut entries: Vec<(String, Vec<u8>, bool)> = vec![
        ("modelDescription.xml".into(), xml.into_bytes(), false),
        (format!("binaries/linux64/{id}.so"), so, true),
        ("documentation/index.html".into(), html::index(&md).into_bytes(), false),
    ];
    if let Some(dir) = &res {
        for (rel, bytes) in archive::read_tree(dir)? {
            entries.push((format!("resources/{rel}"), bytes, false));
        }
    }
    let path = out_dir.join(format!("{id}.fmu"));
    let names = archive::write_zip(&path, entries)?;
    Ok(Packaged {
        model_identifier: id,
        bytes: std::fs::metadata(&path)?.len(),
        path,
        guid: md.guid.clone(),
        variables: md.model_variables.len(),
        entries: names,
    })
}

/// Writes `<out_dir>/<id>.fmu`: the packaged FMU `fmu` with the resources `keep` accepts (by path under
/// `resources/`) and the files `add` (path under `resources/`, contents), its modelDescription.xml written anew
/// by the FMU's own binary from them (so variables that come from resources, such as rr_player's channels,
/// follow). Needs no toolchain: what lets an installed `railrig` put a drive into rr_player or another modal
/// file into rr_carbody.
pub fn repackage_with_resources(
    fmu: &Path,
    keep: &dyn Fn(&str) -> bool,
    add: &[(String, Vec<u8>)],
    out_dir: &Path,
) -> Result<Packaged> {
    use std::io::Read;
    let label = fmu.display().to_string();
    let f = std::fs::File::open(fmu).with_context(|| format!("opening {label}"))?;
    let mut z = zip::ZipArchive::new(f).with_context(|| format!("{label}: not an FMU (zip) archive"))?;
    let entry = |z: &mut zip::ZipArchive<std::fs::File>, name: &str| -> Result<Vec<u8>> {
        let mut e = z.by_name(name).map_err(|_| anyhow!("{label}: no {name}"))?;
        let mut b = Vec::new();
        (&mut e).take(1 << 30).read_to_end(&mut b).with_context(|| format!("{label}: reading {name}"))?;
        Ok(b)
    };
    let md_bytes = entry(&mut z, "modelDescription.xml")?;
    let md = ModelDescription::parse_bytes(&md_bytes).map_err(|e| anyhow!("{label}: modelDescription.xml: {e}"))?;
    let id =
        md.co_simulation.as_ref().ok_or_else(|| anyhow!("{label}: no CoSimulation element"))?.model_identifier.clone();
    let so = entry(&mut z, &format!("binaries/linux64/{id}.so"))?;
    let kept: Vec<String> = z
        .file_names()
        .filter_map(|n| n.strip_prefix("resources/"))
        .filter(|r| !r.is_empty() && !r.ends_with('/') && keep(r) && !add.iter().any(|(a, _)| a == r))
        .map(str::to_string)
        .collect();
    let mut files = Vec::new();
    for r in kept {
        files.push((r.clone(), entry(&mut z, &format!("resources/{r}"))?));
    }
    files.extend(add.iter().cloned());
    static SEQ: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = SEQ.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let stage = std::env::temp_dir().join(format!("railrig-repackage-{}-{n}", std::process::id()));
    let res = stage.join("resources");
    let r = (|| {
        for (rel, bytes) in &files {
            if rel.split('/').any(|p| p == ".." || p.is_empty()) {
                bail!("{label}: resource path '{rel}' leaves resources/");
            }
            let p = res.join(rel);
            std::fs::create_dir_all(p.parent().unwrap_or(&res))
                .with_context(|| format!("creating {}", res.display()))?;
            std::fs::write(&p, bytes).with_context(|| format!("writing {}", p.display()))?;
        }
        std::fs::create_dir_all(&res).with_context(|| format!("creating {}", res.display()))?;
        let lib = stage.join(format!("lib{id}.so"));
        std::fs::write(&lib, &so).with_context(|| format!("writing {}", lib.display()))?;
        std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
        write_fmu(&label, &id, &lib, out_dir, Some(&res))
    })();
    let _ = std::fs::remove_dir_all(&stage);
    r
}
