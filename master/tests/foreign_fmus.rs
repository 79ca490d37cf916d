//! FMUs the master did not build, as far as their modelDescription can
//! make them different from ours: each feature either runs or is refused,
//! before anything is instantiated, with a message that names it. The
//! FMUs are the test models repacked with an edited description (no
//! foreign FMU with linux64 binaries ships with the registries' packages).

mod common;

use common::*;
use pneutronic::{Algorithm, Fmu, RunOptions, Simulation, SystemDescription};

fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

/// Percent-decoded path of a `file://` URI.
fn uri_path(uri: &str) -> std::path::PathBuf {
    let raw = uri.strip_prefix("file://").expect("a file URI").as_bytes();
    let mut bytes = Vec::new();
    let mut i = 0;
    while i < raw.len() {
        if raw[i] == b'%' {
            let hex = std::str::from_utf8(&raw[i + 1..i + 3]).unwrap();
            bytes.push(u8::from_str_radix(hex, 16).unwrap());
            i += 3;
        } else {
            bytes.push(raw[i]);
            i += 1;
        }
    }
    String::from_utf8(bytes).unwrap().into()
}

#[test]
fn integer_and_boolean_connections_carry_their_values() {
    if !packaged(&["crash"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let crash = fmu("crash");
    let text = ssd(
        &[("c1", &crash, &[]), ("c2", &crash, &[])],
        &[("c1.steps", "c2.count_in"), ("c1.flag_out", "c2.flag_in")],
        0.01,
        1e-3,
    );
    let system = SystemDescription::open(&write(dir.path(), "s.ssd", &text)).unwrap();
    let out = dir.path().join("out");
    let options = RunOptions {
        // A Boolean input's start value, passed on by c1 after its first step.
        sets: vec![("c1.flag_in".into(), "true".into())],
        output_dir: Some(out.clone()),
        ..Default::default()
    };
    let outcome = Simulation::new(&system, options).unwrap().run();
    assert!(outcome.error.is_none(), "{:?}", outcome.error);
    let (header, rows) = read_csv(&out.join("results.csv"));
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    assert_eq!(rows.len(), 11);
    // Gauss-Seidel, c1 first: in the step from t_k, c2 takes c1's count
    // after c1's step k + 1 and passes it on in its own step.
    for (k, row) in rows.iter().enumerate().skip(1) {
        assert_eq!(row[col("c1.steps")], k as f64, "row {k}");
        assert_eq!(row[col("c2.count_out")], k as f64, "row {k}");
        assert_eq!(row[col("c2.flag_out")], 1.0, "row {k}");
    }
}

#[test]
fn a_string_connection_is_refused_before_anything_runs() {
    if !packaged(&["lag"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let texts = broken_fmu(dir.path(), "lag", "texts", |e| {
        retype_variable(e, "u", r#"<String start=""/>"#);
        retype_variable(e, "y", "<String/>");
    });
    let text = ssd(
        &[("a", &texts, &[]), ("b", &texts, &[])],
        &[("a.y", "b.u")],
        0.01,
        1e-3,
    );
    let system = SystemDescription::open(&write(dir.path(), "s.ssd", &text)).unwrap();
    let e = Simulation::new(&system, RunOptions::default())
        .err()
        .expect("refused");
    let msg = e.to_string();
    assert!(msg.contains("a.y"), "{msg}");
    assert!(
        msg.contains("String connections are not supported"),
        "{msg}"
    );
}

#[test]
fn an_fmu_with_resources_gets_their_folder_as_a_file_uri() {
    if !packaged(&["lag"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = broken_fmu(dir.path(), "lag", "with resources", |e| {
        e.push(("resources/table.txt".into(), b"0 1\n1 2\n".to_vec()));
        e.push(("resources/sub dir/é.txt".into(), b"x".to_vec()));
    });
    let fmu = Fmu::open(&path).unwrap();
    let folder = uri_path(&fmu.resource_uri);
    assert_eq!(
        std::fs::read(folder.join("table.txt")).unwrap(),
        b"0 1\n1 2\n"
    );
    assert!(folder.join("sub dir/é.txt").is_file(), "{folder:?}");
    // It runs like the lag it is.
    drop(fmu);
    let system = SystemDescription::open(&path).unwrap();
    let outcome = Simulation::new(
        &system,
        RunOptions {
            stop_time: Some(0.01),
            ..Default::default()
        },
    )
    .unwrap()
    .run();
    assert!(outcome.error.is_none(), "{:?}", outcome.error);
}

#[test]
fn a_fixed_step_fmu_runs_at_the_fixed_step_and_the_adaptive_algorithm_refuses_it() {
    if !packaged(&["lag"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = broken_fmu(dir.path(), "lag", "fixed", |e| {
        edit_description(
            e,
            r#"canHandleVariableCommunicationStepSize="true""#,
            r#"canHandleVariableCommunicationStepSize="false""#,
        )
    });
    let system = SystemDescription::open(&path).unwrap();
    let run = |algorithm| {
        let options = RunOptions {
            stop_time: Some(0.01),
            algorithm: Some(algorithm),
            ..Default::default()
        };
        Simulation::new(&system, options).unwrap().run()
    };
    let outcome = run(Algorithm::GaussSeidel);
    assert!(outcome.error.is_none(), "{:?}", outcome.error);
    assert_eq!(outcome.summary.steps, 10);
    let e = run(Algorithm::Adaptive).error.expect("refused");
    assert!(
        e.to_string().contains(
            "instance fixed cannot handle a variable communication step (canHandleVariableCommunicationStepSize=false)"
        ),
        "{e}"
    );
}

#[test]
fn an_fmu_that_needs_its_tool_runs_with_a_warning_naming_it() {
    if !packaged(&["lag"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = broken_fmu(dir.path(), "lag", "tooled", |e| {
        edit_description_everywhere(
            e,
            r#"needsExecutionTool="false""#,
            r#"needsExecutionTool="true""#,
        )
    });
    let system = SystemDescription::open(&path).unwrap();
    let options = RunOptions {
        stop_time: Some(0.01),
        ..Default::default()
    };
    let sim = Simulation::new(&system, options).unwrap();
    assert!(
        sim.warnings.iter().any(|w| w
            == "instance tooled: the FMU declares needsExecutionTool = true: it runs only where \
                the tool it was exported from is installed"),
        "{:?}",
        sim.warnings
    );
    let outcome = sim.run();
    assert!(outcome.error.is_none(), "{:?}", outcome.error);
}

#[test]
fn an_fmu_of_another_fmi_version_is_refused_naming_it() {
    if !packaged(&["lag"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for version in ["1.0", "3.0"] {
        let path = broken_fmu(dir.path(), "lag", &format!("v{version}"), |e| {
            edit_description(
                e,
                r#"fmiVersion="2.0""#,
                &format!(r#"fmiVersion="{version}""#),
            )
        });
        let msg = Fmu::open(&path).expect_err("refused").to_string();
        assert!(
            msg.contains(&format!(
                "fmiVersion is '{version}', only FMI 2.0 is supported"
            )),
            "{msg}"
        );
    }
}

#[test]
fn an_fmu_allowed_once_per_process_runs_twice_when_isolated() {
    if !packaged(&["lag"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let once = broken_fmu(dir.path(), "lag", "once", |e| {
        edit_description_everywhere(
            e,
            r#"canBeInstantiatedOnlyOncePerProcess="false""#,
            r#"canBeInstantiatedOnlyOncePerProcess="true""#,
        )
    });
    let text = ssd(
        &[("a", &once, &[]), ("b", &once, &[])],
        &[("a.y", "b.u")],
        0.01,
        1e-3,
    );
    let system = SystemDescription::open(&write(dir.path(), "s.ssd", &text)).unwrap();
    let run = |isolate| {
        let options = RunOptions {
            isolate,
            ..Default::default()
        };
        Simulation::new(&system, options).unwrap().run()
    };
    let e = run(None).error.expect("refused in one process");
    assert!(
        e.to_string().contains(
            "cannot create instance b: the FMU declares canBeInstantiatedOnlyOncePerProcess"
        ),
        "{e}"
    );
    assert!(e.to_string().contains("--isolate"), "{e}");
    let isolated = run(Some(pneutronic::simulator::isolated::IsolationOptions {
        worker: Some(env!("CARGO_BIN_EXE_pneutronic-fmu-worker").into()),
        ..Default::default()
    }));
    assert!(isolated.error.is_none(), "{:?}", isolated.error);
    assert_eq!(isolated.summary.steps, 10);
}

/// A chain of FMUs that declare no output derivatives (the test models
/// with `maxOutputDerivativeOrder="0"`, as most third-party FMUs are):
/// a constant 1 -> lag a -> lag b, tau = 0.1 s, at coarse steps. The
/// algorithms that need slopes take them from the points before
/// (extrapolation) or from the chord between known values, and the
/// adaptive one estimates its error from the same points. Judged against
/// the closed form y_b(t) = 1 - (1 + t/tau) exp(-t/tau).
#[test]
fn fmus_without_output_derivatives_run_with_extrapolation_and_adaptive_steps() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let strip = |e: &mut Vec<(String, Vec<u8>)>| {
        edit_description(
            e,
            r#"maxOutputDerivativeOrder="2""#,
            r#"maxOutputDerivativeOrder="0""#,
        )
    };
    let lag = broken_fmu(dir.path(), "lag", "plainlag", strip);
    let gain = broken_fmu(dir.path(), "gain", "plaingain", strip);
    assert!(
        !Fmu::open(&lag)
            .unwrap()
            .co_simulation
            .max_output_derivative_order
            > 0
    );
    let exact = |t: f64| 1.0 - (1.0 + t / 0.1) * (-t / 0.1f64).exp();
    // The largest error of b.y over the run.
    let run = |algorithm: Algorithm, step: f64, coupling_tolerance: Option<f64>| {
        let text = ssd(
            &[
                ("one", &gain, &[("offset", 1.0)]),
                ("a", &lag, &[]),
                ("b", &lag, &[]),
            ],
            &[("one.y", "a.u"), ("a.y", "b.u")],
            0.5,
            step,
        );
        let name = format!("{}-{step}", algorithm.name());
        let system =
            SystemDescription::open(&write(dir.path(), &format!("{name}.ssd"), &text)).unwrap();
        let out = dir.path().join(&name);
        let options = RunOptions {
            algorithm: Some(algorithm),
            coupling_tolerance,
            output_dir: Some(out.clone()),
            ..Default::default()
        };
        let outcome = Simulation::new(&system, options).unwrap().run();
        assert!(outcome.error.is_none(), "{name}: {:?}", outcome.error);
        let (header, rows) = read_csv(&out.join("results.csv"));
        let (t, y) = (
            header.iter().position(|h| h == "time").unwrap(),
            header.iter().position(|h| h == "b.y").unwrap(),
        );
        rows.iter()
            .map(|r| (r[y] - exact(r[t])).abs())
            .fold(0.0, f64::max)
    };
    let ratio = |algorithm: Algorithm| run(algorithm, 0.02, None) / run(algorithm, 0.01, None);
    let (jacobi, extrapolating) = (
        ratio(Algorithm::Jacobi),
        ratio(Algorithm::JacobiExtrapolating),
    );
    eprintln!("error ratio per halving: jacobi {jacobi}, jacobi-extrapolating {extrapolating}");
    // Jacobi holds each input at the value of the step's start: first
    // order. Extrapolating from the last two points makes it second.
    assert!((1.6..2.6).contains(&jacobi), "jacobi: {jacobi}");
    assert!(extrapolating > 3.3, "jacobi-extrapolating: {extrapolating}");
    // The adaptive substeps bring the error far below the fixed step's
    // (no derivatives to estimate from: the points before stand in).
    let interpolating = run(Algorithm::GaussSeidelInterpolating, 0.02, None);
    let adaptive = run(Algorithm::Adaptive, 0.02, Some(1e-5));
    assert!(
        adaptive < interpolating / 100.0,
        "adaptive {adaptive} vs gauss-seidel-interpolating {interpolating}"
    );
}
