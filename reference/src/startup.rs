//! The start-up: the five FMU structs of the paper system at their start
//! values plus the bindings of `systems/positioning.ssd`, initialized the
//! way the master initializes the FMUs (outputs propagated through the
//! connections until nothing changes), but by calling each model's own
//! `Model::initialize` directly, without FMI.
//!
//! The monolithic plant ([`crate::plant::Plant`]) and the controller are
//! then built from these initialized structs, so their initial states are
//! by construction those of each FMU's `initialize`.

use controller::Controller;
use cylinder::Cylinder;
use fmu_export::{Kind, Model, ModelVariables, StepContext};
use piezo::Piezo;
use valve::Valve;

use crate::Error;

/// The instances of the paper system, named as in `positioning.ssd`.
#[derive(Debug, Clone)]
pub struct Fmus {
    /// Controller BEC.
    pub bec: Controller,
    /// 5/3 valve DPa (configuration 0).
    pub dpa: Valve,
    /// 3/2 brake valve DPf (configuration 1).
    pub dpf: Valve,
    /// Cylinder MPL with brake DF.
    pub mpl: Cylinder,
    /// Piezo compensator SEP.
    pub sep: Piezo,
}

/// Set `name` of a model from a text value, by its variable table (the
/// same names and types as `--set instance.variable=value` of the master).
fn set_by_name<M: ModelVariables>(
    m: &mut M,
    instance: &str,
    name: &str,
    value: &str,
) -> Result<(), Error> {
    let spec = M::spec_by_name(name)
        .ok_or_else(|| Error::new(format!("{instance}.{name}: no such variable")))?;
    let bad = || {
        Error::new(format!(
            "{instance}.{name} = {value}: not a {}",
            spec.kind.name()
        ))
    };
    let ok = match spec.kind {
        Kind::Real => m.set_real(
            spec.value_reference,
            value.trim().parse().map_err(|_| bad())?,
        ),
        Kind::Integer => m.set_integer(
            spec.value_reference,
            value.trim().parse().map_err(|_| bad())?,
        ),
        Kind::Boolean => m.set_boolean(
            spec.value_reference,
            match value.trim() {
                "true" | "1" => true,
                "false" | "0" => false,
                _ => return Err(bad()),
            },
        ),
    };
    if ok {
        Ok(())
    } else {
        Err(Error::new(format!("{instance}.{name}: cannot be set")))
    }
}

impl Fmus {
    /// Start values of every FMU, plus the parameter bindings of
    /// `systems/positioning.ssd`, read from the very description the master
    /// embeds (so a binding added there reaches the reference too).
    pub fn paper() -> Result<Self, Error> {
        let mut fmus = Self {
            bec: Controller::start(),
            dpa: Valve::start(),
            dpf: Valve::start(),
            mpl: Cylinder::start(),
            sep: Piezo::start(),
        };
        let system = pneutronic::SystemDescription::positioning(std::path::Path::new("."))
            .map_err(|e| Error::new(format!("the embedded positioning.ssd: {e}")))?;
        let mut bindings: Vec<(String, String)> = Vec::new();
        for c in &system.components {
            for p in &c.parameters {
                bindings.push((format!("{}.{}", c.name, p.name), p.value.to_string()));
            }
        }
        for p in &system.parameters {
            bindings.push((p.name.clone(), p.value.to_string()));
        }
        fmus.apply(&bindings)?;
        Ok(fmus)
    }

    /// Apply `instance.variable = value` settings (before initialization,
    /// as the master's `--set`).
    pub fn apply(&mut self, sets: &[(String, String)]) -> Result<(), Error> {
        for (target, value) in sets {
            let (instance, name) = target
                .split_once('.')
                .ok_or_else(|| Error::new(format!("{target}: expected instance.variable")))?;
            match instance {
                "bec" => set_by_name(&mut self.bec, instance, name, value)?,
                "dpa" => set_by_name(&mut self.dpa, instance, name, value)?,
                "dpf" => set_by_name(&mut self.dpf, instance, name, value)?,
                "mpl" => set_by_name(&mut self.mpl, instance, name, value)?,
                "sep" => set_by_name(&mut self.sep, instance, name, value)?,
                _ => {
                    return Err(Error::new(format!(
                        "{target}: no instance '{instance}' (bec, dpa, dpf, mpl, sep)"
                    )))
                }
            }
        }
        Ok(())
    }

    /// The connected outputs, in the order of the connections of
    /// `positioning.ssd`: what must stop changing for the start-up to be
    /// consistent.
    fn connected_outputs(&self) -> [f64; 12] {
        let (b, a, f, m, s) = (&self.bec, &self.dpa, &self.dpf, &self.mpl, &self.sep);
        [
            b.u1,
            b.u2,
            b.u3,
            b.u_a,
            a.section_supply_1,
            a.section_1_exhaust,
            a.section_supply_2,
            a.section_2_exhaust,
            f.opening,
            m.y,
            m.a,
            s.y_load,
        ]
    }

    /// Validate every model, then initialize them in the Gauss-Seidel order
    /// of the master (bec, dpa, dpf, mpl, sep), each from the outputs of
    /// the others, until the connected outputs no longer change (one pass
    /// settles this acyclic start-up; the loop only proves it).
    pub fn initialize(&mut self, cx: &StepContext, t0: f64) -> Result<(), Error> {
        let check = |who: &str, r: Result<(), fmu_export::ModelError>| {
            r.map_err(|e| Error::new(format!("{who}: {e}")))
        };
        check("bec", self.bec.validate())?;
        check("dpa", self.dpa.validate())?;
        check("dpf", self.dpf.validate())?;
        check("mpl", self.mpl.validate())?;
        check("sep", self.sep.validate())?;
        let mut before = None;
        for _ in 0..8 {
            check("bec", self.bec.initialize(cx, t0))?;
            (self.dpa.u1, self.dpa.u2) = (self.bec.u1, self.bec.u2);
            check("dpa", self.dpa.initialize(cx, t0))?;
            self.dpf.u1 = self.bec.u3;
            check("dpf", self.dpf.initialize(cx, t0))?;
            self.mpl.section_supply_1 = self.dpa.section_supply_1;
            self.mpl.section_1_exhaust = self.dpa.section_1_exhaust;
            self.mpl.section_supply_2 = self.dpa.section_supply_2;
            self.mpl.section_2_exhaust = self.dpa.section_2_exhaust;
            self.mpl.brake_opening = self.dpf.opening;
            check("mpl", self.mpl.initialize(cx, t0))?;
            (self.sep.u, self.sep.y_base, self.sep.a_base) = (self.bec.u_a, self.mpl.y, self.mpl.a);
            check("sep", self.sep.initialize(cx, t0))?;
            self.bec.y = self.sep.y_load;
            let now = self.connected_outputs().map(f64::to_bits);
            if before == Some(now) {
                return Ok(());
            }
            before = Some(now);
        }
        Err(Error::new(
            "start-up: the connected outputs still change after 8 passes",
        ))
    }
}
