//! The law's values moved between lane types of the same width ([`echelon_lanes::relane`]):
//! a lane controller keeps its state as [`crate::lanes::LaneVector`] and computes on whichever
//! lane type the processor's instruction set runs best ([`echelon_lanes::LaneKernel`]), so each
//! step moves its inputs and state in and its outputs and state out. A move is no arithmetic:
//! every lane keeps its bits, and from a type to itself it is the identity. (The command chain's
//! own is beside its private fields, `CommandChain::relane`.)

use crate::adaptive::SigmaModEstimator;
use crate::controller::{ControlInput, ControlOutput, InnerLoopOutput};
use crate::filter::CommandFilter;
use crate::guidance::{GuidanceOutput, PlanarPose, StepHints, TargetPoint};
use echelon_lanes::{relane, Real};

/// `relane` for a struct whose named fields are all of the lane type.
macro_rules! relane_fields {
    ($name:ident { $($field:ident),* $(,)? }) => {
        impl<T: Real> $name<T> {
            /// The same values in lane type `U`.
            #[inline(always)]
            pub fn relane<U: Real<Array = T::Array>>(&self) -> $name<U> {
                $name { $($field: relane(self.$field)),* }
            }
        }
    };
}

relane_fields!(PlanarPose { x, y, psi, u });
relane_fields!(TargetPoint {
    x,
    y,
    course,
    course_rate,
    speed
});
relane_fields!(GuidanceOutput {
    e_x,
    e_y,
    b_x,
    b_y,
    phi_x,
    phi_y,
    beta,
    psi_d,
    u_d
});
relane_fields!(InnerLoopOutput {
    error,
    command,
    reference_rate,
    disturbance_estimate,
    network_output
});
relane_fields!(CommandFilter { value, rate });
relane_fields!(SigmaModEstimator { value });

impl<T: Real> StepHints<T> {
    /// The same hints in lane type `U`.
    #[inline(always)]
    pub fn relane<U: Real<Array = T::Array>>(&self) -> StepHints<U> {
        StepHints {
            course_sin_cos: self.course_sin_cos.map(|(s, c)| (relane(s), relane(c))),
            bounds: self.bounds,
        }
    }
}

impl<T: Real> ControlInput<T> {
    /// The same input in lane type `U`.
    #[inline(always)]
    pub fn relane<U: Real<Array = T::Array>>(&self) -> ControlInput<U> {
        ControlInput {
            t: self.t,
            pose: self.pose.relane(),
            yaw_rate: relane(self.yaw_rate),
            target: self.target.relane(),
            hints: self.hints.relane(),
        }
    }
}

impl<T: Real> ControlOutput<T> {
    /// The same output in lane type `U`.
    #[inline(always)]
    pub fn relane<U: Real<Array = T::Array>>(&self) -> ControlOutput<U> {
        ControlOutput {
            guidance: self.guidance.relane(),
            psi_d: relane(self.psi_d),
            heading_error: relane(self.heading_error),
            yaw_rate_demand: relane(self.yaw_rate_demand),
            heading_rate_estimate: relane(self.heading_rate_estimate),
            heading_estimate: relane(self.heading_estimate),
            yaw: self.yaw.relane(),
            speed: self.speed.relane(),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::cascade::{CascadeParams, CommandChain};
    use crate::controller::ControlInput;
    use crate::guidance::{PlanarPose, StepHints, TargetPoint};
    use crate::lanes::LaneVector;

    /// Moving an input to another lane type and back keeps every lane's bits, and a chain
    /// stepped after a round trip steps as one never moved.
    #[test]
    fn a_round_trip_keeps_every_bit() {
        let v =
            |i: usize| LaneVector::from_array(core::array::from_fn(|l| (i * 8 + l) as f64 - 0.5));
        let input = ControlInput {
            t: 1.25,
            pose: PlanarPose {
                x: v(0),
                y: v(1),
                psi: v(2),
                u: v(3),
            },
            yaw_rate: v(4),
            target: TargetPoint {
                x: v(5),
                y: v(6),
                course: v(7),
                course_rate: v(8),
                speed: v(9),
            },
            hints: StepHints {
                course_sin_cos: Some((v(10), v(11))),
                bounds: None,
            },
        };
        let back: ControlInput<LaneVector> = input.relane::<LaneVector>().relane();
        assert_eq!(back, input);
        let cascade = CascadeParams::default();
        let (mut moved, mut kept) = (
            CommandChain::<LaneVector>::default(),
            CommandChain::default(),
        );
        for _ in 0..3 {
            for chain in [&mut moved, &mut kept] {
                let refs = chain.references(&cascade.guidance, &cascade.envelope, &input, |h| {
                    h.heading_error
                });
                chain.advance(cascade.filters(), &refs, 0.01);
            }
            moved = moved.relane::<LaneVector>().relane();
            assert_eq!(moved, kept);
        }
    }
}
