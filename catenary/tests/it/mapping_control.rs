//! The trajectory mapping against finite differences of its own position map
//! (an independent check of the velocity and acceleration terms, Ṙ and R̈
//! included), and the controller and attitude moment against their defining
//! properties.

use catenary::{Catenary, CatenarySetpoint, EstimatorKind, G, Gains, QuadSetpoint, QuadState, Vec3, attitude_moment, estimate, map_setpoint, position_control};
use nalgebra::{Rotation3, Vector3};

/// A smooth catenary trajectory with every component moving (the paper's
/// flower, with a drifting lowest point and a non-uniform yaw).
fn trajectory(t: f64) -> CatenarySetpoint {
    CatenarySetpoint {
        lowest_point: Vec3::new(0.1 * t.sin(), 0.2 * (0.5 * t).cos(), 0.4 + 0.05 * t * t),
        velocity: Vec3::new(0.1 * t.cos(), -0.1 * (0.5 * t).sin(), 0.1 * t),
        acceleration: Vec3::new(-0.1 * t.sin(), -0.05 * (0.5 * t).cos(), 0.1),
        yaw: 0.3 + t / 10.0 + 0.2 * (1.3 * t).sin(),
        yaw_rate: 0.1 + 0.26 * (1.3 * t).cos(),
        yaw_accel: -0.338 * (1.3 * t).sin(),
        half_span: 0.35 + 0.15 * t.cos(),
        half_span_rate: -0.15 * t.sin(),
        half_span_accel: -0.15 * t.cos(),
    }
}

const CABLE: Catenary = Catenary { length: 1.2, mass: 0.0076 };

fn positions(t: f64) -> (Vec3, Vec3) {
    let (a, b) = map_setpoint(&CABLE, &trajectory(t)).unwrap();
    (a.position, b.position)
}

#[test]
fn velocity_and_acceleration_match_finite_differences() {
    // Five-point stencils, h = 1e-3: truncation O(h⁴) ≈ 1e-12, rounding
    // ≈ 1e-16/h = 1e-13 for velocity and 30·1e-16/(12 h²) ≈ 3e-10 for acceleration.
    let h = 1e-3;
    let mut worst = (0.0f64, 0.0f64);
    for k in 0..200 {
        let t = 0.05 * k as f64;
        let (qa, qb) = map_setpoint(&CABLE, &trajectory(t)).unwrap();
        let p: Vec<(Vec3, Vec3)> = (-2..=2).map(|j| positions(t + j as f64 * h)).collect();
        for (side, q) in [(0, qa), (1, qb)] {
            let x = |j: usize| if side == 0 { p[j].0 } else { p[j].1 };
            let v = (x(0) - 8.0 * x(1) + 8.0 * x(3) - x(4)) / (12.0 * h);
            let acc = (-x(0) + 16.0 * x(1) - 30.0 * x(2) + 16.0 * x(3) - x(4)) / (12.0 * h * h);
            let ev = (q.velocity - v).amax();
            let ea = (q.acceleration - acc).amax();
            assert!(ev < 1e-9, "t={t} side {side}: velocity {:?} vs FD {v:?}", q.velocity);
            assert!(ea < 2e-8, "t={t} side {side}: acceleration {:?} vs FD {acc:?}", q.acceleration);
            worst = (worst.0.max(ev), worst.1.max(ea));
        }
    }
    println!("mapping vs finite differences: worst velocity {:.1e} m/s, acceleration {:.1e} m/s²", worst.0, worst.1);
}

#[test]
fn positions_follow_the_conventions() {
    let sp = trajectory(1.7);
    let (qa, qb) = map_setpoint(&CABLE, &sp).unwrap();
    // Equal heights, horizontal distance 2s, ψ from A to B, quadrotor yaw = ψ.
    assert_eq!(qa.position.z, qb.position.z);
    assert!(((qb.position - qa.position).xy().norm() - 2.0 * sp.half_span).abs() < 1e-15);
    let d = qb.position - qa.position;
    assert!(((-d.x).atan2(d.y) - sp.yaw).abs() < 1e-15);
    assert_eq!((qa.yaw, qb.yaw), (sp.yaw, sp.yaw));
    // The ends are at the sag above the lowest point.
    let est = estimate(EstimatorKind::General, &CABLE, &qa.position, &qb.position).unwrap();
    assert!((qa.position.z - sp.lowest_point.z - est.sag).abs() < 1e-15);
}

#[test]
fn mapping_rejects_bad_setpoints() {
    let mut sp = trajectory(0.0);
    sp.half_span = 0.61; // 2s > ℓ = 1.2
    assert!(map_setpoint(&CABLE, &sp).is_err());
    let mut sp = trajectory(0.0);
    sp.yaw_rate = f64::NAN;
    assert!(map_setpoint(&CABLE, &sp).is_err());
    let mut sp = trajectory(0.0);
    sp.lowest_point.x = f64::INFINITY;
    assert!(map_setpoint(&CABLE, &sp).is_err());
}

#[test]
fn the_check_fails_exactly_where_the_mapping_does_with_its_error() {
    // Every field made non-finite in turn, half-spans across the taut limit,
    // and cables that are not cables: the check says what mapping says.
    let mut cases = Vec::new();
    for k in 0..15 {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut sp = trajectory(0.7);
            match k {
                0..3 => sp.lowest_point[k] = bad,
                3..6 => sp.velocity[k - 3] = bad,
                6..9 => sp.acceleration[k - 6] = bad,
                9 => sp.yaw = bad,
                10 => sp.yaw_rate = bad,
                11 => sp.yaw_accel = bad,
                12 => sp.half_span = bad,
                13 => sp.half_span_rate = bad,
                _ => sp.half_span_accel = bad,
            }
            cases.push((CABLE, sp));
        }
    }
    let limit = CABLE.length / 2.0;
    for s in [-1.0, 0.0, -0.0, 1e-300, 0.3, limit.next_down(), limit, limit.next_up(), 5.0] {
        cases.push((CABLE, CatenarySetpoint { half_span: s, ..trajectory(1.1) }));
    }
    for cable in [Catenary { length: 0.0, ..CABLE }, Catenary { length: f64::NAN, ..CABLE }, Catenary { mass: -1.0, ..CABLE }] {
        cases.push((cable, trajectory(0.2)));
    }
    let mut failures = 0;
    for (cable, sp) in &cases {
        let mapped = map_setpoint(cable, sp).map(|_| ());
        failures += usize::from(mapped.is_err());
        assert_eq!(catenary::check_setpoint(cable, sp), mapped, "{cable:?} {sp:?}");
    }
    // Every non-finite field, the three spans from zero down and the three at or past the limit, and the three cables.
    assert_eq!(failures, 45 + 3 + 3 + 3);
}

fn hover_setpoint() -> QuadSetpoint {
    QuadSetpoint { position: Vec3::new(0.0, -0.3, 1.0), yaw: 0.4, ..Default::default() }
}

#[test]
fn controller_hovers_and_compensates_the_cable() {
    let gains = Gains::paper_defaults();
    let sp = hover_setpoint();
    let cable_force = Vec3::new(0.0, 0.12, -0.2);
    let out = position_control(&gains, &sp, &sp.position, &Vec3::zeros(), &cable_force);
    // At the setpoint: f_d = m g e3 − f_cable, and the thrust is along it.
    let expected = gains.quad_mass * G * Vec3::z() - cable_force;
    assert!((out.force_desired - expected).norm() < 1e-15);
    assert_eq!(out.cable_compensation, -cable_force);
    assert!((out.thrust - expected.norm()).abs() < 1e-14);
    let z_d = out.attitude_desired * Vec3::z();
    assert!((z_d - expected.normalize()).norm() < 1e-15);
    // R_d is a rotation whose y-axis is normal to x_c = Rot_z(ψ) e1 (so x_d lies
    // in the plane of x_c and z_d), with x_d heading along x_c.
    let r = out.attitude_desired.matrix();
    assert!((r.transpose() * r - nalgebra::Matrix3::identity()).amax() < 1e-15);
    assert!((r.determinant() - 1.0).abs() < 1e-15);
    let x_c = Vec3::new(sp.yaw.cos(), sp.yaw.sin(), 0.0);
    assert!((out.attitude_desired * Vec3::y()).dot(&x_c).abs() < 1e-15);
    assert!((out.attitude_desired * Vec3::x()).dot(&x_c) > 0.9);
    // Without compensation the term is zero and the force is just gravity.
    let off = Gains { tension_compensation: false, ..gains };
    let out = position_control(&off, &sp, &sp.position, &Vec3::zeros(), &cable_force);
    assert_eq!(out.cable_compensation, Vec3::zeros());
    assert!((out.force_desired - gains.quad_mass * G * Vec3::z()).norm() < 1e-15);
    assert_eq!(out.attitude_desired * Vec3::x(), Vec3::new(sp.yaw.cos(), sp.yaw.sin(), 0.0));
}

#[test]
fn controller_feedback_signs_and_thrust_limit() {
    let gains = Gains::paper_defaults();
    let sp = hover_setpoint();
    // Below and slower than the setpoint: more upward force.
    let below = sp.position - Vec3::new(0.0, 0.0, 0.1);
    let out = position_control(&gains, &sp, &below, &Vec3::new(0.0, 0.0, -0.2), &Vec3::zeros());
    let extra = out.force_desired.z - gains.quad_mass * G;
    assert!((extra - (gains.kp.z * 0.1 + gains.kv.z * 0.2)).abs() < 1e-14);
    // Far below: the thrust saturates at max_thrust.
    let far = sp.position - Vec3::new(0.0, 0.0, 100.0);
    let out = position_control(&gains, &sp, &far, &Vec3::zeros(), &Vec3::zeros());
    assert_eq!(out.thrust, gains.max_thrust);
    // Far above: the desired force points down; the thrust is zero and the
    // attitude level (tilt_limit::far_above_the_setpoint_…).
    let far = sp.position + Vec3::new(0.0, 0.0, 100.0);
    let out = position_control(&gains, &sp, &far, &Vec3::zeros(), &Vec3::zeros());
    assert_eq!(out.thrust, 0.0);
    assert_eq!(out.attitude_desired * Vec3::z(), Vec3::z());
}

#[test]
fn default_gains_are_the_paper_defaults_and_sane() {
    let g = Gains::default();
    assert_eq!(g, Gains::paper_defaults());
    assert_eq!(g.quad_mass, 0.132);
    // Hover of one quadrotor with half the heaviest cable fits with margin.
    assert!(g.max_thrust > 2.0 * (g.quad_mass + 0.5 * 0.05639) * G);
    // Position loop: ω_n = sqrt(kp/m) in 2–3 rad/s, damping ratio near 1.
    let wn = (g.kp.x / g.quad_mass).sqrt();
    let zeta = g.kv.x / (2.0 * wn * g.quad_mass);
    assert!((2.0..=3.0).contains(&wn) && (0.7..=1.2).contains(&zeta), "ω_n {wn} ζ {zeta}");
    // Attitude loop at least 5× faster.
    let wr = (g.kr.x / g.inertia.x).sqrt();
    assert!(wr >= 5.0 * wn);
}

#[test]
fn attitude_moment_restores_and_damps() {
    let gains = Gains::paper_defaults();
    let desired = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3);
    let at = |att: Rotation3<f64>, omega: Vector3<f64>| {
        attitude_moment(&gains, &QuadState { position: Vec3::zeros(), velocity: Vec3::zeros(), attitude: att, angular_velocity: omega }, &desired)
    };
    // At the desired attitude and at rest: no moment.
    assert!(at(desired, Vector3::zeros()).norm() < 1e-15);
    // Rolled by a small +θ about body x: e_R ≈ θ e1, moment ≈ −k_R θ about x.
    let theta = 1e-3;
    let rolled = desired * Rotation3::from_axis_angle(&Vector3::x_axis(), theta);
    let m = at(rolled, Vector3::zeros());
    assert!((m.x + gains.kr.x * theta).abs() < 1e-6 * gains.kr.x * theta, "{m:?}");
    assert!(m.y.abs() < 1e-9 && m.z.abs() < 1e-9);
    // Spinning about z: damping opposes it (Ω × JΩ vanishes for a principal axis).
    let m = at(desired, Vector3::new(0.0, 0.0, 2.0));
    assert!((m.z + gains.komega.z * 2.0).abs() < 1e-15);
    // Gyroscopic term for a general rate.
    let w = Vector3::new(1.0, -2.0, 0.5);
    let m = at(desired, w);
    let expected = -gains.komega.component_mul(&w) + w.cross(&gains.inertia.component_mul(&w));
    assert!((m - expected).norm() < 1e-15);
}

#[test]
fn paper_estimator_is_the_levelled_symmetric_model() {
    let cable = Catenary { length: 2.0, mass: 0.056 };
    let (a, b) = (Vec3::new(0.2, -0.5, 1.0), Vec3::new(-0.1, 0.3, 1.3));
    let paper = estimate(EstimatorKind::Paper, &cable, &a, &b).unwrap();
    let general = estimate(EstimatorKind::General, &cable, &a, &b).unwrap();
    let s = 0.5 * (b - a).xy().norm();
    let sa = catenary::solve_a(s, cable.length).unwrap();
    let w = cable.weight_per_length();
    // s = d/2, a = solve_a(s, ℓ), lowest point at the horizontal midpoint, mean height − sag.
    assert!((paper.half_span - s).abs() < 1e-15 && (general.half_span - s).abs() < 1e-15);
    assert!((paper.a - sa).abs() < 1e-14 * sa);
    let mid = 0.5 * (a + b);
    let sag = sa * ((s / sa).cosh() - 1.0);
    assert!((paper.lowest_point - Vec3::new(mid.x, mid.y, mid.z - sag)).amax() < 1e-14);
    // Each end carries w ℓ/2 vertically and w a horizontally, towards the other end.
    let towards_b = Vec3::new(b.x - a.x, b.y - a.y, 0.0).normalize();
    assert!((paper.force_a - w * (sa * towards_b - 0.5 * cable.length * Vec3::z())).amax() < 1e-14);
    assert!((paper.force_b - w * (-sa * towards_b - 0.5 * cable.length * Vec3::z())).amax() < 1e-14);
    // The same yaw in both. The general model moves the vertex towards the
    // lower end A by about a h/ℓ (first order in h = 0.3 m; second-order
    // terms make it 10 % less here), and loads the higher end B more; the
    // height of the lowest point changes only at second order.
    assert_eq!(paper.yaw, general.yaw);
    let shift = (paper.lowest_point - general.lowest_point).dot(&towards_b);
    let first_order = general.a * 0.3 / cable.length;
    assert!(shift > 0.8 * first_order && shift < 1.05 * first_order, "shift {shift} vs a h/ℓ = {first_order}");
    assert!((general.lowest_point.z - paper.lowest_point.z).abs() < 0.1 * shift);
    assert!(general.force_b.z < general.force_a.z);
}
