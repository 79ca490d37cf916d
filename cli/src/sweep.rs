//! `pneutronic sweep SPEC.toml`: the runs of a sweep spec on this machine,
//! each row appended to sweep.csv (flushed) as it completes, so that an
//! interrupted sweep keeps its rows and `--resume` finishes it; then the
//! table sorted, sweep.parquet, sweep.json and the figures.

use std::io::IsTerminal;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use pneutronic::Error;
use pneutronic_sweep::{
    figures, missing_indices, run_indices, summarise, CsvRows, Spec, Status, Table,
};

use crate::interrupt;

/// Shown at the end of `pneutronic sweep --help`.
pub const AFTER_HELP: &str = "\
Rows: sweep.csv (appended as runs complete) and sweep.parquet, one per run: index, status \
(done, failed with the FMU's reason, error), reason, the sampled parameters, the figures. \
sweep.json: status counts, done rate, quantiles (NumPy's linear definition) overall and per \
parameter bin. Figures: PNG histograms and per-parameter plots.

Beyond one machine: the Python package runs the same spec on a Dask cluster, with the same \
table bit for bit: pneutronic.sweep(\"spec.toml\", client=Client(address)).";

#[derive(clap::Args)]
pub struct SweepArgs {
    /// The sweep spec (TOML: samples, seed, [[parameter]] laws, [figures], [run])
    spec: PathBuf,
    /// Runs at a time (threads); 0: one per core
    #[arg(long, default_value_t = 0)]
    jobs: usize,
    /// Where sweep.csv, sweep.parquet, sweep.json and the figures are written
    #[arg(long, default_value = "out/sweep")]
    output_dir: PathBuf,
    /// Keep the rows already in OUTPUT_DIR/sweep.csv and run only the missing indices
    #[arg(long)]
    resume: bool,
    /// Where FMU sources not found next to the system are looked up (default:
    /// the spec's fmu_dir, else dist)
    #[arg(long)]
    fmu_dir: Option<PathBuf>,
    /// No progress bar
    #[arg(long)]
    quiet: bool,
}

/// The rows a resumed sweep keeps: those of sweep.csv, if its columns are
/// the spec's.
fn previous_rows(spec: &Spec, csv: &Path) -> Result<Table, Error> {
    let expected = Table::new(spec);
    if !csv.is_file() {
        return Ok(expected);
    }
    let table = Table::read_csv(csv)?;
    if table.columns() != expected.columns() {
        return Err(Error::system(format!(
            "--resume: {} has the columns {}, the spec gives {}: it was written by another spec",
            csv.display(),
            table.columns().join(","),
            expected.columns().join(",")
        )));
    }
    Ok(Table {
        rows: table
            .rows
            .into_iter()
            .filter(|r| r.index < spec.samples)
            .collect(),
        ..expected
    })
}

fn progress_bar(total: u64, done: u64, quiet: bool) -> indicatif::ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(total);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} runs, eta {eta} {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_position(done);
    bar
}

/// Write `table` to `path` through a file beside it, so that an existing
/// sweep.csv is never left half-written.
fn replace_csv(table: &Table, path: &Path) -> Result<(), Error> {
    let part = path.with_extension("csv.part");
    table.write_csv(&part)?;
    std::fs::rename(&part, path).map_err(|e| Error::io(path, e))
}

pub fn sweep(args: SweepArgs) -> Result<bool, Error> {
    let mut spec = Spec::from_file(&args.spec)?;
    if let Some(dir) = args.fmu_dir {
        spec.set_fmu_dir(dir)?;
    }
    spec.check()?;
    let dir = &args.output_dir;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let csv = dir.join("sweep.csv");
    let previous = if args.resume {
        previous_rows(&spec, &csv)?
    } else {
        Table::new(&spec)
    };
    let missing = missing_indices(&spec, &previous.rows);
    // Rows as they come: on top of the kept ones (the file rewritten
    // without any row past `samples` or cut short), or a new file.
    replace_csv(&previous, &csv)?;
    let writer = Mutex::new(CsvRows::append_to(&csv, &previous)?);
    let write_error: Mutex<Option<Error>> = Mutex::new(None);
    let bar = progress_bar(spec.samples, previous.rows.len() as u64, args.quiet);
    let failures = AtomicU64::new(0);
    interrupt::install();
    let started = Instant::now();
    let new_rows = run_indices(&spec, &missing, args.jobs, |row| {
        let appended = match writer.lock() {
            Ok(mut w) => w.append(row),
            Err(_) => Err(Error::system("sweep.csv: a thread writing it panicked")),
        };
        if let Err(e) = appended {
            *write_error.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
            return ControlFlow::Break(());
        }
        if row.status != Status::Done {
            let n = failures.fetch_add(1, Ordering::Relaxed) + 1;
            bar.set_message(format!("({n} not done)"));
        }
        bar.inc(1);
        if interrupt::received() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })?;
    let wall = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    if let Some(e) = write_error.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    let ran = new_rows.len();
    let mut rows = previous.rows;
    rows.extend(new_rows);
    let table = Table::with_rows(&spec, rows);
    replace_csv(&table, &csv)?;
    table.write_parquet(&dir.join("sweep.parquet"))?;
    let summary = summarise(&table.rows);
    summary.write(&dir.join("sweep.json"))?;
    let drawn = figures::draw_all(&table, &summary, dir)?;
    let count = |s: &str| summary.all.status.get(s).copied().unwrap_or(0);
    eprintln!(
        "sweep: {} of {} runs in the table (done {}, failed {}, error {}){}; {ran} run now in \
         {wall:.1} s ({:.2} runs/s, {} jobs); results and {} figures in {}",
        table.rows.len(),
        spec.samples,
        count("done"),
        count("failed"),
        count("error"),
        summary
            .all
            .done_rate
            .map_or(String::new(), |r| format!(", positioning done rate {r:.3}")),
        ran as f64 / wall.max(1e-9),
        if args.jobs == 0 {
            "all cores".to_string()
        } else {
            args.jobs.to_string()
        },
        drawn.len(),
        dir.display()
    );
    if (table.rows.len() as u64) < spec.samples {
        eprintln!(
            "sweep: interrupted; {} runs missing: `pneutronic sweep {} --output-dir {} --resume` \
             runs them",
            spec.samples - table.rows.len() as u64,
            args.spec.display(),
            dir.display()
        );
        return Ok(false);
    }
    Ok(true)
}
