//! The `pneutronic` command line: run a system, sweep its parameters, inspect
//! an FMU, export the paper's system as an `.ssp`.

mod exit;
mod interrupt;

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::builder::TypedValueParser as _;
use clap::{Parser, Subcommand};

use pneutronic::execution::End;
use pneutronic::import::{set_unrouted_sink, InstanceOptions, LogSink, SYMBOLS};
use pneutronic::observer::{Observer, Point, RunStart, Values};
use pneutronic::simulator::isolated::IsolationOptions;
use pneutronic::{Algorithm, Error, Fmu, RunOptions};
use pneutronic_paper::run::{FinishedRun, RunRequest};
use pneutronic_paper::Scenario;

use exit::Exit;

mod export;
mod sweep;

#[derive(Parser)]
#[command(
    name = "pneutronic",
    version,
    about = "Co-simulation master for FMI 2.0 co-simulation FMUs"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a system (an SSP .ssd or .ssp, or one .fmu; default: the paper's positioning system)
    // Boxed: the run's options are most of the enum's size.
    Run(Box<RunArgs>),
    /// Run a parameter sweep or Monte Carlo study (a TOML spec) on this machine's cores
    #[command(after_help = sweep::AFTER_HELP)]
    Sweep(sweep::SweepArgs),
    /// List an FMU's variables and capabilities
    Inspect {
        /// The .fmu file
        fmu: PathBuf,
    },
    /// Write the paper's system with its FMUs as an .ssp archive
    ExportSsp {
        /// Folder holding controller.fmu, valve.fmu, cylinder.fmu, piezo.fmu
        #[arg(long, default_value = "dist")]
        fmu_dir: PathBuf,
        /// The archive to write
        #[arg(short, long, default_value = "systems/positioning.ssp")]
        output: PathBuf,
        /// The scenario bound in the archive (its parameter sets carry its
        /// name: ecos applies them with --parameterSet NAME); every
        /// scenario is packed as resources/NAME.ssv
        #[arg(long, value_parser = scenario_parser(), default_value = "paper-experiment")]
        scenario: Scenario,
    },
    /// (internal) Serve one FMU instance to the master over stdin/stdout:
    /// what `run --isolate` starts for each instance
    #[command(hide = true)]
    FmuWorker,
}

#[derive(clap::Args)]
#[command(after_help = exit::HELP)]
struct RunArgs {
    /// System description (.ssd or .ssp) or a single FMU (.fmu: its inputs
    /// at their start values, its DefaultExperiment); default: the
    /// embedded positioning system
    system: Option<PathBuf>,
    /// Parameter set bound at system level (systems/<name>.ssv); default
    /// for the embedded system: paper-experiment
    #[arg(long, value_parser = scenario_parser())]
    scenario: Option<Scenario>,
    /// Stop time [s] (default: the system's DefaultExperiment)
    #[arg(long, allow_negative_numbers = true)]
    stop_time: Option<f64>,
    /// Start time [s] (may be negative: `--start-time -0.2`)
    #[arg(long, allow_negative_numbers = true)]
    start_time: Option<f64>,
    /// Communication step [s]
    #[arg(long)]
    step: Option<f64>,
    /// Time between result rows [s], a multiple of the step (default: every step)
    #[arg(long)]
    output_interval: Option<f64>,
    /// Relative tolerance passed to fmi2SetupExperiment: VALUE for every
    /// instance, or INSTANCE=VALUE for one (repeatable; default: each FMU's
    /// own DefaultExperiment tolerance)
    #[arg(long = "tolerance", value_name = "[INSTANCE=]VALUE")]
    tolerances: Vec<String>,
    /// Coupling algorithm
    #[arg(long, value_parser = algorithm_parser())]
    algorithm: Option<Algorithm>,
    /// With --algorithm adaptive: the coupling error a substep may leave,
    /// relative to each coupled value's largest magnitude so far [default: 1e-4]
    #[arg(long, value_name = "VALUE", allow_negative_numbers = true)]
    coupling_tolerance: Option<f64>,
    /// With --algorithm adaptive: the smallest substep [s] [default: 1/1024 of the step]
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    min_substep: Option<f64>,
    /// instance.variable=value, set before initialization (repeatable)
    #[arg(long = "set", value_name = "INSTANCE.VARIABLE=VALUE")]
    sets: Vec<String>,
    /// CSV of input values over time: first column the time, then one
    /// column per input or tunable parameter (its name; instance.name in a
    /// system of several). Continuous Reals are interpolated linearly,
    /// everything else holds its last row's value; each value is set at
    /// every communication point and held over the step
    #[arg(long, value_name = "FILE")]
    input: Option<PathBuf>,
    /// instance=N: the instance steps every N communication steps (repeatable)
    #[arg(long = "step-multiple", value_name = "INSTANCE=N")]
    step_multiples: Vec<String>,
    /// Record only these variables (instance.variable, repeatable or comma-separated); default: every output
    #[arg(long, value_delimiter = ',')]
    record: Vec<String>,
    /// Where FMU sources not found next to the system are looked up
    #[arg(long, default_value = "dist")]
    fmu_dir: PathBuf,
    /// Where results.csv and summary.json are written
    #[arg(long, default_value = "out")]
    output_dir: PathBuf,
    /// Turn on the FMUs' debug logging (all categories) and show it
    #[arg(long)]
    debug_logging: bool,
    /// No progress bar
    #[arg(long)]
    quiet: bool,
    /// Run each FMU instance in a process of its own: an FMU that crashes
    /// or hangs ends the run with an error naming it, results kept
    #[arg(long)]
    isolate: bool,
    /// With --isolate: seconds an FMU call may take before it counts as a hang
    #[arg(long, default_value_t = 60.0, value_name = "SECONDS")]
    fmu_timeout: f64,
    /// Exit 0 even when the positioning failed or was not done by the stop
    /// time (for sweeps: summary.json's status still says how it ended)
    #[arg(long)]
    allow_unfinished: bool,
}

/// `--scenario`: the names of [`Scenario::ALL`].
fn scenario_parser() -> impl clap::builder::TypedValueParser<Value = Scenario> {
    clap::builder::PossibleValuesParser::new(Scenario::ALL.map(Scenario::name))
        .map(|s| Scenario::parse(&s).expect("one of the possible values"))
}

/// `--algorithm`: the master's own names, through [`Algorithm::parse`].
fn algorithm_parser() -> impl clap::builder::TypedValueParser<Value = Algorithm> {
    clap::builder::PossibleValuesParser::new(Algorithm::ALL.map(Algorithm::name))
        .map(|s| Algorithm::parse(&s).expect("one of the possible values"))
}

/// The progress bar of a run: shown only on a terminal, and only once the
/// run has taken more than a second.
#[derive(Default)]
struct Progress {
    enabled: bool,
    started: Option<Instant>,
    total: u64,
    bar: Option<indicatif::ProgressBar>,
}

impl Observer for Progress {
    fn started(&mut self, run: &RunStart<'_>) -> Result<(), Error> {
        self.enabled = std::io::stderr().is_terminal();
        self.started = Some(Instant::now());
        self.total = run.steps;
        Ok(())
    }

    #[inline]
    fn communication_point(&mut self, p: Point, _values: &mut dyn Values) -> Result<(), Error> {
        if !self.enabled || !p.completed.is_multiple_of(1024) {
            return Ok(());
        }
        match &self.bar {
            Some(bar) => bar.set_position(p.completed),
            None if self
                .started
                .is_some_and(|s| s.elapsed() > Duration::from_secs(1)) =>
            {
                let bar = indicatif::ProgressBar::new(self.total);
                bar.set_style(
                    indicatif::ProgressStyle::with_template(
                        "{elapsed_precise} [{bar:40}] {pos}/{len} steps, eta {eta}",
                    )
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                );
                bar.set_position(p.completed);
                self.bar = Some(bar);
            }
            None => {}
        }
        Ok(())
    }

    fn finished(&mut self, _end: &End) -> Result<(), Error> {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
        Ok(())
    }
}

/// FMU log lines as they come, on stderr.
fn stderr_sink() -> LogSink {
    LogSink::new(|instance, line| eprintln!("{instance}: {line}"))
}

/// `--isolate`: this very executable is the worker (`fmu-worker`).
fn isolation(timeout_s: f64) -> Result<IsolationOptions, Error> {
    if !(timeout_s > 0.0 && timeout_s.is_finite()) {
        return Err(Error::system(format!(
            "--fmu-timeout {timeout_s}: must be a positive number of seconds"
        )));
    }
    let exe = std::env::current_exe()
        .map_err(|e| Error::system(format!("--isolate: cannot find this executable: {e}")))?;
    Ok(IsolationOptions {
        worker: Some(exe),
        worker_args: vec!["fmu-worker".into()],
        timeout: std::time::Duration::from_secs_f64(timeout_s),
    })
}

/// `--tolerance` values: a bare number is the tolerance of every instance
/// (the last one wins), `INSTANCE=VALUE` that of one instance.
fn tolerances(args: &[String]) -> Result<(Option<f64>, BTreeMap<String, f64>), Error> {
    let number = |text: &str, arg: &str| {
        text.trim().parse::<f64>().map_err(|_| {
            Error::system(format!(
                "--tolerance {arg}: '{text}' is not a number (expected VALUE or INSTANCE=VALUE)"
            ))
        })
    };
    let mut global = None;
    let mut per_instance = BTreeMap::new();
    for arg in args {
        match arg.split_once('=') {
            Some((instance, value)) => {
                per_instance.insert(instance.trim().to_string(), number(value, arg)?);
            }
            None => global = Some(number(arg, arg)?),
        }
    }
    Ok((global, per_instance))
}

fn split_pair<'a>(text: &'a str, what: &str) -> Result<(&'a str, &'a str), Error> {
    text.split_once('=')
        .ok_or_else(|| Error::system(format!("{what} {text}: expected NAME=VALUE")))
}

fn run(args: RunArgs) -> Result<Exit, Error> {
    let sets: Vec<(String, String)> = args
        .sets
        .iter()
        .map(|s| split_pair(s, "--set").map(|(a, b)| (a.to_string(), b.to_string())))
        .collect::<Result<_, _>>()?;
    let step_multiples = args
        .step_multiples
        .iter()
        .map(|s| {
            let (name, n) = split_pair(s, "--step-multiple")?;
            let n = n.parse().map_err(|_| {
                Error::system(format!("--step-multiple {s}: '{n}' is not a whole number"))
            })?;
            Ok((name.to_string(), n))
        })
        .collect::<Result<_, Error>>()?;
    let (tolerance, instance_tolerances) = tolerances(&args.tolerances)?;
    let options = RunOptions {
        start_time: args.start_time,
        stop_time: args.stop_time,
        step_size: args.step,
        output_interval: args.output_interval,
        tolerance,
        instance_tolerances,
        algorithm: args.algorithm,
        coupling_tolerance: args.coupling_tolerance,
        min_substep: args.min_substep,
        sets,
        step_multiples,
        record: (!args.record.is_empty()).then_some(args.record),
        input: args.input,
        fmu_dir: Some(args.fmu_dir),
        output_dir: Some(args.output_dir.clone()),
        instance: InstanceOptions {
            debug_logging: args.debug_logging,
            echo_debug: args.debug_logging,
            sink: Some(stderr_sink()),
        },
        progress: !args.quiet,
        isolate: args
            .isolate
            .then(|| isolation(args.fmu_timeout))
            .transpose()?,
    };
    set_unrouted_sink(Some(stderr_sink()));
    let progress = options.progress;
    let request = RunRequest {
        system: args.system,
        scenario: args.scenario,
        options,
    };
    let mut prepared = request.prepare()?;
    if progress {
        prepared.sim.observe(Box::<Progress>::default());
    }
    interrupt::install();
    prepared.sim.observe(Box::new(interrupt::StopOnSignal));
    for w in &prepared.sim.warnings {
        eprintln!("warning: {w}");
    }
    let FinishedRun { outcome, paper } = prepared.run();
    let mut extras_failed = false;
    let mut end = None;
    if let Some(finished) = paper {
        match finished {
            Ok((pos, written)) => {
                end = Some(pos.end);
                eprintln!(
                    "positioning: {} after {} trial(s), gross error {} mm, final error {} mm (transducer {} mm), time to done {} s",
                    pos.end.text(),
                    pos.trials,
                    pos.gross_error_m.map_or("-".into(), |e| format!("{:.4}", e * 1e3)),
                    format_args!("{:.4}", pos.final_error_m * 1e3),
                    format_args!("{:.4}", pos.final_error_measured_m * 1e3),
                    pos.time_to_done_s.map_or("-".into(), |t| format!("{t:.3}")),
                );
                if let Some(r) = written.report {
                    eprintln!(
                        "report: {} ({} figures)",
                        r.display(),
                        written.figures.len()
                    );
                }
            }
            Err(e) => {
                eprintln!("pneutronic: error: the paper's figures and report: {e}");
                extras_failed = true;
            }
        }
    }
    let s = &outcome.summary;
    match &outcome.error {
        None => {
            if let Some(t) = &outcome.terminated {
                eprintln!("{}: {t}, before the stop time {}", s.system, s.stop_time);
            }
            eprintln!(
                "{}: t = {} s reached in {} steps ({}), wall {:.3} s ({:.1}x real time); results in {}",
                s.system,
                s.time_reached,
                s.steps,
                s.algorithm,
                s.wall_time_s,
                s.real_time_factor,
                args.output_dir.display()
            );
            if extras_failed {
                return Ok(Exit::Error);
            }
            Ok(Exit::of_positioning(end, args.allow_unfinished))
        }
        Some(e) => {
            eprintln!("pneutronic: error: {e}");
            eprintln!(
                "the run stopped at t = {} after {} steps; every instance was ended ({}); the {} result rows so far are in {}",
                s.time_reached,
                s.steps,
                s.instances.iter().map(|i| format!("{}: {}", i.name, i.cleanup)).collect::<Vec<_>>().join(", "),
                s.rows,
                args.output_dir.display()
            );
            Ok(Exit::Error)
        }
    }
}

fn or_dash<T: std::fmt::Display>(x: Option<T>) -> String {
    x.map_or("-".into(), |v| v.to_string())
}

fn real_or_dash(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| {
        let mut s = String::new();
        pneutronic::results::format_real(v, &mut s);
        s
    })
}

fn inspect(path: &Path) -> Result<(), Error> {
    let fmu = Fmu::open(path)?;
    let md = &fmu.description;
    let cs = &fmu.co_simulation;
    println!("{}", path.display());
    println!("  model name         {}", md.model_name);
    println!("  FMI version        {}", md.fmi_version);
    println!("  GUID               {}", md.guid);
    println!(
        "  generation tool    {}",
        or_dash(md.generation_tool.as_ref())
    );
    println!(
        "  modelIdentifier    {} ({} of {} functions resolved)",
        cs.model_identifier,
        SYMBOLS.len(),
        fmi2::c_api::COSIMULATION_FUNCTIONS.len()
    );
    if let Some(de) = &md.default_experiment {
        println!(
            "  default experiment start {} stop {} step {} tolerance {}",
            real_or_dash(de.start_time),
            real_or_dash(de.stop_time),
            real_or_dash(de.step_size),
            real_or_dash(de.tolerance)
        );
    }
    println!("  capabilities");
    for (name, on) in [
        (
            "canHandleVariableCommunicationStepSize",
            cs.can_handle_variable_communication_step_size,
        ),
        ("canInterpolateInputs", cs.can_interpolate_inputs),
        (
            "canBeInstantiatedOnlyOncePerProcess",
            cs.can_be_instantiated_only_once_per_process,
        ),
        ("canGetAndSetFMUstate", cs.can_get_and_set_fmu_state),
        ("canSerializeFMUstate", cs.can_serialize_fmu_state),
        (
            "providesDirectionalDerivative",
            cs.provides_directional_derivative,
        ),
        ("needsExecutionTool", cs.needs_execution_tool),
    ] {
        println!("    {name:<40} {on}");
    }
    println!(
        "    {:<40} {}",
        "maxOutputDerivativeOrder", cs.max_output_derivative_order
    );
    println!("  variables");
    println!(
        "    {:<24} {:<20} {:<11} {:<12} {:<8} {:>14}  depends on",
        "name", "causality", "variability", "type", "unit", "start"
    );
    for (i, v) in fmu.variables().iter().enumerate() {
        let (ty, unit, start) = if let Some(r) = &v.real {
            (
                "Real",
                r.unit.clone(),
                r.start.map(|x| real_or_dash(Some(x))),
            )
        } else if let Some(r) = &v.integer {
            ("Integer", None, r.start.map(|x| x.to_string()))
        } else if let Some(r) = &v.boolean {
            ("Boolean", None, r.start.map(|x| x.to_string()))
        } else if let Some(r) = &v.string {
            ("String", None, r.start.clone())
        } else if let Some(r) = &v.enumeration {
            ("Enumeration", None, r.start.map(|x| x.to_string()))
        } else {
            ("?", None, None)
        };
        let deps = match fmu.direct_dependencies(i) {
            None => String::new(),
            Some([]) => "(none)".into(),
            Some(d) => d
                .iter()
                .map(|&k| fmu.variables()[k].name.clone())
                .collect::<Vec<_>>()
                .join(" "),
        };
        println!(
            "    {:<24} {:<20} {:<11} {:<12} {:<8} {:>14}  {deps}",
            v.name,
            format!("{:?}", v.causality).to_lowercase(),
            format!("{:?}", v.variability).to_lowercase(),
            ty,
            unit.unwrap_or_else(|| "-".into()),
            start.unwrap_or_else(|| "-".into()),
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => run(*args),
        Command::Sweep(args) => {
            sweep::sweep(args).map(|ok| if ok { Exit::Success } else { Exit::Error })
        }
        Command::Inspect { fmu } => inspect(&fmu).map(|_| Exit::Success),
        Command::ExportSsp {
            fmu_dir,
            output,
            scenario,
        } => export::export_ssp(&fmu_dir, &output, scenario).map(|_| Exit::Success),
        Command::FmuWorker => {
            let input = std::io::BufReader::new(std::io::stdin().lock());
            let output = std::io::BufWriter::new(std::io::stdout().lock());
            return match pneutronic::simulator::isolated::worker::serve(input, output) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("pneutronic fmu-worker: {e}");
                    ExitCode::FAILURE
                }
            };
        }
    };
    match result {
        Ok(exit) => exit.into(),
        Err(e) => {
            eprintln!("pneutronic: error: {e}");
            Exit::Error.into()
        }
    }
}
