//! The paper's experiment on top of the generic master: scenarios, the
//! positioning result, the figures and the report of `pneutronic run`.
//!
//! A system opts in with an `org.pneutronic.paper` annotation naming the
//! instance of each role ([`roles`]); every other system runs exactly as
//! the master runs it. The load position is whatever the wiring connects
//! to the controller's `y`; the slide is the cylinder's `y`.
//!
//! One file per job:
//! - [`roles`]: the annotation;
//! - [`scenario`]: the two scenarios, the embedded `systems/paper-*.ssv`;
//! - [`positioning`]: trials, gross and final errors from the signals
//!   (also the monolithic reference's, `pneutronic-reference`);
//! - [`standalone`]: one FMU alone through the import layer (the piezo
//!   triangle of Fig. 18, the valve step of Fig. 11);
//! - [`figures`]: the PNG figures (plotters);
//! - [`report`]: `report.md`, the paper's numbers beside ours;
//! - [`run`]: a run as `pneutronic run` does it, for every front end.

pub mod figures;
pub mod positioning;
pub mod report;
pub mod roles;
pub mod run;
pub mod scenario;
pub mod standalone;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use fmi2::model_description::Causality;

use pneutronic::import::{kind_of, Fmu};
use pneutronic::wiring::{Typed, VarRef, Wiring};
use pneutronic::{Error, Outcome, Simulation, SystemDescription, Trace};

pub use positioning::{End, Positioning};
pub use roles::Roles;
pub use scenario::Scenario;

/// Variables the controller's FMU must have for the paper layer (name,
/// causality).
pub const CONTROLLER_VARIABLES: [(&str, Causality); 11] = [
    ("y", Causality::Input),
    ("u1", Causality::Output),
    ("u_a", Causality::Output),
    ("phase", Causality::Output),
    ("trial", Causality::Output),
    ("y_f", Causality::Output),
    ("epsilon", Causality::Output),
    ("y_q", Causality::Output),
    ("y_p", Causality::Parameter),
    ("eps_p", Causality::Parameter),
    ("eps_piezo", Causality::Parameter),
];

/// One instance that can be run on its own: its FMU and the values the
/// system sets on it.
#[derive(Debug, Clone)]
pub struct Unit {
    pub name: String,
    pub fmu: Arc<Fmu>,
    /// (value reference, value), in application order.
    pub settings: Vec<(u32, Typed)>,
    /// The input the controller drives (`u1` of the valve, `u` of the piezo).
    pub driven_input: String,
}

/// A parameter as the run used it, for the report.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// `instance.variable`.
    pub name: String,
    pub value: Typed,
    pub unit: Option<String>,
    /// "systems/paper-experiment.ssv", "--set", "FMU start value", ...
    pub origin: String,
    pub description: Option<String>,
}

/// The paper's roles found in a system.
#[derive(Debug, Clone)]
pub struct PaperSystem {
    pub controller: String,
    /// `instance.variable` of the load position (feeds the controller's y).
    pub load: String,
    /// `instance.variable` of the slide position, if found.
    pub slide: Option<String>,
    pub valve: Option<Unit>,
    pub piezo: Option<Unit>,
    pub y_p: f64,
    pub y_r: Option<f64>,
    pub eps_p: f64,
    pub eps_piezo: f64,
    /// The largest correction the controller hands to the piezo [m].
    pub piezo_range: Option<f64>,
    /// The gross error a trial must land within to go to the piezo while
    /// trials remain [m], if the controller has one.
    pub eps_gross: Option<f64>,
    pub resolution: Option<f64>,
    pub parameters: Vec<Param>,
}

/// The value `r` gets in this run: the last setting, else the start value.
fn effective(w: &Wiring, r: VarRef) -> Option<Typed> {
    if let Some(s) = w.settings.iter().rev().find(|s| s.var == r) {
        return Some(s.value.clone());
    }
    let v = w.var(r);
    if let Some(x) = v.real.as_ref().and_then(|t| t.start) {
        return Some(Typed::Real(x));
    }
    if let Some(x) = v.integer.as_ref().and_then(|t| t.start) {
        return Some(Typed::Integer(x));
    }
    if let Some(x) = v.boolean.as_ref().and_then(|t| t.start) {
        return Some(Typed::Boolean(x));
    }
    None
}

fn real(t: Option<Typed>) -> Option<f64> {
    match t? {
        Typed::Real(x) => Some(x),
        Typed::Integer(i) => Some(i as f64),
        _ => None,
    }
}

/// Parameters shown in the report besides the scenario's own, by role
/// (the instance is found, the variable named).
const REPORTED: [(Role, &str); 23] = [
    (Role::Controller, "y_p"),
    (Role::Controller, "y_r"),
    (Role::Controller, "y_f0"),
    (Role::Controller, "eps_p"),
    (Role::Controller, "eps_piezo"),
    (Role::Controller, "resolution"),
    (Role::Controller, "piezo_range"),
    (Role::Controller, "T_s"),
    (Role::Controller, "lambda0"),
    (Role::Controller, "secant"),
    (Role::Controller, "kp_piezo"),
    (Role::Controller, "ki_piezo"),
    (Role::Controller, "t_settle"),
    (Role::Slide, "friction_on"),
    (Role::Slide, "m_r"),
    (Role::Slide, "c_eta"),
    (Role::Slide, "F_coulomb"),
    (Role::Slide, "F_static"),
    (Role::Slide, "y_start"),
    (Role::Slide, "section_throttle_1"),
    (Role::Slide, "section_throttle_2"),
    (Role::Piezo, "hysteresis"),
    (Role::Piezo, "gain"),
];

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Controller,
    Slide,
    Piezo,
}

impl PaperSystem {
    /// The paper's parts in `sim`'s system, as its annotation names them
    /// (see [`roles`]); `None` for a system that does not opt in. `system`
    /// is the one `sim` was made of; `sets` only say where parameter
    /// values came from.
    pub fn from_system(
        sim: &Simulation,
        system: &SystemDescription,
        sets: &[(String, String)],
    ) -> Result<Option<Self>, Error> {
        let Some(roles) = Roles::of(system)? else {
            return Ok(None);
        };
        Self::with_roles(&sim.wiring, &roles, system, sets).map(Some)
    }

    fn with_roles(
        w: &Wiring,
        roles: &Roles,
        system: &SystemDescription,
        sets: &[(String, String)],
    ) -> Result<Self, Error> {
        let context = format!("system {}: the paper layer", system.name);
        let instance = |name: &str| {
            w.instance(name)
                .ok_or_else(|| Error::system(format!("{context}: no instance called '{name}'")))
        };
        let ci = instance(&roles.controller)?;
        for (n, c) in CONTROLLER_VARIABLES {
            if !w.nodes[ci]
                .fmu
                .variable(n)
                .is_some_and(|(_, v)| v.causality == c)
            {
                return Err(Error::system(format!(
                    "{context}: the controller {} has no {} '{n}'",
                    roles.controller,
                    format!("{c:?}").to_lowercase()
                )));
            }
        }
        let var_of = |i: usize, name: &str| {
            w.nodes[i]
                .fmu
                .variable(name)
                .map(|(index, _)| VarRef { instance: i, index })
        };
        let feeding = |to: VarRef| w.links.iter().find(|l| l.to == to).map(|l| l.from);
        let controller_y = var_of(ci, "y").expect("checked above");
        let load = feeding(controller_y).ok_or_else(|| {
            Error::system(format!(
                "{context}: {}.y (the load position) is not connected",
                roles.controller
            ))
        })?;
        let role = |name: &Option<String>| name.as_deref().map(instance).transpose();
        let (valve, cylinder, piezo) = (
            role(&roles.valve)?,
            role(&roles.cylinder)?,
            role(&roles.piezo)?,
        );
        let slide = match cylinder {
            Some(i) => Some(var_of(i, "y").ok_or_else(|| {
                Error::system(format!(
                    "{context}: the cylinder {} has no variable 'y'",
                    w.nodes[i].name
                ))
            })?),
            None => None,
        };
        // The unit of instance `i`, driven through the controller's `output`.
        let driven = |i: usize, output: &str| -> Result<Unit, Error> {
            let from = var_of(ci, output).expect("checked above");
            let l = w
                .links
                .iter()
                .find(|l| l.from == from && l.to.instance == i)
                .ok_or_else(|| {
                    Error::system(format!(
                        "{context}: {}.{output} drives no input of {}",
                        roles.controller, w.nodes[i].name
                    ))
                })?;
            Ok(Unit {
                name: w.nodes[i].name.clone(),
                fmu: w.nodes[i].fmu.clone(),
                settings: w
                    .settings
                    .iter()
                    .filter(|s| s.var.instance == i)
                    .map(|s| (w.var(s.var).value_reference, s.value.clone()))
                    .collect(),
                driven_input: w.var(l.to).name.clone(),
            })
        };
        let ctrl_real = |name: &str| var_of(ci, name).and_then(|r| real(effective(w, r)));

        let origin = |full: &str, r: VarRef| -> String {
            if sets.iter().any(|(n, _)| n == full) {
                return "--set".into();
            }
            // A component's own binding wins over the system's.
            let inst = &w.nodes[r.instance].name;
            if let Some(p) = system.component(inst).and_then(|c| {
                c.parameters
                    .iter()
                    .rev()
                    .find(|p| format!("{inst}.{}", p.name) == full)
            }) {
                return p.origin.clone();
            }
            if let Some(p) = system.parameters.iter().rev().find(|p| p.name == full) {
                return p.origin.clone();
            }
            "FMU start value".into()
        };
        let role_instance = |role: Role| match role {
            Role::Controller => Some(ci),
            Role::Slide => cylinder,
            Role::Piezo => piezo,
        };
        let mut names: Vec<String> = REPORTED
            .iter()
            .filter_map(|(role, var)| {
                role_instance(*role).map(|i| format!("{}.{var}", w.nodes[i].name))
            })
            .collect();
        // Every value the system binds, at system or component level (an
        // exported .ssp and a scenario bind at the components).
        let bound = system.parameters.iter().map(|p| p.name.clone()).chain(
            system.components.iter().flat_map(|c| {
                c.parameters
                    .iter()
                    .map(move |p| format!("{}.{}", c.name, p.name))
            }),
        );
        for name in bound {
            if !names.contains(&name) {
                names.push(name);
            }
        }
        let parameters = names
            .iter()
            .filter_map(|full| {
                let r = w.lookup(full, "report").ok()?;
                let v = w.var(r);
                if kind_of(v) == fmi2::model_description::VariableKind::String {
                    return None;
                }
                Some(Param {
                    name: full.clone(),
                    value: effective(w, r)?,
                    unit: v.real.as_ref().and_then(|t| t.unit.clone()),
                    origin: origin(full, r),
                    description: v.description.clone(),
                })
            })
            .collect();
        let needed = |name: &str| {
            ctrl_real(name).ok_or_else(|| {
                Error::system(format!(
                    "{context}: the controller's {name} has no value (neither set nor a start value)"
                ))
            })
        };
        Ok(Self {
            controller: w.nodes[ci].name.clone(),
            load: w.name(load),
            slide: slide.map(|s| w.name(s)),
            valve: valve.map(|i| driven(i, "u1")).transpose()?,
            piezo: piezo.map(|i| driven(i, "u_a")).transpose()?,
            y_p: needed("y_p")?,
            y_r: ctrl_real("y_r"),
            eps_p: needed("eps_p")?,
            eps_piezo: needed("eps_piezo")?,
            piezo_range: ctrl_real("piezo_range"),
            eps_gross: ctrl_real("eps_gross"),
            resolution: ctrl_real("resolution"),
            parameters,
        })
    }

    /// `controller.variable`.
    pub fn c(&self, var: &str) -> String {
        format!("{}.{var}", self.controller)
    }

    /// What must be traced for the positioning and the figures.
    pub fn trace_columns(&self) -> Vec<String> {
        let mut v: Vec<String> = [
            "phase", "trial", "y_f", "epsilon", "y_q", "u_a", "u1", "u2", "u3",
        ]
        .iter()
        .map(|n| self.c(n))
        .collect();
        v.push(self.load.clone());
        v.extend(self.slide.clone());
        v
    }

    /// The positioning result of a run's trace.
    pub fn positioning(&self, trace: &Trace) -> Result<Positioning, Error> {
        let col = |name: &str| {
            trace
                .column(name)
                .ok_or_else(|| Error::system(format!("positioning: {name} was not traced")))
        };
        let (phase, trial, y_f, epsilon, y_q) = (
            col(&self.c("phase"))?,
            col(&self.c("trial"))?,
            col(&self.c("y_f"))?,
            col(&self.c("epsilon"))?,
            col(&self.c("y_q"))?,
        );
        let y_load = col(&self.load)?;
        Ok(positioning::extract(
            &positioning::Signals {
                time: &trace.time,
                phase,
                trial,
                y_f,
                epsilon,
                y_q,
                y_load,
            },
            self.y_p,
        ))
    }
}

/// What the report says about the run besides its results.
#[derive(Debug, Clone, Default)]
pub struct RunInfo {
    /// The scenario applied, if any.
    pub scenario: Option<Scenario>,
    pub system: String,
}

/// The files written by [`finish`].
#[derive(Debug, Clone, Default)]
pub struct Written {
    pub figures: Vec<PathBuf>,
    pub report: Option<PathBuf>,
}

/// After a run of a system with the controller: the `positioning` object
/// (added to the outcome's summary and to `summary.json`), and, with an
/// output folder, the figures and `report.md`.
pub fn finish(
    paper: &PaperSystem,
    outcome: &mut Outcome,
    output_dir: Option<&Path>,
    info: &RunInfo,
) -> Result<(Positioning, Written), Error> {
    if outcome.trace.time.is_empty() {
        return Err(Error::system(
            "positioning: the run stopped before its first communication point",
        ));
    }
    let p = paper.positioning(&outcome.trace)?;
    let json = serde_json::to_value(&p).map_err(|e| Error::system(format!("positioning: {e}")))?;
    outcome.summary.extra.insert("positioning".into(), json);
    // A run the master finished cleanly but whose positioning did not end
    // in Done is not "ok": the status says how it ended instead.
    if outcome.summary.status == "ok" && p.end != End::Done {
        outcome.summary.status = p.end.text().into();
    }
    let mut written = Written::default();
    let Some(dir) = output_dir else {
        return Ok((p, written));
    };
    outcome.summary.write(&dir.join("summary.json"))?;
    written.figures = figures::draw_all(paper, &outcome.trace, &p, dir)?;
    let report = dir.join("report.md");
    report::write(&report, paper, outcome, &p, &written.figures, info)?;
    written.report = Some(report);
    Ok((p, written))
}
