//! What a spec must agree with before anything runs: every name it uses
//! exists in the system's FMUs, every varied one is a Real the master may
//! set, and every value any run would get lies within the variable's
//! declared min/max.

use pneutronic::{Error, Simulation};
use pneutronic_paper::PaperSystem;

use crate::run::run_options;
use crate::spec::{real_text, Spec};

impl Spec {
    /// Check the spec against the system's FMUs (loaded, not
    /// instantiated): the master checks the names, causalities and types
    /// of the first run's settings and of the traced figures; then every
    /// sample of every run is checked against its variable's range. The
    /// error names the parameter, the run, the value and the range.
    pub fn check(&self) -> Result<(), Error> {
        let first = self.sample(0);
        let options = run_options(self, &first);
        let sets = options.sets.clone();
        let mut sim = Simulation::new(&self.system, options)?;
        sim.trace(&self.figures.traced())
            .map_err(|e| Error::system(format!("sweep spec: figures: {e}")))?;
        if self.figures.positioning {
            PaperSystem::from_system(&sim, &self.system, &sets)?;
        }
        let mut ranges = Vec::with_capacity(self.parameters.len());
        for p in &self.parameters {
            let r = sim.wiring.lookup(&p.name, "varied parameter")?;
            let v = sim.wiring.var(r);
            let Some(real) = &v.real else {
                return Err(Error::system(format!(
                    "sweep spec: parameter {}: only Real variables can be varied",
                    p.name
                )));
            };
            ranges.push((
                real.min.unwrap_or(f64::NEG_INFINITY),
                real.max.unwrap_or(f64::INFINITY),
            ));
        }
        for index in 0..self.samples {
            for ((name, x), (min, max)) in self.sample(index).iter().zip(&ranges) {
                if !(x.is_finite() && *min <= *x && *x <= *max) {
                    return Err(Error::system(format!(
                        "sweep spec: parameter {name}: run {index} would set it to {}, outside \
                         its declared range [{}, {}]",
                        real_text(*x),
                        real_text(*min),
                        real_text(*max)
                    )));
                }
            }
        }
        Ok(())
    }
}
