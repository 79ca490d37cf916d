//! An FMU instance in a worker process of its own (`--isolate`): a crash
//! (SIGSEGV, abort, exit) or a hang of the FMU becomes an error of the
//! run, "instance X crashed in fmi2DoStep at t = ...", instead of taking
//! the master down with it. The other instances end cleanly and the
//! results so far stay written.
//!
//! Design (after libcosim's proxyfmu and FMPy's remoting, which put each
//! FMU behind a process boundary with a request/response protocol): the
//! worker is the executable `pneutronic-fmu-worker` (this crate's
//! `src/bin`), which loads the FMU itself and answers one request at a
//! time over its stdin and stdout ([`protocol`]). The master waits for
//! each answer with poll(2) and a timeout, so that a worker that does not
//! answer is noticed and killed.

pub mod protocol;
pub mod worker;

use std::io::{BufReader, BufWriter};
use std::os::fd::AsRawFd;
use std::os::raw::c_int;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::time::Duration;

use protocol::{Payload, Request, Response};

use super::{Capabilities, SavedState, Simulator};
use crate::import::{Fmu, LogLine, Phase};
use crate::Error;

/// How to run FMUs out of process.
#[derive(Debug, Clone, PartialEq)]
pub struct IsolationOptions {
    /// The worker executable; default: `pneutronic-fmu-worker` next to the
    /// running executable (where cargo builds both).
    pub worker: Option<PathBuf>,
    /// Arguments the worker executable needs to act as one (the
    /// `pneutronic` binary serves as its own worker: `fmu-worker`).
    pub worker_args: Vec<String>,
    /// A call that takes longer counts as a hang: the worker is killed.
    pub timeout: Duration,
}

impl Default for IsolationOptions {
    fn default() -> Self {
        Self {
            worker: None,
            worker_args: Vec::new(),
            timeout: Duration::from_secs(60),
        }
    }
}

/// The name of the worker executable.
pub const WORKER: &str = "pneutronic-fmu-worker";

impl IsolationOptions {
    fn worker_path(&self) -> Result<PathBuf, Error> {
        if let Some(w) = &self.worker {
            return Ok(w.clone());
        }
        let exe = std::env::current_exe().map_err(|e| {
            Error::system(format!(
                "--isolate: cannot find the running executable: {e}"
            ))
        })?;
        // Test binaries live one folder below the executables (deps/).
        let dir = exe.parent().unwrap_or(Path::new("."));
        [dir.join(WORKER), dir.join("..").join(WORKER)]
            .into_iter()
            .find(|p| p.is_file())
            .ok_or_else(|| {
                Error::system(format!(
                    "--isolate: the FMU worker `{WORKER}` is not next to {} (build it: cargo build -p pneutronic --bins)",
                    exe.display()
                ))
            })
    }
}

/// What came back from the worker.
enum Answer {
    Response(Response),
    /// The stream ended: the worker is gone.
    Closed,
    /// Nothing within the timeout: the worker hangs.
    Silent,
}

/// One FMU instance behind a worker process.
pub struct Isolated {
    name: String,
    capabilities: Capabilities,
    phase: Phase,
    time: Option<f64>,
    log: Vec<LogLine>,
    child: Child,
    /// `None` once closed (which tells the worker to end).
    to_worker: Option<BufWriter<ChildStdin>>,
    from_worker: BufReader<ChildStdout>,
    timeout: Duration,
    /// Set once the worker is gone: every later call fails with it.
    gone: Option<String>,
}

impl Isolated {
    /// Start a worker and instantiate `fmu` in it as `name`.
    pub fn spawn(
        fmu: &Fmu,
        name: &str,
        debug_logging: bool,
        options: &IsolationOptions,
    ) -> Result<Self, Error> {
        let worker = options.worker_path()?;
        let mut child = Command::new(&worker)
            .args(&options.worker_args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| {
                Error::system(format!(
                    "instance {name}: cannot start the FMU worker {}: {e}",
                    worker.display()
                ))
            })?;
        let (Some(stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else {
            return Err(Error::system(format!(
                "instance {name}: the FMU worker has no pipes"
            )));
        };
        let cs = &fmu.co_simulation;
        let mut isolated = Self {
            name: name.to_string(),
            capabilities: Capabilities {
                can_get_and_set_state: cs.can_get_and_set_fmu_state,
                can_handle_variable_step: cs.can_handle_variable_communication_step_size,
                can_interpolate_inputs: cs.can_interpolate_inputs,
                max_output_derivative_order: cs.max_output_derivative_order,
                max_input_derivative_order: fmu.max_input_derivative_order(),
                continuous_states: fmu.continuous_states(),
            },
            phase: Phase::Instantiated,
            time: None,
            log: Vec::new(),
            child,
            to_worker: Some(BufWriter::new(stdin)),
            from_worker: BufReader::new(stdout),
            timeout: options.timeout,
            gone: None,
        };
        isolated.call(Request::Open {
            fmu: fmu.path.clone(),
            name: name.to_string(),
            debug_logging,
        })?;
        Ok(isolated)
    }

    /// One request, one answer; a dead or silent worker is an error that
    /// says what happened to it.
    fn call(&mut self, request: Request) -> Result<Payload, Error> {
        let function = request.function();
        if let Some(why) = &self.gone {
            return Err(Error::system(format!(
                "instance {}: {function} not called: {why}",
                self.name
            )));
        }
        if let Request::DoStep { t, .. } = request {
            self.time = Some(t);
        }
        let sent = match self.to_worker.as_mut() {
            Some(w) => protocol::send(w, &request),
            None => Err(std::io::Error::other("closed")),
        };
        let answer = match sent {
            Ok(()) => self.answer_within_timeout(),
            Err(_) => Answer::Closed,
        };
        let response = match answer {
            Answer::Response(response) => response,
            Answer::Closed => {
                let how = self.ended();
                return Err(self.lost(function, how));
            }
            Answer::Silent => {
                let _ = self.child.kill();
                let _ = self.child.wait();
                let why = format!(
                    "did not answer within {} s and was killed",
                    self.timeout.as_secs_f64()
                );
                return Err(self.lost(function, why));
            }
        };
        self.phase = response.phase.into();
        self.log.extend(response.log.into_iter().map(LogLine::from));
        if let (Request::DoStep { t, h }, Ok(_)) = (&request, &response.result) {
            self.time = Some(t + h);
        }
        response.result.map_err(Error::system)
    }

    /// Wait for the worker's answer, at most the timeout (poll(2) on the
    /// pipe: no reader thread, so a call costs no extra thread switches).
    fn answer_within_timeout(&mut self) -> Answer {
        if self.from_worker.buffer().is_empty() {
            let mut fd = libc::pollfd {
                fd: self.from_worker.get_ref().as_raw_fd(),
                events: libc::POLLIN,
                revents: 0,
            };
            let ms = self.timeout.as_millis().min(i32::MAX as u128) as libc::c_int;
            loop {
                // SAFETY: one valid pollfd for an open descriptor we own
                // (the child's stdout pipe), for the duration of the call.
                let ready = unsafe { libc::poll(&mut fd, 1, ms) };
                if ready > 0 {
                    break;
                }
                if ready == 0 {
                    return Answer::Silent;
                }
                if std::io::Error::last_os_error().kind() != std::io::ErrorKind::Interrupted {
                    return Answer::Closed;
                }
            }
        }
        match protocol::receive::<Response>(&mut self.from_worker) {
            Ok(Some(response)) => Answer::Response(response),
            Ok(None) | Err(_) => Answer::Closed,
        }
    }

    /// How the worker ended, once its stream closed.
    fn ended(&mut self) -> String {
        use std::os::unix::process::ExitStatusExt;
        match self.child.wait() {
            Ok(status) => match (status.signal(), status.code()) {
                (Some(signal), _) => format!("killed by signal {signal}{}", signal_name(signal)),
                (None, Some(code)) => format!("exited with status {code}"),
                (None, None) => "ended".to_string(),
            },
            Err(e) => format!("ended ({e})"),
        }
    }

    #[cold]
    fn lost(&mut self, function: &'static str, how: String) -> Error {
        self.phase = Phase::Fatal;
        let at = self
            .time
            .map(|t| format!(" at t = {}", fmi2::model_description::format_real(t)))
            .unwrap_or_default();
        let message = format!(
            "instance {} crashed in {function}{at}: its worker process {how}",
            self.name
        );
        self.gone = Some(format!("its worker process {how}"));
        Error::system(message)
    }

    fn values<T>(
        &mut self,
        request: Request,
        values: &mut [T],
        pick: fn(Payload) -> Option<Vec<T>>,
    ) -> Result<(), Error> {
        let function = request.function();
        let got = pick(self.call(request)?).ok_or_else(|| {
            Error::system(format!(
                "instance {}: {function}: the worker answered with the wrong kind of values",
                self.name
            ))
        })?;
        if got.len() != values.len() {
            return Err(super::length_mismatch(
                &self.name,
                function,
                got.len(),
                values.len(),
            ));
        }
        for (v, g) in values.iter_mut().zip(got) {
            *v = g;
        }
        Ok(())
    }
}

fn signal_name(signal: c_int) -> &'static str {
    match signal {
        6 => " (SIGABRT)",
        7 => " (SIGBUS)",
        8 => " (SIGFPE)",
        9 => " (SIGKILL)",
        11 => " (SIGSEGV)",
        15 => " (SIGTERM)",
        _ => "",
    }
}

fn check_lengths(
    name: &str,
    function: &'static str,
    vrs: usize,
    values: usize,
) -> Result<(), Error> {
    if vrs == values {
        Ok(())
    } else {
        Err(super::length_mismatch(name, function, vrs, values))
    }
}

impl Simulator for Isolated {
    fn name(&self) -> &str {
        &self.name
    }

    fn capabilities(&self) -> Capabilities {
        self.capabilities
    }

    fn phase(&self) -> Phase {
        self.phase
    }

    fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), Error> {
        self.call(Request::SetupExperiment {
            tolerance,
            start,
            stop,
        })
        .map(drop)
    }

    fn enter_initialization_mode(&mut self) -> Result<(), Error> {
        self.call(Request::EnterInitializationMode).map(drop)
    }

    fn exit_initialization_mode(&mut self, start: f64) -> Result<(), Error> {
        self.call(Request::ExitInitializationMode { start })
            .map(drop)?;
        self.time = Some(start);
        Ok(())
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Error> {
        check_lengths(&self.name, "fmi2SetReal", vrs.len(), values.len())?;
        self.call(Request::SetReal {
            vrs: vrs.to_vec(),
            values: values.to_vec(),
        })
        .map(drop)
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), Error> {
        check_lengths(&self.name, "fmi2GetReal", vrs.len(), values.len())?;
        self.values(
            Request::GetReal { vrs: vrs.to_vec() },
            values,
            |p| match p {
                Payload::Reals(v) => Some(v),
                _ => None,
            },
        )
    }

    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Error> {
        check_lengths(&self.name, "fmi2SetInteger", vrs.len(), values.len())?;
        self.call(Request::SetInteger {
            vrs: vrs.to_vec(),
            values: values.to_vec(),
        })
        .map(drop)
    }

    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), Error> {
        check_lengths(&self.name, "fmi2GetInteger", vrs.len(), values.len())?;
        self.values(
            Request::GetInteger { vrs: vrs.to_vec() },
            values,
            |p| match p {
                Payload::Integers(v) => Some(v),
                _ => None,
            },
        )
    }

    fn set_boolean(&mut self, vrs: &[u32], values: &[c_int]) -> Result<(), Error> {
        check_lengths(&self.name, "fmi2SetBoolean", vrs.len(), values.len())?;
        self.call(Request::SetBoolean {
            vrs: vrs.to_vec(),
            values: values.to_vec(),
        })
        .map(drop)
    }

    fn get_boolean(&mut self, vrs: &[u32], values: &mut [c_int]) -> Result<(), Error> {
        check_lengths(&self.name, "fmi2GetBoolean", vrs.len(), values.len())?;
        self.values(
            Request::GetBoolean { vrs: vrs.to_vec() },
            values,
            |p| match p {
                Payload::Integers(v) => Some(v),
                _ => None,
            },
        )
    }

    fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Result<(), Error> {
        check_lengths(&self.name, "fmi2SetString", vrs.len(), values.len())?;
        self.call(Request::SetString {
            vrs: vrs.to_vec(),
            values: values.to_vec(),
        })
        .map(drop)
    }

    fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, Error> {
        match self.call(Request::GetString { vrs: vrs.to_vec() })? {
            Payload::Strings(v) if v.len() == vrs.len() => Ok(v),
            _ => Err(Error::system(format!(
                "instance {}: fmi2GetString: the worker answered with the wrong values",
                self.name
            ))),
        }
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), Error> {
        match self.call(Request::DoStep { t, h })? {
            Payload::Terminated(time) => {
                self.time = Some(time);
                Err(Error::Terminated {
                    instance: self.name.clone(),
                    time,
                })
            }
            Payload::EndedEarly(time) => {
                self.time = Some(time);
                Err(Error::EndedEarly {
                    instance: self.name.clone(),
                    time,
                })
            }
            _ => Ok(()),
        }
    }

    fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<(), Error> {
        check_lengths(
            &self.name,
            "fmi2SetRealInputDerivatives",
            vrs.len(),
            values.len(),
        )?;
        check_lengths(
            &self.name,
            "fmi2SetRealInputDerivatives",
            vrs.len(),
            orders.len(),
        )?;
        self.call(Request::SetRealInputDerivatives {
            vrs: vrs.to_vec(),
            orders: orders.to_vec(),
            values: values.to_vec(),
        })
        .map(drop)
    }

    fn get_real_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Result<(), Error> {
        check_lengths(
            &self.name,
            "fmi2GetRealOutputDerivatives",
            vrs.len(),
            values.len(),
        )?;
        check_lengths(
            &self.name,
            "fmi2GetRealOutputDerivatives",
            vrs.len(),
            orders.len(),
        )?;
        self.values(
            Request::GetRealOutputDerivatives {
                vrs: vrs.to_vec(),
                orders: orders.to_vec(),
            },
            values,
            |p| match p {
                Payload::Reals(v) => Some(v),
                _ => None,
            },
        )
    }

    fn get_state(&mut self) -> Result<SavedState, Error> {
        match self.call(Request::GetState)? {
            Payload::State(k) => Ok(SavedState(k)),
            _ => Err(Error::system(format!(
                "instance {}: fmi2GetFMUstate: the worker answered without a state",
                self.name
            ))),
        }
    }

    fn set_state(&mut self, state: &SavedState) -> Result<(), Error> {
        self.call(Request::SetState(state.0)).map(drop)
    }

    fn free_state(&mut self, state: SavedState) -> Result<(), Error> {
        self.call(Request::FreeState(state.0)).map(drop)
    }

    fn terminate(&mut self) -> Result<(), Error> {
        self.call(Request::Terminate).map(drop)
    }

    fn cleanup_plan(&self) -> &'static str {
        // The worker's own Instance does the cleanup when its stdin closes
        // (dropping the simulator), as an in-process one does when dropped.
        if self.gone.is_some() {
            return "lost with its worker process (crashed or killed)";
        }
        match self.phase {
            Phase::StepMode => "terminated and freed by its worker process",
            Phase::Fatal => "abandoned without further calls (fmi2Fatal)",
            _ => "freed by its worker process",
        }
    }

    fn log_lines(&self) -> Vec<LogLine> {
        self.log.clone()
    }
}

impl Drop for Isolated {
    /// Closing the worker's stdin ends it (it frees its instance on the
    /// way out); one that does not end soon is killed.
    fn drop(&mut self) {
        drop(self.to_worker.take());
        for _ in 0..50 {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
