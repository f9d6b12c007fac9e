//! The hooked load on the command line: `--load KG` and `--hook
//! sliding|fixed:L1`, checked in one place so that `shape`, `simulate` and
//! `replay` refuse bad values with the same one-line messages (exit 2).

use anyhow::{Result, bail};
use catenary::{Catenary, Compact, Gains, Hook, Load};
use replay::LoadChoice;

/// `sliding` or `fixed:L1` (L1 in metres from A, in (0, ℓ)) for a cable of
/// `length` metres.
pub fn parse_hook(text: &str, length: f64) -> Result<Hook> {
    let hook: Hook = text.parse().map_err(|e| anyhow::anyhow!("--hook {text}: {e}"))?;
    if let Hook::Fixed { arc_length } = hook
        && !(arc_length > 0.0 && arc_length < length)
    {
        let range = if length.is_finite() { format!("in (0, {}) m", Compact(length)) } else { "> 0 m".into() };
        bail!("--hook {text}: the hook must be on the cable, at an arc length {range} from A");
    }
    Ok(hook)
}

/// A load mass from `flag`: finite and not negative, kilograms.
pub fn check_mass(flag: &str, kg: f64) -> Result<f64> {
    if !kg.is_finite() || kg < 0.0 {
        bail!("{flag} {}: the load's mass must be a non-negative number of kilograms", Compact(kg));
    }
    Ok(kg)
}

/// Refuse a load the quadrotors cannot hold up (`replay::flight::check_load`,
/// the one check the replay makes too).
pub fn check_liftable(load: &Load, gains: &Gains, cable: &Catenary) -> Result<()> {
    Ok(replay::flight::check_load(load, gains, cable)?)
}

/// `--hook` without a cable at hand (`replay`: the cable comes from the
/// log; the library checks the hook is on it).
pub fn parse_hook_text(text: &str) -> Result<Hook> {
    parse_hook(text, f64::INFINITY)
}

/// `replay --load KG|auto`; none: the log's own `load_mass`, if any.
pub fn load_choice(load: Option<&str>) -> Result<LoadChoice> {
    match load {
        None => Ok(LoadChoice::FromLog),
        Some("auto") => Ok(LoadChoice::Auto),
        Some(text) => match text.trim().parse::<f64>() {
            Ok(kg) => Ok(LoadChoice::Mass(check_mass("--load", kg)?)),
            Err(_) => bail!("--load {text}: expected a mass in kilograms or `auto`"),
        },
    }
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
        let max = replay::flight::liftable_kg(&gains, &cable);
        assert!(max > 0.3 && max < 1.0, "{max}");
        let heavy = Load { mass: max + 0.01, hook: Hook::Sliding };
        assert!(check_liftable(&heavy, &gains, &cable).is_err());
        assert_eq!(load_choice(Some("auto")).unwrap(), LoadChoice::Auto);
        assert_eq!(load_choice(Some("0.03")).unwrap(), LoadChoice::Mass(0.03));
        assert!(load_choice(Some("-1")).is_err() && load_choice(Some("heavy")).is_err());
    }
}
