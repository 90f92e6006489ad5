//! Evaluation of a wired body: gather inputs, call the models in the phase's order, sum the
//! accumulators, check the values for finiteness (a complete pass every output and
//! derivative of its models; an integrator's trial stage every value its calls read and
//! every derivative, all that stage's result depends on). This is the inner loop of the
//! simulation: it does not allocate.

use std::ops::Range;
use std::sync::Arc;

use rts_plugin_api::ffi::HotCall;
use rts_plugin_api::{Buffers, Declaration, ErrorKind, PortRole, StepAccepted, TRIAL_CALL};

use crate::error::RunError;
use crate::integrator::{OdeSystem, RhsError};
use crate::wiring::{
    upstream_of, Body, InstanceLayout, Node, PhasePlan, Producer, Variable, SLOT_PHASE, SLOT_TIME,
};

/// A body with its store, ready to evaluate.
pub struct Evaluator {
    /// The wired body.
    pub body: Body,
    /// The store: every variable's current value.
    pub store: Vec<f64>,
    /// The instances' input buffers, end to end ([`Schedule::input_at`]).
    inputs: Vec<f64>,
    /// Index of the current phase.
    pub phase: usize,
    /// Number of evaluations so far (reused ones, see [`Evaluator::evaluate_cached`], not
    /// counted).
    pub evaluations: u64,
    initialised: Vec<bool>,
    /// The store holds the complete result of the last evaluation (at the time, phase and
    /// states it records) and `last_dydt` its derivatives: nothing has changed it since.
    /// Cleared at the start of every evaluation and by every call that may change a model
    /// (`on_event`, `discrete_update`, a `step_accepted` declared to change outputs); code
    /// writing `store` directly must
    /// call [`Evaluator::invalidate`].
    current: bool,
    /// That evaluation ran only the models the state derivatives need (an integrator stage):
    /// the others' outputs in the store are older.
    partial: bool,
    /// The phase of that evaluation.
    current_phase: usize,
    /// The state derivatives of that evaluation.
    last_dydt: Vec<f64>,
    /// What each pass of each phase calls and checks, and what each store slot holds.
    schedule: Schedule,
    /// The phase whose constant models' outputs ([`PhasePasses::constants`]) the store holds;
    /// none after a call that may change a model (an event, a discrete update).
    constants_of: Option<usize>,
    /// The models' states in the store and in the state vector, of the models that have any.
    state_blocks: Vec<StateBlock>,
}

/// One model's states: `len` store values from `slot`, the state vector's from `y_offset`.
#[derive(Clone, Copy, Debug)]
struct StateBlock {
    slot: usize,
    y_offset: usize,
    len: usize,
}

impl StateBlock {
    fn store(&self) -> Range<usize> {
        self.slot..self.slot + self.len
    }

    fn y(&self) -> Range<usize> {
        self.y_offset..self.y_offset + self.len
    }
}

/// What evaluating a wired body runs besides its models: per phase, what each pass calls and
/// checks (with the cones asked for), and what each store slot holds. Derived from the wiring
/// alone, so built with it ([`Schedule::of`], at preparation, with the cones a run will ask
/// for); an [`Evaluator`] of a body without one builds it.
pub struct Schedule {
    passes: Vec<PhasePasses>,
    slots: SlotKinds,
    /// Per instance: where its input buffer starts in [`Evaluator`]'s input arena.
    input_at: Vec<u32>,
    /// The arena's length: the instances' input lengths summed.
    inputs_len: usize,
    /// The indices in the body's variables of its states (those an event records), with
    /// their names (shared by every record).
    state_variables: Vec<(Arc<str>, usize)>,
}

impl Schedule {
    /// The schedule of `body` as wired (its plan must not change afterwards).
    pub fn of(body: &Body) -> Self {
        let slots = SlotKinds::of(body);
        let mut input_at = Vec::with_capacity(body.layouts.len());
        let mut inputs_len = 0;
        for (l, instance) in body.layouts.iter().zip(&body.instances) {
            // The call loop passes bare pointers to buffers of the layout's lengths.
            assert_eq!(
                instance.buffer_lengths(),
                [l.n_inputs, l.n_states, l.n_outputs],
                "instance `{}`: layout and declaration disagree on its buffer lengths",
                l.name
            );
            assert_eq!(
                l.output_slot,
                l.state_slot + l.n_states,
                "instance `{}`",
                l.name
            );
            assert!(
                l.output_slot + l.n_outputs <= body.store_len,
                "instance `{}`",
                l.name
            );
            assert!(
                l.y_offset + l.n_states <= body.n_states,
                "instance `{}`",
                l.name
            );
            input_at.push(u32_of(inputs_len));
            inputs_len += l.n_inputs;
        }
        let passes = body
            .phases
            .iter()
            .map(|plan| PhasePasses::of(body, plan, &slots, &input_at))
            .collect();
        let state_variables = (0..body.variables.len())
            .filter(|&k| matches!(body.variables[k].producer, Producer::State(_)))
            .map(|k| (Arc::from(body.variables[k].name.as_str()), k))
            .collect();
        Schedule {
            passes,
            slots,
            input_at,
            inputs_len,
            state_variables,
        }
    }

    /// The partial evaluation of phase `phase` of `body` (this schedule's body) that computes
    /// the store values `slots`: the nodes producing them and everything those read, directly
    /// or not (a backward walk of the phase's dependency edges), in call order. States and
    /// host variables need no node. Asking again for the same slots returns the same cone.
    pub fn cone(&mut self, body: &Body, phase: usize, slots: &[usize]) -> ConeId {
        let passes = &mut self.passes[phase];
        if let Some(index) = passes.cones.iter().position(|c| c.slots == slots) {
            return ConeId { phase, index };
        }
        let plan = &body.phases[phase];
        let writers = slots
            .iter()
            .filter_map(|&slot| self.slots.writer[slot])
            .filter_map(|node| plan.order.iter().position(|&n| n == node));
        let needed = upstream_of(&plan.sources, writers);
        let nodes: Vec<Node> = plan
            .order
            .iter()
            .zip(&needed)
            .filter(|(n, &needed)| needed && !passes.constants.contains(n))
            .map(|(&n, _)| n)
            .collect();
        let checked = called_instances(&nodes);
        let ops = passes.ops(body, plan, &self.slots, &nodes, None, &self.input_at);
        passes.cones.push(Cone {
            slots: slots.to_vec(),
            ops,
            checked: Checked::of(body, checked),
        });
        ConeId {
            phase,
            index: passes.cones.len() - 1,
        }
    }
}

/// The nodes each pass of one phase runs, in call order, and the instances whose outputs and
/// derivatives it checks for finiteness (enabled ones; the derivative pass only those the
/// derivatives need).
struct PhasePasses {
    all: Vec<Node>,
    derivatives: Vec<Node>,
    /// The stage value each node of `derivatives` gets at a trial stage: with
    /// [`TRIAL_CALL`] for a model with diagnostic outputs in that stage that no node of the
    /// pass reads.
    trial_stages: Vec<u32>,
    rest: Vec<Node>,
    checked_all: Checked,
    checked_derivatives: Checked,
    /// The instances with a node in `rest` (the others' values were checked by the
    /// derivative pass that `rest` completes).
    checked_rest: Checked,
    /// The partial evaluations asked for by [`Evaluator::cone`].
    cones: Vec<Cone>,
    /// The calls of the phase's constant models, in call order: time-invariant models
    /// without states whose inputs are host constants, inherited values or other constant
    /// models' outputs. Only [`Pass::Initialise`], [`Pass::All`] and [`Pass::Constants`] run
    /// them; the other passes read their outputs from the store.
    constants: Vec<Node>,
    checked_constants: Checked,
    /// Every instance's input gather list ([`PhasePlan::gather`]), end to end.
    gather: Vec<u32>,
    /// Per instance: where its list starts in `gather`.
    gather_at: Vec<u32>,
    /// Every accumulator's contributions ([`PhasePlan::sums`]: the store index of each
    /// contribution's first element), end to end.
    sum_terms: Vec<u32>,
    /// Per accumulator: where its contributions start in `sum_terms`.
    sum_at: Vec<u32>,
    ops_all: Vec<Op>,
    ops_derivatives: Vec<Op>,
    /// `derivatives` with the stages of `trial_stages`.
    ops_trial: Vec<Op>,
    ops_rest: Vec<Op>,
    ops_constants: Vec<Op>,
}

/// The nodes that compute a set of store values (what they read, directly or not), in call
/// order, and the instances among them.
struct Cone {
    slots: Vec<usize>,
    ops: Vec<Op>,
    checked: Checked,
}

/// A node of a pass as the call loop runs it: an accumulator, or a call resolved to the
/// offsets it touches. Every offset is checked against the store, the state vector and the
/// arenas when the op is made ([`PhasePasses::ops`]), so the loop indexes without checks.
#[derive(Clone, Copy, Debug)]
enum Op {
    /// Sum an accumulator.
    Sum(SumOp),
    /// Call an instance.
    Call(CallOp),
}

/// One accumulator's sum: `size` values from `slot`, each the sum of the values at the same
/// element of its `n_terms` contributions from `terms_at` in [`PhasePasses::sum_terms`], in
/// their order (from +0).
#[derive(Clone, Copy, Debug)]
struct SumOp {
    slot: u32,
    size: u32,
    terms_at: u32,
    n_terms: u32,
}

/// One `derivatives` call and its input gather.
#[derive(Clone, Copy, Debug)]
struct CallOp {
    /// The instance's hot call (`Body::hot`), valid while the body's instances live.
    hot: HotCall,
    instance: u32,
    /// The stage passed to the model ([`TRIAL_CALL`] set where the pass tells it so).
    stage: u32,
    /// Its stage in the phase's order (`initialise` comes before stage 0).
    node_stage: u32,
    /// Where its store indices start in [`PhasePasses::gather`].
    gather_at: u32,
    /// The input-buffer positions `from..from + gather_len` it gathers outside
    /// [`Pass::Initialise`] (which gathers the whole buffer), `from` the start of its
    /// [`gather_range`]: the range starts at `gather_dst` (`input_at + from`) in the input
    /// arena and at `gather_src` (`gather_at + from`) in [`PhasePasses::gather`].
    gather_len: u32,
    gather_dst: u32,
    gather_src: u32,
    /// Where its input buffer starts in the evaluator's input arena.
    input_at: u32,
    n_inputs: u32,
    /// Store index of its first state; its outputs follow its states.
    state_slot: u32,
    n_states: u32,
    /// Offset of its states in the state vector.
    y_offset: u32,
}

/// The input-buffer positions the call `nodes[k]` (instance `i` at stage `stage`) gathers
/// outside `initialise`: the smallest range holding the inputs it may read (the ports of its
/// stage and earlier, not those read only by `initialise`) but those an earlier call of the
/// same instance in `nodes` gathered whose sources no node between the two calls writes (the
/// buffer still holds them: a two-stage model's stage-0 inputs are not copied again for its
/// stage-1 call, nor its stage-1 inputs for its stage-0 call, when its ports of each stage
/// are contiguous). Positions inside the range it need not gather are gathered anyway, from
/// the store as it is, as every position was before.
fn gather_range(
    body: &Body,
    plan: &PhasePlan,
    slots: &SlotKinds,
    nodes: &[Node],
    k: usize,
) -> Range<usize> {
    let Node::Call(i, _) = nodes[k] else {
        return 0..0;
    };
    let l = &body.layouts[i];
    let wanted = |node_stage: u32| {
        let mut w = vec![false; l.n_inputs];
        for port in l
            .inputs
            .iter()
            .filter(|p| !p.initial && p.stage <= node_stage)
        {
            w[port.offset..port.offset + port.size].fill(true);
        }
        w
    };
    // Per position: the index in `nodes` of the last earlier call that gathered it.
    let mut gathered_at: Vec<Option<usize>> = vec![None; l.n_inputs];
    let mut gather_now = vec![false; l.n_inputs];
    for (j, node) in nodes.iter().enumerate().take(k + 1) {
        let Node::Call(jj, s) = *node else { continue };
        if jj != i {
            continue;
        }
        for (pos, want) in wanted(s).into_iter().enumerate() {
            if !want {
                continue;
            }
            let src = plan.gather[i][pos] as usize;
            let fresh = gathered_at[pos].is_some_and(|at| {
                !slots.writer[src].is_some_and(|w| nodes[at + 1..j].contains(&w))
            });
            if !fresh {
                gathered_at[pos] = Some(j);
                if j == k {
                    gather_now[pos] = true;
                }
            }
        }
    }
    match (
        gather_now.iter().position(|&g| g),
        gather_now.iter().rposition(|&g| g),
    ) {
        (Some(first), Some(last)) => first..last + 1,
        _ => 0..0,
    }
}

/// The instances a pass checks for finiteness, and the store and derivative ranges of their
/// values, joined across small gaps ([`bridged`]): one scan per range, the instances scanned
/// one by one only to name the first non-finite value.
struct Checked {
    instances: Vec<usize>,
    store: Vec<Range<usize>>,
    derivatives: Vec<Range<usize>>,
}

impl Checked {
    fn of(body: &Body, instances: Vec<usize>) -> Self {
        let mut store = Vec::new();
        let mut derivatives = Vec::new();
        for &i in &instances {
            let l = &body.layouts[i];
            for r in &l.finite_outputs {
                push_merged(&mut store, r.clone());
            }
            push_merged(&mut derivatives, l.y_offset..l.y_offset + l.n_states);
        }
        let breakpoints: Vec<usize> = body
            .layouts
            .iter()
            .flat_map(|l| l.breakpoint_slots.iter().copied())
            .collect();
        Checked {
            instances,
            store: bridged(store, &breakpoints),
            derivatives: bridged(derivatives, &[]),
        }
    }

    /// Whether every checked value of `store` and `dydt` is finite.
    fn all_finite(&self, store: &[f64], dydt: &[f64]) -> bool {
        self.store.iter().all(|r| all_finite(&store[r.clone()]))
            && self
                .derivatives
                .iter()
                .all(|r| all_finite(&dydt[r.clone()]))
    }
}

/// [`PhasePasses::trial_stages`] of the derivative pass `nodes` of `plan`: the calls with
/// diagnostic outputs or a breakpoint (read by the host at accepted points only) of their
/// stage are trial calls, unless an instance the state derivatives need reads one of them;
/// without [`PhasePlan::trial_calls`] every call is complete.
fn trial_stages(body: &Body, plan: &PhasePlan, nodes: &[Node]) -> Vec<u32> {
    let plain = |node: &Node| match *node {
        Node::Call(_, stage) => stage,
        Node::Sum(_) => 0,
    };
    if !plan.trial_calls {
        return nodes.iter().map(plain).collect();
    }
    let mut read = vec![false; body.store_len];
    for (gather, _) in plan
        .gather
        .iter()
        .zip(&plan.derivative_models)
        .filter(|(_, &needed)| needed)
    {
        for &slot in gather {
            read[slot as usize] = true;
        }
    }
    nodes
        .iter()
        .map(|node| match *node {
            Node::Call(i, stage) => {
                let ports = &body.layouts[i].decl.ports;
                let mut diagnostic = body
                    .variables
                    .iter()
                    .filter(|v| matches!(v.producer, Producer::Output(k) if k == i))
                    .filter(|v| v.stage == stage)
                    .filter(|v| {
                        ports.iter().any(|p| {
                            p.name == v.port && (p.diagnostic || p.role == PortRole::Breakpoint)
                        })
                    })
                    .peekable();
                let any = diagnostic.peek().is_some();
                let unread = diagnostic.all(|v| !read[v.slot..v.slot + v.size].contains(&true));
                if any && unread {
                    stage | TRIAL_CALL
                } else {
                    stage
                }
            }
            Node::Sum(_) => 0,
        })
        .collect()
}

/// The instances `nodes` call, ascending, each once.
fn called_instances(nodes: &[Node]) -> Vec<usize> {
    let mut called: Vec<usize> = nodes
        .iter()
        .filter_map(|n| match *n {
            Node::Call(i, _) => Some(i),
            Node::Sum(_) => None,
        })
        .collect();
    called.sort_unstable();
    called.dedup();
    called
}

/// The widest gap (values) between two ranges that [`bridged`] scans over: setting up the
/// scan of a range costs about as many instructions as scanning that many values.
const SCAN_GAP: usize = 8;

/// `ranges` sorted, those at most [`SCAN_GAP`] values apart joined unless the gap holds one
/// of `unbridged` (breakpoint slots, `+inf` when there is none): the values of a pass's
/// fast finiteness scan. A gap's values (states, other instances' outputs) could make the
/// scan fail where the pass's own values are finite; the check then names nothing
/// ([`Evaluator::name_non_finite`] looks at the instances' own ranges), so they cost only
/// that search.
fn bridged(mut ranges: Vec<Range<usize>>, unbridged: &[usize]) -> Vec<Range<usize>> {
    ranges.sort_by_key(|r| r.start);
    let mut out: Vec<Range<usize>> = Vec::with_capacity(ranges.len());
    for r in ranges {
        match out.last_mut() {
            Some(last)
                if r.start <= last.end + SCAN_GAP
                    && !unbridged.iter().any(|s| (last.end..r.start).contains(s)) =>
            {
                last.end = last.end.max(r.end)
            }
            _ => out.push(r),
        }
    }
    out
}

/// Append `r` to `ranges`, extending the last one if `r` starts where it ends; empty ranges
/// are dropped.
fn push_merged(ranges: &mut Vec<Range<usize>>, r: Range<usize>) {
    if r.is_empty() {
        return;
    }
    match ranges.last_mut() {
        Some(last) if last.end == r.start => last.end = r.end,
        _ => ranges.push(r),
    }
}

/// A partial evaluation of one phase: the models that compute some store values
/// ([`Evaluator::cone`]), for [`Evaluator::evaluate_cone`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ConeId {
    phase: usize,
    index: usize,
}

impl PhasePasses {
    fn of(body: &Body, plan: &PhasePlan, slots: &SlotKinds, input_at: &[u32]) -> Self {
        let constant = constant_models(body, plan, slots);
        let is_constant = |n: &Node| matches!(*n, Node::Call(i, _) if constant[i]);
        let pick = |needed: bool| -> Vec<Node> {
            plan.order
                .iter()
                .zip(&plan.for_derivatives)
                .filter(|(n, &d)| d == needed && !is_constant(n))
                .map(|(&n, _)| n)
                .collect()
        };
        let enabled = (0..plan.enabled.len()).filter(|&i| plan.enabled[i]);
        let rest = pick(false);
        let checked_rest = called_instances(&rest);
        let derivatives = pick(true);
        let mut gather = Vec::new();
        let mut gather_at = Vec::with_capacity(plan.gather.len());
        for list in &plan.gather {
            gather_at.push(u32_of(gather.len()));
            gather.extend_from_slice(list);
        }
        // The call loop's gather reads the store without bounds checks (`gather_in_store`).
        assert!(
            gather.iter().all(|&slot| (slot as usize) < body.store_len),
            "a gather index outside the store of body `{}`",
            body.name
        );
        assert_eq!(plan.sums.len(), body.accumulators.len());
        let mut sum_terms = Vec::new();
        let mut sum_at = Vec::with_capacity(plan.sums.len());
        for (terms, acc) in plan.sums.iter().zip(&body.accumulators) {
            sum_at.push(u32_of(sum_terms.len()));
            sum_terms.extend(terms.iter().map(|&c| u32_of(c)));
            // The call loop sums without bounds checks.
            assert!(
                acc.slot + acc.size <= body.store_len
                    && terms.iter().all(|&c| c + acc.size <= body.store_len),
                "an accumulator of body `{}` outside its store",
                body.name
            );
        }
        let mut passes = PhasePasses {
            all: plan.order.clone(),
            trial_stages: trial_stages(body, plan, &derivatives),
            derivatives,
            rest,
            checked_rest: Checked::of(body, checked_rest),
            checked_all: Checked::of(body, enabled.clone().collect()),
            checked_derivatives: Checked::of(
                body,
                enabled.filter(|&i| plan.derivative_models[i]).collect(),
            ),
            cones: Vec::new(),
            constants: plan.order.iter().copied().filter(is_constant).collect(),
            checked_constants: Checked::of(
                body,
                (0..constant.len()).filter(|&i| constant[i]).collect(),
            ),
            gather,
            gather_at,
            sum_terms,
            sum_at,
            ops_all: Vec::new(),
            ops_derivatives: Vec::new(),
            ops_trial: Vec::new(),
            ops_rest: Vec::new(),
            ops_constants: Vec::new(),
        };
        passes.ops_all = passes.ops(body, plan, slots, &passes.all, None, input_at);
        passes.ops_derivatives = passes.ops(body, plan, slots, &passes.derivatives, None, input_at);
        passes.ops_trial = passes.ops(
            body,
            plan,
            slots,
            &passes.derivatives,
            Some(&passes.trial_stages),
            input_at,
        );
        passes.ops_rest = passes.ops(body, plan, slots, &passes.rest, None, input_at);
        passes.ops_constants = passes.ops(body, plan, slots, &passes.constants, None, input_at);
        passes
    }

    /// The ops of `nodes`, with the stages `stages` passed to the models where given (one per
    /// node) and each call's own stage otherwise.
    fn ops(
        &self,
        body: &Body,
        plan: &PhasePlan,
        slots: &SlotKinds,
        nodes: &[Node],
        stages: Option<&[u32]>,
        input_at: &[u32],
    ) -> Vec<Op> {
        // The input arena: every instance's buffer, end to end from `input_at`.
        let arena_len: usize = body.layouts.iter().map(|l| l.n_inputs).sum();
        nodes
            .iter()
            .enumerate()
            .map(|(k, node)| match *node {
                Node::Sum(a) => {
                    let acc = &body.accumulators[a];
                    Op::Sum(SumOp {
                        slot: u32_of(acc.slot),
                        size: u32_of(acc.size),
                        terms_at: self.sum_at[a],
                        n_terms: u32_of(plan.sums[a].len()),
                    })
                }
                Node::Call(i, stage) => {
                    let l = &body.layouts[i];
                    // The call loop reads `n_inputs` indices of the list (empty for
                    // instances the phase disables, which no pass calls), and the gathered
                    // range within them.
                    assert_eq!(plan.gather[i].len(), l.n_inputs, "instance `{}`", l.name);
                    let range = gather_range(body, plan, slots, nodes, k);
                    assert!(range.end <= l.n_inputs, "instance `{}`", l.name);
                    // The call loop slices the input arena and the gather list unchecked.
                    assert!(
                        input_at[i] as usize + l.n_inputs <= arena_len
                            && self.gather_at[i] as usize + l.n_inputs <= self.gather.len(),
                        "instance `{}`",
                        l.name
                    );
                    let hot = body.hot[i];
                    // The call hands the model the buffers at the lengths of its layout.
                    assert_eq!(
                        hot.lengths(),
                        [l.n_inputs, l.n_states, l.n_outputs],
                        "instance `{}`",
                        l.name
                    );
                    Op::Call(CallOp {
                        hot,
                        instance: u32_of(i),
                        stage: stages.map_or(stage, |s| s[k]),
                        node_stage: stage,
                        gather_at: self.gather_at[i],
                        gather_len: u32_of(range.len()),
                        gather_dst: input_at[i] + u32_of(range.start),
                        gather_src: self.gather_at[i] + u32_of(range.start),
                        input_at: input_at[i],
                        n_inputs: u32_of(l.n_inputs),
                        state_slot: u32_of(l.state_slot),
                        n_states: u32_of(l.n_states),
                        y_offset: u32_of(l.y_offset),
                    })
                }
            })
            .collect()
    }

    fn ops_of(&self, pass: Pass) -> &[Op] {
        match pass {
            Pass::All | Pass::Initialise => &self.ops_all,
            Pass::Derivatives => &self.ops_derivatives,
            Pass::Trial => &self.ops_trial,
            Pass::Rest => &self.ops_rest,
            Pass::Cone(k) => &self.cones[k].ops,
            Pass::Constants => &self.ops_constants,
        }
    }

    fn checked(&self, pass: Pass) -> &Checked {
        match pass {
            Pass::Derivatives | Pass::Trial => &self.checked_derivatives,
            Pass::Cone(k) => &self.cones[k].checked,
            Pass::Constants => &self.checked_constants,
            Pass::Rest => &self.checked_rest,
            Pass::All | Pass::Initialise => &self.checked_all,
        }
    }
}

impl Evaluator {
    /// Prepare `body` for evaluation (with the schedule built at its preparation, if any).
    pub fn new(mut body: Body) -> Self {
        let n = body.layouts.len();
        let n_states = body.n_states;
        let schedule = body.schedule.take().unwrap_or_else(|| Schedule::of(&body));
        let inputs = vec![0.0; schedule.inputs_len];
        let state_blocks = body
            .layouts
            .iter()
            .filter(|l| l.n_states > 0)
            .map(|l| StateBlock {
                slot: l.state_slot,
                y_offset: l.y_offset,
                len: l.n_states,
            })
            .collect();
        Evaluator {
            state_blocks,
            store: body.initial_store.clone(),
            body,
            inputs,
            phase: 0,
            evaluations: 0,
            initialised: vec![false; n],
            current: false,
            partial: false,
            current_phase: 0,
            last_dydt: vec![0.0; n_states],
            schedule,
            constants_of: None,
        }
    }

    /// The human-readable name of store element `slot` (`motion.velocity_rel_body[2]`), for
    /// messages.
    pub fn slot_name(&self, slot: usize) -> String {
        match self
            .body
            .variables
            .iter()
            .find(|v| slot >= v.slot && slot < v.slot + v.size)
        {
            Some(v) if v.size == 1 => v.name.clone(),
            Some(v) => format!("{}[{}]", v.name, slot - v.slot),
            None => format!("store element {slot}"),
        }
    }

    /// Forget the last evaluation: the store was written directly.
    pub fn invalidate(&mut self) {
        self.current = false;
        self.constants_of = None;
    }

    /// Whether the store holds exactly the evaluation at (t, y) in the current phase, unchanged
    /// since (bitwise the same time and states).
    fn holds(&self, t: f64, y: &[f64]) -> bool {
        self.current
            && self.current_phase == self.phase
            && self.store[SLOT_TIME].to_bits() == t.to_bits()
            && self.holds_states(y)
    }

    /// Whether the store's states are bitwise `y`.
    fn holds_states(&self, y: &[f64]) -> bool {
        self.state_blocks.iter().all(|b| {
            self.store[b.store()]
                .iter()
                .zip(&y[b.y()])
                .all(|(a, b)| a.to_bits() == b.to_bits())
        })
    }

    /// As [`Evaluator::evaluate`], but when the store already holds the evaluation at (t, y)
    /// in this phase and nothing changed it since (the integrator's last stage was evaluated
    /// there: DOPRI5's FSAL stage at the end of an accepted step), only copy its derivatives:
    /// the models are pure functions of their inputs and states in `derivatives`, so
    /// evaluating again would give bitwise the same store. Returns whether it evaluated.
    pub fn evaluate_cached(
        &mut self,
        t: f64,
        y: &[f64],
        dydt: &mut [f64],
    ) -> Result<bool, RunError> {
        if self.holds(t, y) {
            if self.partial {
                // The models the derivatives do not need read only their values and each
                // other's: run them, in call order, on the store as it is.
                self.run_nodes(t, dydt, Pass::Rest)?;
            }
            dydt.copy_from_slice(&self.last_dydt);
            return Ok(false);
        }
        self.evaluate(t, y, dydt)?;
        Ok(true)
    }

    /// The state derivatives at (t, y): only the models they need run (the integrator's trial
    /// stages); the store's other outputs are left as they were. [`Evaluator::evaluate_cached`]
    /// at the same point completes it. When the store already holds the evaluation at (t, y)
    /// (an integrator starting where the host last evaluated: a phase start, a restart at a
    /// breakpoint), its derivatives are copied instead: the models are pure functions of
    /// their inputs and states here, so the evaluation would give the same bits.
    pub fn evaluate_derivatives(
        &mut self,
        t: f64,
        y: &[f64],
        dydt: &mut [f64],
    ) -> Result<(), RunError> {
        if self.stage_pass(t, y, dydt, Pass::Derivatives)? {
            self.last_dydt.copy_from_slice(dydt);
            self.current_phase = self.phase;
            self.current = true;
            self.partial = true;
        }
        Ok(())
    }

    /// [`Evaluator::evaluate_derivatives`] at an integrator's trial stage (a point it will not
    /// keep as a step's end): models with diagnostic outputs that no model the derivatives
    /// need reads are told so and may skip them, so the store does not hold a finished
    /// evaluation afterwards (nothing reuses it).
    pub fn evaluate_trial(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), RunError> {
        self.stage_pass(t, y, dydt, Pass::Trial).map(|_| ())
    }

    /// `pass` (derivatives or trial) at (t, y), or the held evaluation's derivatives copied
    /// when the store holds (t, y); whether it evaluated.
    fn stage_pass(
        &mut self,
        t: f64,
        y: &[f64],
        dydt: &mut [f64],
        pass: Pass,
    ) -> Result<bool, RunError> {
        if self.holds(t, y) {
            dydt.copy_from_slice(&self.last_dydt);
            return Ok(false);
        }
        self.states_to_store(y);
        self.begin_evaluation(t, dydt);
        self.run_nodes(t, dydt, pass)?;
        Ok(true)
    }

    /// The integrator state vector as currently held in the store.
    pub fn states_from_store(&self, y: &mut [f64]) {
        for b in &self.state_blocks {
            y[b.y()].copy_from_slice(&self.store[b.store()]);
        }
    }

    fn states_to_store(&mut self, y: &[f64]) {
        for b in &self.state_blocks {
            self.store[b.store()].copy_from_slice(&y[b.y()]);
        }
    }

    /// The name of integrator state element `k`.
    pub fn state_name(&self, k: usize) -> String {
        for l in &self.body.layouts {
            if k >= l.y_offset && k < l.y_offset + l.n_states {
                return self.slot_name(l.state_slot + (k - l.y_offset));
            }
        }
        format!("state {k}")
    }

    /// Evaluate the models of the current phase at (t, y), writing the state derivatives into
    /// `dydt` (zero for disabled models).
    pub fn evaluate(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), RunError> {
        self.states_to_store(y);
        self.run_order(t, dydt, false)
    }

    /// The instances the current phase's trial stages tell so ([`rts_plugin_api::Io::trial`]):
    /// those with diagnostic outputs that no model the derivatives need reads.
    pub fn trial_calls(&self) -> Vec<&str> {
        let passes = &self.schedule.passes[self.phase];
        let mut names: Vec<&str> = passes
            .derivatives
            .iter()
            .zip(&passes.trial_stages)
            .filter_map(|(n, &stage)| match *n {
                Node::Call(i, _) if stage & TRIAL_CALL != 0 => {
                    Some(self.body.layouts[i].name.as_str())
                }
                _ => None,
            })
            .collect();
        names.dedup();
        names
    }

    /// The body's state variables, in declaration order, with their names.
    pub fn state_variables(&self) -> impl ExactSizeIterator<Item = (&Arc<str>, &Variable)> {
        self.schedule
            .state_variables
            .iter()
            .map(|(name, k)| (name, &self.body.variables[*k]))
    }

    /// The nodes an integrator stage runs in the current phase ([`Evaluator::evaluate_derivatives`]):
    /// those the state derivatives need, without the phase's constant models.
    pub fn stage_nodes(&self) -> &[Node] {
        &self.schedule.passes[self.phase].derivatives
    }

    /// The partial evaluation of the current phase that computes the store values `slots`:
    /// the nodes producing them and everything those read, directly or not (a backward walk
    /// of the phase's dependency edges), in call order. States and host variables need no
    /// node. Asking again for the same slots returns the same cone.
    pub fn cone(&mut self, slots: &[usize]) -> ConeId {
        self.schedule.cone(&self.body, self.phase, slots)
    }

    /// Evaluate only the models of `cone` at (t, y) (the store values it was made for and
    /// what they read; the store's other values are left as they were), checking their
    /// outputs for finiteness. `dydt` is scratch. A cone of another phase than the current
    /// one evaluates every model.
    pub fn evaluate_cone(
        &mut self,
        t: f64,
        y: &[f64],
        dydt: &mut [f64],
        cone: ConeId,
    ) -> Result<(), RunError> {
        if cone.phase != self.phase {
            return self.evaluate(t, y, dydt);
        }
        self.states_to_store(y);
        self.begin_evaluation(t, dydt);
        self.run_nodes(t, dydt, Pass::Cone(cone.index))
    }

    /// Evaluate at the store's current states, first calling `initialise` on every enabled
    /// model that has not been initialised yet (in call order, so that its inputs are computed),
    /// then return the (possibly changed) states in `y`. When no `initialise` changed a
    /// state, that first pass is the evaluation; otherwise the models are evaluated again at
    /// the new states (a model may have read a state before its owner set it).
    pub fn initialise(&mut self, t: f64, y: &mut [f64], dydt: &mut [f64]) -> Result<(), RunError> {
        self.states_from_store(y);
        self.run_order(t, dydt, true)?;
        if self.holds_states(y) {
            self.last_dydt.copy_from_slice(dydt);
            self.current_phase = self.phase;
            self.current = true;
            self.partial = false;
            return Ok(());
        }
        self.states_from_store(y);
        self.evaluate(t, y, dydt)
    }

    /// Count an evaluation at time `t` (s) and set the host variables; the store no longer
    /// holds a finished evaluation and `dydt` starts at zero.
    fn begin_evaluation(&mut self, t: f64, dydt: &mut [f64]) {
        self.current = false;
        self.evaluations += 1;
        self.store[SLOT_TIME] = t;
        self.store[SLOT_PHASE] = self.phase as f64;
        dydt.fill(0.0);
    }

    fn run_order(&mut self, t: f64, dydt: &mut [f64], initialise: bool) -> Result<(), RunError> {
        self.begin_evaluation(t, dydt);
        self.run_nodes(
            t,
            dydt,
            if initialise {
                Pass::Initialise
            } else {
                Pass::All
            },
        )?;
        if !initialise {
            self.last_dydt.copy_from_slice(dydt);
            self.current_phase = self.phase;
            self.current = true;
            self.partial = false;
        }
        Ok(())
    }

    /// Call the nodes of the phase's order that `pass` selects, then check their outputs and
    /// derivatives for finiteness.
    fn run_nodes(&mut self, t: f64, dydt: &mut [f64], pass: Pass) -> Result<(), RunError> {
        match pass {
            Pass::Initialise | Pass::All => self.constants_of = Some(self.phase),
            Pass::Derivatives | Pass::Trial | Pass::Rest | Pass::Cone(_) => {
                if self.constants_of != Some(self.phase) {
                    self.constants_of = Some(self.phase);
                    self.run_nodes(t, dydt, Pass::Constants)?;
                }
            }
            Pass::Constants => {}
        }
        // At a trial stage the values the calls read are checked as they are gathered
        // (`finite_carry` of each): with the derivatives, everything the stage's result
        // depends on. An output no call of the stage reads is checked at the accepted points.
        if pass == Pass::Trial && self.body.phases[self.phase].trial_calls {
            let gathered_carry = self.run_ops::<false, true>(t, dydt, pass)?;
            if !(all_finite_carry(gathered_carry) && all_finite(dydt)) {
                self.name_non_finite_read(t, dydt)?;
            }
        } else {
            if pass == Pass::Initialise {
                self.run_ops::<true, false>(t, dydt, pass)?;
            } else {
                self.run_ops::<false, false>(t, dydt, pass)?;
            }
            self.check_finite(t, dydt, pass)?;
        }
        if pass == Pass::Rest {
            self.partial = false;
        }
        Ok(())
    }

    /// The ops of `pass` (calling `initialise` first where due if `INITIALISE`, gathering
    /// whole input buffers then), without the finiteness check; with `CHECK_GATHERED` the OR
    /// of the gathered values' [`finite_carry`].
    #[inline(always)]
    fn run_ops<const INITIALISE: bool, const CHECK_GATHERED: bool>(
        &mut self,
        t: f64,
        dydt: &mut [f64],
        pass: Pass,
    ) -> Result<u64, RunError> {
        let mut gathered_carry = 0u64;
        let passes = &self.schedule.passes[self.phase];
        assert_eq!(self.store.len(), self.body.store_len);
        assert_eq!(dydt.len(), self.body.n_states);
        assert_eq!(self.inputs.len(), self.schedule.inputs_len);
        for op in passes.ops_of(pass) {
            // By reference: the call's fields are read where they are used, after the
            // gather, not all copied at the start and spilled around it.
            let c = match op {
                &Op::Sum(sum) => {
                    let terms = &passes.sum_terms
                        [sum.terms_at as usize..(sum.terms_at + sum.n_terms) as usize];
                    // SAFETY: every contribution's `size` values and the accumulator's lie in
                    // the body's store (asserted when the passes were built), the store's
                    // length (asserted above).
                    unsafe {
                        sum_in_store(
                            self.store.as_mut_ptr(),
                            sum.slot as usize,
                            sum.size as usize,
                            terms,
                        )
                    };
                    continue;
                }
                Op::Call(c) => c,
            };
            let i = c.instance as usize;
            if INITIALISE {
                let n_inputs = c.n_inputs as usize;
                // SAFETY: the instance's input buffer (`n_inputs` values from `input_at`) lies
                // in the input arena, of the schedule's length (asserted above), and its gather
                // list (`n_inputs` indices from `gather_at`) in `passes.gather` (asserted when
                // the ops were built); every index of `passes.gather` is below the body's
                // store length (asserted when the passes were built), the store's length
                // (asserted above).
                let (buf, from) = unsafe {
                    (
                        self.inputs
                            .get_unchecked_mut(c.input_at as usize..c.input_at as usize + n_inputs),
                        passes
                            .gather
                            .get_unchecked(c.gather_at as usize..c.gather_at as usize + n_inputs),
                    )
                };
                unsafe { gather_in_store(buf, &self.store, from) };
                if c.node_stage == 0 && !self.initialised[i] {
                    self.initialised[i] = true;
                    let l = &self.body.layouts[i];
                    self.body.instances[i]
                        .initialise(instance_buffers(l, t, buf, &mut self.store, dydt))
                        .map_err(|e| model_error(&self.body, i, "initialise", t, e))?;
                }
            } else {
                // SAFETY: as above: the gathered range (`gather_len` values from `gather_dst`
                // in the arena, from `gather_src` in the list) lies within the instance's
                // buffer and list (asserted when the ops were built).
                let (buf, from) = unsafe {
                    let dst = c.gather_dst as usize;
                    let src = c.gather_src as usize;
                    let n = c.gather_len as usize;
                    (
                        self.inputs.get_unchecked_mut(dst..dst + n),
                        passes.gather.get_unchecked(src..src + n),
                    )
                };
                if CHECK_GATHERED {
                    gathered_carry |= unsafe { gather_checked_in_store(buf, &self.store, from) };
                } else {
                    unsafe { gather_in_store(buf, &self.store, from) };
                }
            }
            let store = self.store.as_mut_ptr();
            // SAFETY: the instance's input buffer lies in the arena (above); its states and
            // outputs, `n_states + n_outputs` values from `state_slot`, lie in the store, and
            // its derivatives, `n_states` from `y_offset`, in `dydt` (both checked against the
            // body's lengths when the schedule was built; the lengths asserted above); they
            // are the lengths the hot call hands the model (asserted then too), other
            // instances' blocks are disjoint from them, and the input buffer is in another
            // allocation. The hot call is the instance's own, alive in `self.body`.
            let r = unsafe {
                let inputs = self.inputs.as_ptr().add(c.input_at as usize);
                let states = store.add(c.state_slot as usize);
                let outputs = states.add(c.n_states as usize);
                let derivatives = dydt.as_mut_ptr().add(c.y_offset as usize);
                c.hot.call(t, c.stage, inputs, states, outputs, derivatives)
            };
            r.map_err(|e| model_error(&self.body, i, "derivatives", t, *e))?;
        }
        Ok(gathered_carry)
    }

    #[inline(always)]
    fn check_finite(&self, t: f64, dydt: &[f64], pass: Pass) -> Result<(), RunError> {
        let checked = self.schedule.passes[self.phase].checked(pass);
        if checked.all_finite(&self.store, dydt) {
            return Ok(());
        }
        self.name_non_finite(t, dydt, pass)
    }

    /// The error naming the first non-finite output or derivative of `pass`'s instances, in
    /// call order (`Ok` if there is none).
    #[cold]
    #[inline(never)]
    fn name_non_finite(&self, t: f64, dydt: &[f64], pass: Pass) -> Result<(), RunError> {
        let checked = self.schedule.passes[self.phase].checked(pass);
        for &i in &checked.instances {
            let l = &self.body.layouts[i];
            let derivatives = l.y_offset..l.y_offset + l.n_states;
            if l.finite_outputs
                .iter()
                .all(|r| all_finite(&self.store[r.clone()]))
                && all_finite(&dydt[derivatives])
            {
                continue;
            }
            for s in l.finite_outputs.iter().flat_map(|r| r.clone()) {
                if !self.store[s].is_finite() {
                    return Err(self.non_finite(&self.slot_name(s), self.store[s], t, ""));
                }
            }
            for k in 0..l.n_states {
                let d = dydt[l.y_offset + k];
                if !d.is_finite() {
                    let name = &self.slot_name(l.state_slot + k);
                    return Err(self.non_finite(name, d, t, " (its time derivative)"));
                }
            }
        }
        Ok(())
    }

    /// The error of a trial stage whose gathered values or derivatives are not all finite:
    /// the first non-finite output or derivative of the derivative pass's instances, as
    /// [`Evaluator::name_non_finite`] names it, else the first non-finite value a call read (a
    /// state or an earlier value).
    #[cold]
    #[inline(never)]
    fn name_non_finite_read(&self, t: f64, dydt: &[f64]) -> Result<(), RunError> {
        self.name_non_finite(t, dydt, Pass::Derivatives)?;
        let passes = &self.schedule.passes[self.phase];
        for op in passes.ops_of(Pass::Trial) {
            let Op::Call(c) = *op else { continue };
            let from = &passes.gather[c.gather_src as usize..][..c.gather_len as usize];
            for &slot in from {
                let v = self.store[slot as usize];
                if !v.is_finite() {
                    let reader = &self.body.layouts[c.instance as usize].name;
                    let context = format!(" (read by `{reader}`)");
                    return Err(self.non_finite(&self.slot_name(slot as usize), v, t, &context));
                }
            }
        }
        Ok(())
    }

    fn non_finite(&self, name: &str, value: f64, t: f64, context: &str) -> RunError {
        RunError::NonFinite {
            body: self.body.name.clone(),
            variable: name.to_string(),
            value,
            time: t,
            context: context.to_string(),
        }
    }

    /// The earliest breakpoint after `t` (s) that the enabled models declare, read from the
    /// store (`+inf` when none): the store must hold the evaluation at `t`. A NaN breakpoint is
    /// an error naming the port.
    pub fn next_breakpoint(&self, t: f64) -> Result<f64, RunError> {
        let plan = &self.body.phases[self.phase];
        let mut next = f64::INFINITY;
        for (l, &enabled) in self.body.layouts.iter().zip(&plan.enabled) {
            if !enabled {
                continue;
            }
            for &slot in &l.breakpoint_slots {
                let b = self.store[slot];
                if b.is_nan() {
                    return Err(self.non_finite(&self.slot_name(slot), b, t, ""));
                }
                if b > t && b < next {
                    next = b;
                }
            }
        }
        Ok(next)
    }

    /// Call `step_accepted` on every enabled model that declared it, at the store's current
    /// values. Returns whether one of them may have changed its outputs (the store must then
    /// be evaluated again before it is read); otherwise the store still holds the evaluation.
    pub fn step_accepted(&mut self, t: f64, dydt: &mut [f64]) -> Result<bool, RunError> {
        let plan = &self.body.phases[self.phase];
        let mut called = false;
        let mut changes = false;
        for (l, &enabled) in self.body.layouts.iter().zip(&plan.enabled) {
            match l.decl.step_accepted {
                StepAccepted::Unused => {}
                _ if !enabled => {}
                StepAccepted::Observes => called = true,
                StepAccepted::ChangesOutputs => {
                    called = true;
                    changes = true;
                }
            }
        }
        if !called {
            return Ok(false);
        }
        let current = self.current;
        self.for_each_enabled(
            t,
            dydt,
            "step_accepted",
            |d| d.step_accepted != StepAccepted::Unused,
            |inst, b| inst.step_accepted(b.0),
        )?;
        self.current = current && !changes;
        if changes {
            self.constants_of = None;
        }
        Ok(changes)
    }

    /// Call `on_event` on every enabled model.
    pub fn on_event(&mut self, t: f64, event: &str, dydt: &mut [f64]) -> Result<(), RunError> {
        self.constants_of = None;
        self.for_each_enabled(
            t,
            dydt,
            "on_event",
            |_| true,
            |inst, b| inst.on_event(event, b.0),
        )
    }

    /// Call `discrete_update` on the instances in `due` (enabled ones only).
    pub fn discrete_update(
        &mut self,
        t: f64,
        due: &[usize],
        dydt: &mut [f64],
    ) -> Result<(), RunError> {
        self.constants_of = None;
        self.for_each_enabled(
            t,
            dydt,
            "discrete_update",
            |_| true,
            |inst, b| {
                if due.contains(&b.1) {
                    inst.discrete_update(b.0)
                } else {
                    Ok(())
                }
            },
        )
    }

    fn for_each_enabled(
        &mut self,
        t: f64,
        dydt: &mut [f64],
        call: &'static str,
        select: fn(&Declaration) -> bool,
        mut f: impl FnMut(
            &mut dyn rts_plugin_api::instance::Instance,
            (Buffers<'_>, usize),
        ) -> Result<(), rts_plugin_api::ModelError>,
    ) -> Result<(), RunError> {
        self.current = false;
        let plan = &self.body.phases[self.phase];
        for i in 0..self.body.layouts.len() {
            let l = &self.body.layouts[i];
            if !plan.enabled[i] || !select(&l.decl) {
                continue;
            }
            let buf = &mut self.inputs[self.schedule.input_at[i] as usize..][..l.n_inputs];
            gather(buf, &self.store, &plan.gather[i]);
            let r = f(
                &mut *self.body.instances[i],
                (instance_buffers(l, t, buf, &mut self.store, dydt), i),
            );
            if let Err(error) = r {
                return Err(RunError::Model {
                    body: self.body.name.clone(),
                    instance: l.name.clone(),
                    call,
                    time: t,
                    error,
                });
            }
        }
        Ok(())
    }
}

/// Copy the gathered inputs `buf[k] = store[from[k]]`.
#[inline]
fn gather(buf: &mut [f64], store: &[f64], from: &[u32]) {
    for (dst, &src) in buf.iter_mut().zip(from) {
        *dst = store[src as usize];
    }
}

/// Sum the accumulator of `size` values at `slot` of `store`: each element the sum from +0 of
/// the same element of the contributions at `terms`, in their order (two and three terms, most
/// accumulators, without the inner loop).
///
/// # Safety
/// Every contribution's `size` values and the accumulator's lie in `store`.
#[inline(always)]
unsafe fn sum_in_store(store: *mut f64, slot: usize, size: usize, terms: &[u32]) {
    // SAFETY: the caller's.
    let value = |c: u32, e: usize| unsafe { *store.add(c as usize + e) };
    let acc = |e: usize| unsafe { store.add(slot + e) };
    // SAFETY (the writes): the caller's.
    unsafe {
        match *terms {
            [a, b] => {
                for e in 0..size {
                    *acc(e) = 0.0 + value(a, e) + value(b, e);
                }
            }
            [a, b, c] => {
                for e in 0..size {
                    *acc(e) = 0.0 + value(a, e) + value(b, e) + value(c, e);
                }
            }
            _ => {
                for e in 0..size {
                    let mut s = 0.0;
                    for &c in terms {
                        s += value(c, e);
                    }
                    *acc(e) = s;
                }
            }
        }
    }
}

/// [`gather`] without the bounds checks (the call loop's: some 60 to 90 values per derivative
/// evaluation in a few values per call, where the checks and the iterators' setup cost as
/// much as the copies).
///
/// # Safety
/// `buf` and `from` must have the same length and every index of `from` must be below
/// `store.len()`.
#[inline]
unsafe fn gather_in_store(buf: &mut [f64], store: &[f64], from: &[u32]) {
    debug_assert_eq!(buf.len(), from.len());
    let (dst, src, values) = (buf.as_mut_ptr(), from.as_ptr(), store.as_ptr());
    for k in 0..buf.len() {
        // SAFETY: the caller's.
        unsafe {
            let slot = *src.add(k) as usize;
            debug_assert!(slot < store.len());
            *dst.add(k) = *values.add(slot);
        }
    }
}

/// [`gather_in_store`], returning the gathered values' exponent carry (see
/// [`all_finite_carry`]).
///
/// # Safety
/// As [`gather_in_store`].
#[inline]
unsafe fn gather_checked_in_store(buf: &mut [f64], store: &[f64], from: &[u32]) -> u64 {
    debug_assert_eq!(buf.len(), from.len());
    // Copied as bits, in integer registers where the carry is formed.
    let dst = buf.as_mut_ptr() as *mut u64;
    let (src, values) = (from.as_ptr(), store.as_ptr() as *const u64);
    let mut carry = 0u64;
    for k in 0..buf.len() {
        // SAFETY: the caller's; f64 and u64 have the same size and alignment.
        unsafe {
            let slot = *src.add(k) as usize;
            debug_assert!(slot < store.len());
            let bits = *values.add(slot);
            *dst.add(k) = bits;
            carry |= finite_carry_of_bits(bits);
        }
    }
    carry
}

/// The buffers of a checked call (stage 0) of the instance of layout `l` at `time` (s): its
/// gathered `inputs`, its states and outputs in `store`, its derivatives in `dydt`.
fn instance_buffers<'a>(
    l: &InstanceLayout,
    time: f64,
    inputs: &'a [f64],
    store: &'a mut [f64],
    dydt: &'a mut [f64],
) -> Buffers<'a> {
    let (states, outputs) =
        store[l.state_slot..l.output_slot + l.n_outputs].split_at_mut(l.n_states);
    Buffers {
        time,
        stage: 0,
        inputs,
        states,
        outputs,
        derivatives: &mut dydt[l.y_offset..l.y_offset + l.n_states],
    }
}

/// The error of `call` of instance `instance` of `body` at `time` (s).
fn model_error(
    body: &Body,
    instance: usize,
    call: &'static str,
    time: f64,
    error: rts_plugin_api::ModelError,
) -> RunError {
    RunError::Model {
        body: body.name.clone(),
        instance: body.layouts[instance].name.clone(),
        call,
        time,
        error,
    }
}

/// `n` as a `u32` offset of the schedule (stores, state vectors and arenas are far smaller).
fn u32_of(n: usize) -> u32 {
    u32::try_from(n).expect("a store, state vector or arena beyond 2^32 values")
}

/// Whether every value is finite: a branch-free scan of the exponent bits (a value is
/// non-finite when its exponent is all ones), which the compiler vectorises.
#[inline]
fn all_finite(values: &[f64]) -> bool {
    all_finite_carry(values.iter().fold(0, |carry, &v| carry | finite_carry(v)))
}

/// `v`'s exponent field plus one: it carries into the sign bit only from all ones, so the
/// OR of these over values has its sign bit clear exactly when every value is finite.
#[inline(always)]
fn finite_carry(v: f64) -> u64 {
    finite_carry_of_bits(v.to_bits())
}

/// [`finite_carry`] of a value's bits.
#[inline(always)]
fn finite_carry_of_bits(bits: u64) -> u64 {
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    const EXPONENT_ONE: u64 = 0x0010_0000_0000_0000;
    (bits & EXPONENT) + EXPONENT_ONE
}

/// Whether the OR of [`finite_carry`] over values says they are all finite.
#[inline(always)]
fn all_finite_carry(carry: u64) -> bool {
    carry >> 63 == 0
}

#[cfg(test)]
mod tests {
    use super::just_before;

    /// The first body of a flight model of the repository, wired with the model crates linked.
    fn wired(relative: &str) -> super::Evaluator {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        wired_model(crate::config::load(&root.join(relative)).expect("flight model"))
    }

    fn wired_model(flight: crate::config::LoadedFlightModel) -> super::Evaluator {
        let mut registry = crate::loader::Registry::new();
        for lib in [
            &rts_environment::LIBRARY,
            &rts_mass::LIBRARY,
            &rts_aerodynamics::LIBRARY,
            &rts_dynamics::LIBRARY,
            &rts_auxiliary::LIBRARY,
            &rts_propulsion::LIBRARY,
            &rts_testkit::LIBRARY,
        ] {
            registry.push(crate::loader::LoadedLibrary::linked(lib));
        }
        let prepared = crate::run::prepare(flight, registry).expect("wiring");
        let (body, _) = prepared.bodies.into_iter().next().expect("a body");
        super::Evaluator::new(body)
    }

    /// The motor's breakpoint (the next corner of its thrust curve) is read by the host at
    /// accepted points only: on VSB-30's rail the motor's call is a trial call at the inner
    /// stages, as the launch models' (diagnostic ECI outputs), while the models without
    /// diagnostics or breakpoint are complete. tests/stage_models.rs flies VSB-30 bitwise as
    /// with every model complete at every stage (a stale breakpoint would let steps cross
    /// the curve's corners).
    #[test]
    fn breakpoints_are_left_to_complete_calls() {
        let ev = wired("flight-models/vsb30/vsb30.json");
        let told = ev.trial_calls();
        assert!(told.contains(&"s31"), "{told:?}");
        assert!(told.contains(&"rail"), "{told:?}");
        assert!(!told.contains(&"mass"), "{told:?}");
    }

    /// A trial stage checks the values its calls read: a NaN state read by `lim`, whose
    /// f64::max drops it (so every output and derivative is finite), is an error naming the
    /// state and its reader. (Checking only what the models write let it through.)
    #[test]
    fn a_trial_stage_reports_a_non_finite_value_a_model_reads() {
        let text = r#"{
            "name": "a NaN read and dropped",
            "plugins": ["testkit"],
            "earth": {"semi_major_axis": 6378137.0, "flattening": 0.0, "gm": 3.986e14,
                      "j2": 0.0, "rotation_rate": 0.0},
            "integrator": {"method": "dopri5", "rtol": 1e-6},
            "models": {
                "c": {"kind": "constant", "params": {"value": 1.0, "name": "rate"}},
                "a": {"kind": "integral"},
                "lim": {"kind": "floor", "params": {"input_name": "x", "unit": "1*s"}},
                "b": {"kind": "integral", "params": {"input_name": "limited", "unit": "1*s"}}
            },
            "connect": {"lim.x": "a.x"},
            "phases": [{"name": "p", "until": {"time": 1.0}}]
        }"#;
        let path = std::path::Path::new("nan_read.json");
        let mut ev = wired_model(crate::config::parse(path, text).expect("flight model"));
        let n = ev.body.n_states;
        let (mut y, mut dydt) = (vec![0.0; n], vec![0.0; n]);
        ev.states_from_store(&mut y);
        ev.initialise(0.0, &mut y, &mut dydt).expect("initialise");
        ev.evaluate_trial(0.1, &y, &mut dydt)
            .expect("a finite trial stage");
        let a = (0..n)
            .find(|&k| ev.state_name(k) == "a.x")
            .expect("state a.x");
        y[a] = f64::NAN;
        let e = ev.evaluate_trial(0.2, &y, &mut dydt).unwrap_err();
        assert!(dydt.iter().all(|d| d.is_finite()), "{dydt:?}");
        assert_eq!(
            e.to_string(),
            "t = 0.2 s, body `vehicle`: `a.x` is not finite (NaN) (read by `lim`)"
        );
    }

    #[test]
    fn sums_add_each_element_from_zero_in_the_terms_order() {
        use super::sum_in_store;
        // Element e of term k is values[(k + e) % 9]: where the order and the +0 start show
        // (1 + 1e16 - 1e16 is 0 in this order, 1 in another; -0s sum to +0 from +0).
        let values = [1.0, 1e16, -1e16, -0.0, -0.0, -0.0, 0.5, 2.5, 3.0];
        for n_terms in 0..=5 {
            for size in [1, 3, 9] {
                let terms: Vec<u32> = (0..n_terms).map(|k| (k * 9) as u32).collect();
                let mut store: Vec<f64> = (0..n_terms * 9 + 9)
                    .map(|k| values[(k / 9 + k % 9) % values.len()])
                    .collect();
                let slot = n_terms * 9;
                let want: Vec<f64> = (0..size)
                    .map(|e| {
                        let mut s = 0.0;
                        for &c in &terms {
                            s += store[c as usize + e];
                        }
                        s
                    })
                    .collect();
                // SAFETY: every term's 9 values and the accumulator's lie in the store.
                unsafe { sum_in_store(store.as_mut_ptr(), slot, size, &terms) };
                let got = &store[slot..slot + size];
                assert!(
                    got.iter()
                        .zip(&want)
                        .all(|(g, w)| g.to_bits() == w.to_bits()),
                    "{n_terms} terms of size {size}: {got:?}, want {want:?}"
                );
            }
        }
    }

    #[test]
    fn bridged_sorts_and_joins_ranges_across_small_gaps() {
        use super::{bridged, SCAN_GAP};
        let g = SCAN_GAP;
        assert_eq!(
            bridged(vec![5 + 2 * g..6 + 2 * g, 0..2, 3 + g..4 + g, 1..3], &[]),
            vec![0..4 + g, 5 + 2 * g..6 + 2 * g]
        );
        assert_eq!(
            bridged(vec![0..2, 3..4, 6..7], &[5]),
            vec![0..4, 6..7],
            "a breakpoint slot in a gap"
        );
        assert_eq!(bridged(vec![], &[]), vec![]);
    }

    /// A bridged gap's value is scanned but is not the pass's: on VSB-30's rail a NaN in the
    /// gap between two of the derivative pass's store ranges (the rail's states) fails the
    /// fast scan, and the check then finds every value of the pass finite.
    #[test]
    fn a_non_finite_value_in_a_bridged_gap_is_not_an_error_of_the_check() {
        let mut ev = wired("flight-models/vsb30/vsb30.json");
        let n = ev.body.n_states;
        let (mut y, mut dydt) = (vec![0.0; n], vec![0.0; n]);
        ev.states_from_store(&mut y);
        ev.initialise(0.0, &mut y, &mut dydt).expect("initialise");
        let checked = &ev.schedule.passes[0].checked_derivatives;
        let own = |slot: usize| {
            checked.instances.iter().any(|&i| {
                let l = &ev.body.layouts[i];
                l.finite_outputs.iter().any(|r| r.contains(&slot))
            })
        };
        let gap = checked
            .store
            .iter()
            .flat_map(|r| r.clone())
            .find(|&s| !own(s))
            .expect("a bridged gap");
        ev.check_finite(0.0, &dydt, super::Pass::Derivatives)
            .expect("finite");
        ev.store[gap] = f64::NAN;
        assert!(!checked.all_finite(&ev.store, &dydt), "the gap is scanned");
        ev.check_finite(0.0, &dydt, super::Pass::Derivatives)
            .expect("the pass's own values are finite");
    }

    /// The input-buffer positions `range` covers.
    fn positions(range: std::ops::Range<usize>) -> Vec<usize> {
        range.collect()
    }

    /// In both phases of VSB-30's first body (the rail, the first burn), every call of the
    /// derivative pass gathers exactly the inputs of its own stage (contiguous in these
    /// models, so the gathered range is exactly them): a two-stage model's
    /// stage-1 inputs not at its stage-0 call, its stage-0 inputs not again at its stage-1
    /// call, and no input read only by `initialise`. If a node between the two calls wrote
    /// the source of a stage-0 input (it cannot in a wired order: the ordering puts its writer
    /// before the stage-0 call), the stage-1 call would gather that position again.
    #[test]
    fn calls_gather_the_inputs_of_their_stage_once_per_pass() {
        use super::{gather_range, Node};
        let ev = wired("flight-models/vsb30/vsb30.json");
        let body = &ev.body;
        let slots = &ev.schedule.slots;
        let mut two_stage = 0;
        for (plan, passes) in body.phases.iter().zip(&ev.schedule.passes) {
            let nodes = &passes.derivatives;
            for (k, node) in nodes.iter().enumerate() {
                let Node::Call(i, stage) = *node else {
                    continue;
                };
                let l = &body.layouts[i];
                let earlier = nodes[..k]
                    .iter()
                    .filter_map(|n| match *n {
                        Node::Call(j, s) if j == i => Some(s),
                        _ => None,
                    })
                    .max();
                let mut want: Vec<usize> = l
                    .inputs
                    .iter()
                    .filter(|p| !p.initial && p.stage <= stage)
                    .filter(|p| earlier.is_none_or(|e| p.stage > e))
                    .flat_map(|p| p.offset..p.offset + p.size)
                    .collect();
                want.sort_unstable();
                let got = positions(gather_range(body, plan, slots, nodes, k));
                assert_eq!(got, want, "{} at stage {stage}", l.name);
                if earlier.is_none() {
                    continue;
                }
                two_stage += 1;
                // A node between the two calls said to write a stage-0 input's source (in
                // the wired bodies those are states and host variables, which no node
                // writes): the stage-1 call gathers that position again.
                let p0 = l
                    .inputs
                    .iter()
                    .find(|p| !p.initial && p.stage == 0)
                    .expect("a stage-0 input");
                let first = nodes.iter().position(|n| *n == Node::Call(i, 0)).unwrap();
                assert!(first + 1 < k, "{}: no node between its calls", l.name);
                let mut writer = slots.writer.clone();
                writer[plan.gather[i][p0.offset] as usize] = Some(nodes[first + 1]);
                let rewired = super::SlotKinds {
                    fixed: slots.fixed.clone(),
                    writer,
                };
                let regathered = positions(gather_range(body, plan, &rewired, nodes, k));
                assert!(
                    regathered.contains(&p0.offset),
                    "{}: {regathered:?}",
                    l.name
                );
            }
        }
        assert!(
            two_stage >= 2,
            "rail and motion are called twice in their phases"
        );
    }

    #[test]
    fn all_finite_tells_every_non_finite_value_from_every_finite_one() {
        use super::all_finite;
        let finite = [
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            1.0,
            -1.0,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
        ];
        assert!(all_finite(&finite));
        assert!(all_finite(&[]));
        for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN, -f64::NAN] {
            for at in 0..=finite.len() {
                let mut values = finite.to_vec();
                values.insert(at, bad);
                assert!(!all_finite(&values), "{bad} at {at}");
            }
        }
        // Every exponent below all ones, with the mantissa's and sign's extremes.
        for exponent in 0..0x7ffu64 {
            for tail in [0, 1, 0x000f_ffff_ffff_ffff, 1 << 63] {
                let v = f64::from_bits(exponent << 52 | tail);
                assert!(all_finite(&[v]), "{v:e}");
            }
        }
    }

    #[test]
    fn just_before_is_the_next_float_down() {
        for t in [0.3, 1.0, 1e6, -2.5, 5e-324, -5e-324] {
            let b = just_before(t);
            assert!(b < t, "{b} !< {t}");
            // nothing between them: the midpoint rounds to one of the two
            let m = b + (t - b) / 2.0;
            assert!(m == b || m == t, "{t}");
        }
        assert!(just_before(0.0) < 0.0);
    }
}

/// Which nodes of a phase's order an evaluation runs.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Pass {
    /// Every node, calling `initialise` on models not yet initialised.
    Initialise,
    /// Every node.
    All,
    /// The nodes the state derivatives need.
    Derivatives,
    /// Those nodes at a trial stage: a model with diagnostic outputs no node of the pass reads
    /// is told so ([`PhasePasses::trial_stages`]). It checks the values its calls gather and
    /// the derivatives, not the outputs no call reads (checked at the accepted points); with
    /// `stage_models` = `all` (no trial calls) it checks as [`Pass::Derivatives`].
    Trial,
    /// The others, after a [`Pass::Derivatives`] at the same point.
    Rest,
    /// The nodes of a cone of the phase, by index.
    Cone(usize),
    /// The phase's constant models: before the first [`Pass::Derivatives`], [`Pass::Rest`] or
    /// [`Pass::Cone`] after something may have changed them.
    Constants,
}

/// What each store slot holds: for the cones (who writes it) and the constant models (whether
/// it can change).
struct SlotKinds {
    /// Fixed for the whole flight of the body once it starts: the host's constants (not
    /// `sim.time`, `sim.phase`) and the values inherited at the separation event.
    fixed: Vec<bool>,
    /// The node that writes it (none for states and host variables).
    writer: Vec<Option<Node>>,
}

impl SlotKinds {
    fn of(body: &Body) -> Self {
        let n = body.initial_store.len();
        let mut kinds = SlotKinds {
            fixed: vec![false; n],
            writer: vec![None; n],
        };
        for v in &body.variables {
            let slots = v.slot..v.slot + v.size;
            let writer = match v.producer {
                Producer::Output(i) => Some(Node::Call(i, v.stage)),
                Producer::Sum(a) => Some(Node::Sum(a)),
                Producer::State(_) | Producer::Host | Producer::Inherited(_) => None,
            };
            kinds.writer[slots.clone()].fill(writer);
            let fixed = match v.producer {
                Producer::Host => v.slot != SLOT_TIME && v.slot != SLOT_PHASE,
                Producer::Inherited(_) => true,
                Producer::Output(_) | Producer::State(_) | Producer::Sum(_) => false,
            };
            kinds.fixed[slots].fill(fixed);
        }
        kinds
    }
}

/// The instances of a phase whose outputs cannot change within it unless an event or a
/// discrete update changes a model: enabled, declared time-invariant, without states, and
/// every input (but those read only by `initialise`) fixed or an output of such a model.
fn constant_models(body: &Body, plan: &PhasePlan, slots: &SlotKinds) -> Vec<bool> {
    let mut constant: Vec<bool> = body
        .layouts
        .iter()
        .zip(&plan.enabled)
        .map(|(l, &enabled)| {
            plan.fold_constants && enabled && l.decl.time_invariant && l.n_states == 0
        })
        .collect();
    loop {
        let mut changed = false;
        for (i, l) in body.layouts.iter().enumerate() {
            if !constant[i] {
                continue;
            }
            let varies = l
                .inputs
                .iter()
                .filter(|ip| !ip.initial)
                .flat_map(|ip| ip.offset..ip.offset + ip.size)
                .any(|k| {
                    let src = plan.gather[i][k] as usize;
                    let from_constant =
                        matches!(slots.writer[src], Some(Node::Call(j, _)) if constant[j]);
                    !slots.fixed[src] && !from_constant
                });
            if varies {
                constant[i] = false;
                changed = true;
            }
        }
        if !changed {
            return constant;
        }
    }
}

/// The evaluator seen by the integrator.
pub struct System<'a> {
    /// The evaluator.
    pub evaluator: &'a mut Evaluator,
    /// A breakpoint the step ends on (s; `+inf` when none): the stages at it are evaluated
    /// at the float just before it, so that they see the models' values on the left of a
    /// jump (the models interpolate right-continuously); the step after it restarts there.
    pub breakpoint: f64,
}

impl<'a> System<'a> {
    /// The integrator's view of `evaluator`, with no breakpoint ahead.
    pub fn new(evaluator: &'a mut Evaluator) -> Self {
        System {
            evaluator,
            breakpoint: f64::INFINITY,
        }
    }
}

/// The largest float below `t` (finite `t`).
pub fn just_before(t: f64) -> f64 {
    if t > 0.0 {
        f64::from_bits(t.to_bits() - 1)
    } else if t < 0.0 {
        f64::from_bits(t.to_bits() + 1)
    } else {
        -f64::from_bits(1)
    }
}

impl System<'_> {
    /// The evaluation time: just before the breakpoint from it on (the right-hand side of the
    /// step that ends there).
    fn time(&self, t: f64) -> f64 {
        if t >= self.breakpoint {
            just_before(self.breakpoint)
        } else {
            t
        }
    }
}

/// How an evaluation's error reaches the integrator: non-finite values and domain errors
/// reject the step, everything else stops the run.
fn rhs_error(e: RunError) -> RhsError<RunError> {
    match &e {
        RunError::NonFinite { .. } => RhsError::NonFinite(e),
        RunError::Model { error, .. } if error.kind == ErrorKind::Domain => RhsError::NonFinite(e),
        _ => RhsError::Fatal(e),
    }
}

impl OdeSystem for System<'_> {
    type Error = RunError;

    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), RhsError<RunError>> {
        let t = self.time(t);
        self.evaluator
            .evaluate_derivatives(t, y, dydt)
            .map_err(rhs_error)
    }

    fn rhs_trial(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), RhsError<RunError>> {
        let t = self.time(t);
        self.evaluator.evaluate_trial(t, y, dydt).map_err(rhs_error)
    }
}
