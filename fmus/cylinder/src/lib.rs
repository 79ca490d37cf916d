//! Pneumatic linear motor MPL with brake DF: eqs. 10-15 of the paper.
//!
//! Not built yet: see the cylinder issue.
