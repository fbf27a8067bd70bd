//! The 6-DOF rigid-body fixed-wing model (README §2.2–2.6) and its RK4 step (README §2.7).

use crate::airframe::{Airframe, LateralCoefficients};
use crate::state::{AirData, Controls, EulerState, State, Wind};
use echelon_control::config::ConfigError;
use std::f64::consts::PI;

/// Body forces and moments at one instant (README §2.5–2.6), with the propeller outputs and
/// the air data they were computed from.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ForcesMoments {
    /// (f_x, f_y, f_z) in body axes \[N\], gravity included when computed by
    /// [`Aircraft::forces_moments`], excluded by [`Aircraft::aero_propulsion`].
    pub force: [f64; 3],
    /// (M_x, M_y, M_z) = (ℓ, m, n) in body axes \[N·m\], propeller torque included.
    pub moment: [f64; 3],
    /// Propeller thrust T_p \[N\] along +x_b (negative when windmilling).
    pub thrust: f64,
    /// Propeller torque Q_p \[N·m\]; enters M_x as −Q_p.
    pub prop_torque: f64,
    /// The air data used.
    pub air: AirData,
}

/// An airframe with its constants precomputed: the force model, the equations of motion and
/// the integrator. Cheap to copy; its methods do not allocate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aircraft {
    params: Airframe,
    inv_mass: f64,
    mg: f64,
    inv_jy: f64,
    gam: [f64; 8],
    half_rho_s: f64,
    half_b: f64,
    half_c: f64,
    inv_pi_e_ar: f64,
    // Propeller balance a Ω² + (b1 V_a + b0) Ω + (c2 V_a² − c1 δt + c0) = 0.
    prop_a: f64,
    prop_b1: f64,
    prop_b0: f64,
    prop_c2: f64,
    prop_c1: f64,
    prop_c0: f64,
    // T_p = t2 V_a² + t1 V_a Ω + t0 Ω², Q_p = q2 V_a² + q1 V_a Ω + q0 Ω² (README §2.6 expanded).
    thr: [f64; 3],
    trq: [f64; 3],
}

impl Default for Aircraft {
    /// The Aerosonde of README §1.
    fn default() -> Self {
        Self::precompute(Airframe::aerosonde())
    }
}

impl Aircraft {
    /// Validates `params` ([`Airframe::validate`]) and precomputes its constants.
    pub fn new(params: Airframe) -> Result<Self, ConfigError> {
        params.validate()?;
        Ok(Self::precompute(params))
    }

    fn precompute(params: Airframe) -> Self {
        let rho = params.environment.rho;
        let pr = &params.propeller;
        let mo = &params.motor;
        let d = pr.diameter;
        let (d2, d3) = (d * d, d * d * d);
        let (d4, d5) = (d3 * d, d3 * d2);
        let two_pi = 2.0 * PI;
        let four_pi2 = two_pi * two_pi;
        Self {
            inv_mass: 1.0 / params.mass.mass,
            mg: params.mass.mass * params.environment.gravity,
            inv_jy: 1.0 / params.mass.jy,
            gam: params.gammas(),
            half_rho_s: 0.5 * rho * params.geometry.wing_area,
            half_b: 0.5 * params.geometry.span,
            half_c: 0.5 * params.geometry.chord,
            inv_pi_e_ar: 1.0 / (PI * params.geometry.oswald * params.aspect_ratio()),
            prop_a: rho * d5 * pr.c_q0 / four_pi2,
            prop_b1: rho * d4 * pr.c_q1 / two_pi,
            prop_b0: mo.k_q * mo.k_v / mo.resistance,
            prop_c2: rho * d3 * pr.c_q2,
            prop_c1: mo.k_q * mo.max_voltage / mo.resistance,
            prop_c0: mo.k_q * mo.no_load_current,
            thr: [
                rho * d2 * pr.c_t2,
                rho * d3 * pr.c_t1 / two_pi,
                rho * d4 * pr.c_t0 / four_pi2,
            ],
            trq: [
                rho * d3 * pr.c_q2,
                rho * d4 * pr.c_q1 / two_pi,
                rho * d5 * pr.c_q0 / four_pi2,
            ],
            params,
        }
    }

    /// The parameter set.
    pub fn airframe(&self) -> &Airframe {
        &self.params
    }

    /// Propeller speed Ω \[rad/s\], thrust T_p \[N\] and torque Q_p \[N·m\] at airspeed `va` and
    /// throttle `throttle` (README §2.6). Ω is the + root of the motor/propeller balance (a
    /// negative discriminant, impossible for physical parameters, is treated as zero);
    /// T_p and Q_p are ρ n² D⁴ C_T(J) and ρ n² D⁵ C_Q(J) multiplied out so Ω = 0 is harmless.
    #[inline]
    pub fn propeller(&self, va: f64, throttle: f64) -> (f64, f64, f64) {
        let a = self.prop_a;
        let b = self.prop_b1 * va + self.prop_b0;
        let c = self.prop_c2 * va * va - self.prop_c1 * throttle + self.prop_c0;
        let omega = (-b + (b * b - 4.0 * a * c).max(0.0).sqrt()) / (2.0 * a);
        let (v2, vo, o2) = (va * va, va * omega, omega * omega);
        let thrust = self.thr[0] * v2 + self.thr[1] * vo + self.thr[2] * o2;
        let torque = self.trq[0] * v2 + self.trq[1] * vo + self.trq[2] * o2;
        (omega, thrust, torque)
    }

    /// Lift coefficient C_L(α) with the stall blending σ(α) (README §2.5). `sin_alpha` and
    /// `cos_alpha` must be sin α and cos α.
    #[inline]
    pub fn lift_coefficient(&self, alpha: f64, sin_alpha: f64, cos_alpha: f64) -> f64 {
        let l = &self.params.lift;
        let m = l.blend_rate;
        let a0 = l.blend_alpha0;
        let e_minus = (-m * (alpha - a0)).exp();
        let e_plus = (m * (alpha + a0)).exp();
        let sigma = (1.0 + e_minus + e_plus) / ((1.0 + e_minus) * (1.0 + e_plus));
        let flat_plate = 2.0 * sign(alpha) * sin_alpha * sin_alpha * cos_alpha;
        (1.0 - sigma) * (l.c_0 + l.c_alpha * alpha) + sigma * flat_plate
    }

    /// Drag coefficient C_D(α) = C_D_p + (C_L_0 + C_L_α α)²/(π e AR) (README §2.5).
    #[inline]
    pub fn drag_coefficient(&self, alpha: f64) -> f64 {
        let cl_lin = self.params.lift.c_0 + self.params.lift.c_alpha * alpha;
        self.params.drag.c_p + cl_lin * cl_lin * self.inv_pi_e_ar
    }

    /// Aerodynamic and propeller forces and moments, gravity **excluded**, from air data,
    /// body rates (p, q, r) and controls (README §2.5–2.6). At V_a = 0 the rate terms vanish.
    #[inline]
    pub fn aero_propulsion(&self, air: &AirData, rates: [f64; 3], u: &Controls) -> ForcesMoments {
        let pa = &self.params;
        let [p, q, r] = rates;
        let va = air.va;
        let (alpha, beta, ca, sa) = (air.alpha, air.beta, air.cos_alpha, air.sin_alpha);
        let qbar_s = self.half_rho_s * va * va;
        let inv_2va = if va > 0.0 { 0.5 / va } else { 0.0 };
        let q_hat = pa.geometry.chord * inv_2va * q;
        let p_hat = pa.geometry.span * inv_2va * p;
        let r_hat = pa.geometry.span * inv_2va * r;

        let c_l = self.lift_coefficient(alpha, sa, ca)
            + pa.lift.c_q * q_hat
            + pa.lift.c_delta_e * u.elevator;
        let c_d =
            self.drag_coefficient(alpha) + pa.drag.c_q * q_hat + pa.drag.c_delta_e * u.elevator;
        let lift = qbar_s * c_l;
        let drag = qbar_s * c_d;
        let lat = |c: &LateralCoefficients| {
            c.c_0
                + c.c_beta * beta
                + c.c_p * p_hat
                + c.c_r * r_hat
                + c.c_delta_a * u.aileron
                + c.c_delta_r * u.rudder
        };
        let (_, thrust, prop_torque) = self.propeller(va, u.throttle);
        let pm = &pa.pitch;
        ForcesMoments {
            force: [
                -drag * ca + lift * sa + thrust,
                qbar_s * lat(&pa.side_force),
                -drag * sa - lift * ca,
            ],
            moment: [
                qbar_s * pa.geometry.span * lat(&pa.roll) - prop_torque,
                qbar_s
                    * pa.geometry.chord
                    * (pm.c_0 + pm.c_alpha * alpha + pm.c_q * q_hat + pm.c_delta_e * u.elevator),
                qbar_s * pa.geometry.span * lat(&pa.yaw),
            ],
            thrust,
            prop_torque,
            air: *air,
        }
    }

    /// Gravity in body axes, m g (2(e1e3 − e2e0), 2(e2e3 + e1e0), e3² + e0² − e1² − e2²) \[N\] (README §2.3).
    #[inline]
    pub fn gravity_body(&self, x: &State) -> [f64; 3] {
        let (e0, e1, e2, e3) = (x.e0, x.e1, x.e2, x.e3);
        [
            self.mg * 2.0 * (e1 * e3 - e2 * e0),
            self.mg * 2.0 * (e2 * e3 + e1 * e0),
            self.mg * (e3 * e3 + e0 * e0 - e1 * e1 - e2 * e2),
        ]
    }

    /// Total body forces (gravity included) and moments at state `x`, controls `u`, wind (README §2.3–2.6).
    #[inline]
    pub fn forces_moments(&self, x: &State, u: &Controls, wind: &Wind) -> ForcesMoments {
        let air = x.air_data(wind);
        let mut fm = self.aero_propulsion(&air, [x.p, x.q, x.r], u);
        let g = self.gravity_body(x);
        for (f, gi) in fm.force.iter_mut().zip(g) {
            *f += gi;
        }
        fm
    }

    /// Time derivative of the quaternion state for given total body forces and moments
    /// (README §2.2). Uses e as given: no normalisation (README §3.1 Case 2).
    #[inline]
    pub fn rigid_body_derivative(&self, x: &State, force: [f64; 3], moment: [f64; 3]) -> State {
        let g = &self.gam;
        let (u, v, w, p, q, r) = (x.u, x.v, x.w, x.p, x.q, x.r);
        let (e0, e1, e2, e3) = (x.e0, x.e1, x.e2, x.e3);
        let [pn, pe, pd] = x.velocity_ned();
        let [mx, my, mz] = moment;
        State {
            pn,
            pe,
            pd,
            u: r * v - q * w + force[0] * self.inv_mass,
            v: p * w - r * u + force[1] * self.inv_mass,
            w: q * u - p * v + force[2] * self.inv_mass,
            e0: 0.5 * (-p * e1 - q * e2 - r * e3),
            e1: 0.5 * (p * e0 + r * e2 - q * e3),
            e2: 0.5 * (q * e0 - r * e1 + p * e3),
            e3: 0.5 * (r * e0 + q * e1 - p * e2),
            p: g[0] * p * q - g[1] * q * r + g[2] * mx + g[3] * mz,
            q: g[4] * p * r - g[5] * (p * p - r * r) + my * self.inv_jy,
            r: g[6] * p * q - g[0] * q * r + g[3] * mx + g[7] * mz,
        }
    }

    /// Time derivative of the quaternion state at `x` with controls `u` (README §2.2–2.6).
    #[inline]
    pub fn derivative(&self, x: &State, u: &Controls, wind: &Wind) -> State {
        let fm = self.forces_moments(x, u, wind);
        self.rigid_body_derivative(x, fm.force, fm.moment)
    }

    /// Time derivative of the Euler-angle state (README §2.2 "Euler-angle form"): forces and
    /// translational/rotational rates as in the quaternion form (via the quaternion of the
    /// angles), attitude rates by the Euler kinematics. Used for trim and linearisation (§3.3).
    pub fn euler_derivative(&self, x: &EulerState, u: &Controls, wind: &Wind) -> EulerState {
        let s = State::from_euler(x);
        let d = self.derivative(&s, u, wind);
        let (sf, cf) = x.phi.sin_cos();
        let (st, ct) = x.theta.sin_cos();
        let qs_rc = x.q * sf + x.r * cf;
        EulerState {
            pn: d.pn,
            pe: d.pe,
            pd: d.pd,
            u: d.u,
            v: d.v,
            w: d.w,
            phi: x.p + qs_rc * st / ct,
            theta: x.q * cf - x.r * sf,
            psi: qs_rc / ct,
            p: d.p,
            q: d.q,
            r: d.r,
        }
    }

    /// One RK4 step of length `dt` \[s\] with `u` held (zero-order hold), forces and moments
    /// re-evaluated at every stage, quaternion renormalised at the end (README §2.7). Calm air.
    #[inline]
    pub fn step(&self, x: &State, u: &Controls, dt: f64) -> State {
        self.step_in_wind(x, u, &Wind::CALM, dt)
    }

    /// [`Aircraft::step`] with a wind held constant over the step.
    #[inline]
    pub fn step_in_wind(&self, x: &State, u: &Controls, wind: &Wind, dt: f64) -> State {
        let half = 0.5 * dt;
        let k1 = self.derivative(x, u, wind);
        let k2 = self.derivative(&x.add_scaled(&k1, half), u, wind);
        let k3 = self.derivative(&x.add_scaled(&k2, half), u, wind);
        let k4 = self.derivative(&x.add_scaled(&k3, dt), u, wind);
        let w = dt / 6.0;
        let (a, b1, b2, b3, b4) = (
            x.to_array(),
            k1.to_array(),
            k2.to_array(),
            k3.to_array(),
            k4.to_array(),
        );
        let mut next = State::from_array(std::array::from_fn(|i| {
            a[i] + w * (b1[i] + 2.0 * b2[i] + 2.0 * b3[i] + b4[i])
        }));
        next.normalize_quaternion();
        next
    }
}

/// sign(x) as numpy defines it: −1, 0 or +1 (0 for ±0; NaN stays NaN).
#[inline]
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    fn assert_rel(name: &str, got: f64, want: f64, tol: f64) {
        if want == 0.0 {
            assert!(got.abs() <= 1e-12, "{name}: {got} vs 0");
        } else {
            assert!(
                rel(got, want) <= tol,
                "{name}: {got} vs {want} (rel {:e})",
                rel(got, want)
            );
        }
    }

    fn assert_abs(name: &str, got: f64, want: f64, tol: f64) {
        assert!(
            (got - want).abs() <= tol,
            "{name}: {got} vs {want} (abs {:e})",
            (got - want).abs()
        );
    }

    fn check_derivative(d: &State, want: [f64; 13], skip_position: bool, tol: f64, abs: bool) {
        for (i, (g, w)) in d.to_array().iter().zip(want).enumerate() {
            if skip_position && i < 3 {
                continue;
            }
            if abs {
                assert_abs(crate::state::STATE_NAMES[i], *g, w, tol);
            } else {
                assert_rel(crate::state::STATE_NAMES[i], *g, w, tol);
            }
        }
    }

    /// README §3.1 Case 1: derivatives for given totals.
    #[test]
    fn chapter3_case1() {
        let ac = Aircraft::default();
        let x = State {
            pn: 5.0,
            pe: 2.0,
            pd: -20.0,
            u: 5.0,
            e0: 1.0,
            p: 1.0,
            q: 0.5,
            ..State::default()
        };
        let d = ac.rigid_body_derivative(&x, [10.0, 5.0, 0.0], [0.0, 14.0, 0.0]);
        for (g, w) in [(d.pn, 5.0), (d.pe, 0.0), (d.pd, 0.0)] {
            assert_abs("position", g, w, 1e-12);
        }
        for (g, w) in [(d.u, 0.90909091), (d.v, 0.45454545), (d.w, 2.5)] {
            assert_abs("velocity", g, w, 1e-8);
        }
        for (g, w) in [(d.e0, 0.0), (d.e1, 0.5), (d.e2, 0.25), (d.e3, 0.0)] {
            assert_abs("quaternion", g, w, 1e-12);
        }
        for (g, w) in [(d.p, 0.06073576), (d.q, 12.22872247), (d.r, -0.08413156)] {
            assert_abs("rates", g, w, 1e-8);
        }
    }

    /// README §3.1 Case 2: non-unit quaternion; position derivatives skipped as the README says.
    #[test]
    fn chapter3_case2() {
        let ac = Aircraft::default();
        let x = State {
            pn: 5.0,
            pe: 2.0,
            pd: -20.0,
            v: 3.0,
            w: 6.0,
            e0: 1.0,
            e1: 0.6,
            e3: 0.2,
            r: 3.0,
            ..State::default()
        };
        let d = ac.rigid_body_derivative(&x, [10.0, 5.0, 0.0], [0.0, 14.0, 0.0]);
        for (g, w) in [(d.u, 9.90909091), (d.v, 0.45454545), (d.w, 0.0)] {
            assert_abs("velocity", g, w, 1e-8);
        }
        for (g, w) in [(d.p, 0.0), (d.q, 13.28951542), (d.r, 0.0)] {
            assert_abs("rates", g, w, 1e-8);
        }
        for (g, w) in [(d.e0, -0.3), (d.e1, 0.0), (d.e2, -0.9), (d.e3, 1.5)] {
            assert_abs("quaternion", g, w, 1e-12);
        }
    }

    fn case1() -> (State, Controls) {
        (
            State {
                pd: -100.0,
                u: 25.0,
                e0: 1.0,
                ..State::default()
            },
            Controls {
                elevator: -0.2,
                aileron: 0.0,
                rudder: 0.005,
                throttle: 0.5,
            },
        )
    }

    /// README §3.2 Case 1: forces, moments and derivatives, relative 1e-10 / zeros abs 1e-12.
    #[test]
    fn chapter4_case1() {
        let ac = Aircraft::default();
        let (x, u) = case1();
        let fm = ac.forces_moments(&x, &u, &Wind::CALM);
        assert_rel("T_p", fm.thrust, -12.43072534597213, 1e-10);
        assert_rel("Q_p", fm.prop_torque, -0.49879620097737787, 1e-10);
        let f = [-12.109717001006562, 0.20707328125000002, 63.44373750624077];
        let m = [0.5063701133123779, 8.75643373378125, -0.21774997963125006];
        for i in 0..3 {
            assert_rel("f", fm.force[i], f[i], 1e-10);
            assert_rel("M", fm.moment[i], m[i], 1e-10);
        }
        let d = ac.derivative(&x, &u, &Wind::CALM);
        let want = [
            25.0,
            0.0,
            0.0,
            -1.1008833637278692,
            0.01882484375,
            5.767612500567343,
            0.0,
            0.0,
            0.0,
            0.0,
            0.6021690003674433,
            7.714919589234582,
            -0.08257466286924951,
        ];
        check_derivative(&d, want, false, 1e-10, false);
    }

    fn case2() -> (State, Controls) {
        (
            State {
                pn: 61.9506532,
                pe: 22.2940203,
                pd: -110.837551,
                u: 27.3465947,
                v: 0.619628233,
                w: 1.42257772,
                e0: 0.938688796,
                e1: 0.247421558,
                e2: 0.0656821468,
                e3: 0.230936730,
                p: 0.00498772167,
                q: 0.168736005,
                r: 0.171797313,
            },
            Controls {
                elevator: -0.15705144,
                aileron: 0.01788999,
                rudder: 0.01084654,
                throttle: 1.0,
            },
        )
    }

    /// README §3.2 Case 2: derivatives from the published forces, relative 1e-8.
    #[test]
    fn chapter4_case2_derivatives() {
        let ac = Aircraft::default();
        let (x, _) = case2();
        let d = ac.rigid_body_derivative(
            &x,
            [36.99938467421735, 54.13991070468528, 46.97294443218653],
            [1.6030203500067555, 5.982053219886495, -1.1805441645292776],
        );
        let want = [
            24.283238643486627,
            12.605130052025968,
            1.2957327060769266,
            3.2299908091423797,
            0.2308339966235602,
            8.881532282520418,
            -0.025995661302161892,
            -0.011500703223228347,
            0.05851804333262313,
            0.10134276693843723,
            1.8427420637214973,
            5.2743652738342774,
            -0.5471458931221012,
        ];
        check_derivative(&d, want, false, 1e-8, false);
    }

    /// README §3.2 Case 2 "forces themselves" (optional): reproduced only with the stale Case 1
    /// air data V_a = 25, α = β = 0 forced, which `aero_propulsion` allows.
    #[test]
    fn chapter4_case2_forces_with_stale_air_data() {
        let ac = Aircraft::default();
        let (x, u) = case2();
        let mut fm = ac.aero_propulsion(&AirData::new(25.0, 0.0, 0.0), [x.p, x.q, x.r], &u);
        for (f, g) in fm.force.iter_mut().zip(ac.gravity_body(&x)) {
            *f += g;
        }
        assert!(rel(fm.thrust, 37.7794805541605) < 5e-9);
        assert!(rel(fm.prop_torque, 1.8098467397878482) < 5e-9);
        let f = [36.99938467421735, 54.13991070468528, 46.97294443218653];
        let m = [1.6030203500067555, 5.982053219886495, -1.1805441645292776];
        for i in 0..3 {
            assert!(
                rel(fm.force[i], f[i]) < 5e-9,
                "f[{i}] {} vs {}",
                fm.force[i],
                f[i]
            );
            assert!(
                rel(fm.moment[i], m[i]) < 5e-9,
                "M[{i}] {} vs {}",
                fm.moment[i],
                m[i]
            );
        }
    }

    /// README §3.2 "Case w/Wind": the asserted subset (β, f_y, M_x, M_z skipped as instructed),
    /// plus the derivatives from the published forces of that case.
    #[test]
    fn chapter4_case_with_wind() {
        let ac = Aircraft::default();
        let (x, u) = case2();
        let wind = Wind {
            steady_ned: [0.0; 3],
            gust_body: [-0.00165177, -0.00475441, -0.01717199],
        };
        let fm = ac.forces_moments(&x, &u, &wind);
        assert_rel("V_a", fm.air.va, 27.39323489287441, 1e-12);
        assert_rel("alpha", fm.air.alpha, 0.05259649205640062, 1e-12);
        assert_rel("T_p", fm.thrust, 31.31315544701058, 1e-12);
        assert_rel("Q_p", fm.prop_torque, 1.58778287798956, 1e-12);
        assert_rel("f_x", fm.force[0], 36.22803068339798, 1e-9);
        assert_rel("f_z", fm.force[2], -39.39246596662818, 1e-8);
        assert_rel("M_y", fm.moment[1], 0.1249623335264915, 1e-12);
        // Our β is asin(v_r/V_a) (README §2.4), 5.9e-6 rad from the published value.
        assert_abs("beta", fm.air.beta, 0.0227952895, 1e-10);

        let d = ac.rigid_body_derivative(
            &x,
            [36.22803068339798, 48.44092504137796, -39.39246596662818],
            [
                0.10867448074086083,
                0.1249623335264915,
                -0.09481002421995177,
            ],
        );
        for (name, g, w) in [
            ("u", d.u, 3.1598677190678917),
            ("v", d.v, -0.28725560913165094),
            ("w", d.w, 1.0301313371736245),
            ("p", d.p, 0.10284849278240359),
            ("q", d.q, 0.11393277483867911),
            ("r", d.r, -0.04899299126408019),
        ] {
            assert_rel(name, g, w, 1e-8);
        }
    }

    #[test]
    fn propeller_root_satisfies_torque_balance() {
        // Ω is the + root: the motor torque K_Q ((V_in − K_V Ω)/R − i_0) equals Q_p.
        let ac = Aircraft::default();
        let mo = ac.airframe().motor;
        for (va, dt) in [(25.0, 0.5), (18.0, 1.0), (35.0, 0.2), (0.0, 0.0)] {
            let (omega, _, q) = ac.propeller(va, dt);
            let motor = mo.k_q
                * ((mo.max_voltage * dt - mo.k_v * omega) / mo.resistance - mo.no_load_current);
            assert!(
                (motor - q).abs() < 1e-9 * (1.0 + q.abs()),
                "va {va} dt {dt}: {motor} vs {q}"
            );
        }
    }

    #[test]
    fn aero_is_finite_at_zero_airspeed() {
        let ac = Aircraft::default();
        let x = State {
            e0: 1.0,
            p: 1.0,
            ..State::default()
        };
        let d = ac.derivative(&x, &Controls::default(), &Wind::CALM);
        assert!(d.is_finite(), "{d:?}");
    }

    /// The RK4 step is fourth order: halving dt cuts the error over a fixed interval by about 2⁴.
    #[test]
    fn rk4_converges_at_fourth_order() {
        let ac = Aircraft::default();
        let (x, u) = case2();
        let mut x0 = x;
        x0.normalize_quaternion();
        let reference = {
            let mut s = x0;
            for _ in 0..256 {
                s = ac.step(&s, &u, 0.1 / 256.0);
            }
            s
        };
        let err = |n: usize| {
            let mut s = x0;
            for _ in 0..n {
                s = ac.step(&s, &u, 0.1 / n as f64);
            }
            (s.u - reference.u).abs() + (s.w - reference.w).abs() + (s.q - reference.q).abs()
        };
        let (e1, e2) = (err(4), err(8));
        // Global error over a fixed interval is 4th order: ratio ≈ 16.
        assert!(e1 / e2 > 12.0 && e1 / e2 < 20.0, "ratio {}", e1 / e2);
    }
}
