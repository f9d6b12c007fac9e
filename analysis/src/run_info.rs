//! [`RunInfo`] of a replay: the parameters a report lists under its title,
//! from the replay's configuration and summary (nobody rebuilds them).

use catenary::{Hook, Vec3};
use replay::{LoadSetting, ReplayConfig, RunSummary};

use crate::RunInfo;

impl RunInfo {
    /// The report's parameters of a replay of `title` (the log), with the
    /// flight's `scenario` (from its metadata), its configuration and how
    /// the run went.
    pub fn of_replay(title: &str, scenario: Option<&str>, c: &ReplayConfig, summary: &RunSummary) -> RunInfo {
        let g = &c.step.gains;
        let cable = &c.step.cable;
        let n = |x: f64| format!("{}", (x * 1e9).round() / 1e9);
        let v = |v: Vec3| format!("[{}, {}, {}]", n(v.x), n(v.y), n(v.z));
        let mut params = vec![
            ("cable length".into(), format!("{} m", cable.length)),
            ("cable mass".into(), format!("{} kg", cable.mass)),
            ("quadrotor mass".into(), format!("{} kg", g.quad_mass)),
            ("K_p".into(), format!("{} N/m", v(g.kp))),
            ("K_v".into(), format!("{} N·s/m", v(g.kv))),
            ("max thrust".into(), format!("{} N", n(g.max_thrust))),
            ("max tilt".into(), format!("{}°", n(g.max_tilt.to_degrees()))),
            ("tension compensation".into(), g.tension_compensation.to_string()),
            ("reference".into(), c.reference.name()),
            ("max gap".into(), format!("{} s", c.association.max_gap_ns as f64 * 1e-9)),
            ("velocity low-pass cut-off".into(), format!("{} Hz", c.velocity_cutoff_hz)),
            ("mocap σ".into(), c.step.uncertainty.mocap_sigma_m.map_or_else(|| "measured from the pose streams".into(), |s| format!("{s} m"))),
            ("cable length σ".into(), format!("{} m", c.step.uncertainty.cable_length_sigma_m)),
            ("t0".into(), summary.t0_ns.map_or_else(|| "-".into(), |t| format!("{t} ns"))),
            ("scenario".into(), scenario.unwrap_or("-").to_string()),
            ("gaps in A's stamps > max gap".into(), summary.counts.stamp_jumps.to_string()),
            ("out-of-order setpoint/control/truth messages".into(), summary.side_out_of_order.to_string()),
        ];
        if c.load.is_some() {
            params.push(("load".into(), load_param(&c.load)));
        }
        RunInfo { title: title.to_string(), estimator: RunInfo::estimator_name(c.step.estimator).into(), params }
    }
}

/// The replay's load setting in one line, for the report's parameters.
fn load_param(setting: &LoadSetting) -> String {
    let hook = |h: &Hook| match h {
        Hook::Sliding => "sliding hook".to_string(),
        Hook::Fixed { arc_length } => format!("hook fixed {arc_length} m from A"),
    };
    let s = |t: Option<f64>| t.map_or_else(|| "-".to_string(), |t| format!("{t} s"));
    match setting {
        LoadSetting::None => "none".into(),
        LoadSetting::Auto { hook: h } => format!("auto (force balance), {}", hook(h)),
        LoadSetting::Known { load, from_s, until_s, .. } => format!("{} kg, {}, from {} to {}", load.mass, hook(&load.hook), s(*from_s), s(*until_s)),
    }
}
