//! Where the FMUs' log messages go: one [`InstanceLog`] per instance, found
//! from the `componentEnvironment` pointer the FMU passes back.
//!
//! Every line is kept (so that an error can show what the FMU said before
//! it failed); warnings and errors also go to the caller's [`LogSink`] as
//! they come, OK-status (debug) lines only when asked. The library itself
//! prints nothing.

use std::ffi::CStr;
use std::fmt;
use std::os::raw::{c_char, c_int, c_void};
use std::sync::{Arc, Mutex};

use fmi2::c_api::{fmi2ComponentEnvironment, fmi2Status, fmi2String};

/// One message of an FMU.
#[derive(Debug, Clone, PartialEq)]
pub struct LogLine {
    /// The status name (`fmi2Warning`, ...), or the raw number if invalid.
    pub status: String,
    pub category: String,
    pub message: String,
}

impl fmt::Display for LogLine {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{}] {}: {}", self.status, self.category, self.message)
    }
}

/// What a sink calls with `(instance, line)`.
type SinkFn = dyn Fn(&str, &LogLine) + Send + Sync;

/// A function that receives `(instance, line)` as lines are logged.
#[derive(Clone)]
pub struct LogSink(Arc<SinkFn>);

impl LogSink {
    pub fn new(f: impl Fn(&str, &LogLine) + Send + Sync + 'static) -> Self {
        Self(Arc::new(f))
    }

    pub fn send(&self, instance: &str, line: &LogLine) {
        (self.0)(instance, line)
    }
}

impl fmt::Debug for LogSink {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("LogSink")
    }
}

/// Where the lines of an FMU that passes no `componentEnvironment` back
/// go (they cannot be told apart by instance).
static UNROUTED: Mutex<Option<LogSink>> = Mutex::new(None);

/// Set the sink for lines that reach the logger without the
/// `componentEnvironment` the master gave (a non-conforming FMU).
pub fn set_unrouted_sink(sink: Option<LogSink>) {
    *UNROUTED.lock().unwrap_or_else(|p| p.into_inner()) = sink;
}

/// The log of one instance. Boxed by its owner so that its address, given
/// to the FMU as `componentEnvironment`, stays valid until the instance
/// is freed.
#[derive(Debug)]
pub struct InstanceLog {
    pub instance: String,
    /// Pass OK-status (debug) messages to the sink too.
    pub echo_debug: bool,
    pub sink: Option<LogSink>,
    lines: Mutex<Vec<LogLine>>,
}

impl InstanceLog {
    pub fn new(instance: &str, echo_debug: bool) -> Self {
        Self {
            instance: instance.to_string(),
            echo_debug,
            sink: None,
            lines: Mutex::new(Vec::new()),
        }
    }

    pub fn push(&self, status: c_int, category: &str, message: &str) {
        let status_name = match fmi2Status::from_raw(status) {
            Some(s) => s.name().to_string(),
            None => format!("invalid status {status}"),
        };
        let line = LogLine {
            status: status_name,
            category: category.to_string(),
            message: message.to_string(),
        };
        if let Some(sink) = &self.sink {
            if status != fmi2Status::OK as c_int || self.echo_debug {
                sink.send(&self.instance, &line);
            }
        }
        self.lines
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .push(line);
    }

    /// Every line so far.
    pub fn lines(&self) -> Vec<LogLine> {
        self.lines.lock().unwrap_or_else(|p| p.into_inner()).clone()
    }

    /// The last `n` lines.
    pub fn tail(&self, n: usize) -> Vec<LogLine> {
        let lines = self.lines.lock().unwrap_or_else(|p| p.into_inner());
        lines[lines.len().saturating_sub(n)..].to_vec()
    }
}

extern "C" {
    /// The variadic logger of logger.c, the one given to FMUs.
    pub fn pneutronic_fmi2_logger(
        env: fmi2ComponentEnvironment,
        instance: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    );
}

fn text(p: *const c_char) -> String {
    if p.is_null() {
        return String::new();
    }
    // SAFETY: the FMU passes NUL-terminated strings valid for the call.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

/// Called by logger.c with the formatted message.
///
/// # Safety
/// `env` is NULL or the `InstanceLog` the master gave the FMU as
/// `componentEnvironment` (alive until the instance is freed).
#[no_mangle]
pub unsafe extern "C" fn pneutronic_log_message(
    env: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    // A panic must not cross back into the FMU's C frames.
    let _ = std::panic::catch_unwind(|| {
        let (category, message) = (text(category), text(message));
        if env.is_null() {
            // An FMU that ignores componentEnvironment: still pass it on.
            let sink = UNROUTED.lock().unwrap_or_else(|p| p.into_inner()).clone();
            if let Some(sink) = sink {
                let line = LogLine {
                    status: match fmi2Status::from_raw(status) {
                        Some(s) => s.name().to_string(),
                        None => format!("invalid status {status}"),
                    },
                    category,
                    message,
                };
                sink.send(
                    &format!("{} (componentEnvironment NULL)", text(instance)),
                    &line,
                );
            }
        } else {
            // SAFETY: a non-NULL env is the InstanceLog given to the FMU
            // (see the function's contract), alive until it is freed.
            let log = &*(env as *const InstanceLog);
            log.push(status, &category, &message);
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::CString;

    #[test]
    fn the_c_shim_formats_printf_arguments_and_routes_by_environment() {
        let log = Box::new(InstanceLog::new("x", false));
        let env = &*log as *const InstanceLog as *mut c_void;
        let fmt = CString::new("value %d of %s is %.2f, 100%%").unwrap();
        let name = CString::new("x").unwrap();
        let cat = CString::new("logAll").unwrap();
        let arg = CString::new("k").unwrap();
        // SAFETY: env is the live boxed log; the format's three
        // conversions match the three arguments.
        unsafe {
            pneutronic_fmi2_logger(
                env,
                name.as_ptr(),
                fmi2Status::OK,
                cat.as_ptr(),
                fmt.as_ptr(),
                3 as c_int,
                arg.as_ptr(),
                1.5f64,
            );
        }
        let long = "a".repeat(5000);
        let long_c = CString::new(long.clone()).unwrap();
        // SAFETY: as above; the long message has no conversion.
        unsafe {
            pneutronic_fmi2_logger(
                env,
                name.as_ptr(),
                fmi2Status::Warning,
                cat.as_ptr(),
                long_c.as_ptr(),
            );
        }
        let lines = log.lines();
        assert_eq!(lines[0].message, "value 3 of k is 1.50, 100%");
        assert_eq!(lines[0].status, "fmi2OK");
        assert_eq!(lines[0].category, "logAll");
        assert_eq!(
            lines[1].message, long,
            "a message longer than the small buffer is not cut"
        );
        assert_eq!(lines[1].status, "fmi2Warning");
        assert_eq!(log.tail(1), lines[1..].to_vec());
    }
}
