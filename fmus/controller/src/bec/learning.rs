//! Iterative learning of the braking start y_f (paper, section 4, eq. 32).
//!
//! Each trial switches from AR to AL at y_f,k and ends at rest at y_k; the
//! gross error is ε_k = y_p - y_k. The update is
//!
//! ```text
//!     y_f,k+1 = y_f,k + λ_k · ε_k                        (eq. 32, sign corrected)
//! ```
//!
//! SIGN: eq. 32 is printed as y_f,k+1 = y_f,k - λ·ε_k with ε_k = y_p - y_k.
//! With that sign a trial that stops short (ε_k > 0) brakes *earlier* next
//! time and stops even shorter: it diverges. The stop position grows with
//! y_f (dy_k/dy_f >= 1: the AL coast starts later and, after a longer AR,
//! faster), so the convergent direction is "stopping short -> brake later",
//! the + sign implemented here.
//!
//! λ: the paper asks for λ > 1 while the sign of ε stays and λ < 1 when it
//! alternates. Implemented as a multiplicative adaptation: λ_k = λ_{k-1} ·
//! grow if sign(ε_k) = sign(ε_{k-1}), λ_{k-1} · shrink otherwise, clamped
//! to [λ_min, λ_max]; the first update uses λ_0. A sign that stays means the
//! steps are too short (grow); a sign that alternates means they overshoot
//! (shrink). With λ = 1 the update is exact for a plant whose stopping
//! distance does not depend on y_f; a real slide, whose stopping distance
//! grows with y_f, needs λ < 1, which the alternation finds.
//!
//! The first step from the physics of the load. λ_0 = 1 is right for a
//! light slide that reaches its terminal speed before y_f (the coast does
//! not change with y_f: a slope of 1), not for a heavy one still
//! accelerating there: braking later, it brakes faster and coasts
//! farther. The stop is y_s = y_f + c(v_f); take the coast (release
//! travel v_f·t_release and eq. 31's viscous part m·v_f/c_η, both ∝ v_f)
//! as ∝ v_f, c'(v_f) = c/v_f; along the AR run v dv = a dy, so
//! dv_f/dy_f = a_f/v_f and the plant's slope is
//!
//! ```text
//!     g = dy_s/dy_f = 1 + c·a_f/v_f²
//! ```
//!
//! with c the first trial's coast (stop - switch), v_f and a_f the speed
//! and acceleration the counts gave at the switch. The first update then
//! steps ε/g (λ = 1/g, within [λ_min, λ_max]) and λ adapts from there.
//! Measured over the 1-10 kg x 5-8 bar grid against the secant of the
//! first two trials: 2.07-2.49 for 1.69-2.98 at 10 kg, 2.07-2.32 for
//! 1.69-2.29 at 8 kg, 1.30-1.33 for 1.01-1.07 at 1 kg (the viscous-like
//! coast overstates a light slide's slope: its first step is 20-30 %
//! short, and λ grows from there).
//!
//! Option (DESIGN.md: "a secant update is a welcome option"): from the
//! second update on, estimate the plant slope g = Δy/Δy_f from the last two
//! trials and step y_f,k+1 = y_f,k + ε_k / g; fall back to the λ rule when
//! the slope is not trustworthy (Δy_f below one count or g outside
//! [0.2, 5]).

use serde::{Deserialize, Serialize};

/// Tuning of the learning law.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LearningGains {
    pub lambda0: f64,
    pub grow: f64,
    pub shrink: f64,
    pub lambda_min: f64,
    pub lambda_max: f64,
    /// Use the secant update when the last two trials allow it.
    pub secant: bool,
}

impl LearningGains {
    /// The FMU's start values (assumptions, `parameters.md`).
    pub const DEFAULT: Self = Self {
        lambda0: 1.0,
        grow: 1.5,
        shrink: 0.5,
        lambda_min: 0.1,
        lambda_max: 3.0,
        secant: false,
    };
}

impl Default for LearningGains {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The slope range in which a secant estimate is believed (A): a
/// stopping distance that shrinks when braking later (g < 1 a lot) or grows
/// five times faster than y_f is not a physical slide, it is noise.
const SECANT_SLOPE_RANGE: (f64, f64) = (0.2, 5.0);

/// Learning memory across trials.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Learning {
    /// λ used by the last update (λ_0 before the first).
    pub lambda: f64,
    /// ε and y_f of the previous update, for the sign test and the secant.
    last: Option<(f64, f64)>,
}

/// How the last update was computed (for the log).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rule {
    Lambda,
    /// The first update, λ = 1/g from the plant's slope g estimated from
    /// the first trial.
    Physics {
        slope: f64,
    },
    Secant {
        slope: f64,
    },
}

impl Learning {
    pub fn new(gains: &LearningGains) -> Self {
        Self {
            lambda: gains.lambda0,
            last: None,
        }
    }

    /// The next braking start from the current one `y_f` and the error
    /// `eps` = y_p - y_k it produced; `resolution` is one transducer count.
    pub fn update(
        &mut self,
        gains: &LearningGains,
        y_f: f64,
        eps: f64,
        resolution: f64,
    ) -> (f64, Rule) {
        self.update_with_slope(gains, y_f, eps, resolution, None)
    }

    /// [`Self::update`], the first update with λ = 1/`slope` when the
    /// plant's slope dy_s/dy_f is estimated (see the module text).
    pub fn update_with_slope(
        &mut self,
        gains: &LearningGains,
        y_f: f64,
        eps: f64,
        resolution: f64,
        slope: Option<f64>,
    ) -> (f64, Rule) {
        let mut rule = Rule::Lambda;
        let mut next = None;
        if let (None, Some(g)) = (self.last, slope) {
            self.lambda = (1.0 / g).clamp(gains.lambda_min, gains.lambda_max);
            rule = Rule::Physics { slope: g };
        }
        if let Some((eps_prev, y_f_prev)) = self.last {
            let same_sign = (eps > 0.0) == (eps_prev > 0.0);
            let factor = if same_sign { gains.grow } else { gains.shrink };
            self.lambda = (self.lambda * factor).clamp(gains.lambda_min, gains.lambda_max);
            if gains.secant && (y_f - y_f_prev).abs() >= resolution {
                // y_k = y_p - ε_k, so Δy = -(ε_k - ε_{k-1}).
                let slope = -(eps - eps_prev) / (y_f - y_f_prev);
                if (SECANT_SLOPE_RANGE.0..=SECANT_SLOPE_RANGE.1).contains(&slope) {
                    rule = Rule::Secant { slope };
                    next = Some(y_f + eps / slope);
                }
            }
        }
        self.last = Some((eps, y_f));
        (next.unwrap_or(y_f + self.lambda * eps), rule)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RES: f64 = 0.025e-3;

    /// A trial of a plant whose stop is y_f + d0 + s·(y_f - 0.2).
    fn stop(y_f: f64, d0: f64, s: f64) -> f64 {
        y_f + d0 + s * (y_f - 0.2)
    }

    #[test]
    fn stopping_short_brakes_later() {
        let g = LearningGains::default();
        let mut l = Learning::new(&g);
        let (next, _) = l.update(&g, 0.22, 0.01, RES);
        assert!(next > 0.22, "ε > 0 (short) must move y_f later, got {next}");
        let (next, _) = l.update(&g, 0.23, -0.004, RES);
        assert!(
            next < 0.23,
            "ε < 0 (past the target) must move y_f earlier, got {next}"
        );
    }

    #[test]
    fn lambda_grows_while_the_sign_stays_and_shrinks_when_it_alternates() {
        let g = LearningGains::default();
        let mut l = Learning::new(&g);
        l.update(&g, 0.22, 0.01, RES);
        assert_eq!(l.lambda, g.lambda0, "the first update uses λ_0");
        l.update(&g, 0.221, 0.008, RES);
        assert_eq!(l.lambda, g.lambda0 * g.grow);
        l.update(&g, 0.222, 0.006, RES);
        assert_eq!(l.lambda, g.lambda0 * g.grow * g.grow);
        l.update(&g, 0.23, -0.002, RES);
        assert_eq!(l.lambda, g.lambda0 * g.grow * g.grow * g.shrink);
        l.update(&g, 0.229, 0.001, RES);
        assert_eq!(l.lambda, g.lambda0 * g.grow * g.grow * g.shrink * g.shrink);
        // clamped
        for _ in 0..20 {
            l.update(&g, 0.229, 0.001, RES);
        }
        assert_eq!(l.lambda, g.lambda_max);
        for i in 0..20 {
            l.update(&g, 0.229, if i % 2 == 0 { -0.001 } else { 0.001 }, RES);
        }
        assert_eq!(l.lambda, g.lambda_min);
    }

    #[test]
    fn printed_sign_of_eq_32_diverges_corrected_one_converges() {
        let (y_p, d0) = (0.25, 0.02);
        let (mut printed, mut corrected) = (0.22, 0.22);
        for _ in 0..5 {
            printed -= 1.0 * (y_p - stop(printed, d0, 0.0));
            corrected += 1.0 * (y_p - stop(corrected, d0, 0.0));
        }
        assert!(
            (y_p - stop(printed, d0, 0.0)).abs() > 0.1,
            "printed sign should run away"
        );
        assert!((y_p - stop(corrected, d0, 0.0)).abs() < 1e-12);
    }

    /// Trials until |ε| <= 1 mm on a plant with slope 1 + s.
    fn trials_to_converge(gains: LearningGains, s: f64) -> usize {
        let (y_p, mut y_f) = (0.25, 0.22);
        let mut l = Learning::new(&gains);
        for trial in 1..=20 {
            let eps = y_p - stop(y_f, 0.005, s);
            if eps.abs() <= 1e-3 {
                return trial;
            }
            y_f = l.update(&gains, y_f, eps, RES).0;
        }
        usize::MAX
    }

    #[test]
    fn lambda_adaptation_converges_on_a_slide_whose_stop_grows_with_y_f() {
        // s = 1: a fixed λ = 1 alternates for ever (ε_k+1 = -ε_k); the
        // adaptation halves λ at the first alternation and lands.
        let fixed = LearningGains {
            grow: 1.0,
            shrink: 1.0,
            ..LearningGains::default()
        };
        assert_eq!(trials_to_converge(fixed, 1.0), usize::MAX);
        assert!(trials_to_converge(LearningGains::default(), 1.0) <= 5);
        assert!(trials_to_converge(LearningGains::default(), 0.5) <= 5);
    }

    #[test]
    fn secant_update_lands_in_two_updates_on_a_linear_plant() {
        let gains = LearningGains {
            secant: true,
            ..LearningGains::default()
        };
        for s in [0.3, 1.0, 2.0] {
            let n = trials_to_converge(gains, s);
            assert!(n <= 3, "s = {s}: {n} trials");
        }
        let mut l = Learning::new(&gains);
        l.update(&gains, 0.22, 0.01, RES);
        let (_, rule) = l.update(&gains, 0.23, -0.01, RES);
        assert!(
            matches!(rule, Rule::Secant { slope } if (slope - 2.0).abs() < 1e-9),
            "{rule:?}"
        );
    }

    #[test]
    fn the_first_step_with_the_plants_slope_lands_on_a_linear_plant() {
        // y_s = y_f + 30 mm + 1.2·(y_f - 0.22): slope 2.2. From y_f = 210
        // mm (22 mm short), λ_0 = 1 steps the whole error and overshoots by
        // 1.2 times it; ε/g lands.
        let g = LearningGains::DEFAULT;
        let stop = |y_f: f64| y_f + 0.03 + 1.2 * (y_f - 0.22);
        let eps0 = 0.25 - stop(0.21);
        let mut plain = Learning::new(&g);
        let (next, _) = plain.update(&g, 0.21, eps0, RES);
        assert!(((0.25 - stop(next)) + 1.2 * eps0).abs() < 1e-12);
        let mut physics = Learning::new(&g);
        let (next, rule) = physics.update_with_slope(&g, 0.21, eps0, RES, Some(2.2));
        assert_eq!(rule, Rule::Physics { slope: 2.2 });
        assert!((0.25 - stop(next)).abs() < 1e-12);
        // Later updates are the λ rule, from λ = 1/g.
        let (_, rule) = physics.update_with_slope(&g, next, 1e-4, RES, Some(2.2));
        assert_eq!(rule, Rule::Lambda);
    }
}
