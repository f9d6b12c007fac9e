//! Property tests (proptest): the physics and geometry that must hold for any
//! cable — force balance, the curve's ends and length — the round trip
//! mapping → estimator, and typed errors (never a panic, never a NaN) for bad input.

use catenary::{estimate, map_setpoint, solve_a, wrap_angle, Catenary, CatenaryError, CatenarySetpoint, EstimatorKind, Vec3, G};
use proptest::prelude::*;

fn point() -> impl Strategy<Value = Vec3> {
    (-5.0..5.0f64, -5.0..5.0f64, -2.0..3.0f64).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

/// Two ends at least 1 cm apart horizontally, and a cable `slack` times their distance.
fn hanging(slack: std::ops::Range<f64>) -> impl Strategy<Value = (Vec3, Vec3, Catenary)> {
    (point(), point(), slack, 0.001..1.0f64)
        .prop_filter("ends apart horizontally", |(a, b, _, _)| (b - a).xy().norm() > 0.01)
        .prop_map(|(a, b, k, mass)| (a, b, Catenary { length: (b - a).norm() * k, mass }))
}

/// Polyline length of n points equally spaced in arc length.
fn polyline(shape: &catenary::Shape, n: usize) -> f64 {
    shape.sample(n).windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// f_a + f_b = −m g e3: the ends carry the cable's whole weight and no net
    /// horizontal force. The bound is relative to the forces involved, which
    /// grow without limit as the cable becomes taut.
    #[test]
    fn force_balance((a, b, cable) in hanging(1.000001..30.0)) {
        let shape = cable.between(&a, &b).unwrap();
        let net = shape.force_a + shape.force_b + cable.mass * G * Vec3::z();
        let scale = cable.mass * G + shape.force_a.norm() + shape.force_b.norm();
        prop_assert!(net.norm() <= 1e-13 * scale, "net {net:?} scale {scale}");
        // The forces point along the cable, towards it: A is pulled towards B horizontally.
        prop_assert!(shape.force_a.xy().dot(&(b - a).xy()) > 0.0);
        prop_assert!(shape.force_b.xy().dot(&(a - b).xy()) > 0.0);
    }

    /// The sampled curve starts at A, ends at B, and its length is ℓ.
    #[test]
    fn curve_through_the_ends_with_the_cable_length((a, b, cable) in hanging(1.00001..5.0)) {
        let shape = cable.between(&a, &b).unwrap();
        let pts = shape.sample(64);
        prop_assert_eq!(pts.len(), 64);
        let tol = 1e-12 * (1.0 + a.amax().max(b.amax()) + cable.length);
        prop_assert!((pts[0] - a).amax() <= tol, "start {:?} vs A {a:?}", pts[0]);
        prop_assert!((pts[63] - b).amax() <= tol, "end {:?} vs B {b:?}", pts[63]);
        // The lowest point is the minimum over the curve (up to the sampling).
        let zmin = pts.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
        prop_assert!(shape.lowest_point.z <= zmin + tol);
        // Arc length: the field, and independently the polyline through the
        // samples, Richardson-extrapolated. A chord of arc Δ is short by
        // ≈ κ²Δ³/24 with curvature κ ≤ 1/a, so the relative error is O((Δ/a)²) and,
        // after extrapolation, O((Δ/a)⁴): keep Δ ≤ a/20 (deep, folded cables have a ≪ ℓ).
        prop_assert!((shape.arc_length - cable.length).abs() <= 1e-12 * cable.length);
        let n = (20.0 * cable.length / shape.a).clamp(2000.0, 4e6) as usize + 1;
        let (l1, l2) = (polyline(&shape, n), polyline(&shape, 2 * n - 1));
        let length = (4.0 * l2 - l1) / 3.0;
        prop_assert!((length - cable.length).abs() <= 1e-8 * cable.length, "polyline {length} vs ℓ {}", cable.length);
    }

    /// Nearly taut cables, slack 1 + 10⁻⁹ … 1 + 10⁻², at any tilt: the curve
    /// still ends at B, has length ℓ, and the forces balance the weight. The
    /// tension grows like ℓ/sqrt(slack) and is ill-conditioned in the inputs,
    /// so the bounds are relative to the forces and coordinates involved.
    #[test]
    fn nearly_taut((a, b, _) in hanging(1.0..1.1), exponent in -9.0..-2.0f64) {
        let cable = Catenary { length: (b - a).norm() * (1.0 + 10f64.powf(exponent)), mass: 0.05 };
        let shape = cable.between(&a, &b).unwrap();
        let pts = shape.sample(3);
        let tol = 1e-12 * (1.0 + a.amax().max(b.amax()) + cable.length);
        prop_assert!((pts[0] - a).amax() <= tol && (pts[2] - b).amax() <= tol, "{pts:?} vs {a:?} {b:?}");
        prop_assert!((shape.arc_length - cable.length).abs() <= 1e-12 * cable.length);
        let net = shape.force_a + shape.force_b + cable.mass * G * Vec3::z();
        prop_assert!(net.norm() <= 1e-13 * (cable.mass * G + shape.force_a.norm() + shape.force_b.norm()));
        prop_assert!(shape.lowest_point.iter().all(|v| v.is_finite()) && shape.sag >= 0.0);
    }

    /// mapping → estimator: the quadrotor positions the mapping asks for give
    /// back x_C, ψ and s.
    #[test]
    fn mapping_then_estimator_round_trip(
        xc in point(), yaw in -std::f64::consts::PI..std::f64::consts::PI, frac in 0.02..0.995f64, length in 0.3..4.0f64,
    ) {
        let cable = Catenary { length, mass: 0.05 };
        let sp = CatenarySetpoint { lowest_point: xc, yaw, half_span: 0.5 * length * frac, ..Default::default() };
        let (qa, qb) = map_setpoint(&cable, &sp).unwrap();
        for kind in [EstimatorKind::General, EstimatorKind::Paper] {
            let est = estimate(kind, &cable, &qa.position, &qb.position).unwrap();
            prop_assert!((est.lowest_point - xc).amax() <= 1e-12, "{kind:?}: x_C {:?} vs {xc:?}", est.lowest_point);
            prop_assert!(wrap_angle(est.yaw - yaw).abs() <= 1e-12, "{kind:?}: ψ {} vs {yaw}", est.yaw);
            prop_assert!((est.half_span - sp.half_span).abs() <= 1e-12, "{kind:?}: s {} vs {}", est.half_span, sp.half_span);
            prop_assert!(est.vertex_inside);
        }
    }

    /// Valid input always gives finite output.
    #[test]
    fn estimate_is_finite((a, b, cable) in hanging(1.0000001..1000.0), paper in any::<bool>()) {
        let kind = if paper { EstimatorKind::Paper } else { EstimatorKind::General };
        match estimate(kind, &cable, &a, &b) {
            Ok(e) => {
                let scalars = [e.yaw, e.half_span, e.a, e.sag];
                prop_assert!(scalars.iter().all(|v| v.is_finite()), "{e:?}");
                prop_assert!(e.lowest_point.iter().chain(e.force_a.iter()).chain(e.force_b.iter()).all(|v| v.is_finite()));
                prop_assert!(e.sample(8).iter().all(|p| p.iter().all(|v| v.is_finite())));
            }
            // Levelling the ends (paper model) can only shorten the chord, so it never fails here.
            Err(err) => prop_assert!(false, "{kind:?}: {err}"),
        }
    }

    /// Bad input: a typed error, never a panic or a NaN.
    #[test]
    fn estimator_rejects_bad_input(
        a in point(), b in point(), which in 0usize..6, bad in prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
        shrink in 0.0..1.0f64, paper in any::<bool>(),
    ) {
        let kind = if paper { EstimatorKind::Paper } else { EstimatorKind::General };
        let chord = (b - a).norm();
        let (mut a2, mut b2) = (a, b);
        let mut cable = Catenary { length: chord + 1.0, mass: 0.05 };
        let expect_nonfinite = which < 3;
        match which {
            0 => a2[1] = bad,
            1 => b2[2] = bad,
            2 => cable.length = bad,
            // Span ≥ length: taut or impossible.
            3 => cable.length = (b - a).xy().norm() * shrink,
            4 => cable.length = -chord - 1.0,
            _ => cable.mass = -1.0,
        }
        let result = estimate(kind, &cable, &a2, &b2);
        match result {
            Err(CatenaryError::NonFinite { .. }) => prop_assert!(expect_nonfinite),
            Err(CatenaryError::Taut { .. } | CatenaryError::NonPositiveLength { .. } | CatenaryError::NonPositiveSpan { .. } | CatenaryError::NegativeMass { .. }) => prop_assert!(!expect_nonfinite),
            Ok(e) => prop_assert!(false, "accepted bad input (case {which}): {e:?}"),
        }
    }

    #[test]
    fn solve_a_rejects_bad_input(s in -1.0..3.0f64, l in -1.0..3.0f64) {
        match solve_a(s, l) {
            Ok(a) => prop_assert!(s > 0.0 && 2.0 * s < l && a.is_finite() && a > 0.0),
            Err(_) => prop_assert!(!(s > 0.0 && 2.0 * s < l)),
        }
    }
}

#[test]
fn vertical_cable_is_a_typed_error() {
    let cable = Catenary { length: 2.0, mass: 0.1 };
    let a = Vec3::new(1.0, 2.0, 0.0);
    assert_eq!(cable.between(&a, &Vec3::new(1.0, 2.0, 1.0)), Err(CatenaryError::NonPositiveSpan { half_span: 0.0 }));
    assert!(matches!(cable.between(&a, &a), Err(CatenaryError::NonPositiveSpan { .. })));
    assert!(matches!(solve_a(0.0, 1.0), Err(CatenaryError::NonPositiveSpan { .. })));
    assert!(matches!(solve_a(0.5, 1.0), Err(CatenaryError::Taut { .. })));
    assert!(matches!(solve_a(f64::NAN, 1.0), Err(CatenaryError::NonFinite { .. })));
}

#[test]
fn wrap_angle_range() {
    use std::f64::consts::PI;
    assert_eq!(wrap_angle(PI), PI);
    assert_eq!(wrap_angle(-PI), PI);
    assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-15);
    assert!((wrap_angle(-0.5 * PI - 4.0 * PI) + 0.5 * PI).abs() < 1e-14);
    assert_eq!(wrap_angle(0.25), 0.25);
    for k in -50..50 {
        let x = 0.37 + k as f64 * 0.9;
        let w = wrap_angle(x);
        assert!(w > -PI && w <= PI);
        assert!(((x - w) / (2.0 * PI) - ((x - w) / (2.0 * PI)).round()).abs() < 1e-12);
    }
    assert!(wrap_angle(f64::NAN).is_nan());
}
