//! Time-series inputs of the estimate stages: the readers of CSV columns and MCAP topic fields
//! (mapped by [`super::mapping`]), unit conversion, plausibility drops and order checks.
//!
//! Rules (docs/estimate-weather-traffic.md): a missing-value marker or an empty field is a missing
//! sample; a number outside the plausible range is dropped (becomes missing) and reported as a
//! warning; a time equal to or before the previous sample's is an error naming the file, the line
//! (or topic and message) and both times. Nothing is interpolated.

use std::path::Path;

use super::csv::{iso_utc, parse_time, split_line, strip_bom};
use super::mapping::resolved_range;
pub use super::mapping::{CsvColumn, CsvSource, CsvTime, Mapping, RowFilter, TopicField, validate_csv, validate_csv_untimed, validate_mapping};
use super::units::{COMPASS, Compass, Quantity, parse_compass};
pub use super::var::{RawVar, Sample, VarReport, VarSpec};
use crate::estimate::StageError;
use crate::mcapio::soc::{FieldReadError, read_fields};

struct Cleaner {
    factor: f64,
    offset: f64,
    lo: f64,
    hi: f64,
    first_bad: Option<String>,
    first_unparseable: Option<String>,
    /// The rows have times (else `t_s` is the line number and is not printed as a time).
    timed: bool,
}

impl Cleaner {
    fn new(m: &dyn Mapping, q: Quantity) -> Cleaner {
        let (factor, offset) = q.conversion(m.unit()).unwrap_or((f64::NAN, 0.0));
        let (lo, hi) = resolved_range(m, q);
        Cleaner { factor, offset, lo, hi, first_bad: None, first_unparseable: None, timed: true }
    }

    fn value(&mut self, raw: f64, rep: &mut VarReport, at: &str, t_s: f64) -> f64 {
        let v = self.factor * raw + self.offset;
        if v >= self.lo && v <= self.hi {
            return v;
        }
        rep.implausible += 1;
        if self.first_bad.is_none() {
            let when = if self.timed { format!(" ({})", iso_utc(t_s)) } else { String::new() };
            self.first_bad = Some(format!("{at}{when}: {raw} {} = {v:.4} {}", rep.source_unit(), rep.unit));
        }
        f64::NAN
    }

    fn warnings(&self, rep: &VarReport, out: &mut Vec<String>) {
        if let Some(b) = &self.first_bad {
            out.push(format!(
                "{}: {} value(s) outside the plausible range [{}, {}] {} dropped (set valid_min/valid_max to change); first at {b}",
                rep.variable, rep.implausible, self.lo, self.hi, rep.unit
            ));
        }
        if let Some(b) = &self.first_unparseable {
            out.push(format!("{}: {} value(s) are not numbers and were dropped; first at {b}", rep.variable, rep.unparseable));
        }
    }
}

fn order_check(path: &Path, prev: Option<(f64, String)>, t: f64, at: &str) -> Result<(), StageError> {
    if let Some((pt, pat)) = prev
        && t <= pt
    {
        return Err(StageError::TimeOrder {
            path: path.to_path_buf(),
            at: at.to_string(),
            time: iso_utc(t),
            kind: if t == pt { "equal to" } else { "before" },
            previous: iso_utc(pt),
            previous_at: pat,
        });
    }
    Ok(())
}

/// Reads the mapped columns of a CSV file. Returns the variables and warnings.
pub fn read_csv<V>(path: &Path, src: &CsvSource<V>, vars: &[VarSpec<'_, CsvColumn>]) -> Result<(Vec<RawVar>, Vec<String>), StageError> {
    let bytes = std::fs::read(path).map_err(|source| StageError::Io { path: path.to_path_buf(), source })?;
    let text = String::from_utf8_lossy(&bytes);
    let mut lines = text.lines().enumerate();
    let header = loop {
        match lines.next() {
            Some((_, l)) if l.trim().is_empty() => continue,
            Some((_, l)) => break split_line(strip_bom(l), src.delimiter),
            None => return Err(StageError::Unusable { path: path.to_path_buf(), detail: "the file is empty".into() }),
        }
    };
    let header: Vec<String> = header.iter().map(|h| h.trim().to_string()).collect();
    let col = |name: &str, variable: &str| -> Result<usize, StageError> {
        header.iter().position(|h| h == name).ok_or_else(|| StageError::MissingColumn {
            path: path.to_path_buf(),
            column: name.to_string(),
            variable: variable.to_string(),
            available: header.join(", "),
        })
    };
    let time_cols: Vec<usize> = src.time.columns.iter().map(|c| col(c, "time")).collect::<Result<_, _>>()?;
    let filter = match &src.filter {
        Some(f) => Some((col(&f.column, "filter")?, f.equals.as_str())),
        None => None,
    };
    let var_cols: Vec<usize> = vars.iter().map(|v| col(&v.map.column, v.name)).collect::<Result<_, _>>()?;
    let need = time_cols.iter().chain(&var_cols).chain(filter.iter().map(|f| &f.0)).copied().max().unwrap_or(0) + 1;
    let offset_s = src.time.utc_offset_h * 3600.0;
    let mut out: Vec<RawVar> = vars
        .iter()
        .map(|v| RawVar { name: v.name, quantity: v.quantity, samples: Vec::new(), report: VarReport::new(v.name, v.map, v.quantity) })
        .collect();
    // A record without time (`time` left out, accepted by `validate_csv_untimed` only): each row's
    // `t_s` is its line number, so rows keep their order and the samples of a row stay together.
    let timed = !time_cols.is_empty();
    let mut cleaners: Vec<Cleaner> = vars.iter().map(|v| Cleaner { timed, ..Cleaner::new(v.map, v.quantity) }).collect();
    // Per variable: compass `VRB` and calm values (no direction, read as missing).
    let mut no_direction = vec![(0usize, 0usize); vars.len()];
    let mut prev: Option<(f64, String)> = None;
    for (i, line) in lines {
        let lineno = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        let f = split_line(line, src.delimiter);
        if f.len() < need {
            return Err(StageError::BadLine {
                path: path.to_path_buf(),
                line: lineno,
                detail: format!("{} field(s), the mapping needs {need}", f.len()),
            });
        }
        if let Some((c, want)) = filter
            && f[c].trim() != want
        {
            continue;
        }
        let t = if timed {
            let ttext = time_cols.iter().map(|&c| f[c].trim()).collect::<Vec<_>>().join(" ");
            let t_local = parse_time(&ttext, &src.time.format).ok_or_else(|| StageError::BadLine {
                path: path.to_path_buf(),
                line: lineno,
                detail: format!("time `{ttext}` does not match the format `{}`", src.time.format),
            })?;
            t_local - offset_s
        } else {
            lineno as f64
        };
        let at = format!("line {lineno}");
        order_check(path, prev.take(), t, &at)?;
        prev = Some((t, at.clone()));
        for (k, v) in vars.iter().enumerate() {
            let field = f[var_cols[k]].trim();
            let rep = &mut out[k].report;
            rep.samples += 1;
            let value = if field.is_empty() || src.missing.iter().chain(&v.map.missing).any(|m| m == field) {
                rep.missing += 1;
                f64::NAN
            } else if v.map.unit == COMPASS {
                match parse_compass(field) {
                    Some(Compass::Deg(x)) => cleaners[k].value(x, rep, &at, t),
                    Some(c) => {
                        rep.missing += 1;
                        let n = &mut no_direction[k];
                        if c == Compass::Variable {
                            n.0 += 1
                        } else {
                            n.1 += 1
                        }
                        f64::NAN
                    }
                    None => {
                        rep.unparseable += 1;
                        if cleaners[k].first_unparseable.is_none() {
                            cleaners[k].first_unparseable = Some(format!("{at}: `{field}` (not a compass point N, NNE, .., NNW, VRB or calm)"));
                        }
                        f64::NAN
                    }
                }
            } else {
                match field.parse::<f64>() {
                    Ok(x) if x.is_finite() => cleaners[k].value(x, rep, &at, t),
                    _ => {
                        rep.unparseable += 1;
                        if cleaners[k].first_unparseable.is_none() {
                            cleaners[k].first_unparseable = Some(format!("{at}: `{field}`"));
                        }
                        f64::NAN
                    }
                }
            };
            out[k].samples.push(Sample { t_s: t, v: value, at: lineno as u32 });
        }
    }
    let mut warnings = Vec::new();
    for (k, c) in cleaners.iter().enumerate() {
        c.warnings(&out[k].report, &mut warnings);
        let (vrb, calm) = no_direction[k];
        if vrb + calm > 0 {
            warnings.push(format!(
                "{}: {vrb} `VRB` (variable) and {calm} calm value(s) have no direction and are read as missing (a calm hour is calm by its speed)",
                out[k].name
            ));
        }
    }
    if out.first().is_some_and(|v| v.samples.is_empty()) {
        let what = if src.filter.is_some() { "no data rows match the filter" } else { "no data rows" };
        return Err(StageError::Unusable { path: path.to_path_buf(), detail: what.into() });
    }
    Ok((out, warnings))
}

/// Reads the mapped topic fields of an MCAP file (time = log time).
pub fn read_mcap(path: &Path, vars: &[VarSpec<'_, TopicField>]) -> Result<(Vec<RawVar>, Vec<String>), StageError> {
    let fields: Vec<(&str, &str)> = vars.iter().map(|v| (v.map.topic.as_str(), v.map.field.as_str())).collect();
    let read = read_fields(path, &fields).map_err(|e| match e {
        FieldReadError::Mcap(m) => StageError::Mcap(m),
        FieldReadError::Decode { path, topic, t_ns, detail } => StageError::Decode { path, topic, t_ns, detail },
    })?;
    let mut warnings: Vec<String> = read.truncated.into_iter().collect();
    let mut out = Vec::new();
    for (k, v) in vars.iter().enumerate() {
        let mut rep = VarReport::new(v.name, v.map, v.quantity);
        let mut cl = Cleaner::new(v.map, v.quantity);
        let mut samples = Vec::with_capacity(read.values[k].len());
        let mut prev: Option<(f64, String)> = None;
        for (i, &(t_ns, x)) in read.values[k].iter().enumerate() {
            let t = t_ns as f64 * 1e-9;
            let at = format!("topic {} message {}", v.map.topic, i + 1);
            order_check(path, prev.take(), t, &at)?;
            prev = Some((t, at.clone()));
            rep.samples += 1;
            let value = if x.is_nan() {
                rep.missing += 1;
                f64::NAN
            } else if !x.is_finite() {
                rep.unparseable += 1;
                f64::NAN
            } else {
                cl.value(x, &mut rep, &at, t)
            };
            samples.push(Sample { t_s: t, v: value, at: (i + 1) as u32 });
        }
        if samples.is_empty() {
            warnings.push(format!("{}: no messages with field {} on topic {}", v.name, v.map.field, v.map.topic));
        }
        cl.warnings(&rep, &mut warnings);
        out.push(RawVar { name: v.name, quantity: v.quantity, samples, report: rep });
    }
    if out.iter().all(|v| v.samples.is_empty()) {
        return Err(StageError::Unusable { path: path.to_path_buf(), detail: "none of the mapped topics has messages".into() });
    }
    Ok((out, warnings))
}
