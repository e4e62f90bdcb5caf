//! What a model logs and what the call then returns (FMI 2.0 §2.1.3): a warning goes out as fmi2Warning under
//! `logStatusWarning` and the call returns fmi2Warning; an error as fmi2Error under `logStatusError`; an error
//! logged by a model that still returns `Ok` fails the call. The C-ABI version of these checks (a host logger
//! capturing status and category) is in `tests/tests/fmi_abi.rs`.
use fmi_export::log::LogSink;
use fmi_export::{
    DefaultExperiment, Instance, Io, Log, Model, ModelError, ModelInfo, Resources, State, Status, StepOutcome, Var,
};
use std::sync::{Arc, Mutex};

/// `what` decides what the model logs in `initialize` and `step`: 0 nothing, 1 warning (trait method),
/// 2 warning (by category, as `log.log("logStatusWarning", …)`), 3 error but `Ok`, 4 error then `Err`,
/// 5 a message of its own category.
struct T;
mod vr {
    pub const WHAT: u32 = 1;
    pub const Y: u32 = 2;
}

fn act(io: &Io, log: &mut dyn Log, when: &str) -> Result<(), ModelError> {
    match io.integer(vr::WHAT) {
        1 => log.warning(&format!("{when}: careful")),
        2 => log.log("logStatusWarning", &format!("{when}: careful")),
        3 => log.error(&format!("{when}: broken")),
        4 => {
            log.error(&format!("{when}: detail"));
            return Err(ModelError(format!("{when}: failed")));
        }
        5 => log.log("logModel", &format!("{when}: info")),
        _ => {}
    }
    Ok(())
}

impl Model for T {
    const INFO: ModelInfo = ModelInfo {
        identifier: "t",
        name: "t",
        description: "",
        author: "",
        version: "0",
        variable_step: true,
        input_derivative_order: 0,
        max_output_derivative_order: 0,
        needs_resources: false,
        default_experiment: Some(DefaultExperiment {
            start_time: 0.0,
            stop_time: 1.0,
            tolerance: None,
            step_size: None,
        }),
        log_categories: &[("logModel", "model messages")],
    };
    fn variables(_: &Resources) -> Result<Vec<Var>, ModelError> {
        Ok(vec![Var::time(0), Var::integer("what", vr::WHAT).input(0), Var::real("y", vr::Y).output().no_feedthrough()])
    }
    fn new(_: &Resources, _: &Io) -> Result<Self, ModelError> {
        Ok(T)
    }
    fn initialize(&mut self, io: &mut Io, log: &mut dyn Log) -> Result<(), ModelError> {
        act(io, log, "init")
    }
    fn step(&mut self, io: &mut Io, _: f64, log: &mut dyn Log) -> Result<StepOutcome, ModelError> {
        act(io, log, "step")?;
        Ok(StepOutcome::Done)
    }
}

type Captured = Arc<Mutex<Vec<(Status, String, String)>>>;

fn instance(logging_on: bool) -> (Instance<T>, Captured) {
    let got: Captured = Arc::default();
    let g = got.clone();
    let sink: LogSink = Box::new(move |s, c, m| g.lock().unwrap().push((s, c.to_string(), m.to_string())));
    (Instance::<T>::new("t", None, Resources::none(), Some(sink), logging_on).unwrap(), got)
}

/// Runs init (with `what` set before) and one step; returns (exit-init status, step status, messages).
fn run(what: i32, logging_on: bool) -> (Status, Status, Vec<(Status, String, String)>, State) {
    let (mut i, got) = instance(logging_on);
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.set_integer(&[vr::WHAT], &[what]), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    let init = i.exit_initialization_mode();
    let step = if init.is_success() { i.do_step(0.0, 0.1, true) } else { init };
    // the layer's call trace (logCalls, on with logging) is not what these tests are about
    let msgs = got.lock().unwrap().iter().filter(|m| m.1 != "logCalls").cloned().collect();
    (init, step, msgs, i.state())
}

#[test]
fn a_model_warning_is_an_fmi2warning_message_and_the_call_returns_fmi2warning() {
    for what in [1, 2] {
        // delivered with debug logging off too: loggingOn switches debug logging, not status reports
        for on in [true, false] {
            let (init, step, msgs, state) = run(what, on);
            assert_eq!(
                (init, step, state),
                (Status::Warning, Status::Warning, State::StepComplete),
                "what={what} on={on}"
            );
            let want = [
                (Status::Warning, "logStatusWarning".to_string(), "init: careful".to_string()),
                (Status::Warning, "logStatusWarning".to_string(), "step: careful".to_string()),
            ];
            assert_eq!(msgs, want, "what={what} on={on}");
        }
    }
}

#[test]
fn a_model_error_is_an_fmi2error_message_and_fails_the_call() {
    // logged and returned
    let (init, _, msgs, state) = run(4, false);
    assert_eq!((init, state), (Status::Error, State::Error));
    assert_eq!(msgs[0], (Status::Error, "logStatusError".into(), "init: detail".into()));
    assert_eq!(msgs[1], (Status::Error, "logStatusError".into(), "fmi2ExitInitializationMode: init: failed".into()));
    assert_eq!(msgs.len(), 2);
    // logged, but the model returned Ok: the host was told fmi2Error, so the call is one
    let (init, _, msgs, state) = run(3, true);
    assert_eq!((init, state), (Status::Error, State::Error));
    assert_eq!(msgs[0], (Status::Error, "logStatusError".into(), "init: broken".into()));
    assert!(msgs[1].2.contains("the model logged an error"), "{msgs:?}");
}

#[test]
fn other_categories_are_ok_messages_and_do_not_change_the_status() {
    let (init, step, msgs, _) = run(5, true);
    assert_eq!((init, step), (Status::Ok, Status::Ok));
    assert_eq!(
        msgs,
        [(Status::Ok, "logModel".into(), "init: info".into()), (Status::Ok, "logModel".into(), "step: info".into())]
    );
    // a debug category is silent with logging off
    let (_, _, msgs, _) = run(5, false);
    assert!(msgs.is_empty(), "{msgs:?}");
    // and a quiet model stays fmi2OK
    let (init, step, msgs, _) = run(0, true);
    assert_eq!((init, step, msgs.len()), (Status::Ok, Status::Ok, 0));
}

#[test]
fn a_warning_does_not_leak_into_the_next_call() {
    let (mut i, _) = instance(false);
    assert_eq!(i.set_integer(&[vr::WHAT], &[1]), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Warning);
    assert_eq!(i.set_integer(&[vr::WHAT], &[0]), Status::Ok);
    assert_eq!(i.do_step(0.0, 0.1, true), Status::Ok);
    assert_eq!(i.get_real(&[vr::Y], &mut [0.0]), Status::Ok);
    // the host can still switch warnings off by name; the status reports them anyway
    assert_eq!(i.set_debug_logging(true, &["logStatusError"]), Status::Ok);
    assert_eq!(i.set_integer(&[vr::WHAT], &[1]), Status::Ok);
    assert_eq!(i.do_step(0.1, 0.1, true), Status::Warning);
}

#[test]
fn a_warning_in_initialization_mode_reaches_the_getter_that_ran_the_model() {
    let (mut i, got) = instance(false);
    assert_eq!(i.set_integer(&[vr::WHAT], &[1]), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.get_real(&[vr::Y], &mut [0.0]), Status::Warning, "the read ran initialize, which warned");
    assert_eq!(i.get_real(&[vr::Y], &mut [0.0]), Status::Ok, "nothing was set since: no re-initialisation");
    assert_eq!(got.lock().unwrap().len(), 1);
}
