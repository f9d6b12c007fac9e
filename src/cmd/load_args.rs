//! The hooked load on the command line: `--load KG` and `--hook
//! sliding|fixed:L1`, checked in one place so that `shape`, `simulate` and
//! `replay` refuse bad values with the same one-line messages (exit 2).

use anyhow::{Result, bail};
use catenary::{Catenary, Compact, G, Gains, Hook, Load};

/// `sliding` or `fixed:L1` (L1 in metres from A, in (0, ℓ)) for a cable of
/// `length` metres.
pub fn parse_hook(text: &str, length: f64) -> Result<Hook> {
    if text == "sliding" {
        return Ok(Hook::Sliding);
    }
    let Some(l1) = text.strip_prefix("fixed:") else {
        bail!("--hook {text}: expected `sliding` or `fixed:L1` (L1 the arc length from A, metres)");
    };
    let arc_length: f64 = match l1.trim().parse() {
        Ok(v) => v,
        Err(_) => bail!("--hook {text}: {l1:?} is not a number of metres"),
    };
    if !(arc_length.is_finite() && arc_length > 0.0 && arc_length < length) {
        bail!("--hook {text}: the hook must be on the cable, at an arc length in (0, {}) m from A", Compact(length));
    }
    Ok(Hook::Fixed { arc_length })
}

/// A load mass from `flag`: finite and not negative, kilograms.
pub fn check_mass(flag: &str, kg: f64) -> Result<f64> {
    if !kg.is_finite() || kg < 0.0 {
        bail!("{flag} {}: the load's mass must be a non-negative number of kilograms", Compact(kg));
    }
    Ok(kg)
}

/// The heaviest load (kg) two quadrotors of `gains` can hold up with `cable`
/// at full thrust: `2 f_max / g − 2 m − m_cable`.
pub fn liftable_kg(gains: &Gains, cable: &Catenary) -> f64 {
    2.0 * gains.max_thrust / G - 2.0 * gains.quad_mass - cable.mass
}

/// Refuse a load the quadrotors cannot hold up.
pub fn check_liftable(flag: &str, load: &Load, gains: &Gains, cable: &Catenary) -> Result<()> {
    let max = liftable_kg(gains, cable);
    if load.mass > max {
        bail!(
            "{flag} {}: the quadrotors cannot lift it (two of {} kg with {:.3} N of thrust each hold up at most {:.3} kg besides the cable)",
            Compact(load.mass),
            Compact(gains.quad_mass),
            Compact(gains.max_thrust),
            Compact(max.max(0.0))
        );
    }
    Ok(())
}

/// `replay --load KG|auto [--hook …]` against the log's metadata: a given
/// mass, the force balance, or (without `--load`) the log's `load_mass`
/// between its `hook_time` and `release_time`. A known load hangs in the
/// log's window when the log has one, else over the whole flight; the
/// re-run controller models it if the log says its controller did
/// (`load_known_to_controller`).
pub fn replay_setting(load: Option<&str>, hook: Option<&str>, meta: &record::Params, cable: &Catenary, gains: &Gains) -> Result<replay::LoadSetting> {
    let extra = |key: &str| meta.extra.get(key).map(String::as_str);
    let number = |key: &str| -> Result<Option<f64>> {
        match extra(key) {
            None => Ok(None),
            Some(v) => match v.trim().parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(Some(x)),
                _ => bail!("metadata `{key}`: {v:?} is not a number"),
            },
        }
    };
    let hook = match hook {
        Some(text) => parse_hook(text, cable.length)?,
        None => Hook::Sliding,
    };
    let mass = match load {
        Some("auto") => return Ok(replay::LoadSetting::Auto { hook }),
        Some(text) => match text.trim().parse::<f64>() {
            Ok(kg) => Some(check_mass("--load", kg)?),
            Err(_) => bail!("--load {text}: expected a mass in kilograms or `auto`"),
        },
        None => number("load_mass")?,
    };
    let Some(mass) = mass else {
        if hook != Hook::Sliding {
            bail!("--hook needs a load: give --load KG|auto (the log has no load_mass)");
        }
        return Ok(replay::LoadSetting::None);
    };
    let load = Load { mass, hook };
    check_liftable("--load", &load, gains, cable)?;
    let in_controller = extra("load_known_to_controller") == Some("true");
    Ok(replay::LoadSetting::Known { load, from_s: number("hook_time")?, until_s: number("release_time")?, in_controller })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hooks_parse_and_off_cable_hooks_are_refused() {
        assert_eq!(parse_hook("sliding", 2.0).unwrap(), Hook::Sliding);
        assert_eq!(parse_hook("fixed:0.5", 2.0).unwrap(), Hook::Fixed { arc_length: 0.5 });
        for bad in ["fixed:0", "fixed:2", "fixed:-1", "fixed:x", "fixed:nan", "hanging"] {
            let e = parse_hook(bad, 2.0).unwrap_err().to_string();
            assert!(e.starts_with(&format!("--hook {bad}")), "{e}");
        }
        assert!(check_mass("--load", -0.1).is_err() && check_mass("--load", 0.0).is_ok());
        let (gains, cable) = (Gains::paper_defaults(), Catenary { length: 2.0, mass: 0.0076 });
        let max = liftable_kg(&gains, &cable);
        assert!(max > 0.3 && max < 1.0, "{max}");
        let heavy = Load { mass: max + 0.01, hook: Hook::Sliding };
        assert!(check_liftable("--load", &heavy, &gains, &cable).is_err());
    }
}
