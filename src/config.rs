//! The flight flags of `replay`, `regress` and `import`, as the library's
//! [`Overrides`]. The file they lay over and the layering itself are the
//! library's ([`replay::config`]): the CLI and a library caller resolve a
//! flight the same way.

use std::path::PathBuf;

use catenary::Vec3;
use clap::Args;
pub use replay::config::{FileConfig, GainsConfig};
use replay::{GainOverrides, Overrides};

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

/// The flags as the library's overrides of a log's own values (the file
/// goes under them with `FileConfig::under`; `replay::Flight::open` lays
/// both over the log's metadata). Topics, reference and the rest are the caller's.
pub fn overrides(flags: &FlightArgs) -> Overrides {
    let from_flags = GainOverrides {
        kp: flags.kp,
        kv: flags.kv,
        max_thrust: flags.max_thrust,
        tension_compensation: flags.no_tension_compensation.then_some(false),
        ..Default::default()
    };
    Overrides {
        cable_length_m: flags.masses.cable_length,
        cable_mass_kg: flags.masses.cable_mass,
        quad_mass_kg: flags.masses.quad_mass,
        gains: from_flags,
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use anyhow::Result;
    use std::path::Path;

    use catenary::{Catenary, Gains};

    fn file(text: &str) -> Result<FileConfig> {
        Ok(FileConfig::parse(text, Path::new("catbench.toml"))?)
    }

    /// The log's metadata < the file < the flags, as a replay resolves them.
    fn resolve(meta: &record::Params, file: &FileConfig, flags: &FlightArgs, log: &Path) -> Result<(Catenary, Gains)> {
        Ok(replay::flight::cable_and_gains(meta, &file.under(overrides(flags)), log)?)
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
        let g = f.under(overrides(&flags)).gains;
        assert_eq!((g.tension_compensation, g.max_thrust), (Some(false), Some(5.0)));
        assert_eq!(f.under(overrides(&FlightArgs::default())).gains.tension_compensation, Some(true));
    }

    #[test]
    fn axes_flags_take_one_or_three_values() {
        assert_eq!(parse_axes("0.5").unwrap(), Vec3::repeat(0.5));
        assert_eq!(parse_axes("1,2,3").unwrap(), Vec3::new(1.0, 2.0, 3.0));
        assert!(parse_axes("1,2").is_err());
    }
}
