//! Predefined-performance guidance (§7): path-frame errors, the barrier helper Φ, the desired
//! heading ψ_d and the desired speed u_d, with the implementation guards of §7.7.

use crate::bound::{BoundValue, PerformanceBound};
use crate::config::{require_non_negative, require_positive, ConfigError};
use core::f64::consts::{FRAC_1_SQRT_2, PI};
use echelon_lanes::{choose, Real};
use serde::{Deserialize, Serialize};

/// How Φ behaves once |e| leaves the inner half of the bound (§7.7, A7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GuidanceMode {
    /// The printed law: sin(π e²/b²) everywhere; |e| → √2·b is a stable trap once |e| > b.
    #[default]
    Paper,
    /// \[OPT\] sin(π e²/b²) replaced by 1 when π e²/b² > π/2, giving ż = −k/π out there.
    Robust,
    /// \[OPT\] `robust`, plus a linear pull −(k/2)(e − sgn(e)·b/√2) beyond |e| = b/√2, so
    /// that a vehicle thrown far outside a bound that has already shrunk comes back at a
    /// speed set by its distance, not by b (robust's pull there is only about k·b/π). Equal
    /// to `robust` (and to the paper) inside |e| ≤ b/√2 and continuous at b/√2; outside it
    /// d/dt(|e| − b/√2) ≤ −(k/2)(|e| − b/√2) under ideal kinematics.
    Recover,
}

/// Where the follower's desired point is and how it moves (§7.1). `T` is `f64` for one agent,
/// a SIMD lane type for several ([`guide`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TargetPoint<T = f64> {
    /// Desired position x_i,d = x_j + Δx_ij \[m\].
    pub x: T,
    /// Desired position y_i,d = y_j + Δy_ij \[m\].
    pub y: T,
    /// Course of the desired point ψ_ij,d \[rad\] (A1).
    pub course: T,
    /// Course rate ψ̇_ij,d \[rad/s\], used only with frame rotation on.
    pub course_rate: T,
    /// Speed of the desired point U_ij,d \[m/s\] (A2).
    pub speed: T,
}

/// Planar kinematic state the guidance needs from the follower (`T` as in [`TargetPoint`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlanarPose<T = f64> {
    /// Position x \[m\].
    pub x: T,
    /// Position y \[m\].
    pub y: T,
    /// Heading ψ \[rad\].
    pub psi: T,
    /// Speed u \[m/s\].
    pub u: T,
}

/// Guidance parameters (§7.5, §7.7, §15.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GuidanceParams {
    /// Cross-track gain k_y \[1/s\]. Default 1.01.
    pub k_y: f64,
    /// Along-track gain k_v \[1/s\]. Default 1.1.
    pub k_v: f64,
    /// Bound on the along-track error b_x(t). Default 2 + 40 e^{−0.2t} m.
    pub bound_x: PerformanceBound,
    /// Bound on the cross-track error b_y(t). Default 2 + 40 e^{−0.2t} m.
    pub bound_y: PerformanceBound,
    /// `paper` (default) or `robust` (A7).
    pub mode: GuidanceMode,
    /// \[OPT\] Add the frame-rotation terms dropped by the paper (A5). Default false.
    pub frame_rotation: bool,
    /// Floor on the speed dividing Φ_y in the arcsin \[m/s\] (A6). Default 0.5.
    pub u_min: f64,
    /// Clip of the arcsin argument, in (0, 1] (A6). Default 0.99.
    pub asin_clip: f64,
    /// Floor on cos β in the speed law (A6). Default 0.1.
    pub cos_beta_min: f64,
    /// Lower saturation of u_d \[m/s\]. Default 0.
    pub u_d_min: f64,
    /// Upper saturation of u_d \[m/s\]. Default 60.
    pub u_d_max: f64,
    /// Along-track pull of `recover` mode beyond b_x/√2 \[1/s\]. Default k_v/2 (the small-e
    /// slope of the barrier law).
    pub recover_gain_x: Option<f64>,
    /// Cross-track pull of `recover` mode beyond b_y/√2 \[1/s\]. Default k_y/2, capped at
    /// half the envelope's yaw-rate limit when the law has one ([`crate::cascade`]): a
    /// vehicle cannot steer onto its line faster than it turns.
    pub recover_gain_y: Option<f64>,
}

impl Default for GuidanceParams {
    fn default() -> Self {
        Self {
            k_y: 1.01,
            k_v: 1.1,
            bound_x: PerformanceBound::default(),
            bound_y: PerformanceBound::default(),
            mode: GuidanceMode::Paper,
            frame_rotation: false,
            u_min: 0.5,
            asin_clip: 0.99,
            cos_beta_min: 0.1,
            u_d_min: 0.0,
            u_d_max: 60.0,
            recover_gain_x: None,
            recover_gain_y: None,
        }
    }
}

impl GuidanceParams {
    /// The pull gains (x, y) of `recover` mode, defaults filled in.
    pub fn recover_gains(&self) -> (f64, f64) {
        (
            self.recover_gain_x.unwrap_or(0.5 * self.k_v),
            self.recover_gain_y.unwrap_or(0.5 * self.k_y),
        )
    }

    /// Checks gains, bounds and guards; the gains must also beat 2·sup|ḃ/b| (§7.6, A9).
    pub fn validate(&self) -> Result<(), ConfigError> {
        require_positive("k_y", self.k_y)?;
        require_positive("k_v", self.k_v)?;
        self.bound_x.validate().map_err(|e| e.within("bound_x"))?;
        self.bound_y.validate().map_err(|e| e.within("bound_y"))?;
        for (name, k, bound) in [
            ("k_y", self.k_y, &self.bound_y),
            ("k_v", self.k_v, &self.bound_x),
        ] {
            let need = 2.0 * bound.max_relative_rate();
            if k <= need {
                return Err(ConfigError::new(
                    name,
                    format!(
                        "must exceed 2·sup|ḃ/b| = {need:.4} for the barrier to contract (got {k})"
                    ),
                ));
            }
        }
        require_positive("u_min", self.u_min)?;
        if !(self.asin_clip > 0.0 && self.asin_clip <= 1.0) {
            return Err(ConfigError::new(
                "asin_clip",
                format!("must lie in (0, 1] (got {})", self.asin_clip),
            ));
        }
        if !(self.cos_beta_min > 0.0 && self.cos_beta_min <= 1.0) {
            return Err(ConfigError::new(
                "cos_beta_min",
                format!("must lie in (0, 1] (got {})", self.cos_beta_min),
            ));
        }
        require_non_negative("u_d_min", self.u_d_min)?;
        require_positive("u_d_max", self.u_d_max)?;
        if self.u_d_max <= self.u_d_min {
            return Err(ConfigError::new(
                "u_d_max",
                format!(
                    "must exceed u_d_min = {} (got {})",
                    self.u_d_min, self.u_d_max
                ),
            ));
        }
        for (name, gain) in [
            ("recover_gain_x", self.recover_gain_x),
            ("recover_gain_y", self.recover_gain_y),
        ] {
            if let Some(g) = gain {
                require_positive(name, g)?;
            }
        }
        Ok(())
    }
}

/// Everything the guidance computed at one instant (for recording and the inner loops; `T` as
/// in [`TargetPoint`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GuidanceOutput<T = f64> {
    /// Along-track error e_x \[m\] (§7.2); > 0 means ahead of the slot.
    pub e_x: T,
    /// Cross-track error e_y \[m\] (§7.2); > 0 means left of the path.
    pub e_y: T,
    /// b_x(t) \[m\].
    pub b_x: T,
    /// b_y(t) \[m\].
    pub b_y: T,
    /// Φ(e_x, …, k_v) \[m/s\].
    pub phi_x: T,
    /// Φ(e_y, …, k_y) \[m/s\].
    pub phi_y: T,
    /// β = ψ_ij,d − ψ \[rad\].
    pub beta: T,
    /// Desired heading ψ_d (§7.5) \[rad\], in (course − π/2, course + π/2).
    pub psi_d: T,
    /// Desired speed u_d (§7.5) \[m/s\], after the guards.
    pub u_d: T,
}

/// Below this |e|/b, Φ uses its series form (ḃ/b − k/2)·e to avoid 0/0 (§7.5).
const PHI_SERIES_THRESHOLD: f64 = 1e-6;

/// The barrier helper Φ(e, b, ḃ, k) = ḃe/b − (k b²/(2πe))·sin(πe²/b²) (§7.5), or its robust
/// variant (§7.7), or `recover` with the pull gain k/2. Continuous at e = 0 with Φ(0) = 0.
pub fn barrier_phi<L: Real>(e: L, b: L, b_dot: L, k: f64, mode: GuidanceMode) -> L {
    barrier_phi_with_pull(e, b, b_dot, k, mode, L::splat(0.5 * k))
}

/// [`barrier_phi`] with the pull gain of `recover` mode given (ignored in the other modes).
#[inline(always)]
pub fn barrier_phi_with_pull<L: Real>(
    e: L,
    b: L,
    b_dot: L,
    k: f64,
    mode: GuidanceMode,
    pull: L,
) -> L {
    let ratio = e / b;
    let series = ratio.abs().lt(L::splat(PHI_SERIES_THRESHOLD));
    choose!(
        L,
        series,
        (b_dot / b - L::splat(0.5 * k)) * e,
        barrier_phi_full(e, b, b_dot, k, mode, pull, ratio),
    )
}

/// [`barrier_phi_with_pull`] away from e = 0 (its closed form), given e/b.
#[inline(always)]
fn barrier_phi_full<L: Real>(
    e: L,
    b: L,
    b_dot: L,
    k: f64,
    mode: GuidanceMode,
    pull: L,
    ratio: L,
) -> L {
    let angle = L::splat(PI) * ratio * ratio;
    let outside = L::splat(0.5 * PI).lt(angle);
    let s = match mode {
        GuidanceMode::Robust | GuidanceMode::Recover => {
            choose!(L, outside, L::splat(1.0), angle.sin())
        }
        GuidanceMode::Paper => angle.sin(),
    };
    let phi = b_dot * ratio - L::splat(k) * b * s / (L::splat(2.0 * PI) * ratio);
    if mode == GuidanceMode::Recover {
        choose!(
            L,
            outside,
            phi - pull * (e - L::splat(FRAC_1_SQRT_2) * b.copysign(e)),
            phi,
        )
    } else {
        phi
    }
}

/// Path-frame errors \[e_x, e_y\] = R(ψ_ij,d)ᵀ (p − p_d) (§7.2), with the course's sin and cos.
#[inline(always)]
pub fn path_frame_errors<L: Real>(
    pose: &PlanarPose<L>,
    target: &TargetPoint<L>,
    sin_c: L,
    cos_c: L,
) -> (L, L) {
    let dx = pose.x - target.x;
    let dy = pose.y - target.y;
    (cos_c * dx + sin_c * dy, -sin_c * dx + cos_c * dy)
}

/// Values of one step that the caller may already have: computed once for a whole swarm
/// (the bounds, the course of a shared reference) or left over from another agent's step.
/// Each given value must be exactly what its field says; then the guidance gives bit-for-bit
/// the same result as without it, only faster.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepHints<T = f64> {
    /// `target.course.sin_cos()`.
    pub course_sin_cos: Option<(T, T)>,
    /// `(params.bound_x.at(t), params.bound_y.at(t))` for the controller's own guidance
    /// parameters at the step's time.
    pub bounds: Option<(BoundValue, BoundValue)>,
}

impl StepHints<f64> {
    /// The bounds `(b_x(t), b_y(t))` of `params`, as [`compute`] evaluates them.
    pub fn bounds_of(params: &GuidanceParams, t: f64) -> (BoundValue, BoundValue) {
        let bx = params.bound_x.at(t);
        // The paper uses one bound for both axes: evaluate it once then.
        let by = if params.bound_y == params.bound_x {
            bx
        } else {
            params.bound_y.at(t)
        };
        (bx, by)
    }
}

/// Computes the errors, bounds and the desired heading and speed at time `t` (§7.5, §7.7).
pub fn compute(
    params: &GuidanceParams,
    t: f64,
    pose: &PlanarPose,
    target: &TargetPoint,
) -> GuidanceOutput {
    compute_with(params, t, pose, target, &StepHints::default())
}

/// [`compute`] using the values of `hints` instead of evaluating them again (for one agent,
/// or for several side by side in SIMD lanes).
#[inline(always)]
pub fn compute_with<T: Real>(
    params: &GuidanceParams,
    t: f64,
    pose: &PlanarPose<T>,
    target: &TargetPoint<T>,
    hints: &StepHints<T>,
) -> GuidanceOutput<T> {
    let (pull_x, pull_y) = params.recover_gains();
    compute_with_pulls(
        params,
        t,
        pose,
        target,
        hints,
        (T::splat(pull_x), T::splat(pull_y)),
    )
}

/// [`compute_with`] with the pull gains of `recover` mode given per lane (a vehicle's
/// envelope may cap its cross-track pull, [`crate::cascade::CommandChain::references`]).
#[inline(always)]
pub fn compute_with_pulls<T: Real>(
    params: &GuidanceParams,
    t: f64,
    pose: &PlanarPose<T>,
    target: &TargetPoint<T>,
    hints: &StepHints<T>,
    pulls: (T, T),
) -> GuidanceOutput<T> {
    let course_sin_cos = match hints.course_sin_cos {
        Some(sc) => sc,
        None => target.course.sin_cos(),
    };
    let bounds = match hints.bounds {
        Some(b) => b,
        None => StepHints::<f64>::bounds_of(params, t),
    };
    guide(params, pose, target, course_sin_cos, bounds, pulls)
}

/// The guidance of §7.5/§7.7 for one agent (`L = f64`: exactly [`compute_with`]'s
/// arithmetic) or for several side by side (SIMD lanes, one agent each, with the fast
/// functions), given the sin and cos of each desired course, the bounds at the step's time and
/// the pull gains of `recover` mode per lane.
#[inline(always)]
pub fn guide<L: Real>(
    params: &GuidanceParams,
    pose: &PlanarPose<L>,
    target: &TargetPoint<L>,
    (sin_c, cos_c): (L, L),
    (bx, by): (BoundValue, BoundValue),
    (pull_x, pull_y): (L, L),
) -> GuidanceOutput<L> {
    let (e_x, e_y) = path_frame_errors(pose, target, sin_c, cos_c);
    let (b_x, b_y) = (L::splat(bx.b), L::splat(by.b));
    let phi_x = barrier_phi_with_pull(
        e_x,
        b_x,
        L::splat(bx.b_dot),
        params.k_v,
        params.mode,
        pull_x,
    );
    let phi_y = barrier_phi_with_pull(
        e_y,
        b_y,
        L::splat(by.b_dot),
        params.k_y,
        params.mode,
        pull_y,
    );

    let (lateral, longitudinal) = if params.frame_rotation {
        (
            phi_y + target.course_rate * e_x,
            target.speed + phi_x - target.course_rate * e_y,
        )
    } else {
        (phi_y, target.speed + phi_x)
    };

    let clip = params.asin_clip;
    let argument =
        (lateral / pose.u.max(L::splat(params.u_min))).clamp(L::splat(-clip), L::splat(clip));
    let psi_d = target.course + argument.asin();

    let beta = target.course - pose.psi;
    let cos_beta = beta.cos().max(L::splat(params.cos_beta_min));
    let u_d = (longitudinal / cos_beta).clamp(L::splat(params.u_d_min), L::splat(params.u_d_max));

    GuidanceOutput {
        e_x,
        e_y,
        b_x,
        b_y,
        phi_x,
        phi_y,
        beta,
        psi_d,
        u_d,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Four agents guided at once (SIMD lanes, fast functions) agree with each guided alone
    /// (f64, libm) to rounding, in every mode, with and without frame rotation, and with the
    /// lanes of one call in different cases (the series form near e = 0, inside the bound,
    /// beyond b/√2 where `robust` and `recover` change the law).
    #[test]
    fn four_agents_guided_at_once_agree_with_each_alone() {
        use echelon_lanes::F64x4;
        let mut state = 7u64;
        let mut next =
            |lo: f64, hi: f64| lo + (hi - lo) * crate::test_support::splitmix(&mut state);
        let lanes = |v: [f64; 4]| F64x4::from_array(v);
        let close = |a: f64, b: f64, what: &str| {
            assert!(
                (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                "{what}: lanes {a}, alone {b}"
            );
        };
        for mode in [
            GuidanceMode::Paper,
            GuidanceMode::Robust,
            GuidanceMode::Recover,
        ] {
            for frame_rotation in [false, true] {
                let params = GuidanceParams {
                    mode,
                    frame_rotation,
                    ..GuidanceParams::default()
                };
                for round in 0..500 {
                    let t = next(0.0, 30.0);
                    let bounds = StepHints::bounds_of(&params, t);
                    let b = bounds.0.b;
                    // Errors of every kind: ~0 (series), inside, beyond b/√2, beyond b.
                    let scale = [1e-9 * b, 0.3 * b, 0.8 * b, 1.6 * b][round % 4];
                    let mut poses = [PlanarPose::default(); 4];
                    let mut targets = [TargetPoint::default(); 4];
                    for (p, g) in poses.iter_mut().zip(targets.iter_mut()) {
                        *g = TargetPoint {
                            x: next(-500.0, 500.0),
                            y: next(-500.0, 500.0),
                            course: next(-3.0, 3.0),
                            course_rate: next(-0.2, 0.2),
                            speed: next(5.0, 25.0),
                        };
                        *p = PlanarPose {
                            x: g.x + next(-scale, scale),
                            y: g.y + next(-scale, scale),
                            psi: g.course + next(-1.0, 1.0),
                            u: next(0.0, 30.0),
                        };
                    }
                    let field = |f: fn(&PlanarPose) -> f64| lanes(poses.each_ref().map(f));
                    let pose = PlanarPose {
                        x: field(|p| p.x),
                        y: field(|p| p.y),
                        psi: field(|p| p.psi),
                        u: field(|p| p.u),
                    };
                    let tfield = |f: fn(&TargetPoint) -> f64| lanes(targets.each_ref().map(f));
                    let target = TargetPoint {
                        x: tfield(|g| g.x),
                        y: tfield(|g| g.y),
                        course: tfield(|g| g.course),
                        course_rate: tfield(|g| g.course_rate),
                        speed: tfield(|g| g.speed),
                    };
                    let hints = StepHints {
                        course_sin_cos: Some(Real::sin_cos(target.course)),
                        bounds: Some(bounds),
                    };
                    let together = compute_with(&params, t, &pose, &target, &hints);
                    for i in 0..4 {
                        let hints = StepHints {
                            course_sin_cos: Some(targets[i].course.sin_cos()),
                            bounds: Some(bounds),
                        };
                        let alone = compute_with(&params, t, &poses[i], &targets[i], &hints);
                        for (name, lane, one) in [
                            ("e_x", together.e_x, alone.e_x),
                            ("e_y", together.e_y, alone.e_y),
                            ("phi_x", together.phi_x, alone.phi_x),
                            ("phi_y", together.phi_y, alone.phi_y),
                            ("psi_d", together.psi_d, alone.psi_d),
                            ("u_d", together.u_d, alone.u_d),
                        ] {
                            close(lane.to_array()[i], one, &format!("{mode:?} {name}"));
                        }
                    }
                }
            }
        }
    }

    /// [`compute_with`] is [`guide`] on one agent with the hints resolved and the default
    /// pull gains k/2.
    #[test]
    fn compute_is_guide_on_one_agent() {
        let params = GuidanceParams::default();
        let pose = PlanarPose {
            x: 3.0,
            y: -4.0,
            psi: 0.3,
            u: 12.0,
        };
        let target = TargetPoint {
            x: 1.0,
            y: 2.0,
            course: 0.1,
            course_rate: 0.01,
            speed: 15.0,
        };
        let direct = guide(
            &params,
            &pose,
            &target,
            target.course.sin_cos(),
            StepHints::bounds_of(&params, 2.5),
            (0.5 * params.k_v, 0.5 * params.k_y),
        );
        assert_eq!(compute(&params, 2.5, &pose, &target), direct);
    }

    #[test]
    fn phi_is_continuous_at_zero_with_series_slope() {
        let (b, bd, k) = (10.0, -1.5, 1.01);
        let slope = bd / b - 0.5 * k;
        for mode in [GuidanceMode::Paper, GuidanceMode::Robust] {
            assert_eq!(barrier_phi(0.0, b, bd, k, mode), 0.0);
            for &e in &[1e-9, 1e-6 * b * 0.999, 1e-6 * b * 1.001, 1e-4, 1e-3, -1e-3] {
                let phi = barrier_phi(e, b, bd, k, mode);
                assert!(
                    (phi / e - slope).abs() < 1e-5,
                    "e={e}: {} vs {slope}",
                    phi / e
                );
            }
        }
    }

    #[test]
    fn phi_is_odd() {
        for k in 1..100 {
            let e = k as f64 * 0.37;
            for mode in [GuidanceMode::Paper, GuidanceMode::Robust] {
                let a = barrier_phi(e, 20.0, -2.0, 1.1, mode);
                let b = barrier_phi(-e, 20.0, -2.0, 1.1, mode);
                assert_eq!(a, -b);
            }
        }
    }

    /// One RK4 step of ė = f(t, e).
    fn rk4_step(f: &impl Fn(f64, f64) -> f64, t: f64, e: f64, h: f64) -> f64 {
        let k1 = f(t, e);
        let k2 = f(t + h / 2.0, e + h / 2.0 * k1);
        let k3 = f(t + h / 2.0, e + h / 2.0 * k2);
        let k4 = f(t + h, e + h * k3);
        e + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    }

    /// Integrates ė = Φ(e, b(t), ḃ(t), k) (ideal inner loops) with RK4.
    fn ideal_error_run(e0: f64, mode: GuidanceMode, horizon: f64) -> Vec<(f64, f64, f64)> {
        let bound = PerformanceBound::default();
        let k = 1.01;
        let h = 1e-3;
        let f = |t: f64, e: f64| {
            let bv = bound.at(t);
            barrier_phi(e, bv.b, bv.b_dot, k, mode)
        };
        let mut out = Vec::new();
        let (mut t, mut e) = (0.0, e0);
        while t < horizon {
            out.push((t, e, bound.at(t).b));
            e = rk4_step(&f, t, e, h);
            t += h;
        }
        out
    }

    #[test]
    fn ideal_kinematics_follow_the_z_equation() {
        // §21.2 test 2: z = e²/b² obeys ż = −(k/π) sin(πz), so z decreases inside the bound.
        let run = ideal_error_run(30.0, GuidanceMode::Paper, 20.0);
        let k = 1.01;
        let mut prev_z = f64::INFINITY;
        for w in run.windows(2) {
            let (t0, e0, b0) = w[0];
            let (t1, e1, b1) = w[1];
            let z0 = (e0 / b0).powi(2);
            let z1 = (e1 / b1).powi(2);
            assert!(
                z0 < 1.0 && z0 <= prev_z + 1e-15,
                "z must shrink: {z0} at {t0}"
            );
            let zdot = (z1 - z0) / (t1 - t0);
            let zm = 0.5 * (z0 + z1);
            let predicted = -(k / PI) * (PI * zm).sin();
            assert!(
                (zdot - predicted).abs() < 1e-4 * (1.0 + predicted.abs()),
                "t={t0}"
            );
            prev_z = z0;
        }
        // |e|/b decays like e^{−kt/2} once small: e(20)/b(20) is tiny.
        let &(_, e, b) = run.last().unwrap();
        assert!((e / b).abs() < 1e-3);
    }

    #[test]
    fn paper_mode_locks_in_at_sqrt2_bound_and_robust_mode_does_not() {
        // Start outside the bound (z(0) ∈ (1, 3)).
        for &z0 in &[1.2, 1.9, 2.5] {
            let e0 = 42.0 * f64::sqrt(z0);
            let paper = ideal_error_run(e0, GuidanceMode::Paper, 40.0);
            let &(_, e, b) = paper.last().unwrap();
            let z_end = (e / b).powi(2);
            assert!(
                (z_end - 2.0).abs() < 1e-3,
                "z0={z0}: paper ends at z={z_end}"
            );
            let robust = ideal_error_run(e0, GuidanceMode::Robust, 40.0);
            let &(_, e, b) = robust.last().unwrap();
            assert!(
                (e / b).abs() < 1e-3,
                "z0={z0}: robust ends at e/b={}",
                e / b
            );
        }
    }

    #[test]
    fn recover_mode_returns_from_far_outside_a_shrunk_bound() {
        // Thrown to e = 77 m at t = 20 s (b = 2.7 m), as the aircraft of the Table 1 start is:
        // `recover` re-enters the bound within 10 s and then converges; `robust` is still far
        // out after 40 s (its pull is about k·b/π, 1 m/s or less).
        let bound = PerformanceBound::default();
        let k = 1.01;
        let run = |mode: GuidanceMode| {
            let h = 1e-3;
            let f = |t: f64, e: f64| {
                let bv = bound.at(t);
                barrier_phi(e, bv.b, bv.b_dot, k, mode)
            };
            let (mut t, mut e): (f64, f64) = (20.0, 77.0);
            let mut entered = None;
            let mut prev_gap = f64::INFINITY;
            while t < 60.0 {
                let b = bound.at(t).b;
                let gap = e.abs() - FRAC_1_SQRT_2 * b;
                if mode == GuidanceMode::Recover && gap > 0.0 {
                    // The comparison inequality, one RK4 step of 1 ms at a time.
                    assert!(
                        gap <= prev_gap * (1.0 - 0.5 * k * h) + 1e-9,
                        "t={t} gap={gap}"
                    );
                }
                prev_gap = gap;
                if entered.is_none() && e.abs() < b {
                    entered = Some(t);
                }
                e = rk4_step(&f, t, e, h);
                t += h;
            }
            (entered, e / bound.at(t).b)
        };
        let (entered, end) = run(GuidanceMode::Recover);
        assert!(entered.is_some_and(|t| t < 30.0), "{entered:?}");
        assert!(end.abs() < 1e-3, "{end}");
        let (entered, end) = run(GuidanceMode::Robust);
        assert!(entered.is_none() && end > 5.0, "{entered:?} {end}");
    }

    #[test]
    fn recover_is_robust_inside_half_bound_and_continuous_at_it() {
        let (b, bd, k) = (10.0, -1.0, 1.0);
        for i in 0..70 {
            let e = i as f64 * 0.1;
            let a = barrier_phi(e, b, bd, k, GuidanceMode::Robust);
            assert_eq!(a, barrier_phi(e, b, bd, k, GuidanceMode::Recover));
        }
        let edge = FRAC_1_SQRT_2 * b;
        for sign in [1.0, -1.0] {
            let inside = barrier_phi(sign * edge * (1.0 - 1e-12), b, bd, k, GuidanceMode::Recover);
            let outside = barrier_phi(sign * edge * (1.0 + 1e-12), b, bd, k, GuidanceMode::Recover);
            assert!((inside - outside).abs() < 1e-9, "{inside} {outside}");
            // Outside, the pull is at least robust's and grows with the distance.
            let far = barrier_phi(sign * 3.0 * b, b, bd, k, GuidanceMode::Recover);
            let robust = barrier_phi(sign * 3.0 * b, b, bd, k, GuidanceMode::Robust);
            assert!(sign * far < sign * robust - 0.5 * k * (3.0 - FRAC_1_SQRT_2) * b + 1e-9);
        }
    }

    #[test]
    fn robust_equals_paper_inside_half_bound() {
        for k in 0..70 {
            let e = k as f64 * 0.1; // up to 6.9 < 10/√2
            let a = barrier_phi(e, 10.0, -1.0, 1.0, GuidanceMode::Paper);
            let b = barrier_phi(e, 10.0, -1.0, 1.0, GuidanceMode::Robust);
            assert_eq!(a, b);
        }
    }

    #[test]
    fn errors_follow_sign_conventions() {
        let target = TargetPoint {
            x: 0.0,
            y: 0.0,
            course: PI / 2.0,
            course_rate: 0.0,
            speed: 20.0,
        };
        let (s, c) = target.course.sin_cos();
        // Moving north: a point further north is ahead (e_x > 0); a point west is left (e_y > 0).
        let ahead = PlanarPose {
            x: 0.0,
            y: 5.0,
            psi: 0.0,
            u: 1.0,
        };
        let left = PlanarPose {
            x: -3.0,
            y: 0.0,
            psi: 0.0,
            u: 1.0,
        };
        let (ex, ey) = path_frame_errors(&ahead, &target, s, c);
        assert!((ex - 5.0).abs() < 1e-12 && ey.abs() < 1e-12);
        let (ex, ey) = path_frame_errors(&left, &target, s, c);
        assert!(ex.abs() < 1e-12 && (ey - 3.0).abs() < 1e-12);
    }

    #[test]
    fn desired_values_make_error_rates_equal_phi() {
        // With ψ = ψ_d and u = u_d (no guard active), the exact-kinematics error rates equal Φ.
        let params = GuidanceParams {
            frame_rotation: true,
            ..Default::default()
        };
        let target = TargetPoint {
            x: 3.0,
            y: -1.0,
            course: 1.3,
            course_rate: 0.04,
            speed: 20.0,
        };
        let mut pose = PlanarPose {
            x: 4.0,
            y: 0.5,
            psi: 1.25,
            u: 20.0,
        };
        // Fixed point: heading and speed consistent with the law.
        for _ in 0..50 {
            let out = compute(&params, 5.0, &pose, &target);
            pose.psi = out.psi_d;
            pose.u = out.u_d;
        }
        let out = compute(&params, 5.0, &pose, &target);
        let dpsi = pose.psi - target.course;
        let ex_dot = pose.u * dpsi.cos() - target.speed + target.course_rate * out.e_y;
        let ey_dot = pose.u * dpsi.sin() - target.course_rate * out.e_x;
        assert!(
            (ex_dot - out.phi_x).abs() < 1e-9,
            "{ex_dot} vs {}",
            out.phi_x
        );
        assert!(
            (ey_dot - out.phi_y).abs() < 1e-9,
            "{ey_dot} vs {}",
            out.phi_y
        );
    }

    #[test]
    fn hints_change_no_bit() {
        for (mode, separate_y) in [(GuidanceMode::Paper, false), (GuidanceMode::Robust, true)] {
            let mut params = GuidanceParams {
                mode,
                ..Default::default()
            };
            if separate_y {
                params.bound_y.decay = 0.3;
            }
            for k in 0..200 {
                let t = k as f64 * 0.37;
                let target = TargetPoint {
                    x: 3.0 * t,
                    y: -1.0,
                    course: 0.1 * k as f64 - 4.0,
                    course_rate: 0.02,
                    speed: 20.0,
                };
                let pose = PlanarPose {
                    x: 3.0 * t + (k as f64 * 0.7).sin() * 30.0,
                    y: (k as f64 * 1.3).cos() * 25.0,
                    psi: 0.05 * k as f64,
                    u: 18.0,
                };
                let hints = StepHints {
                    course_sin_cos: Some(target.course.sin_cos()),
                    bounds: Some(StepHints::bounds_of(&params, t)),
                };
                assert_eq!(
                    compute_with(&params, t, &pose, &target, &hints),
                    compute(&params, t, &pose, &target)
                );
            }
        }
    }

    #[test]
    fn guards_keep_outputs_finite_at_singular_start() {
        // u = 0 and heading 90° off the course: the raw law divides by 0 twice.
        let params = GuidanceParams::default();
        let target = TargetPoint {
            x: 0.0,
            y: 0.0,
            course: 1.47,
            course_rate: 0.0,
            speed: 20.1,
        };
        let pose = PlanarPose {
            x: 30.0,
            y: -20.0,
            psi: 1.47 - PI / 2.0,
            u: 0.0,
        };
        let out = compute(&params, 0.0, &pose, &target);
        assert!(out.psi_d.is_finite() && out.u_d.is_finite());
        assert!((out.psi_d - target.course).abs() <= 0.99f64.asin() + 1e-12);
        assert!(out.u_d <= params.u_d_max && out.u_d >= params.u_d_min);
    }

    #[test]
    fn validation_rejects_weak_gain() {
        let p = GuidanceParams {
            k_y: 0.3,
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().field, "k_y");
        let p = GuidanceParams {
            asin_clip: 1.5,
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().field, "asin_clip");
        assert!(GuidanceParams::default().validate().is_ok());
    }
}
