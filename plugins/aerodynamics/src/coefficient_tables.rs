//! Non-linear axisymmetric aerodynamics from tables against Mach number and total angle of
//! attack (kind `coefficient_tables`).
//!
//! The body-axis coefficients `CA(M, alpha_T)`, `CN(M, alpha_T)` and the moment coefficient
//! `Cm(M, alpha_T)` about the fixed `moment_reference_station` are interpolated bilinearly in
//! [`MachAlphaTable`]s (each axis held at its ends) and applied axially symmetrically, exactly
//! as [`crate::linear_axisymmetric`] applies its linear coefficients (see that module for the
//! air data, the axes and the signs): axial force `-qbar S CA` along x; normal force
//! `qbar S CN` against the crossflow; moment `qbar S [d Cm + (x_cm - x_ref) CN]` about
//! `m = (0, e_z, -e_y)` about the current centre of mass, so that `Cm < 0` for
//! `alpha_T > 0` is restoring about `x_ref`; optional roll and pitch/yaw damping and fin-cant
//! forcing tabulated against Mach. With `CN = CN_alpha(M) alpha_T` and
//! `Cm = Cm_alpha(M) alpha_T` the model is the linear model's `cm_alpha` form.
//!
//! Axial symmetry requires that an axisymmetric body has no normal force and no moment at
//! zero incidence (the direction of the normal force is undefined there): the angle
//! breakpoints must start at 0 and the `cn` and `cm` tables must be 0 in that column, which
//! also makes the loads continuous through `alpha_T = 0`.

use rts_plugin_api::params::Params;
use rts_plugin_api::{CreateContext, Declarer, Io, KindInfo, Model, ModelError, ParamDoc};

use crate::linear_axisymmetric::{
    crossflow, fin_cant, finite, loads, positive, power_on, write, AirInputs, Coefficients,
    Geometry, LoadOutputs, DEFAULT_MIN_AIRSPEED,
};
use crate::mach_table::{MachAlphaTable, MachTable};

const PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "reference_area",
        unit: "m^2",
        doc: "reference area S, > 0 (required)",
    },
    ParamDoc {
        name: "reference_length",
        unit: "m",
        doc: "reference length d (the diameter) of the moments and non-dimensional rates, > 0 \
              (required)",
    },
    ParamDoc {
        name: "moment_reference_station",
        unit: "m",
        doc: "station x_ref (aft of the nose) about which `cm` is given (required)",
    },
    ParamDoc {
        name: "mach",
        unit: "1",
        doc: "Mach breakpoints (table rows), finite, strictly increasing, at least one; \
              bilinear interpolation, ends held (required)",
    },
    ParamDoc {
        name: "total_angle_of_attack_deg",
        unit: "deg",
        doc: "total angle of attack breakpoints (table columns), strictly increasing from \
              exactly 0 to at most 180, at least two; ends held (required)",
    },
    ParamDoc {
        name: "ca",
        unit: "1",
        doc: "axial force coefficient CA, motor off: one row per Mach breakpoint, one value \
              per angle breakpoint (required)",
    },
    ParamDoc {
        name: "ca_power_on",
        unit: "1",
        doc: "axial force coefficient CA, motor burning, same shape as ca (default: ca)",
    },
    ParamDoc {
        name: "power",
        unit: "1",
        doc: "\"off\" (default) or \"on\": which CA table this instance uses; a flight model \
              enables a power-on instance in burn phases and a power-off one in coast phases",
    },
    ParamDoc {
        name: "cn",
        unit: "1",
        doc: "normal force coefficient CN (force against the crossflow), same shape as ca, 0 \
              at zero angle (required)",
    },
    ParamDoc {
        name: "cm",
        unit: "1",
        doc: "moment coefficient about moment_reference_station in the crossflow plane \
              (negative: restoring), same shape as ca, 0 at zero angle (required)",
    },
    ParamDoc {
        name: "cm_q",
        unit: "1/rad",
        doc: "pitch damping derivative dCm/d(q d / 2V), also the yaw damping dCn/d(r d / 2V), \
              about the current CM, one value per Mach breakpoint (default 0)",
    },
    ParamDoc {
        name: "cl_p",
        unit: "1/rad",
        doc: "roll damping derivative dCl/d(p d / 2V), one value per Mach breakpoint \
              (default 0)",
    },
    ParamDoc {
        name: "cl_delta",
        unit: "1/rad",
        doc: "fin-cant roll forcing dCl/d(delta_fin), one value per Mach breakpoint; needs \
              fin_cant_deg (default: no forcing)",
    },
    ParamDoc {
        name: "fin_cant_deg",
        unit: "deg",
        doc: "fin cant angle delta_fin, |delta| < 90; positive cl_delta * delta gives a \
              positive rolling moment about +x; required with cl_delta, refused without",
    },
    ParamDoc {
        name: "min_airspeed",
        unit: "m/s",
        doc: "floor of V in the non-dimensional rates p d / 2V, q d / 2V, r d / 2V (not in \
              qbar), > 0 (default 0.1)",
    },
];

/// The kind `coefficient_tables`.
pub const COEFFICIENT_TABLES: KindInfo = KindInfo {
    name: "coefficient_tables",
    doc: "Non-linear axisymmetric aerodynamics: body-axis CA, CN and Cm (about \
          moment_reference_station) tabulated vs Mach and total angle of attack alpha_T = \
          atan2(hypot(v, w), u) of the air-relative velocity (bilinear, ends held). Axial \
          force -qbar S CA along x, normal force qbar S CN against the crossflow (v, w), \
          moment qbar S (d Cm + (x_cm - x_ref) CN) in the crossflow plane about the current \
          CM (cm_station input); optional roll and pitch/yaw damping and fin-cant forcing vs \
          Mach as in linear_axisymmetric. Reads the air data of an air_data model.",
    params: PARAMS,
    example_params: r#"{"reference_area": 7.0, "reference_length": 3.0,
        "moment_reference_station": 16.91879,
        "mach": [0.0, 1.0, 3.0], "total_angle_of_attack_deg": [0.0, 4.0, 10.0],
        "ca": [[0.21, 0.25, 0.48], [0.30, 0.34, 0.60], [0.20, 0.23, 0.40]],
        "cn": [[0.0, 0.49, 1.6], [0.0, 0.55, 1.7], [0.0, 0.45, 1.4]],
        "cm": [[0.0, -0.12, -0.30], [0.0, -0.14, -0.35], [0.0, -0.11, -0.28]],
        "cm_q": [-2.0, -2.5, -1.5], "cl_p": [-0.1, -0.1, -0.05]}"#,
    create: CoefficientTables::create,
};

/// An instance of kind `coefficient_tables`.
pub struct CoefficientTables {
    inputs: AirInputs,
    outputs: LoadOutputs,
    geometry: Geometry,
    x_ref: f64,
    ca: MachAlphaTable,
    cn: MachAlphaTable,
    cm: MachAlphaTable,
    /// The first non-zero angle breakpoint, rad: CP at zero angle from the first interval.
    alpha_1: f64,
    cm_q: MachTable,
    cl_p: MachTable,
    cl_delta: MachTable,
    fin_cant: f64,
}

const ALPHA: &str = "total_angle_of_attack_deg";

impl CoefficientTables {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p = Params::new(ctx.params, "coefficient_tables", PARAMS)?;
        let geometry = Geometry {
            area: positive("reference_area", "m^2", p.required("reference_area")?)?,
            length: positive("reference_length", "m", p.required("reference_length")?)?,
            min_airspeed: positive(
                "min_airspeed",
                "m/s",
                p.optional("min_airspeed")?.unwrap_or(DEFAULT_MIN_AIRSPEED),
            )?,
        };
        let x_ref = finite(
            "moment_reference_station",
            "m",
            p.required("moment_reference_station")?,
        )?;
        let mach: Vec<f64> = p.required("mach")?;
        let alpha_deg: Vec<f64> = p.required(ALPHA)?;
        crate::mach_table::check_breakpoints(ALPHA, &alpha_deg)?;
        if alpha_deg.len() < 2 || alpha_deg[0] != 0.0 || alpha_deg[alpha_deg.len() - 1] > 180.0 {
            return Err(ModelError::parameter(format!(
                "parameter `{ALPHA}` must have at least two breakpoints, the first exactly 0 and \
                 the last at most 180 deg, got {alpha_deg:?}"
            )));
        }
        let alpha: Vec<f64> = alpha_deg.iter().map(|a| a.to_radians()).collect();
        let table2 = |name: &str| -> Result<Option<MachAlphaTable>, ModelError> {
            match p.optional::<Vec<Vec<f64>>>(name)? {
                Some(rows) => {
                    MachAlphaTable::new(name, "mach", ALPHA, &mach, &alpha, &rows).map(Some)
                }
                None => Ok(None),
            }
        };
        let required2 = |name: &str| -> Result<MachAlphaTable, ModelError> {
            table2(name)?.ok_or_else(|| {
                ModelError::parameter(format!(
                    "missing required parameter `{name}` (one row per `mach` breakpoint, one \
                     value per `{ALPHA}` breakpoint)"
                ))
            })
        };
        let ca_off = required2("ca")?;
        let ca_on = table2("ca_power_on")?;
        let ca = if power_on(&p)? {
            ca_on.unwrap_or(ca_off)
        } else {
            ca_off
        };
        let cn = required2("cn")?;
        let cm = required2("cm")?;
        for (name, t) in [("cn", &cn), ("cm", &cm)] {
            if let Some(i) = (0..mach.len()).find(|&i| t.at(i, 0) != 0.0) {
                return Err(ModelError::parameter(format!(
                    "parameter `{name}`: row {i} (Mach {}) has {} at zero total angle of attack; \
                     an axisymmetric body has no normal force or moment there (its direction \
                     would be undefined), so that column must be 0",
                    mach[i],
                    t.at(i, 0)
                )));
            }
        }
        let table1 = |name: &str| -> Result<MachTable, ModelError> {
            match p.optional::<Vec<f64>>(name)? {
                Some(values) => MachTable::new(name, "mach", &mach, &values),
                None => MachTable::constant("mach", &mach, 0.0),
            }
        };
        let cm_q = table1("cm_q")?;
        let cl_p = table1("cl_p")?;
        let has_cl_delta = p.optional::<serde_json::Value>("cl_delta")?.is_some();
        let cl_delta = table1("cl_delta")?;
        let fin_cant = fin_cant(&p, has_cl_delta)?;

        let inputs = AirInputs::declare(d);
        let outputs = LoadOutputs::declare(d);
        Ok(Box::new(CoefficientTables {
            inputs,
            outputs,
            geometry,
            x_ref,
            ca,
            cn,
            cm,
            alpha_1: alpha[1],
            cm_q,
            cl_p,
            cl_delta,
            fin_cant,
        }))
    }
}

impl Model for CoefficientTables {
    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let flow = self.inputs.read(io)?;
        let m = flow.mach;
        let (alpha_t, e_y, e_z) = crossflow(flow.v);
        let c = Coefficients {
            ca: self.ca.eval(m, alpha_t),
            cn: self.cn.eval(m, alpha_t),
            cm: self.cm.eval(m, alpha_t),
            x_ref: self.x_ref,
            cm_q: self.cm_q.eval(m),
            cl_p: self.cl_p.eval(m),
            cl_0: self.cl_delta.eval(m) * self.fin_cant,
        };
        // CP station x_ref - d Cm / CN. Where CN = 0 (alpha_T = 0), its limit: in the first
        // angle interval CN and Cm are both proportional to alpha_T (both 0 at 0), so their
        // ratio there is that at the interval's end. x_ref when CN vanishes there too.
        let (cn, cm) = if c.cn != 0.0 {
            (c.cn, c.cm)
        } else {
            (self.cn.eval(m, self.alpha_1), self.cm.eval(m, self.alpha_1))
        };
        let cp = if cn != 0.0 {
            self.x_ref - self.geometry.length * cm / cn
        } else {
            self.x_ref
        };
        let (force, moment) = loads(&self.geometry, &flow, &c, e_y, e_z);
        write(io, &self.outputs, &force, &moment, &c, cp);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::linear_axisymmetric::tests::{close, eval, hand_params, linear, with, without, In};
    use crate::LIBRARY;
    use rts_plugin_api::instance::Instance;
    use rts_plugin_api::instance::StaticInstance;
    use rts_plugin_api::testing::create;
    use rts_plugin_api::{ErrorKind, ModelError};
    use serde_json::{json, Value};

    fn tables(params: Value) -> Result<StaticInstance, ModelError> {
        create(&LIBRARY, "coefficient_tables", params)
    }

    /// S = 1, d = 2, x_ref = 10; Mach 1 and 2; angles 0, 4, 8 deg.
    fn hand() -> Value {
        json!({
            "reference_area": 1.0, "reference_length": 2.0, "moment_reference_station": 10.0,
            "mach": [1.0, 2.0], "total_angle_of_attack_deg": [0.0, 4.0, 8.0],
            "ca": [[0.30, 0.32, 0.40], [0.20, 0.24, 0.30]],
            "cn": [[0.0, 0.10, 0.30], [0.0, 0.20, 0.50]],
            "cm": [[0.0, -0.20, -0.50], [0.0, -0.30, -0.90]]
        })
    }

    #[test]
    fn same_ports_as_the_linear_model() {
        let t = tables(hand()).unwrap();
        let l = linear(hand_params()).unwrap();
        assert_eq!(t.declaration().ports, l.declaration().ports);
    }

    /// Mach 1.25 (w = 1/4), alpha_T = 6 deg (w = 1/2 of [4, 8] deg), qbar 1000 Pa, CM at 9 m:
    /// CA = 0.75 (0.36) + 0.25 (0.27) = 0.3375; CN = 0.75 (0.2) + 0.25 (0.35) = 0.2375;
    /// Cm = 0.75 (-0.35) + 0.25 (-0.6) = -0.4125. qS = 1000 N, qSd = 2000 N m:
    /// F_x = -337.5 N, F_z = -237.5 N, M_y = 2000 (-0.4125) + (9 - 10)(237.5) = -1062.5 N m,
    /// x_cp = 10 - 2 (-0.4125) / 0.2375 = 13.473684210526315 m.
    /// The angle weight carries the rounding of 6 deg -> rad -> atan2 (a few 1e-16): 1e-12
    /// relative is far below the 1e-3 a wrong weight or sign would make.
    #[test]
    fn bilinear_loads_match_a_hand_computation() {
        let inst = tables(hand()).unwrap();
        let o = eval(
            &inst,
            In::at(300.0, 6f64.to_radians(), 0.0, 1000.0, 1.25, 9.0),
        );
        close(&o.f, &[-337.5, 0.0, -237.5], 1e-12, "F");
        close(&o.m, &[0.0, -1062.5, 0.0], 1e-12, "M");
        close(
            &[o.ca, o.cn, o.cp],
            &[0.3375, 0.2375, 13.473_684_210_526_315],
            1e-12,
            "coefficients",
        );
        // Beyond the last angle (12 deg > 8 deg): the 8 deg column, still bilinear in Mach:
        // CA 0.375, CN 0.35, Cm -0.6; M_y = -1200 - 350 = -1550.
        let o = eval(
            &inst,
            In::at(300.0, 12f64.to_radians(), 0.0, 1000.0, 1.25, 9.0),
        );
        close(&[o.ca, o.cn], &[0.375, 0.35], 1e-14, "held");
        close(&o.m, &[0.0, -1550.0, 0.0], 1e-12, "held M");
        // Beyond the last Mach: the Mach-2 row.
        let o = eval(
            &inst,
            In::at(300.0, 4f64.to_radians(), 0.0, 1000.0, 6.0, 9.0),
        );
        close(&[o.ca, o.cn], &[0.24, 0.20], 1e-12, "held Mach");
    }

    #[test]
    fn zero_angle_of_attack_gives_pure_axial_force_and_the_limit_cp() {
        let inst = tables(hand()).unwrap();
        let o = eval(&inst, In::at(300.0, 0.0, 0.0, 1000.0, 1.25, 9.0));
        // CA(1.25, 0) = 0.75 * 0.30 + 0.25 * 0.20 = 0.275.
        close(&o.f, &[-275.0, 0.0, 0.0], 1e-14, "F");
        assert_eq!([o.f[1], o.f[2]], [0.0, 0.0]);
        assert_eq!(o.m, [0.0; 3]);
        assert_eq!(o.cn, 0.0);
        // CP limit from the first interval: CN(1.25, 4 deg) = 0.125, Cm = -0.225:
        // 10 + 2 (0.225) / 0.125 = 13.6 m, the same as at 2 deg (ratio constant there).
        close(&[o.cp], &[13.6], 1e-13, "cp at 0");
        let o2 = eval(
            &inst,
            In::at(300.0, 2f64.to_radians(), 1.0, 1000.0, 1.25, 9.0),
        );
        close(&[o2.cp], &[13.6], 1e-12, "cp at 2 deg");
    }

    /// Tables linear in alpha_T, CA(M), CN_alpha(M) alpha_T, Cm_alpha(M) alpha_T, give the
    /// linear model (cm_alpha form) at any Mach and any angle inside the table: bilinear
    /// interpolation of a(M_i) alpha_j is a(M) alpha_T exactly, up to rounding.
    #[test]
    fn linear_tables_reproduce_the_linear_model() {
        let mach = [0.5, 1.0, 2.0];
        let ca = [0.30, 0.50, 0.40];
        let cn_alpha = [2.0, 2.4, 2.8];
        let cm_alpha = [-2.0, -4.8, -11.2];
        let alpha_deg = [0.0, 5.0, 10.0, 20.0];
        let row =
            |k: f64| -> Vec<f64> { alpha_deg.iter().map(|a: &f64| k * a.to_radians()).collect() };
        let table = tables(json!({
            "reference_area": 0.2, "reference_length": 0.5, "moment_reference_station": 4.5,
            "mach": mach, "total_angle_of_attack_deg": alpha_deg,
            "ca": ca.iter().map(|&c| vec![c; 4]).collect::<Vec<_>>(),
            "cn": cn_alpha.iter().map(|&k| row(k)).collect::<Vec<_>>(),
            "cm": cm_alpha.iter().map(|&k| row(k)).collect::<Vec<_>>(),
            "cm_q": [-10.0, -20.0, -30.0], "cl_p": [-0.1, -0.2, -0.3],
            "cl_delta": [0.02, 0.04, 0.03], "fin_cant_deg": 1.0
        }))
        .unwrap();
        let lin = linear(with(
            with(
                without(hand_params(), "cp_station"),
                "cm_alpha",
                json!(cm_alpha),
            ),
            "moment_reference_station",
            json!(4.5),
        ))
        .unwrap();
        let mut n = 0;
        for m in [0.2, 0.5, 0.77, 1.0, 1.5, 2.0, 4.0] {
            for (alpha_t, phi) in [
                (0.0, 0.0),
                (0.01, 0.3),
                (0.1, -1.2),
                (0.3, 2.0),
                (0.34, 3.0),
            ] {
                for x_cm in [3.0, 6.0] {
                    let mut i = In::at(450.0, alpha_t, phi, 2.5e4, m, x_cm);
                    i.rate = [4.0, -0.3, 0.2];
                    let (a, b) = (eval(&lin, i), eval(&table, i));
                    // Loads up to ~5000 N and N m; the two differ by the rounding of the
                    // interpolation (a few 1e-16 relative of each term).
                    let scale = 2.5e4 * 0.2 * 11.2 * 0.34;
                    for k in 0..3 {
                        assert!((b.f[k] - a.f[k]).abs() <= 1e-12 * scale, "F {m} {alpha_t}");
                        assert!((b.m[k] - a.m[k]).abs() <= 1e-12 * scale, "M {m} {alpha_t}");
                    }
                    close(&[b.ca, b.cn], &[a.ca, a.cn], 1e-13, "coefficients");
                    // The CP is the linear model's wherever CN != 0, and its limit at 0.
                    close(&[b.cp], &[a.cp], 1e-12, "cp");
                    n += 1;
                }
            }
        }
        assert_eq!(n, 70);
    }

    /// Sideslip only: the force is along -y (against v > 0) and the moment about z; and the
    /// moment is restoring when Cm < 0 with the CM at the reference.
    #[test]
    fn crossflow_direction_with_sideslip_only() {
        let inst = tables(hand()).unwrap();
        let i = In::at(
            300.0,
            6f64.to_radians(),
            std::f64::consts::FRAC_PI_2,
            1000.0,
            1.25,
            10.0,
        );
        let i = In {
            v: [i.v[0], i.v[1], 0.0],
            ..i
        };
        let o = eval(&inst, i);
        close(&o.f, &[-337.5, -237.5, 0.0], 1e-12, "F");
        // M = qSd Cm m, m = (0, e_z, -e_y) = (0, 0, -1): M_z = -2000 (-0.4125) = 825 > 0.
        close(&o.m, &[0.0, 0.0, 825.0], 1e-12, "M");
        assert_eq!((o.f[2], o.m[1]), (0.0, 0.0));
    }

    fn parameter_error(params: Value, needle: &str) {
        let e = tables(params.clone()).err().unwrap();
        assert_eq!(e.kind, ErrorKind::Parameter, "{params}");
        assert!(e.message.contains(needle), "{params}: {}", e.message);
    }

    #[test]
    fn parameters_are_validated() {
        let w = |k: &str, v: Value| with(hand(), k, v);
        parameter_error(
            w("cn", json!([[0.01, 0.1, 0.3], [0.0, 0.2, 0.5]])),
            "zero total angle of attack",
        );
        parameter_error(w("cm", json!([[0.0, 0.1, 0.3], [0.1, 0.2, 0.5]])), "row 1");
        parameter_error(
            w("total_angle_of_attack_deg", json!([1.0, 4.0, 8.0])),
            "first exactly 0",
        );
        parameter_error(w("total_angle_of_attack_deg", json!([0.0])), "at least two");
        parameter_error(
            w("total_angle_of_attack_deg", json!([0.0, 90.0, 190.0])),
            "180",
        );
        parameter_error(
            w("total_angle_of_attack_deg", json!([0.0, 8.0, 4.0])),
            "strictly",
        );
        parameter_error(w("ca", json!([[0.3, 0.3, 0.4]])), "1 rows");
        parameter_error(w("ca", json!([[0.3, 0.3], [0.2, 0.2]])), "`ca[0]`");
        parameter_error(without(hand(), "cm"), "`cm`");
        parameter_error(
            without(hand(), "moment_reference_station"),
            "`moment_reference_station`",
        );
        parameter_error(w("cm_q", json!([1.0])), "`cm_q`");
        parameter_error(w("cl_delta", json!([1.0, 1.0])), "`fin_cant_deg`");
        parameter_error(w("power", json!("maybe")), "`power`");
        parameter_error(
            w("cp_station", json!([1.0, 1.0])),
            "unknown parameter `cp_station`",
        );
        tables(w("ca_power_on", json!([[0.2, 0.2, 0.3], [0.1, 0.1, 0.2]]))).unwrap();
    }

    #[test]
    fn power_on_table() {
        let on = tables(with(
            with(
                hand(),
                "ca_power_on",
                json!([[0.2, 0.2, 0.3], [0.1, 0.1, 0.2]]),
            ),
            "power",
            json!("on"),
        ))
        .unwrap();
        // CA_on(1.25, 0) = 0.75 * 0.2 + 0.25 * 0.1 = 0.175.
        let o = eval(&on, In::at(300.0, 0.0, 0.0, 1000.0, 1.25, 9.0));
        close(&o.f, &[-175.0, 0.0, 0.0], 1e-13, "F");
    }
}
