//! The sweep part of `cargo xtask bench`: runs per second of `pneutronic
//! sweep` with 1 and 2 jobs on a 20-run copy of systems/robustness.toml,
//! the two interleaved so that a change in the machine's load hits both.

use anyhow::{bail, Context, Result};
use std::path::Path;
use std::process::Command;

use crate::cmd;

/// Runs of the benchmark's spec.
const SAMPLES: u32 = 20;

/// The runs/s `pneutronic sweep` reports for its runs ("(2.62 runs/s,").
fn runs_per_second(stderr: &str) -> Option<f64> {
    let end = stderr.find(" runs/s")?;
    let start = stderr[..end].rfind('(')? + 1;
    stderr[start..end].parse().ok()
}

fn sweep(master: &Path, spec: &Path, fmu_dir: &Path, jobs: usize, out: &Path) -> Result<f64> {
    let mut command = Command::new(master);
    command
        .arg("sweep")
        .arg(spec)
        .args(["--quiet", "--jobs", &jobs.to_string(), "--fmu-dir"])
        .arg(fmu_dir)
        .arg("--output-dir")
        .arg(out);
    let output = command
        .output()
        .with_context(|| format!("could not start {}", master.display()))?;
    let stderr = String::from_utf8_lossy(&output.stderr);
    if !output.status.success() {
        bail!("`{}` failed: {stderr}", cmd::describe(&command));
    }
    runs_per_second(&stderr).with_context(|| format!("no runs/s in: {stderr}"))
}

/// Print the median runs/s of `repeats` sweeps with 1 and with 2 jobs.
pub fn table(root: &Path, master: &Path, repeats: usize, scratch: &Path) -> Result<()> {
    let shipped = root.join("systems/robustness.toml");
    let text = std::fs::read_to_string(&shipped)
        .with_context(|| format!("reading {}", shipped.display()))?;
    let Some(samples) = text.lines().find(|l| l.starts_with("samples = ")) else {
        bail!("{}: no `samples = ` line", shipped.display());
    };
    std::fs::create_dir_all(scratch)?;
    let spec = scratch.join("robustness-bench.toml");
    std::fs::write(
        &spec,
        text.replace(samples, &format!("samples = {SAMPLES}")),
    )?;
    let fmu_dir = root.join("dist");
    let mut rates: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    for _ in 0..repeats {
        for (k, jobs) in [1, 2].into_iter().enumerate() {
            let out = scratch.join(format!("sweep-{jobs}"));
            rates[k].push(sweep(master, &spec, &fmu_dir, jobs, &out)?);
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (one, two) = (median(&mut rates[0]), median(&mut rates[1]));
    println!(
        "\nsweep of systems/robustness.toml ({SAMPLES} runs), median of {repeats}\n\
         jobs  runs/s\n1     {one:>6.2}\n2     {two:>6.2}\nratio {:>6.2}",
        two / one
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rate_is_read_from_the_cli_s_line() {
        let line = "sweep: 20 of 20 runs in the table (done 20, failed 0, error 0); 20 run now in \
                    7.6 s (2.62 runs/s, 1 job); results and 12 figures in out";
        assert_eq!(runs_per_second(line), Some(2.62));
        assert_eq!(runs_per_second("sweep: no rate"), None);
    }
}
