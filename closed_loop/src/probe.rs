//! What the replay of a recording tells the closed loop: [`FlightProbe`], a
//! sink on it that keeps what [`FlightPlan::baseline`](super::FlightPlan::baseline)
//! needs to fly it again (the reference the replay tracked against, the
//! first sample's state, the mocap's rate, noise and dropouts) and gives a
//! [`Recording`]. The rate and the frames missing are [`record::MocapGaps`]'s,
//! the workbench's one gap detector, over the frames' stamps (A's); the
//! samples the replay dropped arrived, so they fill the gaps they leave
//! (they are not stamped in order with the frames).

use std::sync::Arc;

use catenary::{CatenarySetpoint, Vec3};
use datasets::{Reference, Start};
use record::MocapGaps;
use replay::{CONTINUE, Flow, Frame, ReplayConfig, RunSummary, Sink, SinkError, Skip};

use crate::{MeasuredMocap, RecordedReference, Recording, start_from};

/// How long after the first sample the start velocity is measured, s.
pub const START_VELOCITY_WINDOW_S: f64 = 0.1;

/// What the replay of a recording tells the closed loop about it.
#[derive(Debug, Clone, Default)]
pub struct FlightProbe {
    /// (flight time s, desired setpoint) per frame, when asked for.
    knots: Option<Vec<(f64, CatenarySetpoint)>>,
    first: Option<(f64, [Vec3; 2])>,
    later: Option<(f64, [Vec3; 2])>,
    last_t_s: f64,
    first_stamp_ns: Option<i64>,
    /// Gaps in the frames' stamps.
    gaps: MocapGaps,
    frames: u64,
    /// Samples of A seen: frames and skipped ones.
    samples_a: u64,
    /// Mean variance per axis over both quadrotors, m² (the last frame's).
    noise_variance_m2: Option<f64>,
    /// Whether it was measured (else given, `--mocap-sigma`).
    noise_measured: bool,
}

impl FlightProbe {
    /// A probe; `keep_reference`: keep the setpoints tracked (for a flight
    /// of the log's own reference).
    pub fn new(keep_reference: bool) -> FlightProbe {
        FlightProbe { knots: keep_reference.then(Vec::new), ..FlightProbe::default() }
    }

    /// The mocap as measured: the rate from [`MocapGaps`]' nominal period,
    /// the replay's noise measurement, the share of the frames expected
    /// (the frames, and those missing in their gaps) that never arrived
    /// (neither a frame nor a sample the replay dropped).
    pub fn mocap(&self) -> MeasuredMocap {
        let period_ns = self.gaps.period_ns().filter(|d| *d > 0);
        let rate_hz = period_ns.map(|d| 1e9 / d as f64);
        let dropout_probability = period_ns.map(|_| {
            let expected = (self.frames + self.gaps.missing_frames()) as f64;
            ((expected - self.samples_a as f64) / expected).max(0.0)
        });
        MeasuredMocap { rate_hz, noise_m: self.noise_variance_m2.map(f64::sqrt), noise_measured: self.noise_measured, dropout_probability }
    }

    /// The first sample's time (s) and state (velocity over the first
    /// [`START_VELOCITY_WINDOW_S`]).
    pub fn first(&self) -> Option<(f64, Start)> {
        let (t0, p0) = self.first?;
        let (t1, p1) = self.later.unwrap_or((t0, p0));
        Some((t0, start_from(p0, p1, t1 - t0)))
    }

    /// The recording as the closed loop flies it: `cfg` is the replay's
    /// configuration, `trajectory` the reference it tracked when not the
    /// log's own, `summary` what the replay did.
    pub fn recording(self, meta: &record::Params, cfg: &ReplayConfig, trajectory: Option<Arc<dyn Reference>>, summary: &RunSummary) -> Recording {
        let mocap = self.mocap();
        let first = self.first();
        let reference = match trajectory {
            Some(r) => RecordedReference::Trajectory(r),
            None => RecordedReference::Logged(self.knots.unwrap_or_default()),
        };
        Recording {
            meta: meta.clone(),
            cable: cfg.step.cable,
            gains: cfg.step.gains,
            estimator: cfg.step.estimator,
            velocity_filter_hz: cfg.velocity_cutoff_hz,
            reference,
            mocap,
            first,
            last_t_s: self.last_t_s,
            t0_ns: summary.t0_ns.or(self.first_stamp_ns).unwrap_or(0),
        }
    }
}

impl Sink for FlightProbe {
    fn push(&mut self, frame: &Frame) -> Result<Flow, SinkError> {
        let p = [frame.sample.pose_a.position, frame.sample.pose_b.position];
        let stamp = frame.sample.stamp_ns;
        match self.first {
            None => self.first = Some((frame.t, p)),
            Some((t0, _)) if self.later.is_none() && frame.t - t0 >= START_VELOCITY_WINDOW_S => self.later = Some((frame.t, p)),
            Some(_) => {}
        }
        self.gaps.observe(stamp);
        self.first_stamp_ns.get_or_insert(stamp);
        self.last_t_s = frame.t;
        self.frames += 1;
        self.samples_a += 1;
        // The σ the step propagated: measured from the pose streams, or --mocap-sigma.
        if let Some([a, b]) = frame.uncertainty.mocap_sigma {
            self.noise_variance_m2 = Some((a.norm_squared() + b.norm_squared()) / 6.0);
            self.noise_measured = frame.uncertainty.mocap_sigma_measured;
        }
        if let Some(k) = self.knots.as_mut() {
            k.push((frame.t, frame.desired));
        }
        Ok(CONTINUE)
    }

    fn skipped(&mut self, skip: &Skip) -> Result<Flow, SinkError> {
        if skip.reason.drops_sample() {
            self.samples_a += 1;
        }
        Ok(CONTINUE)
    }
}
