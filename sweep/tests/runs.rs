//! Sweeps of the smallest system with a connection (a gain driving a lag):
//! rows independent of jobs and chunking, failures as rows, resume, the
//! range check, the table read back bit for bit.

#[path = "../../master/tests/common/mod.rs"]
mod common;

use std::ops::ControlFlow;
use std::path::Path;
use std::sync::Mutex;

use pneutronic_sweep::{missing_indices, run_indices, run_one, Row, Spec, Status, Table};

/// A spec of the gain-lag system in `dir` (stop 0.3 s, 0.01 s steps).
fn lag_spec(dir: &Path, extra: &str) -> Spec {
    let system = common::gain_lag_system(dir, 0.3);
    let text = format!(
        "system = \"{}\"\nsamples = 8\nseed = 42\n\
         [[parameter]]\nname = \"src.k\"\nuniform = [0.5, 2.0]\n\
         [[parameter]]\nname = \"lag1.tau\"\nvalues = [0.05, 0.2]\n\
         [[parameter]]\nname = \"lag1.k\"\nfollows = {{ parameter = \"src.k\", scale = 0.5, offset = 1.0 }}\n\
         [figures]\nfinal = [\"lag1.y\"]\nmax = [\"lag1.y\"]\nmin = [\"src.y\"]\n{extra}",
        system.display()
    );
    Spec::from_toml_str(&text, dir).unwrap()
}

fn go_on(_: &Row) -> ControlFlow<()> {
    ControlFlow::Continue(())
}

fn all_same_bits(a: &[Row], b: &[Row]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.same_bits(y))
}

#[test]
fn rows_do_not_depend_on_jobs_or_chunking() {
    if !common::packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let spec = lag_spec(dir.path(), "");
    spec.check().unwrap();
    let all: Vec<u64> = (0..spec.samples).collect();
    let one = run_indices(&spec, &all, 1, go_on).unwrap();
    let two = run_indices(&spec, &all, 2, go_on).unwrap();
    assert!(all_same_bits(&one, &two));
    // Two chunkings: halves, and odd/even indices, each run separately.
    let mut halves = run_indices(&spec, &all[4..], 2, go_on).unwrap();
    halves.extend(run_indices(&spec, &all[..4], 1, go_on).unwrap());
    halves.sort_by_key(|r| r.index);
    assert!(all_same_bits(&one, &halves));
    let odd: Vec<u64> = all.iter().copied().filter(|i| i % 2 == 1).collect();
    let mut interleaved = run_indices(&spec, &odd, 2, go_on).unwrap();
    interleaved.extend((0..8).step_by(2).map(|i| run_one(&spec, i)));
    interleaved.sort_by_key(|r| r.index);
    assert!(all_same_bits(&one, &interleaved));

    // The rows are real runs: every one done, the values as sampled, the
    // figures those of the lag (y -> k_lag * k_src * 1 with time constant
    // tau, from 0: after 0.3 s it has covered 1 - exp(-0.3 / tau) of the
    // way, within the coupling's one-step delay).
    for r in &one {
        assert_eq!(r.status, Status::Done, "{r:?}");
        assert_eq!(r.time_reached, Some(0.3));
        let k_src = r.parameter("src.k").unwrap();
        let tau = r.parameter("lag1.tau").unwrap();
        assert_eq!(r.parameter("lag1.k"), Some(1.0 + 0.5 * k_src));
        let y = r.figure("final:lag1.y").unwrap();
        let max = r.figure("max:lag1.y").unwrap();
        assert!(y > 0.0 && y <= max + 1e-15, "{r:?}");
        let gain_out = r.figure("min:src.y").unwrap();
        let steady = r.parameter("lag1.k").unwrap() * gain_out;
        let expected = steady * (1.0 - (-0.3f64 / tau).exp());
        let delayed = steady * (1.0 - (-(0.3f64 - 0.01) / tau).exp());
        assert!(
            y <= expected * (1.0 + 1e-6) && y >= delayed * (1.0 - 1e-6),
            "lag output {y} outside [{delayed}, {expected}] for tau {tau}"
        );
    }
}

#[test]
fn a_failing_run_is_a_row_with_its_reason_and_the_sweep_goes_on() {
    if !common::packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    // Every second run panics inside the lag at t = 0.15 s.
    let spec = lag_spec(
        dir.path(),
        "[[parameter]]\nname = \"lag1.panic_at\"\nvalues = [-1.0, 0.15]\n",
    );
    let rows = run_indices(&spec, &(0..8).collect::<Vec<_>>(), 2, go_on).unwrap();
    assert_eq!(rows.len(), 8);
    for r in &rows {
        if r.parameter("lag1.panic_at") == Some(0.15) {
            assert_eq!(r.status, Status::Failed, "{r:?}");
            let reason = r.reason.as_deref().unwrap();
            assert!(reason.contains("lag1"), "{reason}");
            assert!(r.time_reached.unwrap() < 0.15 + 1e-9, "{r:?}");
            assert!(r.figures.iter().all(|(_, v)| v.is_none()));
        } else {
            assert_eq!(r.status, Status::Done, "{r:?}");
        }
    }
    // A value the FMU refuses at set-up is an error row too.
    let spec = lag_spec(dir.path(), "[set]\n\"lag1.nonexistent\" = 1.0\n");
    let r = run_one(&spec, 0);
    assert_eq!(r.status, Status::Error);
    assert!(
        r.reason.as_deref().unwrap().contains("nonexistent"),
        "{r:?}"
    );
    assert_eq!(r.time_reached, None);
}

#[test]
fn out_of_range_values_are_refused_naming_the_range() {
    if !common::packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut spec = lag_spec(dir.path(), "");
    // tau is declared with min = 1e-9: a normal law around 0 leaves it.
    spec.parameters[1].law = pneutronic_sweep::Law::Normal { mean: 0.0, sd: 1.0 };
    let e = spec.check().unwrap_err().to_string();
    for part in ["lag1.tau", "declared range [1e-9, 1000000000.0]"] {
        assert!(e.contains(part), "'{part}' not in: {e}");
    }
    let mut spec = lag_spec(dir.path(), "");
    spec.parameters[0].name = "src.gain_typo".into();
    let e = spec.check().unwrap_err().to_string();
    assert!(e.contains("gain_typo"), "{e}");
}

#[test]
fn resume_runs_only_the_missing_rows() {
    if !common::packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let spec = lag_spec(dir.path(), "");
    // A sweep stopped after its third row.
    let seen = Mutex::new(0);
    let first = run_indices(&spec, &(0..8).collect::<Vec<_>>(), 1, |_| {
        let mut n = seen.lock().unwrap();
        *n += 1;
        if *n == 3 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })
    .unwrap();
    assert_eq!(first.len(), 3);
    let csv = dir.path().join("sweep.csv");
    Table::with_rows(&spec, first.clone())
        .write_csv(&csv)
        .unwrap();
    let written = Table::read_csv(&csv).unwrap();
    let missing = missing_indices(&spec, &written.rows);
    assert_eq!(missing.len(), 5);
    assert!(missing.iter().all(|i| !first.iter().any(|r| r.index == *i)));
    let ran = Mutex::new(Vec::new());
    let rest = run_indices(&spec, &missing, 2, |r| {
        ran.lock().unwrap().push(r.index);
        ControlFlow::Continue(())
    })
    .unwrap();
    let mut ran = ran.into_inner().unwrap();
    ran.sort();
    assert_eq!(ran, missing);
    let mut resumed = written.rows;
    resumed.extend(rest);
    resumed.sort_by_key(|r| r.index);
    let whole = run_indices(&spec, &(0..8).collect::<Vec<_>>(), 2, go_on).unwrap();
    assert!(all_same_bits(&resumed, &whole));
}

#[test]
fn csv_and_parquet_read_back_bit_for_bit() {
    if !common::packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let spec = lag_spec(
        dir.path(),
        "[[parameter]]\nname = \"lag1.panic_at\"\nvalues = [-1.0, 0.15]\n",
    );
    let mut table = Table::with_rows(
        &spec,
        run_indices(&spec, &(0..8).collect::<Vec<_>>(), 2, go_on).unwrap(),
    );
    // Values whose shortest text is long, tiny, huge, negative zero, and a
    // reason with the CSV's separators in it.
    table.rows[0].parameters[0].1 = 0.1 + 0.2;
    table.rows[1].parameters[0].1 = 5e-324;
    table.rows[2].parameters[0].1 = -0.0;
    table.rows[3].figures[0].1 = Some(1.7976931348623157e308);
    table.rows[4].reason = Some("a \"quoted\", two-line\nmessage".into());
    let (csv, parquet) = (
        dir.path().join("sweep.csv"),
        dir.path().join("sweep.parquet"),
    );
    table.write_csv(&csv).unwrap();
    table.write_parquet(&parquet).unwrap();
    let from_csv = Table::read_csv(&csv).unwrap();
    let from_parquet = Table::read_parquet(&parquet).unwrap();
    assert!(from_csv.same_bits(&table), "{from_csv:?}");
    assert!(from_parquet.same_bits(&table), "{from_parquet:?}");
    // A failed row's empty figures stay empty (null), not zero.
    assert!(table
        .rows
        .iter()
        .any(|r| r.figure("final:lag1.y").is_none()));
}
