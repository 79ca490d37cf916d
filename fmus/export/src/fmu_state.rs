//! FMU state: `fmi2GetFMUstate` and friends, as a serde snapshot.
//!
//! A state is the model value plus the layer's run bookkeeping, so that
//! restoring it and stepping again gives bit-identical results. In memory
//! it is a boxed [`StateBox`] that starts with a magic number and the
//! GUID; serialized it is
//!
//! ```text
//! "PNTSTATE" | format version u32 LE | GUID length u32 LE | GUID
//!            | build fingerprint u64 LE | payload length u64 LE
//!            | SHA-256(payload) | postcard(snapshot)
//! ```
//!
//! so a state from another FMU (another GUID), another build of it (another
//! fingerprint: the GUID only covers what a host sees, not the model's
//! internal fields) or another format version is refused with a message,
//! never misread. The digest catches a damaged buffer (a flipped byte in a
//! float decodes fine otherwise); a buffer made on purpose can carry a
//! right digest, so what decodes is then checked as a model value: the
//! same checks as a parameter change, and every float finite.

use fmi2::c_api::fmi2Status;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::checks::declared_bounds;
use crate::instance::{Instance, RunState};
use crate::model::Model;
use crate::state_machine::{allowed, State};

mod non_finite;

const MAGIC: &[u8; 8] = b"PNTSTATE";
const MAGIC_U64: u64 = u64::from_le_bytes(*MAGIC);
/// Bump when the layout of the snapshot changes (5: the Rosenbrock
/// memory keeps its step proposal, not a step size; 6: the Rosenbrock
/// memory in one piece, and the controller's provisional sample).
pub const FORMAT_VERSION: u32 = 6;

/// Identifies the snapshot layout of this build: the model's type and the
/// sizes of what is serialized, with the layer's version. FNV-1a, so that
/// it is the same in every process of the same build.
fn build_fingerprint<M: Model>() -> u64 {
    let text = format!(
        "{} {} {} {}",
        std::any::type_name::<M>(),
        std::mem::size_of::<Snapshot<M>>(),
        std::mem::align_of::<Snapshot<M>>(),
        env!("CARGO_PKG_VERSION")
    );
    text.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

#[derive(Clone, Serialize, Deserialize)]
#[serde(bound = "M: Model")]
pub(crate) struct Snapshot<M: Model> {
    run: RunState,
    model: M,
}

/// What an `fmi2FMUstate` points to.
#[repr(C)]
pub struct StateBox<M: Model> {
    magic: u64,
    guid: &'static str,
    snapshot: Snapshot<M>,
}

impl<M: Model> Instance<M> {
    fn snapshot(&self) -> Snapshot<M> {
        Snapshot {
            run: self.run.clone(),
            model: self.model.clone(),
        }
    }

    /// `fmi2GetFMUstate`: into `existing` if the host hands one back,
    /// else a new box.
    pub fn get_fmu_state(
        &self,
        existing: Option<&mut StateBox<M>>,
    ) -> Result<Option<Box<StateBox<M>>>, fmi2Status> {
        self.check("fmi2GetFMUstate", allowed::FMU_STATE)?;
        self.state_taken_at.set(Some(self.run.time));
        match existing {
            Some(b) => {
                b.snapshot = self.snapshot();
                Ok(None)
            }
            None => Ok(Some(Box::new(StateBox {
                magic: MAGIC_U64,
                guid: self.guid,
                snapshot: self.snapshot(),
            }))),
        }
    }

    /// Is this box one of ours, of this FMU?
    pub(crate) fn check_box(&self, func: &str, b: &StateBox<M>) -> Result<(), fmi2Status> {
        if b.magic != MAGIC_U64 {
            return Err(self.fail(
                func,
                "the FMU state was not made by this FMU (or was freed)",
            ));
        }
        if b.guid != self.guid {
            return Err(self.fail(
                func,
                format!(
                    "the FMU state belongs to GUID {}, this FMU is {}",
                    b.guid, self.guid
                ),
            ));
        }
        Ok(())
    }

    pub fn set_fmu_state(&mut self, b: &StateBox<M>) -> fmi2Status {
        const F: &str = "fmi2SetFMUstate";
        if let Err(s) = self
            .check(F, allowed::FMU_STATE)
            .and_then(|_| self.check_box(F, b))
        {
            return s;
        }
        self.run = b.snapshot.run.clone();
        self.model = b.snapshot.model.clone();
        fmi2Status::OK
    }

    /// Free a box (ownership comes back from the host).
    pub fn free_fmu_state(&self, b: Box<StateBox<M>>) -> fmi2Status {
        const F: &str = "fmi2FreeFMUstate";
        if let Err(s) = self
            .check(F, allowed::FREE_FMU_STATE)
            .and_then(|_| self.check_box(F, &b))
        {
            // Not ours: leak it rather than free foreign memory.
            std::mem::forget(b);
            return s;
        }
        let mut b = b;
        b.magic = 0;
        drop(b);
        fmi2Status::OK
    }

    pub fn serialize_fmu_state(&self, func: &str, b: &StateBox<M>) -> Result<Vec<u8>, fmi2Status> {
        self.check(func, allowed::FMU_STATE)?;
        self.check_box(func, b)?;
        let payload = postcard::to_stdvec(&b.snapshot)
            .map_err(|e| self.fail(func, format!("cannot serialize the state: {e}")))?;
        let mut out = Vec::with_capacity(payload.len() + 64);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(self.guid.len() as u32).to_le_bytes());
        out.extend_from_slice(self.guid.as_bytes());
        out.extend_from_slice(&build_fingerprint::<M>().to_le_bytes());
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&Sha256::digest(&payload));
        out.extend_from_slice(&payload);
        Ok(out)
    }

    pub fn deserialize_fmu_state(&self, bytes: &[u8]) -> Result<Box<StateBox<M>>, fmi2Status> {
        const F: &str = "fmi2DeSerializeFMUstate";
        self.check(F, allowed::FMU_STATE)?;
        let bad = |why: String| self.fail(F, format!("not a serialized state of this FMU: {why}"));
        let mut rest = bytes;
        let mut take = |n: usize, what: &str| -> Result<&[u8], fmi2Status> {
            if rest.len() < n {
                return Err(bad(format!("{} bytes end before the {what}", bytes.len())));
            }
            let (head, tail) = rest.split_at(n);
            rest = tail;
            Ok(head)
        };
        if take(8, "magic number")? != MAGIC {
            return Err(bad("wrong magic number".into()));
        }
        let version = u32::from_le_bytes(take(4, "format version")?.try_into().unwrap());
        if version != FORMAT_VERSION {
            return Err(bad(format!(
                "format version {version}, this build reads version {FORMAT_VERSION}"
            )));
        }
        let guid_len = u32::from_le_bytes(take(4, "GUID length")?.try_into().unwrap()) as usize;
        let guid = take(guid_len, "GUID")?;
        if guid != self.guid.as_bytes() {
            return Err(bad(format!(
                "it belongs to GUID {}, this FMU is {}",
                String::from_utf8_lossy(guid),
                self.guid
            )));
        }
        let fingerprint = u64::from_le_bytes(take(8, "build fingerprint")?.try_into().unwrap());
        if fingerprint != build_fingerprint::<M>() {
            return Err(bad(format!(
                "it was made by another build of this FMU (build fingerprint {fingerprint:016x}, this build {:016x})",
                build_fingerprint::<M>()
            )));
        }
        let len = u64::from_le_bytes(take(8, "payload length")?.try_into().unwrap());
        let digest: [u8; 32] = take(32, "payload digest")?.try_into().unwrap();
        let payload = take(usize::try_from(len).unwrap_or(usize::MAX), "payload")?;
        if !rest.is_empty() {
            return Err(bad(format!("{} bytes beyond the payload", rest.len())));
        }
        if Sha256::digest(payload)[..] != digest {
            return Err(bad(
                "the payload does not match its digest (the buffer was altered)".into(),
            ));
        }
        let snapshot: Snapshot<M> = postcard::from_bytes(payload)
            .map_err(|e| bad(format!("payload does not decode: {e}")))?;
        check_snapshot(&snapshot).map_err(|why| {
            self.fail(
                F,
                format!("the serialized state decodes but is no valid state: {why}"),
            )
        })?;
        Ok(Box::new(StateBox {
            magic: MAGIC_U64,
            guid: self.guid,
            snapshot,
        }))
    }
}

/// What a decoded snapshot must satisfy to be restored: what the layer
/// itself could have stored. The instance accepted every value of a state
/// it took through the checks of the setters and `validate`, and only
/// states that `fmi2GetFMUstate` may be called in are ever stored.
fn check_snapshot<M: Model>(s: &Snapshot<M>) -> Result<(), String> {
    let run = &s.run;
    if !allowed::FMU_STATE.contains(run.state) {
        return Err(format!(
            "its instance state {:?} is none that a state is taken in",
            run.state
        ));
    }
    // Before initialization ends, parameters may be inconsistent for a
    // while (validate runs when initialization ends), as through the
    // setters, and what the model computed from them (a failed
    // initialization's outputs) is computed again before anything is
    // read; after it, the model's own checks held for every value and
    // every float it keeps is finite, unless a step failed (Error): its
    // results stay behind, unread (a read refuses a non-finite value) and
    // unused (only a reset or another state leads on from Error).
    let unvalidated =
        run.values_dirty && matches!(run.state, State::Instantiated | State::InitializationMode);
    let walked = if unvalidated || run.state == State::Error {
        non_finite::first_non_finite(run)
    } else {
        non_finite::first_non_finite(s)
    };
    if let Some(at) = walked {
        return Err(format!("a value that must be finite is not: {at}"));
    }
    if run.tolerance.is_some_and(|tol| tol <= 0.0) {
        return Err(format!("tolerance {:?} is not positive", run.tolerance));
    }
    if run.stop_time.is_some_and(|stop| stop < run.start_time) || run.time < run.start_time {
        return Err(format!(
            "its times are out of order (start {}, time {}, stop {:?})",
            run.start_time, run.time, run.stop_time
        ));
    }
    declared_bounds(&s.model).map_err(|e| e.0)?;
    if !unvalidated {
        s.model.validate().map_err(|e| e.0)?;
        s.model.check_restored().map_err(|e| e.0)?;
    }
    Ok(())
}
