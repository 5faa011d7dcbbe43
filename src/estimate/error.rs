//! Errors of the estimate stages (reading station and detector records, writing sOC files).
//! Every variant names the file and, where there is one, the line (CSV) or topic and log time
//! (MCAP), and says what to do.

use std::path::PathBuf;

use crate::mcapio::McapIoError;
use crate::models::EstimateError;

/// What can go wrong in `opcycle estimate weather|traffic`.
#[derive(Debug, thiserror::Error)]
pub enum StageError {
    /// `opcycle estimate road` failed before any file was fitted (usage or configuration).
    #[error(transparent)]
    Road(Box<super::road::RoadStageError>),
    /// A pipeline TOML value that cannot work (checked before any file is read).
    #[error("[{table}] {field}: {problem}")]
    Config {
        /// The TOML table, e.g. `estimate.weather.csv`.
        table: String,
        /// The offending field.
        field: String,
        /// What is wrong and what would work.
        problem: String,
    },
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The input kind has no mapping in the pipeline.
    #[error("{path}: no [{table}] mapping in the pipeline TOML for this kind of input; add one (see docs/estimate-weather-traffic.md)")]
    NoMapping {
        /// The file.
        path: PathBuf,
        /// The missing table.
        table: String,
    },
    /// A mapped column is not in the CSV header.
    #[error("{path}: column `{column}` (mapped to {variable}) is not in the header; the header has: {available}")]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The column named in the TOML.
        column: String,
        /// The variable it was mapped to.
        variable: String,
        /// Header fields.
        available: String,
    },
    /// A CSV line cannot be used (too few fields, unparseable time).
    #[error("{path}:{line}: {detail}")]
    BadLine {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        detail: String,
    },
    /// Time does not increase: a duplicated or backwards timestamp.
    #[error(
        "{path}: {at}: time {time} is {kind} the previous sample's {previous} ({previous_at}); sort the record and remove duplicates (a local-time column repeats an hour when daylight saving ends: use a UTC column)"
    )]
    TimeOrder {
        /// The file.
        path: PathBuf,
        /// Where: `line N` or `topic T message N`.
        at: String,
        /// The offending time (ISO 8601 UTC).
        time: String,
        /// `equal to` (duplicated) or `before` (backwards).
        kind: &'static str,
        /// The previous time.
        previous: String,
        /// Where the previous sample is.
        previous_at: String,
    },
    /// An MCAP message could not be decoded.
    #[error("{path}: topic {topic} at log time {t_ns} ns: {detail}")]
    Decode {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// Log time of the message.
        t_ns: u64,
        /// What failed.
        detail: String,
    },
    /// The record cannot feed the estimators (no samples, sampling too coarse, absurd span).
    #[error("{path}: {detail}")]
    Unusable {
        /// The file.
        path: PathBuf,
        /// What is wrong and what would work.
        detail: String,
    },
    /// The MCAP layer failed (reading an input, writing an output).
    #[error(transparent)]
    Mcap(#[from] McapIoError),
    /// The record is malformed for the estimators.
    #[error("{path}: {source}")]
    Estimate {
        /// The file.
        path: PathBuf,
        /// The estimator's error.
        source: EstimateError,
    },
    /// A JSON output could not be written.
    #[error("{path}: cannot write: {detail}")]
    Write {
        /// The destination.
        path: PathBuf,
        /// What failed.
        detail: String,
    },
}

impl From<crate::estimate::records::mapping::ConfigError> for StageError {
    fn from(e: crate::estimate::records::mapping::ConfigError) -> Self {
        StageError::Config { table: e.table, field: e.field, problem: e.problem }
    }
}
