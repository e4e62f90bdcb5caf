//! Bench and test support (feature `testing`): drive an FMU through its C ABI the way a master does, without
//! each bench re-declaring the `fmi2*` signatures and re-writing the instantiate/initialise/step boilerplate.
//!
//! - [`Api`]: the 34 FMI 2.0 co-simulation functions of one FMU binary as function pointers, either the
//!   symbols of an FMU crate linked into this binary ([`linked_fmu!`], what the benches use: the crate's rlib
//!   with its `export` feature on) or a shared library opened with `dlopen` ([`Api::load`], e.g. a packaged
//!   `binaries/linux64/<id>.so`). Either way every call is an indirect call into the exported `extern "C"`
//!   function, the same path a host takes after `dlsym`.
//! - [`Fmu`]: one instance on an `Api` (instantiated with the GUID and resources computed from the model's
//!   declarations, freed on drop), with the calls of a master's step loop as thin, inlined wrappers returning
//!   the raw `fmi2Status`, and [`Fmu::master_step`] = fmi2SetReal, fmi2DoStep, fmi2GetReal.
//! - [`cpu_time`]: per-thread CPU time of a loop, for `criterion`'s `iter_custom` on a machine shared with
//!   other builds (wall time there includes the time the thread waits for a core).
//!
//! ```ignore
//! let api = fmi_export::linked_fmu!(rr_actuator);
//! let mut fmu = Fmu::initialized::<RrActuator>(&api, None, |_| Ok(()))?;
//! c.bench_function("set 3 + step + get 4, CPU", |b| b.iter_custom(|n| cpu_time(n, || { fmu.master_step(..); })));
//! ```
#![allow(non_snake_case, clippy::missing_safety_doc)]
use crate::ffi::*;
use crate::model::Model;
use crate::resources::Resources;
use crate::{describe, Instance};
use std::ffi::{c_char, CString};
use std::path::Path;
use std::time::Duration;

type FnC = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
type FnGet<T> = unsafe extern "C" fn(fmi2Component, *const u32, usize, *mut T) -> fmi2Status;
type FnSet<T> = unsafe extern "C" fn(fmi2Component, *const u32, usize, *const T) -> fmi2Status;
type FnStatus<T> = unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut T) -> fmi2Status;

/// The 34 functions of one FMU binary (FMI 2.0 names without the `fmi2` prefix).
pub struct Api {
    /// Keeps a `dlopen`ed library loaded while its function pointers live; `None` for linked symbols (public
    /// only so that [`linked_fmu!`] can build the struct in the calling crate).
    #[doc(hidden)]
    pub __lib: Option<libloading::Library>,
    pub GetTypesPlatform: unsafe extern "C" fn() -> *const c_char,
    pub GetVersion: unsafe extern "C" fn() -> *const c_char,
    pub SetDebugLogging: unsafe extern "C" fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status,
    pub Instantiate: unsafe extern "C" fn(
        fmi2String,
        fmi2Type,
        fmi2String,
        fmi2String,
        *const fmi2CallbackFunctions,
        fmi2Boolean,
        fmi2Boolean,
    ) -> fmi2Component,
    pub FreeInstance: unsafe extern "C" fn(fmi2Component),
    pub SetupExperiment: unsafe extern "C" fn(fmi2Component, fmi2Boolean, f64, f64, fmi2Boolean, f64) -> fmi2Status,
    pub EnterInitializationMode: FnC,
    pub ExitInitializationMode: FnC,
    pub Terminate: FnC,
    pub Reset: FnC,
    pub GetReal: FnGet<f64>,
    pub GetInteger: FnGet<fmi2Integer>,
    pub GetBoolean: FnGet<fmi2Boolean>,
    pub GetString: FnGet<fmi2String>,
    pub SetReal: FnSet<f64>,
    pub SetInteger: FnSet<fmi2Integer>,
    pub SetBoolean: FnSet<fmi2Boolean>,
    pub SetString: FnSet<fmi2String>,
    pub GetFMUstate: unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    pub SetFMUstate: unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> fmi2Status,
    pub FreeFMUstate: unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    pub SerializedFMUstateSize: unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status,
    pub SerializeFMUstate: unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status,
    pub DeSerializeFMUstate:
        unsafe extern "C" fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate) -> fmi2Status,
    pub GetDirectionalDerivative:
        unsafe extern "C" fn(fmi2Component, *const u32, usize, *const u32, usize, *const f64, *mut f64) -> fmi2Status,
    pub SetRealInputDerivatives:
        unsafe extern "C" fn(fmi2Component, *const u32, usize, *const fmi2Integer, *const f64) -> fmi2Status,
    pub GetRealOutputDerivatives:
        unsafe extern "C" fn(fmi2Component, *const u32, usize, *const fmi2Integer, *mut f64) -> fmi2Status,
    pub DoStep: unsafe extern "C" fn(fmi2Component, f64, f64, fmi2Boolean) -> fmi2Status,
    pub CancelStep: FnC,
    pub GetStatus: FnStatus<fmi2Status>,
    pub GetRealStatus: FnStatus<f64>,
    pub GetIntegerStatus: FnStatus<fmi2Integer>,
    pub GetBooleanStatus: FnStatus<fmi2Boolean>,
    pub GetStringStatus: FnStatus<fmi2String>,
}

/// The [`Api`] of the FMU crate `$fmu` linked into this binary (its `export` feature on): its `export_fmu!`
/// functions, taken by Rust path, so a signature that drifted from [`Api`]'s fails to compile.
#[macro_export]
macro_rules! linked_fmu {
    ($fmu:ident) => {{
        use $fmu::__fmi2_exports as x;
        $crate::testing::Api {
            GetTypesPlatform: x::fmi2GetTypesPlatform,
            GetVersion: x::fmi2GetVersion,
            SetDebugLogging: x::fmi2SetDebugLogging,
            Instantiate: x::fmi2Instantiate,
            FreeInstance: x::fmi2FreeInstance,
            SetupExperiment: x::fmi2SetupExperiment,
            EnterInitializationMode: x::fmi2EnterInitializationMode,
            ExitInitializationMode: x::fmi2ExitInitializationMode,
            Terminate: x::fmi2Terminate,
            Reset: x::fmi2Reset,
            GetReal: x::fmi2GetReal,
            GetInteger: x::fmi2GetInteger,
            GetBoolean: x::fmi2GetBoolean,
            GetString: x::fmi2GetString,
            SetReal: x::fmi2SetReal,
            SetInteger: x::fmi2SetInteger,
            SetBoolean: x::fmi2SetBoolean,
            SetString: x::fmi2SetString,
            GetFMUstate: x::fmi2GetFMUstate,
            SetFMUstate: x::fmi2SetFMUstate,
            FreeFMUstate: x::fmi2FreeFMUstate,
            SerializedFMUstateSize: x::fmi2SerializedFMUstateSize,
            SerializeFMUstate: x::fmi2SerializeFMUstate,
            DeSerializeFMUstate: x::fmi2DeSerializeFMUstate,
            GetDirectionalDerivative: x::fmi2GetDirectionalDerivative,
            SetRealInputDerivatives: x::fmi2SetRealInputDerivatives,
            GetRealOutputDerivatives: x::fmi2GetRealOutputDerivatives,
            DoStep: x::fmi2DoStep,
            CancelStep: x::fmi2CancelStep,
            GetStatus: x::fmi2GetStatus,
            GetRealStatus: x::fmi2GetRealStatus,
            GetIntegerStatus: x::fmi2GetIntegerStatus,
            GetBooleanStatus: x::fmi2GetBooleanStatus,
            GetStringStatus: x::fmi2GetStringStatus,
            __lib: None,
        }
    }};
}

impl Api {
    /// `dlopen`s an FMU binary and resolves all 34 functions; the error names the file or the missing symbol.
    ///
    /// # Safety
    /// The library's initialisers run, and the symbols must have the FMI 2.0 signatures (true for any FMU
    /// built with `export_fmu!`).
    pub unsafe fn load(path: &Path) -> Result<Api, String> {
        let lib =
            unsafe { libloading::Library::new(path) }.map_err(|e| format!("cannot load {}: {e}", path.display()))?;
        macro_rules! sym {
            ($n:literal) => {
                *unsafe { lib.get(concat!($n, "\0").as_bytes()) }
                    .map_err(|e| format!("{}: no symbol {}: {e}", path.display(), $n))?
            };
        }
        Ok(Api {
            GetTypesPlatform: sym!("fmi2GetTypesPlatform"),
            GetVersion: sym!("fmi2GetVersion"),
            SetDebugLogging: sym!("fmi2SetDebugLogging"),
            Instantiate: sym!("fmi2Instantiate"),
            FreeInstance: sym!("fmi2FreeInstance"),
            SetupExperiment: sym!("fmi2SetupExperiment"),
            EnterInitializationMode: sym!("fmi2EnterInitializationMode"),
            ExitInitializationMode: sym!("fmi2ExitInitializationMode"),
            Terminate: sym!("fmi2Terminate"),
            Reset: sym!("fmi2Reset"),
            GetReal: sym!("fmi2GetReal"),
            GetInteger: sym!("fmi2GetInteger"),
            GetBoolean: sym!("fmi2GetBoolean"),
            GetString: sym!("fmi2GetString"),
            SetReal: sym!("fmi2SetReal"),
            SetInteger: sym!("fmi2SetInteger"),
            SetBoolean: sym!("fmi2SetBoolean"),
            SetString: sym!("fmi2SetString"),
            GetFMUstate: sym!("fmi2GetFMUstate"),
            SetFMUstate: sym!("fmi2SetFMUstate"),
            FreeFMUstate: sym!("fmi2FreeFMUstate"),
            SerializedFMUstateSize: sym!("fmi2SerializedFMUstateSize"),
            SerializeFMUstate: sym!("fmi2SerializeFMUstate"),
            DeSerializeFMUstate: sym!("fmi2DeSerializeFMUstate"),
            GetDirectionalDerivative: sym!("fmi2GetDirectionalDerivative"),
            SetRealInputDerivatives: sym!("fmi2SetRealInputDerivatives"),
            GetRealOutputDerivatives: sym!("fmi2GetRealOutputDerivatives"),
            DoStep: sym!("fmi2DoStep"),
            CancelStep: sym!("fmi2CancelStep"),
            GetStatus: sym!("fmi2GetStatus"),
            GetRealStatus: sym!("fmi2GetRealStatus"),
            GetIntegerStatus: sym!("fmi2GetIntegerStatus"),
            GetBooleanStatus: sym!("fmi2GetBooleanStatus"),
            GetStringStatus: sym!("fmi2GetStringStatus"),
            __lib: Some(lib),
        })
    }
}

/// `Err` naming the call unless `s` is fmi2OK.
pub fn check(s: fmi2Status, call: &str) -> Result<(), String> {
    match Status::from_c(s) {
        Some(Status::Ok) => Ok(()),
        Some(other) => Err(format!("{call} returned {}", other.as_str())),
        None => Err(format!("{call} returned {s}, not an fmi2Status")),
    }
}

/// `file://` URI of a directory, percent-encoded outside the unreserved characters and `/`.
pub fn file_uri(dir: &Path) -> String {
    let mut s = String::from("file://");
    for &b in dir.as_os_str().as_encoded_bytes() {
        if b.is_ascii_alphanumeric() || b"/-_.~".contains(&b) {
            s.push(b as char);
        } else {
            s.push_str(&format!("%{b:02X}"));
        }
    }
    s
}

/// One instance of an FMU on an [`Api`], freed on drop. No logger is installed (a bench wants none); a refused
/// fmi2Instantiate is re-run in process through [`Instance::new`] to word the error.
pub struct Fmu<'a> {
    api: &'a Api,
    comp: fmi2Component,
}

impl<'a> Fmu<'a> {
    /// fmi2Instantiate (co-simulation, loggingOn off) with the GUID of `M`'s declarations read from
    /// `resources` (the crate's `resources/` folder, or `None`).
    pub fn instantiate<M: Model>(api: &'a Api, resources: Option<&Path>) -> Result<Fmu<'a>, String> {
        let res = resources.map(Resources::at).unwrap_or_else(Resources::none);
        let vars =
            describe::variables::<M>(&res).map_err(|e| format!("{}: declarations: {}", M::INFO.identifier, e.0))?;
        let guid = CString::new(describe::guid(&M::INFO, &vars)).expect("GUID has no NUL");
        let uri = resources.map(|d| CString::new(file_uri(d)).expect("percent-encoded"));
        let name = c"bench";
        let cb = fmi2CallbackFunctions {
            logger: None,
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: std::ptr::null_mut(),
        };
        let uri_ptr = uri.as_ref().map_or(std::ptr::null(), |u| u.as_ptr());
        // SAFETY: every pointer is valid for the call; the FMU copies what it keeps.
        let comp = unsafe {
            (api.Instantiate)(name.as_ptr(), FMI2_CO_SIMULATION, guid.as_ptr(), uri_ptr, &cb, FMI2_FALSE, FMI2_FALSE)
        };
        if comp.is_null() {
            let why = match Instance::<M>::new("bench", None, res, None, false) {
                Err(e) => e,
                Ok(_) => "refused through the C ABI but not in process (GUID or resource URI?)".into(),
            };
            return Err(format!("fmi2Instantiate of {}: {why}", M::INFO.identifier));
        }
        Ok(Fmu { api, comp })
    }

    /// Instantiated, experiment set up at t = 0 (no tolerance, no stop time), `start` run in initialization
    /// mode (set start values there), initialised: ready for the first fmi2DoStep at t = 0.
    pub fn initialized<M: Model>(
        api: &'a Api,
        resources: Option<&Path>,
        start: impl FnOnce(&mut Fmu<'a>) -> Result<(), String>,
    ) -> Result<Fmu<'a>, String> {
        let mut f = Fmu::instantiate::<M>(api, resources)?;
        // SAFETY: live component.
        check(unsafe { (api.SetupExperiment)(f.comp, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0) }, "fmi2SetupExperiment")?;
        check(unsafe { (api.EnterInitializationMode)(f.comp) }, "fmi2EnterInitializationMode")?;
        start(&mut f)?;
        check(unsafe { (api.ExitInitializationMode)(f.comp) }, "fmi2ExitInitializationMode")?;
        Ok(f)
    }

    pub fn api(&self) -> &'a Api {
        self.api
    }
    /// The raw component, for calls without a wrapper here.
    pub fn component(&self) -> fmi2Component {
        self.comp
    }

    /// fmi2SetReal; `vr` and `values` must have the same length.
    #[inline]
    pub fn set_real(&mut self, vr: &[u32], values: &[f64]) -> fmi2Status {
        assert_eq!(vr.len(), values.len(), "fmi2SetReal: value references and values differ in length");
        // SAFETY: live component, arrays of the length passed.
        unsafe { (self.api.SetReal)(self.comp, vr.as_ptr(), vr.len(), values.as_ptr()) }
    }
    /// fmi2GetReal into `out`; same length as `vr`.
    #[inline]
    pub fn get_real(&mut self, vr: &[u32], out: &mut [f64]) -> fmi2Status {
        assert_eq!(vr.len(), out.len(), "fmi2GetReal: value references and values differ in length");
        // SAFETY: as above.
        unsafe { (self.api.GetReal)(self.comp, vr.as_ptr(), vr.len(), out.as_mut_ptr()) }
    }
    #[inline]
    pub fn set_integer(&mut self, vr: &[u32], values: &[fmi2Integer]) -> fmi2Status {
        assert_eq!(vr.len(), values.len(), "fmi2SetInteger: value references and values differ in length");
        // SAFETY: as above.
        unsafe { (self.api.SetInteger)(self.comp, vr.as_ptr(), vr.len(), values.as_ptr()) }
    }
    #[inline]
    pub fn get_integer(&mut self, vr: &[u32], out: &mut [fmi2Integer]) -> fmi2Status {
        assert_eq!(vr.len(), out.len(), "fmi2GetInteger: value references and values differ in length");
        // SAFETY: as above.
        unsafe { (self.api.GetInteger)(self.comp, vr.as_ptr(), vr.len(), out.as_mut_ptr()) }
    }
    /// fmi2SetRealInputDerivatives; all three of the same length.
    #[inline]
    pub fn set_real_input_derivatives(&mut self, vr: &[u32], order: &[fmi2Integer], values: &[f64]) -> fmi2Status {
        assert!(vr.len() == order.len() && vr.len() == values.len(), "fmi2SetRealInputDerivatives: lengths differ");
        // SAFETY: as above.
        unsafe { (self.api.SetRealInputDerivatives)(self.comp, vr.as_ptr(), vr.len(), order.as_ptr(), values.as_ptr()) }
    }
    /// fmi2DoStep from `t` over `h` (noSetFMUStatePriorToCurrentPoint = true, as a master without rollback).
    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: live component.
        unsafe { (self.api.DoStep)(self.comp, t, h, FMI2_TRUE) }
    }
    /// What a master does per FMU and step: set the inputs, step, read the outputs. Returns the worst status.
    #[inline]
    pub fn master_step(
        &mut self,
        in_vr: &[u32],
        inputs: &[f64],
        t: f64,
        h: f64,
        out_vr: &[u32],
        out: &mut [f64],
    ) -> fmi2Status {
        let s1 = self.set_real(in_vr, inputs);
        let s2 = self.do_step(t, h);
        let s3 = self.get_real(out_vr, out);
        s1.max(s2).max(s3)
    }
}

impl Drop for Fmu<'_> {
    fn drop(&mut self) {
        // SAFETY: the component is live and freed once.
        unsafe { (self.api.FreeInstance)(self.comp) }
    }
}

#[repr(C)]
struct Timespec {
    tv_sec: i64,
    tv_nsec: i64,
}
unsafe extern "C" {
    fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
}
/// Linux `CLOCK_THREAD_CPUTIME_ID`.
const CLOCK_THREAD_CPUTIME_ID: i32 = 3;

/// CPU time this thread has used [ns].
pub fn cpu_ns() -> u64 {
    let mut t = Timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: valid out pointer; this clock exists on every Linux since 2.6.12.
    unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) };
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

/// Runs `f` `iters` times and returns the CPU time it took: `b.iter_custom(|n| cpu_time(n, || ...))`.
pub fn cpu_time(iters: u64, mut f: impl FnMut()) -> Duration {
    let t0 = cpu_ns();
    for _ in 0..iters {
        f();
    }
    Duration::from_nanos(cpu_ns().saturating_sub(t0))
}
