//! The geometric controller (paper eq. 13, corrected, with a tilt limit)
//! and Lee's SO(3) attitude controller (Lee, Leok, McClamroch 2010).

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

use nalgebra::{Rotation3, Vector3};

use crate::{G, QuadSetpoint, Vec3};

/// Controller gains and the quadrotor model, with the authors' defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// Position gain K_p, N/m, per axis.
    pub kp: Vec3,
    /// Velocity gain K_v, N·s/m, per axis.
    pub kv: Vec3,
    /// Attitude gain K_R, N·m/rad, per axis.
    pub kr: Vec3,
    /// Angular-rate gain K_Ω, N·m·s/rad, per axis.
    pub komega: Vec3,
    /// Quadrotor mass, kg.
    pub quad_mass: f64,
    /// Inertia diagonal, kg·m².
    pub inertia: Vec3,
    /// Thrust limit per quadrotor, newtons.
    pub max_thrust: f64,
    /// Tilt limit, radians, in (0, π/2): the largest angle between the
    /// commanded thrust axis R_d e3 and the world's e3 (see [`limit_tilt`]).
    /// Not in the paper; [`DEFAULT_MAX_TILT`] unless configured.
    pub max_tilt: f64,
    /// Add the cable-force compensation term to the desired force.
    pub tension_compensation: bool,
}

/// The default tilt limit, radians: 45°, PX4's default (`MPC_TILTMAX_AIR`).
/// Normal flight stays far inside it: hovering with the paper's heaviest
/// chain tilts each quadrotor by a few degrees.
pub const DEFAULT_MAX_TILT: f64 = FRAC_PI_4;

/// A quadrotor's measured state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadState {
    pub position: Vec3,
    pub velocity: Vec3,
    pub attitude: Rotation3<f64>,
    /// Body angular velocity, rad/s.
    pub angular_velocity: Vector3<f64>,
}

/// What the position controller commands. (`Default`: zero force and thrust,
/// identity attitude — a placeholder, not a command.)
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlOutput {
    /// Desired force f^d, newtons, world frame (eq. 13, before the tilt limit).
    pub force_desired: Vec3,
    /// Collective thrust f, newtons, from the tilt-limited force (clamped to
    /// [0, max_thrust]).
    pub thrust: f64,
    /// Desired attitude R^d.
    pub attitude_desired: Rotation3<f64>,
    /// Cable-force compensation term, newtons (−force of the cable on the quadrotor).
    pub cable_compensation: Vec3,
}

impl Gains {
    /// Defaults for the paper's 132 g quadrotor (§IV-B: 131.99 g, brushless,
    /// crazybolt-based).
    ///
    /// The paper gives no gains. The authors' MATLAB simulation (see
    /// [`Gains::authors_matlab`]) models a different 0.3 kg vehicle. So:
    /// - **Position**: a well-damped loop on the quadrotor's own mass,
    ///   ω_n = 2.5 rad/s and ζ = 0.9. That gives `k_p = m ω_n² = 0.825 N/m`
    ///   and `k_v = 2 ζ ω_n m = 0.594 N·s/m` per axis. The feed-forward m ẍ_d
    ///   carries the trajectory (the paper's flower has 1 rad/s components),
    ///   so the feedback only corrects errors.
    /// - **Inertia**: J = diag(1.5, 1.5, 2.7)·10⁻⁴ kg·m². That is the
    ///   Crazyflie 2.1's 1.66·10⁻⁵ scaled by mass (×4) and by arm length
    ///   squared (~×2.25) for a 132 g frame.
    /// - **Attitude**: ω_n = 25 rad/s (10× the position loop, so the two
    ///   loops separate) and ζ = 0.9. That gives `k_R = J ω_n²` and
    ///   `k_Ω = 2 ζ ω_n J` per axis.
    /// - **Thrust limit**: 2.5 × the hover weight of one quadrotor carrying
    ///   half the heaviest cable of the paper (56.39 g plastic chain):
    ///   2.5 × (0.132 + 0.0282) × 9.81 ≈ 3.93 N.
    /// - **Tilt limit**: [`DEFAULT_MAX_TILT`] (45°).
    /// - **Cable compensation**: on. The paper needs it for the chain.
    pub fn paper_defaults() -> Self {
        let quad_mass = 0.132;
        // Position loop: ω_n = 2.5 rad/s, ζ = 0.9 on the quadrotor mass.
        let (wp, zp) = (2.5, 0.9);
        let kp = quad_mass * wp * wp;
        let kv = 2.0 * zp * wp * quad_mass;
        // Attitude loop: ω_n = 25 rad/s (10× the position loop), ζ = 0.9.
        let inertia = Vec3::new(1.5e-4, 1.5e-4, 2.7e-4);
        let (wr, zr) = (25.0, 0.9);
        // Thrust limit: 2.5 × the hover weight of one quadrotor carrying half
        // the heaviest cable of the paper (the 56.39 g plastic chain).
        let max_thrust = 2.5 * (quad_mass + 0.5 * 0.05639) * G;
        Self {
            kp: Vec3::repeat(kp),
            kv: Vec3::repeat(kv),
            kr: inertia * (wr * wr),
            komega: inertia * (2.0 * zr * wr),
            quad_mass,
            inertia,
            max_thrust,
            max_tilt: DEFAULT_MAX_TILT,
            tension_compensation: true,
        }
    }
}

impl Gains {
    /// The values of the authors' MATLAB simulation
    /// (`diegosdantonio/Catenary_robot_MATLAB`, `main.m`):
    /// - m = 0.3 kg, J = diag(0.557, 0.557, 1.05)·10e-2 kg·m²;
    /// - k1 = diag(15, 15, 15), k2 = diag(5, 5, 10), kR = 200, kΩ = 1.
    ///
    /// They are for that 0.3 kg model, not the paper's 132 g quadrotor, so
    /// they are kept for comparison, not as the default. The thrust and tilt
    /// limits and the compensation flag are as in [`Gains::paper_defaults`],
    /// with the thrust limit scaled to the 0.3 kg mass. The MATLAB model has
    /// no limits and no cable force.
    pub fn authors_matlab() -> Self {
        let quad_mass = 0.3;
        Self {
            kp: Vec3::repeat(15.0),
            kv: Vec3::new(5.0, 5.0, 10.0),
            kr: Vec3::repeat(200.0),
            komega: Vec3::repeat(1.0),
            quad_mass,
            inertia: Vec3::new(0.557, 0.557, 1.05) * 10e-2,
            max_thrust: 2.5 * (quad_mass + 0.5 * 0.05639) * G,
            max_tilt: DEFAULT_MAX_TILT,
            tension_compensation: true,
        }
    }
}

impl Default for Gains {
    fn default() -> Self {
        Self::paper_defaults()
    }
}

/// Desired force, attitude and thrust for one quadrotor. `cable_force` is the
/// force of the cable on this quadrotor (newtons); it is compensated when
/// `gains.tension_compensation` is set.
///
/// `f_d = K_p e_p + K_v e_v + m ẍ_d + m g e3 − f_cable` (eq. 13 with the sign
/// of gravity corrected and the cable term written as the force on the
/// quadrotor). The attitude and thrust follow the tilt-limited force
/// `f_l = limit_tilt(f_d, max_tilt)` (equal to f_d in normal flight):
/// `z_d = f_l/|f_l|`, `y_d = z_d × x_c / |·|` with `x_c = Rot_z(ψ) e1`,
/// `x_d = y_d × z_d`, thrust `f = f_l · R_d e3` clamped to `[0, max_thrust]`.
pub fn position_control(gains: &Gains, sp: &QuadSetpoint, position: &Vec3, velocity: &Vec3, cable_force: &Vec3) -> ControlOutput {
    let e_p = sp.position - position;
    let e_v = sp.velocity - velocity;
    let cable_compensation = if gains.tension_compensation { -cable_force } else { Vec3::zeros() };
    let force_desired = gains.kp.component_mul(&e_p) + gains.kv.component_mul(&e_v) + gains.quad_mass * (sp.acceleration + G * Vec3::z()) + cable_compensation;
    let force_limited = limit_tilt(&force_desired, gains.max_tilt);
    let attitude_desired = desired_attitude(&force_limited, sp.yaw);
    let thrust = force_limited.dot(&(attitude_desired * Vec3::z()));
    let thrust = if thrust.is_finite() { thrust.clamp(0.0, gains.max_thrust) } else { 0.0 };
    ControlOutput { force_desired, thrust, attitude_desired, cable_compensation }
}

/// A desired force, newtons, bounded to the cone of half-angle `max_tilt`
/// (radians, in (0, π/2)) about the world's e3, as flight stacks bound the
/// tilt (PX4's `MPC_TILTMAX_AIR`, priority to altitude):
/// - inside the cone, the force unchanged;
/// - outside it with an upward part `f_z > 0`, the vertical part kept and
///   the horizontal part shortened, along its direction, to `f_z tan(max_tilt)`;
/// - with no upward part (`f_z ≤ 0`, e.g. far above the setpoint), zero:
///   a rotor cannot push down, so the quadrotor falls level at zero thrust
///   rather than turning upside down at full thrust.
///
/// A non-finite force is returned as it is ([`position_control`] then
/// commands a level attitude at zero thrust). A `max_tilt` outside
/// [0, π/2] is taken as the nearest end of it (NaN as π/2: no bound).
pub fn limit_tilt(force: &Vec3, max_tilt: f64) -> Vec3 {
    if !force.iter().all(|c| c.is_finite()) {
        return *force;
    }
    if force.z <= 0.0 {
        return Vec3::zeros();
    }
    let max_tilt = if max_tilt.is_nan() { FRAC_PI_2 } else { max_tilt.clamp(0.0, FRAC_PI_2) };
    let horizontal = force.xy().norm();
    let allowed = force.z * max_tilt.tan();
    if horizontal <= allowed {
        return *force;
    }
    let scale = allowed / horizontal;
    Vec3::new(force.x * scale, force.y * scale, force.z)
}

/// R_d = [x_d, y_d, z_d] from the desired force and the yaw ψ. A zero or
/// non-finite force gives z_d = e3; a force along x_c falls back to e2 for the
/// heading so the result is always a rotation.
pub fn desired_attitude(force_desired: &Vec3, yaw: f64) -> Rotation3<f64> {
    let norm = force_desired.norm();
    let z_d = if norm > 0.0 && norm.is_finite() { force_desired / norm } else { Vec3::z() };
    let (sin, cos) = yaw.sin_cos();
    let x_c = Vec3::new(cos, sin, 0.0);
    let mut y_d = z_d.cross(&x_c);
    if y_d.norm() < 1e-9 {
        y_d = z_d.cross(&Vec3::new(-sin, cos, 0.0)).cross(&z_d);
    }
    let y_d = y_d.normalize();
    let x_d = y_d.cross(&z_d);
    Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[x_d, y_d, z_d]))
}

/// Lee's SO(3) attitude moment, N·m, body frame, tracking `desired` with zero
/// desired angular velocity:
/// `e_R = ½ vee(R_dᵀ R − Rᵀ R_d)`, `e_Ω = Ω`, `M = −k_R∘e_R − k_Ω∘e_Ω + Ω × J Ω`.
pub fn attitude_moment(gains: &Gains, state: &QuadState, desired: &Rotation3<f64>) -> Vector3<f64> {
    let r = state.attitude.matrix();
    let rd = desired.matrix();
    let m = rd.transpose() * r - r.transpose() * rd;
    let e_r = 0.5 * Vector3::new(m[(2, 1)], m[(0, 2)], m[(1, 0)]);
    let omega = state.angular_velocity;
    let j_omega = gains.inertia.component_mul(&omega);
    -gains.kr.component_mul(&e_r) - gains.komega.component_mul(&omega) + omega.cross(&j_omega)
}
