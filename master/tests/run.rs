//! Running real FMUs: results, summary, failures mid-run, SSP archives.

mod common;

use common::*;
use pneutronic::import::InstanceOptions;
use pneutronic::system::write::{to_ssd, write_ssp};
use pneutronic::{Algorithm, Error, RunOptions, Simulation, SystemDescription};

fn chain(dir: &std::path::Path) -> SystemDescription {
    let (lag, gain) = (fmu("lag"), fmu("gain"));
    let text = ssd(
        &[
            ("src", &gain, &[("offset", 1.0)]),
            ("lag1", &lag, &[("tau", 0.05)]),
            ("lag2", &lag, &[]),
        ],
        &[("src.y", "lag1.u"), ("lag1.y", "lag2.u")],
        1.0,
        0.01,
    );
    SystemDescription::open(&write(dir, "chain.ssd", &text)).unwrap()
}

fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    (
        header,
        lines
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect(),
    )
}

#[test]
fn a_chain_runs_to_the_stop_time_with_results_and_summary() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let options = RunOptions {
        output_dir: Some(out.clone()),
        sets: vec![("lag2.tau".into(), "0.2".into())],
        ..Default::default()
    };
    let outcome = Simulation::new(&chain(dir.path()), options).unwrap().run();
    assert!(outcome.error.is_none(), "{:?}", outcome.error);
    let (header, rows) = read_csv(&out.join("results.csv"));
    assert_eq!(header[..3], ["time", "src.y", "lag1.y"]);
    assert_eq!(rows.len(), 101);
    // Time is t0 + n·h exactly, not a sum of steps.
    for (n, r) in rows.iter().enumerate() {
        assert_eq!(r[0], n as f64 * 0.01);
    }
    // Gauss-Seidel: lag1 sees src.y = 1 from t = 0; closed form of the lag
    // with the inline tau = 0.05.
    let y1 = header.iter().position(|h| h == "lag1.y").unwrap();
    for r in &rows {
        assert!(
            (r[y1] - (1.0 - (-r[0] / 0.05f64).exp())).abs() < 1e-5,
            "t = {}: {}",
            r[0],
            r[y1]
        );
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "ok");
    assert_eq!(summary["time_reached"], 1.0);
    assert_eq!(summary["steps"], 100);
    assert_eq!(summary["algorithm"], "gauss-seidel");
    for i in summary["instances"].as_array().unwrap() {
        assert_eq!(i["do_step_calls"], 100);
        assert!(i["do_step_time_s"].as_f64().unwrap() > 0.0);
        assert_eq!(i["cleanup"], "terminated and freed");
    }
}

#[test]
fn output_interval_and_selected_variables() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let options = RunOptions {
        output_dir: Some(out.clone()),
        output_interval: Some(0.1),
        record: Some(vec!["lag2.y".into(), "lag1.crossings".into()]),
        algorithm: Some(Algorithm::Jacobi),
        ..Default::default()
    };
    let outcome = Simulation::new(&chain(dir.path()), options).unwrap().run();
    assert!(outcome.error.is_none());
    let (header, rows) = read_csv(&out.join("results.csv"));
    assert_eq!(header, ["time", "lag2.y", "lag1.crossings"]);
    assert_eq!(rows.len(), 11);
    assert!((rows[10][0] - 1.0).abs() < 1e-12);
}

#[test]
fn an_fmu_panic_mid_run_ends_the_run_cleanly_and_keeps_the_rows() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let options = RunOptions {
        output_dir: Some(out.clone()),
        sets: vec![("lag1.panic_at".into(), "0.5".into())],
        instance: InstanceOptions {
            debug_logging: true,
            ..Default::default()
        },
        ..Default::default()
    };
    let outcome = Simulation::new(&chain(dir.path()), options).unwrap().run();
    let Some(Error::Call {
        instance,
        function,
        status,
        time,
        log,
        ..
    }) = &outcome.error
    else {
        panic!("expected an FMI call error, got {:?}", outcome.error)
    };
    assert_eq!(
        (instance.as_str(), *function, *status),
        ("lag1", "fmi2DoStep", "fmi2Fatal")
    );
    assert!((time.unwrap() - 0.49).abs() < 1e-12, "{time:?}");
    assert!(
        log.iter()
            .any(|l| l.message.contains("deliberate panic: panic_at = 0.5")),
        "{log:?}"
    );
    let message = outcome.error.as_ref().unwrap().to_string();
    assert!(
        message.contains("instance lag1: fmi2DoStep returned fmi2Fatal at t = 0.49"),
        "{message}"
    );
    assert!(
        message.contains("deliberate panic"),
        "the FMU's own line is in the message: {message}"
    );
    // Rows up to the last good communication point are on disk.
    let (_, rows) = read_csv(&out.join("results.csv"));
    assert_eq!(rows.len(), 50);
    assert!((rows.last().unwrap()[0] - 0.49).abs() < 1e-12);
    let summary = &outcome.summary;
    assert_eq!(summary.status, "error");
    assert!((summary.time_reached - 0.49).abs() < 1e-12);
    let cleanup: Vec<_> = summary
        .instances
        .iter()
        .map(|i| (i.name.as_str(), i.cleanup.as_str()))
        .collect();
    assert_eq!(
        cleanup,
        [
            ("src", "terminated and freed"),
            ("lag1", "abandoned without further calls (fmi2Fatal)"),
            ("lag2", "terminated and freed")
        ]
    );
    // The healthy FMUs confirm it from their side (debug log of each call).
    for (name, lines) in &outcome.logs {
        if name != "lag1" {
            assert!(
                lines.iter().any(|l| l.message.contains("fmi2Terminate")),
                "{name}: {lines:?}"
            );
        }
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["status"], "error");
    assert!(json["error"].as_str().unwrap().contains("fmi2Fatal"));
}

/// The chain with lag2 asking to end at t = 0.305 (its `discard_at`: fmi2Discard
/// with fmi2Terminated = true, fmi2LastSuccessfulTime = 0.305), run with
/// `isolate` (a worker process per instance) or in process.
fn run_terminating(
    dir: &std::path::Path,
    isolate: bool,
) -> (pneutronic::Outcome, std::path::PathBuf) {
    let out = dir.join(if isolate { "isolated" } else { "in-process" });
    let options = RunOptions {
        sets: vec![("lag2.discard_at".into(), "0.305".into())],
        output_dir: Some(out.clone()),
        isolate: isolate.then(|| pneutronic::simulator::isolated::IsolationOptions {
            worker: Some(env!("CARGO_BIN_EXE_pneutronic-fmu-worker").into()),
            ..Default::default()
        }),
        ..Default::default()
    };
    (Simulation::new(&chain(dir), options).unwrap().run(), out)
}

#[test]
fn an_fmu_that_asks_to_end_ends_the_run_normally_at_its_last_successful_time() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for isolate in [false, true] {
        let (outcome, out) = run_terminating(dir.path(), isolate);
        assert!(outcome.error.is_none(), "{:?}", outcome.error);
        let t = outcome.terminated.clone().expect("lag2 ended the run");
        assert_eq!((t.instance.as_str(), t.time), ("lag2", 0.305));
        assert_eq!(t.to_string(), "terminated by instance lag2 at t = 0.305");
        let summary = &outcome.summary;
        assert_eq!(summary.status, "terminated");
        assert_eq!(summary.time_reached, 0.305);
        assert_eq!(summary.steps, 30, "the step from 0.3 did not complete");
        // Every instance ended: lag2 too, whose step was discarded.
        assert!(
            summary
                .instances
                .iter()
                .all(|i| i.cleanup.starts_with("terminated and freed")),
            "{:?}",
            summary.instances
        );
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(json["status"], "terminated");
        assert_eq!(
            json["terminated"],
            "terminated by instance lag2 at t = 0.305"
        );
        assert!(json["error"].is_null());
        // The rows at 0, 0.01, ..., 0.3, then one at 0.305.
        let (header, rows) = read_csv(&out.join("results.csv"));
        assert_eq!(rows.len(), 32);
        let (before, last) = (&rows[30], &rows[31]);
        assert_eq!((before[0], last[0]), (0.3, 0.305));
        // lag2 (tau 0.1, k 1) integrated for the 5 ms it did: in
        // Gauss-Seidel order it holds lag1's output of the step (lag1
        // has stepped to 0.31, and the last row shows lag1 there), so
        // y2(0.305) = u + (y2(0.3) - u) exp(-0.005 / 0.1). A row of lag2 at
        // 0.3 (nothing done) or at 0.31 (a whole step) is 4e-4 away.
        let col = |name: &str| header.iter().position(|h| h == name).unwrap();
        let u = last[col("lag1.y")];
        let exact = u + (before[col("lag2.y")] - u) * (-0.05f64).exp();
        assert!(
            (last[col("lag2.y")] - exact).abs() < 1e-7,
            "lag2.y(0.305) = {}, closed form {exact}",
            last[col("lag2.y")]
        );
    }
}

#[test]
fn a_parameter_refused_by_the_fmu_is_named() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let options = RunOptions {
        sets: vec![("lag1.tau".into(), "-1".into())],
        ..Default::default()
    };
    let outcome = Simulation::new(&chain(dir.path()), options).unwrap().run();
    let message = outcome.error.unwrap().to_string();
    assert!(message.contains("instance lag1: fmi2SetReal returned fmi2Error: setting lag1.tau = -1 before initialization"), "{message}");
    assert!(
        message.contains("'tau' = -1 is below its min"),
        "the FMU's line: {message}"
    );
    assert!(outcome
        .summary
        .instances
        .iter()
        .all(|i| i.cleanup == "freed"));
}

#[test]
fn an_ssp_archive_with_ssv_files_runs_like_its_ssd() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (lag, gain) = (fmu("lag"), fmu("gain"));
    let ssv = r#"<?xml version="1.0"?><ssv:ParameterSet version="1.0" name="l" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"><ssv:Parameters><ssv:Parameter name="tau"><ssv:Real value="0.05"/></ssv:Parameter></ssv:Parameters></ssv:ParameterSet>"#;
    let text = ssd(
        &[("src", std::path::Path::new("resources/gain.fmu"), &[("offset", 1.0)]), ("lag1", std::path::Path::new("resources/lag.fmu"), &[])],
        &[("src.y", "lag1.u")],
        0.5,
        0.01,
    )
    .replacen(
        r#"source="resources/lag.fmu">"#,
        r#"source="resources/lag.fmu"><ssd:ParameterBindings><ssd:ParameterBinding source="resources/lag1.ssv"/></ssd:ParameterBindings>"#,
        1,
    );
    let ssv_path = write(dir.path(), "lag1.ssv", ssv);
    let ssp = dir.path().join("chain.ssp");
    write_ssp(
        &ssp,
        &text,
        &[
            ("resources/gain.fmu".into(), &gain),
            ("resources/lag.fmu".into(), &lag),
            ("resources/lag1.ssv".into(), &ssv_path),
        ],
    )
    .unwrap();
    let system = SystemDescription::open(&ssp).unwrap();
    assert_eq!(system.component("lag1").unwrap().parameters[0].name, "tau");
    let out = dir.path().join("out");
    let outcome = Simulation::new(
        &system,
        RunOptions {
            output_dir: Some(out.clone()),
            ..Default::default()
        },
    )
    .unwrap()
    .run();
    assert!(outcome.error.is_none(), "{:?}", outcome.error);
    let (header, rows) = read_csv(&out.join("results.csv"));
    let y = header.iter().position(|h| h == "lag1.y").unwrap();
    let last = rows.last().unwrap();
    assert!(
        (last[y] - (1.0 - (-0.5f64 / 0.05).exp())).abs() < 1e-5,
        "the .ssv tau = 0.05 was applied: {}",
        last[y]
    );
}

#[test]
fn the_writer_and_reader_round_trip() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut original = chain(dir.path());
    original.components[1].step_multiple = 2;
    original.components[1].sample_period = Some("tau".into());
    original.components[2].sample_period = Some("0.02".into());
    original.components[2].tolerance = Some(1e-9);
    original.experiment.algorithm = Some("jacobi".into());
    original.components[2]
        .connectors
        .push(pneutronic::system::Connector {
            name: "u".into(),
            kind: "input".into(),
            type_name: Some("Real".into()),
        });
    let text = to_ssd(&original);
    let mut back = pneutronic::system::ssd::read_ssd(&text, dir.path(), "round trip").unwrap();
    // Only where a value came from differs.
    for c in back
        .components
        .iter_mut()
        .chain(original.components.iter_mut())
    {
        c.parameters.iter_mut().for_each(|p| p.origin.clear());
    }
    assert_eq!(back.components, original.components);
    assert_eq!(back.connections, original.connections);
    assert_eq!(back.experiment, original.experiment);
}

#[test]
fn the_embedded_paper_system_has_the_fixed_interface() {
    let s = SystemDescription::positioning(std::path::Path::new("dist")).unwrap();
    let names: Vec<_> = s.components.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["bec", "dpa", "dpf", "mpl", "sep"]);
    let links: Vec<String> = s.connections.iter().map(|c| c.to_string()).collect();
    for expected in [
        "bec.u1 -> dpa.u1",
        "bec.u2 -> dpa.u2",
        "bec.u3 -> dpf.u1",
        "bec.u_a -> sep.u",
        "dpa.section_supply_1 -> mpl.section_supply_1",
        "dpa.section_1_exhaust -> mpl.section_1_exhaust",
        "dpa.section_supply_2 -> mpl.section_supply_2",
        "dpa.section_2_exhaust -> mpl.section_2_exhaust",
        "dpf.opening -> mpl.brake_opening",
        "mpl.y -> sep.y_base",
        "mpl.a -> sep.a_base",
        "sep.y_load -> bec.y",
    ] {
        assert!(links.contains(&expected.to_string()), "missing {expected}");
    }
    assert_eq!(links.len(), 12);
    // The controller's samples are communication points of `adaptive`.
    assert_eq!(
        s.component("bec").unwrap().sample_period.as_deref(),
        Some("T_s")
    );
    let dpf = s.component("dpf").unwrap();
    assert_eq!(dpf.parameters[0].name, "configuration");
    assert_eq!(
        dpf.parameters[0].value,
        pneutronic::system::Value::Integer(1)
    );
    assert_eq!(
        s.component("dpa").unwrap().source,
        s.component("dpf").unwrap().source,
        "two instances of one valve FMU"
    );
    assert_eq!(s.experiment.step_size, Some(1e-3));
}

#[test]
fn fmu_log_lines_go_to_the_callers_sink_and_observers_see_every_point() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    use pneutronic::execution::End;
    use pneutronic::import::{LogLine, LogSink};
    use pneutronic::observer::{Observer, Point, Values};
    use std::sync::{Arc, Mutex};

    /// Counts points and remembers how the run ended.
    struct Count(Arc<Mutex<(u64, Option<u64>)>>);
    impl Observer for Count {
        fn communication_point(&mut self, _p: Point, _v: &mut dyn Values) -> Result<(), Error> {
            self.0.lock().unwrap().0 += 1;
            Ok(())
        }
        fn finished(&mut self, end: &End) -> Result<(), Error> {
            self.0.lock().unwrap().1 = Some(end.steps);
            Ok(())
        }
    }

    let dir = tempfile::tempdir().unwrap();
    let lines: Arc<Mutex<Vec<(String, LogLine)>>> = Arc::default();
    let seen = lines.clone();
    let options = RunOptions {
        sets: vec![("lag2.discard_at".into(), "0.305".into())],
        instance: InstanceOptions {
            sink: Some(LogSink::new(move |i, l| {
                seen.lock().unwrap().push((i.to_string(), l.clone()))
            })),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut sim = Simulation::new(&chain(dir.path()), options).unwrap();
    let count = Arc::new(Mutex::new((0, None)));
    sim.observe(Box::new(Count(count.clone())));
    let outcome = sim.run();
    assert!(outcome.terminated.is_some(), "{:?}", outcome.error);
    // Points 0 ..= 30, then the final one where lag2 asked to end, in the
    // 31st step.
    assert_eq!(*count.lock().unwrap(), (32, Some(30)));
    let lines = lines.lock().unwrap();
    assert!(
        lines
            .iter()
            .any(|(i, l)| i == "lag2" && l.message.contains("discard_at = 0.305 reached")),
        "{lines:?}"
    );
    assert!(
        lines.iter().all(|(_, l)| l.status != "fmi2OK"),
        "debug lines only when asked: {lines:?}"
    );
}

#[test]
fn a_per_instance_tolerance_must_name_an_instance() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let options = RunOptions {
        instance_tolerances: [("lag3".to_string(), 1e-6)].into(),
        ..Default::default()
    };
    let e = Simulation::new(&chain(dir.path()), options).err().unwrap();
    assert_eq!(
        e.to_string(),
        "tolerance of instance lag3: no instance called 'lag3' (instances: src, lag1, lag2)"
    );
    let options = RunOptions {
        instance_tolerances: [("lag2".to_string(), 1e-6)].into(),
        ..Default::default()
    };
    let sim = Simulation::new(&chain(dir.path()), options).unwrap();
    // lag declares 1e-8 in its DefaultExperiment, gain no tolerance.
    assert_eq!(sim.tolerances, [None, Some(1e-8), Some(1e-6)]);
}

/// A component's `tolerance` annotation stands over its FMU's
/// DefaultExperiment tolerance and under the user's.
#[test]
fn a_components_tolerance_in_the_system_is_its_default() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut system = chain(dir.path());
    system.components[1].tolerance = Some(1e-10);
    system.components[0].tolerance = Some(1e-5);
    let sim = Simulation::new(&system, RunOptions::default()).unwrap();
    // lag2 keeps its FMU's 1e-8.
    assert_eq!(sim.tolerances, [Some(1e-5), Some(1e-10), Some(1e-8)]);
    let options = RunOptions {
        tolerance: Some(1e-6),
        instance_tolerances: [("lag1".to_string(), 1e-7)].into(),
        ..Default::default()
    };
    let sim = Simulation::new(&system, options).unwrap();
    assert_eq!(sim.tolerances, [Some(1e-6), Some(1e-7), Some(1e-6)]);

    // Read from the annotation; a tolerance that is not > 0 is refused.
    let text = to_ssd(&system);
    assert!(text.contains(r#"<Component tolerance="1e-10"/>"#), "{text}");
    let back = pneutronic::system::ssd::read_ssd(&text, dir.path(), "written").unwrap();
    assert_eq!(back.components[1].tolerance, Some(1e-10));
    let bad = text.replace(r#"tolerance="1e-10""#, r#"tolerance="-1""#);
    let e = pneutronic::system::ssd::read_ssd(&bad, dir.path(), "bad.ssd").unwrap_err();
    assert_eq!(
        e.to_string(),
        "bad.ssd: component lag1: tolerance -1: must be a finite number > 0"
    );
}

#[test]
fn every_algorithm_is_chosen_by_its_name_in_the_ssd_annotation() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for algorithm in Algorithm::ALL {
        let mut system = chain(dir.path());
        system.experiment.algorithm = Some(algorithm.name().into());
        let sim = Simulation::new(&system, RunOptions::default()).unwrap();
        assert_eq!(sim.algorithm, algorithm);
        let outcome = sim.run();
        assert!(
            outcome.error.is_none(),
            "{}: {:?}",
            algorithm.name(),
            outcome.error
        );
        assert_eq!(outcome.summary.algorithm, algorithm.name());
        assert_eq!(outcome.summary.time_reached, 1.0);
    }
    let mut system = chain(dir.path());
    system.experiment.algorithm = Some("newton".into());
    let e = Simulation::new(&system, RunOptions::default())
        .err()
        .expect("an unknown name is refused")
        .to_string();
    assert!(
        e.contains("unknown algorithm 'newton'")
            && Algorithm::ALL.iter().all(|a| e.contains(a.name())),
        "{e}"
    );
}

#[test]
fn an_input_file_drives_unconnected_inputs_sampled_at_each_communication_point() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    // src.u ramps from 0 to 1 over the run; src.k (tunable) steps to 2 at 0.5.
    let table = write(
        dir.path(),
        "in.csv",
        "time,src.u,src.k\n0,0,1\n0.5,0.5,1\n0.5,0.5,2\n1,1,2\n",
    );
    let options = RunOptions {
        input: Some(table),
        output_dir: Some(out.clone()),
        ..Default::default()
    };
    let sim = Simulation::new(&chain(dir.path()), options).unwrap();
    assert!(
        !sim.warnings.iter().any(|w| w.contains("src.u")),
        "the file gives src.u its values: {:?}",
        sim.warnings
    );
    let outcome = sim.run();
    assert!(outcome.error.is_none(), "{:?}", outcome.error);
    let (header, rows) = read_csv(&out.join("results.csv"));
    let y = header.iter().position(|h| h == "src.y").unwrap();
    // The gain's y after the step from t is k(t) u(t) + offset (1 in the
    // chain), the inputs as the file has them at t and held over the step.
    assert_eq!(rows[0][y], 1.0, "u(0) = 0 set before initialization");
    for (n, row) in rows.iter().enumerate().skip(1) {
        let t = (n - 1) as f64 * 0.01;
        let k = if t >= 0.5 - 1e-12 { 2.0 } else { 1.0 };
        let expected = k * t + 1.0;
        assert!(
            (row[y] - expected).abs() < 1e-12,
            "row {n}: src.y = {}, expected {expected}",
            row[y]
        );
    }
}

#[test]
fn an_input_file_naming_a_connected_input_is_refused() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let table = write(dir.path(), "in.csv", "time,lag1.u\n0,1\n");
    let options = RunOptions {
        input: Some(table.clone()),
        ..Default::default()
    };
    let e = Simulation::new(&chain(dir.path()), options).err().unwrap();
    assert_eq!(
        e.to_string(),
        format!(
            "input file {}, column 'lag1.u': lag1.u is connected; a connected input takes its value from the connection",
            table.display()
        )
    );
}

#[test]
fn a_linear_transformation_scales_and_offsets_the_value_and_its_slope() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let gain = fmu("gain");
    let plain = ssd(
        &[("src", &gain, &[("offset", 1.0)]), ("b", &gain, &[])],
        &[("src.y", "b.u")],
        0.1,
        0.01,
    );
    let from = r#"<ssd:Connection startElement="src" startConnector="y" endElement="b" endConnector="u"/>"#;
    assert!(plain.contains(from));
    let text = plain.replace(
        from,
        r#"<ssd:Connection startElement="src" startConnector="y" endElement="b" endConnector="u"><ssc:LinearTransformation factor="2" offset="0.5"/></ssd:Connection>"#,
    );
    let system = SystemDescription::open(&write(dir.path(), "s.ssd", &text)).unwrap();
    // Written back as it was read.
    let back =
        pneutronic::system::ssd::read_ssd(&to_ssd(&system), dir.path(), "round trip").unwrap();
    assert_eq!(back.connections, system.connections);
    // src.u ramps with time (1 per second), so src.y does too.
    let table = write(dir.path(), "in.csv", "time,src.u\n0,0\n1,1\n");
    for algorithm in [Algorithm::GaussSeidel, Algorithm::GaussSeidelInterpolating] {
        let options = RunOptions {
            input: Some(table.clone()),
            algorithm: Some(algorithm),
            ..Default::default()
        };
        let mut sim = Simulation::new(&system, options).unwrap();
        sim.trace(&["src.y".into(), "b.y".into()]).unwrap();
        let outcome = sim.run();
        assert!(outcome.error.is_none(), "{:?}", outcome.error);
        let t = &outcome.trace;
        let (src, b) = (t.column("src.y").unwrap(), t.column("b.y").unwrap());
        for n in 0..t.time.len() {
            // b (gain 1) passes its input on: 2 src.y + 0.5 where the
            // input holds src's value of the point (Gauss-Seidel: src
            // has stepped first), and, interpolated, its value at the
            // end of the step too: only a slope scaled by the factor
            // gets there (unscaled, b would lag by src's change, 0.01).
            let expected = 2.0 * src[n] + 0.5;
            assert!(
                (b[n] - expected).abs() < 1e-12,
                "{algorithm:?}, t = {}: b.y = {}, expected {expected}",
                t.time[n],
                b[n]
            );
        }
        assert!(src[10] > src[1], "src.y ramps");
    }
}
