//! Event-time location: the time at which an event function changes sign.
//!
//! Anderson–Björck regula falsi: secant steps on a bracket whose retained end has
//! its value scaled by `1 - g_new / g_replaced` (0.5 when that is not positive)
//! whenever the same end is kept twice in a row, which gives superlinear convergence
//! without the one-sided stalling of plain regula falsi. Every iterate is kept at
//! least half the tolerance inside the bracket, and when the bracket has not halved
//! in three iterations the next iterate is the midpoint, so the bracket always
//! shrinks to the tolerance.

/// Iterations before giving up and returning the current crossed end. With the
/// bisection safeguard the bracket halves at least every four iterations, so this
/// is only reached if `g` is inconsistent (e.g. noisy).
const MAX_ITERATIONS: usize = 400;

#[derive(Clone, Copy, PartialEq, Eq)]
enum End {
    Uncrossed,
    Crossed,
}

/// Time tolerance (s) of [`locate_crossing`] for a bracket around `t` (s).
fn time_tolerance(t: f64) -> f64 {
    4.0 * f64::EPSILON * t.abs().max(1.0)
}

/// The time (s) in `(t_a, t_b]` at which `g` changes sign from `g_a`, for an event
/// function `g` of time (s) with `g(t_a) = g_a`, `g(t_b) = g_b` of opposite signs
/// (or `g_b == 0`).
///
/// Returns the end of the final bracket on the crossed side: `g` at the returned t
/// has already crossed (`sign(g(t)) != sign(g_a)` or `g(t) == 0`), and the sign
/// change lies within `4 * f64::EPSILON * max(|t|, 1)` before it. An exact zero of
/// `g` met on the way is returned at once; `g_b == 0` returns `t_b` without
/// evaluating `g`. If several crossings lie in the bracket, one of them is found
/// (the caller keeps brackets short enough, e.g. one integration step).
///
/// Edge cases: `g_a == 0` returns `t_a` (conditions already true at entry are the
/// caller's business). If the preconditions do not hold (`t_a >= t_b`, `g_b` on the
/// same side as `g_a`, NaN values) or `g` returns NaN, the current crossed end
/// (`t_b` at first) is returned. Errors of `g` are passed through.
pub fn locate_crossing<F, E>(mut g: F, t_a: f64, g_a: f64, t_b: f64, g_b: f64) -> Result<f64, E>
where
    F: FnMut(f64) -> Result<f64, E>,
{
    if g_a == 0.0 {
        return Ok(t_a);
    }
    let crossed = |v: f64| if g_a > 0.0 { v <= 0.0 } else { v >= 0.0 };
    if g_b == 0.0 || g_a.is_nan() || !crossed(g_b) || t_a.is_nan() || t_a >= t_b {
        return Ok(t_b);
    }
    let (mut a, mut fa, mut b, mut fb) = (t_a, g_a, t_b, g_b);
    let mut last_kept: Option<End> = None;
    let mut width_at_check = b - a;
    let mut bisect = false;
    for iteration in 1..=MAX_ITERATIONS {
        let tol = time_tolerance(a.abs().max(b.abs()));
        if b - a <= tol {
            return Ok(b);
        }
        let secant = b - fb * (b - a) / (fb - fa);
        let m = if bisect || !secant.is_finite() {
            last_kept = None;
            a + 0.5 * (b - a)
        } else {
            secant
        }
        .max(a + 0.5 * tol)
        .min(b - 0.5 * tol);
        let fm = g(m)?;
        if fm == 0.0 {
            return Ok(m);
        }
        if fm.is_nan() {
            return Ok(b);
        }
        if crossed(fm) {
            if last_kept == Some(End::Uncrossed) {
                fa *= anderson_bjorck(fm, fb);
            }
            b = m;
            fb = fm;
            last_kept = Some(End::Uncrossed);
        } else {
            if last_kept == Some(End::Crossed) {
                fb *= anderson_bjorck(fm, fa);
            }
            a = m;
            fa = fm;
            last_kept = Some(End::Crossed);
        }
        bisect = false;
        if iteration % 3 == 0 {
            bisect = b - a > 0.5 * width_at_check;
            width_at_check = b - a;
        }
    }
    Ok(b)
}

/// Scale for the retained end's value when the new value `g_new` replaces
/// `g_replaced` on the same side.
fn anderson_bjorck(g_new: f64, g_replaced: f64) -> f64 {
    let m = 1.0 - g_new / g_replaced;
    if m > 0.0 {
        m
    } else {
        0.5
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::convert::Infallible;

    /// Runs `locate_crossing` on `g` over [a, b], checking the contract, and
    /// returns (t, evaluations).
    fn locate(g: impl Fn(f64) -> f64, a: f64, b: f64) -> (f64, usize) {
        let mut evaluations = 0;
        let (g_a, g_b) = (g(a), g(b));
        let t = locate_crossing(
            |t| {
                evaluations += 1;
                assert!(t > a && t <= b, "evaluated outside the bracket at {t}");
                Ok::<_, Infallible>(g(t))
            },
            a,
            g_a,
            b,
            g_b,
        )
        .unwrap();
        let g_t = g(t);
        assert!(
            g_t == 0.0 || g_t.signum() != g_a.signum(),
            "g({t}) = {g_t} has not crossed from g_a = {g_a}"
        );
        (t, evaluations)
    }

    fn assert_near(t: f64, root: f64) {
        let tol = 4.0 * f64::EPSILON * root.abs().max(1.0);
        assert!(
            (t - root).abs() <= tol,
            "t = {t}, root = {root}, tol = {tol:e}"
        );
    }

    #[test]
    fn sin_crossing_at_pi() {
        // sin rounds to 1.2e-16 at the double nearest pi, so the located time is
        // within the 4 eps max(|t|, 1) tolerance of pi (a zero at float pi).
        let (t, evaluations) = locate(f64::sin, 3.0, 3.5);
        assert_near(t, std::f64::consts::PI);
        assert!(evaluations <= 10, "{evaluations}");
        let (t, _) = locate(|t| -t.sin(), 2.0, 4.0);
        assert_near(t, std::f64::consts::PI);
    }

    #[test]
    fn linear_function_needs_few_evaluations() {
        // The first secant step is the root up to rounding; at most two more
        // evaluations close the bracket.
        let (t, evaluations) = locate(|t| 2.0 * t - 0.6, 0.0, 1.0);
        assert_near(t, 0.3);
        assert!(evaluations <= 3, "{evaluations}");
    }

    #[test]
    fn exact_zero_at_the_end_is_returned_without_evaluations() {
        let (t, evaluations) = locate(|t| t - 2.0, 1.0, 2.0);
        assert_eq!((t, evaluations), (2.0, 0));
    }

    #[test]
    fn zero_at_the_start_returns_t_a() {
        let t = locate_crossing(
            |_| -> Result<f64, Infallible> { unreachable!() },
            1.0,
            0.0,
            2.0,
            1.0,
        );
        assert_eq!(t, Ok(1.0));
    }

    #[test]
    fn returned_time_is_within_tolerance_and_already_crossed() {
        // Roots known to full precision; both directions of crossing; times far
        // from 0 where the tolerance is relative.
        type Case = (fn(f64) -> f64, f64, f64, f64);
        let cases: [Case; 5] = [
            (|t| t * t * t - 2.0, 0.0, 2.0, 2.0_f64.cbrt()),
            (|t| (-t).exp() - 0.5, 0.0, 3.0, std::f64::consts::LN_2),
            (
                |t| 1.0 - (t - 1000.0) * 3.0,
                1000.0,
                1001.0,
                1000.0 + 1.0 / 3.0,
            ),
            (|t| (t - 0.7).tanh(), -5.0, 10.0, 0.7),
            (|t| t.cos(), 0.0, 3.0, std::f64::consts::FRAC_PI_2),
        ];
        for (g, a, b, root) in cases {
            let (t, _) = locate(g, a, b);
            assert_near(t, root);
        }
    }

    #[test]
    fn convergence_is_superlinear() {
        // t^10 - 0.5 on [0, 1] is the classic case where plain regula falsi keeps
        // one end fixed and needs hundreds of evaluations and bisection ~52;
        // Anderson–Björck needs ~10 (measured 10).
        let (t, evaluations) = locate(|t| t.powi(10) - 0.5, 0.0, 1.0);
        assert_near(t, 0.5_f64.powf(0.1));
        eprintln!("t^10 - 0.5: {evaluations} evaluations");
        assert!(evaluations <= 15, "{evaluations}");
    }

    #[test]
    fn errors_of_g_are_passed_through() {
        let r = locate_crossing(|_| Err("model failed"), 0.0, -1.0, 1.0, 1.0);
        assert_eq!(r, Err("model failed"));
    }

    #[test]
    fn broken_preconditions_return_t_b() {
        let never = |_: f64| -> Result<f64, Infallible> { unreachable!() };
        assert_eq!(locate_crossing(never, 0.0, 1.0, 1.0, 2.0), Ok(1.0));
        assert_eq!(locate_crossing(never, 1.0, 1.0, 0.0, -2.0), Ok(0.0));
        assert_eq!(locate_crossing(never, 0.0, f64::NAN, 1.0, -2.0), Ok(1.0));
    }
}
