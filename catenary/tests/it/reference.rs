//! The catenary maths (and the lowest point's Jacobian) against the 40-digit reference tables (mpmath, printed
//! to 25 digits) in `tests/data/` — copies of `shared/reference/`, public
//! reference data, kept here so the tests do not depend on the checkout layout.
//!
//! The inputs in the tables (s, ℓ, coordinates) are exact doubles, so the
//! only error measured is that of our arithmetic.

use catenary::{Catenary, G, Hook, Load, Vec3, a_derivatives, solve_a, solve_a_bisection};

/// The rows of a reference table as maps from column name to value.
pub(crate) fn table(text: &str) -> Vec<std::collections::HashMap<String, f64>> {
    raw_table(text).into_iter().map(|r| r.into_iter().map(|(k, v)| (k, v.parse().expect("number"))).collect()).collect()
}

/// The rows as text, for columns whose decimal value matters exactly.
pub(crate) fn raw_table(text: &str) -> Vec<std::collections::HashMap<String, String>> {
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().expect("header").split(',').map(str::to_owned).collect();
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let row: Vec<String> = l.split(',').map(str::to_owned).collect();
            assert_eq!(row.len(), header.len(), "row {l}");
            header.iter().cloned().zip(row).collect()
        })
        .collect()
}

/// `decimal − f64(decimal)` for a short decimal such as "3.7", exactly enough:
/// with x = f64(N/10^k), `fma(x, 10^k, −N)` is x·10^k − N rounded once.
fn decimal_rounding(text: &str) -> f64 {
    let (int, frac) = text.split_once('.').unwrap_or((text, ""));
    let scale = 10f64.powi(frac.len() as i32);
    let n: f64 = format!("{int}{frac}").parse().unwrap();
    assert!(n < 2f64.powi(53) && scale < 2f64.powi(53), "short decimal expected: {text}");
    let x: f64 = text.parse().unwrap();
    -x.mul_add(scale, -n) / scale
}

pub(crate) const SYMMETRIC: &str = include_str!("../data/symmetric.csv");
pub(crate) const GENERAL: &str = include_str!("../data/general.csv");
const DERIVATIVES: &str = include_str!("../data/derivatives.csv");
const JACOBIAN: &str = include_str!("../data/jacobian.csv");
pub(crate) const LOADED: &str = include_str!("../data/loaded.csv");

fn rel(x: f64, truth: f64) -> f64 {
    ((x - truth) / truth).abs()
}

/// The table's `a` moved from the decimal length ℓ (e.g. 3.7) to the double
/// nearest it, which is what we are given: `a(ℓ_f64) ≈ a(ℓ) − ∂a/∂ℓ Δℓ`,
/// `∂a/∂ℓ = −1/(2 (ξ cosh ξ − sinh ξ))`, Δℓ = ℓ − ℓ_f64. Near taut ∂a/∂ℓ
/// grows like 1/ξ³, so the 1.8e-16 rounding of 3.7 moves `a` by up to 2e-10
/// relative — not an error of the solver. The second-order term is ~1e-20.
fn a_for_double_length(a_ref: f64, s: f64, length_text: &str) -> f64 {
    let xi = s / a_ref;
    let d = if xi < 1e-2 { xi.powi(3) / 3.0 * (1.0 + xi * xi / 10.0) } else { xi * xi.cosh() - xi.sinh() };
    a_ref + decimal_rounding(length_text) / (2.0 * d)
}

#[test]
fn decimal_rounding_is_exact_enough() {
    // f64(3.7) = 3.70000000000000017763568394002504646778106689453125.
    assert_eq!(decimal_rounding("3.7"), -(2f64.powi(-52) * 0.8));
    assert_eq!(decimal_rounding("2.0"), 0.0);
    assert_eq!(decimal_rounding("0.5"), 0.0);
}

#[test]
fn symmetric_a_to_1e_14_over_the_whole_range() {
    let rows = table(SYMMETRIC);
    let raw = raw_table(SYMMETRIC);
    assert_eq!(rows.len(), 200);
    let (mut worst, mut lo, mut hi) = (0.0f64, f64::INFINITY, 0.0f64);
    for (r, t) in rows.iter().zip(&raw) {
        let (l, s) = (r["length"], r["s"]);
        let ratio = s / (l / 2.0);
        lo = lo.min(ratio);
        hi = hi.max(ratio);
        let a = solve_a(s, l).unwrap();
        let truth = a_for_double_length(r["a"], s, &t["length"]);
        let e = rel(a, truth);
        assert!(e <= 1e-14, "ℓ={l} s={s} (s/(ℓ/2)={ratio:e}): a={a:e}, truth {truth:e}, rel err {e:e}");
        worst = worst.max(e);
    }
    // The table spans 1.9e-7 ..= 1 − 1.2e-7; `beyond_the_table` covers the rest
    // of the required range 1e-7 ..= 1 − 1e-9.
    assert!(lo <= 2e-7 && hi >= 1.0 - 2e-7, "table spans {lo:e}..{hi}");
    println!("symmetric: worst relative error of a over {} rows: {worst:.2e}", rows.len());
}

#[test]
fn symmetric_sag_and_tension() {
    for r in &table(SYMMETRIC) {
        let (l, s) = (r["length"], r["s"]);
        if l == 3.7 {
            continue; // not a double: ill-conditioned near taut, see a_for_double_length
        }
        // The general model with both ends at the same height is the symmetric one.
        let shape = Catenary { length: l, mass: l / catenary::G }.between(&Vec3::new(0.0, -s, 1.0), &Vec3::new(0.0, s, 1.0)).unwrap();
        // w = m g / ℓ = 1: forces are per unit weight.
        assert!(rel(shape.sag, r["sag"]) <= 1e-12, "sag {} vs {}", shape.sag, r["sag"]);
        assert!(rel(shape.force_a.y, r["h_per_w"]) <= 1e-12);
        assert!(rel(-shape.force_a.z, r["v_per_w"]) <= 1e-13);
        assert!(rel(shape.force_b.norm(), r["t_per_w"]) <= 1e-12);
    }
}

#[test]
fn bisection_agrees_to_its_tolerance() {
    for r in table(SYMMETRIC).iter().step_by(7) {
        let a = solve_a_bisection(r["s"], r["length"], 1e-12).unwrap();
        // Near taut, f(a) = a sinh(s/a) − ℓ/2 is evaluated with cancellation:
        // the bisection's own answer is only as good as ~1e-16/(1 − 2s/ℓ).
        let slack = 1e-16 / (1.0 - 2.0 * r["s"] / r["length"]);
        assert!(rel(a, r["a"]) <= 2e-12 + slack, "bisection a={a} truth {}", r["a"]);
    }
}

#[test]
fn derivatives_to_1e_9() {
    let rows = table(DERIVATIVES);
    assert_eq!(rows.len(), 40);
    let mut worst = 0.0f64;
    for r in &rows {
        let p = a_derivatives(r["s"], r["s_dot"], r["s_ddot"], r["length"]).unwrap();
        for (got, key) in [(p.a, "a"), (p.a_dot, "a_dot"), (p.a_ddot, "a_ddot")] {
            let e = rel(got, r[key]);
            assert!(e <= 1e-9, "{key}: {got:e} vs {:e} (rel {e:e}) at s={} ℓ={}", r[key], r["s"], r["length"]);
            worst = worst.max(e);
        }
    }
    println!("derivatives: worst relative error {worst:.2e}");
}

#[test]
fn general_points_and_forces() {
    let rows = table(GENERAL);
    assert_eq!(rows.len(), 200);
    let (mut worst_p, mut worst_f, mut outside) = (0.0f64, 0.0f64, 0);
    for r in &rows {
        let l = r["length"];
        let a = Vec3::new(r["ax"], r["ay"], r["az"]);
        let b = Vec3::new(r["bx"], r["by"], r["bz"]);
        // Mass such that w = 1: forces come out per unit weight, like the table.
        let shape = Catenary { length: l, mass: l / catenary::G }.between(&a, &b).unwrap();
        let weight = l; // the cable's weight in these units
        assert!(rel(shape.a, r["a"]) <= 1e-13, "a {} vs {}", shape.a, r["a"]);
        assert_eq!(shape.vertex_inside, r["vertex_inside"] == 1.0);
        outside += usize::from(!shape.vertex_inside);
        let low = Vec3::new(r["low_x"], r["low_y"], r["low_z"]);
        let fa = Vec3::new(r["fa_x"], r["fa_y"], r["fa_z"]);
        let fb = Vec3::new(r["fb_x"], r["fb_y"], r["fb_z"]);
        let ep = (shape.lowest_point - low).amax();
        // The table's cables are at least 0.8 % slack (chord ≤ 0.992 ℓ). There the
        // force's sensitivity to rounding of the inputs, ∂f/∂c · ε c ~ ε ℓ/(1 − c/ℓ)^{3/2},
        // stays below 2e-13 ℓ, so the flat bound 1e-11 of the weight holds. A
        // nearly taut cable (1 − c/ℓ → 0) would need a bound scaled by that
        // factor: its tension diverges and is ill-conditioned in the positions.
        let ef = (shape.force_a - fa).amax().max((shape.force_b - fb).amax()) / weight;
        assert!(ep <= 1e-11, "lowest point off by {ep:e} m in row {r:?}");
        assert!(ef <= 1e-11, "force off by {ef:e} of the weight in row {r:?}");
        worst_p = worst_p.max(ep);
        worst_f = worst_f.max(ef);
    }
    assert!(outside > 0, "the table covers vertices outside the span");
    println!("general: worst point error {worst_p:.2e} m, worst force error {worst_f:.2e} of the weight ({outside} rows with the vertex outside)");
}

/// The ends of the required range that the table does not reach, against
/// asymptotic truths computed independently of the Newton solver.
#[test]
fn beyond_the_table() {
    for l in [0.5f64, 1.0, 2.0, 4.0] {
        // Nearly taut: ξ² = 6λ + (6/5)λ² + (4/175)λ³ + O(λ⁴) inverts
        // ln(sinh ξ/ξ) = ξ²/6 − ξ⁴/180 + ξ⁶/2835 − …; at λ ≤ 2e-7 the omitted
        // term is below 1e-20 relative.
        for gap in [1e-9, 3e-9, 1e-8, 1e-7] {
            let s = 0.5 * l * (1.0 - gap);
            let lambda = -(-(l - 2.0 * s) / l).ln_1p();
            let xi2 = lambda * (6.0 + lambda * (1.2 + lambda * 4.0 / 175.0));
            let truth = s / xi2.sqrt();
            let a = solve_a(s, l).unwrap();
            assert!(rel(a, truth) <= 1e-14, "taut ℓ={l} gap={gap}: {a:e} vs {truth:e}");
        }
        // Nearly folded: ξ = λ + ln(2ξ) − ln(1 − e^{−2ξ}) (exact), solved by
        // fixed-point iteration, a contraction with factor ≈ 1/ξ.
        for ratio in [1e-7, 3e-7, 1e-6] {
            let s = 0.5 * l * ratio;
            let lambda = (l / (2.0 * s)).ln();
            let mut xi = lambda;
            for _ in 0..60 {
                xi = lambda + (2.0 * xi).ln() - (-(-2.0 * xi).exp()).ln_1p();
            }
            let truth = s / xi;
            let a = solve_a(s, l).unwrap();
            assert!(rel(a, truth) <= 1e-14, "folded ℓ={l} ratio={ratio}: {a:e} vs {truth:e}");
        }
    }
}

/// ȧ = ṡ da/ds and ä = s̈ da/ds + ṡ² d²a/ds² against 5-point finite
/// differences of `solve_a` in s, from nearly folded to nearly taut (beyond
/// the table's rows). The step is about 1e-3 of the distance to the nearer
/// end of the range, so the stencil stays inside it.
#[test]
fn derivatives_match_finite_differences_of_the_solver() {
    let l = 2.0;
    for k in 0..=40 {
        let t = k as f64 / 40.0;
        let ratio = 1e-6f64.powf(1.0 - t) * (1.0 - 1e-6f64).powf(t);
        let ratio = if k > 30 { 1.0 - 10f64.powf(-1.0 - (k - 30) as f64 * 0.5) } else { ratio };
        let s = 0.5 * l * ratio;
        // A power of two ≥ ulp(s): s + j h is then exact. (Rounded steps would
        // put relative errors of ~1e-16/(1 − 2s/ℓ) into a near taut.)
        let h = 2f64.powi((1e-3 * s.min(0.5 * l - s)).log2().floor() as i32);
        assert!(h >= f64::EPSILON * s);
        let f = |j: f64| solve_a(s + j * h, l).unwrap();
        let (fm2, fm1, f0, f1, f2) = (f(-2.0), f(-1.0), f(0.0), f(1.0), f(2.0));
        let d1 = (fm2 - 8.0 * fm1 + 8.0 * f1 - f2) / (12.0 * h);
        let d2 = (-fm2 + 16.0 * fm1 - 30.0 * f0 + 16.0 * f1 - f2) / (12.0 * h * h);
        let (sd, sdd) = (0.3, -0.7);
        let p = a_derivatives(s, sd, sdd, l).unwrap();
        assert!(rel(p.a_dot, sd * d1) < 1e-9, "s/(ℓ/2)={ratio}: ȧ {} vs FD {}", p.a_dot, sd * d1);
        assert!(rel(p.a_ddot, sdd * d1 + sd * sd * d2) < 1e-6, "s/(ℓ/2)={ratio}: ä {} vs FD {}", p.a_ddot, sdd * d1 + sd * sd * d2);
    }
}

/// The lowest point's Jacobian, every one of its 21 entries, against
/// jacobian.csv (40-digit central differences, good to ~20 digits).
///
/// Bound: `|got − truth| ≤ 1e-9 · max(|truth|, 1e-6)`, i.e. 1e-9 relative,
/// with an absolute floor of 1e-15 for entries below 1e-6 in magnitude (the
/// entries are dimensionless, m/m; the smallest in the table is 1.2e-5, so
/// the floor is there for future rows with an entry that vanishes, e.g. a
/// span along an axis, and does not loosen any current row).
#[test]
fn lowest_point_jacobian_to_1e_9() {
    let rows = table(JACOBIAN);
    assert_eq!(rows.len(), 60);
    let (rows_i, cols) = (["x", "y", "z"], ["ax", "ay", "az", "bx", "by", "bz", "length"]);
    let (mut worst, mut worst_at) = (0.0f64, String::new());
    for r in &rows {
        let a = Vec3::new(r["ax"], r["ay"], r["az"]);
        let b = Vec3::new(r["bx"], r["by"], r["bz"]);
        let (shape, j) = Catenary { length: r["length"], mass: 0.1 }.lowest_point_jacobian(&a, &b).unwrap();
        assert!(shape.vertex_inside);
        let low = Vec3::new(r["low_x"], r["low_y"], r["low_z"]);
        assert!((shape.lowest_point - low).amax() <= 1e-12, "lowest point {:?} vs {low:?}", shape.lowest_point);
        for (i, row) in rows_i.iter().enumerate() {
            for (k, col) in cols.iter().enumerate() {
                let got = match k {
                    0..=2 => j.d_a[(i, k)],
                    3..=5 => j.d_b[(i, k - 3)],
                    _ => j.d_length[i],
                };
                let key = format!("d{row}_d{col}");
                let truth = r[&key];
                let e = (got - truth).abs() / truth.abs().max(1e-6);
                assert!(e <= 1e-9, "{key}: {got:e} vs {truth:e} (rel {e:e}) in row {r:?}");
                if e > worst {
                    (worst, worst_at) = (e, key);
                }
            }
        }
    }
    println!("jacobian: worst relative error {worst:.2e} ({worst_at}) over {} rows × 21 entries", rows.len());
}

/// The loaded catenary (a point load on a sliding or a fixed hook) against
/// the 60 rows of `loaded.csv`: a to 1e-13 relative, the hook, the lowest
/// point and a sliding hook's arc length to 1e-11 m, the end forces to 1e-11
/// of the total weight (cable and load). Loads run from 0.01 to 50 cable
/// weights, the ends at any heights.
#[test]
fn loaded_hook_points_and_forces() {
    let rows = raw_table(LOADED);
    assert_eq!(rows.len(), 60);
    let (mut worst_a, mut worst_p, mut worst_f, mut most_steps) = (0.0f64, 0.0f64, 0.0f64, 0);
    let (mut sliding, mut fixed_below_hook, mut loads) = (0, 0, (f64::INFINITY, 0.0f64));
    for t in &rows {
        let r = |k: &str| -> f64 { t[k].parse().expect("number") };
        let v = |p: &str| Vec3::new(r(&format!("{p}_x")), r(&format!("{p}_y")), r(&format!("{p}_z")));
        let (l, load) = (r("length"), r("load"));
        let (a, b) = (Vec3::new(r("ax"), r("ay"), r("az")), Vec3::new(r("bx"), r("by"), r("bz")));
        let hook = match t["mode"].as_str() {
            "sliding" => Hook::Sliding,
            "fixed" => Hook::Fixed { arc_length: r("l1") },
            m => panic!("mode {m}"),
        };
        // w = 1 and a load of `load` metres of cable: forces per unit weight, like the table.
        let cable = Catenary { length: l, mass: l / G };
        let shape = cable.between_loaded(&a, &b, &Load { mass: load / G, hook }).unwrap();
        let ea = rel(shape.a, r("a"));
        let ep = [(shape.hook, v("hook")), (shape.lowest_point, v("low"))].iter().map(|(p, q)| (p - q).amax()).fold(0.0, f64::max);
        let ep = ep.max((shape.hook_arc_length - r("l1")).abs());
        let ef = (shape.force_a - v("fa")).amax().max((shape.force_b - v("fb")).amax()) / (l + load);
        assert!(ea <= 1e-13, "a {} vs {} (rel {ea:e}) in row {t:?}", shape.a, r("a"));
        assert!(ep <= 1e-11, "hook, lowest point or l1 off by {ep:e} m in row {t:?}: {shape:?}");
        assert!(ef <= 1e-11, "force off by {ef:e} of the weight in row {t:?}");
        (worst_a, worst_p, worst_f) = (worst_a.max(ea), worst_p.max(ep), worst_f.max(ef));
        most_steps = most_steps.max(shape.iterations);
        sliding += usize::from(hook == Hook::Sliding);
        fixed_below_hook += usize::from(hook != Hook::Sliding && shape.lowest_point.z < shape.hook.z - 1e-9);
        loads = (loads.0.min(load / l), loads.1.max(load / l));
    }
    // The table covers both hooks, fixed hooks above an arc's own lowest
    // point, and the whole range of loads.
    assert!(sliding > 0 && sliding < rows.len() && fixed_below_hook > 0, "{sliding} sliding, {fixed_below_hook} fixed above the lowest point");
    assert!(loads.0 <= 0.02 && loads.1 >= 30.0, "loads {loads:?} cable weights");
    println!(
        "loaded: worst relative error of a {worst_a:.2e}, point {worst_p:.2e} m, force {worst_f:.2e} of the weight; at most {most_steps} evaluations ({sliding} sliding, {fixed_below_hook} fixed with the lowest point below the hook)"
    );
}
