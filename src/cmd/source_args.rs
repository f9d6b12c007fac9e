//! Where a flight comes from and how it is replayed: the flag group that
//! `replay` and `regress` share, turned into the library's
//! [`replay::Overrides`] (the log's metadata < the configuration file < these
//! flags; the layering below the flags is `replay::Flight::open`'s).

use std::path::Path;

use analysis::{StatsSink, Window};
use anyhow::{Result, bail};
use catenary::EstimatorKind;
use clap::{Args, ValueEnum};
use replay::{Overrides, ReferenceSource, StampChoice, UncertaintyParams};

use crate::cmd::load_args;
use crate::cmd::numbers;
use crate::cmd::pose_args::PoseArgs;
use crate::config::{FileConfig, FlightArgs};

/// The cable model of the estimator.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EstimatorArg {
    /// Exact catenary between ends at any heights.
    #[default]
    General,
    /// The paper's equal-altitude model.
    Paper,
}

/// Which stamps the poses and setpoints are replayed on.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StampsArg {
    /// Per stream: the header stamps, unless its first messages' header stamps do not advance
    /// (zero, or the one before) while their log times do; then its log times, with a warning.
    #[default]
    Auto,
    /// The header stamps.
    Header,
    /// The log times (the container's record time).
    Log,
}

impl From<StampsArg> for StampChoice {
    fn from(s: StampsArg) -> Self {
        match s {
            StampsArg::Auto => StampChoice::Auto,
            StampsArg::Header => StampChoice::Header,
            StampsArg::Log => StampChoice::Log,
        }
    }
}

impl From<EstimatorArg> for EstimatorKind {
    fn from(e: EstimatorArg) -> Self {
        match e {
            EstimatorArg::General => EstimatorKind::General,
            EstimatorArg::Paper => EstimatorKind::Paper,
        }
    }
}

/// Where the flight comes from and how it is replayed (shared with `regress`).
#[derive(Args, Debug, Clone)]
pub struct SourceArgs {
    /// Reference: `log` (the log's /catenary/setpoint), a built-in scenario (flower, line, umbrella, transport, hover) or a CSV file `t,x,y,z,yaw,s`.
    #[arg(long, value_name = "log|NAME|FILE.csv", default_value = "log")]
    pub reference: String,
    /// Cable model of the estimator [default: the log's (metadata `estimator`), else general].
    #[arg(long, value_enum)]
    pub estimator: Option<EstimatorArg>,
    /// Cut-off of the controller's velocity low-pass, Hz [default: the log's `velocity_filter_hz`, else 15].
    #[arg(long, value_name = "HZ", value_parser = numbers::positive)]
    pub velocity_cutoff: Option<f64>,
    #[command(flatten)]
    pub poses: PoseArgs,
    /// Largest gap between the B samples around an A stamp, seconds [default: the log's `max_gap_s`, else 0.05].
    #[arg(long, value_name = "S", value_parser = numbers::seconds)]
    pub max_gap: Option<f64>,
    /// Stamps of A's and B's poses and the setpoints: their headers', their log times (the container's
    /// record time), or per stream the log times when the header stamps do not advance.
    #[arg(long, value_enum, default_value_t = StampsArg::Auto)]
    pub stamps: StampsArg,
    /// Reference time origin, ns [default: the log's `epoch_ns` (simulated flights), else the stamp of A's first pose].
    #[arg(long, value_name = "NS")]
    pub t0: Option<i64>,
    /// Mocap noise σ per axis of both quadrotors, metres [default: the log's `mocap_sigma_m`, else measured from the pose streams].
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub mocap_sigma: Option<f64>,
    /// Cable-length tolerance σ, metres, propagated to the lowest point [default: the log's `cable_length_sigma_m`, else 0.005].
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub cable_length_sigma: Option<f64>,
    /// Flag the samples whose predicted σ of the lowest point exceeds this, metres.
    #[arg(long, value_name = "M", default_value_t = analysis::DEFAULT_TRUST_THRESHOLD_M, allow_negative_numbers = true)]
    pub trust_threshold: f64,
    /// A load on the cable: its mass in kg (the loaded estimator for the lowest point), or `auto`
    /// to find it from the logged mocap and controls [default: the log's `load_mass`, hung between
    /// its `hook_time` and `release_time`].
    #[arg(long, value_name = "KG|auto", allow_hyphen_values = true)]
    pub load: Option<String>,
    /// How the load hangs: `sliding` (at the lowest point) or `fixed:L1` (L1 metres along the cable from A).
    #[arg(long, value_name = "sliding|fixed:L1")]
    pub hook: Option<String>,
    #[command(flatten)]
    pub flight: FlightArgs,
}

/// A metres flag that must be finite and ≥ 0, or one line naming it.
fn check_metres(flag: &str, v: f64) -> Result<f64> {
    if !(v.is_finite() && v >= 0.0) {
        bail!("{flag} {v}: must be a finite number of metres ≥ 0");
    }
    Ok(v)
}

impl SourceArgs {
    /// The uncertainty flags, checked: (mocap σ, cable-length σ), metres, each if given.
    pub fn uncertainty(&self) -> Result<(Option<f64>, Option<f64>)> {
        let mocap = self.mocap_sigma.map(|v| check_metres("--mocap-sigma", v)).transpose()?;
        let length = self.cable_length_sigma.map(|v| check_metres("--cable-length-sigma", v)).transpose()?;
        check_metres("--trust-threshold", self.trust_threshold)?;
        UncertaintyParams::new(mocap, length.unwrap_or(replay::uncertainty::DEFAULT_CABLE_LENGTH_SIGMA_M))?;
        Ok((mocap, length))
    }

    /// The statistics sink over `window`, flagging above `--trust-threshold`.
    pub fn stats_sink(&self, window: Window) -> Result<StatsSink> {
        Ok(StatsSink::new(window).with_trust_threshold(check_metres("--trust-threshold", self.trust_threshold)?)?)
    }
}

impl SourceArgs {
    /// The library's overrides: these flags over `file` (what
    /// [`analysis::replay_flight::open`] lays for `replay`).
    pub fn overrides(&self, file: &FileConfig) -> Result<Overrides> {
        let flags = Overrides { topics: self.poses.apply(file.topic_map()), ..self.flags()? };
        Ok(file.under(flags))
    }

    /// These flags alone, as the library's overrides (topics: the default map's).
    pub fn flags(&self) -> Result<Overrides> {
        let mut o = crate::config::overrides(&self.flight);
        o.topics = self.poses.apply(record::TopicMap::default());
        o.estimator = self.estimator.map(Into::into);
        o.velocity_cutoff_hz = self.velocity_cutoff;
        o.t0_ns = self.t0;
        o.max_gap_s = self.max_gap;
        o.stamps = self.stamps.into();
        o.reference = reference_source(&self.reference)?;
        (o.mocap_sigma_m, o.cable_length_sigma_m) = self.uncertainty()?;
        o.load = load_args::load_choice(self.load.as_deref())?;
        o.hook = self.hook.as_deref().map(load_args::parse_hook_text).transpose()?;
        Ok(o)
    }
}

/// `log`, a built-in scenario name, or a CSV file.
pub fn reference_source(name: &str) -> Result<ReferenceSource> {
    if name == "log" {
        return Ok(ReferenceSource::Logged);
    }
    if datasets::BUILTIN_NAMES.contains(&name) {
        return Ok(ReferenceSource::Trajectory(datasets::builtin(name)?));
    }
    let path = Path::new(name);
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")) || path.is_file() {
        return Ok(ReferenceSource::Trajectory(Box::new(datasets::CsvReference::from_path(path)?)));
    }
    bail!("--reference {name}: not `log`, a built-in scenario ({}) or a .csv file", datasets::BUILTIN_NAMES.join(", "))
}
