//! Property tests (proptest) of the loaded cable (`Catenary::between_loaded`):
//! the force balance at the ends and at the hook, the curve through the ends
//! and the hook, the sliding hook at the lowest point and at the energy's
//! minimum, the unloaded limit, typed errors for bad input, and convergence
//! within the bound.

use catenary::loaded::MAX_ITERATIONS;
use catenary::{Catenary, CatenaryError, G, Hook, Load, LoadedShape, Vec3};
use proptest::prelude::*;

use crate::properties::{explicit_curve_length, explicit_curve_misses, point};

/// A loaded cable: ends from `point()` at least 1 cm apart horizontally, slack
/// ℓ/|AB| log-uniform over 1.001 … 30, a load of 0.01 … 50 cable weights
/// (log-uniform), and a hook position as a fraction of ℓ: uniform, or within
/// 1e-9 … 0.1 of either end.
fn loaded_case() -> impl Strategy<Value = (Vec3, Vec3, Catenary, f64, f64)> {
    let frac = prop_oneof![0.0..1.0f64, (-9.0..-1.0f64).prop_map(|e| 10f64.powf(e)), (-9.0..-1.0f64).prop_map(|e| 1.0 - 10f64.powf(e))];
    (point(), point(), 1.001f64.ln()..30f64.ln(), 0.001..1.0f64, -2.0..50f64.log10(), frac)
        .prop_filter("ends apart horizontally", |(a, b, ..)| (b - a).xy().norm() > 0.01)
        .prop_map(|(a, b, k, mass, e, frac)| (a, b, Catenary { length: (b - a).norm() * k.exp(), mass }, 10f64.powf(e), frac.clamp(1e-12, 1.0 - 1e-12)))
}

/// A load of `ratio` cable weights.
fn load(cable: &Catenary, ratio: f64, hook: Hook) -> Load {
    Load { mass: ratio * cable.mass, hook }
}

/// The cable's lengths and coordinates set the scale of rounding in positions.
fn position_tol(a: &Vec3, b: &Vec3, cable: &Catenary) -> f64 {
    1e-12 * (1.0 + a.amax().max(b.amax()) + cable.length)
}

/// Potential energy over w (metres²): ∫ z ds over both arcs plus λ z_hook.
/// On an arc z(σ) = z_vertex + sqrt(a² + σ²) − a, and ∫ sqrt(a² + σ²) dσ =
/// (σ sqrt(a² + σ²) + a² asinh(σ/a))/2.
fn energy(shape: &LoadedShape, lambda: f64) -> f64 {
    let prim = |a: f64, s: f64| 0.5 * (s * a.hypot(s) + a * a * (s / a).asinh());
    let arcs: f64 = shape.arcs.iter().map(|c| (c.vertex.z - c.a) * c.arc_length + prim(c.a, c.arc_b) - prim(c.a, c.arc_a)).sum();
    arcs + lambda * shape.hook.z
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// The ends carry the cable and the load, f_A + f_B = −(m + M) g e3, and
    /// the two arcs hold the load at the hook: arc 1's pull on the hook plus
    /// arc 2's equals W e3. Every answer comes within the iteration bound.
    #[test]
    fn loaded_force_balance((a, b, cable, ratio, frac) in loaded_case(), sliding in any::<bool>()) {
        let hook = if sliding { Hook::Sliding } else { Hook::Fixed { arc_length: frac * cable.length } };
        let ld = load(&cable, ratio, hook);
        let shape = cable.between_loaded(&a, &b, &ld).unwrap();
        prop_assert!(shape.iterations <= MAX_ITERATIONS);
        let weight = (cable.mass + ld.mass) * G;
        let scale = weight + shape.force_a.norm() + shape.force_b.norm();
        let net = shape.force_a + shape.force_b + weight * Vec3::z();
        prop_assert!(net.norm() <= 1e-13 * scale, "net {net:?} scale {scale}");
        let held = shape.arcs[0].force_b + shape.arcs[1].force_a - ld.weight() * Vec3::z();
        prop_assert!(held.norm() <= 1e-13 * scale, "hook {held:?} scale {scale}");
        prop_assert!(shape.force_a.xy().dot(&(b - a).xy()) > 0.0 && shape.force_b.xy().dot(&(a - b).xy()) > 0.0);
        prop_assert!(shape.a.is_finite() && shape.a > 0.0);
    }

    /// The curve runs from A through the hook to B (the solver's residual),
    /// its arcs are l₁ and ℓ − l₁ long, and its lowest point is on it and
    /// below every sample.
    #[test]
    fn loaded_curve_through_ends_and_hook((a, b, cable, ratio, frac) in loaded_case(), sliding in any::<bool>()) {
        let hook = if sliding { Hook::Sliding } else { Hook::Fixed { arc_length: frac * cable.length } };
        let shape = cable.between_loaded(&a, &b, &load(&cable, ratio, hook)).unwrap();
        let tol = position_tol(&a, &b, &cable);
        let pts = shape.sample(200);
        prop_assert!((pts[0] - a).amax() <= tol, "start {:?} vs A {a:?}", pts[0]);
        prop_assert!((pts[pts.len() - 1] - b).amax() <= tol, "end {:?} vs B {b:?}", pts[pts.len() - 1]);
        prop_assert!(pts.contains(&shape.hook));
        prop_assert!((pts.len() as i64 - 200).abs() <= 2, "{} points", pts.len());
        // Each arc as the explicit curve of its own a, u0 and vertex runs
        // from its start to its end (A → hook → B), and its length,
        // integrated, is the hook's arc length (the one given, for a fixed
        // hook) and the rest of ℓ.
        let [arc1, arc2] = &shape.arcs;
        let l1 = if let Hook::Fixed { arc_length } = hook { arc_length } else { shape.hook_arc_length };
        for (arc, from, to, want) in [(arc1, a, shape.hook, l1), (arc2, shape.hook, b, cable.length - l1)] {
            let miss = explicit_curve_misses(arc, &from, &to);
            prop_assert!(miss <= tol, "explicit arc off its ends by {miss:e}: {arc:?}");
            let integral = explicit_curve_length(arc);
            prop_assert!((integral - want).abs() <= 1e-11 * cable.length, "∫ sqrt(1 + z′²) du = {integral} vs {want}: {arc:?}");
        }
        let zmin = pts.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
        prop_assert!(shape.lowest_point.z <= zmin + tol, "lowest {:?} above a sample at {zmin}", shape.lowest_point);
        let on_curve = [shape.hook, a, b, arc1.vertex, arc2.vertex].iter().any(|p| (p - shape.lowest_point).amax() <= tol);
        prop_assert!(on_curve, "lowest point {:?} is none of the candidates", shape.lowest_point);
    }

    /// A sliding hook: it is the lowest point, and inside the cable both arcs
    /// meet it at the same angle, their pulls holding the load; at an end,
    /// the whole cable rises from that end. Its arc length minimises the
    /// potential energy among fixed hooks (the frictionless equilibrium),
    /// at an end as inside, and a fixed hook there is the same cable.
    #[test]
    fn sliding_hook_at_the_lowest_point((a, b, cable, ratio, _) in loaded_case(), shift in 0.005..0.05f64) {
        let shape = cable.between_loaded(&a, &b, &load(&cable, ratio, Hook::Sliding)).unwrap();
        let tol = position_tol(&a, &b, &cable);
        let l1 = shape.hook_arc_length;
        prop_assert!((0.0..=cable.length).contains(&l1));
        prop_assert_eq!(shape.lowest_point, shape.hook);
        let lambda = ratio * cable.length;
        let e0 = energy(&shape, lambda);
        let zmin = shape.sample(4000).iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
        if l1 == 0.0 || l1 == cable.length {
            // Slid to an end: that end is below the whole cable, and a hook
            // fixed a little inwards from it (1e-6 and 1e-4 of ℓ, and `shift`)
            // holds more energy.
            let end = if l1 == 0.0 { a } else { b };
            prop_assert!(end.z <= zmin + tol, "slid to {end:?}, but the cable dips to {zmin}");
            for step in [1e-6, 1e-4, shift] {
                let inside = if l1 == 0.0 { step * cable.length } else { (1.0 - step) * cable.length };
                let moved = cable.between_loaded(&a, &b, &load(&cable, ratio, Hook::Fixed { arc_length: inside })).unwrap();
                let e = energy(&moved, lambda);
                prop_assert!(e > e0 - 1e-12 * (1.0 + e0.abs()), "l₁ {inside} (slid to l₁ = {l1}): energy {e} below {e0}");
            }
            return Ok(());
        }
        prop_assert!(shape.hook.z <= zmin + tol);
        // The explicit curves' slopes z′ at the hook: the two arcs meet it at
        // the same angle, and their pulls there, w a (−e_u − z′₁ e3) back
        // along arc 1 and w a (e_u + z′₂ e3) on along arc 2, hold the load's
        // weight w λ: a (z′₂ − z′₁) = λ.
        let slope = |arc: &catenary::Shape, u: f64| ((u - arc.vertex_offset) / arc.a).sinh();
        let (z1, z2) = (slope(&shape.arcs[0], shape.arcs[0].span), slope(&shape.arcs[1], 0.0));
        prop_assert!((z1 + z2).abs() <= 1e-12 * (z1.abs() + z2.abs()), "slopes {z1} and {z2} at the hook");
        prop_assert!((shape.a * (z2 - z1) - lambda).abs() <= 1e-12 * lambda, "the arcs hold {} of the load's {lambda} m of cable", shape.a * (z2 - z1));
        // Fixed at the sliding arc length: the same answer. At the bottom of a
        // deep V (steep ends, heavy load) a fixed hook is ill-conditioned in
        // l₁: one ulp of l₁ moves the split of the load between the strands
        // by up to ~1e-10 of the weight (checked at 50 digits), so the bounds
        // leave room for that; the measured worst over 300,000 cables is
        // 5e-11 in a and 6e-10 of the weight in the forces.
        let fixed = cable.between_loaded(&a, &b, &load(&cable, ratio, Hook::Fixed { arc_length: l1 })).unwrap();
        prop_assert!(((fixed.a - shape.a) / shape.a).abs() <= 1e-9, "a {} vs {}", fixed.a, shape.a);
        prop_assert!((fixed.hook - shape.hook).amax() <= 1e2 * tol, "hook {:?} vs {:?}", fixed.hook, shape.hook);
        let weight = (1.0 + ratio) * cable.mass * G;
        let ef = (fixed.force_a - shape.force_a).amax().max((fixed.force_b - shape.force_b).amax()) / weight;
        prop_assert!(ef <= 1e-8, "forces differ by {ef:e} of the weight");
        // Moving the hook either way raises the energy.
        for l in [l1 - shift * l1, l1 + shift * (cable.length - l1)] {
            let moved = cable.between_loaded(&a, &b, &load(&cable, ratio, Hook::Fixed { arc_length: l })).unwrap();
            let e = energy(&moved, lambda);
            prop_assert!(e > e0 - 1e-12 * (1.0 + e0.abs()), "l₁ {l} (sliding {l1}): energy {e} below {e0}");
        }
    }

    /// No load, or a vanishing one: the unloaded cable of `Catenary::between`,
    /// with a fixed hook on it at l₁ and a sliding one at its lowest point.
    #[test]
    fn light_load_is_the_unloaded_cable((a, b, cable, _, frac) in loaded_case(), tiny in prop_oneof![Just(0.0), Just(1e-12), Just(1e-9)]) {
        let unloaded = cable.between(&a, &b).unwrap();
        let tol = position_tol(&a, &b, &cable);
        // A load of `tiny` cable weights moves things by about that much of the cable's scale.
        let slack = tol + tiny * 1e3 * (1.0 + cable.length);
        // It kinks the cable at the hook by W/H = tiny ℓ/a radians (W = tiny wℓ, H = wa):
        // at the bottom of a very slack cable (ℓ/a in the tens of thousands) that
        // moves a by more than `tiny` of itself (1.5e-9 for tiny = 1e-12, ℓ/a = 26,600).
        let a_tol = 1e-13 + tiny * 1e3 * (1.0 + cable.length / unloaded.a);
        let ftol = 1e-13 * (unloaded.force_a.norm() + unloaded.force_b.norm()) + tiny * 1e3 * cable.weight();
        for hook in [Hook::Sliding, Hook::Fixed { arc_length: frac * cable.length }] {
            let shape = cable.between_loaded(&a, &b, &load(&cable, tiny, hook)).unwrap();
            prop_assert!(((shape.a - unloaded.a) / unloaded.a).abs() <= a_tol, "{hook:?}: a {} vs {}", shape.a, unloaded.a);
            prop_assert!((shape.force_a - unloaded.force_a).amax() <= ftol && (shape.force_b - unloaded.force_b).amax() <= ftol, "{hook:?}");
            prop_assert!((shape.lowest_point - unloaded.lowest_point).amax() <= slack, "{hook:?}: {:?} vs {:?}", shape.lowest_point, unloaded.lowest_point);
            let on = unloaded.point_at_arc(unloaded.arc_a + shape.hook_arc_length);
            prop_assert!((shape.hook - on).amax() <= slack, "{hook:?}: hook {:?} off the unloaded cable {on:?}", shape.hook);
        }
    }

    /// Bad input: a typed error, never a panic or a NaN.
    #[test]
    fn loaded_rejects_bad_input(
        a in point(), b in point(), which in 0usize..9, bad in prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
        shrink in 0.0..1.0f64, sliding in any::<bool>(),
    ) {
        let chord = (b - a).norm();
        let mut cable = Catenary { length: chord + 1.0, mass: 0.05 };
        let mut ld = Load { mass: 0.2, hook: Hook::Sliding };
        let (mut a2, mut b2) = (a, b);
        match which {
            0 => ld.mass = bad,
            1 => ld.mass = -0.1 - shrink,
            2 => ld.hook = Hook::Fixed { arc_length: bad },
            3 => ld.hook = Hook::Fixed { arc_length: -shrink },
            4 => ld.hook = Hook::Fixed { arc_length: cable.length * (1.0 + shrink) },
            5 => cable.length = chord * shrink,
            6 => b2 = Vec3::new(a.x, a.y, b.z),
            7 => cable.mass = 0.0,
            _ => a2[2] = bad,
        }
        if !(2..=4).contains(&which) && !sliding {
            ld.hook = Hook::Fixed { arc_length: 0.5 * cable.length };
        }
        let result = cable.between_loaded(&a2, &b2, &ld);
        let ok = matches!(
            (&result, which),
            (Err(CatenaryError::NonFinite { .. }), 0 | 2 | 8)
                | (Err(CatenaryError::NegativeLoad { .. }), 1)
                | (Err(CatenaryError::HookOffCable { .. }), 3 | 4)
                | (Err(CatenaryError::Taut { .. } | CatenaryError::NonPositiveLength { .. }), 5)
                | (Err(CatenaryError::VerticalEnds | CatenaryError::Taut { .. }), 6)
                | (Err(CatenaryError::MasslessCable { .. }), 7)
        );
        prop_assert!(ok, "case {which}: {result:?}");
    }
}

/// A wide deterministic sweep (xorshift): 20,000 cables of each hook over the
/// tested range (slack 1.001 … 30, loads 0.01 … 50 cable weights, any
/// heights, l₁ down to 1e-9 ℓ from an end). Each converges within 64
/// evaluations, half of [`MAX_ITERATIONS`], and ends at B.
#[test]
fn loaded_converges_within_the_bound() {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut most, mut worst_end) = ([0u32; 2], 0.0f64);
    for i in 0..40_000 {
        let mut p = || Vec3::new(10.0 * next() - 5.0, 10.0 * next() - 5.0, 5.0 * next() - 2.0);
        let (a, b) = (p(), p());
        if (b - a).xy().norm() <= 0.01 {
            continue;
        }
        let cable = Catenary { length: (b - a).norm() * 30f64.powf(next()) * 1.001, mass: 0.001 + next() };
        let ratio = 10f64.powf(-2.0 + next() * (50f64.log10() + 2.0));
        let u = next();
        let frac = if u < 0.1 {
            10f64.powf(-9.0 + 8.0 * next())
        } else if u < 0.2 {
            1.0 - 10f64.powf(-9.0 + 8.0 * next())
        } else {
            next()
        };
        let hook = if i % 2 == 0 { Hook::Sliding } else { Hook::Fixed { arc_length: (frac * cable.length).max(1e-12) } };
        let shape = cable.between_loaded(&a, &b, &load(&cable, ratio, hook)).unwrap();
        most[i % 2] = most[i % 2].max(shape.iterations);
        let end = shape.arcs[1].point_at_arc(shape.arcs[1].arc_b);
        worst_end = worst_end.max((end - b).amax() / (1.0 + cable.length));
    }
    assert!(most[0] <= 64 && most[1] <= 64, "most evaluations: sliding {}, fixed {}", most[0], most[1]);
    assert!(worst_end <= 1e-12, "the curve misses B by {worst_end:e} (1 + ℓ)");
    println!("loaded sweep: at most {} evaluations sliding, {} fixed (bound {MAX_ITERATIONS}); end off B by ≤ {worst_end:.1e} (1 + ℓ)", most[0], most[1]);
}
