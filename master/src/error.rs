//! The master's error type. Every message names what is at fault: the
//! file, the instance, the variable, the time or the FMI function.

use std::path::{Path, PathBuf};

use crate::import::LogLine;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An FMU file that cannot be used: missing, corrupt, unreadable
    /// description, missing binary or symbol, wrong type or capabilities.
    #[error("{}: {message}", path.display())]
    Fmu { path: PathBuf, message: String },

    /// A system description that cannot be run: unknown instance or
    /// variable, type or causality mismatch, algebraic loop, bad `--set`.
    #[error("{0}")]
    System(String),

    /// An FMI call that failed (status Error or Fatal, or Discard during a
    /// step), with the lines that instance logged (the last ones).
    #[error("{}", format_call(.instance, .function, .status, *.time, .detail, .log))]
    Call {
        instance: String,
        function: &'static str,
        status: &'static str,
        /// Communication point of the call, if past initialization.
        time: Option<f64>,
        detail: String,
        log: Vec<LogLine>,
    },

    /// Reading or writing a file of the master (results, system).
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },

    /// The run was asked to stop (SIGINT, SIGTERM) and stopped cleanly at
    /// a communication point.
    #[error("interrupted by {signal} at t = {}", fmi2::model_description::format_real(*.time))]
    Interrupted { signal: &'static str, time: f64 },

    /// Not a failure: an instance asked to end the simulation (fmi2DoStep
    /// returned fmi2Discard with fmi2Terminated = true) after reaching
    /// `time` (its fmi2LastSuccessfulTime). It travels as an error from
    /// the step to the execution, which ends the run normally
    /// ([`crate::execution::End::terminated`]).
    #[error("terminated by instance {instance} at t = {}", fmi2::model_description::format_real(*.time))]
    Terminated { instance: String, time: f64 },

    /// An instance ended its step early, at `time` inside it (fmi2Discard
    /// with fmi2Terminated = false and fmi2LastSuccessfulTime = `time`):
    /// an event it wants the master to step to (FMI 2.0, section 4.2.3).
    /// Algorithm adaptive sets every instance back and steps to `time`;
    /// gauss-seidel-interpolating sets back the instance it steps first
    /// and steps the others to `time` (see
    /// [`crate::algorithm::early_end`]); the other fixed-step algorithms
    /// keep no state to go back to and end the run with this error.
    #[error(
        "instance {instance} ended its step early at t = {} (fmi2Discard, fmi2Terminated = false: an event inside the step); \
         only algorithm adaptive, and gauss-seidel-interpolating for the instance it steps first, step to such an instant",
        fmi2::model_description::format_real(*.time)
    )]
    EndedEarly { instance: String, time: f64 },
}

impl Error {
    pub fn fmu(path: &Path, message: impl Into<String>) -> Self {
        Self::Fmu {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }

    pub fn system(message: impl Into<String>) -> Self {
        Self::System(message.into())
    }

    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// Say what the master was doing when an FMI call failed.
    pub fn with_detail(mut self, what: String) -> Self {
        if let Self::Call { detail, .. } = &mut self {
            *detail = if detail.is_empty() {
                what
            } else {
                format!("{what}: {detail}")
            };
        }
        self
    }
}

/// How many of the failing instance's own log lines an error carries.
pub const LOG_LINES_IN_ERROR: usize = 20;

fn format_call(
    instance: &str,
    function: &str,
    status: &str,
    time: Option<f64>,
    detail: &str,
    log: &[LogLine],
) -> String {
    let mut s = format!("instance {instance}: {function} returned {status}");
    if let Some(t) = time {
        s += &format!(" at t = {}", fmi2::model_description::format_real(t));
    }
    if !detail.is_empty() {
        s += ": ";
        s += detail;
    }
    if log.is_empty() {
        s += " (the FMU logged nothing)";
    } else {
        s += &format!("\n  last {} line(s) logged by {instance}:", log.len());
        for line in log {
            s += &format!("\n    {line}");
        }
    }
    s
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::format_call;

    #[test]
    fn a_huge_time_prints_in_its_shortest_form() {
        let message = format_call("mpl", "fmi2DoStep", "fmi2Error", Some(1e300), "", &[]);
        assert!(message.contains("at t = 1e300"), "{message}");
        assert!(message.len() < 100, "{message}");
        let ordinary = format_call("mpl", "fmi2DoStep", "fmi2Error", Some(2.5), "", &[]);
        assert!(
            ordinary.contains("at t = 2.5:") || ordinary.contains("at t = 2.5 "),
            "{ordinary}"
        );
    }
}
