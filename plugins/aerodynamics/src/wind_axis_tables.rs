//! Lift, drag and side-force coefficient tables against angle of attack and sideslip, with
//! pitching and yawing moments about a moment reference centre that moves with the vehicle's
//! configuration (kind `wind_axis_tables`), as the NESC DAVE-ML aerodynamic model of
//! check-case 17 (`twostage_aero.dml`) defines them.
//!
//! # Angles (from the air-relative velocity `v_a = (u, v, w)` in body axes, `V = |v_a|`)
//! * angle of attack `alpha = atan2(w, u)` and sideslip `beta = asin(v / V)`, both 0 at
//!   `V = 0` (the definitions of the `air_data` kind);
//! * the DAVE-ML "total angle of attack" of the drag table, `alpha_T = sqrt(alpha^2 + beta^2)`
//!   (the file's own definition, not the geometric angle `acos(u / V)`).
//!
//! # Coefficients
//! Each coefficient is a 1-D table in degrees, linear between breakpoints and **held at its
//! ends** (the DAVE-ML `extrapolate="neither"`): `CL(alpha)`, `CD(alpha_T)`, `CY(beta)`,
//! `Cm(alpha)`, `Cn(beta)`; the rolling moment is zero (the DAVE-ML hard-wires it). `cy`, `cm`
//! and `cn` default to zero.
//!
//! # Forces (body axes: x to the nose, y starboard, z down)
//! Lift (positive up, normal to the flight path) and drag (positive opposing the flight path)
//! act in the **stability axes** (body axes turned by `alpha` about body y, so that their x
//! axis is the projection of `v_a` on the body x-z plane); the side force is along body y, as
//! the DAVE-ML's `aeroBodyForceCoefficient_Y` is. With `qS = qbar S`:
//!
//! ```text
//! F_x = qS (-CD cos(alpha) + CL sin(alpha))
//! F_y = qS CY
//! F_z = qS (-CD sin(alpha) - CL cos(alpha))
//! ```
//!
//! (For `beta = 0` the stability axes are the wind axes: drag exactly against `v_a`.)
//!
//! # Moments
//! About the moment reference centre (MRC) at station `x_ref` (m aft of the nose, on the body
//! axis): `(0, qS c Cm, qS b Cn)` with `c` the longitudinal and `b` the lateral reference
//! length (`Cm > 0` nose up, `Cn > 0` nose right). They are transferred to the **current**
//! centre of mass at station `x_cm` (input `cm_station`, on the axis): `M_cm = M_ref + r x F`
//! with `r = (x_cm - x_ref, 0, 0)` the MRC relative to the CM in body axes, i.e.
//! `M_y += -(x_cm - x_ref) F_z`, `M_z += (x_cm - x_ref) F_y` (the DAVE-ML README: "This
//! moment arm is used to transfer the aero forces and moments from the reference center to
//! the current center of mass using an external cross-product").
//!
//! # Moving reference centre
//! The DAVE-ML MRC depends on the configuration (16.91879 m for the two-stage stack, 4.79798 m
//! for the second stage alone). `moment_reference_stations` lists the stations in flight
//! order, each but the last naming the event after which the model moves to the next
//! (`switch_event`, e.g. `phase:coast`: the host sends `phase:<name>` to every model enabled
//! in phase `<name>` when it ends), exactly as `tabulated_mass` switches its stages. One event
//! advances at most one station; an event the current entry does not name is ignored.
//!
//! # Limits
//! * No rate damping (the DAVE-ML model has none).
//! * The CM and the MRC are taken on the body axis (the mass models give the CM station only).

use rts_plugin_api::finite::non_negative_finite;
use rts_plugin_api::params::Params;
use rts_plugin_api::{
    CreateContext, Declarer, Input, Io, IoMut, KindInfo, Logger, Model, ModelError, Output,
    ParamDoc,
};
use serde::Deserialize;

use crate::linear_axisymmetric::{finite, positive};
use crate::mach_table::MachTable;

const PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "reference_area",
        unit: "m^2",
        doc: "reference area S, > 0 (required)",
    },
    ParamDoc {
        name: "reference_chord",
        unit: "m",
        doc: "longitudinal reference length c of the pitching moment qbar S c Cm, > 0 (required)",
    },
    ParamDoc {
        name: "reference_span",
        unit: "m",
        doc: "lateral reference length b of the yawing moment qbar S b Cn, > 0 (required)",
    },
    ParamDoc {
        name: "moment_reference_stations",
        unit: "1",
        doc: "list of {\"station\": x_ref (m aft of the nose, frame `station`), \
              \"switch_event\": event} in flight order (required, at least one): the moment \
              reference centre, moving to the next entry after the event the current entry \
              names (e.g. `phase:coast`); switch_event is required on every entry but the \
              last and not allowed on the last",
    },
    ParamDoc {
        name: "cl",
        unit: "deg, 1",
        doc: "lift coefficient (force normal to the flight path in the stability axes, \
              positive up) vs angle of attack: {\"breakpoints_deg\": [...], \"values\": [...]}, \
              breakpoints strictly increasing, linear between, ends held (required)",
    },
    ParamDoc {
        name: "cd",
        unit: "deg, 1",
        doc: "drag coefficient (force along the flight path in the stability axes, positive \
              opposing it) vs alpha_T = sqrt(alpha^2 + beta^2): {\"breakpoints_deg\", \
              \"values\"}, as cl (required)",
    },
    ParamDoc {
        name: "cy",
        unit: "deg, 1",
        doc: "side-force coefficient along body +y vs sideslip: {\"breakpoints_deg\", \
              \"values\"}, as cl (default 0)",
    },
    ParamDoc {
        name: "cm",
        unit: "deg, 1",
        doc: "pitching-moment coefficient about the moment reference centre, body y, positive \
              nose up, vs angle of attack: {\"breakpoints_deg\", \"values\"}, as cl (default 0)",
    },
    ParamDoc {
        name: "cn",
        unit: "deg, 1",
        doc: "yawing-moment coefficient about the moment reference centre, body z, positive \
              nose right, vs sideslip: {\"breakpoints_deg\", \"values\"}, as cl (default 0)",
    },
];

/// The kind `wind_axis_tables`.
pub const WIND_AXIS_TABLES: KindInfo = KindInfo {
    name: "wind_axis_tables",
    doc: "Aerodynamics from 1-D tables in degrees, ends held (the NESC DAVE-ML two-stage \
          rocket model): lift CL(alpha) and drag CD(alpha_T), alpha_T = sqrt(alpha^2 + \
          beta^2), in the stability axes, side force CY(beta) along body y, pitching moment \
          Cm(alpha) and yawing moment Cn(beta) about a moment reference station that moves to \
          the next listed station after a named event (e.g. phase:coast), transferred to the \
          current CM (cm_station input) by r x F; no rolling moment, no damping. alpha = \
          atan2(w, u), beta = asin(v/V) of the air-relative velocity (air_data).",
    params: PARAMS,
    // NESC case 17 (twostage_aero.dml and twostage_inertia.dml).
    example_params: r#"{"reference_area": 7.0, "reference_chord": 3.0, "reference_span": 3.0,
        "moment_reference_stations": [{"station": 16.91879, "switch_event": "phase:coast"},
                                      {"station": 4.79798}],
        "cl": {"breakpoints_deg": [-10, -8, -6, -4, -2, 0, 2, 4, 6, 8, 10],
               "values": [-1.6, -1.0, -0.73, -0.49, -0.24, 0, 0.24, 0.49, 0.73, 1.0, 1.6]},
        "cd": {"breakpoints_deg": [-10, -8, -6, -4, -2, 0, 2, 4, 6, 8, 10],
               "values": [0.48, 0.38, 0.31, 0.25, 0.23, 0.21, 0.23, 0.25, 0.31, 0.38, 0.48]},
        "cy": {"breakpoints_deg": [-10, -8, -6, -4, -2, 0, 2, 4, 6, 8, 10],
               "values": [1.6, 1.0, 0.73, 0.49, 0.24, 0, -0.24, -0.49, -0.73, -1.0, -1.6]},
        "cm": {"breakpoints_deg": [-20, 0, 20], "values": [0.6, 0, -0.6]},
        "cn": {"breakpoints_deg": [-20, 0, 20], "values": [-0.6, 0, 0.6]}}"#,
    create: WindAxisTables::create,
};

/// A coefficient table as given in the parameters.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TableParam {
    breakpoints_deg: Vec<f64>,
    values: Vec<f64>,
}

/// One moment reference centre as given in the parameters.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StationParam {
    station: f64,
    #[serde(default)]
    switch_event: Option<String>,
}

/// One moment reference centre.
struct Station {
    /// m aft of the nose.
    x_ref: f64,
    /// Event after which the next station applies (`None` on the last).
    switch_event: Option<String>,
}

/// Coefficients at one flight condition.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Coefficients {
    cl: f64,
    cd: f64,
    cy: f64,
    cm: f64,
    cn: f64,
}

/// An instance of kind `wind_axis_tables`.
pub struct WindAxisTables {
    area: f64,
    chord: f64,
    span: f64,
    stations: Vec<Station>,
    /// Index of the current moment reference station.
    current: usize,
    cl: MachTable,
    cd: MachTable,
    cy: Option<MachTable>,
    cm: Option<MachTable>,
    cn: Option<MachTable>,
    velocity_air: Input,
    dynamic_pressure: Input,
    cm_station: Input,
    force: Output,
    moment: Output,
    cl_out: Output,
    cd_out: Output,
    cy_out: Output,
    cm_out: Output,
    cn_out: Output,
    x_ref_out: Output,
    logger: Logger,
}

/// A 1-D table in degrees from parameter `name` (`None` when absent).
fn table(p: &Params<'_>, name: &str) -> Result<Option<MachTable>, ModelError> {
    let Some(t) = p.optional::<TableParam>(name)? else {
        return Ok(None);
    };
    let axis = format!("{name}.breakpoints_deg");
    let values = format!("{name}.values");
    MachTable::new(&values, &axis, &t.breakpoints_deg, &t.values).map(Some)
}

fn required_table(p: &Params<'_>, name: &str) -> Result<MachTable, ModelError> {
    table(p, name)?.ok_or_else(|| {
        ModelError::parameter(format!(
            "missing required parameter `{name}` ({{\"breakpoints_deg\": [...], \"values\": \
             [...]}})"
        ))
    })
}

/// The moment reference stations, checked.
fn stations(p: &Params<'_>) -> Result<Vec<Station>, ModelError> {
    const NAME: &str = "moment_reference_stations";
    let list: Vec<StationParam> = p.required(NAME)?;
    if list.is_empty() {
        return Err(ModelError::parameter(format!(
            "parameter `{NAME}` must list at least one station"
        )));
    }
    let last = list.len() - 1;
    let mut out = Vec::with_capacity(list.len());
    for (k, s) in list.into_iter().enumerate() {
        let x_ref = finite(&format!("{NAME}[{k}].station"), "m", s.station)?;
        match (&s.switch_event, k == last) {
            (Some(_), true) => {
                return Err(ModelError::parameter(format!(
                    "parameter `{NAME}[{k}].switch_event`: the last station has no next \
                     station to switch to"
                )))
            }
            (None, false) => {
                return Err(ModelError::parameter(format!(
                    "parameter `{NAME}[{k}].switch_event` is missing: name the event after \
                     which the next station applies (e.g. `phase:coast`)"
                )))
            }
            (Some(e), false) if e.is_empty() => {
                return Err(ModelError::parameter(format!(
                    "parameter `{NAME}[{k}].switch_event` must not be empty"
                )))
            }
            _ => {}
        }
        out.push(Station {
            x_ref,
            switch_event: s.switch_event,
        });
    }
    Ok(out)
}

/// Angle of attack, sideslip and the DAVE-ML total angle `sqrt(alpha^2 + beta^2)`, all in
/// degrees, of the air-relative velocity `v` (body axes); all 0 at `|v| = 0`.
fn angles_deg(v: [f64; 3]) -> (f64, f64, f64) {
    let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if speed == 0.0 {
        return (0.0, 0.0, 0.0);
    }
    let alpha = if v[0] == 0.0 && v[2] == 0.0 {
        0.0
    } else {
        v[2].atan2(v[0]).to_degrees()
    };
    // |v / speed| <= 1 up to rounding; clamp so asin stays defined.
    let beta = (v[1] / speed).clamp(-1.0, 1.0).asin().to_degrees();
    (alpha, beta, alpha.hypot(beta))
}

impl WindAxisTables {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p = Params::new(ctx.params, "wind_axis_tables", PARAMS)?;
        let area = positive("reference_area", "m^2", p.required("reference_area")?)?;
        let chord = positive("reference_chord", "m", p.required("reference_chord")?)?;
        let span = positive("reference_span", "m", p.required("reference_span")?)?;
        let stations = stations(&p)?;
        let cl = required_table(&p, "cl")?;
        let cd = required_table(&p, "cd")?;
        let cy = table(&p, "cy")?;
        let cm = table(&p, "cm")?;
        let cn = table(&p, "cn")?;

        let velocity_air = d
            .port(
                "velocity_air_body",
                3,
                "m/s",
                "body",
                "velocity of the centre of mass relative to the air (air_data), body axes, m/s; \
                 gives alpha = atan2(w, u) and beta = asin(v/V)",
            )
            .input();
        let dynamic_pressure = d.input(
            "dynamic_pressure",
            "Pa",
            "dynamic pressure rho V^2 / 2 (air_data), Pa",
        );
        let cm_station = d
            .port(
                "cm_station",
                1,
                "m",
                "station",
                "station of the current centre of mass (mass model), m aft of the nose; the \
                 moments are transferred to it",
            )
            .input();
        let force = d
            .port(
                "force_body",
                3,
                "N",
                "body",
                "aerodynamic force: lift and drag in the stability axes, side force along y; \
                 body axes, N",
            )
            .contribution();
        let moment = d
            .port(
                "moment_body",
                3,
                "N*m",
                "body",
                "aerodynamic moment about the current centre of mass (the moments about the \
                 reference centre plus r x F), body axes, N*m",
            )
            .contribution();
        let cl_out = d.output(
            "lift_coefficient",
            "1",
            "lift coefficient CL(alpha) in use, dimensionless",
        );
        let cd_out = d.output(
            "drag_coefficient",
            "1",
            "drag coefficient CD(alpha_T) in use, dimensionless",
        );
        let cy_out = d.output(
            "side_force_coefficient",
            "1",
            "side-force coefficient CY(beta) in use (body y), dimensionless",
        );
        let cm_out = d.output(
            "pitching_moment_coefficient",
            "1",
            "pitching-moment coefficient Cm(alpha) about the reference centre, dimensionless",
        );
        let cn_out = d.output(
            "yawing_moment_coefficient",
            "1",
            "yawing-moment coefficient Cn(beta) about the reference centre, dimensionless",
        );
        let x_ref_out = d
            .port(
                "moment_reference_station",
                1,
                "m",
                "station",
                "station of the current moment reference centre, m aft of the nose",
            )
            .output();
        Ok(Box::new(WindAxisTables {
            area,
            chord,
            span,
            stations,
            current: 0,
            cl,
            cd,
            cy,
            cm,
            cn,
            velocity_air,
            dynamic_pressure,
            cm_station,
            force,
            moment,
            cl_out,
            cd_out,
            cy_out,
            cm_out,
            cn_out,
            x_ref_out,
            logger: ctx.logger.clone(),
        }))
    }

    /// The coefficients at `alpha`, `beta`, `alpha_T` (deg).
    fn coefficients(&self, alpha: f64, beta: f64, alpha_t: f64) -> Coefficients {
        let opt = |t: &Option<MachTable>, x: f64| t.as_ref().map_or(0.0, |t| t.eval(x));
        Coefficients {
            cl: self.cl.eval(alpha),
            cd: self.cd.eval(alpha_t),
            cy: opt(&self.cy, beta),
            cm: opt(&self.cm, alpha),
            cn: opt(&self.cn, beta),
        }
    }

    /// Force and moment about the CM at station `x_cm` (body axes) for dynamic pressure
    /// `qbar`, angle of attack `alpha` (deg) and coefficients `c`, with the reference centre
    /// at `x_ref`.
    fn loads(
        &self,
        qbar: f64,
        alpha: f64,
        c: &Coefficients,
        x_ref: f64,
        x_cm: f64,
    ) -> ([f64; 3], [f64; 3]) {
        let qs = qbar * self.area;
        let (sa, ca) = alpha.to_radians().sin_cos();
        let force = [
            qs * (-c.cd * ca + c.cl * sa),
            qs * c.cy,
            qs * (-c.cd * sa - c.cl * ca),
        ];
        // r = (x_cm - x_ref, 0, 0): the reference centre relative to the CM, body axes.
        let r = x_cm - x_ref;
        let moment = [
            0.0,
            qs * self.chord * c.cm - r * force[2],
            qs * self.span * c.cn + r * force[1],
        ];
        (force, moment)
    }
}

impl Model for WindAxisTables {
    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let v = io.vector3(self.velocity_air);
        let qbar = io.scalar(self.dynamic_pressure);
        let x_cm = io.scalar(self.cm_station);
        if !v.iter().all(|x| x.is_finite()) {
            return Err(ModelError::domain("velocity_air_body is not finite"));
        }
        if !(non_negative_finite(qbar)) {
            return Err(ModelError::domain(
                "dynamic_pressure is negative or not finite: no aerodynamic forces",
            ));
        }
        if !x_cm.is_finite() {
            return Err(ModelError::domain("cm_station is not finite"));
        }
        let (alpha, beta, alpha_t) = angles_deg(v);
        let c = self.coefficients(alpha, beta, alpha_t);
        let x_ref = self.stations[self.current].x_ref;
        let (force, moment) = self.loads(qbar, alpha, &c, x_ref, x_cm);
        io.set(self.force, &force);
        io.set(self.moment, &moment);
        io.set_scalar(self.cl_out, c.cl);
        io.set_scalar(self.cd_out, c.cd);
        io.set_scalar(self.cy_out, c.cy);
        io.set_scalar(self.cm_out, c.cm);
        io.set_scalar(self.cn_out, c.cn);
        io.set_scalar(self.x_ref_out, x_ref);
        Ok(())
    }

    fn on_event(&mut self, event: &str, io: &mut IoMut<'_>) -> Result<(), ModelError> {
        let s = &self.stations[self.current];
        if self.current + 1 < self.stations.len() && s.switch_event.as_deref() == Some(event) {
            let from = s.x_ref;
            self.current += 1;
            self.logger.info(&format!(
                "moment reference centre moved from station {from} m to {} m on event \
                 `{event}` at t = {} s",
                self.stations[self.current].x_ref,
                io.time()
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LIBRARY;
    use rts_plugin_api::decl::PortRole;
    use rts_plugin_api::instance::{Instance, StaticInstance};
    use rts_plugin_api::testing::create;
    use rts_plugin_api::Buffers;
    use serde_json::{json, Value};

    fn case17() -> Value {
        serde_json::from_str(WIND_AXIS_TABLES.example_params).unwrap()
    }

    fn make(params: Value) -> Result<StaticInstance, ModelError> {
        create(&LIBRARY, "wind_axis_tables", params)
    }

    fn err(params: Value) -> String {
        match make(params) {
            Ok(_) => panic!("accepted"),
            Err(e) => e.message,
        }
    }

    /// Outputs: force (3), moment (3), CL, CD, CY, Cm, Cn, x_ref.
    fn eval(inst: &StaticInstance, v: [f64; 3], qbar: f64, x_cm: f64) -> [f64; 12] {
        let inputs = [v[0], v[1], v[2], qbar, x_cm];
        let mut o = [f64::NAN; 12];
        inst.derivatives(Buffers {
            time: 0.0,
            stage: 0,
            inputs: &inputs,
            states: &mut [],
            outputs: &mut o,
            derivatives: &mut [],
        })
        .unwrap();
        o
    }

    fn event(inst: &mut StaticInstance, name: &str) {
        let inputs = [0.0; 5];
        let mut o = [0.0; 12];
        inst.on_event(
            name,
            Buffers {
                time: 1.0,
                stage: 0,
                inputs: &inputs,
                states: &mut [],
                outputs: &mut o,
                derivatives: &mut [],
            },
        )
        .unwrap();
    }

    /// Velocity of speed `s` at angle of attack `alpha` and sideslip `beta` (deg), the
    /// inverse of `angles_deg`.
    fn velocity(s: f64, alpha: f64, beta: f64) -> [f64; 3] {
        let (sa, ca) = alpha.to_radians().sin_cos();
        let (sb, cb) = beta.to_radians().sin_cos();
        [s * ca * cb, s * sb, s * sa * cb]
    }

    /// Relative closeness `|a - b| <= tol max(1, |b|)`.
    fn close(a: f64, b: f64, tol: f64, what: &str) {
        assert!(
            (a - b).abs() <= tol * b.abs().max(1.0),
            "{what}: {a} vs {b} (diff {:e})",
            a - b
        );
    }

    #[test]
    fn ports_follow_the_contract() {
        let inst = make(case17()).unwrap();
        rts_plugin_api::testing::assert_documented(&inst);
        use PortRole::{Contribution as C, Input as I, Output as O};
        assert_eq!(
            rts_plugin_api::testing::port_table(&inst),
            vec![
                ("velocity_air_body", I, 3, "m/s", "body", 0),
                ("dynamic_pressure", I, 1, "Pa", "none", 0),
                ("cm_station", I, 1, "m", "station", 0),
                ("force_body", C, 3, "N", "body", 0),
                ("moment_body", C, 3, "N*m", "body", 0),
                ("lift_coefficient", O, 1, "1", "none", 0),
                ("drag_coefficient", O, 1, "1", "none", 0),
                ("side_force_coefficient", O, 1, "1", "none", 0),
                ("pitching_moment_coefficient", O, 1, "1", "none", 0),
                ("yawing_moment_coefficient", O, 1, "1", "none", 0),
                ("moment_reference_station", O, 1, "m", "station", 0),
            ]
        );
    }

    /// The DAVE-ML tables at breakpoints, between them and held beyond their ends, and the
    /// angle definitions: exact at breakpoints up to the deg -> rad -> atan2 round trip of
    /// the angle (a few 1e-16 deg), so 1e-12 is far below what a wrong weight (>= 1e-3) gives.
    #[test]
    fn coefficients_follow_the_dave_ml_tables() {
        let inst = make(case17()).unwrap();
        let o = eval(&inst, velocity(300.0, 2.0, 0.0), 1000.0, 16.91879);
        close(o[6], 0.24, 1e-12, "CL(2)");
        close(o[7], 0.23, 1e-12, "CD(2)");
        close(o[8], 0.0, 1e-12, "CY(0)");
        close(o[9], -0.06, 1e-12, "Cm(2)");
        // alpha = 3 deg: CL halfway 0.24..0.49; alpha_T = hypot(3, 4) = 5 deg with beta = 4:
        // CD halfway 0.25..0.31 = 0.28; CY(4) = -0.49; Cn(4) = 0.12.
        let o = eval(&inst, velocity(300.0, 3.0, 4.0), 1000.0, 16.91879);
        close(o[6], 0.365, 1e-12, "CL(3)");
        close(o[7], 0.28, 1e-12, "CD(alpha_T 5)");
        close(o[8], -0.49, 1e-12, "CY(4)");
        close(o[9], -0.09, 1e-12, "Cm(3)");
        close(o[10], 0.12, 1e-12, "Cn(4)");
        // Beyond the ends: the force tables stop at +-10 deg, the moment tables at +-20.
        let o = eval(&inst, velocity(300.0, -34.78, 0.0), 1000.0, 16.91879);
        close(o[6], -1.6, 1e-12, "CL held");
        close(o[7], 0.48, 1e-12, "CD held");
        close(o[9], 0.6, 1e-12, "Cm held");
        // At rest: all angles 0.
        let o = eval(&inst, [0.0; 3], 0.0, 16.91879);
        assert_eq!(&o[..6], &[0.0; 6]);
        close(o[7], 0.21, 0.0, "CD(0)");
    }

    /// NESC case 17 at t = 0 as SIM 06 wrote it (Atmos_17_sim_06.csv, first row: 0.1 m/s up,
    /// pitch 55.22 deg, so alpha = -34.78 deg; qbar 1.2792363089138482e-4 lbf/ft^2; its
    /// aerodynamic force 0.005046011565448302 and 0.01545586925814647 lbf along x and z
    /// with its reference area pi (1.5 m)^2, README): our force with that area matches it
    /// in direction (the stability-axis convention) and magnitude.
    #[test]
    fn stability_axes_force_matches_sim_06_at_lift_off() {
        let area = std::f64::consts::PI * 1.5 * 1.5;
        let mut p = case17();
        p["reference_area"] = json!(area);
        let inst = make(p).unwrap();
        let lbf = 4.4482216152605;
        let qbar = 1.2792363089138482e-4 * 47.88025898033584;
        let alpha = 55.219999999999985 - 90.0;
        let o = eval(&inst, velocity(0.1, alpha, 0.0), qbar, 16.91879);
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        let (dx, dz) = (
            rel(o[0] / lbf, 0.005046011565448302),
            rel(o[2] / lbf, 0.01545586925814647),
        );
        let ratio = rel(o[0] / o[2], 0.005046011565448302 / 0.01545586925814647);
        eprintln!(
            "SIM 06 aero force at t = 0: relative deviation x {dx:e}, z {dz:e}, x/z {ratio:e}"
        );
        // Measured: 3.24e-9 in both components, i.e. a common scale factor (SIM 06's own
        // unit conversions and area digits; 4.4482216 vs 4.4482216152605 N/lbf alone is
        // 3.4e-9), and the direction (x/z, which a wrong axis convention changes by O(1))
        // agrees to 1e-15. Bars: 1e-8 on each component, 1e-12 on the ratio.
        assert!(dx < 1e-8 && dz < 1e-8, "{dx:e} {dz:e}");
        assert!(ratio < 1e-12, "{ratio:e}");
        assert_eq!(o[1], 0.0);
    }

    /// The moment transfer r x F with r = (x_cm - x_ref, 0, 0), by hand: alpha = 4 deg,
    /// beta = -2 deg, qbar = 1000 Pa, S = 7 m^2 (qS = 7000 N), CM 2 m forward of the
    /// reference centre. Also: the moment about the reference centre itself (x_cm = x_ref)
    /// is (0, qS c Cm, qS b Cn). A CM ahead of the reference centre makes the lift restoring.
    #[test]
    fn moments_are_transferred_to_the_current_cm() {
        let inst = make(case17()).unwrap();
        let v = velocity(500.0, 4.0, -2.0);
        let at_ref = eval(&inst, v, 1000.0, 16.91879);
        let (cl, cd, cy) = (
            0.49,
            0.25 + (0.31 - 0.25) * (20f64.sqrt() - 4.0) / 2.0,
            0.24,
        );
        let (cm, cn) = (-0.12, -0.06);
        close(at_ref[6], cl, 1e-12, "CL");
        close(at_ref[7], cd, 1e-12, "CD");
        close(at_ref[8], cy, 1e-12, "CY");
        let (sa, ca) = 4f64.to_radians().sin_cos();
        let f = [
            7000.0 * (-cd * ca + cl * sa),
            7000.0 * cy,
            7000.0 * (-cd * sa - cl * ca),
        ];
        for k in 0..3 {
            close(at_ref[k], f[k], 1e-12, "F");
        }
        close(at_ref[3], 0.0, 0.0, "L");
        close(at_ref[4], 21000.0 * cm, 1e-12, "M about the MRC");
        close(at_ref[5], 21000.0 * cn, 1e-12, "N about the MRC");
        // CM 2 m forward of the reference centre (smaller station): r = x_cm - x_ref = -2 m.
        let ahead = eval(&inst, v, 1000.0, 16.91879 - 2.0);
        close(
            ahead[4],
            21000.0 * cm - (-2.0) * f[2],
            1e-12,
            "M about the CM",
        );
        close(
            ahead[5],
            21000.0 * cn + (-2.0) * f[1],
            1e-12,
            "N about the CM",
        );
        // Lift up (F_z < 0) aft of the CM: an extra nose-down moment for alpha > 0.
        assert!(ahead[4] < at_ref[4]);
    }

    /// The reference centre moves on the named event only, once, and stays on the last.
    #[test]
    fn the_reference_centre_switches_on_its_event() {
        let mut inst = make(case17()).unwrap();
        let v = velocity(500.0, 4.0, 0.0);
        assert_eq!(eval(&inst, v, 1000.0, 9.0)[11], 16.91879);
        event(&mut inst, "phase:boost");
        assert_eq!(eval(&inst, v, 1000.0, 9.0)[11], 16.91879);
        event(&mut inst, "phase:coast");
        let o = eval(&inst, v, 1000.0, 4.79798);
        assert_eq!(o[11], 4.79798);
        // CM at the new reference centre: no transfer.
        close(o[4], 21000.0 * -0.12, 1e-12, "M after the switch");
        event(&mut inst, "phase:coast");
        assert_eq!(eval(&inst, v, 1000.0, 4.79798)[11], 4.79798);
    }

    #[test]
    fn parameter_errors_name_the_parameter() {
        let with = |k: &str, v: Value| {
            let mut p = case17();
            if v.is_null() {
                p.as_object_mut().unwrap().remove(k);
            } else {
                p[k] = v;
            }
            p
        };
        let cases: Vec<(Value, &str)> = vec![
            (with("reference_area", json!(0.0)), "`reference_area`"),
            (with("reference_chord", Value::Null), "`reference_chord`"),
            (with("reference_span", json!(-3.0)), "`reference_span`"),
            (with("cl", Value::Null), "`cl`"),
            (with("cd", Value::Null), "`cd`"),
            (
                with("cl", json!({"breakpoints_deg": [0, 0], "values": [1, 2]})),
                "`cl.breakpoints_deg`",
            ),
            (
                with("cm", json!({"breakpoints_deg": [0, 1], "values": [1]})),
                "`cm.values`",
            ),
            (
                with("cn", json!({"breakpoints_deg": [0, 1], "value": [1, 2]})),
                "`cn`",
            ),
            (
                with("moment_reference_stations", json!([])),
                "`moment_reference_stations`",
            ),
            (
                with(
                    "moment_reference_stations",
                    json!([{"station": 1.0}, {"station": 2.0}]),
                ),
                "`moment_reference_stations[0].switch_event`",
            ),
            (
                with(
                    "moment_reference_stations",
                    json!([{"station": 1.0, "switch_event": "phase:a"}]),
                ),
                "`moment_reference_stations[0].switch_event`",
            ),
            (
                with(
                    "moment_reference_stations",
                    json!([{"station": 1.0, "switch_event": ""}, {"station": 2.0}]),
                ),
                "`moment_reference_stations[0].switch_event`",
            ),
            (with("extra", json!(1)), "`extra`"),
        ];
        for (params, field) in cases {
            let m = err(params.clone());
            assert!(m.contains(field), "{params}: {m}");
        }
    }

    #[test]
    fn non_finite_inputs_are_domain_errors() {
        let inst = make(case17()).unwrap();
        for inputs in [
            [f64::NAN, 0.0, 0.0, 1.0, 1.0],
            [1.0, 0.0, 0.0, -1.0, 1.0],
            [1.0, 0.0, 0.0, 1.0, f64::INFINITY],
        ] {
            let mut o = [0.0; 12];
            let e = inst
                .derivatives(Buffers {
                    time: 0.0,
                    stage: 0,
                    inputs: &inputs,
                    states: &mut [],
                    outputs: &mut o,
                    derivatives: &mut [],
                })
                .unwrap_err();
            assert_eq!(e.kind, rts_plugin_api::ErrorKind::Domain, "{e}");
        }
    }
}
