//! Arguments a careless or hostile host passes: value references of every
//! kind and unknown ones, values in range, at and past the bounds, zero,
//! negative, huge, subnormal, NaN and infinite.

use fmi2::model_description::{Causality, ScalarVariable, VariableKind};

use crate::rng::Rng;

/// The variables of one FMU, sorted by kind, as the generator needs them.
#[derive(Debug, Clone)]
pub struct Variables {
    pub reals: Vec<ScalarVariable>,
    pub integers: Vec<ScalarVariable>,
    pub booleans: Vec<ScalarVariable>,
    /// Value references no variable has.
    pub unknown: Vec<u32>,
}

impl Variables {
    /// `spared`: names the fuzzer leaves alone (a test model's switch
    /// that panics on purpose, say).
    pub fn new(all: &[ScalarVariable], spared: &[String]) -> Self {
        let of = |k: VariableKind| -> Vec<ScalarVariable> {
            all.iter()
                .filter(|v| v.kind() == Some(k) && !spared.contains(&v.name))
                .cloned()
                .collect()
        };
        let top = all.iter().map(|v| v.value_reference).max().unwrap_or(0);
        Self {
            reals: of(VariableKind::Real),
            integers: of(VariableKind::Integer),
            booleans: of(VariableKind::Boolean),
            unknown: vec![top + 1, top + 1000, u32::MAX, u32::MAX - 1],
        }
    }

    /// The Real inputs and outputs (derivatives are asked of these).
    pub fn real_with(&self, causality: Causality) -> Vec<&ScalarVariable> {
        self.reals
            .iter()
            .filter(|v| v.causality == causality)
            .collect()
    }
}

/// 0 to 4 value references: mostly of `kind`, sometimes of another kind or
/// unknown, so that the FMU's look-up is tried as well as its values.
pub fn vrs<'a>(
    rng: &mut Rng,
    vars: &'a Variables,
    kind: &'a [ScalarVariable],
) -> Vec<(u32, Option<&'a ScalarVariable>)> {
    let n = rng.below(5);
    (0..n)
        .map(|_| {
            let roll = rng.unit();
            if roll < 0.8 && !kind.is_empty() {
                let v = rng.pick(kind);
                (v.value_reference, Some(v))
            } else if roll < 0.9 {
                let others: Vec<&ScalarVariable> = vars
                    .reals
                    .iter()
                    .chain(&vars.integers)
                    .chain(&vars.booleans)
                    .collect();
                if others.is_empty() {
                    (*rng.pick(&vars.unknown), None)
                } else {
                    let v = *rng.pick(&others);
                    (v.value_reference, None)
                }
            } else {
                (*rng.pick(&vars.unknown), None)
            }
        })
        .collect()
}

const SPECIAL_REALS: [f64; 13] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    1e300,
    -1e300,
    f64::MAX,
    f64::MIN_POSITIVE,
    5e-324,
    -5e-324,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
];

/// A Real for `var` (or for an unknown reference).
pub fn real(rng: &mut Rng, var: Option<&ScalarVariable>) -> f64 {
    let r = var.and_then(|v| v.real.as_ref());
    let (start, min, max) = match r {
        Some(r) => (r.start, r.min, r.max),
        None => (None, None, None),
    };
    let roll = rng.below(10);
    match roll {
        0..=2 => match (min, max) {
            (Some(lo), Some(hi)) => lo + (hi - lo) * rng.unit(),
            _ => start.unwrap_or(0.0) * (0.5 + rng.unit()),
        },
        3 => start.unwrap_or(1.0),
        4 => min.unwrap_or(-1.0),
        5 => max.unwrap_or(1.0),
        6 => match (min, max) {
            (Some(lo), _) if rng.chance(0.5) => lo - lo.abs().max(1e-300) * 1e-9,
            (_, Some(hi)) => hi + hi.abs().max(1e-300) * 1e-9,
            _ => -start.unwrap_or(1.0),
        },
        7 => {
            // log-uniform over the whole range of magnitudes, either sign
            let e = rng.unit() * 600.0 - 300.0;
            let s = if rng.chance(0.5) { -1.0 } else { 1.0 };
            s * 10f64.powf(e)
        }
        _ => *rng.pick(&SPECIAL_REALS),
    }
}

/// An Integer for `var` (or for an unknown reference).
pub fn integer(rng: &mut Rng, var: Option<&ScalarVariable>) -> i32 {
    let t = var.and_then(|v| v.integer.as_ref());
    let (start, min, max) = match t {
        Some(t) => (t.start, t.min, t.max),
        None => (None, None, None),
    };
    match rng.below(8) {
        0 | 1 => match (min, max) {
            (Some(lo), Some(hi)) => lo + rng.below((hi - lo) as usize + 1) as i32,
            _ => start.unwrap_or(0),
        },
        2 => start.unwrap_or(0),
        3 => min.map_or(-1, |m| m.saturating_sub(1)),
        4 => max.map_or(2, |m| m.saturating_add(1)),
        5 => *rng.pick(&[i32::MIN, i32::MAX, -1, 0]),
        _ => rng.below(20) as i32 - 5,
    }
}

/// An fmi2Boolean: mostly 0 or 1, sometimes another non-zero int.
pub fn boolean(rng: &mut Rng) -> i32 {
    *rng.pick(&[0, 1, 0, 1, 2, -1])
}

/// A communication step size: the FMU's own, smaller, larger, and the
/// ones it must refuse.
pub fn step_size(rng: &mut Rng, default: f64) -> f64 {
    match rng.below(20) {
        0..=9 => default,
        10 | 11 => default * (0.1 + 3.0 * rng.unit()),
        12 => default * 10.0,
        13 => default * 1e-6,
        14 => 0.05,
        15 => *rng.pick(&[1.0, 10.0]),
        16 => 0.0,
        17 => -default,
        _ => *rng.pick(&[f64::NAN, f64::INFINITY, 5e-324, 1e300]),
    }
}
