//! The fixed-step engine (§15.5): reference → controllers → triggers → faults → plants, with
//! observers watching every step. It knows nothing about files.
//!
//! Every agent reads the swarm's states at t_k (a read-only snapshot) and writes only its own
//! controller, triggers, frame and state at t_k+1, so the result does not depend on the order
//! in which agents are stepped: with the `parallel` feature they are stepped on rayon's thread
//! pool ([`Parallelism`]), bit-identically to the serial loop for any number of threads.
//! Values shared by every agent (reference, disturbances, the scenario fault's onset profile)
//! are evaluated once per step.

use crate::ConfigError;
use echelon_control::baseline::FixedTimeSmcController;
use echelon_control::controller::{ControlInput, ControlOutput, FormationController};
use echelon_control::guidance::{GuidanceParams, PlanarPose, StepHints, TargetPoint};
use echelon_control::proposed::ProposedController;
use echelon_control::trigger::{EventTrigger, TriggerDecision, TriggerParams, TriggerStats};
use echelon_model::disturbance::DisturbanceParams;
use echelon_model::fault::{ChannelFault, FaultParams};
use echelon_model::fixed_wing::FixedWing;
use echelon_model::formation::DesiredMotion;
use echelon_model::plant::{rk4_step_with, ChannelDisturbance, PlantInput, PointMassState};
use echelon_model::reference::{ReferenceState, Trajectory};
use echelon_scenario::plant::PlantSpec;
use echelon_scenario::scenario::{
    ActuatorLimits, ControllerSpec, DivergenceLimits, LeaderMode, Scenario,
};
use serde::Serialize;

/// The true lumped disturbance ϑ = (applied − held) + d acting on each input channel (§4.1).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LumpedDisturbance {
    /// ϑ_T = ΔT + d_u (+ v_id) \[m/s²\].
    pub thrust: f64,
    /// ϑ_τ = Δτ + d_r (+ ψ_id) \[rad/s²\].
    pub torque: f64,
}

/// What one agent did at one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AgentFrame {
    /// Vertex id: 0 is the leader, 1..=n the followers.
    pub id: usize,
    /// State at t_k.
    pub state: PointMassState,
    /// Desired point at t_k.
    pub target: TargetPoint,
    /// Everything the controller computed.
    pub control: ControlOutput,
    /// Yaw-moment channel trigger (held τ̄ and whether it fired).
    pub yaw: TriggerDecision,
    /// Thrust channel trigger (held T̄ and whether it fired).
    pub thrust: TriggerDecision,
    /// Inputs applied to the plant over [t_k, t_k+1) after fault and saturation.
    pub applied: PlantInput,
    /// External disturbance at t_k.
    pub disturbance: ChannelDisturbance,
    /// True lumped disturbance at t_k.
    pub lumped: LumpedDisturbance,
}

/// The swarm at one step, as observers see it.
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    /// Step index k.
    pub step: u64,
    /// Time t_k = k·h \[s\].
    pub t: f64,
    /// Step length h \[s\].
    pub h: f64,
    /// Whether this is the final step k = N (recorded, not integrated).
    pub is_final: bool,
    /// The reference at t_k.
    pub reference: ReferenceState,
    /// Every simulated agent, leader first when it is simulated, then followers by id.
    pub agents: &'a [AgentFrame],
}

/// Something that watches the run: a recorder, metrics, a progress bar. It changes nothing.
pub trait Observer {
    /// Called once per step, after all agents have computed their inputs and before the
    /// plants are integrated.
    fn observe(&mut self, frame: &Frame<'_>);
}

/// Where and why a run stopped early.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Divergence {
    /// Time of the offending value \[s\].
    pub t: f64,
    /// Step index of the offending value.
    pub step: u64,
    /// Vertex id of the agent.
    pub agent: usize,
    /// Name of the signal (e.g. `u`, `tau_d`, `position_error`).
    pub signal: String,
    /// Its value.
    pub value: f64,
    /// A sentence for people.
    pub reason: String,
}

/// How a run ended. A numerical outcome, not an error.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum RunStatus {
    /// All N steps were taken.
    Completed,
    /// A state or command became non-finite or ran away.
    Diverged(Divergence),
}

/// Disturbance samples of one step for the RK4 stages (t, t + h/2, t + h).
#[derive(Debug, Clone, Copy)]
struct StepDisturbances {
    follower: [ChannelDisturbance; 3],
    leader: [ChannelDisturbance; 3],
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

/// Whose state gives an agent's desired point.
#[derive(Debug, Clone, Copy, PartialEq)]
enum TargetSource {
    /// The reference trajectory itself (virtual leader, or the controlled leader's own target).
    Reference,
    /// Another simulated agent, by index into `agents`.
    Agent(usize),
}

/// Which actuator fault acts on an agent.
#[derive(Debug, Clone, PartialEq)]
enum FaultSlot {
    /// None (the controlled leader).
    None,
    /// The scenario's `fault`, whose onset profiles are evaluated once per step.
    Shared,
    /// The follower's own fault.
    Own(Box<FaultParams>),
}

/// A formation controller stored in place (no box), so that the agents of a swarm lie one
/// after the other in memory and are read in one sweep.
#[derive(Clone)]
enum AgentController {
    Proposed(ProposedController),
    FixedTimeSmc(FixedTimeSmcController),
}

impl AgentController {
    fn new(spec: &ControllerSpec) -> Self {
        match spec {
            // Time triggering is the proposed law with every-step actuator updates: the policy
            // is applied to the triggers (`Scenario::effective_trigger`), not to the law.
            ControllerSpec::Proposed(p) | ControllerSpec::TimeTriggered(p) => {
                Self::Proposed(ProposedController::new(p))
            }
            ControllerSpec::FixedTimeSmc(b) => Self::FixedTimeSmc(FixedTimeSmcController::new(b)),
        }
    }

    #[inline]
    fn step(&mut self, input: &ControlInput, h: f64) -> ControlOutput {
        match self {
            Self::Proposed(c) => c.step(input, h),
            Self::FixedTimeSmc(c) => c.step(input, h),
        }
    }

    #[inline]
    fn prefetch(&self) {
        if let Self::Proposed(c) = self {
            c.prefetch();
        }
    }
}

/// What an agent flies. The point-mass state lives in the engine's state buffers (the planar
/// view every agent reads); a fixed-wing agent also keeps its aircraft here, and its planar
/// view is written to the same buffers.
#[derive(Clone)]
enum AgentPlant {
    /// The §4.1 point-mass model, integrated by `rk4_step_with`.
    PointMass,
    /// The 6-DOF Aerosonde behind its autopilot (`crate::fixed_wing`).
    FixedWing(Box<FixedWing>),
}

/// Everything of one agent that changes during a run, except its planar state.
struct Agent {
    id: usize,
    plant: AgentPlant,
    is_follower: bool,
    controller: AgentController,
    yaw_trigger: EventTrigger,
    thrust_trigger: EventTrigger,
    fault: FaultSlot,
    source: TargetSource,
    offset: [f64; 2],
}

/// How the agents of a step are distributed over threads. Every choice gives bit-identical
/// results; only the speed differs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Parallelism {
    /// Parallel on rayon's current thread pool when the pool has more than one thread and the
    /// swarm has at least [`PARALLEL_MIN_AGENTS`] agents; serial otherwise (default).
    #[default]
    Auto,
    /// One thread, the agents in order.
    Serial,
    /// Always on rayon's current thread pool (serial without the `parallel` feature).
    Parallel,
}

/// Below this many agents [`Parallelism::Auto`] steps serially: the per-step cost of handing
/// work to other threads (a few µs) exceeds the work itself.
pub const PARALLEL_MIN_AGENTS: usize = 64;

/// What went wrong with one agent in one step (built into a [`Divergence`] on the main thread).
#[derive(Debug, Clone, Copy)]
struct Issue {
    /// 0: a signal computed at t_k (desired point, guidance, demand, command, applied input)
    /// is not finite (stops the run before integration); 1: the new state ran away.
    kind: u8,
    signal: &'static str,
    value: f64,
}

/// The scenario's fault onset profiles p(t − t_f) at t_k, shared by every follower using it.
#[derive(Debug, Clone, Copy)]
struct SharedFault<'a> {
    params: &'a FaultParams,
    thrust: f64,
    torque: f64,
}

/// What every agent reads in one step. Shared by reference between threads: nothing in it is
/// written while agents are stepped.
struct StepContext<'a> {
    k: u64,
    t: f64,
    h: f64,
    is_final: bool,
    reference: ReferenceState,
    disturbances: StepDisturbances,
    fault: SharedFault<'a>,
    /// States of every agent at t_k.
    states: &'a [PointMassState],
    /// (sin ψ, cos ψ) of every agent at t_k.
    trig: &'a [(f64, f64)],
    /// How the desired point of a follower tracking another agent moves.
    desired_motion: DesiredMotion,
    /// Guidance values shared by every agent tracking the reference: its course's sin and cos
    /// and the bounds; agents tracking another agent take that agent's `trig` instead.
    reference_hints: StepHints,
    yaw_params: &'a TriggerParams,
    thrust_params: &'a TriggerParams,
    actuator: &'a ActuatorLimits,
    limits: &'a DivergenceLimits,
}

/// One run of a scenario.
pub struct Simulation {
    h: f64,
    n_steps: u64,
    trajectory: Trajectory,
    yaw_params: TriggerParams,
    thrust_params: TriggerParams,
    disturbance: DisturbanceParams,
    fault: FaultParams,
    actuator: ActuatorLimits,
    limits: DivergenceLimits,
    parallelism: Parallelism,
    agents: Vec<Agent>,
    /// States at t_k, in frame order.
    states: Vec<PointMassState>,
    /// States at t_k+1 being written during a step; swapped with `states` after it.
    next: Vec<PointMassState>,
    /// (sin ψ, cos ψ) of `states` and of `next` (computed once per agent and step, used by the
    /// agent's RK4 and by the guidance of whoever tracks it).
    trig: Vec<(f64, f64)>,
    next_trig: Vec<(f64, f64)>,
    /// Guidance parameters shared by every controller (for the bounds b(t) of each step).
    guidance: GuidanceParams,
    desired_motion: DesiredMotion,
    frames: Vec<AgentFrame>,
}

fn saturate(v: f64, limit: Option<f64>) -> f64 {
    match limit {
        Some(m) => v.clamp(-m, m),
        None => v,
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
/// the offset, moving with its heading, yaw rate and airspeed (docs/architecture.md,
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

/// The first of the named signals that is NaN or infinite, as a command-level issue.
fn first_non_finite(signals: &[(&'static str, f64)]) -> Option<Issue> {
    signals
        .iter()
        .find(|(_, v)| !v.is_finite())
        .map(|&(signal, value)| Issue {
            kind: 0,
            signal,
            value,
        })
}

/// Steps one agent: its commands, triggers and fault at t_k into `frame`, and (unless this is
/// the final step) its state at t_k+1 into `next`. Reads only `ctx`; writes only its arguments.
fn step_agent(
    ctx: &StepContext<'_>,
    idx: usize,
    agent: &mut Agent,
    frame: &mut AgentFrame,
    next: &mut PointMassState,
    next_trig: &mut (f64, f64),
) -> Option<Issue> {
    let (k, t, h) = (ctx.k, ctx.t, ctx.h);
    let s = ctx.states[idx];
    let (target, hints) = match agent.source {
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
    };
    // What the controller measures: the planar state, or a fixed-wing agent's measurement
    // (its speed and yaw rate may be the commanded ones, `fixed_wing::RateFeedback`).
    let m = match &agent.plant {
        AgentPlant::PointMass => s,
        AgentPlant::FixedWing(fw) => fw.measurement(),
    };
    let input = ControlInput {
        t,
        pose: PlanarPose {
            x: m.x,
            y: m.y,
            psi: m.psi,
            u: m.u,
        },
        yaw_rate: m.r,
        target,
        hints,
    };
    let control = agent.controller.step(&input, h);
    // The first non-finite signal along the chain, so the report names the root cause (a
    // desired point, a guidance output, a demand, a command) rather than what it spoiled.
    let mut issue = first_non_finite(&[
        ("x_d", target.x),
        ("y_d", target.y),
        ("psi_d", control.psi_d),
        ("u_d", control.guidance.u_d),
        ("r_d", control.yaw_rate_demand),
        ("tau_d", control.yaw.command),
        ("thrust_d", control.speed.command),
    ]);
    // The final step is recorded but drives nothing: no trigger sample (§11.5, N samples).
    let (yaw, thrust) = if ctx.is_final {
        let hold = |trig: &EventTrigger| TriggerDecision {
            held: trig.held(),
            fired: false,
            threshold: f64::NAN,
        };
        (hold(&agent.yaw_trigger), hold(&agent.thrust_trigger))
    } else {
        (
            agent
                .yaw_trigger
                .sample(ctx.yaw_params, k, control.yaw.command),
            agent
                .thrust_trigger
                .sample(ctx.thrust_params, k, control.speed.command),
        )
    };
    let shared = &ctx.fault;
    let thrust_out = faulted(
        &agent.fault,
        shared,
        |f| &f.thrust,
        shared.thrust,
        thrust.held,
        t,
    );
    let torque_out = faulted(
        &agent.fault,
        shared,
        |f| &f.torque,
        shared.torque,
        yaw.held,
        t,
    );
    let applied = PlantInput {
        thrust: saturate(thrust_out, ctx.actuator.thrust_max),
        torque: saturate(torque_out, ctx.actuator.torque_max),
    };
    if issue.is_none() {
        issue = first_non_finite(&[
            ("tau_applied", applied.torque),
            ("thrust_applied", applied.thrust),
        ]);
    }
    let samples = ctx.disturbances.for_agent(agent.is_follower);
    let disturbance = samples[0];
    let lumped = LumpedDisturbance {
        thrust: applied.thrust - thrust.held + disturbance.u,
        torque: applied.torque - yaw.held + disturbance.r,
    };
    *frame = AgentFrame {
        id: agent.id,
        state: s,
        target,
        control,
        yaw,
        thrust,
        applied,
        disturbance,
        lumped,
    };
    if ctx.is_final {
        return issue;
    }
    // Integrate over [t_k, t_k + h] (§15.5 step 5) and check for runaway.
    let aircraft_issue = match &mut agent.plant {
        AgentPlant::PointMass => {
            *next = rk4_step_with(&s, ctx.trig[idx], &applied, samples, h);
            None
        }
        AgentPlant::FixedWing(fw) => {
            *next = fw.step(&applied, samples, h);
            fw.first_non_finite()
        }
    };
    *next_trig = next.psi.sin_cos();
    if issue.is_some() {
        return issue;
    }
    let n = &*next;
    let limits = ctx.limits;
    let e = &control.guidance;
    let position_error = e.e_x.abs().max(e.e_y.abs());
    if let Some(name) = aircraft_issue.or_else(|| n.first_non_finite()) {
        Some((name, f64::NAN))
    } else if n.u.abs() > limits.max_speed {
        Some(("u", n.u))
    } else if n.r.abs() > limits.max_yaw_rate {
        Some(("r", n.r))
    } else if position_error > limits.max_position_error {
        Some(("position_error", position_error))
    } else {
        None
    }
    .map(|(signal, value)| Issue {
        kind: 1,
        signal,
        value,
    })
}

/// How many agents ahead the step loop asks for the networks' weights (a cache hint).
const PREFETCH_AHEAD: usize = 8;

/// Steps the agents of one chunk in order (agent `base + i` is `agents\[i\]`). Returns the first
/// issue in (kind, index) order.
fn step_chunk(
    ctx: &StepContext<'_>,
    base: usize,
    agents: &mut [Agent],
    frames: &mut [AgentFrame],
    next: &mut [PointMassState],
    next_trig: &mut [(f64, f64)],
) -> Option<(usize, Issue)> {
    let mut first: Option<(usize, Issue)> = None;
    for i in 0..agents.len() {
        if let Some(ahead) = agents.get(i + PREFETCH_AHEAD) {
            ahead.controller.prefetch();
        }
        if let Some(x) = step_agent(
            ctx,
            base + i,
            &mut agents[i],
            &mut frames[i],
            &mut next[i],
            &mut next_trig[i],
        ) {
            if first.is_none_or(|(_, y)| x.kind < y.kind) {
                first = Some((base + i, x));
            }
        }
    }
    first
}

impl Simulation {
    /// Builds the agents of a scenario; the scenario is validated first.
    pub fn new(scenario: &Scenario) -> Result<Self, ConfigError> {
        scenario.validate()?;
        let followers = scenario.followers();
        let controlled_leader = scenario.leader.mode == LeaderMode::Controlled;
        // One controller built, then cloned: every agent has its own state and all share the
        // parameters and the RBF basis.
        let aircraft = match &scenario.plant {
            PlantSpec::PointMass {} => None,
            PlantSpec::FixedWing(p) => Some((echelon_model::fixed_wing::aircraft(p)?, p.clone())),
        };
        // A fixed-wing plant holds the law's virtual commands inside its envelope, unless
        // `command_envelope = false`.
        let prototype = AgentController::new(&scenario.flown_controller()?);
        let mut agents = Vec::with_capacity(followers.len() + 1);
        let mut states = Vec::with_capacity(followers.len() + 1);
        if controlled_leader {
            let r0 = scenario.leader.trajectory.at(0.0);
            states.push(PointMassState {
                x: r0.x,
                y: r0.y,
                psi: r0.course,
                u: r0.speed,
                r: 0.0,
            });
            agents.push(Agent {
                id: 0,
                plant: AgentPlant::PointMass,
                is_follower: false,
                controller: prototype.clone(),
                yaw_trigger: EventTrigger::default(),
                thrust_trigger: EventTrigger::default(),
                fault: FaultSlot::None,
                source: TargetSource::Reference,
                offset: [0.0, 0.0],
            });
        }
        let index_of_vertex = |v: usize| if controlled_leader { v } else { v - 1 };
        // Every simulated agent flies the scenario's plant; a fixed-wing agent's initial planar
        // state is its trimmed aircraft's view (speed clamped, see `FixedWing::new`).
        let plant_for =
            |initial: &mut PointMassState, id: usize| -> Result<AgentPlant, ConfigError> {
                match &aircraft {
                    None => Ok(AgentPlant::PointMass),
                    Some((ac, p)) => {
                        let fw = FixedWing::new(ac, p, initial, scenario.time.h)
                            .map_err(|e| e.within("plant"))?
                            .for_agent(id);
                        *initial = fw.planar();
                        Ok(AgentPlant::FixedWing(Box::new(fw)))
                    }
                }
            };
        if controlled_leader {
            let plant = plant_for(&mut states[0], 0)?;
            agents[0].plant = plant;
        }
        for (k, f) in followers.into_iter().enumerate() {
            let source = if f.neighbour == 0 && !controlled_leader {
                TargetSource::Reference
            } else {
                TargetSource::Agent(index_of_vertex(f.neighbour))
            };
            let fault = match f.fault {
                Some(own) if own != scenario.fault => FaultSlot::Own(Box::new(own)),
                _ => FaultSlot::Shared,
            };
            let mut initial = f.initial;
            let plant = plant_for(&mut initial, k + 1)?;
            states.push(initial);
            agents.push(Agent {
                id: k + 1,
                plant,
                is_follower: true,
                controller: prototype.clone(),
                yaw_trigger: EventTrigger::default(),
                thrust_trigger: EventTrigger::default(),
                fault,
                source,
                offset: f.offset,
            });
        }
        let frames = vec![AgentFrame::default(); agents.len()];
        let next = states.clone();
        let trig: Vec<(f64, f64)> = states.iter().map(|s| s.psi.sin_cos()).collect();
        let next_trig = trig.clone();
        let trigger = scenario.effective_trigger();
        Ok(Self {
            h: scenario.time.h,
            n_steps: scenario.time.steps(),
            trajectory: scenario.leader.trajectory.clone(),
            yaw_params: trigger.yaw,
            thrust_params: trigger.thrust,
            disturbance: scenario.disturbance.clone(),
            fault: scenario.fault.clone(),
            actuator: scenario.actuator,
            limits: scenario.divergence,
            parallelism: Parallelism::Auto,
            agents,
            states,
            next,
            trig,
            next_trig,
            guidance: *scenario.controller.guidance(),
            desired_motion: scenario.tracking.desired_motion,
            frames,
        })
    }

    /// Chooses how agents are distributed over threads (default [`Parallelism::Auto`]). Results
    /// are bit-identical whatever the choice.
    pub fn set_parallelism(&mut self, parallelism: Parallelism) {
        self.parallelism = parallelism;
    }

    /// [`Simulation::set_parallelism`], by value.
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }

    /// Number of steps N.
    pub fn steps(&self) -> u64 {
        self.n_steps
    }

    /// Step length h \[s\].
    pub fn h(&self) -> f64 {
        self.h
    }

    /// Number of simulated agents (followers, plus the leader when it is controlled).
    pub fn agent_count(&self) -> usize {
        self.agents.len()
    }

    /// Vertex ids of the simulated agents, in frame order.
    pub fn agent_ids(&self) -> Vec<usize> {
        self.agents.iter().map(|a| a.id).collect()
    }

    /// Trigger statistics (yaw, thrust) of each simulated agent, in frame order.
    pub fn trigger_stats(&self) -> Vec<(usize, TriggerStats, TriggerStats)> {
        self.agents
            .iter()
            .map(|a| (a.id, *a.yaw_trigger.stats(), *a.thrust_trigger.stats()))
            .collect()
    }

    /// Disturbances at t, t + h/2 and t + h: the same for every follower (and for every
    /// leader), so they are evaluated once per step rather than once per agent.
    fn step_disturbances(&self, t: f64) -> StepDisturbances {
        let has_leader = self.agents.first().is_some_and(|a| !a.is_follower);
        StepDisturbances {
            follower: self.disturbance.rk4_samples(t, self.h, true),
            leader: if has_leader {
                self.disturbance.rk4_samples(t, self.h, false)
            } else {
                [ChannelDisturbance::default(); 3]
            },
        }
    }

    /// Whether this step runs on the thread pool.
    fn parallel_now(&self) -> bool {
        #[cfg(feature = "parallel")]
        {
            match self.parallelism {
                Parallelism::Serial => false,
                Parallelism::Parallel => true,
                Parallelism::Auto => {
                    self.agents.len() >= PARALLEL_MIN_AGENTS && rayon::current_num_threads() > 1
                }
            }
        }
        #[cfg(not(feature = "parallel"))]
        {
            false
        }
    }

    /// Steps every agent at t_k (commands, triggers, faults into `frames`; states at t_k+1
    /// into `next`). Returns the first issue in (kind, frame index) order, so the outcome is
    /// the serial loop's whatever the thread count.
    fn step_all(&mut self, k: u64, t: f64, reference: ReferenceState) -> Option<(usize, Issue)> {
        let disturbances = self.step_disturbances(t);
        let parallel = self.parallel_now();
        let fault = SharedFault {
            params: &self.fault,
            thrust: self.fault.thrust.onset_profile(t),
            torque: self.fault.torque.onset_profile(t),
        };
        let ctx = StepContext {
            k,
            t,
            h: self.h,
            is_final: k == self.n_steps,
            reference,
            disturbances,
            fault,
            states: &self.states,
            trig: &self.trig,
            desired_motion: self.desired_motion,
            reference_hints: StepHints {
                course_sin_cos: Some(reference.course.sin_cos()),
                bounds: Some(StepHints::bounds_of(&self.guidance, t)),
            },
            yaw_params: &self.yaw_params,
            thrust_params: &self.thrust_params,
            actuator: &self.actuator,
            limits: &self.limits,
        };
        let agents = &mut self.agents;
        let frames = &mut self.frames;
        let next = &mut self.next;
        let next_trig = &mut self.next_trig;
        if parallel {
            #[cfg(feature = "parallel")]
            {
                use rayon::prelude::*;
                let chunk = (agents.len() / (4 * rayon::current_num_threads())).max(16);
                return agents
                    .par_chunks_mut(chunk)
                    .zip(frames.par_chunks_mut(chunk))
                    .zip(next.par_chunks_mut(chunk))
                    .zip(next_trig.par_chunks_mut(chunk))
                    .enumerate()
                    .filter_map(|(c, (((a, f), n), nt))| step_chunk(&ctx, c * chunk, a, f, n, nt))
                    .min_by_key(|(i, x)| (x.kind, *i));
            }
        }
        step_chunk(&ctx, 0, agents, frames, next, next_trig)
    }

    /// The divergence report of an issue found at step k.
    fn divergence(&self, k: u64, idx: usize, issue: Issue) -> Divergence {
        let signal = issue.signal;
        let (step, reason) = if issue.kind == 0 {
            let source = match signal {
                "x_d" | "y_d" => "the desired point's",
                "psi_d" | "u_d" => "the guidance's",
                "tau_applied" | "thrust_applied" => "the applied input",
                _ => "the controller's",
            };
            (
                k,
                format!("{source} {signal} is not finite ({})", issue.value),
            )
        } else {
            let l = &self.limits;
            let why = match signal {
                "u" => format!("exceeds divergence.max_speed = {}", l.max_speed),
                "r" => format!("exceeds divergence.max_yaw_rate = {}", l.max_yaw_rate),
                "position_error" => format!(
                    "exceeds divergence.max_position_error = {}",
                    l.max_position_error
                ),
                _ => "is not finite".to_string(),
            };
            (k + 1, format!("{signal} {why}"))
        };
        Divergence {
            t: step as f64 * self.h,
            step,
            agent: self.agents[idx].id,
            signal: signal.into(),
            value: issue.value,
            reason,
        }
    }

    /// Runs the scenario to the horizon (or to divergence), calling every observer each step.
    pub fn run(&mut self, observers: &mut [&mut dyn Observer]) -> RunStatus {
        for k in 0..=self.n_steps {
            let t = k as f64 * self.h;
            let reference = self.trajectory.at(t);
            let issue = self.step_all(k, t, reference);
            let bad_command = issue.filter(|(_, x)| x.kind == 0);
            let frame = Frame {
                step: k,
                t,
                h: self.h,
                is_final: k == self.n_steps || bad_command.is_some(),
                reference,
                agents: &self.frames,
            };
            for o in observers.iter_mut() {
                o.observe(&frame);
            }
            if let Some((idx, x)) = issue {
                return RunStatus::Diverged(self.divergence(k, idx, x));
            }
            if k == self.n_steps {
                break;
            }
            std::mem::swap(&mut self.states, &mut self.next);
            std::mem::swap(&mut self.trig, &mut self.next_trig);
        }
        RunStatus::Completed
    }
}
