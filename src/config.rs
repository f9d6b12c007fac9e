//! Flight configuration: the `catbench.toml` file, the flight flags, and how
//! they resolve with a log's metadata into the parameters of a replay.
//!
//! Precedence, lowest first: the log's `catbench` metadata record, then the
//! TOML file (`--config FILE.toml`, or `catbench.toml` in the working
//! directory when no `--config` is given), then the flags. A cable length
//! must come from one of them.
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

use anyhow::{Context, Result};
use catenary::Vec3;
use clap::Args;
use replay::{GainOverrides, Overrides};
use serde::Deserialize;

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
    pub fn parse(text: &str, file: &Path) -> Result<FileConfig> {
        toml::from_str(text).map_err(|e| anyhow::anyhow!("{}: {}", file.display(), e.message().replace('\n', " ")))
    }

    /// Read and parse a TOML file.
    pub fn load(file: &Path) -> Result<FileConfig> {
        let text = std::fs::read_to_string(file).with_context(|| format!("{}", file.display()))?;
        Self::parse(&text, file)
    }

    /// `--config FILE` if given, else `catbench.toml` in the working
    /// directory if it exists, else an empty configuration.
    pub fn discover(explicit: Option<&Path>) -> Result<(FileConfig, Option<PathBuf>)> {
        match explicit {
            Some(p) => Ok((Self::load(p)?, Some(p.to_path_buf()))),
            None => {
                let p = PathBuf::from(DEFAULT_CONFIG);
                if p.is_file() { Ok((Self::load(&p)?, Some(p))) } else { Ok((FileConfig::default(), None)) }
            }
        }
    }
}

/// The cable and quadrotor flags: `replay`, `regress` (through
/// [`FlightArgs`]) and `import` take them.
#[derive(Args, Debug, Clone, Default)]
pub struct MassArgs {
    /// Cable length ℓ, metres.
    #[arg(long, value_name = "M")]
    pub cable_length: Option<f64>,
    /// Cable mass, kilograms.
    #[arg(long, value_name = "KG")]
    pub cable_mass: Option<f64>,
    /// Mass of each quadrotor, kilograms.
    #[arg(long, value_name = "KG")]
    pub quad_mass: Option<f64>,
}

/// Flight-parameter flags shared by `replay` and `regress`; they win over the
/// TOML file and the log's metadata.
#[derive(Args, Debug, Clone, Default)]
pub struct FlightArgs {
    /// Flight configuration (TOML: [cable] [masses] [gains] [topics]); default ./catbench.toml if present.
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    #[command(flatten)]
    pub masses: MassArgs,
    /// Position gain K_p, N/m: one value or x,y,z.
    #[arg(long, value_name = "K", value_parser = parse_axes)]
    pub kp: Option<Vec3>,
    /// Velocity gain K_v, N·s/m: one value or x,y,z.
    #[arg(long, value_name = "K", value_parser = parse_axes)]
    pub kv: Option<Vec3>,
    /// Thrust limit per quadrotor, newtons.
    #[arg(long, value_name = "N")]
    pub max_thrust: Option<f64>,
    /// Turn the cable-force compensation of the controller off.
    #[arg(long)]
    pub no_tension_compensation: bool,
}

/// `0.8` or `0.8,0.8,1.2`.
pub fn parse_axes(s: &str) -> std::result::Result<Vec3, String> {
    let v: Vec<f64> = s.split(',').map(|p| p.trim().parse::<f64>()).collect::<std::result::Result<_, _>>().map_err(|e| format!("{s:?}: {e}"))?;
    match v.as_slice() {
        [x] => Ok(Vec3::repeat(*x)),
        [x, y, z] => Ok(Vec3::new(*x, *y, *z)),
        _ => Err(format!("{s:?}: give one value or three (x,y,z)")),
    }
}

/// The file and the flags as the library's overrides of a log's own
/// values (flags win over the file; `replay::Flight::open` lays both over
/// the log's metadata). Topics, reference and the rest are the caller's.
pub fn overrides(file: &FileConfig, flags: &FlightArgs) -> Overrides {
    let from_file = file.gains.overrides();
    let from_flags = GainOverrides {
        kp: flags.kp,
        kv: flags.kv,
        max_thrust: flags.max_thrust,
        tension_compensation: flags.no_tension_compensation.then_some(false),
        ..Default::default()
    };
    Overrides {
        cable_length_m: flags.masses.cable_length.or(file.cable.length),
        cable_mass_kg: flags.masses.cable_mass.or(file.cable.mass),
        quad_mass_kg: flags.masses.quad_mass.or(file.masses.quad),
        gains: from_flags.or(from_file),
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use catenary::{Catenary, Gains};

    fn file(text: &str) -> Result<FileConfig> {
        FileConfig::parse(text, Path::new("catbench.toml"))
    }

    /// The log's metadata < the file < the flags, as a replay resolves them.
    fn resolve(meta: &record::Params, file: &FileConfig, flags: &FlightArgs, log: &Path) -> Result<(Catenary, Gains)> {
        Ok(replay::flight::cable_and_gains(meta, &overrides(file, flags), log)?)
    }

    #[test]
    fn flags_win_over_the_file_which_wins_over_metadata() {
        let meta = record::Params { cable_length: Some(1.0), cable_mass: Some(0.01), quad_mass: Some(0.2), ..Default::default() };
        let f = file("[cable]\nlength = 1.5\n[masses]\nquad = 0.3\n[gains]\nkp = [1, 2, 3]\nkv = 0.5\n").unwrap();
        let flags = FlightArgs { masses: MassArgs { cable_length: Some(2.0), ..Default::default() }, kv: Some(Vec3::repeat(0.7)), ..Default::default() };
        let (cable, gains) = resolve(&meta, &f, &flags, Path::new("x.mcap")).unwrap();
        assert_eq!(cable, Catenary { length: 2.0, mass: 0.01 });
        assert_eq!(gains.quad_mass, 0.3);
        assert_eq!(gains.kp, Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(gains.kv, Vec3::repeat(0.7));
        assert_eq!(gains.kr, Gains::paper_defaults().kr);
    }

    #[test]
    fn metadata_gains_are_kept_when_nothing_overrides_them() {
        let mut g = Gains::paper_defaults();
        g.kp = Vec3::new(9.0, 8.0, 7.0);
        g.tension_compensation = false;
        let meta = record::Params { cable_length: Some(2.0), cable_mass: Some(0.0076), gains: Some(g), ..Default::default() };
        let (_, gains) = resolve(&meta, &FileConfig::default(), &FlightArgs::default(), Path::new("x.mcap")).unwrap();
        assert_eq!(gains, g);
    }

    #[test]
    fn the_tilt_limit_comes_from_the_file_in_radians() {
        let meta = record::Params { cable_length: Some(2.0), ..Default::default() };
        let r = resolve(&meta, &FileConfig::default(), &FlightArgs::default(), Path::new("x.mcap")).unwrap();
        assert_eq!(r.1.max_tilt, catenary::DEFAULT_MAX_TILT);
        let r = resolve(&meta, &file("[gains]\nmax_tilt = 0.5\n").unwrap(), &FlightArgs::default(), Path::new("x.mcap")).unwrap();
        assert_eq!(r.1.max_tilt, 0.5);
        // Degrees by mistake: one message naming the key and the unit.
        let e = resolve(&meta, &file("[gains]\nmax_tilt = 45\n").unwrap(), &FlightArgs::default(), Path::new("x.mcap")).unwrap_err();
        let msg = format!("{e:#}");
        assert!(msg.contains("max_tilt") && msg.contains("rad") && msg.contains("45"), "{msg}");
    }

    #[test]
    fn no_cable_length_anywhere_asks_for_the_flag() {
        let e = resolve(&record::Params::default(), &FileConfig::default(), &FlightArgs::default(), Path::new("bag.mcap")).unwrap_err();
        let msg = format!("{e:#}");
        assert!(msg.contains("--cable-length") && msg.contains("bag.mcap"), "{msg}");
    }

    #[test]
    fn unknown_keys_are_errors_naming_the_key() {
        let e = file("[cable]\nlenght = 2.0\n").unwrap_err().to_string();
        assert!(e.contains("lenght") && e.contains("catbench.toml"), "{e}");
        let e = file("[gainz]\nkp = 1\n").unwrap_err().to_string();
        assert!(e.contains("gainz"), "{e}");
    }

    #[test]
    fn a_wrong_type_names_the_file() {
        let e = file("[cable]\nlength = \"two\"\n").unwrap_err().to_string();
        assert!(e.contains("catbench.toml"), "{e}");
    }

    #[test]
    fn no_tension_compensation_wins_over_the_file() {
        let f = file("[gains]\ntension_compensation = true\nmax_thrust = 3.0\n").unwrap();
        let flags = FlightArgs { no_tension_compensation: true, max_thrust: Some(5.0), ..Default::default() };
        let g = overrides(&f, &flags).gains;
        assert_eq!((g.tension_compensation, g.max_thrust), (Some(false), Some(5.0)));
        assert_eq!(overrides(&f, &FlightArgs::default()).gains.tension_compensation, Some(true));
    }

    #[test]
    fn axes_flags_take_one_or_three_values() {
        assert_eq!(parse_axes("0.5").unwrap(), Vec3::repeat(0.5));
        assert_eq!(parse_axes("1,2,3").unwrap(), Vec3::new(1.0, 2.0, 3.0));
        assert!(parse_axes("1,2").is_err());
    }
}
