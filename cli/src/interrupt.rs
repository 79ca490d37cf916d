//! SIGINT and SIGTERM end a run cleanly: the handler only raises a flag;
//! an observer sees it at the next communication point and ends the run
//! there like an error would (every instance terminated and freed, the
//! extracted FMU folders removed, results.csv ending on a whole row,
//! summary.json written with status "interrupted").

use std::sync::atomic::{AtomicI32, Ordering};

use pneutronic::observer::{Observer, Point, Values};
use pneutronic::Error;

/// The signal received, 0 for none. A static: a signal handler can reach
/// nothing else, and storing an atomic is async-signal-safe.
static RECEIVED: AtomicI32 = AtomicI32::new(0);

extern "C" fn on_signal(signal: libc::c_int) {
    RECEIVED.store(signal, Ordering::SeqCst);
}

/// Route SIGINT and SIGTERM to the flag (for the rest of the process).
pub fn install() {
    for signal in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: `on_signal` only stores to an atomic, which is
        // async-signal-safe; the action struct is fully initialized
        // (zeroed, then the handler and an empty mask set).
        unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as usize;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(signal, &action, std::ptr::null_mut());
        }
    }
}

/// Whether SIGINT or SIGTERM has come (a sweep starts no run after it).
pub fn received() -> bool {
    RECEIVED.load(Ordering::Relaxed) != 0
}

/// Ends the run at the first communication point after a signal.
#[derive(Default)]
pub struct StopOnSignal;

impl Observer for StopOnSignal {
    #[inline]
    fn communication_point(&mut self, p: Point, _values: &mut dyn Values) -> Result<(), Error> {
        match RECEIVED.load(Ordering::Relaxed) {
            0 => Ok(()),
            signal => Err(Error::Interrupted {
                signal: if signal == libc::SIGINT {
                    "SIGINT"
                } else {
                    "SIGTERM"
                },
                time: p.time,
            }),
        }
    }
}
