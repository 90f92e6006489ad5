//! Variable mass properties built from components (kind `component_mass`).
//!
//! The vehicle is a list of components (structure, payload, tanks or grains...), each with a
//! mass `m_i`, a centre-of-mass station `x_i` (m aft of the nose along the body x axis), a
//! lateral offset `(y_i, z_i)` (m, body axes) and an inertia tensor `J_i` about its own CM
//! (kg*m^2, body axes). They are composed about the composite CM with the parallel-axis
//! theorem.
//!
//! **Propellant components** (`"propellant": true`) take their mass from an input
//! `<name>_mass` (kg), which the flight model connects to a motor's `propellant_mass` state,
//! and their flow from an input `<name>_flow` (kg/s, >= 0 when propellant leaves), connected to
//! the same motor's `mass_flow` output (explicitly, in `connect`). With the remaining fraction
//! `phi_i = m_i / mass_full_i`:
//!
//! ```text
//! x_i(phi) = x_empty + (x_full - x_empty) phi        (or a fixed cm_station)
//! J_i(phi) = J_empty + (J_full - J_empty) phi        (J_empty defaults to 0)
//! ```
//!
//! both linear in the remaining fraction. The mass input is held to `[0, mass_full]` (a trial
//! step may overshoot burnout by a little); where it is held, its rate is zero.
//!
//! **Composition** (body axes, `r_i` the component CM relative to the composite CM; a station
//! lies at body x = -station):
//!
//! ```text
//! M    = sum m_i
//! x_cm = sum m_i x_i / M,   y_cm = sum m_i y_i / M,   z_cm = sum m_i z_i / M
//! r_i  = ( -(x_i - x_cm), y_i - y_cm, z_i - z_cm )
//! I    = sum [ J_i + m_i ( (r_i . r_i) 1 - r_i r_i^T ) ]
//! ```
//!
//! **Rates** (analytic, every term differentiated, as functions of the flows f_i). For a
//! propellant component `dm_i/dt = -f_i`, `dphi_i/dt = -f_i / mass_full_i`,
//! `dx_i/dt = (x_full - x_empty) dphi_i/dt`, `dJ_i/dt = (J_full - J_empty) dphi_i/dt`; for the
//! others all three are zero. Then
//!
//! ```text
//! dM/dt    = sum dm_i/dt
//! dx_cm/dt = sum [ dm_i/dt (x_i - x_cm) + m_i dx_i/dt ] / M
//! dy_cm/dt = sum dm_i/dt (y_i - y_cm) / M,   dz_cm/dt likewise
//! dr_i/dt  = ( -(dx_i/dt - dx_cm/dt), -dy_cm/dt, -dz_cm/dt )
//! dI/dt    = sum [ dJ_i/dt + dm_i/dt ( (r_i . r_i) 1 - r_i r_i^T )
//!                  + m_i ( 2 (r_i . dr_i/dt) 1 - dr_i/dt r_i^T - r_i dr_i/dt^T ) ]
//! ```
//!
//! The fixed components enter these sums as one: their total mass at their common CM with the
//! group's inertia about it, formed once at creation (equal to the member-by-member sums to
//! rounding; an evaluation then costs one term per propellant component plus one).
//!
//! `dI/dt` is the rate of the inertia about the current CM as seen in body axes, including the
//! CM's motion through the structure. (The CM-motion part of `dr_i/dt` contributes
//! `sum m_i (...)` terms that cancel because `sum m_i r_i = 0`; it is computed anyway, as the
//! literal derivative.)
//!
//! Stage 0 writes `mass`, `cm_station` and `inertia` from the `<name>_mass` inputs (motor
//! states: no ordering edge); stage 1 writes `inertia_rate`, `cm_station_rate` and
//! `mass_rate` from the `<name>_flow` inputs (motor outputs: an edge motor -> this model's
//! stage 1).
//!
//! Each propellant component's motor must be enabled whenever this instance is (the host
//! refuses a connection to a disabled model): a vehicle that drops a stage uses one instance
//! per configuration, enabled in the phases of that configuration.
//!
//! The composite CM's lateral offset `(y_cm, z_cm)` enters the inertia but is not an output
//! (the port contract has only the station).

use rts_plugin_api::params::Params;
use rts_plugin_api::{
    CreateContext, Declarer, Input, Io, IoMut, KindInfo, Model, ModelError, Output, ParamDoc,
    StepAccepted,
};
use serde_json::Value;

use crate::entry::{check_unique, Entry};
use crate::tensor;

/// A propellant input above `mass_full * (1 + OVERFILL_RTOL)` is an error (the motor holds
/// more propellant than the component scales); the slack covers rounding of the same number
/// given twice.
pub const OVERFILL_RTOL: f64 = 1e-9;

const PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "components",
        unit: "1",
        doc: "list of component objects (required, at least one non-propellant component); \
              fields `components[].*` below",
    },
    ParamDoc {
        name: "components[].name",
        unit: "1",
        doc: "component name: ASCII letters, digits, underscores; unique (required); a \
              propellant component's input ports are `<name>_mass` and `<name>_flow`",
    },
    ParamDoc {
        name: "components[].propellant",
        unit: "1",
        doc: "true for a propellant component (mass from the input `<name>_mass`, kg, and flow \
              from `<name>_flow`, kg/s >= 0 leaving); default false",
    },
    ParamDoc {
        name: "components[].mass",
        unit: "kg",
        doc: "mass of a non-propellant component, > 0 (required for those)",
    },
    ParamDoc {
        name: "components[].cm_station",
        unit: "m",
        doc: "station of the component's CM, aft of the nose along body x (frame `station`); \
              required for non-propellant components; for propellant components a fixed \
              station, instead of cm_station_full/cm_station_empty",
    },
    ParamDoc {
        name: "components[].cm_offset",
        unit: "m",
        doc: "[y, z] lateral offset of the component's CM from the body x axis, body axes; \
              default [0, 0]",
    },
    ParamDoc {
        name: "components[].inertia_diag",
        unit: "kg*m^2",
        doc: "non-propellant component: [Ixx, Iyy, Izz] about its own CM, body axes ([0, 0, 0] \
              for a point mass); exactly one of inertia_diag and inertia is required",
    },
    ParamDoc {
        name: "components[].inertia",
        unit: "kg*m^2",
        doc: "non-propellant component: full tensor about its own CM, body axes, 9 values \
              row-major (tensor components, Ixy = -integral x y dm); symmetric positive \
              semidefinite, principal moments obeying the triangle inequality",
    },
    ParamDoc {
        name: "components[].mass_full",
        unit: "kg",
        doc: "propellant component: its mass when full, > 0 (required); the remaining \
              fraction is <name>_mass / mass_full",
    },
    ParamDoc {
        name: "components[].cm_station_full",
        unit: "m",
        doc: "propellant component: CM station when full (frame `station`); with \
              cm_station_empty, the station is linear in the remaining fraction",
    },
    ParamDoc {
        name: "components[].cm_station_empty",
        unit: "m",
        doc: "propellant component: CM station as the fraction tends to 0 (frame `station`)",
    },
    ParamDoc {
        name: "components[].inertia_diag_full",
        unit: "kg*m^2",
        doc: "propellant component: [Ixx, Iyy, Izz] about its own CM when full, body axes; \
              exactly one of inertia_diag_full and inertia_full is required",
    },
    ParamDoc {
        name: "components[].inertia_full",
        unit: "kg*m^2",
        doc: "propellant component: full tensor (9, row-major) about its own CM when full, \
              body axes",
    },
    ParamDoc {
        name: "components[].inertia_diag_empty",
        unit: "kg*m^2",
        doc: "propellant component: [Ixx, Iyy, Izz] about its own CM as the fraction tends to \
              0, body axes; default zero; the inertia is linear in the remaining fraction",
    },
    ParamDoc {
        name: "components[].inertia_empty",
        unit: "kg*m^2",
        doc: "propellant component: full tensor (9, row-major) about its own CM as the \
              fraction tends to 0, body axes; default zero",
    },
];

/// The kind `component_mass`.
pub const COMPONENT_MASS: KindInfo = KindInfo {
    name: "component_mass",
    doc: "Mass properties composed from components (mass kg, CM station m aft of the nose, \
          optional lateral offset, inertia about their own CM in body axes) with the \
          parallel-axis theorem about the composite CM. Propellant components read their mass \
          from the input <name>_mass (a motor's propellant_mass state) and their flow from \
          <name>_flow (the motor's mass_flow, >= 0 leaving), connected explicitly; their CM \
          station and own inertia are linear in the remaining fraction between full and empty. \
          Outputs mass, cm_station, inertia about the current CM (stage 0) and the analytic \
          inertia_rate (including the CM's motion), cm_station_rate and mass_rate (stage 1).",
    params: PARAMS,
    example_params: r#"{"components": [
        {"name": "structure", "mass": 200.0, "cm_station": 4.0,
         "inertia_diag": [10.0, 400.0, 400.0]},
        {"name": "motor", "propellant": true, "mass_full": 600.0,
         "cm_station_full": 5.5, "cm_station_empty": 6.5,
         "inertia_diag_full": [30.0, 500.0, 500.0]}
    ]}"#,
    create: ComponentMass::create,
};

/// Where a component's mass comes from.
enum Source {
    /// A fixed mass, kg.
    Fixed(f64),
    /// The inputs `<name>_mass` (kg) and `<name>_flow` (kg/s, >= 0 leaving), scaled by
    /// `mass_full` (kg).
    Propellant {
        mass_in: Input,
        flow_in: Input,
        mass_full: f64,
    },
}

/// One component as validated at creation.
struct Component {
    name: String,
    source: Source,
    /// CM station when full (the station of a fixed component), m.
    x_full: f64,
    /// CM station as the fraction tends to 0, m.
    x_empty: f64,
    /// `x_full - x_empty`, m (the station's travel over the fraction; 0 for a fixed component).
    dx: f64,
    /// Lateral offset, m, body axes.
    y: f64,
    z: f64,
    /// Inertia about the component's own CM when full (the inertia of a fixed component),
    /// kg*m^2, body axes, row-major.
    j_full: [f64; 9],
    /// Inertia about the component's own CM as the fraction tends to 0, kg*m^2, body axes.
    j_empty: [f64; 9],
    /// `j_full - j_empty` element by element, kg*m^2 (0 for a fixed component).
    dj: [f64; 9],
}

/// The station, mass and fraction of a component at one instant.
#[derive(Clone, Copy)]
struct Now {
    /// Mass, kg.
    m: f64,
    /// CM station, m.
    x: f64,
    /// Remaining fraction m / mass_full (1 for a fixed component).
    phi: f64,
}

/// The rates of a component's mass and station at one instant (zero for a fixed component).
#[derive(Clone, Copy)]
struct Rates {
    /// dm/dt, kg/s.
    m_dot: f64,
    /// dx/dt, m/s.
    x_dot: f64,
    /// dphi/dt, 1/s (the own inertia moves at `dj * phi_dot`).
    phi_dot: f64,
}

/// The rates of a component that does not change.
const NO_RATES: Rates = Rates {
    m_dot: 0.0,
    x_dot: 0.0,
    phi_dot: 0.0,
};

impl Component {
    /// Mass, station and fraction at propellant mass `raw` (kg, ignored for a fixed
    /// component); the mass is held to `[0, mass_full]`.
    #[inline]
    fn at(&self, raw: f64) -> Now {
        match self.source {
            Source::Fixed(m) => Now {
                m,
                x: self.x_full,
                phi: 1.0,
            },
            Source::Propellant { mass_full, .. } => {
                let m = raw.clamp(0.0, mass_full);
                let phi = m / mass_full;
                Now {
                    m,
                    x: self.x_empty + self.dx * phi,
                    phi,
                }
            }
        }
    }

    /// The rates at propellant mass `raw` (kg) and flow `flow` (kg/s, >= 0 leaving); zero for
    /// a fixed component and where the mass is held.
    #[inline]
    fn rates(&self, raw: f64, flow: f64) -> Rates {
        match self.source {
            Source::Fixed(_) => NO_RATES,
            Source::Propellant { mass_full, .. } => {
                let m_dot = held_rate(raw, -flow, mass_full);
                let phi_dot = m_dot / mass_full;
                Rates {
                    m_dot,
                    x_dot: self.dx * phi_dot,
                    phi_dot,
                }
            }
        }
    }

    /// The own inertia at fraction `phi` (kg*m^2, body axes): `j_empty + dj phi` element by
    /// element for a propellant component, `j_full` for a fixed one.
    #[inline]
    fn own_inertia(&self, phi: f64) -> [f64; 9] {
        match self.source {
            Source::Fixed(_) => self.j_full,
            Source::Propellant { .. } => {
                std::array::from_fn(|k| self.j_empty[k] + self.dj[k] * phi)
            }
        }
    }
}

/// The rate of `clamp(v, 0, hi)` when `v` moves at `v_dot`: `v_dot` strictly inside, zero
/// outside, and at an end zero if the motion leaves the interval (the one-sided derivative
/// along the motion).
pub(crate) fn held_rate(v: f64, v_dot: f64, hi: f64) -> f64 {
    let inside = if v_dot < 0.0 {
        v > 0.0 && v <= hi
    } else {
        v >= 0.0 && v < hi
    };
    if inside {
        v_dot
    } else {
        0.0
    }
}

/// Add a component of lateral offset `(y, z)` (m) at `n` with rates `d` to the first pass's
/// sums: mass, mass moments (x, y, z), and their rates; d(m x)/dt = dm/dt x + m dx/dt (y, z
/// fixed).
#[inline]
fn accumulate(sums: &mut [f64; 8], y: f64, z: f64, n: Now, d: Rates) {
    sums[0] += n.m;
    sums[1] += n.m * n.x;
    sums[2] += n.m * y;
    sums[3] += n.m * z;
    sums[4] += d.m_dot;
    sums[5] += d.m_dot * n.x + n.m * d.x_dot;
    sums[6] += d.m_dot * y;
    sums[7] += d.m_dot * z;
}

/// The off-diagonal pairs (a, b), a < b, of a 3x3 tensor as row-major indices (3a + b, 3b + a).
const PAIRS: [(usize, usize, usize, usize); 3] = [(0, 1, 1, 3), (0, 2, 2, 6), (1, 2, 5, 7)];

/// The components with every fixed one merged into one fixed component, placed first: their
/// total mass at their common CM, with the inertia of the group about that CM (the
/// parallel-axis theorem applied once, at creation). About any point the group's inertia
/// and its rate as the composite CM moves are those of its members summed (exact in real
/// arithmetic: the sums are linear in each member's mass moment), so an evaluation sums over
/// the propellant components and one fixed term instead of every component. A single fixed
/// component is kept as given.
fn merge_fixed(components: Vec<Component>) -> Vec<Component> {
    let (fixed, mut rest): (Vec<Component>, Vec<Component>) = components
        .into_iter()
        .partition(|c| matches!(c.source, Source::Fixed(_)));
    if fixed.len() < 2 {
        rest.splice(0..0, fixed);
        return rest;
    }
    let mass_of = |c: &Component| match c.source {
        Source::Fixed(m) => m,
        Source::Propellant { .. } => 0.0,
    };
    let mut sums = [0.0; 4];
    for c in &fixed {
        let m = mass_of(c);
        sums[0] += m;
        sums[1] += m * c.x_full;
        sums[2] += m * c.y;
        sums[3] += m * c.z;
    }
    let [m_sum, mx, my, mz] = sums;
    let (x, y, z) = (mx / m_sum, my / m_sum, mz / m_sum);
    let mut j = [0.0; 9];
    for c in &fixed {
        let m = mass_of(c);
        let r = [-(c.x_full - x), c.y - y, c.z - z];
        let rr = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
        for a in 0..3 {
            for b in 0..3 {
                let delta = if a == b { 1.0 } else { 0.0 };
                j[3 * a + b] += c.j_full[3 * a + b] + m * (delta * rr - r[a] * r[b]);
            }
        }
    }
    let merged = Component {
        name: "fixed components".to_string(),
        source: Source::Fixed(m_sum),
        x_full: x,
        x_empty: x,
        dx: 0.0,
        y,
        z,
        j_full: j,
        j_empty: j,
        dj: [0.0; 9],
    };
    rest.insert(0, merged);
    rest
}

/// An instance of kind `component_mass`.
pub struct ComponentMass {
    components: Vec<Component>,
    mass_out: Output,
    cm_station_out: Output,
    inertia_out: Output,
    inertia_rate_out: Output,
    cm_station_rate_out: Output,
    mass_rate_out: Output,
    /// Number of leading fixed components whose first-pass sums are `prefix`.
    prefix_len: usize,
    /// Those sums ([`ComponentMass::fixed_prefix`]).
    prefix: [f64; 8],
    /// Every own inertia (full and empty) is exactly symmetric, so that the composite and its
    /// rate are too: only the upper triangle is summed and mirrored.
    symmetric: bool,
}

const FIXED_FIELDS: &[&str] = &[
    "name",
    "propellant",
    "mass",
    "cm_station",
    "cm_offset",
    "inertia_diag",
    "inertia",
];
const PROPELLANT_FIELDS: &[&str] = &[
    "name",
    "propellant",
    "mass_full",
    "cm_station",
    "cm_station_full",
    "cm_station_empty",
    "cm_offset",
    "inertia_diag_full",
    "inertia_full",
    "inertia_diag_empty",
    "inertia_empty",
];

/// The parsed fields of one component (its inputs are declared afterwards).
struct Parsed {
    name: String,
    propellant: Option<f64>,
    fixed_mass: f64,
    x_full: f64,
    x_empty: f64,
    y: f64,
    z: f64,
    j_full: [f64; 9],
    j_empty: [f64; 9],
}

fn parse(e: &Entry<'_>) -> Result<Parsed, ModelError> {
    let propellant: bool = e.optional("propellant")?.unwrap_or(false);
    let offset: [f64; 2] = e.optional("cm_offset")?.unwrap_or([0.0, 0.0]);
    for v in offset {
        e.check_number("cm_offset", v, "m", false)?;
    }
    if !propellant {
        e.check_fields(FIXED_FIELDS, "a non-propellant component")?;
        let mass = e.number("mass", "kg", true)?;
        let x = e.number("cm_station", "m", false)?;
        let j = e
            .inertia("inertia_diag", "inertia", false)?
            .ok_or_else(|| {
                e.error(
                    "inertia",
                    "missing: give `inertia_diag` [Ixx, Iyy, Izz] or `inertia` (9 values, \
                 row-major), kg*m^2 about the component's own CM ([0, 0, 0] for a point mass)",
                )
            })?;
        return Ok(Parsed {
            name: e.name.clone(),
            propellant: None,
            fixed_mass: mass,
            x_full: x,
            x_empty: x,
            y: offset[0],
            z: offset[1],
            j_full: j,
            j_empty: j,
        });
    }
    e.check_fields(
        PROPELLANT_FIELDS,
        "a propellant component (its mass is the input `<name>_mass`)",
    )?;
    let mass_full = e.number("mass_full", "kg", true)?;
    let (x_full, x_empty) =
        match (
            e.has("cm_station"),
            e.has("cm_station_full"),
            e.has("cm_station_empty"),
        ) {
            (true, false, false) => {
                let x = e.number("cm_station", "m", false)?;
                (x, x)
            }
            (false, true, true) => (
                e.number("cm_station_full", "m", false)?,
                e.number("cm_station_empty", "m", false)?,
            ),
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
            (false, false, false) => return Err(e.error(
                "cm_station",
                "missing: give a fixed `cm_station` or `cm_station_full` and `cm_station_empty` \
                 (m aft of the nose)",
            )),
        };
    let j_full = e
        .inertia("inertia_diag_full", "inertia_full", false)?
        .ok_or_else(|| {
            e.error(
                "inertia_full",
                "missing: give `inertia_diag_full` [Ixx, Iyy, Izz] or `inertia_full` (9 values, \
                 row-major), kg*m^2 about the propellant's own CM when full",
            )
        })?;
    let j_empty = e
        .inertia("inertia_diag_empty", "inertia_empty", false)?
        .unwrap_or([0.0; 9]);
    Ok(Parsed {
        name: e.name.clone(),
        propellant: Some(mass_full),
        fixed_mass: 0.0,
        x_full,
        x_empty,
        y: offset[0],
        z: offset[1],
        j_full,
        j_empty,
    })
}

impl ComponentMass {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p = Params::new(ctx.params, "component_mass", &PARAMS[..1])?;
        d.step_accepted(StepAccepted::Observes);
        d.time_invariant();
        let list: Vec<Value> = p.required("components")?;
        if list.is_empty() {
            return Err(ModelError::parameter(
                "parameter `components` must list at least one component",
            ));
        }
        let entries = list
            .iter()
            .enumerate()
            .map(|(k, v)| Entry::new("components", "component", k, v))
            .collect::<Result<Vec<_>, _>>()?;
        check_unique(&entries)?;
        let parsed = entries.iter().map(parse).collect::<Result<Vec<_>, _>>()?;
        if parsed.iter().all(|c| c.propellant.is_some()) {
            return Err(ModelError::parameter(
                "parameter `components`: every component is propellant, so the mass would be \
                 zero once they are empty: give at least one non-propellant component",
            ));
        }

        let mass_out = d.output("mass", "kg", "vehicle mass (sum of the components), kg");
        let cm_station_out = d
            .port(
                "cm_station",
                1,
                "m",
                "station",
                "station of the composite centre of mass, m aft of the nose along body x",
            )
            .output();
        let inertia_out = d
            .port(
                "inertia",
                9,
                "kg*m^2",
                "body",
                "inertia tensor about the current composite CM, body axes, row-major, kg*m^2",
            )
            .output();
        let inertia_rate_out = d
            .port(
                "inertia_rate",
                9,
                "kg*m^2/s",
                "body",
                "d/dt of `inertia` in body axes (analytic, including the CM's motion through \
                 the structure; negative during a burn), row-major, kg*m^2/s",
            )
            .stage(1)
            .output();
        let cm_station_rate_out = d
            .port(
                "cm_station_rate",
                1,
                "m/s",
                "station",
                "d/dt of `cm_station` (analytic), m/s",
            )
            .stage(1)
            .output();
        let mass_rate_out = d
            .port(
                "mass_rate",
                1,
                "kg/s",
                "none",
                "d/dt of `mass` = -(sum of the propellant flows), kg/s",
            )
            .stage(1)
            .output();

        let mut components = Vec::with_capacity(parsed.len());
        for c in parsed {
            let source = match c.propellant {
                None => Source::Fixed(c.fixed_mass),
                Some(mass_full) => Source::Propellant {
                    mass_in: d
                        .port(
                            &format!("{}_mass", c.name),
                            1,
                            "kg",
                            "none",
                            &format!(
                                "remaining propellant of component `{}`, kg (connect to a \
                                 motor's `propellant_mass` state)",
                                c.name
                            ),
                        )
                        .input(),
                    flow_in: d
                        .port(
                            &format!("{}_flow", c.name),
                            1,
                            "kg/s",
                            "none",
                            &format!(
                                "propellant flow leaving component `{}`, kg/s >= 0 (connect to \
                                 the motor's `mass_flow` output)",
                                c.name
                            ),
                        )
                        .stage(1)
                        .input(),
                    mass_full,
                },
            };
            let dj = std::array::from_fn(|k| c.j_full[k] - c.j_empty[k]);
            components.push(Component {
                name: c.name,
                source,
                x_full: c.x_full,
                x_empty: c.x_empty,
                dx: c.x_full - c.x_empty,
                y: c.y,
                z: c.z,
                j_full: c.j_full,
                j_empty: c.j_empty,
                dj,
            });
        }
        let components = merge_fixed(components);
        let (prefix_len, prefix) = Self::fixed_prefix(&components);
        let symmetric = components.iter().all(|c| {
            PAIRS
                .iter()
                .all(|&(_, _, k, kt)| c.j_full[k] == c.j_full[kt] && c.j_empty[k] == c.j_empty[kt])
        });
        let model = ComponentMass {
            components,
            prefix_len,
            prefix,
            symmetric,
            mass_out,
            cm_station_out,
            inertia_out,
            inertia_rate_out,
            cm_station_rate_out,
            mass_rate_out,
        };
        for (fill, what) in [(1.0, "full"), (0.0, "empty")] {
            let (_, _, inertia) = model.compose(|c| match c.source {
                Source::Propellant { mass_full, .. } => fill * mass_full,
                Source::Fixed(_) => 0.0,
            });
            tensor::check(&inertia, true).map_err(|m| {
                ModelError::parameter(format!(
                    "parameter `components`: the composite inertia about the CM with every \
                     propellant component {what} is {inertia:?} kg*m^2: {m} (point masses on \
                     one line have no moment about it: give the components their own inertia)"
                ))
            })?;
        }
        Ok(Box::new(model))
    }

    /// The first pass's sums (mass, mass moments and their rates, in this order) over the
    /// components before the first propellant one: fixed components only, whose terms do not
    /// depend on the inputs, so that the sequential sums up to there are constants.
    fn fixed_prefix(components: &[Component]) -> (usize, [f64; 8]) {
        let len = components
            .iter()
            .position(|c| matches!(c.source, Source::Propellant { .. }))
            .unwrap_or(components.len());
        let mut sums = [0.0; 8];
        for c in &components[..len] {
            accumulate(&mut sums, c.y, c.z, c.at(0.0), NO_RATES);
        }
        (len, sums)
    }

    /// Mass (kg), CM station (m) and inertia about the CM (kg*m^2, body axes) with each
    /// propellant component's mass from `mass_of` (kg). The sums written out in the module
    /// documentation over the components as merged ([`merge_fixed`]): the sums over the
    /// leading fixed components are precomputed ([`ComponentMass::fixed_prefix`]), the
    /// term `m (delta rr - r_a r_b)` of an off-diagonal pair is formed once for both of its
    /// elements, and with [`ComponentMass::symmetric`] the lower triangle is the mirror of
    /// the upper one.
    fn compose(&self, mass_of: impl Fn(&Component) -> f64) -> (f64, f64, [f64; 9]) {
        if self.symmetric {
            self.compose_inertia::<true>(mass_of)
        } else {
            self.compose_inertia::<false>(mass_of)
        }
    }

    /// [`ComponentMass::compose`], summing only the upper triangle if `SYM`.
    #[inline(always)]
    fn compose_inertia<const SYM: bool>(
        &self,
        mass_of: impl Fn(&Component) -> f64,
    ) -> (f64, f64, [f64; 9]) {
        let [mut m_sum, mut mx, mut my, mut mz, ..] = self.prefix;
        for c in &self.components[self.prefix_len..] {
            let n = c.at(mass_of(c));
            m_sum += n.m;
            mx += n.m * n.x;
            my += n.m * c.y;
            mz += n.m * c.z;
        }
        let xc = mx / m_sum;
        let yc = my / m_sum;
        let zc = mz / m_sum;
        let mut inertia = [0.0; 9];
        for c in &self.components {
            let n = c.at(mass_of(c));
            let j = c.own_inertia(n.phi);
            let m = n.m;
            let r = [-(n.x - xc), c.y - yc, c.z - zc];
            let rr = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
            for (a, &ra) in r.iter().enumerate() {
                let k = 4 * a;
                inertia[k] += j[k] + m * (rr - ra * ra);
            }
            for (a, b, k, kt) in PAIRS {
                let ms = m * (0.0 * rr - r[a] * r[b]);
                inertia[k] += j[k] + ms;
                if !SYM {
                    inertia[kt] += j[kt] + ms;
                }
            }
        }
        if SYM {
            for (_, _, k, kt) in PAIRS {
                inertia[kt] = inertia[k];
            }
        }
        (m_sum, xc, inertia)
    }

    /// Mass rate (kg/s), CM station rate (m/s) and inertia rate (kg*m^2/s, body axes) with
    /// each propellant component's mass and flow from `values` (kg, kg/s >= 0 leaving). The
    /// sums written out in the module documentation over the components as merged:
    /// besides what [`ComponentMass::compose`] shares, the term of a fixed component (no
    /// dm/dt, dx/dt or dJ/dt) is `m dS/dt` alone (`0 + 0 S` is +0 for a finite `S`, and a
    /// sum started at +0 never becomes -0, so leaving it out changes no bit), and `dS/dt` of
    /// an off-diagonal pair is formed once (it is `-(P + Q)` either way round).
    fn compose_rates(&self, values: impl Fn(&Component) -> (f64, f64)) -> (f64, f64, [f64; 9]) {
        if self.symmetric {
            self.compose_rates_inner::<true>(values)
        } else {
            self.compose_rates_inner::<false>(values)
        }
    }

    /// [`ComponentMass::compose_rates`], summing only the upper triangle if `SYM`.
    #[inline(always)]
    fn compose_rates_inner<const SYM: bool>(
        &self,
        values: impl Fn(&Component) -> (f64, f64),
    ) -> (f64, f64, [f64; 9]) {
        let mut sums = self.prefix;
        for c in &self.components[self.prefix_len..] {
            let (raw, flow) = values(c);
            accumulate(&mut sums, c.y, c.z, c.at(raw), c.rates(raw, flow));
        }
        let [m_sum, mx, my, mz, m_dot_sum, mx_dot, my_dot, mz_dot] = sums;
        let xc = mx / m_sum;
        let yc = my / m_sum;
        let zc = mz / m_sum;
        // d(sum m x / M)/dt = (d(sum m x)/dt - dM/dt x_cm) / M
        //                   = sum [dm_i/dt (x_i - x_cm) + m_i dx_i/dt] / M.
        let xc_dot = (mx_dot - m_dot_sum * xc) / m_sum;
        let yc_dot = (my_dot - m_dot_sum * yc) / m_sum;
        let zc_dot = (mz_dot - m_dot_sum * zc) / m_sum;
        // dr/dt of a component whose station does not move.
        let rd_fixed = [-(0.0 - xc_dot), -yc_dot, -zc_dot];
        let mut rate = [0.0; 9];
        for c in &self.components {
            match c.source {
                Source::Fixed(m) => {
                    let r = [-(c.x_full - xc), c.y - yc, c.z - zc];
                    let rd = rd_fixed;
                    let r_rd = r[0] * rd[0] + r[1] * rd[1] + r[2] * rd[2];
                    for a in 0..3 {
                        rate[4 * a] += m * (2.0 * r_rd - rd[a] * r[a] - r[a] * rd[a]);
                    }
                    for (a, b, k, kt) in PAIRS {
                        let msd = m * (0.0 * r_rd - rd[a] * r[b] - r[a] * rd[b]);
                        rate[k] += msd;
                        if !SYM {
                            rate[kt] += msd;
                        }
                    }
                }
                Source::Propellant { .. } => {
                    let (raw, flow) = values(c);
                    let n = c.at(raw);
                    let d = c.rates(raw, flow);
                    let m = n.m;
                    let r = [-(n.x - xc), c.y - yc, c.z - zc];
                    let rr = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
                    let rd = [-(d.x_dot - xc_dot), -yc_dot, -zc_dot];
                    let r_rd = r[0] * rd[0] + r[1] * rd[1] + r[2] * rd[2];
                    for a in 0..3 {
                        let k = 4 * a;
                        let s = rr - r[a] * r[a];
                        let s_dot = 2.0 * r_rd - rd[a] * r[a] - r[a] * rd[a];
                        rate[k] += c.dj[k] * d.phi_dot + d.m_dot * s + m * s_dot;
                    }
                    for (a, b, k, kt) in PAIRS {
                        let ms = d.m_dot * (0.0 * rr - r[a] * r[b]);
                        let msd = m * (0.0 * r_rd - rd[a] * r[b] - r[a] * rd[b]);
                        rate[k] += c.dj[k] * d.phi_dot + ms + msd;
                        if !SYM {
                            rate[kt] += c.dj[kt] * d.phi_dot + ms + msd;
                        }
                    }
                }
            }
        }
        if SYM {
            for (_, _, k, kt) in PAIRS {
                rate[kt] = rate[k];
            }
        }
        (m_dot_sum, xc_dot, rate)
    }

    /// Refuse a propellant input above its component's `mass_full` (the motor holds more than
    /// the component scales): the outputs would be held at full while the motor burns.
    fn check_fill(&self, input: impl Fn(Input) -> f64) -> Result<(), ModelError> {
        for c in &self.components {
            if let Source::Propellant {
                mass_in, mass_full, ..
            } = c.source
            {
                let m = input(mass_in);
                if m > mass_full * (1.0 + OVERFILL_RTOL) {
                    return Err(ModelError::parameter(format!(
                        "component `{name}`: its input `{name}_mass` is {m} kg, more than its \
                         `mass_full` {mass_full} kg (the motor holds more propellant than the \
                         component scales)",
                        name = c.name
                    )));
                }
            }
        }
        Ok(())
    }
}

impl Model for ComponentMass {
    fn initialise(&mut self, io: &mut IoMut<'_>) -> Result<(), ModelError> {
        self.check_fill(|h| io.scalar(h))
    }

    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        if io.stage() >= 1 {
            let (mass_rate, cm_station_rate, inertia_rate) =
                self.compose_rates(|c| match c.source {
                    Source::Propellant {
                        mass_in, flow_in, ..
                    } => (io.scalar(mass_in), io.scalar(flow_in)),
                    Source::Fixed(_) => (0.0, 0.0),
                });
            io.set(self.inertia_rate_out, &inertia_rate);
            io.set_scalar(self.cm_station_rate_out, cm_station_rate);
            io.set_scalar(self.mass_rate_out, mass_rate);
        } else {
            let (mass, cm_station, inertia) = self.compose(|c| match c.source {
                Source::Propellant { mass_in, .. } => io.scalar(mass_in),
                Source::Fixed(_) => 0.0,
            });
            io.set_scalar(self.mass_out, mass);
            io.set_scalar(self.cm_station_out, cm_station);
            io.set(self.inertia_out, &inertia);
        }
        Ok(())
    }

    fn step_accepted(&mut self, io: &Io<'_>) -> Result<(), ModelError> {
        self.check_fill(|h| io.scalar(h))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::{self, create_error, evaluate, inputs, rel_err};
    use rts_plugin_api::decl::PortRole;
    use rts_plugin_api::instance::StaticInstance;
    use serde_json::json;

    fn create(params: serde_json::Value) -> StaticInstance {
        test_util::create("component_mass", params).unwrap()
    }

    fn err(params: serde_json::Value) -> String {
        create_error("component_mass", params).message
    }

    fn matrix_close(got: &[f64; 9], want: &[f64; 9], tol: f64) {
        let e = rel_err(got, want);
        assert!(
            e <= tol,
            "got {got:?}\nwant {want:?}\nrelative error {e:e} > {tol:e}"
        );
    }

    #[test]
    fn ports_follow_the_contract() {
        let inst = create(serde_json::from_str(COMPONENT_MASS.example_params).unwrap());
        use PortRole::{Input as I, Output as O};
        let s = |n: &str, r, size, u: &str, f: &str, st| {
            (n.to_string(), r, size, u.to_string(), f.to_string(), st)
        };
        assert_eq!(
            test_util::signature(&inst),
            vec![
                s("mass", O, 1, "kg", "none", 0),
                s("cm_station", O, 1, "m", "station", 0),
                s("inertia", O, 9, "kg*m^2", "body", 0),
                s("inertia_rate", O, 9, "kg*m^2/s", "body", 1),
                s("cm_station_rate", O, 1, "m/s", "station", 1),
                s("mass_rate", O, 1, "kg/s", "none", 1),
                s("motor_mass", I, 1, "kg", "none", 0),
                s("motor_flow", I, 1, "kg/s", "none", 1),
            ]
        );
    }

    /// Two point-like masses: m1 = 2 kg at station 1 m on the axis, m2 = 3 kg at station
    /// 3.5 m with y = 0.4 m. By hand: x_cm = (2 + 10.5) / 5 = 2.5 m; about the CM the pair is
    /// the reduced mass mu = m1 m2 / M = 1.2 kg at the separation d = r1 - r2 = (2.5, -0.4, 0)
    /// m (body x forward: station 1 is 1.5 m ahead of the CM), so
    /// I = mu (|d|^2 1 - d d^T): Ixx = 1.2 * 0.16 = 0.192, Iyy = 1.2 * 6.25 = 7.5,
    /// Izz = 1.2 * 6.41 = 7.692, Ixy = -1.2 * (2.5 * -0.4) = +1.2; plus the own inertias
    /// (1e-3 .. 3e-3). Tolerance 1e-14 relative: a handful of roundings of O(1) numbers.
    #[test]
    fn two_point_like_components_compose_by_the_parallel_axis_theorem() {
        let own1 = [1e-3, 2e-3, 3e-3];
        let own2 = [3e-3, 2e-3, 1e-3];
        let inst = create(json!({"components": [
            {"name": "a", "mass": 2.0, "cm_station": 1.0, "inertia_diag": own1},
            {"name": "b", "mass": 3.0, "cm_station": 3.5, "cm_offset": [0.4, 0.0],
             "inertia_diag": own2}
        ]}));
        let out = evaluate(&inst, 0.0, &[]).unwrap();
        assert_eq!(out.scalar("mass"), 5.0);
        assert!((out.scalar("cm_station") - 2.5).abs() < 1e-15);
        let want = [
            0.192 + own1[0] + own2[0],
            1.2,
            0.0,
            1.2,
            7.5 + own1[1] + own2[1],
            0.0,
            0.0,
            0.0,
            7.692 + own1[2] + own2[2],
        ];
        matrix_close(&out.m3("inertia"), &want, 1e-14);
        // No propellant: every rate is exactly zero.
        assert_eq!(out.get("inertia_rate"), &[0.0; 9]);
        assert_eq!(out.scalar("cm_station_rate"), 0.0);
        assert_eq!(out.scalar("mass_rate"), 0.0);
    }

    /// A symmetric stack: equal masses 10 kg at stations 2 and 6 m around a 20 kg middle at
    /// 4 m, and two 5 kg side masses at y = +-0.5 m at station 4 m. The CM is at station 4 on
    /// the axis; Ixx = sum Jxx + 2 * 5 * 0.25 = sum Jxx + 2.5, Iyy = sum Jyy + 2 * 10 * 4 =
    /// sum Jyy + 80, Izz = sum Jzz + 80 + 2.5, and every product of inertia is zero (to
    /// rounding: 1e-13 of the largest element).
    #[test]
    fn symmetric_stack_has_its_cm_at_the_middle_and_no_products() {
        let j = [1.0, 2.0, 2.0];
        let inst = create(json!({"components": [
            {"name": "fwd", "mass": 10.0, "cm_station": 2.0, "inertia_diag": j},
            {"name": "mid", "mass": 20.0, "cm_station": 4.0, "inertia_diag": j},
            {"name": "aft", "mass": 10.0, "cm_station": 6.0, "inertia_diag": j},
            {"name": "left", "mass": 5.0, "cm_station": 4.0, "cm_offset": [-0.5, 0.0],
             "inertia_diag": [0.0, 0.0, 0.0]},
            {"name": "right", "mass": 5.0, "cm_station": 4.0, "cm_offset": [0.5, 0.0],
             "inertia_diag": [0.0, 0.0, 0.0]}
        ]}));
        let out = evaluate(&inst, 0.0, &[]).unwrap();
        assert_eq!(out.scalar("mass"), 50.0);
        assert!((out.scalar("cm_station") - 4.0).abs() < 1e-15);
        let want = tensor::diag([3.0 + 2.5, 6.0 + 80.0, 6.0 + 82.5]);
        matrix_close(&out.m3("inertia"), &want, 1e-13);
    }

    /// A vehicle with every feature: lateral offsets, full tensors with products, a
    /// propellant grain whose CM moves and whose inertia falls to a non-zero empty value, and
    /// a tank at a fixed station with the default zero empty inertia.
    fn rich_vehicle() -> StaticInstance {
        create(json!({"components": [
            {"name": "structure", "mass": 150.0, "cm_station": 3.0, "cm_offset": [0.02, -0.01],
             "inertia": [8.0, 0.3, -0.2, 0.3, 300.0, 0.5, -0.2, 0.5, 304.0]},
            {"name": "payload", "mass": 40.0, "cm_station": 0.8, "inertia_diag": [1.5, 6.0, 6.5]},
            {"name": "grain", "propellant": true, "mass_full": 500.0,
             "cm_station_full": 5.0, "cm_station_empty": 5.2, "cm_offset": [0.0, 0.01],
             "inertia_full": [25.0, 0.1, 0.0, 0.1, 420.0, 0.0, 0.0, 0.0, 421.0],
             "inertia_diag_empty": [1.0, 2.0, 2.0]},
            {"name": "tank", "propellant": true, "mass_full": 80.0, "cm_station": 2.2,
             "cm_offset": [-0.05, 0.0], "inertia_diag_full": [2.0, 9.0, 9.0]}
        ]}))
    }

    /// Rates vs central finite differences of the outputs along a consistent flow: the
    /// masses fall at the flows (grain 40 kg/s, tank 3 kg/s), m(t) = m0 - f t, sampled up to
    /// 1 s before the grain burns out. The outputs are rational in t with a time scale
    /// T = m / f >= 1 s; with h = 2e-4 s the central difference's truncation error is
    /// ~ (h/T)^2 / 6 < 1e-8 relative and its rounding error ~ 1e-16 * |I| / (h |dI/dt|) ~ 1e-11,
    /// so 1e-7 relative (to the largest element) has margin. Measured: inertia_rate 8.6e-10,
    /// cm_station_rate 1.1e-9, mass_rate 6.8e-12. Dropping any one term (dJ/dt, dm/dt S(r),
    /// m dS/dt, m dx/dt in dx_cm/dt, or the grain's CM travel) makes the error 0.2 .. 0.9; the
    /// CM-motion part of dr/dt sums to zero (sum m_i r_i = 0) and is not detectable here.
    #[test]
    fn rates_match_central_differences_along_a_consistent_flow() {
        let inst = rich_vehicle();
        let (g0, gf, t0, tf) = (480.0, 40.0, 70.0, 3.0);
        let at = |t: f64| {
            inputs(
                &inst,
                &[
                    ("grain_mass", g0 - gf * t),
                    ("grain_flow", gf),
                    ("tank_mass", t0 - tf * t),
                    ("tank_flow", tf),
                ],
            )
        };
        let h = 2e-4;
        let mut worst = [0.0_f64; 3];
        for t in [0.0, 2.5, 7.0, 11.0] {
            let now = evaluate(&inst, t, &at(t)).unwrap();
            let plus = evaluate(&inst, t + h, &at(t + h)).unwrap();
            let minus = evaluate(&inst, t - h, &at(t - h)).unwrap();
            let fd = |name: &str| -> Vec<f64> {
                plus.get(name)
                    .iter()
                    .zip(minus.get(name))
                    .map(|(p, m)| (p - m) / (2.0 * h))
                    .collect()
            };
            let e_i = rel_err(now.get("inertia_rate"), &fd("inertia"));
            let e_x = rel_err(now.get("cm_station_rate"), &fd("cm_station"));
            let e_m = rel_err(now.get("mass_rate"), &fd("mass"));
            eprintln!("t = {t}: inertia_rate {e_i:e}, cm_station_rate {e_x:e}, mass_rate {e_m:e}");
            for (w, e) in worst.iter_mut().zip([e_i, e_x, e_m]) {
                *w = w.max(e);
            }
            assert_eq!(now.scalar("mass_rate"), -(gf + tf));
            // Negative during a burn.
            let ir = now.m3("inertia_rate");
            assert!(ir[0] < 0.0 && ir[4] < 0.0 && ir[8] < 0.0, "{ir:?}");
            // The grain (aft of the CM) empties faster than its CM moves aft: the CM moves
            // forward (-0.031 m/s at t = 0 .. -0.33 m/s at t = 11 s).
            assert!(
                now.scalar("cm_station_rate") < -0.03,
                "{}",
                now.scalar("cm_station_rate")
            );
        }
        eprintln!("worst relative errors: {worst:?}");
        assert!(worst.iter().all(|&e| e < 1e-7), "{worst:?}");
    }

    /// models.md's closed-form premise: constant flow, prescribed laws I_x = I0 - mdot k^2 t
    /// and I_t = I0t - mdot k_t^2 t with the CM fixed. A structure and a single propellant
    /// component both at station 2 m (so the CM never moves), the propellant's own inertia
    /// m_full diag(k^2, k_t^2, k_t^2) when full and zero when empty, reproduce them: the
    /// inertia follows the laws to rounding (1e-14 relative), the rate is exactly
    /// -mdot diag(k^2, k_t^2, k_t^2) (1e-14) and the CM rate is zero.
    #[test]
    fn single_propellant_component_at_the_cm_gives_the_closed_form_law() {
        let (mf, k2, kt2, mdot) = (100.0, 0.04, 0.9, 4.0);
        let (ix_s, it_s) = (3.0, 50.0);
        let inst = create(json!({"components": [
            {"name": "case", "mass": 30.0, "cm_station": 2.0, "inertia_diag": [ix_s, it_s, it_s]},
            {"name": "grain", "propellant": true, "mass_full": mf, "cm_station": 2.0,
             "inertia_diag_full": [mf * k2, mf * kt2, mf * kt2]}
        ]}));
        let (i0, i0t) = (ix_s + mf * k2, it_s + mf * kt2);
        for t in [0.0, 5.0, 12.5, 24.9] {
            let io = inputs(
                &inst,
                &[("grain_mass", mf - mdot * t), ("grain_flow", mdot)],
            );
            let out = evaluate(&inst, t, &io).unwrap();
            assert_eq!(out.scalar("cm_station"), 2.0);
            assert_eq!(out.scalar("cm_station_rate"), 0.0);
            let law = tensor::diag([
                i0 - mdot * k2 * t,
                i0t - mdot * kt2 * t,
                i0t - mdot * kt2 * t,
            ]);
            matrix_close(&out.m3("inertia"), &law, 1e-14);
            let rate = tensor::diag([-mdot * k2, -mdot * kt2, -mdot * kt2]);
            matrix_close(&out.m3("inertia_rate"), &rate, 1e-14);
        }
    }

    /// Past burnout (a trial step overshooting) the mass is held at empty and its rate is 0;
    /// at full with the flow not yet started nothing moves.
    #[test]
    fn propellant_is_held_at_its_ends() {
        let inst = rich_vehicle();
        let empty = evaluate(
            &inst,
            0.0,
            &inputs(&inst, &[("grain_mass", 0.0), ("tank_mass", 0.0)]),
        )
        .unwrap();
        let over = evaluate(
            &inst,
            0.0,
            &inputs(
                &inst,
                &[
                    ("grain_mass", -0.5),
                    ("grain_flow", 40.0),
                    ("tank_mass", -1e-9),
                    ("tank_flow", 3.0),
                ],
            ),
        )
        .unwrap();
        assert_eq!(over.get("inertia"), empty.get("inertia"));
        assert_eq!(over.scalar("mass"), 190.0);
        assert_eq!(over.get("inertia_rate"), &[0.0; 9]);
        assert_eq!(over.scalar("mass_rate"), 0.0);
        assert_eq!(held_rate(0.0, -1.0, 5.0), 0.0);
        assert_eq!(held_rate(0.0, 1.0, 5.0), 1.0);
        assert_eq!(held_rate(5.0, -1.0, 5.0), -1.0);
        assert_eq!(held_rate(5.0, 1.0, 5.0), 0.0);
        assert_eq!(held_rate(6.0, -1.0, 5.0), 0.0);
    }

    #[test]
    fn a_motor_holding_more_than_mass_full_is_refused() {
        let mut inst = rich_vehicle();
        let ok = inputs(&inst, &[("grain_mass", 500.0), ("tank_mass", 80.0)]);
        test_util::check_call(&mut inst, &ok, false).unwrap();
        let bad = inputs(&inst, &[("grain_mass", 500.0), ("tank_mass", 81.0)]);
        for accepted in [false, true] {
            let e = test_util::check_call(&mut inst, &bad, accepted).unwrap_err();
            assert!(
                e.message.contains("`tank`") && e.message.contains("`mass_full`"),
                "{e}"
            );
        }
    }

    /// A component as [`reference_composition`] reads it: `prop` names a propellant
    /// component (mass `m` is then its mass_full, kg), stations m, offsets m, tensors kg*m^2.
    struct RefComp {
        prop: Option<&'static str>,
        m: f64,
        x_full: f64,
        x_empty: f64,
        y: f64,
        z: f64,
        j_full: [f64; 9],
        j_empty: [f64; 9],
    }

    impl RefComp {
        fn params(&self, k: usize) -> serde_json::Value {
            match self.prop {
                None => json!({"name": format!("c{k}"), "mass": self.m,
                               "cm_station": self.x_full, "cm_offset": [self.y, self.z],
                               "inertia": self.j_full}),
                Some(name) => json!({"name": name, "propellant": true, "mass_full": self.m,
                                     "cm_station_full": self.x_full,
                                     "cm_station_empty": self.x_empty,
                                     "cm_offset": [self.y, self.z],
                                     "inertia_full": self.j_full,
                                     "inertia_empty": self.j_empty}),
            }
        }
    }

    /// The composition as first written: every component's full 3x3 terms with the
    /// Kronecker delta, every rate term (zeros included), the tensors interpolated from
    /// j_full and j_empty, the differences formed at every call. `values` gives a propellant
    /// component's (mass, flow). Returns (mass, cm_station, inertia, mass_rate,
    /// cm_station_rate, inertia_rate).
    fn reference_composition(
        comps: &[RefComp],
        values: impl Fn(&str) -> (f64, f64),
    ) -> (f64, f64, [f64; 9], f64, f64, [f64; 9]) {
        struct N {
            m: f64,
            x: f64,
            j: [f64; 9],
            m_dot: f64,
            x_dot: f64,
            j_dot: [f64; 9],
        }
        let at = |c: &RefComp| match c.prop {
            None => N {
                m: c.m,
                x: c.x_full,
                j: c.j_full,
                m_dot: 0.0,
                x_dot: 0.0,
                j_dot: [0.0; 9],
            },
            Some(name) => {
                let (raw, flow) = values(name);
                let m = raw.clamp(0.0, c.m);
                let phi = m / c.m;
                let m_dot = held_rate(raw, -flow, c.m);
                let phi_dot = m_dot / c.m;
                let mut n = N {
                    m,
                    x: c.x_empty + (c.x_full - c.x_empty) * phi,
                    j: tensor::lerp(&c.j_empty, &c.j_full, phi),
                    m_dot,
                    x_dot: (c.x_full - c.x_empty) * phi_dot,
                    j_dot: [0.0; 9],
                };
                for k in 0..9 {
                    n.j_dot[k] = (c.j_full[k] - c.j_empty[k]) * phi_dot;
                }
                n
            }
        };
        let mut s = [0.0; 8];
        for c in comps {
            let n = at(c);
            s[0] += n.m;
            s[1] += n.m * n.x;
            s[2] += n.m * c.y;
            s[3] += n.m * c.z;
            s[4] += n.m_dot;
            s[5] += n.m_dot * n.x + n.m * n.x_dot;
            s[6] += n.m_dot * c.y;
            s[7] += n.m_dot * c.z;
        }
        let (xc, yc, zc) = (s[1] / s[0], s[2] / s[0], s[3] / s[0]);
        let xc_dot = (s[5] - s[4] * xc) / s[0];
        let yc_dot = (s[6] - s[4] * yc) / s[0];
        let zc_dot = (s[7] - s[4] * zc) / s[0];
        let mut inertia = [0.0; 9];
        let mut rate = [0.0; 9];
        for c in comps {
            let n = at(c);
            let r = [-(n.x - xc), c.y - yc, c.z - zc];
            let rr = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
            let rd = [-(n.x_dot - xc_dot), -yc_dot, -zc_dot];
            let r_rd = r[0] * rd[0] + r[1] * rd[1] + r[2] * rd[2];
            for a in 0..3 {
                for b in 0..3 {
                    let k = 3 * a + b;
                    let delta = if a == b { 1.0 } else { 0.0 };
                    let sk = delta * rr - r[a] * r[b];
                    let s_dot = delta * 2.0 * r_rd - rd[a] * r[b] - r[a] * rd[b];
                    inertia[k] += n.j[k] + n.m * sk;
                    rate[k] += n.j_dot[k] + n.m_dot * sk + n.m * s_dot;
                }
            }
        }
        (s[0], xc, inertia, s[4], xc_dot, rate)
    }

    /// The model's outputs equal the composition as first written, term by term over every
    /// component, to rounding (the merged fixed components reorder the sums and form the
    /// group's parallel-axis terms about its own CM: measured 2.2e-16 for the inertia and
    /// 1.2e-15 for its rate, relative to the largest element; bound 1e-14, about 50 ulps; the
    /// masses and stations came out bit for bit here), for
    /// a vehicle with exactly symmetric tensors (mirrored path) and one whose tensor is
    /// symmetric only to 3e-16 relative (full path), with fixed components before, between
    /// and after two propellant components, offsets, products of inertia, and propellant
    /// masses from beyond empty to full at flows of either sign and zero.
    #[test]
    fn outputs_equal_the_composition_as_first_written_to_rounding() {
        let sym = [8.0, 0.3, -0.2, 0.3, 300.0, 0.5, -0.2, 0.5, 304.0];
        let mut asym = sym;
        asym[3] = 0.3 + 1e-13;
        for (structure, want_symmetric) in [(sym, true), (asym, false)] {
            let comps = [
                RefComp {
                    prop: None,
                    m: 150.0,
                    x_full: 3.0,
                    x_empty: 3.0,
                    y: 0.02,
                    z: -0.01,
                    j_full: structure,
                    j_empty: structure,
                },
                RefComp {
                    prop: None,
                    m: 1.5,
                    x_full: 5.35,
                    x_empty: 5.35,
                    y: 0.0,
                    z: 0.2785,
                    j_full: tensor::diag([7.66e-4, 7.66e-4, 7.66e-4]),
                    j_empty: tensor::diag([7.66e-4, 7.66e-4, 7.66e-4]),
                },
                RefComp {
                    prop: Some("grain"),
                    m: 500.0,
                    x_full: 5.0,
                    x_empty: 5.2,
                    y: 0.0,
                    z: 0.01,
                    j_full: [25.0, 0.1, 0.0, 0.1, 420.0, 0.0, 0.0, 0.0, 421.0],
                    j_empty: tensor::diag([1.0, 2.0, 2.0]),
                },
                RefComp {
                    prop: None,
                    m: 40.0,
                    x_full: 0.8,
                    x_empty: 0.8,
                    y: 0.0,
                    z: 0.0,
                    j_full: tensor::diag([1.5, 6.0, 6.5]),
                    j_empty: tensor::diag([1.5, 6.0, 6.5]),
                },
                RefComp {
                    prop: Some("tank"),
                    m: 80.0,
                    x_full: 2.2,
                    x_empty: 2.2,
                    y: -0.05,
                    z: 0.0,
                    j_full: tensor::diag([2.0, 9.0, 9.0]),
                    j_empty: [0.0; 9],
                },
            ];
            let params: Vec<_> = comps.iter().enumerate().map(|(k, c)| c.params(k)).collect();
            let inst = create(json!({ "components": params }));
            let mut cases = 0;
            let mut worst = [0.0_f64; 6];
            for g in [-0.5, 0.0, 1e-3, 137.25, 333.3, 499.999, 500.0] {
                for t in [0.0, 12.5, 80.0] {
                    for (gf, tf) in [(40.0, 3.0), (0.0, 0.0), (-2.0, 1.0)] {
                        let io = inputs(
                            &inst,
                            &[
                                ("grain_mass", g),
                                ("grain_flow", gf),
                                ("tank_mass", t),
                                ("tank_flow", tf),
                            ],
                        );
                        let out = evaluate(&inst, 0.0, &io).unwrap();
                        let want = reference_composition(&comps, |name| match name {
                            "grain" => (g, gf),
                            _ => (t, tf),
                        });
                        let ctx = format!("grain {g} kg at {gf} kg/s, tank {t} kg at {tf} kg/s");
                        // Relative to the largest element of the same output (0 when it is all
                        // zero, as at zero flow, where both are exactly zero).
                        let scaled = |got: &[f64], want: &[f64]| {
                            let scale = want.iter().fold(0.0_f64, |m, w| m.max(w.abs()));
                            let e = got
                                .iter()
                                .zip(want)
                                .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
                            if scale > 0.0 {
                                e / scale
                            } else {
                                e
                            }
                        };
                        let errors = [
                            scaled(&[out.scalar("mass")], &[want.0]),
                            scaled(&[out.scalar("cm_station")], &[want.1]),
                            scaled(out.get("inertia"), &want.2),
                            scaled(&[out.scalar("mass_rate")], &[want.3]),
                            scaled(&[out.scalar("cm_station_rate")], &[want.4]),
                            scaled(out.get("inertia_rate"), &want.5),
                        ];
                        for (k, e) in errors.into_iter().enumerate() {
                            worst[k] = worst[k].max(e);
                        }
                        // The asymmetric structure makes the composite asymmetric too.
                        let i = out.get("inertia");
                        assert_eq!(i[1] == i[3], want_symmetric, "{ctx}");
                        cases += 1;
                    }
                }
            }
            assert_eq!(cases, 63);
            println!("symmetric {want_symmetric}: worst relative differences {worst:?}");
            assert!(worst.iter().all(|&e| e <= 1e-14), "{worst:?}");
        }
    }

    /// Each error names the component (by name and index) and the field.
    #[test]
    fn parameter_errors_name_the_component_and_field() {
        let s = |extra: serde_json::Value| {
            let mut c = json!({"name": "body", "mass": 10.0, "cm_station": 1.0,
                               "inertia_diag": [1.0, 2.0, 2.0]});
            for (k, v) in extra.as_object().unwrap() {
                if v.is_null() {
                    c.as_object_mut().unwrap().remove(k);
                } else {
                    c[k] = v.clone();
                }
            }
            json!({"components": [
                {"name": "base", "mass": 1.0, "cm_station": 0.0, "inertia_diag": [1.0, 1.0, 1.0]},
                c
            ]})
        };
        let p = |extra: serde_json::Value| {
            let mut c = json!({"name": "body", "propellant": true, "mass_full": 10.0,
                               "cm_station": 1.0, "inertia_diag_full": [1.0, 2.0, 2.0]});
            for (k, v) in extra.as_object().unwrap() {
                if v.is_null() {
                    c.as_object_mut().unwrap().remove(k);
                } else {
                    c[k] = v.clone();
                }
            }
            json!({"components": [
                {"name": "base", "mass": 1.0, "cm_station": 0.0, "inertia_diag": [1.0, 1.0, 1.0]},
                c
            ]})
        };
        let cases: Vec<(serde_json::Value, &str)> = vec![
            (s(json!({"mass": 0.0})), "`mass`"),
            (s(json!({"mass": -3.0})), "`mass`"),
            (s(json!({"mass": null})), "`mass`"),
            (s(json!({"mass": "heavy"})), "`mass`"),
            (s(json!({"cm_station": null})), "`cm_station`"),
            (s(json!({"cm_offset": [0.1]})), "`cm_offset`"),
            (s(json!({"inertia_diag": null})), "`inertia`"),
            (
                s(json!({"inertia_diag": [1.0, -2.0, 2.0]})),
                "`inertia_diag`",
            ),
            (
                s(json!({"inertia_diag": [5.0, 1.0, 1.0]})),
                "`inertia_diag`",
            ),
            (
                s(json!({"inertia": [1, 0, 0, 0, 1, 0, 0, 0, 1]})),
                "`inertia`",
            ),
            (
                s(json!({"inertia_diag": null, "inertia": [1, 0.5, 0, 0, 1, 0, 0, 0, 1]})),
                "`inertia`",
            ),
            (s(json!({"mass_full": 3.0})), "`mass_full`"),
            (p(json!({"mass_full": 0.0})), "`mass_full`"),
            (p(json!({"mass": 3.0})), "`mass`"),
            (p(json!({"cm_station": null})), "`cm_station`"),
            (p(json!({"cm_station_full": 1.0})), "`cm_station`"),
            (
                p(json!({"cm_station": null, "cm_station_full": 1.0})),
                "`cm_station_empty`",
            ),
            (p(json!({"inertia_diag_full": null})), "`inertia_full`"),
            (
                p(json!({"inertia_diag_empty": [-1.0, 0.0, 0.0]})),
                "`inertia_diag_empty`",
            ),
            (
                p(json!({"inertia_full": [1, 0, 0, 0, 1, 0, 0, 0, 1]})),
                "`inertia_full`",
            ),
        ];
        for (params, field) in cases {
            let m = err(params.clone());
            assert!(
                m.contains("component `body` (components[1])") && m.contains(field),
                "{params}: {m}"
            );
        }
    }

    #[test]
    fn list_level_errors() {
        let one = json!({"name": "a", "mass": 1.0, "cm_station": 0.0, "inertia_diag": [1, 1, 1]});
        let m = err(json!({"components": [one, one]}));
        assert!(
            m.contains("component `a` (components[1])") && m.contains("`name`"),
            "{m}"
        );
        let m = err(json!({"components": [one, {"name": "b c", "mass": 1.0}]}));
        assert!(m.contains("components[1]") && m.contains("`name`"), "{m}");
        let m = err(json!({"components": [one, {"mass": 1.0}]}));
        assert!(m.contains("components[1]") && m.contains("`name`"), "{m}");
        let m = err(json!({"components": []}));
        assert!(m.contains("`components`"), "{m}");
        let m = err(json!({}));
        assert!(m.contains("`components`"), "{m}");
        let m = err(json!({"components": [one], "mass": 3}));
        assert!(m.contains("unknown parameter `mass`"), "{m}");
        let m = err(
            json!({"components": [{"name": "p", "propellant": true, "mass_full": 1.0,
            "cm_station": 0.0, "inertia_diag_full": [1, 1, 1]}]}),
        );
        assert!(m.contains("non-propellant"), "{m}");
        // Two point masses on the axis have no roll inertia: the composite is refused.
        let m = err(json!({"components": [
            {"name": "a", "mass": 1.0, "cm_station": 0.0, "inertia_diag": [0, 0, 0]},
            {"name": "b", "mass": 1.0, "cm_station": 1.0, "inertia_diag": [0, 0, 0]}
        ]}));
        assert!(
            m.contains("composite") && m.contains("positive definite"),
            "{m}"
        );
    }
}
