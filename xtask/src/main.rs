//! `cargo xtask`: the project's automation, written in Rust so that it needs
//! nothing beyond cargo and (for the Python tests) python3.
//!
//! ```text
//! cargo xtask dist [--debug] [-p NAME]...            build and package every FMU (or those named)
//! cargo xtask test [--python-only] [--debug] [-- PYTEST_ARGS...]
//! cargo xtask venv                                  create/update tests/.venv
//! cargo xtask wheel                                 dist, then the Python package into tests/.venv
//! cargo xtask run [-- ARGS...]                      dist, reference, `pneutronic run ARGS`, the range sweep (the main job)
//! cargo xtask bench [--repeats N]                   the speed figures, side by side with the baseline
//! ```
//!
//! Dependencies, and why each is worth its place:
//! - `anyhow`: errors that carry context ("packaging the FMU of crate `valve`: ...")
//!   all the way to the user, without a hand-written error type per module.
//! - `serde` + `serde_json`: read `cargo metadata` into typed structs. Cheaper
//!   than `cargo_metadata`, which pulls in `semver`, `camino` and more for
//!   fields we never read; `serde` is already a workspace dependency.
//! - `libloading`: load each freshly built FMU library and ask it for its own
//!   modelDescription.xml, so the XML (and its GUID) comes from the binary
//!   that ships and can never drift from it.
//! - `zip` (no default features, only `deflate`): an FMU is a zip archive;
//!   leaving out the other codecs, encryption and the clock keeps the build
//!   small and the archive timestamps fixed (1980-01-01), so packaging the
//!   same inputs gives the same bytes.
//! - `csv`: read the range sweep's table (quoted fields with commas) for
//!   the report; already in the workspace through the sweep crate.
//!
//! Argument parsing is done by hand: three subcommands and three flags do
//! not justify clap's compile time.

mod archive;
mod bench;
mod cmd;
mod dist;
mod fmu_lib;
mod fuzz;
mod model_description;
mod range;
mod run;
mod sweep_bench;
mod test;
mod venv;
mod wheel;
mod workspace;

use anyhow::{bail, Result};
use std::ffi::OsString;
use std::process::ExitCode;

use crate::dist::Profile;

const USAGE: &str = "\
usage: cargo xtask <command>

commands:
  dist [--debug] [-p NAME]...
                      build every FMU crate (release unless --debug) and write
                      dist/<id>.fmu, and <target>/test-fmus/<id>.fmu for the
                      export layer's test models; -p packages only the named
                      crates (so one FMU can be iterated on alone)
  test [--python-only] [--debug] [-- PYTEST_ARGS...]
                      cargo test --workspace, then dist, then pytest on tests/
                      with PNEUTRONIC_FMU_DIRS=dist:<target>/test-fmus
                      (--python-only skips cargo test)
  venv                create or update the Python venv tests/.venv
  wheel               dist, then build the Python package `pneutronic` (python/,
                      maturin, release) with the paper system's FMUs inside
                      into <target>/wheels/pneutronic/ and install it into
                      tests/.venv
  fuzz [--sequences N] [--seed S]
                      dist, then the FMI call-sequence fuzzer (fmu-fuzz) on
                      every FMU but `crash`: N sequences each (100000), and
                      the table of what was tried
  run [-- ARGS...]    the main job: dist, the monolithic reference, then
                      `pneutronic run ARGS` (no ARGS: the paper's experiment,
                      results, figures and report.md in out/), then the
                      operating-range sweep (systems/range.toml, 2 jobs)
                      into out/range and its table appended to report.md
  bench [--repeats N] the speed figures: fmu-bench (old and new integrator),
                      then the paper system at h = 1 ms and 0.1 ms against
                      the baseline master and FMUs in $PNEUTRONIC_BASELINE
                      (default /work/baseline) when present, and the runs
                      per second of `pneutronic sweep` with 1 and 2 jobs;
                      medians of N (default 5)
  help                show this text";

/// One parsed command line.
#[derive(Debug, PartialEq)]
enum Command {
    Dist(Profile, Vec<String>),
    Test(test::Options),
    Venv,
    Wheel,
    Fuzz(fuzz::Options),
    Run(Vec<OsString>),
    Bench(usize),
    Help,
}

fn main() -> ExitCode {
    match parse(std::env::args_os().skip(1).collect()).and_then(run) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            // The context chain, outermost first; not `{:?}`, which adds a
            // backtrace whenever RUST_BACKTRACE is set: noise for a user error.
            eprintln!("xtask: error: {err}");
            for cause in err.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::FAILURE
        }
    }
}

fn run(command: Command) -> Result<()> {
    match command {
        Command::Dist(profile, packages) => {
            let mut ws = workspace::Workspace::load()?;
            if !packages.is_empty() {
                for p in &packages {
                    if !ws.fmus.iter().any(|f| f.package == *p || f.lib_name == *p) {
                        let known: Vec<_> = ws.fmus.iter().map(|f| f.package.as_str()).collect();
                        bail!(
                            "`-p {p}`: no FMU crate of that name (FMU crates: {})",
                            known.join(", ")
                        );
                    }
                }
                ws.fmus
                    .retain(|f| packages.contains(&f.package) || packages.contains(&f.lib_name));
            }
            dist::run(&ws, profile)?;
        }
        Command::Test(options) => test::run(&options)?,
        Command::Venv => {
            let ws = workspace::Workspace::load()?;
            venv::ensure(&ws.root)?;
        }
        Command::Wheel => {
            let ws = workspace::Workspace::load()?;
            dist::run(&ws, Profile::Release)?;
            let python = venv::ensure(&ws.root)?;
            let wheel = wheel::build_and_install(&ws, &python)?;
            eprintln!("xtask: installed {} into tests/.venv", wheel.display());
        }
        Command::Fuzz(options) => fuzz::run(&options)?,
        Command::Run(args) => run::run(&args)?,
        Command::Bench(repeats) => bench::run(repeats)?,
        Command::Help => println!("{USAGE}"),
    }
    Ok(())
}

fn parse(args: Vec<OsString>) -> Result<Command> {
    let mut args = args.into_iter();
    let Some(command) = args.next() else {
        bail!("no command given\n\n{USAGE}");
    };
    let command = command.to_string_lossy().into_owned();
    match command.as_str() {
        "dist" => {
            let mut profile = Profile::Release;
            let mut packages = Vec::new();
            while let Some(arg) = args.next() {
                match arg.to_str() {
                    Some("--debug") => profile = Profile::Debug,
                    Some("-p") | Some("--package") => match args.next() {
                        Some(name) => packages.push(name.to_string_lossy().into_owned()),
                        None => bail!("`-p` needs a crate name\n\n{USAGE}"),
                    },
                    _ => bail!("`dist` does not take {arg:?}\n\n{USAGE}"),
                }
            }
            Ok(Command::Dist(profile, packages))
        }
        "test" => {
            let mut options = test::Options::default();
            while let Some(arg) = args.next() {
                match arg.to_str() {
                    Some("--python-only") => options.python_only = true,
                    Some("--debug") => options.profile = Profile::Debug,
                    // Everything after `--` belongs to pytest, untouched.
                    Some("--") => options.pytest_args.extend(args.by_ref()),
                    _ => bail!(
                        "`test` does not take {arg:?} (pytest arguments go after `--`)\n\n{USAGE}"
                    ),
                }
            }
            Ok(Command::Test(options))
        }
        "fuzz" => {
            let mut options = fuzz::Options::default();
            while let Some(arg) = args.next() {
                let value = |what: &str, v: Option<OsString>| -> Result<u64> {
                    let v = v.ok_or_else(|| anyhow::anyhow!("`{what}` needs a number"))?;
                    v.to_string_lossy()
                        .parse()
                        .map_err(|_| anyhow::anyhow!("`{what} {v:?}`: not a whole number"))
                };
                match arg.to_str() {
                    Some("--sequences") => options.sequences = value("--sequences", args.next())?,
                    Some("--seed") => options.seed = value("--seed", args.next())?,
                    _ => bail!("`fuzz` does not take {arg:?}\n\n{USAGE}"),
                }
            }
            Ok(Command::Fuzz(options))
        }
        "venv" => match args.next() {
            None => Ok(Command::Venv),
            Some(arg) => bail!("`venv` takes no arguments, got {arg:?}\n\n{USAGE}"),
        },
        "wheel" => match args.next() {
            None => Ok(Command::Wheel),
            Some(arg) => bail!("`wheel` takes no arguments, got {arg:?}\n\n{USAGE}"),
        },
        "run" => match args.next() {
            None => Ok(Command::Run(Vec::new())),
            Some(arg) if arg == "--" => Ok(Command::Run(args.collect())),
            Some(arg) => bail!(
                "`run` passes its arguments to `pneutronic run` after `--`, got {arg:?}\n\n{USAGE}"
            ),
        },
        "bench" => {
            let mut repeats = 5;
            while let Some(arg) = args.next() {
                match arg.to_str() {
                    Some("--repeats") => match args.next().and_then(|n| n.to_str()?.parse().ok()) {
                        Some(n) if n > 0 => repeats = n,
                        _ => bail!("`--repeats` needs a count > 0\n\n{USAGE}"),
                    },
                    _ => bail!("`bench` does not take {arg:?}\n\n{USAGE}"),
                }
            }
            Ok(Command::Bench(repeats))
        }
        "help" | "--help" | "-h" => Ok(Command::Help),
        other => bail!("unknown command `{other}`\n\n{USAGE}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_str(args: &[&str]) -> Result<Command> {
        parse(args.iter().map(OsString::from).collect())
    }

    #[test]
    fn dist_defaults_to_release() {
        assert_eq!(
            parse_str(&["dist"]).unwrap(),
            Command::Dist(Profile::Release, vec![])
        );
        assert_eq!(
            parse_str(&["dist", "--debug"]).unwrap(),
            Command::Dist(Profile::Debug, vec![])
        );
        assert_eq!(
            parse_str(&["dist", "-p", "valve", "--package", "lag"]).unwrap(),
            Command::Dist(Profile::Release, vec!["valve".into(), "lag".into()])
        );
        assert!(parse_str(&["dist", "-p"]).is_err());
    }

    #[test]
    fn test_passes_everything_after_double_dash_to_pytest() {
        let Command::Test(options) =
            parse_str(&["test", "--python-only", "--", "-k", "lag", "--debug"]).unwrap()
        else {
            panic!("not a test command");
        };
        assert!(options.python_only);
        // `--debug` after `--` is pytest's, not ours.
        assert_eq!(options.profile, Profile::Release);
        assert_eq!(options.pytest_args, ["-k", "lag", "--debug"]);
    }

    #[test]
    fn run_passes_arguments_after_double_dash_to_the_master() {
        assert_eq!(parse_str(&["run"]).unwrap(), Command::Run(vec![]));
        assert_eq!(parse_str(&["bench"]).unwrap(), Command::Bench(5));
        assert_eq!(
            parse_str(&["bench", "--repeats", "3"]).unwrap(),
            Command::Bench(3)
        );
        assert!(parse_str(&["bench", "--repeats", "0"]).is_err());
        assert!(parse_str(&["bench", "--fast"]).is_err());
        assert_eq!(
            parse_str(&["run", "--", "--scenario", "paper-simulation"]).unwrap(),
            Command::Run(vec!["--scenario".into(), "paper-simulation".into()])
        );
        assert!(parse_str(&["run", "--scenario"]).is_err());
    }

    #[test]
    fn fuzz_takes_a_budget_and_a_seed() {
        assert_eq!(
            parse_str(&["fuzz"]).unwrap(),
            Command::Fuzz(fuzz::Options::default())
        );
        assert_eq!(
            parse_str(&["fuzz", "--sequences", "500", "--seed", "7"]).unwrap(),
            Command::Fuzz(fuzz::Options {
                sequences: 500,
                seed: 7
            })
        );
        assert!(parse_str(&["fuzz", "--sequences"]).is_err());
        assert!(parse_str(&["fuzz", "--sequences", "many"]).is_err());
    }

    #[test]
    fn unknown_input_is_an_error_not_a_panic() {
        assert!(parse_str(&[]).is_err());
        assert!(parse_str(&["bogus"]).is_err());
        assert!(parse_str(&["dist", "--release"]).is_err());
        assert!(parse_str(&["test", "-k", "lag"]).is_err());
        assert!(parse_str(&["venv", "extra"]).is_err());
    }
}
