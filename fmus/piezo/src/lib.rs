//! Piezoelectric compensator SEP (amplifier, stack, compliant stage): eqs. 16-18.
//!
//! Not built yet: see the piezo issue.
