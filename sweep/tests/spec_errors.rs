//! A spec with a mistake is refused before anything runs, with a message
//! naming what is wrong.

use std::path::Path;

use pneutronic_sweep::{Law, Spec};

fn refused(text: &str) -> String {
    match Spec::from_toml_str(text, Path::new(".")) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

fn contains_all(message: &str, parts: &[&str]) {
    for p in parts {
        assert!(message.contains(p), "'{p}' not in: {message}");
    }
}

#[test]
fn an_unknown_key_is_named() {
    let e = refused("samples = 3\nsede = 4\n");
    contains_all(&e, &["sede"]);
    let e = refused("samples = 3\n[[parameter]]\nname = \"bec.y_p\"\nuniforn = [0.1, 0.2]\n");
    contains_all(&e, &["uniforn"]);
    let e = refused("samples = 3\n[run]\nstop = 1.0\n");
    contains_all(&e, &["stop"]);
    let e = refused("samples = 3\n[figures]\nmean = [\"mpl.y\"]\n");
    contains_all(&e, &["mean"]);
}

#[test]
fn a_bad_distribution_is_named_with_its_parameter() {
    let e = refused("samples = 3\n[[parameter]]\nname = \"mpl.m\"\nuniform = [2.0, 1.0]\n");
    contains_all(&e, &["mpl.m", "uniform", "low must be below high"]);
    let e = refused("samples = 3\n[[parameter]]\nname = \"mpl.m\"\nuniform = [1.0]\n");
    contains_all(&e, &["mpl.m", "two numbers"]);
    let e = refused(
        "samples = 3\n[[parameter]]\nname = \"mpl.m\"\nnormal = { mean = 3.0, sd = 0.0 }\n",
    );
    contains_all(&e, &["mpl.m", "sd = 0", "> 0"]);
    let e = refused("samples = 3\n[[parameter]]\nname = \"mpl.m\"\nnormal = { mean = 3.0 }\n");
    contains_all(&e, &["sd"]);
    let e =
        refused("[[parameter]]\nname = \"mpl.m\"\ngrid = { from = 1.0, to = 2.0, points = 1 }\n");
    contains_all(&e, &["mpl.m", "at least 2 points"]);
    let e = refused("samples = 3\n[[parameter]]\nname = \"mpl.m\"\nvalues = []\n");
    contains_all(&e, &["mpl.m", "values is empty"]);
}

#[test]
fn exactly_one_law_per_parameter() {
    let e = refused(
        "samples = 3\n[[parameter]]\nname = \"mpl.m\"\nuniform = [1.0, 2.0]\nvalues = [1.0]\n",
    );
    contains_all(&e, &["mpl.m", "exactly one", "values, uniform"]);
    let e = refused("samples = 3\n[[parameter]]\nname = \"mpl.m\"\n");
    contains_all(&e, &["mpl.m", "given: none"]);
}

#[test]
fn follows_needs_an_earlier_parameter() {
    let e = refused(
        "samples = 3\n[[parameter]]\nname = \"bec.y_r\"\nfollows = { parameter = \"bec.y_p\" }\n\
         [[parameter]]\nname = \"bec.y_p\"\nuniform = [0.1, 0.4]\n",
    );
    contains_all(&e, &["bec.y_r", "follows bec.y_p", "declared before"]);
}

#[test]
fn samples_must_fill_the_grid_evenly() {
    let e = refused("samples = 5\n[[parameter]]\nname = \"mpl.m\"\nvalues = [1.0, 2.0]\n");
    contains_all(&e, &["samples = 5", "multiple of the 2 grid cells"]);
    let e = refused("[[parameter]]\nname = \"mpl.m\"\nuniform = [1.0, 2.0]\n");
    contains_all(&e, &["samples is missing"]);
}

#[test]
fn names_algorithms_and_scenarios_are_checked() {
    let e = refused("samples = 3\n[[parameter]]\nname = \"mass\"\nvalues = [1.0]\n");
    contains_all(&e, &["'mass'", "instance.variable"]);
    let e = refused("samples = 3\n[run]\nalgorithm = \"euler\"\n");
    contains_all(&e, &["euler", "gauss-seidel"]);
    let e = refused("samples = 3\nscenario = \"lab\"\n");
    contains_all(&e, &["lab", "paper-experiment"]);
    let e = refused("samples = 3\n[run]\nstep = -1e-3\n");
    contains_all(&e, &["run.step", "> 0"]);
}

#[test]
fn a_good_spec_reads_with_its_defaults() {
    let spec = Spec::from_toml_str(
        "seed = 7\n[[parameter]]\nname = \"mpl.m\"\ngrid = { from = 1.0, to = 3.0, points = 3 }\n\
         [[parameter]]\nname = \"bec.y_r\"\nfollows = { parameter = \"mpl.m\", scale = 0.1 }\n",
        Path::new("."),
    )
    .unwrap();
    // Without `samples`, one run per grid cell; the embedded system opts
    // into the paper layer, so the positioning figures are on.
    assert_eq!(spec.samples, 3);
    assert_eq!(spec.seed, 7);
    assert!(spec.figures.positioning);
    assert_eq!(
        spec.parameters[1].law,
        Law::Follows {
            parameter: 0,
            offset: 0.0,
            scale: 0.1
        }
    );
    assert_eq!(spec.scenario.map(|s| s.name()), Some("paper-experiment"));
}
