//! Logging through the host's `fmi2CallbackLogger`, with the categories of
//! the description.
//!
//! Errors and warnings are always delivered; debug lines (category
//! `logEvents`, `logAll`) only when the host turned logging on for them.

use std::ffi::CString;
use std::sync::{Arc, Mutex};

use fmi2::c_api::{fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status};

/// The categories this layer logs in, as `(name, description)`.
pub const LOG_CATEGORIES: [(&str, &str); 6] = [
    (
        "logEvents",
        "Events located during a step: state events, mode changes",
    ),
    ("logStatusWarning", "Calls that returned fmi2Warning"),
    ("logStatusDiscard", "Calls that returned fmi2Discard"),
    ("logStatusError", "Calls that returned fmi2Error"),
    ("logStatusFatal", "Calls that returned fmi2Fatal"),
    ("logAll", "Everything, including a trace of the fmi2 calls"),
];

/// Where one instance's messages go.
#[derive(Debug, Clone)]
pub struct Logger {
    callback: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    instance_name: CString,
    debug_logging: bool,
    /// Enabled categories, in the order of [`LOG_CATEGORIES`].
    enabled: [bool; LOG_CATEGORIES.len()],
    /// Rust-side copy of every delivered message (tests, in-process hosts).
    record: Option<Arc<Mutex<Vec<LogLine>>>>,
}

/// One delivered message, as recorded by [`Logger::recording`].
#[derive(Debug, Clone, PartialEq)]
pub struct LogLine {
    pub status: fmi2Status,
    pub category: String,
    pub message: String,
}

// SAFETY: the only non-Send field is the environment pointer, which is the
// host's; FMI 2.0 lets the host call an instance from any one thread at a
// time, the logger passes the pointer back only on that thread, and
// instances never share it.
unsafe impl Send for Logger {}

/// Index of `logAll` in [`LOG_CATEGORIES`].
const LOG_ALL: usize = 5;

fn category_index(name: &str) -> Option<usize> {
    LOG_CATEGORIES.iter().position(|(n, _)| *n == name)
}

impl Logger {
    pub fn new(
        callback: fmi2CallbackLogger,
        environment: fmi2ComponentEnvironment,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        Self {
            callback,
            environment,
            instance_name: CString::new(instance_name.replace('\0', "")).unwrap_or_default(),
            debug_logging: logging_on,
            enabled: [true; LOG_CATEGORIES.len()],
            record: None,
        }
    }

    /// A logger that keeps every delivered message in the returned list
    /// (C variadic callbacks cannot be written in stable Rust, so Rust-side
    /// tests listen here).
    pub fn recording(logging_on: bool) -> (Self, Arc<Mutex<Vec<LogLine>>>) {
        let lines = Arc::new(Mutex::new(Vec::new()));
        let mut logger = Self::new(None, std::ptr::null_mut(), "test", logging_on);
        logger.record = Some(lines.clone());
        (logger, lines)
    }

    /// A logger that drops everything (Rust-side tests of the layer).
    pub fn silent() -> Self {
        Self::new(None, std::ptr::null_mut(), "", false)
    }

    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("")
    }

    /// `fmi2SetDebugLogging`: an empty list means every category. An
    /// unknown category is refused and nothing changes.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<(), String> {
        let mut enabled = [categories.is_empty(); LOG_CATEGORIES.len()];
        for c in categories {
            let i = category_index(c).ok_or_else(|| {
                let known: Vec<_> = LOG_CATEGORIES.iter().map(|(n, _)| *n).collect();
                format!("unknown log category '{c}' (known: {})", known.join(", "))
            })?;
            enabled[i] = true;
        }
        self.debug_logging = on;
        self.enabled = enabled;
        Ok(())
    }

    /// Checked on hot paths (every call traces): the cheap test first,
    /// inlined into the caller.
    #[inline]
    fn debug_enabled(&self, category: &str) -> bool {
        self.debug_logging
            && (self.enabled[LOG_ALL] || category_index(category).is_some_and(|i| self.enabled[i]))
    }

    /// Deliver one message. `%` is doubled because the host's logger is a
    /// printf-style function.
    pub fn log(&self, status: fmi2Status, category: &str, message: &str) {
        if let Some(record) = &self.record {
            if let Ok(mut lines) = record.lock() {
                lines.push(LogLine {
                    status,
                    category: category.to_string(),
                    message: message.to_string(),
                });
            }
        }
        let Some(callback) = self.callback else {
            return;
        };
        let category = CString::new(category).unwrap_or_default();
        let message =
            CString::new(message.replace('%', "%%").replace('\0', " ")).unwrap_or_default();
        // SAFETY: the callback comes from the host's fmi2CallbackFunctions
        // and takes NUL-terminated strings that live for the call.
        unsafe {
            callback(
                self.environment,
                self.instance_name.as_ptr(),
                status,
                category.as_ptr(),
                message.as_ptr(),
            );
        }
    }

    pub fn error(&self, message: &str) {
        self.log(fmi2Status::Error, "logStatusError", message);
    }

    pub fn fatal(&self, message: &str) {
        self.log(fmi2Status::Fatal, "logStatusFatal", message);
    }

    pub fn warning(&self, message: &str) {
        self.log(fmi2Status::Warning, "logStatusWarning", message);
    }

    pub fn discard(&self, message: &str) {
        self.log(fmi2Status::Discard, "logStatusDiscard", message);
    }

    /// A `logEvents` debug line, formatted only if wanted.
    #[inline]
    pub fn event(&self, message: impl FnOnce() -> String) {
        if self.debug_enabled("logEvents") {
            self.log(fmi2Status::OK, "logEvents", &message());
        }
    }

    /// Whether [`Self::trace`] lines are delivered: every fmi2 call asks,
    /// so the category is found by its index, not its name.
    #[inline]
    pub fn tracing(&self) -> bool {
        self.debug_logging && self.enabled[LOG_ALL]
    }

    /// A `logAll` trace line, formatted only if wanted.
    #[inline]
    pub fn trace(&self, message: impl FnOnce() -> String) {
        if self.tracing() {
            self.log(fmi2Status::OK, "logAll", &message());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_all_index_matches_the_table() {
        assert_eq!(LOG_CATEGORIES[LOG_ALL].0, "logAll");
    }

    #[test]
    fn errors_always_debug_lines_only_when_asked() {
        let (mut l, lines) = Logger::recording(false);
        l.error("e");
        l.event(|| "quiet".into());
        assert_eq!(lines.lock().unwrap().len(), 1);
        l.set_debug_logging(true, &["logEvents"]).unwrap();
        l.event(|| "loud".into());
        l.trace(|| "trace is logAll, not enabled".into());
        let got: Vec<_> = lines
            .lock()
            .unwrap()
            .iter()
            .map(|x| x.message.clone())
            .collect();
        assert_eq!(got, ["e", "loud"]);
        assert!(l.set_debug_logging(true, &["bogus"]).is_err());
        l.event(|| "still on after a refused call".into());
        assert_eq!(lines.lock().unwrap().len(), 3);
    }
}
