//! Checks a model's declared `<ModelStructure>` dependencies against what
//! its code does: perturb one known at a time and report every unknown
//! that moved without listing that known. It can only find a missing
//! dependency (a listed one may be flat at the probed point), which is
//! the error that makes a host's result wrong; an extra one only costs it
//! a needless iteration.

use fmi2::c_api::fmi2Status::OK;
use fmi2::model_description as md;

use crate::description::describe;
use crate::instance::{Instance, Interface};
use crate::logger::Logger;
use crate::model::Model;
use crate::seeded::uniform;
use crate::variables::Kind;

/// A known or unknown of the description, by value reference.
#[derive(Debug, Clone, Copy)]
struct Var {
    vr: u32,
    kind: Kind,
}

/// The description's variables and, per `<Unknown>` of `list`, the value
/// reference and the listed dependencies (`None`: all).
fn unknowns_of(
    d: &md::ModelDescription,
    list: Option<&md::UnknownList>,
) -> Vec<(Var, Option<Vec<u32>>)> {
    let vars = &d.model_variables.variables;
    let var = |index: u32| {
        let sv = &vars[index as usize - 1];
        let kind = if sv.integer.is_some() || sv.enumeration.is_some() {
            Kind::Integer
        } else if sv.boolean.is_some() {
            Kind::Boolean
        } else {
            Kind::Real
        };
        Var {
            vr: sv.value_reference,
            kind,
        }
    };
    list.map_or(&[][..], |l| &l.unknowns[..])
        .iter()
        .map(|u| {
            let deps = u.dependencies.as_ref().map(|d| {
                d.split_whitespace()
                    .map(|i| var(i.parse().expect("an index")).vr)
                    .collect()
            });
            (var(u.index), deps)
        })
        .collect()
}

/// The value of `v` as f64 (integers and booleans exactly).
fn read<M: Model>(i: &mut Instance<M>, v: Var) -> f64 {
    match v.kind {
        Kind::Real => {
            let mut x = [0.0];
            assert_eq!(i.get_real(&[v.vr], &mut x), OK, "read {}", v.vr);
            x[0]
        }
        Kind::Integer => {
            let mut x = [0];
            assert_eq!(i.get_integer(&[v.vr], &mut x), OK, "read {}", v.vr);
            f64::from(x[0])
        }
        Kind::Boolean => {
            let mut x = [false];
            assert_eq!(i.get_boolean(&[v.vr], &mut x), OK, "read {}", v.vr);
            f64::from(u8::from(x[0]))
        }
    }
}

/// Perturbations of a known, tried in turn until the model accepts one:
/// a relative change of a Real (an absolute one from zero, a hundredth
/// of its declared maximum), one step of an Integer, a flipped Boolean.
fn set_perturbed<M: Model>(i: &mut Instance<M>, v: Var, attempt: usize) -> bool {
    let spec = M::spec(v.vr).expect("a declared known");
    match v.kind {
        Kind::Real => {
            let mut x = [0.0];
            i.get_real(&[v.vr], &mut x);
            let step = if x[0] != 0.0 {
                x[0] * 1e-2
            } else {
                spec.max
                    .filter(|m| m.is_finite())
                    .map_or(1e-3, |m| m * 1e-2)
            };
            let new = [x[0] + step, x[0] - step][attempt.min(1)];
            i.set_real(&[v.vr], &[new]) == OK
        }
        Kind::Integer => {
            let mut x = [0];
            i.get_integer(&[v.vr], &mut x);
            let new = [x[0] + 1, x[0] - 1][attempt.min(1)];
            i.set_integer(&[v.vr], &[new]) == OK
        }
        Kind::Boolean => {
            let mut x = [false];
            i.get_boolean(&[v.vr], &mut x);
            i.set_boolean(&[v.vr], &[!x[0]]) == OK
        }
    }
}

/// What the probes found: dependencies the code has and the description
/// does not list, and knowns no perturbation of which the model accepted.
#[derive(Debug, Default)]
pub struct Findings {
    pub unlisted: Vec<String>,
    pub not_probed: Vec<String>,
    /// Every (unknown, known) pair seen to move, listed or not: how
    /// tight the lists are where the probe reaches.
    pub moved: Vec<(u32, u32)>,
}

impl Findings {
    fn saw(&mut self, unknown: u32, known: u32) {
        if !self.moved.contains(&(unknown, known)) {
            self.moved.push((unknown, known));
        }
    }
}

/// The name of `vr` in `d` (the export layer's added variables too).
fn name(d: &md::ModelDescription, vr: u32) -> &str {
    d.model_variables
        .variables
        .iter()
        .find(|v| v.value_reference == vr)
        .map_or("?", |v| v.name.as_str())
}

/// Initial unknowns at the end of initialization mode, each known of
/// initialization (inputs, parameters with initial exact) perturbed in
/// turn before it ends.
pub fn initial_unknowns<M: Model>() -> Findings {
    let d = describe::<M>().expect("a description");
    let guid: &'static str = Box::leak(d.guid.clone().into_boxed_str());
    let unknowns = unknowns_of(
        &d.description,
        d.description.model_structure.initial_unknowns.as_ref(),
    );
    let knowns: Vec<Var> = M::VARIABLES
        .iter()
        .filter(|v| v.causality == md::Causality::Input || v.causality == md::Causality::Parameter)
        .filter(|v| matches!(v.initial, None | Some(md::Initial::Exact)))
        .map(|v| Var {
            vr: v.value_reference,
            kind: v.kind,
        })
        .collect();
    let interface = if Instance::<M>::offers_model_exchange() {
        Interface::ModelExchange
    } else {
        Interface::CoSimulation
    };
    let start = || {
        let mut i = match interface {
            Interface::ModelExchange => {
                Instance::<M>::new_model_exchange(guid, Logger::silent(), None)
            }
            Interface::CoSimulation => Instance::<M>::new(guid, Logger::silent(), None),
        };
        assert_eq!(i.setup_experiment(Some(1e-8), 0.0, None), OK);
        assert_eq!(i.enter_initialization_mode(), OK);
        i
    };
    let values =
        |i: &mut Instance<M>| -> Vec<f64> { unknowns.iter().map(|(u, _)| read(i, *u)).collect() };
    let mut reference = start();
    assert_eq!(reference.exit_initialization_mode(), OK);
    let base = values(&mut reference);
    let mut findings = Findings::default();
    for known in knowns {
        let probed = (0..2).find_map(|attempt| {
            let mut i = start();
            (set_perturbed(&mut i, known, attempt) && i.exit_initialization_mode() == OK)
                .then(|| values(&mut i))
        });
        let Some(moved) = probed else {
            findings
                .not_probed
                .push(name(&d.description, known.vr).to_string());
            continue;
        };
        for (((u, deps), a), b) in unknowns.iter().zip(&base).zip(&moved) {
            let listed = deps.as_ref().is_none_or(|d| d.contains(&known.vr));
            if a != b {
                findings.saw(u.vr, known.vr);
            }
            if a != b && !listed {
                findings.unlisted.push(format!(
                    "initial {} depends on {} ({a} -> {b})",
                    name(&d.description, u.vr),
                    name(&d.description, known.vr)
                ));
            }
        }
    }
    findings
}

/// Set `v` to `x` (an Integer or Boolean from its f64 reading).
fn write<M: Model>(i: &mut Instance<M>, v: Var, x: f64) {
    let status = match v.kind {
        Kind::Real => i.set_real(&[v.vr], &[x]),
        Kind::Integer => i.set_integer(&[v.vr], &[x as i32]),
        Kind::Boolean => i.set_boolean(&[v.vr], &[x != 0.0]),
    };
    assert_eq!(status, OK, "write {}", v.vr);
}

/// Outputs in co-simulation, at each of `steps` communication points of
/// size `h` after initialization with `inputs` (value reference, value):
/// each input is set again to the value it holds (the base: a model may
/// answer a set, as a sampled one does at a sample instant) and then
/// perturbed, and an output that moved between the two readings without
/// listing that input is reported. The input gets its value back before
/// the next one and the step.
pub fn outputs<M: Model>(inputs: &[(u32, f64)], steps: usize, h: f64) -> Findings {
    let d = describe::<M>().expect("a description");
    let guid: &'static str = Box::leak(d.guid.clone().into_boxed_str());
    let unknowns = unknowns_of(
        &d.description,
        d.description.model_structure.outputs.as_ref(),
    );
    let knowns: Vec<Var> = M::VARIABLES
        .iter()
        .filter(|v| v.causality == md::Causality::Input)
        .map(|v| Var {
            vr: v.value_reference,
            kind: v.kind,
        })
        .collect();
    let mut i = Instance::<M>::new(guid, Logger::silent(), None);
    assert_eq!(i.setup_experiment(Some(1e-8), 0.0, None), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    for (vr, x) in inputs {
        assert_eq!(i.set_real(&[*vr], &[*x]), OK, "input {vr}");
    }
    assert_eq!(i.exit_initialization_mode(), OK);
    let values =
        |i: &mut Instance<M>| -> Vec<f64> { unknowns.iter().map(|(u, _)| read(i, *u)).collect() };
    let mut findings = Findings::default();
    let mut t = 0.0;
    for _ in 0..steps {
        for &known in &knowns {
            let held = read(&mut i, known);
            write(&mut i, known, held);
            let base = values(&mut i);
            if !(0..2).any(|attempt| set_perturbed(&mut i, known, attempt)) {
                let n = name(&d.description, known.vr).to_string();
                if !findings.not_probed.contains(&n) {
                    findings.not_probed.push(n);
                }
                continue;
            }
            let moved = values(&mut i);
            write(&mut i, known, held);
            for (((u, deps), a), b) in unknowns.iter().zip(&base).zip(&moved) {
                if a == b {
                    continue;
                }
                findings.saw(u.vr, known.vr);
                if !deps.as_ref().is_none_or(|d| d.contains(&known.vr)) {
                    let line = format!(
                        "output {} depends on {} ({a} -> {b})",
                        name(&d.description, u.vr),
                        name(&d.description, known.vr)
                    );
                    findings.unlisted.push(line);
                }
            }
        }
        assert_eq!(i.do_step(t, h), OK, "step from t = {t}");
        t += h;
    }
    findings
}

/// State derivatives in continuous-time mode after initialization with
/// `inputs` (value reference, value), at `points` seeded random states
/// around the initial ones (`spread` of each state's nominal): each state
/// and Real input perturbed by 1e-4 of its scale in turn.
pub fn derivatives<M: Model>(inputs: &[(u32, f64)], points: usize, spread: f64) -> Findings {
    let d = describe::<M>().expect("a description");
    let guid: &'static str = Box::leak(d.guid.clone().into_boxed_str());
    let unknowns = unknowns_of(
        &d.description,
        d.description.model_structure.derivatives.as_ref(),
    );
    let n = unknowns.len();
    let mut i = Instance::<M>::new_model_exchange(guid, Logger::silent(), None);
    assert_eq!(i.setup_experiment(Some(1e-8), 0.0, None), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    for (vr, x) in inputs {
        assert_eq!(
            i.set_real(&[*vr], &[*x]),
            OK,
            "input {}",
            name(&d.description, *vr)
        );
    }
    assert_eq!(i.exit_initialization_mode(), OK);
    i.new_discrete_states().expect("event iteration");
    assert_eq!(i.enter_continuous_time_mode(), OK);
    let (mut x0, mut nominal) = (vec![0.0; n], vec![0.0; n]);
    assert_eq!(i.get_continuous_states(&mut x0), OK);
    assert_eq!(i.get_nominals_of_continuous_states(&mut nominal), OK);
    let states: Vec<u32> = M::CONTINUOUS_STATES.iter().map(|s| s.state).collect();
    let real_inputs: Vec<u32> = M::VARIABLES
        .iter()
        .filter(|v| v.causality == md::Causality::Input && v.kind == Kind::Real)
        .filter(|v| v.variability == md::Variability::Continuous)
        .map(|v| v.value_reference)
        .collect();
    let der = |i: &mut Instance<M>, x: &[f64]| {
        assert_eq!(i.set_continuous_states(x), OK);
        let mut dx = vec![0.0; n];
        assert_eq!(i.get_derivatives(&mut dx), OK);
        dx
    };
    let mut findings = Findings::default();
    let mut seed = 11;
    let report = |u: u32, known: u32, findings: &mut Findings| {
        let line = format!(
            "{} depends on {}",
            name(&d.description, u),
            name(&d.description, known)
        );
        if !findings.unlisted.contains(&line) {
            findings.unlisted.push(line);
        }
    };
    for _ in 0..points {
        let x: Vec<f64> = x0
            .iter()
            .zip(&nominal)
            .map(|(x, s)| x + spread * s * (2.0 * uniform(&mut seed) - 1.0))
            .collect();
        let base = der(&mut i, &x);
        for j in 0..n {
            let mut xp = x.clone();
            xp[j] += 1e-4 * nominal[j];
            let moved = der(&mut i, &xp);
            for (k, (u, deps)) in unknowns.iter().enumerate() {
                let listed = deps.as_ref().is_none_or(|d| d.contains(&states[j]));
                if base[k] != moved[k] {
                    findings.saw(u.vr, states[j]);
                }
                if base[k] != moved[k] && !listed {
                    report(u.vr, states[j], &mut findings);
                }
            }
        }
        for &input in &real_inputs {
            let mut u0 = [0.0];
            assert_eq!(i.get_real(&[input], &mut u0), OK);
            let step = if u0[0] != 0.0 { 1e-4 * u0[0] } else { 1e-6 };
            assert_eq!(i.set_real(&[input], &[u0[0] + step]), OK);
            let moved = der(&mut i, &x);
            assert_eq!(i.set_real(&[input], &u0), OK);
            for (k, (u, deps)) in unknowns.iter().enumerate() {
                let listed = deps.as_ref().is_none_or(|d| d.contains(&input));
                if base[k] != moved[k] {
                    findings.saw(u.vr, input);
                }
                if base[k] != moved[k] && !listed {
                    report(u.vr, input, &mut findings);
                }
            }
        }
    }
    findings
}

/// Panic unless every initial unknown of `M` has its own dependency list
/// (none means "all knowns", an algebraic loop to a host).
pub fn assert_initial_unknowns_list_dependencies<M: Model>() {
    let d = describe::<M>()
        .expect("the model describes itself")
        .description;
    let list = d
        .model_structure
        .initial_unknowns
        .expect("initial unknowns");
    for u in &list.unknowns {
        assert!(
            u.dependencies.is_some(),
            "unknown {} depends on all",
            u.index
        );
    }
}

/// Panic if [`initial_unknowns`] saw an unknown move with a known it does
/// not list.
pub fn assert_initial_unknowns_move_only_with_their_list<M: Model>() {
    let found = initial_unknowns::<M>();
    println!(
        "not probed (no perturbation accepted): {:?}",
        found.not_probed
    );
    println!("dependencies seen to act: {}", found.moved.len());
    assert!(found.unlisted.is_empty(), "{:#?}", found.unlisted);
}

/// Panic if [`derivatives`] (same arguments) saw a derivative move with a
/// state or input it does not list.
pub fn assert_derivatives_move_only_with_their_list<M: Model>(
    inputs: &[(u32, f64)],
    points: usize,
    spread: f64,
) {
    let found = derivatives::<M>(inputs, points, spread);
    println!("dependencies seen to act: {}", found.moved.len());
    assert!(found.unlisted.is_empty(), "{:#?}", found.unlisted);
}
