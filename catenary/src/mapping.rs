//! Trajectory mapping (paper eqs. 5–10): a catenary setpoint to each
//! quadrotor's desired position, velocity and acceleration.

use crate::solve::{a_derivatives_scaled, check_rates, check_span, sag_and_slopes};
use crate::{Catenary, CatenaryError, Hook, Load, Vec3};

/// A desired state of the catenary: lowest point x_C (m, m/s, m/s²), yaw ψ
/// (rad, rad/s, rad/s²) and half-span s (m, m/s, m/s²).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CatenarySetpoint {
    pub lowest_point: Vec3,
    pub velocity: Vec3,
    pub acceleration: Vec3,
    pub yaw: f64,
    pub yaw_rate: f64,
    pub yaw_accel: f64,
    pub half_span: f64,
    pub half_span_rate: f64,
    pub half_span_accel: f64,
}

/// A desired state of one quadrotor: position (m), velocity (m/s),
/// acceleration (m/s²), yaw (rad).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct QuadSetpoint {
    pub position: Vec3,
    pub velocity: Vec3,
    pub acceleration: Vec3,
    pub yaw: f64,
}

/// Map a catenary setpoint to the setpoints of quadrotors A and B.
///
/// `x_i = x_C + R ᶜx_i`, `ẋ_i = ẋ_C + Ṙ ᶜx_i + R ᶜẋ_i`,
/// `ẍ_i = ẍ_C + R̈ ᶜx_i + 2 Ṙ ᶜẋ_i + R ᶜẍ_i` with `R = Rot_z(ψ)`,
/// `Ṙ = ψ̇ R S(e3)`, `R̈ = R (ψ̈ S(e3) + ψ̇² S(e3)²)`, and
/// `ᶜx_A = [0, −s, z(s)]`, `ᶜx_B = [0, s, z(s)]`, `z(s) = a (cosh(s/a) − 1)`,
/// whose derivatives `ż = z′ ṡ`, `z̈ = z″ ṡ² + z′ s̈` are closed forms in ξ = s/a
/// (equivalent to the paper's expressions, without their cancellation).
pub fn map_setpoint(cable: &Catenary, sp: &CatenarySetpoint) -> Result<(QuadSetpoint, QuadSetpoint), CatenaryError> {
    check_setpoint(cable, sp)?;
    let (rates, sc) = a_derivatives_scaled(sp.half_span, sp.half_span_rate, sp.half_span_accel, cable.length)?;
    let (z, z1, z2) = sag_and_slopes(rates.a, &sc);
    let (sd, sdd) = (sp.half_span_rate, sp.half_span_accel);
    Ok(place(sp, z, z1 * sd, z2 * sd * sd + z1 * sdd))
}

/// Whether [`map_setpoint`] maps `sp` for `cable`, without mapping it:
/// `Err` exactly when it fails, with its error (its only failures are these
/// checks). A replay whose outputs need no quadrotor setpoints still skips
/// a reference the cable cannot reach.
pub fn check_setpoint(cable: &Catenary, sp: &CatenarySetpoint) -> Result<(), CatenaryError> {
    if passes_every_check(cable, sp) {
        return Ok(());
    }
    // Some check fails: the checks in turn, for the error naming it.
    cable.validate()?;
    check_finite(sp)?;
    check_rates(sp.half_span_rate, sp.half_span_accel)?;
    check_span(sp.half_span, cable.length)
}

/// [`map_setpoint`] for a cable carrying a load of `load_kg` on a sliding
/// hook: the quadrotors are placed so that the *loaded* cable's lowest point
/// (the hook, midway between two ends at one height) is at x_C. The height
/// of the ends above the hook, `z_L(s)`, is that of the symmetric loaded
/// catenary ([`Catenary::between_loaded`]); its slopes `z_L′`, `z_L″` for
/// the velocity and acceleration terms are central differences with step
/// `h = 10⁻⁴ ℓ` (errors about 10⁻⁸ relative, far below any feed-forward
/// that matters). A zero load is [`map_setpoint`] exactly.
pub fn map_setpoint_loaded(cable: &Catenary, load_kg: f64, sp: &CatenarySetpoint) -> Result<(QuadSetpoint, QuadSetpoint), CatenaryError> {
    if load_kg == 0.0 {
        return map_setpoint(cable, sp);
    }
    cable.validate()?;
    check_finite(sp)?;
    let load = Load { mass: load_kg, hook: Hook::Sliding };
    let depth = |s: f64| -> Result<f64, CatenaryError> {
        let shape = cable.between_loaded(&Vec3::new(0.0, -s, 0.0), &Vec3::new(0.0, s, 0.0), &load)?;
        Ok(-shape.hook.z)
    };
    let s = sp.half_span;
    let h = 1e-4 * cable.length;
    let z = depth(s)?;
    let zm = depth(s - h)?;
    // Within h of the taut limit: the slope from below, no curvature.
    let zp = depth(s + h).unwrap_or(2.0 * z - zm);
    let (z1, z2) = ((zp - zm) / (2.0 * h), (zp - 2.0 * z + zm) / (h * h));
    Ok(place(sp, z, z1 * sp.half_span_rate, z2 * sp.half_span_rate * sp.half_span_rate + z1 * sp.half_span_accel))
}

/// Both quadrotors' setpoints from the height `z` of the ends above x_C and
/// its first and second time derivatives.
fn place(sp: &CatenarySetpoint, z: f64, zd: f64, zdd: f64) -> (QuadSetpoint, QuadSetpoint) {
    let s = sp.half_span;
    let rotate = yaw_rotation(sp.yaw);
    let (sd, sdd) = (sp.half_span_rate, sp.half_span_accel);
    let quad = |side: f64| {
        let p = Vec3::new(0.0, side * s, z);
        let pd = Vec3::new(0.0, side * sd, zd);
        let pdd = Vec3::new(0.0, side * sdd, zdd);
        QuadSetpoint {
            position: sp.lowest_point + rotate(&p),
            velocity: sp.velocity + rotate(&(pd + sp.yaw_rate * e3_cross(&p))),
            acceleration: sp.acceleration
                + rotate(&(pdd + sp.yaw_accel * e3_cross(&p) + sp.yaw_rate * sp.yaw_rate * e3_cross(&e3_cross(&p)) + 2.0 * sp.yaw_rate * e3_cross(&pd))),
            yaw: sp.yaw,
        }
    };
    (quad(-1.0), quad(1.0))
}

/// v ↦ Rot_z(ψ) v, with sin ψ and cos ψ taken once.
#[inline]
fn yaw_rotation(yaw: f64) -> impl Fn(&Vec3) -> Vec3 {
    let (sin, cos) = yaw.sin_cos();
    move |v| Vec3::new(cos * v.x - sin * v.y, sin * v.x + cos * v.y, v.z)
}

/// S(e3) v = e3 × v.
#[inline]
fn e3_cross(v: &Vec3) -> Vec3 {
    Vec3::new(-v.y, v.x, 0.0)
}

/// Whether every check of [`check_setpoint`] passes, in one branch (the
/// replay asks for every sample): v × 0 is ±0 for a finite v and NaN for an
/// infinite or NaN one, so the sum is 0 exactly when every field is finite.
#[inline]
fn passes_every_check(cable: &Catenary, sp: &CatenarySetpoint) -> bool {
    let (p, v, a) = (&sp.lowest_point, &sp.velocity, &sp.acceleration);
    let fields = [p.x, p.y, p.z, v.x, v.y, v.z, a.x, a.y, a.z, sp.yaw, sp.yaw_rate, sp.yaw_accel, sp.half_span, sp.half_span_rate, sp.half_span_accel];
    let probe: f64 = fields.iter().chain([&cable.length, &cable.mass]).map(|x| x * 0.0).sum();
    probe == 0.0 && cable.length > 0.0 && cable.mass >= 0.0 && sp.half_span > 0.0 && 2.0 * sp.half_span < cable.length
}

fn check_finite(sp: &CatenarySetpoint) -> Result<(), CatenaryError> {
    let vectors = [(&sp.lowest_point, "lowest point"), (&sp.velocity, "lowest-point velocity"), (&sp.acceleration, "lowest-point acceleration")];
    for (v, field) in vectors {
        if !v.iter().all(|c| c.is_finite()) {
            return Err(CatenaryError::NonFinite { field });
        }
    }
    let scalars = [(sp.yaw, "yaw"), (sp.yaw_rate, "yaw rate"), (sp.yaw_accel, "yaw acceleration")];
    for (x, field) in scalars {
        if !x.is_finite() {
            return Err(CatenaryError::NonFinite { field });
        }
    }
    Ok(())
}
