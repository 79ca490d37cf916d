//! Adaptive steps with error control: each communication step `[t, t+h]`
//! is covered by substeps of Gauss-Seidel with input interpolation whose
//! size follows the coupling error. A substep whose error exceeds the
//! tolerance is rolled back (`fmi2SetFMUstate` on every instance) and
//! repeated smaller; the next one grows again, between the minimum substep
//! and `h`.
//!
//! The error is estimated per continuous connection, from what the
//! receiver assumed of its input over the substep and what its source
//! gave:
//! - a source later in the order (a feedback): the receiver held the value
//!   of the substep's start, or followed the extrapolated slope; the error
//!   is the distance to the value the source then reached;
//! - a source earlier in the order: the receiver followed the chord
//!   between the two known values (or held the new one). The chord is
//!   wrong where the signal bends inside the substep, e.g. at a valve
//!   section's kinks as the spool passes its overlap and meets its stop.
//!   With the source's output derivatives at both ends the chord's
//!   largest deviation from a parabola through them is `hs·|u'(s+hs) -
//!   u'(s)|/8`; the start derivative also catches a signal that moved
//!   where both end derivatives are zero (`|Δu - u'(s)·hs|/4`, the same
//!   parabola's measure). Without derivatives, the extrapolation from the
//!   points before stands in for `u'(s)`.
//!
//! A receiver that declares no continuous states and does not feed the
//! input through to an output sees its inputs only at the points it is
//! stepped from, where they are exact (a sampled controller): its inputs
//! are not checked. Otherwise such a controller's input, moving with the
//! load, would force the smallest substeps whenever the load moves.
//!
//! The communication points stay `t0 + n·h`: a substep never jumps over
//! one, so the results and the observers are those of a fixed-step run.
//! Nor does a substep jump over a sample instant t0 + k·period of an
//! instance that declares a sample period ([`SampleGrid`]): a sampled
//! controller then takes each sample from its inputs at that instant,
//! whatever `h` (at h = 2·T_s a fixed-step run would feed its second
//! sample of each step the input of the step's start).
//!
//! Events inside a substep: an instance that ends its step early at t_e
//! (fmi2Discard, not terminated, fmi2LastSuccessfulTime = t_e; FMI 2.0,
//! section 4.2.3), e.g. a controller whose timer fires between two
//! samples, has every instance set back to the substep's start and the
//! substep repeated to end at t_e exactly; the next substep begins there.
//! Not counted as a rejection: the error control did not ask for it.

use super::interpolation::InputSlopes;
use super::sample_grid::SampleGrid;
use super::{Algorithm, Coupling};
use crate::graph::ValueKind;
use crate::simulator::{SavedState, Simulator};
use crate::Error;

/// The error control.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveSettings {
    /// Accepted error of a coupled value over a substep, relative to the
    /// largest magnitude that value has had in the run.
    pub tolerance: f64,
    /// The smallest substep as a fraction of the communication step (a
    /// substep that small is accepted whatever its error).
    pub min_fraction: f64,
}

impl Default for AdaptiveSettings {
    fn default() -> Self {
        // Measured on the paper system at h = 1 ms against the monolithic
        // reference: 1/32 leaves the piezo's response to the brake's slam
        // 13 um off (the slide's acceleration jumps inside a substep);
        // 1/128 brings every trial's stop within 1 um, but the substeps
        // accepted at that floor across the jump still leave 2.3 um over
        // the whole run (the cylinder at 1e-9); 1/1024 leaves 0.4 um, as
        // 1/4096 does, for 0.2 % more doSteps (only the substeps at the
        // jump get shorter).
        Self {
            tolerance: 1e-4,
            min_fraction: 1.0 / 1024.0,
        }
    }
}

/// What a receiver assumed of one input over a substep.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Assumed {
    /// The value at the substep's start, held (a feedback).
    HeldStart,
    /// The start value moving along the extrapolated slope (a feedback).
    Extrapolated,
    /// The source's new value, held (a source earlier in the order).
    HeldEnd,
    /// The chord between the two known values (a source earlier in the
    /// order, into a receiver that interpolates).
    Chord,
}

/// A connection whose receiver assumed its input over a substep.
#[derive(Debug, Clone)]
struct Check {
    slot: usize,
    assumed: Assumed,
}

#[derive(Debug, Clone, Default)]
pub struct Adaptive {
    pub settings: AdaptiveSettings,
    slopes: Option<InputSlopes>,
    checks: Vec<Check>,
    /// Largest magnitude of each Real pool slot so far.
    scale: Vec<f64>,
    /// The substep the error control proposes next [s].
    next: Option<f64>,
    /// Sample instants a substep must end at.
    grid: SampleGrid,
    /// The start time the sample instants count from (known at the
    /// first step).
    t0: Option<f64>,
    /// Substeps rejected and repeated.
    pub rejected: u64,
    /// Substeps repeated to end at an instance's event.
    pub events: u64,
    pub accepted: u64,
}

impl Adaptive {
    pub fn new(settings: AdaptiveSettings) -> Self {
        Self {
            settings,
            ..Default::default()
        }
    }

    /// The estimated error of the substep just taken, relative to the
    /// tolerance (<= 1: accept). The sources' end derivatives must have
    /// been read ([`InputSlopes::read_end_slopes`]).
    fn error<S: Simulator>(&mut self, c: &Coupling<'_, S>, slopes: &InputSlopes, hs: f64) -> f64 {
        let now = &c.pools().real;
        for (m, x) in self.scale.iter_mut().zip(now) {
            *m = m.max(x.abs());
        }
        self.checks
            .iter()
            .map(|k| {
                let (u0, u1) = (slopes.start_value(k.slot), now[k.slot]);
                let slope = slopes.extrapolated(k.slot);
                let error = match k.assumed {
                    Assumed::HeldStart | Assumed::HeldEnd => (u1 - u0).abs(),
                    Assumed::Extrapolated => (u1 - u0 - slope * hs).abs(),
                    Assumed::Chord if slopes.derived(k.slot) => {
                        let bend = hs * (slopes.end_slope(k.slot) - slope).abs() / 8.0;
                        bend.max((u1 - u0 - slope * hs).abs() / 4.0)
                    }
                    Assumed::Chord if slopes.has_history() => (u1 - u0 - slope * hs).abs() / 4.0,
                    // Nothing known of the signal before: as far off as
                    // the chord could be from a signal that moved by Δu.
                    Assumed::Chord => (u1 - u0).abs() / 2.0,
                };
                let scale = self.scale[k.slot].max(f64::MIN_POSITIVE);
                error / (self.settings.tolerance * scale)
            })
            .fold(0.0, f64::max)
    }
}

fn save_all<S: Simulator>(c: &mut Coupling<'_, S>) -> Result<Vec<SavedState>, Error> {
    (0..c.len()).map(|i| c.simulator(i).get_state()).collect()
}

fn free_all<S: Simulator>(c: &mut Coupling<'_, S>, states: Vec<SavedState>) -> Result<(), Error> {
    for (i, s) in states.into_iter().enumerate() {
        c.simulator(i).free_state(s)?;
    }
    Ok(())
}

impl<S: Simulator> Algorithm<S> for Adaptive {
    fn name(&self) -> &str {
        "adaptive"
    }

    fn setup(&mut self, c: &mut Coupling<'_, S>) -> Result<(), Error> {
        for i in 0..c.len() {
            let caps = c.simulator(i).capabilities();
            let name = c.simulator(i).name().to_string();
            if !caps.can_get_and_set_state {
                return Err(Error::system(format!(
                    "algorithm adaptive: instance {name} cannot get and set its state \
                     (canGetAndSetFMUstate=false), which rolling back a rejected step needs; \
                     use gauss-seidel-interpolating"
                )));
            }
            if !caps.can_handle_variable_step {
                return Err(Error::system(format!(
                    "algorithm adaptive: instance {name} cannot handle a variable communication step \
                     (canHandleVariableCommunicationStepSize=false)"
                )));
            }
            if c.multiple(i) != 1 {
                return Err(Error::system(format!(
                    "algorithm adaptive: instance {name} has step multiple {}; the adaptive steps \
                     need every instance at multiple 1",
                    c.multiple(i)
                )));
            }
        }
        let slopes = InputSlopes::plan(c);
        let graph = c.graph();
        let mut position = vec![0; c.len()];
        for (p, &i) in c.order().iter().enumerate() {
            position[i] = p;
        }
        let mut k_of = vec![0usize; c.len()];
        self.checks.clear();
        for conn in graph
            .connections
            .iter()
            .filter(|x| x.kind == ValueKind::Real)
        {
            let i = conn.to.instance;
            let k = k_of[i];
            k_of[i] += 1;
            if !conn.continuous {
                continue;
            }
            let receiver = c.simulator(i).capabilities();
            // A stateless receiver without feedthrough, or a sampled one
            // (it reads its inputs at its sample instants, where the
            // substeps end and where it steps first): no coupling error
            // reaches it between communication points.
            let sampled = graph.nodes[i].sample_period.is_some();
            if receiver.continuous_states == Some(0) && (!conn.feeds_through || sampled) {
                continue;
            }
            let interpolated = slopes.interpolates(i, k);
            let assumed = match (position[conn.from.instance] < position[i], interpolated) {
                (true, true) => Assumed::Chord,
                (true, false) => Assumed::HeldEnd,
                (false, true) => Assumed::Extrapolated,
                (false, false) => Assumed::HeldStart,
            };
            if let Some(slot) = c.slot(conn.from, conn.kind) {
                self.checks.push(Check { slot, assumed });
            }
        }
        self.scale = c.pools().real.iter().map(|x| x.abs()).collect();
        self.slopes = Some(slopes);
        self.next = None;
        self.grid = SampleGrid::of(c)?;
        self.t0 = None;
        Ok(())
    }

    fn step(&mut self, c: &mut Coupling<'_, S>, n: u64, t: f64, h: f64) -> Result<(), Error> {
        let end = t + h;
        let min = h * self.settings.min_fraction;
        let mut s = t;
        let mut hs = self.next.unwrap_or(h).clamp(min, h);
        // Close enough to the end to finish there (no sliver of a step).
        let tiny = h * 1e-9;
        // The execution's time is t0 + n·h: exact at n = 0.
        let t0 = *self.t0.get_or_insert(t - n as f64 * h);
        while end - s > tiny {
            if end - s < hs + tiny {
                hs = end - s;
            }
            if let Some(at) = self.grid.next_after(t0, s, tiny) {
                if at < s + hs - tiny {
                    hs = at - s;
                }
            }
            let mut slopes = self
                .slopes
                .take()
                .ok_or_else(|| Error::system("adaptive: step before setup"))?;
            let kept = slopes.clone();
            let pools = c.pools().clone();
            let states = save_all(c)?;
            slopes.begin(c, hs)?;
            let mut event = None;
            for &i in c.order() {
                slopes.write_inputs(c, i, hs, true)?;
                match c.do_step(i, s, hs) {
                    Err(Error::EndedEarly { time, .. }) if time > s + tiny => {
                        event = Some(time);
                        break;
                    }
                    r => r?,
                }
                c.read_outputs(i)?;
            }
            if let Some(time) = event {
                for (i, state) in states.iter().enumerate() {
                    c.simulator(i).set_state(state)?;
                }
                free_all(c, states)?;
                *c.pools_mut() = pools;
                self.slopes = Some(kept);
                self.events += 1;
                hs = time - s;
                continue;
            }
            c.solve_loop(n, s + hs)?;
            slopes.read_end_slopes(c)?;
            let err = self.error(c, &slopes, hs);
            // Error of a held or extrapolated input grows about linearly
            // with the substep: scale it by 1/err, within [0.2, 2].
            let factor = if err > 0.0 {
                (0.9 / err).clamp(0.2, 2.0)
            } else {
                2.0
            };
            if err <= 1.0 || hs <= min * (1.0 + 1e-9) {
                free_all(c, states)?;
                self.slopes = Some(slopes);
                self.accepted += 1;
                s += hs;
                let full = hs;
                hs = (full * factor).clamp(min, h);
                self.next = Some(hs);
            } else {
                for (i, state) in states.iter().enumerate() {
                    c.simulator(i).set_state(state)?;
                }
                free_all(c, states)?;
                *c.pools_mut() = pools;
                self.slopes = Some(kept);
                self.rejected += 1;
                hs = (hs * factor).max(min);
            }
        }
        Ok(())
    }
}
