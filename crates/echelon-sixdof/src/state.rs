//! State, controls, wind, air data and observed outputs of the 6-DOF model (README §2.1–2.4, §5.2).

use serde::{Deserialize, Serialize};

/// The 13-number quaternion state of README §2.2: NED position, body velocity, scalar-first
/// attitude quaternion (body → NED) and body rates. Also used to hold a time derivative.
/// When deserialised, every field must be given and unknown fields are rejected.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct State {
    /// North position p_n \[m\].
    pub pn: f64,
    /// East position p_e \[m\].
    pub pe: f64,
    /// Down position p_d \[m\] (altitude h = −p_d).
    pub pd: f64,
    /// Body-x inertial velocity u \[m/s\].
    pub u: f64,
    /// Body-y inertial velocity v \[m/s\].
    pub v: f64,
    /// Body-z inertial velocity w \[m/s\].
    pub w: f64,
    /// Quaternion scalar part e0.
    pub e0: f64,
    /// Quaternion e1.
    pub e1: f64,
    /// Quaternion e2.
    pub e2: f64,
    /// Quaternion e3.
    pub e3: f64,
    /// Roll rate p \[rad/s\].
    pub p: f64,
    /// Pitch rate q \[rad/s\].
    pub q: f64,
    /// Yaw rate r \[rad/s\].
    pub r: f64,
}

/// Names of the [`State`] components in array order (see [`State::to_array`]).
pub const STATE_NAMES: [&str; 13] = [
    "pn", "pe", "pd", "u", "v", "w", "e0", "e1", "e2", "e3", "p", "q", "r",
];

impl State {
    /// The components in README §2.2 order (p_n, p_e, p_d, u, v, w, e0…e3, p, q, r).
    #[inline]
    pub fn to_array(&self) -> [f64; 13] {
        [
            self.pn, self.pe, self.pd, self.u, self.v, self.w, self.e0, self.e1, self.e2, self.e3,
            self.p, self.q, self.r,
        ]
    }

    /// Inverse of [`State::to_array`].
    #[inline]
    pub fn from_array(a: [f64; 13]) -> Self {
        Self {
            pn: a[0],
            pe: a[1],
            pd: a[2],
            u: a[3],
            v: a[4],
            w: a[5],
            e0: a[6],
            e1: a[7],
            e2: a[8],
            e3: a[9],
            p: a[10],
            q: a[11],
            r: a[12],
        }
    }

    /// `self + h·d`, component-wise (the RK4 stage state).
    #[inline]
    pub fn add_scaled(&self, d: &State, h: f64) -> State {
        let (a, b) = (self.to_array(), d.to_array());
        State::from_array(std::array::from_fn(|i| a[i] + h * b[i]))
    }

    /// Builds a state from position, body velocity, Euler angles (3-2-1) and body rates (README §2.2).
    pub fn from_euler(euler: &EulerState) -> Self {
        let [e0, e1, e2, e3] = euler_to_quaternion(euler.phi, euler.theta, euler.psi);
        Self {
            pn: euler.pn,
            pe: euler.pe,
            pd: euler.pd,
            u: euler.u,
            v: euler.v,
            w: euler.w,
            e0,
            e1,
            e2,
            e3,
            p: euler.p,
            q: euler.q,
            r: euler.r,
        }
    }

    /// The same state with φ, θ, ψ in place of the quaternion (README §2.2 formulas).
    pub fn to_euler(&self) -> EulerState {
        let (phi, theta, psi) = self.euler_angles();
        EulerState {
            pn: self.pn,
            pe: self.pe,
            pd: self.pd,
            u: self.u,
            v: self.v,
            w: self.w,
            phi,
            theta,
            psi,
            p: self.p,
            q: self.q,
            r: self.r,
        }
    }

    /// Euler angles (φ, θ, ψ) of the quaternion, 3-2-1, by the formulas of README §2.2.
    /// ψ is in (−π, π]; the asin argument is clamped to \[−1, 1\].
    #[inline]
    pub fn euler_angles(&self) -> (f64, f64, f64) {
        let (e0, e1, e2, e3) = (self.e0, self.e1, self.e2, self.e3);
        let phi = (2.0 * (e0 * e1 + e2 * e3)).atan2(e0 * e0 + e3 * e3 - e1 * e1 - e2 * e2);
        let theta = (2.0 * (e0 * e2 - e1 * e3)).clamp(-1.0, 1.0).asin();
        let psi = (2.0 * (e0 * e3 + e1 * e2)).atan2(e0 * e0 + e1 * e1 - e2 * e2 - e3 * e3);
        (phi, theta, psi)
    }

    /// Divides the quaternion by its norm (README §2.2: after each integration step).
    /// A zero or non-finite quaternion is left as it is.
    #[inline]
    pub fn normalize_quaternion(&mut self) {
        let n2 = self.e0 * self.e0 + self.e1 * self.e1 + self.e2 * self.e2 + self.e3 * self.e3;
        if n2 > 0.0 && n2.is_finite() {
            let inv = 1.0 / n2.sqrt();
            self.e0 *= inv;
            self.e1 *= inv;
            self.e2 *= inv;
            self.e3 *= inv;
        }
    }

    /// The body-to-NED rotation R(e) of README §2.2 (uses e as given, without normalising).
    #[inline]
    pub fn rotation(&self) -> [[f64; 3]; 3] {
        let (e0, e1, e2, e3) = (self.e0, self.e1, self.e2, self.e3);
        [
            [
                e1 * e1 + e0 * e0 - e2 * e2 - e3 * e3,
                2.0 * (e1 * e2 - e3 * e0),
                2.0 * (e1 * e3 + e2 * e0),
            ],
            [
                2.0 * (e1 * e2 + e3 * e0),
                e2 * e2 + e0 * e0 - e1 * e1 - e3 * e3,
                2.0 * (e2 * e3 - e1 * e0),
            ],
            [
                2.0 * (e1 * e3 - e2 * e0),
                2.0 * (e2 * e3 + e1 * e0),
                e3 * e3 + e0 * e0 - e1 * e1 - e2 * e2,
            ],
        ]
    }

    /// Inertial velocity in NED, R(e)·(u, v, w) \[m/s\].
    #[inline]
    pub fn velocity_ned(&self) -> [f64; 3] {
        let r = self.rotation();
        let b = [self.u, self.v, self.w];
        std::array::from_fn(|i| r[i][0] * b[0] + r[i][1] * b[1] + r[i][2] * b[2])
    }

    /// Air data (README §2.4) with the given wind.
    #[inline]
    pub fn air_data(&self, wind: &Wind) -> AirData {
        let [ur, vr, wr] = self.air_relative_velocity(wind);
        AirData::from_body_velocity(ur, vr, wr)
    }

    /// Body-frame air-relative velocity (u_r, v_r, w_r) = (u, v, w) − (R(e)ᵀ w_s + w_g) (README §2.4).
    #[inline]
    pub fn air_relative_velocity(&self, wind: &Wind) -> [f64; 3] {
        if wind.is_calm() {
            return [self.u, self.v, self.w];
        }
        let r = self.rotation();
        let s = wind.steady_ned;
        let g = wind.gust_body;
        let b = [self.u, self.v, self.w];
        std::array::from_fn(|i| b[i] - (r[0][i] * s[0] + r[1][i] * s[1] + r[2][i] * s[2] + g[i]))
    }

    /// The output columns of the golden files (README §5.2) for this state and wind.
    pub fn observe(&self, wind: &Wind) -> Observation {
        let air = self.air_data(wind);
        let (phi, theta, psi) = self.euler_angles();
        let [vn, ve, _] = self.velocity_ned();
        Observation {
            north: self.pn,
            east: self.pe,
            h: -self.pd,
            va: air.va,
            alpha: air.alpha,
            beta: air.beta,
            phi,
            theta,
            psi,
            p: self.p,
            q: self.q,
            r: self.r,
            chi: ve.atan2(vn),
            vg: vn.hypot(ve),
        }
    }

    /// True if every component is finite.
    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|x| x.is_finite())
    }

    /// Name of the first non-finite component, if any (see [`STATE_NAMES`]).
    pub fn first_non_finite(&self) -> Option<&'static str> {
        self.to_array()
            .iter()
            .position(|x| !x.is_finite())
            .map(|i| STATE_NAMES[i])
    }
}

/// Scalar-first quaternion of 3-2-1 Euler angles (README §2.2, half-angle formula).
pub fn euler_to_quaternion(phi: f64, theta: f64, psi: f64) -> [f64; 4] {
    let (sf, cf) = (0.5 * phi).sin_cos();
    let (st, ct) = (0.5 * theta).sin_cos();
    let (sp, cp) = (0.5 * psi).sin_cos();
    [
        cp * ct * cf + sp * st * sf,
        cp * ct * sf - sp * st * cf,
        cp * st * cf + sp * ct * sf,
        sp * ct * cf - cp * st * sf,
    ]
}

/// The 12-number Euler-angle state of README §2.2 (φ, θ, ψ in place of the quaternion),
/// used for trim derivatives and linearisation (README §3.3).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EulerState {
    /// North position p_n \[m\].
    pub pn: f64,
    /// East position p_e \[m\].
    pub pe: f64,
    /// Down position p_d \[m\].
    pub pd: f64,
    /// Body-x velocity u \[m/s\].
    pub u: f64,
    /// Body-y velocity v \[m/s\].
    pub v: f64,
    /// Body-z velocity w \[m/s\].
    pub w: f64,
    /// Roll angle φ \[rad\].
    pub phi: f64,
    /// Pitch angle θ \[rad\].
    pub theta: f64,
    /// Heading ψ \[rad\], clockwise from north.
    pub psi: f64,
    /// Roll rate p \[rad/s\].
    pub p: f64,
    /// Pitch rate q \[rad/s\].
    pub q: f64,
    /// Yaw rate r \[rad/s\].
    pub r: f64,
}

impl EulerState {
    /// Components in the order (p_n, p_e, p_d, u, v, w, φ, θ, ψ, p, q, r) of README §3.3.
    pub fn to_array(&self) -> [f64; 12] {
        [
            self.pn, self.pe, self.pd, self.u, self.v, self.w, self.phi, self.theta, self.psi,
            self.p, self.q, self.r,
        ]
    }

    /// Inverse of [`EulerState::to_array`].
    pub fn from_array(a: [f64; 12]) -> Self {
        Self {
            pn: a[0],
            pe: a[1],
            pd: a[2],
            u: a[3],
            v: a[4],
            w: a[5],
            phi: a[6],
            theta: a[7],
            psi: a[8],
            p: a[9],
            q: a[10],
            r: a[11],
        }
    }
}

/// The four control inputs (README §2.1): surfaces in rad, throttle in \[0, 1\].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Controls {
    /// Elevator δe \[rad\]; positive gives a nose-down moment.
    pub elevator: f64,
    /// Aileron δa \[rad\]; positive gives a right-wing-down moment.
    pub aileron: f64,
    /// Rudder δr \[rad\]; positive gives a nose-left moment.
    pub rudder: f64,
    /// Throttle δt \[-\], nominally in \[0, 1\]; V_in = V_max δt (README §2.6).
    pub throttle: f64,
}

/// Wind (README §2.4): a steady NED component and a body-frame gust. Default calm.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Wind {
    /// Steady wind w_s in NED \[m/s\] (the velocity of the air, not its origin).
    pub steady_ned: [f64; 3],
    /// Gust w_g in body axes \[m/s\].
    pub gust_body: [f64; 3],
}

impl Wind {
    /// No wind.
    pub const CALM: Wind = Wind {
        steady_ned: [0.0; 3],
        gust_body: [0.0; 3],
    };

    /// True if both components are exactly zero.
    #[inline]
    pub fn is_calm(&self) -> bool {
        self.steady_ned == [0.0; 3] && self.gust_body == [0.0; 3]
    }
}

/// Airspeed, angle of attack and sideslip (README §2.4), with cos α and sin α kept so the
/// force model needs no further trigonometry.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AirData {
    /// Airspeed V_a \[m/s\].
    pub va: f64,
    /// Angle of attack α = atan2(w_r, u_r) \[rad\].
    pub alpha: f64,
    /// Sideslip β = asin(v_r/V_a) \[rad\] (0 when V_a = 0).
    pub beta: f64,
    /// cos α.
    pub cos_alpha: f64,
    /// sin α.
    pub sin_alpha: f64,
}

impl AirData {
    /// From the body-frame air-relative velocity (README §2.4). At V_a = 0: α = β = 0.
    #[inline]
    pub fn from_body_velocity(ur: f64, vr: f64, wr: f64) -> Self {
        let uw2 = ur * ur + wr * wr;
        let va = (uw2 + vr * vr).sqrt();
        let alpha = wr.atan2(ur);
        let beta = if va > 0.0 {
            (vr / va).clamp(-1.0, 1.0).asin()
        } else {
            0.0
        };
        let (cos_alpha, sin_alpha) = if uw2 > 0.0 {
            let inv = 1.0 / uw2.sqrt();
            (ur * inv, wr * inv)
        } else {
            (1.0, 0.0)
        };
        Self {
            va,
            alpha,
            beta,
            cos_alpha,
            sin_alpha,
        }
    }

    /// From given V_a, α, β (for checks with prescribed air data, README §3.2).
    pub fn new(va: f64, alpha: f64, beta: f64) -> Self {
        let (sin_alpha, cos_alpha) = alpha.sin_cos();
        Self {
            va,
            alpha,
            beta,
            cos_alpha,
            sin_alpha,
        }
    }
}

/// One row of the golden files (README §5.2): what the comparisons and the autopilot see.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Observation {
    /// North position \[m\].
    pub north: f64,
    /// East position \[m\].
    pub east: f64,
    /// Altitude h = −p_d \[m\].
    pub h: f64,
    /// Airspeed V_a \[m/s\].
    pub va: f64,
    /// Angle of attack α \[rad\].
    pub alpha: f64,
    /// Sideslip β \[rad\].
    pub beta: f64,
    /// Roll φ \[rad\].
    pub phi: f64,
    /// Pitch θ \[rad\].
    pub theta: f64,
    /// Heading ψ \[rad\] in (−π, π] (the goldens print \[0, 2π); compare wrapped).
    pub psi: f64,
    /// Roll rate p \[rad/s\].
    pub p: f64,
    /// Pitch rate q \[rad/s\].
    pub q: f64,
    /// Yaw rate r \[rad/s\].
    pub r: f64,
    /// Course over ground χ = atan2(ṗ_e, ṗ_n) \[rad\] in (−π, π].
    pub chi: f64,
    /// Horizontal ground speed √(ṗ_n² + ṗ_e²) \[m/s\].
    pub vg: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternion_and_euler_round_trip() {
        let (phi, theta, psi) = (0.3, -0.2, 2.5);
        let e = euler_to_quaternion(phi, theta, psi);
        let s = State {
            e0: e[0],
            e1: e[1],
            e2: e[2],
            e3: e[3],
            ..State::default()
        };
        let (a, b, c) = s.euler_angles();
        assert!((a - phi).abs() < 1e-15 && (b - theta).abs() < 1e-15 && (c - psi).abs() < 1e-15);
        // R(e) is orthonormal and equals the 3-2-1 Euler rotation R_z(ψ) R_y(θ) R_x(φ).
        let r = s.rotation();
        let (sf, cf) = phi.sin_cos();
        let (st, ct) = theta.sin_cos();
        let (sp, cp) = psi.sin_cos();
        let euler = [
            [ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
            [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
            [-st, sf * ct, cf * ct],
        ];
        for i in 0..3 {
            for j in 0..3 {
                assert!((r[i][j] - euler[i][j]).abs() < 1e-15, "R[{i}][{j}]");
            }
        }
    }

    #[test]
    fn published_trim_quaternion_normalises_to_readme_values() {
        // README §4.1: e = (0.999687, 0, 0.025003, 0)/|·|, θ of it (README §3.3).
        let mut s = State {
            e0: 0.999687,
            e2: 0.025003,
            ..State::default()
        };
        let (_, theta_unnormalised, _) = s.euler_angles();
        assert!((theta_unnormalised - 0.05001119284259128).abs() < 1e-16);
        s.normalize_quaternion();
        assert!((s.e0 - 0.9996873758935206).abs() < 1e-16);
        assert!((s.e2 - 0.025003009401408337).abs() < 1e-16);
        let (_, theta, _) = s.euler_angles();
        assert!((theta - 0.050011230483523586).abs() < 1e-16);
        let air = AirData::from_body_velocity(24.968743, 0.0, 1.249755);
        assert!((air.va - 25.000000291201477).abs() < 1e-13);
        assert!((air.alpha - 0.05001104395214544).abs() < 1e-16);
    }

    #[test]
    fn air_data_with_wind_uses_body_frame_rotation() {
        // Flying north at 25 m/s, level, into a 5 m/s headwind (air moving south): V_a = 30.
        let s = State {
            u: 25.0,
            e0: 1.0,
            ..State::default()
        };
        let wind = Wind {
            steady_ned: [-5.0, 0.0, 0.0],
            gust_body: [0.0, 0.0, 1.0],
        };
        let air = s.air_data(&wind);
        assert!((air.va - (900.0f64 + 1.0).sqrt()).abs() < 1e-12);
        assert!((air.alpha - (-1.0f64).atan2(30.0)).abs() < 1e-15);
        let calm = s.air_data(&Wind::CALM);
        assert_eq!((calm.va, calm.alpha, calm.beta), (25.0, 0.0, 0.0));
        assert_eq!(AirData::from_body_velocity(0.0, 0.0, 0.0).beta, 0.0);
    }
}
