//! Port declarations: what a model reads, writes, integrates and contributes.
//!
//! A model declares its ports once, when it is created, through a [`Declarer`], and keeps the
//! typed handles it gets back ([`Input`], [`Output`], [`State`]) to address its own data at call
//! time. The [`Declaration`] crosses the plugin boundary once, as JSON, so that fields can be
//! added without breaking the binary layout.

use serde::{Deserialize, Serialize};

use crate::error::ModelError;

/// What role a port plays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PortRole {
    /// A value the model reads, bound to another port by the host.
    Input,
    /// An input bound to a summed quantity `sum.<name>` (zero when nothing contributes).
    SumInput,
    /// An input read only by `initialise`: it adds no ordering edge, and its source may be a
    /// model that is not enabled in the phase (it then reads the value that model last
    /// computed, i.e. at the end of the previous phase). Used to hand a state over between
    /// models, e.g. from the rail launcher to free flight.
    InitialInput,
    /// A value the model computes.
    Output,
    /// A continuous state integrated by the host; the model writes its time derivative.
    State,
    /// The model's share of a summed quantity (force, moment, mass flow); the host adds all
    /// contributions into `sum.<name>`.
    Contribution,
    /// An event indicator: the host fires event `<instance>.<name>` when it crosses zero in the
    /// declared direction.
    Event,
    /// The time (s) of the model's next breakpoint after the evaluation time: an instant at
    /// which its outputs or derivatives change abruptly in time (a corner or a jump of a table
    /// in time, such as a thrust curve), `+inf` when there is none. The host ends integration
    /// steps there, so that no step spans the kink (a step across one loses the method's
    /// order: the error control rejects and shrinks steps around it). Read at accepted
    /// points; a value not after the current time is ignored. At trial calls
    /// ([`crate::Io::trial`]) the model may leave it unwritten, as a diagnostic output.
    Breakpoint,
}

/// The direction in which a value must cross its threshold.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// From below to at-or-above.
    Up,
    /// From above to at-or-below.
    Down,
    /// Either way.
    Either,
}

/// What a model's `step_accepted` does, declared with [`Declarer::step_accepted`]: the host
/// calls it only on models that declare it, and evaluates the graph again after it only when
/// it may change what the model computes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepAccepted {
    /// Not called (the default).
    #[default]
    Unused,
    /// Called; it only checks, logs or caches, and the model's outputs at the accepted state
    /// are the same after it.
    Observes,
    /// Called; it may change the model's outputs (a latch, a hysteresis flag), so the host
    /// evaluates the graph again at the accepted state before the output row.
    ChangesOutputs,
}

/// One declared port.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PortDecl {
    /// Port name, unique within the model (`density`, `force_body`).
    pub name: String,
    /// What the port is.
    pub role: PortRole,
    /// Number of f64 values (1 scalar, 3 vector, 9 row-major matrix).
    pub size: u32,
    /// SI unit (`m`, `kg/m^3`, `N`, `rad/s`, `1` for dimensionless).
    pub unit: String,
    /// Frame of the components (`body`, `ecef`, `ned`, `eci`, `none` for scalars).
    pub frame: String,
    /// One line saying what the value is.
    pub doc: String,
    /// Call stage in which an output is written or from which an input is read (0 first).
    #[serde(default)]
    pub stage: u32,
    /// Initial value of a state.
    #[serde(default)]
    pub initial: Vec<f64>,
    /// Default absolute tolerance of a state, in its unit.
    #[serde(default)]
    pub atol: f64,
    /// Crossing direction of an event indicator.
    #[serde(default)]
    pub direction: Option<Direction>,
    /// A diagnostic output ([`PortSpec::diagnostic_output`]): the model may leave it unwritten
    /// at a trial call ([`crate::Io::trial`]).
    #[serde(default, skip_serializing_if = "is_false")]
    pub diagnostic: bool,
}

fn is_false(b: &bool) -> bool {
    !*b
}

/// Everything a model instance declared.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Declaration {
    /// The ports, in declaration order.
    pub ports: Vec<PortDecl>,
    /// Sample period of the model's `discrete_update`, in s (none: not a discrete model).
    #[serde(default)]
    pub sample_period: Option<f64>,
    /// Whether and how the host calls the model's `step_accepted`.
    #[serde(default)]
    pub step_accepted: StepAccepted,
    /// The model's outputs depend only on its inputs and states, not on the time of the call
    /// ([`Declarer::time_invariant`]).
    #[serde(default)]
    pub time_invariant: bool,
}

impl Declaration {
    /// Number of call stages: one more than the highest stage of any port.
    pub fn stages(&self) -> u32 {
        self.ports.iter().map(|p| p.stage + 1).max().unwrap_or(1)
    }

    /// Total length of the buffer for the given roles.
    pub fn len_of(&self, roles: &[PortRole]) -> usize {
        self.ports
            .iter()
            .filter(|p| roles.contains(&p.role))
            .map(|p| p.size as usize)
            .sum()
    }
}

/// Roles stored in the input buffer.
pub const INPUT_ROLES: [PortRole; 3] =
    [PortRole::Input, PortRole::SumInput, PortRole::InitialInput];
/// Roles stored in the output buffer.
pub const OUTPUT_ROLES: [PortRole; 4] = [
    PortRole::Output,
    PortRole::Contribution,
    PortRole::Event,
    PortRole::Breakpoint,
];
/// Roles stored in the state buffer.
pub const STATE_ROLES: [PortRole; 1] = [PortRole::State];

/// Handle to an input: a range of the model's gathered input buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Input {
    pub(crate) offset: u32,
    pub(crate) size: u32,
}

/// Handle to an output, contribution or event indicator: a range of the model's output buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Output {
    pub(crate) offset: u32,
    pub(crate) size: u32,
}

/// Handle to a continuous state: a range of the model's state and derivative buffers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct State {
    pub(crate) offset: u32,
    pub(crate) size: u32,
}

macro_rules! handle_len {
    ($($t:ty),*) => {$(
        impl $t {
            /// Number of values.
            pub fn len(&self) -> usize {
                self.size as usize
            }
            /// Whether the port holds no values.
            pub fn is_empty(&self) -> bool {
                self.size == 0
            }
        }
    )*};
}
handle_len!(Input, Output, State);

/// Collects a model's port declarations and hands out handles.
#[derive(Debug, Default)]
pub struct Declarer {
    decl: Declaration,
    inputs_len: u32,
    outputs_len: u32,
    states_len: u32,
    error: Option<ModelError>,
}

/// The common description of a port under construction; finish it with a role method.
pub struct PortSpec<'d> {
    declarer: &'d mut Declarer,
    port: PortDecl,
}

impl Declarer {
    /// An empty declaration.
    pub fn new() -> Self {
        Self::default()
    }

    /// Start declaring port `name` with `size` values in `unit` and `frame`, documented by `doc`.
    pub fn port<'d>(
        &'d mut self,
        name: &str,
        size: usize,
        unit: &str,
        frame: &str,
        doc: &str,
    ) -> PortSpec<'d> {
        PortSpec {
            declarer: self,
            port: PortDecl {
                name: name.to_string(),
                role: PortRole::Output,
                size: size as u32,
                unit: unit.to_string(),
                frame: frame.to_string(),
                doc: doc.to_string(),
                stage: 0,
                initial: Vec::new(),
                atol: 0.0,
                direction: None,
                diagnostic: false,
            },
        }
    }

    /// Declare a scalar input.
    pub fn input(&mut self, name: &str, unit: &str, doc: &str) -> Input {
        self.port(name, 1, unit, "none", doc).input()
    }

    /// Declare a scalar output.
    pub fn output(&mut self, name: &str, unit: &str, doc: &str) -> Output {
        self.port(name, 1, unit, "none", doc).output()
    }

    /// Make this a discrete model whose `discrete_update` runs every `period` seconds.
    pub fn sample_period(&mut self, period: f64) {
        if !(period.is_finite() && period > 0.0) {
            self.fail(ModelError::parameter(format!(
                "sample period must be a positive number of seconds, got {period}"
            )));
        }
        self.decl.sample_period = Some(period);
    }

    /// Have the host call `step_accepted` after every accepted integration step, saying
    /// whether it may change the model's outputs (without this call it is never called).
    pub fn step_accepted(&mut self, effect: StepAccepted) {
        self.decl.step_accepted = effect;
    }

    /// Declare that `derivatives` computes the outputs from the inputs, states and the
    /// model's own settings alone, never from the time of the call. The host may then
    /// evaluate a model without states whose inputs do not change in a phase (host constants,
    /// such models' outputs) once, at the phase start and after an event or discrete update,
    /// instead of at every evaluation (a still-air wind, the mass of a body without
    /// propellant).
    pub fn time_invariant(&mut self) {
        self.decl.time_invariant = true;
    }

    /// Record a declaration error; `finish` returns the first one.
    pub fn fail(&mut self, error: ModelError) {
        if self.error.is_none() {
            self.error = Some(error);
        }
    }

    /// The finished declaration, or the first error met while declaring.
    pub fn finish(self) -> Result<Declaration, ModelError> {
        match self.error {
            Some(e) => Err(e),
            None => Ok(self.decl),
        }
    }

    fn push(&mut self, port: PortDecl) {
        if self.decl.ports.iter().any(|p| p.name == port.name) {
            self.fail(ModelError::model(format!(
                "port `{}` declared twice",
                port.name
            )));
        }
        if port.size == 0 {
            self.fail(ModelError::model(format!(
                "port `{}` has size 0",
                port.name
            )));
        }
        self.decl.ports.push(port);
    }
}

impl PortSpec<'_> {
    /// The call stage in which this output is written, or from which this input is read.
    pub fn stage(mut self, stage: u32) -> Self {
        self.port.stage = stage;
        self
    }

    /// Finish as an input.
    pub fn input(mut self) -> Input {
        self.port.role = PortRole::Input;
        self.finish_input()
    }

    /// Finish as an input bound to the summed quantity `sum.<name>`.
    pub fn sum_input(mut self) -> Input {
        self.port.role = PortRole::SumInput;
        self.finish_input()
    }

    /// Finish as an input read only in `initialise` (see [`PortRole::InitialInput`]).
    pub fn initial_input(mut self) -> Input {
        self.port.role = PortRole::InitialInput;
        self.finish_input()
    }

    fn finish_input(self) -> Input {
        let d = self.declarer;
        let h = Input {
            offset: d.inputs_len,
            size: self.port.size,
        };
        d.inputs_len += self.port.size;
        d.push(self.port);
        h
    }

    /// Finish as an output.
    pub fn output(mut self) -> Output {
        self.port.role = PortRole::Output;
        self.finish_output()
    }

    /// Finish as a diagnostic output: a value the model computes for rows and other readers
    /// but its state derivatives do not need (a latitude beside the gravity, an angle of
    /// attack beside the air-relative velocity). At the integrator's trial stages the host
    /// may say so ([`crate::Io::trial`]), and then only when no model the state derivatives
    /// need reads the output in that phase; the model may then skip writing it, the output
    /// keeping its last value. The host never shows such a value: rows, events and every
    /// other pass see complete evaluations.
    pub fn diagnostic_output(mut self) -> Output {
        self.port.role = PortRole::Output;
        self.port.diagnostic = true;
        self.finish_output()
    }

    /// Finish as a contribution to the summed quantity `sum.<name>`.
    pub fn contribution(mut self) -> Output {
        self.port.role = PortRole::Contribution;
        self.finish_output()
    }

    /// Finish as an event indicator crossing zero in `direction`.
    pub fn event(mut self, direction: Direction) -> Output {
        self.port.role = PortRole::Event;
        self.port.direction = Some(direction);
        if self.port.size != 1 {
            self.declarer.fail(ModelError::model(format!(
                "event indicator `{}` must be a scalar",
                self.port.name
            )));
        }
        self.finish_output()
    }

    /// Finish as the model's next breakpoint time (see [`PortRole::Breakpoint`]): a scalar in
    /// `s`.
    pub fn breakpoint(mut self) -> Output {
        self.port.role = PortRole::Breakpoint;
        if self.port.size != 1 || self.port.unit != "s" {
            self.declarer.fail(ModelError::model(format!(
                "breakpoint `{}` must be a scalar in s",
                self.port.name
            )));
        }
        self.finish_output()
    }

    fn finish_output(self) -> Output {
        let d = self.declarer;
        let h = Output {
            offset: d.outputs_len,
            size: self.port.size,
        };
        d.outputs_len += self.port.size;
        d.push(self.port);
        h
    }

    /// Finish as a continuous state with its initial value and default absolute tolerance
    /// (in the port's unit; the flight model may override it).
    pub fn state(mut self, initial: &[f64], atol: f64) -> State {
        self.port.role = PortRole::State;
        if initial.len() != self.port.size as usize {
            self.declarer.fail(ModelError::model(format!(
                "state `{}` has size {} but {} initial values",
                self.port.name,
                self.port.size,
                initial.len()
            )));
        }
        if !(atol.is_finite() && atol > 0.0) {
            self.declarer.fail(ModelError::model(format!(
                "state `{}` needs a positive absolute tolerance, got {atol}",
                self.port.name
            )));
        }
        self.port.initial = initial.to_vec();
        self.port.atol = atol;
        let d = self.declarer;
        let h = State {
            offset: d.states_len,
            size: self.port.size,
        };
        d.states_len += self.port.size;
        d.push(self.port);
        h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn handles_address_consecutive_ranges_per_buffer() {
        let mut d = Declarer::new();
        let a = d.input("a", "m", "a");
        let v = d.port("v", 3, "m/s", "body", "v").input();
        let o = d.port("f", 3, "N", "body", "f").contribution();
        let s = d.port("x", 2, "m", "none", "x").state(&[1.0, 2.0], 1e-6);
        let e = d.port("hit", 1, "m", "none", "hit").event(Direction::Down);
        assert_eq!((a.offset, v.offset, v.size), (0, 1, 3));
        assert_eq!((o.offset, e.offset), (0, 3));
        assert_eq!((s.offset, s.size), (0, 2));
        let decl = d.finish().unwrap();
        assert_eq!(decl.len_of(&INPUT_ROLES), 4);
        assert_eq!(decl.len_of(&OUTPUT_ROLES), 4);
        assert_eq!(decl.len_of(&STATE_ROLES), 2);
    }

    #[test]
    fn duplicate_port_and_bad_state_are_errors() {
        let mut d = Declarer::new();
        d.input("a", "m", "a");
        d.input("a", "m", "a");
        assert!(d.finish().unwrap_err().message.contains("declared twice"));
        let mut d = Declarer::new();
        d.port("x", 2, "m", "none", "x").state(&[1.0], 1e-6);
        assert!(d.finish().unwrap_err().message.contains("initial values"));
    }

    #[test]
    fn declaration_round_trips_through_json() {
        let mut d = Declarer::new();
        d.port("x", 1, "m", "none", "x")
            .stage(1)
            .state(&[3.0], 1e-3);
        let decl = d.finish().unwrap();
        let json = serde_json::to_string(&decl).unwrap();
        let back: Declaration = serde_json::from_str(&json).unwrap();
        assert_eq!(back, decl);
        assert_eq!(back.stages(), 2);
    }

    #[test]
    fn time_invariance_is_declared_and_absent_from_older_declarations() {
        let mut d = Declarer::new();
        d.time_invariant();
        let decl = d.finish().unwrap();
        let json = serde_json::to_string(&decl).unwrap();
        assert!(
            serde_json::from_str::<Declaration>(&json)
                .unwrap()
                .time_invariant
        );
        // A library built before the flag existed declares time-dependent models.
        let older: Declaration = serde_json::from_str(r#"{"ports": []}"#).unwrap();
        assert!(!older.time_invariant);
    }

    /// A diagnostic output is marked in the declaration (and only it, so that a host before
    /// the flag reads the others' JSON unchanged); a trial call's stage reaches the model
    /// without its bit.
    #[test]
    fn diagnostic_outputs_and_trial_calls() {
        let mut d = Declarer::new();
        d.port("kept", 1, "m", "none", "a value the derivatives need")
            .output();
        d.port("angle", 1, "rad", "none", "a value for the rows")
            .stage(1)
            .diagnostic_output();
        let decl = d.finish().unwrap();
        let json = serde_json::to_value(&decl).unwrap();
        assert_eq!(json["ports"][0].get("diagnostic"), None);
        assert_eq!(json["ports"][1]["diagnostic"], true);
        let back: Declaration = serde_json::from_value(json).unwrap();
        assert_eq!(back, decl);
        assert_eq!(back.ports[1].role, PortRole::Output);

        let (mut outputs, mut derivatives) = ([0.0; 2], [0.0; 0]);
        for (stage, want_stage, want_trial) in [(1, 1, false), (1 | crate::TRIAL_CALL, 1, true)] {
            let io = crate::Io::from_parts(0.0, stage, &[], &[], &mut outputs, &mut derivatives);
            assert_eq!((io.stage(), io.trial()), (want_stage, want_trial));
        }
    }
}
