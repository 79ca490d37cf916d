//! The model crates behind the calls the master's initialization makes
//! to an FMU (set before initialization, get, validate, initialize), so
//! that the start-up can run any of the four models from the wiring.

use std::any::Any;

use controller::Controller;
use cylinder::Cylinder;
use fmu_export::{Kind, Model, ModelError, StepContext};
use piezo::Piezo;
use valve::Valve;

use pneutronic::wiring::Typed;

/// One model behind the few calls the master's initialization makes.
pub trait Part {
    /// Set before initialization, with the checks an FMU makes (FMI 2.0
    /// settable, finite, within min/max); the message names the variable.
    fn set(&mut self, vr: u32, value: &Typed) -> Result<(), String>;
    /// A Real, Integer or Boolean as the master pools it.
    fn get(&self, vr: u32) -> Option<Typed>;
    /// The name of value reference `vr` in the model's own table.
    fn name(&self, vr: u32) -> Option<&'static str>;
    fn validate(&self) -> Result<(), ModelError>;
    fn initialize(&mut self, cx: &StepContext, t0: f64) -> Result<(), ModelError>;
    fn into_any(self: Box<Self>) -> Box<dyn Any>;
}

impl<M: Model> Part for M {
    fn set(&mut self, vr: u32, value: &Typed) -> Result<(), String> {
        let spec = M::spec(vr).ok_or_else(|| format!("no value reference {vr}"))?;
        if !spec.settable_before_init() {
            return Err(format!(
                "'{}' is a {} and cannot be set",
                spec.name,
                spec.role()
            ));
        }
        let bounded = |x: f64| -> Result<f64, String> {
            if !x.is_finite() {
                return Err(format!("'{}' = {x}: the value must be finite", spec.name));
            }
            if let Some(min) = spec.min.filter(|m| x < *m) {
                return Err(format!("'{}' = {x} is below its min = {min}", spec.name));
            }
            if let Some(max) = spec.max.filter(|m| x > *m) {
                return Err(format!("'{}' = {x} is above its max = {max}", spec.name));
            }
            Ok(x)
        };
        let ok = match (spec.kind, value) {
            (Kind::Real, Typed::Real(x)) => self.set_real(vr, bounded(*x)?),
            (Kind::Integer, Typed::Integer(i)) => {
                bounded(*i as f64)?;
                self.set_integer(vr, *i)
            }
            (Kind::Boolean, Typed::Boolean(b)) => self.set_boolean(vr, *b),
            (kind, v) => return Err(format!("'{}' is a {}, not {v}", spec.name, kind.name())),
        };
        ok.then_some(())
            .ok_or_else(|| format!("'{}' cannot be set", spec.name))
    }

    fn get(&self, vr: u32) -> Option<Typed> {
        match M::spec(vr)?.kind {
            Kind::Real => self.get_real(vr).map(Typed::Real),
            Kind::Integer => self.get_integer(vr).map(Typed::Integer),
            Kind::Boolean => self.get_boolean(vr).map(Typed::Boolean),
        }
    }

    fn name(&self, vr: u32) -> Option<&'static str> {
        M::spec(vr).map(|s| s.name)
    }

    fn validate(&self) -> Result<(), ModelError> {
        Model::validate(self)
    }

    fn initialize(&mut self, cx: &StepContext, t0: f64) -> Result<(), ModelError> {
        Model::initialize(self, cx, t0)
    }

    fn into_any(self: Box<Self>) -> Box<dyn Any> {
        self
    }
}

/// The model crate of an FMU, by its model identifier, at start values.
pub fn part_of(model_identifier: &str) -> Option<Box<dyn Part>> {
    use fmu_export::ModelVariables as _;
    Some(match model_identifier {
        id if id == Controller::MODEL_IDENTIFIER => Box::new(Controller::start()),
        id if id == Valve::MODEL_IDENTIFIER => Box::new(Valve::start()),
        id if id == Cylinder::MODEL_IDENTIFIER => Box::new(Cylinder::start()),
        id if id == Piezo::MODEL_IDENTIFIER => Box::new(Piezo::start()),
        _ => return None,
    })
}
