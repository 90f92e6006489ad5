//! Aerodynamic coefficient tables against Mach number ([`MachTable`]) and against Mach number
//! and total angle of attack ([`MachAlphaTable`]).
//!
//! # Policy
//! * Breakpoints are finite and **strictly increasing**; a table has at least one breakpoint
//!   per axis (a single breakpoint makes the table constant along that axis).
//! * Between two breakpoints a value is interpolated **linearly** (bilinearly in the 2-D
//!   table); at a breakpoint it is exactly the tabulated value.
//! * **Outside the breakpoints the end value is held** (no extrapolation): below the first
//!   Mach point the coefficients of the first point apply, above the last those of the last
//!   (the DAVE-ML `extrapolate="neither"` of the NESC models). The held value is continuous,
//!   so the integration sees no jump; only the slope changes at the ends, as it does at every
//!   breakpoint. A NaN abscissa also gets the first value: the models reject non-finite inputs
//!   before they evaluate a table.
//!
//! Construction validates and may allocate (it runs when the instance is created and its errors
//! name the parameter); evaluation ([`MachTable::eval`], [`MachAlphaTable::eval`]) is a binary
//! search (skipped while the abscissa stays in the interval of the previous evaluation,
//! [`rts_plugin_api::search`]) and a few multiplications, with no allocation, formatting or
//! panics on finite or non-finite input, so it is safe in `derivatives`.

use rts_plugin_api::search::{interval, IntervalHint};
use rts_plugin_api::ModelError;

/// Where an abscissa falls on an axis: the value is `(1 - w) y[lo] + w y[hi]`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Bracket {
    lo: usize,
    hi: usize,
    w: f64,
}

impl Bracket {
    /// The interpolated value of `y` (one value per breakpoint).
    fn of(self, y: &[f64]) -> f64 {
        // (1 - w) y0 + w y1 is exactly y0 at w = 0 and exactly y1 at w = 1.
        (1.0 - self.w) * y[self.lo] + self.w * y[self.hi]
    }
}

/// Locate `x` on the strictly increasing, non-empty breakpoints `xs`, holding the ends; inside,
/// the interval `hint` holds is looked at first ([`rts_plugin_api::search`]).
fn bracket(xs: &[f64], x: f64, hint: &IntervalHint) -> Bracket {
    let n = xs.len();
    if n == 1 || x.is_nan() || x <= xs[0] {
        return Bracket {
            lo: 0,
            hi: 0,
            w: 0.0,
        };
    }
    if x >= xs[n - 1] {
        return Bracket {
            lo: n - 1,
            hi: n - 1,
            w: 0.0,
        };
    }
    // xs[0] < x < xs[n-1]: the last breakpoint <= x has index in 0..n-1.
    let lo = interval(xs, x, hint);
    let hi = lo + 1;
    Bracket {
        lo,
        hi,
        w: (x - xs[lo]) / (xs[hi] - xs[lo]),
    }
}

/// Check breakpoints: non-empty, finite, strictly increasing. `name` is the parameter.
pub fn check_breakpoints(name: &str, xs: &[f64]) -> Result<(), ModelError> {
    if xs.is_empty() {
        return Err(ModelError::parameter(format!(
            "parameter `{name}`: needs at least one breakpoint"
        )));
    }
    if let Some(k) = xs.iter().position(|v| !v.is_finite()) {
        return Err(ModelError::parameter(format!(
            "parameter `{name}`: breakpoint {k} is not finite ({})",
            xs[k]
        )));
    }
    if let Some(k) = xs.windows(2).position(|w| w[1] <= w[0]) {
        return Err(ModelError::parameter(format!(
            "parameter `{name}`: the breakpoints must be strictly increasing, but point {} ({}) \
             is not above point {k} ({})",
            k + 1,
            xs[k + 1],
            xs[k]
        )));
    }
    Ok(())
}

fn check_values(name: &str, axis: &str, n: usize, values: &[f64]) -> Result<(), ModelError> {
    if values.len() != n {
        return Err(ModelError::parameter(format!(
            "parameter `{name}`: {} values, but `{axis}` has {n} breakpoints",
            values.len()
        )));
    }
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        return Err(ModelError::parameter(format!(
            "parameter `{name}`: value {k} is not finite ({})",
            values[k]
        )));
    }
    Ok(())
}

/// A coefficient tabulated against Mach number, linear between breakpoints, held outside.
#[derive(Clone, Debug, PartialEq)]
pub struct MachTable {
    mach: Vec<f64>,
    values: Vec<f64>,
    hint: IntervalHint,
}

impl MachTable {
    /// The table through `(mach[k], values[k])`. `name` (the values' parameter) and `axis`
    /// (the breakpoints' parameter) appear in the error messages.
    pub fn new(name: &str, axis: &str, mach: &[f64], values: &[f64]) -> Result<Self, ModelError> {
        check_breakpoints(axis, mach)?;
        check_values(name, axis, mach.len(), values)?;
        Ok(MachTable {
            mach: mach.to_vec(),
            values: values.to_vec(),
            hint: IntervalHint::default(),
        })
    }

    /// A table with the same value at every breakpoint of `mach` (a constant).
    pub fn constant(axis: &str, mach: &[f64], value: f64) -> Result<Self, ModelError> {
        check_breakpoints(axis, mach)?;
        Ok(MachTable {
            mach: mach.to_vec(),
            values: vec![value; mach.len()],
            hint: IntervalHint::default(),
        })
    }

    /// The Mach breakpoints.
    pub fn mach(&self) -> &[f64] {
        &self.mach
    }

    /// The tabulated values.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The value at Mach `m` (no allocation).
    pub fn eval(&self, m: f64) -> f64 {
        bracket(&self.mach, m, &self.hint).of(&self.values)
    }
}

/// Coefficients tabulated against the same Mach breakpoints, interpolated as [`MachTable`]
/// interpolates each of them (the same values, bit for bit) with one search per evaluation.
#[derive(Clone, Debug, PartialEq)]
pub struct MachColumns<const N: usize> {
    /// The breakpoints, strictly increasing.
    mach: Vec<f64>,
    /// `rows[k][i]`: coefficient `i` at `mach[k]`.
    rows: Vec<[f64; N]>,
    hint: IntervalHint,
}

impl<const N: usize> MachColumns<N> {
    /// The columns `tables`, which must have the same breakpoints (a model error otherwise:
    /// the caller builds them on one Mach axis).
    pub fn new(tables: [&MachTable; N]) -> Result<Self, ModelError> {
        let mach = match tables.first() {
            Some(t) => t.mach.clone(),
            None => return Err(ModelError::model("MachColumns: no tables")),
        };
        if tables.iter().any(|t| t.mach != mach) {
            return Err(ModelError::model(
                "MachColumns: the tables have different Mach breakpoints",
            ));
        }
        let rows = (0..mach.len())
            .map(|k| std::array::from_fn(|i| tables[i].values[k]))
            .collect();
        Ok(MachColumns {
            mach,
            rows,
            hint: IntervalHint::default(),
        })
    }

    /// The value of every coefficient at Mach `m` (no allocation): `tables[i].eval(m)` of the
    /// tables it was built from.
    pub fn eval(&self, m: f64) -> [f64; N] {
        let b = bracket(&self.mach, m, &self.hint);
        let (lo, hi) = (&self.rows[b.lo], &self.rows[b.hi]);
        std::array::from_fn(|i| (1.0 - b.w) * lo[i] + b.w * hi[i])
    }
}

/// A coefficient tabulated against Mach number (rows) and total angle of attack (columns),
/// bilinear between breakpoints, each axis held at its ends.
#[derive(Clone, Debug, PartialEq)]
pub struct MachAlphaTable {
    mach: Vec<f64>,
    alpha: Vec<f64>,
    /// Row-major: `values[i * alpha.len() + j]` at `(mach[i], alpha[j])`.
    values: Vec<f64>,
    mach_hint: IntervalHint,
    alpha_hint: IntervalHint,
}

impl MachAlphaTable {
    /// The table with one row of `alpha.len()` values per Mach breakpoint. `name`, `mach_axis`
    /// and `alpha_axis` are the parameters, for the error messages. The angle unit is the
    /// caller's (the models pass radians).
    pub fn new(
        name: &str,
        mach_axis: &str,
        alpha_axis: &str,
        mach: &[f64],
        alpha: &[f64],
        rows: &[Vec<f64>],
    ) -> Result<Self, ModelError> {
        check_breakpoints(mach_axis, mach)?;
        check_breakpoints(alpha_axis, alpha)?;
        if rows.len() != mach.len() {
            return Err(ModelError::parameter(format!(
                "parameter `{name}`: {} rows, but `{mach_axis}` has {} breakpoints (one row per \
                 Mach number)",
                rows.len(),
                mach.len()
            )));
        }
        let mut values = Vec::with_capacity(mach.len() * alpha.len());
        for (i, row) in rows.iter().enumerate() {
            check_values(&format!("{name}[{i}]"), alpha_axis, alpha.len(), row)?;
            values.extend_from_slice(row);
        }
        Ok(MachAlphaTable {
            mach: mach.to_vec(),
            alpha: alpha.to_vec(),
            values,
            mach_hint: IntervalHint::default(),
            alpha_hint: IntervalHint::default(),
        })
    }

    /// The Mach breakpoints.
    pub fn mach(&self) -> &[f64] {
        &self.mach
    }

    /// The angle-of-attack breakpoints.
    pub fn alpha(&self) -> &[f64] {
        &self.alpha
    }

    /// The tabulated value at breakpoints `(mach[i], alpha[j])`.
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.values[i * self.alpha.len() + j]
    }

    /// The value at Mach `m` and total angle of attack `alpha` (no allocation).
    pub fn eval(&self, m: f64, alpha: f64) -> f64 {
        let bm = bracket(&self.mach, m, &self.mach_hint);
        let ba = bracket(&self.alpha, alpha, &self.alpha_hint);
        let n = self.alpha.len();
        let row = |i: usize| ba.of(&self.values[i * n..(i + 1) * n]);
        (1.0 - bm.w) * row(bm.lo) + bm.w * row(bm.hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rts_plugin_api::ErrorKind;

    fn table() -> MachTable {
        MachTable::new("ca", "mach", &[0.5, 1.0, 2.0], &[0.30, 0.50, 0.40]).unwrap()
    }

    #[test]
    fn breakpoints_are_exact_and_between_is_linear() {
        let t = table();
        // At a breakpoint: (1 - 0) y + 0 y' = y exactly, whichever bracket is chosen.
        assert_eq!(t.eval(0.5), 0.30);
        assert_eq!(t.eval(1.0), 0.50);
        assert_eq!(t.eval(2.0), 0.40);
        // Mach 0.75: halfway between 0.30 and 0.50; Mach 1.25: a quarter from 0.50 to 0.40.
        // w = 0.5 and 0.25 are exact; the sum of two products rounds once or twice: 2 ulp.
        assert!((t.eval(0.75) - 0.40).abs() <= 2.0 * f64::EPSILON * 0.40);
        assert!((t.eval(1.25) - 0.475).abs() <= 2.0 * f64::EPSILON * 0.475);
        // Linear: the midpoint value is the mean of the quarter points.
        let mid = t.eval(1.5);
        let mean = 0.5 * (t.eval(1.25) + t.eval(1.75));
        assert!(
            (mid - mean).abs() <= 4.0 * f64::EPSILON * mid,
            "{mid} {mean}"
        );
    }

    #[test]
    fn ends_are_held() {
        let t = table();
        for m in [-1.0, 0.0, 0.4999, f64::NEG_INFINITY, f64::NAN] {
            assert_eq!(t.eval(m), 0.30, "Mach {m}");
        }
        for m in [2.0000001, 3.0, 25.0, f64::INFINITY] {
            assert_eq!(t.eval(m), 0.40, "Mach {m}");
        }
        // Continuous at the ends: approaching the last point from inside gives its value.
        assert!((t.eval(2.0 - 1e-12) - 0.40).abs() < 1e-12);
    }

    #[test]
    fn one_breakpoint_is_a_constant() {
        let t = MachTable::new("ca", "mach", &[0.0], &[0.7]).unwrap();
        for m in [-1.0, 0.0, 0.3, 10.0, f64::NAN] {
            assert_eq!(t.eval(m), 0.7);
        }
        let c = MachTable::constant("mach", &[0.0, 1.0, 3.0], -2.5).unwrap();
        assert_eq!(c.values(), &[-2.5, -2.5, -2.5]);
        assert_eq!(c.eval(1.7), -2.5);
    }

    /// [`MachColumns`] gives each of its tables' own values bit for bit (one search for all):
    /// between breakpoints, at them, held beyond both ends and at NaN; tables on other
    /// breakpoints are refused.
    #[test]
    fn columns_equal_their_tables_bit_for_bit() {
        let mach = [0.0, 0.5, 0.8, 1.2, 3.0];
        let a = MachTable::new("a", "mach", &mach, &[0.45, 0.45, 0.57, 0.81, 0.49]).unwrap();
        let b = MachTable::new("b", "mach", &mach, &[24.49, 27.97, 39.48, 39.38, 16.84]).unwrap();
        let c = MachTable::constant("mach", &mach, -2.5).unwrap();
        let cols = MachColumns::new([&a, &b, &c]).unwrap();
        let mut ms: Vec<f64> = (0..=400).map(|k| -0.5 + 0.01 * k as f64).collect();
        ms.extend(mach);
        ms.extend([f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300]);
        for m in ms {
            let got = cols.eval(m).map(f64::to_bits);
            let want = [a.eval(m), b.eval(m), c.eval(m)].map(f64::to_bits);
            assert_eq!(got, want, "Mach {m}");
        }
        let one = MachTable::new("one", "mach", &[0.7], &[1.5]).unwrap();
        let single = MachColumns::new([&one]).unwrap();
        for m in [0.0, 0.7, 9.0, f64::NAN] {
            assert_eq!(single.eval(m), [1.5]);
        }
        let other = MachTable::new("d", "mach", &[0.0, 1.0], &[1.0, 2.0]).unwrap();
        assert!(MachColumns::new([&a, &other]).is_err());
    }

    /// The interval of the previous evaluation is only where the next one looks first: tables
    /// read at Mach numbers (and angles) in scrambled order give bit for bit the values of
    /// fresh tables, never evaluated before.
    #[test]
    fn the_previous_interval_never_changes_a_value() {
        let mach = [0.0, 0.5, 0.8, 1.2, 3.0];
        let alpha = [0.0, 0.1, 0.25];
        let values = [0.45, 0.45, 0.57, 0.81, 0.49];
        let rows: Vec<Vec<f64>> = values.iter().map(|&v| vec![v, 1.3 * v, 0.7 * v]).collect();
        let table = || MachTable::new("a", "mach", &mach, &values).unwrap();
        let grid = || MachAlphaTable::new("g", "mach", "alpha", &mach, &alpha, &rows).unwrap();
        let (t, g) = (table(), grid());
        let cols = MachColumns::new([&t]).unwrap();
        let mut points: Vec<(f64, f64)> = (0..200)
            .map(|k| {
                let m = 3.3 * ((37 * k) % 200) as f64 / 200.0 - 0.1;
                (m, 0.3 * ((53 * k) % 200) as f64 / 200.0)
            })
            .collect();
        // Each breakpoint right after a point just below it (in the interval to its left).
        for (&m, &a) in mach.iter().zip(alpha.iter().cycle()) {
            points.extend([(m.next_down(), a.next_down()), (m, a)]);
        }
        for (m, a) in points {
            assert_eq!(t.eval(m).to_bits(), table().eval(m).to_bits(), "Mach {m}");
            assert_eq!(
                cols.eval(m)[0].to_bits(),
                table().eval(m).to_bits(),
                "Mach {m}"
            );
            assert_eq!(
                g.eval(m, a).to_bits(),
                grid().eval(m, a).to_bits(),
                "{m}, {a}"
            );
        }
    }

    fn param_message(r: Result<MachTable, ModelError>) -> String {
        let e = r.unwrap_err();
        assert_eq!(e.kind, ErrorKind::Parameter);
        e.message
    }

    #[test]
    fn malformed_tables_are_parameter_errors_naming_the_parameter() {
        let m = param_message(MachTable::new("ca", "mach", &[0.0, 1.0, 1.0], &[1.0; 3]));
        assert!(
            m.contains("`mach`") && m.contains("strictly increasing"),
            "{m}"
        );
        let m = param_message(MachTable::new("ca", "mach", &[1.0, 0.5], &[1.0; 2]));
        assert!(m.contains("strictly increasing"), "{m}");
        let m = param_message(MachTable::new("ca", "mach", &[], &[]));
        assert!(m.contains("at least one"), "{m}");
        let m = param_message(MachTable::new("ca", "mach", &[0.0, 1.0], &[1.0; 3]));
        assert!(m.contains("`ca`") && m.contains("3 values"), "{m}");
        let m = param_message(MachTable::new(
            "ca",
            "mach",
            &[0.0, f64::INFINITY],
            &[1.0; 2],
        ));
        assert!(m.contains("not finite"), "{m}");
        let m = param_message(MachTable::new("ca", "mach", &[0.0, 1.0], &[1.0, f64::NAN]));
        assert!(m.contains("`ca`") && m.contains("not finite"), "{m}");
    }

    fn table2() -> MachAlphaTable {
        // CN(M, a) at M = 1, 2, 4 and a = 0, 0.1, 0.3 rad.
        MachAlphaTable::new(
            "cn",
            "mach",
            "alpha",
            &[1.0, 2.0, 4.0],
            &[0.0, 0.1, 0.3],
            &[
                vec![0.0, 0.20, 0.80],
                vec![0.0, 0.30, 1.10],
                vec![0.0, 0.25, 0.90],
            ],
        )
        .unwrap()
    }

    #[test]
    fn bilinear_against_a_hand_computation() {
        let t = table2();
        assert_eq!(t.eval(2.0, 0.1), 0.30);
        assert_eq!(t.at(2, 2), 0.90);
        // M = 1.5 (w = 1/2), a = 0.2 (w = 1/2 of [0.1, 0.3]):
        // rows: M=1: 0.5*0.20 + 0.5*0.80 = 0.50; M=2: 0.5*0.30 + 0.5*1.10 = 0.70; mean 0.60.
        // The alpha weight (0.2 - 0.1)/0.2 carries a rounding of 0.2 - 0.1: allow 1e-15.
        assert!((t.eval(1.5, 0.2) - 0.60).abs() < 1e-15);
        // M = 3 (w = 1/2 of [2, 4]), a = 0.05 (w = 1/2 of [0, 0.1]):
        // M=2: 0.15; M=4: 0.125; mean 0.1375.
        assert!((t.eval(3.0, 0.05) - 0.1375).abs() < 1e-15);
        // The order of the two interpolations does not matter (bilinear): M first by hand.
        let (m, a) = (1.3, 0.17);
        let wm = 0.3;
        let wa = (a - 0.1) / 0.2;
        let col = |j: usize| (1.0 - wm) * t.at(0, j) + wm * t.at(1, j);
        let expect = (1.0 - wa) * col(1) + wa * col(2);
        assert!((t.eval(m, a) - expect).abs() < 1e-15);
    }

    #[test]
    fn both_axes_are_held_at_the_edges() {
        let t = table2();
        // alpha beyond 0.3: the last column, still interpolated in Mach.
        assert_eq!(t.eval(2.0, 1.0), 1.10);
        assert!((t.eval(1.5, 2.0) - 0.95).abs() < 1e-15);
        // Mach below the first and above the last: the end rows.
        assert_eq!(t.eval(0.2, 0.1), 0.20);
        assert_eq!(t.eval(9.0, 0.3), 0.90);
        // Both at once: the corner.
        assert_eq!(t.eval(9.0, 3.0), 0.90);
        assert_eq!(t.eval(-1.0, -1.0), 0.0);
    }

    #[test]
    fn malformed_2d_tables_are_parameter_errors() {
        let e = MachAlphaTable::new(
            "cn",
            "mach",
            "alpha",
            &[1.0, 2.0],
            &[0.0, 0.1],
            &[vec![0.0; 2]],
        )
        .unwrap_err();
        assert!(e.message.contains("1 rows"), "{}", e.message);
        let e = MachAlphaTable::new(
            "cn",
            "mach",
            "alpha",
            &[1.0, 2.0],
            &[0.0, 0.1],
            &[vec![0.0; 2], vec![0.0; 3]],
        )
        .unwrap_err();
        assert!(e.message.contains("`cn[1]`"), "{}", e.message);
        let e = MachAlphaTable::new("cn", "mach", "alpha", &[1.0], &[0.1, 0.0], &[vec![0.0; 2]])
            .unwrap_err();
        assert!(e.message.contains("`alpha`"), "{}", e.message);
    }
}
