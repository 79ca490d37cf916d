//! Persistent, L-stable one-step methods for small stiff systems
//! (n <= 16): two Rosenbrock-W schemes, the pair of order 2(3) of
//! Shampine and Reichelt's ode23s ("The MATLAB ODE Suite", SIAM J. Sci.
//! Comput. 1997) and ROS34PW2 of order 3(2) (Rang and Angermann, BIT 45,
//! 2005).
//!
//! Why these methods: one-step, so nothing but the step size and the
//! Jacobian (with the LU of `W = I - h γ J`) needs to survive between
//! communication steps, and all of it fits in the model value, which
//! keeps FMU-state snapshots exact. Linearly implicit, so a step is a few
//! back-substitutions with one LU, no Newton iteration. L-stable (the
//! cylinder's chambers are stiff), and W-methods: their order holds with
//! any matrix in place of the Jacobian, so a Jacobian from an earlier step
//! stays correct and is only refreshed when a step fails. The embedded
//! solution gives the error estimate; a dense output (ode23s's own, or
//! cubic Hermite for ROS34PW2) locates events, and a step then goes
//! exactly to the event.
//!
//! Measured (`cargo bench -p fmu-export`): at a tolerance of 1e-8 the
//! order-2 pair errs about 100 times its tolerance (an order-2 method
//! needs many steps there, and the local errors add up); ROS34PW2 stays
//! within it at about the same cost.
//!
//! Scratch lives on the stack; the memory kept between steps is allocated
//! once, on the first step, so steady operation allocates nothing.

// Index loops over several arrays of one length read like the formulas.
#![allow(clippy::needless_range_loop)]
// Comparisons are negated on purpose: a NaN must fail them.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use serde::{Deserialize, Serialize};

use super::dense::{lu_factor, lu_solve, MAX_N};
use super::{EventAction, OdeModel, MAX_EVENTS_PER_STEP};
use crate::model::{ModelError, StepContext, StepOutcome};
use step_size::Proposal;

/// Most event indicators the method handles (stack scratch size).
pub const MAX_EVENT_INDICATORS: usize = 32;

/// Accepted steps in one communication step beyond which integration is
/// considered stuck.
const MAX_STEPS_PER_CALL: u64 = 1_000_000;

/// A state counts as at rest when the change of every component over the
/// communication step, `h·|f_i|`, is below this fraction of its error
/// tolerance: skipping the step then errs by less than one thousandth of
/// what the error control would allow.
pub const QUIET_FRACTION: f64 = 1e-3;

/// `d = 1 / (2 + √2)`: the diagonal of the method, chosen for L-stability.
const D: f64 = 0.292_893_218_813_452_5;
/// `e32 = 6 + √2`.
const E32: f64 = 7.414_213_562_373_095;

/// ROS34PW2 (Rang and Angermann, BIT 45, 2005): a 4-stage Rosenbrock-W
/// method of order 3 with an embedded order-2 solution, L-stable and
/// stiffly accurate. Hairer-Wanner form: `(I - hγJ) k_i = h f(x +
/// Σ α_ij k_j) + h J Σ γ_ij k_j + h² γ_i f_t`, `x₁ = x + Σ b_i k_i`.
mod ros34pw2 {
    pub const GAMMA: f64 = 0.435_866_521_508_459;
    pub const ALPHA: [[f64; 3]; 4] = [
        [0.0; 3],
        [0.871_733_043_016_918, 0.0, 0.0],
        [0.844_570_600_153_694_2, -0.112_990_642_364_841_9, 0.0],
        [0.0, 0.0, 1.0],
    ];
    /// The sub-diagonal of Γ.
    pub const GAMMAS: [[f64; 3]; 4] = [
        [0.0; 3],
        [-0.871_733_043_016_918, 0.0, 0.0],
        [-0.903_380_570_130_440_8, 0.054_180_672_388_095_33, 0.0],
        [
            0.242_123_807_060_953_5,
            -1.223_250_583_904_514_7,
            0.545_260_255_335_102_1,
        ],
    ];
    pub const B: [f64; 4] = [
        0.242_123_807_060_953_5,
        -1.223_250_583_904_514_7,
        1.545_260_255_335_102,
        0.435_866_521_508_459,
    ];
    pub const B_HAT: [f64; 4] = [
        0.378_109_031_458_193_7,
        -0.096_042_292_212_423_18,
        0.5,
        0.217_933_260_754_229_5,
    ];
}

/// Which Rosenbrock-W scheme a call uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Scheme {
    /// ode23s: order 2, two new derivatives per step, second-order dense
    /// output from its stages.
    W23,
    /// ROS34PW2: order 3, four new derivatives per step, cubic Hermite
    /// dense output.
    W34,
}

impl Scheme {
    /// The diagonal of the method: `W = I - h·γ·J`.
    fn gamma(self) -> f64 {
        match self {
            Scheme::W23 => D,
            Scheme::W34 => ros34pw2::GAMMA,
        }
    }
}

/// What the method keeps between communication steps.
///
/// In two parts, because a call moves it out of the model (so that the
/// model can be borrowed while the memory is updated): the small fixed-size part is copied out and back,
/// the matrices stay on the heap and only their `Vec` moves. One `Vec`
/// and inline pivots, not three `Vec`s: the move and the drop checks of
/// the emptied `Vec`s were a tenth of a one-state model's step.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RosenbrockMemory {
    steady: Steady,
    /// The row-major Jacobian (or difference quotient), valid if
    /// `steady.jac_valid`, then the LU factors of `W = I - lu_hg·J`
    /// (`lu_hg` = step size times the method's diagonal), valid if
    /// `steady.lu_hg` is some: n² each.
    dense: Vec<f64>,
}

/// The part of [`RosenbrockMemory`] that fits in a few registers.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
struct Steady {
    /// What the next step size follows from.
    next: Proposal,
    jac_valid: bool,
    lu_hg: Option<f64>,
    /// The row swapped into place at each column of the LU.
    piv: [u8; MAX_N],
}

impl RosenbrockMemory {
    /// Forget the step size and the Jacobian: the dynamics jumped.
    pub fn reset(&mut self) {
        self.steady.next = Proposal::Fresh;
        self.steady.jac_valid = false;
        self.steady.lu_hg = None;
    }

    /// Size the storage for `n` states (allocates only when `n` grows).
    #[inline]
    fn fit(&mut self, n: usize) {
        if self.dense.len() != 2 * n * n {
            self.dense.resize(2 * n * n, 0.0);
            self.reset();
        }
    }

    /// The Jacobian, n² entries.
    #[inline]
    fn jac(&self) -> &[f64] {
        &self.dense[..self.dense.len() / 2]
    }

    #[inline]
    fn jac_mut(&mut self) -> &mut [f64] {
        let half = self.dense.len() / 2;
        &mut self.dense[..half]
    }

    /// The LU factors of W, n² entries.
    #[inline]
    fn lu(&self) -> &[f64] {
        &self.dense[self.dense.len() / 2..]
    }
}

/// State counts up to which every routine is compiled for its exact size
/// (scratch exactly `n` long, loops unrolled); larger systems share one
/// build with capacity [`MAX_N`] and a runtime length. The figure bounds
/// the code one model instantiates: nine builds, not sixteen.
const EXACT_N: usize = 8;

/// The fixed data of one call: sizes and tolerances, for `N` states (or
/// for up to `N` when `N > EXACT_N`, see [`Setup::n`]).
struct Setup<const N: usize> {
    n: usize,
    ne: usize,
    rtol: f64,
    atol: [f64; N],
    nominal: [f64; N],
    autonomous: bool,
    scheme: Scheme,
}

impl<const N: usize> Setup<N> {
    /// The state count: `N` itself for the exact builds (a constant the
    /// compiler unrolls loops by), the runtime count for the shared one.
    #[inline(always)]
    fn n(&self) -> usize {
        if N <= EXACT_N {
            N
        } else {
            self.n
        }
    }

    /// Root-mean-square of `v_i / (atol_i + rtol·max(|a_i|, |b_i|))`.
    fn norm(&self, v: &[f64], a: &[f64], b: &[f64]) -> f64 {
        let mut s = 0.0;
        for i in 0..self.n() {
            let w = self.atol[i] + self.rtol * a[i].abs().max(b[i].abs());
            let r = v[i] / w;
            s += r * r;
        }
        (s / self.n() as f64).sqrt()
    }
}

/// The stages of one attempted step.
struct Stages<const N: usize> {
    k1: [f64; N],
    k2: [f64; N],
    /// The new state and the derivative there.
    x: [f64; N],
    f: [f64; N],
}

impl<const N: usize> Stages<N> {
    fn new() -> Self {
        Self {
            k1: [0.0; N],
            k2: [0.0; N],
            x: [0.0; N],
            f: [0.0; N],
        }
    }

    /// The dense output at `t + θ·h` (`0 <= θ <= 1`) of the step from `p`.
    fn interpolate(&self, s: &Setup<N>, p: &Point<N>, h: f64, theta: f64, out: &mut [f64]) {
        match s.scheme {
            // ode23s's own, second order.
            Scheme::W23 => {
                let c1 = theta * (1.0 - theta) / (1.0 - 2.0 * D);
                let c2 = theta * (theta - 2.0 * D) / (1.0 - 2.0 * D);
                for i in 0..s.n() {
                    out[i] = p.x[i] + h * (c1 * self.k1[i] + c2 * self.k2[i]);
                }
            }
            // Cubic Hermite on the states and derivatives at both ends.
            Scheme::W34 => {
                let (t2, u) = (theta * theta, 1.0 - theta);
                let h00 = (1.0 + 2.0 * theta) * u * u;
                let h10 = theta * u * u;
                let h01 = t2 * (3.0 - 2.0 * theta);
                let h11 = -t2 * u;
                for i in 0..s.n() {
                    out[i] =
                        h00 * p.x[i] + h10 * h * p.f[i] + h01 * self.x[i] + h11 * h * self.f[i];
                }
            }
        }
    }
}

/// Where the state is during a call.
struct Point<const N: usize> {
    t: f64,
    x: [f64; N],
    /// `f(t, x)` with the current inputs (first same as last).
    f: [f64; N],
    /// `∂f/∂t` at `(t, x)`; zero for an autonomous model.
    ft: [f64; N],
    g: [f64; MAX_EVENT_INDICATORS],
}

impl<const N: usize> Point<N> {
    // Inlined so that the point is built in place, not returned by memcpy.
    #[inline(always)]
    fn at<T: OdeModel + ?Sized>(m: &T, s: &Setup<N>, t: f64, x: &[f64]) -> Self {
        let mut p = Point {
            t,
            x: [0.0; N],
            f: [0.0; N],
            ft: [0.0; N],
            g: [0.0; MAX_EVENT_INDICATORS],
        };
        p.x[..s.n()].copy_from_slice(&x[..s.n()]);
        m.derivatives(t, &p.x[..s.n()], &mut p.f[..s.n()]);
        p.time_derivative(m, s, 0.0);
        if s.ne > 0 {
            m.event_indicators(t, &p.x[..s.n()], &mut p.g[..s.ne]);
        }
        p
    }

    /// `∂f/∂t` by a forward difference, for models that use `t`.
    fn time_derivative<T: OdeModel + ?Sized>(&mut self, m: &T, s: &Setup<N>, h: f64) {
        if s.autonomous {
            return;
        }
        let dt = f64::EPSILON.sqrt() * (self.t.abs() + h).max(f64::EPSILON.sqrt());
        let tp = self.t + dt;
        let dt = tp - self.t;
        m.derivatives(tp, &self.x[..s.n()], &mut self.ft[..s.n()]);
        for i in 0..s.n() {
            self.ft[i] = (self.ft[i] - self.f[i]) / dt;
        }
    }
}

fn too_big(what: &str, n: usize, max: usize) -> ModelError {
    ModelError::new(format!("the Rosenbrock integrator handles at most {max} {what}, the model has {n}: select Method::DiffsolBdfRestart"))
}

/// The Jacobian at `p`: the model's own if it has one, else forward
/// difference quotients, column `j` perturbed by `√ε·max(|x_j|, nominal_j)`.
fn jacobian<T: OdeModel + ?Sized, const N: usize>(
    m: &T,
    s: &Setup<N>,
    p: &Point<N>,
    jac: &mut [f64],
) {
    let n = s.n();
    if m.jacobian(p.t, &p.x[..n], &mut jac[..n * n]) {
        return;
    }
    let mut xp = p.x;
    let mut fp = [0.0; N];
    for j in 0..n {
        let sigma =
            f64::EPSILON.sqrt() * p.x[j].abs().max(s.nominal[j].abs()).max(f64::MIN_POSITIVE);
        xp[j] = p.x[j] + sigma;
        let sigma = xp[j] - p.x[j];
        m.derivatives(p.t, &xp[..n], &mut fp[..n]);
        for i in 0..n {
            jac[i * n + j] = (fp[i] - p.f[i]) / sigma;
        }
        xp[j] = p.x[j];
    }
}

/// Factor `W = I - hg·J` into the memory; false if it is singular.
#[inline]
fn factor(mem: &mut RosenbrockMemory, n: usize, hg: f64) -> bool {
    let (jac, lu) = mem.dense.split_at_mut(n * n);
    for i in 0..n {
        for j in 0..n {
            lu[i * n + j] = -hg * jac[i * n + j] + if i == j { 1.0 } else { 0.0 };
        }
    }
    let ok = lu_factor(lu, &mut mem.steady.piv, n);
    mem.steady.lu_hg = ok.then_some(hg);
    ok
}

/// Attempt one step of size `h` from `p` with the factored `W`; returns
/// the scaled error estimate (infinite if the step produced non-numbers).
fn attempt<T: OdeModel + ?Sized, const N: usize>(
    m: &T,
    s: &Setup<N>,
    mem: &RosenbrockMemory,
    p: &Point<N>,
    h: f64,
    st: &mut Stages<N>,
) -> f64 {
    match s.scheme {
        Scheme::W23 => attempt23(m, s, mem, p, h, st),
        Scheme::W34 => attempt34(m, s, mem, p, h, st),
    }
}

/// A step of ROS34PW2; the derivative at the new state is evaluated for
/// the dense output and the next step.
fn attempt34<T: OdeModel + ?Sized, const N: usize>(
    m: &T,
    s: &Setup<N>,
    mem: &RosenbrockMemory,
    p: &Point<N>,
    h: f64,
    st: &mut Stages<N>,
) -> f64 {
    use ros34pw2::*;
    let n = s.n();
    let (lu, piv, jac) = (mem.lu(), &mem.steady.piv[..], mem.jac());
    let mut k = [[0.0; N]; 4];
    let mut xs = [0.0; N];
    let mut fs = [0.0; N];
    let mut v = [0.0; N];
    for i in 0..4 {
        let mut alpha = 0.0;
        let mut gamma_i = GAMMA;
        for r in 0..n {
            xs[r] = p.x[r];
            v[r] = 0.0;
        }
        for j in 0..i {
            alpha += ALPHA[i][j];
            gamma_i += GAMMAS[i][j];
            for r in 0..n {
                xs[r] += ALPHA[i][j] * k[j][r];
                v[r] += GAMMAS[i][j] * k[j][r];
            }
        }
        if i == 0 {
            fs[..n].copy_from_slice(&p.f[..n]);
        } else {
            m.derivatives(p.t + alpha * h, &xs[..n], &mut fs[..n]);
        }
        let ki = &mut k[i];
        for r in 0..n {
            let mut jv = 0.0;
            for c in 0..n {
                jv += jac[r * n + c] * v[c];
            }
            ki[r] = h * (fs[r] + jv);
            // An autonomous model's f_t is zero: nothing to add.
            if !s.autonomous {
                ki[r] += h * h * gamma_i * p.ft[r];
            }
        }
        lu_solve(lu, piv, n, &mut ki[..n]);
    }
    let mut e = [0.0; N];
    for r in 0..n {
        let mut x1 = p.x[r];
        for i in 0..4 {
            x1 += B[i] * k[i][r];
            e[r] += (B[i] - B_HAT[i]) * k[i][r];
        }
        st.x[r] = x1;
    }
    m.derivatives(p.t + h, &st.x[..n], &mut st.f[..n]);
    let err = s.norm(&e[..n], &p.x[..n], &st.x[..n]);
    if err.is_finite() && st.x[..n].iter().chain(&st.f[..n]).all(|v| v.is_finite()) {
        err
    } else {
        f64::INFINITY
    }
}

/// A step of ode23s; its error estimate needs the derivative at the new
/// state, which the next step reuses.
fn attempt23<T: OdeModel + ?Sized, const N: usize>(
    m: &T,
    s: &Setup<N>,
    mem: &RosenbrockMemory,
    p: &Point<N>,
    h: f64,
    st: &mut Stages<N>,
) -> f64 {
    let n = s.n();
    let (lu, piv) = (mem.lu(), &mem.steady.piv[..]);
    let hd = h * D;
    // k1 = W⁻¹ (f0 + h d f_t)
    for i in 0..n {
        st.k1[i] = p.f[i] + hd * p.ft[i];
    }
    lu_solve(lu, piv, n, &mut st.k1[..n]);
    // f1 = f(t + h/2, x + h/2 k1); k2 = W⁻¹ (f1 - k1) + k1
    let mut f1 = [0.0; N];
    for i in 0..n {
        st.x[i] = p.x[i] + 0.5 * h * st.k1[i];
    }
    m.derivatives(p.t + 0.5 * h, &st.x[..n], &mut f1[..n]);
    for i in 0..n {
        st.k2[i] = f1[i] - st.k1[i];
    }
    lu_solve(lu, piv, n, &mut st.k2[..n]);
    for i in 0..n {
        st.k2[i] += st.k1[i];
        st.x[i] = p.x[i] + h * st.k2[i];
    }
    // f2 = f(t + h, x_new); k3 = W⁻¹ (f2 - e32 (k2 - f1) - 2 (k1 - f0) + h d f_t)
    m.derivatives(p.t + h, &st.x[..n], &mut st.f[..n]);
    let mut k3 = [0.0; N];
    for i in 0..n {
        k3[i] = st.f[i] - E32 * (st.k2[i] - f1[i]) - 2.0 * (st.k1[i] - p.f[i]) + hd * p.ft[i];
    }
    lu_solve(lu, piv, n, &mut k3[..n]);
    let mut e = [0.0; N];
    for i in 0..n {
        e[i] = h / 6.0 * (st.k1[i] - 2.0 * st.k2[i] + k3[i]);
    }
    let err = s.norm(&e[..n], &p.x[..n], &st.x[..n]);
    if err.is_finite() && st.x[..n].iter().all(|v| v.is_finite()) {
        err
    } else {
        f64::INFINITY
    }
}

/// A first step size from the derivatives (Hairer, Nørsett and Wanner,
/// Solving ODEs I, II.4), for a method of order 2.
fn initial_step<T: OdeModel + ?Sized, const N: usize>(
    m: &T,
    s: &Setup<N>,
    p: &Point<N>,
    remaining: f64,
) -> f64 {
    let n = s.n();
    let d0 = s.norm(&p.x[..n], &p.x[..n], &p.x[..n]);
    let d1 = s.norm(&p.f[..n], &p.x[..n], &p.x[..n]);
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    }
    .min(remaining);
    let mut x1 = [0.0; N];
    let mut f1 = [0.0; N];
    for i in 0..n {
        x1[i] = p.x[i] + h0 * p.f[i];
    }
    m.derivatives(p.t + h0, &x1[..n], &mut f1[..n]);
    for i in 0..n {
        f1[i] -= p.f[i];
    }
    let d2 = s.norm(&f1[..n], &p.x[..n], &p.x[..n]) / h0;
    let dm = d1.max(d2);
    let h1 = if !dm.is_finite() {
        h0 * 1e-3
    } else if dm <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / dm).cbrt()
    };
    (100.0 * h0).min(h1).min(remaining)
}

/// Whether the step from `p` may be skipped: a model without explicit
/// time dependence whose every state would change by less than
/// [`QUIET_FRACTION`] of its tolerance over `h`, with no event indicator
/// at zero or changing sign between `t` and `t + h` at the held state.
fn at_rest<T: OdeModel + ?Sized, const N: usize>(
    m: &T,
    s: &Setup<N>,
    p: &Point<N>,
    h: f64,
) -> bool {
    if !s.autonomous {
        return false;
    }
    for i in 0..s.n() {
        let w = s.atol[i] + s.rtol * p.x[i].abs();
        if !(h * p.f[i].abs() <= QUIET_FRACTION * w) {
            return false;
        }
    }
    if s.ne > 0 {
        let mut g = [0.0; MAX_EVENT_INDICATORS];
        m.event_indicators(p.t + h, &p.x[..s.n()], &mut g[..s.ne]);
        for (a, b) in p.g[..s.ne].iter().zip(&g[..s.ne]) {
            if !(*a != 0.0 && a.signum() == b.signum() && *b != 0.0) {
                return false;
            }
        }
    }
    true
}

/// Whether indicator `i` crossed zero from `before` to `after`. An
/// indicator that starts at zero (just after its event) is not armed.
fn crossed(before: f64, after: f64) -> bool {
    before != 0.0 && (after == 0.0 || after.signum() != before.signum())
}

/// Locate the first zero of the crossing indicators on the dense output of
/// the accepted step `[p.t, p.t + h]` (Illinois regula falsi). Returns the
/// fraction `s` of the step (on the far side of the crossing) and the
/// indicator, the lowest index on a tie.
fn locate<T: OdeModel + ?Sized, const N: usize>(
    m: &T,
    s: &Setup<N>,
    p: &Point<N>,
    st: &Stages<N>,
    h: f64,
    g_new: &[f64],
) -> Option<(f64, usize)> {
    let mut first: Option<(f64, usize)> = None;
    let t_tol = 4.0 * f64::EPSILON * p.t.abs().max((p.t + h).abs()).max(f64::MIN_POSITIVE);
    let mut xs = [0.0; N];
    let mut g = [0.0; MAX_EVENT_INDICATORS];
    for i in 0..s.ne {
        if !crossed(p.g[i], g_new[i]) {
            continue;
        }
        let (mut a, mut ga, mut b, mut gb) = (0.0, p.g[i], 1.0, g_new[i]);
        let mut kept = 0i8;
        for _ in 0..200 {
            if gb == 0.0 || (b - a) * h <= t_tol {
                break;
            }
            let mut c = (a * gb - b * ga) / (gb - ga);
            if !(c > a && c < b) {
                c = 0.5 * (a + b);
            }
            st.interpolate(s, p, h, c, &mut xs);
            m.event_indicators(p.t + c * h, &xs[..s.n()], &mut g[..s.ne]);
            let gc = g[i];
            if gc == 0.0 || gc.signum() == gb.signum() {
                b = c;
                gb = gc;
                if kept == 1 {
                    ga *= 0.5;
                }
                kept = 1;
            } else {
                a = c;
                ga = gc;
                if kept == -1 {
                    gb *= 0.5;
                }
                kept = -1;
            }
        }
        if first.is_none_or(|(sf, _)| b < sf) {
            first = Some((b, i));
        }
    }
    first
}

/// How a run of steps ended.
enum Segment {
    Reached,
    Event { index: usize },
}

/// Step from `p` (updated in place) until `t_end` or the first event.
fn segment<T: OdeModel + ?Sized, const N: usize>(
    m: &T,
    s: &Setup<N>,
    ig: &mut Call,
    p: &mut Point<N>,
    t_end: f64,
) -> Result<Segment, ModelError> {
    let n = s.n();
    let mut jac_here = false;
    if !ig.mem.steady.jac_valid {
        jacobian(m, s, p, ig.mem.jac_mut());
        ig.jacobians += 1;
        ig.mem.steady.jac_valid = true;
        ig.mem.steady.lu_hg = None;
        jac_here = true;
    }
    let mut st = Stages::new();
    let mut g_new = [0.0; MAX_EVENT_INDICATORS];
    let mut rejected = false;
    let mut steps = 0u64;
    // The smallest step that still moves t, for all of the segment: p.t
    // stays between its start and t_end.
    let h_min = 16.0 * f64::EPSILON * p.t.abs().max(t_end.abs()).max(1.0);
    loop {
        let remaining = t_end - p.t;
        // Landing on t_end without leaving a sliver of a step behind.
        let (h, last) = match ig.mem.steady.next.next(remaining) {
            Some(step) => step,
            None => {
                let h = initial_step(m, s, p, remaining);
                if h >= remaining / 1.1 {
                    (remaining, true)
                } else {
                    (h, false)
                }
            }
        };
        if !(h >= h_min) {
            return Err(ModelError::new(format!(
                "Rosenbrock integrator: step size {h:e} s too small near t = {} (the model may be singular or discontinuous there)",
                p.t
            )));
        }
        // The LU of W is reused while the step size stays put.
        let hg = h * s.scheme.gamma();
        let reuse = ig
            .mem
            .steady
            .lu_hg
            .is_some_and(|w| (hg - w).abs() <= 1e-8 * w);
        let err = if reuse || factor(&mut ig.mem, n, hg) {
            attempt(m, s, &ig.mem, p, h, &mut st)
        } else {
            f64::INFINITY
        };
        if !(err <= 1.0) {
            ig.rejected += 1;
            rejected = true;
            let fac = if err.is_finite() {
                (0.9 / err.cbrt()).max(0.2)
            } else {
                0.25
            };
            ig.mem.steady.next = Proposal::Size(h * fac);
            if !jac_here {
                jacobian(m, s, p, ig.mem.jac_mut());
                ig.jacobians += 1;
                ig.mem.steady.lu_hg = None;
                jac_here = true;
            }
            continue;
        }
        steps += 1;
        ig.steps += 1;
        if steps > MAX_STEPS_PER_CALL {
            return Err(ModelError::new(format!(
                "Rosenbrock integrator: more than {MAX_STEPS_PER_CALL} steps before t = {t_end}, stuck near t = {}",
                p.t
            )));
        }
        // The factor, a cube root, is taken only if the next step needs
        // it (see step_size).
        ig.mem.steady.next = Proposal::Accepted {
            h,
            err,
            after_rejection: rejected,
        };
        let t_new = if last { t_end } else { p.t + h };
        if s.ne > 0 {
            m.event_indicators(t_new, &st.x[..n], &mut g_new[..s.ne]);
            if let Some((frac, index)) = locate(m, s, p, &st, h, &g_new) {
                step_to_event(m, s, ig, p, &st, h, frac, index, &g_new, t_new);
                return Ok(Segment::Event { index });
            }
        }
        p.t = t_new;
        // Only the live parts: copying whole scratch arrays shows in the
        // profile of a one-state model.
        p.x[..n].copy_from_slice(&st.x[..n]);
        p.f[..n].copy_from_slice(&st.f[..n]);
        p.g[..s.ne].copy_from_slice(&g_new[..s.ne]);
        p.time_derivative(m, s, 0.0);
        rejected = false;
        jac_here = false;
        if last {
            return Ok(Segment::Reached);
        }
    }
}

/// Move `p` to the event at fraction `frac` of the accepted step: by a
/// step exactly to it, unless that lands short of the crossing (then the
/// dense output, which is on the far side by construction).
#[allow(clippy::too_many_arguments)]
fn step_to_event<T: OdeModel + ?Sized, const N: usize>(
    m: &T,
    s: &Setup<N>,
    ig: &mut Call,
    p: &mut Point<N>,
    st: &Stages<N>,
    h: f64,
    frac: f64,
    index: usize,
    g_end: &[f64],
    t_end_step: f64,
) {
    let n = s.n();
    if frac == 1.0 {
        p.t = t_end_step;
        p.x = st.x;
        p.g[..s.ne].copy_from_slice(&g_end[..s.ne]);
        return;
    }
    let te = p.t + frac * h;
    let he = te - p.t;
    let mut exact = Stages::new();
    let mut g = [0.0; MAX_EVENT_INDICATORS];
    let mut ok = he > 0.0
        && factor(&mut ig.mem, n, he * s.scheme.gamma())
        && attempt(m, s, &ig.mem, p, he, &mut exact).is_finite();
    if ok {
        m.event_indicators(te, &exact.x[..n], &mut g[..s.ne]);
        ok = crossed(p.g[index], g[index]) || g[index] == 0.0;
    }
    if ok {
        p.x = exact.x;
    } else {
        let mut xs = [0.0; N];
        st.interpolate(s, p, h, frac, &mut xs);
        p.x = xs;
    }
    p.t = te;
}

/// Advance `m` from `t0` to `t0 + h` with the Rosenbrock method (see the
/// module documentation); the caller has checked `n_states() > 0`.
pub(super) fn integrate<T: OdeModel + ?Sized>(
    m: &mut T,
    cx: &StepContext,
    t0: f64,
    h: f64,
    scheme: Scheme,
) -> Result<StepOutcome, ModelError> {
    // One dispatch per call to the build for this state count (see
    // EXACT_N).
    match m.n_states() {
        1 => integrate_n::<T, 1>(m, cx, t0, h, scheme),
        2 => integrate_n::<T, 2>(m, cx, t0, h, scheme),
        3 => integrate_n::<T, 3>(m, cx, t0, h, scheme),
        4 => integrate_n::<T, 4>(m, cx, t0, h, scheme),
        5 => integrate_n::<T, 5>(m, cx, t0, h, scheme),
        6 => integrate_n::<T, 6>(m, cx, t0, h, scheme),
        7 => integrate_n::<T, 7>(m, cx, t0, h, scheme),
        8 => integrate_n::<T, 8>(m, cx, t0, h, scheme),
        _ => integrate_n::<T, MAX_N>(m, cx, t0, h, scheme),
    }
}

const _: () = assert!(
    EXACT_N == 8 && EXACT_N < MAX_N,
    "integrate dispatches 1..=8 exactly"
);

fn integrate_n<T: OdeModel + ?Sized, const N: usize>(
    m: &mut T,
    cx: &StepContext,
    t0: f64,
    h: f64,
    scheme: Scheme,
) -> Result<StepOutcome, ModelError> {
    let n = m.n_states();
    let ne = m.n_events();
    if n > MAX_N {
        return Err(too_big("states", n, MAX_N));
    }
    if ne > MAX_EVENT_INDICATORS {
        return Err(too_big("event indicators", ne, MAX_EVENT_INDICATORS));
    }
    let rtol = m.integrator().tolerance(cx.tolerance);
    if !crate::checks::is_positive_finite(rtol) {
        return Err(ModelError::new(format!(
            "the Rosenbrock integrator needs a relative tolerance > 0, got {rtol}"
        )));
    }
    let mut s = Setup::<N> {
        n,
        ne,
        rtol,
        atol: [0.0; N],
        nominal: [1.0; N],
        autonomous: m.autonomous(),
        scheme,
    };
    m.nominals(&mut s.nominal[..n]);
    for i in 0..n {
        s.atol[i] = rtol * s.nominal[i].abs().max(f64::MIN_POSITIVE);
    }
    // The memory is moved out for the call (an empty one holds no heap
    // memory) so that the model can be borrowed while it is updated; only
    // the memory, not the whole Integrator, which is too big to move
    // without a memcpy call twice per step.
    let ig = m.integrator();
    let mut call = Call {
        mem: RosenbrockMemory {
            steady: ig.rosenbrock.steady,
            dense: std::mem::take(&mut ig.rosenbrock.dense),
        },
        ..Call::default()
    };
    call.mem.fit(n);
    let out = run(m, cx, &s, &mut call, t0, h);
    let ig = m.integrator();
    ig.rosenbrock.steady = call.mem.steady;
    ig.rosenbrock.dense = call.mem.dense;
    ig.steps += call.steps;
    ig.rejected += call.rejected;
    ig.jacobians += call.jacobians;
    ig.events += call.events;
    ig.quiet_steps += call.quiet_steps;
    out
}

/// What one call updates: the memory, moved out of the model for the
/// call, and the counts it adds to the [`Integrator`](super::Integrator)'s
/// statistics.
#[derive(Default)]
struct Call {
    mem: RosenbrockMemory,
    steps: u64,
    rejected: u64,
    jacobians: u64,
    events: u64,
    quiet_steps: u64,
}

fn run<T: OdeModel + ?Sized, const N: usize>(
    m: &mut T,
    cx: &StepContext,
    s: &Setup<N>,
    ig: &mut Call,
    t0: f64,
    h: f64,
) -> Result<StepOutcome, ModelError> {
    let n = s.n();
    let t_end = t0 + h;
    let mut x = [0.0; N];
    m.states(&mut x[..n]);
    let mut p = Point::at(m, s, t0, &x);
    if at_rest(m, s, &p, h) {
        ig.quiet_steps += 1;
        return Ok(StepOutcome::Completed);
    }
    let mut events = 0;
    loop {
        match segment(m, s, ig, &mut p, t_end)? {
            Segment::Reached => {
                m.set_states(&p.x[..n]);
                return Ok(StepOutcome::Completed);
            }
            Segment::Event { index } => {
                events += 1;
                ig.events += 1;
                let te = p.t;
                if events > MAX_EVENTS_PER_STEP {
                    return Err(ModelError::new(format!(
                        "more than {MAX_EVENTS_PER_STEP} events between t = {t0} and {t_end}: the model chatters (last: indicator {index} at t = {te})"
                    )));
                }
                x = p.x;
                m.set_states(&x[..n]);
                // Others may have crossed by te too (two indicators with
                // the same zero): handle them here, in index order, or the
                // next step would start beyond their zero and miss them.
                // p.g still holds the indicators at the step's start.
                let mut g_te = [0.0; MAX_EVENT_INDICATORS];
                m.event_indicators(te, &x[..n], &mut g_te[..s.ne]);
                let before = p.g;
                let others = (0..s.ne).filter(|&j| j != index && crossed(before[j], g_te[j]));
                for i in std::iter::once(index).chain(others) {
                    cx.log_event(|| format!("state event: indicator {i} crossed zero at t = {te}"));
                    match m.on_event(cx, te, &mut x[..n], i) {
                        EventAction::Continue => m.set_states(&x[..n]),
                        EventAction::Terminate(reason) => {
                            return Ok(StepOutcome::Terminated { at: te, reason })
                        }
                    }
                }
                // The dynamics jumped: a new Jacobian and a new first step.
                ig.mem.reset();
                if t_end - te <= 1e3 * f64::EPSILON * t_end.abs().max(1.0) {
                    return Ok(StepOutcome::Completed);
                }
                p = Point::at(m, s, te, &x);
            }
        }
    }
}

mod step_size;

#[cfg(test)]
mod tests;
