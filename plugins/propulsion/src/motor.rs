//! The motor shared by `fixed_motor` and `gimballed_motor`: thrust curve and reference
//! condition, altitude correction, mass flow, propellant state, burnout event, thrust point,
//! nozzle exit and the contributions `force_body`, `moment_body` and `exhaust_tensor`.
//!
//! The equations are documented with the kind `fixed_motor` ([`crate::fixed_motor`]); a kind
//! built on [`MotorCore`] differs only in the thrust axis it passes to [`MotorCore::write`]
//! (fixed, or deflected by a gimbal: [`crate::gimballed_motor`]).
//!
//! A kind declares the core's ports first ([`MotorCore::create`]: state `propellant_mass`;
//! inputs `pressure`, `cm_station`, `time`; contributions `force_body`, `moment_body`,
//! `exhaust_tensor`; outputs `mass_flow`, `thrust`; event `burnout`), then its own.

use rts_plugin_api::finite::non_negative_finite;
use rts_plugin_api::params::Params;
use rts_plugin_api::{
    CreateContext, Declarer, Direction, Input, Io, IoMut, ModelError, Output, State,
};
use serde::Deserialize;

use crate::common::{
    before_start, corners, cross, declare_breakpoint, dot, finite, non_negative, positive,
    scalar_time_table, time_table, Clock,
};
use crate::rasp;
use crate::table::{AfterEnd, Table};

/// Standard gravity, m/s^2 (the default `g0`).
pub const STANDARD_GRAVITY: f64 = 9.80665;
/// Standard sea-level pressure, Pa (the default `reference_pressure`).
pub const SEA_LEVEL_PRESSURE: f64 = 101_325.0;
/// Relative allowance of the create-time propellant balance (rounding of the table integral).
pub const BALANCE_RTOL: f64 = 1e-9;
/// Default absolute tolerance of `propellant_mass`, relative to the initial propellant.
pub const PROPELLANT_ATOL_REL: f64 = 1e-6;

/// The parameter documentation of a motor kind: the core's parameters (thrust curve,
/// reference, exit area, flow, propellant, burnout, geometry, direction and misalignment)
/// followed by the kind's own `ParamDoc`s given as arguments.
macro_rules! motor_params {
    ($($extra:expr),* $(,)?) => {
        &[
            ParamDoc {
                name: "thrust",
                unit: "s, N",
                doc: "thrust curve at the reference condition: {\"time\": [...], \"thrust\": [...]}, \
                      time since ignition (s, from 0, strictly increasing), thrust >= 0 (N); zero \
                      after the last point; exactly one of thrust and eng is required",
            },
            ParamDoc {
                name: "eng",
                unit: "1",
                doc: "thrust curve as the text of a RASP .eng file (one motor; (0, 0) prepended if \
                      the curve starts later, a final zero point appended if missing); its header's \
                      propellant mass is the default propellant_mass; exactly one of thrust and eng",
            },
            ParamDoc {
                name: "eng_file",
                unit: "path",
                doc: "a RASP .eng file to read the thrust curve from, relative to the flight-model \
                      file's folder (or absolute); as `eng` otherwise; at most one of eng and \
                      eng_file",
            },
            ParamDoc {
                name: "reference",
                unit: "1",
                doc: "condition of the thrust curve: \"vacuum\" or \"sea_level\" (test stand at \
                      reference_pressure; F_vac = F_ref + p_ref A_e at points with F_ref > 0); \
                      required when exit_area > 0, default \"vacuum\" otherwise (no effect then)",
            },
            ParamDoc {
                name: "reference_pressure",
                unit: "Pa",
                doc: "ambient pressure of a sea_level curve, >= 0 (default 101325); only with \
                      reference \"sea_level\"",
            },
            ParamDoc {
                name: "exit_area",
                unit: "m^2",
                doc: "nozzle exit area A_e >= 0 for the altitude correction F = max(0, F_vac - p A_e) \
                      (default 0: no correction, F = F_ref, pressure not read)",
            },
            ParamDoc {
                name: "isp_vacuum",
                unit: "s",
                doc: "vacuum specific impulse > 0: mdot = F_vac / (g0 isp_vacuum); at most one of \
                      isp_vacuum and mass_flow; with neither, the flow is proportional to F_vac and \
                      uses up propellant_mass exactly at the end of the curve",
            },
            ParamDoc {
                name: "g0",
                unit: "m/s^2",
                doc: "standard gravity of the Isp definition, > 0 (default 9.80665); only with \
                      isp_vacuum",
            },
            ParamDoc {
                name: "mass_flow",
                unit: "s, kg/s",
                doc: "propellant flow table {\"time\": [...], \"mass_flow\": [...]}, time since \
                      ignition (s, from 0), flow >= 0 (kg/s); zero after the last point",
            },
            ParamDoc {
                name: "propellant_mass",
                unit: "kg",
                doc: "initial propellant of this motor, > 0 (initial value of the state \
                      propellant_mass); required unless eng is given, whose header value it overrides",
            },
            ParamDoc {
                name: "burnout",
                unit: "1",
                doc: "what the burnout event indicator is: \"time\" (default; remaining burn time, s) \
                      or \"propellant\" (remaining propellant, kg)",
            },
            ParamDoc {
                name: "thrust_station",
                unit: "m",
                doc: "station of the thrust point (aft of the nose along body x), required",
            },
            ParamDoc {
                name: "exit_station",
                unit: "m",
                doc: "station of the nozzle-exit centre, for the exhaust tensor (default \
                      thrust_station)",
            },
            ParamDoc {
                name: "exit_radius",
                unit: "m",
                doc: "nozzle exit radius R_e >= 0 of the exhaust disc in the exhaust tensor (default \
                      sqrt(exit_area / pi))",
            },
            ParamDoc {
                name: "direction_body",
                unit: "1",
                doc: "thrust direction before misalignment, body axes, a unit vector (norm within \
                      1e-3 of 1; normalised) (default [1, 0, 0], towards the nose)",
            },
            ParamDoc {
                name: "misalignment_deg",
                unit: "deg",
                doc: "[pitch, yaw] rotations of the thrust axis, pitch about body +y then yaw about \
                      body +z, right-handed, each within +-45 (default [0, 0]); for the default \
                      direction d = (cos p cos y, cos p sin y, -sin p)",
            },
            ParamDoc {
                name: "lateral_offset",
                unit: "m",
                doc: "[y, z] body-axis offset of the thrust point and the nozzle exit from the body \
                      x axis (default [0, 0])",
            },
            $($extra,)*
        ]
    };
}
pub(crate) use motor_params;

/// Thrust table reference condition.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Reference {
    /// The curve is the vacuum thrust.
    Vacuum,
    /// The curve was measured at `reference_pressure`.
    SeaLevel,
}

/// What the burnout indicator measures.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Burnout {
    /// Remaining burn time, s.
    Time,
    /// Remaining propellant, kg.
    Propellant,
}

/// Unit vector of `d0` rotated by `pitch` about +y then `yaw` about +z (rad, right-handed).
pub fn misaligned_direction(d0: [f64; 3], pitch: f64, yaw: f64) -> [f64; 3] {
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    // R_y(pitch) d0
    let a = [cp * d0[0] + sp * d0[2], d0[1], -sp * d0[0] + cp * d0[2]];
    // R_z(yaw) a
    [cy * a[0] - sy * a[1], sy * a[0] + cy * a[1], a[2]]
}

/// The exhaust tensor mdot [(r.r) 1 - r r^T + J_e] (row-major, kg*m^2/s) of a nozzle exit at
/// `r` (m, body, from the CM) with a uniform exit disc of radius `radius` (m) and normal x.
pub fn exhaust_tensor(mdot: f64, r: [f64; 3], radius: f64) -> [f64; 9] {
    let rr = dot(r, r);
    let j = [
        radius * radius / 2.0,
        radius * radius / 4.0,
        radius * radius / 4.0,
    ];
    let mut e = [0.0; 9];
    for i in 0..3 {
        for k in 0..3 {
            let diag = if i == k { rr + j[i] } else { 0.0 };
            e[3 * i + k] = mdot * (diag - r[i] * r[k]);
        }
    }
    e
}

/// The state of the motor at one evaluation, from [`MotorCore::evaluate`].
#[derive(Clone, Copy, Debug)]
pub struct Operating {
    /// Time since ignition, s.
    pub tau: f64,
    /// Remaining propellant, kg.
    pub propellant: f64,
    /// Thrust magnitude, N.
    pub thrust: f64,
    /// Mass flow, kg/s.
    pub mass_flow: f64,
    /// Thrust point from the current CM, body axes, m.
    pub r_thrust: [f64; 3],
    /// Nozzle-exit centre from the current CM, body axes, m.
    pub r_exit: [f64; 3],
}

/// The thrust, flow and geometry of a motor instance and the handles of its core ports.
pub struct MotorCore {
    kind: &'static str,
    /// Vacuum thrust vs time since ignition, N.
    thrust_vac: Table,
    /// Mass flow vs time since ignition, kg/s.
    flow: Table,
    /// `flow` is tabulated at the points of `thrust_vac` (the flow from the Isp or
    /// proportional to the thrust): both are interpolated with one search.
    shared_axis: bool,
    exit_area: f64,
    /// Unit thrust axis, body, with the misalignment (the neutral axis of a gimbal).
    direction: [f64; 3],
    thrust_station: f64,
    exit_station: f64,
    lateral: [f64; 2],
    exit_radius: f64,
    burn_end: f64,
    burnout_mode: Burnout,
    clock: Clock,
    // ports
    propellant: State,
    pressure: Input,
    cm_station: Input,
    time: Input,
    force_out: Output,
    moment_out: Output,
    exhaust_out: Output,
    mass_flow_out: Output,
    thrust_out: Output,
    burnout_out: Output,
    /// Breakpoint: host time of the next curve point, s.
    breakpoint_out: Output,
    /// The points of the thrust and flow curves, sorted, s since ignition.
    corners: Vec<f64>,
}

impl MotorCore {
    /// Read the core parameters from `p` and declare the core ports (see the module
    /// documentation), for kind `kind`.
    pub fn create(
        ctx: &CreateContext<'_>,
        p: &Params<'_>,
        kind: &'static str,
        d: &mut Declarer,
    ) -> Result<Self, ModelError> {
        // --- thrust curve at the reference condition
        let thrust_param: Option<serde_json::Value> = p.optional("thrust")?;
        let eng_text: Option<String> = match (p.optional("eng")?, p.optional::<String>("eng_file")?)
        {
            (Some(_), Some(_)) => {
                return Err(ModelError::parameter(
                    "give at most one of the parameters `eng` and `eng_file`",
                ))
            }
            (Some(text), None) => Some(text),
            (None, Some(file)) => {
                let path = ctx.resolve_path(&file);
                Some(std::fs::read_to_string(&path).map_err(|e| {
                    ModelError::parameter(format!(
                        "parameter `eng_file`: cannot read {}: {e}",
                        path.display()
                    ))
                })?)
            }
            (None, None) => None,
        };
        let (thrust_ref, header_propellant) = match (thrust_param, eng_text) {
            (Some(_), Some(_)) => {
                return Err(ModelError::parameter(
                    "give exactly one of the parameters `thrust` and `eng`, not both",
                ))
            }
            (None, None) => {
                return Err(ModelError::parameter(
                    "missing the thrust curve: give `thrust` {\"time\": [...], \"thrust\": \
                     [...]} (s, N) or `eng` (RASP .eng text)",
                ))
            }
            (Some(table), None) => (
                time_table("thrust", "thrust", &table, AfterEnd::Zero, true)?,
                None,
            ),
            (None, Some(text)) => {
                let curve = rasp::parse(&text)
                    .map_err(|e| ModelError::parameter(format!("parameter `eng`: {e}")))?;
                for note in &curve.notes {
                    ctx.logger
                        .warn(&format!("eng curve `{}`: {note}", curve.name));
                }
                let header = curve.propellant_mass;
                let table =
                    scalar_time_table("eng", curve.time, curve.thrust, AfterEnd::Zero, true)?;
                (table, Some(header))
            }
        };
        if thrust_ref.y().iter().all(|&f| f == 0.0) {
            return Err(ModelError::parameter(
                "the thrust curve has no positive thrust",
            ));
        }

        // --- reference condition and altitude correction
        let exit_area = match p.optional::<f64>("exit_area")? {
            Some(a) => non_negative("exit_area", a, "m^2")?,
            None => 0.0,
        };
        let reference: Option<Reference> = p.optional("reference")?;
        let reference = match reference {
            Some(r) => r,
            None if exit_area > 0.0 => {
                return Err(ModelError::parameter(
                    "missing parameter `reference` (\"vacuum\" or \"sea_level\"): with \
                     exit_area > 0 the condition of the thrust curve matters",
                ))
            }
            None => Reference::Vacuum,
        };
        let reference_pressure: Option<f64> = p.optional("reference_pressure")?;
        let p_ref = match (reference, reference_pressure) {
            (Reference::Vacuum, Some(_)) => {
                return Err(ModelError::parameter(
                    "parameter `reference_pressure` is only used with reference \"sea_level\"",
                ))
            }
            (Reference::Vacuum, None) => 0.0,
            (Reference::SeaLevel, Some(v)) => non_negative("reference_pressure", v, "Pa")?,
            (Reference::SeaLevel, None) => SEA_LEVEL_PRESSURE,
        };
        let thrust_vac = thrust_ref
            .map(|f| if f > 0.0 { f + p_ref * exit_area } else { 0.0 })
            .map_err(|e| ModelError::parameter(format!("vacuum thrust table: {e}")))?;

        // --- propellant
        let propellant_mass = match (p.optional::<f64>("propellant_mass")?, header_propellant) {
            (Some(m), _) => positive("propellant_mass", m, "kg")?,
            (None, Some(m)) if m > 0.0 => m,
            (None, Some(_)) => {
                return Err(ModelError::parameter(
                    "the eng header's propellant mass is 0: give `propellant_mass` (kg)",
                ))
            }
            (None, None) => {
                return Err(ModelError::parameter(
                    "missing required parameter `propellant_mass` (kg)",
                ))
            }
        };

        // --- mass flow
        let isp: Option<f64> = p.optional("isp_vacuum")?;
        let g0: Option<f64> = p.optional("g0")?;
        let flow_param: Option<serde_json::Value> = p.optional("mass_flow")?;
        if g0.is_some() && isp.is_none() {
            return Err(ModelError::parameter(
                "parameter `g0` is only used with `isp_vacuum`",
            ));
        }
        let flow = match (isp, flow_param) {
            (Some(_), Some(_)) => {
                return Err(ModelError::parameter(
                    "give at most one of the parameters `isp_vacuum` and `mass_flow`",
                ))
            }
            (Some(isp), None) => {
                let isp = positive("isp_vacuum", isp, "s")?;
                let g0 = positive("g0", g0.unwrap_or(STANDARD_GRAVITY), "m/s^2")?;
                thrust_vac
                    .map(|f| f / (g0 * isp))
                    .map_err(|e| ModelError::parameter(format!("parameter `isp_vacuum`: {e}")))?
            }
            (None, Some(table)) => {
                time_table("mass_flow", "mass_flow", &table, AfterEnd::Zero, true)?
            }
            (None, None) => {
                let impulse = thrust_vac.integral();
                thrust_vac
                    .map(|f| propellant_mass * f / impulse)
                    .map_err(|e| ModelError::parameter(format!("proportional flow: {e}")))?
            }
        };
        let consumed = flow.integral();
        let burn_end = thrust_vac.last_x().max(flow.last_x());

        let burnout_mode: Burnout = p.optional("burnout")?.unwrap_or(Burnout::Time);
        match burnout_mode {
            Burnout::Time if consumed > propellant_mass * (1.0 + BALANCE_RTOL) => {
                return Err(ModelError::parameter(format!(
                    "the flow consumes {consumed} kg over the curve but propellant_mass is \
                     {propellant_mass} kg: the propellant would run out before the burnout \
                     event (a thrust discontinuity); give more propellant, a higher \
                     isp_vacuum, or burnout \"propellant\""
                )))
            }
            Burnout::Propellant if consumed < propellant_mass * (1.0 - BALANCE_RTOL) => {
                return Err(ModelError::parameter(format!(
                    "with burnout \"propellant\" the flow must use up the propellant, but it \
                     consumes {consumed} kg of {propellant_mass} kg over the curve: the event \
                     would never fire; use burnout \"time\""
                )))
            }
            _ => {}
        }

        // --- geometry
        let thrust_station = finite("thrust_station", p.required("thrust_station")?, "m")?;
        let exit_station = match p.optional::<f64>("exit_station")? {
            Some(x) => finite("exit_station", x, "m")?,
            None => thrust_station,
        };
        let exit_radius = match p.optional::<f64>("exit_radius")? {
            Some(r) => non_negative("exit_radius", r, "m")?,
            None => (exit_area / std::f64::consts::PI).sqrt(),
        };
        let lateral: [f64; 2] = p.optional("lateral_offset")?.unwrap_or([0.0; 2]);
        for (k, v) in lateral.iter().enumerate() {
            finite(&format!("lateral_offset[{k}]"), *v, "m")?;
        }
        let d0: [f64; 3] = p.optional("direction_body")?.unwrap_or([1.0, 0.0, 0.0]);
        let norm = dot(d0, d0).sqrt();
        if !(norm.is_finite() && (norm - 1.0).abs() <= 1e-3) {
            return Err(ModelError::parameter(format!(
                "parameter `direction_body` must be a unit vector (norm within 1e-3 of 1), got \
                 {d0:?} with norm {norm}"
            )));
        }
        let d0 = [d0[0] / norm, d0[1] / norm, d0[2] / norm];
        let [pitch, yaw]: [f64; 2] = p.optional("misalignment_deg")?.unwrap_or([0.0; 2]);
        for (name, v) in [("pitch", pitch), ("yaw", yaw)] {
            if !(v.is_finite() && v.abs() <= 45.0) {
                return Err(ModelError::parameter(format!(
                    "parameter `misalignment_deg` ({name}) must be within +-45 deg, got {v}"
                )));
            }
        }
        let direction = misaligned_direction(d0, pitch.to_radians(), yaw.to_radians());

        ctx.logger.info(&format!(
            "{kind}: burn {burn_end} s, vacuum impulse {} N*s, consumes {consumed} kg of \
             {propellant_mass} kg propellant",
            thrust_vac.integral()
        ));

        // --- ports, in the contract order: state, inputs, contributions, outputs, event
        let propellant = d
            .port(
                "propellant_mass",
                1,
                "kg",
                "none",
                "remaining propellant of this motor, kg (d/dt = -mass_flow)",
            )
            .state(&[propellant_mass], PROPELLANT_ATOL_REL * propellant_mass);
        let pressure = d
            .port(
                "pressure",
                1,
                "Pa",
                "none",
                "ambient static pressure for the altitude correction, Pa (read only when \
                 exit_area > 0)",
            )
            .input();
        let cm_station = d
            .port(
                "cm_station",
                1,
                "m",
                "station",
                "station of the current centre of mass (aft of the nose), m",
            )
            .input();
        let time = Clock::declare(d);
        let force_out = d
            .port(
                "force_body",
                3,
                "N",
                "body",
                "thrust force F d, body axes, N",
            )
            .contribution();
        let moment_out = d
            .port(
                "moment_body",
                3,
                "N*m",
                "body",
                "thrust moment r_T x F d about the current CM, body axes, N*m (no jet damping)",
            )
            .contribution();
        let exhaust_out = d
            .port(
                "exhaust_tensor",
                9,
                "kg*m^2/s",
                "body",
                "exhaust angular-momentum flux tensor mdot[(r_e.r_e)1 - r_e r_e^T + J_e] about \
                 the current CM, body axes, row-major, kg*m^2/s",
            )
            .contribution();
        let mass_flow_out = d
            .port(
                "mass_flow",
                1,
                "kg/s",
                "none",
                "propellant mass flow leaving the motor, >= 0, kg/s",
            )
            .output();
        let thrust_out = d
            .port(
                "thrust",
                1,
                "N",
                "none",
                "thrust magnitude F = max(0, F_vac - p A_e), N",
            )
            .output();
        let burnout_out = match burnout_mode {
            Burnout::Time => d.port(
                "burnout",
                1,
                "s",
                "none",
                "remaining burn time t_end - (time since ignition), s: fires (down) at the \
                 end of the curve",
            ),
            Burnout::Propellant => d.port(
                "burnout",
                1,
                "kg",
                "none",
                "remaining propellant, kg: fires (down) when it is exhausted",
            ),
        }
        .event(Direction::Down);

        let breakpoint_out = declare_breakpoint(d, "thrust and flow curves");
        let corners = corners([thrust_vac.x(), flow.x()]);

        let shared_axis = thrust_vac.same_abscissae(&flow);
        Ok(MotorCore {
            kind,
            thrust_vac,
            flow,
            shared_axis,
            exit_area,
            direction,
            thrust_station,
            exit_station,
            lateral,
            exit_radius,
            burn_end,
            burnout_mode,
            clock: Clock::default(),
            propellant,
            pressure,
            cm_station,
            time,
            force_out,
            moment_out,
            exhaust_out,
            mass_flow_out,
            thrust_out,
            burnout_out,
            breakpoint_out,
            corners,
        })
    }

    /// The unit thrust axis without deflection (direction_body with the misalignment), body.
    pub fn direction(&self) -> [f64; 3] {
        self.direction
    }

    /// Ignition: start the clock at the current `time` (call from `initialise`).
    pub fn initialise(&mut self, io: &IoMut<'_>) {
        self.clock.start(io.scalar(self.time));
    }

    /// Thrust, flow and geometry at the current inputs and state (allocation-free on success).
    #[inline]
    pub fn evaluate(&self, io: &Io<'_>) -> Result<Operating, ModelError> {
        let kind = self.kind;
        let tau = self.clock.elapsed(kind, io.scalar(self.time))?;
        let m_p = io.state_scalar(self.propellant);
        let (f_vac, mdot) = if m_p > 0.0 {
            if self.shared_axis {
                self.thrust_vac
                    .eval_pair(&self.flow, tau)
                    .map_err(|_| before_start(kind))?
            } else {
                (
                    self.thrust_vac.eval(tau).map_err(|_| before_start(kind))?,
                    self.flow.eval(tau).map_err(|_| before_start(kind))?,
                )
            }
        } else {
            (0.0, 0.0)
        };
        let p_amb = if self.exit_area > 0.0 {
            let p = io.scalar(self.pressure);
            if !(non_negative_finite(p)) {
                return Err(ModelError::domain(format!(
                    "{kind}: input `pressure` must be finite and >= 0 Pa, got {p}"
                )));
            }
            p
        } else {
            0.0
        };
        let thrust = (f_vac - p_amb * self.exit_area).max(0.0);
        let x_cm = io.scalar(self.cm_station);
        let [y, z] = self.lateral;
        Ok(Operating {
            tau,
            propellant: m_p,
            thrust,
            mass_flow: mdot,
            r_thrust: [x_cm - self.thrust_station, y, z],
            r_exit: [x_cm - self.exit_station, y, z],
        })
    }

    /// Write the core outputs for thrust along the unit vector `direction` (body): the
    /// contributions, `mass_flow`, `thrust`, `burnout` and the propellant derivative, and
    /// the breakpoint except at trial calls.
    #[inline]
    pub fn write(&self, io: &mut Io<'_>, op: &Operating, direction: [f64; 3]) {
        let t = op.thrust;
        let force = [t * direction[0], t * direction[1], t * direction[2]];
        io.set(self.force_out, &force);
        io.set(self.moment_out, &cross(op.r_thrust, force));
        io.set(
            self.exhaust_out,
            &exhaust_tensor(op.mass_flow, op.r_exit, self.exit_radius),
        );
        io.set_scalar(self.mass_flow_out, op.mass_flow);
        io.set_scalar(self.thrust_out, t);
        io.set_scalar(
            self.burnout_out,
            match self.burnout_mode {
                Burnout::Time => self.burn_end - op.tau,
                Burnout::Propellant => op.propellant,
            },
        );
        io.set_derivative_scalar(self.propellant, -op.mass_flow);
        if !io.trial() {
            let next = self.clock.next_point(&self.corners, io.scalar(self.time));
            io.set_scalar(self.breakpoint_out, next);
        }
    }
}
