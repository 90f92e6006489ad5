//! Finding the interval of a table's breakpoints that holds an abscissa, for the table models
//! of the plugins (thrust curves against time, coefficients against Mach number).
//!
//! A model's tables are read along a trajectory: between two breakpoints every evaluation
//! falls in the interval of the previous one (the integrator ends its steps at the corners of
//! the curves against time). [`interval`] looks there first and searches only when the
//! abscissa has left it. The interval of an abscissa is unique, so where the search starts
//! never changes a value: results are bit for bit those of a binary search.

use std::cell::Cell;

/// The interval (index of its left breakpoint) where a table's previous evaluation fell, kept
/// in the table beside its breakpoints. Not part of the table's value: every two hints compare
/// equal, and a clone starts where the original was.
#[derive(Clone, Debug, Default)]
pub struct IntervalHint(Cell<usize>);

impl PartialEq for IntervalHint {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// The last index `i` in `0..=n-2` with `xs[i] <= x`, for `n >= 2` strictly increasing
/// breakpoints `xs` and `xs[0] <= x` (at and beyond the last breakpoint, `n - 2`): the
/// interval `[xs[i], xs[i + 1])` holding `x`. Looks first at the interval `hint` holds,
/// otherwise searches and leaves the result in `hint`.
///
/// # Panics
/// If `xs` has fewer than two breakpoints (the table models check that at creation).
#[inline]
pub fn interval(xs: &[f64], x: f64, hint: &IntervalHint) -> usize {
    let n = xs.len();
    let h = hint.0.get();
    if h + 2 <= n && xs[h] <= x && (h + 2 == n || x < xs[h + 1]) {
        return h;
    }
    let i = xs.partition_point(|&v| v <= x).saturating_sub(1).min(n - 2);
    hint.0.set(i);
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At every breakpoint, beside each one and between them, in increasing, decreasing and
    /// scrambled order, through one hint: the interval of a binary search from scratch.
    #[test]
    fn the_hint_never_changes_the_interval() {
        let xs: [f64; 6] = [0.0, 0.13, 0.7, 1.9, 2.0, 3.3];
        let mut points = Vec::new();
        for &p in &xs {
            points.extend([p, p.next_up(), p + 0.05, p.next_down()]);
        }
        points.retain(|&p| p >= 0.0);
        points.extend([7.0, 1.0, 0.0, 3.3, 0.2]);
        let scratch = |x: f64| (xs.partition_point(|&v| v <= x) - 1).min(xs.len() - 2);
        let mut scrambled = points.clone();
        for k in 0..scrambled.len() {
            scrambled.swap(k, (7 * k + 3) % points.len());
        }
        let reversed: Vec<f64> = points.iter().rev().copied().collect();
        for order in [points, reversed, scrambled] {
            let hint = IntervalHint::default();
            for &x in &order {
                assert_eq!(interval(&xs, x, &hint), scratch(x), "x = {x}");
            }
        }
    }

    /// Two breakpoints: one interval, whatever the hint held.
    #[test]
    fn two_breakpoints() {
        let hint = IntervalHint::default();
        for x in [0.0, 0.5, 1.0, 2.0] {
            assert_eq!(interval(&[0.0, 1.0], x, &hint), 0);
        }
    }
}
