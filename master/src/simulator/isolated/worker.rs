//! The worker side: one FMU instance in a process of its own, driven by
//! requests on stdin (see [`super::protocol`]). If the FMU crashes or
//! hangs, only this process goes; the master sees it and ends the run
//! cleanly.

use std::io::{Read, Write};
use std::sync::Arc;

use super::protocol::{receive, send, Payload, Request, Response};
use crate::import::{Fmu, Instance, InstanceOptions, Phase};
use crate::simulator::{SavedState, Simulator};

/// Serve requests until the master closes the stream. Errors of the FMU
/// are answers; only a broken stream ends the loop with an error.
///
/// SIGINT and SIGTERM are ignored here: a Ctrl-C at a terminal reaches the
/// whole process group, and the master, which ends the run cleanly on it,
/// ends its workers by closing their pipes.
pub fn serve(mut input: impl Read, mut output: impl Write) -> std::io::Result<()> {
    for signal in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: SIG_IGN installs no handler code; signal() has no other
        // precondition.
        unsafe { libc::signal(signal, libc::SIG_IGN) };
    }
    let mut instance: Option<Instance> = None;
    let mut logged = 0usize;
    let mut states: Vec<Option<SavedState>> = Vec::new();
    while let Some(request) = receive::<Request>(&mut input)? {
        let result = answer(&mut instance, &mut states, request);
        let (phase, log) = match &instance {
            Some(i) => {
                let lines = i.log_lines();
                let new = lines[logged.min(lines.len())..]
                    .iter()
                    .map(Into::into)
                    .collect();
                logged = lines.len();
                (i.phase(), new)
            }
            None => (Phase::Instantiated, Vec::new()),
        };
        send(
            &mut output,
            &Response {
                phase: phase.into(),
                log,
                result,
            },
        )?;
    }
    Ok(())
}

fn answer(
    instance: &mut Option<Instance>,
    states: &mut Vec<Option<SavedState>>,
    request: Request,
) -> Result<Payload, String> {
    if let Request::Open {
        fmu,
        name,
        debug_logging,
    } = request
    {
        if instance.is_some() {
            return Err("the worker already holds an instance".into());
        }
        let fmu = Fmu::open(&fmu).map_err(|e| e.to_string())?;
        let options = InstanceOptions {
            debug_logging,
            ..Default::default()
        };
        *instance = Some(Instance::new(Arc::new(fmu), &name, &options).map_err(|e| e.to_string())?);
        return Ok(Payload::Done);
    }
    let Some(i) = instance.as_mut() else {
        return Err("no instance yet: the first request must open the FMU".into());
    };
    let done = |r: Result<(), crate::Error>| r.map(|_| Payload::Done).map_err(|e| e.to_string());
    match request {
        Request::Open { .. } => unreachable!("answered above"),
        Request::SetupExperiment {
            tolerance,
            start,
            stop,
        } => done(i.setup_experiment(tolerance, start, stop)),
        Request::EnterInitializationMode => done(i.enter_initialization_mode()),
        Request::ExitInitializationMode { start } => done(i.exit_initialization_mode(start)),
        Request::SetReal { vrs, values } => done(i.set_real(&vrs, &values)),
        Request::GetReal { vrs } => {
            let mut values = vec![0.0; vrs.len()];
            i.get_real(&vrs, &mut values)
                .map(|_| Payload::Reals(values))
                .map_err(|e| e.to_string())
        }
        Request::SetInteger { vrs, values } => done(i.set_integer(&vrs, &values)),
        Request::GetInteger { vrs } => {
            let mut values = vec![0; vrs.len()];
            i.get_integer(&vrs, &mut values)
                .map(|_| Payload::Integers(values))
                .map_err(|e| e.to_string())
        }
        Request::SetBoolean { vrs, values } => done(i.set_boolean(&vrs, &values)),
        Request::GetBoolean { vrs } => {
            let mut values = vec![0; vrs.len()];
            i.get_boolean(&vrs, &mut values)
                .map(|_| Payload::Integers(values))
                .map_err(|e| e.to_string())
        }
        Request::SetString { vrs, values } => done(i.set_string(&vrs, &values)),
        Request::GetString { vrs } => i
            .get_string(&vrs)
            .map(Payload::Strings)
            .map_err(|e| e.to_string()),
        Request::DoStep { t, h } => match i.do_step(t, h) {
            // Not an error: the master ends the run normally.
            Err(crate::Error::Terminated { time, .. }) => Ok(Payload::Terminated(time)),
            Err(crate::Error::EndedEarly { time, .. }) => Ok(Payload::EndedEarly(time)),
            r => done(r),
        },
        Request::SetRealInputDerivatives {
            vrs,
            orders,
            values,
        } => done(i.set_real_input_derivatives(&vrs, &orders, &values)),
        Request::GetRealOutputDerivatives { vrs, orders } => {
            let mut values = vec![0.0; vrs.len()];
            i.get_real_output_derivatives(&vrs, &orders, &mut values)
                .map(|_| Payload::Reals(values))
                .map_err(|e| e.to_string())
        }
        Request::GetState => {
            let state = i.get_state().map_err(|e| e.to_string())?;
            states.push(Some(state));
            Ok(Payload::State(states.len() - 1))
        }
        Request::SetState(k) => match states.get(k) {
            Some(Some(state)) => done(i.set_state(state)),
            _ => Err(format!("no saved state {k}")),
        },
        Request::FreeState(k) => match states.get_mut(k).and_then(Option::take) {
            Some(state) => done(i.free_state(state)),
            None => Err(format!("no saved state {k}")),
        },
        Request::Terminate => done(i.terminate()),
    }
}
