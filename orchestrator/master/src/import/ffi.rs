//! The FMI 2.0 co-simulation C functions the master calls, resolved once per loaded binary.
use std::ffi::{c_char, c_int, c_void};

pub(crate) type Component = *mut c_void;
pub(crate) type FmuState = *mut c_void;
pub(crate) type Status = c_int;

#[repr(C)]
pub(crate) struct CallbackFunctions {
    pub(crate) logger: unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...),
    pub(crate) allocate_memory: unsafe extern "C" fn(usize, usize) -> *mut c_void,
    pub(crate) free_memory: unsafe extern "C" fn(*mut c_void),
    pub(crate) step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    pub(crate) component_environment: *mut c_void,
}

unsafe extern "C" {
    /// src/import/logger.c
    pub(crate) fn railrig_fmi2_logger(
        env: *mut c_void,
        instance: *const c_char,
        status: c_int,
        category: *const c_char,
        message: *const c_char,
        ...
    );
    pub(crate) fn calloc(n: usize, size: usize) -> *mut c_void;
    pub(crate) fn free(p: *mut c_void);
}

macro_rules! api {
    ($( $field:ident : $sym:literal => fn($($arg:ty),*) $(-> $ret:ty)? ;)*) => {
        /// Function pointers of one loaded FMU binary. Valid while the `Library` they came from is alive.
        /// Every FMI 2.0 function is resolved, so a binary lacking one is refused at load, though the master
        /// calls only some of them.
        #[allow(clippy::type_complexity, dead_code)]
        pub(crate) struct Api { $( pub(crate) $field: unsafe extern "C" fn($($arg),*) $(-> $ret)?, )* }
        impl Api {
            /// Resolves every function; the error names the first missing symbol.
            pub(crate) fn load(lib: &libloading::Library) -> Result<Api, &'static str> {
                // SAFETY: the types follow fmi2Functions.h; the pointers stay valid while `lib` lives, which the
                // caller guarantees by keeping the Library next to the Api.
                unsafe {
                    Ok(Api { $( $field: *lib.get::<unsafe extern "C" fn($($arg),*) $(-> $ret)?>(concat!($sym, "\0").as_bytes()).map_err(|_| $sym)?, )* })
                }
            }
        }
    };
}

api! {
    get_version: "fmi2GetVersion" => fn() -> *const c_char;
    get_types_platform: "fmi2GetTypesPlatform" => fn() -> *const c_char;
    instantiate: "fmi2Instantiate" => fn(*const c_char, c_int, *const c_char, *const c_char, *const CallbackFunctions, c_int, c_int) -> Component;
    free_instance: "fmi2FreeInstance" => fn(Component);
    set_debug_logging: "fmi2SetDebugLogging" => fn(Component, c_int, usize, *const *const c_char) -> Status;
    setup_experiment: "fmi2SetupExperiment" => fn(Component, c_int, f64, f64, c_int, f64) -> Status;
    enter_initialization_mode: "fmi2EnterInitializationMode" => fn(Component) -> Status;
    exit_initialization_mode: "fmi2ExitInitializationMode" => fn(Component) -> Status;
    terminate: "fmi2Terminate" => fn(Component) -> Status;
    get_real: "fmi2GetReal" => fn(Component, *const u32, usize, *mut f64) -> Status;
    get_integer: "fmi2GetInteger" => fn(Component, *const u32, usize, *mut c_int) -> Status;
    get_boolean: "fmi2GetBoolean" => fn(Component, *const u32, usize, *mut c_int) -> Status;
    get_string: "fmi2GetString" => fn(Component, *const u32, usize, *mut *const c_char) -> Status;
    set_real: "fmi2SetReal" => fn(Component, *const u32, usize, *const f64) -> Status;
    set_integer: "fmi2SetInteger" => fn(Component, *const u32, usize, *const c_int) -> Status;
    set_boolean: "fmi2SetBoolean" => fn(Component, *const u32, usize, *const c_int) -> Status;
    set_string: "fmi2SetString" => fn(Component, *const u32, usize, *const *const c_char) -> Status;
    get_fmu_state: "fmi2GetFMUstate" => fn(Component, *mut FmuState) -> Status;
    set_fmu_state: "fmi2SetFMUstate" => fn(Component, FmuState) -> Status;
    free_fmu_state: "fmi2FreeFMUstate" => fn(Component, *mut FmuState) -> Status;
    set_real_input_derivatives: "fmi2SetRealInputDerivatives" => fn(Component, *const u32, usize, *const c_int, *const f64) -> Status;
    do_step: "fmi2DoStep" => fn(Component, f64, f64, c_int) -> Status;
    get_real_status: "fmi2GetRealStatus" => fn(Component, c_int, *mut f64) -> Status;
    get_boolean_status: "fmi2GetBooleanStatus" => fn(Component, c_int, *mut c_int) -> Status;
}
