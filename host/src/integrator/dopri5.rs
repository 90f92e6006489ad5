//! Adaptive Dormand–Prince 5(4) stepper, after Hairer, Nørsett & Wanner's DOPRI5
//! (Solving ODEs I, 2nd ed., II.4–II.6).
//!
//! - Propagates the 5th-order solution (local extrapolation); the embedded 4th-order
//!   solution only feeds the error estimate.
//! - FSAL: the 7th stage of an accepted step is f at the new point and is the first
//!   stage of the next step, so every attempted step costs 6 evaluations.
//! - Error norm: RMS over states of `err_i / (atol_i + rtol * max(|y_i|, |y_new_i|))`;
//!   a step is accepted when the norm is <= 1.
//! - Step-size control: Hairer's PI controller with Lund stabilisation,
//!   `h_new = h * clamp(0.9 / (err^0.17 * err_prev^-0.04), 0.2, 10)`
//!   (beta = 0.04, exponent 1/5 - 0.75 beta); on rejection
//!   `h_new = h * max(0.2, 0.9 / err^0.17)`, and the step after a rejection never
//!   grows. h stays within `[max(h_min, 10 eps |t|), h_max]`. A step that would end
//!   within 1% of `t_stop` is stretched to land on it, and a step shortened to land
//!   on `t_stop` does not shrink the next proposal.
//! - Non-finite trial points ([`RhsError::NonFinite`], or a non-finite stage state
//!   or error estimate) reject the step with h /= 4, counted apart from error-test
//!   failures ([`Stats::non_finite`]).
//! - Dense output: Hairer's continuous extension `contd5` (Shampine's coefficients
//!   d1, d3..d7): 4th-order accurate inside the step and equal to the 5th-order
//!   solution at both ends, built from the stages at no extra cost.
//! - Evaluations: `start` costs 1, plus 1 for the initial step estimate when
//!   `h_init` is `None` (plus 1 per non-finite Euler trial in it); each attempted
//!   step costs 6, fewer when a stage is non-finite (the attempt stops there).

use std::mem;

use super::support::{check_start, check_step, evaluate, evaluate_at, first_non_finite};
use super::{IntegratorError, OdeSystem, RhsError, Stats, StepLimits, Stepper, Tolerances};

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;

const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;

const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;
const BETA: f64 = 0.04;
const EXPO1: f64 = 0.2 - 0.75 * BETA;
const FACOLD_MIN: f64 = 1e-4;
const NON_FINITE_SHRINK: f64 = 0.25;
/// A step within this factor of the distance to `t_stop` is stretched to land on it.
const STRETCH: f64 = 1.01;
/// Steps below this many ulps of t cannot advance t reliably.
const H_FLOOR_ULPS: f64 = 10.0;

/// Why an attempted step was thrown away before its error test.
enum NonFiniteTrial<E> {
    /// A model reported [`RhsError::NonFinite`].
    Rhs(E),
    /// A stage state or the error estimate had a non-finite component.
    State(usize),
}

/// Result of computing the stages of one attempted step.
enum Attempt<E> {
    /// All stages evaluated: scaled RMS error and the state with the largest scaled error.
    Done {
        err: f64,
        worst: usize,
    },
    Rejected(NonFiniteTrial<E>),
}

/// Adaptive Dormand–Prince 5(4) stepper (see the module docs for the algorithm).
#[derive(Debug, Clone)]
pub struct Dopri5 {
    n: usize,
    tol: Tolerances,
    limits: StepLimits,
    started: bool,
    t: f64,
    t_prev: f64,
    /// Step size to attempt next (s).
    h: f64,
    /// Length of the step the dense output covers (s); 0 right after `start`.
    h_dense: f64,
    /// Last accepted step size (s), kept across restarts.
    h_last: f64,
    /// Error norm of the last accepted step (PI controller memory).
    facold: f64,
    /// The last attempt was rejected, so the next accepted step must not grow h.
    after_reject: bool,
    y: Vec<f64>,
    y_stage: Vec<f64>,
    y_new: Vec<f64>,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    k5: Vec<f64>,
    k6: Vec<f64>,
    k7: Vec<f64>,
    /// Dense output coefficients `rcont1..rcont5` of DOPRI5's `contd5`.
    rcont: [Vec<f64>; 5],
    stats: Stats,
}

impl Dopri5 {
    /// A stepper for `n` states. Fails when `n` is 0, `tol` or `limits` are out of
    /// range (rtol finite > 0; atol of length n, each finite > 0; 0 < h_min <= h_max,
    /// h_min finite; h_init, if given, finite in [h_min, h_max]; max_steps > 0).
    pub fn new(n: usize, tol: Tolerances, limits: StepLimits) -> Result<Self, String> {
        validate(n, &tol, &limits)?;
        let v = || vec![0.0; n];
        Ok(Self {
            n,
            tol,
            limits,
            started: false,
            t: 0.0,
            t_prev: 0.0,
            h: 0.0,
            h_dense: 0.0,
            h_last: 0.0,
            facold: FACOLD_MIN,
            after_reject: false,
            y: v(),
            y_stage: v(),
            y_new: v(),
            k1: v(),
            k2: v(),
            k3: v(),
            k4: v(),
            k5: v(),
            k6: v(),
            k7: v(),
            rcont: [v(), v(), v(), v(), v()],
            stats: Stats::default(),
        })
    }

    /// As a new stepper for the same states and tolerances with step limits `limits`, keeping
    /// the buffers: statistics zeroed, not started. Fails as [`Dopri5::new`] on invalid limits
    /// (the stepper is then unchanged).
    pub fn reset(&mut self, limits: StepLimits) -> Result<(), String> {
        validate(self.n, &self.tol, &limits)?;
        self.limits = limits;
        self.started = false;
        self.h = 0.0;
        self.h_dense = 0.0;
        self.h_last = 0.0;
        self.facold = FACOLD_MIN;
        self.after_reject = false;
        self.stats = Stats::default();
        Ok(())
    }

    /// Sets the first step size (s) used by later calls to [`Stepper::start`]
    /// (`None`: estimate it). Fails unless finite in `[h_min, h_max]`.
    pub fn set_h_init(&mut self, h_init: Option<f64>) -> Result<(), String> {
        let limits = StepLimits {
            h_init,
            ..self.limits.clone()
        };
        validate(self.n, &self.tol, &limits)?;
        self.limits = limits;
        Ok(())
    }

    /// Step size the next attempt will use before clipping to `t_stop` (s).
    pub fn next_h(&self) -> f64 {
        self.h
    }

    /// Smallest step size usable at the current t (s).
    fn h_floor(&self) -> f64 {
        self.limits
            .h_min
            .max(H_FLOOR_ULPS * f64::EPSILON * self.t.abs())
    }

    /// Hairer's `hinit`: an Euler step of trial size from the norms of y0 and f0,
    /// then h such that h^5 * max(|f'|, |f|) ~ 0.01 (scaled norms). One evaluation,
    /// plus one more for each trial point that is non-finite.
    fn initial_step<S: OdeSystem>(
        &mut self,
        sys: &mut S,
    ) -> Result<f64, IntegratorError<S::Error>> {
        let Self {
            n,
            tol,
            limits,
            t,
            y,
            y_stage,
            k1,
            k2,
            stats,
            ..
        } = self;
        let scale = |i: usize| tol.atol[i] + tol.rtol * y[i].abs();
        let mut dnf = 0.0;
        let mut dny = 0.0;
        for i in 0..*n {
            let sk = scale(i);
            dnf += (k1[i] / sk).powi(2);
            dny += (y[i] / sk).powi(2);
        }
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else {
            0.01 * (dny / dnf).sqrt()
        };
        h = h.min(limits.h_max).max(limits.h_min);
        let der2 = loop {
            for i in 0..*n {
                y_stage[i] = y[i] + h * k1[i];
            }
            let failure = match first_non_finite(y_stage) {
                Some(state) => Some(NonFiniteTrial::State(state)),
                None => match evaluate_at(sys, &mut stats.evaluations, *t + h, y_stage, k2, true) {
                    Ok(()) => {
                        let mut sum = 0.0;
                        for i in 0..*n {
                            sum += ((k2[i] - k1[i]) / scale(i)).powi(2);
                        }
                        let der2 = sum.sqrt() / h;
                        if der2.is_finite() {
                            break der2;
                        }
                        Some(NonFiniteTrial::State(first_non_finite(k2).unwrap_or(0)))
                    }
                    Err(RhsError::NonFinite(e)) => Some(NonFiniteTrial::Rhs(e)),
                    Err(RhsError::Fatal(source)) => {
                        return Err(IntegratorError::Fatal { t: *t + h, source })
                    }
                },
            };
            if let Some(failure) = failure {
                if h <= limits.h_min {
                    return Err(non_finite_error(failure, *t, h));
                }
                h = (NON_FINITE_SHRINK * h).max(limits.h_min);
            }
        };
        let der12 = der2.max(dnf.sqrt());
        let h1 = if der12 <= 1e-15 {
            (h * 1e-3).max(1e-6)
        } else {
            (0.01 / der12).powf(0.2)
        };
        Ok((100.0 * h).min(h1).min(limits.h_max).max(limits.h_min))
    }

    /// Stages 2..7 of a step of size `h` from (t, y) into `y_new`, `k2..k7`, and
    /// the error norm. Leaves `t`, `y`, `k1` untouched.
    fn attempt<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        h: f64,
        t_new: f64,
    ) -> Result<Attempt<S::Error>, IntegratorError<S::Error>> {
        let Self {
            n,
            tol,
            t,
            y,
            y_stage,
            y_new,
            k1,
            k2,
            k3,
            k4,
            k5,
            k6,
            k7,
            stats,
            ..
        } = self;
        let (n, t) = (*n, *t);
        let evals = &mut stats.evaluations;

        for i in 0..n {
            y_stage[i] = y[i] + h * A21 * k1[i];
        }
        if let Some(r) = stage(sys, evals, t + C2 * h, y_stage, k2, true)? {
            return Ok(Attempt::Rejected(r));
        }
        for i in 0..n {
            y_stage[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        if let Some(r) = stage(sys, evals, t + C3 * h, y_stage, k3, true)? {
            return Ok(Attempt::Rejected(r));
        }
        for i in 0..n {
            y_stage[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        if let Some(r) = stage(sys, evals, t + C4 * h, y_stage, k4, true)? {
            return Ok(Attempt::Rejected(r));
        }
        for i in 0..n {
            y_stage[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        if let Some(r) = stage(sys, evals, t + C5 * h, y_stage, k5, true)? {
            return Ok(Attempt::Rejected(r));
        }
        for i in 0..n {
            y_stage[i] =
                y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        if let Some(r) = stage(sys, evals, t + h, y_stage, k6, true)? {
            return Ok(Attempt::Rejected(r));
        }
        for i in 0..n {
            y_new[i] =
                y[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
        }
        if let Some(r) = stage(sys, evals, t_new, y_new, k7, false)? {
            return Ok(Attempt::Rejected(r));
        }

        let mut sum = 0.0;
        let mut worst = 0;
        let mut worst_sq = -1.0;
        for i in 0..n {
            let e =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sk = tol.atol[i] + tol.rtol * y[i].abs().max(y_new[i].abs());
            let sq = (e / sk).powi(2);
            if sq.is_nan() {
                return Ok(Attempt::Rejected(NonFiniteTrial::State(i)));
            }
            sum += sq;
            if sq > worst_sq {
                worst_sq = sq;
                worst = i;
            }
        }
        Ok(Attempt::Done {
            err: (sum / n as f64).sqrt(),
            worst,
        })
    }

    /// Makes the attempted step of size `h` the current one and builds its dense output.
    fn accept(&mut self, h: f64, t_new: f64) {
        let Self {
            y,
            y_new,
            k1,
            k3,
            k4,
            k5,
            k6,
            k7,
            rcont,
            ..
        } = self;
        let [r1, r2, r3, r4, r5] = rcont;
        for i in 0..self.n {
            let ydiff = y_new[i] - y[i];
            let bspl = h * k1[i] - ydiff;
            r1[i] = y[i];
            r2[i] = ydiff;
            r3[i] = bspl;
            r4[i] = ydiff - h * k7[i] - bspl;
            r5[i] =
                h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
        }
        mem::swap(&mut self.y, &mut self.y_new);
        mem::swap(&mut self.k1, &mut self.k7);
        self.t_prev = self.t;
        self.t = t_new;
        self.h_dense = h;
        self.h_last = h;
        self.stats.steps += 1;
    }
}

impl Stepper for Dopri5 {
    fn start<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t0: f64,
        y0: &[f64],
    ) -> Result<(), IntegratorError<S::Error>> {
        self.started = false;
        check_start(self.n, t0, y0)?;
        self.t = t0;
        self.t_prev = t0;
        self.y.copy_from_slice(y0);
        match evaluate(sys, &mut self.stats.evaluations, t0, &self.y, &mut self.k1) {
            Ok(()) => {}
            Err(RhsError::NonFinite(source)) => {
                return Err(IntegratorError::NonFinite {
                    t: t0,
                    h: 0.0,
                    source,
                })
            }
            Err(RhsError::Fatal(source)) => return Err(IntegratorError::Fatal { t: t0, source }),
        }
        if let Some(state) = first_non_finite(&self.k1) {
            return Err(IntegratorError::NonFiniteState { t: t0, state });
        }
        self.h = match self.limits.h_init {
            Some(h) => h,
            None => self.initial_step(sys)?,
        };
        for (i, r) in self.rcont.iter_mut().enumerate() {
            if i == 0 {
                r.copy_from_slice(y0);
            } else {
                r.fill(0.0);
            }
        }
        self.h_dense = 0.0;
        self.facold = FACOLD_MIN;
        self.after_reject = false;
        self.started = true;
        Ok(())
    }

    fn start_with_step<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t0: f64,
        y0: &[f64],
        h: f64,
    ) -> Result<(), IntegratorError<S::Error>> {
        if !(h.is_finite() && h > 0.0) {
            return Err(IntegratorError::InvalidSettings(format!(
                "first step size must be positive and finite, got {h} s"
            )));
        }
        let configured = self.limits.h_init;
        self.limits.h_init = Some(h.min(self.limits.h_max).max(self.h_floor()));
        let started = self.start(sys, t0, y0);
        self.limits.h_init = configured;
        started
    }

    fn step<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t_stop: f64,
    ) -> Result<f64, IntegratorError<S::Error>> {
        check_step(self.started, self.t, t_stop)?;
        loop {
            let attempted = self.stats.steps + self.stats.rejected + self.stats.non_finite;
            if attempted >= self.limits.max_steps {
                return Err(IntegratorError::TooManySteps {
                    t: self.t,
                    max_steps: self.limits.max_steps,
                });
            }
            let remaining = t_stop - self.t;
            let clipped = remaining <= (STRETCH * self.h).min(self.limits.h_max);
            let (h, t_new) = if clipped {
                (remaining, t_stop)
            } else {
                (self.h, self.t + self.h)
            };
            let floor = self.h_floor();
            match self.attempt(sys, h, t_new)? {
                Attempt::Done { err, worst } => {
                    let fac11 = err.powf(EXPO1);
                    if err <= 1.0 {
                        let fac = (fac11 / self.facold.powf(BETA) / SAFETY)
                            .clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
                        let mut h_new = h / fac;
                        if self.after_reject {
                            h_new = h_new.min(h);
                        }
                        if clipped {
                            h_new = h_new.max(self.h);
                        }
                        self.facold = err.max(FACOLD_MIN);
                        self.after_reject = false;
                        self.accept(h, t_new);
                        self.h = h_new.max(self.h_floor()).min(self.limits.h_max);
                        return Ok(t_new);
                    }
                    self.stats.rejected += 1;
                    if h <= floor {
                        return Err(IntegratorError::StepTooSmall {
                            t: self.t,
                            h,
                            worst_state: worst,
                        });
                    }
                    self.h = (h / (fac11 / SAFETY).min(1.0 / FAC_MIN)).max(floor);
                }
                Attempt::Rejected(failure) => {
                    self.stats.non_finite += 1;
                    if h <= floor {
                        return Err(non_finite_error(failure, self.t, h));
                    }
                    self.h = (NON_FINITE_SHRINK * h).max(floor);
                }
            }
            self.after_reject = true;
        }
    }

    fn t(&self) -> f64 {
        self.t
    }

    fn y(&self) -> &[f64] {
        &self.y
    }

    fn t_prev(&self) -> f64 {
        self.t_prev
    }

    fn dydt(&self) -> &[f64] {
        &self.k1
    }

    fn dense(&self, t: f64, out: &mut [f64]) {
        debug_assert_eq!(out.len(), self.n);
        if t == self.t {
            out.copy_from_slice(&self.y);
            return;
        }
        let [r1, r2, r3, r4, r5] = &self.rcont;
        let theta = if self.h_dense > 0.0 {
            (t - self.t_prev) / self.h_dense
        } else {
            0.0
        };
        let theta1 = 1.0 - theta;
        for (i, o) in out.iter_mut().enumerate() {
            *o = r1[i] + theta * (r2[i] + theta1 * (r3[i] + theta * (r4[i] + theta1 * r5[i])));
        }
    }

    fn stats(&self) -> Stats {
        self.stats
    }

    fn last_h(&self) -> f64 {
        self.h_last
    }
}

/// Evaluates one stage at (t, y) into `k`, screening y first; `trial`: a point no step ends
/// at ([`OdeSystem::rhs_trial`]). `Ok(Some(_))`: the trial point is non-finite and the step
/// must be rejected.
fn stage<S: OdeSystem>(
    sys: &mut S,
    evaluations: &mut u64,
    t: f64,
    y: &[f64],
    k: &mut [f64],
    trial: bool,
) -> Result<Option<NonFiniteTrial<S::Error>>, IntegratorError<S::Error>> {
    if let Some(state) = first_non_finite(y) {
        return Ok(Some(NonFiniteTrial::State(state)));
    }
    match evaluate_at(sys, evaluations, t, y, k, trial) {
        Ok(()) => Ok(None),
        Err(RhsError::NonFinite(e)) => Ok(Some(NonFiniteTrial::Rhs(e))),
        Err(RhsError::Fatal(source)) => Err(IntegratorError::Fatal { t, source }),
    }
}

fn non_finite_error<E>(failure: NonFiniteTrial<E>, t: f64, h: f64) -> IntegratorError<E> {
    match failure {
        NonFiniteTrial::Rhs(source) => IntegratorError::NonFinite { t, h, source },
        NonFiniteTrial::State(state) => IntegratorError::NonFiniteState { t, state },
    }
}

fn validate(n: usize, tol: &Tolerances, limits: &StepLimits) -> Result<(), String> {
    if n == 0 {
        return Err("the system must have at least one state".to_owned());
    }
    if !(tol.rtol.is_finite() && tol.rtol > 0.0) {
        return Err(format!("rtol must be finite and > 0, got {}", tol.rtol));
    }
    if tol.atol.len() != n {
        return Err(format!(
            "atol has {} entries, the system has {n} states",
            tol.atol.len()
        ));
    }
    if let Some((i, a)) = tol
        .atol
        .iter()
        .enumerate()
        .find(|(_, a)| !(a.is_finite() && **a > 0.0))
    {
        return Err(format!("atol[{i}] must be finite and > 0, got {a}"));
    }
    let StepLimits {
        h_init,
        h_min,
        h_max,
        max_steps,
    } = *limits;
    if !(h_min.is_finite() && h_min > 0.0) {
        return Err(format!("h_min must be finite and > 0, got {h_min} s"));
    }
    if h_max.is_nan() || h_max < h_min {
        return Err(format!("h_max = {h_max} s must be >= h_min = {h_min} s"));
    }
    if let Some(h) = h_init {
        if !(h.is_finite() && h >= h_min && h <= h_max) {
            return Err(format!(
                "h_init = {h} s must be finite and within [h_min, h_max] = [{h_min}, {h_max}] s"
            ));
        }
    }
    if max_steps == 0 {
        return Err("max_steps must be > 0".to_owned());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::test_support::{
        allocations, decay, limits, oscillator, run, system, tolerances, ModelError,
    };

    fn dopri(n: usize, rtol: f64, atol: f64) -> Dopri5 {
        Dopri5::new(n, tolerances(n, rtol, atol), limits(1e-12, f64::INFINITY)).unwrap()
    }

    /// Van der Pol oscillator, mu = 5: smooth but with sharp turns, so the error
    /// test rejects some steps.
    fn van_der_pol() -> impl OdeSystem<Error = ModelError> {
        system(|_, y, d| {
            d[0] = y[1];
            d[1] = 5.0 * (1.0 - y[0] * y[0]) * y[1] - y[0];
            Ok(())
        })
    }

    fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    /// Largest relative error against `exact` over all step points up to `t_end`.
    fn max_rel_error_decay_like(
        sys: &mut impl OdeSystem<Error = ModelError>,
        rtol: f64,
        t_end: f64,
        exact: impl Fn(f64) -> f64,
    ) -> f64 {
        let mut d = dopri(1, rtol, 1e-300_f64.max(rtol * 1e-6));
        d.start(sys, 0.0, &[1.0]).unwrap();
        let mut worst: f64 = 0.0;
        run(&mut d, sys, t_end, |d| {
            worst = worst.max((d.y()[0] / exact(d.t()) - 1.0).abs());
        })
        .unwrap();
        assert_eq!(d.t(), t_end);
        worst
    }

    /// A stepper reset after a run (with rejected steps, a grown step size and statistics)
    /// flies the next run bit for bit as a new one, under the new limits.
    #[test]
    fn a_reset_stepper_runs_as_a_new_one() {
        let flown = |d: &mut Dopri5| {
            let mut sys = van_der_pol();
            d.start(&mut sys, 1.0, &[2.0, 0.0]).unwrap();
            let mut points = Vec::new();
            run(d, &mut sys, 9.0, |d| {
                points.push((d.t().to_bits(), d.y()[0].to_bits(), d.y()[1].to_bits()));
            })
            .unwrap();
            (points, d.stats())
        };
        let mut used = dopri(2, 1e-6, 1e-9);
        let (_, first) = flown(&mut used);
        assert!(first.rejected > 0, "the first run should reject steps");
        used.reset(limits(1e-12, 0.2)).unwrap();
        let mut fresh = Dopri5::new(2, tolerances(2, 1e-6, 1e-9), limits(1e-12, 0.2)).unwrap();
        let (again, stats) = flown(&mut used);
        let (want, want_stats) = flown(&mut fresh);
        assert_eq!(again, want);
        assert_eq!(stats, want_stats);
        assert!(
            used.reset(limits(1.0, 0.5)).is_err(),
            "h_max < h_min accepted"
        );
    }

    #[test]
    fn exponential_decay_matches_exp() {
        // Over 10 time constants with atol far below rtol |y| (pure relative
        // control) the global relative error stays within a small multiple of
        // rtol (measured 1.7e-8 = 1.7 rtol at rtol 1e-8). Bound 10 rtol: room for
        // platform rounding, tight enough to catch a wrong coefficient.
        let rtol = 1e-8;
        let err = max_rel_error_decay_like(&mut decay(), rtol, 10.0, |t| (-t).exp());
        eprintln!("decay: max rel error {err:e}");
        assert!(err < 10.0 * rtol, "{err:e}");
    }

    #[test]
    fn exponential_growth_matches_exp() {
        // Same for growth to e^10 (measured 1.4e-8 = 1.4 rtol). Bound 10 rtol.
        let rtol = 1e-8;
        let mut sys = system(|_, y, d| {
            d[0] = y[0];
            Ok(())
        });
        let err = max_rel_error_decay_like(&mut sys, rtol, 10.0, f64::exp);
        eprintln!("growth: max rel error {err:e}");
        assert!(err < 10.0 * rtol, "{err:e}");
    }

    #[test]
    fn harmonic_oscillator_over_many_periods() {
        // 100 periods at rtol 1e-11 (33k steps): the phase error grows linearly
        // with t; measured max error 5.6e-10 over the whole run. Bound 5e-9 (9x
        // margin), 3 orders below what a first-order slip in the tableau gives.
        let mut sys = oscillator();
        let mut d = dopri(2, 1e-11, 1e-13);
        d.start(&mut sys, 0.0, &[1.0, 0.0]).unwrap();
        let t_end = 200.0 * std::f64::consts::PI;
        let mut worst: f64 = 0.0;
        run(&mut d, &mut sys, t_end, |d| {
            let t = d.t();
            worst = worst.max(max_abs_diff(d.y(), &[t.cos(), -t.sin()]));
        })
        .unwrap();
        eprintln!("oscillator: max error {worst:e}, {:?}", d.stats());
        assert!(worst < 5e-9, "{worst:e}");
        assert!(max_abs_diff(d.y(), &[1.0, 0.0]) < 5e-9);
    }

    #[test]
    fn per_state_atol_is_honoured() {
        // State 0: y' = -y (order 1). State 1: z = 1e-9 sin(20 t), tiny and fast.
        // rtol * |z| <= 1e-15, so atol_z alone sets z's tolerance. With atol_z =
        // 1e-8 z does not influence the step size and is resolved badly (~7e-11);
        // with atol_z in 1e-12..1e-14 the steps follow z and its global error
        // stays within a few atol_z (local errors <= 0.9 atol_z summed over the
        // steps, partly cancelling; measured <= 2.1 atol_z). Bound 5 atol_z.
        let mut sys = system(|t, y, d| {
            d[0] = -y[0];
            d[1] = 2e-8 * (20.0 * t).cos();
            Ok(())
        });
        let mut z_error = |atol_z: f64| {
            let tol = Tolerances {
                rtol: 1e-6,
                atol: vec![1e-8, atol_z],
            };
            let mut d = Dopri5::new(2, tol, limits(1e-12, 10.0)).unwrap();
            d.start(&mut sys, 0.0, &[1.0, 0.0]).unwrap();
            let mut worst: f64 = 0.0;
            run(&mut d, &mut sys, 5.0, |d| {
                worst = worst.max((d.y()[1] - 1e-9 * (20.0 * d.t()).sin()).abs());
            })
            .unwrap();
            (worst, d.stats().steps)
        };
        let (loose, loose_steps) = z_error(1e-8);
        let mut previous_steps = loose_steps;
        let mut tightest = f64::INFINITY;
        for atol_z in [1e-12, 1e-13, 1e-14] {
            let (err, steps) = z_error(atol_z);
            eprintln!("atol_z {atol_z:e}: z error {err:e} in {steps} steps (loose: {loose:e})");
            assert!(err < 5.0 * atol_z, "{err:e}");
            assert!(steps > previous_steps);
            previous_steps = steps;
            tightest = err;
        }
        assert!(loose > 1e3 * tightest, "{loose:e} vs {tightest:e}");
    }

    #[test]
    fn dense_output_error_is_of_step_error_order() {
        // Oscillator at rtol 1e-6 (large steps), |y| <= 1, so the local tolerance
        // is ~1e-6. Within each step, compare the dense output with the exact flow
        // from the step's start (y_prev): the continuous extension is 4th order,
        // so its local error is of the size of the controlled 4th-order error
        // estimate, <= tolerance (measured 1.3e-7 ~ 0.13 tol, about 5x the local
        // error of the 5th-order step 2.6e-8; a cubic Hermite interpolant would
        // be ~1e-5 here). Bound: 1e-6. Between steps the global dense error must
        // not exceed the global error at the step points by more than 10%
        // (measured 1.0045x).
        let mut sys = oscillator();
        let mut d = dopri(2, 1e-6, 1e-9);
        d.start(&mut sys, 0.0, &[1.0, 0.0]).unwrap();
        let mut y_prev = [1.0, 0.0];
        let mut out = [0.0; 2];
        let (mut local_step, mut local_dense, mut dense_end) = (0.0_f64, 0.0_f64, 0.0_f64);
        let (mut global_step, mut global_dense) = (0.0_f64, 0.0_f64);
        let flow = |y: [f64; 2], dt: f64| {
            [
                y[0] * dt.cos() + y[1] * dt.sin(),
                -y[0] * dt.sin() + y[1] * dt.cos(),
            ]
        };
        run(&mut d, &mut sys, 20.0, |d| {
            let (t0, t1) = (d.t_prev(), d.t());
            d.dense(t0, &mut out);
            assert_eq!(out, y_prev);
            local_step = local_step.max(max_abs_diff(d.y(), &flow(y_prev, t1 - t0)));
            global_step = global_step.max(max_abs_diff(d.y(), &[t1.cos(), -t1.sin()]));
            for j in 1..10 {
                let t = t0 + (t1 - t0) * j as f64 / 10.0;
                d.dense(t, &mut out);
                local_dense = local_dense.max(max_abs_diff(&out, &flow(y_prev, t - t0)));
                global_dense = global_dense.max(max_abs_diff(&out, &[t.cos(), -t.sin()]));
            }
            d.dense(t1, &mut out);
            dense_end = dense_end.max(max_abs_diff(&out, d.y()));
            y_prev.copy_from_slice(d.y());
        })
        .unwrap();
        eprintln!(
            "dense: local step {local_step:e} dense {local_dense:e}; \
             global step {global_step:e} dense {global_dense:e}; at t: {dense_end:e}"
        );
        assert_eq!(dense_end, 0.0);
        assert!(local_dense < 1e-6, "{local_dense:e} (step: {local_step:e})");
        assert!(
            global_dense < 1.1 * global_step,
            "{global_dense:e} vs {global_step:e}"
        );
    }

    #[test]
    fn fsal_costs_six_evaluations_per_attempt() {
        // start: f(t0, y0) + hinit's Euler trial = 2; each attempt: stages 2..7 = 6.
        let mut sys = van_der_pol();
        let mut d = dopri(2, 1e-6, 1e-6);
        d.start(&mut sys, 0.0, &[2.0, 0.0]).unwrap();
        assert_eq!(d.stats().evaluations, 2);
        run(&mut d, &mut sys, 20.0, |_| {}).unwrap();
        let s = d.stats();
        eprintln!("van der Pol: {s:?}");
        assert!(
            s.rejected > 0,
            "the problem must exercise rejections: {s:?}"
        );
        assert_eq!(s.non_finite, 0);
        assert_eq!(s.evaluations, 6 * (s.steps + s.rejected) + 2);

        // With h_init given, start costs one evaluation.
        let mut d = Dopri5::new(
            2,
            tolerances(2, 1e-6, 1e-6),
            StepLimits {
                h_init: Some(1e-3),
                ..limits(1e-12, f64::INFINITY)
            },
        )
        .unwrap();
        d.start(&mut sys, 0.0, &[2.0, 0.0]).unwrap();
        run(&mut d, &mut sys, 20.0, |_| {}).unwrap();
        let s = d.stats();
        assert_eq!(s.evaluations, 6 * (s.steps + s.rejected) + 1);
    }

    #[test]
    fn global_error_scales_with_rtol() {
        // y' = y cos t, y = exp(sin t), over [0, 20]. DOPRI5 with local
        // extrapolation has global error ~ proportional to tol (local error
        // O(h^6) per step, h ~ tol^(1/5), so error per unit time ~ tol), so 1e-6 vs
        // 1e-9 should differ by ~1e3; measured ratio 1.9e3; accept 1e2..1e4.
        let mut sys = system(|t, y, d| {
            d[0] = y[0] * t.cos();
            Ok(())
        });
        let mut err = |rtol: f64| {
            let mut d = dopri(1, rtol, rtol);
            d.start(&mut sys, 0.0, &[1.0]).unwrap();
            let mut worst: f64 = 0.0;
            run(&mut d, &mut sys, 20.0, |d| {
                worst = worst.max((d.y()[0] - d.t().sin().exp()).abs());
            })
            .unwrap();
            worst
        };
        let (coarse, fine) = (err(1e-6), err(1e-9));
        eprintln!(
            "rtol 1e-6: {coarse:e}, 1e-9: {fine:e}, ratio {}",
            coarse / fine
        );
        assert!(
            (1e2..1e4).contains(&(coarse / fine)),
            "{coarse:e} / {fine:e}"
        );
    }

    #[test]
    fn steps_land_exactly_on_t_stop() {
        let mut sys = oscillator();
        let mut d = dopri(2, 1e-8, 1e-10);
        d.start(&mut sys, 0.0, &[1.0, 0.0]).unwrap();
        // A t_stop far below the natural step is landed on in one clipped step,
        // and the sliver does not shrink the next proposal.
        let h_before = d.next_h();
        assert_eq!(d.step(&mut sys, 1e-9).unwrap(), 1e-9);
        assert_eq!(d.t(), 1e-9);
        assert!(d.next_h() >= h_before, "{} < {h_before}", d.next_h());
        let mut steps_to_stops = 0;
        for k in 1..=30 {
            let t_stop = 0.1 * k as f64;
            while d.t() < t_stop {
                let t = d.step(&mut sys, t_stop).unwrap();
                assert!(t <= t_stop);
                steps_to_stops += 1;
            }
            assert_eq!(d.t(), t_stop);
            assert!(max_abs_diff(d.y(), &[t_stop.cos(), -t_stop.sin()]) < 1e-8);
        }
        let mut free = dopri(2, 1e-8, 1e-10);
        free.start(&mut sys, 0.0, &[1.0, 0.0]).unwrap();
        run(&mut free, &mut sys, 3.0, |_| {}).unwrap();
        let free_steps = free.stats().steps;
        eprintln!("{steps_to_stops} steps for 30 stops, {free_steps} without");
        assert!(
            steps_to_stops <= free_steps + 30,
            "{steps_to_stops} vs {free_steps}"
        );
    }

    #[test]
    fn domain_boundary_shrinks_h_down_to_h_min() {
        // y' = 1 from y = 0, and the model rejects y > 1: the stepper must creep up
        // to t = 1 and give up with a step of h_min from within h_min of it.
        let mut sys = system(|_, y, d| {
            if y[0] > 1.0 {
                return Err(RhsError::NonFinite(ModelError("above bound")));
            }
            d[0] = 1.0;
            Ok(())
        });
        let h_min = 1e-6;
        let mut d = Dopri5::new(1, tolerances(1, 1e-6, 1e-9), limits(h_min, 0.5)).unwrap();
        d.start(&mut sys, 0.0, &[0.0]).unwrap();
        let e = run(&mut d, &mut sys, 2.0, |d| assert!(d.y()[0] <= 1.0)).unwrap_err();
        eprintln!("{e:?} {:?}", d.stats());
        match e {
            IntegratorError::NonFinite { t, h, source } => {
                assert!(t > 1.0 - h_min && t <= 1.0, "t = {t}");
                assert_eq!(h, h_min);
                assert_eq!(source, ModelError("above bound"));
                assert_eq!(t, d.t());
            }
            other => panic!("{other:?}"),
        }
        assert!(d.stats().non_finite > 0);
        assert_eq!(d.stats().rejected, 0);
    }

    #[test]
    fn nan_in_a_stage_rejects_and_reports_the_state() {
        // The model returns Ok with a NaN derivative past t = 1: treated like a
        // non-finite trial point, ending in NonFiniteState at h_min.
        let mut sys = system(|t, _, d| {
            d[0] = 1.0;
            d[1] = if t > 1.0 { f64::NAN } else { 0.0 };
            Ok(())
        });
        let h_min = 1e-7;
        let mut d = Dopri5::new(2, tolerances(2, 1e-6, 1e-9), limits(h_min, 0.5)).unwrap();
        d.start(&mut sys, 0.0, &[0.0, 0.0]).unwrap();
        match run(&mut d, &mut sys, 2.0, |_| {}).unwrap_err() {
            IntegratorError::NonFiniteState { t, state } => {
                assert!(t > 1.0 - h_min && t <= 1.0, "t = {t}");
                assert_eq!(state, 1);
            }
            other => panic!("{other:?}"),
        }
        assert!(d.y().iter().all(|v| v.is_finite()));
    }

    #[test]
    fn discontinuity_with_large_h_min_is_step_too_small() {
        // State 1 has a unit jump in its derivative at t = 1. A step straddling
        // it has an error estimate ~0.017 h, far above atol, even at h_min = 1e-3,
        // so the stepper must fail there, naming state 1, not accept silently.
        let mut sys = system(|t, y, d| {
            d[0] = -y[0];
            d[1] = if t >= 1.0 { 1.0 } else { 0.0 };
            Ok(())
        });
        let h_min = 1e-3;
        let mut d = Dopri5::new(2, tolerances(2, 1e-8, 1e-10), limits(h_min, 0.25)).unwrap();
        d.start(&mut sys, 0.0, &[1.0, 0.0]).unwrap();
        match run(&mut d, &mut sys, 2.0, |_| {}).unwrap_err() {
            IntegratorError::StepTooSmall { t, h, worst_state } => {
                assert!((1.0 - h_min..1.0).contains(&t), "t = {t}");
                assert_eq!(h, h_min);
                assert_eq!(worst_state, 1);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn stiff_problem_with_large_h_min_is_step_too_small() {
        // lambda = -1e6: explicit stability needs h < ~3.3e-6, far below h_min.
        let mut sys = system(|t, y, d| {
            d[0] = -1e6 * (y[0] - t.cos());
            Ok(())
        });
        let mut d = Dopri5::new(1, tolerances(1, 1e-6, 1e-9), limits(1e-4, 1.0)).unwrap();
        d.start(&mut sys, 0.0, &[0.0]).unwrap();
        let e = run(&mut d, &mut sys, 1.0, |_| {}).unwrap_err();
        assert!(
            matches!(e, IntegratorError::StepTooSmall { h, worst_state: 0, .. } if h == 1e-4),
            "{e:?}"
        );
    }

    #[test]
    fn steps_respect_h_max() {
        // y' = 1 has zero error estimate, so h would grow 10x per step unclamped.
        let mut sys = system(|_, _, d| {
            d[0] = 1.0;
            Ok(())
        });
        let mut d = Dopri5::new(1, tolerances(1, 1e-6, 1e-9), limits(1e-9, 0.3)).unwrap();
        d.start(&mut sys, 0.0, &[0.0]).unwrap();
        let mut longest: f64 = 0.0;
        run(&mut d, &mut sys, 10.0, |d| {
            longest = longest.max(d.t() - d.t_prev())
        })
        .unwrap();
        assert!(longest <= 0.3 * (1.0 + 1e-12), "{longest}");
        assert!(d.stats().steps >= 34);
        assert!((d.y()[0] - 10.0).abs() < 1e-12);
    }

    #[test]
    fn max_steps_stops_the_run() {
        let mut sys = oscillator();
        let mut d = Dopri5::new(
            2,
            tolerances(2, 1e-10, 1e-12),
            StepLimits {
                max_steps: 10,
                ..limits(1e-12, 1.0)
            },
        )
        .unwrap();
        d.start(&mut sys, 0.0, &[1.0, 0.0]).unwrap();
        let e = run(&mut d, &mut sys, 100.0, |_| {}).unwrap_err();
        assert!(matches!(e, IntegratorError::TooManySteps { t, max_steps: 10 } if t == d.t()));
        let s = d.stats();
        assert_eq!(s.steps + s.rejected + s.non_finite, 10);
    }

    #[test]
    fn fatal_error_stops_at_once() {
        let evaluations_after_fatal = std::cell::Cell::new(0);
        let mut sys = system(|t, _, d| {
            if t > 0.5 {
                evaluations_after_fatal.set(evaluations_after_fatal.get() + 1);
                return Err(RhsError::Fatal(ModelError("broken")));
            }
            d[0] = 1.0;
            Ok(())
        });
        let mut d = Dopri5::new(1, tolerances(1, 1e-6, 1e-9), limits(1e-9, 0.1)).unwrap();
        d.start(&mut sys, 0.0, &[0.0]).unwrap();
        let e = run(&mut d, &mut sys, 1.0, |_| {}).unwrap_err();
        let t_now = d.t();
        match e {
            IntegratorError::Fatal { t, source } => {
                assert!(t > 0.5 && t <= t_now + 0.1, "{t}");
                assert_eq!(source, ModelError("broken"));
            }
            other => panic!("{other:?}"),
        }
        assert!(t_now <= 0.5);
        assert_eq!(evaluations_after_fatal.get(), 1);
    }

    #[test]
    fn bad_initial_points_are_reported() {
        let mut d = dopri(1, 1e-6, 1e-9);
        let e = d.start(&mut decay(), 0.0, &[f64::NAN]).unwrap_err();
        assert!(matches!(
            e,
            IntegratorError::NonFiniteState { t: 0.0, state: 0 }
        ));
        let mut outside = system(|_, _, _| Err(RhsError::NonFinite(ModelError("outside"))));
        let e = d.start(&mut outside, 2.0, &[1.0]).unwrap_err();
        assert!(matches!(
            e,
            IntegratorError::NonFinite { t: 2.0, h: 0.0, .. }
        ));
        let e = d.start(&mut decay(), 0.0, &[1.0, 2.0]).unwrap_err();
        assert!(matches!(e, IntegratorError::InvalidSettings(_)));
        let e = d.step(&mut decay(), 1.0).unwrap_err();
        assert!(
            matches!(e, IntegratorError::InvalidSettings(_)),
            "no step after a failed start"
        );
    }

    #[test]
    fn step_arguments_are_checked() {
        let mut sys = decay();
        let mut d = dopri(1, 1e-6, 1e-9);
        assert!(matches!(
            d.step(&mut sys, 1.0),
            Err(IntegratorError::InvalidSettings(_))
        ));
        d.start(&mut sys, 1.0, &[1.0]).unwrap();
        for t_stop in [1.0, 0.5, f64::NAN] {
            assert!(matches!(
                d.step(&mut sys, t_stop),
                Err(IntegratorError::InvalidSettings(_))
            ));
        }
        assert_eq!(d.stats().steps, 0);
    }

    #[test]
    fn invalid_settings_are_rejected() {
        let ok_tol = || tolerances(2, 1e-6, 1e-9);
        let ok_limits = || limits(1e-9, 1.0);
        let bad_tols = [
            Tolerances {
                rtol: 0.0,
                atol: vec![1e-9; 2],
            },
            Tolerances {
                rtol: f64::NAN,
                atol: vec![1e-9; 2],
            },
            Tolerances {
                rtol: f64::INFINITY,
                atol: vec![1e-9; 2],
            },
            Tolerances {
                rtol: 1e-6,
                atol: vec![1e-9; 3],
            },
            Tolerances {
                rtol: 1e-6,
                atol: vec![1e-9, 0.0],
            },
            Tolerances {
                rtol: 1e-6,
                atol: vec![1e-9, -1.0],
            },
            Tolerances {
                rtol: 1e-6,
                atol: vec![f64::NAN, 1e-9],
            },
        ];
        for tol in bad_tols {
            assert!(Dopri5::new(2, tol.clone(), ok_limits()).is_err(), "{tol:?}");
        }
        let bad_limits = [
            limits(0.0, 1.0),
            limits(-1.0, 1.0),
            limits(f64::INFINITY, f64::INFINITY),
            limits(1.0, 0.5),
            limits(1e-9, f64::NAN),
            StepLimits {
                h_init: Some(2.0),
                ..ok_limits()
            },
            StepLimits {
                h_init: Some(1e-10),
                ..ok_limits()
            },
            StepLimits {
                h_init: Some(f64::NAN),
                ..ok_limits()
            },
            StepLimits {
                max_steps: 0,
                ..ok_limits()
            },
        ];
        for l in bad_limits {
            assert!(Dopri5::new(2, ok_tol(), l.clone()).is_err(), "{l:?}");
        }
        assert!(Dopri5::new(0, tolerances(0, 1e-6, 1e-9), ok_limits()).is_err());
        assert!(Dopri5::new(2, ok_tol(), limits(1e-9, f64::INFINITY)).is_ok());
        let mut d = Dopri5::new(2, ok_tol(), ok_limits()).unwrap();
        assert!(d.set_h_init(Some(5.0)).is_err());
        assert!(d.set_h_init(Some(0.5)).is_ok());
    }

    #[test]
    fn restart_continues_with_cumulative_stats() {
        let mut sys = oscillator();
        let mut d = dopri(2, 1e-10, 1e-12);
        d.start(&mut sys, 0.0, &[1.0, 0.0]).unwrap();
        run(&mut d, &mut sys, 1.0, |_| {}).unwrap();
        let before = d.stats();
        let y1 = d.y().to_vec();
        d.set_h_init(Some(d.last_h())).unwrap();
        d.start(&mut sys, 1.0, &y1).unwrap();
        assert_eq!(d.stats().evaluations, before.evaluations + 1);
        assert_eq!((d.t(), d.t_prev()), (1.0, 1.0));
        assert_eq!(d.next_h(), d.last_h());
        let mut out = [0.0; 2];
        d.dense(1.0, &mut out);
        assert_eq!(out.as_slice(), y1.as_slice());
        assert_eq!(d.dydt(), &[y1[1], -y1[0]]);
        run(&mut d, &mut sys, 2.0, |_| {}).unwrap();
        assert!(max_abs_diff(d.y(), &[2.0_f64.cos(), -2.0_f64.sin()]) < 1e-9);
        assert!(d.stats().steps > before.steps);
    }

    #[test]
    fn step_and_dense_do_not_allocate() {
        // Van der Pol exercises accepted and error-rejected steps; the bounded
        // system exercises NonFinite rejections.
        let mut vdp = van_der_pol();
        let mut d = dopri(2, 1e-6, 1e-6);
        d.start(&mut vdp, 0.0, &[2.0, 0.0]).unwrap();
        let mut out = [0.0; 2];
        let before = allocations();
        while d.t() < 20.0 {
            d.step(&mut vdp, 20.0).unwrap();
            d.dense(0.5 * (d.t_prev() + d.t()), &mut out);
        }
        assert_eq!(allocations(), before);
        assert!(d.stats().rejected > 0);

        let mut bounded = system(|_, y, d| {
            if y[0] > 1.0 {
                return Err(RhsError::NonFinite(ModelError("above bound")));
            }
            d[0] = 1.0;
            Ok(())
        });
        let mut d = Dopri5::new(1, tolerances(1, 1e-6, 1e-9), limits(1e-6, 0.5)).unwrap();
        d.start(&mut bounded, 0.0, &[0.0]).unwrap();
        let before = allocations();
        while d.t() < 0.999 {
            d.step(&mut bounded, 2.0).unwrap();
        }
        assert_eq!(allocations(), before);
        assert!(d.stats().non_finite > 0);
    }
}
