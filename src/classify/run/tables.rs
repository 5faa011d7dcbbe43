//! Parquet and CSV tables of the bird's-eye view (polars), written atomically (temporary file + rename).

use std::fs::File;
use std::path::{Path, PathBuf};

use polars::prelude::*;

use super::ClassifyError;
use crate::classify::record::{Record, Value};

fn frame(records: &[Record]) -> PolarsResult<DataFrame> {
    let Some(first) = records.first() else {
        return Ok(DataFrame::empty());
    };
    let mut cols = Vec::with_capacity(first.len());
    for (k, (name, proto)) in first.iter().enumerate() {
        let cell = |r: &Record| r.get(k).map(|(_, v)| v.clone());
        let col = match proto {
            Value::Text(_) => {
                let v: Vec<String> = records.iter().map(|r| cell(r).map(|v| v.to_string()).unwrap_or_default()).collect();
                Column::new(name.as_str().into(), v)
            }
            Value::Num(_) => {
                let v: Vec<Option<f64>> = records
                    .iter()
                    .map(|r| match cell(r) {
                        Some(Value::Num(x)) if x.is_finite() => Some(x),
                        Some(Value::Int(i)) => Some(i as f64),
                        _ => None,
                    })
                    .collect();
                Column::new(name.as_str().into(), v)
            }
            Value::Int(_) => {
                let v: Vec<Option<i64>> = records
                    .iter()
                    .map(|r| match cell(r) {
                        Some(Value::Int(i)) => Some(i),
                        _ => None,
                    })
                    .collect();
                Column::new(name.as_str().into(), v)
            }
        };
        cols.push(col);
    }
    DataFrame::new_infer_height(cols)
}

fn atomic(dest: &Path, write: impl FnOnce(File) -> PolarsResult<()>) -> Result<(), ClassifyError> {
    crate::io::atomic::write_atomic(dest, |f| write(f).map_err(std::io::Error::other))
        .map_err(|e| ClassifyError::Table { path: dest.to_path_buf(), detail: e.to_string() })
}

/// Writes `records` as `<base>.parquet` and `<base>.csv`; returns both paths.
pub fn write_tables(records: &[Record], base: &Path) -> Result<[PathBuf; 2], ClassifyError> {
    let pq = base.with_extension("parquet");
    let csv = base.with_extension("csv");
    let mut df = frame(records).map_err(|e| ClassifyError::Table { path: pq.clone(), detail: e.to_string() })?;
    atomic(&pq, |f| ParquetWriter::new(f).finish(&mut df).map(|_| ()))?;
    atomic(&csv, |f| {
        let mut w = std::io::BufWriter::new(f);
        CsvWriter::new(&mut w).include_header(true).finish(&mut df)?;
        std::io::Write::flush(&mut w).map_err(PolarsError::from)?;
        w.into_inner().map_err(|e| PolarsError::from(e.into_error()))?.sync_all().map_err(PolarsError::from)
    })?;
    Ok([pq, csv])
}
