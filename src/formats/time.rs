//! Start times as users type them: Unix seconds (`1622548953.5`) or RFC 3339 UTC
//! (`2021-06-01T12:02:33Z`, fractional seconds allowed).

/// Parses `--start`: Unix seconds (`1622548953.5`) or RFC 3339 UTC (`2021-06-01T12:02:33Z`).
pub fn parse_start(s: &str) -> Option<u64> {
    if let Some(ns) = crate::formats::can::cantext::parse_seconds_ns(s) {
        return Some(ns);
    }
    let s = s.strip_suffix('Z')?;
    let (date, time) = s.split_once('T')?;
    let d: Vec<i64> = date.split('-').map(|x| x.parse().ok()).collect::<Option<_>>()?;
    let (hms, frac) = time.split_once('.').unwrap_or((time, ""));
    let t: Vec<i64> = hms.split(':').map(|x| x.parse().ok()).collect::<Option<_>>()?;
    if d.len() != 3 || t.len() != 3 {
        return None;
    }
    let (Ok(mo), Ok(da)) = (u8::try_from(d[1]), u8::try_from(d[2])) else { return None };
    if !(1..=12).contains(&mo) || !(1..=31).contains(&da) || !(0..24).contains(&t[0]) || !(0..60).contains(&t[1]) || !(0..61).contains(&t[2]) {
        return None;
    }
    let days = crate::oc::time::days_from_civil(d[0], mo, da);
    let secs = days * 86_400 + t[0] * 3600 + t[1] * 60 + t[2];
    let frac_ns = if frac.is_empty() { 0 } else { format!("{frac:0<9}")[..9].parse::<u64>().ok()? };
    u64::try_from(secs).ok().map(|s| s * 1_000_000_000 + frac_ns)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn start_times_parse() {
        assert_eq!(parse_start("2021-06-01T12:02:33Z"), Some(0x60B621D9 * 1_000_000_000));
        assert_eq!(parse_start("1.5"), Some(1_500_000_000));
        assert_eq!(parse_start("yesterday"), None);
        assert_eq!(parse_start("2021-13-01T00:00:00Z"), None);
        assert_eq!(parse_start("2021-06-01T24:00:00Z"), None);
    }
}
