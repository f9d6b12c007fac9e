//! Time series at the full sample rate, buffered as columns and sent in bulk
//! with `send_columns` (one chunk per series per batch), so memory stays
//! bounded by the batch size however long the flight is.

use rerun::{RecordingStream, Scalars, SeriesLines, TimeColumn};

use super::RerunError;
use super::style;
use crate::Frame;

/// The per-axis quantities of the paper: lowest point x, y, z (m), yaw ψ (rad)
/// and half-span s (m).
pub const AXES: [&str; 5] = ["x", "y", "z", "psi", "s"];

/// One scalar series: its entity path and the rows buffered since the last send.
#[derive(Debug)]
struct Series {
    path: String,
    flight_time_s: Vec<f64>,
    sample: Vec<i64>,
    value: Vec<f64>,
}

impl Series {
    fn new(path: String, capacity: usize) -> Self {
        Self { path, flight_time_s: Vec::with_capacity(capacity), sample: Vec::with_capacity(capacity), value: Vec::with_capacity(capacity) }
    }

    fn push(&mut self, t: f64, sample: i64, value: f64) {
        self.flight_time_s.push(t);
        self.sample.push(sample);
        self.value.push(value);
    }

    /// Send the buffered rows as one chunk and clear the buffer.
    fn send(&mut self, rec: &RecordingStream) -> Result<(), RerunError> {
        if self.value.is_empty() {
            return Ok(());
        }
        let times = [
            TimeColumn::new_duration_secs(super::TIMELINE_FLIGHT_TIME, self.flight_time_s.drain(..)),
            TimeColumn::new_sequence(super::TIMELINE_SAMPLE, self.sample.drain(..)),
        ];
        let columns = Scalars::new(self.value.drain(..)).columns_of_unit_batches()?;
        rec.send_columns(self.path.as_str(), times, columns)?;
        Ok(())
    }
}

/// Which series of an axis a row belongs to.
#[derive(Debug, Clone, Copy)]
enum Kind {
    Desired,
    Estimated,
    True,
    Error,
}

impl Kind {
    const ALL: [Kind; 4] = [Kind::Desired, Kind::Estimated, Kind::True, Kind::Error];

    fn path(self, axis: &str) -> String {
        match self {
            Kind::Desired => format!("series/{axis}/desired"),
            Kind::Estimated => format!("series/{axis}/estimated"),
            Kind::True => format!("series/{axis}/true"),
            Kind::Error => format!("errors/{axis}"),
        }
    }

    fn label(self, axis: &str) -> String {
        let axis = if axis == "psi" { "ψ" } else { axis };
        match self {
            Kind::Desired => format!("{axis} desired"),
            Kind::Estimated => format!("{axis} estimated"),
            Kind::True => format!("{axis} true"),
            Kind::Error => format!("{axis} error (desired − estimated)"),
        }
    }

    fn color(self) -> [u8; 4] {
        match self {
            Kind::Desired => style::DESIRED,
            Kind::Estimated => style::ESTIMATED,
            Kind::True => style::TRUE,
            Kind::Error => style::ERROR,
        }
    }
}

/// The buffered time series of a flight: desired, estimated, true (when the
/// frame has ground truth) and error, per axis.
#[derive(Debug)]
pub struct SeriesBuffer {
    /// Indexed [axis][kind] in the order of [`AXES`] and `Kind::ALL`.
    series: Vec<[Series; 4]>,
    batch_rows: usize,
    rows_buffered: usize,
    /// Rows pushed in total, and `send_columns` batches sent.
    pub rows: u64,
    pub batches: u64,
}

impl SeriesBuffer {
    /// `batch_rows` rows are buffered before the columns are sent.
    pub fn new(batch_rows: usize) -> Self {
        let batch_rows = batch_rows.max(1);
        let capacity = batch_rows.min(16_384);
        let series = AXES.iter().map(|axis| Kind::ALL.map(|kind| Series::new(kind.path(axis), capacity))).collect();
        Self { series, batch_rows, rows_buffered: 0, rows: 0, batches: 0 }
    }

    /// Log the static styling (names, colors) of every series.
    pub fn log_styles(rec: &RecordingStream) -> Result<(), RerunError> {
        for axis in AXES {
            for kind in Kind::ALL {
                let style = SeriesLines::new().with_names([kind.label(axis)]).with_colors([kind.color()]).with_widths([1.5]);
                rec.log_static(kind.path(axis), &style)?;
            }
        }
        Ok(())
    }

    /// Buffer one frame's row; send the batch when it is full.
    pub fn push(&mut self, rec: &RecordingStream, frame: &Frame) -> Result<(), RerunError> {
        let t = frame.t;
        let n = frame.sample.index as i64;
        let desired = desired_values(frame);
        let estimated = estimated_values(frame);
        let truth = true_values(frame);
        let errors = [frame.errors.x, frame.errors.y, frame.errors.z, frame.errors.psi, frame.errors.s];
        for (i, series) in self.series.iter_mut().enumerate() {
            series[0].push(t, n, desired[i]);
            series[1].push(t, n, estimated[i]);
            if let Some(value) = truth[i] {
                series[2].push(t, n, value);
            }
            series[3].push(t, n, errors[i]);
        }
        self.rows += 1;
        self.rows_buffered += 1;
        if self.rows_buffered >= self.batch_rows {
            self.send(rec)?;
        }
        Ok(())
    }

    /// Send every buffered row now.
    pub fn send(&mut self, rec: &RecordingStream) -> Result<(), RerunError> {
        if self.rows_buffered == 0 {
            return Ok(());
        }
        for series in self.series.iter_mut().flatten() {
            series.send(rec)?;
        }
        self.rows_buffered = 0;
        self.batches += 1;
        Ok(())
    }
}

fn desired_values(frame: &Frame) -> [f64; 5] {
    let d = &frame.desired;
    [d.lowest_point.x, d.lowest_point.y, d.lowest_point.z, d.yaw, d.half_span]
}

fn estimated_values(frame: &Frame) -> [f64; 5] {
    let e = &frame.estimate;
    [e.lowest_point.x, e.lowest_point.y, e.lowest_point.z, e.yaw, e.half_span]
}

/// The true x, y, z of the lowest point, and ψ and s from the true positions
/// of the quadrotors, where the frame has them.
fn true_values(frame: &Frame) -> [Option<f64>; 5] {
    let Some(truth) = frame.sample.truth.as_ref() else {
        return [None; 5];
    };
    let lowest = truth.lowest_point;
    let (psi, s) = match (truth.position_a, truth.position_b) {
        (Some(a), Some(b)) => {
            let (dx, dy) = (b.x - a.x, b.y - a.y);
            (Some((-dx).atan2(dy)), Some(0.5 * dx.hypot(dy)))
        }
        _ => (None, None),
    };
    [lowest.map(|p| p.x), lowest.map(|p| p.y), lowest.map(|p| p.z), psi, s]
}
