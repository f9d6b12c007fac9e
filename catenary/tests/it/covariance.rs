//! The lowest point's first-order covariance (`Uncertainty::lowest_point_covariance`)
//! against independent truths: the sample covariance of `Catenary::between`
//! under Monte Carlo noise, and the exact covariance of the corners of the
//! noise's box; and typed errors for a bad σ.

use catenary::{Catenary, CatenaryError, Uncertainty, Vec3};
use nalgebra::Matrix3;
use proptest::prelude::*;

use crate::properties::{hanging, lowest_of};

/// A deterministic normal sampler (splitmix64, Box–Muller): the Monte Carlo
/// test gives the same numbers on every run.
struct Normal(u64);

impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn sample(&mut self) -> f64 {
        let (u, v) = (1.0 - self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// The first-order covariance against the sample covariance of `between`'s
/// lowest point under 40 000 draws of the noise (a few mm on a 1.3 m span, where
/// first order holds to ~1e-3). The sample covariance's own standard error is
/// ≤ sqrt(2/N) = 0.7 % of sqrt(Σ_ii Σ_jj); the bound is 4 % of it.
#[test]
fn covariance_matches_monte_carlo() {
    let cable = Catenary { length: 1.8, mass: 0.1 };
    let (a, b) = (Vec3::new(0.3, -0.4, 1.0), Vec3::new(1.1, 0.5, 1.3));
    let u = Uncertainty::new(Vec3::new(2e-3, 1e-3, 3e-3), Vec3::new(1e-3, 2.5e-3, 1e-3), 4e-3).unwrap();
    let (shape, j) = cable.lowest_point_jacobian(&a, &b).unwrap();
    assert!(shape.vertex_inside);
    let sigma = u.lowest_point_covariance(&j).unwrap();
    let mut rng = Normal(7);
    let n = 40_000;
    let (mut sum, mut outer) = (Vec3::zeros(), Matrix3::zeros());
    for _ in 0..n {
        let noisy = |p: &Vec3, s: &Vec3, rng: &mut Normal| p + Vec3::new(s.x * rng.sample(), s.y * rng.sample(), s.z * rng.sample());
        let (na, nb) = (noisy(&a, &u.sigma_a, &mut rng), noisy(&b, &u.sigma_b, &mut rng));
        let noisy_cable = Catenary { length: cable.length + u.sigma_length * rng.sample(), ..cable };
        let dev = noisy_cable.between(&na, &nb).unwrap().lowest_point - shape.lowest_point;
        sum += dev;
        outer += dev * dev.transpose();
    }
    let mean = sum / n as f64;
    let sample = (outer - mean * mean.transpose() * n as f64) / (n - 1) as f64;
    for i in 0..3 {
        for k in 0..3 {
            let scale = (sigma[(i, i)] * sigma[(k, k)]).sqrt();
            let e = (sample[(i, k)] - sigma[(i, k)]).abs() / scale;
            let (mc, first) = (sample[(i, k)], sigma[(i, k)]);
            assert!(e <= 0.04, "Σ[{i}{k}]: Monte Carlo {mc:e} vs first order {first:e} ({e:.3} of sqrt(Σii Σkk))");
        }
    }
    assert_eq!(sigma, sigma.transpose());
}

/// The exact covariance of the lowest point over the 2⁷ = 128 equally likely
/// corners `q ± σ` of the box of the seven inputs (A, B, ℓ), each corner
/// solved by `between`: independent signs of variance σ² each, so for a
/// linear map it is the first-order covariance exactly, and the corners'
/// odd symmetry keeps the map's curvature out of it up to O(σ²) relative.
/// `None` if a corner's lowest point changes kind (the vertex across an end:
/// the kink, where the lowest point has no derivative).
fn corner_covariance(cable: &Catenary, a: &Vec3, b: &Vec3, u: &Uncertainty) -> Option<Matrix3<f64>> {
    let sigma = [u.sigma_a.x, u.sigma_a.y, u.sigma_a.z, u.sigma_b.x, u.sigma_b.y, u.sigma_b.z, u.sigma_length];
    let x = [a.x, a.y, a.z, b.x, b.y, b.z, cable.length];
    let inside = lowest_of(&x)?.1;
    let mut lows = Vec::with_capacity(128);
    for corner in 0..128u32 {
        let mut y = x;
        for k in 0..7 {
            y[k] += if corner >> k & 1 == 1 { sigma[k] } else { -sigma[k] };
        }
        let (low, kind) = lowest_of(&y)?;
        if kind != inside {
            return None;
        }
        lows.push(low);
    }
    let mean = lows.iter().sum::<Vec3>() / 128.0;
    Some(lows.iter().map(|p| (p - mean) * (p - mean).transpose()).sum::<Matrix3<f64>>() / 128.0)
}

/// The larger miss of `got` from `truth`, entry by entry, as a fraction of
/// sqrt(Σii Σkk) of the truth (plus 1e-12 of its trace, for an axis the
/// noise does not move, and the least positive double, for no noise).
fn covariance_miss(got: &Matrix3<f64>, truth: &Matrix3<f64>) -> f64 {
    let floor = 1e-12 * truth.trace() + f64::MIN_POSITIVE;
    let mut worst = 0.0f64;
    for i in 0..3 {
        for k in 0..3 {
            worst = worst.max((got[(i, k)] - truth[(i, k)]).abs() / ((truth[(i, i)] * truth[(k, k)]).sqrt() + floor));
        }
    }
    worst
}

/// The first-order covariance against the exact covariance of the corners
/// of the noise (`corner_covariance`), on a hand case with every source of
/// noise, each source alone, and none (zero). The σ are 3–21 µm on a
/// 1.9 m span: the curvature's share is then ~(σ/span)² ≈ 1e-10 relative,
/// and the rounding of the lowest point (~1e-16 m) in differences of
/// ~1e-6 m at least (σ times the smaller entries of J) leaves ~1e-9 (the
/// worst miss is 1.4e-9); the bound is 1e-8.
#[test]
fn covariance_is_that_of_the_corners_of_the_noise() {
    let cable = Catenary { length: 3.0, mass: 0.2 };
    let (a, b) = (Vec3::new(-1.0, 0.2, 0.5), Vec3::new(0.8, 1.1, 0.1));
    let (_, j) = cable.lowest_point_jacobian(&a, &b).unwrap();
    let (sa, sb, sl) = (Vec3::new(3e-6, 6e-6, 9e-6), Vec3::new(12e-6, 15e-6, 18e-6), 21e-6);
    let zero = Uncertainty::new(Vec3::zeros(), Vec3::zeros(), 0.0).unwrap();
    let one_axis = |v: f64, k: usize| Vec3::from_fn(|i, _| if i == k { v } else { 0.0 });
    let mut cases = vec![("all", Uncertainty::new(sa, sb, sl).unwrap()), ("length", Uncertainty { sigma_length: sl, ..zero })];
    for k in 0..3 {
        cases.push(("A", Uncertainty { sigma_a: one_axis(sa[k], k), ..zero }));
        cases.push(("B", Uncertainty { sigma_b: one_axis(sb[k], k), ..zero }));
    }
    for (what, u) in &cases {
        let sigma = u.lowest_point_covariance(&j).unwrap();
        let corners = corner_covariance(&cable, &a, &b, u).expect("far from the kink");
        let miss = covariance_miss(&sigma, &corners);
        assert!(miss <= 1e-8, "{what} {u:?}: first order {sigma:e} vs corners {corners:e} ({miss:e} of sqrt(Σii Σkk))");
    }
    assert_eq!(zero.lowest_point_covariance(&j).unwrap(), Matrix3::zeros());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The same over random cables (slack 1.001 … 10, the vertex inside or
    /// outside the span) and random σ of each input up to 1e-4 of the
    /// cable's smallest length scale (a, the span, the slack, the vertex's
    /// distance from an end over |J|, as in `fd_mismatch`): the curvature's
    /// share is ≲ 1e-8, the rounding's ≲ 16 ε |x| / σ.
    #[test]
    fn covariance_is_that_of_the_corners_of_random_noise((a, b, cable) in hanging(1.001..10.0), w in prop::array::uniform7(0.0..1.0f64)) {
        let (shape, j) = cable.lowest_point_jacobian(&a, &b).unwrap();
        let size = 1.0 + j.d_a.amax().max(j.d_b.amax()).max(j.d_length.amax());
        let kink = shape.vertex_offset.abs().min((shape.span - shape.vertex_offset).abs()) / size;
        let s = 1e-4 * shape.a.min(shape.span).min(cable.length - (b - a).norm()).min(kink);
        let u = Uncertainty::new(Vec3::new(w[0], w[1], w[2]) * s, Vec3::new(w[3], w[4], w[5]) * s, w[6] * s).unwrap();
        let corners = corner_covariance(&cable, &a, &b, &u);
        prop_assume!(corners.is_some(), "corners across the kink");
        let sigma = u.lowest_point_covariance(&j).unwrap();
        let x = a.amax().max(b.amax()).max(cable.length);
        let tol = 1e-6 + 16.0 * f64::EPSILON * x / (s * w.iter().fold(0.0f64, |m, v| m.max(*v)));
        let miss = covariance_miss(&sigma, &corners.unwrap());
        prop_assert!(miss <= tol, "first order {sigma:e} vs corners ({miss:e} of sqrt(Σii Σkk), bound {tol:e})");
    }
}

proptest! {
    /// A negative or non-finite σ anywhere is a typed error naming it, from
    /// `Uncertainty::new` and from `lowest_point_covariance` alike.
    #[test]
    fn bad_sigma_is_a_typed_error_naming_it(
        which in 0usize..7,
        bad in prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY), -1.0..-1e-300f64],
    ) {
        const NAMES: [&str; 7] = ["sigma_a.x", "sigma_a.y", "sigma_a.z", "sigma_b.x", "sigma_b.y", "sigma_b.z", "sigma_length"];
        let mut s = [1e-3; 7];
        s[which] = bad;
        let u = Uncertainty { sigma_a: Vec3::new(s[0], s[1], s[2]), sigma_b: Vec3::new(s[3], s[4], s[5]), sigma_length: s[6] };
        let field = NAMES[which];
        let want = if bad.is_finite() { CatenaryError::NegativeSigma { field, sigma: bad } } else { CatenaryError::NonFinite { field } };
        prop_assert_eq!(Uncertainty::new(u.sigma_a, u.sigma_b, u.sigma_length), Err(want.clone()));
        let (_, j) = Catenary { length: 2.0, mass: 0.1 }.lowest_point_jacobian(&Vec3::zeros(), &Vec3::new(1.0, 0.5, 0.2)).unwrap();
        prop_assert_eq!(u.lowest_point_covariance(&j), Err(want));
    }
}
