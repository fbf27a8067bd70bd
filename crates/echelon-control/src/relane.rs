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
use echelon_lanes::{relane, Lanes8, Real};

/// The lanes a [`LaneSplit`] splits (the lane controllers' `LaneVector`).
const LANES: usize = Lanes8::LANES;

/// A struct of [`Lanes8`] values (the lane controllers' `LaneVector`) taken apart into one struct per lane and put back
/// together: how a lane controller's inputs are packed and its outputs handed to each agent.
/// Only moves: every lane keeps its bits.
///
/// The `_by` forms reach the per-lane struct through a projection (`part`), e.g. the control
/// output inside an agent's frame: each field then moves straight between the lane value and
/// its place, with no array of per-lane structs built on the way (which cost a second copy of
/// every value, nested structs twice over; docs/performance.md).
pub trait LaneSplit: Sized {
    /// The struct of one lane.
    type One: Copy + Default;
    /// Lane `l` into `part(&mut slots[l])`, lane 0 first; lanes past the last slot are dropped
    /// (the spare lanes of a short group).
    fn split_into_by<S>(&self, slots: &mut [S], part: impl Fn(&mut S) -> &mut Self::One + Copy);
    /// `part(&items[l])` into lane `l`.
    fn gather_by<S>(items: &[S; LANES], part: impl Fn(&S) -> &Self::One + Copy) -> Self;
    /// Lane `l` into `slots[l]` ([`LaneSplit::split_into_by`] with no projection).
    #[inline(always)]
    fn split_into(&self, slots: &mut [Self::One]) {
        self.split_into_by(slots, |s| s);
    }
    /// Each lane's struct, lane 0 first.
    #[inline]
    fn split(&self) -> [Self::One; LANES] {
        let mut out = [Self::One::default(); LANES];
        self.split_into(&mut out);
        out
    }
    /// `items[l]` into lane `l`.
    #[inline(always)]
    fn gather(items: &[Self::One; LANES]) -> Self {
        Self::gather_by(items, |i| i)
    }
}

/// For a struct whose fields are lane values (the first list) or such structs (`nested`): its
/// `relane` and its [`LaneSplit`], from one list of its fields.
macro_rules! lane_fields {
    ($name:ident { $($field:ident),* $(,)? } $(nested { $($inner:ident),* $(,)? })?) => {
        impl<T: Real> $name<T> {
            /// The same values in lane type `U`.
            #[inline(always)]
            pub fn relane<U: Real<Array = T::Array>>(&self) -> $name<U> {
                $name {
                    $($field: relane(self.$field),)*
                    $($($inner: self.$inner.relane(),)*)?
                }
            }
        }

        impl LaneSplit for $name<Lanes8> {
            type One = $name;
            #[inline(always)]
            fn split_into_by<S>(
                &self,
                slots: &mut [S],
                part: impl Fn(&mut S) -> &mut $name + Copy,
            ) {
                $(let $field = self.$field.to_array();)*
                for (l, slot) in slots.iter_mut().take(LANES).enumerate() {
                    let one = part(slot);
                    $(one.$field = $field[l];)*
                }
                $($(self.$inner.split_into_by(slots, move |s| &mut part(s).$inner);)*)?
            }
            #[inline(always)]
            fn gather_by<S>(items: &[S; LANES], part: impl Fn(&S) -> &$name + Copy) -> Self {
                $name {
                    $($field: Lanes8::from_array(core::array::from_fn(|l| part(&items[l]).$field)),)*
                    $($($inner: LaneSplit::gather_by(items, move |i| &part(i).$inner),)*)?
                }
            }
        }
    };
}

lane_fields!(PlanarPose { x, y, psi, u });
lane_fields!(TargetPoint {
    x,
    y,
    course,
    course_rate,
    speed
});
lane_fields!(GuidanceOutput {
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
lane_fields!(InnerLoopOutput {
    error,
    command,
    reference_rate,
    disturbance_estimate,
    network_output
});
lane_fields!(CommandFilter { value, rate });
lane_fields!(SigmaModEstimator { value });
lane_fields!(ControlOutput {
    psi_d,
    heading_error,
    yaw_rate_demand,
    heading_rate_estimate,
    heading_estimate
} nested {
    guidance,
    yaw,
    speed
});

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

#[cfg(test)]
mod tests {
    use crate::cascade::{CascadeParams, CommandChain};
    use crate::controller::ControlInput;
    use crate::guidance::{PlanarPose, StepHints, TargetPoint};
    use crate::lanes::LaneVector;

    /// Splitting into lanes and gathering back keeps every bit, nested structs included; lane
    /// `l` of every field lands in the `l`-th struct; a short list of slots gets the first
    /// lanes only and the rest are left alone; through a projection, only the projected part
    /// of each slot is written.
    #[test]
    fn a_split_and_a_gather_move_each_lane_whole() {
        use super::LaneSplit;
        use crate::controller::{ControlOutput, InnerLoopOutput};
        let mut next = 0.0;
        let mut v = || {
            next += 1.0;
            LaneVector::from_array(core::array::from_fn(|l| next * 100.0 + l as f64 + 0.25))
        };
        let inner = |v: &mut dyn FnMut() -> LaneVector| InnerLoopOutput {
            error: v(),
            command: v(),
            reference_rate: v(),
            disturbance_estimate: v(),
            network_output: v(),
        };
        let mut out = ControlOutput::<LaneVector> {
            psi_d: v(),
            heading_error: v(),
            yaw_rate_demand: v(),
            heading_rate_estimate: v(),
            heading_estimate: v(),
            ..ControlOutput::default()
        };
        out.guidance.e_x = v();
        out.guidance.u_d = v();
        out.yaw = inner(&mut v);
        out.speed = inner(&mut v);
        let lanes = out.split();
        assert_eq!(ControlOutput::gather(&lanes), out);
        for (l, one) in lanes.iter().enumerate() {
            assert_eq!(one.heading_estimate, out.heading_estimate.to_array()[l]);
            assert_eq!(one.guidance.u_d, out.guidance.u_d.to_array()[l]);
            assert_eq!(
                one.speed.network_output,
                out.speed.network_output.to_array()[l]
            );
        }
        let mut short = [ControlOutput::default(); 3];
        out.split_into(&mut short);
        assert_eq!(short, lanes[..3]);
        // Through a projection: each lane into the field of a larger struct, the rest of
        // which stays as it was; and gathered back from there.
        let mut framed = [(7_u8, ControlOutput::default(), 9_u8); super::LANES];
        out.split_into_by(&mut framed, |f| &mut f.1);
        assert!(framed.iter().all(|f| f.0 == 7 && f.2 == 9));
        assert!(framed.iter().zip(&lanes).all(|(f, one)| f.1 == *one));
        assert_eq!(ControlOutput::gather_by(&framed, |f| &f.1), out);
        let pose = PlanarPose {
            x: v(),
            y: v(),
            psi: v(),
            u: v(),
        };
        assert_eq!(PlanarPose::gather(&pose.split()), pose);
    }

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
