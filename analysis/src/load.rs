//! The load in the reports: [`LoadSink`] gathers the frames' load (a known
//! mass, or `--load auto`'s force-balance estimate) into the stats JSON's
//! `load` object ([`LoadReport`]) and the report's plot of the mass over time.
//!
//! Times are seconds from the first frame (the first pose replayed). The
//! mass of `--load auto` is the mean (and population σ) of the estimate over
//! the hooked frames at least [`replay::load::SETTLE_S`] after the hook and
//! before the release, so the lift and the set-down are left out.

use replay::load::SETTLE_S;
use replay::{CONTINUE, Flow, Frame, Needs, Sink, SinkError};
use serde::{Deserialize, Serialize};

use crate::decimate::MinMaxDecimator;
use crate::html::DEFAULT_MAX_POINTS;

/// The stats JSON's `load` object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LoadReport {
    /// The load's mass, kg: the estimate's mean while hooked (`auto`; 0 if
    /// no load was found), or the mass given (`known`).
    pub mass_kg: f64,
    /// Population σ of the estimate over the same frames, kg (0 for a known load).
    pub mass_std_kg: f64,
    /// When the load was hooked and set down, seconds from the first pose
    /// (`null`: never, or not within the flight).
    pub hooked_at_s: Option<f64>,
    pub released_at_s: Option<f64>,
    /// `auto` (found from the force balance) or `known`.
    pub source: String,
}

/// Collects the frames' load.
#[derive(Debug, Clone)]
pub struct LoadSink {
    first_t: Option<f64>,
    /// Frames with a load setting, and with a force-balance estimate.
    frames: u64,
    estimates: u64,
    /// (t, estimate) of the hooked frames.
    hooked: Vec<(f64, f64)>,
    /// The last frame's events (auto) and the known load's window.
    events: (Option<f64>, Option<f64>),
    known: Option<KnownSpan>,
    /// The estimate (auto) or the hung mass (known) over time, kg.
    series: MinMaxDecimator,
}

/// The known load: its mass and the first and last frame it hung at.
#[derive(Debug, Clone, Copy)]
struct KnownSpan {
    mass_kg: f64,
    first: Option<f64>,
    last: Option<f64>,
    last_t: f64,
}

impl Default for LoadSink {
    fn default() -> Self {
        LoadSink {
            first_t: None,
            frames: 0,
            estimates: 0,
            hooked: Vec::new(),
            events: (None, None),
            known: None,
            series: MinMaxDecimator::new(DEFAULT_MAX_POINTS),
        }
    }
}

impl LoadSink {
    /// Frames that had a force-balance estimate (0: the log has no logged
    /// controls, or `--load auto` was not asked for).
    pub fn estimates(&self) -> u64 {
        self.estimates
    }

    /// The mass over time, kg, decimated for plotting.
    pub fn series(&self) -> Vec<(f64, f64)> {
        self.series.points()
    }

    /// The `load` object, if the replay had a load setting.
    pub fn report(&self) -> Option<LoadReport> {
        if self.frames == 0 {
            return None;
        }
        let from_first = |t: Option<f64>| t.map(|t| t - self.first_t.unwrap_or(0.0));
        if let Some(k) = self.known {
            let released = k.last.filter(|&l| l < k.last_t);
            return Some(LoadReport {
                mass_kg: k.mass_kg,
                mass_std_kg: 0.0,
                hooked_at_s: from_first(k.first),
                released_at_s: from_first(released),
                source: "known".into(),
            });
        }
        let (hooked_at, released_at) = self.events;
        let (mass_kg, mass_std_kg) = match hooked_at {
            Some(h) => self.mean_std(h + SETTLE_S, released_at.map_or(f64::INFINITY, |r| r - SETTLE_S)),
            None => (0.0, 0.0),
        };
        Some(LoadReport { mass_kg, mass_std_kg, hooked_at_s: from_first(hooked_at), released_at_s: from_first(released_at), source: "auto".into() })
    }

    /// Mean and population σ of the hooked estimates in [from, to] (all of
    /// them if that leaves none: a short hook).
    fn mean_std(&self, from: f64, to: f64) -> (f64, f64) {
        let inside: Vec<f64> = self.hooked.iter().filter(|(t, _)| *t >= from && *t <= to).map(|x| x.1).collect();
        let values = if inside.is_empty() { self.hooked.iter().map(|x| x.1).collect() } else { inside };
        if values.is_empty() {
            return (0.0, 0.0);
        }
        let n = values.len() as f64;
        let mu = values.iter().sum::<f64>() / n;
        (mu, (values.iter().map(|v| (v - mu).powi(2)).sum::<f64>() / n).sqrt())
    }
}

impl Sink for LoadSink {
    /// The frame's load alone.
    fn needs(&self) -> Needs {
        Needs::ESTIMATE
    }

    fn push(&mut self, frame: &Frame) -> Result<Flow, SinkError> {
        let t = frame.t;
        self.first_t.get_or_insert(t);
        let Some(load) = frame.load else { return Ok(CONTINUE) };
        self.frames += 1;
        if !load.auto {
            self.known_frame(t, load.mass_kg);
            return Ok(CONTINUE);
        }
        self.events = (load.hooked_at, load.released_at);
        if let Some(m) = load.estimate_kg {
            self.estimates += 1;
            self.series.push(t, m);
            if load.hooked {
                self.hooked.push((t, m));
            }
        }
        Ok(CONTINUE)
    }
}

impl LoadSink {
    /// A frame of a known load (no estimate): the mass it hung, if any.
    fn known_frame(&mut self, t: f64, mass_kg: f64) {
        self.series.push(t, mass_kg);
        let k = self.known.get_or_insert(KnownSpan { mass_kg, first: None, last: None, last_t: t });
        k.last_t = t;
        if mass_kg > 0.0 {
            k.mass_kg = mass_kg;
            k.first.get_or_insert(t);
            k.last = Some(t);
        }
    }
}
