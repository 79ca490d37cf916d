//! The electronic control block BEC as plain Rust: the PIC24 program of the
//! paper (section 2, Figs. 3-4, Table 1; section 4, eq. 32 and the PI loop),
//! free of any FFI so that it is tested against scripted plants.
//!
//! - [`state_machine`]: the phases of Fig. 3 and the decisions of Fig. 4;
//! - [`signals`]: Table 1, the valve and amplifier commands of each phase;
//! - [`learning`]: the braking-start update (eq. 32) and the λ adaptation;
//! - [`braking_start`]: the first guess of y_f from the AL coast (eq. 31);
//! - [`piezo_pi`]: the PI loop on the amplifier input;
//! - [`retract`]: the retract's braking point, learned so trials start at y_r;
//! - [`standstill`]: rest and stall detection from the quantised position;
//! - [`quantiser`]: the transducer Tp;
//! - [`recent_counts`]: the counts of the last samples (speed estimates).

pub mod braking_start;
pub mod learning;
pub mod piezo_pi;
pub mod quantiser;
pub mod recent_counts;
pub mod retract;
pub mod signals;
pub mod standstill;
pub mod state_machine;

pub use signals::{Phase, Signals};
pub use state_machine::{Bec, Note, Settings};
