//! The crate's typed error. Every variant names the file, topic or field it
//! concerns, so the binary can print it on one line.

use std::path::PathBuf;

/// What can go wrong while recording, reading, recovering or importing.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("{path}: {err}")]
    Io { path: PathBuf, err: std::io::Error },
    #[error("{path}: {what}")]
    BadFile { path: PathBuf, what: String },
    #[error("topic {topic}: {what}")]
    BadMessage { topic: String, what: String },
    #[error("ROS 1 {type_name}: {what}")]
    Ros1 { type_name: String, what: String },
    #[error("CDR {type_name}: {what}")]
    Cdr { type_name: &'static str, what: String },
    #[error("write failed: {0}")]
    Write(String),
    #[error("recorder: {0}")]
    Recorder(String),
    #[error("metadata key {key}: {what}")]
    Param { key: String, what: String },
    #[error("{path}: topic {topic} not found; topics present: {present}")]
    MissingTopic { path: PathBuf, topic: String, present: String },
    #[error("{path}:{row}: {what}")]
    Csv { path: PathBuf, row: u64, what: String },
}

pub type Result<T, E = RecordError> = std::result::Result<T, E>;

impl RecordError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        RecordError::Io { path: path.into(), err: source }
    }
    pub(crate) fn bad_file(path: impl Into<PathBuf>, what: impl Into<String>) -> Self {
        RecordError::BadFile { path: path.into(), what: what.into() }
    }
}
