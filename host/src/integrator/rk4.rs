//! Classic fixed-step 4th-order Runge–Kutta stepper.
//!
//! Each step evaluates f at the new point as well (4 evaluations per step: k2, k3,
//! k4 and the end point), so `dydt()` is always available and the dense output is
//! the cubic Hermite interpolant of (t_prev, y_prev, f_prev) and (t, y, f), which is
//! O(h^4) accurate like the step. k2, k3 and k4 are trial points
//! ([`OdeSystem::rhs_trial`]: no step ends there), the end point a complete evaluation.
//! Any failed evaluation ends the integration: a fixed-step method has nothing to retry
//! with.
//!
//! The step grid is `t_base + k h`, with `t_base` the start time or the last time a
//! step was clipped to `t_stop`, so that times do not drift by repeated addition.
//! A step that ends within 1e-6 h of `t_stop` lands on it.

use std::mem;

use super::support::{check_start, check_step, evaluate, evaluate_at, first_non_finite};
use super::{IntegratorError, OdeSystem, RhsError, Stats, Stepper};

/// Relative distance to `t_stop` (in steps) within which a step lands on it.
const LAND_FRACTION: f64 = 1e-6;

/// Fixed-step classic RK4 stepper with cubic Hermite dense output.
#[derive(Debug, Clone)]
pub struct Rk4 {
    n: usize,
    /// Nominal step size (s).
    h: f64,
    started: bool,
    t: f64,
    t_prev: f64,
    /// Origin of the current step grid (s).
    t_base: f64,
    /// Steps taken since `t_base`.
    steps_since_base: u64,
    /// Length of the step the dense output covers (s); 0 right after `start`.
    h_dense: f64,
    /// Last step size (s), kept across restarts.
    h_last: f64,
    y: Vec<f64>,
    y_prev: Vec<f64>,
    y_stage: Vec<f64>,
    y_new: Vec<f64>,
    f: Vec<f64>,
    f_prev: Vec<f64>,
    f_new: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    stats: Stats,
}

impl Rk4 {
    /// A stepper for `n` states with step size `h` (s). Fails when `n` is 0 or `h`
    /// is not finite and > 0.
    pub fn new(n: usize, h: f64) -> Result<Self, String> {
        if n == 0 {
            return Err("the system must have at least one state".to_owned());
        }
        if !(h.is_finite() && h > 0.0) {
            return Err(format!("step size must be finite and > 0, got {h} s"));
        }
        let v = || vec![0.0; n];
        Ok(Self {
            n,
            h,
            started: false,
            t: 0.0,
            t_prev: 0.0,
            t_base: 0.0,
            steps_since_base: 0,
            h_dense: 0.0,
            h_last: 0.0,
            y: v(),
            y_prev: v(),
            y_stage: v(),
            y_new: v(),
            f: v(),
            f_prev: v(),
            f_new: v(),
            k2: v(),
            k3: v(),
            k4: v(),
            stats: Stats::default(),
        })
    }

    /// Stages of a step of size `h` from (t, y) into `y_new`, `f_new`.
    fn attempt<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        h: f64,
        t_new: f64,
    ) -> Result<(), IntegratorError<S::Error>> {
        let Self {
            n,
            t,
            y,
            y_stage,
            y_new,
            f,
            f_new,
            k2,
            k3,
            k4,
            stats,
            ..
        } = self;
        let (n, t) = (*n, *t);
        let evals = &mut stats.evaluations;
        for i in 0..n {
            y_stage[i] = y[i] + 0.5 * h * f[i];
        }
        stage(sys, evals, t, h, t + 0.5 * h, y_stage, k2, true)?;
        for i in 0..n {
            y_stage[i] = y[i] + 0.5 * h * k2[i];
        }
        stage(sys, evals, t, h, t + 0.5 * h, y_stage, k3, true)?;
        for i in 0..n {
            y_stage[i] = y[i] + h * k3[i];
        }
        stage(sys, evals, t, h, t_new, y_stage, k4, true)?;
        for i in 0..n {
            y_new[i] = y[i] + h / 6.0 * (f[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
        stage(sys, evals, t, h, t_new, y_new, f_new, false)?;
        match first_non_finite(f_new) {
            Some(state) => Err(IntegratorError::NonFiniteState { t, state }),
            None => Ok(()),
        }
    }
}

impl Stepper for Rk4 {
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
        self.t_base = t0;
        self.steps_since_base = 0;
        self.h_dense = 0.0;
        self.y.copy_from_slice(y0);
        self.y_prev.copy_from_slice(y0);
        match evaluate(sys, &mut self.stats.evaluations, t0, &self.y, &mut self.f) {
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
        if let Some(state) = first_non_finite(&self.f) {
            return Err(IntegratorError::NonFiniteState { t: t0, state });
        }
        self.f_prev.copy_from_slice(&self.f);
        self.started = true;
        Ok(())
    }

    fn step<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t_stop: f64,
    ) -> Result<f64, IntegratorError<S::Error>> {
        check_step(self.started, self.t, t_stop)?;
        let t_grid = self.t_base + (self.steps_since_base + 1) as f64 * self.h;
        let clipped = t_grid + LAND_FRACTION * self.h >= t_stop;
        let t_new = if clipped { t_stop } else { t_grid };
        let h = t_new - self.t;
        self.attempt(sys, h, t_new)?;
        mem::swap(&mut self.y_prev, &mut self.y);
        mem::swap(&mut self.y, &mut self.y_new);
        mem::swap(&mut self.f_prev, &mut self.f);
        mem::swap(&mut self.f, &mut self.f_new);
        self.t_prev = self.t;
        self.t = t_new;
        if clipped {
            self.t_base = t_new;
            self.steps_since_base = 0;
        } else {
            self.steps_since_base += 1;
        }
        self.h_dense = h;
        self.h_last = h;
        self.stats.steps += 1;
        Ok(t_new)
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
        &self.f
    }

    fn dense(&self, t: f64, out: &mut [f64]) {
        debug_assert_eq!(out.len(), self.n);
        let h = self.h_dense;
        if h <= 0.0 {
            out.copy_from_slice(&self.y);
            return;
        }
        let s = (t - self.t_prev) / h;
        let s1 = s - 1.0;
        let h00 = (1.0 + 2.0 * s) * s1 * s1;
        let h10 = s * s1 * s1 * h;
        let h01 = s * s * (3.0 - 2.0 * s);
        let h11 = s * s * s1 * h;
        for (i, o) in out.iter_mut().enumerate() {
            *o = h00 * self.y_prev[i] + h10 * self.f_prev[i] + h01 * self.y[i] + h11 * self.f[i];
        }
    }

    fn stats(&self) -> Stats {
        self.stats
    }

    fn last_h(&self) -> f64 {
        self.h_last
    }
}

/// Evaluates one stage at (t_stage, y) into `k`, as a trial point ([`OdeSystem::rhs_trial`])
/// if `trial` (k2, k3 and k4: no step ends there); a non-finite y or any model error ends
/// the step from `t` of size `h`.
#[allow(clippy::too_many_arguments)]
fn stage<S: OdeSystem>(
    sys: &mut S,
    evaluations: &mut u64,
    t: f64,
    h: f64,
    t_stage: f64,
    y: &[f64],
    k: &mut [f64],
    trial: bool,
) -> Result<(), IntegratorError<S::Error>> {
    if let Some(state) = first_non_finite(y) {
        return Err(IntegratorError::NonFiniteState { t, state });
    }
    match evaluate_at(sys, evaluations, t_stage, y, k, trial) {
        Ok(()) => Ok(()),
        Err(RhsError::NonFinite(source)) => Err(IntegratorError::NonFinite { t, h, source }),
        Err(RhsError::Fatal(source)) => Err(IntegratorError::Fatal { t: t_stage, source }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::test_support::{allocations, oscillator, run, system, ModelError};

    fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    /// Max error of the step points and of the dense output at step midpoints
    /// for the oscillator over [0, 10] with step `h`.
    fn oscillator_errors(h: f64) -> (f64, f64) {
        let mut sys = oscillator();
        let mut r = Rk4::new(2, h).unwrap();
        r.start(&mut sys, 0.0, &[1.0, 0.0]).unwrap();
        let exact = |t: f64| [t.cos(), -t.sin()];
        let (mut step_err, mut dense_err) = (0.0_f64, 0.0_f64);
        let mut out = [0.0; 2];
        run(&mut r, &mut sys, 10.0, |r| {
            step_err = step_err.max(max_abs_diff(r.y(), &exact(r.t())));
            let t_mid = 0.5 * (r.t_prev() + r.t());
            r.dense(t_mid, &mut out);
            dense_err = dense_err.max(max_abs_diff(&out, &exact(t_mid)));
            r.dense(r.t(), &mut out);
            assert_eq!(out.as_slice(), r.y());
        })
        .unwrap();
        assert_eq!(r.t(), 10.0);
        (step_err, dense_err)
    }

    #[test]
    fn fourth_order_convergence() {
        // Global error ~ C h^4: halving h divides it by 16. At h = 0.1 the
        // oscillator is well inside the asymptotic range (measured ratios 16.0,
        // 16.0); 13..19 excludes 3rd (8x) and 5th (32x) order.
        let (e1, _) = oscillator_errors(0.1);
        let (e2, _) = oscillator_errors(0.05);
        let (e3, _) = oscillator_errors(0.025);
        eprintln!(
            "rk4 errors {e1:e} {e2:e} {e3:e}: ratios {} {}",
            e1 / e2,
            e2 / e3
        );
        assert!((13.0..19.0).contains(&(e1 / e2)), "{}", e1 / e2);
        assert!((13.0..19.0).contains(&(e2 / e3)), "{}", e2 / e3);
    }

    #[test]
    fn hermite_dense_output_is_fourth_order() {
        // The cubic Hermite interpolant between exact-to-O(h^4) end values and
        // slopes has O(h^4) error: halving h divides the midpoint error by ~16
        // (measured 15.9, 16.0), and it stays of the order of the step error
        // (measured ratio dense/step 1.0; bound 2).
        let (s1, d1) = oscillator_errors(0.1);
        let (_, d2) = oscillator_errors(0.05);
        let (_, d3) = oscillator_errors(0.025);
        eprintln!(
            "hermite errors {d1:e} {d2:e} {d3:e}: ratios {} {}; step {s1:e}",
            d1 / d2,
            d2 / d3
        );
        assert!((13.0..19.0).contains(&(d1 / d2)), "{}", d1 / d2);
        assert!((13.0..19.0).contains(&(d2 / d3)), "{}", d2 / d3);
        assert!(d1 < 2.0 * s1, "{d1:e} vs {s1:e}");
    }

    #[test]
    fn four_evaluations_per_step_and_fresh_dydt() {
        let mut sys = oscillator();
        let mut r = Rk4::new(2, 0.1).unwrap();
        r.start(&mut sys, 0.0, &[1.0, 0.0]).unwrap();
        assert_eq!(r.dydt(), &[0.0, -1.0]);
        run(&mut r, &mut sys, 1.0, |r| {
            let y = r.y();
            assert_eq!(r.dydt(), &[y[1], -y[0]]);
        })
        .unwrap();
        let s = r.stats();
        assert_eq!(s.steps, 10);
        assert_eq!(s.evaluations, 1 + 4 * s.steps);
        assert_eq!((s.rejected, s.non_finite), (0, 0));
    }

    #[test]
    fn last_step_is_clipped_to_t_stop() {
        let mut sys = oscillator();
        let mut r = Rk4::new(2, 0.1).unwrap();
        r.start(&mut sys, 0.0, &[1.0, 0.0]).unwrap();
        let mut times = Vec::new();
        run(&mut r, &mut sys, 0.25, |r| times.push(r.t())).unwrap();
        assert_eq!(times, [0.1, 0.2, 0.25]);
        assert!((r.last_h() - 0.05).abs() < 1e-15);
        // The grid restarts at the clipped point; 10 steps of 0.1 land on 1.25
        // exactly, not on a drifted sum.
        times.clear();
        run(&mut r, &mut sys, 1.25, |r| times.push(r.t())).unwrap();
        assert_eq!(times.len(), 10);
        assert_eq!(r.t(), 1.25);
        assert!((times[0] - 0.35).abs() < 1e-15);
    }

    #[test]
    fn non_finite_stage_is_an_error_without_retry() {
        // y' = 1, the model rejects y > 0.52: the step from 0.5 with h = 0.1 hits
        // it at its first trial stage (y = 0.55).
        let mut sys = system(|_, y, d| {
            if y[0] > 0.52 {
                return Err(RhsError::NonFinite(ModelError("above bound")));
            }
            d[0] = 1.0;
            Ok(())
        });
        let mut r = Rk4::new(1, 0.1).unwrap();
        r.start(&mut sys, 0.0, &[0.0]).unwrap();
        let e = run(&mut r, &mut sys, 1.0, |_| {}).unwrap_err();
        match e {
            IntegratorError::NonFinite { t, h, source } => {
                assert!((t - 0.5).abs() < 1e-15, "{t}");
                assert!((h - 0.1).abs() < 1e-15, "{h}");
                assert_eq!(source, ModelError("above bound"));
            }
            other => panic!("{other:?}"),
        }
        assert!((r.t() - 0.5).abs() < 1e-15);
        assert_eq!(r.stats().evaluations, 1 + 4 * 5 + 1);

        let mut nan = system(|t, _, d| {
            d[0] = if t > 0.3 { f64::NAN } else { 1.0 };
            Ok(())
        });
        r.start(&mut nan, 0.0, &[0.0]).unwrap();
        let e = run(&mut r, &mut nan, 1.0, |_| {}).unwrap_err();
        assert!(
            matches!(e, IntegratorError::NonFiniteState { state: 0, .. }),
            "{e:?}"
        );
        assert!(r.y()[0].is_finite());

        let mut fatal = system(|_, _, _| Err(RhsError::Fatal(ModelError("broken"))));
        let e = r.start(&mut fatal, 0.0, &[0.0]).unwrap_err();
        assert!(matches!(e, IntegratorError::Fatal { t: 0.0, .. }));
    }

    #[test]
    fn settings_and_arguments_are_checked() {
        for h in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            assert!(Rk4::new(1, h).is_err(), "{h}");
        }
        assert!(Rk4::new(0, 0.1).is_err());
        let mut sys = oscillator();
        let mut r = Rk4::new(2, 0.1).unwrap();
        assert!(matches!(
            r.step(&mut sys, 1.0),
            Err(IntegratorError::InvalidSettings(_))
        ));
        assert!(matches!(
            r.start(&mut sys, 0.0, &[1.0]),
            Err(IntegratorError::InvalidSettings(_))
        ));
        assert!(matches!(
            r.start(&mut sys, 0.0, &[1.0, f64::INFINITY]),
            Err(IntegratorError::NonFiniteState { t: 0.0, state: 1 })
        ));
        r.start(&mut sys, 0.0, &[1.0, 0.0]).unwrap();
        assert!(matches!(
            r.step(&mut sys, 0.0),
            Err(IntegratorError::InvalidSettings(_))
        ));
        let mut out = [9.0; 2];
        r.dense(0.0, &mut out);
        assert_eq!(out, [1.0, 0.0]);
    }

    #[test]
    fn step_and_dense_do_not_allocate() {
        let mut sys = oscillator();
        let mut r = Rk4::new(2, 0.01).unwrap();
        r.start(&mut sys, 0.0, &[1.0, 0.0]).unwrap();
        let mut out = [0.0; 2];
        let before = allocations();
        while r.t() < 5.0 {
            r.step(&mut sys, 5.0).unwrap();
            r.dense(0.5 * (r.t_prev() + r.t()), &mut out);
        }
        assert_eq!(allocations(), before);
    }
}
