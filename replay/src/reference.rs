//! Where the desired setpoint of each sample comes from: the log's own
//! `/catenary/setpoint`, or a trajectory (a built-in scenario or a CSV file)
//! evaluated at the flight time t = stamp − t0.

use catenary::CatenarySetpoint;

use crate::Sample;
use crate::skip::SkipReason;

/// The reference a replay tracks against.
#[derive(Default)]
pub enum ReferenceSource {
    /// The setpoint the log holds at or before each stamp.
    #[default]
    Logged,
    /// A trajectory of flight time (seconds from t0).
    Trajectory(Box<dyn catenary::Reference>),
}

impl std::fmt::Debug for ReferenceSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReferenceSource::Logged => f.write_str("Logged"),
            ReferenceSource::Trajectory(r) => write!(f, "Trajectory({})", r.name()),
        }
    }
}

impl ReferenceSource {
    /// The desired setpoint for `sample` at flight time `t` seconds.
    pub fn desired(&self, sample: &Sample, t: f64) -> Result<CatenarySetpoint, SkipReason> {
        match self {
            ReferenceSource::Logged => sample.logged_setpoint.ok_or(SkipReason::NoSetpoint),
            ReferenceSource::Trajectory(r) => Ok(r.setpoint(t)),
        }
    }

    /// A name for reports: `log`, `flower`, a file stem …
    pub fn name(&self) -> String {
        match self {
            ReferenceSource::Logged => "log".to_string(),
            ReferenceSource::Trajectory(r) => r.name().to_string(),
        }
    }
}
