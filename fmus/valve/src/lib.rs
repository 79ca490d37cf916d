//! Solenoid directional valve (DPa 5/3, DPf 3/2): eqs. 1-9 of the paper.
//!
//! Not built yet: see the valve issue. The crate exists so the workspace
//! shows the architecture from the start.
