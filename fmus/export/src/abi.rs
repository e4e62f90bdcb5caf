//! The C side of the 34 entry points, generic over the model. `export_fmu!` expands unmangled `extern "C"`
//! functions in the FMU crate that call these. Here, and only here, pointers are touched: each function checks
//! its component and arrays for NULL, converts them to slices and strings, calls the safe [`Instance`] method
//! inside `catch_unwind`, and turns a panic into `fmi2Fatal` (nothing unwinds into the host).
#![allow(clippy::missing_safety_doc)]
use crate::ffi::*;
use crate::instance::{Instance, StatusValue};
use crate::log::LogSink;
use crate::model::Model;
use crate::resources::Resources;
use crate::state::Call;
use std::ffi::{c_char, c_int, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// First field of every component: detects a NULL-adjacent garbage pointer or a freed instance in the common
/// case (a host passing random memory cannot be detected in general).
const COMPONENT_MAGIC: u64 = 0x5252_464d_5532_4350; // "RRFMU2CP"
const STATE_MAGIC: u64 = 0x5252_464d_5532_5354; // "RRFMU2ST"

#[repr(C)]
pub struct Component<M: Model> {
    magic: u64,
    pub inst: Instance<M>,
    /// Backing store of the pointers fmi2GetString hands out; valid until the next fmi2GetString.
    strings: Vec<CString>,
}

/// What an `fmi2FMUstate` points to: the blob of `blob.rs`.
#[repr(C)]
struct StateHandle {
    magic: u64,
    bytes: Vec<u8>,
}

struct HostLogger {
    f: unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...),
    env: fmi2ComponentEnvironment,
    name: CString,
}
// The host's environment pointer is only handed back to the host's own logger.
unsafe impl Send for HostLogger {}

impl HostLogger {
    fn call(&self, status: Status, category: &str, message: &str) {
        let cat = cstring_lossy(category);
        let msg = cstring_lossy(message);
        // SAFETY: host-provided logger; the format is our own "%s" with one C-string argument, never user text.
        unsafe {
            (self.f)(self.env, self.name.as_ptr(), status as fmi2Status, cat.as_ptr(), c"%s".as_ptr(), msg.as_ptr())
        }
    }
}

fn cstring_lossy(s: &str) -> CString {
    CString::new(s.replace('\0', "\u{FFFD}")).expect("NULs replaced")
}

fn sink_for(functions: *const fmi2CallbackFunctions, instance_name: &str) -> Option<LogSink> {
    if functions.is_null() {
        return None;
    }
    // SAFETY: non-NULL; the host promises a valid callback struct for the duration of fmi2Instantiate and we copy
    // what we need out of it.
    let cb = unsafe { &*functions };
    let f = cb.logger?;
    let host = HostLogger { f, env: cb.component_environment, name: cstring_lossy(instance_name) };
    Some(Box::new(move |status, category, message| host.call(status, category, message)))
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".into()
    }
}

unsafe fn component<'a, M: Model>(c: fmi2Component) -> Option<&'a mut Component<M>> {
    if c.is_null() {
        return None;
    }
    let comp = c as *mut Component<M>;
    if (*comp).magic != COMPONENT_MAGIC {
        return None;
    }
    Some(&mut *comp)
}

/// Runs `f` on the component with the panic guard. NULL or foreign component → fmi2Error (nothing to log to).
unsafe fn with<M: Model>(c: fmi2Component, call: Call, f: impl FnOnce(&mut Component<M>) -> Status) -> fmi2Status {
    let Some(comp) = component::<M>(c) else { return Status::Error as fmi2Status };
    let ptr: *mut Component<M> = comp;
    match catch_unwind(AssertUnwindSafe(|| f(&mut *ptr))) {
        Ok(s) => s as fmi2Status,
        Err(p) => {
            let msg = panic_message(&*p);
            let _ = catch_unwind(AssertUnwindSafe(|| (*ptr).inst.fatal(call, &msg)));
            Status::Fatal as fmi2Status
        }
    }
}

/// `&[T]` from a C array; NULL is fine only for an empty array.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts(p, n))
    }
}
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts_mut(p, n))
    }
}

fn null_arg<M: Model>(comp: &mut Component<M>, call: Call, what: &str) -> Status {
    comp.inst.fail(call, &format!("{what} is NULL"))
}

// ---- entry points ---------------------------------------------------------------------------------------------

pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}
pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

/// fmi2Instantiate: NULL on any failure, logged to the host's logger when it gave one. Tolerates NULL
/// `functions`, a NULL logger and a NULL componentEnvironment. Copies every string it is given.
pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let r = catch_unwind(AssertUnwindSafe(|| {
        let name = if instance_name.is_null() { None } else { CStr::from_ptr(instance_name).to_str().ok() };
        let log_name = name.unwrap_or("?");
        let refuse = |msg: &str| {
            if let Some(mut s) = sink_for(functions, log_name) {
                s(Status::Error, "logStatusError", &format!("fmi2Instantiate: {msg}"));
            }
            std::ptr::null_mut()
        };
        let Some(name) = name else {
            return refuse("instanceName is NULL or not UTF-8");
        };
        if fmu_type != FMI2_CO_SIMULATION {
            return refuse(&format!("fmuType {fmu_type}: this FMU supports Co-Simulation (1) only"));
        }
        if guid.is_null() {
            return refuse("fmuGUID is NULL");
        }
        let Ok(guid) = CStr::from_ptr(guid).to_str() else { return refuse("fmuGUID is not UTF-8") };
        let resources = if resource_location.is_null() {
            Resources::none()
        } else {
            let Ok(uri) = CStr::from_ptr(resource_location).to_str() else {
                return refuse("fmuResourceLocation is not UTF-8");
            };
            match Resources::from_uri(uri) {
                Ok(r) => r,
                Err(e) => return refuse(&e),
            }
        };
        match Instance::<M>::new(name, Some(guid), resources, sink_for(functions, name), logging_on != 0) {
            Ok(inst) => {
                let comp = Box::new(Component { magic: COMPONENT_MAGIC, inst, strings: Vec::new() });
                Box::into_raw(comp) as fmi2Component
            }
            Err(_) => std::ptr::null_mut(), // already logged
        }
    }));
    r.unwrap_or(std::ptr::null_mut())
}

pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    let Some(comp) = component::<M>(c) else { return };
    if comp.inst.begin(Call::FreeInstance).is_err() {
        return;
    }
    comp.magic = 0;
    let b = Box::from_raw(comp as *mut Component<M>);
    let _ = catch_unwind(AssertUnwindSafe(move || drop(b)));
}

pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    on: fmi2Boolean,
    n: usize,
    cats: *const fmi2String,
) -> fmi2Status {
    with::<M>(c, Call::SetDebugLogging, |comp| {
        let Some(cats) = slice(cats, n) else { return null_arg(comp, Call::SetDebugLogging, "categories") };
        let mut names = Vec::with_capacity(n);
        for &p in cats {
            if p.is_null() {
                return null_arg(comp, Call::SetDebugLogging, "a category name");
            }
            names.push(CStr::from_ptr(p).to_string_lossy().into_owned());
        }
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        comp.inst.set_debug_logging(on != 0, &refs)
    })
}

pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: f64,
    start: f64,
    stop_defined: fmi2Boolean,
    stop: f64,
) -> fmi2Status {
    with::<M>(c, Call::SetupExperiment, |comp| {
        comp.inst.setup_experiment(
            (tolerance_defined != 0).then_some(tolerance),
            start,
            (stop_defined != 0).then_some(stop),
        )
    })
}

pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    with::<M>(c, Call::EnterInitializationMode, |comp| comp.inst.enter_initialization_mode())
}
pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    with::<M>(c, Call::ExitInitializationMode, |comp| comp.inst.exit_initialization_mode())
}
pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    with::<M>(c, Call::Terminate, |comp| comp.inst.terminate())
}
pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    with::<M>(c, Call::Reset, |comp| comp.inst.reset())
}

// The getters write straight into the host's array: no temporary per call (this is the per-step hot path).
pub unsafe fn get_real<M: Model>(c: fmi2Component, vr: *const u32, n: usize, value: *mut f64) -> fmi2Status {
    with::<M>(c, Call::GetReal, |comp| {
        let Some(vrs) = slice(vr, n) else { return null_arg(comp, Call::GetReal, "vr[]") };
        let Some(out) = slice_mut(value, n) else { return null_arg(comp, Call::GetReal, "value[]") };
        comp.inst.get_real(vrs, out)
    })
}
pub unsafe fn get_integer<M: Model>(c: fmi2Component, vr: *const u32, n: usize, value: *mut fmi2Integer) -> fmi2Status {
    with::<M>(c, Call::GetInteger, |comp| {
        let Some(vrs) = slice(vr, n) else { return null_arg(comp, Call::GetInteger, "vr[]") };
        let Some(out) = slice_mut(value, n) else { return null_arg(comp, Call::GetInteger, "value[]") };
        comp.inst.get_integer(vrs, out)
    })
}
pub unsafe fn get_boolean<M: Model>(c: fmi2Component, vr: *const u32, n: usize, value: *mut fmi2Boolean) -> fmi2Status {
    with::<M>(c, Call::GetBoolean, |comp| {
        let Some(vrs) = slice(vr, n) else { return null_arg(comp, Call::GetBoolean, "vr[]") };
        let Some(out) = slice_mut(value, n) else { return null_arg(comp, Call::GetBoolean, "value[]") };
        comp.inst.get_boolean_c(vrs, out)
    })
}

pub unsafe fn get_string<M: Model>(c: fmi2Component, vr: *const u32, n: usize, value: *mut fmi2String) -> fmi2Status {
    with::<M>(c, Call::GetString, |comp| {
        let Some(vrs) = slice(vr, n) else { return null_arg(comp, Call::GetString, "vr[]") };
        let Some(out) = slice_mut(value, n) else { return null_arg(comp, Call::GetString, "value[]") };
        let mut tmp = Vec::new();
        let s = comp.inst.get_string(vrs, &mut tmp);
        if s.is_success() {
            comp.strings = tmp.iter().map(|x| cstring_lossy(x)).collect();
            for (o, cs) in out.iter_mut().zip(&comp.strings) {
                *o = cs.as_ptr();
            }
        }
        s
    })
}

pub unsafe fn set_real<M: Model>(c: fmi2Component, vr: *const u32, n: usize, value: *const f64) -> fmi2Status {
    with::<M>(c, Call::SetReal, |comp| {
        let Some(vrs) = slice(vr, n) else { return null_arg(comp, Call::SetReal, "vr[]") };
        let Some(vals) = slice(value, n) else { return null_arg(comp, Call::SetReal, "value[]") };
        comp.inst.set_real(vrs, vals)
    })
}
pub unsafe fn set_integer<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    with::<M>(c, Call::SetInteger, |comp| {
        let Some(vrs) = slice(vr, n) else { return null_arg(comp, Call::SetInteger, "vr[]") };
        let Some(vals) = slice(value, n) else { return null_arg(comp, Call::SetInteger, "value[]") };
        comp.inst.set_integer(vrs, vals)
    })
}
pub unsafe fn set_boolean<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    with::<M>(c, Call::SetBoolean, |comp| {
        let Some(vrs) = slice(vr, n) else { return null_arg(comp, Call::SetBoolean, "vr[]") };
        let Some(vals) = slice(value, n) else { return null_arg(comp, Call::SetBoolean, "value[]") };
        comp.inst.set_boolean_c(vrs, vals)
    })
}
pub unsafe fn set_string<M: Model>(c: fmi2Component, vr: *const u32, n: usize, value: *const fmi2String) -> fmi2Status {
    with::<M>(c, Call::SetString, |comp| {
        let Some(vrs) = slice(vr, n) else { return null_arg(comp, Call::SetString, "vr[]") };
        let Some(vals) = slice(value, n) else { return null_arg(comp, Call::SetString, "value[]") };
        let mut owned = Vec::with_capacity(n);
        for &p in vals {
            if p.is_null() {
                return null_arg(comp, Call::SetString, "a string value");
            }
            match CStr::from_ptr(p).to_str() {
                Ok(s) => owned.push(s.to_string()),
                Err(_) => return comp.inst.fail(Call::SetString, "string value is not UTF-8"),
            }
        }
        let refs: Vec<&str> = owned.iter().map(String::as_str).collect();
        comp.inst.set_string(vrs, &refs)
    })
}

// ---- FMU state ------------------------------------------------------------------------------------------------

unsafe fn handle<'a>(p: fmi2FMUstate) -> Option<&'a mut StateHandle> {
    if p.is_null() {
        return None;
    }
    let h = p as *mut StateHandle;
    ((*h).magic == STATE_MAGIC).then(|| &mut *h)
}

fn new_handle(bytes: Vec<u8>) -> fmi2FMUstate {
    Box::into_raw(Box::new(StateHandle { magic: STATE_MAGIC, bytes })) as fmi2FMUstate
}

/// fmi2GetFMUstate: a new handle, or (when `*state` is one of ours) the old handle overwritten.
pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    with::<M>(c, Call::GetFmuState, |comp| {
        if state.is_null() {
            return null_arg(comp, Call::GetFmuState, "FMUstate pointer");
        }
        let bytes = match comp.inst.save_state(Call::GetFmuState) {
            Ok(b) => b,
            Err(s) => return s,
        };
        match handle(*state) {
            Some(h) => h.bytes = bytes,
            None if (*state).is_null() => *state = new_handle(bytes),
            None => return comp.inst.fail(Call::GetFmuState, "*FMUstate is neither NULL nor a state of this FMU"),
        }
        Status::Ok
    })
}

pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    with::<M>(c, Call::SetFmuState, |comp| {
        let Some(h) = handle(state) else {
            if comp.inst.begin(Call::SetFmuState).is_err() {
                return crate::ffi::Status::Error;
            }
            return comp.inst.fail(Call::SetFmuState, "FMUstate is NULL or not a state of this FMU");
        };
        let bytes = h.bytes.clone();
        comp.inst.restore_state(&bytes)
    })
}

/// fmi2FreeFMUstate: frees `*state` and sets it to NULL; `*state == NULL` is a no-op.
pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    with::<M>(c, Call::FreeFmuState, |comp| {
        if let Err(s) = comp.inst.begin(Call::FreeFmuState) {
            return s;
        }
        if state.is_null() {
            return null_arg(comp, Call::FreeFmuState, "FMUstate pointer");
        }
        if (*state).is_null() {
            return Status::Ok;
        }
        match handle(*state) {
            Some(h) => {
                h.magic = 0;
                drop(Box::from_raw(h as *mut StateHandle));
                *state = std::ptr::null_mut();
                Status::Ok
            }
            None => comp.inst.fail(Call::FreeFmuState, "*FMUstate is not a state of this FMU"),
        }
    })
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    with::<M>(c, Call::SerializedFmuStateSize, |comp| {
        if let Err(s) = comp.inst.begin(Call::SerializedFmuStateSize) {
            return s;
        }
        if size.is_null() {
            return null_arg(comp, Call::SerializedFmuStateSize, "size");
        }
        match handle(state) {
            Some(h) => {
                *size = h.bytes.len();
                Status::Ok
            }
            None => comp.inst.fail(Call::SerializedFmuStateSize, "FMUstate is NULL or not a state of this FMU"),
        }
    })
}

pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    out: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    with::<M>(c, Call::SerializeFmuState, |comp| {
        if let Err(s) = comp.inst.begin(Call::SerializeFmuState) {
            return s;
        }
        let Some(h) = handle(state) else {
            return comp.inst.fail(Call::SerializeFmuState, "FMUstate is NULL or not a state of this FMU");
        };
        if out.is_null() {
            return null_arg(comp, Call::SerializeFmuState, "serializedState");
        }
        if size < h.bytes.len() {
            let need = h.bytes.len();
            return comp.inst.fail(Call::SerializeFmuState, &format!("buffer of {size} bytes, the state needs {need}"));
        }
        std::ptr::copy_nonoverlapping(h.bytes.as_ptr(), out as *mut u8, h.bytes.len());
        Status::Ok
    })
}

pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    with::<M>(c, Call::DeSerializeFmuState, |comp| {
        if let Err(s) = comp.inst.begin(Call::DeSerializeFmuState) {
            return s;
        }
        if state.is_null() {
            return null_arg(comp, Call::DeSerializeFmuState, "FMUstate pointer");
        }
        let Some(b) = slice(bytes as *const u8, size) else {
            return null_arg(comp, Call::DeSerializeFmuState, "serializedState");
        };
        if let Err(s) = comp.inst.check_state(Call::DeSerializeFmuState, b) {
            return s;
        }
        match handle(*state) {
            Some(h) => h.bytes = b.to_vec(),
            None if (*state).is_null() => *state = new_handle(b.to_vec()),
            None => {
                return comp.inst.fail(Call::DeSerializeFmuState, "*FMUstate is neither NULL nor a state of this FMU")
            }
        }
        Status::Ok
    })
}

pub unsafe fn get_directional_derivative<M: Model>(c: fmi2Component) -> fmi2Status {
    with::<M>(c, Call::GetDirectionalDerivative, |comp| comp.inst.get_directional_derivative())
}

pub unsafe fn set_real_input_derivatives<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    order: *const fmi2Integer,
    value: *const f64,
) -> fmi2Status {
    let call = Call::SetRealInputDerivatives;
    with::<M>(c, call, |comp| {
        let Some(vrs) = slice(vr, n) else { return null_arg(comp, call, "vr[]") };
        let Some(ord) = slice(order, n) else { return null_arg(comp, call, "order[]") };
        let Some(vals) = slice(value, n) else { return null_arg(comp, call, "value[]") };
        comp.inst.set_real_input_derivatives(vrs, ord, vals)
    })
}

pub unsafe fn get_real_output_derivatives<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    order: *const fmi2Integer,
    value: *mut f64,
) -> fmi2Status {
    let call = Call::GetRealOutputDerivatives;
    with::<M>(c, call, |comp| {
        let Some(vrs) = slice(vr, n) else { return null_arg(comp, call, "vr[]") };
        let Some(ord) = slice(order, n) else { return null_arg(comp, call, "order[]") };
        let Some(out) = slice_mut(value, n) else { return null_arg(comp, call, "value[]") };
        comp.inst.get_real_output_derivatives(vrs, ord, out)
    })
}

pub unsafe fn do_step<M: Model>(c: fmi2Component, t: f64, h: f64, no_set_prior: fmi2Boolean) -> fmi2Status {
    with::<M>(c, Call::DoStep, |comp| comp.inst.do_step(t, h, no_set_prior != 0))
}
pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    with::<M>(c, Call::CancelStep, |comp| comp.inst.cancel_step())
}

unsafe fn status_call<M: Model, T>(
    c: fmi2Component,
    call: Call,
    kind: fmi2StatusKind,
    out: *mut T,
    put: impl FnOnce(*mut T, StatusValue),
) -> fmi2Status {
    with::<M>(c, call, |comp| {
        if let Err(s) = comp.inst.begin(call) {
            return s;
        }
        if out.is_null() {
            return null_arg(comp, call, "value");
        }
        let (s, v) = comp.inst.get_status(call, kind);
        if s == Status::Ok {
            put(out, v);
        }
        s
    })
}

pub unsafe fn get_status<M: Model>(c: fmi2Component, kind: fmi2StatusKind, out: *mut fmi2Status) -> fmi2Status {
    status_call::<M, fmi2Status>(c, Call::GetStatus, kind, out, |_, _| {})
}
pub unsafe fn get_real_status<M: Model>(c: fmi2Component, kind: fmi2StatusKind, out: *mut f64) -> fmi2Status {
    status_call::<M, f64>(c, Call::GetRealStatus, kind, out, |p, v| {
        if let StatusValue::Real(x) = v {
            *p = x
        }
    })
}
pub unsafe fn get_integer_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    out: *mut fmi2Integer,
) -> fmi2Status {
    status_call::<M, fmi2Integer>(c, Call::GetIntegerStatus, kind, out, |_, _| {})
}
pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    out: *mut fmi2Boolean,
) -> fmi2Status {
    status_call::<M, fmi2Boolean>(c, Call::GetBooleanStatus, kind, out, |p, v| {
        if let StatusValue::Boolean(b) = v {
            *p = b as fmi2Boolean
        }
    })
}
pub unsafe fn get_string_status<M: Model>(c: fmi2Component, kind: fmi2StatusKind, out: *mut fmi2String) -> fmi2Status {
    status_call::<M, fmi2String>(c, Call::GetStringStatus, kind, out, |_, _| {})
}

/// The packager's entry (`railrig_fmu_describe`): the model description XML for the model's variables as read
/// from `resources_dir` (NULL: no resources). Size protocol: the text's length goes to `*len`; it is copied to
/// `buf` only when `cap >= *len`. Returns 0 with XML, 1 with an error message, 2 on bad arguments.
pub unsafe fn describe<M: Model>(resources_dir: *const c_char, buf: *mut u8, cap: usize, len: *mut usize) -> c_int {
    if len.is_null() {
        return 2;
    }
    let r = catch_unwind(AssertUnwindSafe(|| {
        let res = if resources_dir.is_null() {
            Resources::none()
        } else {
            Resources::at(CStr::from_ptr(resources_dir).to_string_lossy().into_owned())
        };
        crate::describe::model_description::<M>(&res).map(|md| md.to_xml()).map_err(|e| e.0)
    }));
    let (code, text) = match r {
        Ok(Ok(xml)) => (0, xml),
        Ok(Err(e)) => (1, e),
        Err(p) => (1, format!("panic while describing the model: {}", panic_message(&*p))),
    };
    *len = text.len();
    if !buf.is_null() && cap >= text.len() {
        std::ptr::copy_nonoverlapping(text.as_ptr(), buf, text.len());
    }
    code
}
