//! The per-sample table (`--table samples.parquet` or `.csv`): one row per
//! frame, written by polars. Rows are gathered into column Vecs and flushed as
//! a DataFrame every [`BATCH_ROWS`] rows (one Parquet row group each), so
//! memory stays flat however long the flight.
//!
//! Columns, in order ([`TABLE_COLUMNS`]): `stamp_ns` (i64, header stamp of
//! A), `index` (u64), then f64: `t` (s); `{x,y,z,psi,s}_desired` and
//! `{x,y,z,psi,s}_estimated` (m, ψ in rad); `error_{x,y,z,psi,s}` (desired −
//! estimated) and `error_norm` (m); `quad_{a,b}_{x,y,z}` (mocap positions, m);
//! `quad_{a,b}_{x,y,z}_desired` (the mapped quadrotor setpoints, m);
//! `force_desired_{a,b}_{x,y,z}` and `thrust_{a,b}` (N, the re-run controller);
//! `cable_force_{a,b}_{x,y,z}` (N, estimated force of the cable on A and B);
//! `catenary_a` (m) and `sag` (m) of the estimated shape.

use std::fs::File;
use std::path::{Path, PathBuf};

use polars::prelude::*;
use replay::{CONTINUE, Flow, Frame, RunSummary, Sink, SinkError};

use crate::AnalysisError;

/// Rows per flush (and per Parquet row group).
pub const BATCH_ROWS: usize = 65_536;

type Getter = fn(&Frame) -> f64;

/// The f64 columns after `stamp_ns` and `index`, with how to read each from a frame.
const FLOAT_COLUMNS: &[(&str, Getter)] = &[
    ("t", |f| f.t),
    ("x_desired", |f| f.desired.lowest_point.x),
    ("y_desired", |f| f.desired.lowest_point.y),
    ("z_desired", |f| f.desired.lowest_point.z),
    ("psi_desired", |f| f.desired.yaw),
    ("s_desired", |f| f.desired.half_span),
    ("x_estimated", |f| f.estimate.lowest_point.x),
    ("y_estimated", |f| f.estimate.lowest_point.y),
    ("z_estimated", |f| f.estimate.lowest_point.z),
    ("psi_estimated", |f| f.estimate.yaw),
    ("s_estimated", |f| f.estimate.half_span),
    ("error_x", |f| f.errors.x),
    ("error_y", |f| f.errors.y),
    ("error_z", |f| f.errors.z),
    ("error_psi", |f| f.errors.psi),
    ("error_s", |f| f.errors.s),
    ("error_norm", |f| f.errors.position_norm()),
    ("quad_a_x", |f| f.sample.pose_a.position.x),
    ("quad_a_y", |f| f.sample.pose_a.position.y),
    ("quad_a_z", |f| f.sample.pose_a.position.z),
    ("quad_b_x", |f| f.sample.pose_b.position.x),
    ("quad_b_y", |f| f.sample.pose_b.position.y),
    ("quad_b_z", |f| f.sample.pose_b.position.z),
    ("quad_a_x_desired", |f| f.setpoint_a.position.x),
    ("quad_a_y_desired", |f| f.setpoint_a.position.y),
    ("quad_a_z_desired", |f| f.setpoint_a.position.z),
    ("quad_b_x_desired", |f| f.setpoint_b.position.x),
    ("quad_b_y_desired", |f| f.setpoint_b.position.y),
    ("quad_b_z_desired", |f| f.setpoint_b.position.z),
    ("force_desired_a_x", |f| f.control_a.force_desired.x),
    ("force_desired_a_y", |f| f.control_a.force_desired.y),
    ("force_desired_a_z", |f| f.control_a.force_desired.z),
    ("thrust_a", |f| f.control_a.thrust),
    ("force_desired_b_x", |f| f.control_b.force_desired.x),
    ("force_desired_b_y", |f| f.control_b.force_desired.y),
    ("force_desired_b_z", |f| f.control_b.force_desired.z),
    ("thrust_b", |f| f.control_b.thrust),
    ("cable_force_a_x", |f| f.estimate.force_a.x),
    ("cable_force_a_y", |f| f.estimate.force_a.y),
    ("cable_force_a_z", |f| f.estimate.force_a.z),
    ("cable_force_b_x", |f| f.estimate.force_b.x),
    ("cable_force_b_y", |f| f.estimate.force_b.y),
    ("cable_force_b_z", |f| f.estimate.force_b.z),
    ("catenary_a", |f| f.estimate.a),
    ("sag", |f| f.estimate.sag),
];

/// Every column name of the table, in order.
pub fn table_columns() -> Vec<&'static str> {
    let mut names = vec!["stamp_ns", "index"];
    names.extend(FLOAT_COLUMNS.iter().map(|(n, _)| *n));
    names
}

/// The file format, from the extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TableFormat {
    Parquet,
    Csv,
}

impl TableFormat {
    /// `.parquet` or `.csv` (any case); anything else is an error naming the path.
    pub fn from_path(path: &Path) -> Result<Self, AnalysisError> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("parquet") => Ok(TableFormat::Parquet),
            Some("csv") => Ok(TableFormat::Csv),
            _ => Err(AnalysisError::UnknownFormat { path: path.to_path_buf() }),
        }
    }
}

/// A batched polars writer of either format (one per table: its size does not matter).
#[allow(clippy::large_enum_variant)]
pub(crate) enum TableWriter {
    Parquet(polars::io::parquet::write::BatchedWriter<File>),
    Csv(polars::io::csv::write::BatchedWriter<File>),
}

impl TableWriter {
    /// Create `path` for frames of `schema`.
    pub(crate) fn create(path: &Path, schema: &Schema) -> Result<Self, AnalysisError> {
        let format = TableFormat::from_path(path)?;
        let file = File::create(path).map_err(|source| AnalysisError::Io { path: path.to_path_buf(), source })?;
        // Unbuffered: polars hands the file whole pages and CSV chunks, and
        // with no buffer in between nothing is left unflushed after `finish`.
        let out = file;
        let table_err = |source| AnalysisError::Table { path: path.to_path_buf(), source };
        Ok(match format {
            TableFormat::Parquet => {
                TableWriter::Parquet(ParquetWriter::new(out).with_compression(ParquetCompression::Snappy).batched(schema).map_err(table_err)?)
            }
            TableFormat::Csv => TableWriter::Csv(CsvWriter::new(out).include_header(true).batched(schema).map_err(table_err)?),
        })
    }

    pub(crate) fn write(&mut self, df: &DataFrame) -> PolarsResult<()> {
        match self {
            TableWriter::Parquet(w) => w.write_batch(df),
            TableWriter::Csv(w) => w.write_batch(df),
        }
    }

    pub(crate) fn finish(&mut self) -> PolarsResult<()> {
        match self {
            TableWriter::Parquet(w) => w.finish().map(|_| ()),
            TableWriter::Csv(w) => w.finish(),
        }
    }
}

/// Column buffers for one batch of rows.
#[derive(Debug, Default)]
struct Batch {
    stamp_ns: Vec<i64>,
    index: Vec<u64>,
    floats: Vec<Vec<f64>>,
}

impl Batch {
    fn new() -> Self {
        Batch {
            stamp_ns: Vec::with_capacity(BATCH_ROWS),
            index: Vec::with_capacity(BATCH_ROWS),
            floats: FLOAT_COLUMNS.iter().map(|_| Vec::with_capacity(BATCH_ROWS)).collect(),
        }
    }

    fn push(&mut self, frame: &Frame) {
        self.stamp_ns.push(frame.sample.stamp_ns);
        self.index.push(frame.sample.index);
        for (col, (_, get)) in self.floats.iter_mut().zip(FLOAT_COLUMNS) {
            col.push(get(frame));
        }
    }

    fn len(&self) -> usize {
        self.stamp_ns.len()
    }

    /// The batch as a DataFrame, leaving the buffers empty.
    fn take(&mut self) -> PolarsResult<DataFrame> {
        let mut columns: Vec<Column> = Vec::with_capacity(FLOAT_COLUMNS.len() + 2);
        columns.push(Column::new("stamp_ns".into(), std::mem::take(&mut self.stamp_ns)));
        columns.push(Column::new("index".into(), std::mem::take(&mut self.index)));
        for (col, (name, _)) in self.floats.iter_mut().zip(FLOAT_COLUMNS) {
            columns.push(Column::new((*name).into(), std::mem::take(col)));
        }
        DataFrame::new_infer_height(columns)
    }
}

fn schema() -> Schema {
    let mut fields = vec![Field::new("stamp_ns".into(), DataType::Int64), Field::new("index".into(), DataType::UInt64)];
    fields.extend(FLOAT_COLUMNS.iter().map(|(n, _)| Field::new((*n).into(), DataType::Float64)));
    Schema::from_iter(fields)
}

/// The per-sample table sink: create it on a `.parquet` or `.csv` path, push
/// frames, `finish` (the file is complete only after `finish`).
pub struct TableSink {
    path: PathBuf,
    /// `None` once finished.
    writer: Option<TableWriter>,
    batch: Batch,
    rows: u64,
}

impl TableSink {
    /// Create the output file now (so a bad path fails before the replay).
    pub fn create(path: &Path) -> Result<Self, AnalysisError> {
        let writer = TableWriter::create(path, &schema())?;
        Ok(TableSink { path: path.to_path_buf(), writer: Some(writer), batch: Batch::new(), rows: 0 })
    }

    /// Rows pushed so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    fn flush(&mut self) -> Result<(), AnalysisError> {
        if self.batch.len() == 0 {
            return Ok(());
        }
        let table_err = |source| AnalysisError::Table { path: self.path.clone(), source };
        let df = self.batch.take().map_err(table_err)?;
        match self.writer.as_mut() {
            Some(w) => w.write(&df).map_err(table_err)?,
            None => return Err(AnalysisError::Finished { path: self.path.clone() }),
        }
        self.batch = Batch::new();
        Ok(())
    }
}

impl Sink for TableSink {
    fn push(&mut self, frame: &Frame) -> Result<Flow, SinkError> {
        self.batch.push(frame);
        self.rows += 1;
        if self.batch.len() >= BATCH_ROWS {
            self.flush()?;
        }
        Ok(CONTINUE)
    }

    fn finish(&mut self, _summary: &RunSummary) -> Result<(), SinkError> {
        self.flush()?;
        let path = self.path.clone();
        match self.writer.take() {
            Some(mut w) => {
                w.finish().map_err(|source| AnalysisError::Table { path, source })?;
                tracing::debug!(path = %self.path.display(), rows = self.rows, "wrote the per-sample table");
            }
            None => return Err(AnalysisError::Finished { path }.into()),
        }
        Ok(())
    }
}

/// Read a table this crate wrote (`.parquet` or `.csv`) into a DataFrame.
pub fn read_table(path: &Path) -> Result<DataFrame, AnalysisError> {
    let table_err = |source| AnalysisError::Table { path: path.to_path_buf(), source };
    match TableFormat::from_path(path)? {
        TableFormat::Parquet => {
            let file = File::open(path).map_err(|source| AnalysisError::Io { path: path.to_path_buf(), source })?;
            ParquetReader::new(file).finish().map_err(table_err)
        }
        TableFormat::Csv => {
            CsvReadOptions::default().with_has_header(true).try_into_reader_with_file_path(Some(path.to_path_buf())).and_then(|r| r.finish()).map_err(table_err)
        }
    }
}
