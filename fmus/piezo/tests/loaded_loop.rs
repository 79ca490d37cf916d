//! The controller's piezo loop (PI + notch at the loaded resonance, the
//! transducer's 25 um counts, one sample of delay) closed on this model,
//! payloads 0-10 kg: how fast it is inside one count, and that it stays
//! there without a limit cycle.
//!
//! Limit-cycle criterion: over the last 0.5 s (9-40 periods of the
//! loaded resonance), the transducer count does not change and u_a moves
//! by less than 1 mV (a limit cycle of the sampled loop shows as counts
//! that toggle and a swing of u_a), and what the stage still rings (the
//! hysteresis' kinks excite the resonance a little, which the notch does
//! not damp) is below 1 um peak-to-peak and decaying: smaller in the last
//! 0.25 s than in the 0.25 s before.

use controller::bec::piezo_pi::{PiGains, PiezoPi};
use controller::bec::quantiser;
use fmu_export::{Logger, Model, ModelVariables, StepContext, StepOutcome};
use piezo::Piezo;

const TS: f64 = 1e-3;
const RESOLUTION: f64 = 25e-6;
const Y_P: f64 = 0.25;

/// The stage at rest at 5 V with `payload`, initialized.
fn stage(payload: f64) -> Piezo {
    let mut p = Piezo::start();
    p.u = 5.0;
    p.m_payload = payload;
    p.validate().expect("valid parameters");
    let logger = Logger::silent();
    p.initialize(&StepContext::new(1e-6, &logger), 0.0)
        .expect("initialized");
    p
}

struct Run {
    /// True error y_p - y_load after each sample period [m].
    errors: Vec<f64>,
    counts: Vec<i64>,
    u_a: Vec<f64>,
}

impl Run {
    /// First time from which the true error stays within one count [s].
    fn inside_from(&self) -> Option<f64> {
        let last_out = self.errors.iter().rposition(|e| e.abs() > RESOLUTION);
        match last_out {
            Some(i) if i + 1 == self.errors.len() => None,
            Some(i) => Some((i + 1) as f64 * TS),
            None => Some(0.0),
        }
    }

    /// (count changes, u_a peak-to-peak [V], error peak-to-peak [m]) over
    /// the last `n` samples.
    fn tail(&self, n: usize) -> (usize, f64, f64) {
        let from = self.errors.len() - n;
        let changes = self.counts[from..]
            .windows(2)
            .filter(|w| w[0] != w[1])
            .count();
        (changes, ptp(&self.u_a[from..]), ptp(&self.errors[from..]))
    }

    /// The error's peak-to-peak over the last 250 samples is at most the
    /// one over the 250 before: the ringing dies out.
    fn ringing_decays(&self) -> bool {
        let n = self.errors.len();
        ptp(&self.errors[n - 250..]) <= ptp(&self.errors[n - 500..n - 250])
    }
}

fn ptp(x: &[f64]) -> f64 {
    let (lo, hi) = x
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(*v), hi.max(*v)));
    hi - lo
}

/// The slide braked at `y_p - e0`, the load on the stage; the loop's notch
/// tuned for `tuned_for` kg on the stage (None: no notch). `a_base` is the
/// slide's acceleration over time (the brake's slam).
fn close_loop(
    payload: f64,
    tuned_for: Option<f64>,
    e0: f64,
    seconds: f64,
    a_base: impl Fn(f64) -> f64,
) -> Run {
    let mut p = stage(payload);
    let gains = PiGains {
        f_stage: tuned_for.map_or(0.0, |m| stage(m).f_stage),
        zeta_stage: tuned_for.map_or(0.0, |m| stage(m).zeta_stage),
        ..PiGains::DEFAULT
    };
    gains.validate().expect("notch parameters");
    p.y_base = Y_P - e0 - p.x;
    p.calculate_outputs();
    let mut pi = PiezoPi::default();
    let logger = Logger::silent();
    let cx = StepContext::new(1e-6, &logger);
    let n = (seconds / TS).round() as usize;
    let mut run = Run {
        errors: Vec::with_capacity(n),
        counts: Vec::with_capacity(n),
        u_a: Vec::with_capacity(n),
    };
    for k in 0..n {
        let t = k as f64 * TS;
        // Sample the transducer, compute, and hold u_a over the period.
        let count = quantiser::count(p.y_load, RESOLUTION);
        let e = Y_P - quantiser::position(count, RESOLUTION);
        p.u = pi.step(&gains, e);
        p.a_base = a_base(t);
        p.calculate_outputs();
        assert_eq!(p.do_step(&cx, t, TS).unwrap(), StepOutcome::Completed);
        run.errors.push(Y_P - p.y_load);
        run.counts.push(count);
        run.u_a.push(p.u);
    }
    run
}

#[test]
fn the_loop_is_inside_one_count_within_0_3_s_and_stays_for_0_to_10_kg() {
    for payload in [0.0, 1.0, 2.0, 3.0, 5.0, 8.0, 10.0] {
        for e0 in [0.3e-3, -0.3e-3, 0.1e-3] {
            let run = close_loop(payload, Some(payload), e0, 2.0, |_| 0.0);
            let inside = run.inside_from();
            let (changes, u_ptp, e_ptp) = run.tail(500);
            println!(
                "payload {payload} kg, e0 {:+.1} mm: inside one count from {inside:?} s; last 0.5 s: {changes} count changes, u_a {u_ptp:.1e} V, error {:.1e} um pk-pk",
                e0 * 1e3,
                e_ptp * 1e6
            );
            let inside = inside.expect("inside one count at the end");
            assert!(inside < 0.3, "payload {payload}, e0 {e0}: {inside} s");
            assert_eq!(changes, 0, "payload {payload}: the count toggles");
            assert!(u_ptp < 1e-3, "payload {payload}: u_a swings {u_ptp} V");
            assert!(e_ptp < 1e-6, "payload {payload}: error swings {e_ptp} m");
            assert!(run.ringing_decays(), "payload {payload}: sustained ringing");
        }
    }
}

#[test]
fn without_the_notch_3_kg_limit_cycles() {
    // The same loop with the notch off: the old design on a loaded stage.
    let run = close_loop(3.0, None, 0.3e-3, 2.0, |_| 0.0);
    let (changes, u_ptp, _) = run.tail(500);
    println!("no notch, 3 kg: {changes} count changes, u_a {u_ptp:.2} V pk-pk");
    // The count toggles every few samples and u_a swings by 0.4 V
    // (30 um of stroke), for ever: the lightly damped resonance inside
    // the loop.
    assert!(run.inside_from().is_none());
    assert!(changes > 100, "{changes} count changes");
    assert!(u_ptp > 0.1, "u_a swings {u_ptp} V");
}

#[test]
fn a_notch_tuned_for_a_kilogram_more_or_less_still_settles() {
    // 3.5 kg on the stage, the notch set for 2.5 or 4.5 kg (f_stage off by
    // +17 % / -10 %): the payload need not be known exactly.
    for tuned in [2.5, 4.5] {
        let run = close_loop(3.5, Some(tuned), 0.3e-3, 2.0, |_| 0.0);
        let (changes, u_ptp, _) = run.tail(500);
        let inside = run.inside_from();
        println!("3.5 kg, notch for {tuned} kg: inside from {inside:?} s, {changes} count changes, u_a {u_ptp:.1e} V");
        assert!(inside.expect("settles") < 0.3);
        assert_eq!(changes, 0);
        assert!(u_ptp < 1e-3 && run.ringing_decays());
    }
}

#[test]
fn after_the_brake_slams_3_kg_settle_within_one_second() {
    // The default run's brake: the slide stops from 0.31 m/s within one
    // sample (312 m/s2 for 1 ms). The stage swings into its stops, then the
    // loop, running from the slam on, brings the error inside one count.
    let run = close_loop(3.0, Some(3.0), 0.3e-3, 2.0, |t| {
        if t < TS {
            312.0
        } else {
            0.0
        }
    });
    let inside = run.inside_from();
    let (changes, u_ptp, e_ptp) = run.tail(500);
    let swing = run.errors.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    println!(
        "3 kg after the slam: largest error {:.2} mm, inside one count from {inside:?} s, {changes} count changes, u_a {u_ptp:.1e} V, error {:.1e} um pk-pk",
        swing * 1e3,
        e_ptp * 1e6
    );
    assert!(swing > 0.5e-3, "the slam throws the stage: {swing}");
    assert!(inside.expect("settles") < 1.0);
    assert_eq!(changes, 0);
    assert!(u_ptp < 1e-3 && e_ptp < 5e-6 && run.ringing_decays());
}
