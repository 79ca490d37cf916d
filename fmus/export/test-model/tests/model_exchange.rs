//! The lag through model exchange, driven the way a host's solver drives
//! it: the host owns time and state, integrates with its own method (a
//! classical Runge-Kutta here), locates the indicator's sign change and
//! runs the event iteration. Checked against the closed form, against the
//! lag's own co-simulation run, and call by call against the standard's
//! state machine.

use fmu_export::fmi2::c_api::fmi2Status::{Error, OK};
use fmu_export::state_machine::State;
use fmu_export::{Instance, Interface, Logger, ModelVariables};
use lag::Lag;

fn vr(name: &str) -> u32 {
    Lag::spec_by_name(name).unwrap().value_reference
}

fn guid() -> &'static str {
    let d = fmu_export::describe::<Lag>().unwrap();
    Box::leak(d.guid.into_boxed_str())
}

/// An ME instance after initialization (in event mode), with `u` set.
fn me_instance(u: f64) -> Instance<Lag> {
    let mut i = Instance::<Lag>::new_model_exchange(guid(), Logger::silent(), None);
    assert_eq!(i.interface(), Interface::ModelExchange);
    assert_eq!(i.setup_experiment(None, 0.0, None), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    assert_eq!(i.set_real(&[vr("u")], &[u]), OK);
    assert_eq!(i.exit_initialization_mode(), OK);
    assert_eq!(i.state(), State::EventMode);
    i
}

fn derivative(i: &mut Instance<Lag>, t: f64, x: f64) -> f64 {
    assert_eq!(i.set_time(t), OK);
    assert_eq!(i.set_continuous_states(&[x]), OK);
    let mut dx = [0.0];
    assert_eq!(i.get_derivatives(&mut dx), OK);
    dx[0]
}

fn indicator(i: &mut Instance<Lag>, t: f64, x: f64) -> f64 {
    assert_eq!(i.set_time(t), OK);
    assert_eq!(i.set_continuous_states(&[x]), OK);
    let mut g = [0.0];
    assert_eq!(i.get_event_indicators(&mut g), OK);
    g[0]
}

fn rk4(i: &mut Instance<Lag>, t: f64, x: f64, h: f64) -> f64 {
    let k1 = derivative(i, t, x);
    let k2 = derivative(i, t + h / 2.0, x + h / 2.0 * k1);
    let k3 = derivative(i, t + h / 2.0, x + h / 2.0 * k2);
    let k4 = derivative(i, t + h, x + h * k3);
    x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
}

/// The host: RK4 with step `h` from 0 to `t_end`, an indicator sign
/// change located by bisection of the step to 1e-13 s, and the event
/// iteration there. Returns the final state and the event times.
fn host_run(i: &mut Instance<Lag>, h: f64, t_end: f64) -> (f64, Vec<f64>) {
    let info = i.new_discrete_states().unwrap();
    assert!(!info.new_discrete_states_needed && info.next_event_time.is_none());
    assert_eq!(i.enter_continuous_time_mode(), OK);
    let mut x = [0.0];
    assert_eq!(i.get_continuous_states(&mut x), OK);
    let (mut t, mut x) = (0.0, x[0]);
    let mut events = Vec::new();
    while t < t_end - 1e-12 {
        let step = h.min(t_end - t);
        let g0 = indicator(i, t, x);
        let x1 = rk4(i, t, x, step);
        let g1 = indicator(i, t + step, x1);
        if (g0 > 0.0) != (g1 > 0.0) {
            let (mut lo, mut hi) = (0.0, step);
            while hi - lo > 1e-13 {
                let mid = 0.5 * (lo + hi);
                let xm = rk4(i, t, x, mid);
                if (indicator(i, t + mid, xm) > 0.0) == (g0 > 0.0) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let xe = rk4(i, t, x, hi);
            t += hi;
            x = xe;
            assert_eq!(i.set_time(t), OK);
            assert_eq!(i.set_continuous_states(&[x]), OK);
            let (_, stop) = i.completed_integrator_step().unwrap();
            assert!(!stop);
            assert_eq!(i.enter_event_mode(), OK);
            let info = i.new_discrete_states().unwrap();
            assert!(!info.terminate_simulation && !info.values_of_continuous_states_changed);
            assert_eq!(i.enter_continuous_time_mode(), OK);
            events.push(t);
            continue;
        }
        t += step;
        x = x1;
        assert_eq!(i.set_time(t), OK);
        assert_eq!(i.set_continuous_states(&[x]), OK);
        assert_eq!(i.completed_integrator_step(), Ok((false, false)));
    }
    (x, events)
}

#[test]
fn a_host_integrating_the_lag_gets_the_closed_form_and_the_event() {
    let mut i = me_instance(1.0);
    let (y, events) = host_run(&mut i, 1e-3, 0.5);
    // y = 1 - exp(-t/tau), tau = 0.1; RK4's error at h = 1e-3 is ~1e-13.
    let exact = 1.0 - (-0.5f64 / 0.1).exp();
    assert!((y - exact).abs() < 1e-10, "{y} vs {exact}");
    // y crosses threshold 0.5 once, at t = tau ln 2.
    assert_eq!(events.len(), 1);
    assert!((events[0] - 0.1 * 2f64.ln()).abs() < 1e-10, "{events:?}");
    assert_eq!(i.model().crossings, 1);
    assert!(i.model().above);
    // The outputs read through the interface are the host's states.
    let mut out = [0.0; 2];
    assert_eq!(i.get_real(&[vr("y"), 10], &mut out), OK);
    assert_eq!(out[0], y);
    assert!((out[1] - (1.0 - y) / 0.1).abs() < 1e-12, "der(y) {out:?}");
}

#[test]
fn model_exchange_and_co_simulation_agree() {
    let mut me = me_instance(1.0);
    let (y_me, _) = host_run(&mut me, 1e-3, 0.5);
    let mut cs = Instance::<Lag>::new(guid(), Logger::silent(), None);
    assert_eq!(cs.setup_experiment(None, 0.0, None), OK);
    assert_eq!(cs.enter_initialization_mode(), OK);
    assert_eq!(cs.set_real(&[vr("u")], &[1.0]), OK);
    assert_eq!(cs.exit_initialization_mode(), OK);
    assert_eq!(cs.do_step(0.0, 0.5), OK);
    // The CS run integrates at rtol 1e-8 (the lag's DefaultExperiment):
    // its error bounds the difference.
    assert!(
        (cs.model().y - y_me).abs() < 1e-7,
        "{} vs {y_me}",
        cs.model().y
    );
    assert_eq!(cs.model().crossings, me.model().crossings);
    assert_eq!(cs.model().above, me.model().above);
}

#[test]
fn every_call_out_of_sequence_is_an_error() {
    // A co-simulation instance refuses every model-exchange function.
    let mut cs = Instance::<Lag>::new(guid(), Logger::silent(), None);
    let mut n = [0.0];
    assert_eq!(cs.get_nominals_of_continuous_states(&mut n), Error);
    assert_eq!(cs.setup_experiment(None, 0.0, None), OK);
    assert_eq!(cs.enter_initialization_mode(), OK);
    assert_eq!(cs.exit_initialization_mode(), OK);
    assert_eq!(cs.state(), State::StepComplete);
    assert_eq!(cs.set_time(0.1), Error);
    assert_eq!(cs.get_derivatives(&mut n), Error);
    assert_eq!(cs.enter_event_mode(), Error);
    assert_eq!(cs.new_discrete_states().unwrap_err(), Error);

    // Before initialization only the nominals are known.
    let mut i = Instance::<Lag>::new_model_exchange(guid(), Logger::silent(), None);
    assert_eq!(i.get_nominals_of_continuous_states(&mut n), OK);
    assert_eq!(n, [1.0]);
    assert_eq!(i.get_derivatives(&mut n), Error);
    assert_eq!(i.set_time(0.0), Error);
    assert_eq!(i.enter_event_mode(), Error);
    assert_eq!(i.setup_experiment(None, 0.0, None), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    // In initialization: derivatives yes, time and states no.
    assert_eq!(i.get_derivatives(&mut n), OK);
    assert_eq!(i.set_continuous_states(&[0.0]), Error);
    assert_eq!(i.new_discrete_states().unwrap_err(), Error);
    assert_eq!(i.exit_initialization_mode(), OK);
    // Event mode: no states set, no co-simulation step, no integrator step.
    assert_eq!(i.set_continuous_states(&[0.0]), Error);
    assert_eq!(i.do_step(0.0, 0.1), Error);
    assert_eq!(i.completed_integrator_step().unwrap_err(), Error);
    // A tunable parameter may change at an event, not between events.
    assert_eq!(i.set_real(&[vr("k")], &[2.0]), OK);
    assert!(i.new_discrete_states().is_ok());
    assert_eq!(i.enter_continuous_time_mode(), OK);
    assert_eq!(i.set_real(&[vr("k")], &[3.0]), Error);
    assert_eq!(i.model().k, 2.0);
    assert_eq!(i.set_real(&[vr("u")], &[1.0]), OK, "a continuous input may");
    // Continuous-time mode: no event iteration without entering event mode.
    assert_eq!(i.new_discrete_states().unwrap_err(), Error);
    assert_eq!(i.enter_continuous_time_mode(), Error);
    // Bad arrays and values are refused and change nothing.
    assert_eq!(i.set_continuous_states(&[0.0, 1.0]), Error);
    assert_eq!(i.set_continuous_states(&[f64::NAN]), Error);
    assert_eq!(i.set_time(f64::INFINITY), Error);
    let mut two = [0.0; 2];
    assert_eq!(i.get_derivatives(&mut two), Error);
    assert_eq!(i.get_event_indicators(&mut two), Error);
    assert_eq!(i.get_continuous_states(&mut n), OK);
    assert_eq!(n, [0.0]);
    assert_eq!(i.get_real(&[99], &mut n), Error, "unknown value reference");
    assert_eq!(i.terminate(), OK);
    assert_eq!(i.set_time(1.0), Error);
    assert_eq!(i.get_continuous_states(&mut n), OK, "still readable");
}

#[test]
fn an_fmu_state_restores_a_model_exchange_run_bit_for_bit() {
    let mut i = me_instance(1.0);
    let info = i.new_discrete_states().unwrap();
    assert!(!info.terminate_simulation);
    assert_eq!(i.enter_continuous_time_mode(), OK);
    assert_eq!(i.set_time(0.05), OK);
    assert_eq!(i.set_continuous_states(&[0.4]), OK);
    let saved = i.get_fmu_state(None).unwrap().unwrap();
    let bytes = i.serialize_fmu_state("test", &saved).unwrap();
    let after = |i: &mut Instance<Lag>| {
        // Across the threshold: an event that changes the model.
        assert_eq!(i.set_time(0.08), OK);
        assert_eq!(i.set_continuous_states(&[0.6]), OK);
        assert_eq!(i.enter_event_mode(), OK);
        i.new_discrete_states().unwrap();
        let mut out = [0.0; 2];
        assert_eq!(i.get_real(&[vr("y"), 10], &mut out), OK);
        (out.map(f64::to_bits), i.model().crossings, i.state())
    };
    let first = after(&mut i);
    assert_eq!(first.1, 1);
    let restored = i.deserialize_fmu_state(&bytes).unwrap();
    assert_eq!(i.set_fmu_state(&restored), OK);
    assert_eq!(i.state(), State::ContinuousTimeMode);
    assert_eq!(i.model().crossings, 0);
    assert_eq!(after(&mut i), first);
}

#[test]
fn the_description_offers_both_interfaces_with_the_derivative() {
    let d = fmu_export::describe::<Lag>().unwrap();
    let md = &d.description;
    let me = md.model_exchange.as_ref().expect("<ModelExchange>");
    let cs = md.co_simulation.as_ref().expect("<CoSimulation>");
    assert_eq!(me.model_identifier, cs.model_identifier);
    assert_eq!(md.number_of_event_indicators, Some(1));
    let vars = &md.model_variables.variables;
    let position = |name: &str| vars.iter().position(|v| v.name == name).unwrap() as u32 + 1;
    let der = &vars[position("der(y)") as usize - 1];
    assert_eq!(der.value_reference, 10, "after the model's own");
    assert_eq!(der.real.as_ref().unwrap().derivative, Some(position("y")));
    let ders = &md.model_structure.derivatives.as_ref().unwrap().unknowns;
    assert_eq!(ders.len(), 1);
    assert_eq!(ders[0].index, position("der(y)"));
    let deps = format!("{} {}", position("u"), position("y"));
    assert_eq!(ders[0].dependencies.as_deref(), Some(deps.as_str()));
    // y is the state: it depends on itself only, never on the input.
    let outputs = &md.model_structure.outputs.as_ref().unwrap().unknowns;
    let y = outputs.iter().find(|u| u.index == position("y")).unwrap();
    assert_eq!(y.dependencies, Some(position("y").to_string()));
    let initial = &md
        .model_structure
        .initial_unknowns
        .as_ref()
        .unwrap()
        .unknowns;
    assert!(initial.iter().any(|u| u.index == position("der(y)")));
}

#[test]
fn directional_derivatives_are_the_lag_s_closed_form_in_both_interfaces() {
    // der(y) = (k u - y)/tau: d der(y) = (k du - dy)/tau; y is the state.
    let (k, tau) = (2.0, 0.1);
    let mut cs = Instance::<Lag>::new(guid(), Logger::silent(), None);
    let mut me = Instance::<Lag>::new_model_exchange(guid(), Logger::silent(), None);
    for i in [&mut cs, &mut me] {
        assert_eq!(i.setup_experiment(None, 0.0, None), OK);
        assert_eq!(i.enter_initialization_mode(), OK);
        assert_eq!(i.set_real(&[vr("k"), vr("u")], &[k, 0.7]), OK);
        assert_eq!(i.exit_initialization_mode(), OK);
    }
    assert_eq!(cs.do_step(0.0, 0.05), OK);
    for i in [&mut cs, &mut me] {
        for (dy, du) in [(1.0, 0.0), (0.0, 1.0), (0.3, -2.5)] {
            let mut out = [0.0; 2];
            assert_eq!(
                i.get_directional_derivative(
                    &[DER_Y, vr("y")],
                    &[vr("y"), vr("u")],
                    &[dy, du],
                    &mut out
                ),
                OK
            );
            let exact = (k * du - dy) / tau;
            // The state part is the analytic Jacobian; the input part a
            // central difference of a linear law, exact to rounding.
            assert!(
                (out[0] - exact).abs() <= 1e-9 * exact.abs().max(1.0),
                "{out:?} vs {exact}"
            );
            assert_eq!(out[1], dy, "y is the state itself");
        }
    }
    // Knowns must be states or Real inputs, unknowns derivatives or Real outputs.
    let mut out = [0.0];
    assert_eq!(
        me.get_directional_derivative(&[DER_Y], &[vr("k")], &[1.0], &mut out),
        Error
    );
    assert_eq!(
        me.get_directional_derivative(&[vr("u")], &[vr("y")], &[1.0], &mut out),
        Error
    );
    assert_eq!(
        me.get_directional_derivative(&[DER_Y], &[vr("y")], &[f64::NAN], &mut out),
        Error
    );
    assert_eq!(
        me.get_directional_derivative(&[99], &[vr("y")], &[1.0], &mut out),
        Error
    );
}

const DER_Y: u32 = 10;
