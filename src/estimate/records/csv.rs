//! Minimal CSV reading for the estimate stages: one record per line (no line breaks inside
//! fields), a one-character delimiter, double-quoted fields with `""` escapes, a UTF-8 byte-order
//! mark and `\r\n` line ends tolerated. Times are parsed with a small strftime-like pattern.

use crate::models::season::{civil_from_unix_s, unix_s_from_civil};

/// Splits one CSV line into fields (quotes removed, `""` inside quotes becomes `"`).
pub fn split_line(line: &str, delim: char) -> Vec<String> {
    let line = line.strip_suffix('\r').unwrap_or(line);
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        if quoted {
            if c == '"' {
                if chars.peek() == Some(&'"') {
                    cur.push('"');
                    chars.next();
                } else {
                    quoted = false;
                }
            } else {
                cur.push(c);
            }
        } else if c == '"' && cur.trim().is_empty() {
            cur.clear();
            quoted = true;
        } else if c == delim {
            out.push(std::mem::take(&mut cur));
        } else {
            cur.push(c);
        }
    }
    out.push(cur);
    out
}

/// Removes a UTF-8 byte-order mark.
pub fn strip_bom(s: &str) -> &str {
    s.strip_prefix('\u{feff}').unwrap_or(s)
}

/// Checks a time pattern: `%Y` year, `%m` month, `%d` day, `%H` hour, `%M` minute, `%S` seconds
/// (fraction allowed), `%s` Unix seconds (fraction allowed), `%%` a percent sign; any other
/// character must appear literally. Needs `%s`, or at least `%Y %m %d`.
pub fn check_time_format(fmt: &str) -> Result<(), String> {
    let mut seen = Vec::new();
    let mut it = fmt.chars();
    while let Some(c) = it.next() {
        if c == '%' {
            match it.next() {
                Some(t @ ('Y' | 'm' | 'd' | 'H' | 'M' | 'S' | 's')) => {
                    if seen.contains(&t) {
                        return Err(format!("%{t} appears twice"));
                    }
                    seen.push(t);
                }
                Some('%') => {}
                other => return Err(format!("unknown directive %{}", other.map(String::from).unwrap_or_default())),
            }
        }
    }
    let has = |t| seen.contains(&t);
    if has('s') && seen.len() > 1 {
        return Err("%s (Unix seconds) cannot be combined with other fields".into());
    }
    let date = has('Y') && has('m') && has('d');
    if !has('s') && !date {
        return Err("needs %s, or at least %Y, %m and %d".into());
    }
    Ok(())
}

fn take_number(s: &str, fraction: bool) -> Option<(&str, &str)> {
    let mut end = 0;
    for (i, c) in s.char_indices() {
        let ok = c.is_ascii_digit() || (fraction && c == '.') || (i == 0 && fraction && c == '-');
        if !ok {
            break;
        }
        end = i + c.len_utf8();
    }
    (end > 0).then(|| (&s[..end], &s[end..]))
}

/// Parses `text` with a pattern checked by [`check_time_format`]; returns Unix seconds in the
/// text's own clock (the caller subtracts the file's UTC offset). Numeric fields take as many
/// digits as there are, so `12/1/2021 6:05` matches `%m/%d/%Y %H:%M`.
pub fn parse_time(text: &str, fmt: &str) -> Option<f64> {
    let (mut y, mut mo, mut d, mut h, mut mi, mut sec) = (None, None, None, 0i64, 0i64, 0.0f64);
    let mut unix = None;
    let mut rest = text.trim();
    let mut it = fmt.chars();
    while let Some(c) = it.next() {
        if c == '%' {
            let t = it.next()?;
            if t == '%' {
                rest = rest.strip_prefix('%')?;
                continue;
            }
            let (num, r) = take_number(rest, matches!(t, 'S' | 's'))?;
            rest = r;
            match t {
                'Y' => y = Some(num.parse::<i64>().ok()?),
                'm' => mo = Some(num.parse::<u8>().ok()?),
                'd' => d = Some(num.parse::<u8>().ok()?),
                'H' => h = num.parse().ok()?,
                'M' => mi = num.parse().ok()?,
                'S' => sec = num.parse().ok()?,
                's' => unix = Some(num.parse::<f64>().ok()?),
                _ => return None,
            }
        } else {
            rest = rest.strip_prefix(c)?;
        }
    }
    if !rest.is_empty() {
        return None;
    }
    if let Some(u) = unix {
        return u.is_finite().then_some(u);
    }
    let (y, mo, d) = (y?, mo?, d?);
    if !(1..=12).contains(&mo) || !(1..=31).contains(&d) || !(0..=24).contains(&h) || !(0..60).contains(&mi) || !(0.0..61.0).contains(&sec) {
        return None;
    }
    if !(1..=9999).contains(&y) {
        return None;
    }
    let day0 = unix_s_from_civil(y, mo, d, 0);
    // Reject 31 February and friends: the day must round-trip.
    if civil_from_unix_s(day0) != (y, mo, d) {
        return None;
    }
    Some((day0 + h * 3600 + mi * 60) as f64 + sec)
}

/// ISO 8601 UTC text of Unix seconds (`2013-02-12T08:00:00Z`), for messages.
pub fn iso_utc(t_s: f64) -> String {
    if !t_s.is_finite() {
        return format!("{t_s}");
    }
    let s = t_s.floor() as i64;
    let (y, m, d) = civil_from_unix_s(s);
    let r = s.rem_euclid(86_400);
    format!("{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z", r / 3600, (r / 60) % 60, r % 60)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_and_quotes() {
        assert_eq!(split_line("a,b,,c\r", ','), vec!["a", "b", "", "c"]);
        assert_eq!(split_line("\"x,y\",\"he said \"\"hi\"\"\",3", ','), vec!["x,y", "he said \"hi\"", "3"]);
        assert_eq!(split_line("1;2", ';'), vec!["1", "2"]);
        assert_eq!(strip_bom("\u{feff}yyyy"), "yyyy");
    }

    #[test]
    fn times() {
        let t = parse_time("2013-02-12T08:00:00Z", "%Y-%m-%dT%H:%M:%SZ").unwrap();
        assert_eq!(iso_utc(t), "2013-02-12T08:00:00Z");
        assert_eq!(parse_time("12/1/2021 6:05", "%m/%d/%Y %H:%M").unwrap(), unix_s_from_civil(2021, 12, 1, 6) as f64 + 300.0);
        assert_eq!(parse_time("2013 1 1 0 0", "%Y %m %d %H %M").unwrap(), 1_356_998_400.0);
        assert_eq!(parse_time("1356998400.5", "%s").unwrap(), 1_356_998_400.5);
        assert!(parse_time("2013-02-30", "%Y-%m-%d").is_none());
        assert!(parse_time("2013-02-01x", "%Y-%m-%d").is_none());
        assert!(parse_time("NA", "%Y-%m-%d").is_none());
        assert!(check_time_format("%Y-%m-%d %H").is_ok());
        assert!(check_time_format("%H:%M").is_err());
        assert!(check_time_format("%s %Y").is_err());
        assert!(check_time_format("%Y %q").is_err());
    }
}
