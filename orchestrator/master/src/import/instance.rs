//! An in-process FMI 2.0 co-simulation instance behind the [`Slave`] trait.
use super::ffi::{self, CallbackFunctions, Component, FmuState};
use super::Fmu;
use crate::slave::{LogLine, Slave, SlaveError, SlaveResult, StateId, Status, StepResult};
use crate::time::{Duration, Time};
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::sync::{Arc, Mutex};

/// The component environment: starts with the sink the C logger shim calls (see logger.c).
#[repr(C)]
struct LogEnv {
    sink: unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char),
    lines: Mutex<std::collections::VecDeque<LogLine>>,
}

/// Keeps the latest this many unread lines per instance (a chatty FMU must not grow memory without bound, and
/// the last lines, which explain a failure, must survive).
const MAX_LOG_LINES: usize = 1000;

unsafe extern "C" fn sink(
    env: *mut c_void,
    _instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let text = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    // SAFETY: env is the LogEnv we passed to fmi2Instantiate; it outlives the instance.
    let env = unsafe { &*(env as *const LogEnv) };
    if let Ok(mut lines) = env.lines.lock() {
        if lines.len() >= MAX_LOG_LINES {
            lines.pop_front();
        }
        lines.push_back(LogLine { status: Status::from_raw(status), category: text(category), message: text(message) });
    }
}

pub struct Fmi2Slave {
    fmu: Arc<Fmu>,
    name: String,
    c: Component,
    env: Box<LogEnv>,
    _callbacks: Box<CallbackFunctions>,
    states: Vec<FmuState>,
    terminated: bool,
    // Call buffers, reused so that a step allocates nothing.
    bool_buf: Vec<c_int>,
    order_buf: Vec<c_int>,
    str_buf: Vec<Vec<u8>>,
    ptr_buf: Vec<*const c_char>,
}

// SAFETY: the instance is used from one thread at a time (the master owns it exclusively); FMI 2.0 allows an
// instance to move between threads as long as calls are not concurrent.
unsafe impl Send for Fmi2Slave {}

impl Fmi2Slave {
    pub(crate) fn new(fmu: Arc<Fmu>, name: &str) -> Result<Fmi2Slave, SlaveError> {
        let env = Box::new(LogEnv { sink, lines: Mutex::new(std::collections::VecDeque::new()) });
        let callbacks = Box::new(CallbackFunctions {
            logger: ffi::railrig_fmi2_logger,
            allocate_memory: ffi::calloc,
            free_memory: ffi::free,
            step_finished: None,
            component_environment: &*env as *const LogEnv as *mut c_void,
        });
        let fail = |env: &LogEnv, what: String| SlaveError {
            instance: name.to_string(),
            call: "fmi2Instantiate",
            status: Status::Error,
            log: {
                let mut l: Vec<LogLine> =
                    std::mem::take(&mut *env.lines.lock().unwrap_or_else(|e| e.into_inner())).into();
                l.insert(0, LogLine { status: Status::Error, category: "master".into(), message: what });
                l
            },
        };
        let cname = CString::new(name).map_err(|_| fail(&env, "instance name contains NUL".into()))?;
        let guid = CString::new(fmu.md.guid.clone()).map_err(|_| fail(&env, "GUID contains NUL".into()))?;
        let uri = resource_uri(&fmu.dir().join("resources"));
        let curi = CString::new(uri).map_err(|_| fail(&env, "resource path contains NUL".into()))?;
        // SAFETY: valid C strings and callbacks that live as long as the instance (boxed, owned by the slave).
        let c = unsafe { (fmu.api.instantiate)(cname.as_ptr(), 1, guid.as_ptr(), curi.as_ptr(), &*callbacks, 0, 1) };
        if c.is_null() {
            return Err(fail(
                &env,
                format!(
                    "fmi2Instantiate returned NULL (GUID {} from modelDescription.xml of {})",
                    fmu.md.guid,
                    fmu.source.display()
                ),
            ));
        }
        let mut slave = Fmi2Slave {
            fmu,
            name: name.to_string(),
            c,
            env,
            _callbacks: callbacks,
            states: Vec::new(),
            terminated: false,
            bool_buf: Vec::new(),
            order_buf: Vec::new(),
            str_buf: Vec::new(),
            ptr_buf: Vec::new(),
        };
        slave.quiet_logging();
        Ok(slave)
    }

    /// After fmi2Discard from the step `t`..`t + dt`: whether the FMU ended the simulation (fmi2Terminated) and
    /// where (fmi2LastSuccessfulTime, within the step). A status call that fails leaves a plain discard.
    fn discarded(&mut self, t: Time, dt: Duration) -> StepResult {
        const LAST_SUCCESSFUL_TIME: c_int = 2;
        const TERMINATED: c_int = 3;
        let mut terminated: c_int = 0;
        // SAFETY: a live instance and an out pointer to a local.
        let s = unsafe { (self.fmu.api.get_boolean_status)(self.c, TERMINATED, &mut terminated) };
        if !matches!(Status::from_raw(s), Status::Ok | Status::Warning) || terminated == 0 {
            return StepResult::Discarded;
        }
        let mut last = f64::NAN;
        // SAFETY: as above.
        let s = unsafe { (self.fmu.api.get_real_status)(self.c, LAST_SUCCESSFUL_TIME, &mut last) };
        let ticks = last * crate::time::TICKS_PER_SECOND as f64;
        let end = t.after(dt);
        let reached = if matches!(Status::from_raw(s), Status::Ok | Status::Warning)
            && ticks >= t.0 as f64
            && ticks <= end.0 as f64
        {
            Time(ticks.round() as i64)
        } else {
            t
        };
        StepResult::Terminated { reached }
    }

    /// Debug logging stays on (so failures are explained) but only for the categories that report problems
    /// (names containing error, warning, discard or fatal), when the FMU lists any: per-call tracing
    /// categories would otherwise cost more than the step itself.
    fn quiet_logging(&mut self) {
        let wanted: Vec<CString> = self
            .fmu
            .md
            .log_categories
            .iter()
            .filter(|c| {
                ["error", "warning", "discard", "fatal"].iter().any(|k| c.name.to_ascii_lowercase().contains(k))
            })
            .filter_map(|c| CString::new(c.name.clone()).ok())
            .collect();
        if wanted.is_empty() {
            return;
        }
        let ptrs: Vec<*const c_char> = wanted.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: live instance, valid C strings for the duration of the call. A refusal keeps all categories.
        let _ = unsafe { (self.fmu.api.set_debug_logging)(self.c, 1, ptrs.len(), ptrs.as_ptr()) };
    }

    fn check(&mut self, call: &'static str, s: ffi::Status) -> SlaveResult<()> {
        match Status::from_raw(s) {
            Status::Ok | Status::Warning => Ok(()),
            status => Err(SlaveError { instance: self.name.clone(), call, status, log: self.take_log() }),
        }
    }
}

/// `file://` URI of a folder, percent-encoding what is not unreserved (FMI 2.0 §2.1.5).
fn resource_uri(p: &std::path::Path) -> String {
    let mut s = String::from("file://");
    for b in p.to_string_lossy().bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            s.push(b as char);
        } else {
            s.push_str(&format!("%{b:02X}"));
        }
    }
    s
}

fn lens(call: &'static str, name: &str, a: usize, b: usize) -> SlaveResult<()> {
    if a == b {
        Ok(())
    } else {
        Err(SlaveError {
            instance: name.to_string(),
            call,
            status: Status::Error,
            log: vec![LogLine {
                status: Status::Error,
                category: "master".into(),
                message: format!("{a} references but {b} values"),
            }],
        })
    }
}

impl Slave for Fmi2Slave {
    fn instance_name(&self) -> &str {
        &self.name
    }

    fn enter_initialization(&mut self, start: Time, stop: Option<Time>, tolerance: Option<f64>) -> SlaveResult<()> {
        let api = &self.fmu.api;
        // SAFETY: c is a live instance; plain values.
        let s = unsafe {
            (api.setup_experiment)(
                self.c,
                tolerance.is_some() as c_int,
                tolerance.unwrap_or(0.0),
                start.secs(),
                stop.is_some() as c_int,
                stop.map_or(0.0, |t| t.secs()),
            )
        };
        self.check("fmi2SetupExperiment", s)?;
        let s = unsafe { (self.fmu.api.enter_initialization_mode)(self.c) };
        self.check("fmi2EnterInitializationMode", s)
    }

    fn exit_initialization(&mut self) -> SlaveResult<()> {
        let s = unsafe { (self.fmu.api.exit_initialization_mode)(self.c) };
        self.check("fmi2ExitInitializationMode", s)
    }

    fn get_real(&mut self, vr: &[u32], out: &mut [f64]) -> SlaveResult<()> {
        lens("fmi2GetReal", &self.name, vr.len(), out.len())?;
        let s = unsafe { (self.fmu.api.get_real)(self.c, vr.as_ptr(), vr.len(), out.as_mut_ptr()) };
        self.check("fmi2GetReal", s)
    }

    fn set_real(&mut self, vr: &[u32], values: &[f64]) -> SlaveResult<()> {
        lens("fmi2SetReal", &self.name, vr.len(), values.len())?;
        let s = unsafe { (self.fmu.api.set_real)(self.c, vr.as_ptr(), vr.len(), values.as_ptr()) };
        self.check("fmi2SetReal", s)
    }

    fn get_integer(&mut self, vr: &[u32], out: &mut [i32]) -> SlaveResult<()> {
        lens("fmi2GetInteger", &self.name, vr.len(), out.len())?;
        let s = unsafe { (self.fmu.api.get_integer)(self.c, vr.as_ptr(), vr.len(), out.as_mut_ptr()) };
        self.check("fmi2GetInteger", s)
    }

    fn set_integer(&mut self, vr: &[u32], values: &[i32]) -> SlaveResult<()> {
        lens("fmi2SetInteger", &self.name, vr.len(), values.len())?;
        let s = unsafe { (self.fmu.api.set_integer)(self.c, vr.as_ptr(), vr.len(), values.as_ptr()) };
        self.check("fmi2SetInteger", s)
    }

    fn get_boolean(&mut self, vr: &[u32], out: &mut [bool]) -> SlaveResult<()> {
        lens("fmi2GetBoolean", &self.name, vr.len(), out.len())?;
        self.bool_buf.resize(vr.len(), 0);
        let s = unsafe { (self.fmu.api.get_boolean)(self.c, vr.as_ptr(), vr.len(), self.bool_buf.as_mut_ptr()) };
        self.check("fmi2GetBoolean", s)?;
        for (o, b) in out.iter_mut().zip(&self.bool_buf) {
            *o = *b != 0;
        }
        Ok(())
    }

    fn set_boolean(&mut self, vr: &[u32], values: &[bool]) -> SlaveResult<()> {
        lens("fmi2SetBoolean", &self.name, vr.len(), values.len())?;
        self.bool_buf.clear();
        self.bool_buf.extend(values.iter().map(|&b| b as c_int));
        let s = unsafe { (self.fmu.api.set_boolean)(self.c, vr.as_ptr(), vr.len(), self.bool_buf.as_ptr()) };
        self.check("fmi2SetBoolean", s)
    }

    fn get_string(&mut self, vr: &[u32], out: &mut [String]) -> SlaveResult<()> {
        lens("fmi2GetString", &self.name, vr.len(), out.len())?;
        self.ptr_buf.clear();
        self.ptr_buf.resize(vr.len(), std::ptr::null());
        let s = unsafe { (self.fmu.api.get_string)(self.c, vr.as_ptr(), vr.len(), self.ptr_buf.as_mut_ptr()) };
        self.check("fmi2GetString", s)?;
        for (o, &p) in out.iter_mut().zip(&self.ptr_buf) {
            o.clear();
            if !p.is_null() {
                // SAFETY: FMI 2.0: the strings stay valid until the next call on this instance; copied now.
                o.push_str(&unsafe { CStr::from_ptr(p) }.to_string_lossy());
            }
        }
        Ok(())
    }

    fn set_string(&mut self, vr: &[u32], values: &[String]) -> SlaveResult<()> {
        lens("fmi2SetString", &self.name, vr.len(), values.len())?;
        self.str_buf.resize_with(values.len(), Vec::new);
        for (b, v) in self.str_buf.iter_mut().zip(values) {
            b.clear();
            // a C string ends at the first NUL: drop embedded ones rather than truncate silently
            b.extend(v.bytes().filter(|&c| c != 0));
            b.push(0);
        }
        self.ptr_buf.clear();
        self.ptr_buf.extend(self.str_buf.iter().map(|b| b.as_ptr() as *const c_char));
        let s = unsafe { (self.fmu.api.set_string)(self.c, vr.as_ptr(), vr.len(), self.ptr_buf.as_ptr()) };
        self.check("fmi2SetString", s)
    }

    fn set_real_input_derivatives(&mut self, vr: &[u32], values: &[f64]) -> SlaveResult<()> {
        lens("fmi2SetRealInputDerivatives", &self.name, vr.len(), values.len())?;
        self.order_buf.resize(vr.len(), 1);
        let s = unsafe {
            (self.fmu.api.set_real_input_derivatives)(
                self.c,
                vr.as_ptr(),
                vr.len(),
                self.order_buf.as_ptr(),
                values.as_ptr(),
            )
        };
        self.check("fmi2SetRealInputDerivatives", s)
    }

    fn do_step(&mut self, t: Time, dt: Duration) -> SlaveResult<StepResult> {
        let s = unsafe { (self.fmu.api.do_step)(self.c, t.secs(), dt.secs(), 1) };
        match Status::from_raw(s) {
            Status::Ok | Status::Warning => Ok(StepResult::Complete),
            Status::Discard => Ok(self.discarded(t, dt)),
            status => Err(SlaveError { instance: self.name.clone(), call: "fmi2DoStep", status, log: self.take_log() }),
        }
    }

    fn save_state(&mut self, reuse: Option<StateId>) -> SlaveResult<StateId> {
        match reuse {
            Some(StateId(i)) if i < self.states.len() => {
                let mut st = self.states[i];
                let s = unsafe { (self.fmu.api.get_fmu_state)(self.c, &mut st) };
                self.check("fmi2GetFMUstate", s)?;
                self.states[i] = st;
                Ok(StateId(i))
            }
            _ => {
                let mut st: FmuState = std::ptr::null_mut();
                let s = unsafe { (self.fmu.api.get_fmu_state)(self.c, &mut st) };
                self.check("fmi2GetFMUstate", s)?;
                self.states.push(st);
                Ok(StateId(self.states.len() - 1))
            }
        }
    }

    fn restore_state(&mut self, id: StateId) -> SlaveResult<()> {
        let st = *self.states.get(id.0).ok_or_else(|| SlaveError {
            instance: self.name.clone(),
            call: "fmi2SetFMUstate",
            status: Status::Error,
            log: vec![LogLine {
                status: Status::Error,
                category: "master".into(),
                message: format!("no saved state {}", id.0),
            }],
        })?;
        let s = unsafe { (self.fmu.api.set_fmu_state)(self.c, st) };
        self.check("fmi2SetFMUstate", s)
    }

    fn terminate(&mut self) -> SlaveResult<()> {
        if self.terminated {
            return Ok(());
        }
        self.terminated = true;
        let s = unsafe { (self.fmu.api.terminate)(self.c) };
        self.check("fmi2Terminate", s)
    }

    fn take_log(&mut self) -> Vec<LogLine> {
        std::mem::take(&mut *self.env.lines.lock().unwrap_or_else(|e| e.into_inner())).into()
    }
}

impl Drop for Fmi2Slave {
    fn drop(&mut self) {
        // SAFETY: states and the instance were created by this library and are freed exactly once.
        unsafe {
            for st in self.states.iter_mut() {
                if !st.is_null() {
                    (self.fmu.api.free_fmu_state)(self.c, st);
                }
            }
            (self.fmu.api.free_instance)(self.c);
        }
    }
}
