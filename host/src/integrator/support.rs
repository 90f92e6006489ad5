//! Helpers shared by the steppers: settings checks and counted evaluations.

use super::{IntegratorError, OdeSystem, RhsError};

/// Index of the first non-finite component of `v`.
pub(super) fn first_non_finite(v: &[f64]) -> Option<usize> {
    v.iter().position(|x| !x.is_finite())
}

/// Evaluates f(t, y) into `dydt`, counting the evaluation.
pub(super) fn evaluate<S: OdeSystem>(
    sys: &mut S,
    evaluations: &mut u64,
    t: f64,
    y: &[f64],
    dydt: &mut [f64],
) -> Result<(), RhsError<S::Error>> {
    evaluate_at(sys, evaluations, t, y, dydt, false)
}

/// As [`evaluate`], at a trial point ([`OdeSystem::rhs_trial`]) if `trial`.
pub(super) fn evaluate_at<S: OdeSystem>(
    sys: &mut S,
    evaluations: &mut u64,
    t: f64,
    y: &[f64],
    dydt: &mut [f64],
    trial: bool,
) -> Result<(), RhsError<S::Error>> {
    *evaluations += 1;
    if trial {
        sys.rhs_trial(t, y, dydt)
    } else {
        sys.rhs(t, y, dydt)
    }
}

/// Checks the arguments of `Stepper::start`.
pub(super) fn check_start<E>(n: usize, t0: f64, y0: &[f64]) -> Result<(), IntegratorError<E>> {
    if !t0.is_finite() {
        return Err(IntegratorError::InvalidSettings(format!(
            "start time must be finite, got {t0}"
        )));
    }
    if y0.len() != n {
        return Err(IntegratorError::InvalidSettings(format!(
            "initial state has {} components, the stepper was built for {n}",
            y0.len()
        )));
    }
    match first_non_finite(y0) {
        Some(state) => Err(IntegratorError::NonFiniteState { t: t0, state }),
        None => Ok(()),
    }
}

/// Checks the arguments of `Stepper::step`.
pub(super) fn check_step<E>(started: bool, t: f64, t_stop: f64) -> Result<(), IntegratorError<E>> {
    if !started {
        return Err(IntegratorError::InvalidSettings(
            "step called before a successful start".to_owned(),
        ));
    }
    if t_stop.is_nan() || t_stop <= t {
        return Err(IntegratorError::InvalidSettings(format!(
            "t_stop = {t_stop} s must be later than t = {t} s"
        )));
    }
    Ok(())
}
