//! Constant mass properties (kind `constant_mass`): mass, centre-of-mass station and inertia
//! tensor about the centre of mass in body axes, with zero inertia and CM-station rates.

use rts_plugin_api::{
    CreateContext, Declarer, Io, IoMut, KindInfo, Model, ModelError, Output, ParamDoc,
};

use rts_plugin_api::params::Params;

/// Relative tolerance of the symmetry check: |I_ij - I_ji| <= SYMMETRY_RTOL * max |I_kl|.
pub const SYMMETRY_RTOL: f64 = 1e-12;

const PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "mass",
        unit: "kg",
        doc: "vehicle mass, > 0 (required)",
    },
    ParamDoc {
        name: "cm_station",
        unit: "m",
        doc: "station of the centre of mass, measured aft of the nose along the body x axis \
              (frame `station`); default 0 (the CM is the station datum)",
    },
    ParamDoc {
        name: "inertia_diag",
        unit: "kg*m^2",
        doc: "principal moments [Ixx, Iyy, Izz] about the centre of mass, body axes, all > 0 \
              (no products of inertia); exactly one of inertia_diag and inertia is required",
    },
    ParamDoc {
        name: "inertia",
        unit: "kg*m^2",
        doc: "full inertia tensor about the centre of mass, body axes, 9 values row-major \
              [Ixx, Ixy, Ixz, Iyx, Iyy, Iyz, Izx, Izy, Izz] with the products of inertia as \
              tensor components (Ixy = -integral of x y dm); symmetric to 1e-12 relative and \
              positive definite; exactly one of inertia_diag and inertia is required",
    },
];

/// The kind `constant_mass`.
pub const CONSTANT_MASS: KindInfo = KindInfo {
    name: "constant_mass",
    doc: "Constant mass (kg), centre-of-mass station (m aft of the nose, default 0) and \
          inertia tensor about the centre of mass (kg*m^2, body axes); the inertia rate and \
          CM-station rate outputs are zero. The inertia is given either as principal moments \
          (inertia_diag) or as a full symmetric positive-definite tensor (inertia, row-major).",
    params: PARAMS,
    example_params: r#"{"mass": 14.5939029, "inertia_diag": [4.8809446, 4.8809446, 4.8809446]}"#,
    create: ConstantMass::create,
};

/// An instance of kind `constant_mass`.
pub struct ConstantMass {
    mass_out: Output,
    cm_station_out: Output,
    inertia_out: Output,
    inertia_rate_out: Output,
    cm_station_rate_out: Output,
    mass: f64,
    cm_station: f64,
    inertia: [f64; 9],
}

/// Check that `inertia` (row-major, kg*m^2) is finite, symmetric and positive definite,
/// naming the parameter `name` and the offending value in the error.
pub(crate) fn check_inertia(name: &str, inertia: &[f64; 9]) -> Result<(), ModelError> {
    if let Some(k) = inertia.iter().position(|v| !v.is_finite()) {
        return Err(ModelError::parameter(format!(
            "parameter `{name}`: element {k} is not finite ({})",
            inertia[k]
        )));
    }
    let m = |i: usize, j: usize| inertia[3 * i + j];
    let scale = inertia.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        if (m(i, j) - m(j, i)).abs() > SYMMETRY_RTOL * scale {
            return Err(ModelError::parameter(format!(
                "parameter `{name}` is not symmetric: element ({i},{j}) = {} but ({j},{i}) = {} \
                 kg*m^2 (allowed difference {SYMMETRY_RTOL:e} of the largest element)",
                m(i, j),
                m(j, i)
            )));
        }
    }
    // Sylvester's criterion: all leading principal minors positive.
    let d1 = m(0, 0);
    let d2 = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0);
    let d3 = m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1))
        - m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0))
        + m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
    for (order, minor) in [(1, d1), (2, d2), (3, d3)] {
        if minor.is_nan() || minor <= 0.0 {
            return Err(ModelError::parameter(format!(
                "parameter `{name}` = {inertia:?} kg*m^2 is not positive definite: its leading \
                 principal minor of order {order} is {minor:e}"
            )));
        }
    }
    Ok(())
}

impl ConstantMass {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p = Params::new(ctx.params, "constant_mass", PARAMS)?;
        d.time_invariant();
        let mass: f64 = p.required("mass")?;
        if !(mass.is_finite() && mass > 0.0) {
            return Err(ModelError::parameter(format!(
                "parameter `mass` must be a positive finite number of kg, got {mass}"
            )));
        }
        let cm_station: f64 = p.optional("cm_station")?.unwrap_or(0.0);
        if !cm_station.is_finite() {
            return Err(ModelError::parameter(format!(
                "parameter `cm_station` must be a finite number of m, got {cm_station}"
            )));
        }
        let diag: Option<[f64; 3]> = p.optional("inertia_diag")?;
        let full: Option<[f64; 9]> = p.optional("inertia")?;
        let inertia = match (diag, full) {
            (Some(_), Some(_)) => {
                return Err(ModelError::parameter(
                    "give exactly one of the parameters `inertia_diag` and `inertia`, not both",
                ))
            }
            (None, None) => {
                return Err(ModelError::parameter(
                    "missing the inertia: give `inertia_diag` [Ixx, Iyy, Izz] or `inertia` \
                     (9 values, row-major), in kg*m^2",
                ))
            }
            (Some(diag), None) => {
                let i = [diag[0], 0.0, 0.0, 0.0, diag[1], 0.0, 0.0, 0.0, diag[2]];
                check_inertia("inertia_diag", &i)?;
                i
            }
            (None, Some(full)) => {
                check_inertia("inertia", &full)?;
                full
            }
        };

        let mass_out = d.output("mass", "kg", "vehicle mass, kg");
        let cm_station_out = d
            .port(
                "cm_station",
                1,
                "m",
                "station",
                "station of the centre of mass, m aft of the nose along the body x axis",
            )
            .output();
        let inertia_out = d
            .port(
                "inertia",
                9,
                "kg*m^2",
                "body",
                "inertia tensor about the centre of mass, body axes, row-major, kg*m^2",
            )
            .output();
        let inertia_rate_out = d
            .port(
                "inertia_rate",
                9,
                "kg*m^2/s",
                "body",
                "time derivative of the inertia tensor in body axes, row-major (zero), kg*m^2/s",
            )
            .output();
        let cm_station_rate_out = d
            .port(
                "cm_station_rate",
                1,
                "m/s",
                "station",
                "time derivative of the centre-of-mass station (zero), m/s",
            )
            .output();
        Ok(Box::new(ConstantMass {
            mass_out,
            cm_station_out,
            inertia_out,
            inertia_rate_out,
            cm_station_rate_out,
            mass,
            cm_station,
            inertia,
        }))
    }

    fn write(&self, set: &mut impl FnMut(Output, &[f64])) {
        set(self.mass_out, &[self.mass]);
        set(self.cm_station_out, &[self.cm_station]);
        set(self.inertia_out, &self.inertia);
        set(self.inertia_rate_out, &[0.0; 9]);
        set(self.cm_station_rate_out, &[0.0]);
    }
}

impl Model for ConstantMass {
    fn initialise(&mut self, io: &mut IoMut<'_>) -> Result<(), ModelError> {
        // The values never change: make them visible from the start.
        self.write(&mut |h, v| io.set(h, v));
        Ok(())
    }

    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        self.write(&mut |h, v| io.set(h, v));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LIBRARY;
    use rts_plugin_api::decl::PortRole;
    use rts_plugin_api::instance::{Instance, StaticInstance};
    use rts_plugin_api::{Buffers, ErrorKind};
    use serde_json::json;

    fn create(params: serde_json::Value) -> Result<StaticInstance, ModelError> {
        rts_plugin_api::testing::create(&LIBRARY, "constant_mass", params)
    }

    /// mass (1), cm_station (1), inertia (9), inertia_rate (9), cm_station_rate (1).
    fn evaluate(inst: &StaticInstance) -> [f64; 21] {
        let mut outputs = [f64::NAN; 21];
        inst.derivatives(Buffers {
            time: 1.0,
            stage: 0,
            inputs: &[],
            states: &mut [],
            outputs: &mut outputs,
            derivatives: &mut [],
        })
        .unwrap();
        outputs
    }

    fn parameter_error(params: serde_json::Value, needle: &str) {
        let err = create(params.clone()).err().unwrap();
        assert_eq!(err.kind, ErrorKind::Parameter, "{params}");
        assert!(err.message.contains(needle), "{params}: {}", err.message);
    }

    #[test]
    fn ports_follow_the_contract() {
        let inst = create(json!({"mass": 1.0, "inertia_diag": [1.0, 2.0, 3.0]})).unwrap();
        let got = rts_plugin_api::testing::port_table(&inst);
        use PortRole::Output as O;
        assert_eq!(
            got,
            vec![
                ("mass", O, 1, "kg", "none", 0),
                ("cm_station", O, 1, "m", "station", 0),
                ("inertia", O, 9, "kg*m^2", "body", 0),
                ("inertia_rate", O, 9, "kg*m^2/s", "body", 0),
                ("cm_station_rate", O, 1, "m/s", "station", 0),
            ]
        );
    }

    /// NESC brick (slug, slug ft^2 converted): values pass through exactly.
    #[test]
    fn outputs_are_the_parameters() {
        let inst = create(json!({
            "mass": 2.267961850,
            "inertia_diag": [0.002568217, 0.008421012, 0.009754656]
        }))
        .unwrap();
        let out = evaluate(&inst);
        assert_eq!(out[0], 2.267961850);
        // cm_station defaults to 0 (the datum), its rate is 0.
        assert_eq!(out[1], 0.0);
        assert_eq!(out[20], 0.0);
        assert_eq!(
            out[2..11],
            [
                0.002568217,
                0.0,
                0.0,
                0.0,
                0.008421012,
                0.0,
                0.0,
                0.0,
                0.009754656
            ]
        );
        assert_eq!(out[11..20], [0.0; 9]);

        let full = [10.0, -1.0, 0.5, -1.0, 20.0, 0.25, 0.5, 0.25, 30.0];
        let inst = create(json!({"mass": 5.0, "cm_station": 3.25, "inertia": full})).unwrap();
        let out = evaluate(&inst);
        assert_eq!(out[0], 5.0);
        assert_eq!(out[1], 3.25);
        assert_eq!(out[2..11], full);
        assert_eq!(out[20], 0.0);
    }

    #[test]
    fn rejects_bad_cm_station() {
        parameter_error(
            json!({"mass": 1.0, "cm_station": "nose", "inertia_diag": [1, 1, 1]}),
            "`cm_station`",
        );
        // A list is not a station.
        parameter_error(
            json!({"mass": 1.0, "cm_station": [1.0], "inertia_diag": [1, 1, 1]}),
            "`cm_station`",
        );
    }

    #[test]
    fn rejects_bad_mass() {
        for m in [0.0, -1.0] {
            parameter_error(json!({"mass": m, "inertia_diag": [1, 1, 1]}), "`mass`");
        }
        parameter_error(json!({"inertia_diag": [1, 1, 1]}), "`mass`");
        parameter_error(
            json!({"mass": "heavy", "inertia_diag": [1, 1, 1]}),
            "`mass`",
        );
        parameter_error(
            json!({"mass": 1, "inertia_diag": [1, 1, null]}),
            "`inertia_diag`",
        );
    }

    #[test]
    fn needs_exactly_one_inertia() {
        parameter_error(json!({"mass": 1.0}), "inertia_diag");
        parameter_error(
            json!({"mass": 1.0, "inertia_diag": [1, 1, 1], "inertia": [1, 0, 0, 0, 1, 0, 0, 0, 1]}),
            "exactly one",
        );
        parameter_error(
            json!({"mass": 1.0, "inertia_diag": [1, 1]}),
            "`inertia_diag`",
        );
        parameter_error(
            json!({"mass": 1.0, "inertia": [1, 0, 0, 0, 1, 0, 0, 0]}),
            "`inertia`",
        );
        parameter_error(
            json!({"mass": 1.0, "inertia_diag": [1, 1, 1], "cg": [0, 0, 0]}),
            "unknown parameter `cg`",
        );
    }

    #[test]
    fn rejects_non_positive_definite_inertia() {
        // Diagonal with a zero or negative moment.
        parameter_error(json!({"mass": 1.0, "inertia_diag": [1, 0, 1]}), "order 2");
        parameter_error(json!({"mass": 1.0, "inertia_diag": [-1, 1, 1]}), "order 1");
        // Symmetric, positive diagonal, but indefinite: eigenvalues of [[1,2],[2,1]] are 3, -1.
        parameter_error(
            json!({"mass": 1.0, "inertia": [1, 2, 0, 2, 1, 0, 0, 0, 1]}),
            "not positive definite",
        );
        // Positive first two minors, singular 3x3 (third row = first + second).
        parameter_error(
            json!({"mass": 1.0, "inertia": [2, 1, 3, 1, 2, 3, 3, 3, 6]}),
            "order 3",
        );
    }

    #[test]
    fn rejects_asymmetric_inertia_beyond_1e_12() {
        parameter_error(
            json!({"mass": 1.0, "inertia": [10, 1, 0, 1.001, 10, 0, 0, 0, 10]}),
            "not symmetric",
        );
        // 1e-13 of the largest element: accepted.
        create(json!({"mass": 1.0, "inertia": [10, 1, 0, 1.000000000001, 10, 0, 0, 0, 10]}))
            .unwrap();
    }
}
