//! The controller's tilt limit (`Gains::max_tilt`, `limit_tilt`): the
//! commanded thrust axis never leaves the cone about e3, the vertical force is
//! kept while the quadrotor can push up, a desired force that points down
//! gives a level attitude at zero thrust, and inside the cone the command is
//! the paper's, unchanged.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

use catenary::{Catenary, DEFAULT_MAX_TILT, EstimatorKind, G, Gains, QuadSetpoint, Vec3, estimate, limit_tilt, position_control};
use proptest::prelude::*;

const YAW: f64 = 0.4;

fn setpoint() -> QuadSetpoint {
    QuadSetpoint { position: Vec3::new(0.0, -0.3, 1.0), yaw: YAW, ..Default::default() }
}

/// Gains with a thrust limit too high to clamp, so that thrust × axis is the
/// force the controller commands.
fn unclamped(max_tilt: f64) -> Gains {
    Gains { max_thrust: 1e6, max_tilt, ..Gains::paper_defaults() }
}

/// The command for a desired force `force` (N): at the setpoint, at rest,
/// with the cable force chosen so that f_d = m g e3 − f_cable = `force`.
fn commanding(gains: &Gains, force: Vec3) -> catenary::ControlOutput {
    let sp = setpoint();
    let cable_force = gains.quad_mass * G * Vec3::z() - force;
    position_control(gains, &sp, &sp.position, &Vec3::zeros(), &cable_force)
}

/// The angle between the commanded thrust axis and e3, radians.
fn tilt(out: &catenary::ControlOutput) -> f64 {
    (out.attitude_desired * Vec3::z()).z.clamp(-1.0, 1.0).acos()
}

/// The commanded force f R_d e3, N.
fn thrust_vector(out: &catenary::ControlOutput) -> Vec3 {
    out.attitude_desired * Vec3::z() * out.thrust
}

#[test]
fn far_above_the_setpoint_the_quadrotor_falls_level_at_zero_thrust() {
    let gains = Gains::paper_defaults();
    let sp = setpoint();
    let x_c = Vec3::new(YAW.cos(), YAW.sin(), 0.0);
    for offset in [Vec3::new(0.0, 0.0, 100.0), Vec3::new(30.0, -20.0, 100.0), Vec3::new(0.0, 0.0, 2.0)] {
        let out = position_control(&gains, &sp, &(sp.position + offset), &Vec3::zeros(), &Vec3::zeros());
        // f_d points down (k_p e_p outweighs the weight): no rotor can give it.
        assert!(out.force_desired.z < 0.0, "{offset:?}: {:?}", out.force_desired);
        assert_eq!(out.thrust, 0.0, "{offset:?}");
        assert!((out.attitude_desired * Vec3::z() - Vec3::z()).norm() < 1e-15, "{offset:?}: not level");
        assert!((out.attitude_desired * Vec3::x() - x_c).norm() < 1e-15, "{offset:?}: heading");
    }
}

#[test]
fn a_force_beyond_the_bound_is_tilted_to_it_keeping_its_vertical_part() {
    // f_d = (0.6, 0.8, 0.5) N is 63.4° from e3: horizontal 1 N, vertical 0.5 N.
    let force = Vec3::new(0.6, 0.8, 0.5);
    // 45°: the horizontal part shrinks to 0.5 N along (0.6, 0.8).
    let out = commanding(&unclamped(FRAC_PI_4), force);
    assert!((thrust_vector(&out) - Vec3::new(0.3, 0.4, 0.5)).norm() < 1e-14, "{:?}", thrust_vector(&out));
    assert!((out.thrust - 0.5 * 2f64.sqrt()).abs() < 1e-14);
    assert!((tilt(&out) - FRAC_PI_4).abs() < 1e-14);
    // 30°: horizontal 0.5 tan 30° = 0.5/√3 N, thrust 0.5/cos 30° = 1/√3 N.
    let out = commanding(&unclamped(FRAC_PI_2 / 3.0), force);
    let h = 0.5 / 3f64.sqrt();
    assert!((thrust_vector(&out) - Vec3::new(0.6 * h, 0.8 * h, 0.5)).norm() < 1e-14, "{:?}", thrust_vector(&out));
    assert!((out.thrust - 1.0 / 3f64.sqrt()).abs() < 1e-14);
    // The desired force reported is eq. (13)'s, before the bound.
    assert!((out.force_desired - force).norm() < 1e-15);
}

#[test]
fn inside_the_bound_the_command_is_the_papers() {
    // 40° from e3 with the default 45° bound: z_d = f_d/|f_d|, f = |f_d|.
    let force = Vec3::new(0.5 * 40f64.to_radians().tan(), 0.0, 0.5);
    let out = commanding(&Gains::paper_defaults(), force);
    assert!((out.attitude_desired * Vec3::z() - force.normalize()).norm() < 1e-15);
    assert!((out.thrust - force.norm()).abs() < 1e-15);
    assert_eq!(limit_tilt(&force, DEFAULT_MAX_TILT), force);
}

#[test]
fn the_default_bound_is_45_degrees_and_never_reached_hovering_with_the_chain() {
    let gains = Gains::default();
    assert_eq!(gains.max_tilt, 45f64.to_radians());
    // The paper's heaviest cable (2 m, 56.39 g) at the widest span of its
    // experiments (s = 0.9 m): each quadrotor holds w a horizontally.
    let chain = Catenary { length: 2.0, mass: 0.05639 };
    let (a, b) = (Vec3::new(0.0, -0.9, 1.0), Vec3::new(0.0, 0.9, 1.0));
    let est = estimate(EstimatorKind::General, &chain, &a, &b).unwrap();
    let sp = QuadSetpoint { position: a, yaw: 0.0, ..Default::default() };
    let out = position_control(&gains, &sp, &a, &Vec3::zeros(), &est.force_a);
    let expected_tilt = (chain.weight_per_length() * est.a).atan2(gains.quad_mass * G + 0.5 * chain.weight_per_length() * chain.length);
    assert!((tilt(&out) - expected_tilt).abs() < 1e-12, "{} vs {expected_tilt}", tilt(&out));
    assert!(tilt(&out) < 12f64.to_radians(), "{}°", tilt(&out).to_degrees());
}

#[test]
fn a_bound_out_of_range_is_clamped_and_a_non_finite_force_stays_safe() {
    let force = Vec3::new(10.0, 0.0, 1.0);
    // NaN or ≥ π/2: no bound; negative: 0, straight up.
    assert_eq!(limit_tilt(&force, f64::NAN), force);
    assert_eq!(limit_tilt(&force, 2.0), force);
    assert_eq!(limit_tilt(&force, -1.0), Vec3::new(0.0, 0.0, 1.0));
    let out = commanding(&Gains::paper_defaults(), Vec3::new(f64::NAN, 0.0, 1.0));
    assert_eq!(out.thrust, 0.0);
    assert_eq!(out.attitude_desired * Vec3::z(), Vec3::z());
}

fn force() -> impl Strategy<Value = Vec3> {
    (-20.0..20.0f64, -20.0..20.0f64, -20.0..20.0f64).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

/// A force with an upward part of at least 1 mN.
fn upward_force() -> impl Strategy<Value = Vec3> {
    (-20.0..20.0f64, -20.0..20.0f64, 1e-3..20.0f64).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1024))]

    /// Whatever the errors and the cable force, the thrust axis stays within
    /// the bound and the thrust within [0, max_thrust].
    #[test]
    fn the_tilt_never_exceeds_the_bound(e_p in force(), e_v in force(), cable in force(), max_tilt in 0.05..1.55f64, yaw in -4.0..4.0f64) {
        let gains = Gains { max_tilt, ..Gains::paper_defaults() };
        let sp = QuadSetpoint { yaw, ..setpoint() };
        let out = position_control(&gains, &sp, &(sp.position - e_p), &(-e_v), &cable);
        prop_assert!(tilt(&out) <= max_tilt + 1e-12, "tilt {} > {max_tilt}", tilt(&out));
        prop_assert!((0.0..=gains.max_thrust).contains(&out.thrust));
    }

    /// With an upward part and no thrust clamp, the commanded force keeps the
    /// vertical part of f_d and the direction of its horizontal part, and is
    /// f_d itself inside the bound.
    #[test]
    fn the_vertical_part_and_the_heading_of_the_force_are_kept(f in upward_force(), max_tilt in 0.05..1.55f64) {
        let out = commanding(&unclamped(max_tilt), f);
        let t = thrust_vector(&out);
        let scale = f.norm();
        prop_assert!((t.z - f.z).abs() < 1e-12 * scale, "vertical {} vs {}", t.z, f.z);
        let f_tilt = f.xy().norm().atan2(f.z);
        if f_tilt <= max_tilt - 1e-9 {
            prop_assert!((t - f).norm() < 1e-12 * scale, "{t:?} vs {f:?}");
        } else {
            prop_assert!((tilt(&out) - max_tilt).abs() < 1e-9, "tilt {} vs {max_tilt}", tilt(&out));
            prop_assert!(t.xy().perp(&f.xy()).abs() < 1e-12 * scale * scale && t.xy().dot(&f.xy()) > 0.0);
        }
    }
}
