//! Load-time wiring of one body: every name resolved to a slot of one flat store, the call
//! order of every phase derived from who writes what, and every problem reported at once.
//!
//! Ordering is at port granularity: a model may declare several call stages, and an edge runs
//! from the stage that writes a variable to the stage that first reads it. State variables add
//! no edge (the host writes them before any model runs), which breaks the physical loop
//! dynamics -> aerodynamics -> force -> dynamics.

use std::cmp::Reverse;
use std::collections::{BTreeMap, BTreeSet, BinaryHeap};

use indexmap::IndexMap;
use rts_plugin_api::decl::{Declaration, PortRole};
use rts_plugin_api::ffi::HotCall;
use rts_plugin_api::instance::Instance;

use crate::config::{BodySpec, Condition, EarthConstants, PhaseModels, PhaseSpec};
use crate::error::{did_you_mean, WiringProblem};

/// Who writes a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Producer {
    /// The host (`sim.*`).
    Host,
    /// Output, contribution or event indicator of an instance.
    Output(usize),
    /// State of an instance.
    State(usize),
    /// An accumulator (`sum.*`), by index.
    Sum(usize),
    /// A variable of the body this one separates from, copied at the separation event
    /// (`<body>.<instance>.<port>`), by index into [`Body::inherited`].
    Inherited(usize),
}

/// A variable of another body that a separated body reads at its separation event.
#[derive(Debug, Clone)]
pub struct Inherited {
    /// `<body>.<instance>.<port>`.
    pub name: String,
    /// Number of values.
    pub size: usize,
    /// Unit.
    pub unit: String,
    /// Frame.
    pub frame: String,
    /// One-line description.
    pub doc: String,
    /// First index in the other body's store.
    pub source_slot: usize,
}

/// A copy from the other body's store at the separation event into this body's store.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Copy {
    /// First index in the other body's store.
    pub from: usize,
    /// First index in this body's store.
    pub to: usize,
    /// Number of values.
    pub size: usize,
}

/// A named range of the store.
#[derive(Debug, Clone)]
pub struct Variable {
    /// Global name within the body: `instance.port`, `sim.time`, `sum.force_body`.
    pub name: String,
    /// Port name alone (what default connections match).
    pub port: String,
    /// Number of values.
    pub size: usize,
    /// Unit.
    pub unit: String,
    /// Frame.
    pub frame: String,
    /// One-line description.
    pub doc: String,
    /// First store index.
    pub slot: usize,
    /// Writer.
    pub producer: Producer,
    /// Role of the port (host variables report `Output`).
    pub role: PortRole,
    /// Stage that writes it (outputs).
    pub stage: u32,
}

/// An input of an instance.
#[derive(Debug, Clone)]
pub struct InputPort {
    /// Port name.
    pub port: String,
    /// Offset in the instance's input buffer.
    pub offset: usize,
    /// Number of values.
    pub size: usize,
    /// Stage from which it is read.
    pub stage: u32,
    /// Reads `sum.<port>` by default.
    pub sum: bool,
    /// Read only in `initialise`: no ordering edge, source may be disabled in the phase.
    pub initial: bool,
    /// Unit, frame (for checks).
    pub unit: String,
    /// Frame.
    pub frame: String,
}

/// Where an instance's data lives.
#[derive(Debug, Clone)]
pub struct InstanceLayout {
    /// Instance name.
    pub name: String,
    /// Model kind.
    pub kind: String,
    /// Its declaration.
    pub decl: Declaration,
    /// First store index of its states (outputs follow them).
    pub state_slot: usize,
    /// Number of state values.
    pub n_states: usize,
    /// First store index of its outputs.
    pub output_slot: usize,
    /// Number of output values.
    pub n_outputs: usize,
    /// Store indices of its breakpoint outputs (next breakpoint times, s; `+inf` when none).
    pub breakpoint_slots: Vec<usize>,
    /// Store index ranges of its outputs that must be finite: all but the breakpoints.
    pub finite_outputs: Vec<std::ops::Range<usize>>,
    /// Offset of its states in the integrator's state vector.
    pub y_offset: usize,
    /// Its inputs.
    pub inputs: Vec<InputPort>,
    /// Length of its input buffer.
    pub n_inputs: usize,
    /// Number of call stages.
    pub stages: u32,
}

/// A summed quantity.
#[derive(Debug, Clone)]
pub struct Accumulator {
    /// `sum.<name>`.
    pub name: String,
    /// First store index.
    pub slot: usize,
    /// Number of values.
    pub size: usize,
    /// Contributions: (instance, first store index).
    pub contributors: Vec<(usize, usize)>,
}

/// One step of an evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Node {
    /// Sum an accumulator.
    Sum(usize),
    /// Call stage `1` of instance `0`.
    Call(usize, u32),
}

/// A connection made without an entry in `connect`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DefaultConnection {
    /// Phase name.
    pub phase: String,
    /// `instance.port` of the reader.
    pub input: String,
    /// Source variable.
    pub source: String,
}

/// What ends a phase, resolved.
#[derive(Debug, Clone)]
pub enum EndCondition {
    /// A known time, s.
    Time(f64),
    /// A store value crossing a threshold.
    Crossing {
        /// Variable name (for messages).
        name: String,
        /// Store index.
        slot: usize,
        /// Threshold.
        value: f64,
        /// Direction.
        direction: crate::config::CrossingDirection,
    },
    /// The first of several conditions to fire.
    Any(Vec<EndCondition>),
    /// Every one of several conditions fired (each stays fired).
    All(Vec<EndCondition>),
    /// The time of an earlier phase's event, or of the body's start, plus a delay.
    After {
        /// Event name `phase:<name>` or `start` (for messages).
        name: String,
        /// Index of that phase in this body; none for the body's start.
        phase: Option<usize>,
        /// Delay, s.
        delay: f64,
    },
}

impl EndCondition {
    /// The condition as the event records show it (`time 30`, `out.altitude_m crosses 1000 down`).
    pub fn describe(&self) -> String {
        let list = |members: &[EndCondition]| {
            members
                .iter()
                .map(EndCondition::describe)
                .collect::<Vec<_>>()
                .join(", ")
        };
        match self {
            EndCondition::Time(t) => format!("time {t}"),
            EndCondition::Crossing {
                name,
                value,
                direction,
                ..
            } => format!(
                "{name} crosses {value} {}",
                format!("{direction:?}").to_lowercase()
            ),
            EndCondition::Any(members) => format!("any({})", list(members)),
            EndCondition::All(members) => format!("all({})", list(members)),
            EndCondition::After { name, delay, .. } => format!("after {name} + {delay} s"),
        }
    }
}

/// The resolved plan of one phase.
#[derive(Debug, Clone)]
pub struct PhasePlan {
    /// Phase name.
    pub name: String,
    /// Which instances run.
    pub enabled: Vec<bool>,
    /// Per instance: the store index of every element of its input buffer.
    pub gather: Vec<Vec<u32>>,
    /// Call order.
    pub order: Vec<Node>,
    /// Whether each node of `order` is needed for the state derivatives: the stages of the
    /// models with states and everything they read, directly or not. The integrator's trial
    /// stages evaluate only those; the others (outputs for the time history, conditions and
    /// telemetry) run at the points the host keeps.
    pub for_derivatives: Vec<bool>,
    /// Per instance: whether any of its stages is needed for the derivatives.
    pub derivative_models: Vec<bool>,
    /// Per node of `order`: the positions in `order` of the nodes it reads from.
    pub sources: Vec<Vec<u32>>,
    /// Whether the models whose outputs cannot change within the phase (time-invariant,
    /// without states, reading only constants) run only at its start and after events.
    pub fold_constants: bool,
    /// Whether the integrator's trial stages tell models with unread diagnostic outputs so
    /// (false with `stage_models` = `all`: every call complete).
    pub trial_calls: bool,
    /// Per accumulator: the store indices of its enabled contributions.
    pub sums: Vec<Vec<usize>>,
    /// What ends it.
    pub until: EndCondition,
    /// `until` as its event record shows it ([`EndCondition::describe`]).
    pub until_text: String,
    /// The name of the event that ends it: `phase:<name>`.
    pub event_name: String,
    /// Largest step override, s.
    pub h_max: Option<f64>,
}

/// The wired body.
pub struct Body {
    /// Body name.
    pub name: String,
    /// The instances, in JSON order (never replaced once wired: [`Body::hot`] points into
    /// them; read them through [`Body::instances`]).
    pub(crate) instances: Vec<Box<dyn Instance>>,
    /// Each instance's bare `derivatives` call ([`Instance::hot_call`]), taken when wired;
    /// valid while the boxed instances live, which they do as long as this body.
    pub(crate) hot: Vec<HotCall>,
    /// Their layouts.
    pub layouts: Vec<InstanceLayout>,
    /// Every variable.
    pub variables: Vec<Variable>,
    /// Name -> index in `variables`.
    pub by_name: BTreeMap<String, usize>,
    /// Accumulators.
    pub accumulators: Vec<Accumulator>,
    /// Store length.
    pub store_len: usize,
    /// Integrator state length.
    pub n_states: usize,
    /// Initial store (host constants set, states at their declared initial values).
    pub initial_store: Vec<f64>,
    /// Default absolute tolerance of every state element.
    pub atol: Vec<f64>,
    /// Phases.
    pub phases: Vec<PhasePlan>,
    /// Connections made by default.
    pub default_connections: Vec<DefaultConnection>,
    /// Where a separated body starts (none: at the flight's start time).
    pub separates_from: Option<crate::config::SeparatesFrom>,
    /// What it copies from the other body's store at that event.
    pub inherited: Vec<Copy>,
    /// The evaluation schedule, built at preparation once the plan is final
    /// ([`crate::engine::Schedule::of`]); none until then.
    pub schedule: Option<crate::engine::Schedule>,
}

impl Body {
    /// The instances, in JSON order.
    pub fn instances(&self) -> &[Box<dyn Instance>] {
        &self.instances
    }
}

/// Store index of `sim.time`.
pub const SLOT_TIME: usize = 0;
/// Store index of `sim.phase`.
pub const SLOT_PHASE: usize = 1;

const HOST_VARIABLES: [(&str, &str, &str); 8] = [
    ("time", "s", "simulation time"),
    ("phase", "1", "index of the current phase, from 0"),
    ("earth_semi_major_axis", "m", "Earth equatorial radius a"),
    ("earth_flattening", "1", "Earth flattening f"),
    ("earth_gm", "m^3/s^2", "Earth gravitational parameter GM"),
    ("earth_j2", "1", "Earth second zonal harmonic J2"),
    (
        "earth_rotation_rate",
        "rad/s",
        "Earth rotation rate about the ECEF z axis",
    ),
    (
        "earth_rotation_angle",
        "rad",
        "Earth rotation angle theta0 at t = 0: angle of the ECEF x axis from the ECI x axis \
         about Z, C_EI(t) = R3(theta0 + Omega t) (0 without an epoch)",
    ),
];

/// A created instance of a body, before wiring.
pub struct Created {
    /// Instance name.
    pub name: String,
    /// Model kind.
    pub kind: String,
    /// The instance.
    pub instance: Box<dyn Instance>,
}

/// Wire a body from its created instances. The host variables hold the Earth constants
/// `earth` and `earth_rotation_angle` (theta0 at t = 0, rad: `sim.earth_rotation_angle`, see
/// [`crate::config::FlightModel::earth_rotation_angle`]).
pub fn wire(
    body: &str,
    created: Vec<Created>,
    spec: &BodySpec,
    earth: &EarthConstants,
    earth_rotation_angle: f64,
    atol_overrides: &IndexMap<String, f64>,
    inherited: &[Inherited],
) -> Result<Body, Vec<WiringProblem>> {
    let connect = &spec.connect;
    let phases = &spec.phases;
    let mut names = Vec::new();
    let mut kinds = Vec::new();
    let mut instances = Vec::new();
    for c in created {
        names.push(c.name);
        kinds.push(c.kind);
        instances.push(c.instance);
    }
    let mut problems: Vec<WiringProblem> = Vec::new();
    let mut variables: Vec<Variable> = Vec::new();
    let mut slot = 0usize;
    for (port, unit, doc) in HOST_VARIABLES {
        variables.push(Variable {
            name: format!("sim.{port}"),
            port: port.to_string(),
            size: 1,
            unit: unit.to_string(),
            frame: "none".to_string(),
            doc: doc.to_string(),
            slot,
            producer: Producer::Host,
            role: PortRole::Output,
            stage: 0,
        });
        slot += 1;
    }
    let mut copies = Vec::new();
    for (k, v) in inherited.iter().enumerate() {
        variables.push(Variable {
            name: v.name.clone(),
            port: v.name.rsplit('.').next().unwrap_or_default().to_string(),
            size: v.size,
            unit: v.unit.clone(),
            frame: v.frame.clone(),
            doc: format!("{} (at the separation event)", v.doc),
            slot,
            producer: Producer::Inherited(k),
            role: PortRole::Output,
            stage: 0,
        });
        copies.push(Copy {
            from: v.source_slot,
            to: slot,
            size: v.size,
        });
        slot += v.size;
    }

    let mut layouts = Vec::new();
    let mut y_offset = 0usize;
    let mut atol = Vec::new();
    let mut initial_states: Vec<(usize, Vec<f64>)> = Vec::new();
    for (i, inst) in instances.iter().enumerate() {
        let decl = inst.declaration().clone();
        let state_slot = slot;
        let mut n_states = 0;
        for p in decl.ports.iter().filter(|p| p.role == PortRole::State) {
            variables.push(port_variable(&names[i], p, slot, Producer::State(i)));
            initial_states.push((slot, p.initial.clone()));
            atol.extend(std::iter::repeat_n(p.atol, p.size as usize));
            slot += p.size as usize;
            n_states += p.size as usize;
        }
        let output_slot = slot;
        let mut n_outputs = 0;
        let mut breakpoint_slots = Vec::new();
        let mut finite_outputs: Vec<std::ops::Range<usize>> = Vec::new();
        for p in decl.ports.iter().filter(|p| {
            matches!(
                p.role,
                PortRole::Output | PortRole::Contribution | PortRole::Event | PortRole::Breakpoint
            )
        }) {
            variables.push(port_variable(&names[i], p, slot, Producer::Output(i)));
            let range = slot..slot + p.size as usize;
            if p.role == PortRole::Breakpoint {
                breakpoint_slots.push(slot);
            } else {
                match finite_outputs.last_mut() {
                    Some(last) if last.end == range.start => last.end = range.end,
                    _ => finite_outputs.push(range),
                }
            }
            slot += p.size as usize;
            n_outputs += p.size as usize;
        }
        let mut inputs = Vec::new();
        let mut n_inputs = 0;
        for p in decl.ports.iter().filter(|p| {
            matches!(
                p.role,
                PortRole::Input | PortRole::SumInput | PortRole::InitialInput
            )
        }) {
            inputs.push(InputPort {
                port: p.name.clone(),
                offset: n_inputs,
                size: p.size as usize,
                stage: p.stage,
                sum: p.role == PortRole::SumInput,
                initial: p.role == PortRole::InitialInput,
                unit: p.unit.clone(),
                frame: p.frame.clone(),
            });
            n_inputs += p.size as usize;
        }
        layouts.push(InstanceLayout {
            name: names[i].clone(),
            kind: kinds[i].clone(),
            stages: decl.stages(),
            decl,
            state_slot,
            n_states,
            output_slot,
            n_outputs,
            breakpoint_slots,
            finite_outputs,
            y_offset,
            inputs,
            n_inputs,
        });
        y_offset += n_states;
    }

    // Accumulators: one per contributed or summed-read name, in first-seen order.
    let mut accumulators: Vec<Accumulator> = Vec::new();
    let mut acc_desc: Vec<(usize, String, String)> = Vec::new();
    for (i, l) in layouts.iter().enumerate() {
        for p in l.decl.ports.iter() {
            if !matches!(p.role, PortRole::Contribution | PortRole::SumInput) {
                continue;
            }
            let name = format!("sum.{}", p.name);
            let idx = match accumulators.iter().position(|a| a.name == name) {
                Some(k) => k,
                None => {
                    accumulators.push(Accumulator {
                        name: name.clone(),
                        slot: 0,
                        size: p.size as usize,
                        contributors: Vec::new(),
                    });
                    acc_desc.push((p.size as usize, p.unit.clone(), p.frame.clone()));
                    accumulators.len() - 1
                }
            };
            let (size, unit, frame) = &acc_desc[idx];
            if let Some(what) = mismatch(*size, unit, frame, p.size as usize, &p.unit, &p.frame) {
                problems.push(WiringProblem::Mismatch {
                    input: format!("{}.{}", l.name, p.name),
                    input_desc: describe(p.size as usize, &p.unit, &p.frame),
                    source_name: name.clone(),
                    source_desc: describe(*size, unit, frame),
                    what,
                });
            }
            if p.role == PortRole::Contribution {
                let var = variables
                    .iter()
                    .find(|v| v.producer == Producer::Output(i) && v.port == p.name);
                if let Some(v) = var {
                    accumulators[idx].contributors.push((i, v.slot));
                }
            }
        }
    }
    for (k, a) in accumulators.iter_mut().enumerate() {
        a.slot = slot;
        let (size, unit, frame) = &acc_desc[k];
        let port = a.name.trim_start_matches("sum.").to_string();
        variables.push(Variable {
            name: a.name.clone(),
            port,
            size: *size,
            unit: unit.clone(),
            frame: frame.clone(),
            doc: "sum of all contributions".to_string(),
            slot,
            producer: Producer::Sum(k),
            role: PortRole::Output,
            stage: 0,
        });
        slot += size;
    }
    let store_len = slot;
    let by_name: BTreeMap<String, usize> = variables
        .iter()
        .enumerate()
        .map(|(k, v)| (v.name.clone(), k))
        .collect();

    let mut initial_store = vec![0.0; store_len];
    initial_store[2] = earth.semi_major_axis;
    initial_store[3] = earth.flattening;
    initial_store[4] = earth.gm;
    initial_store[5] = earth.j2;
    initial_store[6] = earth.rotation_rate;
    initial_store[7] = earth_rotation_angle;
    for (s, values) in &initial_states {
        initial_store[*s..*s + values.len()].copy_from_slice(values);
    }

    // Absolute-tolerance overrides.
    for (name, value) in atol_overrides {
        match by_name.get(name).map(|&k| &variables[k]) {
            Some(v) if matches!(v.producer, Producer::State(_)) => {
                if let Producer::State(i) = v.producer {
                    let l = &layouts[i];
                    let start = l.y_offset + (v.slot - l.state_slot);
                    for a in &mut atol[start..start + v.size] {
                        *a = *value;
                    }
                }
            }
            _ => problems.push(WiringProblem::UnknownVariable {
                context: "integrator.atol".to_string(),
                name: name.clone(),
                hint: did_you_mean(
                    name,
                    variables
                        .iter()
                        .filter(|v| matches!(v.producer, Producer::State(_)))
                        .map(|v| v.name.as_str()),
                ),
            }),
        }
    }

    // Connection keys must be inputs.
    for key in connect.keys() {
        let is_input = layouts.iter().any(|l| {
            l.inputs
                .iter()
                .any(|ip| format!("{}.{}", l.name, ip.port) == *key)
        });
        if !is_input {
            let all_inputs: Vec<String> = layouts
                .iter()
                .flat_map(|l| {
                    l.inputs
                        .iter()
                        .map(move |ip| format!("{}.{}", l.name, ip.port))
                })
                .collect();
            problems.push(WiringProblem::UnknownInput {
                input: key.clone(),
                hint: did_you_mean(key, all_inputs.iter().map(String::as_str)),
            });
        }
    }

    let ctx = Ctx {
        names: &names,
        layouts: &layouts,
        variables: &variables,
        by_name: &by_name,
        accumulators: &accumulators,
        connect,
        separated: spec.separates_from.is_some(),
    };
    let mut plans = Vec::new();
    let mut defaults = Vec::new();
    for (k, phase) in phases.iter().enumerate() {
        let earlier: Vec<String> = phases[..k]
            .iter()
            .map(|p| format!("phase:{}", p.name))
            .collect();
        match ctx.plan_phase(phase, &earlier, &mut defaults) {
            Ok(plan) => plans.push(plan),
            Err(mut p) => problems.append(&mut p),
        }
    }

    let mut seen = BTreeSet::new();
    problems.retain(|p| seen.insert(p.to_string()));
    if !problems.is_empty() {
        return Err(problems);
    }
    Ok(Body {
        name: body.to_string(),
        hot: instances.iter().map(|i| i.hot_call()).collect(),
        instances,
        layouts,
        variables,
        by_name,
        accumulators,
        store_len,
        n_states: y_offset,
        initial_store,
        atol,
        phases: plans,
        default_connections: defaults,
        separates_from: spec.separates_from.clone(),
        inherited: copies,
        schedule: None,
    })
}

fn port_variable(
    instance: &str,
    p: &rts_plugin_api::PortDecl,
    slot: usize,
    producer: Producer,
) -> Variable {
    Variable {
        name: format!("{instance}.{}", p.name),
        port: p.name.clone(),
        size: p.size as usize,
        unit: p.unit.clone(),
        frame: p.frame.clone(),
        doc: p.doc.clone(),
        slot,
        producer,
        role: p.role,
        stage: p.stage,
    }
}

fn describe(size: usize, unit: &str, frame: &str) -> String {
    format!("size {size}, unit {unit}, frame {frame}")
}

fn mismatch(sa: usize, ua: &str, fa: &str, sb: usize, ub: &str, fb: &str) -> Option<String> {
    let mut what = Vec::new();
    if sa != sb {
        what.push("size");
    }
    if ua != ub {
        what.push("unit");
    }
    if fa != fb {
        what.push("frame");
    }
    match what.len() {
        0 => None,
        1 => Some(format!("{} differs", what[0])),
        _ => Some(format!("{} differ", what.join(" and "))),
    }
}

struct Ctx<'a> {
    names: &'a [String],
    layouts: &'a [InstanceLayout],
    variables: &'a [Variable],
    by_name: &'a BTreeMap<String, usize>,
    accumulators: &'a [Accumulator],
    connect: &'a IndexMap<String, String>,
    /// Whether the body separates from another (whose variables its connections may name).
    separated: bool,
}

impl Ctx<'_> {
    fn enabled_of(&self, phase: &PhaseSpec, problems: &mut Vec<WiringProblem>) -> Vec<bool> {
        match &phase.models {
            None | Some(PhaseModels::All(_)) => vec![true; self.layouts.len()],
            Some(PhaseModels::List(list)) => {
                let mut enabled = vec![false; self.layouts.len()];
                for name in list {
                    match self.names.iter().position(|n| n == name) {
                        Some(i) => enabled[i] = true,
                        None => problems.push(WiringProblem::PhaseUnknownModel {
                            phase: phase.name.clone(),
                            instance: name.clone(),
                            hint: did_you_mean(name, self.names.iter().map(String::as_str)),
                        }),
                    }
                }
                enabled
            }
        }
    }

    fn producer_enabled(&self, p: Producer, enabled: &[bool]) -> bool {
        match p {
            Producer::Host | Producer::Sum(_) | Producer::Inherited(_) => true,
            Producer::Output(i) | Producer::State(i) => enabled[i],
        }
    }

    fn plan_phase(
        &self,
        phase: &PhaseSpec,
        earlier: &[String],
        defaults: &mut Vec<DefaultConnection>,
    ) -> Result<PhasePlan, Vec<WiringProblem>> {
        let mut problems = Vec::new();
        let enabled = self.enabled_of(phase, &mut problems);
        let n = self.layouts.len();
        let mut gather: Vec<Vec<u32>> = vec![Vec::new(); n];
        // Edges carry the variable name that causes them (for cycle paths).
        let mut edges: BTreeMap<Node, Vec<(Node, String)>> = BTreeMap::new();
        let mut nodes: Vec<Node> = Vec::new();
        for (i, l) in self.layouts.iter().enumerate() {
            if !enabled[i] {
                continue;
            }
            for s in 0..l.stages {
                nodes.push(Node::Call(i, s));
                if s + 1 < l.stages {
                    edges
                        .entry(Node::Call(i, s))
                        .or_default()
                        .push((Node::Call(i, s + 1), format!("{} stage {s}", l.name)));
                }
            }
        }
        for (a, acc) in self.accumulators.iter().enumerate() {
            nodes.push(Node::Sum(a));
            for &(j, _) in &acc.contributors {
                if enabled[j] {
                    let v = self
                        .variables
                        .iter()
                        .find(|v| {
                            v.producer == Producer::Output(j) && v.name.ends_with(&acc.name[3..])
                        })
                        .map(|v| v.stage)
                        .unwrap_or(0);
                    edges.entry(Node::Call(j, v)).or_default().push((
                        Node::Sum(a),
                        format!("{}.{}", self.names[j], &acc.name[4..]),
                    ));
                }
            }
        }
        for (i, l) in self.layouts.iter().enumerate() {
            if !enabled[i] {
                continue;
            }
            gather[i] = vec![0; l.n_inputs];
            for ip in &l.inputs {
                let key = format!("{}.{}", l.name, ip.port);
                let source = self.resolve(i, ip, &key, &enabled, &phase.name, &mut problems);
                let Some(vk) = source.map(|(k, by_default)| {
                    if by_default {
                        defaults.push(DefaultConnection {
                            phase: phase.name.clone(),
                            input: key.clone(),
                            source: self.variables[k].name.clone(),
                        });
                    }
                    k
                }) else {
                    continue;
                };
                let v = &self.variables[vk];
                if let Some(what) =
                    mismatch(ip.size, &ip.unit, &ip.frame, v.size, &v.unit, &v.frame)
                {
                    problems.push(WiringProblem::Mismatch {
                        input: key.clone(),
                        input_desc: describe(ip.size, &ip.unit, &ip.frame),
                        source_name: v.name.clone(),
                        source_desc: describe(v.size, &v.unit, &v.frame),
                        what,
                    });
                    continue;
                }
                for e in 0..ip.size {
                    gather[i][ip.offset + e] = (v.slot + e) as u32;
                }
                if !ip.initial && matches!(v.producer, Producer::Inherited(_)) {
                    problems.push(WiringProblem::InheritedNotInitial {
                        input: key.clone(),
                        source_name: v.name.clone(),
                    });
                    continue;
                }
                let to = Node::Call(i, ip.stage.min(l.stages - 1));
                // An initial input is read when its model is first enabled: it orders after
                // its writer when that writer runs in the phase, and reads the last value of
                // a disabled one (a hand-over).
                let from = match v.producer {
                    Producer::Output(j) if ip.initial && !enabled[j] => None,
                    Producer::Output(j) => Some(Node::Call(j, v.stage)),
                    Producer::Sum(a) => Some(Node::Sum(a)),
                    Producer::State(_) | Producer::Host | Producer::Inherited(_) => None,
                };
                if let Some(from) = from {
                    edges.entry(from).or_default().push((to, v.name.clone()));
                }
            }
        }
        let order = match topological_order(&nodes, &edges) {
            Ok(o) => o,
            Err(remaining) => {
                for path in cycles(&remaining, &edges, self) {
                    problems.push(WiringProblem::Cycle {
                        phase: phase.name.clone(),
                        path,
                    });
                }
                Vec::new()
            }
        };
        let position: BTreeMap<Node, u32> = order
            .iter()
            .enumerate()
            .map(|(p, &n)| (n, p as u32))
            .collect();
        let mut sources = vec![Vec::new(); order.len()];
        for (from, tos) in &edges {
            for (to, _) in tos {
                if let (Some(&f), Some(&t)) = (position.get(from), position.get(to)) {
                    sources[t as usize].push(f);
                }
            }
        }
        // The stages of the models with states and everything they read.
        let stateful = order
            .iter()
            .enumerate()
            .filter(|(_, n)| matches!(n, Node::Call(i, _) if self.layouts[*i].n_states > 0))
            .map(|(p, _)| p);
        let for_derivatives = upstream_of(&sources, stateful);
        let mut derivative_models = vec![false; n];
        for (node, &needed) in order.iter().zip(&for_derivatives) {
            if let (Node::Call(i, _), true) = (node, needed) {
                derivative_models[*i] = true;
            }
        }
        let sums = self
            .accumulators
            .iter()
            .map(|a| {
                a.contributors
                    .iter()
                    .filter(|(j, _)| enabled[*j])
                    .map(|&(_, s)| s)
                    .collect()
            })
            .collect();
        let until = self
            .end_condition(&phase.until, phase, earlier, &enabled, &mut problems)
            .unwrap_or(EndCondition::Time(f64::INFINITY));
        if !problems.is_empty() {
            return Err(problems);
        }
        Ok(PhasePlan {
            name: phase.name.clone(),
            enabled,
            gather,
            order,
            for_derivatives,
            derivative_models,
            sources,
            fold_constants: true,
            trial_calls: true,
            sums,
            until_text: until.describe(),
            until,
            event_name: format!("phase:{}", phase.name),
            h_max: phase.h_max,
        })
    }

    /// Resolve a phase's `until` (every member of a combination), checking that each
    /// crossing's variable is computed in the phase.
    fn end_condition(
        &self,
        condition: &Condition,
        phase: &PhaseSpec,
        earlier: &[String],
        enabled: &[bool],
        problems: &mut Vec<WiringProblem>,
    ) -> Option<EndCondition> {
        let until = match condition {
            Condition::Time { time } => Some(EndCondition::Time(*time)),
            Condition::Crossing {
                variable,
                index: element,
                crosses,
                direction,
            } => self
                .condition_variable(variable, *element, &phase.name, problems)
                .map(|slot| EndCondition::Crossing {
                    name: if *element > 0 {
                        format!("{variable}[{element}]")
                    } else {
                        variable.clone()
                    },
                    slot,
                    value: *crosses,
                    direction: *direction,
                }),
            Condition::Event { event } => {
                let var = self.by_name.get(event).map(|&k| &self.variables[k]);
                match var {
                    Some(v) if v.role == PortRole::Event => {
                        let direction = self.layouts.iter().find_map(|l| {
                            l.decl
                                .ports
                                .iter()
                                .find(|p| format!("{}.{}", l.name, p.name) == *event)
                                .and_then(|p| p.direction)
                        });
                        let direction = match direction {
                            Some(rts_plugin_api::Direction::Up) => {
                                crate::config::CrossingDirection::Up
                            }
                            Some(rts_plugin_api::Direction::Down) => {
                                crate::config::CrossingDirection::Down
                            }
                            _ => crate::config::CrossingDirection::Either,
                        };
                        Some(EndCondition::Crossing {
                            name: event.clone(),
                            slot: v.slot,
                            value: 0.0,
                            direction,
                        })
                    }
                    _ => {
                        problems.push(WiringProblem::UnknownVariable {
                            context: format!("phase `{}` until.event", phase.name),
                            name: event.clone(),
                            hint: did_you_mean(
                                event,
                                self.variables
                                    .iter()
                                    .filter(|v| v.role == PortRole::Event)
                                    .map(|v| v.name.as_str()),
                            ),
                        });
                        None
                    }
                }
            }
            Condition::Any { any: list } | Condition::All { all: list } => {
                // Resolve every member, so that all their problems are reported together.
                let members: Vec<Option<EndCondition>> = list
                    .iter()
                    .map(|c| self.end_condition(c, phase, earlier, enabled, problems))
                    .collect();
                let members: Option<Vec<EndCondition>> = members.into_iter().collect();
                members.map(|m| match condition {
                    Condition::Any { .. } => EndCondition::Any(m),
                    _ => EndCondition::All(m),
                })
            }
            Condition::After { after, delay } if after == "start" => Some(EndCondition::After {
                name: after.clone(),
                phase: None,
                delay: *delay,
            }),
            Condition::After { after, delay } => match earlier.iter().position(|e| e == after) {
                Some(k) => Some(EndCondition::After {
                    name: after.clone(),
                    phase: Some(k),
                    delay: *delay,
                }),
                None => {
                    problems.push(WiringProblem::UnknownEvent {
                        phase: phase.name.clone(),
                        name: after.clone(),
                        hint: did_you_mean(after, earlier.iter().map(String::as_str)),
                    });
                    None
                }
            },
        };
        if let Some(EndCondition::Crossing { slot, name, .. }) = &until {
            let owner = self
                .variables
                .iter()
                .find(|v| v.slot <= *slot && *slot < v.slot + v.size)
                .map(|v| v.producer);
            if let Some(p) = owner {
                if !self.producer_enabled(p, enabled) {
                    problems.push(WiringProblem::SourceDisabled {
                        input: format!("until of phase `{}`", phase.name),
                        source_name: name.clone(),
                        phase: phase.name.clone(),
                    });
                }
            }
        }
        until
    }

    fn condition_variable(
        &self,
        name: &str,
        element: usize,
        phase: &str,
        problems: &mut Vec<WiringProblem>,
    ) -> Option<usize> {
        match self.by_name.get(name).map(|&k| &self.variables[k]) {
            Some(v) if element < v.size => Some(v.slot + element),
            Some(v) => {
                problems.push(WiringProblem::UnknownVariable {
                    context: format!("phase `{phase}` until"),
                    name: format!("{name}[{element}] (it has {} elements)", v.size),
                    hint: String::new(),
                });
                None
            }
            None => {
                problems.push(WiringProblem::UnknownVariable {
                    context: format!("phase `{phase}` until"),
                    name: name.to_string(),
                    hint: did_you_mean(name, self.variables.iter().map(|v| v.name.as_str())),
                });
                None
            }
        }
    }

    /// The variable an input reads in this phase, and whether the connection was by default.
    fn resolve(
        &self,
        reader: usize,
        ip: &InputPort,
        key: &str,
        enabled: &[bool],
        phase: &str,
        problems: &mut Vec<WiringProblem>,
    ) -> Option<(usize, bool)> {
        if let Some(source) = self.connect.get(key) {
            let Some(&k) = self.by_name.get(source) else {
                if self.separated && source.matches('.').count() >= 2 {
                    // Another body's variable: reported when the separation was resolved.
                    return None;
                }
                problems.push(WiringProblem::UnknownSource {
                    input: key.to_string(),
                    source_name: source.clone(),
                    hint: did_you_mean(source, self.variables.iter().map(|v| v.name.as_str())),
                });
                return None;
            };
            // A disabled model's states are frozen, so reading them is well defined; its
            // outputs are not computed, so reading them is not.
            let frozen_state = matches!(self.variables[k].producer, Producer::State(_));
            if !ip.initial
                && !frozen_state
                && !self.producer_enabled(self.variables[k].producer, enabled)
            {
                problems.push(WiringProblem::SourceDisabled {
                    input: key.to_string(),
                    source_name: source.clone(),
                    phase: phase.to_string(),
                });
                return None;
            }
            return Some((k, false));
        }
        if ip.sum {
            let name = format!("sum.{}", ip.port);
            return self.by_name.get(&name).map(|&k| (k, true));
        }
        let candidates: Vec<usize> = self
            .variables
            .iter()
            .enumerate()
            .filter(|(_, v)| v.port == ip.port && v.role != PortRole::Contribution)
            .filter(|(_, v)| match v.producer {
                Producer::Output(j) | Producer::State(j) => {
                    j != reader && (enabled[j] || ip.initial)
                }
                Producer::Host => true,
                Producer::Sum(_) | Producer::Inherited(_) => false,
            })
            .map(|(k, _)| k)
            .collect();
        match candidates.as_slice() {
            [k] => Some((*k, true)),
            [] => {
                let disabled: Vec<&str> = self
                    .variables
                    .iter()
                    .filter(|v| v.port == ip.port)
                    .filter(|v| matches!(v.producer, Producer::Output(j) | Producer::State(j) if j != reader))
                    .map(|v| v.name.as_str())
                    .collect();
                let hint = if disabled.is_empty() {
                    did_you_mean(
                        &ip.port,
                        self.variables
                            .iter()
                            .filter(|v| v.role != PortRole::Contribution)
                            .map(|v| v.port.as_str()),
                    )
                } else {
                    format!(
                        " (written by {} but not enabled in this phase)",
                        disabled.join(", ")
                    )
                };
                problems.push(WiringProblem::Unresolved {
                    input: key.to_string(),
                    port: ip.port.clone(),
                    phase: phase.to_string(),
                    hint,
                });
                None
            }
            many => {
                problems.push(WiringProblem::DuplicateWriter {
                    input: key.to_string(),
                    port: ip.port.clone(),
                    phase: phase.to_string(),
                    writers: many
                        .iter()
                        .map(|&k| self.variables[k].name.clone())
                        .collect::<Vec<_>>()
                        .join(", "),
                });
                None
            }
        }
    }

    fn node_name(&self, n: Node) -> String {
        match n {
            Node::Sum(a) => self.accumulators[a].name.clone(),
            Node::Call(i, s) if self.layouts[i].stages > 1 => {
                format!("{}[stage {s}]", self.names[i])
            }
            Node::Call(i, _) => self.names[i].clone(),
        }
    }
}

/// For each node of a phase's order: whether it is one of `targets` (positions in the order)
/// or one of them reads it, directly or not: a backward walk of `sources` (per node, the
/// positions of the nodes it reads, [`PhasePlan::sources`]).
pub fn upstream_of(sources: &[Vec<u32>], targets: impl IntoIterator<Item = usize>) -> Vec<bool> {
    let mut needed = vec![false; sources.len()];
    let mut stack: Vec<usize> = targets.into_iter().collect();
    while let Some(p) = stack.pop() {
        if !needed[p] {
            needed[p] = true;
            stack.extend(sources[p].iter().map(|&q| q as usize));
        }
    }
    needed
}

/// Kahn's algorithm, ties broken by node order (accumulators as soon as ready, then JSON
/// order of instances, then stage). On a cycle, the nodes left over.
fn topological_order(
    nodes: &[Node],
    edges: &BTreeMap<Node, Vec<(Node, String)>>,
) -> Result<Vec<Node>, Vec<Node>> {
    let mut indegree: BTreeMap<Node, usize> = nodes.iter().map(|&n| (n, 0)).collect();
    for (from, tos) in edges {
        if !indegree.contains_key(from) {
            continue;
        }
        for (to, _) in tos {
            if let Some(d) = indegree.get_mut(to) {
                *d += 1;
            }
        }
    }
    let mut ready: BinaryHeap<Reverse<Node>> = indegree
        .iter()
        .filter(|(_, &d)| d == 0)
        .map(|(&n, _)| Reverse(n))
        .collect();
    let mut order = Vec::with_capacity(nodes.len());
    while let Some(Reverse(n)) = ready.pop() {
        order.push(n);
        for (to, _) in edges.get(&n).map(Vec::as_slice).unwrap_or(&[]) {
            if let Some(d) = indegree.get_mut(to) {
                *d -= 1;
                if *d == 0 {
                    ready.push(Reverse(*to));
                }
            }
        }
    }
    if order.len() == nodes.len() {
        Ok(order)
    } else {
        let done: BTreeSet<Node> = order.into_iter().collect();
        Err(nodes
            .iter()
            .copied()
            .filter(|n| !done.contains(n))
            .collect())
    }
}

/// One cycle per strongly connected component of the leftover nodes, as a readable path.
fn cycles(
    remaining: &[Node],
    edges: &BTreeMap<Node, Vec<(Node, String)>>,
    ctx: &Ctx<'_>,
) -> Vec<String> {
    let set: BTreeSet<Node> = remaining.iter().copied().collect();
    let succ = |n: Node| -> Vec<(Node, String)> {
        edges
            .get(&n)
            .map(|v| v.iter().filter(|(t, _)| set.contains(t)).cloned().collect())
            .unwrap_or_default()
    };
    let mut reported: BTreeSet<Node> = BTreeSet::new();
    let mut out = Vec::new();
    for &start in remaining {
        if reported.contains(&start) {
            continue;
        }
        // Follow successors until a node repeats: that closes a cycle.
        let mut path: Vec<(Node, String)> = Vec::new();
        let mut at = start;
        let mut visited: BTreeMap<Node, usize> = BTreeMap::new();
        loop {
            if let Some(&k) = visited.get(&at) {
                let cycle = &path[k..];
                if cycle.iter().any(|(n, _)| reported.contains(n)) {
                    break;
                }
                let mut text = ctx.node_name(cycle[0].0);
                for (n, _) in cycle.iter().skip(1).chain(std::iter::once(&cycle[0])) {
                    text.push_str(&format!(" -> {}", ctx.node_name(*n)));
                }
                let vias: Vec<&str> = cycle.iter().map(|(_, v)| v.as_str()).collect();
                text.push_str(&format!(" (via {})", vias.join(", ")));
                for (n, _) in cycle {
                    reported.insert(*n);
                }
                out.push(text);
                break;
            }
            let next = succ(at);
            let Some((to, via)) = next.into_iter().next() else {
                break;
            };
            visited.insert(at, path.len());
            path.push((at, via));
            at = to;
        }
        reported.insert(start);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::EndCondition;
    use crate::config::CrossingDirection;

    /// The event records' text of each condition; a variable name keeps its case (the
    /// description once lowercased it whole).
    #[test]
    fn end_conditions_are_described_with_the_variable_names_as_written() {
        let crossing = |name: &str, value, direction| EndCondition::Crossing {
            name: name.to_string(),
            slot: 0,
            value,
            direction,
        };
        let cases = [
            (EndCondition::Time(30.0), "time 30"),
            (
                crossing("out.Altitude_m", 1000.0, CrossingDirection::Down),
                "out.Altitude_m crosses 1000 down",
            ),
            (
                EndCondition::Any(vec![
                    crossing("motion.V_x", 0.5, CrossingDirection::Either),
                    EndCondition::After {
                        name: "phase:boost".to_string(),
                        phase: Some(0),
                        delay: 2.5,
                    },
                ]),
                "any(motion.V_x crosses 0.5 either, after phase:boost + 2.5 s)",
            ),
        ];
        for (condition, text) in cases {
            assert_eq!(condition.describe(), text);
        }
    }
}
