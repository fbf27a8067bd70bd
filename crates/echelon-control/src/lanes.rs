//! [`LANES`] (eight) agents per call: the controllers of the fast arithmetic, and the packing
//! of their inputs into SIMD lanes and of the lanes' outputs back into each agent's outputs.
//!
//! A law written over [`echelon_lanes::Real`] evaluates every lane with the same operations as
//! it evaluates one `f64`, lane by lane, so an agent's result does not depend on which agents
//! share its call or in which lane it sits (a test checks it). Its functions are the fast ones
//! ([`echelon_lanes::fast`]), so it departs from the exact (`f64`, libm) arithmetic by a few
//! units in the last place per call, which the closed loop then carries.

use crate::controller::{ControlInput, ControlOutput};
use crate::guidance::StepHints;
use crate::relane::LaneSplit;
/// The number type of the fast arithmetic: eight f64 lanes. Eight rather than four because the
/// law is a long chain of dependent operations per agent (guidance, then filters, then the
/// networks): eight agents give the processor twice the independent work per instruction
/// window, measured at 0.90× the time of four lanes for `run --fast --agents 1000`
/// (docs/performance.md, "Eight lanes"). Any lane count gives each agent the same bits.
pub use echelon_lanes::Lanes8 as LaneVector;
use echelon_lanes::{Isa, LaneKernel, Real};

/// Agents per call (the lanes of [`LaneVector`]).
pub const LANES: usize = LaneVector::LANES;

/// A controller of [`LANES`] agents at once, one per lane (the engine's fast arithmetic).
///
/// Its working memory, [`LaneController::memory_len`] f64s that start at zero, is kept by the
/// caller and handed to every call: the engine keeps every group's in one arena, side by side
/// in group order (the proposed law's RBF weights: 2 × 301 nodes × 8 lanes per group).
pub trait LaneController: Send {
    /// How many f64s of working memory every call takes.
    fn memory_len(&self) -> usize;

    /// Computes the commands of every lane's agent at t_k and advances their states, and
    /// `memory`, to t_k + h ([`crate::controller::FormationController::step`] for every lane).
    fn step_lanes(
        &mut self,
        memory: &mut [f64],
        input: &ControlInput<LaneVector>,
        h: f64,
    ) -> ControlOutput<LaneVector>;

    /// A copy with its own state (its memory is the caller's to copy).
    fn clone_box(&self) -> Box<dyn LaneController>;

    /// A hint that `step_lanes` on `memory` is about to run: the controller may ask the
    /// processor to bring the part of it the step will use into cache. Changes no result;
    /// nothing by default.
    #[inline]
    fn prefetch(&self, _memory: &[f64]) {}
}

/// A law written over [`echelon_lanes::Real`] whose lane step can be compiled for the
/// processor's instruction set: [`LaneLaw::step_inlined`] must be `#[inline(always)]`, and so must
/// the law's hot path, without closures, so that the copy [`step_on`] compiles for AVX2 holds
/// all of it (what stays a call would run each of `Avx2x8`'s intrinsics out of line).
/// Every such law is a [`LaneController`] (stepped with [`Isa::current`]).
pub trait LaneLaw: Clone + Send + 'static {
    /// [`LaneController::memory_len`]; none by default.
    #[inline]
    fn memory_len(&self) -> usize {
        0
    }

    /// The law's step for every lane ([`LaneController::step_lanes`]), always inlined,
    /// computed in lane type `L` (its state kept as [`LaneVector`], moved in and out:
    /// [`crate::relane`]).
    fn step_inlined<L: Real<Array = [f64; LANES]>>(
        &mut self,
        memory: &mut [f64],
        input: &ControlInput<L>,
        h: f64,
    ) -> ControlOutput<L>;

    /// [`LaneController::prefetch`]; nothing by default.
    #[inline]
    fn prefetch_lanes(&self, _memory: &[f64]) {}
}

impl<C: LaneLaw> LaneController for C {
    #[inline]
    fn memory_len(&self) -> usize {
        LaneLaw::memory_len(self)
    }

    #[inline]
    fn step_lanes(
        &mut self,
        memory: &mut [f64],
        input: &ControlInput<LaneVector>,
        h: f64,
    ) -> ControlOutput<LaneVector> {
        step_on(Isa::current(), self, memory, input, h)
    }

    fn clone_box(&self) -> Box<dyn LaneController> {
        Box::new(self.clone())
    }

    #[inline]
    fn prefetch(&self, memory: &[f64]) {
        self.prefetch_lanes(memory);
    }
}

/// One call of a lane law, as the computation [`Isa::run`] compiles.
struct LaneStep<'a, C> {
    law: &'a mut C,
    memory: &'a mut [f64],
    input: &'a ControlInput<LaneVector>,
    h: f64,
}

impl<C: LaneLaw> LaneKernel for LaneStep<'_, C> {
    type Output = ControlOutput<LaneVector>;
    #[inline(always)]
    fn compute<L: Real<Array = [f64; LANES]>>(self) -> ControlOutput<LaneVector> {
        let input = self.input.relane::<L>();
        self.law.step_inlined(self.memory, &input, self.h).relane()
    }
}

/// `law`'s step for every lane on its working memory `memory`, compiled for `isa` (the
/// baseline where the processor lacks it): what a [`LaneController`] runs, with
/// [`Isa::current`].
#[inline]
pub fn step_on<C: LaneLaw>(
    isa: Isa,
    law: &mut C,
    memory: &mut [f64],
    input: &ControlInput<LaneVector>,
    h: f64,
) -> ControlOutput<LaneVector> {
    isa.run_lanes(LaneStep {
        law,
        memory,
        input,
        h,
    })
}

/// A lane controller with its own working memory: the controller of one group of [`LANES`]
/// agents outside the engine's arena (tests, a single group).
pub struct LaneGroup {
    controller: Box<dyn LaneController>,
    memory: Vec<f64>,
}

impl LaneGroup {
    /// `controller` with its memory at zero.
    pub fn new(controller: Box<dyn LaneController>) -> Self {
        let memory = vec![0.0; controller.memory_len()];
        Self { controller, memory }
    }

    /// [`LaneController::step_lanes`] on this group's memory.
    pub fn step(&mut self, input: &ControlInput<LaneVector>, h: f64) -> ControlOutput<LaneVector> {
        self.controller.step_lanes(&mut self.memory, input, h)
    }
}

/// The [`LANES`] inputs side by side. They must be of one step (one `t`). A course whose sin and
/// cos were not given is given here, from libm as the caller would have computed it, so every
/// lane sees the same values whether or not its caller gave them.
pub fn pack(inputs: &[ControlInput; LANES]) -> ControlInput<LaneVector> {
    #[inline(always)]
    fn lanes_of(inputs: &[ControlInput; LANES], f: impl Fn(&ControlInput) -> f64) -> LaneVector {
        LaneVector::from_array(inputs.each_ref().map(f))
    }
    let lanes = |f: fn(&ControlInput) -> f64| lanes_of(inputs, f);
    let course_sin_cos = inputs.each_ref().map(|i| {
        i.hints
            .course_sin_cos
            .unwrap_or_else(|| i.target.course.sin_cos())
    });
    let bounds = inputs[0].hints.bounds;
    let same_bounds = inputs.iter().all(|i| i.hints.bounds == bounds);
    ControlInput {
        t: inputs[0].t,
        pose: LaneSplit::gather_by(inputs, |i| &i.pose),
        yaw_rate: lanes(|i| i.yaw_rate),
        target: LaneSplit::gather_by(inputs, |i| &i.target),
        hints: StepHints {
            course_sin_cos: Some((
                LaneVector::from_array(course_sin_cos.map(|sc| sc.0)),
                LaneVector::from_array(course_sin_cos.map(|sc| sc.1)),
            )),
            bounds: if same_bounds { bounds } else { None },
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cascade::CascadeParams;
    use crate::controller::FormationController;
    use crate::envelope::Envelope;
    use crate::guidance::{GuidanceMode, PlanarPose, TargetPoint};
    use crate::proposed::{DetachedProposedController, ProposedController, ProposedParams};
    use crate::test_support::splitmix;

    /// A follower near its slot on a circle, with a made-up yaw-rate and speed response (the
    /// controller test needs inputs that move, not a plant).
    fn inputs(state: &mut u64, t: f64) -> [ControlInput; LANES] {
        core::array::from_fn(|_| {
            let mut next = |lo: f64, hi: f64| lo + (hi - lo) * splitmix(state);
            let course = next(-3.0, 3.0);
            ControlInput {
                t,
                pose: PlanarPose {
                    x: next(-30.0, 30.0),
                    y: next(-30.0, 30.0),
                    psi: course + next(-0.5, 0.5),
                    u: next(8.0, 12.0),
                },
                yaw_rate: next(-0.3, 0.3),
                target: TargetPoint {
                    x: next(-30.0, 30.0),
                    y: next(-30.0, 30.0),
                    course,
                    course_rate: next(-0.1, 0.1),
                    speed: 10.0,
                },
                hints: StepHints::default(),
            }
        })
    }

    /// `pack` puts every input's fields in its lane: the course's sin and cos from the hints
    /// where given, from libm where not; the bounds only when every lane has the same.
    #[test]
    fn pack_puts_each_input_in_its_lane() {
        use crate::bound::BoundValue;
        let bound = |b: f64| BoundValue { b, b_dot: 0.0 };
        let mut state = 5u64;
        for round in 0..4 {
            let mut inp = inputs(&mut state, 0.5);
            for (l, i) in inp.iter_mut().enumerate() {
                if l % 3 != 0 {
                    i.hints.course_sin_cos = Some((0.1 * l as f64, -0.2));
                }
                // Rounds 0 and 1: one bound for all; rounds 2 and 3: lane 5's differs.
                let b = if round >= 2 && l == 5 { 2.0 } else { 1.0 };
                i.hints.bounds = Some((bound(b), bound(3.0)));
            }
            let p = pack(&inp);
            let lanes = |v: LaneVector| v.to_array();
            for (l, i) in inp.iter().enumerate() {
                let got = [
                    lanes(p.pose.x)[l],
                    lanes(p.pose.y)[l],
                    lanes(p.pose.psi)[l],
                    lanes(p.pose.u)[l],
                    lanes(p.yaw_rate)[l],
                    lanes(p.target.x)[l],
                    lanes(p.target.y)[l],
                    lanes(p.target.course)[l],
                    lanes(p.target.course_rate)[l],
                    lanes(p.target.speed)[l],
                ];
                let want = [
                    i.pose.x,
                    i.pose.y,
                    i.pose.psi,
                    i.pose.u,
                    i.yaw_rate,
                    i.target.x,
                    i.target.y,
                    i.target.course,
                    i.target.course_rate,
                    i.target.speed,
                ];
                assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits), "lane {l}");
                let (sin, cos) = i
                    .hints
                    .course_sin_cos
                    .unwrap_or_else(|| i.target.course.sin_cos());
                let (s, c) = p.hints.course_sin_cos.unwrap();
                assert_eq!((lanes(s)[l], lanes(c)[l]), (sin, cos), "lane {l}");
            }
            assert_eq!(p.t, 0.5);
            assert_eq!(p.hints.bounds.is_some(), round < 2, "round {round}");
        }
    }

    /// The law compiled for each instruction set this processor has (`Isa::run`: the
    /// baseline, AVX2, AVX-512) gives the same bits, step after step, for both lane laws, in
    /// every guidance mode.
    #[test]
    fn every_instruction_set_gives_the_same_bits() {
        use crate::baseline::fixed_time_smc::{FixedTimeSmcController, FixedTimeSmcParams};
        use echelon_lanes::Isa;
        let bits = |o: &ControlOutput<LaneVector>| {
            o.split()
                .iter()
                .flat_map(|a| {
                    [
                        a.yaw.command,
                        a.speed.command,
                        a.psi_d,
                        a.yaw_rate_demand,
                        a.yaw.network_output,
                        a.speed.disturbance_estimate,
                        a.guidance.phi_x,
                        a.guidance.u_d,
                    ]
                })
                .map(f64::to_bits)
                .collect::<Vec<u64>>()
        };
        let isas = Isa::available();
        for mode in [
            GuidanceMode::Paper,
            GuidanceMode::Robust,
            GuidanceMode::Recover,
        ] {
            let mut cascade = CascadeParams::default();
            cascade.guidance.mode = mode;
            let params = ProposedParams::default();
            let smc = FixedTimeSmcParams::default();
            let mut proposed: Vec<_> = isas
                .iter()
                .map(|_| DetachedProposedController::<LaneVector>::for_lanes(&cascade, &params))
                .collect();
            let mut weights = vec![vec![0.0; proposed[0].weights_len()]; isas.len()];
            let mut baseline: Vec<_> = isas
                .iter()
                .map(|_| FixedTimeSmcController::<LaneVector>::for_lanes(&cascade, &smc))
                .collect();
            let mut state = 23u64;
            for k in 0..400 {
                let input = pack(&inputs(&mut state, 0.01 * f64::from(k)));
                let mut first = None;
                for (i, isa) in isas.iter().enumerate() {
                    let p = &mut proposed[i];
                    let p = bits(&step_on(*isa, p, &mut weights[i], &input, 0.01));
                    let b = bits(&step_on(*isa, &mut baseline[i], &mut [], &input, 0.01));
                    let want = first.get_or_insert_with(|| (p.clone(), b.clone()));
                    assert!(*want == (p, b), "{mode:?} step {k}: {isa:?} differs");
                }
            }
        }
    }

    /// Every lane's output, unpacked, is the same bits whichever agents share the call and in
    /// which lane each sits: the agents stepped as [a, b, …, h] and as [h, …, b, a].
    #[test]
    fn an_agent_gets_the_same_bits_in_any_lane() {
        let cascade = CascadeParams::default();
        let params = ProposedParams::default();
        let group = || {
            let law = DetachedProposedController::<LaneVector>::for_lanes(&cascade, &params);
            LaneGroup::new(Box::new(law))
        };
        let (mut forward, mut backward) = (group(), group());
        let mut state = 11u64;
        for k in 0..300 {
            let inp = inputs(&mut state, 0.01 * f64::from(k));
            let mut reversed = inp;
            reversed.reverse();
            let a = forward.step(&pack(&inp), 0.01).split();
            let b = backward.step(&pack(&reversed), 0.01).split();
            for l in 0..LANES {
                let (x, y) = (a[l], b[LANES - 1 - l]);
                assert_eq!(
                    x.yaw.command.to_bits(),
                    y.yaw.command.to_bits(),
                    "step {k} lane {l}"
                );
                assert_eq!(x.speed.command.to_bits(), y.speed.command.to_bits());
                assert_eq!(x.psi_d.to_bits(), y.psi_d.to_bits());
                assert_eq!(
                    x.yaw.network_output.to_bits(),
                    y.yaw.network_output.to_bits()
                );
            }
        }
    }

    /// [`LANES`] agents per call (fast functions) follow each agent stepped alone (f64, libm) to a
    /// few units in the last place per step, in every guidance mode, with and without an
    /// envelope that clamps: the same law. Over 1 s of made-up inputs the commands stay
    /// within 1e-9 relative (the inputs do not feed back, so nothing amplifies the
    /// difference).
    #[test]
    fn agents_in_lanes_follow_each_alone() {
        let mut overall = 0.0f64;
        for mode in [
            GuidanceMode::Paper,
            GuidanceMode::Robust,
            GuidanceMode::Recover,
        ] {
            for envelope in [
                Envelope::UNLIMITED,
                Envelope {
                    lateral_accel_max: Some(2.0),
                    yaw_rate_max: Some(0.4),
                    speed_min: Some(9.0),
                    speed_max: Some(11.0),
                    wind: Some([1.0, -2.0]),
                },
            ] {
                let mut cascade = CascadeParams::default();
                cascade.guidance.mode = mode;
                cascade.envelope = envelope;
                let params = ProposedParams::default();
                let law = DetachedProposedController::<LaneVector>::for_lanes(&cascade, &params);
                let mut lanes = LaneGroup::new(Box::new(law));
                let mut alone: [ProposedController; LANES] =
                    core::array::from_fn(|_| ProposedController::new(&cascade, &params));
                let mut state = 5u64;
                let mut worst = 0.0f64;
                for k in 0..100 {
                    let inp = inputs(&mut state, 0.01 * f64::from(k));
                    let together = lanes.step(&pack(&inp), 0.01).split();
                    for l in 0..LANES {
                        let one = alone[l].step(&inp[l], 0.01);
                        for (a, b) in [
                            (together[l].yaw.command, one.yaw.command),
                            (together[l].speed.command, one.speed.command),
                            (together[l].psi_d, one.psi_d),
                            (together[l].yaw_rate_demand, one.yaw_rate_demand),
                            (together[l].heading_estimate, one.heading_estimate),
                        ] {
                            worst = worst.max((a - b).abs() / b.abs().max(1.0));
                        }
                    }
                }
                assert!(worst <= 1e-9, "{mode:?} {envelope:?}: {worst:e}");
                overall = overall.max(worst);
            }
        }
        // And the lanes do compute with the fast functions, not libm's.
        assert!(overall > 0.0);
    }
}
