//! The reference attitude programme: 3-2-1 Euler angles against time, interpolated linearly.
//!
//! # Policy
//! * Times (s, since the controller was first enabled) are finite and strictly increasing;
//!   one point or more (one point: a constant attitude).
//! * Between two points each angle is interpolated linearly (no wrapping: give continuous
//!   angles, e.g. a yaw of 179 then 181 deg rather than -179); its rate is the interval's slope
//!   (the right-hand slope at a point: the interval `[t_i, t_i+1)` containing the time).
//! * Before the first point and from the last point on, the angles are held and the rates are
//!   zero.
//!
//! Evaluation is a binary search: no allocation.

use rts_plugin_api::ModelError;
use serde_json::Value;

/// Reference angles `[yaw, pitch, roll]` (rad) against time (s).
#[derive(Clone, Debug)]
pub struct AttitudeTable {
    time: Vec<f64>,
    angles: Vec<[f64; 3]>,
}

/// The reference at one time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceSample {
    /// `[yaw, pitch, roll]`, rad.
    pub angles: [f64; 3],
    /// Their time derivatives, rad/s.
    pub rates: [f64; 3],
}

impl AttitudeTable {
    /// Build from times (s) and angles `[yaw, pitch, roll]` in **degrees**; errors name
    /// parameter `param`.
    pub fn from_degrees(
        param: &str,
        time: Vec<f64>,
        angles_deg: Vec<[f64; 3]>,
    ) -> Result<Self, ModelError> {
        if time.is_empty() {
            return Err(ModelError::parameter(format!(
                "parameter `{param}`: the table is empty"
            )));
        }
        if time.len() != angles_deg.len() {
            return Err(ModelError::parameter(format!(
                "parameter `{param}`: {} times but {} attitudes",
                time.len(),
                angles_deg.len()
            )));
        }
        for (k, t) in time.iter().enumerate() {
            if !t.is_finite() {
                return Err(ModelError::parameter(format!(
                    "parameter `{param}.time`: point {k} is not finite ({t})"
                )));
            }
            if k > 0 && *t <= time[k - 1] {
                return Err(ModelError::parameter(format!(
                    "parameter `{param}.time`: times must increase strictly, point {k} ({t} s) \
                     follows {} s",
                    time[k - 1]
                )));
            }
        }
        for (k, a) in angles_deg.iter().enumerate() {
            if !a.iter().all(|v| v.is_finite()) {
                return Err(ModelError::parameter(format!(
                    "parameter `{param}.euler321_deg`: point {k} is not finite ({a:?})"
                )));
            }
        }
        let angles = angles_deg
            .iter()
            .map(|a| [a[0].to_radians(), a[1].to_radians(), a[2].to_radians()])
            .collect();
        Ok(AttitudeTable { time, angles })
    }

    /// Parse `{"time": [...], "euler321_deg": [[yaw, pitch, roll], ...]}` (exactly these keys)
    /// from the value of parameter `param`.
    pub fn from_param(param: &str, value: &Value) -> Result<Self, ModelError> {
        let Value::Object(map) = value else {
            return Err(ModelError::parameter(format!(
                "parameter `{param}` must be an object {{\"time\": [...], \"euler321_deg\": \
                 [[yaw, pitch, roll], ...]}}, got {value}"
            )));
        };
        if let Some(other) = map.keys().find(|k| *k != "time" && *k != "euler321_deg") {
            return Err(ModelError::parameter(format!(
                "parameter `{param}`: unknown key `{other}` (it takes `time` and `euler321_deg`)"
            )));
        }
        let get = |key: &str| {
            map.get(key).ok_or_else(|| {
                ModelError::parameter(format!("parameter `{param}`: missing key `{key}`"))
            })
        };
        let time: Vec<f64> = serde_json::from_value(get("time")?.clone())
            .map_err(|e| ModelError::parameter(format!("parameter `{param}.time`: {e}")))?;
        let angles: Vec<[f64; 3]> =
            serde_json::from_value(get("euler321_deg")?.clone()).map_err(|e| {
                ModelError::parameter(format!(
                    "parameter `{param}.euler321_deg`: {e} (each point is [yaw, pitch, roll] \
                     in deg)"
                ))
            })?;
        Self::from_degrees(param, time, angles)
    }

    /// The first point of the programme after host time `t` (s), for a programme started at
    /// host time `t0` (s): the smallest `t0 + time[k] > t` (the rates jump there), `+inf`
    /// after the last. Compared in host time, so that a step landing on it moves on to the
    /// next point.
    pub fn next_point(&self, t0: f64, t: f64) -> f64 {
        let k = self.time.partition_point(|&x| t0 + x <= t);
        self.time.get(k).map_or(f64::INFINITY, |&x| t0 + x)
    }

    /// The reference at time `t` (s; NaN is treated as before the first point).
    pub fn eval(&self, t: f64) -> ReferenceSample {
        let n = self.time.len();
        let hold = |k: usize| ReferenceSample {
            angles: self.angles[k],
            rates: [0.0; 3],
        };
        if t.is_nan() || t < self.time[0] {
            return hold(0);
        }
        if t >= self.time[n - 1] {
            return hold(n - 1);
        }
        // time[i] <= t < time[i + 1]
        let i = self.time.partition_point(|&x| x <= t) - 1;
        let dt = self.time[i + 1] - self.time[i];
        let w = (t - self.time[i]) / dt;
        let (a, b) = (self.angles[i], self.angles[i + 1]);
        let mut s = ReferenceSample {
            angles: [0.0; 3],
            rates: [0.0; 3],
        };
        for k in 0..3 {
            s.angles[k] = a[k] + w * (b[k] - a[k]);
            s.rates[k] = (b[k] - a[k]) / dt;
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn next_point_is_strictly_after_in_host_time() {
        let r = AttitudeTable::from_param(
            "reference",
            &json!({"time": [0.0, 0.1, 20.0],
                    "euler321_deg": [[0, 90, 0], [0, 80, 0], [0, 10, 0]]}),
        )
        .unwrap();
        let t0 = 3.3;
        assert_eq!(r.next_point(t0, 0.0), t0);
        assert_eq!(r.next_point(t0, t0), t0 + 0.1);
        // Landing exactly on a point (the host's clipped step ends at t0 + 0.1 as computed
        // here) moves on to the next one.
        assert_eq!(r.next_point(t0, t0 + 0.1), t0 + 20.0);
        assert_eq!(r.next_point(t0, t0 + 19.0), t0 + 20.0);
        assert_eq!(r.next_point(t0, t0 + 20.0), f64::INFINITY);
    }

    #[test]
    fn interpolates_and_holds() {
        let t = AttitudeTable::from_param(
            "reference",
            &json!({"time": [0.0, 10.0, 20.0],
                    "euler321_deg": [[90.0, 90.0, 0.0], [90.0, 80.0, 0.0], [90.0, 80.0, 10.0]]}),
        )
        .unwrap();
        let deg = |v: f64| v.to_radians();
        let s = t.eval(5.0);
        // 1e-15: one interpolation of O(1) values.
        assert!((s.angles[1] - deg(85.0)).abs() < 1e-15);
        assert!((s.rates[1] - deg(-1.0)).abs() < 1e-17);
        assert_eq!((s.rates[0], s.rates[2]), (0.0, 0.0));
        // right-hand slope at a point
        let s = t.eval(10.0);
        assert_eq!(s.angles, [deg(90.0), deg(80.0), 0.0]);
        assert_eq!(s.rates, [0.0, 0.0, deg(10.0) / 10.0]);
        // held outside
        assert_eq!(t.eval(-1.0).angles, [deg(90.0), deg(90.0), 0.0]);
        assert_eq!(t.eval(-1.0).rates, [0.0; 3]);
        assert_eq!(t.eval(25.0).angles, [deg(90.0), deg(80.0), deg(10.0)]);
        assert_eq!(t.eval(20.0).rates, [0.0; 3]);
        assert_eq!(t.eval(f64::NAN).angles, t.eval(0.0).angles);
        // one point: constant
        let c = AttitudeTable::from_degrees("r", vec![0.0], vec![[1.0, 2.0, 3.0]]).unwrap();
        assert_eq!(c.eval(100.0).rates, [0.0; 3]);
        assert_eq!(c.eval(100.0).angles[2], deg(3.0));
    }

    #[test]
    fn malformed_tables_are_refused() {
        let err = |v: Value, needle: &str| {
            let e = AttitudeTable::from_param("reference", &v).unwrap_err();
            assert!(e.message.contains(needle), "{v}: {}", e.message);
        };
        err(json!([1, 2]), "must be an object");
        err(json!({"time": [0.0]}), "missing key `euler321_deg`");
        err(
            json!({"time": [0.0], "euler321_deg": [[0, 0, 0]], "frame": 1}),
            "unknown key `frame`",
        );
        err(json!({"time": [], "euler321_deg": []}), "empty");
        err(
            json!({"time": [0.0, 1.0], "euler321_deg": [[0, 0, 0]]}),
            "2 times but 1",
        );
        err(
            json!({"time": [0.0, 0.0], "euler321_deg": [[0, 0, 0], [0, 0, 0]]}),
            "increase strictly",
        );
        err(
            json!({"time": [0.0], "euler321_deg": [[0, 0]]}),
            "reference.euler321_deg",
        );
    }
}
