//! The sweep specification: a TOML file read with serde. What it varies
//! (each parameter with its law), how many runs and from which seed, what
//! to collect from each run, and the run options.
//!
//! ```toml
//! samples = 200            # runs; default: the grid's cells
//! seed = 1
//! # system = "s.ssd"       # default: the embedded paper system
//! # scenario = "paper-experiment"
//! [run]
//! stop_time = 5.0
//! step = 1e-3
//! [[parameter]]
//! name = "mpl.m"
//! uniform = [1.0, 10.0]
//! [[parameter]]
//! name = "bec.y_r"
//! follows = { parameter = "bec.y_p", offset = -0.05 }
//! [figures]
//! final = ["mpl.y"]
//! ```
//!
//! Every unknown key is an error naming the key (serde's
//! `deny_unknown_fields`), so that a misspelt law never silently turns
//! into a constant.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::Deserialize;

use pneutronic::{Algorithm, Error, SystemDescription};
use pneutronic_paper::{Roles, Scenario};

/// How one parameter's value is chosen for each run (SI units).
#[derive(Debug, Clone, PartialEq)]
pub enum Law {
    /// One of these values per grid cell (a grid axis given by its points).
    Values(Vec<f64>),
    /// `points` evenly spaced values from `from` to `to`, both included (a
    /// grid axis).
    Grid { from: f64, to: f64, points: usize },
    /// Uniformly distributed in `[low, high)`, drawn per run.
    Uniform { low: f64, high: f64 },
    /// Normally distributed, drawn per run.
    Normal { mean: f64, sd: f64 },
    /// `offset + scale * x`, `x` the value of the earlier parameter at
    /// index `parameter` (a target that moves a retract position with it).
    Follows {
        parameter: usize,
        offset: f64,
        scale: f64,
    },
}

impl Law {
    /// The values of a grid axis, or `None` for a law drawn per run.
    pub fn axis(&self) -> Option<Vec<f64>> {
        match self {
            Law::Values(v) => Some(v.clone()),
            Law::Grid { from, to, points } => Some(
                (0..*points)
                    .map(|k| {
                        if k + 1 == *points {
                            *to
                        } else {
                            from + (to - from) * k as f64 / (*points - 1) as f64
                        }
                    })
                    .collect(),
            ),
            _ => None,
        }
    }
}

/// One varied parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// `instance.variable`.
    pub name: String,
    pub law: Law,
}

/// What each run reports besides its status: the table's figure columns.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Figures {
    /// The paper layer's positioning result (trials, gross and final
    /// error, done); default: on for a system that opts into the paper
    /// layer, off for any other.
    pub positioning: bool,
    /// `instance.variable` whose value at the end of the run is collected.
    pub final_values: Vec<String>,
    /// ... whose largest value over the run is collected.
    pub maxima: Vec<String>,
    /// ... whose smallest value over the run is collected.
    pub minima: Vec<String>,
}

/// The names of the positioning figures, in table order.
pub const POSITIONING_FIGURES: [&str; 7] = [
    "positioning:done",
    "positioning:failed",
    "positioning:trials",
    "positioning:gross_error_m",
    "positioning:final_error_m",
    "positioning:final_error_measured_m",
    "positioning:time_to_done_s",
];

impl Figures {
    /// The figure columns, in table order; each name holds a ':' (which no
    /// parameter column does).
    pub fn names(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        if self.positioning {
            out.extend(POSITIONING_FIGURES.iter().map(|s| s.to_string()));
        }
        for (kind, vars) in [
            ("final", &self.final_values),
            ("max", &self.maxima),
            ("min", &self.minima),
        ] {
            out.extend(vars.iter().map(|v| format!("{kind}:{v}")));
        }
        out
    }

    /// Every variable a run must trace for these figures.
    pub fn traced(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for v in self
            .final_values
            .iter()
            .chain(&self.maxima)
            .chain(&self.minima)
        {
            if !out.contains(v) {
                out.push(v.clone());
            }
        }
        out
    }
}

/// How every run of the sweep is run; `None` falls back to the system's
/// default experiment, as `pneutronic run` does.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RunSettings {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub step: Option<f64>,
    pub algorithm: Option<Algorithm>,
    pub tolerance: Option<f64>,
}

/// A checked-as-far-as-text-goes sweep: see [`Spec::check`] for what the
/// FMUs must agree with.
#[derive(Debug, Clone)]
pub struct Spec {
    /// The system file, `None` for the embedded paper system.
    pub system_path: Option<PathBuf>,
    /// The system read, with the scenario bound.
    pub system: Arc<SystemDescription>,
    pub scenario: Option<Scenario>,
    /// Where FMU sources not found next to the system are looked up.
    pub fmu_dir: PathBuf,
    /// Number of runs (indices `0..samples`).
    pub samples: u64,
    pub seed: u64,
    /// Fixed `instance.variable` = value text, set in every run before the
    /// varied parameters.
    pub sets: Vec<(String, String)>,
    pub parameters: Vec<Parameter>,
    pub figures: Figures,
    pub run: RunSettings,
}

// The file as written; turned into a Spec by `Spec::from_toml_str`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecFile {
    system: Option<PathBuf>,
    scenario: Option<String>,
    fmu_dir: Option<PathBuf>,
    samples: Option<u64>,
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    set: BTreeMap<String, SetValue>,
    #[serde(default, rename = "parameter")]
    parameters: Vec<ParameterFile>,
    figures: Option<FiguresFile>,
    #[serde(default)]
    run: RunFile,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum SetValue {
    Bool(bool),
    Integer(i64),
    Real(f64),
    Text(String),
}

impl SetValue {
    fn text(&self) -> String {
        match self {
            SetValue::Bool(b) => b.to_string(),
            SetValue::Integer(i) => i.to_string(),
            SetValue::Real(x) => real_text(*x),
            SetValue::Text(s) => s.clone(),
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ParameterFile {
    name: String,
    values: Option<Vec<f64>>,
    uniform: Option<Vec<f64>>,
    normal: Option<NormalFile>,
    grid: Option<GridFile>,
    follows: Option<FollowsFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NormalFile {
    mean: f64,
    sd: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GridFile {
    from: f64,
    to: f64,
    points: usize,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FollowsFile {
    parameter: String,
    #[serde(default)]
    offset: f64,
    #[serde(default = "one")]
    scale: f64,
}

fn one() -> f64 {
    1.0
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FiguresFile {
    positioning: Option<bool>,
    #[serde(default, rename = "final")]
    final_values: Vec<String>,
    #[serde(default)]
    max: Vec<String>,
    #[serde(default)]
    min: Vec<String>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RunFile {
    start_time: Option<f64>,
    stop_time: Option<f64>,
    step: Option<f64>,
    algorithm: Option<String>,
    tolerance: Option<f64>,
}

/// The shortest text that reads back to the same bits.
pub(crate) fn real_text(x: f64) -> String {
    let mut s = String::new();
    pneutronic::results::format_real(x, &mut s);
    s
}

fn spec_error(message: impl std::fmt::Display) -> Error {
    Error::system(format!("sweep spec: {message}"))
}

impl Spec {
    /// Read a spec; relative paths in it (system, fmu_dir) are relative to
    /// `base_dir` (the spec file's folder). Without `fmu_dir`, FMUs are
    /// looked up in `dist/` of the current folder, like `pneutronic run`.
    pub fn from_toml_str(text: &str, base_dir: &Path) -> Result<Spec, Error> {
        let file: SpecFile =
            toml::from_str(text).map_err(|e| spec_error(e.to_string().trim_end()))?;
        let resolve = |p: PathBuf| {
            if p.is_absolute() {
                p
            } else {
                base_dir.join(p)
            }
        };
        let fmu_dir = file.fmu_dir.map_or_else(|| PathBuf::from("dist"), resolve);
        let system_path = file.system.map(resolve);
        let scenario = match &file.scenario {
            Some(name) => Some(Scenario::parse(name).ok_or_else(|| {
                spec_error(format!(
                    "scenario '{name}': there is none of that name (known: {})",
                    Scenario::ALL.map(Scenario::name).join(", ")
                ))
            })?),
            // The embedded system runs the paper's experiment, as in
            // `pneutronic run`.
            None => system_path.is_none().then_some(Scenario::PaperExperiment),
        };
        let parameters = parameters(file.parameters)?;
        let samples = samples(file.samples, &parameters)?;
        let run = run_settings(file.run)?;
        let mut spec = Spec {
            system_path,
            system: Arc::new(SystemDescription::default()),
            scenario,
            fmu_dir,
            samples,
            seed: file.seed,
            sets: file
                .set
                .iter()
                .map(|(k, v)| (k.clone(), v.text()))
                .collect(),
            parameters,
            figures: Figures::default(),
            run,
        };
        spec.load_system()?;
        let opted_in = Roles::of(&spec.system)?.is_some();
        let figures = file.figures.unwrap_or(FiguresFile {
            positioning: None,
            final_values: Vec::new(),
            max: Vec::new(),
            min: Vec::new(),
        });
        if figures.positioning == Some(true) && !opted_in {
            return Err(spec_error(format!(
                "figures.positioning = true: the system {} does not opt into the paper layer \
                 (no org.pneutronic.paper annotation), so it has no positioning result",
                spec.system.name
            )));
        }
        spec.figures = Figures {
            positioning: figures.positioning.unwrap_or(opted_in),
            final_values: figures.final_values,
            maxima: figures.max,
            minima: figures.min,
        };
        Ok(spec)
    }

    /// Read a spec file (relative paths in it relative to its folder).
    pub fn from_file(path: &Path) -> Result<Spec, Error> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let base = path.parent().unwrap_or(Path::new("."));
        Self::from_toml_str(&text, base)
            .map_err(|e| Error::system(format!("{}: {e}", path.display())))
    }

    /// Look FMUs up in `dir` instead (the CLI's `--fmu-dir`); the system
    /// is read again, since the embedded one resolves its sources there.
    pub fn set_fmu_dir(&mut self, dir: PathBuf) -> Result<(), Error> {
        self.fmu_dir = dir;
        self.load_system()
    }

    fn load_system(&mut self) -> Result<(), Error> {
        let mut system = match &self.system_path {
            Some(p) => SystemDescription::open(p)?,
            None => SystemDescription::positioning(&self.fmu_dir)?,
        };
        if let Some(s) = self.scenario {
            s.apply(&mut system)?;
        }
        self.system = Arc::new(system);
        Ok(())
    }

    /// The varied parameters' names, in table order.
    pub fn parameter_names(&self) -> Vec<String> {
        self.parameters.iter().map(|p| p.name.clone()).collect()
    }

    /// The figure columns, in table order.
    pub fn figure_names(&self) -> Vec<String> {
        self.figures.names()
    }

    /// The number of grid cells: the product of the grid axes' lengths (1
    /// without any).
    pub fn grid_cells(&self) -> u64 {
        grid_cells(&self.parameters)
    }
}

fn grid_cells(parameters: &[Parameter]) -> u64 {
    parameters
        .iter()
        .filter_map(|p| p.law.axis())
        .map(|a| a.len() as u64)
        .product()
}

fn finite(name: &str, what: &str, x: f64) -> Result<f64, Error> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(spec_error(format!(
            "parameter {name}: {what} = {x} is not a finite number"
        )))
    }
}

fn parameters(file: Vec<ParameterFile>) -> Result<Vec<Parameter>, Error> {
    let mut out: Vec<Parameter> = Vec::new();
    for p in file {
        let name = p.name;
        if !name.contains('.') || name.contains(':') {
            return Err(spec_error(format!(
                "parameter '{name}': expected instance.variable"
            )));
        }
        if out.iter().any(|q| q.name == name) {
            return Err(spec_error(format!("parameter {name} is given twice")));
        }
        let given: Vec<&str> = [
            ("values", p.values.is_some()),
            ("uniform", p.uniform.is_some()),
            ("normal", p.normal.is_some()),
            ("grid", p.grid.is_some()),
            ("follows", p.follows.is_some()),
        ]
        .iter()
        .filter(|(_, on)| *on)
        .map(|(k, _)| *k)
        .collect();
        if given.len() != 1 {
            return Err(spec_error(format!(
                "parameter {name}: give exactly one of values, uniform, normal, grid, follows \
                 (given: {})",
                if given.is_empty() {
                    "none".to_string()
                } else {
                    given.join(", ")
                }
            )));
        }
        let law = if let Some(values) = p.values {
            if values.is_empty() {
                return Err(spec_error(format!("parameter {name}: values is empty")));
            }
            for v in &values {
                finite(&name, "a value", *v)?;
            }
            Law::Values(values)
        } else if let Some(u) = p.uniform {
            let [low, high] = u[..] else {
                return Err(spec_error(format!(
                    "parameter {name}: uniform needs two numbers [low, high], not {}",
                    u.len()
                )));
            };
            let (low, high) = (finite(&name, "low", low)?, finite(&name, "high", high)?);
            if low >= high {
                return Err(spec_error(format!(
                    "parameter {name}: uniform = [{low}, {high}]: low must be below high"
                )));
            }
            Law::Uniform { low, high }
        } else if let Some(n) = p.normal {
            let mean = finite(&name, "mean", n.mean)?;
            let sd = finite(&name, "sd", n.sd)?;
            if sd <= 0.0 {
                return Err(spec_error(format!(
                    "parameter {name}: normal sd = {sd}: must be > 0"
                )));
            }
            Law::Normal { mean, sd }
        } else if let Some(g) = p.grid {
            let from = finite(&name, "grid.from", g.from)?;
            let to = finite(&name, "grid.to", g.to)?;
            if g.points < 2 || from == to {
                return Err(spec_error(format!(
                    "parameter {name}: grid from {from} to {to} in {} points: needs at least 2 \
                     points between two different values (a single value: values = [x])",
                    g.points
                )));
            }
            Law::Grid {
                from,
                to,
                points: g.points,
            }
        } else {
            let f = p.follows.expect("one law given");
            let Some(index) = out.iter().position(|q| q.name == f.parameter) else {
                return Err(spec_error(format!(
                    "parameter {name}: follows {}, which is not a parameter declared before it",
                    f.parameter
                )));
            };
            Law::Follows {
                parameter: index,
                offset: finite(&name, "follows.offset", f.offset)?,
                scale: finite(&name, "follows.scale", f.scale)?,
            }
        };
        out.push(Parameter { name, law });
    }
    Ok(out)
}

fn samples(given: Option<u64>, parameters: &[Parameter]) -> Result<u64, Error> {
    let cells = grid_cells(parameters);
    let has_grid = parameters.iter().any(|p| p.law.axis().is_some());
    match given {
        Some(0) => Err(spec_error("samples = 0: a sweep needs at least one run")),
        Some(n) if n % cells != 0 => Err(spec_error(format!(
            "samples = {n}: must be a multiple of the {cells} grid cells, so that every cell \
             gets as many runs"
        ))),
        Some(n) => Ok(n),
        None if has_grid => Ok(cells),
        None => Err(spec_error(
            "samples is missing: it is needed when no parameter has a grid or values",
        )),
    }
}

fn run_settings(file: RunFile) -> Result<RunSettings, Error> {
    let algorithm = match &file.algorithm {
        Some(name) => Some(Algorithm::parse(name).ok_or_else(|| {
            spec_error(format!(
                "run.algorithm '{name}': there is none of that name (known: {})",
                Algorithm::ALL.map(Algorithm::name).join(", ")
            ))
        })?),
        None => None,
    };
    for (key, x) in [
        ("run.stop_time", file.stop_time),
        ("run.step", file.step),
        ("run.tolerance", file.tolerance),
    ] {
        if let Some(x) = x {
            if !(x.is_finite() && x > 0.0) {
                return Err(spec_error(format!(
                    "{key} = {x}: must be a finite number > 0"
                )));
            }
        }
    }
    Ok(RunSettings {
        start_time: file.start_time,
        stop_time: file.stop_time,
        step: file.step,
        algorithm,
        tolerance: file.tolerance,
    })
}
