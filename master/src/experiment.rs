//! The experiment of a run: start, stop, step, output interval, algorithm
//! and each instance's tolerance, from the run options, then the system's
//! default experiment, then the FMUs' DefaultExperiment.

use std::collections::BTreeMap;

use crate::algorithm::Builtin;
use crate::execution::close_to_integer;
use crate::run::RunOptions;
use crate::system::SystemDescription;
use crate::wiring::Wiring;
use crate::Error;

#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    pub start: f64,
    pub stop: f64,
    pub step: f64,
    /// A result row every this many steps.
    pub output_every: u64,
    pub algorithm: Builtin,
    /// Given to each instance's fmi2SetupExperiment, in declaration order.
    pub tolerances: Vec<Option<f64>>,
}

/// The relative tolerance of each instance: the user's for that instance,
/// else the user's for all, else the instance's own default (the
/// system's `tolerance` annotation for its component, else the FMU's
/// DefaultExperiment; `None`: neither has one, and none is passed). The FMUs' defaults are never
/// mixed: each FMU runs at the tolerance it would run at alone.
pub fn tolerances<'a>(
    instances: impl IntoIterator<Item = (&'a str, Option<f64>)>,
    global: Option<f64>,
    per_instance: &BTreeMap<String, f64>,
) -> Result<Vec<Option<f64>>, Error> {
    let check = |what: String, tol: f64| {
        if tol.is_finite() && tol > 0.0 {
            Ok(())
        } else {
            Err(Error::system(format!(
                "{what} = {tol}: must be a positive number"
            )))
        }
    };
    if let Some(tol) = global {
        check("tolerance".into(), tol)?;
    }
    let instances: Vec<(&str, Option<f64>)> = instances.into_iter().collect();
    for (name, &tol) in per_instance {
        if !instances.iter().any(|(n, _)| n == name) {
            let known: Vec<&str> = instances.iter().map(|(n, _)| *n).collect();
            return Err(Error::system(format!(
                "tolerance of instance {name}: no instance called '{name}' (instances: {})",
                known.join(", ")
            )));
        }
        check(format!("tolerance of instance {name}"), tol)?;
    }
    Ok(instances
        .iter()
        .map(|(name, own)| per_instance.get(*name).copied().or(global).or(*own))
        .collect())
}

/// The most communication steps a run may take (a billion: hours of
/// wall time for the fastest systems).
pub const MAX_STEPS: f64 = 1e9;

impl Experiment {
    pub fn resolve(
        system: &SystemDescription,
        wiring: &Wiring,
        options: &RunOptions,
    ) -> Result<Self, Error> {
        let e = &system.experiment;
        let fmu_default = |f: fn(&fmi2::model_description::DefaultExperiment) -> Option<f64>| {
            wiring
                .nodes
                .iter()
                .filter_map(|n| n.fmu.description.default_experiment.as_ref().and_then(f))
                .reduce(f64::min)
        };
        let start = options.start_time.or(e.start_time).unwrap_or(0.0);
        let stop = options
            .stop_time
            .or(e.stop_time)
            .or_else(|| fmu_default(|d| d.stop_time))
            .unwrap_or(start + 1.0);
        let step = options
            .step_size
            .or(e.step_size)
            .or_else(|| fmu_default(|d| d.step_size))
            .unwrap_or(1e-3);
        let tolerances = tolerances(
            wiring.nodes.iter().zip(&system.components).map(|(n, c)| {
                // The system's choice for this component, else the FMU's.
                let own = c.tolerance.or_else(|| {
                    n.fmu
                        .description
                        .default_experiment
                        .as_ref()
                        .and_then(|d| d.tolerance)
                });
                (n.name.as_str(), own)
            }),
            options.tolerance,
            &options.instance_tolerances,
        )?;
        let algorithm = match options.algorithm {
            Some(a) => a,
            None => match &e.algorithm {
                Some(a) => Builtin::parse(a).ok_or_else(|| {
                    Error::system(format!(
                        "system {}: unknown algorithm '{a}' (one of {})",
                        system.name,
                        Builtin::ALL.map(Builtin::name).join(", ")
                    ))
                })?,
                None => Builtin::GaussSeidel,
            },
        };
        if !(step > 0.0 && step.is_finite()) {
            return Err(Error::system(format!("step size {step}: must be > 0")));
        }
        let real = fmi2::model_description::format_real;
        // A run of more steps than any machine finishes is a typing error
        // (`--stop-time 1e300`), not a wish to wait forever.
        let steps = (stop - start) / step;
        if steps > MAX_STEPS {
            return Err(Error::system(format!(
                "from t = {} to {} at a step of {} s is {} communication steps, more than the \
                 {} a run may take: check --stop-time and --step",
                real(start),
                real(stop),
                real(step),
                real(steps.round()),
                real(MAX_STEPS)
            )));
        }
        let interval = options
            .output_interval
            .or(e.output_interval)
            .unwrap_or(step);
        let output_every = close_to_integer(interval / step)
            .filter(|&k| k >= 1)
            .ok_or_else(|| {
                Error::system(format!(
                    "output interval {interval} is not a whole multiple of the step {step}"
                ))
            })?;
        Ok(Self {
            start,
            stop,
            step,
            output_every,
            algorithm,
            tolerances,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn instances() -> [(&'static str, Option<f64>); 3] {
        [("lag", Some(1e-8)), ("gain", None), ("piezo", Some(1e-6))]
    }

    #[test]
    fn each_instance_keeps_its_own_default() {
        let t = tolerances(instances(), None, &BTreeMap::new()).unwrap();
        assert_eq!(t, [Some(1e-8), None, Some(1e-6)]);
    }

    #[test]
    fn the_user_overrides_globally_then_per_instance() {
        let per: BTreeMap<String, f64> = [("piezo".to_string(), 1e-4)].into();
        let t = tolerances(instances(), Some(1e-5), &per).unwrap();
        assert_eq!(t, [Some(1e-5), Some(1e-5), Some(1e-4)]);
        let t = tolerances(instances(), None, &per).unwrap();
        assert_eq!(t, [Some(1e-8), None, Some(1e-4)]);
    }

    #[test]
    fn unknown_instances_and_bad_values_are_named() {
        let per: BTreeMap<String, f64> = [("valve".to_string(), 1e-4)].into();
        let e = tolerances(instances(), None, &per).unwrap_err().to_string();
        assert!(
            e.contains("no instance called 'valve' (instances: lag, gain, piezo)"),
            "{e}"
        );
        let per: BTreeMap<String, f64> = [("gain".to_string(), -1.0)].into();
        let e = tolerances(instances(), None, &per).unwrap_err().to_string();
        assert_eq!(
            e,
            "tolerance of instance gain = -1: must be a positive number"
        );
        let e = tolerances(instances(), Some(f64::NAN), &BTreeMap::new())
            .unwrap_err()
            .to_string();
        assert_eq!(e, "tolerance = NaN: must be a positive number");
    }
}
