//! The macro's rejections, checked on the error it turns into
//! `compile_error!`: the text (which names the field) and where it points.
//! What it accepts is tested on the generated table, where it compiles:
//! `fmus/export/tests/derive.rs`.
//!
//! Not trybuild: it compiles each case against fmu-export (and so diffsol)
//! in a scratch target, minutes per run on this machine, to check the same
//! thing; the `syn::Error` that `expand` returns is exactly what the
//! compiler reports, message and span.

use super::expand;

/// The error message of expanding the struct in `source`, and the text of
/// `source` its span covers.
fn rejected(source: &str) -> (String, String) {
    let input: syn::DeriveInput = syn::parse_str(source).expect("valid Rust");
    match expand(&input) {
        Ok(_) => panic!("accepted: {source}"),
        Err(e) => {
            let (start, end) = (e.span().start(), e.span().end());
            let lines: Vec<&str> = source.lines().collect();
            let at = if start.line == end.line {
                &lines[start.line - 1][start.column..end.column]
            } else {
                ""
            };
            (e.to_string(), at.to_string())
        }
    }
}

#[test]
fn a_misspelt_causality_names_the_field_and_points_at_the_word() {
    let (msg, at) = rejected(stringify! {
        #[fmu(model_identifier = "m")]
        struct M {
            #[variable(vr = 0, causality = inptu, start = 0.0)]
            u: f64,
        }
    });
    assert_eq!(msg, "field `u`: causality `inptu` is not one of parameter, calculatedParameter, input, output, local");
    assert_eq!(at, "inptu");
}

#[test]
fn a_misspelt_variability_or_initial_names_the_field() {
    let (msg, at) = rejected(stringify! {
        #[fmu(model_identifier = "m")]
        struct M {
            #[variable(vr = 0, causality = parameter, variability = tunabel, start = 1.0)]
            k: f64,
        }
    });
    assert_eq!(msg, "field `k`: variability `tunabel` is not one of constant, fixed, tunable, discrete, continuous");
    assert_eq!(at, "tunabel");
    let (msg, _) = rejected(stringify! {
        #[fmu(model_identifier = "m")]
        struct M {
            #[variable(vr = 0, causality = output, initial = exactly, start = 1.0, depends_on = [])]
            y: f64,
        }
    });
    assert_eq!(
        msg,
        "field `y`: initial `exactly` is not one of exact, approx, calculated"
    );
}

#[test]
fn a_causality_as_a_string_is_refused_with_the_identifier_form() {
    let (msg, _) = rejected(stringify! {
        #[fmu(model_identifier = "m")]
        struct M {
            #[variable(vr = 0, causality = "input", start = 0.0)]
            u: f64,
        }
    });
    assert_eq!(
        msg,
        "field `u`: causality takes an identifier, e.g. `causality = parameter`"
    );
}

#[test]
fn an_output_without_depends_on_is_refused() {
    let (msg, _) = rejected(stringify! {
        #[fmu(model_identifier = "m")]
        struct M {
            #[variable(vr = 0, causality = output)]
            y: f64,
        }
    });
    assert!(
        msg.starts_with("field `y`: an output must state its direct dependencies"),
        "{msg}"
    );
    assert!(msg.contains("`depends_on = []` for none"), "{msg}");
}

#[test]
fn depends_on_must_name_an_input() {
    let (msg, at) = rejected(stringify! {
        #[fmu(model_identifier = "m")]
        struct M {
            #[variable(vr = 0, causality = parameter, start = 1.0)]
            k: f64,
            #[variable(vr = 1, causality = output, depends_on = [k])]
            y: f64,
        }
    });
    assert_eq!(
        msg,
        "field `y`: depends_on: `k` is not an input field of this model"
    );
    assert_eq!(at, "k");
    let (msg, _) = rejected(stringify! {
        #[fmu(model_identifier = "m")]
        struct M {
            #[variable(vr = 0, causality = input, start = 1.0, depends_on = [])]
            u: f64,
        }
    });
    assert_eq!(msg, "field `u`: depends_on is for outputs");
}

#[test]
fn a_missing_value_reference_is_refused() {
    let (msg, _) = rejected(stringify! {
        #[fmu(model_identifier = "m")]
        struct M {
            #[variable(causality = input, start = 0.0)]
            u: f64,
        }
    });
    assert_eq!(msg, "field `u`: `vr = N` is required: the value reference is part of the FMU's published interface");
}

#[test]
fn a_value_reference_or_name_used_twice_names_both_fields() {
    let (msg, at) = rejected(stringify! {
        #[fmu(model_identifier = "m")]
        struct M {
            #[variable(vr = 3, causality = input, start = 0.0)]
            u: f64,
            #[variable(vr = 3, causality = input, start = 0.0)]
            v: f64,
        }
    });
    assert_eq!(
        msg,
        "field `v`: value reference 3 is already the one of field `u`"
    );
    assert_eq!(at, "v");
    let (msg, _) = rejected(stringify! {
        #[fmu(model_identifier = "m")]
        struct M {
            #[variable(vr = 0, name = "R", causality = parameter, start = 1.0)]
            r: f64,
            #[variable(vr = 1, causality = parameter, start = 1.0)]
            R: f64,
        }
    });
    assert_eq!(
        msg,
        "field `R`: FMI name \"R\" is already the one of field `r`"
    );
}

#[test]
fn forbidden_combinations_name_the_field() {
    let cases: [(&str, &str); 5] = [
        (
            stringify! { #[fmu(model_identifier = "m")] struct M {
            #[variable(vr = 0, causality = parameter)] k: f64 } },
            "field `k`: a parameter needs a start value",
        ),
        (
            stringify! { #[fmu(model_identifier = "m")] struct M {
            #[variable(vr = 0, causality = parameter, variability = continuous, start = 1.0)] k: f64 } },
            "field `k`: a parameter must be fixed or tunable",
        ),
        (
            stringify! { #[fmu(model_identifier = "m")] struct M {
            #[variable(vr = 0, causality = input, initial = exact, start = 1.0)] u: f64 } },
            "field `u`: an input has no initial attribute (its start is used)",
        ),
        (
            stringify! { #[fmu(model_identifier = "m")] struct M {
            #[variable(vr = 0, causality = local, variability = continuous)] n: i32 } },
            "field `n`: only Real variables can be continuous",
        ),
        (
            stringify! { #[fmu(model_identifier = "m")] struct M {
            #[variable(vr = 0, causality = input, start = 1, unit = "m")] n: i32 } },
            "field `n`: only Real variables have a unit",
        ),
    ];
    for (input, expected) in cases {
        assert_eq!(rejected(input).0, expected);
    }
}

#[test]
fn an_unsupported_field_type_names_the_field() {
    let (msg, at) = rejected(stringify! {
        #[fmu(model_identifier = "m")]
        struct M {
            #[variable(vr = 0, causality = input, start = 0.0)]
            u: f32,
        }
    });
    assert_eq!(
        msg,
        "field `u`: an FMI variable must be f64 (Real), i32 (Integer) or bool (Boolean)"
    );
    assert_eq!(at, "f32");
}
