//! Input derivatives over a communication step (FMI 2.0
//! `fmi2SetRealInputDerivatives`, first order): instead of holding a
//! continuous input at one value over the step (zero-order hold), the
//! receiving FMU follows `u(t) + s·du` for `s` in `[0, h]`.
//!
//! Where the slope `du` comes from, best first:
//! - the source has already stepped to `t + h` in this step (Gauss-Seidel,
//!   a source earlier in the order): `(u(t+h) - u(t))/h`, an
//!   interpolation between two known values (second-order accurate);
//! - the source declares `maxOutputDerivativeOrder >= 1`: its
//!   `fmi2GetRealOutputDerivatives` at `t`;
//! - otherwise a polynomial extrapolation from the past communication
//!   points, `(u(t) - u(t-h))/h` (works with any third-party FMU; no slope
//!   at the first step).
//!
//! Only continuous Real connections between instances that step every
//! communication step get slopes, and only into simulators that declare
//! `canInterpolateInputs`: discrete signals (a controller's sampled
//! outputs), Integers and Booleans, and multi-rate connections keep the
//! algorithm's plain value.

use super::Coupling;
use crate::simulator::Simulator;
use crate::Error;

/// One Real input that gets a slope.
#[derive(Debug, Clone)]
struct Slope {
    slot: usize,
    source: usize,
    /// The connection's LinearTransformation factor (1 without one): the
    /// input's slope is the output's times it.
    factor: f64,
}

/// The slopes one receiver gets, and its call's buffers.
#[derive(Debug, Clone, Default)]
struct Receiver {
    slopes: Vec<Slope>,
    /// By index among the receiver's Real inputs (see
    /// [`crate::exchange::Exchange::write_inputs_with`]): does it get a
    /// slope?
    interpolated: Vec<bool>,
    vrs: Vec<u32>,
    orders: Vec<i32>,
    values: Vec<f64>,
}

/// The output derivatives one source gives, and its call's buffers.
#[derive(Debug, Clone, Default)]
struct Source {
    instance: usize,
    vrs: Vec<u32>,
    orders: Vec<i32>,
    slots: Vec<usize>,
    values: Vec<f64>,
}

/// What an interpolating algorithm keeps from step to step.
#[derive(Debug, Clone, Default)]
pub struct InputSlopes {
    receivers: Vec<Receiver>,
    sources: Vec<Source>,
    /// Real pool at the start of the step (`u(t)`), and at the point
    /// before (`u(t - h_prev)`), with that step.
    start: Vec<f64>,
    previous: Vec<f64>,
    previous_step: Option<f64>,
    /// Extrapolated slope of every Real slot at `t`.
    extrapolated: Vec<f64>,
    /// The source's own output derivative of each slot that has one, at
    /// the end of the step (see [`Self::read_end_slopes`]).
    end_slope: Vec<f64>,
    /// Does the slot's slope come from its source's output derivative?
    derived: Vec<bool>,
    /// Did [`Self::begin`] have a point before the step?
    history: bool,
    /// Where each instance is in the Gauss-Seidel order.
    position: Vec<usize>,
    /// Each slot's value at the start of a piece of a split step.
    piece_value: Vec<f64>,
    /// The Real pool a predictor pass reached at the step's end.
    predicted: Vec<f64>,
}

/// Where the values at a step's end come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Ends {
    /// The pools: a Gauss-Seidel sweep, the sources before the receiver
    /// already at the end.
    Sweep,
    /// A predictor pass: every source.
    Predicted,
}

impl InputSlopes {
    /// Plan the slopes of the system `c` from its graph and the
    /// simulators' capabilities.
    pub fn plan<S: Simulator>(c: &mut Coupling<'_, S>) -> Self {
        let n = c.len();
        let graph = c.graph();
        let mut receivers = vec![Receiver::default(); n];
        let mut derivative_slots: Vec<Vec<(u32, usize)>> = vec![Vec::new(); n];
        let mut k_of = vec![0usize; n];
        let interpolates: Vec<bool> = (0..n)
            .map(|i| c.simulator(i).capabilities().can_interpolate_inputs)
            .collect();
        let derivatives: Vec<bool> = (0..n)
            .map(|i| c.simulator(i).capabilities().max_output_derivative_order >= 1)
            .collect();
        for conn in graph
            .connections
            .iter()
            .filter(|x| x.kind == crate::graph::ValueKind::Real)
        {
            let (i, src) = (conn.to.instance, conn.from.instance);
            let k = k_of[i];
            k_of[i] += 1;
            let same_rate = c.multiple(i) == 1 && c.multiple(src) == 1;
            if !(conn.continuous && interpolates[i] && same_rate) {
                continue;
            }
            let Some(slot) = c.slot(conn.from, conn.kind) else {
                continue;
            };
            let r = &mut receivers[i];
            if r.interpolated.len() <= k {
                r.interpolated.resize(k + 1, false);
            }
            r.interpolated[k] = true;
            r.slopes.push(Slope {
                slot,
                source: src,
                factor: conn.linear.map_or(1.0, |l| l.factor),
            });
            r.vrs.push(conn.to.vr);
            r.orders.push(1);
            r.values.push(0.0);
            if derivatives[src] && !derivative_slots[src].iter().any(|&(_, s)| s == slot) {
                derivative_slots[src].push((conn.from.vr, slot));
            }
        }
        let sources: Vec<Source> = derivative_slots
            .into_iter()
            .enumerate()
            .filter(|(_, d)| !d.is_empty())
            .map(|(instance, d)| Source {
                instance,
                vrs: d.iter().map(|&(vr, _)| vr).collect(),
                orders: vec![1; d.len()],
                slots: d.iter().map(|&(_, s)| s).collect(),
                values: vec![0.0; d.len()],
            })
            .collect();
        let mut position = vec![0; n];
        for (p, &i) in c.order().iter().enumerate() {
            position[i] = p;
        }
        let reals = c.pools().real.len();
        let mut derived = vec![false; reals];
        for s in &sources {
            for &slot in &s.slots {
                derived[slot] = true;
            }
        }
        Self {
            receivers,
            sources,
            end_slope: vec![0.0; reals],
            derived,
            history: false,
            start: c.pools().real.clone(),
            previous: vec![0.0; reals],
            previous_step: None,
            extrapolated: vec![0.0; reals],
            position,
            piece_value: vec![0.0; reals],
            predicted: Vec::new(),
        }
    }

    /// `u(t)` of pool slot `slot` at the start of the step.
    pub fn start_value(&self, slot: usize) -> f64 {
        self.start[slot]
    }

    /// The extrapolated slope of pool slot `slot` at the start of the
    /// step.
    pub fn extrapolated(&self, slot: usize) -> f64 {
        self.extrapolated[slot]
    }

    /// Does instance `i`'s Real input `k` (see
    /// [`crate::exchange::Exchange::write_inputs_with`]) get a slope?
    pub fn interpolates(&self, i: usize, k: usize) -> bool {
        self.receivers[i]
            .interpolated
            .get(k)
            .copied()
            .unwrap_or(false)
    }

    /// Does any input get a slope at all?
    pub fn any(&self) -> bool {
        self.receivers.iter().any(|r| !r.slopes.is_empty())
    }

    /// At the start of a step of `h` from `t`: remember `u(t)` and
    /// extrapolate every slot's slope (output derivatives, else the last
    /// two points).
    pub fn begin<S: Simulator>(&mut self, c: &mut Coupling<'_, S>, h: f64) -> Result<(), Error> {
        let now = &c.pools().real;
        self.history = self.previous_step.is_some();
        std::mem::swap(&mut self.previous, &mut self.start);
        self.start.copy_from_slice(now);
        match self.previous_step {
            Some(hp) => {
                for ((e, a), b) in self
                    .extrapolated
                    .iter_mut()
                    .zip(&self.start)
                    .zip(&self.previous)
                {
                    *e = (a - b) / hp;
                }
            }
            None => self.extrapolated.fill(0.0),
        }
        for s in &mut self.sources {
            c.simulator(s.instance).get_real_output_derivatives(
                &s.vrs,
                &s.orders,
                &mut s.values,
            )?;
            for (&slot, &d) in s.slots.iter().zip(&s.values) {
                self.extrapolated[slot] = d;
            }
        }
        self.previous_step = Some(h);
        Ok(())
    }

    /// The step begun at [`Self::begin`] ends at `h` instead (an
    /// instance ended it early at an event): the next step's extrapolation
    /// from this one's start then spans `h`.
    pub fn shorten(&mut self, h: f64) {
        self.previous_step = Some(h);
    }

    /// Were the slopes of this step extrapolated from a point before it
    /// (else they are zero, where no output derivative gave them)?
    pub fn has_history(&self) -> bool {
        self.history
    }

    /// Does the slope of pool slot `slot` come from its source's output
    /// derivative?
    pub fn derived(&self, slot: usize) -> bool {
        self.derived[slot]
    }

    /// After a step: read the output derivatives of the sources that give
    /// them, at the step's end (see [`Self::end_slope`]).
    pub fn read_end_slopes<S: Simulator>(&mut self, c: &mut Coupling<'_, S>) -> Result<(), Error> {
        for s in &mut self.sources {
            c.simulator(s.instance).get_real_output_derivatives(
                &s.vrs,
                &s.orders,
                &mut s.values,
            )?;
            for (&slot, &d) in s.slots.iter().zip(&s.values) {
                self.end_slope[slot] = d;
            }
        }
        Ok(())
    }

    /// After instance `i` stepped (Gauss-Seidel): if it gives output
    /// derivatives, read them at the step's end, for the bends of its
    /// outputs into the instances after it ([`Self::step_gauss_seidel`]).
    pub fn read_source_end<S: Simulator>(
        &mut self,
        c: &mut Coupling<'_, S>,
        i: usize,
    ) -> Result<(), Error> {
        if let Some(s) = self.sources.iter_mut().find(|s| s.instance == i) {
            c.simulator(i)
                .get_real_output_derivatives(&s.vrs, &s.orders, &mut s.values)?;
            for (&slot, &d) in s.slots.iter().zip(&s.values) {
                self.end_slope[slot] = d;
            }
        }
        Ok(())
    }

    /// Step instance `i` from `t` by `h` in a Gauss-Seidel sweep (the
    /// sources earlier in the order are at `t + h`, and
    /// [`Self::read_source_end`] has read their output derivatives there).
    /// An input from such a source follows the chord between its two
    /// values, except where the source's derivatives at the two ends say
    /// the signal bends inside the step (see [`bend`]): then it follows
    /// the two tangents, and the step is taken in pieces at the instants
    /// where they meet. A valve's flow section opening from zero or
    /// reaching its stop is such a bend: the chord across it is off by up
    /// to h·|Δu'|/8, by an amount that depends on where the bend falls in
    /// the step, and that made the error's ratio from one step to its
    /// half anything from 1.5 to 6.6. The tangents meet the two pieces of
    /// a straight-sided bend exactly.
    pub fn step_gauss_seidel<S: Simulator>(
        &mut self,
        c: &mut Coupling<'_, S>,
        i: usize,
        t: f64,
        h: f64,
    ) -> Result<(), Error> {
        self.step_between(c, i, t, h, Ends::Sweep)
    }

    /// After a predictor pass (every instance stepped to `t + h` from the
    /// values at `t`): remember the connected Reals it reached and read the
    /// sources' output derivatives there, the far ends of the lines
    /// [`Self::step_corrector`] gives the receivers. The pools may then be
    /// set back to the values at `t`.
    pub fn read_predicted<S: Simulator>(&mut self, c: &mut Coupling<'_, S>) -> Result<(), Error> {
        self.predicted.clear();
        self.predicted.extend_from_slice(&c.pools().real);
        self.read_end_slopes(c)
    }

    /// Step instance `i` from `t` by `h` in a Jacobi corrector pass: as
    /// [`Self::step_gauss_seidel`], with every source counted as stepped
    /// and its value at `t + h` the predictor's ([`Self::read_predicted`]),
    /// not the pools' (which hold the values at `t`, for the inputs that
    /// are not interpolated).
    pub fn step_corrector<S: Simulator>(
        &mut self,
        c: &mut Coupling<'_, S>,
        i: usize,
        t: f64,
        h: f64,
    ) -> Result<(), Error> {
        self.step_between(c, i, t, h, Ends::Predicted)
    }

    /// Instance `i`'s outputs jumped at the start of the step just begun
    /// (it ended its last step at an event and its new step began with
    /// it): the lines from it start at the values now in the pools, not
    /// those [`Self::begin`] found before the jump.
    pub fn restart_source<S: Simulator>(&mut self, c: &Coupling<'_, S>, i: usize) {
        let now = &c.exchange.pools.real;
        for r in &self.receivers {
            for s in r.slopes.iter().filter(|s| s.source == i) {
                self.start[s.slot] = now[s.slot];
            }
        }
    }

    /// Does instance `i` get any slope (else its inputs over a step are
    /// the values at the step's start, whatever the algorithm)?
    pub fn receives(&self, i: usize) -> bool {
        !self.receivers[i].slopes.is_empty()
    }

    fn step_between<S: Simulator>(
        &mut self,
        c: &mut Coupling<'_, S>,
        i: usize,
        t: f64,
        h: f64,
        ends: Ends,
    ) -> Result<(), Error> {
        if self.receivers[i].slopes.is_empty() {
            c.write_inputs(i)?;
            return c.do_step(i, t, h);
        }
        let position = &self.position;
        let stepped = |src: usize| ends == Ends::Predicted || position[src] < position[i];
        let now = match ends {
            Ends::Sweep => &c.exchange.pools.real,
            Ends::Predicted => &self.predicted,
        };
        let mut cuts: Vec<f64> = Vec::new();
        let mut bends: Vec<Option<f64>> = Vec::with_capacity(self.receivers[i].slopes.len());
        for s in &self.receivers[i].slopes {
            let b = if stepped(s.source) && self.derived[s.slot] {
                bend(
                    self.start[s.slot],
                    now[s.slot],
                    self.extrapolated[s.slot],
                    self.end_slope[s.slot],
                    h,
                )
            } else {
                None
            };
            if let Some(x) = b {
                cuts.push(x);
            }
            bends.push(b);
        }
        if cuts.is_empty() && ends == Ends::Sweep {
            self.write_inputs(c, i, h, true)?;
            return c.do_step(i, t, h);
        }
        cuts.sort_by(f64::total_cmp);
        cuts.dedup_by(|b, a| *b - *a <= 1e-9 * h);
        cuts.push(h);
        let mut a = 0.0;
        for (n, &b) in cuts.iter().enumerate() {
            let last = n + 1 == cuts.len();
            let now = match ends {
                Ends::Sweep => &c.exchange.pools.real,
                Ends::Predicted => &self.predicted,
            };
            let r = &mut self.receivers[i];
            for ((v, s), bend) in r.values.iter_mut().zip(&r.slopes).zip(&bends) {
                let (u0, u1) = (self.start[s.slot], now[s.slot]);
                // Both lines are monotone between the two known values
                // (a bend is only taken where the derivatives do not
                // change sign): kept in their range against rounding, so
                // that a section opening from zero never starts below it.
                let within = |x: f64| x.clamp(u0.min(u1), u0.max(u1));
                let (value, slope) = match *bend {
                    Some(k) => {
                        let (d0, d1) = (self.extrapolated[s.slot], self.end_slope[s.slot]);
                        if b <= k {
                            (within(u0 + d0 * a), d0)
                        } else {
                            (within(u1 - d1 * (h - a)), d1)
                        }
                    }
                    None if stepped(s.source) => {
                        let m = (u1 - u0) / h;
                        (within(u0 + m * a), m)
                    }
                    None => {
                        let e = self.extrapolated[s.slot];
                        (u0 + e * a, e)
                    }
                };
                self.piece_value[s.slot] = value;
                *v = if s.factor == 1.0 {
                    slope
                } else {
                    s.factor * slope
                };
            }
            let (piece, interpolated) = (&self.piece_value, &r.interpolated);
            let sim = &mut c.simulators[i];
            c.exchange.write_inputs_with(i, sim, |pools, k, slot| {
                if interpolated.get(k).copied().unwrap_or(false) {
                    piece[slot]
                } else {
                    pools.real[slot]
                }
            })?;
            sim.set_real_input_derivatives(&r.vrs, &r.orders, &r.values)?;
            if n == 0 && last {
                // A whole step (a corrector's chord): h itself, not the
                // rounded (t + h) - t.
                c.do_step(i, t, h)?;
                break;
            }
            let from = t + a;
            let to = if last { t + h } else { t + b };
            c.do_step(i, from, to - from)?;
            a = b;
        }
        Ok(())
    }

    /// The source's output derivative of slot `slot` at the end of the
    /// step, as [`Self::read_end_slopes`] read it last.
    pub fn end_slope(&self, slot: usize) -> f64 {
        self.end_slope[slot]
    }

    /// Forget the history (after a rollback the last point is no longer
    /// the one before `t`).
    pub fn forget(&mut self) {
        self.previous_step = None;
    }

    /// Set the inputs of instance `i` for its step of `h` from `t`: the
    /// interpolated ones at `u(t)` with their slope, every other input as
    /// [`Coupling::write_inputs`] would. `gauss_seidel`: the sources
    /// earlier in the order have already stepped to `t + h` in this step
    /// (their pool values are `u(t + h)`).
    pub fn write_inputs<S: Simulator>(
        &mut self,
        c: &mut Coupling<'_, S>,
        i: usize,
        h: f64,
        gauss_seidel: bool,
    ) -> Result<(), Error> {
        let position = &self.position;
        let stepped = |src: usize| gauss_seidel && position[src] < position[i];
        let r = &mut self.receivers[i];
        if r.slopes.is_empty() {
            return c.write_inputs(i);
        }
        let now = &c.exchange.pools.real;
        for (v, s) in r.values.iter_mut().zip(&r.slopes) {
            let slope = if stepped(s.source) {
                (now[s.slot] - self.start[s.slot]) / h
            } else {
                self.extrapolated[s.slot]
            };
            *v = if s.factor == 1.0 {
                slope
            } else {
                s.factor * slope
            };
        }
        let (start, interpolated) = (&self.start, &r.interpolated);
        let sim = &mut c.simulators[i];
        c.exchange.write_inputs_with(i, sim, |pools, k, slot| {
            if interpolated.get(k).copied().unwrap_or(false) {
                start[slot]
            } else {
                pools.real[slot]
            }
        })?;
        sim.set_real_input_derivatives(&r.vrs, &r.orders, &r.values)
    }
}

/// Where a signal known at both ends of a step of `h` (values `u0`, `u1`,
/// derivatives `d0`, `d1`) bends inside it: the instant, from the step's
/// start, where the tangents at the two ends meet, if the signal turns
/// there by more than it moves on average (|d1 - d0| > |Δu/h|, e.g. from
/// rest to moving), the chord's slope lies strictly between the two
/// derivatives (only then do the tangents meet inside the step) and the
/// derivatives do not change sign (the two tangents stay between `u0` and
/// `u1`, so a bounded input, a section >= 0, stays in its bounds). A
/// smooth signal over a small step turns by about |u''|·h, far less than
/// its mean slope, and keeps the chord.
pub fn bend(u0: f64, u1: f64, d0: f64, d1: f64, h: f64) -> Option<f64> {
    let m = (u1 - u0) / h;
    let between = (d0 < m && m < d1) || (d1 < m && m < d0);
    if !between || d0 * d1 < 0.0 || (d1 - d0).abs() <= m.abs() {
        return None;
    }
    let s = (u1 - u0 - d1 * h) / (d0 - d1);
    (s > 1e-9 * h && s < h * (1.0 - 1e-9)).then_some(s)
}

#[cfg(test)]
mod tests {
    use super::bend;

    #[test]
    fn the_tangents_of_a_ramp_from_rest_meet_where_it_starts() {
        // 0 until 0.3 ms, then 2 per second: over [0, 1 ms].
        let (h, k, rate) = (1e-3, 3e-4, 2.0);
        let u1 = rate * (h - k);
        let s = bend(0.0, u1, 0.0, rate, h).unwrap();
        assert!((s - k).abs() < 1e-15, "{s}");
        // ... and of one that stops: moving until 0.6 ms, then held.
        let s = bend(0.0, rate * 6e-4, rate, 0.0, h).unwrap();
        assert!((s - 6e-4).abs() < 1e-15, "{s}");
    }

    #[test]
    fn a_smooth_signal_keeps_the_chord() {
        // sin over a step of 1/100 of its period: it turns by far less
        // than it moves.
        let (w, h, t) = (2.0 * std::f64::consts::PI, 0.01, 0.1);
        let (u0, u1) = ((w * t).sin(), (w * (t + h)).sin());
        let (d0, d1) = (w * (w * t).cos(), w * (w * (t + h)).cos());
        assert_eq!(bend(u0, u1, d0, d1, h), None);
        // A straight line neither.
        assert_eq!(bend(1.0, 3.0, 2.0, 2.0, 1.0), None);
        // Both ends at rest though it moved (two bends): no single one.
        assert_eq!(bend(0.0, 1.0, 0.0, 0.0, 1.0), None);
        // Down and up again: the tangents would dip below both ends.
        assert_eq!(bend(1.0, 1.0, -3.0, 3.0, 1.0), None);
    }
}
