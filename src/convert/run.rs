//! `opcycle convert`: CAN text exports become MCAP in the form ingest accepts.
//!
//! Inputs: `candump -L` logs (`(1436509052.249713) can0 18FEF100#FFFF...`), candump's default console
//! format with a `-t` option (`(000.005001)  can0  18FEF100   [8]  FF FF ...`, see [`super::candump_long`];
//! relative `-td`/`-tz` stamps need a start time) and the frame CSV of
//! CSS Electronics exports (`timestamp_s,can_id,dlc,data_hex`, times relative to the log start,
//! so a start time must be given). Output: one `can_msgs/msg/Frame` (CDR) message per frame on
//! `/can0/frames`, with the identity as an `opcycle.identity` metadata record.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::formats::can::candump_long::{CandumpLongParser, CandumpTimestamps, LongSniff, sniff_long};
use crate::formats::can::cantext;
use crate::mcapio::write::{OutMcap, OutOptions};
use crate::mcapio::{IDENTITY_METADATA, McapIoError, ros2};

/// Which text format the input is in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CanTextFormat {
    /// `candump -L`.
    Candump,
    /// candump's default console format, with the `-t` option it was printed with.
    CandumpLong(CandumpTimestamps),
    /// CSS Electronics CSV (`timestamp_s,can_id,dlc,data_hex`).
    CssCsv,
}

impl CanTextFormat {
    /// The `--format` names, in the order of [`CanTextFormat::from_name`].
    pub const NAMES: [&'static str; 6] = ["candump", "candump-ta", "candump-tA", "candump-td", "candump-tz", "css-csv"];

    /// The format of a `--format` name (`candump` is `candump -L`).
    pub fn from_name(name: &str) -> Option<CanTextFormat> {
        Some(match name {
            "candump" => CanTextFormat::Candump,
            "candump-ta" => CanTextFormat::CandumpLong(CandumpTimestamps::Absolute),
            "candump-tA" => CanTextFormat::CandumpLong(CandumpTimestamps::AbsoluteDate),
            "candump-td" => CanTextFormat::CandumpLong(CandumpTimestamps::Delta),
            "candump-tz" => CanTextFormat::CandumpLong(CandumpTimestamps::Zero),
            "css-csv" => CanTextFormat::CssCsv,
            _ => return None,
        })
    }

    /// Guesses the format from the first non-empty, non-comment line. candump's relative (`-td`/`-tz`) and
    /// stamp-less forms are not guessed (see [`CanTextFormat::sniff_why`]).
    pub fn sniff(text: &str) -> Option<CanTextFormat> {
        let line = text.lines().map(str::trim).find(|l| !l.is_empty() && !l.starts_with('#'))?;
        if let Some(LongSniff::Known(ts)) = sniff_long(line) {
            return Some(CanTextFormat::CandumpLong(ts));
        }
        if sniff_long(line).is_some() {
            return None;
        }
        if line.starts_with('(') {
            Some(CanTextFormat::Candump)
        } else if line.starts_with("timestamp_s") || line.split(',').count() == 4 {
            Some(CanTextFormat::CssCsv)
        } else {
            None
        }
    }
}

/// Identity written into the converted file.
#[derive(Clone, Debug)]
pub struct Identity {
    /// Customer.
    pub customer: String,
    /// Vehicle.
    pub vehicle: String,
    /// Log id.
    pub log_id: String,
}

/// Why a conversion failed.
#[derive(Debug, thiserror::Error)]
pub enum ConvertError {
    /// The input could not be read.
    #[error("{path}: cannot read: {source}")]
    Read {
        /// Input file.
        path: PathBuf,
        /// OS error.
        source: std::io::Error,
    },
    /// The input's format is not recognised.
    #[error("{path}: not a candump -L log nor a timestamp_s,can_id,dlc,data_hex CSV; pass --format")]
    Format {
        /// Input file.
        path: PathBuf,
    },
    /// A line is malformed.
    #[error("{path}: {source}")]
    Line {
        /// Input file.
        path: PathBuf,
        /// The parser's error (with the line number).
        source: crate::formats::can::CanError,
    },
    /// Time went backwards.
    #[error("{path}: line {line}: time goes backwards ({t_s:.6} s after {prev_s:.6} s); sort the export by time")]
    Backwards {
        /// Input file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// This frame's time, s.
        t_s: f64,
        /// The previous frame's time, s.
        prev_s: f64,
    },
    /// The CSV needs a start time.
    #[error("{path}: CSS CSV times are relative: pass --start (Unix seconds or RFC 3339 UTC)")]
    NeedStart {
        /// Input file.
        path: PathBuf,
    },
    /// candump `-td`/`-tz` output needs a start time.
    #[error("{path}: candump {option} times are relative: pass --start (Unix seconds or RFC 3339 UTC of the first frame)")]
    NeedStartCandump {
        /// Input file.
        path: PathBuf,
        /// `-td` or `-tz`.
        option: &'static str,
    },
    /// candump's relative stamps do not tell `-td` from `-tz`.
    #[error("{path}: candump output with relative times: pass --format candump-td (delta) or candump-tz (since the first frame), and --start")]
    CandumpRelativeAmbiguous {
        /// Input file.
        path: PathBuf,
    },
    /// candump's console output without `-t` has no times.
    #[error("{path}: candump output without timestamps cannot be converted: record with candump -L (log format) or -ta")]
    CandumpNoTimestamps {
        /// Input file.
        path: PathBuf,
    },
    /// Writing failed.
    #[error(transparent)]
    Write(#[from] McapIoError),
}

/// Converts one CAN text export to MCAP; returns the number of frames written.
pub fn convert(input: &Path, format: Option<CanTextFormat>, start_ns: Option<u64>, identity: &Identity, dest: &Path) -> Result<u64, ConvertError> {
    let text = std::fs::read_to_string(input).map_err(|source| ConvertError::Read { path: input.to_path_buf(), source })?;
    let fmt = match format.or_else(|| CanTextFormat::sniff(&text)) {
        Some(f) => f,
        None => {
            let path = input.to_path_buf();
            let first = text.lines().map(str::trim).find(|l| !l.is_empty() && !l.starts_with('#')).unwrap_or("");
            return Err(match sniff_long(first) {
                Some(LongSniff::Relative) => ConvertError::CandumpRelativeAmbiguous { path },
                Some(LongSniff::NoTimestamp) => ConvertError::CandumpNoTimestamps { path },
                _ => ConvertError::Format { path },
            });
        }
    };
    let mut long = match fmt {
        CanTextFormat::CandumpLong(ts) if ts.is_relative() => {
            let t0 = start_ns.ok_or_else(|| ConvertError::NeedStartCandump { path: input.to_path_buf(), option: ts.option() })?;
            Some(CandumpLongParser::new(ts, t0))
        }
        CanTextFormat::CandumpLong(ts) => Some(CandumpLongParser::new(ts, 0)),
        _ => None,
    };
    let mut out = OutMcap::create(dest, OutOptions::default())?;
    let mut ident = BTreeMap::new();
    ident.insert("customer".to_string(), identity.customer.clone());
    ident.insert("vehicle".to_string(), identity.vehicle.clone());
    ident.insert("log_id".to_string(), identity.log_id.clone());
    ident.insert("source".to_string(), input.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default());
    out.metadata(IDENTITY_METADATA, ident)?;
    let ch = out.ros2_channel("/can0/frames", ros2::CAN_FRAME)?;
    let t0 = match fmt {
        CanTextFormat::CssCsv => start_ns.ok_or_else(|| ConvertError::NeedStart { path: input.to_path_buf() })?,
        CanTextFormat::Candump | CanTextFormat::CandumpLong(_) => 0,
    };
    let mut n = 0u64;
    let mut prev = 0u64;
    for (i, line) in text.lines().enumerate() {
        let parsed = match (fmt, long.as_mut()) {
            (_, Some(p)) => p.parse_line(line, i + 1),
            (CanTextFormat::Candump | CanTextFormat::CandumpLong(_), None) => cantext::parse_candump_line(line, i + 1),
            (CanTextFormat::CssCsv, None) => cantext::parse_css_csv_line(line, i + 1, t0),
        };
        let frame = match parsed {
            Ok(Some(f)) => f,
            Ok(None) => continue,
            Err(source) => return Err(ConvertError::Line { path: input.to_path_buf(), source }),
        };
        if frame.t_ns < prev {
            return Err(ConvertError::Backwards {
                path: input.to_path_buf(),
                line: i + 1,
                t_s: frame.t_ns as f64 * 1e-9,
                prev_s: prev as f64 * 1e-9,
            });
        }
        prev = frame.t_ns;
        out.write(ch, frame.t_ns, &ros2::encode_can_frame(&frame))?;
        n += 1;
    }
    out.finish()?;
    Ok(n)
}

pub use crate::formats::time::parse_start;
