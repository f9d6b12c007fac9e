//! The drawn curve (`Shape::sample`, `LoadedShape::sample`: what the
//! `/catenary/state` curve, the `/catenary/marker` line strip and the Rerun
//! strip are made of) against the 40-digit tables: the ends and the vertex
//! (or the lowest end) are among its points bit for bit, and every point lies
//! on the table's catenary, `z(u) = z_A + a (cosh((u − u0)/a) − cosh(u0/a))`
//! with `u0 = d/2 − a atanh(h/ℓ)` (tests/data/README.md), in order from A to B,
//! equally spaced in arc length on each side of the vertex.

use catenary::{Catenary, G, Hook, Load, Shape, Vec3};

use crate::reference::{GENERAL, LOADED, SYMMETRIC, raw_table, table};

/// Point counts: the fewest, odd and even (the vertex of a symmetric cable
/// falls between the samples of an even count equally spaced from A to B).
const COUNTS: [usize; 8] = [0, 2, 3, 4, 5, 16, 32, 64];

/// The table's cable between `a` and `b`: (horizontal unit vector, span d,
/// vertex offset u0), for the curve equation.
fn plane(a: &Vec3, b: &Vec3, length: f64, ca: f64) -> (Vec3, f64, f64) {
    let d = (b - a).xy().norm();
    let dir = Vec3::new((b.x - a.x) / d, (b.y - a.y) / d, 0.0);
    (dir, d, 0.5 * d - ca * ((b.z - a.z) / length).atanh())
}

/// Every point of `pts` on the catenary of parameter `ca` (the table's)
/// through `a` and `b`, in order of u from 0 to d. The bound on z grows with
/// the slope (a point's z error is its u error times the slope).
fn on_the_table_curve(pts: &[Vec3], a: &Vec3, b: &Vec3, length: f64, ca: f64, what: &str) {
    let (dir, d, u0) = plane(a, b, length, ca);
    let tol = 1e-11 * (1.0 + length + a.amax().max(b.amax()));
    let mut last_u = f64::NEG_INFINITY;
    for p in pts {
        let rel = p - a;
        let u = rel.dot(&dir);
        let lateral = (rel.xy() - u * dir.xy()).norm();
        assert!(lateral <= tol, "{what}: {p:?} is {lateral:e} m off the vertical plane through A and B");
        assert!((-tol..=d + tol).contains(&u) && u >= last_u - tol, "{what}: u = {u} out of order or outside [0, {d}]");
        last_u = u;
        let z = a.z + ca * (((u - u0) / ca).cosh() - (u0 / ca).cosh());
        let slope = ((u - u0) / ca).sinh().abs();
        assert!((p.z - z).abs() <= tol * (1.0 + slope), "{what}: z {} vs the curve's {z} at u = {u}", p.z);
    }
}

/// The steps between consecutive points, in arc length from the vertex
/// (σ = a sinh((u − u0)/a)), equal on each side of the point at `split`
/// (the vertex, when inside).
fn equal_steps_each_side(pts: &[Vec3], split: Option<usize>, a: &Vec3, b: &Vec3, length: f64, ca: f64, what: &str) {
    let (dir, _, u0) = plane(a, b, length, ca);
    let sigma: Vec<f64> = pts.iter().map(|p| ca * (((p - a).dot(&dir) - u0) / ca).sinh()).collect();
    let sides = match split {
        Some(k) => vec![&sigma[..=k], &sigma[k..]],
        None => vec![&sigma[..]],
    };
    for side in sides {
        let steps: Vec<f64> = side.windows(2).map(|w| w[1] - w[0]).collect();
        for s in &steps {
            assert!((s - steps[0]).abs() <= 1e-9 * length, "{what}: steps {steps:?}");
        }
    }
}

/// The checks every sampled unloaded cable passes, with the table's answers.
fn check_sample(shape: &Shape, n: usize, length: f64, ca: f64, low: &Vec3, what: &str) {
    let pts = shape.sample(n);
    let want = if shape.vertex_inside { n.max(3) } else { n.max(2) };
    assert_eq!(pts.len(), want, "{what}: {n} points asked");
    assert_eq!((pts[0], pts[pts.len() - 1]), (shape.end_a, shape.end_b), "{what}: the ends, exactly");
    assert!(pts.contains(&shape.lowest_point), "{what}: the lowest point {:?} is a point of {pts:?}", shape.lowest_point);
    assert_eq!(shape.vertex_inside, pts.contains(&shape.vertex), "{what}: the vertex is drawn when inside");
    assert!((shape.lowest_point - low).amax() <= 1e-11, "{what}: lowest point {:?} vs the table's {low:?}", shape.lowest_point);
    let zmin = pts.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    assert_eq!(zmin, shape.lowest_point.z, "{what}: no point below the lowest point");
    on_the_table_curve(&pts, &shape.end_a, &shape.end_b, length, ca, what);
    let split = shape.vertex_inside.then(|| pts.iter().position(|p| *p == shape.vertex).unwrap());
    equal_steps_each_side(&pts, split, &shape.end_a, &shape.end_b, length, ca, what);
}

/// Asymmetric cables, the vertex inside or outside the span (general.csv).
#[test]
fn general_samples_hold_the_ends_and_the_lowest_point_on_the_table_curve() {
    let (mut inside, mut outside) = (0, 0);
    for (i, r) in table(GENERAL).iter().enumerate() {
        let (a, b) = (Vec3::new(r["ax"], r["ay"], r["az"]), Vec3::new(r["bx"], r["by"], r["bz"]));
        let shape = Catenary { length: r["length"], mass: 0.05 }.between(&a, &b).unwrap();
        assert_eq!(shape.vertex_inside, r["vertex_inside"] == 1.0, "row {i}");
        if !shape.vertex_inside {
            assert_eq!(shape.lowest_point, if a.z < b.z { a } else { b }, "row {i}: the lower end");
        }
        (inside, outside) = (inside + usize::from(shape.vertex_inside), outside + usize::from(!shape.vertex_inside));
        let low = Vec3::new(r["low_x"], r["low_y"], r["low_z"]);
        for n in COUNTS {
            check_sample(&shape, n, r["length"], r["a"], &low, &format!("general row {i}, n = {n}"));
        }
    }
    assert!(inside > 0 && outside > 0, "{inside} rows with the vertex inside, {outside} outside");
}

/// Level ends (symmetric.csv): the vertex is the midpoint, `sag` below the
/// ends, and it is drawn whatever the count, odd or even.
#[test]
fn symmetric_samples_hold_the_midpoint_vertex() {
    for (i, r) in table(SYMMETRIC).iter().enumerate() {
        if r["length"] == 3.7 {
            continue; // not a double: the table's a is not that of our length (reference::a_for_double_length)
        }
        let (s, z) = (r["s"], 1.5);
        let (a, b) = (Vec3::new(-s, 0.0, z), Vec3::new(s, 0.0, z));
        let shape = Catenary { length: r["length"], mass: 0.05 }.between(&a, &b).unwrap();
        let low = Vec3::new(0.0, 0.0, z - r["sag"]);
        for n in COUNTS {
            let what = format!("symmetric row {i}, n = {n}");
            check_sample(&shape, n, r["length"], r["a"], &low, &what);
            // Level ends: as many steps on each side (an odd count), or one more on one side.
            let pts = shape.sample(n);
            let k_a = pts.iter().position(|p| *p == shape.vertex).unwrap();
            assert!((2 * k_a).abs_diff(pts.len() - 1) <= 1, "{what}: vertex at index {k_a} of {}", pts.len());
        }
    }
}

/// The loaded cable (loaded.csv): the ends, the hook and the lowest point
/// (the hook, or an arc's vertex when a fixed hook sits above it) are
/// points of the curve, bit for bit, and each arc's points lie on that arc.
#[test]
fn loaded_samples_hold_the_ends_the_hook_and_the_lowest_point() {
    for (i, t) in raw_table(LOADED).iter().enumerate() {
        let r = |k: &str| -> f64 { t[k].parse().expect("number") };
        let v = |p: &str| Vec3::new(r(&format!("{p}_x")), r(&format!("{p}_y")), r(&format!("{p}_z")));
        let (l, a, b) = (r("length"), Vec3::new(r("ax"), r("ay"), r("az")), Vec3::new(r("bx"), r("by"), r("bz")));
        let hook = if t["mode"] == "sliding" { Hook::Sliding } else { Hook::Fixed { arc_length: r("l1") } };
        let shape = Catenary { length: l, mass: l / G }.between_loaded(&a, &b, &Load { mass: r("load") / G, hook }).unwrap();
        for n in COUNTS.into_iter().filter(|n| *n >= 2) {
            let what = format!("loaded row {i}, n = {n}");
            let pts = shape.sample(n);
            assert_eq!((pts[0], pts[pts.len() - 1]), (a, b), "{what}: the ends");
            assert_eq!(pts.iter().filter(|p| **p == shape.hook).count(), 1, "{what}: the hook once");
            assert!(pts.contains(&shape.lowest_point), "{what}: the lowest point");
            assert!((shape.lowest_point - v("low")).amax() <= 1e-11, "{what}: lowest point vs the table's");
            let at = pts.iter().position(|p| *p == shape.hook).unwrap();
            // Each arc on the table's curve of its own length (l1 and ℓ − l1) between its ends.
            let lengths = [r("l1"), l - r("l1")];
            for ((arc, part), length) in shape.arcs.iter().zip([&pts[..=at], &pts[at..]]).zip(lengths) {
                if arc.arc_length > 0.0 {
                    on_the_table_curve(part, &arc.end_a, &arc.end_b, length, r("a"), &what);
                }
            }
        }
    }
}
