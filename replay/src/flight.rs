//! One flight opened for replay with the CLI's defaults: the policy that
//! turns a log's metadata and a caller's [`Overrides`] into a
//! [`ReplayConfig`], so that a library user replays a flight exactly as
//! `catbench replay` does.
//!
//! Precedence, lowest first: the defaults (the paper's gains, the general
//! estimator, a 15 Hz velocity low-pass, t0 at A's first pose, no load),
//! then the log's `catbench` metadata (cable, masses, gains, `estimator`,
//! `velocity_filter_hz`, `epoch_ns`, `load_mass` hung between `hook_time`
//! and `release_time`), then the overrides. A cable length must come from
//! one of them.
//!
//! ```no_run
//! use replay::{Flight, Overrides, Sink};
//! # fn frames_of(mut sink: impl Sink) -> Result<(), replay::FlightError> {
//! let input = record::FlightInput::Log("flight.mcap".into());
//! let mut flight = Flight::open(&input, Overrides::default())?;
//! let summary = flight.run(&mut sink, &mut |_, _| std::ops::ControlFlow::Continue(()))?;
//! println!("{} frames", summary.frames);
//! # Ok(()) }
//! ```

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use catenary::{Catenary, CatenaryError, Compact, EstimatorKind, G, Gains, Hook, Load, Vec3};
use record::params::{LoggedLoad, MetadataError, ReplaySettings};
use record::{FlightInput, Params, TopicMap};

use crate::associate::AssociationConfig;
use crate::load::LoadSetting;
use crate::reference::ReferenceSource;
use crate::run::{ReplayConfig, ReplayError, RunSummary, run};
use crate::skip::SkipReason;
use crate::stamps::StampChoice;
use crate::step::StepParams;
use crate::uncertainty::UncertaintyParams;
use crate::{LogSource, Sink, SourceError};

/// The largest gap between the B samples around an A stamp when none is
/// given, seconds.
pub const DEFAULT_MAX_GAP_S: f64 = 0.05;

/// What a caller sets over the log's own values; `None` (and
/// `Overrides::default()`): the log's value, else the default.
#[derive(Debug, Default)]
pub struct Overrides {
    /// Which topics hold A's and B's poses (foreign bags).
    pub topics: TopicMap,
    /// Cable length ℓ, metres.
    pub cable_length_m: Option<f64>,
    /// Cable mass, kilograms.
    pub cable_mass_kg: Option<f64>,
    /// Mass of each quadrotor, kilograms.
    pub quad_mass_kg: Option<f64>,
    pub gains: GainOverrides,
    pub estimator: Option<EstimatorKind>,
    /// Cut-off of the controller's velocity low-pass, Hz.
    pub velocity_cutoff_hz: Option<f64>,
    /// Reference time origin, ns.
    pub t0_ns: Option<i64>,
    /// Largest gap between the B samples around an A stamp, seconds.
    pub max_gap_s: Option<f64>,
    /// The reference tracked (default: the log's own setpoints).
    pub reference: ReferenceSource,
    /// σ of every mocap axis, metres (else the log's `mocap_sigma_m`, else measured).
    pub mocap_sigma_m: Option<f64>,
    /// σ of the cable length, metres (else the log's `cable_length_sigma_m`, else
    /// [`crate::uncertainty::DEFAULT_CABLE_LENGTH_SIGMA_M`]).
    pub cable_length_sigma_m: Option<f64>,
    /// The load on the cable.
    pub load: LoadChoice,
    /// How the load hangs (default: a sliding hook).
    pub hook: Option<Hook>,
    /// Header stamps or log times (default: auto, per stream).
    pub stamps: StampChoice,
}

/// Gains laid over the log's (or the paper's) gains, field by field.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GainOverrides {
    /// K_p, N/m.
    pub kp: Option<Vec3>,
    /// K_v, N·s/m.
    pub kv: Option<Vec3>,
    /// K_R, N·m/rad.
    pub kr: Option<Vec3>,
    /// K_Ω, N·m·s/rad.
    pub komega: Option<Vec3>,
    /// Inertia diagonal, kg·m².
    pub inertia: Option<Vec3>,
    /// Thrust limit per quadrotor, N.
    pub max_thrust: Option<f64>,
    /// Largest tilt of the thrust from vertical, rad.
    pub max_tilt: Option<f64>,
    pub tension_compensation: Option<bool>,
}

impl GainOverrides {
    /// `over` wins field by field.
    pub fn or(self, under: GainOverrides) -> GainOverrides {
        GainOverrides {
            kp: self.kp.or(under.kp),
            kv: self.kv.or(under.kv),
            kr: self.kr.or(under.kr),
            komega: self.komega.or(under.komega),
            inertia: self.inertia.or(under.inertia),
            max_thrust: self.max_thrust.or(under.max_thrust),
            max_tilt: self.max_tilt.or(under.max_tilt),
            tension_compensation: self.tension_compensation.or(under.tension_compensation),
        }
    }

    /// Lay these over `g`, field by field.
    pub fn apply(&self, g: &mut Gains) {
        let pick = |v: Option<Vec3>, cur: Vec3| v.unwrap_or(cur);
        g.kp = pick(self.kp, g.kp);
        g.kv = pick(self.kv, g.kv);
        g.kr = pick(self.kr, g.kr);
        g.komega = pick(self.komega, g.komega);
        g.inertia = pick(self.inertia, g.inertia);
        g.max_thrust = self.max_thrust.unwrap_or(g.max_thrust);
        g.max_tilt = self.max_tilt.unwrap_or(g.max_tilt);
        g.tension_compensation = self.tension_compensation.unwrap_or(g.tension_compensation);
    }
}

/// The load asked for.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub enum LoadChoice {
    /// The log's `load_mass` (in its `hook_time`–`release_time` window), if any.
    #[default]
    FromLog,
    /// A known mass, kg, hung in the log's window if it has one.
    Mass(f64),
    /// Found from the force balance of the logged controls.
    Auto,
}

/// Why a flight cannot be replayed. Each names the log or the flag.
#[derive(Debug, thiserror::Error)]
pub enum FlightError {
    #[error(transparent)]
    Source(#[from] SourceError),
    #[error(transparent)]
    Replay(#[from] ReplayError),
    #[error("{}: no cable length in the log's metadata or the configuration: give --cable-length M", log.display())]
    NoCableLength { log: PathBuf },
    #[error("{}: {what}", log.display())]
    Params {
        log: PathBuf,
        what: &'static str,
        #[source]
        source: CatenaryError,
    },
    #[error("{}: gains: {reason}", log.display())]
    Gains { log: PathBuf, reason: String },
    #[error("{flag}: {reason}")]
    Flag { flag: &'static str, reason: String },
    #[error(transparent)]
    Metadata(#[from] MetadataError),
    #[error("--hook needs a load: give --load KG|auto (the log has no load_mass)")]
    HookWithoutLoad,
    #[error("--hook fixed:{}: the hook must be on the cable, at an arc length in (0, {}) m from A", Compact(*arc_length), Compact(*length))]
    HookOffCable { arc_length: f64, length: f64 },
    #[error(
        "--load {}: the quadrotors cannot lift it (two of {} kg with {:.3} N of thrust each hold up at most {:.3} kg besides the cable)",
        Compact(*mass),
        Compact(*quad_mass),
        Compact(*max_thrust),
        Compact(*max)
    )]
    TooHeavy { mass: f64, quad_mass: f64, max_thrust: f64, max: f64 },
    #[error("{}: no /catenary/setpoint in the log: give --reference NAME|FILE.csv", log.display())]
    NoSetpoint { log: PathBuf },
    #[error("{}: no sample could be replayed ({why})", log.display())]
    NoFrames { log: PathBuf, why: String },
    #[error(
        "{}: --load auto needs the logged controller outputs (/cf_a/control and /cf_b/control: the thrusts), and this flight has none",
        log.display()
    )]
    NoControls { log: PathBuf },
}

/// A flight opened for replay.
pub struct Flight {
    /// The log or bag, as a source of events.
    pub source: LogSource,
    /// The log's own metadata (as read, before any override).
    pub meta: Params,
    /// What the replay runs with, every layer resolved.
    pub config: ReplayConfig,
    log: PathBuf,
}

impl Flight {
    /// Open `input`, read its metadata, and resolve the replay's
    /// configuration: defaults < metadata < `overrides`.
    pub fn open(input: &FlightInput, overrides: Overrides) -> Result<Flight, FlightError> {
        let log = input.path().to_path_buf();
        let source = LogSource::open_input(input, overrides.topics.clone())?.with_stamps(overrides.stamps);
        let meta = source.params()?;
        let config = resolve(&meta, overrides, &log)?;
        Ok(Flight { source, meta, config, log })
    }

    /// The log's path (the first file of a trajectory pair).
    pub fn log(&self) -> &Path {
        &self.log
    }

    /// Replay the flight into `sinks` (see [`run`]); a run that gave up
    /// more than 1 % of A's samples warns with why ([`crate::given_up`]),
    /// and a run that made no frame is an error naming why.
    pub fn run<S: Sink + ?Sized>(&mut self, sinks: &mut S, progress: &mut dyn FnMut(u64, Option<u64>) -> ControlFlow<()>) -> Result<RunSummary, FlightError> {
        let summary = run(&mut self.source, &self.config, sinks, progress)?;
        if let Some(w) = crate::given_up::warning(&summary, &self.config) {
            tracing::warn!("{}: {w}", self.log.display());
        }
        self.check_frames(&summary)?;
        Ok(summary)
    }

    /// A replay with no frame is bad input: say why (no setpoints, which skips).
    pub fn check_frames(&self, summary: &RunSummary) -> Result<(), FlightError> {
        if summary.frames > 0 {
            return Ok(());
        }
        let log = self.log.clone();
        if matches!(self.config.reference, ReferenceSource::Logged) && summary.counts.get(SkipReason::NoSetpoint) > 0 {
            return Err(FlightError::NoSetpoint { log });
        }
        let why: Vec<String> = summary.counts.nonzero().map(|(r, n)| format!("{n} {r}")).collect();
        let why = if why.is_empty() { "no mocap samples".into() } else { why.join(", ") };
        Err(FlightError::NoFrames { log, why })
    }

    /// `--load auto` found nothing to balance: the flight has no logged controls.
    pub fn check_auto_load(&self, estimates: u64) -> Result<(), FlightError> {
        match self.config.load {
            LoadSetting::Auto { .. } if estimates == 0 => Err(FlightError::NoControls { log: self.log.clone() }),
            _ => Ok(()),
        }
    }

    /// The log's metadata with the resolved cable and gains: what a log of
    /// this replay (`--mcap`) records.
    pub fn output_params(&self) -> Params {
        let mut p = self.meta.clone();
        let step = &self.config.step;
        p.cable_length = Some(step.cable.length);
        p.cable_mass = Some(step.cable.mass);
        p.quad_mass = Some(step.gains.quad_mass);
        p.gains = Some(step.gains);
        p.catbench_version = Some(env!("CARGO_PKG_VERSION").into());
        p
    }
}

/// Every layer resolved into the replay's configuration.
pub fn resolve(meta: &Params, o: Overrides, log: &Path) -> Result<ReplayConfig, FlightError> {
    let (cable, gains) = cable_and_gains(meta, &o, log)?;
    let logged = ReplaySettings::read(meta)?;
    let estimator = o.estimator.or(logged.estimator).unwrap_or(EstimatorKind::General);
    let velocity_cutoff_hz = o.velocity_cutoff_hz.or(logged.velocity_filter_hz).unwrap_or(crate::velocity::DEFAULT_CUTOFF_HZ);
    let t0_ns = o.t0_ns.or(logged.epoch_ns);
    let max_gap_ns = (o.max_gap_s.or(logged.max_gap_s).unwrap_or(DEFAULT_MAX_GAP_S) * 1e9).round() as i64;
    let association = AssociationConfig { max_gap_ns, horizon_ns: AssociationConfig::default().horizon_ns.max(20 * max_gap_ns) };
    let load = load_setting(o.load, o.hook, &LoggedLoad::read(meta)?, &cable, &gains)?;
    let uncertainty = uncertainty(&o, &logged, log)?;
    let step = StepParams { cable, gains, estimator, uncertainty };
    Ok(ReplayConfig { step, association, reference: o.reference, t0_ns, velocity_cutoff_hz, load })
}

/// The noise the step propagates: overrides < metadata (`mocap_sigma_m`,
/// `cable_length_sigma_m`, which a live log records) < defaults, checked.
fn uncertainty(o: &Overrides, logged: &ReplaySettings, log: &Path) -> Result<UncertaintyParams, FlightError> {
    let mocap = o.mocap_sigma_m.or(logged.mocap_sigma_m);
    let length = o.cable_length_sigma_m.or(logged.cable_length_sigma_m).unwrap_or(crate::uncertainty::DEFAULT_CABLE_LENGTH_SIGMA_M);
    UncertaintyParams::new(mocap, length).map_err(|source| FlightError::Params { log: log.to_path_buf(), what: "uncertainty", source })
}

/// The cable and the gains: metadata < overrides, checked.
pub fn cable_and_gains(meta: &Params, o: &Overrides, log: &Path) -> Result<(Catenary, Gains), FlightError> {
    let Some(length) = o.cable_length_m.or(meta.cable_length) else {
        return Err(FlightError::NoCableLength { log: log.to_path_buf() });
    };
    let mass = o.cable_mass_kg.or(meta.cable_mass).unwrap_or_else(|| {
        tracing::warn!("{}: no cable mass given: using 0 kg (no cable force); give --cable-mass KG", log.display());
        0.0
    });
    let cable = Catenary { length, mass };
    cable.validate().map_err(|source| FlightError::Params { log: log.to_path_buf(), what: "cable", source })?;
    let mut gains = meta.gains.unwrap_or_else(|| {
        tracing::info!("{}: no gains in the log: using the paper's defaults", log.display());
        Gains::paper_defaults()
    });
    if let Some(m) = o.quad_mass_kg.or(meta.quad_mass) {
        gains.quad_mass = m;
    }
    o.gains.apply(&mut gains);
    check_gains(&gains).map_err(|reason| FlightError::Gains { log: log.to_path_buf(), reason })?;
    Ok((cable, gains))
}

/// Gains a controller can fly: finite, non-negative gains and inertia, a
/// positive mass and thrust limit, a tilt bound in (0, π/2].
pub fn check_gains(g: &Gains) -> Result<(), String> {
    let vectors = [("kp", g.kp), ("kv", g.kv), ("kr", g.kr), ("komega", g.komega), ("inertia", g.inertia)];
    for (name, v) in vectors {
        if !v.iter().all(|x| x.is_finite() && *x >= 0.0) {
            return Err(format!("{name} must be finite and ≥ 0, got [{}, {}, {}]", Compact(v.x), Compact(v.y), Compact(v.z)));
        }
    }
    if !(g.quad_mass.is_finite() && g.quad_mass > 0.0) {
        return Err(format!("quad mass must be positive, got {} kg", Compact(g.quad_mass)));
    }
    if !(g.max_thrust.is_finite() && g.max_thrust > 0.0) {
        return Err(format!("max_thrust must be positive, got {} N", Compact(g.max_thrust)));
    }
    if !(g.max_tilt > 0.0 && g.max_tilt <= std::f64::consts::FRAC_PI_2) {
        return Err(format!("max_tilt must be in (0, π/2] rad, got {} rad", Compact(g.max_tilt)));
    }
    Ok(())
}

/// The heaviest load (kg) two quadrotors of `gains` can hold up with `cable`
/// at full thrust: `2 f_max / g − 2 m − m_cable`.
pub fn liftable_kg(gains: &Gains, cable: &Catenary) -> f64 {
    2.0 * gains.max_thrust / G - 2.0 * gains.quad_mass - cable.mass
}

/// Refuse a load the quadrotors cannot hold up, or a hook off the cable.
pub fn check_load(load: &Load, gains: &Gains, cable: &Catenary) -> Result<(), FlightError> {
    if let Hook::Fixed { arc_length } = load.hook
        && !(arc_length.is_finite() && arc_length > 0.0 && arc_length < cable.length)
    {
        return Err(FlightError::HookOffCable { arc_length, length: cable.length });
    }
    if !(load.mass.is_finite() && load.mass >= 0.0) {
        return Err(FlightError::Flag { flag: "--load", reason: format!("{}: the load's mass must be a non-negative number of kilograms", load.mass) });
    }
    let max = liftable_kg(gains, cable);
    if load.mass > max {
        return Err(FlightError::TooHeavy { mass: load.mass, quad_mass: gains.quad_mass, max_thrust: gains.max_thrust, max: max.max(0.0) });
    }
    Ok(())
}

/// The load setting: the choice against the log's metadata. A known load
/// hangs in the log's window when the log has one, else over the whole
/// flight; the re-run controller models it if the log says its controller
/// did (`load_known_to_controller`).
fn load_setting(choice: LoadChoice, hook: Option<Hook>, logged: &LoggedLoad, cable: &Catenary, gains: &Gains) -> Result<LoadSetting, FlightError> {
    let given_hook = hook.is_some();
    let hook = hook.or(logged.hook).unwrap_or(Hook::Sliding);
    let mass = match choice {
        LoadChoice::Auto => {
            check_load(&Load { mass: 0.0, hook }, gains, cable)?;
            return Ok(LoadSetting::Auto { hook });
        }
        LoadChoice::Mass(kg) => Some(kg),
        LoadChoice::FromLog => logged.mass_kg,
    };
    let Some(mass) = mass else {
        if given_hook && hook != Hook::Sliding {
            return Err(FlightError::HookWithoutLoad);
        }
        return Ok(LoadSetting::None);
    };
    let load = Load { mass, hook };
    check_load(&load, gains, cable)?;
    let in_controller = logged.known_to_controller == Some(true);
    Ok(LoadSetting::Known { load, from_s: logged.hook_time_s, until_s: logged.release_time_s, in_controller })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meta() -> Params {
        Params { cable_length: Some(1.0), cable_mass: Some(0.01), quad_mass: Some(0.2), ..Default::default() }
    }

    #[test]
    fn overrides_win_over_the_metadata_which_wins_over_the_defaults() {
        let o = Overrides {
            cable_length_m: Some(2.0),
            quad_mass_kg: Some(0.3),
            gains: GainOverrides { kv: Some(Vec3::repeat(0.7)), ..Default::default() },
            ..Default::default()
        };
        let (cable, gains) = cable_and_gains(&meta(), &o, Path::new("x.mcap")).unwrap();
        assert_eq!(cable, Catenary { length: 2.0, mass: 0.01 });
        assert_eq!(gains.quad_mass, 0.3);
        assert_eq!(gains.kv, Vec3::repeat(0.7));
        assert_eq!(gains.kp, Gains::paper_defaults().kp);
    }

    #[test]
    fn the_metadata_chooses_estimator_cutoff_and_t0() {
        let mut m = meta();
        for (k, v) in [("estimator", "paper"), ("velocity_filter_hz", "9"), ("epoch_ns", "42")] {
            m.extra.insert(k.into(), v.into());
        }
        let c = resolve(&m, Overrides::default(), Path::new("x")).unwrap();
        assert_eq!((c.step.estimator, c.velocity_cutoff_hz, c.t0_ns), (EstimatorKind::Paper, 9.0, Some(42)));
        let o = Overrides { estimator: Some(EstimatorKind::General), velocity_cutoff_hz: Some(3.0), t0_ns: Some(7), ..Default::default() };
        let c = resolve(&m, o, Path::new("x")).unwrap();
        assert_eq!((c.step.estimator, c.velocity_cutoff_hz, c.t0_ns), (EstimatorKind::General, 3.0, Some(7)));
        let c = resolve(&meta(), Overrides::default(), Path::new("x")).unwrap();
        assert_eq!((c.step.estimator, c.velocity_cutoff_hz, c.t0_ns), (EstimatorKind::General, crate::velocity::DEFAULT_CUTOFF_HZ, None));
    }

    /// What a live log records (`record --ros2`) comes back in its replay; flags still win.
    #[test]
    fn the_metadata_gives_the_gap_the_sigmas_and_the_hook() {
        let mut m = meta();
        m.cable_length = Some(2.0);
        let keys = [("max_gap_s", "0.02"), ("mocap_sigma_m", "0.001"), ("cable_length_sigma_m", "0.01"), ("load_mass", "0.02"), ("load_hook", "fixed:0.9")];
        for (k, v) in keys {
            m.extra.insert(k.into(), v.into());
        }
        let c = resolve(&m, Overrides::default(), Path::new("x")).unwrap();
        assert_eq!(c.association.max_gap_ns, 20_000_000);
        assert_eq!(c.step.uncertainty, UncertaintyParams { mocap_sigma_m: Some(0.001), cable_length_sigma_m: 0.01 });
        let LoadSetting::Known { load, .. } = c.load else { panic!("{:?}", c.load) };
        assert_eq!(load, Load { mass: 0.02, hook: Hook::Fixed { arc_length: 0.9 } });
        let o =
            Overrides { max_gap_s: Some(0.1), mocap_sigma_m: Some(0.002), cable_length_sigma_m: Some(0.0), hook: Some(Hook::Sliding), ..Default::default() };
        let c = resolve(&m, o, Path::new("x")).unwrap();
        assert_eq!((c.association.max_gap_ns, c.step.uncertainty.mocap_sigma_m, c.step.uncertainty.cable_length_sigma_m), (100_000_000, Some(0.002), 0.0));
        assert!(matches!(c.load, LoadSetting::Known { load: Load { hook: Hook::Sliding, .. }, .. }));
        for (key, bad) in [("load_hook", "hanging"), ("mocap_sigma_m", "-1")] {
            let mut m = m.clone();
            m.extra.insert(key.into(), bad.into());
            let e = resolve(&m, Overrides::default(), Path::new("x")).unwrap_err();
            assert!(matches!(&e, FlightError::Metadata(m) if m.key == key), "{key}: {e}");
        }
    }

    #[test]
    fn no_cable_length_anywhere_asks_for_the_flag() {
        let e = resolve(&Params::default(), Overrides::default(), Path::new("bag.mcap")).unwrap_err().to_string();
        assert!(e.contains("--cable-length") && e.contains("bag.mcap"), "{e}");
    }

    #[test]
    fn the_logs_load_hangs_in_its_window_and_bad_loads_are_refused() {
        let mut m = meta();
        m.cable_length = Some(2.0);
        for (k, v) in [("load_mass", "0.03"), ("hook_time", "4"), ("release_time", "9.5")] {
            m.extra.insert(k.into(), v.into());
        }
        let c = resolve(&m, Overrides::default(), Path::new("x")).unwrap();
        let LoadSetting::Known { load, from_s, until_s, in_controller } = c.load else { panic!("{:?}", c.load) };
        assert_eq!((load.mass, from_s, until_s, in_controller), (0.03, Some(4.0), Some(9.5), false));
        let heavy = Overrides { load: LoadChoice::Mass(5.0), ..Default::default() };
        assert!(matches!(resolve(&m, heavy, Path::new("x")), Err(FlightError::TooHeavy { .. })));
        let off = Overrides { hook: Some(Hook::Fixed { arc_length: 2.5 }), ..Default::default() };
        assert!(matches!(resolve(&m, off, Path::new("x")), Err(FlightError::HookOffCable { .. })));
        let fixed = Overrides { hook: Some(Hook::Fixed { arc_length: 0.5 }), ..Default::default() };
        assert!(matches!(resolve(&meta(), fixed, Path::new("x")), Err(FlightError::HookWithoutLoad)));
        m.extra.insert("load_mass".into(), "heavy".into());
        assert!(matches!(resolve(&m, Overrides::default(), Path::new("x")), Err(FlightError::Metadata(MetadataError { key: "load_mass", .. }))));
    }
}
