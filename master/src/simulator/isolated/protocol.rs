//! What the master and an FMU worker process say to each other over the
//! worker's stdin and stdout: one request, then one response, each a
//! postcard-encoded value behind its length (u32, little endian).

use std::io::{self, Read, Write};

use serde::{Deserialize, Serialize};

use crate::import::{LogLine, Phase};

/// The largest message either side accepts: a guard against a confused
/// peer, far above any real call (a million doubles is 8 MB).
const MAX_MESSAGE: u32 = 64 << 20;

#[derive(Debug, Serialize, Deserialize)]
pub enum Request {
    /// Load the FMU at `fmu` and instantiate it as `name`. Always first.
    Open {
        fmu: std::path::PathBuf,
        name: String,
        debug_logging: bool,
    },
    SetupExperiment {
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    },
    EnterInitializationMode,
    ExitInitializationMode {
        start: f64,
    },
    SetReal {
        vrs: Vec<u32>,
        values: Vec<f64>,
    },
    GetReal {
        vrs: Vec<u32>,
    },
    SetInteger {
        vrs: Vec<u32>,
        values: Vec<i32>,
    },
    GetInteger {
        vrs: Vec<u32>,
    },
    SetBoolean {
        vrs: Vec<u32>,
        values: Vec<i32>,
    },
    GetBoolean {
        vrs: Vec<u32>,
    },
    SetString {
        vrs: Vec<u32>,
        values: Vec<String>,
    },
    GetString {
        vrs: Vec<u32>,
    },
    DoStep {
        t: f64,
        h: f64,
    },
    SetRealInputDerivatives {
        vrs: Vec<u32>,
        orders: Vec<i32>,
        values: Vec<f64>,
    },
    GetRealOutputDerivatives {
        vrs: Vec<u32>,
        orders: Vec<i32>,
    },
    GetState,
    SetState(usize),
    FreeState(usize),
    Terminate,
}

impl Request {
    /// The FMI function the request stands for, for messages.
    pub fn function(&self) -> &'static str {
        match self {
            Request::Open { .. } => "fmi2Instantiate",
            Request::SetupExperiment { .. } => "fmi2SetupExperiment",
            Request::EnterInitializationMode => "fmi2EnterInitializationMode",
            Request::ExitInitializationMode { .. } => "fmi2ExitInitializationMode",
            Request::SetReal { .. } => "fmi2SetReal",
            Request::GetReal { .. } => "fmi2GetReal",
            Request::SetInteger { .. } => "fmi2SetInteger",
            Request::GetInteger { .. } => "fmi2GetInteger",
            Request::SetBoolean { .. } => "fmi2SetBoolean",
            Request::GetBoolean { .. } => "fmi2GetBoolean",
            Request::SetString { .. } => "fmi2SetString",
            Request::GetString { .. } => "fmi2GetString",
            Request::DoStep { .. } => "fmi2DoStep",
            Request::SetRealInputDerivatives { .. } => "fmi2SetRealInputDerivatives",
            Request::GetRealOutputDerivatives { .. } => "fmi2GetRealOutputDerivatives",
            Request::GetState => "fmi2GetFMUstate",
            Request::SetState(_) => "fmi2SetFMUstate",
            Request::FreeState(_) => "fmi2FreeFMUstate",
            Request::Terminate => "fmi2Terminate",
        }
    }
}

/// What a call gave back.
#[derive(Debug, Serialize, Deserialize, PartialEq)]
pub enum Payload {
    Done,
    Reals(Vec<f64>),
    Integers(Vec<i32>),
    Strings(Vec<String>),
    State(usize),
    /// fmi2DoStep: the FMU asked to end the run after reaching this time
    /// (fmi2Terminated, at fmi2LastSuccessfulTime).
    Terminated(f64),
    /// fmi2DoStep: the FMU ended the step early at this time, an event
    /// (fmi2Discard, not terminated, at fmi2LastSuccessfulTime).
    EndedEarly(f64),
}

#[derive(Debug, Serialize, Deserialize)]
pub struct Response {
    /// The instance's phase after the call.
    pub phase: WirePhase,
    /// Log lines the FMU wrote during the call.
    pub log: Vec<WireLogLine>,
    /// The call's result; an error is the master's own message for it.
    pub result: Result<Payload, String>,
}

/// [`Phase`] on the wire.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
pub enum WirePhase {
    Instantiated,
    InitializationMode,
    StepMode,
    Terminated,
    Error,
    Fatal,
}

impl From<Phase> for WirePhase {
    fn from(p: Phase) -> Self {
        match p {
            Phase::Instantiated => WirePhase::Instantiated,
            Phase::InitializationMode => WirePhase::InitializationMode,
            Phase::StepMode => WirePhase::StepMode,
            Phase::Terminated => WirePhase::Terminated,
            Phase::Error => WirePhase::Error,
            Phase::Fatal => WirePhase::Fatal,
        }
    }
}

impl From<WirePhase> for Phase {
    fn from(p: WirePhase) -> Self {
        match p {
            WirePhase::Instantiated => Phase::Instantiated,
            WirePhase::InitializationMode => Phase::InitializationMode,
            WirePhase::StepMode => Phase::StepMode,
            WirePhase::Terminated => Phase::Terminated,
            WirePhase::Error => Phase::Error,
            WirePhase::Fatal => Phase::Fatal,
        }
    }
}

/// [`LogLine`] on the wire.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct WireLogLine {
    pub status: String,
    pub category: String,
    pub message: String,
}

impl From<&LogLine> for WireLogLine {
    fn from(l: &LogLine) -> Self {
        Self {
            status: l.status.clone(),
            category: l.category.clone(),
            message: l.message.clone(),
        }
    }
}

impl From<WireLogLine> for LogLine {
    fn from(l: WireLogLine) -> Self {
        LogLine {
            status: l.status,
            category: l.category,
            message: l.message,
        }
    }
}

/// Write one message.
pub fn send<T: Serialize>(out: &mut impl Write, message: &T) -> io::Result<()> {
    let bytes = postcard::to_stdvec(message).map_err(io::Error::other)?;
    let len = u32::try_from(bytes.len())
        .ok()
        .filter(|&n| n <= MAX_MESSAGE)
        .ok_or_else(|| io::Error::other(format!("message of {} bytes is too long", bytes.len())))?;
    out.write_all(&len.to_le_bytes())?;
    out.write_all(&bytes)?;
    out.flush()
}

/// Read one message; `Ok(None)` at a clean end of the stream (the peer
/// closed it between messages).
pub fn receive<T: for<'de> Deserialize<'de>>(input: &mut impl Read) -> io::Result<Option<T>> {
    let mut len = [0u8; 4];
    match input.read_exact(&mut len) {
        Ok(()) => {}
        Err(e) if e.kind() == io::ErrorKind::UnexpectedEof => return Ok(None),
        Err(e) => return Err(e),
    }
    let len = u32::from_le_bytes(len);
    if len > MAX_MESSAGE {
        return Err(io::Error::other(format!(
            "message of {len} bytes announced, more than the {MAX_MESSAGE} accepted"
        )));
    }
    let mut bytes = vec![0u8; len as usize];
    input.read_exact(&mut bytes)?;
    postcard::from_bytes(&bytes)
        .map(Some)
        .map_err(|e| io::Error::other(format!("undecodable message: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_travel_whole_and_a_clean_end_is_not_an_error() {
        let mut wire = Vec::new();
        send(
            &mut wire,
            &Request::SetReal {
                vrs: vec![3, 1],
                values: vec![0.5, -1e300],
            },
        )
        .unwrap();
        send(&mut wire, &Request::DoStep { t: 0.1, h: 1e-3 }).unwrap();
        let mut input = wire.as_slice();
        match receive::<Request>(&mut input).unwrap() {
            Some(Request::SetReal { vrs, values }) => {
                assert_eq!(vrs, [3, 1]);
                assert_eq!(values, [0.5, -1e300]);
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            receive::<Request>(&mut input).unwrap(),
            Some(Request::DoStep { t, h }) if t == 0.1 && h == 1e-3
        ));
        assert!(receive::<Request>(&mut input).unwrap().is_none());
    }

    #[test]
    fn a_cut_or_oversized_message_is_an_error() {
        let mut wire = Vec::new();
        send(&mut wire, &Request::GetState).unwrap();
        wire.pop();
        wire.push(0xff);
        wire.extend_from_slice(&[1, 2]);
        let cut = &wire[..wire.len() - 3];
        assert!(receive::<Request>(&mut &cut[..]).is_err());
        let huge = (MAX_MESSAGE + 1).to_le_bytes();
        let message = receive::<Request>(&mut &huge[..]).unwrap_err().to_string();
        assert!(message.contains("more than"), "{message}");
    }
}
