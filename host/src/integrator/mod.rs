//! Numerical integration of the flight state.
//!
//! - [`Dopri5`]: adaptive Dormand–Prince 5(4) with FSAL and 5th-order dense output
//!   (the method of MATLAB's `ode45` and Hairer's DOPRI5).
//! - [`Rk4`]: classic fixed-step Runge–Kutta with cubic Hermite dense output.
//! - [`locate_crossing`]: event-time location on a sign change of an event function.
//!
//! Time is in seconds throughout. States are in whatever units the [`OdeSystem`]
//! uses, derivatives in state units per second. Integration runs forward only
//! (t increasing). Both steppers allocate their work vectors in `new` and never
//! allocate in [`Stepper::step`] or [`Stepper::dense`].

mod dopri5;
mod rk4;
mod root;
mod support;
#[cfg(test)]
mod test_support;

pub use dopri5::Dopri5;
pub use rk4::Rk4;
pub use root::locate_crossing;

/// What an evaluation of the right-hand side can fail with.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RhsError<E> {
    /// The trial point is outside some model's domain (a non-finite value): reject the step and retry smaller.
    NonFinite(E),
    /// Stop the integration at once.
    Fatal(E),
}

/// A first-order system dy/dt = f(t, y), with t in s.
pub trait OdeSystem {
    /// What a model reports when an evaluation fails.
    type Error;
    /// dy/dt at (t, y) into `dydt`: t in s, `dydt` as long as `y`, in state units per second.
    /// Must have no side effects that survive a rejected step: steppers evaluate at
    /// trial points that may be discarded.
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), RhsError<Self::Error>>;

    /// [`OdeSystem::rhs`] at a trial point: one the stepper will not keep as the end of a
    /// step (DOPRI5's inner stages), so that the system may skip work only kept points need.
    /// The derivatives must be the same.
    fn rhs_trial(
        &mut self,
        t: f64,
        y: &[f64],
        dydt: &mut [f64],
    ) -> Result<(), RhsError<Self::Error>> {
        self.rhs(t, y, dydt)
    }
}

/// Local error tolerances of an adaptive stepper: state i is controlled to
/// `atol[i] + rtol * |y_i|`.
#[derive(Debug, Clone, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance (dimensionless); finite and > 0.
    pub rtol: f64,
    /// Absolute tolerance per state, in that state's units; one per state, each finite and > 0.
    pub atol: Vec<f64>,
}

/// Step-size limits of an adaptive stepper.
#[derive(Debug, Clone, PartialEq)]
pub struct StepLimits {
    /// First step size after each [`Stepper::start`] (s); `None` lets the stepper
    /// estimate it (Hairer's `hinit`, one extra evaluation). Must lie in `[h_min, h_max]`.
    pub h_init: Option<f64>,
    /// Smallest step size (s): a step that still fails at this size is an error. Finite and > 0.
    pub h_min: f64,
    /// Largest step size (s); `>= h_min`, may be `f64::INFINITY`.
    pub h_max: f64,
    /// Largest number of attempted steps (accepted and rejected) over the stepper's lifetime; > 0.
    pub max_steps: u64,
}

/// Work counters, cumulative over the stepper's lifetime (not reset by [`Stepper::start`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Stats {
    /// Accepted steps.
    pub steps: u64,
    /// Steps rejected by the error test.
    pub rejected: u64,
    /// Steps rejected because a trial point was non-finite or outside a model's domain
    /// ([`RhsError::NonFinite`]); not counted in `rejected`.
    pub non_finite: u64,
    /// Evaluations of the right-hand side, including those of `start` and of the
    /// initial step estimate.
    pub evaluations: u64,
}

/// Why an integration stopped. After an error from [`Stepper::step`] the stepper
/// stays at its last accepted point (t, y, dydt and dense output unchanged).
#[derive(thiserror::Error, Debug)]
pub enum IntegratorError<E> {
    /// The error test failed with the step already at its minimum: `worst_state`
    /// is the index of the state with the largest scaled error.
    #[error(
        "error test failed at the minimum step size h = {h} s from t = {t} s \
         (largest scaled error in state {worst_state})"
    )]
    StepTooSmall { t: f64, h: f64, worst_state: usize },
    /// A model reported a non-finite trial point at every step size down to the
    /// minimum `h` (s) from `t` (s) (`h` = 0: at the initial point itself).
    #[error("right-hand side non-finite from t = {t} s down to the minimum step size h = {h} s")]
    NonFinite { t: f64, h: f64, source: E },
    /// Component `state` of the state, or of its derivative, is non-finite at `t` (s)
    /// (at the initial point, or in every trial from `t` down to the minimum step size).
    #[error("state {state} is non-finite at t = {t} s")]
    NonFiniteState { t: f64, state: usize },
    /// `max_steps` attempted steps were used up at `t` (s).
    #[error("more than {max_steps} steps attempted, stopped at t = {t} s")]
    TooManySteps { t: f64, max_steps: u64 },
    /// A model failed with [`RhsError::Fatal`] evaluating at `t` (s).
    #[error("right-hand side failed at t = {t} s")]
    Fatal { t: f64, source: E },
    /// A setting or call argument is out of range.
    #[error("invalid integrator settings: {0}")]
    InvalidSettings(String),
}

/// A one-step integrator driven step by step by the host's schedule.
pub trait Stepper {
    /// Start (or restart after an event) at (t0, y0), t0 in s: evaluates f(t0, y0) once,
    /// picks h_init if not given (Hairer's hinit), direction is forward only (t increasing).
    fn start<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t0: f64,
        y0: &[f64],
    ) -> Result<(), IntegratorError<S::Error>>;
    /// As [`Stepper::start`], with the first step size `h` (s) instead of the settings' or
    /// the estimated one (an adaptive method still adapts it; a fixed-step one ignores it).
    fn start_with_step<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t0: f64,
        y0: &[f64],
        h: f64,
    ) -> Result<(), IntegratorError<S::Error>> {
        let _ = h;
        self.start(sys, t0, y0)
    }
    /// One accepted step, never beyond `t_stop` (s): h is clipped so t + h <= t_stop,
    /// landing exactly on t_stop when clipped. Returns the new t (s).
    fn step<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t_stop: f64,
    ) -> Result<f64, IntegratorError<S::Error>>;
    /// Current time (s).
    fn t(&self) -> f64;
    /// Current state.
    fn y(&self) -> &[f64];
    /// Start of the last accepted step (s); equals `t()` right after `start`.
    fn t_prev(&self) -> f64;
    /// dy/dt at the current (t, y) (the FSAL stage): available after start and after each step.
    fn dydt(&self) -> &[f64];
    /// Dense output at `t` (s), `t_prev() <= t <= t()`, into `out` (len n); no
    /// evaluations of f. Right after `start` it returns y.
    fn dense(&self, t: f64, out: &mut [f64]);
    /// Work counters.
    fn stats(&self) -> Stats;
    /// Last accepted step size (s), kept across restarts, for restarting with a
    /// sensible h after an event; 0 before the first accepted step.
    fn last_h(&self) -> f64;
}

#[cfg(test)]
mod tests {
    use super::test_support::ModelError;
    use super::IntegratorError;
    use std::error::Error;

    #[test]
    fn errors_display_with_units_and_chain_the_model_error() {
        let e = IntegratorError::NonFinite {
            t: 1.5,
            h: 1e-6,
            source: ModelError("alpha out of table"),
        };
        assert_eq!(
            e.to_string(),
            "right-hand side non-finite from t = 1.5 s down to the minimum step size h = 0.000001 s"
        );
        assert_eq!(
            e.source().map(ToString::to_string).as_deref(),
            Some("alpha out of table")
        );
        // Models whose error type is not `std::error::Error` still get messages.
        let e: IntegratorError<String> = IntegratorError::StepTooSmall {
            t: 2.0,
            h: 1e-3,
            worst_state: 4,
        };
        assert!(e.to_string().contains("state 4"));
    }
}
