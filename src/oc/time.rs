//! The one calendar of the crate: proleptic Gregorian dates <-> Unix time in UTC (H. Hinnant's
//! algorithms). Models (seasons, diurnal cycles), record readers and converters all use it.

/// Proleptic Gregorian (year, month 1..=12, day 1..=31) of a Unix time (H. Hinnant's algorithm).
pub fn civil_from_unix_s(t_s: i64) -> (i64, u8, u8) {
    let z = t_s.div_euclid(86_400) + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u8;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u8;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

/// Unix time (s) of a UTC civil date and hour (inverse of [`civil_from_unix_s`]).
pub fn unix_s_from_civil(year: i64, month: u8, day: u8, hour: u8) -> i64 {
    let y = if month <= 2 { year - 1 } else { year };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let m = i64::from(month);
    let mp = if m > 2 { m - 3 } else { m + 9 };
    let doy = (153 * mp + 2) / 5 + i64::from(day) - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    let days = era * 146_097 + doe - 719_468;
    days * 86_400 + i64::from(hour) * 3600
}

/// Days since 1970-01-01 of a proleptic Gregorian date.
pub fn days_from_civil(y: i64, m: u8, d: u8) -> i64 {
    unix_s_from_civil(y, m, d, 0).div_euclid(86_400)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_and_known_dates() {
        assert_eq!(unix_s_from_civil(1970, 1, 1, 0), 0);
        assert_eq!(unix_s_from_civil(2021, 6, 1, 12), 1_622_548_800);
        assert_eq!(days_from_civil(2000, 3, 1), 11_017);
        assert_eq!(days_from_civil(1969, 12, 31), -1);
        for t in (-400 * 365 * 86_400_i64..400 * 365 * 86_400).step_by(86_400 * 37 + 3_600) {
            let (y, m, d) = civil_from_unix_s(t);
            let h = (t.rem_euclid(86_400) / 3600) as u8;
            assert_eq!(unix_s_from_civil(y, m, d, h), t - t.rem_euclid(3600), "{t}");
            assert_eq!(days_from_civil(y, m, d), t.div_euclid(86_400));
        }
    }
}
