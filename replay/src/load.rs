//! The load on the cable in a replay: a known one (`--load KG`, or the
//! log's `load_mass`), or one found from the quadrotors alone (`--load auto`).
//!
//! **Known**: the load hangs on the cable (a sliding or fixed hook) from
//! `from_s` to `until_s` (flight times; the log's `hook_time` and
//! `release_time` when it has them, else the whole flight), and the step
//! estimates the lowest point with the loaded catenary.
//!
//! **Auto** (no cable sensing): the vertical force balance of both
//! quadrotors. Each is pushed by its thrust f along its body z-axis R e₃, pulled
//! by gravity and by the cable, so the cable's vertical pull on the two
//! together is `Σᵢ [m (z̈ᵢ + g) − fᵢ (Rᵢ e₃)_z]`, and the cable and load weigh
//! its opposite:
//!
//! `m̂_load g = Σᵢ [fᵢ (Rᵢ e₃)_z − m (z̈ᵢ + g)] − m_cable g`.
//!
//! f is the logged thrust that acts at the sample (the previous sample's
//! command: it reaches the motors after the mocap latency), R the mocap
//! attitude, z̈ the mocap acceleration. Double-differentiated mocap is noise,
//! so every term goes through the same critically damped second-order
//! low-pass (two first-order stages of time constant τ): with stages x₁, x₂
//! on z, `LP(z̈) = (z − 2x₁ + x₂)/τ²` exactly (in continuous time), with no
//! differentiation at all. The filter delays the estimate by its group delay
//! 2τ, which the reported hook and release times take back.
//!
//! The hook detector has hysteresis: hooked once m̂ stays above
//! [`HOOK_ON_KG`] for [`HOLD_S`], released once it stays below
//! [`HOOK_OFF_KG`] as long. The hook time is the last time before that when
//! m̂ was at or below [`HOOK_START_KG`] (the rise began), the release time
//! the first time after it that m̂ is back there, both less 2τ. The mass is
//! the mean (and σ) of m̂ over the hooked frames at least [`SETTLE_S`] from
//! either end.

use catenary::{
    Catenary, CatenaryError, CatenarySetpoint, Estimate, EstimatorKind, G, Hook, Load, QuadSetpoint, Vec3, estimate_into, estimate_loaded, map_setpoint,
    map_setpoint_loaded,
};
use nalgebra::UnitQuaternion;

/// What the replay knows about a load.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum LoadSetting {
    /// No load (the unloaded estimator).
    #[default]
    None,
    /// A known load, on the cable from `from_s` to `until_s` (seconds from
    /// the first pose; `None`: from the start, to the end); `in_controller`: the
    /// flight's controller modelled it (the log's `load_known_to_controller`),
    /// so the re-run controller does too.
    Known { load: Load, from_s: Option<f64>, until_s: Option<f64>, in_controller: bool },
    /// Found from the force balance (needs the logged controls).
    Auto { hook: Hook },
}

impl LoadSetting {
    /// Whether a load was asked for at all.
    pub fn is_some(&self) -> bool {
        !matches!(self, LoadSetting::None)
    }
}

/// The load at one frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameLoad {
    /// The load the step hung on the cable, kg (0: none).
    pub mass_kg: f64,
    /// Found from the force balance (`--load auto`), not given.
    pub auto: bool,
    pub hook: Option<Hook>,
    /// `--load auto`: the force-balance estimate of the load, kg (`None`:
    /// not yet settled, or no logged controls at this sample).
    pub estimate_kg: Option<f64>,
    /// `--load auto`: the detector calls the load hooked.
    pub hooked: bool,
    /// Where the load hangs, metres (the loaded estimate's hook).
    pub hook_point: Option<Vec3>,
    /// The cable the step hung the load on (the replay's), so that a sink
    /// draws the very loaded cable the estimate solved (`crate::cable`).
    pub cable: Option<Catenary>,
    /// The re-run controller models the load (its cable term and mapping).
    pub in_controller: bool,
    /// `--load auto`: the hook and release times found so far (flight
    /// times, s; the last frame has the final ones).
    pub hooked_at: Option<f64>,
    pub released_at: Option<f64>,
}

/// Time constant of each of the two low-pass stages, seconds.
pub const TAU_S: f64 = 0.1;
/// Hooked once the estimate stays above this, kg …
pub const HOOK_ON_KG: f64 = 0.008;
/// … released once it stays below this, kg …
pub const HOOK_OFF_KG: f64 = 0.004;
/// … for this long, seconds.
pub const HOLD_S: f64 = 0.25;
/// The rise (or the fall) of the load starts (ends) at this estimate, kg.
pub const HOOK_START_KG: f64 = 0.002;
/// Frames this close to the hook or release time are left out of the mass, seconds.
pub const SETTLE_S: f64 = 1.0;
/// The estimate is reported once the filters have run this long, seconds.
const WARM_UP_S: f64 = 8.0 * TAU_S;

/// One first-order low-pass stage, exact for a held input.
#[derive(Debug, Clone, Copy)]
struct Stage(f64);

impl Stage {
    fn step(&mut self, input: f64, alpha: f64) -> f64 {
        self.0 += alpha * (input - self.0);
        self.0
    }
}

/// Two stages in cascade on one signal.
#[derive(Debug, Clone, Copy)]
struct Cascade([Stage; 2]);

impl Cascade {
    fn at(x: f64) -> Cascade {
        Cascade([Stage(x), Stage(x)])
    }
    /// Feed `x`; returns (x₁, x₂).
    fn step(&mut self, x: f64, alpha: f64) -> (f64, f64) {
        let x1 = self.0[0].step(x, alpha);
        let x2 = self.0[1].step(x1, alpha);
        (x1, x2)
    }
}

/// The force-balance estimator and the hook detector (sequential: one
/// sample after the other, in stamp order).
#[derive(Debug, Clone)]
pub struct LoadEstimator {
    cable: Catenary,
    quad_mass: f64,
    state: Option<State>,
    detector: Detector,
}

#[derive(Debug, Clone, Copy)]
struct State {
    t0: f64,
    last_t: f64,
    z: [Cascade; 2],
    lift: Cascade,
    /// Thrust along world z of each quadrotor from the last sample's command, N.
    lift_prev: f64,
}

impl LoadEstimator {
    pub fn new(cable: Catenary, quad_mass: f64) -> LoadEstimator {
        LoadEstimator { cable, quad_mass, state: None, detector: Detector::default() }
    }

    /// Take the sample at flight time `t` (s): positions (m), attitudes and
    /// the thrusts (N) commanded at this sample (`None` without logged
    /// controls). Returns the estimate (kg) once the filters have settled.
    pub fn update(&mut self, t: f64, z: [f64; 2], attitude: [&UnitQuaternion<f64>; 2], thrust: Option<[f64; 2]>) -> Option<f64> {
        let thrust = thrust?;
        let lift_now: f64 = (0..2).map(|i| thrust[i] * (attitude[i] * Vec3::z()).z).sum();
        let st =
            self.state.get_or_insert(State { t0: t, last_t: t, z: [Cascade::at(z[0]), Cascade::at(z[1])], lift: Cascade::at(lift_now), lift_prev: lift_now });
        let dt = t - st.last_t;
        if dt < 0.0 {
            return None;
        }
        let alpha = 1.0 - (-dt / TAU_S).exp();
        let (_, lift) = st.lift.step(st.lift_prev, alpha);
        let mut accel = 0.0;
        for (i, zi) in z.iter().enumerate() {
            let (x1, x2) = st.z[i].step(*zi, alpha);
            accel += (zi - 2.0 * x1 + x2) / (TAU_S * TAU_S);
        }
        (st.last_t, st.lift_prev) = (t, lift_now);
        let m_hat = (lift - self.quad_mass * (accel + 2.0 * G)) / G - self.cable.mass;
        let settled = t - st.t0 >= WARM_UP_S;
        if settled {
            self.detector.push(t, m_hat);
        }
        settled.then_some(m_hat)
    }

    /// Whether the detector calls the load hooked now.
    pub fn hooked(&self) -> bool {
        self.detector.on
    }

    /// The hooked load, kg, for the step: the estimate while hooked, else 0.
    pub fn carried_kg(&self, estimate: Option<f64>) -> f64 {
        match estimate {
            Some(m) if self.detector.on => m.max(0.0),
            _ => 0.0,
        }
    }

    /// Hook and release times found so far (flight times, s, less the
    /// filter's delay): (hooked at, released at).
    pub fn events(&self) -> (Option<f64>, Option<f64>) {
        let delay = 2.0 * TAU_S;
        (self.detector.hooked_at.map(|t| t - delay), self.detector.released_at.map(|t| t - delay))
    }
}

/// Hysteresis on the estimate, with the times the load went on and off.
#[derive(Debug, Clone, Default)]
struct Detector {
    on: bool,
    /// Since when the estimate has been past the threshold to switch.
    pending_since: Option<f64>,
    /// The last time the estimate was at or below the start level (while off).
    last_low: Option<f64>,
    /// Waiting for the estimate to come back down after switching off.
    awaiting_low: bool,
    hooked_at: Option<f64>,
    released_at: Option<f64>,
}

impl Detector {
    fn push(&mut self, t: f64, m: f64) {
        if !self.on && m <= HOOK_START_KG {
            self.last_low = Some(t);
        }
        if self.awaiting_low && m <= HOOK_START_KG {
            self.released_at = Some(t);
            self.awaiting_low = false;
        }
        let past = if self.on { m < HOOK_OFF_KG } else { m > HOOK_ON_KG };
        if !past {
            self.pending_since = None;
            return;
        }
        let since = *self.pending_since.get_or_insert(t);
        if t - since < HOLD_S {
            return;
        }
        self.on = !self.on;
        self.pending_since = None;
        if self.on {
            self.hooked_at.get_or_insert(self.last_low.unwrap_or(since));
            self.awaiting_low = false;
        } else {
            self.awaiting_low = true;
        }
    }
}

/// The load the step hangs `t` seconds after the first pose, for a known setting.
pub fn known_at(setting: &LoadSetting, t: f64) -> Option<Load> {
    match setting {
        LoadSetting::Known { load, from_s, until_s, .. } => {
            let on = from_s.is_none_or(|f| t >= f) && until_s.is_none_or(|u| t < u);
            on.then_some(*load)
        }
        _ => None,
    }
}

/// What the sequential stage of the replay gives a frame at flight time `t`
/// (`since_first` seconds after the first sample): the known load then, or
/// the force-balance estimate (kg) and the detector's state.
pub fn frame_load(setting: &LoadSetting, estimator: Option<&mut LoadEstimator>, t: f64, since_first: f64, sample: &crate::Sample) -> Option<FrameLoad> {
    match setting {
        LoadSetting::None => None,
        LoadSetting::Known { load, in_controller, .. } => {
            let hung = known_at(setting, since_first);
            Some(FrameLoad { mass_kg: hung.map_or(0.0, |l| l.mass), hook: Some(load.hook), in_controller: *in_controller, ..FrameLoad::default() })
        }
        LoadSetting::Auto { hook } => {
            let est = estimator?;
            let (pa, pb) = (&sample.pose_a, &sample.pose_b);
            let thrust = sample.logged_control.as_ref().map(|c| [c[0].thrust, c[1].thrust]);
            let m = est.update(t, [pa.position.z, pb.position.z], [&pa.orientation, &pb.orientation], thrust);
            let (hooked_at, released_at) = est.events();
            Some(FrameLoad {
                mass_kg: est.carried_kg(m),
                auto: true,
                hook: Some(*hook),
                estimate_kg: m,
                hooked: est.hooked(),
                hook_point: None,
                cable: None,
                in_controller: false,
                hooked_at,
                released_at,
            })
        }
    }
}

/// The load the step hangs on the cable, if any.
fn hung(load: Option<&FrameLoad>) -> Option<Load> {
    load.filter(|l| l.mass_kg > 0.0).map(|l| Load { mass: l.mass_kg, hook: l.hook.unwrap_or(Hook::Sliding) })
}

/// The step's estimate with the frame's load, written into `out` (the
/// loaded cable's lowest point and forces when a load hangs); returns the
/// hook and the cable forces on A and B the re-run controller compensates
/// (the unloaded ones unless the controller models the load).
pub fn estimate_with(
    load: Option<&FrameLoad>,
    kind: EstimatorKind,
    cable: &Catenary,
    ends: [&Vec3; 2],
    out: &mut Estimate,
) -> Result<(Option<Vec3>, [Vec3; 2]), CatenaryError> {
    let [a, b] = ends;
    let Some(hung) = hung(load) else {
        estimate_into(kind, cable, a, b, out)?;
        return Ok((None, [out.force_a, out.force_b]));
    };
    let (e, shape) = estimate_loaded(kind, cable, &hung, a, b)?;
    let modelled = load.is_some_and(|l| l.in_controller);
    let forces = if modelled { [e.force_a, e.force_b] } else { [e.shape.force_a, e.shape.force_b] };
    *out = e;
    Ok((Some(shape.hook), forces))
}

/// The mapping the re-run controller uses: loaded when it models a load
/// that hangs, else the paper's.
pub fn map_with(load: Option<&FrameLoad>, cable: &Catenary, desired: &CatenarySetpoint) -> Result<(QuadSetpoint, QuadSetpoint), CatenaryError> {
    match mapped_load(load) {
        Some(l) => map_setpoint_loaded(cable, l.mass, desired),
        None => map_setpoint(cable, desired),
    }
}

/// Whether [`map_with`] maps `desired`, without the unloaded mapping (the
/// loaded one has failures of its own, so it is run).
pub fn check_with(load: Option<&FrameLoad>, cable: &Catenary, desired: &CatenarySetpoint) -> Result<(), CatenaryError> {
    match mapped_load(load) {
        Some(l) => map_setpoint_loaded(cable, l.mass, desired).map(|_| ()),
        None => catenary::check_setpoint(cable, desired),
    }
}

/// The load the controller's mapping models: one that hangs, if the
/// controller knows of it.
fn mapped_load(load: Option<&FrameLoad>) -> Option<Load> {
    hung(load).filter(|_| load.is_some_and(|f| f.in_controller))
}
