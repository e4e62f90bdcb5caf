//! Per-instance logging: the host's logger (or none), the categories the host enabled, and the rule that errors
//! are always reported unless the host switched off `logStatusError` explicitly.
use crate::ffi::Status;
use crate::model::Log;

/// Where messages go: `(status, category, message)`. The C layer wraps the host's variadic logger in one.
pub type LogSink = Box<dyn FnMut(Status, &str, &str) + Send>;

pub struct Logger {
    sink: Option<LogSink>,
    /// fmi2Instantiate's / fmi2SetDebugLogging's loggingOn.
    on: bool,
    categories: Vec<(&'static str, bool)>,
    /// The worst status the model logged since the last [`Logger::take_raised`] (whether or not the host
    /// listens to that category: the call's return status reports what happened, not what was delivered).
    raised: Status,
}

/// The status a message of this category carries.
pub fn status_of(category: &str) -> Status {
    match category {
        "logStatusWarning" => Status::Warning,
        "logStatusError" => Status::Error,
        _ => Status::Ok,
    }
}

impl Logger {
    pub fn new(sink: Option<LogSink>, on: bool, category_names: Vec<&'static str>) -> Logger {
        Logger { sink, on, categories: category_names.into_iter().map(|c| (c, true)).collect(), raised: Status::Ok }
    }
    /// fmi2SetDebugLogging: `categories` empty means all. Returns the names it did not know.
    pub fn configure(&mut self, on: bool, categories: &[&str]) -> Vec<String> {
        self.on = on;
        let mut unknown = Vec::new();
        if categories.is_empty() {
            self.categories.iter_mut().for_each(|c| c.1 = true);
        } else {
            self.categories.iter_mut().for_each(|c| c.1 = false);
            for name in categories {
                match self.categories.iter_mut().find(|c| c.0 == *name) {
                    Some(c) => c.1 = true,
                    None => unknown.push(name.to_string()),
                }
            }
        }
        unknown
    }
    pub fn is_enabled(&self, category: &str) -> bool {
        // Errors and warnings reach the host even with debug logging off (loggingOn switches *debug* logging):
        // otherwise a refused call would be silent, and an fmi2Warning would come without its reason. The host
        // can still switch either off by name with fmi2SetDebugLogging.
        let status_category = matches!(category, "logStatusError" | "logStatusWarning");
        (self.on || status_category) && self.categories.iter().any(|c| c.0 == category && c.1)
    }
    /// The worst status logged through [`Log`] since the last call, and reset to fmi2OK.
    pub fn take_raised(&mut self) -> Status {
        std::mem::replace(&mut self.raised, Status::Ok)
    }
    pub fn emit(&mut self, status: Status, category: &str, message: &str) {
        if self.is_enabled(category) {
            if let Some(sink) = self.sink.as_mut() {
                sink(status, category, message);
            }
        }
    }
    /// The layer's own error report (a refused call); unlike `Log::error` it raises nothing: the layer
    /// returns the status itself.
    pub fn report_error(&mut self, message: &str) {
        self.emit(Status::Error, "logStatusError", message)
    }
    /// The layer's own warning (the call returns fmi2Warning or worse by itself).
    pub fn report_warning(&mut self, message: &str) {
        self.emit(Status::Warning, "logStatusWarning", message)
    }
    /// Sends to the sink regardless of categories: used for instantiation failures and panics, which the host
    /// must hear about before it could configure anything.
    pub fn force(&mut self, status: Status, category: &str, message: &str) {
        if let Some(sink) = self.sink.as_mut() {
            sink(status, category, message);
        }
    }
}

impl Log for Logger {
    fn log(&mut self, category: &str, message: &str) {
        let status = status_of(category);
        self.raised = self.raised.max(status);
        self.emit(status, category, message)
    }
    fn enabled(&self, category: &str) -> bool {
        self.is_enabled(category)
    }
}
