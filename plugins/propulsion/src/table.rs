//! One-dimensional tables with linear interpolation, for curves against time.
//!
//! # Policy
//! * The abscissae are finite and **strictly increasing**; there are at least two points.
//! * Inside `[x_first, x_last]` the value is interpolated linearly between the two bracketing
//!   points (exactly the tabulated value at a point).
//! * **Before the first point** (`x < x_first`, or `x` NaN) evaluation is an error
//!   ([`BeforeStart`]): for a curve against the time since ignition that is a time before
//!   ignition, which the models report as a domain error.
//! * **After the last point** the value follows the table's [`AfterEnd`] policy: `Zero` (a
//!   thrust, flow or torque curve: the device has stopped) or `Hold` (the last value).
//!
//! Evaluation ([`Table::eval`], [`VectorTable::eval`]) finds the interval of `x` by a binary
//! search over the abscissae, unless it is the interval of the table's previous evaluation
//! ([`rts_plugin_api::search`]): no allocation, safe to call in `derivatives`.

use std::fmt;

use rts_plugin_api::search::{interval, IntervalHint};

/// What a table returns after its last point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AfterEnd {
    /// Zero (a burn, a torque or a force programme that has ended).
    Zero,
    /// The value at the last point.
    Hold,
}

/// Evaluation before the first point (or at a NaN abscissa).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BeforeStart;

impl fmt::Display for BeforeStart {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("evaluated before the first point of the table")
    }
}

/// A malformed table, found when it is built (the message names the offending point).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TableError(pub String);

impl fmt::Display for TableError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

/// The interval containing `x` and the weight of its right end, or `None` after the end.
/// `x` must satisfy `x >= xs[0]`; `xs` has at least two points.
fn locate(xs: &[f64], x: f64, hint: &IntervalHint) -> Option<(usize, f64)> {
    if x > xs[xs.len() - 1] {
        return None;
    }
    let i = interval(xs, x, hint);
    let w = (x - xs[i]) / (xs[i + 1] - xs[i]);
    Some((i, w))
}

fn check_abscissae(xs: &[f64], n_values: usize) -> Result<(), TableError> {
    if xs.len() != n_values {
        return Err(TableError(format!(
            "{} abscissae but {} values",
            xs.len(),
            n_values
        )));
    }
    if xs.len() < 2 {
        return Err(TableError(format!(
            "a table needs at least 2 points, got {}",
            xs.len()
        )));
    }
    if let Some(k) = xs.iter().position(|v| !v.is_finite()) {
        return Err(TableError(format!(
            "abscissa {k} is not finite ({})",
            xs[k]
        )));
    }
    if let Some(k) = xs.windows(2).position(|w| w[1] <= w[0]) {
        return Err(TableError(format!(
            "the abscissae must be strictly increasing: point {} ({}) is not after point {} ({})",
            k + 1,
            xs[k + 1],
            k,
            xs[k]
        )));
    }
    Ok(())
}

/// A scalar table y(x).
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    x: Vec<f64>,
    y: Vec<f64>,
    after_end: AfterEnd,
    hint: IntervalHint,
}

impl Table {
    /// A table through the points `(x[k], y[k])`; see the module policy.
    pub fn new(x: Vec<f64>, y: Vec<f64>, after_end: AfterEnd) -> Result<Self, TableError> {
        check_abscissae(&x, y.len())?;
        if let Some(k) = y.iter().position(|v| !v.is_finite()) {
            return Err(TableError(format!("value {k} is not finite ({})", y[k])));
        }
        Ok(Table {
            x,
            y,
            after_end,
            hint: IntervalHint::default(),
        })
    }

    /// The abscissae.
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// The values.
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// The first abscissa.
    pub fn first_x(&self) -> f64 {
        self.x[0]
    }

    /// The last abscissa.
    pub fn last_x(&self) -> f64 {
        self.x[self.x.len() - 1]
    }

    /// The policy after the last point.
    pub fn after_end(&self) -> AfterEnd {
        self.after_end
    }

    /// The interpolated value at `x` (allocation-free).
    pub fn eval(&self, x: f64) -> Result<f64, BeforeStart> {
        if x.is_nan() || x < self.x[0] {
            return Err(BeforeStart);
        }
        Ok(match locate(&self.x, x, &self.hint) {
            Some((i, w)) => self.y[i] + w * (self.y[i + 1] - self.y[i]),
            None => match self.after_end {
                AfterEnd::Zero => 0.0,
                AfterEnd::Hold => self.y[self.y.len() - 1],
            },
        })
    }

    /// Whether `other` has the same abscissae, so that [`Table::eval_pair`] applies.
    pub fn same_abscissae(&self, other: &Table) -> bool {
        self.x == other.x
    }

    /// The interpolated values of this table and of `other` at `x`, with one search
    /// (allocation-free): bit for bit `(self.eval(x), other.eval(x))`. `other` must have the
    /// same abscissae ([`Table::same_abscissae`]); if it has not, the result is that of two
    /// searches.
    pub fn eval_pair(&self, other: &Table, x: f64) -> Result<(f64, f64), BeforeStart> {
        if other.y.len() != self.y.len() {
            return Ok((self.eval(x)?, other.eval(x)?));
        }
        if x.is_nan() || x < self.x[0] {
            return Err(BeforeStart);
        }
        Ok(match locate(&self.x, x, &self.hint) {
            Some((i, w)) => (
                self.y[i] + w * (self.y[i + 1] - self.y[i]),
                other.y[i] + w * (other.y[i + 1] - other.y[i]),
            ),
            None => (self.after_last(), other.after_last()),
        })
    }

    /// The value after the last point.
    fn after_last(&self) -> f64 {
        match self.after_end {
            AfterEnd::Zero => 0.0,
            AfterEnd::Hold => self.y[self.y.len() - 1],
        }
    }

    /// The same abscissae with every value mapped by `f`.
    pub fn map(&self, f: impl Fn(f64) -> f64) -> Result<Table, TableError> {
        Table::new(
            self.x.clone(),
            self.y.iter().map(|&v| f(v)).collect(),
            self.after_end,
        )
    }

    /// The integral of the interpolant from the first to the last point (trapezoidal rule,
    /// exact for the piecewise-linear curve).
    pub fn integral(&self) -> f64 {
        self.x
            .windows(2)
            .zip(self.y.windows(2))
            .map(|(x, y)| 0.5 * (y[0] + y[1]) * (x[1] - x[0]))
            .sum()
    }
}

/// A table of 3-vectors v(x), interpolated component by component (one search per call).
#[derive(Clone, Debug, PartialEq)]
pub struct VectorTable {
    x: Vec<f64>,
    y: Vec<[f64; 3]>,
    after_end: AfterEnd,
    hint: IntervalHint,
}

impl VectorTable {
    /// A table through the points `(x[k], y[k])`; see the module policy.
    pub fn new(x: Vec<f64>, y: Vec<[f64; 3]>, after_end: AfterEnd) -> Result<Self, TableError> {
        check_abscissae(&x, y.len())?;
        if let Some(k) = y.iter().position(|v| v.iter().any(|c| !c.is_finite())) {
            return Err(TableError(format!("value {k} is not finite ({:?})", y[k])));
        }
        Ok(VectorTable {
            x,
            y,
            after_end,
            hint: IntervalHint::default(),
        })
    }

    /// The abscissae.
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// The first abscissa.
    pub fn first_x(&self) -> f64 {
        self.x[0]
    }

    /// The last abscissa.
    pub fn last_x(&self) -> f64 {
        self.x[self.x.len() - 1]
    }

    /// The interpolated vector at `x` (allocation-free).
    pub fn eval(&self, x: f64) -> Result<[f64; 3], BeforeStart> {
        if x.is_nan() || x < self.x[0] {
            return Err(BeforeStart);
        }
        Ok(match locate(&self.x, x, &self.hint) {
            Some((i, w)) => {
                let (a, b) = (self.y[i], self.y[i + 1]);
                [
                    a[0] + w * (b[0] - a[0]),
                    a[1] + w * (b[1] - a[1]),
                    a[2] + w * (b[2] - a[2]),
                ]
            }
            None => match self.after_end {
                AfterEnd::Zero => [0.0; 3],
                AfterEnd::Hold => self.y[self.y.len() - 1],
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t() -> Table {
        Table::new(vec![0.0, 1.0, 3.0], vec![0.0, 10.0, 10.0], AfterEnd::Zero).unwrap()
    }

    #[test]
    fn interpolates_linearly_and_hits_the_points() {
        let t = t();
        // Exact binary fractions: interpolation of these values is exact in f64.
        assert_eq!(t.eval(0.0), Ok(0.0));
        assert_eq!(t.eval(0.25), Ok(2.5));
        assert_eq!(t.eval(1.0), Ok(10.0));
        assert_eq!(t.eval(2.0), Ok(10.0));
        assert_eq!(t.eval(3.0), Ok(10.0));
        let t2 = Table::new(vec![0.0, 2.0], vec![4.0, 0.0], AfterEnd::Zero).unwrap();
        assert_eq!(t2.eval(1.5), Ok(1.0));
    }

    #[test]
    fn outside_the_range() {
        let t = t();
        assert_eq!(t.eval(-1e-12), Err(BeforeStart));
        assert_eq!(t.eval(f64::NAN), Err(BeforeStart));
        assert_eq!(t.eval(3.0 + 1e-12), Ok(0.0));
        let h = Table::new(vec![0.0, 1.0], vec![1.0, 2.0], AfterEnd::Hold).unwrap();
        assert_eq!(h.eval(5.0), Ok(2.0));
        assert_eq!(h.eval(-0.5), Err(BeforeStart));
    }

    /// The interval of the previous evaluation is only where the next one looks first: a
    /// table read at points in every order (forwards, backwards, jumping, on the points and
    /// right beside them, after the end) gives bit for bit the values of a table that has
    /// never been evaluated. The values are not exact binary fractions, so an interval
    /// taken wrongly (or its neighbour's weight) would show.
    #[test]
    fn the_previous_interval_never_changes_a_value() {
        let x = vec![0.0, 0.13, 0.7, 1.9, 2.0, 3.3];
        let y = vec![0.0, 17.3, 11.1, 9.7, 0.3, 0.0];
        let z: Vec<[f64; 3]> = y.iter().map(|&v| [v, -v, 0.5 * v]).collect();
        let fresh = || Table::new(x.clone(), y.clone(), AfterEnd::Hold).unwrap();
        let fresh_vector = || VectorTable::new(x.clone(), z.clone(), AfterEnd::Hold).unwrap();
        let mut points = Vec::new();
        for &p in &x {
            points.extend([p, p.next_down(), p.next_up(), p + 0.05]);
        }
        points.extend([3.4, 1.0, 0.0, 3.3, 0.2]);
        let mut orders = vec![points.clone()];
        orders.push(points.iter().rev().copied().collect());
        let mut shuffled = points.clone();
        for k in 0..shuffled.len() {
            shuffled.swap(k, (7 * k + 3) % points.len());
        }
        orders.push(shuffled);
        for order in orders {
            let (t, v) = (fresh(), fresh_vector());
            for &p in order.iter().filter(|&&p| p >= 0.0) {
                let want = fresh().eval(p).unwrap();
                assert_eq!(t.eval(p).unwrap().to_bits(), want.to_bits(), "x = {p}");
                let pair = t.eval_pair(&fresh(), p).unwrap();
                assert_eq!(
                    (pair.0.to_bits(), pair.1.to_bits()),
                    (want.to_bits(), want.to_bits())
                );
                let want_vector = fresh_vector().eval(p).unwrap();
                assert_eq!(
                    v.eval(p).unwrap().map(f64::to_bits),
                    want_vector.map(f64::to_bits)
                );
            }
        }
    }

    /// `eval_pair` is bit for bit two `eval`s (one search instead of two): on the points,
    /// between them, after the end under either policy, and the same error before the start;
    /// with other abscissae it falls back to two searches.
    #[test]
    fn eval_pair_equals_two_evaluations_bit_for_bit() {
        let x = vec![0.0, 0.1, 1.4, 1.5, 3.0];
        let a = Table::new(
            x.clone(),
            vec![0.0, 600.0, 600.0, 10.0, 0.0],
            AfterEnd::Zero,
        )
        .unwrap();
        let b = Table::new(x.clone(), vec![0.0, 1.1, 2.3, 0.7, 0.2], AfterEnd::Hold).unwrap();
        assert!(a.same_abscissae(&b));
        let mut ts: Vec<f64> = (0..300).map(|k| -0.05 + 0.0123 * k as f64).collect();
        ts.extend(&x);
        ts.extend([f64::NAN, f64::INFINITY, -1e-300]);
        let bits = |r: Result<f64, BeforeStart>| r.map(f64::to_bits);
        for t in ts {
            let got = a.eval_pair(&b, t).map(|(p, q)| (p.to_bits(), q.to_bits()));
            let want = bits(a.eval(t)).and_then(|p| Ok((p, bits(b.eval(t))?)));
            assert_eq!(got, want, "t = {t}");
        }
        let c = Table::new(vec![0.0, 2.0], vec![1.0, 3.0], AfterEnd::Zero).unwrap();
        assert!(!a.same_abscissae(&c));
        assert_eq!(a.eval_pair(&c, 1.45), Ok((a.eval(1.45).unwrap(), 2.45)));
    }

    #[test]
    fn integral_is_the_trapezoid_sum() {
        // 0..1: triangle 5; 1..3: rectangle 20.
        assert_eq!(t().integral(), 25.0);
    }

    #[test]
    fn rejects_malformed_tables() {
        let e = Table::new(vec![0.0, 1.0, 1.0], vec![0.0; 3], AfterEnd::Zero).unwrap_err();
        assert!(e.0.contains("strictly increasing: point 2"), "{e}");
        let e = Table::new(vec![0.0, 1.0], vec![0.0; 3], AfterEnd::Zero).unwrap_err();
        assert!(e.0.contains("2 abscissae but 3 values"), "{e}");
        let e = Table::new(vec![0.0], vec![0.0], AfterEnd::Zero).unwrap_err();
        assert!(e.0.contains("at least 2"), "{e}");
        let e = Table::new(vec![0.0, 1.0], vec![0.0, f64::INFINITY], AfterEnd::Zero).unwrap_err();
        assert!(e.0.contains("value 1"), "{e}");
    }

    #[test]
    fn vector_table() {
        let v = VectorTable::new(
            vec![0.0, 2.0],
            vec![[0.0, 2.0, -4.0], [4.0, 2.0, 0.0]],
            AfterEnd::Zero,
        )
        .unwrap();
        assert_eq!(v.eval(0.5), Ok([1.0, 2.0, -3.0]));
        assert_eq!(v.eval(2.5), Ok([0.0; 3]));
        assert_eq!(v.eval(-0.5), Err(BeforeStart));
    }
}
