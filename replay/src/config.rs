//! The flight configuration file, `catbench.toml`, and how it layers:
//! lowest first, the log's `catbench` metadata record, then the file
//! (`--config FILE.toml`, or `catbench.toml` in the working directory when
//! none is named: [`FileConfig::discover`]), then the caller's own
//! [`Overrides`] (the CLI's flags, a Python call's arguments):
//! [`FileConfig::under`]. A cable length must come from one of them.
//!
//! ```toml
//! [cable]
//! length = 2.0        # m
//! mass = 0.0076       # kg
//! [masses]
//! quad = 0.132        # kg, each quadrotor
//! [gains]             # a number (all axes) or [x, y, z]
//! kp = 0.825          # N/m
//! kv = [0.594, 0.594, 0.594]  # N·s/m
//! max_thrust = 4.0    # N
//! max_tilt = 0.785    # rad, in (0, π/2]; default π/4 (45°)
//! tension_compensation = true
//! [topics]
//! pose_a = "/cf1/pose"
//! pose_b = "/cf2/pose"
//! ```

use std::path::{Path, PathBuf};

use catenary::Vec3;
use record::{Stream, TopicMap};
use serde::Deserialize;

use crate::flight::{Flight, FlightError, GainOverrides, Overrides};

/// Why a flight did not open: its configuration file, or the flight.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Flight(#[from] FlightError),
}

/// Open `input` as `catbench replay` does: `over` laid over the
/// configuration file (`config`, else `./catbench.toml` if present) and
/// the log's metadata. `topics` lays the caller's topic choices over the
/// file's `[topics]` (`|map| map` keeps the file's).
pub fn open(input: &record::FlightInput, config: Option<&Path>, topics: impl FnOnce(TopicMap) -> TopicMap, over: Overrides) -> Result<Flight, OpenError> {
    let (file, _) = FileConfig::discover(config)?;
    let over = Overrides { topics: topics(file.topic_map()), ..over };
    Ok(Flight::open(input, file.under(over))?)
}

/// A configuration file that cannot be read or parsed, naming the file.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("{}: {source}", file.display())]
    Read { file: PathBuf, source: std::io::Error },
    #[error("{}: {message}", file.display())]
    Parse { file: PathBuf, message: String },
}

/// The name looked for in the working directory when no `--config` is given.
pub const DEFAULT_CONFIG: &str = "catbench.toml";

/// The TOML file. Unknown keys are errors naming the key.
#[derive(Debug, Clone, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FileConfig {
    #[serde(default)]
    pub cable: CableConfig,
    #[serde(default)]
    pub masses: MassConfig,
    #[serde(default)]
    pub gains: GainsConfig,
    #[serde(default)]
    pub topics: TopicsConfig,
}

#[derive(Debug, Clone, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CableConfig {
    /// Cable length, m.
    pub length: Option<f64>,
    /// Cable mass, kg.
    pub mass: Option<f64>,
}

#[derive(Debug, Clone, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MassConfig {
    /// Mass of each quadrotor, kg.
    pub quad: Option<f64>,
}

/// A gain for every axis, or one per axis.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum Axes {
    All(f64),
    PerAxis([f64; 3]),
}

impl Axes {
    pub fn vector(self) -> Vec3 {
        match self {
            Axes::All(v) => Vec3::repeat(v),
            Axes::PerAxis([x, y, z]) => Vec3::new(x, y, z),
        }
    }
}

#[derive(Debug, Clone, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GainsConfig {
    /// K_p, N/m.
    pub kp: Option<Axes>,
    /// K_v, N·s/m.
    pub kv: Option<Axes>,
    /// K_R, N·m/rad.
    pub kr: Option<Axes>,
    /// K_Ω, N·m·s/rad.
    pub komega: Option<Axes>,
    /// Inertia diagonal, kg·m².
    pub inertia: Option<Axes>,
    /// Thrust limit per quadrotor, N.
    pub max_thrust: Option<f64>,
    /// Tilt limit, rad (`catenary::Gains::max_tilt`).
    pub max_tilt: Option<f64>,
    pub tension_compensation: Option<bool>,
}

#[derive(Debug, Clone, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TopicsConfig {
    pub pose_a: Option<String>,
    pub pose_b: Option<String>,
}

impl GainsConfig {
    /// The table as the library's gain overrides.
    pub fn overrides(&self) -> GainOverrides {
        GainOverrides {
            kp: self.kp.map(Axes::vector),
            kv: self.kv.map(Axes::vector),
            kr: self.kr.map(Axes::vector),
            komega: self.komega.map(Axes::vector),
            inertia: self.inertia.map(Axes::vector),
            max_thrust: self.max_thrust,
            max_tilt: self.max_tilt,
            tension_compensation: self.tension_compensation,
        }
    }
}

impl FileConfig {
    /// Parse TOML text; `file` names the source in errors.
    pub fn parse(text: &str, file: &Path) -> Result<FileConfig, ConfigError> {
        toml::from_str(text).map_err(|e| ConfigError::Parse { file: file.to_path_buf(), message: e.message().replace('\n', " ") })
    }

    /// Read and parse a TOML file.
    pub fn load(file: &Path) -> Result<FileConfig, ConfigError> {
        let text = std::fs::read_to_string(file).map_err(|source| ConfigError::Read { file: file.to_path_buf(), source })?;
        Self::parse(&text, file)
    }

    /// `--config FILE` if given, else `catbench.toml` in the working
    /// directory if it exists, else an empty configuration.
    pub fn discover(explicit: Option<&Path>) -> Result<(FileConfig, Option<PathBuf>), ConfigError> {
        match explicit {
            Some(p) => Ok((Self::load(p)?, Some(p.to_path_buf()))),
            None => {
                let p = PathBuf::from(DEFAULT_CONFIG);
                if p.is_file() { Ok((Self::load(&p)?, Some(p))) } else { Ok((FileConfig::default(), None)) }
            }
        }
    }

    /// The default topic map with the file's `[topics]`, for the caller's
    /// own choices to redirect further.
    pub fn topic_map(&self) -> TopicMap {
        let mut map = TopicMap::default();
        if let Some(t) = &self.topics.pose_a {
            map = map.with_topic(Stream::PoseA, t.clone());
        }
        if let Some(t) = &self.topics.pose_b {
            map = map.with_topic(Stream::PoseB, t.clone());
        }
        map
    }

    /// `over` laid over this file: the cable, the masses and each gain from
    /// the file where `over` gives none (the topics are `over`'s own: build
    /// them on [`FileConfig::topic_map`]).
    pub fn under(&self, over: Overrides) -> Overrides {
        Overrides {
            cable_length_m: over.cable_length_m.or(self.cable.length),
            cable_mass_kg: over.cable_mass_kg.or(self.cable.mass),
            quad_mass_kg: over.quad_mass_kg.or(self.masses.quad),
            gains: over.gains.or(self.gains.overrides()),
            ..over
        }
    }
}

impl GainsConfig {
    /// These gains over `under`, gain by gain.
    pub fn or(self, under: GainsConfig) -> GainsConfig {
        GainsConfig {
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
}
