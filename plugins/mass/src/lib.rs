//! rts mass models, exported as the library `mass`:
//!
//! * `constant_mass` ([`constant`]): constant mass, CM station and inertia;
//! * `component_mass` ([`components`]): the vehicle built from components (structure, payload,
//!   propellant fed by the motors' states) composed with the parallel-axis theorem, with
//!   analytic rates;
//! * `tabulated_mass` ([`tabulated`]): mass, CM station and inertia interpolated in each
//!   stage's propellant consumed (as the NESC DAVE-ML inertia model of case 17 does), switched
//!   from stage to stage by named events, with analytic rates.
//!
//! Every kind writes `mass` (kg), `cm_station` (m, frame `station`: measured aft of the nose
//! along the body x axis), `inertia` (kg*m^2, body axes, about the current CM, row-major),
//! `inertia_rate` (kg*m^2/s, body axes) and `cm_station_rate` (m/s, station).

pub mod components;
pub mod constant;
pub mod tabulated;

use rts_plugin_api::Library;

/// The `mass` plugin library: mass properties of a body.
pub static LIBRARY: Library = Library {
    name: "mass",
    version: env!("CARGO_PKG_VERSION"),
    kinds: &[
        constant::CONSTANT_MASS,
        components::COMPONENT_MASS,
        tabulated::TABULATED_MASS,
    ],
};

/// 3x3 tensors as row-major `[f64; 9]`, and their physical validation (creation time only).
pub(crate) mod tensor {
    /// Relative tolerance of the symmetry check (as `constant_mass`).
    pub const SYMMETRY_RTOL: f64 = crate::constant::SYMMETRY_RTOL;
    /// Principal moments below `-EIGEN_RTOL * largest` are negative; a positive-definite
    /// tensor needs its smallest principal moment above `EIGEN_RTOL * largest`.
    pub const EIGEN_RTOL: f64 = 1e-12;
    /// Triangle inequality slack, relative to the trace: a thin disc has I_x = I_y + I_z
    /// exactly, which rounding of the given values may break by a few ulps.
    pub const TRIANGLE_RTOL: f64 = 1e-9;

    /// The diagonal tensor of principal moments `d`.
    pub fn diag(d: [f64; 3]) -> [f64; 9] {
        [d[0], 0.0, 0.0, 0.0, d[1], 0.0, 0.0, 0.0, d[2]]
    }

    /// `a + (b - a) w`, element by element.
    pub fn lerp(a: &[f64; 9], b: &[f64; 9], w: f64) -> [f64; 9] {
        let mut out = [0.0; 9];
        for k in 0..9 {
            out[k] = a[k] + (b[k] - a[k]) * w;
        }
        out
    }

    /// Check that `t` (kg*m^2) can be the inertia tensor of a body: finite, symmetric,
    /// principal moments non-negative (positive if `definite`) and obeying the triangle
    /// inequality I_1 <= I_2 + I_3. The message says what is wrong, without context.
    pub fn check(t: &[f64; 9], definite: bool) -> Result<(), String> {
        if let Some(k) = t.iter().position(|v| !v.is_finite()) {
            return Err(format!("element {k} is not finite ({})", t[k]));
        }
        let scale = t.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
        for (i, j) in [(0, 1), (0, 2), (1, 2)] {
            let (a, b) = (t[3 * i + j], t[3 * j + i]);
            if (a - b).abs() > SYMMETRY_RTOL * scale {
                return Err(format!(
                    "not symmetric: element ({i},{j}) = {a} but ({j},{i}) = {b} kg*m^2"
                ));
            }
        }
        let m = nalgebra::Matrix3::from_row_slice(t);
        let m = (m + m.transpose()) * 0.5;
        let mut e: Vec<f64> = m.symmetric_eigenvalues().iter().copied().collect();
        e.sort_by(f64::total_cmp);
        let (lo, hi) = (e[0], e[2]);
        if definite {
            // Finite: the elements were checked above.
            if lo <= EIGEN_RTOL * hi {
                return Err(format!(
                    "not positive definite: principal moments {e:?} kg*m^2 (the smallest must \
                     exceed {EIGEN_RTOL:e} of the largest)"
                ));
            }
        } else if lo < -EIGEN_RTOL * hi.max(0.0) {
            return Err(format!(
                "not positive semidefinite: principal moments {e:?} kg*m^2"
            ));
        }
        let trace = e[0] + e[1] + e[2];
        if e[2] > e[0] + e[1] + TRIANGLE_RTOL * trace {
            return Err(format!(
                "principal moments {e:?} kg*m^2 break the triangle inequality (the largest, \
                 {}, exceeds the sum of the other two, {}): no body has this inertia",
                e[2],
                e[0] + e[1]
            ));
        }
        Ok(())
    }
}

/// Reading the entries of a list parameter (`components`, `stages`): every error names the
/// entry (by name and index) and the field.
pub(crate) mod entry {
    use rts_plugin_api::ModelError;
    use serde::de::DeserializeOwned;
    use serde_json::{Map, Value};

    /// One object of a list parameter.
    pub struct Entry<'a> {
        /// `component `tank` (components[1])`.
        pub what: String,
        /// Its `name`.
        pub name: String,
        map: &'a Map<String, Value>,
    }

    /// Port-name-safe: non-empty ASCII letters, digits and underscores.
    fn valid_name(name: &str) -> bool {
        !name.is_empty() && name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_')
    }

    impl<'a> Entry<'a> {
        /// Entry `index` of parameter `list` (an `entity` such as "component"), which must
        /// be an object with a valid `name`.
        pub fn new(
            list: &str,
            entity: &str,
            index: usize,
            value: &'a Value,
        ) -> Result<Self, ModelError> {
            let map = value.as_object().ok_or_else(|| {
                ModelError::parameter(format!(
                    "parameter `{list}`: entry {index} must be an object, got {value}"
                ))
            })?;
            let name = match map.get("name") {
                Some(Value::String(s)) if valid_name(s) => s.clone(),
                Some(v) => {
                    return Err(ModelError::parameter(format!(
                        "{entity} {list}[{index}]: field `name` must be a non-empty string of \
                         ASCII letters, digits and underscores, got {v}"
                    )))
                }
                None => {
                    return Err(ModelError::parameter(format!(
                        "{entity} {list}[{index}]: missing required field `name`"
                    )))
                }
            };
            Ok(Entry {
                what: format!("{entity} `{name}` ({list}[{index}])"),
                name,
                map,
            })
        }

        /// An error about field `field` of this entry.
        pub fn error(&self, field: &str, message: impl std::fmt::Display) -> ModelError {
            ModelError::parameter(format!("{}: field `{field}`: {message}", self.what))
        }

        /// Field `field` as a nested object read like an entry: its errors name this entry
        /// and `field` (`stage `s1` (stages[0]): field `table`: field `mass`: ...`).
        pub fn object(&self, field: &str) -> Result<Option<Entry<'a>>, ModelError> {
            match self.map.get(field) {
                None | Some(Value::Null) => Ok(None),
                Some(Value::Object(map)) => Ok(Some(Entry {
                    what: format!("{}: field `{field}`", self.what),
                    name: self.name.clone(),
                    map,
                })),
                Some(v) => Err(self.error(field, format!("must be an object, got {v}"))),
            }
        }

        /// Whether `field` is present (and not null).
        pub fn has(&self, field: &str) -> bool {
            !matches!(self.map.get(field), None | Some(Value::Null))
        }

        /// Refuse fields not in `allowed` (`kind_note` says which kind of entry this is).
        pub fn check_fields(&self, allowed: &[&str], kind_note: &str) -> Result<(), ModelError> {
            if let Some(k) = self.map.keys().find(|k| !allowed.contains(&k.as_str())) {
                return Err(self.error(
                    k,
                    format!(
                        "unknown field for {kind_note} (its fields are: {})",
                        allowed.join(", ")
                    ),
                ));
            }
            Ok(())
        }

        /// The value of `field`, or `None` if absent or null.
        pub fn optional<T: DeserializeOwned>(&self, field: &str) -> Result<Option<T>, ModelError> {
            match self.map.get(field) {
                None | Some(Value::Null) => Ok(None),
                Some(v) => T::deserialize(v)
                    .map(Some)
                    .map_err(|e| self.error(field, format!("{e} (got {v})"))),
            }
        }

        /// The value of `field`, which must be present.
        pub fn required<T: DeserializeOwned>(&self, field: &str) -> Result<T, ModelError> {
            self.optional(field)?
                .ok_or_else(|| self.error(field, "missing (required)"))
        }

        /// A finite number of `unit`, `> 0` if `positive`.
        pub fn number(&self, field: &str, unit: &str, positive: bool) -> Result<f64, ModelError> {
            let v: f64 = self.required(field)?;
            self.check_number(field, v, unit, positive)
        }

        /// Check a number read from `field`.
        pub fn check_number(
            &self,
            field: &str,
            v: f64,
            unit: &str,
            positive: bool,
        ) -> Result<f64, ModelError> {
            if !v.is_finite() || (positive && v <= 0.0) {
                let what = if positive {
                    "a positive finite"
                } else {
                    "a finite"
                };
                return Err(self.error(field, format!("must be {what} number of {unit}, got {v}")));
            }
            Ok(v)
        }

        /// An inertia tensor given either as `diag_field` (3 principal moments) or `full_field`
        /// (9 values row-major), validated by [`crate::tensor::check`]; `None` if neither.
        pub fn inertia(
            &self,
            diag_field: &str,
            full_field: &str,
            definite: bool,
        ) -> Result<Option<[f64; 9]>, ModelError> {
            let diag: Option<[f64; 3]> = self.optional(diag_field)?;
            let full: Option<[f64; 9]> = self.optional(full_field)?;
            let (field, t) = match (diag, full) {
                (Some(_), Some(_)) => {
                    return Err(self.error(
                        full_field,
                        format!("give exactly one of `{diag_field}` and `{full_field}`, not both"),
                    ))
                }
                (None, None) => return Ok(None),
                (Some(d), None) => (diag_field, crate::tensor::diag(d)),
                (None, Some(f)) => (full_field, f),
            };
            crate::tensor::check(&t, definite).map_err(|m| self.error(field, m))?;
            Ok(Some(t))
        }
    }

    /// Refuse a repeated `name` among `entries`.
    pub fn check_unique(entries: &[Entry<'_>]) -> Result<(), ModelError> {
        for (k, e) in entries.iter().enumerate() {
            if let Some(first) = entries[..k].iter().find(|o| o.name == e.name) {
                return Err(e.error(
                    "name",
                    format!("`{}` is already the name of {}", e.name, first.what),
                ));
            }
        }
        Ok(())
    }
}

/// Helpers for the unit tests of the kinds: create, run both call stages, read ports by name.
#[cfg(test)]
pub(crate) mod test_util {
    use rts_plugin_api::decl::{PortRole, INPUT_ROLES, OUTPUT_ROLES};
    use rts_plugin_api::instance::{Instance, StaticInstance};
    use rts_plugin_api::{Buffers, ModelError};

    /// Create `kind` with `params` as the host does.
    pub fn create(kind: &str, params: serde_json::Value) -> Result<StaticInstance, ModelError> {
        rts_plugin_api::testing::create(&super::LIBRARY, kind, params)
    }

    /// The parameter error of creating `kind` with `params` (panics if it is accepted).
    pub fn create_error(kind: &str, params: serde_json::Value) -> ModelError {
        match create(kind, params.clone()) {
            Ok(_) => panic!("{kind} accepted {params}"),
            Err(e) => {
                assert_eq!(e.kind, rts_plugin_api::ErrorKind::Parameter, "{e}");
                e
            }
        }
    }

    /// Offset of port `name` in the buffer of `roles`.
    fn offset(inst: &StaticInstance, roles: &[PortRole], name: &str) -> (usize, usize) {
        let mut off = 0;
        for p in &inst.declaration().ports {
            if roles.contains(&p.role) {
                if p.name == name {
                    return (off, p.size as usize);
                }
                off += p.size as usize;
            }
        }
        panic!("no port `{name}`")
    }

    /// The input buffer with the named scalar inputs set (the others 0).
    pub fn inputs(inst: &StaticInstance, values: &[(&str, f64)]) -> Vec<f64> {
        let mut buf = vec![0.0; inst.declaration().len_of(&INPUT_ROLES)];
        for (name, v) in values {
            buf[offset(inst, &INPUT_ROLES, name).0] = *v;
        }
        buf
    }

    /// The outputs of one evaluation: every call stage in turn, as the host does.
    pub struct Outputs<'a> {
        inst: &'a StaticInstance,
        /// The output buffer.
        pub buf: Vec<f64>,
    }

    impl Outputs<'_> {
        /// The values of output `name`.
        pub fn get(&self, name: &str) -> &[f64] {
            let (o, n) = offset(self.inst, &OUTPUT_ROLES, name);
            &self.buf[o..o + n]
        }
        /// Scalar output `name`.
        pub fn scalar(&self, name: &str) -> f64 {
            self.get(name)[0]
        }
        /// 3x3 output `name`.
        pub fn m3(&self, name: &str) -> [f64; 9] {
            let mut m = [0.0; 9];
            m.copy_from_slice(self.get(name));
            m
        }
    }

    /// Evaluate all call stages at time `t` with the given input buffer.
    pub fn evaluate<'a>(
        inst: &'a StaticInstance,
        t: f64,
        inputs: &[f64],
    ) -> Result<Outputs<'a>, ModelError> {
        let d = inst.declaration();
        let mut buf = vec![f64::NAN; d.len_of(&OUTPUT_ROLES)];
        for stage in 0..d.stages() {
            inst.derivatives(Buffers {
                time: t,
                stage,
                inputs,
                states: &mut [],
                outputs: &mut buf,
                derivatives: &mut [],
            })?;
        }
        Ok(Outputs { inst, buf })
    }

    /// Call `on_event(event)` with the given inputs.
    pub fn on_event(
        inst: &mut StaticInstance,
        event: &str,
        inputs: &[f64],
    ) -> Result<(), ModelError> {
        let mut buf = vec![f64::NAN; inst.declaration().len_of(&OUTPUT_ROLES)];
        inst.on_event(
            event,
            Buffers {
                time: 0.0,
                stage: 0,
                inputs,
                states: &mut [],
                outputs: &mut buf,
                derivatives: &mut [],
            },
        )
    }

    /// Call `initialise` (or `step_accepted` if `accepted`) with the given inputs.
    pub fn check_call(
        inst: &mut StaticInstance,
        inputs: &[f64],
        accepted: bool,
    ) -> Result<(), ModelError> {
        let mut buf = vec![f64::NAN; inst.declaration().len_of(&OUTPUT_ROLES)];
        let b = Buffers {
            time: 0.0,
            stage: 0,
            inputs,
            states: &mut [],
            outputs: &mut buf,
            derivatives: &mut [],
        };
        if accepted {
            inst.step_accepted(b)
        } else {
            inst.initialise(b)
        }
    }

    /// (name, role, size, unit, frame, stage) of every port.
    pub fn signature(inst: &StaticInstance) -> Vec<(String, PortRole, u32, String, String, u32)> {
        rts_plugin_api::testing::port_signature(inst)
    }

    /// Largest |a_k - b_k| over the largest |b_k| (or 1 if all b are 0).
    pub fn rel_err(a: &[f64], b: &[f64]) -> f64 {
        assert_eq!(a.len(), b.len());
        let scale = b.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
        let diff = a
            .iter()
            .zip(b)
            .fold(0.0_f64, |s, (x, y)| s.max((x - y).abs()));
        diff / if scale > 0.0 { scale } else { 1.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What `rts plugins` does: create every kind from its example parameters.
    #[test]
    fn every_kind_creates_from_its_example_params() {
        rts_plugin_api::testing::check_examples(&LIBRARY).unwrap();
        let names: Vec<&str> = LIBRARY.kinds.iter().map(|k| k.name).collect();
        assert_eq!(names, ["constant_mass", "component_mass", "tabulated_mass"]);
    }

    #[test]
    fn tensor_check_accepts_bodies_and_refuses_non_bodies() {
        // Thin disc m = 1, R = 1: (1/2, 1/4, 1/4), triangle inequality with equality.
        tensor::check(&tensor::diag([0.5, 0.25, 0.25]), true).unwrap();
        // A point mass (zero) is semidefinite but not definite.
        tensor::check(&[0.0; 9], false).unwrap();
        assert!(tensor::check(&[0.0; 9], true)
            .unwrap_err()
            .contains("positive definite"));
        // A rod along x: (0, 1, 1) is a body (semidefinite).
        tensor::check(&tensor::diag([0.0, 1.0, 1.0]), false).unwrap();
        assert!(tensor::check(&tensor::diag([3.0, 1.0, 1.0]), true)
            .unwrap_err()
            .contains("triangle"));
        assert!(tensor::check(&tensor::diag([-1.0, 1.0, 1.0]), false)
            .unwrap_err()
            .contains("semidefinite"));
        let asym = [1.0, 0.1, 0.0, 0.2, 1.0, 0.0, 0.0, 0.0, 1.0];
        assert!(tensor::check(&asym, true)
            .unwrap_err()
            .contains("symmetric"));
        // Indefinite although the diagonal is positive: eigenvalues of [[1,2],[2,1]] are 3, -1.
        let indef = [1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        assert!(tensor::check(&indef, false).is_err());
    }
}
