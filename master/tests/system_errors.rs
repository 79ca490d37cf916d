//! Every way a system can be wrong, found before anything runs, each with
//! a message that names the connection, instance and variable.

mod common;

use common::*;
use pneutronic::{RunOptions, Simulation, SystemDescription};

fn system(dir: &std::path::Path, text: &str) -> SystemDescription {
    SystemDescription::open(&write(dir, "system.ssd", text)).unwrap()
}

fn refused(system: &SystemDescription, options: RunOptions) -> String {
    match Simulation::new(system, options) {
        Ok(_) => panic!("the system must be refused"),
        Err(e) => e.to_string(),
    }
}

fn two_lags(connections: &[(&str, &str)]) -> String {
    let lag = fmu("lag");
    ssd(
        &[("a", &lag, &[]), ("b", &lag, &[])],
        connections,
        1.0,
        0.01,
    )
}

#[test]
fn unknown_instance_and_variable_in_a_connection() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let msg = refused(
        &system(dir.path(), &two_lags(&[("a.y", "c.u")])),
        RunOptions::default(),
    );
    assert!(
        msg.contains("connection a.y -> c.u: no instance called 'c' (instances: a, b)"),
        "{msg}"
    );
    let msg = refused(
        &system(dir.path(), &two_lags(&[("a.z", "b.u")])),
        RunOptions::default(),
    );
    assert!(
        msg.contains("connection a.z -> b.u: instance a (lag.fmu) has no variable 'z'"),
        "{msg}"
    );
}

#[test]
fn type_and_causality_mismatches() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let msg = refused(
        &system(dir.path(), &two_lags(&[("a.crossings", "b.u")])),
        RunOptions::default(),
    );
    assert!(
        msg.contains("type mismatch: a.crossings is Integer but b.u is Real"),
        "{msg}"
    );
    let msg = refused(
        &system(dir.path(), &two_lags(&[("a.u", "b.u")])),
        RunOptions::default(),
    );
    assert!(
        msg.contains("causality mismatch: a.u is an input, a connection must start at an output"),
        "{msg}"
    );
    let msg = refused(
        &system(dir.path(), &two_lags(&[("a.y", "b.k")])),
        RunOptions::default(),
    );
    assert!(
        msg.contains("causality mismatch: b.k is a parameter, a connection must end at an input"),
        "{msg}"
    );
    let msg = refused(
        &system(dir.path(), &two_lags(&[("a.y", "b.u"), ("b.y", "b.u")])),
        RunOptions::default(),
    );
    assert!(
        msg.contains("input b.u is connected twice (also by a.y -> b.u)"),
        "{msg}"
    );
}

#[test]
fn declared_connectors_must_match_the_fmu() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let text = two_lags(&[]).replacen("</ssd:Component>", r#"<ssd:Connectors><ssd:Connector name="y" kind="input"><ssc:Real/></ssd:Connector></ssd:Connectors></ssd:Component>"#, 1);
    let msg = refused(&system(dir.path(), &text), RunOptions::default());
    assert!(
        msg.contains("connector a.y: causality mismatch: declared input but the FMU has an output"),
        "{msg}"
    );
    let text = two_lags(&[]).replacen("</ssd:Component>", r#"<ssd:Connectors><ssd:Connector name="crossings" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors></ssd:Component>"#, 1);
    let msg = refused(&system(dir.path(), &text), RunOptions::default());
    assert!(
        msg.contains("connector a.crossings: type mismatch: declared Real but the FMU has Integer"),
        "{msg}"
    );
}

#[test]
fn bad_set_options_name_the_variable() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let s = system(dir.path(), &two_lags(&[("a.y", "b.u")]));
    let with = |name: &str, value: &str| RunOptions {
        sets: vec![(name.into(), value.into())],
        ..Default::default()
    };
    let msg = refused(&s, with("a.nothing", "1"));
    assert!(
        msg.contains("--set a.nothing=1: instance a (lag.fmu) has no variable 'nothing'"),
        "{msg}"
    );
    let msg = refused(&s, with("z.k", "1"));
    assert!(msg.contains("--set z.k=1: no instance called 'z'"), "{msg}");
    let msg = refused(&s, with("a.k", "fast"));
    assert!(
        msg.contains("--set a.k=fast: 'fast' is not a number for a.k (Real)"),
        "{msg}"
    );
    let msg = refused(&s, with("a.crossings", "3"));
    assert!(
        msg.contains("a.crossings cannot be set: it is an output computed by the FMU"),
        "{msg}"
    );
    let msg = refused(&s, with("k", "3"));
    assert!(
        msg.contains("'k' is not of the form instance.variable"),
        "{msg}"
    );
}

#[test]
fn an_unconnected_input_is_a_warning_naming_its_start_value() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let sim = Simulation::new(
        &system(dir.path(), &two_lags(&[("a.y", "b.u")])),
        RunOptions::default(),
    )
    .unwrap();
    assert!(
        sim.warnings
            .iter()
            .any(|w| w == "input a.u is not connected: its start value 0 is used"),
        "{:?}",
        sim.warnings
    );
    assert!(!sim.warnings.iter().any(|w| w.contains("b.u")));
}

/// gain.fmu with `y` declared to depend directly on `u`.
fn feedthrough_gain(dir: &std::path::Path) -> std::path::PathBuf {
    broken_fmu(dir, "gain", "ftgain", |e| {
        let md = description(e);
        let start = md.find("<Outputs>").unwrap();
        let deps = md[start..].find(r#"dependencies="""#).unwrap() + start;
        let changed = md[..deps].to_string()
            + r#"dependencies="1""#
            + &md[deps + r#"dependencies="""#.len()..];
        e.iter_mut()
            .find(|(n, _)| n == "modelDescription.xml")
            .unwrap()
            .1 = changed.into_bytes();
    })
}

#[test]
fn a_loop_of_direct_feedthrough_is_accepted_for_every_algorithm() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let ft = feedthrough_gain(dir.path());
    let text = ssd(
        &[("g1", &ft, &[]), ("g2", &ft, &[])],
        &[("g1.y", "g2.u"), ("g2.y", "g1.u")],
        1.0,
        0.01,
    );
    // The master iterates such a loop at each communication point (the
    // algorithm tests check the fixed point it reaches), so the system is
    // no longer refused when it is loaded.
    for algorithm in pneutronic::Algorithm::ALL {
        let options = RunOptions {
            algorithm: Some(algorithm),
            ..Default::default()
        };
        if let Err(e) = Simulation::new(&system(dir.path(), &text), options) {
            panic!("{}: {e}", algorithm.name());
        }
    }
    // The same loop through one FMU without feedthrough is fine, and the
    // Gauss-Seidel order starts after the feedthrough-free instance.
    let lag = fmu("lag");
    let text = ssd(
        &[("g", &ft, &[]), ("l", &lag, &[])],
        &[("g.y", "l.u"), ("l.y", "g.u")],
        1.0,
        0.01,
    );
    let sim = Simulation::new(&system(dir.path(), &text), RunOptions::default()).unwrap();
    assert_eq!(
        sim.order,
        vec![1, 0],
        "l (no feedthrough) first, then g which needs l.y now"
    );
}

#[test]
fn experiment_settings_that_cannot_be_run() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let s = system(dir.path(), &two_lags(&[("a.y", "b.u")]));
    let msg = refused(
        &s,
        RunOptions {
            stop_time: Some(1.005),
            step_size: Some(0.01),
            ..Default::default()
        },
    );
    assert!(
        msg.contains("stop time 1.005 is not start time 0 + a whole number of steps of 0.01"),
        "{msg}"
    );
    let msg = refused(
        &s,
        RunOptions {
            output_interval: Some(0.015),
            ..Default::default()
        },
    );
    assert!(
        msg.contains("output interval 0.015 is not a whole multiple of the step 0.01"),
        "{msg}"
    );
    let msg = refused(
        &s,
        RunOptions {
            step_multiples: vec![("a".into(), 7)],
            ..Default::default()
        },
    );
    assert!(
        msg.contains("instance a: step multiple 7 does not divide the 100 steps"),
        "{msg}"
    );
    let msg = refused(
        &s,
        RunOptions {
            step_size: Some(-1.0),
            ..Default::default()
        },
    );
    assert!(msg.contains("step size -1: must be > 0"), "{msg}");
}

#[test]
fn a_missing_fmu_source_says_how_to_build_it() {
    let dir = tempfile::tempdir().unwrap();
    let s = SystemDescription::positioning(dir.path()).unwrap();
    let msg = refused(
        &s,
        RunOptions {
            fmu_dir: Some(dir.path().into()),
            ..Default::default()
        },
    );
    assert!(
        msg.contains("FMU of instance bec not found") && msg.contains("cargo xtask dist"),
        "{msg}"
    );
}

#[test]
fn unreadable_system_files() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "bad.ssd", "<ssd:SystemStructureDescription");
    let msg = SystemDescription::open(&p).unwrap_err().to_string();
    assert!(
        msg.contains("bad.ssd: not a readable SSP system structure description"),
        "{msg}"
    );
    let p = write(dir.path(), "bad.ssp", "not a zip");
    let msg = SystemDescription::open(&p).unwrap_err().to_string();
    assert!(msg.contains("bad.ssp: not a valid SSP archive"), "{msg}");
    let text = two_lags(&[]).replacen(
        "</ssd:Component>",
        r#"<ssd:ParameterBindings><ssd:ParameterBinding source="missing.ssv"/></ssd:ParameterBindings></ssd:Component>"#,
        1,
    );
    let msg = SystemDescription::open(&write(dir.path(), "s.ssd", &text))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("parameter values missing.ssv"), "{msg}");
}

#[test]
fn an_absurd_stop_time_is_refused_before_anything_runs() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let msg = refused(
        &system(dir.path(), &two_lags(&[("a.y", "b.u")])),
        RunOptions {
            stop_time: Some(1e300),
            ..RunOptions::default()
        },
    );
    assert!(
        msg.contains(
            "to 1e300 at a step of 0.01 s is 1e302 communication steps, more than the 1e9"
        ),
        "{msg}"
    );
}

/// `two_lags` with a `samplePeriod` annotation on component a.
fn sampled_lags(period: &str) -> String {
    two_lags(&[("a.y", "b.u")]).replacen(
        "</ssd:Component>",
        &format!(
            r#"<ssd:Annotations><ssc:Annotation type="org.pneutronic.master"><Component samplePeriod="{period}"/></ssc:Annotation></ssd:Annotations></ssd:Component>"#
        ),
        1,
    )
}

#[test]
fn a_sample_period_must_be_seconds_or_a_real_parameter() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for (period, expected) in [
        (
            "z",
            "component a: samplePeriod \"z\": not a number of seconds, and the FMU has no variable 'z'",
        ),
        (
            "y",
            "component a: samplePeriod \"y\": variable y is a Real output, the sample period must be a Real parameter",
        ),
        (
            "-0.01",
            "component a: samplePeriod \"-0.01\": a sample period must be a finite number of seconds > 0",
        ),
    ] {
        let msg = refused(&system(dir.path(), &sampled_lags(period)), RunOptions::default());
        assert!(msg.contains(expected), "{period}: {msg}");
    }
    for period in ["tau", "0.01"] {
        let s = system(dir.path(), &sampled_lags(period));
        assert_eq!(s.components[0].sample_period.as_deref(), Some(period));
        Simulation::new(&s, RunOptions::default()).unwrap();
    }
}
