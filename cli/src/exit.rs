//! The exit code of `pneutronic run`: a script (or a sweep) must tell a
//! run that positioned from one that gave up or ran out of time without
//! reading summary.json.

use std::process::ExitCode;

use pneutronic_paper::End;

/// How a command ended, from the shell's point of view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// Everything asked for was done (a positioning run: Done).
    Success,
    /// An error: the run, its inputs or its outputs.
    Error,
    /// The run completed, the controller gave up (phase Failed).
    PositioningFailed,
    /// The run completed, the controller was neither Done nor Failed at
    /// the stop time.
    NotDone,
}

/// The codes, as `pneutronic run --help` documents them (2 is clap's own
/// code for a usage error).
pub const HELP: &str = "\
Exit status:
  0  the run completed (and a positioning run reached Done)
  1  an error: the system, an FMU, a file, the run itself
  2  a usage error on the command line
  3  the positioning failed: the controller gave up (phase Failed)
  4  the positioning was not done by the stop time
With --allow-unfinished, 3 and 4 become 0 (the status in summary.json
still says how the positioning ended).";

impl Exit {
    /// The exit of a run that completed, from how its positioning ended
    /// (None: a system without the paper layer).
    pub fn of_positioning(end: Option<End>, allow_unfinished: bool) -> Self {
        match end {
            None | Some(End::Done) => Exit::Success,
            Some(_) if allow_unfinished => Exit::Success,
            Some(End::Failed) => Exit::PositioningFailed,
            Some(End::NotDone) => Exit::NotDone,
        }
    }

    pub fn code(self) -> u8 {
        match self {
            Exit::Success => 0,
            Exit::Error => 1,
            Exit::PositioningFailed => 3,
            Exit::NotDone => 4,
        }
    }
}

impl From<Exit> for ExitCode {
    fn from(e: Exit) -> Self {
        ExitCode::from(e.code())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_end_has_its_own_code_and_the_option_keeps_zero() {
        let codes = [
            Exit::of_positioning(Some(End::Done), false).code(),
            Exit::of_positioning(Some(End::Failed), false).code(),
            Exit::of_positioning(Some(End::NotDone), false).code(),
            Exit::Error.code(),
        ];
        assert_eq!(codes, [0, 3, 4, 1]);
        for end in [End::Done, End::Failed, End::NotDone] {
            assert_eq!(Exit::of_positioning(Some(end), true), Exit::Success);
        }
        assert_eq!(Exit::of_positioning(None, false), Exit::Success);
    }

    #[test]
    fn the_help_names_every_code() {
        for e in [Exit::Error, Exit::PositioningFailed, Exit::NotDone] {
            assert!(HELP.contains(&format!("  {}  ", e.code())), "{e:?}");
        }
    }
}
