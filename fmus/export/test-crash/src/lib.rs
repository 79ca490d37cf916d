//! The master's test FMU `crash`: counts its doSteps (`y` = steps done)
//! and, at the step `crash_at_step`, takes its host process down the way
//! a broken third-party FMU does: a segmentation fault, an abort, an
//! `exit`, or a hang. The export layer's `catch_unwind` cannot help with
//! any of these; only running the FMU out of process (`--isolate`) does.
//! It also passes an Integer and a Boolean through, one step late, for
//! the master's tests of connections of those types.
//! It ships only to the tests, not to `dist/`.

use fmu_export::{FmuModel, InitialDependencies, Model, ModelError, StepContext, StepOutcome};
use serde::{Deserialize, Serialize};

/// Step counter that crashes on purpose (pneutronic master test model).
#[derive(FmuModel, Debug, Clone, Serialize, Deserialize)]
#[fmu(
    model_identifier = "crash",
    model_name = "Crash",
    stop_time = 1.0,
    step_size = 1e-3
)]
pub struct Crash {
    /// Added to the output (so that the FMU can sit in a chain)
    #[variable(vr = 0, causality = input, start = 0.0, unit = "1")]
    pub u: f64,
    /// The doStep (1 = the first) that crashes; 0: never
    #[variable(vr = 1, causality = parameter, variability = fixed, start = 0, min = 0)]
    pub crash_at_step: i32,
    /// How: 0 segmentation fault, 1 abort, 2 exit(3), 3 hang
    #[variable(vr = 2, causality = parameter, variability = fixed, start = 0, min = 0, max = 3)]
    pub how: i32,
    /// doSteps completed, plus the input held over the last one
    #[variable(vr = 3, causality = output, depends_on = [])]
    pub y: f64,
    /// doSteps completed
    #[variable(vr = 4, causality = output, depends_on = [])]
    pub steps: i32,
    /// An Integer to pass on (for the master's Integer connections)
    #[variable(vr = 5, causality = input, variability = discrete, start = 0)]
    pub count_in: i32,
    /// A Boolean to pass on (for the master's Boolean connections)
    #[variable(vr = 6, causality = input, variability = discrete, start = false)]
    pub flag_in: bool,
    /// `count_in` as it was at the start of the last step
    #[variable(vr = 7, causality = output, depends_on = [])]
    pub count_out: i32,
    /// `flag_in` as it was at the start of the last step
    #[variable(vr = 8, causality = output, depends_on = [])]
    pub flag_out: bool,
}

impl Model for Crash {
    fn initialize(&mut self, _cx: &StepContext, _t0: f64) -> Result<(), ModelError> {
        self.steps = 0;
        self.y = self.u;
        self.count_out = self.count_in;
        self.flag_out = self.flag_in;
        Ok(())
    }

    fn do_step(&mut self, _cx: &StepContext, _t: f64, _h: f64) -> Result<StepOutcome, ModelError> {
        if self.crash_at_step > 0 && self.steps + 1 == self.crash_at_step {
            crash(self.how);
        }
        self.steps += 1;
        self.y = f64::from(self.steps) + self.u;
        self.count_out = self.count_in;
        self.flag_out = self.flag_in;
        Ok(StepOutcome::Completed)
    }

    /// `initialize` copies each input to its output and zeroes the count.
    fn initial_dependencies(vr: u32) -> Option<InitialDependencies> {
        Some(InitialDependencies::Only(match vr {
            3 => &[0],
            7 => &[5],
            8 => &[6],
            _ => &[],
        }))
    }
}

/// End the process as a broken FMU would.
fn crash(how: i32) -> ! {
    match how {
        1 => std::process::abort(),
        2 => std::process::exit(3),
        3 => loop {
            std::thread::sleep(std::time::Duration::from_secs(3600));
        },
        _ => {
            // SAFETY: none, on purpose: this writes through a null pointer
            // to raise SIGSEGV, as a broken FMU does. Volatile, so that the
            // store is really made.
            unsafe { std::ptr::null_mut::<u8>().write_volatile(1) };
            std::process::abort()
        }
    }
}
