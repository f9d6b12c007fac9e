//! Column buffers for the 3-D scene: each entity's rows are kept as plain
//! vectors and sent with one `send_columns` call per batch, so each component
//! is serialized once per batch instead of once per row. Styling (colors,
//! radii) is logged once as static data and applies to every row.

use rerun::{Arrows3D, Ellipsoids3D, LineStrips3D, Points3D, Quaternion, RecordingStream, TimeColumn, Transform3D};

use super::RerunError;

/// What one entity's rows hold.
#[derive(Debug)]
enum Data {
    /// A pose per row.
    Transform { translations: Vec<[f32; 3]>, quaternions: Vec<Quaternion> },
    /// One point per row.
    Point { positions: Vec<[f32; 3]> },
    /// Some line strips per row.
    Strips { strips: Vec<Vec<[f32; 3]>>, per_row: Vec<usize> },
    /// Two labelled arrows per row (one per quadrotor).
    Arrows { vectors: Vec<[f32; 3]>, origins: Vec<[f32; 3]>, labels: Vec<String> },
    /// One oriented ellipsoid per row.
    Ellipsoid { centers: Vec<[f32; 3]>, half_sizes: Vec<[f32; 3]>, quaternions: Vec<Quaternion> },
}

/// The buffered rows of one entity, with their flight time and sample index.
#[derive(Debug)]
pub struct EntityColumns {
    path: &'static str,
    flight_time_s: Vec<f64>,
    sample: Vec<i64>,
    data: Data,
}

impl EntityColumns {
    fn new(path: &'static str, data: Data) -> Self {
        Self { path, flight_time_s: Vec::new(), sample: Vec::new(), data }
    }

    pub fn transforms(path: &'static str) -> Self {
        Self::new(path, Data::Transform { translations: Vec::new(), quaternions: Vec::new() })
    }

    pub fn points(path: &'static str) -> Self {
        Self::new(path, Data::Point { positions: Vec::new() })
    }

    pub fn strips(path: &'static str) -> Self {
        Self::new(path, Data::Strips { strips: Vec::new(), per_row: Vec::new() })
    }

    pub fn arrows(path: &'static str) -> Self {
        Self::new(path, Data::Arrows { vectors: Vec::new(), origins: Vec::new(), labels: Vec::new() })
    }

    pub fn ellipsoids(path: &'static str) -> Self {
        Self::new(path, Data::Ellipsoid { centers: Vec::new(), half_sizes: Vec::new(), quaternions: Vec::new() })
    }

    /// The entity path.
    pub fn path(&self) -> &'static str {
        self.path
    }

    fn stamp(&mut self, t: f64, sample: i64) {
        self.flight_time_s.push(t);
        self.sample.push(sample);
    }

    pub fn push_transform(&mut self, t: f64, sample: i64, translation: [f32; 3], quaternion: Quaternion) {
        if let Data::Transform { translations, quaternions } = &mut self.data {
            translations.push(translation);
            quaternions.push(quaternion);
            self.stamp(t, sample);
        }
    }

    pub fn push_point(&mut self, t: f64, sample: i64, position: [f32; 3]) {
        if let Data::Point { positions } = &mut self.data {
            positions.push(position);
            self.stamp(t, sample);
        }
    }

    pub fn push_strips(&mut self, t: f64, sample: i64, row: impl IntoIterator<Item = Vec<[f32; 3]>>) {
        if let Data::Strips { strips, per_row } = &mut self.data {
            let before = strips.len();
            strips.extend(row);
            per_row.push(strips.len() - before);
            self.stamp(t, sample);
        }
    }

    pub fn push_arrows(&mut self, t: f64, sample: i64, row_vectors: [[f32; 3]; 2], row_origins: [[f32; 3]; 2], row_labels: [String; 2]) {
        if let Data::Arrows { vectors, origins, labels } = &mut self.data {
            vectors.extend(row_vectors);
            origins.extend(row_origins);
            labels.extend(row_labels);
            self.stamp(t, sample);
        }
    }

    pub fn push_ellipsoid(&mut self, t: f64, sample: i64, center: [f32; 3], half_size: [f32; 3], quaternion: Quaternion) {
        if let Data::Ellipsoid { centers, half_sizes, quaternions } = &mut self.data {
            centers.push(center);
            half_sizes.push(half_size);
            quaternions.push(quaternion);
            self.stamp(t, sample);
        }
    }

    /// Send the buffered rows as one chunk and clear the buffer.
    pub fn send(&mut self, rec: &RecordingStream) -> Result<(), RerunError> {
        let rows = self.sample.len();
        if rows == 0 {
            return Ok(());
        }
        let times = [
            TimeColumn::new_duration_secs(super::TIMELINE_FLIGHT_TIME, self.flight_time_s.drain(..)),
            TimeColumn::new_sequence(super::TIMELINE_SAMPLE, self.sample.drain(..)),
        ];
        match &mut self.data {
            Data::Transform { translations, quaternions } => {
                let transforms = Transform3D::update_fields().with_many_translation(translations.drain(..)).with_many_quaternion(quaternions.drain(..));
                rec.send_columns(self.path, times, transforms.columns_of_unit_batches()?)?;
            }
            Data::Point { positions } => {
                rec.send_columns(self.path, times, Points3D::new(positions.drain(..)).columns_of_unit_batches()?)?;
            }
            Data::Strips { strips, per_row } => {
                let lengths: Vec<usize> = std::mem::take(per_row);
                rec.send_columns(self.path, times, LineStrips3D::new(strips.drain(..)).columns(lengths)?)?;
            }
            Data::Arrows { vectors, origins, labels } => {
                let arrows = Arrows3D::from_vectors(vectors.drain(..)).with_origins(origins.drain(..)).with_labels(labels.drain(..));
                rec.send_columns(self.path, times, arrows.columns(std::iter::repeat_n(2, rows))?)?;
            }
            Data::Ellipsoid { centers, half_sizes, quaternions } => {
                let ellipsoids =
                    Ellipsoids3D::update_fields().with_centers(centers.drain(..)).with_half_sizes(half_sizes.drain(..)).with_quaternions(quaternions.drain(..));
                rec.send_columns(self.path, times, ellipsoids.columns_of_unit_batches()?)?;
            }
        }
        Ok(())
    }
}
