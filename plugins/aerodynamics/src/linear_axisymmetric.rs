//! The paper's linear, axisymmetric launch-vehicle aerodynamics (kind `linear_axisymmetric`),
//! with the loads assembly it shares with [`crate::coefficient_tables`].
//!
//! # Air data
//! The model reads the air data of an `air_data` instance: the air-relative velocity
//! `v_a = (u, v, w)` in body axes (the wind is accounted for there), the airspeed `V`, the
//! dynamic pressure `qbar` and the Mach number, all taken as given. From `v_a` it forms
//!
//! * the crossflow `(v, w)`, of magnitude `c = hypot(v, w)`, and its direction
//!   `e = (0, v, w) / c` (taken as 0 when `c = 0`);
//! * the total angle of attack `alpha_T = atan2(c, u)` in `[0, pi]` (the angle between body x
//!   and `v_a`; `atan2` keeps full precision at small angles, where `acos(u / V)` does not).
//!
//! # Loads (body axes: x to the nose, y starboard, z down)
//! With `S` the reference area, `d` the reference length (diameter), `CA`, `CN` the axial and
//! normal force coefficients and `Cm` the moment coefficient about the moment reference
//! station `x_ref` (all structure stations are measured aft of the nose):
//!
//! * axial force `F_x = -qbar S CA`;
//! * normal force `N = qbar S CN` in the plane of `x` and `v_a`, directed **against the
//!   crossflow**: `(F_y, F_z) = -N e`. For `alpha > 0` (`w > 0`, nose above the velocity) the
//!   force is along `-z`; for sideslip `beta > 0` (`v > 0`) along `-y`;
//! * static moment about the **current** centre of mass `x_cm` (the `cm_station` input; the
//!   CM is taken on the body axis): `M = qbar S [d Cm + (x_cm - x_ref) CN] m`, with
//!   `m = e x e_x = (0, e_z, -e_y)` the axis about which positive `alpha_T` turns the nose away
//!   from the velocity. `(x_cm - x_ref) CN` is the transfer of the normal force from
//!   `x_ref` to the CM: it is `r x F` with `r = (-(x_ref - x_cm), 0, 0)`. In the pitch plane
//!   (`e = (0, 0, 1)`) `M_y = qbar S d Cm + ...`, so `Cm > 0` is nose-up for positive alpha;
//!   a centre of pressure aft of the CM gives `M_y < 0` for `alpha > 0` and `M_z > 0` for
//!   `beta > 0`: restoring (statically stable);
//! * damping, about the CM as given (the derivatives are taken as referred to the current CM):
//!   roll `L = qbar S d Cl_p (p d / 2V')`, pitch `M_y = qbar S d Cm_q (q d / 2V')` and, by
//!   axial symmetry, yaw `M_z = qbar S d Cm_q (r d / 2V')`, with `(p, q, r)` the body rates
//!   relative to the air (`rate_rel_earth_body`: the air turns with the Earth) and
//!   `V' = max(V, min_airspeed)` (the floor applies to the non-dimensional rates only, never to
//!   `qbar`);
//! * fin-cant roll forcing `L = qbar S d Cl_delta delta_fin` (`delta_fin` = `fin_cant_deg` in
//!   rad; with `Cl_delta delta_fin > 0` the forcing is a positive rolling moment about `+x`, and
//!   the steady roll rate is `p = -2 V Cl_delta delta_fin / (d Cl_p)`).
//!
//! # The linear model
//! `CA = CA(M)`, `CN = CN_alpha(M) alpha_T`, every coefficient tabulated against Mach
//! ([`MachTable`]: linear interpolation, end values held outside the table). The static
//! moment is given either by the centre-of-pressure station `x_cp(M)` (`Cm = 0` about
//! `x_ref = x_cp`, so `M = qbar S (x_cm - x_cp) CN m`), or by `Cm_alpha(M)` about a fixed
//! `moment_reference_station` (`Cm = Cm_alpha alpha_T`). The two are the same model when
//! `Cm_alpha = CN_alpha (x_ref - x_cp) / d`, i.e. `x_cp = x_ref - d Cm_alpha / CN_alpha`;
//! at the Mach breakpoints they agree exactly, between breakpoints only where `x_cp` is
//! constant (the `cp_station` form interpolates `x_cp` linearly, the `cm_alpha` form
//! interpolates `Cm_alpha` and `CN_alpha`, whose ratio is not linear).
//!
//! # Limits
//! * The CM is taken to lie on the body axis (the mass models give its station only), so the
//!   axial force has no moment about it.
//! * The damping derivatives are applied about the current CM as given; they are not
//!   transferred with the CM's motion.
//! * Tail-first flight exactly along the axis (`u < 0`, no crossflow: `alpha_T = pi`) has no
//!   crossflow direction: the normal force and static moment are then 0, although the
//!   reported `normal_coefficient` is `CN(pi)`. The linear model is meant for small
//!   `alpha_T`; a tumbling body needs `coefficient_tables` with tables to 180 deg whose `cn`
//!   and `cm` vanish there.
//!
//! # Power on and power off
//! The parameter `power` (`"off"`, the default, or `"on"`) chooses which axial-force table an
//! instance uses, once, when it is created. A flight model flies a burn phase with an
//! instance whose `power` is `"on"` and the coast phases with one whose `power` is `"off"`
//! (both may hold the same tables; only one is enabled in a phase, so their port names do not
//! clash). Inside a phase the loads are then smooth in the states: the change of `CA` at
//! burnout falls on the phase boundary, where the integration restarts. (Reading the
//! motor's `thrust` instead would tie the aerodynamics to a model that flight models disable
//! after burnout.)

use rts_plugin_api::finite::non_negative_finite;
use rts_plugin_api::params::Params;
use rts_plugin_api::{
    CreateContext, Declarer, Input, Io, KindInfo, Model, ModelError, Output, ParamDoc,
};

use crate::input_array;
use crate::mach_table::{MachColumns, MachTable};

/// Default floor of the airspeed in the non-dimensional rates, m/s.
pub const DEFAULT_MIN_AIRSPEED: f64 = 0.1;

// ------------------------------------------------------------------------------------------
// Shared by the axisymmetric kinds.

/// The input ports of the axisymmetric models.
pub(crate) struct AirInputs {
    velocity_air: Input,
    airspeed: Input,
    dynamic_pressure: Input,
    mach: Input,
    rate: Input,
    cm_station: Input,
}

/// The values of [`AirInputs`] at one call, checked finite.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Flow {
    /// Air-relative velocity, body axes, m/s.
    pub v: [f64; 3],
    /// Airspeed, m/s.
    pub speed: f64,
    /// Dynamic pressure, Pa.
    pub qbar: f64,
    /// Mach number.
    pub mach: f64,
    /// Body rates relative to the air, rad/s.
    pub rate: [f64; 3],
    /// Station of the centre of mass, m aft of the nose.
    pub x_cm: f64,
}

impl AirInputs {
    /// Declare the inputs (all read in stage 0).
    pub(crate) fn declare(d: &mut Declarer) -> Self {
        let velocity_air = d
            .port(
                "velocity_air_body",
                3,
                "m/s",
                "body",
                "velocity of the centre of mass relative to the air (air_data), body axes, m/s",
            )
            .input();
        let airspeed = d.input(
            "airspeed",
            "m/s",
            "true airspeed |velocity_air_body| (air_data), m/s; floored at min_airspeed in \
             the non-dimensional rates",
        );
        let dynamic_pressure = d.input(
            "dynamic_pressure",
            "Pa",
            "dynamic pressure rho V^2 / 2 (air_data), Pa",
        );
        let mach = d.input(
            "mach",
            "1",
            "Mach number V / a (air_data), the tables' abscissa, dimensionless",
        );
        let rate = d
            .port(
                "rate_rel_earth_body",
                3,
                "rad/s",
                "body",
                "angular velocity of the body relative to the Earth (= to the air, which turns \
                 with the Earth), body axes (p, q, r), rad/s",
            )
            .input();
        let cm_station = d
            .port(
                "cm_station",
                1,
                "m",
                "station",
                "station of the current centre of mass (mass model), m aft of the nose; the \
                 moments are taken about it",
            )
            .input();
        AirInputs {
            velocity_air,
            airspeed,
            dynamic_pressure,
            mach,
            rate,
            cm_station,
        }
    }

    /// Read and check the inputs (domain errors for values no air data can have).
    #[inline]
    pub(crate) fn read(&self, io: &Io<'_>) -> Result<Flow, ModelError> {
        let f = Flow {
            v: *input_array::<3>(io.input(self.velocity_air))?,
            speed: io.scalar(self.airspeed),
            qbar: io.scalar(self.dynamic_pressure),
            mach: io.scalar(self.mach),
            rate: *input_array::<3>(io.input(self.rate))?,
            x_cm: io.scalar(self.cm_station),
        };
        if !(non_negative_finite(f.speed)) {
            return Err(ModelError::domain(
                "airspeed is negative or not finite: no aerodynamic forces",
            ));
        }
        if !(non_negative_finite(f.qbar)) {
            return Err(ModelError::domain(
                "dynamic_pressure is negative or not finite: no aerodynamic forces",
            ));
        }
        if !(non_negative_finite(f.mach)) {
            return Err(ModelError::domain(
                "mach is negative or not finite: no aerodynamic coefficients",
            ));
        }
        if !(f.v.iter().all(|x| x.is_finite()) && f.rate.iter().all(|x| x.is_finite())) {
            return Err(ModelError::domain(
                "velocity_air_body or rate_rel_earth_body is not finite",
            ));
        }
        if !f.x_cm.is_finite() {
            return Err(ModelError::domain("cm_station is not finite"));
        }
        Ok(f)
    }
}

/// The output ports of the axisymmetric models.
pub(crate) struct LoadOutputs {
    force: Output,
    moment: Output,
    axial: Output,
    normal: Output,
    cp: Output,
}

impl LoadOutputs {
    /// Declare the contributions and telemetry outputs (stage 0).
    pub(crate) fn declare(d: &mut Declarer) -> Self {
        let force = d
            .port(
                "force_body",
                3,
                "N",
                "body",
                "aerodynamic force: axial -qbar S CA along x, normal qbar S CN against the \
                 crossflow; body axes, N",
            )
            .contribution();
        let moment = d
            .port(
                "moment_body",
                3,
                "N*m",
                "body",
                "aerodynamic moment about the current centre of mass (static, damping and \
                 fin-cant forcing), body axes, N*m",
            )
            .contribution();
        let axial = d.output(
            "axial_coefficient",
            "1",
            "axial force coefficient CA in use (force -qbar S CA along body x), dimensionless",
        );
        let normal = d.output(
            "normal_coefficient",
            "1",
            "normal force coefficient CN at the total angle of attack (force qbar S CN \
             against the crossflow), dimensionless",
        );
        let cp = d
            .port(
                "cp_station",
                1,
                "m",
                "station",
                "station of the centre of pressure, m aft of the nose (telemetry)",
            )
            .output();
        LoadOutputs {
            force,
            moment,
            axial,
            normal,
            cp,
        }
    }
}

/// Total angle of attack `atan2(c, u)` and the crossflow direction `(e_y, e_z)`
/// (`(0, 0)` when there is no crossflow) of an air-relative velocity.
#[inline]
pub(crate) fn crossflow(v: [f64; 3]) -> (f64, f64, f64) {
    let c = v[1].hypot(v[2]);
    if c > 0.0 {
        (c.atan2(v[0]), v[1] / c, v[2] / c)
    } else if v[0] < 0.0 {
        (std::f64::consts::PI, 0.0, 0.0)
    } else {
        // Also u = -0 and V = 0 (atan2(0, -0) would be pi).
        (0.0, 0.0, 0.0)
    }
}

/// Reference geometry and the airspeed floor.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Geometry {
    /// Reference area S, m^2.
    pub area: f64,
    /// Reference length d, m.
    pub length: f64,
    /// Floor of V in the non-dimensional rates, m/s.
    pub min_airspeed: f64,
}

/// The coefficients at one flight condition.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Coefficients {
    /// Axial force coefficient.
    pub ca: f64,
    /// Normal force coefficient (against the crossflow).
    pub cn: f64,
    /// Moment coefficient about `x_ref` in the crossflow plane (positive: nose away from the
    /// velocity).
    pub cm: f64,
    /// Moment reference station, m aft of the nose.
    pub x_ref: f64,
    /// Pitch (and yaw) damping derivative, 1/rad.
    pub cm_q: f64,
    /// Roll damping derivative, 1/rad.
    pub cl_p: f64,
    /// Rolling moment coefficient of the fin cant (Cl_delta delta_fin).
    pub cl_0: f64,
}

/// Force and moment about the current CM (body axes) of `c` at `flow`; see the module doc.
#[inline]
pub(crate) fn loads(
    g: &Geometry,
    flow: &Flow,
    c: &Coefficients,
    e_y: f64,
    e_z: f64,
) -> ([f64; 3], [f64; 3]) {
    let qs = flow.qbar * g.area;
    let qsd = qs * g.length;
    let normal = qs * c.cn;
    let force = [-qs * c.ca, -normal * e_y, -normal * e_z];
    let static_moment = qsd * c.cm + (flow.x_cm - c.x_ref) * normal;
    let d_over_2v = g.length / (2.0 * flow.speed.max(g.min_airspeed));
    let [p, q, r] = flow.rate;
    let moment = [
        qsd * (c.cl_p * (p * d_over_2v) + c.cl_0),
        static_moment * e_z + qsd * c.cm_q * (q * d_over_2v),
        -static_moment * e_y + qsd * c.cm_q * (r * d_over_2v),
    ];
    (force, moment)
}

/// Write the loads and telemetry.
#[inline]
pub(crate) fn write(
    io: &mut Io<'_>,
    o: &LoadOutputs,
    force: &[f64; 3],
    moment: &[f64; 3],
    c: &Coefficients,
    cp: f64,
) {
    io.set(o.force, force);
    io.set(o.moment, moment);
    io.set_scalar(o.axial, c.ca);
    io.set_scalar(o.normal, c.cn);
    io.set_scalar(o.cp, cp);
}

pub(crate) fn positive(name: &str, unit: &str, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ModelError::parameter(format!(
            "parameter `{name}` must be a positive finite number of {unit}, got {value}"
        )))
    }
}

pub(crate) fn finite(name: &str, unit: &str, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ModelError::parameter(format!(
            "parameter `{name}` must be a finite number of {unit}, got {value}"
        )))
    }
}

/// `power`: false for "off" (default), true for "on".
pub(crate) fn power_on(p: &Params<'_>) -> Result<bool, ModelError> {
    match p.optional::<String>("power")?.as_deref() {
        None | Some("off") => Ok(false),
        Some("on") => Ok(true),
        Some(other) => Err(ModelError::parameter(format!(
            "parameter `power` must be \"off\" or \"on\", got \"{other}\""
        ))),
    }
}

/// `fin_cant_deg` in rad, which must come with `cl_delta` (and vice versa).
pub(crate) fn fin_cant(p: &Params<'_>, has_cl_delta: bool) -> Result<f64, ModelError> {
    match (p.optional::<f64>("fin_cant_deg")?, has_cl_delta) {
        (None, false) => Ok(0.0),
        (Some(deg), true) => {
            if deg.is_finite() && deg.abs() < 90.0 {
                Ok(deg.to_radians())
            } else {
                Err(ModelError::parameter(format!(
                    "parameter `fin_cant_deg` must be a finite angle within (-90, 90) deg, got \
                     {deg}"
                )))
            }
        }
        (None, true) => Err(ModelError::parameter(
            "missing parameter `fin_cant_deg`: `cl_delta` is given, so the fin cant angle is \
             needed (deg)",
        )),
        (Some(_), false) => Err(ModelError::parameter(
            "parameter `fin_cant_deg` is given without `cl_delta` (the roll forcing per rad of \
             cant, vs Mach)",
        )),
    }
}

// ------------------------------------------------------------------------------------------
// The kind `linear_axisymmetric`.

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
        name: "mach",
        unit: "1",
        doc: "Mach breakpoints, finite, strictly increasing, at least one; every per-Mach \
              array below has one value per breakpoint, interpolated linearly, end values \
              held outside (required)",
    },
    ParamDoc {
        name: "ca_power_off",
        unit: "1",
        doc: "axial force coefficient CA, motor off, per Mach (required)",
    },
    ParamDoc {
        name: "ca_power_on",
        unit: "1",
        doc: "axial force coefficient CA, motor burning, per Mach (default: ca_power_off)",
    },
    ParamDoc {
        name: "power",
        unit: "1",
        doc: "\"off\" (default) or \"on\": which CA table this instance uses; a flight model \
              enables a power-on instance in burn phases and a power-off one in coast phases",
    },
    ParamDoc {
        name: "cn_alpha",
        unit: "1/rad",
        doc: "normal force slope, CN = cn_alpha alpha_T, per Mach (required)",
    },
    ParamDoc {
        name: "cp_station",
        unit: "m",
        doc: "centre-of-pressure station (aft of the nose), per Mach; exactly one of \
              cp_station and cm_alpha is required",
    },
    ParamDoc {
        name: "cm_alpha",
        unit: "1/rad",
        doc: "pitching moment slope about moment_reference_station, Cm = cm_alpha alpha_T \
              (negative: stable), per Mach; needs cn_alpha non-zero and of one sign at every \
              breakpoint (cp = x_ref - d cm_alpha / cn_alpha); exactly one of cp_station and \
              cm_alpha is required",
    },
    ParamDoc {
        name: "moment_reference_station",
        unit: "m",
        doc: "station (aft of the nose) about which cm_alpha is given; required with cm_alpha, \
              refused with cp_station",
    },
    ParamDoc {
        name: "cm_q",
        unit: "1/rad",
        doc: "pitch damping derivative dCm/d(q d / 2V), also the yaw damping dCn/d(r d / 2V), \
              about the current CM, per Mach (default 0)",
    },
    ParamDoc {
        name: "cl_p",
        unit: "1/rad",
        doc: "roll damping derivative dCl/d(p d / 2V), per Mach (default 0)",
    },
    ParamDoc {
        name: "cl_delta",
        unit: "1/rad",
        doc: "fin-cant roll forcing dCl/d(delta_fin), per Mach; needs fin_cant_deg (default: \
              no forcing)",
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

/// The kind `linear_axisymmetric`.
pub const LINEAR_AXISYMMETRIC: KindInfo = KindInfo {
    name: "linear_axisymmetric",
    doc: "Linear axisymmetric launch-vehicle aerodynamics, coefficients tabulated vs Mach \
          (linear, ends held): axial force -qbar S CA (power-on or power-off table, chosen \
          per instance by `power`) along body x; normal force qbar S cn_alpha alpha_T against \
          the crossflow (v, w) of the air-relative velocity, alpha_T = atan2(hypot(v, w), u); \
          static moment of the normal force at the centre of pressure (cp_station, or \
          cm_alpha about moment_reference_station) transferred to the current CM \
          (cm_station input); pitch/yaw damping qbar S d cm_q (q d/2V), (r d/2V), roll \
          damping qbar S d cl_p (p d/2V) on the body rates relative to the air and fin-cant \
          forcing qbar S d cl_delta delta_fin. Reads the air data of an air_data model.",
    params: PARAMS,
    example_params: r#"{"reference_area": 0.2, "reference_length": 0.5,
        "mach": [0.0, 0.8, 1.2, 2.0, 4.0],
        "ca_power_off": [0.45, 0.50, 0.75, 0.60, 0.45],
        "ca_power_on": [0.35, 0.40, 0.62, 0.50, 0.38],
        "cn_alpha": [10.0, 10.5, 11.5, 10.0, 9.0],
        "cp_station": [5.6, 5.7, 5.9, 5.8, 5.6],
        "cm_q": [-900.0, -950.0, -1000.0, -800.0, -600.0],
        "cl_p": [-8.0, -8.5, -9.0, -7.0, -5.0],
        "cl_delta": [0.9, 1.0, 1.1, 0.9, 0.7], "fin_cant_deg": 0.25, "power": "on"}"#,
    create: LinearAxisymmetric::create,
};

/// How the static moment is given.
enum StaticMoment {
    /// Centre-of-pressure station vs Mach, m.
    Cp(MachTable),
    /// Cm_alpha vs Mach about a fixed reference station (m).
    CmAlpha { cm_alpha: MachTable, x_ref: f64 },
}

/// The column of [`LinearAxisymmetric::columns`] that holds the static moment's table:
/// `cp_station` (m) or `cm_alpha` (1/rad).
#[derive(Clone, Copy)]
enum MomentColumn {
    /// Centre-of-pressure station, m.
    Cp,
    /// Cm_alpha about the fixed reference station `x_ref` (m).
    CmAlpha { x_ref: f64 },
}

/// An instance of kind `linear_axisymmetric`.
pub struct LinearAxisymmetric {
    inputs: AirInputs,
    outputs: LoadOutputs,
    geometry: Geometry,
    /// Against Mach, located once per call: CA, CN_alpha (1/rad), the static moment's table
    /// ([`MomentColumn`]), Cm_q (1/rad), Cl_p (1/rad), Cl_delta (1/rad).
    columns: MachColumns<6>,
    /// What the third column is.
    moment: MomentColumn,
    /// Fin cant angle, rad.
    fin_cant: f64,
}

impl LinearAxisymmetric {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p = Params::new(ctx.params, "linear_axisymmetric", PARAMS)?;
        let geometry = Geometry {
            area: positive("reference_area", "m^2", p.required("reference_area")?)?,
            length: positive("reference_length", "m", p.required("reference_length")?)?,
            min_airspeed: positive(
                "min_airspeed",
                "m/s",
                p.optional("min_airspeed")?.unwrap_or(DEFAULT_MIN_AIRSPEED),
            )?,
        };
        let mach: Vec<f64> = p.required("mach")?;
        let table = |name: &str| -> Result<Option<MachTable>, ModelError> {
            match p.optional::<Vec<f64>>(name)? {
                Some(values) => MachTable::new(name, "mach", &mach, &values).map(Some),
                None => Ok(None),
            }
        };
        let required = |name: &str| -> Result<MachTable, ModelError> {
            table(name)?.ok_or_else(|| {
                ModelError::parameter(format!(
                    "missing required parameter `{name}` (one value per `mach` breakpoint)"
                ))
            })
        };
        let ca_off = required("ca_power_off")?;
        let ca_on = table("ca_power_on")?;
        let ca = if power_on(&p)? {
            ca_on.unwrap_or(ca_off)
        } else {
            ca_off
        };
        let cn_alpha = required("cn_alpha")?;
        let x_ref = p.optional::<f64>("moment_reference_station")?;
        let moment = match (table("cp_station")?, table("cm_alpha")?) {
            (Some(cp), None) => {
                if x_ref.is_some() {
                    return Err(ModelError::parameter(
                        "parameter `moment_reference_station` is given with `cp_station`, \
                         which needs none (it is the reference of `cm_alpha`)",
                    ));
                }
                StaticMoment::Cp(cp)
            }
            (None, Some(cm_alpha)) => {
                let x_ref = x_ref.ok_or_else(|| {
                    ModelError::parameter(
                        "missing parameter `moment_reference_station` (m aft of the nose): \
                         `cm_alpha` is given about it",
                    )
                })?;
                let x_ref = finite("moment_reference_station", "m", x_ref)?;
                let v = cn_alpha.values();
                let one_sign = v.iter().all(|&x| x > 0.0) || v.iter().all(|&x| x < 0.0);
                if !one_sign {
                    return Err(ModelError::parameter(format!(
                        "parameter `cn_alpha` must be non-zero and of one sign at every Mach \
                         breakpoint with `cm_alpha` (the centre of pressure x_ref - d \
                         cm_alpha / cn_alpha must exist), got {v:?}"
                    )));
                }
                StaticMoment::CmAlpha { cm_alpha, x_ref }
            }
            (Some(_), Some(_)) => {
                return Err(ModelError::parameter(
                    "parameters `cp_station` and `cm_alpha` are both given: give exactly one",
                ))
            }
            (None, None) => {
                return Err(ModelError::parameter(
                    "missing parameter: give exactly one of `cp_station` (m, per Mach) and \
                     `cm_alpha` (1/rad, per Mach, with `moment_reference_station`)",
                ))
            }
        };
        let or_zero = |t: Option<MachTable>| match t {
            Some(t) => Ok(t),
            None => MachTable::constant("mach", &mach, 0.0),
        };
        let cm_q = or_zero(table("cm_q")?)?;
        let cl_p = or_zero(table("cl_p")?)?;
        let cl_delta = table("cl_delta")?;
        let fin_cant = fin_cant(&p, cl_delta.is_some())?;
        let cl_delta = or_zero(cl_delta)?;

        let inputs = AirInputs::declare(d);
        let outputs = LoadOutputs::declare(d);
        let (moment_table, moment) = match &moment {
            StaticMoment::Cp(cp) => (cp, MomentColumn::Cp),
            StaticMoment::CmAlpha { cm_alpha, x_ref } => {
                (cm_alpha, MomentColumn::CmAlpha { x_ref: *x_ref })
            }
        };
        let columns = MachColumns::new([&ca, &cn_alpha, moment_table, &cm_q, &cl_p, &cl_delta])?;
        Ok(Box::new(LinearAxisymmetric {
            inputs,
            outputs,
            geometry,
            columns,
            moment,
            fin_cant,
        }))
    }
}

impl Model for LinearAxisymmetric {
    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let flow = self.inputs.read(io)?;
        let m = flow.mach;
        let (alpha_t, e_y, e_z) = crossflow(flow.v);
        let [ca, cn_alpha, moment, cm_q, cl_p, cl_delta] = self.columns.eval(m);
        let (cm, x_ref, cp) = match self.moment {
            MomentColumn::Cp => (0.0, moment, moment),
            MomentColumn::CmAlpha { x_ref } => {
                // cn_alpha is of one sign at the breakpoints, so its interpolant is non-zero.
                let x_cp = x_ref - self.geometry.length * moment / cn_alpha;
                (moment * alpha_t, x_ref, x_cp)
            }
        };
        let c = Coefficients {
            ca,
            cn: cn_alpha * alpha_t,
            cm,
            x_ref,
            cm_q,
            cl_p,
            cl_0: cl_delta * self.fin_cant,
        };
        let (force, moment) = loads(&self.geometry, &flow, &c, e_y, e_z);
        write(io, &self.outputs, &force, &moment, &c, cp);
        Ok(())
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::LIBRARY;
    use rts_plugin_api::decl::PortRole;
    use rts_plugin_api::instance::{Instance, StaticInstance};
    use rts_plugin_api::testing::create;
    use rts_plugin_api::{Buffers, ErrorKind};
    use serde_json::{json, Value};

    /// What the model wrote: force, moment (body), CA, CN, cp station.
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct Out {
        pub f: [f64; 3],
        pub m: [f64; 3],
        pub ca: f64,
        pub cn: f64,
        pub cp: f64,
    }

    /// The inputs of one call.
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct In {
        pub v: [f64; 3],
        pub qbar: f64,
        pub mach: f64,
        pub rate: [f64; 3],
        pub x_cm: f64,
    }

    impl In {
        /// Air-relative speed `speed` at total angle of attack `alpha_t` (rad) in the plane
        /// at roll angle `phi` from the pitch plane (`phi = 0`: w > 0, pure alpha;
        /// `phi = pi/2`: v > 0, pure sideslip). No rates.
        pub fn at(speed: f64, alpha_t: f64, phi: f64, qbar: f64, mach: f64, x_cm: f64) -> In {
            let (s, c) = alpha_t.sin_cos();
            let (sp, cp) = phi.sin_cos();
            In {
                v: [speed * c, speed * s * sp, speed * s * cp],
                qbar,
                mach,
                rate: [0.0; 3],
                x_cm,
            }
        }
    }

    pub(crate) fn speed(v: [f64; 3]) -> f64 {
        (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
    }

    /// Evaluate with airspeed |v|. Inputs: velocity_air_body (3), airspeed, dynamic_pressure,
    /// mach, rate_rel_earth_body (3), cm_station; outputs force (3), moment (3), CA, CN, cp.
    pub(crate) fn eval_with_speed(
        inst: &StaticInstance,
        i: In,
        airspeed: f64,
    ) -> Result<Out, ModelError> {
        let inputs = [
            i.v[0], i.v[1], i.v[2], airspeed, i.qbar, i.mach, i.rate[0], i.rate[1], i.rate[2],
            i.x_cm,
        ];
        let mut o = [f64::NAN; 11];
        inst.derivatives(Buffers {
            time: 0.0,
            stage: 0,
            inputs: &inputs,
            states: &mut [],
            outputs: &mut o,
            derivatives: &mut [],
        })?;
        Ok(Out {
            f: [o[0], o[1], o[2]],
            m: [o[3], o[4], o[5]],
            ca: o[6],
            cn: o[7],
            cp: o[8],
        })
    }

    pub(crate) fn eval(inst: &StaticInstance, i: In) -> Out {
        eval_with_speed(inst, i, speed(i.v)).unwrap()
    }

    /// |a - b| <= tol * max(1, |b|) componentwise.
    pub(crate) fn close(a: &[f64], b: &[f64], tol: f64, what: &str) {
        for k in 0..a.len() {
            assert!(
                (a[k] - b[k]).abs() <= tol * b[k].abs().max(1.0),
                "{what}[{k}]: {} vs {} (diff {:e})",
                a[k],
                b[k],
                a[k] - b[k]
            );
        }
    }

    pub(crate) fn linear(params: Value) -> Result<StaticInstance, ModelError> {
        create(&LIBRARY, "linear_axisymmetric", params)
    }

    /// Tables chosen so that the hand values below are round numbers.
    pub(crate) fn hand_params() -> Value {
        json!({
            "reference_area": 0.2, "reference_length": 0.5,
            "mach": [0.5, 1.0, 2.0],
            "ca_power_off": [0.30, 0.50, 0.40],
            "ca_power_on": [0.25, 0.40, 0.35],
            "cn_alpha": [2.0, 2.4, 2.8],
            "cp_station": [5.0, 5.5, 6.5],
            "cm_q": [-10.0, -20.0, -30.0],
            "cl_p": [-0.1, -0.2, -0.3],
            "cl_delta": [0.02, 0.04, 0.03], "fin_cant_deg": 1.0
        })
    }

    /// `hand_params` without the fin cant (no rolling moment without roll rate).
    pub(crate) fn no_cant() -> Value {
        without(without(hand_params(), "cl_delta"), "fin_cant_deg")
    }

    pub(crate) fn with(mut base: Value, key: &str, value: Value) -> Value {
        base[key] = value;
        base
    }

    pub(crate) fn without(mut base: Value, key: &str) -> Value {
        base.as_object_mut().unwrap().remove(key);
        base
    }

    #[test]
    fn ports_follow_the_contract() {
        let inst = linear(hand_params()).unwrap();
        rts_plugin_api::testing::assert_documented(&inst);
        let got = rts_plugin_api::testing::port_table(&inst);
        use PortRole::{Contribution as C, Input as I, Output as O};
        assert_eq!(
            got,
            vec![
                ("velocity_air_body", I, 3, "m/s", "body", 0),
                ("airspeed", I, 1, "m/s", "none", 0),
                ("dynamic_pressure", I, 1, "Pa", "none", 0),
                ("mach", I, 1, "1", "none", 0),
                ("rate_rel_earth_body", I, 3, "rad/s", "body", 0),
                ("cm_station", I, 1, "m", "station", 0),
                ("force_body", C, 3, "N", "body", 0),
                ("moment_body", C, 3, "N*m", "body", 0),
                ("axial_coefficient", O, 1, "1", "none", 0),
                ("normal_coefficient", O, 1, "1", "none", 0),
                ("cp_station", O, 1, "m", "station", 0),
            ]
        );
    }

    /// The air-data inputs are named, sized, and unit- and frame-labelled as the outputs of
    /// `air_data`, so that a flight model wires them by default.
    #[test]
    fn air_inputs_are_outputs_of_air_data() {
        let air = create(&LIBRARY, "air_data", json!({})).unwrap();
        let inst = linear(hand_params()).unwrap();
        for name in ["velocity_air_body", "airspeed", "dynamic_pressure", "mach"] {
            let ip = inst
                .declaration()
                .ports
                .iter()
                .find(|p| p.name == name)
                .unwrap();
            let src = air
                .declaration()
                .ports
                .iter()
                .find(|p| p.name == name && p.role == PortRole::Output)
                .unwrap();
            assert_eq!(
                (ip.size, &ip.unit, &ip.frame),
                (src.size, &src.unit, &src.frame)
            );
        }
    }

    /// Along the axis: only the axial force, exactly -qbar S CA, and no moment, wherever the
    /// CM is (the axial force acts on the axis).
    #[test]
    fn zero_angle_of_attack_gives_pure_axial_force() {
        let inst = linear(no_cant()).unwrap();
        for x_cm in [2.0, 6.0, 9.0] {
            let o = eval(
                &inst,
                In {
                    v: [400.0, 0.0, 0.0],
                    qbar: 20_000.0,
                    mach: 1.5,
                    rate: [0.0; 3],
                    x_cm,
                },
            );
            // CA(1.5) = 0.5 * 0.50 + 0.5 * 0.40 = 0.45 (one rounding each).
            assert!((o.ca - 0.45).abs() <= 2.0 * f64::EPSILON);
            assert_eq!(o.f, [-(20_000.0 * 0.2) * o.ca, 0.0, 0.0]);
            assert_eq!(o.m, [0.0; 3]);
            assert_eq!(o.cn, 0.0);
        }
        // At rest: all zero, no NaN (V = 0 is floored in the rate terms, qbar = 0).
        let o = eval_with_speed(
            &inst,
            In {
                v: [0.0; 3],
                qbar: 0.0,
                mach: 0.0,
                rate: [1.0, 2.0, 3.0],
                x_cm: 4.0,
            },
            0.0,
        )
        .unwrap();
        assert_eq!([o.f, o.m], [[0.0; 3]; 2]);
    }

    /// Hand computation at Mach 1.5 (halfway between the breakpoints 1 and 2), alpha 0.05 rad
    /// in the pitch plane, qbar 20 kPa, S = 0.2 m^2, d = 0.5 m, CM at station 4 m:
    /// CA = 0.45, CN_alpha = 2.6, x_cp = 6.0, Cm_q = -25, Cl_p = -0.25, Cl_delta = 0.035.
    /// qS = 4000 N, qSd = 2000 N m. F_x = -1800 N; CN = 0.13, N = 520 N, F_z = -520 N;
    /// static M_y = qS (x_cm - x_cp) CN = 4000 (-2) 0.13 = -1040 N m.
    /// With p, q, r = 2, 0.4, -0.3 rad/s and V = 400 m/s (d/2V = 6.25e-4 s):
    /// L = 2000 (-0.25 * 2 * 6.25e-4 + 0.035 * 1 deg) = -0.625 + 70 * 0.0174532925199433
    ///   = 0.596730476396031 N m;
    /// M_y = -1040 + 2000 (-25)(0.4 * 6.25e-4) = -1040 - 12.5 = -1052.5 N m;
    /// M_z = 2000 (-25)(-0.3 * 6.25e-4) = 9.375 N m.
    /// The model's values differ from these by a few dozen roundings (~1e-16 relative each);
    /// 1e-12 relative allows that and nothing else: a wrong interpolation weight, sign or arm
    /// changes a value by 1e-3 relative or more.
    #[test]
    fn force_and_moment_between_table_points_match_a_hand_computation() {
        let inst = linear(hand_params()).unwrap();
        let mut i = In::at(400.0, 0.05, 0.0, 20_000.0, 1.5, 4.0);
        let o = eval(&inst, i);
        close(&o.f, &[-1800.0, 0.0, -520.0], 1e-12, "F");
        // Roll: the fin-cant forcing alone, 2000 * 0.035 * 1 deg.
        close(
            &o.m,
            &[1.221_730_476_396_031, -1040.0, 0.0],
            1e-12,
            "M (no rate)",
        );
        close(
            &[o.ca, o.cn, o.cp],
            &[0.45, 0.13, 6.0],
            1e-12,
            "coefficients",
        );
        i.rate = [2.0, 0.4, -0.3];
        let o = eval(&inst, i);
        close(&o.f, &[-1800.0, 0.0, -520.0], 1e-12, "F");
        close(
            &o.m,
            &[0.596_730_476_396_031, -1052.5, 9.375],
            1e-12,
            "M (rates)",
        );

        // Another weight: Mach 0.6 is 1/5 of the way from 0.5 to 1.0.
        // CA = 0.34, CN_alpha = 2.08, x_cp = 5.1; alpha 0.1 rad, qbar 1000 Pa, CM at 4.1 m:
        // qS = 200 N; F_x = -68 N; N = 200 * 0.208 = 41.6 N; M_y = 200 (-1.0) 0.208 = -41.6.
        let o = eval(&inst, In::at(200.0, 0.1, 0.0, 1000.0, 0.6, 4.1));
        close(&o.f, &[-68.0, 0.0, -41.6], 1e-12, "F at Mach 0.6");
        // Roll forcing only (no rate): 200 * 0.5 * 0.024 * 1 deg.
        let l = 100.0 * 0.024 * 1f64.to_radians();
        close(&o.m, &[l, -41.6, 0.0], 1e-12, "M at Mach 0.6");
        // Above the last breakpoint the Mach-2 values hold.
        let o = eval(&inst, In::at(200.0, 0.1, 0.0, 1000.0, 7.0, 4.1));
        close(&[o.ca, o.cn, o.cp], &[0.40, 0.28, 6.5], 1e-15, "held");
    }

    /// Centre of pressure aft of the CM: a restoring moment for positive alpha (nose-down,
    /// M_y < 0) and for positive sideslip (nose toward the velocity, M_z > 0); CP forward of
    /// the CM: the opposite. The moment equals r x F with r the CP relative to the CM,
    /// computed independently here.
    #[test]
    fn cp_aft_of_cm_is_statically_stable() {
        let inst = linear(no_cant()).unwrap();
        // x_cp(1.0) = 5.5 m.
        for (x_cm, stable) in [(4.0, true), (7.0, false)] {
            let pitch = eval(&inst, In::at(300.0, 0.08, 0.0, 5e4, 1.0, x_cm));
            let yaw = eval(
                &inst,
                In::at(300.0, 0.08, std::f64::consts::FRAC_PI_2, 5e4, 1.0, x_cm),
            );
            assert_eq!(pitch.m[1] < 0.0, stable, "pitch {:?}", pitch.m);
            assert_eq!(yaw.m[2] > 0.0, stable, "yaw {:?}", yaw.m);
            for o in [pitch, yaw] {
                let r = [-(5.5 - x_cm), 0.0, 0.0];
                let f = o.f;
                let rxf = [
                    r[1] * f[2] - r[2] * f[1],
                    r[2] * f[0] - r[0] * f[2],
                    r[0] * f[1] - r[1] * f[0],
                ];
                close(&o.m, &rxf, 1e-12, "r x F");
            }
        }
        // CM at the CP: no static moment.
        let o = eval(&inst, In::at(300.0, 0.08, 0.7, 5e4, 1.0, 5.5));
        assert_eq!(o.m, [0.0; 3]);
    }

    /// Moment about x_ref of the normal force at x_cp: M_y = (x_ref - x_cp) N, so
    /// Cm = M_y / (qbar S d) = CN_alpha alpha (x_ref - x_cp) / d, i.e.
    /// cm_alpha = cn_alpha (x_ref - x_cp) / d and x_cp = x_ref - d cm_alpha / cn_alpha.
    /// The forms agree at every Mach breakpoint (and where the CP is constant); between
    /// breakpoints of a moving CP they interpolate different quantities.
    #[test]
    fn cm_alpha_form_is_equivalent_to_the_cp_form() {
        let cp_form = linear(hand_params()).unwrap();
        let x_ref = 4.5;
        // cn_alpha (x_ref - cp) / d = 2.0(-0.5)/0.5, 2.4(-1.0)/0.5, 2.8(-2.0)/0.5.
        let cm_alpha = [-2.0, -4.8, -11.2];
        let base = without(hand_params(), "cp_station");
        let cm_form = linear(with(
            with(base, "cm_alpha", json!(cm_alpha)),
            "moment_reference_station",
            json!(x_ref),
        ))
        .unwrap();
        let mut n = 0;
        for mach in [0.3, 0.5, 1.0, 2.0, 3.0] {
            for (alpha_t, phi) in [(0.0, 0.0), (0.02, 0.0), (0.07, 1.1), (0.15, -2.5)] {
                for x_cm in [3.0, 5.7] {
                    let mut i = In::at(500.0, alpha_t, phi, 3e4, mach, x_cm);
                    i.rate = [1.0, -0.2, 0.3];
                    let a = eval(&cp_form, i);
                    let b = eval(&cm_form, i);
                    // Same loads up to the rounding of the two groupings of the same terms;
                    // the moment is a difference of terms of ~1e4 N m.
                    close(&b.f, &a.f, 1e-12, "F");
                    let scale = 3e4 * 0.2 * 2.8 * 0.15 * 3.0;
                    for k in 0..3 {
                        assert!(
                            (b.m[k] - a.m[k]).abs() <= 1e-12 * scale,
                            "M {:?} {:?}",
                            b.m,
                            a.m
                        );
                    }
                    assert!((b.cp - a.cp).abs() <= 1e-13 * a.cp, "{} {}", b.cp, a.cp);
                    n += 1;
                }
            }
        }
        assert_eq!(n, 40);
        // Between breakpoints with a moving CP: the cp form interpolates x_cp (6.0 at Mach
        // 1.5), the cm_alpha form cm_alpha and cn_alpha: 4.5 - 0.5 (-8.0) / 2.6 = 6.0384615...
        let i = In::at(500.0, 0.05, 0.0, 3e4, 1.5, 4.0);
        assert!((eval(&cp_form, i).cp - 6.0).abs() < 1e-14);
        assert!((eval(&cm_form, i).cp - (4.5 + 4.0 / 2.6)).abs() < 1e-14);
        // With a constant CP the two agree between breakpoints too.
        let cp_const = linear(with(hand_params(), "cp_station", json!([6.0, 6.0, 6.0]))).unwrap();
        let cm_const = linear(with(
            with(
                without(hand_params(), "cp_station"),
                "cm_alpha",
                json!([2.0 * -3.0, 2.4 * -3.0, 2.8 * -3.0]),
            ),
            "moment_reference_station",
            json!(4.5),
        ))
        .unwrap();
        for mach in [0.7, 1.5, 1.9] {
            let i = In::at(500.0, 0.05, 0.4, 3e4, mach, 4.0);
            let (a, b) = (eval(&cp_const, i), eval(&cm_const, i));
            close(&b.f, &a.f, 1e-12, "F");
            close(&b.m, &a.m, 1e-12, "M");
        }
    }

    /// Roll damping qbar S d Cl_p (p d / 2V) and the fin-cant forcing qbar S d Cl_delta delta:
    /// the forcing is independent of the rate, the damping proportional to it, and the two
    /// cancel at the steady spin p = -2 V Cl_delta delta / (d Cl_p).
    #[test]
    fn roll_damping_and_fin_cant_forcing() {
        let inst = linear(hand_params()).unwrap();
        let delta = 1f64.to_radians();
        let (qbar, v, mach) = (2e4, 400.0, 1.0); // Cl_p = -0.2, Cl_delta = 0.04
        let qsd = qbar * 0.2 * 0.5;
        let roll = |p: f64, speed: f64| {
            let mut i = In::at(speed, 0.0, 0.0, qbar, mach, 4.0);
            i.rate = [p, 0.0, 0.0];
            eval(&inst, i).m
        };
        let forcing = qsd * 0.04 * delta;
        close(&roll(0.0, v), &[forcing, 0.0, 0.0], 1e-14, "forcing");
        for p in [-30.0, 5.0, 60.0] {
            let damping = qsd * -0.2 * (p * 0.5 / (2.0 * v));
            close(
                &roll(p, v),
                &[forcing + damping, 0.0, 0.0],
                1e-13,
                "damping",
            );
            // Damping opposes the spin.
            assert!((roll(p, v)[0] - forcing) * p < 0.0);
        }
        let p_ss = -2.0 * v * 0.04 * delta / (0.5 * -0.2);
        // 2 (400)(0.04) / (0.5 (0.2)) = 320 rad/s per rad of cant: 320 * 1 deg = 5.585 rad/s.
        assert!((p_ss - 5.585_053_606_381_854).abs() < 1e-12, "{p_ss}");
        assert!(
            roll(p_ss, v)[0].abs() <= 1e-12 * forcing,
            "{:?}",
            roll(p_ss, v)
        );
        // Without fin cant: no forcing.
        let plain = linear(no_cant()).unwrap();
        let o = eval(&plain, In::at(v, 0.0, 0.0, qbar, mach, 4.0));
        assert_eq!(o.m, [0.0; 3]);
        // Below min_airspeed (0.1 m/s) the rate term uses 0.1 m/s, qbar is taken as given.
        let slow = roll(5.0, 0.05);
        let expect = forcing + qsd * -0.2 * (5.0 * 0.5 / 0.2);
        close(&slow, &[expect, 0.0, 0.0], 1e-13, "floored");
    }

    /// Pitch and yaw damping with the same Cm_q (axial symmetry), opposing the rates.
    #[test]
    fn pitch_and_yaw_damping() {
        let inst = linear(no_cant()).unwrap();
        let mut i = In::at(250.0, 0.0, 0.0, 1e4, 2.0, 6.5); // Cm_q = -30
        i.rate = [0.0, 0.3, -0.2];
        let o = eval(&inst, i);
        let qsd = 1e4 * 0.2 * 0.5;
        let k = qsd * -30.0 * 0.5 / (2.0 * 250.0);
        close(&o.m, &[0.0, k * 0.3, k * -0.2], 1e-14, "damping");
        assert!(o.m[1] < 0.0 && o.m[2] > 0.0);
    }

    /// Sideslip only: the normal force is along -y (against v), there is no z force and no
    /// pitching moment; and rolling the flow about x rolls the loads with it (axial symmetry).
    #[test]
    fn crossflow_direction_with_sideslip_only() {
        let inst = linear(hand_params()).unwrap();
        // v = (u, v, 0), v > 0 (beta > 0); Mach 1.5: CN_alpha = 2.6, x_cp = 6.
        let i = In::at(400.0, 0.05, std::f64::consts::FRAC_PI_2, 20_000.0, 1.5, 4.0);
        let i = In {
            v: [i.v[0], i.v[1], 0.0],
            ..i
        };
        let o = eval(&inst, i);
        // The same magnitudes as the pitch-plane hand computation, turned to y.
        close(&o.f, &[-1800.0, -520.0, 0.0], 1e-12, "F");
        // M_z = -(x_cm - x_cp) N = 2 * 520 (nose turns toward +y, the velocity side).
        close(&o.m, &[1.221_730_476_396_031, 0.0, 1040.0], 1e-12, "M");
        assert_eq!(o.f[2], 0.0);
        assert_eq!(o.m[1], 0.0);

        // Axial symmetry: rolling the air velocity and the rates by phi about x rolls the force
        // and the moment by phi.
        let mut base = In::at(400.0, 0.09, 0.0, 20_000.0, 1.2, 4.3);
        base.rate = [3.0, 0.2, -0.1];
        let o0 = eval(&inst, base);
        for phi in [0.3, 1.0, 2.2, -2.9] {
            let (s, c) = f64::sin_cos(phi);
            let rot = |x: [f64; 3]| [x[0], c * x[1] - s * x[2], s * x[1] + c * x[2]];
            let i = In {
                v: rot(base.v),
                rate: rot(base.rate),
                ..base
            };
            let o = eval(&inst, i);
            let scale = 2e4 * 0.2 * 2.5;
            for k in 0..3 {
                assert!(
                    (o.f[k] - rot(o0.f)[k]).abs() <= 1e-13 * scale,
                    "F phi {phi}"
                );
                assert!(
                    (o.m[k] - rot(o0.m)[k]).abs() <= 1e-13 * scale * 2.0,
                    "M phi {phi}"
                );
            }
        }
    }

    #[test]
    fn power_selects_the_axial_table() {
        let i = In::at(400.0, 0.0, 0.0, 20_000.0, 1.5, 4.0);
        let on = linear(with(hand_params(), "power", json!("on"))).unwrap();
        let off = linear(with(hand_params(), "power", json!("off"))).unwrap();
        let default = linear(hand_params()).unwrap();
        // CA on (1.5) = 0.375, off 0.45.
        close(&[eval(&on, i).f[0]], &[-1500.0], 1e-13, "on");
        close(&[eval(&off, i).f[0]], &[-1800.0], 1e-13, "off");
        assert_eq!(eval(&default, i).f, eval(&off, i).f);
        // Power on without a power-on table: the power-off table.
        let on_only_off = linear(with(
            without(hand_params(), "ca_power_on"),
            "power",
            json!("on"),
        ))
        .unwrap();
        assert_eq!(eval(&on_only_off, i).f, eval(&off, i).f);
    }

    #[test]
    fn bad_inputs_are_domain_errors() {
        let inst = linear(hand_params()).unwrap();
        let good = In::at(400.0, 0.05, 0.0, 20_000.0, 1.5, 4.0);
        let cases = [
            (In { qbar: -1.0, ..good }, 400.0),
            (
                In {
                    qbar: f64::NAN,
                    ..good
                },
                400.0,
            ),
            (
                In {
                    mach: f64::NAN,
                    ..good
                },
                400.0,
            ),
            (In { mach: -0.1, ..good }, 400.0),
            (
                In {
                    x_cm: f64::INFINITY,
                    ..good
                },
                400.0,
            ),
            (
                In {
                    v: [f64::NAN, 0.0, 0.0],
                    ..good
                },
                400.0,
            ),
            (
                In {
                    rate: [0.0, f64::NAN, 0.0],
                    ..good
                },
                400.0,
            ),
            (good, -1.0),
            (good, f64::INFINITY),
        ];
        for (i, airspeed) in cases {
            let e = eval_with_speed(&inst, i, airspeed).unwrap_err();
            assert_eq!(e.kind, ErrorKind::Domain, "{i:?} {airspeed}");
        }
    }

    fn parameter_error(params: Value, needle: &str) {
        let e = linear(params.clone()).err().unwrap();
        assert_eq!(e.kind, ErrorKind::Parameter, "{params}");
        assert!(e.message.contains(needle), "{params}: {}", e.message);
    }

    #[test]
    fn parameters_are_validated() {
        let h = hand_params;
        parameter_error(without(h(), "reference_area"), "`reference_area`");
        parameter_error(
            with(h(), "reference_length", json!(0.0)),
            "`reference_length`",
        );
        parameter_error(without(h(), "mach"), "`mach`");
        parameter_error(
            with(h(), "mach", json!([0.5, 2.0, 1.0])),
            "strictly increasing",
        );
        parameter_error(with(h(), "cn_alpha", json!([1.0, 2.0])), "`cn_alpha`");
        parameter_error(without(h(), "ca_power_off"), "`ca_power_off`");
        parameter_error(with(h(), "power", json!("full")), "`power`");
        parameter_error(with(h(), "cm_alpha", json!([0.0, 0.0, 0.0])), "both given");
        parameter_error(without(h(), "cp_station"), "exactly one");
        parameter_error(
            with(h(), "moment_reference_station", json!(1.0)),
            "`moment_reference_station`",
        );
        let cm = with(
            without(h(), "cp_station"),
            "cm_alpha",
            json!([-1.0, -1.0, -1.0]),
        );
        parameter_error(cm.clone(), "`moment_reference_station`");
        let cm = with(cm, "moment_reference_station", json!(4.0));
        linear(cm.clone()).unwrap();
        parameter_error(
            with(cm.clone(), "cn_alpha", json!([1.0, 0.0, 1.0])),
            "one sign",
        );
        parameter_error(with(cm, "cn_alpha", json!([1.0, -1.0, 1.0])), "one sign");
        parameter_error(without(h(), "fin_cant_deg"), "`fin_cant_deg`");
        parameter_error(without(h(), "cl_delta"), "`fin_cant_deg`");
        parameter_error(with(h(), "fin_cant_deg", json!(95.0)), "`fin_cant_deg`");
        parameter_error(with(h(), "min_airspeed", json!(-0.1)), "`min_airspeed`");
        parameter_error(with(h(), "cd", json!(0.1)), "unknown parameter `cd`");
        parameter_error(with(h(), "cm_q", json!("x")), "`cm_q`");
        // A single Mach point: constant coefficients.
        linear(json!({
            "reference_area": 1.0, "reference_length": 1.0, "mach": [0.0],
            "ca_power_off": [0.5], "cn_alpha": [2.0], "cp_station": [3.0]
        }))
        .unwrap();
    }

    #[test]
    fn example_params_create() {
        rts_plugin_api::testing::check_examples(&LIBRARY).unwrap();
    }
}
