//! Property tests (proptest): the physics and geometry that must hold for any
//! cable — force balance, the curve's ends and length — the round trip
//! mapping → estimator, the lowest point's Jacobian against finite
//! differences of `Catenary::between`, and typed errors (never a panic,
//! never a NaN) for bad input. The covariance's are in `covariance.rs`, the
//! loaded cable's in `loaded.rs`.

use catenary::{Catenary, CatenaryError, CatenarySetpoint, EstimatorKind, G, LowestPointJacobian, Shape, Vec3, estimate, map_setpoint, solve_a, wrap_angle};
use nalgebra::Matrix3;
use proptest::prelude::*;

pub(crate) fn point() -> impl Strategy<Value = Vec3> {
    (-5.0..5.0f64, -5.0..5.0f64, -2.0..3.0f64).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

/// Two ends at least 1 cm apart horizontally, and a cable `slack` times their distance.
pub(crate) fn hanging(slack: std::ops::Range<f64>) -> impl Strategy<Value = (Vec3, Vec3, Catenary)> {
    (point(), point(), slack, 0.001..1.0f64)
        .prop_filter("ends apart horizontally", |(a, b, _, _)| (b - a).xy().norm() > 0.01)
        .prop_map(|(a, b, k, mass)| (a, b, Catenary { length: (b - a).norm() * k, mass }))
}

/// The larger miss of the shape's arc lengths from their definitions,
/// `arc_a = −a sinh(u0/a)` and `arc_b = a sinh((d − u0)/a)` (metres): the
/// shape takes `arc_b` as `ℓ + arc_a` where that loses nothing, so this
/// checks that identity against the direct formula.
fn arcs_by_their_definition(shape: &catenary::Shape) -> f64 {
    let (a, d, u0) = (shape.a, shape.span, shape.vertex_offset);
    (shape.arc_a + a * (u0 / a).sinh()).abs().max((shape.arc_b - a * ((d - u0) / a).sinh()).abs())
}

/// Polyline length of n points equally spaced in arc length from A to B
/// (not `sample`, which splits the steps at the vertex: Richardson needs
/// the finer polyline to halve every step of the coarser).
fn polyline(shape: &catenary::Shape, n: usize) -> f64 {
    let step = (shape.arc_b - shape.arc_a) / (n - 1) as f64;
    let pts: Vec<Vec3> = (0..n).map(|i| shape.point_at_arc(shape.arc_a + step * i as f64)).collect();
    pts.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

/// The curve as an explicit function of the horizontal distance u from A
/// along `direction`, from the shape's own a, vertex offset u0 and vertex
/// height only: `z(u) = z_vertex + a (cosh((u − u0)/a) − 1)`.
fn explicit_z(shape: &Shape, u: f64) -> f64 {
    shape.vertex.z + shape.a * (((u - shape.vertex_offset) / shape.a).cosh() - 1.0)
}

/// How far the explicit curve, drawn from `from` along `direction` over the
/// span, misses the points `from` and `to` it should join (metres): z(0)
/// against `from`'s height, z(d) against `to`'s, and `from` + d · direction
/// against `to` horizontally.
pub(crate) fn explicit_curve_misses(shape: &Shape, from: &Vec3, to: &Vec3) -> f64 {
    let end = from + shape.span * shape.direction;
    let (z0, z1) = (explicit_z(shape, 0.0), explicit_z(shape, shape.span));
    (z0 - from.z).abs().max((z1 - to.z).abs()).max((end - to).xy().amax())
}

/// The length of the explicit curve over the span, `∫₀ᵈ sqrt(1 + z′(u)²) du`
/// with `z′ = sinh((u − u0)/a)`, by Simpson's rule at n and 2n steps,
/// Richardson-extrapolated: the error is O((h/a)⁶) relative, and h ≤ a/50
/// (n at least 2000). Nothing of the shape's arc fields enters.
pub(crate) fn explicit_curve_length(shape: &Shape) -> f64 {
    let (a, d, u0) = (shape.a, shape.span, shape.vertex_offset);
    if d == 0.0 {
        return 0.0;
    }
    let f = |u: f64| {
        let slope = ((u - u0) / a).sinh();
        slope.mul_add(slope, 1.0).sqrt()
    };
    let simpson = |n: usize| {
        let h = d / n as f64;
        let inner: f64 = (1..n).map(|i| f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 }).sum();
        (f(0.0) + inner + f(d)) * h / 3.0
    };
    let n = 2 * ((25.0 * d / a).ceil() as usize).clamp(1000, 2_000_000);
    (16.0 * simpson(2 * n) - simpson(n)) / 15.0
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
        // The explicit curve z(u) of the shape's a, u0 and vertex runs through
        // A and B, and its length, integrated, is ℓ (the field `arc_length`
        // claims it).
        let miss = explicit_curve_misses(&shape, &a, &b);
        prop_assert!(miss <= tol, "explicit curve off the ends by {miss:e}");
        let integral = explicit_curve_length(&shape);
        let off = (integral - cable.length).abs().max((integral - shape.arc_length).abs());
        prop_assert!(off <= 1e-11 * cable.length, "∫ sqrt(1 + z′²) du = {integral} vs ℓ {} (field {})", cable.length, shape.arc_length);
        // Independently, the polyline through points at equal arc steps,
        // Richardson-extrapolated. A chord of arc Δ is short by
        // ≈ κ²Δ³/24 with curvature κ ≤ 1/a, so the relative error is O((Δ/a)²) and,
        // after extrapolation, O((Δ/a)⁴): keep Δ ≤ a/20 (deep, folded cables have a ≪ ℓ).
        prop_assert!(arcs_by_their_definition(&shape) <= 1e-11 * cable.length, "arcs {} {}", shape.arc_a, shape.arc_b);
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
        // The explicit curve's length, integrated, is ℓ, which exceeds the
        // chord by as little as 1e-9 of it.
        let integral = explicit_curve_length(&shape);
        prop_assert!((integral - cable.length).abs() <= 1e-12 * cable.length, "∫ sqrt(1 + z′²) du = {integral} vs ℓ {}", cable.length);
        prop_assert!(arcs_by_their_definition(&shape) <= 1e-11 * cable.length, "arcs {} {}", shape.arc_a, shape.arc_b);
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
            Err(e @ CatenaryError::NegativeSigma { .. }) => prop_assert!(false, "not a σ (case {which}): {e}"),
            Ok(e) => prop_assert!(false, "accepted bad input (case {which}): {e:?}"),
            Err(other) => prop_assert!(false, "unexpected error (case {which}): {other}"),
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

/// Lengths the arithmetic cannot hold (ℓ² overflows beyond about 10¹⁵⁴ m, or
/// sinh(ξ) beyond ℓ/span ≈ 10³⁰⁵) are `TooLong`, not `Taut`; a long cable
/// within range still balances its weight.
#[test]
fn a_cable_beyond_double_precision_is_too_long_not_taut() {
    let (a, b) = (Vec3::new(0.0, -0.4, 1.0), Vec3::new(0.0, 0.4, 1.2));
    for length in [1e160, 1e308] {
        let r = Catenary { length, mass: 1.0 }.between(&a, &b);
        assert!(matches!(r, Err(CatenaryError::TooLong { length: l, span }) if l == length && span == 0.8), "{length:e}: {r:?}");
    }
    let r = Catenary { length: 1e100, mass: 1.0 }.between(&Vec3::zeros(), &Vec3::new(0.0, 1e-210, 0.0));
    assert!(matches!(r, Err(CatenaryError::TooLong { .. })), "{r:?}");
    let shape = Catenary { length: 1e150, mass: 1.0 }.between(&a, &b).unwrap();
    assert!((shape.force_a.z + shape.force_b.z + G).abs() < 1e-12 * G, "{:?} {:?}", shape.force_a, shape.force_b);
}

#[test]
fn a_shape_written_in_place_is_the_shape_and_an_error_leaves_it_alone() {
    let cable = Catenary { length: 2.0, mass: 0.1 };
    let (a, b) = (Vec3::new(0.1, -0.4, 1.0), Vec3::new(0.3, 0.5, 1.3));
    let mut shape = cable.between(&Vec3::zeros(), &Vec3::new(1.0, 0.0, 0.0)).unwrap();
    cable.between_into(&a, &b, &mut shape).unwrap();
    assert_eq!(shape, cable.between(&a, &b).unwrap());
    let before = shape.clone();
    for (x, y) in [(a, a + Vec3::z()), (a, a + Vec3::x() * 3.0), (a, Vec3::new(f64::NAN, 0.0, 0.0))] {
        assert_eq!(cable.between_into(&x, &y, &mut shape), cable.between(&x, &y).map(|_| ()));
        assert_eq!(shape, before, "an error writes nothing");
    }
}

#[test]
fn vertical_cable_is_a_typed_error() {
    let cable = Catenary { length: 2.0, mass: 0.1 };
    let a = Vec3::new(1.0, 2.0, 0.0);
    assert_eq!(cable.between(&a, &Vec3::new(1.0, 2.0, 1.0)), Err(CatenaryError::VerticalEnds));
    assert_eq!(cable.between(&a, &a), Err(CatenaryError::VerticalEnds));
    assert_eq!(estimate(EstimatorKind::Paper, &cable, &a, &Vec3::new(1.0, 2.0, 1.0)).unwrap_err(), CatenaryError::VerticalEnds);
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

/// Steep cables: B within 0.05–1 m of A horizontally and 0.5–5 times that
/// above or below it, slack 1.0001–1.5.
fn steep() -> impl Strategy<Value = (Vec3, Vec3, Catenary)> {
    (point(), 0.05..1.0f64, -std::f64::consts::PI..std::f64::consts::PI, 0.5..5.0f64, any::<bool>(), 1.0001..1.5f64).prop_map(
        |(a, d, angle, steepness, up, slack)| {
            let h = if up { steepness * d } else { -steepness * d };
            let b = a + Vec3::new(d * angle.cos(), d * angle.sin(), h);
            (a, b, Catenary { length: (b - a).norm() * slack, mass: 0.1 })
        },
    )
}

/// The lowest point for inputs (A, B, ℓ) as one array, and whether it is the vertex.
pub(crate) fn lowest_of(x: &[f64; 7]) -> Option<(Vec3, bool)> {
    let (a, b) = (Vec3::new(x[0], x[1], x[2]), Vec3::new(x[3], x[4], x[5]));
    let shape = Catenary { length: x[6], mass: 0.1 }.between(&a, &b).ok()?;
    Some((shape.lowest_point, shape.vertex_inside))
}

/// Column k of the Jacobian: A's axis k for k < 3, B's axis k − 3 for k < 6, the length for 6.
fn column(j: &LowestPointJacobian, k: usize) -> Vec3 {
    match k {
        0..=2 => j.d_a.column(k).into_owned(),
        3..=5 => j.d_b.column(k - 3).into_owned(),
        _ => j.d_length,
    }
}

/// 5-point central difference of `Catenary::between`'s lowest point in input
/// k, step h; `None` where the stencil crosses the kink at an end of the
/// span (where `vertex_inside` changes and the lowest point has no derivative).
fn central_difference(x: &[f64; 7], k: usize, h: f64, inside: bool) -> Option<Vec3> {
    let at = |j: f64| {
        let mut y = *x;
        y[k] += j * h;
        lowest_of(&y).filter(|p| p.1 == inside).map(|p| p.0)
    };
    let (m2, m1, p1, p2) = (at(-2.0)?, at(-1.0)?, at(1.0)?, at(2.0)?);
    Some((m2 - 8.0 * m1 + 8.0 * p1 - p2) / (12.0 * h))
}

/// The Jacobian against 5-point central differences of `between`: the worst
/// over the 7 columns of the difference divided by its tolerance (≤ 1
/// passes), `None` if a stencil crosses the kink.
///
/// The step h is 1e-3 of the cable's smallest length scale, as a power of
/// two: a, the span, the slack ℓ − chord, and the input change that would
/// carry the vertex to an end of the span (min(u0, d − u0) / |J|, |J| =
/// 1 + the largest entry). The stencil's truncation error is then ~1e-12 of
/// the column: the tolerance allows 1e-7 (1 + the column's largest entry).
/// Its rounding error is that of `between`'s lowest point, ≲ 16 ε |x| |J| with
/// |x| the largest input (the rounding of the inputs' differences, amplified
/// by the Jacobian), times Σ|weights|/(12 h) = 1.5/h: the tolerance adds
/// 24 ε |x| |J| / h. Near taut, with the vertex swinging fast, that term
/// dominates; elsewhere the first does.
fn fd_mismatch(cable: &Catenary, a: &Vec3, b: &Vec3) -> Option<f64> {
    let (shape, j) = cable.lowest_point_jacobian(a, b).unwrap();
    let size = 1.0 + j.d_a.amax().max(j.d_b.amax()).max(j.d_length.amax());
    let kink = if shape.vertex_inside { shape.vertex_offset.min(shape.span - shape.vertex_offset) / size } else { f64::INFINITY };
    let scale = shape.a.min(shape.span).min(cable.length - (b - a).norm()).min(kink);
    let h = 2f64.powi((1e-3 * scale).log2().floor() as i32);
    let x = [a.x, a.y, a.z, b.x, b.y, b.z, cable.length];
    let noise = 24.0 * f64::EPSILON * x.iter().fold(0.0f64, |m, v| m.max(v.abs())) * size / h;
    let mut worst = 0.0f64;
    for k in 0..7 {
        let fd = central_difference(&x, k, h, shape.vertex_inside)?;
        let exact = column(&j, k);
        worst = worst.max((exact - fd).amax() / (1e-7 * (1.0 + exact.amax()) + noise));
    }
    Some(worst)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The closed-form Jacobian against central differences of `between`,
    /// over slack 1.001 … 10 (the vertex is almost always inside the span).
    /// Over 5000 cases of each of these three tests the worst difference was
    /// 2.4e-2 of its tolerance.
    #[test]
    fn jacobian_matches_finite_differences((a, b, cable) in hanging(1.001..10.0)) {
        let worst = fd_mismatch(&cable, &a, &b);
        prop_assume!(worst.is_some(), "stencil across the kink");
        let worst = worst.unwrap();
        prop_assert!(worst <= 1.0, "Jacobian vs finite differences: {worst:e} of the tolerance");
    }

    /// Nearly taut, slack 1 + 10⁻⁶ … 1 + 10⁻²: entries grow like 1/sqrt(slack)
    /// and more (the vertex swings along the span as an end rises), and the
    /// closed form still follows `between`. Most of these cables are tilted
    /// enough for the vertex to fall outside the span.
    #[test]
    fn jacobian_of_nearly_taut_cables((a, b, _) in hanging(1.0..1.1), exponent in -6.0..-2.0f64) {
        let cable = Catenary { length: (b - a).norm() * (1.0 + 10f64.powf(exponent)), mass: 0.05 };
        let worst = fd_mismatch(&cable, &a, &b);
        prop_assume!(worst.is_some(), "stencil across the kink");
        let worst = worst.unwrap();
        prop_assert!(worst <= 1.0, "Jacobian vs finite differences at slack 1 + 1e{exponent:.1}: {worst:e} of the tolerance");
    }

    /// Steep cables (|h| up to 5 d) and little slack: the vertex falls
    /// outside the span in many of them, and the columns are then identity
    /// and zero; near the kink the stencil is skipped.
    #[test]
    fn jacobian_of_steep_cables((a, b, cable) in steep()) {
        let worst = fd_mismatch(&cable, &a, &b);
        prop_assume!(worst.is_some(), "stencil across the kink");
        let worst = worst.unwrap();
        prop_assert!(worst <= 1.0, "Jacobian vs finite differences: {worst:e} of the tolerance");
    }

    /// Moving both ends together moves the lowest point with them: J_A + J_B = I.
    #[test]
    fn ends_moved_together_move_the_lowest_point_with_them((a, b, cable) in hanging(1.000001..30.0)) {
        let (_, j) = cable.lowest_point_jacobian(&a, &b).unwrap();
        let size = 1.0 + j.d_a.amax().max(j.d_b.amax());
        let off = (j.d_a + j.d_b - Matrix3::identity()).amax();
        prop_assert!(off <= 1e-12 * size, "J_A + J_B − I = {off:e} (entries up to {size:e})");
    }
}

proptest! {
    /// The paper's estimator levels the ends at their mean height: its
    /// Jacobian (`Estimate::lowest_point_jacobian` with `Paper`) against
    /// central differences of `estimate(Paper, …)`'s lowest point; the z
    /// columns are e_z/2 (the levelled cable rises with the mean height).
    #[test]
    fn paper_estimator_jacobian_matches_finite_differences((a, b, cable) in hanging(1.05..5.0)) {
        let level = |a: &Vec3, b: &Vec3, l: f64| estimate(EstimatorKind::Paper, &Catenary { length: l, ..cable }, a, b).ok().map(|e| e.lowest_point);
        prop_assume!(level(&a, &b, cable.length).is_some(), "levelled ends a cable length apart");
        let e = estimate(EstimatorKind::Paper, &cable, &a, &b).unwrap();
        let j = e.lowest_point_jacobian(EstimatorKind::Paper, cable.length).unwrap();
        prop_assert!((j.d_a.column(2) - Vec3::new(0.0, 0.0, 0.5)).amax() < 1e-12);
        prop_assert!((j.d_b.column(2) - Vec3::new(0.0, 0.0, 0.5)).amax() < 1e-12);
        let x = [a.x, a.y, a.z, b.x, b.y, b.z, cable.length];
        let h = 1e-5 * e.a.min(e.shape.span).min(1.0);
        for k in 0..7 {
            let at = |s: f64| {
                let mut y = x;
                y[k] += s * h;
                level(&Vec3::new(y[0], y[1], y[2]), &Vec3::new(y[3], y[4], y[5]), y[6])
            };
            let (Some(m2), Some(m1), Some(p1), Some(p2)) = (at(-2.0), at(-1.0), at(1.0), at(2.0)) else { continue };
            let fd = (m2 - 8.0 * m1 + 8.0 * p1 - p2) / (12.0 * h);
            let exact = column(&j, k);
            prop_assert!((exact - fd).amax() <= 1e-6 * (1.0 + exact.amax()), "column {k}: {exact:?} vs {fd:?}");
        }
    }
}

/// Where the vertex falls outside the span the lowest point is the lower end:
/// it moves exactly with that end (identity columns) and not with the other
/// end or the length (zero columns), and finite differences agree.
#[test]
fn vertex_outside_the_span_follows_the_lower_end() {
    // Chord 1.70 m, 1.6 m of it vertical: β = atanh(h/ℓ) ≈ 1.55 > ξ = d/2a ≈ 1.1.
    let cable = Catenary { length: 1.75, mass: 0.1 };
    let low = Vec3::new(0.3, -0.2, 0.1);
    let high = low + Vec3::new(0.5, 0.3, 1.6);
    for (a, b, lower_is_a) in [(low, high, true), (high, low, false)] {
        let (shape, j) = cable.lowest_point_jacobian(&a, &b).unwrap();
        assert!(!shape.vertex_inside);
        assert_eq!(shape.lowest_point, if lower_is_a { a } else { b });
        let (id, zero) = (Matrix3::identity(), Matrix3::zeros());
        let (lower, upper) = if lower_is_a { (j.d_a, j.d_b) } else { (j.d_b, j.d_a) };
        assert_eq!((lower, upper, j.d_length), (id, zero, Vec3::zeros()));
        let worst = fd_mismatch(&cable, &a, &b).expect("far from the kink");
        assert!(worst <= 1.0, "finite differences: {worst:e} of the tolerance");
    }
}

/// Undefined where `between` is: vertical, taut, non-finite; and on a shape
/// that was not solved (`Shape::default()`) or with a bad length.
#[test]
fn jacobian_errors_are_typed() {
    let cable = Catenary { length: 2.0, mass: 0.1 };
    let a = Vec3::new(1.0, 2.0, 0.0);
    let vertical = cable.lowest_point_jacobian(&a, &Vec3::new(1.0, 2.0, 1.0));
    assert_eq!(vertical, Err(CatenaryError::VerticalEnds));
    let taut = cable.lowest_point_jacobian(&a, &(a + Vec3::new(2.0, 0.0, 0.0)));
    assert!(matches!(taut, Err(CatenaryError::Taut { .. })), "{taut:?}");
    let nan = cable.lowest_point_jacobian(&a, &Vec3::new(f64::NAN, 0.0, 0.0));
    assert_eq!(nan, Err(CatenaryError::NonFinite { field: "end B" }));
    assert_eq!(catenary::Shape::default().lowest_point_jacobian(1.0), Err(CatenaryError::VerticalEnds));
    let shape = cable.between(&a, &Vec3::new(2.0, 2.5, 0.3)).unwrap();
    assert!(shape.lowest_point_jacobian(2.0).is_ok());
    assert_eq!(shape.lowest_point_jacobian(f64::INFINITY), Err(CatenaryError::NonFinite { field: "cable length" }));
    assert_eq!(shape.lowest_point_jacobian(-1.0), Err(CatenaryError::NonPositiveLength { length: -1.0 }));
    assert!(matches!(shape.lowest_point_jacobian(1.0), Err(CatenaryError::Taut { .. })));
}
