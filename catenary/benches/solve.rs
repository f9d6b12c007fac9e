//! Benchmark: our Halley (Newton-family) solve of `ℓ/2 = a sinh(s/a)` against the paper's
//! bisection (to 1e-12 relative), in the same run, over a spread of span
//! ratios s/(ℓ/2) from 1e-7 (nearly folded) to 1 − 1e-9 (nearly taut). Also
//! the general shape between two points (alone, and with the lowest point's
//! Jacobian and covariance) and the estimator, per call, and the loaded
//! cable (sliding and fixed hook) against the unloaded one on the same ends.
//!
//! Run: `cargo bench -p catenary --bench solve`. Each iteration solves all
//! inputs; criterion reports the time per iteration (and elements per second);
//! `python3 catenary/benches/medians.py "$CARGO_TARGET_DIR"` prints the
//! per-call medians and the bisection/Newton ratio (see docs/PERFORMANCE.md).

use std::hint::black_box;

use catenary::{
    Catenary, CatenarySetpoint, EstimatorKind, Gains, Hook, Load, Uncertainty, Vec3, estimate, map_setpoint, position_control, solve_a, solve_a_bisection,
};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

/// 64 (s, ℓ) pairs: ratios log-spaced over 1e-7 ..= 0.5 and gaps 1 − ratio
/// log-spaced over 0.5 ..= 1e-9, lengths cycling through 0.5, 1, 2, 3.7 m.
fn inputs() -> Vec<(f64, f64)> {
    let lengths = [0.5, 1.0, 2.0, 3.7];
    (0..64)
        .map(|i| {
            let t = (i % 32) as f64 / 31.0;
            let ratio = if i < 32 { 1e-7f64.powf(1.0 - t) * 0.5f64.powf(t) } else { 1.0 - 0.5f64.powf(1.0 - t) * 1e-9f64.powf(t) };
            let l = lengths[i % 4];
            (0.5 * l * ratio, l)
        })
        .collect()
}

fn bench_solve(c: &mut Criterion) {
    let xs = inputs();
    // The two agree on every input (to the bisection's tolerance, which near
    // taut is limited by its own cancellation).
    for &(s, l) in &xs {
        let (n, b) = (solve_a(s, l).unwrap(), solve_a_bisection(s, l, 1e-12).unwrap());
        assert!(((n - b) / n).abs() < 1e-6, "s={s} l={l}: {n} vs {b}");
    }
    println!("solve_a: {} inputs per iteration", xs.len());
    let mut g = c.benchmark_group("solve_a");
    g.throughput(Throughput::Elements(xs.len() as u64));
    g.bench_function("halley", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for &(s, l) in black_box(&xs) {
                acc += solve_a(black_box(s), black_box(l)).unwrap();
            }
            acc
        })
    });
    g.bench_function("bisection_1e-12", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for &(s, l) in black_box(&xs) {
                acc += solve_a_bisection(black_box(s), black_box(l), 1e-12).unwrap();
            }
            acc
        })
    });
    g.finish();
}

fn bench_shape(c: &mut Criterion) {
    // Ends at unequal heights over the same spread of slack.
    let cases: Vec<(Catenary, Vec3, Vec3)> = inputs()
        .into_iter()
        .enumerate()
        .map(|(i, (s, l))| {
            let h = 0.3 * s * ((i as f64) * 0.7).sin();
            let a = Vec3::new(0.1, -s, 1.0);
            let b = Vec3::new(0.1, s, 1.0 + h);
            (Catenary { length: l.max(1.0001 * (b - a).norm()), mass: 0.05 }, a, b)
        })
        .collect();
    let inside = cases.iter().filter(|(cable, a, b)| cable.between(a, b).unwrap().vertex_inside).count();
    println!("shape: {} cases, {inside} with the vertex inside the span (the Jacobian's full path)", cases.len());
    let mut g = c.benchmark_group("shape");
    g.throughput(Throughput::Elements(cases.len() as u64));
    g.bench_function("between", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for (cable, a, bb) in black_box(&cases) {
                acc += cable.between(a, bb).unwrap().lowest_point.z;
            }
            acc
        })
    });
    // The lowest point with its uncertainty: the same solve, then the
    // closed-form Jacobian from the solved shape and the covariance (mocap
    // noise 1 mm per axis, 2 mm on z, length known to 5 mm).
    let noise = Uncertainty::new(Vec3::new(1e-3, 1e-3, 2e-3), Vec3::new(1e-3, 1e-3, 2e-3), 5e-3).unwrap();
    g.bench_function("between_jacobian_covariance", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for (cable, a, bb) in black_box(&cases) {
                let shape = cable.between(a, bb).unwrap();
                let j = shape.lowest_point_jacobian(cable.length).unwrap();
                acc += shape.lowest_point.z + noise.lowest_point_covariance(&j).unwrap()[(2, 2)];
            }
            acc
        })
    });
    // The propagation alone, from shapes already solved.
    let shapes: Vec<_> = cases.iter().map(|(cable, a, bb)| (cable.length, cable.between(a, bb).unwrap())).collect();
    g.bench_function("jacobian_covariance", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for (length, shape) in black_box(&shapes) {
                let j = shape.lowest_point_jacobian(*length).unwrap();
                acc += noise.lowest_point_covariance(&j).unwrap()[(2, 2)];
            }
            acc
        })
    });
    g.bench_function("estimate_general", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for (cable, a, bb) in black_box(&cases) {
                acc += estimate(EstimatorKind::General, cable, a, bb).unwrap().yaw;
            }
            acc
        })
    });
    let (cable, a, bb) = cases[20];
    g.throughput(Throughput::Elements(1));
    g.bench_function("sample_64", |b| {
        let shape = cable.between(&a, &bb).unwrap();
        let mut buf = Vec::with_capacity(64);
        b.iter(|| {
            buf.clear();
            black_box(&shape).sample_into(64, &mut buf);
            buf[63].z
        })
    });
    g.finish();
}

/// The rest of the replay step per sample: the trajectory mapping of a
/// moving setpoint (a, ȧ, ä, the sag slopes, both quadrotors) and the
/// position controller of one quadrotor (desired force and attitude).
fn bench_step(c: &mut Criterion) {
    let setpoints: Vec<(Catenary, CatenarySetpoint)> = inputs()
        .into_iter()
        .enumerate()
        .map(|(i, (s, l))| {
            let t = i as f64 * 0.37;
            let sp = CatenarySetpoint {
                lowest_point: Vec3::new(0.1 * t.sin(), 0.2, 0.4),
                velocity: Vec3::new(0.1, -0.05, 0.02),
                acceleration: Vec3::new(-0.02, 0.03, 0.01),
                yaw: 0.1 * t,
                yaw_rate: 0.1,
                yaw_accel: 0.01,
                half_span: s,
                half_span_rate: -0.15 * t.sin(),
                half_span_accel: -0.15 * t.cos(),
            };
            (Catenary { length: l, mass: 0.05 }, sp)
        })
        .collect();
    let gains = Gains::paper_defaults();
    let mapped: Vec<_> = setpoints.iter().map(|(cable, sp)| map_setpoint(cable, sp).unwrap().0).collect();
    let mut g = c.benchmark_group("step");
    g.throughput(Throughput::Elements(setpoints.len() as u64));
    g.bench_function("map_setpoint", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for (cable, sp) in black_box(&setpoints) {
                acc += map_setpoint(cable, sp).unwrap().1.acceleration.z;
            }
            acc
        })
    });
    g.bench_function("position_control", |b| {
        let (position, velocity, force) = (Vec3::new(0.01, 0.2, 0.45), Vec3::new(0.1, 0.0, 0.0), Vec3::new(0.0, 0.05, -0.2));
        b.iter(|| {
            let mut acc = 0.0;
            for sp in black_box(&mapped) {
                acc += position_control(&gains, sp, &position, &velocity, &force).thrust;
            }
            acc
        })
    });
    g.finish();
}

/// 64 loaded cables over the tested range: slack ℓ/|AB| log-spaced over
/// 1.001 … 30, ends at unequal heights, loads log-spread over 0.01 … 50
/// cable weights, fixed hooks at 5 … 95 % of ℓ.
fn loaded_inputs() -> Vec<(Catenary, Vec3, Vec3, f64, f64)> {
    let frac = |x: f64| x - x.floor();
    (0..64)
        .map(|i| {
            let t = i as f64 / 63.0;
            let s = 0.3 + 0.7 * frac(i as f64 * 0.31);
            let (a, b) = (Vec3::new(0.1, -s, 1.0), Vec3::new(0.1, s, 1.0 + 1.2 * s * (i as f64 * 0.7).sin()));
            let cable = Catenary { length: (b - a).norm() * 1.001 * (30.0f64 / 1.001).powf(t), mass: 0.05 };
            let ratio = 10f64.powf(-2.0 + (50f64.log10() + 2.0) * frac(i as f64 * 0.618_034));
            (cable, a, b, ratio * cable.mass, (0.05 + 0.9 * frac(i as f64 * 0.377)) * cable.length)
        })
        .collect()
}

fn bench_loaded(c: &mut Criterion) {
    let cases = loaded_inputs();
    let hooks = |sliding: bool| -> Vec<Load> {
        cases.iter().map(|&(_, _, _, mass, l1)| Load { mass, hook: if sliding { Hook::Sliding } else { Hook::Fixed { arc_length: l1 } } }).collect()
    };
    let (sliding, fixed) = (hooks(true), hooks(false));
    let evaluations =
        |loads: &[Load]| -> u32 { cases.iter().zip(loads).map(|((cable, a, b, ..), ld)| cable.between_loaded(a, b, ld).unwrap().iterations).sum() };
    println!("loaded: {} sliding and {} fixed evaluations of the residual over {} cables", evaluations(&sliding), evaluations(&fixed), cases.len());
    let mut g = c.benchmark_group("loaded");
    g.throughput(Throughput::Elements(cases.len() as u64));
    g.bench_function("between_unloaded", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for (cable, a, bb, ..) in black_box(&cases) {
                acc += cable.between(a, bb).unwrap().lowest_point.z;
            }
            acc
        })
    });
    for (name, loads) in [("between_loaded_sliding", &sliding), ("between_loaded_fixed", &fixed)] {
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut acc = 0.0;
                for ((cable, a, bb, ..), ld) in black_box(&cases).iter().zip(loads) {
                    acc += cable.between_loaded(a, bb, ld).unwrap().lowest_point.z;
                }
                acc
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_solve, bench_shape, bench_step, bench_loaded);
criterion_main!(benches);
