//! Newton–Euler dynamics of one quadrotor (paper eqs. 3–4) with attitude as
//! a rotation matrix and body rates, and the fixed-step RK4 integrator of
//! the two-quadrotor system (coupled through the cable force).
//!
//! m ẍ = −m g e₃ + f R e₃ + F_cable,  Ṙ = R Ω̂,  J Ω̇ = −Ω × J Ω + τ.
//! After each step R is re-orthonormalised (Gram–Schmidt on its columns).

use catenary::{G, Vec3};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion};

/// The true state of one quadrotor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidBody {
    /// Position, metres, world.
    pub position: Vec3,
    /// Velocity, m/s, world.
    pub velocity: Vec3,
    /// Attitude ^W R (body → world).
    pub attitude: Matrix3<f64>,
    /// Body angular velocity Ω, rad/s.
    pub angular_velocity: Vec3,
}

/// The inputs held over one physics step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inputs {
    /// Collective thrust f, newtons.
    pub thrust: f64,
    /// Body moment τ, N·m.
    pub moment: Vec3,
}

/// The plant: mass and inertia.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plant {
    /// kg.
    pub mass: f64,
    /// Diagonal of J, kg·m².
    pub inertia: Vec3,
}

/// Time derivative of a body's state (same layout).
#[derive(Debug, Clone, Copy)]
struct Deriv {
    dx: Vec3,
    dv: Vec3,
    dr: Matrix3<f64>,
    dw: Vec3,
}

fn hat(w: &Vec3) -> Matrix3<f64> {
    Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

impl Plant {
    fn deriv(&self, s: &RigidBody, u: &Inputs, cable_force: &Vec3) -> Deriv {
        let thrust_dir = s.attitude.column(2).into_owned();
        let dv = -G * Vec3::z() + (thrust_dir * u.thrust + cable_force) / self.mass;
        let jw = self.inertia.component_mul(&s.angular_velocity);
        let dw = (u.moment - s.angular_velocity.cross(&jw)).component_div(&self.inertia);
        Deriv { dx: s.velocity, dv, dr: s.attitude * hat(&s.angular_velocity), dw }
    }
}

impl RigidBody {
    /// At rest at `position` with attitude `attitude`.
    pub fn at(position: Vec3, velocity: Vec3, attitude: Rotation3<f64>) -> RigidBody {
        RigidBody { position, velocity, attitude: *attitude.matrix(), angular_velocity: Vec3::zeros() }
    }

    fn plus(&self, d: &Deriv, h: f64) -> RigidBody {
        RigidBody {
            position: self.position + d.dx * h,
            velocity: self.velocity + d.dv * h,
            attitude: self.attitude + d.dr * h,
            angular_velocity: self.angular_velocity + d.dw * h,
        }
    }

    /// The attitude as a rotation (the matrix is kept orthonormal).
    pub fn rotation(&self) -> Rotation3<f64> {
        Rotation3::from_matrix_unchecked(self.attitude)
    }

    /// The attitude as a unit quaternion.
    pub fn quaternion(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_rotation_matrix(&self.rotation())
    }

    fn orthonormalise(&mut self) {
        let m = &self.attitude;
        let x = m.column(0).normalize();
        let y0 = m.column(1).into_owned();
        let y = (y0 - x * x.dot(&y0)).normalize();
        let z = x.cross(&y);
        self.attitude = Matrix3::from_columns(&[x, y, z]);
    }
}

/// One RK4 step of both bodies. `cable` gives the cable forces on A and B
/// for their positions at each of the four stages (it may hold a value).
pub fn rk4_step(plant: &Plant, bodies: [RigidBody; 2], inputs: [Inputs; 2], h: f64, mut cable: impl FnMut(&Vec3, &Vec3) -> [Vec3; 2]) -> [RigidBody; 2] {
    let [a, b] = bodies;
    let f1 = cable(&a.position, &b.position);
    let k1 = [plant.deriv(&a, &inputs[0], &f1[0]), plant.deriv(&b, &inputs[1], &f1[1])];
    let stage = |k: &[Deriv; 2], s: f64, cable: &mut dyn FnMut(&Vec3, &Vec3) -> [Vec3; 2]| {
        let (sa, sb) = (a.plus(&k[0], s), b.plus(&k[1], s));
        let f = cable(&sa.position, &sb.position);
        [plant.deriv(&sa, &inputs[0], &f[0]), plant.deriv(&sb, &inputs[1], &f[1])]
    };
    let k2 = stage(&k1, 0.5 * h, &mut cable);
    let k3 = stage(&k2, 0.5 * h, &mut cable);
    let k4 = stage(&k3, h, &mut cable);
    let combine = |s: &RigidBody, i: usize| {
        let d = Deriv {
            dx: k1[i].dx + 2.0 * k2[i].dx + 2.0 * k3[i].dx + k4[i].dx,
            dv: k1[i].dv + 2.0 * k2[i].dv + 2.0 * k3[i].dv + k4[i].dv,
            dr: k1[i].dr + 2.0 * k2[i].dr + 2.0 * k3[i].dr + k4[i].dr,
            dw: k1[i].dw + 2.0 * k2[i].dw + 2.0 * k3[i].dw + k4[i].dw,
        };
        let mut next = s.plus(&d, h / 6.0);
        next.orthonormalise();
        next
    };
    [combine(&a, 0), combine(&b, 1)]
}
