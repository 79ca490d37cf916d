//! The operating-range part of `cargo xtask run`: the full factorial of
//! `systems/range.toml` (load mass x supply) run by `pneutronic sweep`,
//! and its table appended to the report as a section of its own.

use anyhow::{bail, Context, Result};
use std::fmt::Write as _;
use std::path::Path;

use crate::cmd;

/// The targets the table is counted against: at most 5 trials, the
/// paper's gross error (0.2 mm, section 4) and one transducer count
/// (0.025 mm) of final error.
const MAX_TRIALS: f64 = 5.0;
const GROSS_TARGET_M: f64 = 0.2e-3;
const FINAL_TARGET_M: f64 = 0.025e-3;

/// Two jobs: the machine the main job runs on has two cores.
const JOBS: &str = "2";

/// Run the range sweep into `out/range` and append its section to
/// `out/report.md`.
pub fn run(root: &Path, out: &Path) -> Result<()> {
    let dir = out.join("range");
    cmd::run(
        cmd::release_cli("sweep")
            .args([
                "systems/range.toml",
                "--quiet",
                "--jobs",
                JOBS,
                "--output-dir",
            ])
            .arg(&dir)
            .current_dir(root),
    )?;
    let csv = std::fs::read_to_string(dir.join("sweep.csv"))
        .with_context(|| format!("reading {}", dir.join("sweep.csv").display()))?;
    let section = section(&csv)?;
    let report = out.join("report.md");
    let mut text = std::fs::read_to_string(&report)
        .with_context(|| format!("reading {}", report.display()))?;
    text.push_str(&section);
    std::fs::write(&report, text).with_context(|| format!("writing {}", report.display()))?;
    eprintln!(
        "xtask: the operating range appended to {}",
        report.display()
    );
    Ok(())
}

/// One run of the grid, as sweep.csv has it.
#[derive(Debug, Clone, PartialEq)]
struct Setting {
    mass_kg: f64,
    supply_pa: f64,
    status: String,
    done: bool,
    trials: Option<f64>,
    gross_m: Option<f64>,
    final_m: Option<f64>,
    final_measured_m: Option<f64>,
    time_to_done_s: Option<f64>,
}

fn settings(csv_text: &str) -> Result<Vec<Setting>> {
    let mut reader = csv::Reader::from_reader(csv_text.as_bytes());
    let header = reader.headers()?.clone();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .with_context(|| format!("sweep.csv has no column `{name}`"))
    };
    let (mass, supply, status, done, trials, gross, fin, fin_measured, time) = (
        column("mpl.m_r")?,
        column("mpl.P_a")?,
        column("status")?,
        column("positioning:done")?,
        column("positioning:trials")?,
        column("positioning:gross_error_m")?,
        column("positioning:final_error_m")?,
        column("positioning:final_error_measured_m")?,
        column("positioning:time_to_done_s")?,
    );
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record?;
        let number = |i: usize| -> Result<Option<f64>> {
            let field = record.get(i).unwrap_or("");
            if field.is_empty() {
                return Ok(None);
            }
            field
                .parse::<f64>()
                .map(Some)
                .with_context(|| format!("`{field}` in column `{}` is no number", &header[i]))
        };
        let required = |i: usize| -> Result<f64> {
            number(i)?.with_context(|| format!("an empty `{}`", &header[i]))
        };
        rows.push(Setting {
            mass_kg: required(mass)?,
            supply_pa: required(supply)?,
            status: record.get(status).unwrap_or("").to_string(),
            done: number(done)? == Some(1.0),
            trials: number(trials)?,
            gross_m: number(gross)?.map(f64::abs),
            final_m: number(fin)?.map(f64::abs),
            final_measured_m: number(fin_measured)?.map(f64::abs),
            time_to_done_s: number(time)?,
        });
    }
    if rows.is_empty() {
        bail!("sweep.csv holds no runs");
    }
    Ok(rows)
}

fn mm(x: Option<f64>) -> String {
    x.map_or_else(|| "-".into(), |m| format!("{:.3}", m * 1e3))
}

/// At or under a target, with room for the decimal text of sweep.csv.
fn within(x: Option<f64>, target: f64) -> bool {
    x.is_some_and(|x| x <= target * (1.0 + 1e-9))
}

/// The report's section: the table and how many settings meet each target.
fn section(csv_text: &str) -> Result<String> {
    let rows = settings(csv_text)?;
    let mut s = String::new();
    writeln!(s, "\n## The operating range: load mass x supply\n")?;
    writeln!(
        s,
        "`pneutronic sweep systems/range.toml` (full factorial, the paper experiment, the \
         controller at its nominal settings, each run cut at 8 s): the paper claims loads of \
         1-10 kg. Errors are the true load position's; \"measured\" is the transducer's.\n"
    )?;
    writeln!(
        s,
        "| m_r [kg] | supply [bar abs] | end | trials | gross [mm] | final [mm] | final measured [mm] | time to done [s] |"
    )?;
    writeln!(s, "|---|---|---|---|---|---|---|---|")?;
    for r in &rows {
        let end = match (r.status.as_str(), r.done) {
            ("done", true) => "done".to_string(),
            ("done", false) => "not done".to_string(),
            (other, _) => other.to_string(),
        };
        writeln!(
            s,
            "| {} | {} | {end} | {} | {} | {} | {} | {} |",
            r.mass_kg,
            r.supply_pa / 1e5,
            r.trials.map_or_else(|| "-".into(), |t| format!("{t}")),
            mm(r.gross_m),
            mm(r.final_m),
            mm(r.final_measured_m),
            r.time_to_done_s
                .map_or_else(|| "-".into(), |t| format!("{t:.3}")),
        )?;
    }
    let n = rows.len();
    let count = |f: &dyn Fn(&Setting) -> bool| rows.iter().filter(|r| f(r)).count();
    let done = count(&|r| r.done);
    let trials = count(&|r| r.done && r.trials.is_some_and(|t| t <= MAX_TRIALS));
    let gross = count(&|r| r.done && within(r.gross_m, GROSS_TARGET_M));
    let fin = count(&|r| r.done && within(r.final_m, FINAL_TARGET_M));
    writeln!(s)?;
    writeln!(s, "- Done: {done} of {n}")?;
    writeln!(s, "- Done in at most {MAX_TRIALS} trials: {trials} of {n}")?;
    writeln!(
        s,
        "- gross error at most {} mm: {gross} of {n} ({:.0} %)",
        GROSS_TARGET_M * 1e3,
        100.0 * gross as f64 / n as f64
    )?;
    writeln!(
        s,
        "- final error at most {} mm (true position): {fin} of {n}",
        FINAL_TARGET_M * 1e3
    )?;
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str =
        "index,status,reason,time_reached,mpl.m_r,mpl.P_a,mpl.P1_start,mpl.P2_start,\
        positioning:done,positioning:failed,positioning:trials,positioning:gross_error_m,\
        positioning:final_error_m,positioning:final_error_measured_m,positioning:time_to_done_s";

    #[test]
    fn the_table_has_a_row_per_run_and_counts_each_target() {
        let csv = format!(
            "{HEADER}\n\
             0,done,,8,1,500000,500000,500000,1,0,4,0.0001,0.000009,0,2.5\n\
             1,done,,8,10,700000,700000,700000,1,0,7,-0.00035,0.000028,0.000025,5.2\n\
             2,done,,8,10,800000,800000,800000,0,0,10,,,,\n\
             3,failed,\"a reason, with a comma\",1.2,8,800000,800000,800000,,,,,,,\n"
        );
        let s = section(&csv).unwrap();
        assert!(
            s.contains("| 1 | 5 | done | 4 | 0.100 | 0.009 | 0.000 | 2.500 |"),
            "{s}"
        );
        // Errors are shown by size; a run not done has no figures.
        assert!(
            s.contains("| 10 | 7 | done | 7 | 0.350 | 0.028 | 0.025 | 5.200 |"),
            "{s}"
        );
        assert!(
            s.contains("| 10 | 8 | not done | 10 | - | - | - | - |"),
            "{s}"
        );
        assert!(s.contains("| 8 | 8 | failed | - |"), "{s}");
        assert!(s.contains("- Done: 2 of 4"), "{s}");
        assert!(s.contains("- Done in at most 5 trials: 1 of 4"), "{s}");
        assert!(
            s.contains("- gross error at most 0.2 mm: 1 of 4 (25 %)"),
            "{s}"
        );
        assert!(
            s.contains("- final error at most 0.025 mm (true position): 1 of 4"),
            "{s}"
        );
    }

    #[test]
    fn a_table_without_the_grids_columns_is_refused_by_name() {
        let err = section("index,status,mpl.m_r\n0,done,1\n").unwrap_err();
        assert!(err.to_string().contains("`mpl.P_a`"), "{err}");
        let err = section(&format!("{HEADER}\n")).unwrap_err();
        assert!(err.to_string().contains("no runs"), "{err}");
    }
}
