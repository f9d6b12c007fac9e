//! Flight parameters, stored in the MCAP metadata record named `catbench` as
//! decimal strings. Numbers use Rust's shortest round-trip formatting, so a
//! value read back is bit-identical. Unknown keys are kept in `extra`.
//!
//! The typed sections (replay settings, the logged load, provenance) are
//! in `sections`; every key is a constant of [`keys`].
//!
//! Keys (units): `cable_length` (m), `cable_mass` (kg), `quad_mass` (kg),
//! `scenario`, `catbench_version`, and with gains: `kp_x/y/z` (N/m),
//! `kv_x/y/z` (N·s/m), `kr_x/y/z` (N·m/rad), `komega_x/y/z` (N·m·s/rad),
//! `inertia_x/y/z` (kg·m²), `max_thrust` (N), `tension_compensation`
//! (`true`/`false`), and `max_tilt` (rad; optional: a log written before
//! the tilt limit reads as [`catenary::DEFAULT_MAX_TILT`]).

mod sections;

use std::collections::BTreeMap;

use catenary::{Catenary, DEFAULT_MAX_TILT, Gains, Vec3};

pub use sections::{Imported, LiveRecording, LoggedLoad, MetadataError, ReplaySettings, Simulation, keys};

use crate::error::{RecordError, Result};

/// The flight parameters of a log.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Params {
    /// Cable length ℓ, metres.
    pub cable_length: Option<f64>,
    /// Cable mass, kilograms.
    pub cable_mass: Option<f64>,
    /// Mass of each quadrotor, kilograms (also `gains.quad_mass`).
    pub quad_mass: Option<f64>,
    /// Controller gains and quadrotor model, if the flight had them.
    pub gains: Option<Gains>,
    /// Scenario name (e.g. a paper experiment).
    pub scenario: Option<String>,
    /// Version of catbench that wrote the log.
    pub catbench_version: Option<String>,
    /// Every other key, kept as written.
    pub extra: BTreeMap<String, String>,
}

use keys::{AXES, GAIN_VECTORS};

impl Params {
    /// Parameters stamped with this crate's version.
    pub fn new() -> Self {
        Params { catbench_version: Some(env!("CARGO_PKG_VERSION").to_string()), ..Default::default() }
    }

    /// The cable, if both its length and mass are known.
    pub fn cable(&self) -> Result<Catenary> {
        let need = |v: Option<f64>, key: &str| v.ok_or_else(|| RecordError::Param { key: key.into(), what: "missing from the catbench metadata".into() });
        Ok(Catenary { length: need(self.cable_length, "cable_length")?, mass: need(self.cable_mass, "cable_mass")? })
    }

    /// The metadata record's key/value map.
    pub fn to_metadata(&self) -> BTreeMap<String, String> {
        let mut m = self.extra.clone();
        let mut num = |k: &str, v: Option<f64>| {
            if let Some(v) = v {
                m.insert(k.to_string(), format!("{v}"));
            }
        };
        num("cable_length", self.cable_length);
        num("cable_mass", self.cable_mass);
        num("quad_mass", self.gains.map(|g| g.quad_mass).or(self.quad_mass));
        if let Some(g) = &self.gains {
            for (name, v) in GAIN_VECTORS.iter().zip(gain_vectors(g)) {
                for (axis, x) in AXES.iter().zip(v.iter()) {
                    m.insert(format!("{name}_{axis}"), format!("{x}"));
                }
            }
            m.insert("max_thrust".into(), format!("{}", g.max_thrust));
            m.insert("max_tilt".into(), format!("{}", g.max_tilt));
            m.insert("tension_compensation".into(), g.tension_compensation.to_string());
        }
        if let Some(s) = &self.scenario {
            m.insert("scenario".into(), s.clone());
        }
        if let Some(s) = &self.catbench_version {
            m.insert("catbench_version".into(), s.clone());
        }
        m
    }

    /// Parse a metadata record's map. A malformed number is an error naming
    /// its key; gains are present only if every gain key is (`max_tilt`
    /// aside: it defaults to [`DEFAULT_MAX_TILT`]).
    pub fn from_metadata(map: &BTreeMap<String, String>) -> Result<Params> {
        let mut rest = map.clone();
        let take_f64 = |rest: &mut BTreeMap<String, String>, key: &str| -> Result<Option<f64>> { rest.remove(key).map(|v| parse_f64(key, &v)).transpose() };
        let cable_length = take_f64(&mut rest, "cable_length")?;
        let cable_mass = take_f64(&mut rest, "cable_mass")?;
        let quad_mass = take_f64(&mut rest, "quad_mass")?;
        let mut gain_keys: Vec<String> = GAIN_VECTORS.iter().flat_map(|n| AXES.iter().map(move |a| format!("{n}_{a}"))).collect();
        gain_keys.extend(["max_thrust".to_string(), "tension_compensation".to_string()]);
        let gains = if let (true, Some(quad_mass)) = (gain_keys.iter().all(|k| rest.contains_key(k)), quad_mass) {
            let mut v = [Vec3::zeros(); 5];
            for (i, name) in GAIN_VECTORS.iter().enumerate() {
                for (j, axis) in AXES.iter().enumerate() {
                    v[i][j] = take_f64(&mut rest, &format!("{name}_{axis}"))?.unwrap_or_default();
                }
            }
            let max_thrust = take_f64(&mut rest, "max_thrust")?.unwrap_or_default();
            let max_tilt = take_f64(&mut rest, "max_tilt")?.unwrap_or(DEFAULT_MAX_TILT);
            let tc = rest.remove("tension_compensation").unwrap_or_default();
            let tension_compensation =
                tc.parse::<bool>().map_err(|_| RecordError::Param { key: "tension_compensation".into(), what: format!("{tc:?} is not true or false") })?;
            Some(Gains { kp: v[0], kv: v[1], kr: v[2], komega: v[3], quad_mass, inertia: v[4], max_thrust, max_tilt, tension_compensation })
        } else {
            None
        };
        Ok(Params {
            cable_length,
            cable_mass,
            quad_mass,
            gains,
            scenario: rest.remove("scenario"),
            catbench_version: rest.remove("catbench_version"),
            extra: rest,
        })
    }
}

fn gain_vectors(g: &Gains) -> [Vec3; 5] {
    [g.kp, g.kv, g.kr, g.komega, g.inertia]
}

fn parse_f64(key: &str, v: &str) -> Result<f64> {
    v.trim().parse::<f64>().map_err(|_| RecordError::Param { key: key.into(), what: format!("{v:?} is not a decimal number") })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gains() -> Gains {
        Gains {
            kp: Vec3::new(1.0 / 3.0, 2.0, 3.0),
            kv: Vec3::new(0.1, 0.2, 0.3),
            kr: Vec3::new(0.007, 0.007, 0.008),
            komega: Vec3::new(1e-3, 1e-3, 2e-3),
            quad_mass: 0.0365,
            inertia: Vec3::new(1.43e-5, 1.43e-5, 2.89e-5),
            max_thrust: 0.6,
            max_tilt: 0.35,
            tension_compensation: true,
        }
    }

    #[test]
    fn params_round_trip_bit_identically_with_unknown_keys() {
        let mut p = Params::new();
        p.cable_length = Some(0.1 + 0.2);
        p.cable_mass = Some(0.056);
        p.quad_mass = Some(0.0365);
        p.gains = Some(gains());
        p.scenario = Some("figure8".into());
        p.extra.insert("operator".into(), "lab 3".into());
        let m = p.to_metadata();
        assert_eq!(m["cable_length"], "0.30000000000000004");
        let back = Params::from_metadata(&m).unwrap();
        assert_eq!(back, p);
        assert_eq!(back.gains.unwrap().kp.x.to_bits(), (1.0f64 / 3.0).to_bits());
    }

    #[test]
    fn a_log_without_a_tilt_limit_reads_with_the_default() {
        let mut p = Params::new();
        p.quad_mass = Some(0.0365);
        p.gains = Some(gains());
        let mut m = p.to_metadata();
        assert_eq!(m.remove("max_tilt").as_deref(), Some("0.35"));
        let back = Params::from_metadata(&m).unwrap().gains.unwrap();
        assert_eq!(back, Gains { max_tilt: DEFAULT_MAX_TILT, ..gains() });
        m.insert("max_tilt".into(), "45deg".into());
        let e = Params::from_metadata(&m).unwrap_err().to_string();
        assert!(e.contains("max_tilt") && e.contains("45deg"), "{e}");
    }

    #[test]
    fn a_bad_number_names_its_key() {
        let m = BTreeMap::from([("cable_mass".to_string(), "0,056".to_string())]);
        let e = Params::from_metadata(&m).unwrap_err().to_string();
        assert!(e.contains("cable_mass") && e.contains("0,056"), "{e}");
    }

    #[test]
    fn missing_cable_is_reported_by_key() {
        let e = Params::default().cable().unwrap_err().to_string();
        assert!(e.contains("cable_length"), "{e}");
    }
}
