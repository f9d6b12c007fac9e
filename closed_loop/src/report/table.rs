//! The closed loop on the terminal: per axis, the recorded flight, the
//! baseline and candidate simulations (mean ± spread over the seeds), the
//! sim-to-real gap and the change, for RMSE and μ; then the flights, the
//! checks, what was assumed and the verdict. The same rows go into the HTML
//! report.

use comfy_table::{CellAlignment, ContentArrangement, Table, presets};

use analysis::terminal::format_value;
use analysis::{Axis, AxisStats, ErrorStats};

use super::{ArmReport, ClosedLoopReport};

/// The statistics the tables show, by key, with their labels from the
/// table of statistics.
pub fn shown() -> impl Iterator<Item = (&'static str, &'static str)> {
    ["rmse", "mean"].into_iter().filter_map(|key| AxisStats::TABLE.iter().find(|s| s.key == key)).map(|s| (s.key, s.label))
}

fn stat(e: &ErrorStats, axis: Axis, name: &str) -> f64 {
    e.get(&format!("{}.{name}", axis.key())).unwrap_or(0.0)
}

fn cells(e: Option<&ErrorStats>, name: &str) -> Vec<String> {
    Axis::ALL.iter().map(|a| e.map_or_else(|| "—".to_string(), |e| format_value(stat(e, *a, name)))).collect()
}

fn cells_pm(mean: Option<&ErrorStats>, spread: Option<&ErrorStats>, name: &str) -> Vec<String> {
    match (mean, spread) {
        (Some(m), Some(s)) => Axis::ALL.iter().map(|a| format!("{} ± {}", format_value(stat(m, *a, name)), format_value(stat(s, *a, name)))).collect(),
        _ => cells(None, name),
    }
}

/// (label, one cell per axis) for statistic `name` (`rmse`, `mean` …).
pub fn rows(r: &ClosedLoopReport, name: &str, label: &str) -> Vec<(String, Vec<String>)> {
    let arm = |a: &ArmReport| cells_pm(a.errors.as_ref(), a.spread.as_ref(), name);
    vec![
        (format!("{label} recorded"), cells(Some(&r.recorded.errors), name)),
        (format!("{label} baseline"), arm(&r.baseline)),
        (format!("{label} candidate"), arm(&r.candidate)),
        (format!("{label} gap (recorded − baseline)"), cells(r.gap.as_ref(), name)),
        (format!("{label} change (candidate − baseline)"), cells_pm(r.change.as_ref().map(|c| &c.mean), r.change.as_ref().map(|c| &c.spread), name)),
    ]
}

/// Flights that flew, with their thrust saturations and taut steps.
pub fn flights_line(name: &str, a: &ArmReport) -> String {
    let flown = a.runs.iter().filter(|r| r.errors.is_some()).count();
    let sat: u64 = a.runs.iter().map(|r| r.thrust_saturations).sum();
    let taut: u64 = a.runs.iter().map(|r| r.taut_steps).sum();
    format!("{name} {flown} of {} flown ({sat} thrust saturations, {taut} taut steps)", a.runs.len())
}

/// The candidate's set-up lines that differ from the baseline's.
pub fn candidate_changes(r: &ClosedLoopReport) -> Vec<String> {
    let changed: Vec<String> = r.candidate.setup.iter().filter(|l| !r.baseline.setup.contains(l)).cloned().collect();
    if changed.is_empty() { vec!["the baseline's set-up (nothing changed)".into()] } else { changed }
}

/// The verdict in one line.
pub fn verdict(r: &ClosedLoopReport) -> String {
    if r.passed {
        return format!(
            "verdict: the candidate is no worse than the baseline ({} checked)",
            r.checks.iter().map(|c| c.stat.as_str()).collect::<Vec<_>>().join(", ")
        );
    }
    let worse: Vec<&str> = r.checks.iter().filter(|c| c.worse).map(|c| c.stat.as_str()).collect();
    let mut why = Vec::new();
    if !worse.is_empty() {
        why.push(format!("worse on {}", worse.join(", ")));
    }
    if !r.unflyable.is_empty() {
        why.push(format!("{} of {} candidate flights could not be flown", r.unflyable.len(), r.candidate.runs.len()));
    }
    if r.change.is_none() {
        why.push("no seed where both flew".to_string());
    }
    format!("verdict: the candidate is worse than the baseline: {}", why.join("; "))
}

/// The whole terminal text.
pub fn render(r: &ClosedLoopReport) -> String {
    let mut t = Table::new();
    t.load_preset(presets::UTF8_FULL_CONDENSED);
    t.set_content_arrangement(ContentArrangement::Disabled);
    let mut header = vec![String::new()];
    header.extend(Axis::ALL.iter().map(|a| format!("{} [{}]", a.symbol(), a.unit())));
    t.set_header(header);
    for (name, label) in shown() {
        for (l, c) in rows(r, name, label) {
            let mut row = vec![l];
            row.extend(c);
            t.add_row(row);
        }
    }
    for i in 1..t.column_count() {
        if let Some(c) = t.column_mut(i) {
            c.set_cell_alignment(CellAlignment::Right);
        }
    }
    let seeds: Vec<String> = r.seeds.iter().map(u64::to_string).collect();
    let mut out = format!("closed loop: {}, {} seeds ({}); ± is the spread over the seeds\n{t}\n", r.log, r.seeds.len(), seeds.join(", "));
    out.push_str("baseline:\n");
    for line in &r.baseline.setup {
        out.push_str(&format!("  {line}\n"));
    }
    out.push_str(&format!("candidate: {}\n", candidate_changes(r).join("\n  ")));
    out.push_str(&format!("flights: {}; {}\n", flights_line("baseline", &r.baseline), flights_line("candidate", &r.candidate)));
    out.push_str(&format!("checks (tolerance {} % of the baseline, beyond the seed spread):\n", r.tolerance * 100.0));
    for c in &r.checks {
        out.push_str(&format!("  {}\n", c.describe()));
    }
    for u in &r.unflyable {
        out.push_str(&format!("  candidate cannot fly it: {u}\n"));
    }
    if r.gap_indicative {
        out.push_str("not in the log, so the gap is only indicative:\n");
        for a in &r.assumed {
            out.push_str(&format!("  {}: {}\n", a.what, a.value));
        }
    }
    out.push_str(&verdict(r));
    out.push('\n');
    out
}
