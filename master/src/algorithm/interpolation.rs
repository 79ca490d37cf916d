//! Input derivatives over a communication step (FMI 2.0
//! `fmi2SetRealInputDerivatives`): instead of holding a continuous input
//! at one value over the step (zero-order hold), the receiving FMU follows
//! `u(t) + s·du` (or `+ s²·ddu/2`) for `s` in `[0, h]`.
//!
//! Where the slope `du` comes from, best first:
//! - the source has already stepped to `t + h` in this step (Gauss-Seidel,
//!   a source earlier in the order): `(u(t+h) - u(t))/h`, an
//!   interpolation between two known values (second-order accurate); in
//!   the interpolating Gauss-Seidel, from a source that gives output
//!   derivatives, the quadratic through both values with the slopes'
//!   change ([`smooth`]), or across a bend the Taylor polynomials of the
//!   two ends ([`InputSlopes::step_gauss_seidel`]);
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
    /// The second derivatives of the same inputs (order 2 each), given
    /// only where a source's curvature is followed.
    second_orders: Vec<i32>,
    curvatures: Vec<f64>,
    /// Does it take second derivatives (`fmi2SetRealInputDerivatives`
    /// order 2)? Else its inputs follow lines only: the chord, or the
    /// end tangents at a bend.
    quadratic: bool,
}

/// The output derivatives one source gives, and its call's buffers.
#[derive(Debug, Clone, Default)]
struct Source {
    instance: usize,
    vrs: Vec<u32>,
    orders: Vec<i32>,
    slots: Vec<usize>,
    values: Vec<f64>,
    /// Does it give second derivatives too (`maxOutputDerivativeOrder`
    /// >= 2, and the algorithm follows curvatures)?
    second: bool,
    second_orders: Vec<i32>,
    /// And third derivatives (`maxOutputDerivativeOrder` >= 3)?
    third: bool,
    third_orders: Vec<i32>,
}

impl Receiver {
    /// Set the inputs of its instance `i`: an interpolated one at its
    /// slot's value in `at`, every other as [`Coupling::write_inputs`]
    /// would, and the first derivatives in `values`.
    fn write<S: Simulator>(
        &self,
        c: &mut Coupling<'_, S>,
        i: usize,
        at: &[f64],
    ) -> Result<(), Error> {
        let sim = &mut c.simulators[i];
        c.exchange.write_inputs_with(i, sim, |pools, k, slot| {
            if self.interpolated.get(k).copied().unwrap_or(false) {
                at[slot]
            } else {
                pools.real[slot]
            }
        })?;
        sim.set_real_input_derivatives(&self.vrs, &self.orders, &self.values)
    }
}

impl Source {
    /// Read its output derivatives now into the slots of `slope` and,
    /// where it gives them, `curvature` and `jerk` (orders 2 and 3).
    fn read<S: Simulator>(
        &mut self,
        c: &mut Coupling<'_, S>,
        slope: &mut [f64],
        curvature: &mut [f64],
        jerk: &mut [f64],
    ) -> Result<(), Error> {
        let sim = c.simulator(self.instance);
        for (orders, to, wanted) in [
            (&self.orders, slope, true),
            (&self.second_orders, curvature, self.second),
            (&self.third_orders, jerk, self.third),
        ] {
            if !wanted {
                continue;
            }
            sim.get_real_output_derivatives(&self.vrs, orders, &mut self.values)?;
            for (&slot, &d) in self.slots.iter().zip(&self.values) {
                to[slot] = d;
            }
        }
        Ok(())
    }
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
    /// The source's second derivative of each slot that has one, at the
    /// start and at the end of the step (see [`Self::with_curvatures`]).
    start_curvature: Vec<f64>,
    end_curvature: Vec<f64>,
    /// Does the slot's source give its second derivative?
    curved: Vec<bool>,
    /// The source's third derivative of each slot that has one, at the
    /// start and at the end of the step.
    start_jerk: Vec<f64>,
    end_jerk: Vec<f64>,
    /// The Real pool a predictor pass reached at the step's end.
    predicted: Vec<f64>,
}

/// Where the values at a step's end come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum EndsFrom {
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
        for (i, r) in receivers.iter_mut().enumerate() {
            r.quadratic = c.simulator(i).capabilities().max_input_derivative_order >= 2;
        }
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
            r.second_orders.push(2);
            r.curvatures.push(0.0);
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
                second: false,
                second_orders: vec![2; d.len()],
                third: false,
                third_orders: vec![3; d.len()],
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
            start_curvature: vec![0.0; reals],
            end_curvature: vec![0.0; reals],
            curved: vec![false; reals],
            start_jerk: vec![0.0; reals],
            end_jerk: vec![0.0; reals],
            predicted: Vec::new(),
        }
    }

    /// Also read the second output derivative of every source that gives
    /// one (`maxOutputDerivativeOrder` >= 2), for
    /// [`Self::step_gauss_seidel`]: after a bend, an input then follows
    /// the quadratic from the step's end (value, slope, curvature) instead
    /// of its tangent. A valve's section opening from zero is straight only
    /// while the spool moves at constant speed; it accelerates there, and
    /// the end tangent held back over the piece after the bend was off by
    /// ½·A''·(h - s)², an error set by where the bend falls in the step,
    /// not by h, that kept the error's ratio per halving of the step at 1.
    pub fn with_curvatures<S: Simulator>(mut self, c: &mut Coupling<'_, S>) -> Self {
        for s in &mut self.sources {
            let order = c
                .simulator(s.instance)
                .capabilities()
                .max_output_derivative_order;
            s.second = order >= 2;
            s.third = order >= 3;
            if s.second {
                for &slot in &s.slots {
                    self.curved[slot] = true;
                }
            }
        }
        self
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
            s.read(
                c,
                &mut self.extrapolated,
                &mut self.start_curvature,
                &mut self.start_jerk,
            )?;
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
    /// them, at the step's end (see [`Self::end_slope`]; orders 2 and 3 too
    /// where [`Self::with_curvatures`] asked for them).
    pub fn read_end_slopes<S: Simulator>(&mut self, c: &mut Coupling<'_, S>) -> Result<(), Error> {
        for k in 0..self.sources.len() {
            self.read_end_of(c, k)?;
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
        match self.sources.iter().position(|s| s.instance == i) {
            Some(k) => self.read_end_of(c, k),
            None => Ok(()),
        }
    }

    /// The step-end derivatives of source `k` (of [`Self::sources`]).
    fn read_end_of<S: Simulator>(
        &mut self,
        c: &mut Coupling<'_, S>,
        k: usize,
    ) -> Result<(), Error> {
        self.sources[k].read(
            c,
            &mut self.end_slope,
            &mut self.end_curvature,
            &mut self.end_jerk,
        )
    }

    /// Step instance `i` from `t` by `h` in a Gauss-Seidel sweep (the
    /// sources earlier in the order are at `t + h`, and
    /// [`Self::read_source_end`] has read their output derivatives there).
    /// An input from such a source follows the chord between its two
    /// values ([`smooth`] where the source gives output derivatives and
    /// the receiver takes second derivatives),
    /// except where the source's derivatives at the two ends say the
    /// signal bends inside the step (see [`bend`]): then it follows the
    /// Taylor polynomial of each end on its side (the tangents; quadratics
    /// and cubics where the source gives orders 2 and 3, see
    /// [`curved_bend`], [`cubic_bend`], [`integral_curvature`]), and the
    /// step is taken in pieces at the instants where they meet. A valve's
    /// flow section opening from zero or reaching its stop is such a bend:
    /// the chord across it is off by up to h·|Δu'|/8, by an amount that
    /// depends on where the bend falls in the step, and that made the
    /// error's ratio from one step to its half anything from 1.5 to 6.6.
    pub fn step_gauss_seidel<S: Simulator>(
        &mut self,
        c: &mut Coupling<'_, S>,
        i: usize,
        t: f64,
        h: f64,
    ) -> Result<(), Error> {
        self.step_between(c, i, t, h, EndsFrom::Sweep)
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
        self.step_between(c, i, t, h, EndsFrom::Predicted)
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
        far: EndsFrom,
    ) -> Result<(), Error> {
        if self.receivers[i].slopes.is_empty() {
            c.write_inputs(i)?;
            return c.do_step(i, t, h);
        }
        let quadratic = self.receivers[i].quadratic;
        let position = &self.position;
        let stepped = |src: usize| far == EndsFrom::Predicted || position[src] < position[i];
        let now = match far {
            EndsFrom::Sweep => &c.exchange.pools.real,
            EndsFrom::Predicted => &self.predicted,
        };
        let mut cuts: Vec<f64> = Vec::new();
        let mut bends: Vec<Option<f64>> = Vec::with_capacity(self.receivers[i].slopes.len());
        for s in &self.receivers[i].slopes {
            let b = if stepped(s.source) && self.derived[s.slot] {
                let (u0, u1) = (self.start[s.slot], now[s.slot]);
                let (d0, d1) = (self.extrapolated[s.slot], self.end_slope[s.slot]);
                let curved = quadratic && self.curved[s.slot];
                let (c0, c1) = (self.start_curvature[s.slot], self.end_curvature[s.slot]);
                let (j0, j1) = (self.start_jerk[s.slot], self.end_jerk[s.slot]);
                let ends = Ends {
                    u0,
                    u1,
                    d0,
                    d1,
                    c0,
                    c1,
                };
                match bend(u0, u1, d0, d1, h) {
                    Some(k) if curved => Some(cubic_bend(ends, j0, j1, h, curved_bend(ends, h, k))),
                    Some(k) => Some(k),
                    // The tangents miss a bend the signal curves into (a
                    // section that accelerates until it is fully open):
                    // the Taylor polynomials of the two ends still meet.
                    None if curved && !agrees(u0, u1, d0, d1, h) => taylor_bend(ends, j0, j1, h),
                    None => None,
                }
            } else {
                None
            };
            if let Some(x) = b {
                cuts.push(x);
            }
            bends.push(b);
        }
        cuts.sort_by(f64::total_cmp);
        cuts.dedup_by(|b, a| *b - *a <= 1e-9 * h);
        cuts.push(h);
        let mut a = 0.0;
        for (n, &b) in cuts.iter().enumerate() {
            let last = n + 1 == cuts.len();
            let now = match far {
                EndsFrom::Sweep => &c.exchange.pools.real,
                EndsFrom::Predicted => &self.predicted,
            };
            let r = &mut self.receivers[i];
            let mut curved = false;
            for (((v, w), s), bend) in r
                .values
                .iter_mut()
                .zip(r.curvatures.iter_mut())
                .zip(&r.slopes)
                .zip(&bends)
            {
                let (u0, u1) = (self.start[s.slot], now[s.slot]);
                // Both pieces are monotone between the two known values
                // (a bend is only taken where the derivatives do not
                // change sign): kept in their range against rounding, so
                // that a section opening from zero never starts below it.
                let within = |x: f64| x.clamp(u0.min(u1), u0.max(u1));
                let (value, slope, curvature) = match *bend {
                    Some(k) => {
                        let (d0, d1) = (self.extrapolated[s.slot], self.end_slope[s.slot]);
                        let ((c0, c1), (j0, j1)) = if quadratic && self.curved[s.slot] {
                            (
                                (self.start_curvature[s.slot], self.end_curvature[s.slot]),
                                (self.start_jerk[s.slot], self.end_jerk[s.slot]),
                            )
                        } else {
                            ((0.0, 0.0), (0.0, 0.0))
                        };
                        // The receiver takes quadratics: on each piece, the
                        // one of the cubic's integral over it (see
                        // [`integral_curvature`]), anchored at the piece's
                        // end nearer the step end its cubic comes from.
                        let len = b - a;
                        if b <= k {
                            let value = u0 + d0 * a + 0.5 * c0 * a * a + j0 * a * a * a / 6.0;
                            let slope = d0 + c0 * a + 0.5 * j0 * a * a;
                            let g = integral_curvature(c0 + j0 * a, j0, len);
                            (within(value), slope, g)
                        } else {
                            let r = h - b;
                            let value = u1 - d1 * r + 0.5 * c1 * r * r - j1 * r * r * r / 6.0;
                            let slope = d1 - c1 * r + 0.5 * j1 * r * r;
                            let g = integral_curvature(c1 - j1 * r, -j1, len);
                            (
                                within(value - slope * len + 0.5 * g * len * len),
                                slope - g * len,
                                g,
                            )
                        }
                    }
                    None if quadratic
                        && stepped(s.source)
                        && self.derived[s.slot]
                        && agrees(u0, u1, self.extrapolated[s.slot], self.end_slope[s.slot], h) =>
                    {
                        let (d0, d1) = (self.extrapolated[s.slot], self.end_slope[s.slot]);
                        smooth(u0, u1, d0, d1, h).at(a)
                    }
                    None if stepped(s.source) => {
                        let m = (u1 - u0) / h;
                        (within(u0 + m * a), m, 0.0)
                    }
                    None => {
                        let e = self.extrapolated[s.slot];
                        (u0 + e * a, e, 0.0)
                    }
                };
                self.piece_value[s.slot] = value;
                *v = s.factor * slope;
                *w = s.factor * curvature;
                curved |= curvature != 0.0;
            }
            r.write(c, i, &self.piece_value)?;
            if curved {
                c.simulators[i].set_real_input_derivatives(
                    &r.vrs,
                    &r.second_orders,
                    &r.curvatures,
                )?;
            }
            if n == 0 && last {
                // A whole step: h itself, not the rounded (t + h) - t.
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
        r.write(c, i, &self.start)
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

/// The end's cubic Taylor polynomial less the start's at `s` from the
/// step's start (values, derivatives `e`, third derivatives `j0`, `j1`, a
/// step of `h`): where it is zero the two meet.
fn taylor_gap(e: Ends, j0: f64, j1: f64, h: f64, s: f64) -> f64 {
    let r = h - s;
    (e.u1 - e.d1 * r + 0.5 * e.c1 * r * r - j1 * r * r * r / 6.0)
        - (e.u0 + e.d0 * s + 0.5 * e.c0 * s * s + j0 * s * s * s / 6.0)
}

/// Where a signal that curves into a bend meets the Taylor polynomials of
/// its two ends (values, derivatives `e`, third derivatives `j0`, `j1`),
/// for a step of `h` where [`bend`]'s test with the tangents fails: a
/// section that accelerates while it opens runs above its start tangent,
/// so its chord is steeper than both end derivatives (the one at the full
/// stop is zero) and the tangents meet outside the step, while the two
/// cubics cross inside it. A bend is taken where the chord's slope is
/// outside the two derivatives (else the signal is smooth, see [`agrees`]),
/// the derivatives keep their sign, and the two polynomials cross between
/// the step's ends: the end polynomial passes on one side of the start
/// value and the start polynomial on the other side of the end value. A
/// jump (the cylinder's acceleration when the brake bites) leaves both on
/// the same side and keeps the chord. Bisection on their difference (one
/// of the crossings, where the cubics cross more than once).
pub fn taylor_bend(e: Ends, j0: f64, j1: f64, h: f64) -> Option<f64> {
    if e.d0 * e.d1 < 0.0 {
        return None;
    }
    let gap = |s: f64| taylor_gap(e, j0, j1, h, s);
    let (g0, gh) = (gap(0.0), gap(h));
    // On opposite sides (false for a NaN too).
    let crossing = g0 * gh < 0.0;
    if !crossing {
        return None;
    }
    let (mut lo, mut hi) = (0.0, h);
    while hi - lo > 1e-12 * h {
        let mid = 0.5 * (lo + hi);
        if gap(mid) * g0 > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let s = 0.5 * (lo + hi);
    (s > 1e-9 * h && s < h * (1.0 - 1e-9)).then_some(s)
}

/// `u(s) = value + slope·s + curvature·s²/2`, `s` from a step's start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quadratic {
    pub value: f64,
    pub slope: f64,
    pub curvature: f64,
}

impl Quadratic {
    /// Value, slope and curvature at `s`.
    pub fn at(&self, s: f64) -> (f64, f64, f64) {
        (
            self.value + self.slope * s + 0.5 * self.curvature * s * s,
            self.slope + self.curvature * s,
            self.curvature,
        )
    }
}

/// The input over a step of `h` where the signal does not bend (values
/// `u0`, `u1`, derivatives `d0`, `d1` at the ends): the quadratic through
/// both values whose slope changes by `d1 - d0` over the step, exact for
/// any quadratic signal. The chord is off by `u''·s(h - s)/2` inside the
/// step, of one sign along a curve: the cylinder's position and
/// acceleration into the piezo drifted by that from step to step (the
/// trial-1 gap at 0.25 ms was 10x this one's).
pub fn smooth(u0: f64, u1: f64, d0: f64, d1: f64, h: f64) -> Quadratic {
    let curvature = (d1 - d0) / h;
    Quadratic {
        value: u0,
        slope: (u1 - u0) / h - 0.5 * curvature * h,
        curvature,
    }
}

/// Do a signal's values at the two ends of a step of `h` agree with its
/// derivatives there, as those of a smooth signal do: the chord's slope
/// between the two derivatives (a quadratic's is their mean)? Across a jump
/// (the cylinder's acceleration when the brake bites) it is far outside,
/// and the quadratic of [`smooth`] would overshoot where the chord stays
/// between the two values.
pub fn agrees(u0: f64, u1: f64, d0: f64, d1: f64, h: f64) -> bool {
    let m = (u1 - u0) / h;
    d0.min(d1) <= m && m <= d0.max(d1)
}

/// A signal's values, first and second derivatives at the two ends of a
/// step.
#[derive(Debug, Clone, Copy)]
pub struct Ends {
    pub u0: f64,
    pub u1: f64,
    pub d0: f64,
    pub d1: f64,
    pub c0: f64,
    pub c1: f64,
}

/// Where the quadratics from the two ends of a step of `h` (each end's
/// value, slope and curvature, see [`Ends`]) meet, near the tangents'
/// meeting point `k` ([`bend`]). A bend is a kink between two smooth
/// pieces; each quadratic is the piece on its side to third order, so
/// where they meet is the kink to second order, where the tangents' is only
/// to first. Their difference is a quadratic in the instant: its root in
/// the step nearest `k`; where the pieces only touch (a spool starting
/// from rest on an edge's corner bends the section's second derivative
/// alone, the two roots merge) or pass each other, the instant they come
/// closest. `k` itself where none is inside the step.
pub fn curved_bend(e: Ends, h: f64, k: f64) -> f64 {
    // end(s) - start(s) = a·s² + b·s + g, s from the step's start.
    let a = 0.5 * (e.c1 - e.c0);
    let b = e.d1 - e.c1 * h - e.d0;
    let g = e.u1 - e.d1 * h + 0.5 * e.c1 * h * h - e.u0;
    let inside = |s: f64| s > 1e-9 * h && s < h * (1.0 - 1e-9);
    let candidates: [f64; 2] = if a.abs() * h <= 1e-12 * b.abs() {
        [-g / b, f64::NAN]
    } else {
        let disc = b * b - 4.0 * a * g;
        if disc <= 0.0 {
            [-b / (2.0 * a), f64::NAN]
        } else {
            // The root without cancellation, and the other from the
            // product of the two.
            let q = -0.5 * (b + b.signum() * disc.sqrt());
            [q / a, g / q]
        }
    };
    candidates
        .into_iter()
        .filter(|s| s.is_finite() && inside(*s))
        .min_by(|x, y| (x - k).abs().total_cmp(&(y - k).abs()))
        .unwrap_or(k)
}

/// The curvature of the quadratic with a cubic's value and slope at one end
/// of a piece of length `length` (curvature `curvature`, third derivative
/// `jerk` there, both taken in the direction away from that end) and the
/// same integral over the piece: `curvature + jerk·length/4`. Across a
/// valve's kink the cylinder takes in what the section lets through over
/// the piece after it, its integral first: the Taylor quadratic misses
/// `jerk·length⁴/24` of it, a figure set by where the kink falls, the
/// same in two grids whose steps end there, and at 1 ms five times the
/// rest of the coupling error.
pub fn integral_curvature(curvature: f64, jerk: f64, length: f64) -> f64 {
    curvature + 0.25 * jerk * length
}

/// Where the cubic Taylor polynomials of the two ends of a step of `h`
/// (`e` and the third derivatives `j0`, `j1`) meet: Newton's method on
/// their difference from `q`, the quadratics' meeting point
/// ([`curved_bend`]); `q` where it leaves the step or does not settle.
pub fn cubic_bend(e: Ends, j0: f64, j1: f64, h: f64, q: f64) -> f64 {
    let gap = |s: f64| taylor_gap(e, j0, j1, h, s);
    let rate = |s: f64| {
        let r = h - s;
        (e.d1 - e.c1 * r + 0.5 * j1 * r * r) - (e.d0 + e.c0 * s + 0.5 * j0 * s * s)
    };
    let mut s = q;
    for _ in 0..20 {
        let d = rate(s);
        if d == 0.0 || !d.is_finite() {
            return q;
        }
        let next = s - gap(s) / d;
        if !(next > 1e-9 * h && next < h * (1.0 - 1e-9)) {
            return q;
        }
        if (next - s).abs() <= 1e-12 * h {
            return next;
        }
        s = next;
    }
    q
}

#[cfg(test)]
mod tests {
    use super::{
        agrees, bend, cubic_bend, curved_bend, integral_curvature, smooth, taylor_bend, Ends,
    };

    /// A supply section accelerating open until it is full inside a 1 ms
    /// step, as the 5/3 valve's spool does when it returns to the centre
    /// (values of the paper run at t = 0.203 s): the chord is steeper than
    /// both end derivatives, so the tangents meet outside the step and
    /// [`bend`] misses the kink, while the two ends' cubics cross at it.
    #[test]
    fn a_section_accelerating_into_its_stop_bends_where_it_gets_there() {
        let (u0, d0, c0, j0) = (5.065e-6, 6.934e-3, 1.221, 14.56);
        let full = 1.256_637e-5;
        let h = 1e-3;
        let rising = |s: f64| u0 + d0 * s + 0.5 * c0 * s * s + j0 * s * s * s / 6.0;
        // The true kink: where the cubic reaches the full section.
        let (mut lo, mut hi) = (0.0, h);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if rising(mid) < full {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let kink = 0.5 * (lo + hi);
        assert!(kink > 0.5 * h && kink < h, "kink at {kink}");
        let e = Ends {
            u0,
            u1: full,
            d0,
            d1: 0.0,
            c0,
            c1: 0.0,
        };
        assert_eq!(bend(u0, full, d0, 0.0, h), None);
        assert!(!agrees(u0, full, d0, 0.0, h));
        let s = taylor_bend(e, j0, 0.0, h).expect("a bend");
        assert!((s - kink).abs() < 1e-9 * h, "{s} against {kink}");
    }

    /// A jump (the cylinder's acceleration when the brake bites) is no
    /// bend: both ends' polynomials pass on the same side of the other
    /// end's value, and the input keeps the chord.
    #[test]
    fn a_jump_is_not_taken_for_a_bend() {
        let h = 1e-3;
        let e = Ends {
            u0: 0.0,
            u1: -20.0,
            d0: 50.0,
            d1: 10.0,
            c0: 0.0,
            c1: 0.0,
        };
        assert!(!agrees(e.u0, e.u1, e.d0, e.d1, h));
        assert_eq!(taylor_bend(e, 0.0, 0.0, h), None);
        // Derivatives of opposite signs: the pieces could leave the range
        // between the two values.
        let turning = Ends { d1: -10.0, ..e };
        assert_eq!(taylor_bend(turning, 0.0, 0.0, h), None);
    }

    #[test]
    fn the_integral_quadratic_keeps_the_cubic_integral() {
        // p(r) = 1 + 2r + 30r²/2 + 900r³/6 over [0, 0.01] from its end.
        let (c, j, l): (f64, f64, f64) = (30.0, 900.0, 0.01);
        let g = integral_curvature(c, j, l);
        let cubic = l + l * l + c * l.powi(3) / 6.0 + j * l.powi(4) / 24.0;
        let quadratic = l + l * l + g * l.powi(3) / 6.0;
        assert!((cubic - quadratic).abs() < 1e-15, "{cubic} {quadratic}");
        // The Taylor quadratic alone misses j·l⁴/24.
        let taylor = l + l * l + c * l.powi(3) / 6.0;
        assert!((cubic - taylor - j * l.powi(4) / 24.0).abs() < 1e-17);
    }

    #[test]
    fn the_cubics_of_a_section_opening_with_a_jerk_meet_where_it_opens() {
        // 0 until 0.35 ms, then r·τ + a·τ²/2 + j·τ³/6.
        let (h, k, r, acc, jerk): (f64, f64, f64, f64, f64) = (1e-3, 3.5e-4, 1.5, 2e3, 4e6);
        let tau = h - k;
        let ends = Ends {
            u0: 0.0,
            u1: r * tau + 0.5 * acc * tau * tau + jerk * tau.powi(3) / 6.0,
            d0: 0.0,
            d1: r + acc * tau + 0.5 * jerk * tau * tau,
            c0: 0.0,
            c1: acc + jerk * tau,
        };
        let tangents = bend(ends.u0, ends.u1, ends.d0, ends.d1, h).unwrap();
        let q = curved_bend(ends, h, tangents);
        // The quadratics are off; the cubics meet at the opening.
        assert!((q - k).abs() > 1e-6, "{q}");
        let s = cubic_bend(ends, 0.0, jerk, h, q);
        assert!((s - k).abs() < 1e-12, "{s}");
    }

    #[test]
    fn the_quadratics_of_an_accelerating_ramp_from_rest_meet_where_it_starts() {
        // 0 until 0.3 ms, then u = r·τ + a·τ²/2 (τ from 0.3 ms): a section
        // opening from zero as the spool accelerates through the edge.
        let (h, k, r, acc) = (1e-3, 3e-4, 2.0, 3e3);
        let tau = h - k;
        let ends = Ends {
            u0: 0.0,
            u1: r * tau + 0.5 * acc * tau * tau,
            d0: 0.0,
            d1: r + acc * tau,
            c0: 0.0,
            c1: acc,
        };
        let tangents = bend(ends.u0, ends.u1, ends.d0, ends.d1, h).unwrap();
        // The end tangent, steeper than the ramp's start, meets zero late.
        assert!(tangents > k + 1e-5, "{tangents}");
        let s = curved_bend(ends, h, tangents);
        assert!((s - k).abs() < 1e-12, "{s}");
    }

    #[test]
    fn a_quadratic_start_from_a_corner_is_cut_where_it_touches() {
        // Held at 1 until 0.4 ms, then 1 - a·τ²/2: value and slope are
        // continuous there, only the curvature jumps.
        let (h, k, acc) = (1e-3, 4e-4, 5e3);
        let tau = h - k;
        let ends = Ends {
            u0: 1.0,
            u1: 1.0 - 0.5 * acc * tau * tau,
            d0: 0.0,
            d1: -acc * tau,
            c0: 0.0,
            c1: -acc,
        };
        let tangents = bend(ends.u0, ends.u1, ends.d0, ends.d1, h).unwrap();
        assert!((tangents - (h - 0.5 * tau)).abs() < 1e-12, "{tangents}");
        // A double root is found to √ε only (rounding splits it), which is
        // all it needs: the pieces agree to second order there.
        let s = curved_bend(ends, h, tangents);
        assert!((s - k).abs() < 1e-6 * h, "{s}");
    }

    #[test]
    fn the_smooth_quadratic_is_any_quadratic_signal_itself() {
        // u = 2 - 3s + 40s² over a step of 0.1 from 0.3.
        let u = |s: f64| 2.0 - 3.0 * s + 40.0 * s * s;
        let du = |s: f64| -3.0 + 80.0 * s;
        let (t, h) = (0.3, 0.1);
        let q = smooth(u(t), u(t + h), du(t), du(t + h), h);
        for k in 0..=4 {
            let s = h * k as f64 / 4.0;
            let (value, slope, curvature) = q.at(s);
            assert!((value - u(t + s)).abs() < 1e-12, "{s}");
            assert!((slope - du(t + s)).abs() < 1e-11, "{s}");
            assert!((curvature - 80.0).abs() < 1e-9);
        }
        // A chord would be off by 40·s(h - s) in the middle: 0.1.
        let (mid, _, _) = q.at(0.5 * h);
        let chord = 0.5 * (u(t) + u(t + h));
        assert!((chord - mid - 0.1).abs() < 1e-12);
    }

    #[test]
    fn a_jump_disagrees_with_its_derivatives_and_a_curve_agrees() {
        // A step of 1 inside [0, 1 ms], flat on both sides.
        assert!(!agrees(0.0, 1.0, 0.0, 0.0, 1e-3));
        // ... or with a decay after it.
        assert!(!agrees(0.0, 1.0, 0.0, -50.0, 1e-3));
        // sin over a hundredth of its period.
        let (w, h, t) = (2.0 * std::f64::consts::PI, 0.01, 0.1);
        let (u0, u1) = ((w * t).sin(), (w * (t + h)).sin());
        let (d0, d1) = (w * (w * t).cos(), w * (w * (t + h)).cos());
        assert!(agrees(u0, u1, d0, d1, h));
    }

    #[test]
    fn without_curvature_the_tangents_meeting_point_stays() {
        let (h, rate) = (1e-3, 2.0);
        let ends = Ends {
            u0: 0.0,
            u1: rate * 7e-4,
            d0: 0.0,
            d1: rate,
            c0: 0.0,
            c1: 0.0,
        };
        let k = bend(ends.u0, ends.u1, ends.d0, ends.d1, h).unwrap();
        assert!((curved_bend(ends, h, k) - k).abs() < 1e-15);
    }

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
