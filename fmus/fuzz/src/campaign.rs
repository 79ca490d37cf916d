//! The parent side: one child process per FMU, watched for crashes and
//! hangs, and the table of what was tried.

use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

#[derive(Debug, Clone)]
pub struct Options {
    /// This program (the child runs it with `child ...`).
    pub exe: PathBuf,
    pub sequences: u64,
    pub seed: u64,
    pub max_calls: usize,
    /// Variables never set (see [`crate::Spec::spared`]).
    pub spared: Vec<String>,
    /// The longest one sequence may take before it counts as a hang:
    /// generous, for a loaded machine and a debug build.
    pub timeout: Duration,
}

/// What happened to one FMU.
#[derive(Debug, Clone, Default)]
pub struct Outcome {
    pub fmu: String,
    pub sequences: u64,
    pub calls: u64,
    pub errors: u64,
    pub discards: u64,
    pub crashes: u32,
    pub hangs: u32,
    /// Broken invariants by kind (`NonFinite`, `TamperedAccepted`, ...).
    pub violations: Vec<String>,
    /// The seed, the failure and the replayed call sequence.
    pub failure: Option<String>,
}

impl Options {
    fn spec(&self, seed: u64) -> crate::Spec {
        crate::Spec {
            seed,
            max_calls: self.max_calls,
            spared: self.spared.clone(),
        }
    }
}

impl Outcome {
    pub fn clean(&self) -> bool {
        self.crashes == 0 && self.hangs == 0 && self.violations.is_empty() && self.failure.is_none()
    }

    fn count(&self, kind: &str) -> usize {
        self.violations
            .iter()
            .filter(|v| v.as_str() == kind)
            .count()
    }
}

pub fn fuzz(fmu: &Path, o: &Options) -> Outcome {
    let name = fmu.file_stem().map_or_else(
        || fmu.display().to_string(),
        |s| s.to_string_lossy().into_owned(),
    );
    let mut out = Outcome {
        fmu: name,
        ..Default::default()
    };
    let spawned = Command::new(&o.exe)
        .arg("child")
        .arg(fmu)
        .arg(o.sequences.to_string())
        .args(o.spec(o.seed).to_args())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn();
    let mut child = match spawned {
        Ok(c) => c,
        Err(e) => {
            out.failure = Some(format!("cannot start {}: {e}", o.exe.display()));
            return out;
        }
    };
    let stderr = keep_tail(child.stderr.take().expect("piped"));
    let (tx, rx) = mpsc::channel();
    let stdout = child.stdout.take().expect("piped");
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines() {
            let Ok(line) = line else { break };
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let mut current: Option<(u64, u64)> = None;
    let mut finished = false;
    loop {
        match rx.recv_timeout(o.timeout) {
            Ok(line) => {
                let mut words = line.splitn(5, ' ');
                match words.next() {
                    Some("begin") => {
                        let index = words.next().and_then(|w| w.parse().ok()).unwrap_or(0);
                        let seed = words.next().and_then(|w| w.parse().ok()).unwrap_or(0);
                        current = Some((index, seed));
                        out.sequences = index;
                    }
                    Some("violation") => {
                        let rest: Vec<&str> = line.splitn(9, ' ').collect();
                        let [_, _, seed, sequences, calls, errors, discards, kind, message] =
                            rest[..]
                        else {
                            continue;
                        };
                        let n = |s: &str| s.parse().unwrap_or(0);
                        (out.sequences, out.calls, out.errors, out.discards) =
                            (n(sequences), n(calls), n(errors), n(discards));
                        let (seed, kind) = (seed.to_string(), kind.to_string());
                        out.violations.push(kind.clone());
                        out.failure = Some(describe(o, fmu, &seed, &format!("{kind}: {message}")));
                    }
                    Some("done") => {
                        let n: Vec<u64> = words.filter_map(|w| w.parse().ok()).collect();
                        if let [s, c, e, d] = n[..] {
                            (out.sequences, out.calls, out.errors, out.discards) = (s, c, e, d);
                        }
                        finished = true;
                    }
                    _ => {}
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {
                let _ = child.kill();
                let _ = child.wait();
                out.hangs += 1;
                let seed = current.map_or("?".into(), |c| c.1.to_string());
                out.failure = Some(describe(
                    o,
                    fmu,
                    &seed,
                    &format!("hang: a sequence took longer than {:?}", o.timeout),
                ));
                return out;
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        }
    }
    let status = child.wait();
    let ended_well = matches!(&status, Ok(s) if s.success());
    if !finished && out.violations.is_empty() || !ended_well && out.violations.is_empty() {
        out.crashes += 1;
        let seed = current.map_or("?".into(), |c| c.1.to_string());
        let how = match &status {
            Ok(s) => describe_exit(s),
            Err(e) => format!("cannot wait for it: {e}"),
        };
        let tail = stderr.join().unwrap_or_default();
        out.failure = Some(describe(
            o,
            fmu,
            &seed,
            &format!("crash: the child {how}; its stderr ends with:\n{tail}"),
        ));
    }
    out
}

fn describe_exit(s: &std::process::ExitStatus) -> String {
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if let Some(sig) = s.signal() {
            return format!("was killed by signal {sig}");
        }
    }
    format!("exited with {s}")
}

/// The last few KiB a child wrote to stderr (a panic message, an abort).
fn keep_tail(mut r: impl Read + Send + 'static) -> std::thread::JoinHandle<String> {
    std::thread::spawn(move || {
        let mut all = Vec::new();
        let mut buf = [0u8; 4096];
        while let Ok(n) = r.read(&mut buf) {
            if n == 0 {
                break;
            }
            all.extend_from_slice(&buf[..n]);
            if all.len() > 16384 {
                all.drain(..all.len() - 8192);
            }
        }
        String::from_utf8_lossy(&all).into_owned()
    })
}

/// The failure with its seed, how to replay it, and the replayed calls.
fn describe(o: &Options, fmu: &Path, seed: &str, what: &str) -> String {
    let mut text = format!(
        "{}: {what}\n  seed {seed}; replay: {} replay {} {seed} {} {}\n",
        fmu.display(),
        o.exe.display(),
        fmu.display(),
        o.max_calls,
        o.spared.join(",")
    );
    if let Ok(seed) = seed.parse::<u64>() {
        text.push_str(&replayed(o, fmu, seed));
    }
    text
}

/// The call sequence of `seed`, run again in a child of its own.
fn replayed(o: &Options, fmu: &Path, seed: u64) -> String {
    let child = Command::new(&o.exe)
        .arg("replay")
        .arg(fmu)
        .args(o.spec(seed).to_args())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn();
    let Ok(mut child) = child else {
        return "  (the replay could not be started)\n".into();
    };
    let stdout = keep_tail(child.stdout.take().expect("piped"));
    let stderr = keep_tail(child.stderr.take().expect("piped"));
    let deadline = std::time::Instant::now() + o.timeout;
    loop {
        match child.try_wait() {
            Ok(Some(_)) => break,
            Ok(None) if std::time::Instant::now() < deadline => {
                std::thread::sleep(Duration::from_millis(20))
            }
            _ => {
                let _ = child.kill();
                let _ = child.wait();
                break;
            }
        }
    }
    let calls = stdout.join().unwrap_or_default();
    let lines: Vec<&str> = calls.lines().collect();
    let tail = &lines[lines.len().saturating_sub(60)..];
    format!(
        "  the sequence ({} lines, the last {} shown):\n    {}\n  {}",
        lines.len(),
        tail.len(),
        tail.join("\n    "),
        stderr.join().unwrap_or_default().trim()
    )
}

/// The table of a campaign, one row per FMU.
pub fn table(outcomes: &[Outcome]) -> String {
    let mut t = format!(
        "{:<12} {:>10} {:>12} {:>10} {:>9} {:>7} {:>5} {:>12} {:>9} {:>11} {:>6}\n",
        "FMU",
        "sequences",
        "calls",
        "fmi2Error",
        "Discard",
        "crashes",
        "hangs",
        "NaN under OK",
        "tampered",
        "wrong state",
        "Fatal"
    );
    for o in outcomes {
        t.push_str(&format!(
            "{:<12} {:>10} {:>12} {:>10} {:>9} {:>7} {:>5} {:>12} {:>9} {:>11} {:>6}\n",
            o.fmu,
            o.sequences,
            o.calls,
            o.errors,
            o.discards,
            o.crashes,
            o.hangs,
            o.count("NonFinite"),
            o.count("TamperedAccepted"),
            o.count("WrongStateAccepted"),
            o.count("Fatal"),
        ));
    }
    t
}
