//! What `#[derive(FmuModel)]` accepts, read back from the generated table
//! and accessors. (What it rejects: `fmus/export/derive/src/tests.rs`.)

use fmu_export::fmi2::model_description::{Causality, Initial, Variability};
use fmu_export::{Kind, ModelVariables, Value};

/// A model whose fields are declared out of value-reference order.
#[derive(fmu_export::FmuModel)]
#[fmu(
    model_identifier = "table",
    model_name = "Table",
    stop_time = 2.0,
    step_size = 0.5
)]
#[allow(dead_code)]
struct Table {
    /// Output fed through from u
    #[variable(vr = 4, causality = output, unit = "m", depends_on = [u])]
    y: f64,
    /// Gain of the paper, written R there
    #[variable(vr = 1, name = "R", causality = parameter, variability = tunable, start = 2.5, unit = "Ohm", min = 0.0)]
    r: f64,
    #[variable(vr = 0, causality = input, start = 0.25, unit = "m")]
    u: f64,
    #[variable(vr = 2, causality = input, start = 3, min = 0, max = 9)]
    n: i32,
    #[variable(vr = 7, causality = output, depends_on = [])]
    flag: bool,
    #[variable(vr = 5, causality = calculatedParameter, unit = "s")]
    tau: f64,
    #[variable(vr = 6, causality = local, initial = approx, start = 1.0)]
    guess: f64,
    scratch: Vec<f64>,
}

fn spec(name: &str) -> &'static fmu_export::VariableSpec {
    Table::spec_by_name(name).unwrap_or_else(|| panic!("no variable {name}"))
}

#[test]
fn the_table_is_sorted_by_value_reference_whatever_the_field_order() {
    let vrs: Vec<(&str, u32)> = Table::VARIABLES
        .iter()
        .map(|v| (v.name, v.value_reference))
        .collect();
    assert_eq!(
        vrs,
        [
            ("u", 0),
            ("R", 1),
            ("n", 2),
            ("y", 4),
            ("tau", 5),
            ("guess", 6),
            ("flag", 7)
        ]
    );
    // Lookup by value reference works across the gap at 3.
    assert_eq!(Table::spec(4).map(|v| v.name), Some("y"));
    assert!(Table::spec(3).is_none());
    assert!(Table::spec(8).is_none());
}

#[test]
fn name_renames_the_fmi_variable_only() {
    assert!(Table::spec_by_name("r").is_none());
    let r = spec("R");
    assert_eq!(
        (r.causality, r.variability, r.initial),
        (
            Causality::Parameter,
            Variability::Tunable,
            Some(Initial::Exact)
        )
    );
    assert_eq!(
        (r.start, r.unit, r.min, r.max),
        (Some(Value::Real(2.5)), Some("Ohm"), Some(0.0), None)
    );
    assert_eq!(r.description, "Gain of the paper, written R there");
    let mut t = Table::start();
    assert_eq!(t.r, 2.5);
    assert!(t.set_real(1, 4.0));
    assert_eq!((t.r, t.get_real(1)), (4.0, Some(4.0)));
}

#[test]
fn defaults_follow_the_fmi_table_of_causality_and_variability() {
    let u = spec("u");
    assert_eq!(
        (u.kind, u.variability, u.initial),
        (Kind::Real, Variability::Continuous, None)
    );
    let n = spec("n");
    assert_eq!(
        (n.kind, n.variability, n.start, n.min, n.max),
        (
            Kind::Integer,
            Variability::Discrete,
            Some(Value::Integer(3)),
            Some(0.0),
            Some(9.0)
        )
    );
    let y = spec("y");
    assert_eq!(
        (y.variability, y.initial, y.start),
        (Variability::Continuous, Some(Initial::Calculated), None)
    );
    let tau = spec("tau");
    assert_eq!(
        (tau.variability, tau.initial),
        (Variability::Fixed, Some(Initial::Calculated))
    );
    assert_eq!(spec("guess").initial, Some(Initial::Approx));
    let flag = spec("flag");
    assert_eq!(
        (flag.kind, flag.variability),
        (Kind::Boolean, Variability::Discrete)
    );
}

#[test]
fn depends_on_lists_value_references_and_an_empty_list_is_no_feedthrough() {
    assert_eq!(spec("y").depends_on, &[0]);
    assert!(spec("flag").depends_on.is_empty());
}

#[test]
fn accessors_dispatch_by_value_reference_and_type() {
    let mut t = Table::start();
    assert_eq!((t.u, t.n, t.guess, t.scratch.len()), (0.25, 3, 1.0, 0));
    assert!(t.set_integer(2, 7));
    assert_eq!(t.n, 7);
    // A value reference of another type, or of no variable, is refused.
    assert!(!t.set_real(2, 1.0));
    assert!(!t.set_boolean(0, true));
    assert!(!t.set_real(3, 1.0));
    assert!(t.set_boolean(7, true));
    assert_eq!(t.get_boolean(7), Some(true));
    assert_eq!(t.get_real(7), None);
}

#[test]
fn the_model_attributes_reach_the_constants() {
    assert_eq!(
        (Table::MODEL_IDENTIFIER, Table::MODEL_NAME),
        ("table", "Table")
    );
    assert_eq!(Table::DEFAULT_EXPERIMENT.stop_time, Some(2.0));
    assert_eq!(Table::DEFAULT_EXPERIMENT.step_size, Some(0.5));
    assert_eq!(Table::DEFAULT_EXPERIMENT.tolerance, None);
}

// Two versions of one published model: the second reorders the fields and
// adds one in the middle. Every variable of the first keeps its value
// reference and its accessor in the second.

#[derive(fmu_export::FmuModel)]
#[fmu(model_identifier = "v1")]
struct Version1 {
    #[variable(vr = 0, causality = input, start = 1.0)]
    a: f64,
    #[variable(vr = 1, causality = parameter, start = 2.0)]
    b: f64,
    #[variable(vr = 2, causality = output, depends_on = [a])]
    c: f64,
}

#[derive(fmu_export::FmuModel)]
#[fmu(model_identifier = "v2")]
struct Version2 {
    #[variable(vr = 2, causality = output, depends_on = [a])]
    c: f64,
    #[variable(vr = 3, causality = input, start = 5.0)]
    added: f64,
    #[variable(vr = 1, causality = parameter, start = 2.0)]
    b: f64,
    #[variable(vr = 0, causality = input, start = 1.0)]
    a: f64,
}

#[test]
fn reordering_and_adding_fields_renumbers_nothing() {
    for old in Version1::VARIABLES {
        let new = Version2::spec_by_name(old.name).unwrap();
        assert_eq!(new.value_reference, old.value_reference, "{}", old.name);
        assert_eq!(new.depends_on, old.depends_on, "{}", old.name);
    }
    let (v1, mut v2) = (Version1::start(), Version2::start());
    for vr in 0..3 {
        assert_eq!(v1.get_real(vr), v2.get_real(vr), "vr {vr}");
    }
    assert!(v2.set_real(0, 9.0));
    assert_eq!((v2.a, v2.added, v2.b, v2.c), (9.0, 5.0, 2.0, 0.0));
}

/// The table's own answer: every computed Real read through get_real.
fn finite_by_table(t: &Table) -> bool {
    Table::VARIABLES
        .iter()
        .filter(|s| s.is_computed_real())
        .all(|s| t.get_real(s.value_reference).unwrap().is_finite())
}

#[test]
fn the_finiteness_check_on_the_fields_agrees_with_the_table() {
    let computed: Vec<&str> = Table::VARIABLES
        .iter()
        .filter(|s| s.is_computed_real())
        .map(|s| s.name)
        .collect();
    assert_eq!(computed, ["y", "tau", "guess"]);
    type Change = fn(&mut Table);
    let cases: [(&str, Change); 7] = [
        ("start values", |_| {}),
        ("output NaN", |t| t.y = f64::NAN),
        ("calculated parameter +inf", |t| t.tau = f64::INFINITY),
        ("local -inf", |t| t.guess = f64::NEG_INFINITY),
        // Large but finite: a plain sum of the values would overflow.
        ("huge values", |t| {
            t.y = f64::MAX;
            t.tau = f64::MAX;
            t.guess = -0.0;
        }),
        // Set by the host, checked on the way in, not here.
        ("input NaN", |t| t.u = f64::NAN),
        ("parameter inf", |t| t.r = f64::INFINITY),
    ];
    for (what, change) in cases {
        let mut t = Table::start();
        change(&mut t);
        assert_eq!(t.computed_reals_finite(), finite_by_table(&t), "{what}");
    }
    let mut t = Table::start();
    t.y = f64::NAN;
    assert!(!t.computed_reals_finite());
    t.y = f64::MAX;
    assert!(t.computed_reals_finite());
}

#[test]
fn every_value_reference_finds_its_variable_before_and_after_a_gap() {
    // u, R, n sit at the index of their value reference; y, tau, guess
    // and flag after the gap at 3 do not.
    for v in Table::VARIABLES {
        assert_eq!(Table::spec(v.value_reference).map(|s| s.name), Some(v.name));
    }
    for missing in [3, 8, 9, u32::MAX] {
        assert!(Table::spec(missing).is_none(), "vr {missing}");
    }
}
