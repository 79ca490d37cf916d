//! `fmu-fuzz [--sequences N] [--seed S] [--max-calls M] [--timeout SECONDS] FMU...`
//! fuzzes each FMU in a child process and prints the table; exit status 1
//! if anything broke. `fmu-fuzz replay FMU SEED MAX_CALLS` runs one
//! sequence again with every call printed.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use fmu_fuzz::campaign::{self, Options};
use fmu_fuzz::Spec;

const USAGE: &str = "usage: fmu-fuzz [--sequences N] [--seed S] [--max-calls M] [--timeout SECONDS] [--spare NAME]... FMU...\n       fmu-fuzz replay FMU SEED MAX_CALLS [SPARED,...]";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("child") => child(&args[1..]),
        Some("replay") => replay(&args[1..]),
        _ => parent(&args),
    }
}

fn number<T: std::str::FromStr>(what: &str, s: Option<&String>) -> Result<T, String> {
    let s = s.ok_or_else(|| format!("{what} is missing\n{USAGE}"))?;
    s.parse()
        .map_err(|_| format!("{what} = {s:?} is not a number\n{USAGE}"))
}

fn child(args: &[String]) -> ExitCode {
    let run = || -> Result<bool, String> {
        let fmu = PathBuf::from(args.first().ok_or(USAGE)?);
        let sequences = number("SEQUENCES", args.get(1))?;
        let spec = Spec::from_args(args.get(2..).unwrap_or_default())?;
        fmu_fuzz::child(&fmu, &spec, sequences, &mut std::io::stdout().lock())
    };
    match run() {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(2),
        Err(e) => {
            eprintln!("fmu-fuzz child: {e}");
            ExitCode::from(3)
        }
    }
}

fn replay(args: &[String]) -> ExitCode {
    let run = || -> Result<(), String> {
        let fmu = PathBuf::from(args.first().ok_or(USAGE)?);
        let spec = Spec::from_args(args.get(1..).unwrap_or_default())?;
        fmu_fuzz::replay(&fmu, &spec, &mut std::io::stdout().lock())
    };
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            println!("violation: {e}");
            ExitCode::from(2)
        }
    }
}

fn parent(args: &[String]) -> ExitCode {
    let parsed = || -> Result<(Options, Vec<PathBuf>), String> {
        let mut o = Options {
            exe: std::env::current_exe().map_err(|e| format!("where is this program? {e}"))?,
            sequences: 1000,
            seed: 1,
            max_calls: 60,
            timeout: Duration::from_secs(60),
            spared: Vec::new(),
        };
        let mut fmus = Vec::new();
        let mut it = args.iter();
        while let Some(a) = it.next() {
            match a.as_str() {
                "--sequences" => o.sequences = number("--sequences", it.next())?,
                "--seed" => o.seed = number("--seed", it.next())?,
                "--max-calls" => o.max_calls = number("--max-calls", it.next())?,
                "--spare" => o.spared.push(it.next().ok_or("--spare NAME")?.clone()),
                "--timeout" => o.timeout = Duration::from_secs_f64(number("--timeout", it.next())?),
                "-h" | "--help" => return Err(USAGE.into()),
                s if s.starts_with('-') => return Err(format!("unknown option {s}\n{USAGE}")),
                fmu => fmus.push(PathBuf::from(fmu)),
            }
        }
        if fmus.is_empty() {
            return Err(format!("no FMU given\n{USAGE}"));
        }
        if o.max_calls == 0 {
            return Err("--max-calls must be at least 1".into());
        }
        Ok((o, fmus))
    };
    let (o, fmus) = match parsed() {
        Ok(p) => p,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    println!(
        "fmu-fuzz: {} sequences per FMU, at most {} calls each, seed {}",
        o.sequences, o.max_calls, o.seed
    );
    let started = std::time::Instant::now();
    let outcomes: Vec<_> = fmus.iter().map(|f| campaign::fuzz(f, &o)).collect();
    print!("{}", campaign::table(&outcomes));
    println!("in {:.1} s", started.elapsed().as_secs_f64());
    let mut clean = true;
    for o in &outcomes {
        if let Some(f) = &o.failure {
            println!("\nFAILED {f}");
            clean = false;
        }
    }
    if clean {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
