//! One step of one agent, in the phases of §15.5: desired point → controller → event triggers
//! → fault and saturation → the frame observers see → plant integration → divergence checks.
//! Each phase reads the step's shared [`StepContext`] and writes only the agent's own data.

use super::issue::{Issue, IssueKind, Signal};
use super::{AgentFold, AgentFrame, LumpedDisturbance};
use echelon_control::controller::{ControlInput, ControlOutput};
use echelon_control::guidance::{PlanarPose, StepHints, TargetPoint};
use echelon_control::lanes::{pack, LaneController, LaneVector, LANES};
use echelon_control::law::AgentController;
use echelon_control::relane::LaneSplit;
use echelon_control::trigger::{EventTrigger, TriggerDecision, TriggerLanes, TriggerParams};
use echelon_lanes::{relane, Isa, Lane, LaneKernel, Lanes8, Real};
use echelon_model::fault::{ChannelFault, FaultParams};
use echelon_model::formation::DesiredMotion;
use echelon_model::network::{Channel, CommandLine, Snapshot};
use echelon_model::plant::{rk4_step_with, ChannelDisturbance, Plant, PlantInput, PointMassState};
use echelon_model::reference::ReferenceState;
use echelon_scenario::scenario::{ActuatorLimits, DivergenceLimits};

/// Whose state gives an agent's desired point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum TargetSource {
    /// The reference trajectory itself (virtual leader, or the controlled leader's own target).
    Reference,
    /// Another simulated agent, by index into the agents.
    Agent(usize),
}

/// Which actuator fault acts on an agent.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum FaultSlot {
    /// None (the controlled leader).
    None,
    /// The scenario's `fault`, whose onset profiles are evaluated once per step.
    Shared,
    /// The follower's own fault.
    Own(Box<FaultParams>),
}

/// Everything of one agent that changes during a run, except its planar state (which the
/// engine holds, so that every agent reads the swarm's states at t_k).
pub(super) struct Agent {
    pub(super) id: usize,
    pub(super) is_follower: bool,
    pub(super) plant: Box<dyn Plant>,
    /// The event triggers in the exact arithmetic (in the fast one, its group's
    /// [`GroupTriggers`]).
    pub(super) yaw_trigger: EventTrigger,
    pub(super) thrust_trigger: EventTrigger,
    pub(super) fault: FaultSlot,
    pub(super) source: TargetSource,
    pub(super) offset: [f64; 2],
    /// The network edge into this agent from its source (none: the paper's perfect network).
    pub(super) link: Option<Box<Channel>>,
    /// The channel from its held commands to its actuators (none: immediate).
    pub(super) command_line: Option<Box<CommandLine>>,
}

/// The event triggers (yaw, thrust) of `LANES` consecutive agents in the fast arithmetic, agent
/// `LANES·g + l` in lane l of group g: the held values and thresholds of a group are arrays,
/// whose events are decided in one vector pass. (The exact arithmetic keeps each agent's in
/// its [`Agent`]: there the groups measured 1.02–1.09× the time for 1 % fewer instructions;
/// docs/performance.md, "Triggers in groups".)
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct GroupTriggers {
    pub(super) yaw: TriggerLanes,
    pub(super) thrust: TriggerLanes,
}

/// Disturbance samples of one step for the RK4 stages (t, t + h/2, t + h).
#[derive(Debug, Clone, Copy)]
pub(super) struct StepDisturbances {
    pub(super) follower: [ChannelDisturbance; 3],
    pub(super) leader: [ChannelDisturbance; 3],
}

impl StepDisturbances {
    fn for_agent(&self, is_follower: bool) -> &[ChannelDisturbance; 3] {
        if is_follower {
            &self.follower
        } else {
            &self.leader
        }
    }
}

/// The scenario's fault onset profiles p(t − t_f) at t_k, shared by every follower using it.
#[derive(Debug, Clone, Copy)]
pub(super) struct SharedFault<'a> {
    pub(super) params: &'a FaultParams,
    pub(super) thrust: f64,
    pub(super) torque: f64,
}

/// What every agent reads in one step. Shared by reference between threads: nothing in it is
/// written while agents are stepped.
pub(super) struct StepContext<'a> {
    pub(super) k: u64,
    pub(super) t: f64,
    pub(super) h: f64,
    pub(super) is_final: bool,
    pub(super) reference: ReferenceState,
    pub(super) disturbances: StepDisturbances,
    pub(super) fault: SharedFault<'a>,
    /// States of every agent at t_k.
    pub(super) states: &'a [PointMassState],
    /// (sin ψ, cos ψ) of every agent at t_k.
    pub(super) trig: &'a [(f64, f64)],
    /// How the desired point of a follower tracking another agent moves.
    pub(super) desired_motion: DesiredMotion,
    /// Guidance values shared by every agent tracking the reference: its course's sin and cos
    /// and the bounds; agents tracking another agent take that agent's `trig` instead.
    pub(super) reference_hints: StepHints,
    pub(super) yaw_params: &'a TriggerParams,
    pub(super) thrust_params: &'a TriggerParams,
    pub(super) actuator: &'a ActuatorLimits,
    pub(super) limits: &'a DivergenceLimits,
    /// Whether the run computes in the fast arithmetic.
    pub(super) fast: bool,
    /// Whether the fast arithmetic also integrates the plants `LANES` agents at a time (every
    /// agent flies the bare point mass).
    pub(super) lane_plants: bool,
    /// Whether each agent's frame is stored (`None`: every agent's), by index.
    pub(super) kept: Option<&'a [bool]>,
}

impl StepContext<'_> {
    /// Whether agent `idx`'s frame is stored for the observers.
    #[inline(always)]
    fn keeps(&self, idx: usize) -> bool {
        self.kept.is_none_or(|k| k[idx])
    }
}

/// Desired point from the tracked vertex's motion and the offset (§7.1).
fn target_from_reference(r: &ReferenceState, offset: [f64; 2]) -> TargetPoint {
    TargetPoint {
        x: r.x + offset[0],
        y: r.y + offset[1],
        course: r.course,
        course_rate: r.course_rate,
        speed: r.speed,
    }
}

/// Desired point of a follower tracking another simulated agent: that agent's position plus
/// the offset, moving with its heading, yaw rate and speed (docs/architecture.md,
/// "Multi-hop formations").
fn target_from_agent(s: &PointMassState, offset: [f64; 2]) -> TargetPoint {
    TargetPoint {
        x: s.x + offset[0],
        y: s.y + offset[1],
        course: s.psi,
        course_rate: s.r,
        speed: s.u,
    }
}

/// What a sender at `s` would broadcast at `t`.
pub(super) fn state_snapshot(s: &PointMassState, t: f64) -> Snapshot {
    Snapshot {
        t,
        x: s.x,
        y: s.y,
        psi: s.psi,
        u: s.u,
        r: s.r,
    }
}

/// What the reference (the virtual leader, or the ground station) would broadcast at `t`.
pub(super) fn reference_snapshot(r: &ReferenceState, t: f64) -> Snapshot {
    Snapshot {
        t,
        x: r.x,
        y: r.y,
        psi: r.course,
        u: r.speed,
        r: r.course_rate,
    }
}

/// Phase 1 over a network: the agent's estimate of its source at t_k from the edge's latest
/// message, the desired point and hints from it, and the message's age.
fn desired_point_over(
    ctx: &StepContext<'_>,
    agent: &Agent,
    link: &mut Channel,
) -> (TargetPoint, StepHints, f64, (f64, f64)) {
    let (truth, truth_sin_cos) = match agent.source {
        TargetSource::Reference => (
            reference_snapshot(&ctx.reference, ctx.t),
            ctx.reference_hints
                .course_sin_cos
                .unwrap_or_else(|| ctx.reference.course.sin_cos()),
        ),
        TargetSource::Agent(j) => (state_snapshot(&ctx.states[j], ctx.t), ctx.trig[j]),
    };
    let true_point = (truth.x + agent.offset[0], truth.y + agent.offset[1]);
    let (e, sin_cos, age) = link.step(ctx.k, ctx.t, &truth, truth_sin_cos);
    let hints = StepHints {
        course_sin_cos: Some(sin_cos),
        ..ctx.reference_hints
    };
    let target = match (agent.source, ctx.desired_motion) {
        (TargetSource::Agent(_), DesiredMotion::Relayed) => {
            let relayed = ReferenceState {
                x: e.x,
                y: e.y,
                ..ctx.reference
            };
            return (
                target_from_reference(&relayed, agent.offset),
                ctx.reference_hints,
                age,
                true_point,
            );
        }
        _ => TargetPoint {
            x: e.x + agent.offset[0],
            y: e.y + agent.offset[1],
            course: e.psi,
            course_rate: e.r,
            speed: e.u,
        },
    };
    (target, hints, age, true_point)
}

/// Phase 1: the agent's desired point at t_k and the guidance hints that go with it.
fn desired_point(ctx: &StepContext<'_>, agent: &Agent) -> (TargetPoint, StepHints) {
    match agent.source {
        TargetSource::Reference => (
            target_from_reference(&ctx.reference, agent.offset),
            ctx.reference_hints,
        ),
        TargetSource::Agent(j) => match ctx.desired_motion {
            DesiredMotion::Neighbour => (
                target_from_agent(&ctx.states[j], agent.offset),
                StepHints {
                    course_sin_cos: Some(ctx.trig[j]),
                    ..ctx.reference_hints
                },
            ),
            // Every desired point relays its tracked vertex's motion, so down a tree rooted at
            // the reference they all move with the reference.
            DesiredMotion::Relayed => {
                let s = &ctx.states[j];
                let relayed = ReferenceState {
                    x: s.x,
                    y: s.y,
                    ..ctx.reference
                };
                (
                    target_from_reference(&relayed, agent.offset),
                    ctx.reference_hints,
                )
            }
        },
    }
}

/// Phase 2's input: what the plant measures (its speed and yaw rate may be a reference
/// model's, e.g. the fixed wing's `rate_feedback`) and the desired point.
fn control_input(
    ctx: &StepContext<'_>,
    agent: &Agent,
    planar: &PointMassState,
    target: TargetPoint,
    hints: StepHints,
) -> ControlInput {
    let m = agent.plant.measure(planar);
    ControlInput {
        t: ctx.t,
        pose: PlanarPose {
            x: m.x,
            y: m.y,
            psi: m.psi,
            u: m.u,
        },
        yaw_rate: m.r,
        target,
        hints,
    }
}

/// The first non-finite signal along the chain, so the report names the root cause (a
/// desired point, a guidance output, a demand, a command, the input applied) rather than what
/// it spoiled.
fn command_issue(
    target: &TargetPoint,
    control: &ControlOutput,
    applied: &PlantInput,
) -> Option<Issue> {
    Issue::first_non_finite(&[
        (Signal::DesiredX, target.x),
        (Signal::DesiredY, target.y),
        (Signal::DesiredHeading, control.psi_d),
        (Signal::DesiredSpeed, control.guidance.u_d),
        (Signal::DesiredYawRate, control.yaw_rate_demand),
        (Signal::TorqueCommand, control.yaw.command),
        (Signal::ThrustCommand, control.speed.command),
        (Signal::AppliedTorque, applied.torque),
        (Signal::AppliedThrust, applied.thrust),
    ])
}

/// Whether every lane of every value is finite (then [`command_issue`] and the non-finite part of
/// [`state_issue`] find nothing in them): x − x is 0 for a finite x and NaN for any other, and
/// a sum with a NaN in it is NaN. One vector pass for a group's checks, which one by one, agent by
/// agent, were a share of the step (docs/performance.md).
#[inline(always)]
#[allow(
    clippy::eq_op,
    reason = "v − v is the test: 0 when v is finite, NaN otherwise"
)]
fn all_finite<L: Lane>(values: &[L]) -> bool {
    let zero = L::splat(0.0);
    // A loop, not a closure: called inside a kernel, all of it is to be inlined there.
    let mut sum = zero;
    for &v in values {
        sum = sum + (v - v);
    }
    L::all(sum.eq(zero))
}

/// Whether |v| ≤ `limit` in every lane: for a finite v the negation of [`state_issue`]'s
/// |v| > limit.
#[inline(always)]
fn within<L: Lane>(v: L, limit: f64) -> L::Mask {
    v.abs().le(L::splat(limit))
}

/// What the triggers hold without sampling: the final step is recorded but drives nothing (no
/// trigger sample; §11.5, N samples).
fn hold(held: f64) -> TriggerDecision {
    TriggerDecision {
        held,
        fired: false,
        threshold: f64::NAN,
    }
}

/// Phase 3 in the exact arithmetic: the agent's event triggers (yaw, thrust) sample its
/// commands (not at the final step: [`hold`]). Always inlined: returned through memory, its two
/// decisions were written field by field and read back whole, a store the load could not be
/// forwarded from (a stall on every agent-step; docs/performance.md).
#[inline(always)]
fn trigger(
    ctx: &StepContext<'_>,
    agent: &mut Agent,
    control: &ControlOutput,
) -> (TriggerDecision, TriggerDecision) {
    if ctx.is_final {
        (
            hold(agent.yaw_trigger.held()),
            hold(agent.thrust_trigger.held()),
        )
    } else {
        (
            agent
                .yaw_trigger
                .sample(ctx.yaw_params, ctx.k, control.yaw.command),
            agent
                .thrust_trigger
                .sample(ctx.thrust_params, ctx.k, control.speed.command),
        )
    }
}

/// Phase 3 for a whole group in the fast arithmetic: [`trigger`] for every lane, the events
/// tested in one vector pass ([`TriggerLanes::sample_lanes`]).
#[inline(always)]
fn trigger_group(
    ctx: &StepContext<'_>,
    triggers: &mut GroupTriggers,
    outputs: &ControlOutput<LaneVector>,
) -> [(TriggerDecision, TriggerDecision); LANES] {
    if ctx.is_final {
        core::array::from_fn(|l| (hold(triggers.yaw.held(l)), hold(triggers.thrust.held(l))))
    } else {
        let yaw = triggers
            .yaw
            .sample_lanes(ctx.yaw_params, ctx.k, outputs.yaw.command);
        let thrust = triggers
            .thrust
            .sample_lanes(ctx.thrust_params, ctx.k, outputs.speed.command);
        core::array::from_fn(|l| (yaw[l], thrust[l]))
    }
}

fn saturate(v: f64, limit: Option<f64>) -> f64 {
    match limit {
        Some(m) => v.clamp(-m, m),
        None => v,
    }
}

/// Applied output of one channel under an agent's fault.
fn faulted(
    slot: &FaultSlot,
    shared: &SharedFault<'_>,
    channel: fn(&FaultParams) -> &ChannelFault,
    shared_profile: f64,
    held: f64,
    t: f64,
) -> f64 {
    match slot {
        FaultSlot::None => held,
        FaultSlot::Shared => channel(shared.params).apply_with_profile(held, shared_profile),
        FaultSlot::Own(f) => channel(f).apply(held, t),
    }
}

/// Phase 4: the held commands through the agent's actuator fault (§12.1) and the optional
/// saturation (A26): the inputs applied over [t_k, t_k+1).
fn actuate(ctx: &StepContext<'_>, agent: &Agent, torque_held: f64, thrust_held: f64) -> PlantInput {
    let shared = &ctx.fault;
    let thrust = faulted(
        &agent.fault,
        shared,
        |f| &f.thrust,
        shared.thrust,
        thrust_held,
        ctx.t,
    );
    let torque = faulted(
        &agent.fault,
        shared,
        |f| &f.torque,
        shared.torque,
        torque_held,
        ctx.t,
    );
    PlantInput {
        thrust: saturate(thrust, ctx.actuator.thrust_max),
        torque: saturate(torque, ctx.actuator.torque_max),
    }
}

/// Phase 6 (after integration): the new state's problems, first the plant's own non-finite
/// state, then the planar state, then the divergence limits.
fn state_issue(
    limits: &DivergenceLimits,
    plant_state: Option<&'static str>,
    next: &PointMassState,
    control: &ControlOutput,
) -> Option<Issue> {
    let e = &control.guidance;
    let position_error = e.e_x.abs().max(e.e_y.abs());
    if let Some(name) = plant_state.or_else(|| next.first_non_finite()) {
        Some((Signal::NonFiniteState(name), f64::NAN))
    } else if next.u.abs() > limits.max_speed {
        Some((Signal::Speed, next.u))
    } else if next.r.abs() > limits.max_yaw_rate {
        Some((Signal::YawRate, next.r))
    } else if position_error > limits.max_position_error {
        Some((Signal::PositionError, position_error))
    } else {
        None
    }
    .map(|(signal, value)| Issue {
        kind: IssueKind::State,
        signal,
        value,
    })
}

/// What phase 1 of one agent leaves for phases 3–6 beside the controller's input: the age of
/// the message the desired point rests on and the true desired point.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Prepared {
    network_age: f64,
    true_point: (f64, f64),
}

/// Phase 1 of agent `idx` (its desired point, over its network edge if it has one): the
/// controller's input into `input`.
#[inline]
fn prepare(
    ctx: &StepContext<'_>,
    idx: usize,
    agent: &mut Agent,
    input: &mut ControlInput,
) -> Prepared {
    let s = ctx.states[idx];
    let (target, hints, network_age, true_point) = match agent.link.take() {
        None => {
            let (target, hints) = desired_point(ctx, agent);
            (target, hints, 0.0, (target.x, target.y))
        }
        Some(mut link) => {
            let out = desired_point_over(ctx, agent, &mut link);
            agent.link = Some(link);
            out
        }
    };
    *input = control_input(ctx, agent, &s, target, hints);
    Prepared {
        network_age,
        true_point,
    }
}

/// Phases 3–6 of agent `idx` given its commands: its triggers' decisions (from `decide`, see
/// [`actuate_and_record`]) and fault at t_k into `frame`, and (unless this is the final step)
/// its state at t_k+1 into `next`.
fn finish(
    ctx: &StepContext<'_>,
    (idx, agent): (usize, &mut Agent),
    decide: impl FnOnce(&mut Agent, &ControlOutput) -> (TriggerDecision, TriggerDecision),
    prepared: (TargetPoint, Prepared),
    out: Out<'_>,
) -> Option<Issue> {
    let mut applied = PlantInput::default();
    let at = (idx, &mut *agent);
    actuate_and_record(ctx, at, decide, prepared, (out.frame, &mut applied));
    let issue = command_issue(&out.frame.target, &out.frame.control, &applied);
    if ctx.is_final {
        return issue;
    }
    // Phase 6: integrate over [t_k, t_k + h] (§15.5 step 5) and check for runaway.
    let s = ctx.states[idx];
    let samples = ctx.disturbances.for_agent(agent.is_follower);
    *out.next = agent
        .plant
        .step(&s, ctx.trig[idx], &applied, samples, ctx.h);
    *out.next_trig = out.next.psi.sin_cos();
    issue.or_else(|| {
        state_issue(
            ctx.limits,
            agent.plant.first_non_finite(),
            out.next,
            &out.frame.control,
        )
    })
}

/// Phases 3–5 of agent `idx` given its commands (already in `frame.control`): its triggers'
/// decisions (yaw, thrust) from `decide` (which samples them, or hands over those of its
/// group's vector pass), the actuator channel and the fault at t_k, and the rest of what the
/// observers see into `frame`; the inputs applied over [t_k, t_k+1) into `applied_out`. What
/// may have gone wrong is checked after ([`command_issue`]). `decide` is called here, inlined
/// (the store-forwarding stall of [`trigger`]).
#[inline]
fn actuate_and_record(
    ctx: &StepContext<'_>,
    (idx, agent): (usize, &mut Agent),
    decide: impl FnOnce(&mut Agent, &ControlOutput) -> (TriggerDecision, TriggerDecision),
    (target, prepared): (TargetPoint, Prepared),
    (frame, applied_out): (&mut AgentFrame, &mut PlantInput),
) {
    let s = ctx.states[idx];
    let (yaw, thrust) = decide(agent, &frame.control);
    // The actuator channel between the held commands and the actuators (input delay).
    let [torque_in, thrust_in] = match agent.command_line.as_mut() {
        None => [yaw.held, thrust.held],
        Some(line) => line.step(ctx.k, [yaw.held, thrust.held]),
    };
    let applied = actuate(ctx, agent, torque_in, thrust_in);
    // Phase 5: what the observers see at t_k.
    let samples = ctx.disturbances.for_agent(agent.is_follower);
    let disturbance = samples[0];
    let true_point = prepared.true_point;
    // Every field but `control`, which the law's outputs were written into.
    frame.id = agent.id;
    frame.state = s;
    frame.target = target;
    frame.yaw = yaw;
    frame.thrust = thrust;
    frame.applied = applied;
    frame.disturbance = disturbance;
    frame.lumped = LumpedDisturbance {
        thrust: applied.thrust - thrust.held + disturbance.u,
        torque: applied.torque - yaw.held + disturbance.r,
    };
    frame.network_age = prepared.network_age;
    frame.formation_error = distance(ctx.fast, s.x - true_point.0, s.y - true_point.1);
    *applied_out = applied;
}

/// `f` of each of the group's agents side by side, the spare lanes of a short group (`count`
/// agents) taking the first agent's value.
#[inline(always)]
fn gather<L: Real<Array = [f64; LANES]>>(count: usize, f: impl Fn(usize) -> f64) -> L {
    L::from_lanes(core::array::from_fn(|l| f(if l < count { l } else { 0 })))
}

/// Phase 6 for a group of point-mass agents (`ctx.lane_plants`), agents `first..` of the
/// swarm: one RK4 step (§15.1, [`rk4_step_with`]) for all of them in SIMD lanes, with the fast
/// sin and cos, and the new headings' sin and cos; their states at t_k+1 into `next` and
/// `next_trig`. Each lane gets the operations of the one-agent step. A [`LaneKernel`], so that
/// `Isa::run_lanes` compiles it for the processor's instruction set. Returns whether every lane
/// passes the checks of [`state_issue`] and the applied inputs' of [`command_issue`] (true: none
/// of them finds anything; false: they are to be run agent by agent, to find what).
struct LaneIntegration<'a, 'c> {
    ctx: &'a StepContext<'c>,
    first: usize,
    agents: &'a [Agent],
    applied: &'a [PlantInput; LANES],
    /// The group's position errors e_x, e_y at t_k (the law's output), for the divergence
    /// check.
    errors: (&'a Lanes8, &'a Lanes8),
    next: &'a mut [PointMassState],
    next_trig: &'a mut [(f64, f64)],
}

impl LaneKernel for LaneIntegration<'_, '_> {
    type Output = bool;
    #[inline(always)]
    fn compute<L: Real<Array = [f64; LANES]>>(self) -> bool {
        let LaneIntegration {
            ctx,
            first,
            agents,
            applied,
            errors,
            next,
            next_trig,
        } = self;
        let count = agents.len();
        let states = &ctx.states[first..first + count];
        let trig = &ctx.trig[first..first + count];
        let s: PointMassState<L> = PointMassState {
            x: gather(count, |l| states[l].x),
            y: gather(count, |l| states[l].y),
            psi: gather(count, |l| states[l].psi),
            u: gather(count, |l| states[l].u),
            r: gather(count, |l| states[l].r),
        };
        let sin_cos = (gather(count, |l| trig[l].0), gather(count, |l| trig[l].1));
        let input = PlantInput {
            thrust: gather(count, |l| applied[l].thrust),
            torque: gather(count, |l| applied[l].torque),
        };
        // Written out, without closures or array maps over lane values: what is not inlined
        // would not be compiled for the kernel's instruction set.
        let disturbance = [
            stage_disturbance(ctx, agents, 0),
            stage_disturbance(ctx, agents, 1),
            stage_disturbance(ctx, agents, 2),
        ];
        let n = rk4_step_with(&s, sin_cos, &input, &disturbance, ctx.h);
        // `state_issue`'s limits lane-wise (a non-finite value fails `all_finite` first).
        let limits = ctx.limits;
        let (e_x, e_y): (L, L) = (relane(*errors.0), relane(*errors.1));
        let fine = all_finite(&[input.thrust, input.torque, n.x, n.y, n.psi, n.u, n.r])
            && L::all(L::and(
                L::and(
                    within(n.u, limits.max_speed),
                    within(n.r, limits.max_yaw_rate),
                ),
                L::and(
                    within(e_x, limits.max_position_error),
                    within(e_y, limits.max_position_error),
                ),
            ));
        let (sin, cos) = Real::sin_cos(n.psi);
        let (x, y, psi, u, r) = (
            n.x.to_lanes(),
            n.y.to_lanes(),
            n.psi.to_lanes(),
            n.u.to_lanes(),
            n.r.to_lanes(),
        );
        let (sin, cos) = (sin.to_lanes(), cos.to_lanes());
        for (l, (state, sc)) in next.iter_mut().zip(next_trig.iter_mut()).enumerate() {
            *state = PointMassState {
                x: x[l],
                y: y[l],
                psi: psi[l],
                u: u[l],
                r: r[l],
            };
            *sc = (sin[l], cos[l]);
        }
        fine
    }
}

/// The disturbance samples of RK4 stage `stage` for a group of agents: one value for all when
/// they are all followers or all leaders, else each agent's.
#[inline(always)]
fn stage_disturbance<L: Real<Array = [f64; LANES]>>(
    ctx: &StepContext<'_>,
    agents: &[Agent],
    stage: usize,
) -> ChannelDisturbance<L> {
    let followers = agents.iter().all(|a| a.is_follower);
    if followers || agents.iter().all(|a| !a.is_follower) {
        let d = ctx.disturbances.for_agent(followers)[stage];
        ChannelDisturbance {
            u: L::splat(d.u),
            r: L::splat(d.r),
            psi: L::splat(d.psi),
        }
    } else {
        let d = |l: usize| ctx.disturbances.for_agent(agents[l].is_follower)[stage];
        let count = agents.len();
        ChannelDisturbance {
            u: gather(count, |l| d(l).u),
            r: gather(count, |l| d(l).r),
            psi: gather(count, |l| d(l).psi),
        }
    }
}

/// √(dx² + dy²): libm's `hypot` in the exact arithmetic, the exactly rounded square root of the
/// sum in the fast one (no libm call; the same bits on every machine).
#[inline]
fn distance(fast: bool, dx: f64, dy: f64) -> f64 {
    if fast {
        (dx * dx + dy * dy).sqrt()
    } else {
        dx.hypot(dy)
    }
}

/// Where one agent's step writes: its frame, its state at t_k+1 and that state's (sin ψ, cos ψ).
pub(super) struct Out<'a> {
    frame: &'a mut AgentFrame,
    next: &'a mut PointMassState,
    next_trig: &'a mut (f64, f64),
}

/// Steps one agent with its own controller (exact arithmetic): its commands, triggers and
/// fault at t_k into `out.frame`, and (unless this is the final step) its state at t_k+1.
/// Reads only `ctx`; writes only its arguments.
fn step_agent(
    ctx: &StepContext<'_>,
    idx: usize,
    (agent, controller): (&mut Agent, &mut dyn AgentController),
    out: Out<'_>,
) -> Option<Issue> {
    let mut input = ControlInput::default();
    let prepared = prepare(ctx, idx, agent, &mut input);
    out.frame.control = controller.step(&input, ctx.h);
    let decide = |agent: &mut Agent, control: &ControlOutput| trigger(ctx, agent, control);
    finish(ctx, (idx, agent), decide, (input.target, prepared), out)
}

/// Keeps the first issue in (kind, index) order.
fn keep_first(first: &mut Option<(usize, Issue)>, idx: usize, issue: Option<Issue>) {
    if let Some(x) = issue {
        if first.is_none_or(|(_, y)| x.kind < y.kind) {
            *first = Some((idx, x));
        }
    }
}

/// How many agents ahead the step loop asks for the controllers' working memory (a cache
/// hint).
const PREFETCH_AHEAD: usize = 8;

/// The agents of one chunk and where their steps write (agent `base + i` is `agents[i]`). In
/// the exact arithmetic `controllers[i]` controls agent i of the chunk; in the fast one
/// `lanes[g]` controls agents `8g..8g + 8` (`LANES` = 8; `base` is then a multiple of it). The other is
/// empty, and so are `triggers` in the exact one (in the fast one, agent i's triggers are lane
/// `i % LANES` of `triggers[i / LANES]`, and `lanes[g]`'s working memory is
/// `memory[g · memory_len..][..memory_len]`). `slots[i]`, when there are slots, is agent i's in the
/// run's [`AgentFold`].
pub(super) struct Chunk<'a, F: AgentFold> {
    pub(super) base: usize,
    pub(super) agents: &'a mut [Agent],
    pub(super) triggers: &'a mut [GroupTriggers],
    pub(super) controllers: &'a mut [Box<dyn AgentController>],
    pub(super) lanes: &'a mut [Box<dyn LaneController>],
    pub(super) memory: &'a mut [f64],
    pub(super) memory_len: usize,
    pub(super) frames: &'a mut [AgentFrame],
    pub(super) next: &'a mut [PointMassState],
    pub(super) next_trig: &'a mut [(f64, f64)],
    pub(super) slots: &'a mut [F::Slot],
}

/// Hands agent `i`'s frame, just written, to its slot of the fold (if the fold has slots).
#[inline(always)]
fn fold_into<F: AgentFold>(step: &F::Step, slots: &mut [F::Slot], i: usize, frame: &AgentFrame) {
    if let Some(slot) = slots.get_mut(i) {
        F::fold(step, slot, frame);
    }
}

/// Steps the agents of one chunk in order, folding each one's frame into `fold`'s slots.
/// Returns the first issue in (kind, index) order.
pub(super) fn step_chunk<F: AgentFold>(
    ctx: &StepContext<'_>,
    fold: &F::Step,
    chunk: Chunk<'_, F>,
) -> Option<(usize, Issue)> {
    if chunk.lanes.is_empty() {
        step_chunk_exact(ctx, fold, chunk)
    } else {
        step_chunk_lanes(ctx, fold, chunk)
    }
}

fn step_chunk_exact<F: AgentFold>(
    ctx: &StepContext<'_>,
    fold: &F::Step,
    chunk: Chunk<'_, F>,
) -> Option<(usize, Issue)> {
    let Chunk {
        base,
        agents,
        controllers,
        frames,
        next,
        next_trig,
        slots,
        ..
    } = chunk;
    let mut first: Option<(usize, Issue)> = None;
    // Where the frame of an agent nobody watches is written, to be folded and dropped.
    let mut scratch = AgentFrame::default();
    // One controller per agent (engine invariant; an index out of range is a bug, not input).
    for i in 0..agents.len() {
        if let Some(ahead) = controllers.get(i + PREFETCH_AHEAD) {
            ahead.prefetch();
        }
        let frame = if ctx.keeps(base + i) {
            &mut frames[i]
        } else {
            &mut scratch
        };
        let out = Out {
            frame: &mut *frame,
            next: &mut next[i],
            next_trig: &mut next_trig[i],
        };
        let issue = step_agent(ctx, base + i, (&mut agents[i], &mut *controllers[i]), out);
        fold_into::<F>(fold, slots, i, frame);
        keep_first(&mut first, base + i, issue);
    }
    first
}

/// The fast arithmetic: phase 1 for `LANES` agents, their controllers in one call, then phases 3–6
/// for each. A last group of fewer than `LANES` fills its spare lanes with its first agent's input
/// and drops what they compute.
fn step_chunk_lanes<F: AgentFold>(
    ctx: &StepContext<'_>,
    fold: &F::Step,
    chunk: Chunk<'_, F>,
) -> Option<(usize, Issue)> {
    let Chunk {
        base,
        agents,
        triggers,
        lanes,
        memory,
        memory_len,
        frames,
        next,
        next_trig,
        slots,
        ..
    } = chunk;
    let mut first: Option<(usize, Issue)> = None;
    // Written in place (no per-group arrays built and moved).
    let mut inputs = [ControlInput::default(); LANES];
    let mut prepared = [Prepared::default(); LANES];
    // A group's frames when not all of them are stored: written here, folded, and those
    // watched copied out.
    let mut scratch = [AgentFrame::default(); LANES];
    let ahead = PREFETCH_AHEAD / LANES;
    for g in 0..lanes.len() {
        // Two stages: the controller one group further on is asked for as raw memory, so that
        // its own prefetch (which reads it to find the weights it will use) finds it in cache
        // next time round instead of waiting on it.
        if let Some(further) = lanes.get(g + ahead + 1) {
            echelon_control::hint::prefetch(&**further);
        }
        if let Some(upcoming) = lanes.get(g + ahead) {
            let at = (g + ahead) * memory_len;
            upcoming.prefetch(memory.get(at..at + memory_len).unwrap_or_default());
        }
        let start = g * LANES;
        let end = (start + LANES).min(agents.len());
        if start >= end {
            break;
        }
        let count = end - start;
        let stored = (base + start..base + end).all(|idx| ctx.keeps(idx));
        let group_frames = if stored {
            &mut frames[start..end]
        } else {
            &mut scratch[..count]
        };
        for (i, agent) in agents[start..end].iter_mut().enumerate() {
            prepared[i] = prepare(ctx, base + start + i, agent, &mut inputs[i]);
        }
        for l in count..LANES {
            inputs[l] = inputs[0];
        }
        let packed = pack(&inputs);
        let group_memory = &mut memory[g * memory_len..(g + 1) * memory_len];
        let outputs = lanes[g].step_lanes(group_memory, &packed, ctx.h);
        outputs.split_into_by(group_frames, |f| &mut f.control);
        let decisions = trigger_group(ctx, &mut triggers[g], &outputs);
        if ctx.lane_plants && !ctx.is_final {
            // What `command_issue` checks before the applied inputs, for the whole group.
            let commands_finite = all_finite(&[
                packed.target.x,
                packed.target.y,
                outputs.psi_d,
                outputs.guidance.u_d,
                outputs.yaw_rate_demand,
                outputs.yaw.command,
                outputs.speed.command,
            ]);
            let mut applied = [PlantInput::default(); LANES];
            for (i, agent) in agents[start..end].iter_mut().enumerate() {
                let prepared = (inputs[i].target, prepared[i]);
                let out = (&mut group_frames[i], &mut applied[i]);
                let at = (base + start + i, agent);
                actuate_and_record(
                    ctx,
                    at,
                    |_: &mut Agent, _: &ControlOutput| decisions[i],
                    prepared,
                    out,
                );
            }
            let (group, next, next_trig) = (
                &agents[start..end],
                &mut next[start..end],
                &mut next_trig[start..end],
            );
            let states_fine = Isa::current().run_lanes(LaneIntegration {
                ctx,
                first: base + start,
                agents: group,
                applied: &applied,
                errors: (&outputs.guidance.e_x, &outputs.guidance.e_y),
                next,
                next_trig,
            });
            // The point mass has no state of its own to check (`Plant::first_non_finite`).
            debug_assert!(group.iter().all(|a| a.plant.first_non_finite().is_none()));
            if !(commands_finite && states_fine) {
                for (i, agent) in group.iter().enumerate() {
                    let frame = &group_frames[i];
                    let issue =
                        command_issue(&frame.target, &frame.control, &applied[i]).or_else(|| {
                            let plant_state = agent.plant.first_non_finite();
                            state_issue(ctx.limits, plant_state, &next[i], &frame.control)
                        });
                    keep_first(&mut first, base + start + i, issue);
                }
            }
            // Folded only now, after the integration: read back at once, a frame's fields
            // (written one by one) waited on stores the loads could not be forwarded from.
            for (i, frame) in group_frames.iter().enumerate() {
                fold_into::<F>(fold, slots, start + i, frame);
            }
        } else {
            for (i, agent) in agents[start..end].iter_mut().enumerate() {
                let k = start + i;
                let out = Out {
                    frame: &mut group_frames[i],
                    next: &mut next[k],
                    next_trig: &mut next_trig[k],
                };
                let at = (base + k, agent);
                let decide = |_: &mut Agent, _: &ControlOutput| decisions[i];
                let issue = finish(ctx, at, decide, (inputs[i].target, prepared[i]), out);
                fold_into::<F>(fold, slots, k, &group_frames[i]);
                keep_first(&mut first, base + k, issue);
            }
        }
        if !stored {
            for (i, frame) in scratch[..count].iter().enumerate() {
                if ctx.keeps(base + start + i) {
                    frames[start + i] = *frame;
                }
            }
        }
    }
    first
}
