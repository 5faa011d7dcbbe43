//! Seasonality, the primary weather model (thesis Sect. 2.3.1, Fig. 2.3): meteorological seasons and
//! their stationary distribution (share of samples per season).

use crate::models::EstimateError;
use std::ops::Range;

/// Meteorological season (Northern-hemisphere naming): DJF, MAM, JJA, SON.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
pub enum Season {
    /// December, January, February.
    Djf,
    /// March, April, May.
    Mam,
    /// June, July, August.
    Jja,
    /// September, October, November.
    Son,
}

impl Season {
    /// All seasons in order DJF, MAM, JJA, SON.
    pub const ALL: [Season; 4] = [Season::Djf, Season::Mam, Season::Jja, Season::Son];

    /// Season of a calendar month 1..=12.
    pub fn from_month(month: u8) -> Result<Season, EstimateError> {
        match month {
            12 | 1 | 2 => Ok(Season::Djf),
            3..=5 => Ok(Season::Mam),
            6..=8 => Ok(Season::Jja),
            9..=11 => Ok(Season::Son),
            _ => Err(EstimateError::InvalidInput { model: "season", what: "month", detail: format!("{month} is not in 1..=12") }),
        }
    }

    /// Season of a Unix time `t_s` (seconds since 1970-01-01T00:00Z) at local offset `utc_offset_s`
    /// (local = UTC + offset, e.g. +7200 for EET in summer).
    pub fn from_unix_s(t_s: i64, utc_offset_s: i64) -> Season {
        let (_, month, _) = civil_from_unix_s(t_s.saturating_add(utc_offset_s));
        // month is always 1..=12 here
        Season::from_month(month).unwrap_or(Season::Djf)
    }

    /// Index 0..4 in [`Season::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }
}

pub use crate::oc::time::{civil_from_unix_s, unix_s_from_civil};

/// Stationary distribution of the seasons: share of samples in each season (thesis Sect. 2.3.1).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SeasonShares {
    /// Share of samples per season, order DJF, MAM, JJA, SON; sums to 1.
    pub share: [f64; 4],
    /// Number of samples per season.
    pub n: [usize; 4],
}

impl SeasonShares {
    /// Draw a season from the stationary distribution (the primary model's sampler, Fig. 2.3): one
    /// uniform u on [0, sum of the positive finite shares), the first season whose cumulative share
    /// exceeds u. DJF when no share is positive.
    pub fn sample<R: rand::Rng + ?Sized>(&self, rng: &mut R) -> Season {
        let ok = |x: f64| x.is_finite() && x > 0.0;
        let tot: f64 = self.share.iter().copied().filter(|&x| ok(x)).sum();
        if !(tot > 0.0) {
            return Season::Djf;
        }
        let u = rand::RngExt::random::<f64>(rng) * tot;
        let mut acc = 0.0;
        for (i, &x) in self.share.iter().enumerate() {
            if ok(x) {
                acc += x;
                if u < acc {
                    return Season::ALL[i];
                }
            }
        }
        self.share.iter().rposition(|&x| ok(x)).map_or(Season::Djf, |i| Season::ALL[i])
    }
}

/// Share of samples (hours, for an hourly record) per season. Errors on an empty input.
pub fn fit_season_shares(seasons: &[Season]) -> Result<SeasonShares, EstimateError> {
    if seasons.is_empty() {
        return Err(EstimateError::TooFewSamples { model: "season", needed: 1, got: 0 });
    }
    let mut n = [0usize; 4];
    for s in seasons {
        n[s.index()] += 1;
    }
    let tot = seasons.len() as f64;
    Ok(SeasonShares { share: n.map(|k| k as f64 / tot), n })
}

/// Maximal runs of consecutive samples with the same season, in order.
pub fn season_runs(seasons: &[Season]) -> Vec<(Season, Range<usize>)> {
    let mut out: Vec<(Season, Range<usize>)> = Vec::new();
    for (i, &s) in seasons.iter().enumerate() {
        match out.last_mut() {
            Some((last, r)) if *last == s && r.end == i => r.end = i + 1,
            _ => out.push((s, i..i + 1)),
        }
    }
    out
}

/// Maximal runs of finite values in `x` (NaN or infinite values split the record), restricted to
/// `range`, keeping runs of at least `min_len` samples. Used to fit AR models on gappy records by
/// pooling segments instead of interpolating.
pub fn finite_runs(x: &[f64], range: Range<usize>, min_len: usize) -> Vec<Range<usize>> {
    let mut out = Vec::new();
    let end = range.end.min(x.len());
    let mut start: Option<usize> = None;
    for i in range.start..end {
        match (x[i].is_finite(), start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                if i - s >= min_len {
                    out.push(s..i);
                }
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start
        && end - s >= min_len
    {
        out.push(s..end);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn calendar_round_trip_and_seasons() {
        assert_eq!(civil_from_unix_s(0), (1970, 1, 1));
        assert_eq!(civil_from_unix_s(1_356_998_400), (2013, 1, 1));
        assert_eq!(civil_from_unix_s(951_782_400), (2000, 2, 29));
        for (y, m, d, h) in [(2013, 1, 1, 0), (2016, 2, 29, 23), (1969, 12, 31, 5), (2100, 3, 1, 12)] {
            let t = unix_s_from_civil(y, m, d, h);
            assert_eq!(civil_from_unix_s(t), (y, m, d));
            assert_eq!(t.rem_euclid(86_400), i64::from(h) * 3600);
        }
        // 2013-02-28T23:30Z is March at UTC+2.
        let t = unix_s_from_civil(2013, 2, 28, 23) + 1800;
        assert_eq!(Season::from_unix_s(t, 0), Season::Djf);
        assert_eq!(Season::from_unix_s(t, 7200), Season::Mam);
        assert!(Season::from_month(13).is_err() && Season::from_month(0).is_err());
    }

    #[test]
    fn shares_and_runs() {
        let s = [Season::Djf, Season::Djf, Season::Mam, Season::Djf];
        let f = fit_season_shares(&s).unwrap();
        assert_eq!(f.n, [3, 1, 0, 0]);
        assert_eq!(f.share[0], 0.75);
        let r = season_runs(&s);
        assert_eq!(r, vec![(Season::Djf, 0..2), (Season::Mam, 2..3), (Season::Djf, 3..4)]);
        let x = [1.0, f64::NAN, 2.0, 3.0, 4.0, f64::NAN, 5.0];
        assert_eq!(finite_runs(&x, 0..7, 2), vec![2..5]);
        assert_eq!(finite_runs(&x, 3..7, 1), vec![3..5, 6..7]);
        assert!(fit_season_shares(&[]).is_err());
    }
}
