//! The step size the next Rosenbrock step tries, kept as the last
//! accepted step left it and turned into a size only when one is needed.
//!
//! Why lazily: the controller's factor `0.9·err^(-1/3)` costs a cube root,
//! about 150 instructions, a large share of a small system's step. When
//! the communication step is shorter than what the controller would
//! propose (every step of a one-state model at 1 ms, every step of every
//! model at 0.1 ms), the next step is clipped to the communication point
//! whatever the factor is, and the next accepted step replaces the
//! proposal anyway. A bound on the factor with no root in it proves that
//! case; the exact factor, bit for bit what an eager controller computes,
//! is taken only otherwise. So the steps taken are exactly those of the
//! eager controller.

use serde::{Deserialize, Serialize};

/// The error below which the factor is capped at 5: (0.9/5)³.
const GROWTH_LIMIT_ERR: f64 = 0.005_832;

/// A factor within `1 ..= 1.2` is taken as 1: small growth is not worth
/// a new LU. So the factor taken is at least `0.9·err^(-1/3) / 1.2`.
const SMALL_GROWTH: f64 = 1.2;

/// Relative slack of the rootless bound, far above its rounding errors
/// (a few ulps): a case this close is decided by the exact factor.
const BOUND_SLACK: f64 = 1e-9;

/// What the next step starts from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub(super) enum Proposal {
    /// Nothing to go on (a start, or after a jump): choose from the
    /// derivatives.
    #[default]
    Fresh,
    /// A size, set after a rejected step.
    Size(f64),
    /// After an accepted step of size `h` with scaled error `err`
    /// (`0 <= err <= 1`); `after_rejection`: growth is capped at 1.
    Accepted {
        h: f64,
        err: f64,
        after_rejection: bool,
    },
}

impl Proposal {
    /// The step size to try, with `remaining` to the end of the
    /// communication step: `None` when there is nothing to go on, else the
    /// size and whether it is the last step (it then is `remaining`
    /// itself, so that no sliver of a step is left behind).
    #[inline]
    pub(super) fn next(&self, remaining: f64) -> Option<(f64, bool)> {
        let reach = remaining / 1.1;
        let h = match *self {
            Proposal::Fresh => return None,
            Proposal::Size(h) => h,
            Proposal::Accepted {
                h,
                err,
                after_rejection,
            } => {
                if reaches(h, err, after_rejection, reach) {
                    return Some((remaining, true));
                }
                h * accepted_factor(err, after_rejection)
            }
        };
        Some(if h >= reach {
            (remaining, true)
        } else {
            (h, false)
        })
    }
}

/// The factor after an accepted step with scaled error `err`, as the
/// controller defines it: `0.9·err^(-1/3)` within `0.2 ..= 5`, at most 1
/// right after a rejection, and 1 for growth below [`SMALL_GROWTH`].
pub(super) fn accepted_factor(err: f64, after_rejection: bool) -> f64 {
    // 0.9·err^(-1/3) >= 5 below this: no cube root needed.
    let mut fac = if err <= GROWTH_LIMIT_ERR {
        5.0
    } else {
        (0.9 / err.cbrt()).clamp(0.2, 5.0)
    };
    if after_rejection {
        fac = fac.min(1.0);
    }
    if (1.0..=SMALL_GROWTH).contains(&fac) {
        fac = 1.0;
    }
    fac
}

/// Whether `h·accepted_factor(err, after_rejection) >= reach` holds for
/// certain, shown without a root: the factor is at least
/// `min(cap, 0.75·err^(-1/3))` (`cap`: 1 after a rejection, else 5), so
/// `cap·h >= reach` and `err <= (0.75·h/reach)³` together suffice. False
/// means "not shown", not "false".
#[inline]
fn reaches(h: f64, err: f64, after_rejection: bool, reach: f64) -> bool {
    let cap = if after_rejection { 1.0 } else { 5.0 };
    let target = reach * (1.0 + BOUND_SLACK);
    let q = 0.9 / SMALL_GROWTH * h / target;
    cap * h >= target && err * (1.0 + BOUND_SLACK) <= q * q * q
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The eager controller: the exact factor, then the clip.
    fn eager(p: &Proposal, remaining: f64) -> Option<(f64, bool)> {
        let h = match *p {
            Proposal::Fresh => return None,
            Proposal::Size(h) => h,
            Proposal::Accepted {
                h,
                err,
                after_rejection,
            } => h * accepted_factor(err, after_rejection),
        };
        let last = h >= remaining / 1.1;
        Some(if last { (remaining, true) } else { (h, false) })
    }

    #[test]
    fn the_lazy_proposal_takes_exactly_the_steps_of_the_eager_one() {
        // Errors over the whole accepted range, densest around the
        // thresholds of the factor (0.005832, 0.421875, 0.729, 91.125 is
        // beyond 1), step sizes from far below to far above the remaining
        // time, both sides of every boundary.
        let mut errs = vec![0.0, 1e-300, 1e-12, GROWTH_LIMIT_ERR, 0.421_875, 0.729, 1.0];
        for i in 0..=4000 {
            errs.push(i as f64 / 4000.0);
            errs.push(10f64.powf(-12.0 * i as f64 / 4000.0));
        }
        for e in [GROWTH_LIMIT_ERR, 0.421_875, 0.729] {
            let mut v = e;
            for _ in 0..50 {
                errs.push(v);
                v = f64::from_bits(v.to_bits() + 1);
            }
        }
        let remaining = 1e-3;
        let mut shown = 0;
        let mut total = 0;
        for &err in errs.iter().filter(|e| **e <= 1.0) {
            for k in 0..400 {
                let h = remaining * 10f64.powf(-1.5 + 3.0 * k as f64 / 400.0);
                for after_rejection in [false, true] {
                    let p = Proposal::Accepted {
                        h,
                        err,
                        after_rejection,
                    };
                    let lazy = p.next(remaining);
                    let want = eager(&p, remaining);
                    assert_eq!(
                        lazy.map(|(h, l)| (h.to_bits(), l)),
                        want.map(|(h, l)| (h.to_bits(), l)),
                        "h = {h:e}, err = {err:e}, after rejection {after_rejection}"
                    );
                    total += 1;
                    shown += reaches(h, err, after_rejection, remaining / 1.1) as usize;
                }
            }
        }
        // The bound must do its job: most clipped steps need no root.
        assert!(shown > total / 4, "{shown} of {total} shown without a root");
    }

    #[test]
    fn the_bound_never_claims_what_the_exact_factor_denies() {
        for i in 0..200_000u64 {
            // A deterministic spread of (h, err, reach).
            let a = (i as f64 * 0.618_033_988_749_895).fract();
            let b = (i as f64 * 0.754_877_666_246_693).fract();
            let c = (i as f64 * 0.569_840_290_998_053).fract();
            let (h, err, reach) = (10f64.powf(-5.0 + 2.0 * a), b, 10f64.powf(-5.0 + 2.0 * c));
            for after_rejection in [false, true] {
                if reaches(h, err, after_rejection, reach) {
                    assert!(
                        h * accepted_factor(err, after_rejection) >= reach,
                        "h {h:e} err {err:e} reach {reach:e}"
                    );
                }
            }
        }
    }

    #[test]
    fn fresh_and_sized_proposals() {
        assert_eq!(Proposal::Fresh.next(1e-3), None);
        assert_eq!(Proposal::Size(2e-4).next(1e-3), Some((2e-4, false)));
        assert_eq!(Proposal::Size(0.95e-3).next(1e-3), Some((1e-3, true)));
    }
}
