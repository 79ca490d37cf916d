//! The fine positioning loop: a sampled PI on the amplifier input u_a
//! (paper, section 4: "PI for piezoelectric one"; Table 1: u_a = 5 ± Δu_a).
//!
//! ```text
//!     e_k  = y_p - y_q,k                       (quantised load position)
//!     I_k  = I_k-1 + K_i·T_s·e_k               (unless it winds up, see below)
//!     u_a  = clamp(u_0 + K_p·e_k + I_k, u_min, u_max)
//! ```
//!
//! e > 0 raises u_a: the stage extends with u_a and the load position is
//! y_load = slide + x(u_a).
//!
//! Anti-windup by conditional integration: the integral is not advanced
//! when that would push an output already at a limit further into it, and it
//! is kept within [u_min - u_0, u_max - u_0], so that leaving a saturation
//! takes no unwinding time.
//!
//! Gain choice (defaults): the plant seen by the loop is the static stage
//! gain G ≈ 700 µm / 10 V = 70 µm/V behind the amplifier (slew-limited) and
//! the leaf-spring stage, a lightly damped resonator (piezo FMU defaults:
//! 81.6 Hz, ζ ≈ 0.05, so a resonant gain Q ≈ 10), and one sample of delay.
//! The loop must therefore stay well below 1 at the resonance, not only at
//! DC:
//! - K_p = 500 V/m: K_p·G·Q = 0.35 at the resonance. (A first choice of
//!   5000 V/m, tuned on a static plant, made the whole system limit-cycle
//!   at the stage resonance, u_a swinging rail to rail.) One count of
//!   error (25 µm) moves the stage by under a micrometre proportionally:
//!   no proportional limit cycle on the quantiser.
//! - K_i = 2e5 V/(m·s): crossover ω_c ≈ K_i·G = 14 rad/s (2.2 Hz), a
//!   factor 36 below the resonance (512 rad/s), where the integral path's
//!   gain is ω_c/ω_r·Q ≈ 0.27. The closed loop (static plant) has the time
//!   constant (1 + K_p·G)/(K_i·G) ≈ 74 ms; a 0.35 mm error (the piezo's
//!   half range) is inside one count after ~2.6 time constants (~0.2 s).
//!   The integral stops when the quantised error is zero, so the loop
//!   rests with |true error| <= half a count.
//!
//! A payload on the stage breaks that design: 3 kg moves the resonance to
//! 31 Hz at ζ = 0.018 (Q = 27), 10 kg to 18 Hz at ζ = 0.011 (Q = 47), and
//! K_p·G·Q alone reaches 0.95 and 1.65: the loop limit-cycles at the
//! resonance, u_a rail to rail. Gain scheduling (lower gains for heavier
//! payloads) would have to bring the integral's crossover below
//! ω_r/(2 G Q) = 2.4 rad/s at 10 kg: a time constant of 0.4 s, too slow to
//! finish within a second. Instead a **notch at the loaded resonance**
//! takes the resonance out of the loop, so the PI above sees the static
//! plant it was designed for whatever the payload:
//!
//! ```text
//!     u_a = clamp(u_0 + N(z)·(K_p·e_k + I_k), u_min, u_max)
//!     N(z) = (1 - 2 r_s cos(ω_s T_s) z^-1 + r_s² z^-2) / (1 - 2 r_d cos(ω_d T_s) z^-1 + r_d² z^-2) · g
//! ```
//!
//! Its zeros sit on the stage's poles as the sampled loop sees them
//! (matched pole-zero: z = exp(s_p T_s), s_p = ω_n(-ζ ± j√(1-ζ²)) from
//! f_stage and ζ_stage, the piezo FMU's calculated parameters of the same
//! name); its poles are the same resonance at ζ = 0.7, and g makes its
//! DC gain 1. Measured on the piezo model in closed loop (fmus/piezo,
//! tests/loaded_loop.rs): 0-10 kg all settle within one count in under
//! 0.2 s, and a notch tuned for 2.5 or 4.5 kg still does with 3.5 kg moving.
//! f_stage = 0 switches the notch off (the pure PI of before).

use serde::{Deserialize, Serialize};

/// Gains and limits of the PI.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PiGains {
    /// Proportional gain [V/m].
    pub kp: f64,
    /// Integral gain [V/(m·s)].
    pub ki: f64,
    /// Sample period [s].
    pub ts: f64,
    /// Nominal (starting) amplifier input [V].
    pub u0: f64,
    pub u_min: f64,
    pub u_max: f64,
    /// Resonance of the loaded stage the notch takes out [Hz]; 0: no notch.
    pub f_stage: f64,
    /// Its damping ratio.
    pub zeta_stage: f64,
}

impl PiGains {
    /// The FMU's start values (loop design: the FMU parameters' docs).
    pub const DEFAULT: Self = Self {
        kp: 500.0,
        ki: 2e5,
        ts: 1e-3,
        u0: 5.0,
        u_min: 0.0,
        u_max: 10.0,
        // The piezo FMU's unloaded stage: 0.5 kg on 131.3 N/mm, 25 N.s/m.
        f_stage: 81.557,
        zeta_stage: 0.0488,
    };

    /// The notch's parameters are a resonance the sampled loop can see.
    // `!(a < b)` on purpose: it refuses NaN too.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn validate(&self) -> Result<(), (&'static str, f64, String)> {
        let nyquist = 0.5 / self.ts;
        if !(self.f_stage >= 0.0 && self.f_stage < nyquist) {
            return Err((
                "f_piezo_stage",
                self.f_stage,
                format!("must be in [0, {nyquist}) Hz, below the Nyquist frequency of T_s (0: no notch)"),
            ));
        }
        if !(self.zeta_stage >= 0.0 && self.zeta_stage < 1.0) {
            return Err((
                "zeta_piezo_stage",
                self.zeta_stage,
                "must be in [0, 1): an oscillating resonance".into(),
            ));
        }
        Ok(())
    }
}

/// Damping ratio the notch gives the resonance instead of the stage's.
const NOTCH_DAMPING: f64 = 0.7;

/// The notch: `b` and `a` of N(z), a[0] = 1.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Notch {
    b: [f64; 3],
    a: [f64; 3],
}

impl Notch {
    /// None when the gains switch it off.
    fn of(g: &PiGains) -> Option<Self> {
        if g.f_stage == 0.0 {
            return None;
        }
        let omega = 2.0 * std::f64::consts::PI * g.f_stage;
        // 1 - 2 Re(p) z^-1 + |p|^2 z^-2 for p = exp(s T_s), s the pole of
        // a resonance at omega with damping zeta.
        let pair = |zeta: f64| {
            let r = (-zeta * omega * g.ts).exp();
            let c = (omega * (1.0 - zeta * zeta).sqrt() * g.ts).cos();
            [1.0, -2.0 * r * c, r * r]
        };
        let (mut b, a) = (pair(g.zeta_stage), pair(NOTCH_DAMPING));
        let gain = a.iter().sum::<f64>() / b.iter().sum::<f64>();
        b.iter_mut().for_each(|c| *c *= gain);
        Some(Self { b, a })
    }
}

/// The notch's last two inputs and outputs (direct form I).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct NotchMemory {
    input: [f64; 2],
    output: [f64; 2],
}

impl NotchMemory {
    fn filter(&mut self, n: &Notch, x: f64) -> f64 {
        let (i, o) = (self.input, self.output);
        let y = n.b[0] * x + n.b[1] * i[0] + n.b[2] * i[1] - n.a[1] * o[0] - n.a[2] * o[1];
        self.input = [x, i[0]];
        self.output = [y, o[0]];
        y
    }
}

impl Default for PiGains {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// PI memory.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PiezoPi {
    /// Integral part [V], relative to u_0.
    pub integral: f64,
    /// The last sample wanted more than a limit gives (output clamped, or
    /// integration held back by the anti-windup).
    pub limited: bool,
    /// The notch's memory (zero: the PI's output was 0 before).
    pub notch: NotchMemory,
}

impl PiezoPi {
    /// One sample: the new amplifier input for the error `e` [m].
    pub fn step(&mut self, g: &PiGains, e: f64) -> f64 {
        let p = g.kp * e;
        let di = g.ki * g.ts * e;
        let trial = g.u0 + p + self.integral + di;
        let winds_up = (trial > g.u_max && di > 0.0) || (trial < g.u_min && di < 0.0);
        if !winds_up {
            self.integral += di;
        }
        self.integral = self.integral.clamp(g.u_min - g.u0, g.u_max - g.u0);
        let pi = p + self.integral;
        let demand = g.u0
            + match Notch::of(g) {
                Some(n) => self.notch.filter(&n, pi),
                None => pi,
            };
        self.limited = winds_up || demand > g.u_max || demand < g.u_min;
        demand.clamp(g.u_min, g.u_max)
    }

    /// True when the last sample asked for more than the limits give: the
    /// stage cannot go further. (Not "u at a limit": conditional
    /// integration stops the integral where the output touches the limit,
    /// which may leave u a hair inside it.)
    pub fn saturated(&self) -> bool {
        self.limited
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = 70e-6; // m/V
    const RES: f64 = 0.025e-3;

    /// Close the loop on a stage x = G·(u - 5 V) behind a first-order lag of
    /// `tau`, quantised sensor, one sample of delay; returns the error
    /// history [m] (true, not quantised) for an initial error `e0`.
    fn close_loop(e0: f64, tau: f64, n: usize) -> (Vec<f64>, Vec<f64>) {
        let g = PiGains::default();
        let mut pi = PiezoPi::default();
        let (y_p, slide) = (0.25, 0.25 - e0);
        let mut x = 0.0;
        let (mut errs, mut us) = (Vec::new(), Vec::new());
        for _ in 0..n {
            let y = slide + x;
            let y_q = (y / RES).round() * RES;
            let u = pi.step(&g, y_p - y_q);
            // plant over one sample with u held (exact for the lag)
            let target = G * (u - g.u0);
            x = target + (x - target) * (-g.ts / tau).exp();
            errs.push(y_p - (slide + x));
            us.push(u);
        }
        (errs, us)
    }

    #[test]
    fn corrects_the_piezo_half_range_within_a_count_and_stays() {
        for e0 in [0.3e-3, -0.3e-3, 0.1e-3, -0.04e-3] {
            for tau in [0.2e-3, 1e-3, 3e-3] {
                let (errs, _) = close_loop(e0, tau, 400);
                let first_inside = errs
                    .iter()
                    .position(|e| e.abs() <= RES)
                    .expect("never inside one count");
                assert!(
                    first_inside < 200,
                    "e0 = {e0}, tau = {tau}: inside one count only after {first_inside} samples"
                );
                let worst_after = errs[first_inside + 50..]
                    .iter()
                    .fold(0.0f64, |m, e| m.max(e.abs()));
                assert!(
                    worst_after <= RES,
                    "e0 = {e0}, tau = {tau}: left the band: {worst_after}"
                );
                assert!(
                    errs.last().unwrap().abs() <= RES / 2.0 + 1e-12,
                    "rests within half a count"
                );
            }
        }
    }

    #[test]
    fn no_overshoot_beyond_one_count() {
        let (errs, _) = close_loop(0.3e-3, 1e-3, 400);
        let overshoot = errs.iter().fold(0.0f64, |m, e| m.max(-e));
        assert!(overshoot <= RES, "overshoot {overshoot}");
    }

    #[test]
    fn output_stays_within_limits_and_does_not_wind_up() {
        let g = PiGains::default();
        let mut pi = PiezoPi::default();
        // A large error the stage cannot correct: u goes to 10 V and stays.
        for _ in 0..10_000 {
            let u = pi.step(&g, 2e-3);
            assert!((g.u_min..=g.u_max).contains(&u));
            assert!((g.u_min..=g.u_max).contains(&u));
        }
        assert!(pi.saturated(), "asking for more than 10 V is saturation");
        assert!(pi.integral <= g.u_max - g.u0);
        // The sign flips: the output leaves the limit at the very next sample.
        let u = pi.step(&g, -1e-4);
        assert!(u < g.u_max, "wound up: {u}");
    }

    #[test]
    fn starts_from_nominal_and_zero_error_keeps_it() {
        let g = PiGains::default();
        let mut pi = PiezoPi::default();
        assert_eq!(pi.step(&g, 0.0), 5.0);
        let u = pi.step(&g, 1e-4);
        assert!(u > 5.0, "positive error must raise u_a");
        assert!(!pi.saturated());
    }

    /// Steps a resonator x'' + 2 zeta w x' + w^2 x = w^2 u (DC gain 1) with u
    /// held over each sample (RK4, 100 substeps) through `filter`; returns
    /// x at the samples for a unit step of the filter's input.
    fn resonator_step(g: &PiGains, f: f64, zeta: f64, notch: bool, n: usize) -> Vec<f64> {
        let w = 2.0 * std::f64::consts::PI * f;
        let rhs = |x: [f64; 2], u: f64| [x[1], w * w * (u - x[0]) - 2.0 * zeta * w * x[1]];
        let (mut x, mut mem, sub) = ([0.0f64; 2], NotchMemory::default(), 100);
        let notch_of = Notch::of(g).unwrap();
        let h = g.ts / sub as f64;
        let mut out = Vec::with_capacity(n);
        for _ in 0..n {
            let u = if notch {
                mem.filter(&notch_of, 1.0)
            } else {
                1.0
            };
            for _ in 0..sub {
                let k1 = rhs(x, u);
                let k2 = rhs([x[0] + 0.5 * h * k1[0], x[1] + 0.5 * h * k1[1]], u);
                let k3 = rhs([x[0] + 0.5 * h * k2[0], x[1] + 0.5 * h * k2[1]], u);
                let k4 = rhs([x[0] + h * k3[0], x[1] + h * k3[1]], u);
                for j in 0..2 {
                    x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
                }
            }
            out.push(x[0]);
        }
        out
    }

    #[test]
    fn notch_turns_the_lightly_damped_stage_into_a_well_damped_one() {
        // 3 kg (31 Hz, zeta 0.018) and 10 kg (18 Hz, 0.011): a step into the
        // bare resonator overshoots by exp(-pi zeta/sqrt(1-zeta^2)) ~ 95 %
        // and still rings a second later; through the notch it is the
        // response of zeta = 0.7 (4.6 % overshoot), sampled.
        for (f, zeta) in [(30.82, 0.0184), (17.80, 0.0106), (81.56, 0.0488)] {
            let g = PiGains {
                f_stage: f,
                zeta_stage: zeta,
                ..PiGains::DEFAULT
            };
            let bare = resonator_step(&g, f, zeta, false, 1000);
            let shaped = resonator_step(&g, f, zeta, true, 1000);
            let overshoot = |x: &[f64]| x.iter().cloned().fold(f64::MIN, f64::max) - 1.0;
            let closed = (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
            assert!(
                (overshoot(&bare) - closed).abs() < 0.05,
                "{f} Hz bare {}",
                overshoot(&bare)
            );
            assert!(
                overshoot(&shaped) < 0.08,
                "{f} Hz shaped {}",
                overshoot(&shaped)
            );
            // After five periods: within 0.1 % of the final value.
            let settled = (5.0 / f / g.ts) as usize;
            let worst = shaped[settled..]
                .iter()
                .fold(0.0f64, |m, x| m.max((x - 1.0).abs()));
            assert!(worst < 1e-3, "{f} Hz: {worst} after five periods");
            let ringing = bare[settled..]
                .iter()
                .fold(0.0f64, |m, x| m.max((x - 1.0).abs()));
            assert!(
                ringing > 0.1,
                "{f} Hz: the bare stage still rings: {ringing}"
            );
        }
    }

    #[test]
    fn notch_parameters_must_be_a_resonance_the_loop_can_sample() {
        let with = |f: f64, zeta: f64| PiGains {
            f_stage: f,
            zeta_stage: zeta,
            ..PiGains::DEFAULT
        };
        assert!(with(0.0, 0.0).validate().is_ok(), "0: no notch");
        assert!(with(81.6, 0.05).validate().is_ok());
        let (name, _, why) = with(500.0, 0.05).validate().unwrap_err();
        assert_eq!(name, "f_piezo_stage");
        assert!(why.contains("Nyquist"), "{why}");
        assert_eq!(
            with(f64::NAN, 0.05).validate().unwrap_err().0,
            "f_piezo_stage"
        );
        assert_eq!(
            with(30.0, 1.0).validate().unwrap_err().0,
            "zeta_piezo_stage"
        );
        assert_eq!(
            with(30.0, -0.1).validate().unwrap_err().0,
            "zeta_piezo_stage"
        );
    }

    #[test]
    fn no_notch_is_the_plain_pi() {
        let g = PiGains {
            f_stage: 0.0,
            ..PiGains::DEFAULT
        };
        let mut pi = PiezoPi::default();
        // 5 V + K_p e + K_i T_s e, the first sample, and the same error
        // again adds one more K_i T_s e: no filter in between.
        let u = pi.step(&g, 1e-4);
        assert!((u - (5.0 + 0.05 + 0.02)).abs() < 1e-12, "{u}");
        let u = pi.step(&g, 1e-4);
        assert!((u - (5.0 + 0.05 + 0.04)).abs() < 1e-12, "{u}");
    }
}
