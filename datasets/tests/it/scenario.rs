//! The references: analytic derivatives against finite differences, the
//! minimum-snap solution against its defining constraints and optimality,
//! and the CSV reader against good and malformed files.

use catenary::{CatenarySetpoint, Vec3};
use datasets::{CableKind, CsvReference, MinSnap, Reference, Scenario, ScenarioError, Umbrella, builtin};
use nalgebra::{DMatrix, DVector};

/// Central differences of the setpoint's values at t (step h).
fn fd(r: &dyn Reference, t: f64, h: f64) -> (CatenarySetpoint, CatenarySetpoint) {
    let (m, c, p) = (r.setpoint(t - h), r.setpoint(t), r.setpoint(t + h));
    let d1 = CatenarySetpoint {
        velocity: (p.lowest_point - m.lowest_point) / (2.0 * h),
        yaw_rate: (p.yaw - m.yaw) / (2.0 * h),
        half_span_rate: (p.half_span - m.half_span) / (2.0 * h),
        ..Default::default()
    };
    let d2 = CatenarySetpoint {
        acceleration: (p.velocity - m.velocity) / (2.0 * h),
        yaw_accel: (p.yaw_rate - m.yaw_rate) / (2.0 * h),
        half_span_accel: (p.half_span_rate - m.half_span_rate) / (2.0 * h),
        ..Default::default()
    };
    let _ = c;
    (d1, d2)
}

fn assert_derivatives(r: &dyn Reference, t: f64, tol: f64) {
    let sp = r.setpoint(t);
    let (d1, d2) = fd(r, t, 1e-5);
    assert!((sp.velocity - d1.velocity).norm() < tol, "{} t={t}: velocity {:?} vs fd {:?}", r.name(), sp.velocity, d1.velocity);
    assert!((sp.yaw_rate - d1.yaw_rate).abs() < tol, "{} t={t}: yaw rate", r.name());
    assert!((sp.half_span_rate - d1.half_span_rate).abs() < tol, "{} t={t}: s rate {} vs {}", r.name(), sp.half_span_rate, d1.half_span_rate);
    assert!((sp.acceleration - d2.acceleration).norm() < tol, "{} t={t}: acceleration", r.name());
    assert!((sp.yaw_accel - d2.yaw_accel).abs() < tol, "{} t={t}: yaw accel", r.name());
    assert!((sp.half_span_accel - d2.half_span_accel).abs() < tol, "{} t={t}: s accel", r.name());
}

#[test]
fn flower_is_the_papers_trajectory_with_exact_derivatives() {
    let f = builtin("flower").unwrap();
    for t in [0.0, 0.7, 3.0, 10.0, 31.4] {
        let sp = f.setpoint(t);
        assert_eq!(sp.lowest_point, Vec3::new(0.0, 0.0, 0.4));
        assert!((sp.yaw - t / 10.0).abs() < 1e-15);
        assert!((sp.half_span - (0.35 + 0.15 * f64::cos(t))).abs() < 1e-15);
        assert_derivatives(f.as_ref(), t, 1e-7);
    }
}

#[test]
fn line_widens_only_between_4pi_and_5pi() {
    let l = builtin("line").unwrap();
    let pi = std::f64::consts::PI;
    assert_eq!(l.setpoint(12.0).half_span, 0.3);
    assert!((l.setpoint(4.5 * pi).half_span - 0.9).abs() < 1e-12);
    assert_eq!(l.setpoint(5.0 * pi + 0.01).half_span, 0.3);
    assert_eq!(l.setpoint(7.0).lowest_point, Vec3::new(7.0, 0.0, 0.3));
    for t in [1.0, 4.2 * pi, 4.7 * pi, 17.0] {
        assert_derivatives(l.as_ref(), t, 1e-7);
    }
}

#[test]
fn unknown_builtin_lists_the_valid_names() {
    let err = builtin("tulip").err().expect("no such scenario");
    let msg = err.to_string();
    for name in ["tulip", "flower", "line", "umbrella"] {
        assert!(msg.contains(name), "{msg}");
    }
    assert!(matches!(Scenario::builtin("tulip"), Err(ScenarioError::UnknownScenario { .. })));
}

#[test]
fn cables_carry_the_papers_masses() {
    let masses: Vec<f64> = CableKind::ALL.iter().map(|k| k.mass_kg()).collect();
    assert_eq!(masses, vec![0.0076, 0.00623, 0.01417, 0.05639]);
    assert_eq!("chain".parse::<CableKind>().unwrap(), CableKind::Chain);
    let err = "wire".parse::<CableKind>().unwrap_err().to_string();
    assert!(err.contains("wire") && err.contains("rope, steel"), "{err}");
    let s = Scenario::builtin("flower").unwrap().with_cable(CableKind::Chain);
    assert_eq!((s.cable.length, s.cable.mass, s.quad_mass_kg), (2.0, 0.05639, 0.132));
}

fn wp() -> Vec<Vec3> {
    Umbrella::WAYPOINTS.iter().map(|w| Vec3::new(w[0], w[1], w[2])).collect()
}

#[test]
fn min_snap_meets_its_constraints() {
    let u = Umbrella::paper().unwrap();
    let path = u.path();
    let knots = path.knot_times();
    assert!((u.hook_time() - 35.0).abs() < 1e-9, "hook at {}", u.hook_time());
    assert!((knots[0] - 5.0).abs() < 1e-12);
    for (t, w) in knots.iter().zip(wp()) {
        assert!((path.derivative(*t, 0) - w).norm() < 1e-9, "waypoint at {t}");
    }
    // Waypoints hit at both ends of each segment.
    for seg in 0..3 {
        assert!((path.derivative_on(seg, knots[seg], 0) - wp()[seg]).norm() < 1e-10);
        assert!((path.derivative_on(seg, knots[seg + 1], 0) - wp()[seg + 1]).norm() < 1e-10);
    }
    // Rest at both ends.
    for order in 1..=3 {
        assert!(path.derivative_on(0, knots[0], order).norm() < 1e-10);
        assert!(path.derivative_on(2, knots[3], order).norm() < 1e-10);
    }
    // Continuity of derivatives 1..6 at interior knots.
    #[allow(clippy::needless_range_loop)] // k indexes the segments and the knots alike
    for k in 1..3 {
        for order in 1..=6 {
            let l = path.derivative_on(k - 1, knots[k], order);
            let r = path.derivative_on(k, knots[k], order);
            let scale = l.norm().max(r.norm()).max(1e-6);
            assert!((l - r).norm() / scale < 1e-7, "knot {k} order {order}: {l:?} vs {r:?}");
        }
    }
    // The 7th derivative is not continuous (else it would be one polynomial).
    let l = path.derivative_on(0, knots[1], 7);
    let r = path.derivative_on(1, knots[1], 7);
    assert!((l - r).norm() > 1e-9);
}

/// The degree-7 polynomial on [0, T] with the given position, velocity,
/// acceleration and jerk at both ends (Hermite), as coefficients in τ.
fn hermite(t: f64, start: [f64; 4], end: [f64; 4]) -> Vec<f64> {
    let mut a = DMatrix::<f64>::zeros(8, 8);
    let mut b = DVector::<f64>::zeros(8);
    for n in 0..4 {
        let fall = |k: usize| if n > k { 0.0 } else { ((k - n + 1)..=k).map(|v| v as f64).product::<f64>() };
        a[(n, n)] = fall(n);
        b[n] = start[n];
        for k in n..8 {
            a[(4 + n, k)] = fall(k) * t.powi((k - n) as i32);
        }
        b[4 + n] = end[n];
    }
    a.lu().solve(&b).unwrap().iter().copied().collect()
}

/// ∫₀ᵀ (d⁴p/dτ⁴)² dτ by 2000-point Simpson quadrature (independent of the crate's closed form).
fn snap_cost(c: &[f64], t: f64) -> f64 {
    let snap = |x: f64| (4..8).map(|k| c[k] * (k * (k - 1) * (k - 2) * (k - 3)) as f64 * x.powi(k as i32 - 4)).sum::<f64>();
    let n = 2000;
    let h = t / n as f64;
    let mut s = snap(0.0).powi(2) + snap(t).powi(2);
    for i in 1..n {
        s += if i % 2 == 1 { 4.0 } else { 2.0 } * snap(i as f64 * h).powi(2);
    }
    s * h / 3.0
}

#[test]
fn min_snap_is_optimal_among_c3_trajectories_through_the_waypoints() {
    let u = Umbrella::paper().unwrap();
    let path = u.path();
    let knots = path.knot_times();
    // Knot derivatives of the solution (interior ones are the free variables).
    let deriv = |k: usize, axis: usize| -> [f64; 4] {
        let seg = k.min(2);
        std::array::from_fn(|n| path.derivative_on(seg, knots[k], n)[axis])
    };
    let cost_with = |perturb: &dyn Fn(usize, usize, usize) -> f64| -> f64 {
        let mut total = 0.0;
        for axis in 0..3 {
            for seg in 0..3 {
                let mut s = deriv(seg, axis);
                let mut e = deriv(seg + 1, axis);
                for n in 1..4 {
                    s[n] += perturb(seg, axis, n);
                    e[n] += perturb(seg + 1, axis, n);
                }
                let c = hermite(knots[seg + 1] - knots[seg], s, e);
                total += snap_cost(&c, knots[seg + 1] - knots[seg]);
            }
        }
        total
    };
    let optimum = cost_with(&|_, _, _| 0.0);
    assert!((optimum - path.snap_cost()).abs() <= 1e-6 * optimum, "quadrature {optimum} vs closed form {}", path.snap_cost());
    let mut seed = 12345u64;
    let mut rnd = move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    for trial in 0..20 {
        let p: Vec<f64> = (0..36).map(|_| rnd() * 0.01).collect();
        let perturbed = cost_with(&|k, axis, n| if k == 1 || k == 2 { p[(k * 3 + axis) * 3 + n - 1] } else { 0.0 });
        assert!(perturbed > optimum, "trial {trial}: perturbed {perturbed} ≤ optimum {optimum}");
    }
}

#[test]
fn min_snap_rejects_bad_input() {
    assert!(matches!(MinSnap::new(&wp(), &[1.0, 2.0], 0.0), Err(ScenarioError::MinSnap { .. })));
    assert!(matches!(MinSnap::new(&wp(), &[1.0, 0.0, 2.0], 0.0), Err(ScenarioError::MinSnap { .. })));
    assert!(matches!(MinSnap::new(&wp()[..1], &[], 0.0), Err(ScenarioError::MinSnap { .. })));
}

#[test]
fn umbrella_rests_before_and_after() {
    let u = builtin("umbrella").unwrap();
    let s0 = u.setpoint(0.0);
    assert_eq!(s0.lowest_point, Vec3::new(-1.6, -0.1, 0.6));
    assert_eq!((s0.half_span, s0.yaw), (0.3, 0.0));
    let end = u.duration().unwrap();
    assert_eq!(u.setpoint(end + 3.0).lowest_point, Vec3::new(0.8, 0.7, 1.0));
    assert_eq!(u.setpoint(end + 3.0).velocity, Vec3::zeros());
    for t in [6.0, 20.0, 36.0, 44.0] {
        assert_derivatives(u.as_ref(), t, 1e-7);
    }
}

const GOOD: &str = "t,x,y,z,yaw,s\n0,0,0,0.4,0,0.3\n2,1,0,0.6,0.2,0.5\n4,1,2,0.6,0.2,0.5\n";

#[test]
fn csv_reference_interpolates_linearly_with_segment_slopes() {
    let r = CsvReference::from_reader(GOOD.as_bytes(), "ref.csv").unwrap();
    assert_eq!(r.name(), "ref");
    assert_eq!(r.duration(), Some(4.0));
    let sp = r.setpoint(0.5);
    assert!((sp.lowest_point - Vec3::new(0.25, 0.0, 0.45)).norm() < 1e-15);
    assert!((sp.velocity - Vec3::new(0.5, 0.0, 0.1)).norm() < 1e-15);
    assert!((sp.yaw - 0.05).abs() < 1e-14 && (sp.yaw_rate - 0.1).abs() < 1e-15);
    assert!((sp.half_span - 0.35).abs() < 1e-15 && (sp.half_span_rate - 0.1).abs() < 1e-15);
    let sp = r.setpoint(3.0);
    assert!((sp.lowest_point - Vec3::new(1.0, 1.0, 0.6)).norm() < 1e-15);
    assert!((sp.velocity - Vec3::new(0.0, 1.0, 0.0)).norm() < 1e-15);
    // Clamped at rest outside.
    assert_eq!(r.setpoint(-1.0).lowest_point, Vec3::new(0.0, 0.0, 0.4));
    assert_eq!(r.setpoint(9.0).lowest_point, Vec3::new(1.0, 2.0, 0.6));
    assert_eq!(r.setpoint(9.0).velocity, Vec3::zeros());
    assert_eq!(r.setpoint(f64::NAN).half_span, 0.3);
}

#[test]
fn csv_reference_unwraps_yaw() {
    let text = "t,x,y,z,yaw,s\n0,0,0,0.4,3.0,0.3\n1,0,0,0.4,-3.0,0.3\n";
    let r = CsvReference::from_reader(text.as_bytes(), "wrap.csv").unwrap();
    let sp = r.setpoint(0.5);
    let tau = std::f64::consts::TAU;
    assert!((sp.yaw - (3.0 + (tau - 6.0) / 2.0)).abs() < 1e-12, "yaw {}", sp.yaw);
    assert!((sp.yaw_rate - (tau - 6.0)).abs() < 1e-12);
}

fn err_of(text: &str) -> String {
    CsvReference::from_reader(text.as_bytes(), "flight/ref.csv").unwrap_err().to_string()
}

#[test]
fn malformed_csv_names_file_line_and_field() {
    let e = err_of("t,x,y,z,yaw,s\n0,0,0,0.4,0,0.3\n1,0,zero,0.4,0,0.3\n");
    assert_eq!(e, "flight/ref.csv: line 3: field `y`: `zero` is not a number");
    let e = err_of("t,x,y,z,yaw,s\n0,0,0,0.4,0,0.3\n1,0,0,0.4,0,0.3\n0.5,0,0,0.4,0,0.3\n");
    assert!(e.starts_with("flight/ref.csv: line 4: field `t`"), "{e}");
    let e = err_of("t,x,y,z,yaw,s\n0,0,0,0.4,0,0.3\n1,0,0,0.4,0\n");
    assert_eq!(e, "flight/ref.csv: line 3: expected 6 fields, found 5");
    let e = err_of("t,x,y,z,yaw,s\n0,0,0,0.4,0,-0.3\n");
    assert!(e.starts_with("flight/ref.csv: line 2: field `s`"), "{e}");
    let e = err_of("t,x,y,z,yaw,s\n0,0,0,inf,0,0.3\n");
    assert!(e.starts_with("flight/ref.csv: line 2: field `z`: `inf` is not finite"), "{e}");
    let e = err_of("time,x,y,z,yaw,s\n0,0,0,0.4,0,0.3\n");
    assert!(e.starts_with("flight/ref.csv: line 1: header must be exactly"), "{e}");
    let e = err_of("t,x,y,z,yaw,s\n");
    assert_eq!(e, "flight/ref.csv: no data rows after the header");
    let e = err_of("");
    assert!(e.contains("header"), "{e}");
    let e = CsvReference::from_path("/nonexistent/ref.csv").unwrap_err().to_string();
    assert!(e.starts_with("/nonexistent/ref.csv: "), "{e}");
}

#[test]
fn csv_reference_reads_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("path.csv");
    std::fs::write(&path, GOOD).unwrap();
    let r = CsvReference::from_path(&path).unwrap();
    assert_eq!(r.rows().len(), 3);
    assert_eq!(r.name(), "path");
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "t,x,y,z,yaw,s\n0,0,0,0.4,0,0.3\n\n1,0,0,0.4,nan,0.3\n").unwrap();
    let e = CsvReference::from_path(&bad).unwrap_err().to_string();
    assert!(e.contains("bad.csv: line 4: field `yaw`"), "{e}");
    // A file is mapped: an empty one is an empty reference, not a crash.
    let empty = dir.path().join("empty.csv");
    std::fs::write(&empty, "").unwrap();
    let e = CsvReference::from_path(&empty).unwrap_err().to_string();
    assert!(e.contains("empty.csv: line 1: header must be exactly"), "{e}");
}

/// What cannot be mapped, a named pipe (`--reference <(…)`), is read whole.
#[test]
fn csv_reference_reads_a_pipe() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo.csv");
    assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let writer = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::write(fifo, GOOD).unwrap())
    };
    let r = CsvReference::from_path(&fifo).unwrap();
    writer.join().unwrap();
    assert_eq!(r, CsvReference::from_reader(GOOD.as_bytes(), "fifo.csv").unwrap());
}

/// The segment lookup (a guess from the mean spacing, then a few steps or a
/// binary search) finds the same segment as a plain search, on a regular
/// 100 Hz file and on an irregular one, at row times and between them.
#[test]
fn csv_reference_finds_every_segment_on_regular_and_irregular_files() {
    let regular: Vec<f64> = (0..2001).map(|k| k as f64 / 100.0).collect();
    // Irregular: clustered rows, then long gaps (the guess is far off).
    let irregular: Vec<f64> = (0..400).map(|k| if k < 300 { k as f64 * 1e-3 } else { 0.3 + (k - 299) as f64 * 7.0 }).collect();
    for times in [regular, irregular] {
        let mut text = String::from("t,x,y,z,yaw,s\n");
        for (k, t) in times.iter().enumerate() {
            text.push_str(&format!("{t},{},0,1,0,0.5\n", k as f64));
        }
        let r = CsvReference::from_reader(text.as_bytes(), "ref.csv").unwrap();
        let (t0, t1) = (times[0], times[times.len() - 1]);
        for j in 1..20_000 {
            let t = t0 + (t1 - t0) * j as f64 / 20_000.0;
            let want = times.iter().rposition(|&ti| ti <= t).unwrap();
            let f = (t - times[want]) / (times[want + 1] - times[want]);
            let x = r.setpoint(t).lowest_point.x;
            assert!((x - (want as f64 + f)).abs() < 1e-9, "t {t}: x {x}, want segment {want}");
        }
        for (k, &t) in times.iter().enumerate().skip(1).take(times.len() - 2) {
            assert_eq!(r.setpoint(t).lowest_point.x, k as f64, "at row {k}");
        }
    }
}
