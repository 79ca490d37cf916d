//! A seeded FMI 2.0 call-sequence fuzzer for packaged FMUs.
//!
//! Each FMU runs in a child process ([`child`]), so that a crash, an abort
//! or a hang of the FMU is seen by the parent ([`campaign`]) and reported
//! with the seed of the sequence in progress, which [`replay`] runs again
//! alone with every call printed. A sequence ([`driver`]) instantiates the
//! FMU, makes random calls from a table of every co-simulation function
//! with arguments that are valid, borderline or wrong ([`values`]), checks
//! each answer against the standard's state machine ([`mirror`]) and the
//! FMU's promises, and frees what it made.

pub mod campaign;
pub mod driver;
pub mod mirror;
pub mod rng;
pub mod values;

use std::io::Write;
use std::path::Path;

use pneutronic::Fmu;

use crate::driver::{Counts, Driver};
use crate::values::Variables;

/// What makes a run reproducible: the seed (of the run, or of the one
/// sequence replayed), the longest sequence, the variables left alone.
#[derive(Debug, Clone)]
pub struct Spec {
    pub seed: u64,
    pub max_calls: usize,
    pub spared: Vec<String>,
}

impl Spec {
    /// As command-line arguments: `SEED MAX_CALLS [SPARED,...]`.
    pub fn to_args(&self) -> Vec<String> {
        vec![
            self.seed.to_string(),
            self.max_calls.to_string(),
            self.spared.join(","),
        ]
    }

    pub fn from_args(args: &[String]) -> Result<Spec, String> {
        let number = |i: usize, what: &str| -> Result<u64, String> {
            let s = args.get(i).ok_or_else(|| format!("{what} is missing"))?;
            s.parse()
                .map_err(|_| format!("{what} = {s:?} is not a number"))
        };
        Ok(Spec {
            seed: number(0, "SEED")?,
            max_calls: number(1, "MAX_CALLS")? as usize,
            spared: args
                .get(2)
                .map(|s| {
                    s.split(',')
                        .filter(|n| !n.is_empty())
                        .map(String::from)
                        .collect()
                })
                .unwrap_or_default(),
        })
    }
}

/// Open an FMU for fuzzing: unpacked and loaded by the master's importer.
pub fn open(path: &Path, spared: &[String]) -> Result<(Fmu, Variables), String> {
    let fmu = Fmu::open(path).map_err(|e| e.to_string())?;
    let vars = Variables::new(&fmu.description.model_variables.variables, spared);
    Ok((fmu, vars))
}

/// Run sequences `0..sequences` of `base_seed` on the FMU at `path`,
/// writing the child protocol to `out`: `begin INDEX SEED` before each
/// sequence (flushed, so the parent knows which one a crash interrupted),
/// `violation INDEX SEED SEQUENCES CALLS ERRORS DISCARDS KIND MESSAGE` at
/// the first broken invariant, and
/// `done SEQUENCES CALLS ERRORS DISCARDS` at the end. Returns false after
/// a violation.
pub fn child(
    path: &Path,
    spec: &Spec,
    sequences: u64,
    out: &mut dyn Write,
) -> Result<bool, String> {
    let (fmu, vars) = open(path, &spec.spared)?;
    let (base_seed, max_calls) = (spec.seed, spec.max_calls);
    let mut total = Counts::default();
    for index in 0..sequences {
        let seed = rng::sequence_seed(base_seed, index);
        let _ = writeln!(out, "begin {index} {seed}");
        let _ = out.flush();
        let mut d = Driver::new(&fmu, &vars, seed, None);
        let result = d.run(max_calls);
        d.finish();
        total.calls += d.counts.calls;
        total.errors += d.counts.errors;
        total.discards += d.counts.discards;
        if let Err((kind, message)) = result {
            let _ = writeln!(
                out,
                "violation {index} {seed} {} {} {} {} {kind:?} {message}",
                index + 1,
                total.calls,
                total.errors,
                total.discards
            );
            let _ = out.flush();
            return Ok(false);
        }
    }
    let _ = writeln!(
        out,
        "done {sequences} {} {} {}",
        total.calls, total.errors, total.discards
    );
    let _ = out.flush();
    Ok(true)
}

/// One sequence again, every call and answer printed to `out` as it
/// happens (a crash leaves the last call it reached on the screen).
pub fn replay(path: &Path, spec: &Spec, out: &mut dyn Write) -> Result<(), String> {
    let (fmu, vars) = open(path, &spec.spared)?;
    let mut d = Driver::new(&fmu, &vars, spec.seed, Some(out));
    let result = d.run(spec.max_calls);
    d.finish();
    drop(d);
    match result {
        Ok(()) => Ok(()),
        Err((kind, message)) => Err(format!("{kind:?}: {message}")),
    }
}
