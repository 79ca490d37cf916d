//! The recorded variables in memory hold exactly results.csv's rows.

mod common;

use common::*;
use pneutronic::observer::records::Column;
use pneutronic::{RunOptions, Simulation, SystemDescription};

/// A constant into two lags in a chain, 0.5 s at 10 ms, written in `dir`.
fn gain_lag_lag(dir: &std::path::Path) -> SystemDescription {
    let (lag, gain) = (fmu("lag"), fmu("gain"));
    let text = ssd(
        &[
            ("src", &gain, &[("offset", 1.0)]),
            ("lag1", &lag, &[("tau", 0.05)]),
            ("lag2", &lag, &[("tau", 0.03)]),
        ],
        &[("src.y", "lag1.u"), ("lag1.y", "lag2.u")],
        0.5,
        0.01,
    );
    SystemDescription::open(&write(dir, "s.ssd", &text)).unwrap()
}

#[test]
fn records_in_memory_are_the_rows_of_results_csv_to_the_bit() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let system = gain_lag_lag(dir.path());
    let out = dir.path().join("out");
    // A slow instance and rows every 3 steps (the stop time 50 steps on is
    // no multiple of 3: the last step is a row of its own): the rows and
    // the values held between a slow instance's step ends must agree.
    let options = RunOptions {
        output_dir: Some(out.clone()),
        output_interval: Some(0.03),
        step_multiples: vec![("lag2".into(), 5)],
        ..Default::default()
    };
    let mut sim = Simulation::new(&system, options).unwrap();
    sim.keep_records();
    let outcome = sim.run();
    assert!(outcome.error.is_none(), "{:?}", outcome.error);
    let records = outcome.records.expect("records were asked for");

    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "time");
    assert_eq!(
        header[1..],
        records
            .columns
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>()[..]
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // 0, 3, ..., 48 and 50.
    assert_eq!(rows.len(), 18);
    assert_eq!(records.time.len(), rows.len());
    let mut kinds = std::collections::BTreeSet::new();
    for (n, row) in rows.iter().enumerate() {
        let real = |text: &str| text.parse::<f64>().unwrap().to_bits();
        assert_eq!(real(row[0]), records.time[n].to_bits(), "time of row {n}");
        for (k, column) in records.values.iter().enumerate() {
            let (text, name) = (row[k + 1], &records.columns[k]);
            match column {
                Column::Real(v) => {
                    kinds.insert("Real");
                    assert_eq!(real(text), v[n].to_bits(), "{name} in row {n}");
                }
                Column::Integer(v) => {
                    kinds.insert("Integer");
                    assert_eq!(text.parse::<i32>().unwrap(), v[n], "{name} in row {n}");
                }
                Column::Boolean(v) => {
                    kinds.insert("Boolean");
                    assert_eq!(text, if v[n] { "1" } else { "0" }, "{name} in row {n}");
                }
                Column::Text(v) => assert_eq!(text, format!("\"{}\"", v[n])),
            }
        }
    }
    // The lag has an Integer output besides its Reals: both kinds kept.
    assert!(
        kinds.contains("Real") && kinds.contains("Integer"),
        "{kinds:?}"
    );
    // The slow lag2 holds its start value until its first step ends (step
    // 5): the row at step 3 repeats the start; the row at step 6 holds the
    // value of step 5, which has moved (lag1 drives it from t = 0).
    let y2 = records.columns.iter().position(|c| c == "lag2.y").unwrap();
    let Column::Real(v) = &records.values[y2] else {
        unreachable!()
    };
    assert_eq!(
        v[1].to_bits(),
        v[0].to_bits(),
        "lag2.y held over steps 0..5"
    );
    assert_ne!(v[2], v[1], "lag2.y after its first step");
}

/// The trace a run keeps is the same whether it comes from results.csv's
/// samples (every point a row, every traced variable recorded) or from an
/// observer of its own (no output folder, or rows only every few steps).
#[test]
fn the_trace_from_results_csv_rows_is_the_trace_of_its_own_observer() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let system = gain_lag_lag(dir.path());
    let traced: Vec<String> = ["lag2.y", "src.y", "lag1.y"].map(String::from).to_vec();
    let run = |output_dir: Option<std::path::PathBuf>, output_interval: Option<f64>| {
        let options = RunOptions {
            output_dir,
            output_interval,
            // A slow instance: its values are held between its step ends
            // in both ways of keeping the trace.
            step_multiples: vec![("lag2".into(), 5)],
            ..Default::default()
        };
        let mut sim = Simulation::new(&system, options).unwrap();
        sim.trace(&traced).unwrap();
        let outcome = sim.run();
        assert!(outcome.error.is_none(), "{:?}", outcome.error);
        outcome.trace
    };
    let from_rows = run(Some(dir.path().join("every-step")), None);
    let own = run(None, None);
    let own_beside_sparse_rows = run(Some(dir.path().join("sparse")), Some(0.03));
    // 51 points, the traced columns in the order asked, lag2 held over
    // its five steps and rising.
    assert_eq!(from_rows.columns, traced);
    assert_eq!(from_rows.time.len(), 51);
    let lag2 = from_rows.column("lag2.y").unwrap();
    assert_eq!(lag2[1], lag2[4], "lag2 holds between its step ends");
    assert!(lag2[50] > lag2[5] && lag2[5] > 0.0, "{lag2:?}");
    for other in [&own, &own_beside_sparse_rows] {
        assert_eq!(other.columns, from_rows.columns);
        assert_eq!(other.time.len(), from_rows.time.len());
        let bits = |t: &pneutronic::Trace| -> Vec<Vec<u64>> {
            std::iter::once(&t.time)
                .chain(&t.values)
                .map(|v| v.iter().map(|x| x.to_bits()).collect())
                .collect()
        };
        assert_eq!(bits(other), bits(&from_rows));
    }
}
