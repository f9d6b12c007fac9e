//! The statistics as a table: the paper's form (μ and σ per axis, with
//! units) for the terminal, or Markdown for a pull request (`--markdown`).
//! Drawn by comfy-table.

use comfy_table::{CellAlignment, ContentArrangement, Table, presets};

use crate::{Axis, StatsReport};

/// Where the table goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TableStyle {
    /// UTF-8 box drawing for a terminal.
    #[default]
    Terminal,
    /// A GitHub-flavoured Markdown table.
    Markdown,
}

/// How much the table holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TableDetail {
    /// μ and σ per axis, as the paper reports them.
    #[default]
    Paper,
    /// Every per-axis statistic, and the 3-D norm's set.
    Full,
}

/// A number with 4 significant digits: plain between 1e-3 and 1e4, else
/// scientific (`2.300e-5`).
pub fn format_value(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let magnitude = v.abs().log10().floor();
    if (-3.0..4.0).contains(&magnitude) {
        let decimals = (3.0 - magnitude).clamp(0.0, 6.0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.3e}")
    }
}

/// The uncertainty table's rows (shared with the HTML report).
pub(crate) const UNCERTAINTY_ROWS: [Row<crate::PredictedAxis, Option<f64>>; 3] =
    [("predicted σ, median", |a| Some(a.median_std)), ("predicted σ, p95", |a| Some(a.p95_std)), ("error budget (σ² share)", |a| a.explained_var_share)];

fn new_table(style: TableStyle) -> Table {
    let mut t = Table::new();
    match style {
        TableStyle::Terminal => t.load_preset(presets::UTF8_FULL_CONDENSED),
        TableStyle::Markdown => t.load_preset(presets::ASCII_MARKDOWN),
    };
    t.set_content_arrangement(ContentArrangement::Disabled);
    t
}

/// Markdown needs `|` escaped inside a cell.
fn cell_text(text: &str, style: TableStyle) -> String {
    match style {
        TableStyle::Terminal => text.to_string(),
        TableStyle::Markdown => text.replace('|', "\\|"),
    }
}

fn right_align(t: &mut Table, from: usize) {
    let n = t.column_count();
    for i in from..n {
        if let Some(c) = t.column_mut(i) {
            c.set_cell_alignment(CellAlignment::Right);
        }
    }
}

/// A table row: its label and the statistic it shows.
type Row<T, V> = (&'static str, fn(&T) -> V);

/// The per-axis table: a column per axis (`x [m]` … `ψ [rad]`), a row per statistic.
pub fn axis_table(report: &StatsReport, style: TableStyle, detail: TableDetail) -> String {
    let mut t = new_table(style);
    let mut header = vec!["".to_string()];
    header.extend(Axis::ALL.iter().map(|a| format!("{} [{}]", a.symbol(), a.unit())));
    t.set_header(header);
    let rows = crate::AxisStats::TABLE.iter().filter(|s| s.brief || detail == TableDetail::Full);
    for stat in rows {
        let mut row = vec![cell_text(stat.label, style)];
        row.extend(Axis::ALL.iter().map(|a| format_value((stat.get)(report.errors.axis(*a)))));
        t.add_row(row);
    }
    right_align(&mut t, 1);
    t.to_string()
}

/// The 3-D lowest-point error norm's set (evo APE's), metres (sse in m²).
pub fn norm_table(report: &StatsReport, style: TableStyle) -> String {
    let n = &report.errors.position_norm;
    let mut t = new_table(style);
    t.set_header(std::iter::once("‖e‖ [m]").chain(crate::NormStats::TABLE.iter().map(|s| s.label)));
    let mut row = vec!["lowest point".to_string()];
    row.extend(crate::NormStats::TABLE.iter().map(|s| format_value((s.get)(n))));
    t.add_row(row);
    right_align(&mut t, 1);
    t.to_string()
}

/// How far to trust the estimate, per lowest-point axis: the predicted σ
/// (median, p95), the error budget and, with simulator truth, the σ of the
/// estimate's own error. `None` when no frame had a covariance.
pub fn uncertainty_table(report: &StatsReport, style: TableStyle) -> Option<String> {
    let u = report.uncertainty.as_ref()?;
    u.x.as_ref()?;
    let mut t = new_table(style);
    t.set_header(vec!["estimate", "x [m]", "y [m]", "z [m]"]);
    let cell = |v: Option<f64>| v.map_or_else(|| "-".to_string(), format_value);
    for (label, get) in UNCERTAINTY_ROWS {
        let mut row = vec![cell_text(label, style)];
        row.extend((0..3).map(|k| cell(u.axis(k).and_then(get))));
        t.add_row(row);
    }
    if let Some(e) = &report.estimate_errors {
        let mut row = vec![cell_text("σ of true − estimated", style)];
        row.extend([e.x.std, e.y.std, e.z.std].map(format_value));
        t.add_row(row);
    }
    right_align(&mut t, 1);
    Some(t.to_string())
}

/// One line on the noise behind [`uncertainty_table`].
pub fn uncertainty_caption(report: &StatsReport) -> Option<String> {
    let u = report.uncertainty.as_ref()?;
    let mocap = u.mocap_sigma_m.map_or_else(|| "not measured".to_string(), |s| format!("{} m ({})", format_value(s), u.mocap_sigma_source));
    Some(format!(
        "mocap σ {mocap}, cable length σ {} m; {} of {} samples flagged (predicted σ > {} m); {} without a noise estimate, {} without a Jacobian",
        format_value(u.cable_length_sigma_m),
        u.flagged,
        u.samples,
        format_value(u.trust_threshold_m),
        u.no_noise_estimate,
        u.jacobian_undefined
    ))
}

/// One line on what the statistics cover.
pub fn caption(report: &StatsReport) -> String {
    let mut s = format!(
        "{} samples over {:.2} s, estimator {}; {} dropped, {} flagged, {} non-finite",
        report.samples, report.duration_s, report.estimator, report.dropped, report.flagged, report.non_finite
    );
    if let Some(w) = report.window {
        let from = w.from_s.map_or("start".to_string(), |v| format!("{v} s"));
        let to = w.to_s.map_or("end".to_string(), |v| format!("{v} s"));
        s.push_str(&format!("; window {from} to {to}"));
    }
    if let Some(o) = report.time_order.as_ref().filter(|o| o.late_messages > 0) {
        let messages = if o.late_messages == 1 { "message" } else { "messages" };
        s.push_str(&format!("; {} {messages} out of time order (read by {})", o.late_messages, o.method));
    }
    let on_log: Vec<&str> = report.stamps.iter().filter(|(_, used)| *used == "log").map(|(stream, _)| stream.as_str()).collect();
    if !on_log.is_empty() {
        s.push_str(&format!("; log times for {}", on_log.join(", ")));
    }
    s
}

/// The caption, the per-axis table, the estimate's uncertainty (when known)
/// and (for [`TableDetail::Full`]) the norm table.
pub fn render_tables(report: &StatsReport, style: TableStyle, detail: TableDetail) -> String {
    let mut out = match style {
        TableStyle::Terminal => caption(report),
        TableStyle::Markdown => format!("_{}_", caption(report)),
    };
    out.push_str("\n\n");
    out.push_str(&axis_table(report, style, detail));
    out.push('\n');
    if let (Some(caption), Some(table)) = (uncertainty_caption(report), uncertainty_table(report, style)) {
        out.push('\n');
        out.push_str(&match style {
            TableStyle::Terminal => caption,
            TableStyle::Markdown => format!("_{caption}_"),
        });
        out.push_str("\n\n");
        out.push_str(&table);
        out.push('\n');
    }
    if detail == TableDetail::Full {
        out.push('\n');
        out.push_str(&norm_table(report, style));
        out.push('\n');
    }
    out
}
