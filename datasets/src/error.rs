//! Typed errors of the datasets crate: scenarios, reference files, simulation.

use std::path::PathBuf;

/// Why a scenario or reference trajectory could not be built or read.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// A built-in scenario name that does not exist.
    #[error("unknown scenario `{name}` (valid: {valid})")]
    UnknownScenario { name: String, valid: String },
    /// A cable name that does not exist.
    #[error("unknown cable `{name}` (valid: {valid})")]
    UnknownCable { name: String, valid: String },
    /// The reference file could not be opened or read.
    #[error("{}: {err}", file.display())]
    Io { file: PathBuf, err: std::io::Error },
    /// The header line is not exactly `t,x,y,z,yaw,s`.
    #[error("{}: line {line}: header must be exactly `t,x,y,z,yaw,s`, found `{found}`", file.display())]
    BadHeader { file: PathBuf, line: u64, found: String },
    /// A data line with the wrong number of fields or unreadable bytes.
    #[error("{}: line {line}: {reason}", file.display())]
    BadRecord { file: PathBuf, line: u64, reason: String },
    /// A field that is not a finite number, or breaks a rule (t increasing, s > 0).
    #[error("{}: line {line}: field `{field}`: {reason}", file.display())]
    BadField { file: PathBuf, line: u64, field: &'static str, reason: String },
    /// A reference file with a header and no data.
    #[error("{}: no data rows after the header", file.display())]
    Empty { file: PathBuf },
    /// A minimum-snap trajectory that cannot be built (too few waypoints, bad times).
    #[error("minimum-snap trajectory: {reason}")]
    MinSnap { reason: String },
    /// A scenario parameter out of range.
    #[error("scenario parameter `{field}`: {reason}")]
    BadParameter { field: &'static str, reason: String },
}

/// Why a simulation could not run or record.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A configuration value out of range.
    #[error("simulation setting `{field}`: {reason}")]
    Config { field: &'static str, reason: String },
    /// The reference cannot be mapped to quadrotor setpoints (e.g. s ≥ ℓ/2).
    #[error("reference `{reference}` at t = {t:.3} s: {err}")]
    Reference { reference: String, t: f64, err: catenary::CatenaryError },
    /// The recorder failed (the log path, a full disk …).
    #[error(transparent)]
    Record(#[from] record::RecordError),
    /// The simulated state stopped being finite (an unstable configuration).
    #[error("the simulation diverged at t = {t:.3} s (non-finite state)")]
    Diverged { t: f64 },
}
