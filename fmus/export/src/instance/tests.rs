//! The fmi2 semantics, tested in Rust on a small probe model.

use std::sync::{Arc, Mutex};

use fmi2::c_api::{fmi2Status, FMI2_LAST_SUCCESSFUL_TIME, FMI2_TERMINATED};
use serde::{Deserialize, Serialize};

use crate::logger::LogLine;
use crate::state_machine::State;
use crate::{
    FmuModel, Instance, Logger, Model, ModelError, ModelVariables, StepContext, StepOutcome,
};

/// Probe: integrates gain·u by Euler (exact for constant u), gives up at t = 10.
#[derive(FmuModel, Debug, Clone, Serialize, Deserialize)]
#[fmu(model_identifier = "probe", stop_time = 1.0, step_size = 0.1)]
struct Probe {
    #[variable(vr = 0, causality = input, start = 0.0, unit = "m", min = -1.0, max = 1.0)]
    u: f64,
    #[variable(vr = 1, causality = input, start = 3, min = 0, max = 5)]
    n: i32,
    #[variable(vr = 2, causality = input, start = false)]
    b: bool,
    #[variable(vr = 3, causality = parameter, start = 2.0)]
    fixed_gain: f64,
    #[variable(vr = 4, causality = parameter, variability = tunable, start = 1.0)]
    tunable_gain: f64,
    #[variable(vr = 5, causality = output, unit = "m", depends_on = [])]
    y: f64,
    /// Direct feedthrough of u
    #[variable(vr = 6, causality = output, depends_on = [u])]
    direct: f64,
    initialized_at: Option<f64>,
    /// What the probe derives from tunable_gain (as a model precomputes
    /// its laws), and how often it was derived.
    derived_gain: f64,
    derivations: u32,
}

impl Model for Probe {
    fn validate(&self) -> Result<(), ModelError> {
        if self.tunable_gain < 0.0 {
            return Err(ModelError::parameter(
                "tunable_gain",
                self.tunable_gain,
                "must be >= 0",
            ));
        }
        Ok(())
    }

    fn initialize(&mut self, _cx: &StepContext, t0: f64) -> Result<(), ModelError> {
        self.y = 10.0 * self.fixed_gain;
        self.direct = self.u;
        self.initialized_at = Some(t0);
        self.derived_gain = self.tunable_gain;
        Ok(())
    }

    fn parameters_changed(&mut self) -> Result<(), ModelError> {
        self.derived_gain = self.tunable_gain;
        self.derivations += 1;
        Ok(())
    }

    fn do_step(&mut self, _cx: &StepContext, t: f64, h: f64) -> Result<StepOutcome, ModelError> {
        if t + h > 10.0 {
            return Ok(StepOutcome::Terminated {
                at: 10.0,
                reason: "end of the probe's world".into(),
            });
        }
        if self.b {
            return Err(ModelError::new("b is set: the probe refuses to step"));
        }
        self.y += self.derived_gain * self.u * h;
        self.direct = self.u;
        Ok(StepOutcome::Completed)
    }

    fn calculate_outputs(&mut self) {
        self.direct = self.u;
    }
}

const OK: fmi2Status = fmi2Status::OK;
const ERR: fmi2Status = fmi2Status::Error;

fn vr(name: &str) -> u32 {
    Probe::spec_by_name(name).unwrap().value_reference
}

fn guid() -> &'static str {
    Box::leak(crate::describe::<Probe>().unwrap().guid.into_boxed_str())
}

fn fresh() -> (Instance<Probe>, Arc<Mutex<Vec<LogLine>>>) {
    let (logger, lines) = Logger::recording(false);
    (Instance::new(guid(), logger, None), lines)
}

fn started() -> (Instance<Probe>, Arc<Mutex<Vec<LogLine>>>) {
    let (mut i, lines) = fresh();
    assert_eq!(i.setup_experiment(None, 0.0, Some(20.0)), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    assert_eq!(i.exit_initialization_mode(), OK);
    (i, lines)
}

fn last_error(lines: &Arc<Mutex<Vec<LogLine>>>) -> String {
    let lines = lines.lock().unwrap();
    let l = lines
        .iter()
        .rev()
        .find(|l| l.status == ERR)
        .expect("an error was logged");
    assert_eq!(l.category, "logStatusError");
    l.message.clone()
}

fn y(i: &mut Instance<Probe>) -> f64 {
    let mut v = [0.0];
    assert_eq!(i.get_real(&[vr("y")], &mut v), OK);
    v[0]
}

#[test]
fn do_step_before_initialization_is_an_illegal_call_sequence() {
    let (mut i, lines) = fresh();
    assert_eq!(i.do_step(0.0, 0.1), ERR);
    let msg = last_error(&lines);
    assert!(
        msg.starts_with("fmi2DoStep: illegal call sequence"),
        "{msg}"
    );
    assert!(
        msg.contains("Instantiated") && msg.contains("StepComplete"),
        "{msg}"
    );
    assert_eq!(
        i.state(),
        State::Instantiated,
        "a refused call changes nothing"
    );
    assert_eq!(i.exit_initialization_mode(), ERR);
}

#[test]
fn initial_values_are_computed_when_read_in_initialization_mode() {
    let (mut i, _) = fresh();
    assert_eq!(i.enter_initialization_mode(), OK);
    assert_eq!(i.set_real(&[vr("fixed_gain")], &[3.0]), OK);
    assert_eq!(y(&mut i), 30.0);
    assert_eq!(i.set_real(&[vr("fixed_gain")], &[4.0]), OK);
    assert_eq!(y(&mut i), 40.0, "recomputed after the change");
}

#[test]
fn unknown_value_reference_is_named() {
    let (mut i, lines) = started();
    assert_eq!(i.set_real(&[1234], &[1.0]), ERR);
    assert!(last_error(&lines).contains("unknown value reference 1234"));
    let mut v = [0.0];
    assert_eq!(i.get_real(&[999], &mut v), ERR);
    assert!(last_error(&lines).contains("999"));
    let mut b = [false];
    assert_eq!(i.get_boolean(&[vr("u")], &mut b), ERR);
    assert!(
        last_error(&lines).contains("'u', a Real, not a Boolean"),
        "{}",
        last_error(&lines)
    );
}

#[test]
fn c_booleans_any_nonzero_is_true_and_reads_come_back_as_fmi2_true_or_false() {
    use fmi2::c_api::{FMI2_FALSE, FMI2_TRUE};
    let (mut i, lines) = started();
    let b = vr("b");
    let mut out = [-5];
    for (given, stored, read) in [(7, true, FMI2_TRUE), (FMI2_FALSE, false, FMI2_FALSE)] {
        assert_eq!(i.set_boolean_c(&[b], &[given]), OK);
        assert_eq!(i.model().b, stored, "fmi2SetBoolean({given})");
        assert_eq!(i.get_boolean_c(&[b], &mut out), OK);
        assert_eq!(out, [read], "fmi2GetBoolean after fmi2SetBoolean({given})");
    }
    assert_eq!(i.get_boolean_c(&[b, vr("n")], &mut [0, 0]), ERR);
    assert!(
        last_error(&lines).contains("'n', a Integer, not a Boolean"),
        "{}",
        last_error(&lines)
    );
    assert_eq!(i.set_boolean_c(&[vr("u")], &[FMI2_TRUE]), ERR);
    assert!(
        last_error(&lines).contains("'u', a Real, not a Boolean"),
        "{}",
        last_error(&lines)
    );
}

#[test]
fn non_finite_and_out_of_range_values_are_refused_and_not_stored() {
    let (mut i, lines) = started();
    assert_eq!(i.set_real(&[vr("u")], &[0.5]), OK);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(i.set_real(&[vr("u")], &[bad]), ERR);
        assert!(last_error(&lines).contains("'u'"), "{}", last_error(&lines));
    }
    assert_eq!(i.set_real(&[vr("u")], &[1.5]), ERR);
    assert!(
        last_error(&lines).contains("'u' = 1.5 is above its max = 1"),
        "{}",
        last_error(&lines)
    );
    assert_eq!(i.set_integer(&[vr("n")], &[-1]), ERR);
    assert!(
        last_error(&lines).contains("below its min = 0"),
        "{}",
        last_error(&lines)
    );
    // The whole call is refused: the good first value is not written either.
    assert_eq!(i.set_real(&[vr("u"), vr("u")], &[0.25, f64::NAN]), ERR);
    assert_eq!(i.model().u, 0.5);
    assert_eq!(i.state(), State::StepComplete);
}

#[test]
fn causality_and_variability_rules() {
    let (mut i, lines) = started();
    assert_eq!(i.set_real(&[vr("fixed_gain")], &[5.0]), ERR);
    assert!(
        last_error(&lines)
            .contains("'fixed_gain' is a fixed parameter and cannot be set after initialization"),
        "{}",
        last_error(&lines)
    );
    assert_eq!(i.set_real(&[vr("y")], &[5.0]), ERR);
    assert!(
        last_error(&lines).contains("'y' is a output"),
        "{}",
        last_error(&lines)
    );
    assert_eq!(i.set_real(&[vr("tunable_gain")], &[2.0]), OK);
    assert_eq!(i.set_integer(&[vr("n")], &[4]), OK);
    assert_eq!(i.set_boolean(&[vr("b")], &[true]), OK);
}

#[test]
fn a_tunable_change_the_model_refuses_is_rolled_back() {
    let (mut i, lines) = started();
    assert_eq!(i.set_real(&[vr("tunable_gain")], &[-1.0]), ERR);
    let msg = last_error(&lines);
    assert!(
        msg.contains("parameter tunable_gain = -1: must be >= 0"),
        "{msg}"
    );
    assert_eq!(i.model().tunable_gain, 1.0);
    assert_eq!(
        i.model().derived_gain,
        1.0,
        "derived again from the kept value"
    );
}

#[test]
fn an_accepted_tunable_change_is_derived_once_and_used_by_the_next_step() {
    let (mut i, _lines) = started();
    assert_eq!(i.model().derivations, 0, "initialize derives by itself");
    assert_eq!(i.set_real(&[vr("u")], &[1.0]), OK);
    assert_eq!(i.model().derivations, 0, "an input is no parameter change");
    assert_eq!(i.set_real(&[vr("tunable_gain")], &[3.0]), OK);
    assert_eq!((i.model().derivations, i.model().derived_gain), (1, 3.0));
    let before = i.model().y;
    assert_eq!(i.do_step(0.0, 0.5), OK);
    assert_eq!(
        i.model().y - before,
        3.0 * 1.0 * 0.5,
        "the step integrates the new gain"
    );
}

#[test]
fn invalid_parameters_are_refused_when_initialization_ends() {
    let (mut i, lines) = fresh();
    assert_eq!(
        i.set_real(&[vr("tunable_gain")], &[-3.0]),
        OK,
        "not checked before init ends"
    );
    assert_eq!(i.enter_initialization_mode(), OK);
    assert_eq!(i.exit_initialization_mode(), ERR);
    assert!(last_error(&lines).contains("tunable_gain"));
    assert_eq!(i.state(), State::InitializationMode);
}

#[test]
fn communication_points_and_step_sizes_are_checked() {
    let (mut i, lines) = started();
    assert_eq!(i.do_step(0.0, 0.0), ERR);
    assert!(last_error(&lines).contains("communicationStepSize = 0 must be > 0"));
    assert_eq!(i.do_step(0.0, -0.1), ERR);
    assert_eq!(i.do_step(0.0, f64::NAN), ERR);
    assert_eq!(i.do_step(0.5, 0.1), ERR);
    assert!(last_error(&lines).contains(
        "currentCommunicationPoint = 0.5 is not the last communication point reached, 0"
    ));
    assert_eq!(i.do_step(0.0, 0.1), OK);
    // t0 + n*h and the accumulated time may differ by rounding: accepted.
    let mut t = 0.1;
    for n in 1..10 {
        let h = 0.1;
        assert_eq!(i.do_step(t, h), OK, "step {n}");
        t = (n + 1) as f64 * 0.1;
    }
    assert_eq!(i.do_step(1.0, 19.5), ERR);
    assert!(last_error(&lines).contains("past stopTime = 20"));
}

#[test]
fn variable_step_sizes_integrate_exactly() {
    let (mut i, _) = started();
    assert_eq!(i.set_real(&[vr("u")], &[0.5]), OK);
    let mut t = 0.0;
    for h in [0.1, 0.01, 0.3, 0.09] {
        assert_eq!(i.do_step(t, h), OK);
        t += h;
    }
    assert!((y(&mut i) - (20.0 + 0.5 * 0.5)).abs() < 1e-12);
    assert!((i.time() - 0.5).abs() < 1e-12);
}

#[test]
fn a_model_that_cannot_go_on_discards_and_reports_terminated() {
    let (mut i, lines) = started();
    assert_eq!(i.do_step(0.0, 9.0), OK);
    assert_eq!(i.get_boolean_status(FMI2_TERMINATED), Ok(false));
    assert_eq!(i.do_step(9.0, 2.0), fmi2Status::Discard);
    assert_eq!(i.get_boolean_status(FMI2_TERMINATED), Ok(true));
    assert_eq!(i.get_real_status(FMI2_LAST_SUCCESSFUL_TIME), Ok(10.0));
    assert_eq!(i.state(), State::StepFailed);
    let l = lines.lock().unwrap().last().cloned().unwrap();
    assert_eq!(
        (l.status, l.category.as_str()),
        (fmi2Status::Discard, "logStatusDiscard")
    );
    drop(l);
    assert_eq!(i.do_step(10.0, 1.0), ERR, "no stepping after a discard");
    assert_eq!(i.terminate(), OK);
}

#[test]
fn a_model_error_moves_to_the_error_state() {
    let (mut i, lines) = started();
    assert_eq!(i.set_boolean(&[vr("b")], &[true]), OK);
    assert_eq!(i.do_step(0.0, 0.1), ERR);
    assert!(last_error(&lines).contains("b is set: the probe refuses to step"));
    assert_eq!(i.state(), State::Error);
    assert_eq!(y(&mut i), 20.0, "values can still be read");
    assert_eq!(i.reset(), OK);
    assert_eq!(i.state(), State::Instantiated);
}

#[test]
fn reset_returns_to_start_values() {
    let (mut i, _) = started();
    i.set_real(&[vr("u")], &[1.0]);
    i.do_step(0.0, 1.0);
    assert_eq!(i.reset(), OK);
    assert_eq!(i.model().u, 0.0);
    assert_eq!(i.model().initialized_at, None);
    assert_eq!(i.setup_experiment(None, 0.0, None), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    assert_eq!(i.exit_initialization_mode(), OK);
    assert_eq!(y(&mut i), 20.0);
}

#[test]
fn status_kinds_of_the_wrong_type_are_refused() {
    let (i, lines) = started();
    assert_eq!(i.get_real_status(FMI2_TERMINATED), Err(ERR));
    assert!(last_error(&lines).contains("status kind 3 is not available as Real"));
    assert!(i.get_status(0).is_err());
}

#[test]
fn logging_categories() {
    let (mut i, lines) = fresh();
    assert_eq!(i.set_debug_logging(true, &["logEvents", "nonsense"]), ERR);
    assert!(last_error(&lines).contains("unknown log category 'nonsense'"));
    assert_eq!(i.set_debug_logging(true, &["logEvents"]), OK);
}

#[test]
fn fmu_state_round_trip_is_bit_exact() {
    let (mut i, _) = started();
    i.set_real(&[vr("u")], &[0.3]);
    i.do_step(0.0, 0.1);
    let saved = i.get_fmu_state(None).unwrap().unwrap();
    let run = |i: &mut Instance<Probe>| {
        let mut t = i.time();
        let mut out = Vec::new();
        for _ in 0..5 {
            assert_eq!(i.do_step(t, 0.07), OK);
            t += 0.07;
            out.push(y(i).to_bits());
        }
        out
    };
    let first = run(&mut i);
    assert_eq!(i.set_fmu_state(&saved), OK);
    assert_eq!(run(&mut i), first);

    let bytes = i
        .serialize_fmu_state("fmi2SerializeFMUstate", &saved)
        .unwrap();
    let back = i.deserialize_fmu_state(&bytes).unwrap();
    assert_eq!(i.set_fmu_state(&back), OK);
    assert_eq!(run(&mut i), first);
}

#[test]
fn foreign_or_broken_serialized_states_are_refused() {
    let (i, lines) = started();
    let saved = i.get_fmu_state(None).unwrap().unwrap();
    let bytes = i.serialize_fmu_state("x", &saved).unwrap();

    assert!(i
        .deserialize_fmu_state(b"not a state at all, just bytes")
        .is_err());
    assert!(last_error(&lines).contains("wrong magic number"));

    assert!(i.deserialize_fmu_state(&bytes[..bytes.len() - 1]).is_err());
    assert!(
        last_error(&lines).contains("end before the payload"),
        "{}",
        last_error(&lines)
    );

    let mut other_build = bytes.clone();
    let fingerprint_at = 16 + i.guid.len();
    other_build[fingerprint_at] ^= 0xff;
    assert!(i.deserialize_fmu_state(&other_build).is_err());
    assert!(
        last_error(&lines).contains("another build of this FMU"),
        "{}",
        last_error(&lines)
    );

    let mut other_version = bytes.clone();
    other_version[8] = 99;
    assert!(i.deserialize_fmu_state(&other_version).is_err());
    assert!(last_error(&lines).contains("format version 99"));

    // Same layout, other GUID: another build or another FMU.
    let (logger, _) = Logger::recording(false);
    let stranger = Instance::<Probe>::new("{00000000-0000-0000-0000-000000000000}", logger, None);
    assert!(stranger.deserialize_fmu_state(&bytes).is_err());
    assert!(stranger.check_box("fmi2SetFMUstate", &saved).is_err());
}

#[test]
fn description_follows_the_variable_table() {
    let d = crate::describe::<Probe>().unwrap();
    let md = &d.description;
    assert_eq!(md.co_simulation.as_ref().unwrap().model_identifier, "probe");
    let outputs = &md.model_structure.outputs.as_ref().unwrap().unknowns;
    // y (index 6) depends on no input; direct (index 7) on u (index 1).
    assert_eq!(outputs[0].index, 6);
    assert_eq!(outputs[0].dependencies.as_deref(), Some(""));
    assert_eq!(outputs[1].dependencies.as_deref(), Some("1"));
    let direct = md.variable("direct").unwrap();
    assert_eq!(
        direct.description.as_deref(),
        Some("Direct feedthrough of u")
    );
    let units: Vec<_> = md
        .unit_definitions
        .as_ref()
        .unwrap()
        .units
        .iter()
        .map(|u| u.name.as_str())
        .collect();
    assert_eq!(units, ["m"]);
    // The GUID is a hash of the description: stable, and in the XML.
    assert_eq!(crate::describe::<Probe>().unwrap().guid, d.guid);
    assert!(d.xml.contains(&format!("guid=\"{}\"", d.guid)));
    assert_eq!(
        fmi2::ModelDescription::from_xml(&d.xml).unwrap(),
        d.description
    );
}

/// A model with a unit that is not SI: describing it fails with the name.
#[derive(FmuModel, Debug, Clone, Serialize, Deserialize)]
#[fmu(model_identifier = "imperial")]
struct Imperial {
    #[variable(vr = 0, causality = output, unit = "furlong", depends_on = [])]
    distance: f64,
}

impl Model for Imperial {
    fn initialize(&mut self, _cx: &StepContext, _t0: f64) -> Result<(), ModelError> {
        Ok(())
    }
    fn do_step(&mut self, _cx: &StepContext, _t: f64, _h: f64) -> Result<StepOutcome, ModelError> {
        Ok(StepOutcome::Completed)
    }
}

#[test]
fn a_unit_outside_the_si_table_is_reported() {
    let err = crate::describe::<Imperial>().err().unwrap();
    assert!(err.contains("unit 'furlong'"), "{err}");
}

#[test]
fn direct_feedthrough_outputs_follow_inputs_between_steps() {
    let (mut i, _) = started();
    i.do_step(0.0, 0.1);
    assert_eq!(i.set_real(&[vr("u")], &[0.75]), OK);
    let mut v = [0.0];
    assert_eq!(i.get_real(&[vr("direct")], &mut v), OK);
    assert_eq!(v[0], 0.75, "recomputed on read, without a step");
    assert_eq!(i.model().y, 20.0, "states are not touched");
}

#[test]
fn a_model_without_ramps_or_output_derivatives_says_so() {
    let (mut i, lines) = started();
    assert_eq!(i.set_real_input_derivatives(&[], &[], &[]), OK);
    assert_eq!(i.set_real_input_derivatives(&[vr("u")], &[1], &[1.0]), ERR);
    assert!(
        last_error(&lines).contains("canInterpolateInputs is false"),
        "{}",
        last_error(&lines)
    );
    let mut d = [0.0];
    assert_eq!(i.get_real_output_derivatives(&[], &[], &mut []), OK);
    assert_eq!(i.get_real_output_derivatives(&[vr("y")], &[1], &mut d), ERR);
    assert!(last_error(&lines).contains("maxOutputDerivativeOrder is 0"));
    let desc = crate::describe::<Probe>().unwrap();
    let cs = desc.description.co_simulation.unwrap();
    assert!(!cs.can_interpolate_inputs);
    assert_eq!(cs.max_output_derivative_order, 0);
}

#[test]
fn output_derivatives_before_initialization_are_an_illegal_call_sequence() {
    let (mut i, lines) = fresh();
    assert_eq!(
        i.get_real_output_derivatives(&[vr("y")], &[1], &mut [0.0]),
        ERR
    );
    assert!(last_error(&lines).contains("illegal call sequence"));
}

mod robust;
