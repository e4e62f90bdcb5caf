//! Shared by the fmi_* tests: builds the FMUs once per test binary (through the packaging library, so a clean
//! clone works), extracts them, and loads a binary through its C ABI exactly as a host does (dlopen + dlsym).
#![allow(dead_code, non_snake_case)]
use fmi_export::ffi::*;
use std::ffi::{c_char, c_void, CStr, CString};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

/// `target/fmu-test/<this test binary>`: rr_msd packaged once per test binary.
pub fn packaged_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let root = railrig_tests::workspace_root();
        let exe = std::env::current_exe().unwrap();
        let name = exe.file_stem().unwrap().to_string_lossy().into_owned();
        let out = root.join("target/fmu-test").join(name);
        railrig::package::package_selected(&root, &out, Some(&["rr_msd"])).expect("packaging rr_msd");
        out
    })
}

pub fn msd_fmu() -> PathBuf {
    packaged_dir().join("rr_msd.fmu")
}

/// Extracts an FMU into a fresh temporary directory (optionally below a subdirectory name with spaces etc.).
pub fn extract(fmu: &Path, subdir: &str) -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join(subdir);
    std::fs::create_dir_all(&dir).unwrap();
    let f = std::fs::File::open(fmu).unwrap();
    zip::ZipArchive::new(f).unwrap().extract(&dir).unwrap();
    (tmp, dir)
}

/// The 34 functions of one loaded FMU binary, resolved by dlopen + dlsym: the export layer's test harness.
pub use fmi_export::testing::Api;

/// One message the FMU logged: (instance name, status, category, format, message).
#[derive(Debug, Clone)]
pub struct Logged {
    pub instance: String,
    pub status: i32,
    pub category: String,
    pub format: String,
    pub message: String,
}

/// What componentEnvironment points to in these tests.
#[derive(Default)]
pub struct Env {
    pub log: Mutex<Vec<Logged>>,
}

impl Env {
    pub fn messages(&self) -> Vec<Logged> {
        self.log.lock().unwrap().clone()
    }
    pub fn text(&self) -> String {
        self.messages().iter().map(|l| format!("[{}] {}", l.category, l.message)).collect::<Vec<_>>().join("\n")
    }
    pub fn clear(&self) {
        self.log.lock().unwrap().clear();
    }
}

unsafe fn cstr(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".into()
    } else {
        CStr::from_ptr(p).to_string_lossy().into_owned()
    }
}

/// Receives the FMU's `(env, name, status, category, "%s", message)`. Declared with the one variadic argument
/// the layer always passes: on x86-64 System V a variadic call with these arguments lands in this non-variadic
/// function exactly (Rust cannot define C-variadic functions on stable).
unsafe extern "C" fn test_logger(
    env: *mut c_void,
    name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    format: fmi2String,
    arg: *const c_char,
) {
    let entry = Logged {
        instance: cstr(name),
        status,
        category: cstr(category),
        format: cstr(format),
        message: if cstr(format) == "%s" { cstr(arg) } else { "<format was not %s>".into() },
    };
    if env.is_null() {
        NULL_ENV_LOG.lock().unwrap().push(entry);
    } else {
        (*(env as *const Env)).log.lock().unwrap().push(entry);
    }
}

/// Messages logged with componentEnvironment == NULL.
pub static NULL_ENV_LOG: Mutex<Vec<Logged>> = Mutex::new(Vec::new());

pub fn logger() -> fmi2CallbackLogger {
    type Variadic = unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
    // SAFETY: see test_logger.
    Some(unsafe { std::mem::transmute::<*const (), Variadic>(test_logger as *const ()) })
}

pub fn callbacks(env: &Env) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: logger(),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: env as *const Env as *mut c_void,
    }
}

/// An extracted rr_msd FMU with its binary loaded.
pub struct Fmu {
    pub _tmp: tempfile::TempDir,
    pub dir: PathBuf,
    pub api: Api,
    pub guid: CString,
    pub resource_uri: CString,
}

pub fn percent_encode(p: &Path) -> String {
    let mut s = String::new();
    for &b in p.as_os_str().as_encoded_bytes() {
        if b.is_ascii_alphanumeric() || b"/-_.~".contains(&b) {
            s.push(b as char);
        } else {
            s.push_str(&format!("%{b:02X}"));
        }
    }
    s
}

impl Fmu {
    pub fn open(fmu: &Path, subdir: &str) -> Fmu {
        let (tmp, dir) = extract(fmu, subdir);
        let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).unwrap();
        let md = modeldesc::ModelDescription::parse(&xml).unwrap();
        let id = md.co_simulation.as_ref().unwrap().model_identifier.clone();
        // SAFETY: a binary built by export_fmu! (our packaging), so the symbols have the FMI 2.0 signatures.
        let api = unsafe { Api::load(&dir.join(format!("binaries/linux64/{id}.so"))) }.expect("loading the FMU binary");
        let uri = format!("file://{}", percent_encode(&dir.join("resources")));
        Fmu { _tmp: tmp, api, guid: CString::new(md.guid).unwrap(), resource_uri: CString::new(uri).unwrap(), dir }
    }
    pub fn msd() -> Fmu {
        Fmu::open(&msd_fmu(), "fmu")
    }
    /// fmi2Instantiate with the right GUID and resources and a logger writing into `env`.
    pub fn instantiate(&self, name: &str, env: &Env) -> Instance<'_> {
        let cb = callbacks(env);
        let n = CString::new(name).unwrap();
        let c = unsafe {
            (self.api.Instantiate)(
                n.as_ptr(),
                FMI2_CO_SIMULATION,
                self.guid.as_ptr(),
                self.resource_uri.as_ptr(),
                &cb,
                0,
                1,
            )
        };
        assert!(!c.is_null(), "instantiate failed: {}", env.text());
        Instance { fmu: self, c }
    }
}

/// A live component; freed on drop.
pub struct Instance<'a> {
    pub fmu: &'a Fmu,
    pub c: fmi2Component,
}

unsafe impl Send for Instance<'_> {}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        unsafe { (self.fmu.api.FreeInstance)(self.c) }
    }
}

impl Instance<'_> {
    pub fn api(&self) -> &Api {
        &self.fmu.api
    }
    pub fn setup(&self, stop: Option<f64>) -> i32 {
        unsafe { (self.api().SetupExperiment)(self.c, 0, 0.0, 0.0, stop.is_some() as i32, stop.unwrap_or(0.0)) }
    }
    pub fn init(&self) {
        unsafe {
            assert_eq!((self.api().EnterInitializationMode)(self.c), 0);
            assert_eq!((self.api().ExitInitializationMode)(self.c), 0);
        }
    }
    pub fn set_real(&self, vr: u32, x: f64) -> i32 {
        unsafe { (self.api().SetReal)(self.c, &vr, 1, &x) }
    }
    pub fn get_real(&self, vr: u32) -> (i32, f64) {
        let mut x = f64::NAN;
        let s = unsafe { (self.api().GetReal)(self.c, &vr, 1, &mut x) };
        (s, x)
    }
    pub fn real(&self, vr: u32) -> f64 {
        let (s, x) = self.get_real(vr);
        assert_eq!(s, 0, "fmi2GetReal({vr})");
        x
    }
    pub fn step(&self, t: f64, h: f64) -> i32 {
        unsafe { (self.api().DoStep)(self.c, t, h, 1) }
    }
    pub fn set_string(&self, vr: u32, s: &str) -> i32 {
        let cs = CString::new(s).unwrap();
        let p = cs.as_ptr();
        unsafe { (self.api().SetString)(self.c, &vr, 1, &p) }
    }
    pub fn set_debug_logging(&self, on: bool, cats: &[&str]) -> i32 {
        let owned: Vec<CString> = cats.iter().map(|c| CString::new(*c).unwrap()).collect();
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        unsafe { (self.api().SetDebugLogging)(self.c, on as i32, ptrs.len(), ptrs.as_ptr()) }
    }
    /// fmi2GetFMUstate + fmi2SerializeFMUstate, freeing the handle.
    pub fn serialize(&self) -> Vec<u8> {
        unsafe {
            let mut st: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!((self.api().GetFMUstate)(self.c, &mut st), 0);
            let mut n = 0usize;
            assert_eq!((self.api().SerializedFMUstateSize)(self.c, st, &mut n), 0);
            let mut buf = vec![0u8; n];
            assert_eq!((self.api().SerializeFMUstate)(self.c, st, buf.as_mut_ptr() as *mut c_char, n), 0);
            assert_eq!((self.api().FreeFMUstate)(self.c, &mut st), 0);
            assert!(st.is_null());
            buf
        }
    }
    /// fmi2DeSerializeFMUstate + fmi2SetFMUstate; returns (deserialize status, set status).
    pub fn restore(&self, bytes: &[u8]) -> (i32, i32) {
        unsafe {
            let mut st: fmi2FMUstate = std::ptr::null_mut();
            let d = (self.api().DeSerializeFMUstate)(self.c, bytes.as_ptr() as *const c_char, bytes.len(), &mut st);
            if d != 0 {
                assert!(st.is_null(), "a refused blob must not produce a handle");
                return (d, -1);
            }
            let s = (self.api().SetFMUstate)(self.c, st);
            assert_eq!((self.api().FreeFMUstate)(self.c, &mut st), 0);
            (d, s)
        }
    }
}
