//! The BEC program against a scripted plant (no FFI): Table 1, the phase
//! order of Fig. 3, convergence of the learning law (eq. 32), λ adaptation,
//! the piezo phase, and every way it must end in Failed.

mod common;

use common::{run, Plant, RES};
use controller::bec::{Phase, Settings};
use Phase::*;

const Y_P: f64 = 0.25;

fn settings() -> Settings {
    Settings::default()
}

#[test]
fn defaults_are_the_papers_experiment() {
    let s = settings();
    assert_eq!((s.y_p, s.y_r, s.y_f0, s.eps_p), (0.25, 0.2, 0.22, 1e-3));
    assert_eq!((s.resolution, s.u_coil, s.pi.u0), (0.025e-3, 24.0, 5.0));
    assert!(s.validate().is_ok());
}

#[test]
fn table_1_signals_in_every_phase() {
    // Trial 2 ends 0.2 mm past y_p: the piezo has something to correct.
    let mut p = Plant::new(0.0, 0.0).with_noise(0.45, 1);
    p.stop = Box::new(|y_f, k, _| y_f + 0.02 + if k == 2 { 0.2e-3 } else { 0.0 });
    let r = run(settings(), p, 5.0);
    assert_eq!(r.last().phase, Done);
    let mut seen = [false; 8];
    let mut u_a_piezo_last = None;
    let mut u_a_done = None;
    for row in &r.rows {
        let s = row.signals;
        seen[row.phase.code() as usize] = true;
        let valves = (s.u1, s.u2, s.u3);
        match row.phase {
            Reference | S => assert_eq!((valves, s.u_a), ((0.0, 0.0, 0.0), 5.0), "{row:?}"),
            Ar => assert_eq!((valves, s.u_a), ((24.0, 0.0, 24.0), 5.0), "{row:?}"),
            Al => assert_eq!((valves, s.u_a), ((0.0, 0.0, 24.0), 5.0), "{row:?}"),
            Rr => assert_eq!((valves, s.u_a), ((0.0, 24.0, 24.0), 5.0), "{row:?}"),
            Piezo => {
                assert_eq!(valves, (0.0, 0.0, 0.0), "{row:?}");
                assert!((0.0..=10.0).contains(&s.u_a), "{row:?}");
                u_a_piezo_last = Some(s.u_a);
            }
            Done => {
                assert_eq!(valves, (0.0, 0.0, 0.0));
                // The sample that decides Done is the PI's last: its output
                // is held from then on, unchanged.
                let held = *u_a_done.get_or_insert(s.u_a);
                assert_eq!(s.u_a, held, "Done holds the last u_a of the PI");
                let last_step = (s.u_a - u_a_piezo_last.unwrap()).abs();
                assert!(
                    last_step < 0.05,
                    "the PI's last step is small: {last_step} V"
                );
            }
            Failed => unreachable!(),
        }
    }
    assert_eq!(seen, [true, true, true, true, true, true, true, false]);
    // 5 ± Δu_a: the PI corrected the accepted trial's error ε (about
    // -0.2 mm, and the start's offset from y_r) at 70 µm/V: ε/70e-6 V.
    let eps = r.last().epsilon;
    assert!((-0.45e-3..=0.0).contains(&eps), "ε = {eps}");
    let du = u_a_done.unwrap() - 5.0;
    assert!((du - eps / 70e-6).abs() < 0.5, "Δu_a = {du}, ε = {eps}");
}

#[test]
fn phase_order_of_fig_3() {
    // d = 20 mm: trial 1 from the origin stops at 240 mm (ε = +10 mm), the
    // learned y_f = 230 mm lands on 250 mm in trial 2, then the piezo.
    let r = run(settings(), Plant::new(0.0, 0.02), 5.0);
    assert_eq!(
        r.phases(),
        [Reference, Ar, Al, S, Rr, S, Ar, Al, S, Piezo, Done]
    );
    assert_eq!(r.last().trial, 2);
}

#[test]
fn every_transition_is_one_of_fig_3_and_4() {
    let allowed = [
        (Reference, Ar),
        (Reference, Rr),
        (Ar, Al),
        (Al, S),
        (S, Rr),
        (S, Ar),
        (S, Piezo),
        (Rr, S),
        (Piezo, Done),
        (Piezo, Rr),
    ];
    for d in [0.005, 0.013, 0.027, 0.04] {
        let r = run(settings(), Plant::new(0.0, d).with_noise(0.45, 7), 10.0);
        let p = r.phases();
        for w in p.windows(2) {
            assert!(
                allowed.contains(&(w[0], w[1])),
                "d = {d}: {:?} -> {:?} in {p:?}",
                w[0],
                w[1]
            );
        }
        // S after RR always leads to AR, S after AL never does.
        for w in p.windows(3) {
            if w[1] == S {
                assert_eq!(w[0] == Rr, w[2] == Ar, "d = {d}: {p:?}");
            }
        }
    }
}

#[test]
fn learned_braking_start_converges_within_5_trials_for_d_from_5_to_40_mm() {
    let mut worst_trials = 0;
    for d_mm in 5..=40 {
        let d = d_mm as f64 * 1e-3;
        for seed in 1..=3 {
            let r = run(settings(), Plant::new(0.0, d).with_noise(0.45, seed), 10.0);
            let last = r.last();
            assert_eq!(
                last.phase,
                Done,
                "d = {d_mm} mm, seed {seed}: {:?}",
                r.warnings()
            );
            assert!(last.trial <= 5, "d = {d_mm} mm: {} trials", last.trial);
            worst_trials = worst_trials.max(last.trial);
            // the learned y_f is within ε_p of the one that lands on y_p
            assert!(
                (last.y_f - (Y_P - d)).abs() <= 1e-3,
                "d = {d_mm} mm: y_f = {}",
                last.y_f
            );
            // the gross error of the accepted trial, and the final error
            assert!(last.epsilon.abs() <= 0.35e-3, "ε = {}", last.epsilon);
            assert!(
                (last.load - Y_P).abs() <= 1.5 * RES,
                "d = {d_mm} mm: final error {}",
                last.load - Y_P
            );
        }
    }
    // A stop that does not depend on y_f is learned exactly by λ_0 = 1 in
    // one update; trial 2 may still miss by the first retract's error (up
    // to 1.6 mm here, where trial 1 stops within a stopping distance of
    // y_r and the retract brakes as it starts), which trial 3 then lands.
    assert!(worst_trials <= 3, "{worst_trials}");
}

/// λ after each learning update, from the log.
fn lambdas(r: &common::Run) -> Vec<f64> {
    let mut out = Vec::new();
    let mut last_trial = 0;
    for row in &r.rows {
        if row.phase == Rr && row.trial != last_trial {
            last_trial = row.trial;
            out.push(row.lambda);
        }
    }
    out
}

#[test]
fn lambda_shrinks_when_the_sign_alternates_and_grows_while_it_stays() {
    // Stop grows twice as fast as y_f (slope 2): λ = 1 overshoots, ε flips.
    let mut p = Plant::new(0.0, 0.0);
    p.stop = Box::new(|y_f, _, _| y_f + 0.005 + (y_f - 0.2));
    let r = run(settings(), p, 10.0);
    assert_eq!(r.last().phase, Done, "{:?}", r.warnings());
    assert!(r.last().trial <= 5);
    let l = lambdas(&r);
    assert_eq!(l[..2], [1.0, 0.5], "{l:?}");

    // Stop grows half as fast as y_f (slope 0.5; lands from y_f = 235 mm):
    // λ = 1 is too timid, ε keeps its sign, λ grows.
    let mut p = Plant::new(0.0, 0.0);
    p.stop = Box::new(|y_f, _, _| 0.5 * y_f + 0.1325);
    let r = run(settings(), p, 10.0);
    assert_eq!(r.last().phase, Done, "{:?}", r.warnings());
    let l = lambdas(&r);
    assert_eq!(l[..3], [1.0, 1.5, 2.25], "{l:?}");
    assert!(r.last().trial <= 5, "{} trials", r.last().trial);
}

#[test]
fn secant_option_converges_on_a_slide_whose_stop_grows_with_y_f() {
    let mut s = settings();
    s.learning.secant = true;
    let mut p = Plant::new(0.0, 0.0);
    p.stop = Box::new(|y_f, _, _| y_f + 0.005 + 1.5 * (y_f - 0.2));
    let r = run(s, p, 10.0);
    assert_eq!(r.last().phase, Done, "{:?}", r.warnings());
    assert!(r.last().trial <= 3, "{} trials", r.last().trial);
}

#[test]
fn stall_in_ar_ends_in_failed() {
    let mut p = Plant::new(0.0, 0.02).with_noise(0.45, 3);
    p.stuck_ar = true;
    let r = run(settings(), p, 10.0);
    assert_eq!(r.last().phase, Failed);
    assert!(
        r.warnings().iter().any(|w| w.contains("stall in AR")),
        "{:?}",
        r.warnings()
    );
    // rest (30 ms) + t_stall (0.5 s)
    assert!(r.last().t < 0.6, "gave up only at {}", r.last().t);
    let s = r.last().signals;
    assert_eq!(
        (s.u1, s.u2, s.u3, s.u_a),
        (0.0, 0.0, 0.0, 5.0),
        "Failed clamps the brake"
    );
}

#[test]
fn stall_in_rr_ends_in_failed() {
    let mut p = Plant::new(0.0, 0.02);
    p.stuck_rr = true;
    let r = run(settings(), p, 10.0);
    assert_eq!(r.last().phase, Failed);
    assert!(
        r.warnings().iter().any(|w| w.contains("stall in RR")),
        "{:?}",
        r.warnings()
    );
}

#[test]
fn overshoot_past_the_stroke_ends_in_failed() {
    let r = run(settings(), Plant::new(0.0, 0.3), 10.0);
    assert_eq!(r.last().phase, Failed);
    assert_eq!(r.phases(), [Reference, Ar, Al, Failed]);
    assert!(
        r.warnings().iter().any(|w| w.contains("overshoot")),
        "{:?}",
        r.warnings()
    );
}

#[test]
fn more_trials_than_the_maximum_end_in_failed() {
    // The stop wanders by ±5 mm from trial to trial: no y_f can be learned.
    let mut p = Plant::new(0.0, 0.0);
    p.stop = Box::new(|y_f, k, _| y_f + 0.02 + if k % 2 == 0 { 0.005 } else { -0.005 });
    let r = run(settings(), p, 30.0);
    assert_eq!(r.last().phase, Failed);
    assert_eq!(r.last().trial, 10);
    assert!(
        r.warnings().iter().any(|w| w.contains("max_trials")),
        "{:?}",
        r.warnings()
    );
}

#[test]
fn a_gross_error_within_eps_p_but_beyond_the_piezo_range_takes_another_trial() {
    // Trial 2 ends 0.6 mm short (within ε_p = 1 mm, outside ±0.35 mm): a
    // third trial, which overshoots by the 0.6 mm learned from that one-off
    // disturbance; the fourth lands. (The piezo's range alone decides:
    // ε_gross as wide as it.)
    let mut p = Plant::new(0.0, 0.0);
    p.stop = Box::new(|y_f, k, _| y_f + 0.02 - if k == 2 { 0.6e-3 } else { 0.0 });
    let mut s = settings();
    s.eps_gross = s.piezo_range;
    let r = run(s, p, 10.0);
    let trial = [Rr, S, Ar, Al, S];
    let expected: Vec<_> = [Reference, Ar, Al, S]
        .into_iter()
        .chain(trial.repeat(3))
        .chain([Piezo, Done])
        .collect();
    assert_eq!(r.phases(), expected);
    assert!(r.notes.iter().any(
        |n| matches!(n, controller::bec::Note::Event(m) if m.contains("beyond the piezo's range"))
    ));
}

#[test]
fn done_means_the_true_error_is_within_eps_piezo() {
    // A reading of n counts leaves the true position anywhere in that
    // count: Done must wait for the measured error the true one cannot
    // exceed ε_piezo from. Gross errors that leave the stage at every
    // fraction of a count, and stages of several gains, so that the PI
    // settles at every part of a count; a slow stage (50 ms lag), so
    // that the error creeps through its last count for longer than
    // t_settle (with |ε| <= one count measured, 1.16 counts true).
    let mut fractions = Vec::new();
    for (i, gross) in [0.1e-3, 0.213e-3, -0.137e-3, 0.3e-3, -0.29e-3, 0.0071e-3]
        .into_iter()
        .enumerate()
    {
        for gain in [40e-6, 70e-6, 110e-6] {
            let mut p = Plant::new(0.0, 0.0);
            p.stop = Box::new(move |y_f, k, _| y_f + 0.02 + if k == 2 { gross } else { 0.0 });
            p.gain = gain;
            p.tau_piezo = 0.05;
            let r = run(settings(), p, 10.0);
            assert_eq!(r.last().phase, Done, "gross {gross}, gain {gain}");
            let error = r.last().load - Y_P;
            assert!(
                error.abs() <= RES + 1e-12,
                "case {i}, gain {gain}: true final error {error} m past one count"
            );
            fractions.push(error / RES);
        }
    }
    // The cases do reach the count's edges, not only its centre.
    assert!(fractions.iter().any(|f| f.abs() > 0.3), "{fractions:?}");
}

#[test]
fn a_target_between_two_counts_is_held_at_the_nearer_count_and_done() {
    // A target that is not a multiple of the resolution (any y_p a user
    // or a sweep picks) can never be read as zero error. The loop holds
    // the count nearest the target, which is within the band: Done, the
    // true error within one count. Before, the PI drove the measured
    // error itself to zero and hunted between the two counts beside the
    // target until the piezo phase timed out (Failed).
    for fraction in [0.2, 0.45, 0.499, 0.501, 0.55, 0.8] {
        let mut s = settings();
        s.y_p = Y_P + fraction * RES;
        let y_p = s.y_p;
        let r = run(s, Plant::new(0.0, 0.03), 10.0);
        assert_eq!(
            r.last().phase,
            Done,
            "target {fraction} of a count past a count"
        );
        let error = r.last().load - y_p;
        assert!(
            error.abs() <= RES + 1e-12,
            "target {fraction} of a count past a count: true final error {error} m past one count"
        );
    }
}

/// The trial (1-based) that went to the piezo, and how far off it was.
fn accepted(r: &common::Run) -> (u32, f64) {
    let w = r
        .rows
        .windows(2)
        .find(|w| w[0].phase == S && w[1].phase == Piezo)
        .expect("a trial went to the piezo");
    (w[1].trial, w[1].epsilon)
}

#[test]
fn a_trial_beyond_eps_gross_takes_another_while_trials_remain() {
    // Trial 1 lands 2 mm short, then every trial 0.3 mm short of y_p
    // (within the piezo's 0.35 mm, beyond the paper's 0.2 mm) until trial
    // `good`, which lands on it: up to trials_gross = 4 a trial 0.3 mm
    // off costs another, after it the piezo takes the 0.3 mm.
    for (good, expected_trial) in [(3, 3), (10, 5)] {
        let mut p = Plant::new(0.0, 0.0);
        p.stop = Box::new(move |y_f, k, _| match k {
            1 => y_f + 0.028,
            k if k < good => Y_P - 0.3e-3,
            _ => Y_P,
        });
        let r = run(settings(), p, 10.0);
        assert_eq!(r.last().phase, Done, "{:?}", r.warnings());
        let (k, eps) = accepted(&r);
        assert_eq!(k, expected_trial, "good from trial {good}: ε {eps}");
        if good > 5 {
            assert!(eps.abs() > settings().eps_gross, "{eps}");
        } else {
            assert!(eps.abs() <= settings().eps_gross, "{eps}");
        }
    }
}

#[test]
fn a_piezo_that_cannot_reach_goes_back_to_a_pneumatic_trial() {
    // The stage gives 10 µm/V instead of 70: ±50 µm from 5 V cannot correct
    // a 0.2 mm gross error, the PI saturates and the BEC retracts.
    let mut p = Plant::new(0.0, 0.0);
    p.stop = Box::new(|y_f, k, _| y_f + 0.02 + if k == 2 { 0.2e-3 } else { 0.0 });
    p.gain = 10e-6;
    let r = run(settings(), p, 10.0);
    let ph = r.phases();
    let i = ph.iter().position(|&x| x == Piezo).unwrap();
    assert_eq!(ph[i + 1], Rr, "{ph:?}");
    // The learning goes on from the gross error of the aborted trial (λ
    // halves at each alternation) until a trial lands within the weak
    // stage's ±50 µm.
    assert_eq!(r.last().phase, Done, "{ph:?}");
    assert!(r.last().trial >= 3);
    assert!((r.last().load - Y_P).abs() <= 1.5 * RES);
}

#[test]
fn a_start_beyond_the_braking_start_retracts_first() {
    let r = run(settings(), Plant::new(0.3, 0.02), 10.0);
    assert_eq!(r.phases()[..5], [Reference, Rr, S, Ar, Al]);
    assert_eq!(r.last().phase, Done);
}

#[test]
fn eq_31_gives_the_first_braking_start_when_asked() {
    use controller::bec::state_machine::CoastData;
    let mut s = settings();
    s.eq31 = Some(CoastData {
        m_r: 3.0,
        c_eta: 60.0,
        f_resist: 20.0,
        v_f: 0.8,
        t_release: 0.028,
    });
    let y_f = s.y_f_start();
    assert!((0.2..0.25).contains(&y_f), "{y_f}");
    // The plant whose coast is exactly eq. 31's distance lands in trial 1.
    let coast = Y_P - y_f;
    let r = run(s, Plant::new(0.0, coast), 5.0);
    assert_eq!(r.last().phase, Done);
    assert_eq!(r.last().trial, 1);
}

#[test]
fn constant_reading_never_hangs() {
    // Whatever constant position the controller reads, it ends Done or
    // Failed in bounded time (here: the timeouts, at most a few seconds).
    for y in [-0.01, 0.0, 0.1, 0.2, 0.22, 0.25, 0.3, 0.6] {
        let mut bec = controller::bec::Bec::new(settings(), y);
        let mut k = 0u64;
        while !bec.phase().is_terminal() {
            bec.sample(y);
            k += 1;
            assert!(k < 100_000, "y = {y}: still in {:?}", bec.phase());
        }
    }
}

#[test]
fn invalid_settings_are_refused_by_name() {
    type Change = Box<dyn Fn(&mut Settings)>;
    let cases: Vec<(&str, Change)> = vec![
        ("T_s", Box::new(|s| s.ts = 0.0)),
        ("resolution", Box::new(|s| s.resolution = -1.0)),
        ("y_r", Box::new(|s| s.y_r = 0.3)),
        ("y_f0", Box::new(|s| s.y_f0 = 0.26)),
        ("y_f0", Box::new(|s| s.y_f0 = 0.19)),
        ("eps_piezo", Box::new(|s| s.eps_piezo = 2e-3)),
        ("lambda_grow", Box::new(|s| s.learning.grow = 0.9)),
        ("lambda_shrink", Box::new(|s| s.learning.shrink = 1.1)),
        ("u_a_nominal", Box::new(|s| s.pi.u0 = 11.0)),
        ("t_standstill", Box::new(|s| s.t_standstill = 1e-4)),
        ("max_trials", Box::new(|s| s.max_trials = 0)),
        ("y_limit", Box::new(|s| s.y_limit = 0.2)),
    ];
    for (name, change) in cases {
        let mut s = settings();
        change(&mut s);
        let err = s.validate().expect_err(name);
        assert_eq!(err.0, name, "{err:?}");
    }
}

/// Slide position minus y_f at each AR -> AL switch, and the trials of
/// each run, on a slide at top speed `v` that coasts a fixed distance.
fn switch_scatter(s: &Settings, v: f64) -> (Vec<f64>, Vec<(u32, Phase)>) {
    let (mut deltas, mut outcomes) = (Vec::new(), Vec::new());
    for d_mm in 5..=40 {
        let mut p = Plant::physical(0.0, d_mm as f64 * 1e-3).with_noise(0.45, d_mm);
        p.v_ar = v;
        let r = run(s.clone(), p, 20.0);
        // y_f of each trial, as it was when AL began
        let y_fs = r
            .rows
            .windows(2)
            .filter(|w| w[0].phase != Al && w[1].phase == Al);
        for (at, w) in r.switches.iter().zip(y_fs) {
            deltas.push(at - w[1].y_f);
        }
        outcomes.push((r.last().trial, r.last().phase));
    }
    (deltas, outcomes)
}

/// The sampled switch rules (no timer): the first sample past y_f, or
/// the nearest one.
fn sampled(predictive: bool) -> Settings {
    let mut s = settings();
    (s.predictive_switch, s.timer_switch) = (predictive, false);
    s
}

fn range(x: &[f64]) -> (f64, f64) {
    (
        x.iter().cloned().fold(f64::INFINITY, f64::min),
        x.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
    )
}

#[test]
fn predictive_switch_centres_and_halves_the_switch_scatter() {
    let v = 0.8;
    let half = 0.5 * v * 1e-3;
    let (plain, _) = switch_scatter(&sampled(false), v);
    let (pred, outcomes) = switch_scatter(&sampled(true), v);
    let (lo, hi) = range(&plain);
    println!("first sample past y_f: switch at y_f + [{lo}, {hi}] m");
    assert!(lo >= -RES && hi <= 2.0 * half + RES, "[{lo}, {hi}]");
    assert!(
        hi > 1.2 * half,
        "the plain rule scatters over more than half a sample of travel: {hi}"
    );
    let (lo, hi) = range(&pred);
    println!("nearest sample: switch at y_f + [{lo}, {hi}] m");
    assert!(
        lo >= -half - 2.0 * RES && hi <= half + 2.0 * RES,
        "[{lo}, {hi}]"
    );
    // And the jittery slide still lands: every run ends Done.
    let trials: Vec<u32> = outcomes.iter().map(|o| o.0).collect();
    println!("trials to Done with the switch scatter: {trials:?}");
    assert!(outcomes.iter().all(|o| o.1 == Done), "{outcomes:?}");
}

#[test]
fn the_braking_timer_switches_within_three_counts_of_y_f() {
    // At 0.8 m/s a sample is 0.8 mm of travel; the timer at the predicted
    // crossing leaves the count's quantisation of position and speed:
    // the position read is off by up to 0.5 + 0.45 (noise) counts, the
    // last count difference by up to 1 + 2·0.45 counts, which over the at
    // most one sample to the crossing moves it by as many counts: 2.85.
    let v = 0.8;
    let (timed, outcomes) = switch_scatter(&settings(), v);
    let (lo, hi) = range(&timed);
    println!("timer: switch at y_f + [{lo}, {hi}] m");
    assert!(timed.len() >= 36, "{}", timed.len());
    assert!(lo >= -2.85 * RES && hi <= 2.85 * RES, "[{lo}, {hi}]");
    let (lo_s, hi_s) = range(&switch_scatter(&sampled(true), v).0);
    assert!(
        hi - lo < 0.2 * (hi_s - lo_s),
        "timer [{lo}, {hi}] against the nearest sample [{lo_s}, {hi_s}]"
    );
    assert!(outcomes.iter().all(|o| o.1 == Done), "{outcomes:?}");
}

/// Where each trial's AR began: (trial, the load position there).
fn trial_starts(r: &common::Run) -> Vec<(u32, f64)> {
    r.rows
        .windows(2)
        .filter(|w| w[0].phase != Ar && w[1].phase == Ar)
        .map(|w| (w[1].trial, w[0].load))
        .collect()
}

#[test]
fn every_trial_after_the_first_starts_within_1_mm_of_y_r() {
    // The slide coasts past the retract's braking point for 30-60 ms at
    // 0.4-0.7 m/s (12-42 mm): the first retract brakes d_r + v·t_d,0
    // ahead of y_r, the later ones with the t_d they learned.
    for (delay, v_rr) in [(0.041, 0.5), (0.03, 0.7), (0.06, 0.4)] {
        let mut p = Plant::new(0.2, 0.0);
        // Trials 2-4 disturbed by ±3 mm (each misses ε_p): at least four
        // trials, three of them begun by a retract.
        p.stop = Box::new(|y_f, k, _| {
            y_f + 0.028
                + match k {
                    2 | 4 => 3e-3,
                    3 => -3e-3,
                    _ => 0.0,
                }
        });
        (p.brake_delay, p.v_rr) = (delay, v_rr);
        let mut s = settings();
        s.max_trials = 6;
        let r = run(s, p, 20.0);
        let starts = trial_starts(&r);
        assert!(starts.len() >= 4, "{starts:?}");
        for &(k, y) in &starts[2..] {
            assert!(
                (y - 0.2).abs() <= 1e-3,
                "delay {delay} s, v_rr {v_rr} m/s: trial {k} starts at {y} m: {starts:?}"
            );
        }
        // The first retract's miss is what t_d,0 predicts wrongly: the
        // coast v·delay against d_r + v·t_d,0 (sampled within half a
        // sample).
        let (k, y) = starts[1];
        let miss = settings().d_rr_coast0 + settings().t_rr_speed * v_rr - v_rr * delay;
        assert!(
            (y - 0.2 - miss).abs() <= 0.5 * v_rr * 1e-3 + 1e-3 * 0.1,
            "trial {k} at {y}: expected {} m past y_r",
            miss
        );
    }
}

#[test]
fn without_retract_anticipation_trials_start_a_coast_before_y_r() {
    // d_r = 0, t_d,0 = 0: a retract that teaches itself only after the first:
    // the old behaviour for the first retract, 20.5 mm (0.5 m/s · 41 ms) past.
    let mut s = settings();
    (s.d_rr_coast0, s.t_rr_speed) = (0.0, 0.0);
    let mut p = Plant::new(0.2, 0.0);
    p.brake_delay = 0.041;
    p.stop = Box::new(|y_f, k, _| y_f + 0.028 + if k == 1 { 3e-3 } else { 0.0 });
    let r = run(s, p, 10.0);
    let starts = trial_starts(&r);
    assert!((starts[1].1 - (0.2 - 0.0205)).abs() < 0.6e-3, "{starts:?}");
}

#[test]
fn a_coast_longer_than_y_p_minus_y_r_fails_within_3_trials_and_says_why() {
    // The coast is 60 mm, y_p - y_r = 50 mm: braking right after y_r
    // still overshoots.
    // (A slide that is at speed at once: the scripted AL decelerates
    // uniformly from the speed at the switch.)
    let mut p = Plant::physical(0.2, 0.06);
    p.a_ar = 1000.0;
    let r = run(settings(), p, 20.0);
    assert_eq!(r.last().phase, Failed, "{:?}", r.phases());
    assert!(r.last().trial <= 3, "trial {}", r.last().trial);
    let w = r.warnings().join("\n");
    assert!(w.contains("infeasible"), "{w}");
    assert!(
        w.contains("the coast after AL is longer than y_p - y_r = 50.000 mm"),
        "{w}"
    );
    assert!(w.contains("move y_r back"), "{w}");
}

#[test]
fn one_clamp_that_the_next_trial_leaves_is_no_failure() {
    // Trial 1 overshoots by far (y_f,0 = 220 mm, stop 275 mm: the update
    // clamps at y_r), the clamped trial lands short, and the learning
    // goes on to Done.
    let mut p = Plant::new(0.2, 0.0);
    p.stop = Box::new(|y_f, k, _| if k == 1 { 0.275 } else { y_f + 0.03 });
    let r = run(settings(), p, 20.0);
    assert_eq!(r.last().phase, Done, "{:?}", r.warnings());
}

#[test]
fn a_stop_too_steep_between_the_clamp_and_the_last_trial_fails_and_says_why() {
    // y_p - y_r = 5 mm. Braking 2 mm after y_r the slide goes 12 mm past
    // y_p; braking one count after y_r it stops 6 mm short (the valve
    // barely opens): 18 mm of stop per 2 mm of braking start, a slope of 9.
    let mut s = settings();
    (s.y_r, s.y_f0) = (0.245, 0.247);
    let mut p = Plant::new(0.245, 0.0);
    p.stop = Box::new(|y_f, _, _| {
        if y_f < 0.245 + 2.0 * RES {
            Y_P - 6e-3
        } else {
            Y_P + 12e-3
        }
    });
    let r = run(s, p, 20.0);
    assert_eq!(r.last().phase, Failed, "{:?}", r.phases());
    assert!(r.last().trial <= 3, "trial {}", r.last().trial);
    let w = r.warnings().join("\n");
    assert!(w.contains("infeasible"), "{w}");
    assert!(w.contains("mm per mm of braking start"), "{w}");
    assert!(w.contains("y_p - y_r = 5.000 mm"), "{w}");
}
