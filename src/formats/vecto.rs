//! Parser for VECTO distance-based driving cycles (`.vdri`).
//!
//! A VECTO heavy-duty mission cycle is a CSV text, usually with a UTF-8 byte-order mark, whose header is
//! `<s>,<v>,<grad>,<stop>`: distance from the cycle start in m, target speed in km/h, road grade in %
//! and standstill time in s. Rows use a variable distance step. The road grade is the deterministic
//! topography parameter of the dOC (thesis Table 2.2, "Altitude"); the target speed stands in for the
//! speed signs and the stop column for stop events.
//!
//! Conventions taken here (and by [`crate::sim`]): the target speed and grade of a row hold from its
//! distance up to the next row (right-continuous piecewise constant); a row with stop time `> 0` (or a
//! target speed of 0) is a point where the vehicle comes to rest for that time. Distances must not
//! decrease; repeated distances are allowed (LongHaul repeats its last row).

/// One row of a VECTO distance-based cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VectoPoint {
    /// Distance from the cycle start, m (`<s>`).
    pub s_m: f64,
    /// Target speed, km/h (`<v>`).
    pub v_kmh: f64,
    /// Road grade, % (rise over run times 100, `<grad>`).
    pub grade_pct: f64,
    /// Standstill time at this point, s (`<stop>`).
    pub stop_s: f64,
}

/// Errors of [`parse_vdri`]. Line numbers are 1-based and count every line of the text.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum VectoError {
    /// The text holds no header line.
    #[error("VECTO cycle is empty: expected a header line `<s>,<v>,<grad>,<stop>`")]
    Empty,
    /// The header does not name the four columns.
    #[error("line {line}: header `{found}` is not `<s>,<v>,<grad>,<stop>`: is this a distance-based VECTO cycle?")]
    BadHeader {
        /// Line number.
        line: usize,
        /// The header as found.
        found: String,
    },
    /// A data row has the wrong number of fields.
    #[error("line {line}: expected 4 comma-separated fields, found {found}")]
    FieldCount {
        /// Line number.
        line: usize,
        /// Number of fields found.
        found: usize,
    },
    /// A field is not a number.
    #[error("line {line}, column `{column}`: `{text}` is not a number")]
    BadNumber {
        /// Line number.
        line: usize,
        /// Column name.
        column: &'static str,
        /// The offending text.
        text: String,
    },
    /// A field is NaN or infinite, or out of its physical range.
    #[error("line {line}, column `{column}`: value {value} is out of range ({why})")]
    OutOfRange {
        /// Line number.
        line: usize,
        /// Column name.
        column: &'static str,
        /// The value.
        value: f64,
        /// What the valid range is.
        why: &'static str,
    },
    /// Distance decreases.
    #[error("line {line}: distance {s_m} m is smaller than the previous row's {prev_s_m} m; rows must be sorted by distance")]
    DistanceDecreases {
        /// Line number.
        line: usize,
        /// Distance of this row, m.
        s_m: f64,
        /// Distance of the previous row, m.
        prev_s_m: f64,
    },
    /// The header is present but no data row follows.
    #[error("VECTO cycle has a header but no data rows")]
    NoRows,
}

const COLUMNS: [&str; 4] = ["<s>", "<v>", "<grad>", "<stop>"];

/// Parses a distance-based VECTO cycle (`.vdri`) text. Pure: the caller reads the file.
///
/// Accepts a leading UTF-8 BOM, blank lines, comment lines starting with `#`, CRLF line ends and
/// surrounding whitespace in fields. The header must name `<s>,<v>,<grad>,<stop>` in this order
/// (case-insensitive). Every error names the line.
pub fn parse_vdri(text: &str) -> Result<Vec<VectoPoint>, VectoError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim())).filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (hline, header) = lines.next().ok_or(VectoError::Empty)?;
    let names: Vec<String> = header.split(',').map(|f| f.trim().to_ascii_lowercase()).collect();
    if names.len() != 4 || names.iter().zip(COLUMNS).any(|(a, b)| a != b) {
        return Err(VectoError::BadHeader { line: hline, found: header.to_string() });
    }
    let mut out: Vec<VectoPoint> = Vec::new();
    for (line, l) in lines {
        let fields: Vec<&str> = l.split(',').map(str::trim).collect();
        if fields.len() != 4 {
            return Err(VectoError::FieldCount { line, found: fields.len() });
        }
        let mut vals = [0.0f64; 4];
        for (k, (f, col)) in fields.iter().zip(COLUMNS).enumerate() {
            let v: f64 = f.parse().map_err(|_| VectoError::BadNumber { line, column: col, text: (*f).to_string() })?;
            if !v.is_finite() {
                return Err(VectoError::OutOfRange { line, column: col, value: v, why: "must be finite" });
            }
            vals[k] = v;
        }
        let [s_m, v_kmh, grade_pct, stop_s] = vals;
        if s_m < 0.0 {
            return Err(VectoError::OutOfRange { line, column: "<s>", value: s_m, why: "distance must be >= 0" });
        }
        if !(0.0..=250.0).contains(&v_kmh) {
            return Err(VectoError::OutOfRange { line, column: "<v>", value: v_kmh, why: "0..=250 km/h" });
        }
        if grade_pct.abs() > 50.0 {
            return Err(VectoError::OutOfRange { line, column: "<grad>", value: grade_pct, why: "-50..=50 %" });
        }
        if stop_s < 0.0 {
            return Err(VectoError::OutOfRange { line, column: "<stop>", value: stop_s, why: "stop time must be >= 0" });
        }
        if let Some(prev) = out.last()
            && s_m < prev.s_m
        {
            return Err(VectoError::DistanceDecreases { line, s_m, prev_s_m: prev.s_m });
        }
        out.push(VectoPoint { s_m, v_kmh, grade_pct, stop_s });
    }
    if out.is_empty() {
        return Err(VectoError::NoRows);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_bom_comments_and_rows() {
        let t = "\u{feff}<s>,<v>,<grad>,<stop>\r\n# comment\n0,0,-0.5,1\n\n1, 83 ,-0.5,0\n";
        let p = parse_vdri(t).unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(p[1], VectoPoint { s_m: 1.0, v_kmh: 83.0, grade_pct: -0.5, stop_s: 0.0 });
        assert_eq!(p[0].stop_s, 1.0);
    }

    #[test]
    fn errors_name_the_line() {
        assert_eq!(parse_vdri(""), Err(VectoError::Empty));
        assert!(matches!(parse_vdri("a,b,c,d\n1,2,3,4"), Err(VectoError::BadHeader { line: 1, .. })));
        let e = parse_vdri("<s>,<v>,<grad>,<stop>\n0,1,0,0\n#x\n5,x,0,0\n").unwrap_err();
        assert_eq!(e, VectoError::BadNumber { line: 4, column: "<v>", text: "x".into() });
        assert!(e.to_string().contains("line 4"));
        let e = parse_vdri("<s>,<v>,<grad>,<stop>\n5,1,0,0\n4,1,0,0\n").unwrap_err();
        assert!(matches!(e, VectoError::DistanceDecreases { line: 3, .. }));
        assert!(matches!(parse_vdri("<s>,<v>,<grad>,<stop>\n1,2,3"), Err(VectoError::FieldCount { line: 2, found: 3 })));
        assert!(matches!(parse_vdri("<s>,<v>,<grad>,<stop>\n1,NaN,0,0"), Err(VectoError::OutOfRange { line: 2, .. })));
        assert_eq!(parse_vdri("<s>,<v>,<grad>,<stop>\n"), Err(VectoError::NoRows));
    }
}
