//! Tabulated mass properties switched by stage events (kind `tabulated_mass`).
//!
//! As the NESC DAVE-ML inertia model of check-case 17 (`twostage_inertia.dml`) does, the mass,
//! CM station and inertia about the current CM of each **stage** (a configuration of the
//! vehicle: the full stack, then the upper stage alone...) are functions of the propellant
//! that stage has consumed, `c` (kg):
//!
//! * linear between full and empty (`mass_full`, `mass_empty`, `cm_station_full`,
//!   `cm_station_empty`, `inertia*_full`, `inertia*_empty`): the DAVE-ML form, with the
//!   propellant capacity `mass_full - mass_empty` (180 000 kg for case 17's stage 1);
//! * or a `table` of rows at increasing `propellant_consumed` (from 0), interpolated linearly
//!   row to row; the last `propellant_consumed` is the capacity. A single row is a stage of
//!   constant properties (its inputs are then ignored).
//!
//! The mass column must fall by what is consumed, `mass = mass(0) - c` (to 1e-6 of
//! `mass(0)`): the consumption is what leaves the vehicle.
//!
//! **Inputs.** The consumption comes from the input `propellant_mass` (kg, stage 0): the
//! propellant remaining in the motor that feeds the current stage, a motor's **state**, so it
//! adds no ordering edge: `c = capacity - propellant_mass`. The consumption rate comes from
//! `mass_flow` (kg/s, >= 0 leaving, stage 1), that motor's output. Both default-connect by
//! port name to the unique enabled motor: a flight model that enables one motor per stage
//! (stage 1's motor through the burn and the coast that follows it, stage 2's motor after
//! separation) wires itself phase by phase. (Explicit `connect` entries are global to the
//! flight model, so they suit a vehicle with one motor only.) The motor feeding the current
//! stage must be enabled while the stage is current; a burnt-out motor stays enabled through
//! the coast (remaining propellant 0, flow 0).
//!
//! Outside `[0, capacity]` the consumption is held at the end (the DAVE-ML tables'
//! `extrapolate="neither"`; a trial step may overshoot burnout by a little), and the rates are
//! zero there. A motor holding more than the capacity is refused (in `initialise` and after
//! every accepted step), naming the stage.
//!
//! **Rates** (stage 1), by the slopes of the segment the consumption is moving into (the
//! right-hand segment while `mass_flow > 0`):
//!
//! ```text
//! dc/dt = mass_flow
//! dm/dt = (m_{k+1} - m_k) / (c_{k+1} - c_k) * dc/dt        (= -mass_flow)
//! dx_cm/dt = (x_{k+1} - x_k) / (c_{k+1} - c_k) * dc/dt
//! dI/dt = (I_{k+1} - I_k) / (c_{k+1} - c_k) * dc/dt
//! ```
//!
//! The tabulated inertia is about the current CM, so `dI/dt` already includes the CM's motion
//! through the structure.
//!
//! **Stage switching.** `stages` lists the configurations in flight order, each but the last
//! naming the event after which the model switches to the next (`switch_event`). The host
//! calls `on_event("phase:<name>")` on every model enabled in a phase when that phase ends
//! (`host/src/run.rs`, `fly()`: after the phase's last step, at the located end time, before
//! the next phase's models are initialised and evaluated); so `"switch_event": "phase:coast"`
//! switches from the stack to the upper stage at separation, the end of phase `coast`. One
//! event advances at most one stage; an event that the current stage does not name is
//! ignored. The switch takes effect at the next evaluation (the first one of the next phase,
//! whose inputs come from the next stage's motor). This model must therefore be enabled in
//! the phase whose end it waits for.
//!
//! NESC case 17 (README, DAVE-ML): stage 1 (the stack) 314 000 -> 134 000 kg, CG 16.91879 ->
//! 9.421642 m, Ixx 353 250 -> 150 750, Iyy = Izz 33 501 637.473461 -> 10 886 636.572139 kg*m^2;
//! stage 2 99 000 -> 19 000 kg, 4.79798 -> 3.947368 m, Ixx 111 375 -> 21 375, Iyy = Izz
//! 941 063.762626 -> 212 384.868421 kg*m^2 (the kind's example parameters).

use rts_plugin_api::params::Params;
use rts_plugin_api::{
    CreateContext, Declarer, Input, Io, IoMut, KindInfo, Logger, Model, ModelError, Output,
    ParamDoc, StepAccepted,
};
use serde_json::Value;

use crate::components::held_rate;
use crate::entry::{check_unique, Entry};
use crate::tensor;

/// The mass column must equal `mass(0) - propellant_consumed` to this fraction of `mass(0)`.
pub const MASS_CONSISTENCY_RTOL: f64 = 1e-6;
/// A `propellant_mass` input above `capacity * (1 + OVERFILL_RTOL)` is refused.
pub const OVERFILL_RTOL: f64 = 1e-9;

const PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "stages",
        unit: "1",
        doc: "list of stage objects in flight order (required, at least one); the model \
              starts in the first; fields `stages[].*` below",
    },
    ParamDoc {
        name: "stages[].name",
        unit: "1",
        doc: "stage name: ASCII letters, digits, underscores; unique (required)",
    },
    ParamDoc {
        name: "stages[].switch_event",
        unit: "1",
        doc: "the event after which the model switches to the next stage, e.g. `phase:coast` \
              (the host sends `phase:<name>` when phase <name> ends); required on every stage \
              but the last, not allowed on the last",
    },
    ParamDoc {
        name: "stages[].mass_full",
        unit: "kg",
        doc: "linear form: stage mass with no propellant consumed, > mass_empty",
    },
    ParamDoc {
        name: "stages[].mass_empty",
        unit: "kg",
        doc: "linear form: stage mass with all its propellant consumed, > 0; the capacity is \
              mass_full - mass_empty",
    },
    ParamDoc {
        name: "stages[].cm_station_full",
        unit: "m",
        doc: "linear form: CM station when full, aft of the nose along body x (frame \
              `station`); with cm_station_empty",
    },
    ParamDoc {
        name: "stages[].cm_station_empty",
        unit: "m",
        doc: "linear form: CM station when empty (frame `station`)",
    },
    ParamDoc {
        name: "stages[].cm_station",
        unit: "m",
        doc: "linear form: a fixed CM station (frame `station`), instead of \
              cm_station_full/cm_station_empty",
    },
    ParamDoc {
        name: "stages[].inertia_diag_full",
        unit: "kg*m^2",
        doc: "linear form: [Ixx, Iyy, Izz] about the CM when full, body axes; or inertia_full \
              (9 values, row-major); one of the two is required",
    },
    ParamDoc {
        name: "stages[].inertia_full",
        unit: "kg*m^2",
        doc: "linear form: inertia tensor about the CM when full, body axes, 9 values row-major",
    },
    ParamDoc {
        name: "stages[].inertia_diag_empty",
        unit: "kg*m^2",
        doc: "linear form: [Ixx, Iyy, Izz] about the CM when empty, body axes; or \
              inertia_empty (9 values, row-major); one of the two is required",
    },
    ParamDoc {
        name: "stages[].inertia_empty",
        unit: "kg*m^2",
        doc: "linear form: inertia tensor about the CM when empty, body axes, 9 values \
              row-major",
    },
    ParamDoc {
        name: "stages[].table",
        unit: "1",
        doc: "table form, instead of the linear fields: an object of equal-length columns \
              `propellant_consumed` (kg, strictly increasing from 0; the last is the \
              capacity), `mass` (kg, = mass[0] - propellant_consumed to 1e-6), `cm_station` \
              (m, frame `station`), and `inertia_diag` (rows [Ixx, Iyy, Izz]) or `inertia` \
              (rows of 9, row-major) (kg*m^2 about the CM, body axes); linear between rows, \
              held beyond the ends",
    },
];

/// The kind `tabulated_mass`.
pub const TABULATED_MASS: KindInfo = KindInfo {
    name: "tabulated_mass",
    doc: "Mass (kg), CM station (m aft of the nose) and inertia about the current CM (kg*m^2, \
          body axes) of each stage interpolated in the propellant that stage has consumed \
          (linear between full and empty, or a table), as the NESC DAVE-ML inertia model does. \
          The consumption is capacity - propellant_mass (input: the remaining propellant of \
          the motor feeding the current stage, a state); the rates inertia_rate, \
          cm_station_rate and mass_rate (stage 1) are the table slopes times the input \
          mass_flow. The model switches to the next stage after the event named by the \
          current stage's switch_event (e.g. phase:coast).",
    params: PARAMS,
    // NESC case 17: the stack, then the second stage after the coast.
    example_params: r#"{"stages": [
        {"name": "stack", "switch_event": "phase:coast",
         "mass_full": 314000.0, "mass_empty": 134000.0,
         "cm_station_full": 16.91879, "cm_station_empty": 9.421642,
         "inertia_diag_full": [353250.0, 33501637.473461, 33501637.473461],
         "inertia_diag_empty": [150750.0, 10886636.572139, 10886636.572139]},
        {"name": "upper",
         "mass_full": 99000.0, "mass_empty": 19000.0,
         "cm_station_full": 4.79798, "cm_station_empty": 3.947368,
         "inertia_diag_full": [111375.0, 941063.762626, 941063.762626],
         "inertia_diag_empty": [21375.0, 212384.868421, 212384.868421]}
    ]}"#,
    create: TabulatedMass::create,
};

/// One stage as rows against propellant consumed.
struct Stage {
    name: String,
    switch_event: Option<String>,
    /// kg, strictly increasing from 0.
    consumed: Vec<f64>,
    /// kg.
    mass: Vec<f64>,
    /// m, station.
    cm: Vec<f64>,
    /// kg*m^2 about the CM, body axes.
    inertia: Vec<[f64; 9]>,
}

/// A stage's properties at one instant.
struct Props {
    mass: f64,
    cm: f64,
    inertia: [f64; 9],
    mass_rate: f64,
    cm_rate: f64,
    inertia_rate: [f64; 9],
}

impl Stage {
    /// The propellant capacity, kg (0 for a constant stage).
    fn capacity(&self) -> f64 {
        self.consumed[self.consumed.len() - 1]
    }

    /// The properties at consumption `c` (kg) moving at `c_dot` (kg/s; rates zero unless
    /// `rates`).
    fn at(&self, c: f64, c_dot: f64, rates: bool) -> Props {
        let n = self.consumed.len();
        if n == 1 {
            return Props {
                mass: self.mass[0],
                cm: self.cm[0],
                inertia: self.inertia[0],
                mass_rate: 0.0,
                cm_rate: 0.0,
                inertia_rate: [0.0; 9],
            };
        }
        let cap = self.capacity();
        let ch = c.clamp(0.0, cap);
        let interior = &self.consumed[1..n - 1];
        // Segment [b_k, b_(k+1)] holding ch (the right-hand one at a breakpoint).
        let k = interior.partition_point(|&b| b <= ch);
        let (b0, b1) = (self.consumed[k], self.consumed[k + 1]);
        let w = (ch - b0) / (b1 - b0);
        let lerp = |v: &[f64]| v[k] + (v[k + 1] - v[k]) * w;
        let mut p = Props {
            mass: lerp(&self.mass),
            cm: lerp(&self.cm),
            inertia: tensor::lerp(&self.inertia[k], &self.inertia[k + 1], w),
            mass_rate: 0.0,
            cm_rate: 0.0,
            inertia_rate: [0.0; 9],
        };
        if rates {
            let c_dot = held_rate(c, c_dot, cap);
            if c_dot != 0.0 {
                // The segment the consumption moves into: right-hand when increasing,
                // left-hand when decreasing.
                let j = if c_dot > 0.0 {
                    k
                } else {
                    interior.partition_point(|&b| b < c)
                };
                let s = c_dot / (self.consumed[j + 1] - self.consumed[j]);
                p.mass_rate = (self.mass[j + 1] - self.mass[j]) * s;
                p.cm_rate = (self.cm[j + 1] - self.cm[j]) * s;
                for e in 0..9 {
                    p.inertia_rate[e] = (self.inertia[j + 1][e] - self.inertia[j][e]) * s;
                }
            }
        }
        p
    }
}

const LINEAR_FIELDS: &[&str] = &[
    "name",
    "switch_event",
    "mass_full",
    "mass_empty",
    "cm_station",
    "cm_station_full",
    "cm_station_empty",
    "inertia_diag_full",
    "inertia_full",
    "inertia_diag_empty",
    "inertia_empty",
];
const TABLE_STAGE_FIELDS: &[&str] = &["name", "switch_event", "table"];
const TABLE_FIELDS: &[&str] = &[
    "propellant_consumed",
    "mass",
    "cm_station",
    "inertia_diag",
    "inertia",
];

/// A stage's columns: consumption (kg), mass (kg), CM station (m), inertia (kg*m^2).
struct Rows {
    consumed: Vec<f64>,
    mass: Vec<f64>,
    cm: Vec<f64>,
    inertia: Vec<[f64; 9]>,
}

/// The rows of a linear-form stage: consumption 0 and the capacity.
fn parse_linear(e: &Entry<'_>) -> Result<Rows, ModelError> {
    e.check_fields(
        LINEAR_FIELDS,
        "a stage in the linear form (or give a `table`)",
    )?;
    let full = e.number("mass_full", "kg", true)?;
    let empty = e.number("mass_empty", "kg", true)?;
    // Both are finite (checked above).
    if empty >= full {
        return Err(e.error(
            "mass_empty",
            format!("must be less than `mass_full` ({full} kg), got {empty} kg"),
        ));
    }
    let cm =
        match (
            e.has("cm_station"),
            e.has("cm_station_full"),
            e.has("cm_station_empty"),
        ) {
            (true, false, false) => {
                let x = e.number("cm_station", "m", false)?;
                vec![x, x]
            }
            (false, true, true) => vec![
                e.number("cm_station_full", "m", false)?,
                e.number("cm_station_empty", "m", false)?,
            ],
            (true, _, _) => return Err(e.error(
                "cm_station",
                "give either a fixed `cm_station` or `cm_station_full` and `cm_station_empty`, \
                 not both",
            )),
            (false, true, false) => {
                return Err(e.error(
                    "cm_station_empty",
                    "missing (required with cm_station_full)",
                ))
            }
            (false, false, true) => {
                return Err(e.error(
                    "cm_station_full",
                    "missing (required with cm_station_empty)",
                ))
            }
            (false, false, false) => {
                return Err(e.error(
                    "cm_station_full",
                    "missing: give `cm_station_full` and `cm_station_empty` (or a fixed \
                 `cm_station`), m aft of the nose",
                ))
            }
        };
    let mut inertia = Vec::with_capacity(2);
    for end in ["full", "empty"] {
        let (diag, full_field) = (format!("inertia_diag_{end}"), format!("inertia_{end}"));
        let t = e.inertia(&diag, &full_field, true)?.ok_or_else(|| {
            e.error(
                &full_field,
                format!(
                    "missing: give `{diag}` [Ixx, Iyy, Izz] or `{full_field}` (9 values, \
                     row-major), kg*m^2 about the CM"
                ),
            )
        })?;
        inertia.push(t);
    }
    Ok(Rows {
        consumed: vec![0.0, full - empty],
        mass: vec![full, empty],
        cm,
        inertia,
    })
}

/// The rows of a table-form stage.
fn parse_table(e: &Entry<'_>) -> Result<Rows, ModelError> {
    e.check_fields(TABLE_STAGE_FIELDS, "a stage in the table form")?;
    let t = e
        .object("table")?
        .ok_or_else(|| e.error("table", "missing"))?;
    t.check_fields(TABLE_FIELDS, "a stage table")?;
    let consumed: Vec<f64> = t.required("propellant_consumed")?;
    let n = consumed.len();
    if n == 0 {
        return Err(t.error("propellant_consumed", "needs at least one row"));
    }
    if consumed[0] != 0.0 {
        return Err(t.error(
            "propellant_consumed",
            format!("must start at 0 kg (full), got {}", consumed[0]),
        ));
    }
    for (k, pair) in consumed.windows(2).enumerate() {
        if !(pair[1] > pair[0] && pair[1].is_finite()) {
            return Err(t.error(
                "propellant_consumed",
                format!(
                    "must be strictly increasing and finite: row {} ({} kg) after row {k} ({} kg)",
                    k + 1,
                    pair[1],
                    pair[0]
                ),
            ));
        }
    }
    let column = |field: &str, unit: &str, positive: bool| -> Result<Vec<f64>, ModelError> {
        let v: Vec<f64> = t.required(field)?;
        if v.len() != n {
            return Err(t.error(
                field,
                format!("has {} rows but `propellant_consumed` has {n}", v.len()),
            ));
        }
        for (k, &x) in v.iter().enumerate() {
            if !x.is_finite() || (positive && x <= 0.0) {
                let what = if positive {
                    "positive finite"
                } else {
                    "finite"
                };
                return Err(t.error(
                    field,
                    format!("row {k} must be a {what} number of {unit}, got {x}"),
                ));
            }
        }
        Ok(v)
    };
    let mass = column("mass", "kg", true)?;
    for k in 0..n {
        let want = mass[0] - consumed[k];
        if (mass[k] - want).abs() > MASS_CONSISTENCY_RTOL * mass[0] {
            return Err(t.error(
                "mass",
                format!(
                    "row {k} is {} kg but must be mass[0] - propellant_consumed = {want} kg (to \
                     {MASS_CONSISTENCY_RTOL:e} of mass[0]): what is consumed leaves the vehicle",
                    mass[k]
                ),
            ));
        }
    }
    let cm = column("cm_station", "m", false)?;
    let rows: Vec<[f64; 9]> = match (t.has("inertia_diag"), t.has("inertia")) {
        (true, false) => {
            let d: Vec<[f64; 3]> = t.required("inertia_diag")?;
            d.into_iter().map(tensor::diag).collect()
        }
        (false, true) => t.required("inertia")?,
        (true, true) => {
            return Err(t.error(
                "inertia",
                "give exactly one of `inertia_diag` and `inertia`, not both",
            ))
        }
        (false, false) => {
            return Err(t.error(
                "inertia",
                "missing: give `inertia_diag` (rows [Ixx, Iyy, Izz]) or `inertia` (rows of 9, \
                 row-major), kg*m^2 about the CM",
            ))
        }
    };
    let field = if t.has("inertia") {
        "inertia"
    } else {
        "inertia_diag"
    };
    if rows.len() != n {
        return Err(t.error(
            field,
            format!("has {} rows but `propellant_consumed` has {n}", rows.len()),
        ));
    }
    for (k, r) in rows.iter().enumerate() {
        tensor::check(r, true).map_err(|m| t.error(field, format!("row {k}: {m}")))?;
    }
    Ok(Rows {
        consumed,
        mass,
        cm,
        inertia: rows,
    })
}

/// An instance of kind `tabulated_mass`.
pub struct TabulatedMass {
    stages: Vec<Stage>,
    /// Index of the current stage.
    current: usize,
    propellant_in: Input,
    flow_in: Input,
    mass_out: Output,
    cm_station_out: Output,
    inertia_out: Output,
    inertia_rate_out: Output,
    cm_station_rate_out: Output,
    mass_rate_out: Output,
    logger: Logger,
}

impl TabulatedMass {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p = Params::new(ctx.params, "tabulated_mass", &PARAMS[..1])?;
        d.step_accepted(StepAccepted::Observes);
        let list: Vec<Value> = p.required("stages")?;
        if list.is_empty() {
            return Err(ModelError::parameter(
                "parameter `stages` must list at least one stage",
            ));
        }
        let entries = list
            .iter()
            .enumerate()
            .map(|(k, v)| Entry::new("stages", "stage", k, v))
            .collect::<Result<Vec<_>, _>>()?;
        check_unique(&entries)?;
        let last = entries.len() - 1;
        let mut stages = Vec::with_capacity(entries.len());
        for (k, e) in entries.iter().enumerate() {
            let switch_event: Option<String> = e.optional("switch_event")?;
            match (&switch_event, k == last) {
                (Some(_), true) => {
                    return Err(e.error(
                        "switch_event",
                        "the last stage has no next stage to switch to",
                    ))
                }
                (None, false) => {
                    return Err(e.error(
                        "switch_event",
                        "missing: name the event after which the model switches to the next \
                         stage (e.g. `phase:coast`, sent when phase `coast` ends)",
                    ))
                }
                (Some(s), false) if s.is_empty() => {
                    return Err(e.error("switch_event", "must not be empty"))
                }
                _ => {}
            }
            let rows = if e.has("table") {
                parse_table(e)?
            } else {
                parse_linear(e)?
            };
            stages.push(Stage {
                name: e.name.clone(),
                switch_event,
                consumed: rows.consumed,
                mass: rows.mass,
                cm: rows.cm,
                inertia: rows.inertia,
            });
        }

        let propellant_in = d
            .port(
                "propellant_mass",
                1,
                "kg",
                "none",
                "propellant remaining in the motor feeding the current stage, kg (a motor's \
                 state; consumed = stage capacity - this)",
            )
            .input();
        let flow_in = d
            .port(
                "mass_flow",
                1,
                "kg/s",
                "none",
                "propellant flow of that motor, kg/s >= 0 leaving (= d consumed/dt)",
            )
            .stage(1)
            .input();
        let mass_out = d.output("mass", "kg", "vehicle mass of the current stage, kg");
        let cm_station_out = d
            .port(
                "cm_station",
                1,
                "m",
                "station",
                "station of the centre of mass, m aft of the nose along body x",
            )
            .output();
        let inertia_out = d
            .port(
                "inertia",
                9,
                "kg*m^2",
                "body",
                "inertia tensor about the current CM, body axes, row-major, kg*m^2",
            )
            .output();
        let inertia_rate_out = d
            .port(
                "inertia_rate",
                9,
                "kg*m^2/s",
                "body",
                "d/dt of `inertia` in body axes (table slope times mass_flow; includes the CM's \
                 motion), row-major, kg*m^2/s",
            )
            .stage(1)
            .output();
        let cm_station_rate_out = d
            .port(
                "cm_station_rate",
                1,
                "m/s",
                "station",
                "d/dt of `cm_station` (table slope times mass_flow), m/s",
            )
            .stage(1)
            .output();
        let mass_rate_out = d
            .port(
                "mass_rate",
                1,
                "kg/s",
                "none",
                "d/dt of `mass` (table slope times mass_flow = -mass_flow), kg/s",
            )
            .stage(1)
            .output();
        Ok(Box::new(TabulatedMass {
            stages,
            current: 0,
            propellant_in,
            flow_in,
            mass_out,
            cm_station_out,
            inertia_out,
            inertia_rate_out,
            cm_station_rate_out,
            mass_rate_out,
            logger: ctx.logger.clone(),
        }))
    }

    /// Refuse a motor holding more than the current stage's capacity.
    fn check_fill(&self, propellant: f64) -> Result<(), ModelError> {
        let s = &self.stages[self.current];
        let cap = s.capacity();
        if s.consumed.len() > 1 && propellant > cap * (1.0 + OVERFILL_RTOL) {
            return Err(ModelError::parameter(format!(
                "stage `{}`: the input `propellant_mass` is {propellant} kg, more than the \
                 stage's propellant capacity {cap} kg (mass_full - mass_empty, or the last \
                 `propellant_consumed`)",
                s.name
            )));
        }
        Ok(())
    }
}

impl Model for TabulatedMass {
    fn initialise(&mut self, io: &mut IoMut<'_>) -> Result<(), ModelError> {
        self.check_fill(io.scalar(self.propellant_in))
    }

    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let s = &self.stages[self.current];
        let consumed = s.capacity() - io.scalar(self.propellant_in);
        if io.stage() >= 1 {
            let p = s.at(consumed, io.scalar(self.flow_in), true);
            io.set(self.inertia_rate_out, &p.inertia_rate);
            io.set_scalar(self.cm_station_rate_out, p.cm_rate);
            io.set_scalar(self.mass_rate_out, p.mass_rate);
        } else {
            let p = s.at(consumed, 0.0, false);
            io.set_scalar(self.mass_out, p.mass);
            io.set_scalar(self.cm_station_out, p.cm);
            io.set(self.inertia_out, &p.inertia);
        }
        Ok(())
    }

    fn step_accepted(&mut self, io: &Io<'_>) -> Result<(), ModelError> {
        self.check_fill(io.scalar(self.propellant_in))
    }

    fn on_event(&mut self, event: &str, io: &mut IoMut<'_>) -> Result<(), ModelError> {
        let s = &self.stages[self.current];
        if self.current + 1 < self.stages.len() && s.switch_event.as_deref() == Some(event) {
            self.current += 1;
            self.logger.info(&format!(
                "switched from stage `{}` to stage `{}` on event `{event}` at t = {} s",
                s.name,
                self.stages[self.current].name,
                io.time()
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::{self, create_error, evaluate, inputs, rel_err};
    use rts_plugin_api::decl::PortRole;
    use rts_plugin_api::instance::StaticInstance;
    use serde_json::json;

    fn case17() -> StaticInstance {
        test_util::create(
            "tabulated_mass",
            serde_json::from_str(TABULATED_MASS.example_params).unwrap(),
        )
        .unwrap()
    }

    fn err(params: serde_json::Value) -> String {
        create_error("tabulated_mass", params).message
    }

    /// Outputs at remaining propellant `p` (kg) and flow `f` (kg/s).
    fn at(inst: &StaticInstance, p: f64, f: f64) -> test_util::Outputs<'_> {
        evaluate(
            inst,
            0.0,
            &inputs(inst, &[("propellant_mass", p), ("mass_flow", f)]),
        )
        .unwrap()
    }

    /// Relative closeness; the values are the README's and the DAVE-ML file's to their last
    /// digit, and a linear interpolation of them rounds a few ulps: 1e-14.
    fn close(got: f64, want: f64) {
        assert!(
            (got - want).abs() <= 1e-14 * want.abs(),
            "got {got}, want {want} (difference {:e})",
            got - want
        );
    }

    fn check_props(out: &test_util::Outputs<'_>, m: f64, x: f64, ixx: f64, iyy: f64) {
        close(out.scalar("mass"), m);
        close(out.scalar("cm_station"), x);
        let i = out.m3("inertia");
        close(i[0], ixx);
        close(i[4], iyy);
        close(i[8], iyy);
        for k in [1, 2, 3, 5, 6, 7] {
            assert_eq!(i[k], 0.0);
        }
    }

    #[test]
    fn ports_follow_the_contract() {
        let inst = case17();
        use PortRole::{Input as I, Output as O};
        let s = |n: &str, r, size, u: &str, f: &str, st| {
            (n.to_string(), r, size, u.to_string(), f.to_string(), st)
        };
        assert_eq!(
            test_util::signature(&inst),
            vec![
                s("propellant_mass", I, 1, "kg", "none", 0),
                s("mass_flow", I, 1, "kg/s", "none", 1),
                s("mass", O, 1, "kg", "none", 0),
                s("cm_station", O, 1, "m", "station", 0),
                s("inertia", O, 9, "kg*m^2", "body", 0),
                s("inertia_rate", O, 9, "kg*m^2/s", "body", 1),
                s("cm_station_rate", O, 1, "m/s", "station", 1),
                s("mass_rate", O, 1, "kg/s", "none", 1),
            ]
        );
    }

    /// NESC case 17 (README and twostage_inertia.dml): endpoints and the half-consumed
    /// midpoints of both stages, and the switch at the end of phase `coast`.
    #[test]
    fn nesc_case_17_endpoints_midpoints_and_staging() {
        let mut inst = case17();
        let (iyy1f, iyy1e) = (33501637.473461, 10886636.572139);
        let (iyy2f, iyy2e) = (941063.762626, 212384.868421);
        // Stage 1: 180 000 kg of propellant (the booster's propellant_mass).
        check_props(
            &at(&inst, 180000.0, 0.0),
            314000.0,
            16.91879,
            353250.0,
            iyy1f,
        );
        check_props(
            &at(&inst, 90000.0, 0.0),
            224000.0,
            (16.91879 + 9.421642) / 2.0,
            (353250.0 + 150750.0) / 2.0,
            (iyy1f + iyy1e) / 2.0,
        );
        check_props(&at(&inst, 0.0, 0.0), 134000.0, 9.421642, 150750.0, iyy1e);
        // Rates at the README's flow 4815.35 kg/s (17e6 N / (360 s * 9.8066 m/s^2)): the
        // DAVE-ML slopes times the flow.
        let f1 = 17.0e6 / (360.0 * 9.8066);
        let out = at(&inst, 100000.0, f1);
        close(out.scalar("mass_rate"), -f1);
        close(
            out.scalar("cm_station_rate"),
            (9.421642 - 16.91879) / 180000.0 * f1,
        );
        let ir = out.m3("inertia_rate");
        close(ir[0], (150750.0 - 353250.0) / 180000.0 * f1);
        close(ir[4], (iyy1e - iyy1f) / 180000.0 * f1);
        close(ir[8], (iyy1e - iyy1f) / 180000.0 * f1);

        // Burnout ends phase `boost`: not this model's switch event; still the stack.
        let dummy = inputs(&inst, &[("propellant_mass", 0.0)]);
        test_util::on_event(&mut inst, "phase:boost", &dummy).unwrap();
        let before = at(&inst, 0.0, 0.0).scalar("cm_station");
        check_props(&at(&inst, 0.0, 0.0), 134000.0, 9.421642, 150750.0, iyy1e);
        // Separation at the end of the coast: the second stage, 80 000 kg of propellant.
        test_util::on_event(&mut inst, "phase:coast", &dummy).unwrap();
        check_props(&at(&inst, 80000.0, 0.0), 99000.0, 4.79798, 111375.0, iyy2f);
        // The CM jumps forward at separation by 4.62 m (README: 4.6 m).
        let jump = before - at(&inst, 80000.0, 0.0).scalar("cm_station");
        assert!((jump - 4.623662).abs() < 1e-12, "{jump}");
        check_props(
            &at(&inst, 40000.0, 0.0),
            59000.0,
            (4.79798 + 3.947368) / 2.0,
            (111375.0 + 21375.0) / 2.0,
            (iyy2f + iyy2e) / 2.0,
        );
        check_props(&at(&inst, 0.0, 0.0), 19000.0, 3.947368, 21375.0, iyy2e);
        // The last stage stays put.
        test_util::on_event(&mut inst, "phase:coast", &dummy).unwrap();
        check_props(&at(&inst, 80000.0, 0.0), 99000.0, 4.79798, 111375.0, iyy2f);
    }

    /// A three-row table: values between rows, the slope of the segment the consumption is
    /// moving into at a breakpoint, held (zero rate) beyond the ends, and the rates against
    /// central differences of the outputs along a consistent flow (exactly linear inside a
    /// segment, so only rounding remains: ~1e-16 * |value| / (h |rate|) ~ 1e-13 with a step
    /// of 1 kg; bar 1e-9, measured 2.1e-14; a wrong sign or slope gives O(1)).
    #[test]
    fn table_rows_interpolate_and_rates_are_the_slopes() {
        let inst = test_util::create(
            "tabulated_mass",
            json!({"stages": [{"name": "only", "table": {
            "propellant_consumed": [0.0, 40.0, 100.0],
            "mass": [150.0, 110.0, 50.0],
            "cm_station": [3.0, 2.6, 2.9],
            "inertia": [
                [10.0, 0.5, 0.0, 0.5, 200.0, 0.0, 0.0, 0.0, 201.0],
                [8.0, 0.4, 0.0, 0.4, 150.0, 0.0, 0.0, 0.0, 151.0],
                [5.0, 0.1, 0.0, 0.1, 90.0, 0.0, 0.0, 0.0, 91.0]
            ]}}]}),
        )
        .unwrap();
        // Remaining 80 kg = 20 kg consumed: halfway through the first segment.
        let o = at(&inst, 80.0, 2.0);
        close(o.scalar("mass"), 130.0);
        close(o.scalar("cm_station"), 2.8);
        close(o.m3("inertia")[4], 175.0);
        close(o.scalar("mass_rate"), -2.0);
        close(o.scalar("cm_station_rate"), -0.4 / 40.0 * 2.0);
        // At the breakpoint (60 kg remaining = 40 consumed): burning moves into segment 2,
        // refilling (negative flow) into segment 1.
        let o = at(&inst, 60.0, 2.0);
        close(o.scalar("cm_station"), 2.6);
        close(o.scalar("cm_station_rate"), 0.3 / 60.0 * 2.0);
        let o = at(&inst, 60.0, -2.0);
        close(o.scalar("cm_station_rate"), -0.4 / 40.0 * -2.0);
        // Beyond the ends: held, zero rate.
        let o = at(&inst, -0.25, 2.0);
        assert_eq!(o.scalar("mass"), 50.0);
        assert_eq!(o.scalar("mass_rate"), 0.0);
        assert_eq!(o.get("inertia_rate"), &[0.0; 9]);
        let o = at(&inst, 0.0, 2.0);
        assert_eq!(o.scalar("cm_station_rate"), 0.0);
        // Central differences along p(t) = p0 - f t.
        let f = 2.0;
        let h = 0.5;
        let mut worst = 0.0_f64;
        for p in [95.0, 70.0, 30.0, 5.0] {
            let now = at(&inst, p, f);
            let plus = at(&inst, p - f * h, f);
            let minus = at(&inst, p + f * h, f);
            for (rate, value) in [
                ("inertia_rate", "inertia"),
                ("cm_station_rate", "cm_station"),
                ("mass_rate", "mass"),
            ] {
                let fd: Vec<f64> = plus
                    .get(value)
                    .iter()
                    .zip(minus.get(value))
                    .map(|(a, b)| (a - b) / (2.0 * h))
                    .collect();
                worst = worst.max(rel_err(now.get(rate), &fd));
            }
        }
        eprintln!("tabulated rates vs central differences: worst relative error {worst:e}");
        assert!(worst < 1e-9, "{worst:e}");
    }

    #[test]
    fn a_single_row_is_a_constant_stage_and_switching_reaches_it() {
        let mut inst = test_util::create(
            "tabulated_mass",
            json!({"stages": [
                {"name": "burn", "switch_event": "phase:burn", "mass_full": 20.0,
                 "mass_empty": 12.0, "cm_station": 1.0,
                 "inertia_diag_full": [1.0, 9.0, 9.0], "inertia_diag_empty": [0.5, 6.0, 6.0]},
                {"name": "payload", "table": {"propellant_consumed": [0.0], "mass": [4.0],
                 "cm_station": [0.4], "inertia_diag": [[0.1, 0.3, 0.3]]}}
            ]}),
        )
        .unwrap();
        let o = at(&inst, 4.0, 1.0);
        close(o.scalar("mass"), 16.0);
        assert_eq!(o.scalar("cm_station"), 1.0);
        assert_eq!(o.scalar("cm_station_rate"), 0.0);
        close(o.m3("inertia")[0], 0.75);
        let none = inputs(&inst, &[]);
        test_util::on_event(&mut inst, "phase:burn", &none).unwrap();
        // The payload ignores its inputs: constant, zero rates.
        let o = at(&inst, 123.0, 5.0);
        assert_eq!(o.scalar("mass"), 4.0);
        assert_eq!(o.scalar("cm_station"), 0.4);
        assert_eq!(o.scalar("mass_rate"), 0.0);
        assert_eq!(o.get("inertia_rate"), &[0.0; 9]);
    }

    #[test]
    fn a_motor_holding_more_than_the_capacity_is_refused() {
        let mut inst = case17();
        let ok = inputs(&inst, &[("propellant_mass", 180000.0)]);
        test_util::check_call(&mut inst, &ok, false).unwrap();
        test_util::check_call(&mut inst, &ok, true).unwrap();
        let bad = inputs(&inst, &[("propellant_mass", 180001.0)]);
        for accepted in [false, true] {
            let e = test_util::check_call(&mut inst, &bad, accepted).unwrap_err();
            assert!(e.message.contains("stage `stack`"), "{e}");
        }
        // After the switch the capacity is the upper stage's.
        test_util::on_event(&mut inst, "phase:coast", &ok).unwrap();
        let e = test_util::check_call(&mut inst, &ok, true).unwrap_err();
        assert!(
            e.message.contains("stage `upper`") && e.message.contains("80000"),
            "{e}"
        );
    }

    /// Each error names the stage (by name and index) and the field.
    #[test]
    fn parameter_errors_name_the_stage_and_field() {
        let linear = |extra: serde_json::Value| {
            let mut s = json!({"name": "s1", "switch_event": "phase:a", "mass_full": 10.0,
                "mass_empty": 4.0, "cm_station_full": 2.0, "cm_station_empty": 1.0,
                "inertia_diag_full": [1.0, 5.0, 5.0], "inertia_diag_empty": [0.5, 2.0, 2.0]});
            for (k, v) in extra.as_object().unwrap() {
                if v.is_null() {
                    s.as_object_mut().unwrap().remove(k);
                } else {
                    s[k] = v.clone();
                }
            }
            json!({"stages": [s, {"name": "s2", "mass_full": 3.0, "mass_empty": 1.0,
                "cm_station": 0.5, "inertia_diag_full": [1, 1, 1],
                "inertia_diag_empty": [1, 1, 1]}]})
        };
        let table = |t: serde_json::Value| {
            json!({"stages": [{"name": "s1", "switch_event": "phase:a", "table": t},
                {"name": "s2", "mass_full": 3.0, "mass_empty": 1.0, "cm_station": 0.5,
                 "inertia_diag_full": [1, 1, 1], "inertia_diag_empty": [1, 1, 1]}]})
        };
        let good_table = json!({"propellant_consumed": [0.0, 6.0], "mass": [10.0, 4.0],
            "cm_station": [2.0, 1.0], "inertia_diag": [[1.0, 5.0, 5.0], [0.5, 2.0, 2.0]]});
        let with = |k: &str, v: serde_json::Value| {
            let mut t = good_table.clone();
            if v.is_null() {
                t.as_object_mut().unwrap().remove(k);
            } else {
                t[k] = v;
            }
            table(t)
        };
        // The good table is accepted.
        test_util::create("tabulated_mass", table(good_table.clone())).unwrap();
        let cases: Vec<(serde_json::Value, &str)> = vec![
            (linear(json!({"switch_event": null})), "`switch_event`"),
            (linear(json!({"mass_full": -1.0})), "`mass_full`"),
            (linear(json!({"mass_empty": 10.0})), "`mass_empty`"),
            (linear(json!({"mass_empty": null})), "`mass_empty`"),
            (
                linear(json!({"cm_station_empty": null})),
                "`cm_station_empty`",
            ),
            (linear(json!({"cm_station": 1.0})), "`cm_station`"),
            (
                linear(json!({"inertia_diag_empty": null})),
                "`inertia_empty`",
            ),
            (
                linear(json!({"inertia_diag_full": [0.0, 5.0, 5.0]})),
                "`inertia_diag_full`",
            ),
            (
                linear(json!({"inertia_diag_full": [11.0, 5.0, 5.0]})),
                "`inertia_diag_full`",
            ),
            (linear(json!({"table": good_table.clone()})), "table form"),
            (linear(json!({"mass": 3.0})), "`mass`"),
            (
                with("propellant_consumed", json!([1.0, 6.0])),
                "`propellant_consumed`",
            ),
            (
                with("propellant_consumed", json!([0.0, 0.0])),
                "`propellant_consumed`",
            ),
            (with("mass", json!([10.0, 5.0])), "`mass`"),
            (with("mass", json!([10.0])), "`mass`"),
            (with("cm_station", null_row()), "`cm_station`"),
            (with("inertia_diag", null_row()), "`inertia`"),
            (
                with("inertia_diag", json!([[1.0, 5.0, 5.0], [0.5, 2.0, -2.0]])),
                "`inertia_diag`",
            ),
            (
                with("inertia", json!([[1, 0, 0, 0, 1, 0, 0, 0, 1]])),
                "`inertia`",
            ),
            (with("extra", json!(1)), "`extra`"),
        ];
        for (params, field) in cases {
            let m = err(params.clone());
            assert!(
                m.contains("stage `s1` (stages[0])") && m.contains(field),
                "{params}: {m}"
            );
        }
        let last = json!({"stages": [{"name": "s1", "switch_event": "phase:a", "mass_full": 3.0,
            "mass_empty": 1.0, "cm_station": 0.5, "inertia_diag_full": [1, 1, 1],
            "inertia_diag_empty": [1, 1, 1]}]});
        let m = err(last);
        assert!(
            m.contains("stage `s1` (stages[0])") && m.contains("`switch_event`"),
            "{m}"
        );
        let m = err(json!({"stages": []}));
        assert!(m.contains("`stages`"), "{m}");
        let dup = json!({"name": "s", "switch_event": "e", "mass_full": 3.0, "mass_empty": 1.0,
            "cm_station": 0.5, "inertia_diag_full": [1, 1, 1], "inertia_diag_empty": [1, 1, 1]});
        let m = err(json!({"stages": [dup, dup]}));
        assert!(
            m.contains("stage `s` (stages[1])") && m.contains("`name`"),
            "{m}"
        );
    }

    fn null_row() -> serde_json::Value {
        serde_json::Value::Null
    }
}
