//! Hysteresis of the stack: free displacement as a function of the stack
//! voltage and its history (the two branches of Fig. 18).
//!
//! - [`bouc_wen`]: one ODE state h (default);
//! - [`prandtl_ishlinskii`]: play operators with discrete memory;
//! - none: the linear law y = stroke/V_nominal · V, for reference.

pub mod bouc_wen;
pub mod prandtl_ishlinskii;

pub use bouc_wen::BoucWen;
pub use prandtl_ishlinskii::PrandtlIshlinskii;

/// Which hysteresis model (the FMU's Integer parameter `hysteresis`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    BoucWen = 0,
    PrandtlIshlinskii = 1,
    None = 2,
}

impl Kind {
    pub fn from_index(i: i32) -> Option<Self> {
        match i {
            0 => Some(Self::BoucWen),
            1 => Some(Self::PrandtlIshlinskii),
            2 => Some(Self::None),
            _ => None,
        }
    }
}
