//! Assembly of the weather part of the sOC, W_s in thesis eq. (2.14), Sect. 2.3.3 and Table 2.1:
//! seasonality (primary), temperature and humidity (eq. 2.27-2.29), pressure (eq. 2.30), precipitation
//! (eq. 2.31-2.34) and wind (eq. 2.35-2.36).
//!
//! Per season (Fig. 2.3): the AR(1) residual parameters of temperature and humidity, precipitation and
//! wind. Over the whole record: the deterministic sinusoids (as the thesis says) and the pressure ARIMA.
//! The pressure ARIMA is not fitted per season (a choice, issue 13): eq. (2.30) lists no seasonal
//! dependence, its d is chosen by a unit-root test on the whole record
//! ([`crate::models::arima::choose_d`]), and with d = 0 the level is mean-reverting with a time scale of
//! days to weeks, so a season's 2,200 hours hold only a few dozen independent excursions, too few for a
//! 7-parameter grid search per season; four fits would also cost four times the slowest estimator of the
//! weather sOC. (It is possible with [`crate::models::arima::fit_arima`] on a copy with other seasons set
//! to NaN.)
//!
//! Precipitation amounts are wet-hour amounts, i.e. at least the wet threshold; the Gamma is fitted
//! left-truncated at that threshold and simulated the same way ([`crate::models::gamma`]). Station amounts
//! are rounded to a recording step (Jokioinen 0.1 mm, Newark 0.01 in = 0.254 mm): the step is detected
//! from the whole record's wet amounts ([`crate::models::gamma::detect_resolution`]) unless
//! `precip_resolution_mm` gives it, and the Gamma is fitted to the interval-censored amounts
//! ([`crate::models::gamma::fit_gamma_rounded`]); the step used is the fit's `resolution`.
//! Gaps are never interpolated: AR/VAR fits pool the gap-free runs, the ARIMA Kalman filter skips
//! missing steps, Markov counts skip pairs with a missing value.

use crate::models::EstimateError;
use crate::models::ar1::{Ar1, fit_ols_segments};
use crate::models::arima::{ArimaSelection, Criterion, select_arima};
use crate::models::fit::{Fit, PerSeason, UsedUnit};
use crate::models::gamma::{GammaFit, detect_resolution, fit_gamma_rounded};
use crate::models::markov2::{DEFAULT_WET_THRESHOLD_MM, DryWetChain, fit_dry_wet_segments, is_wet};
use crate::models::season::{Season, SeasonShares, finite_runs, fit_season_shares, season_runs};
use crate::models::sinusoid::{Sinusoids, fit_sinusoids};
use crate::models::wind::{WindModel, WindRepresentation, fit_wind};
use std::ops::Range;

/// Hourly weather record on a regular grid (consecutive samples exactly 3600 s apart; missing = NaN).
#[derive(Clone, Copy, Debug)]
pub struct WeatherRecord<'a> {
    /// Unix time of each sample, s (UTC).
    pub t_s: &'a [i64],
    /// Local offset from UTC, s (for hour of day and season).
    pub utc_offset_s: i64,
    /// Air temperature, deg C.
    pub temp_c: &'a [f64],
    /// Relative humidity, %.
    pub rh_pct: &'a [f64],
    /// Atmospheric pressure, hPa.
    pub pressure_hpa: &'a [f64],
    /// Precipitation amount per hour, mm.
    pub precip_mm: &'a [f64],
    /// Wind speed, m/s.
    pub wind_speed_mps: &'a [f64],
    /// Wind direction (from), deg; `None` when the record has none.
    pub wind_dir_deg: Option<&'a [f64]>,
}

/// Options of [`fit_weather_soc`] (the `[estimate.weather.model]` table of a pipeline TOML).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WeatherConfig {
    /// Wet threshold, mm/h (see [`DEFAULT_WET_THRESHOLD_MM`]).
    pub wet_threshold_mm: f64,
    /// Largest AR and MA orders of the pressure ARIMA grid (each <= 3).
    pub arima_max_p: usize,
    /// Largest MA order.
    pub arima_max_q: usize,
    /// Criterion of the ARIMA order selection.
    pub arima_criterion: Criterion,
    /// Largest VAR order tried for wind (AIC).
    pub var_maxlags: usize,
    /// How wind enters the VAR.
    pub wind_representation: WindRepresentation,
    /// Gap-free runs shorter than this are not used by the AR(1) fits.
    pub min_run_len: usize,
    /// Recording step of the precipitation amounts, mm (0: exact amounts, the truncated Gamma of the
    /// densities); absent (`null`): detected from the record's wet amounts
    /// ([`crate::models::gamma::detect_resolution`]). The step used is each amount fit's `resolution`.
    pub precip_resolution_mm: Option<f64>,
}

impl Default for WeatherConfig {
    fn default() -> Self {
        Self {
            wet_threshold_mm: DEFAULT_WET_THRESHOLD_MM,
            arima_max_p: 3,
            arima_max_q: 3,
            arima_criterion: Criterion::Bic,
            var_maxlags: 8,
            wind_representation: WindRepresentation::Components,
            min_run_len: 3,
            precip_resolution_mm: None,
        }
    }
}

/// Deterministic sinusoids (whole record) + AR(1) residual per season (eq. 2.27-2.29).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SinusoidAr1 {
    /// mu, daily and annual harmonics (time: hours since 1970-01-01 local).
    pub deterministic: Sinusoids,
    /// AR(1) of the residual per season.
    pub residual: PerSeason<Fit<Ar1>>,
}

impl SinusoidAr1 {
    /// The sampler of temperature or humidity (eq. 2.27-2.29) at local hours `t_h` (hours since
    /// 1970-01-01 local, one value per hour) in `season`: the deterministic sinusoids plus the season's
    /// AR(1) residual started from its stationary distribution N(c / (1 - phi), sigma_e^2 / (1 - phi^2)).
    /// `None` when the season's residual was not fitted.
    pub fn simulate<R: rand::Rng + ?Sized>(&self, season: Season, t_h: &[f64], rng: &mut R) -> Option<Vec<f64>> {
        let a = self.residual.get(season).params()?;
        let z: f64 = rand_distr::Distribution::sample(&rand_distr::StandardNormal, rng);
        let x0 = a.mean() + a.variance().max(0.0).sqrt() * z;
        let r = crate::models::ar1::simulate(a, t_h.len(), x0, rng);
        Some(t_h.iter().zip(&r).map(|(&t, e)| self.deterministic.eval(t) + e).collect())
    }
}

/// Precipitation of one season (eq. 2.31-2.34).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Precipitation {
    /// Dry/wet chain.
    pub occurrence: DryWetChain,
    /// Gamma distribution of wet-hour amounts, mm/h.
    pub amount: Fit<GammaFit>,
}

/// The weather sOC W_s.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WeatherSoc {
    /// Options used.
    pub config: WeatherConfig,
    /// Seasonality (primary model): share of hours per season.
    pub seasons: Fit<SeasonShares>,
    /// Air temperature, deg C.
    pub temperature: Fit<SinusoidAr1>,
    /// Relative humidity, %.
    pub humidity: Fit<SinusoidAr1>,
    /// Pressure ARIMA, hPa.
    pub pressure: Fit<ArimaSelection>,
    /// Precipitation per season.
    pub precipitation: PerSeason<Fit<Precipitation>>,
    /// Wind per season ("absent" when the record has no direction).
    pub wind: PerSeason<Fit<WindModel>>,
}

fn check(rec: &WeatherRecord<'_>) -> Result<(), EstimateError> {
    let n = rec.t_s.len();
    let lens = [rec.temp_c.len(), rec.rh_pct.len(), rec.pressure_hpa.len(), rec.precip_mm.len(), rec.wind_speed_mps.len()];
    if lens.iter().any(|&l| l != n) || rec.wind_dir_deg.is_some_and(|d| d.len() != n) {
        return Err(EstimateError::InvalidInput {
            model: "weather",
            what: "record",
            detail: format!("series lengths {lens:?} differ from {n} timestamps"),
        });
    }
    if let Some(i) = rec.t_s.windows(2).position(|w| w[1] - w[0] != 3600) {
        return Err(EstimateError::InvalidInput {
            model: "weather",
            what: "t_s",
            detail: format!("samples {i} and {} are not 3600 s apart: put the record on an hourly grid with NaN gaps", i + 1),
        });
    }
    Ok(())
}

fn sinusoid_ar1(t_h: &[f64], x: &[f64], runs: &[(Season, Range<usize>)], min_run: usize) -> Fit<SinusoidAr1> {
    let det = match fit_sinusoids(t_h, x, true) {
        Ok(d) => d,
        Err(e) => {
            return Fit::NotFitted { reason: e.to_string() };
        }
    };
    let resid = det.residuals(t_h, x);
    let residual = PerSeason::from_fn(|s| {
        let segs: Vec<&[f64]> =
            runs.iter().filter(|(rs, _)| *rs == s).flat_map(|(_, r)| finite_runs(&resid, r.clone(), min_run)).map(|r| &resid[r]).collect();
        Fit::from_result(fit_ols_segments(&segs), UsedUnit::Samples, |a| a.n)
    });
    let n_used = det.n;
    Fit::Fitted { params: SinusoidAr1 { deterministic: det, residual }, n_used: n_used as u64, unit: UsedUnit::Samples }
}

/// Fit the whole weather sOC. Only a malformed record (lengths, time grid) is an error; every
/// sub-model that cannot be estimated is reported as `NotFitted` with its reason.
pub fn fit_weather_soc(rec: &WeatherRecord<'_>, cfg: &WeatherConfig) -> Result<WeatherSoc, EstimateError> {
    check(rec)?;
    let seasons: Vec<Season> = rec.t_s.iter().map(|&t| Season::from_unix_s(t, rec.utc_offset_s)).collect();
    let runs = season_runs(&seasons);
    let t_h: Vec<f64> = rec.t_s.iter().map(|&t| (t + rec.utc_offset_s) as f64 / 3600.0).collect();
    let season_ranges = |s: Season| runs.iter().filter(|(rs, _)| *rs == s).map(|(_, r)| r.clone()).collect::<Vec<_>>();

    let wet_all: Vec<f64> = rec.precip_mm.iter().copied().filter(|&v| is_wet(v, cfg.wet_threshold_mm) == Some(true)).collect();
    let resolution = cfg.precip_resolution_mm.unwrap_or_else(|| detect_resolution(&wet_all));
    let precipitation = PerSeason::from_fn(|s| {
        let ranges = season_ranges(s);
        let segs: Vec<&[f64]> = ranges.iter().map(|r| &rec.precip_mm[r.clone()]).collect();
        match fit_dry_wet_segments(&segs, cfg.wet_threshold_mm) {
            Ok(occurrence) => {
                let wet: Vec<f64> = segs.iter().flat_map(|s| s.iter().copied()).filter(|&v| is_wet(v, cfg.wet_threshold_mm) == Some(true)).collect();
                let n_used = (occurrence.f_h11 + occurrence.f_h12 + occurrence.f_h21 + occurrence.f_h22) as usize;
                let fit = fit_gamma_rounded(&wet, cfg.wet_threshold_mm, resolution).map(|g| g.with_se(&wet));
                let amount = Fit::from_result(fit, UsedUnit::Samples, |g| g.n);
                Fit::Fitted { params: Precipitation { occurrence, amount }, n_used: n_used as u64, unit: UsedUnit::Transitions }
            }
            Err(e) => Fit::NotFitted { reason: e.to_string() },
        }
    });
    let wind = PerSeason::from_fn(|s| match rec.wind_dir_deg {
        None => Fit::NotFitted { reason: "absent: the record has no wind direction".into() },
        Some(dir) => Fit::from_result(
            fit_wind(rec.wind_speed_mps, Some(dir), &season_ranges(s), cfg.wind_representation, cfg.var_maxlags),
            UsedUnit::Samples,
            |w| w.n_used,
        ),
    });
    Ok(WeatherSoc {
        config: *cfg,
        seasons: Fit::from_result(fit_season_shares(&seasons), UsedUnit::Samples, |s| s.n.iter().sum()),
        temperature: sinusoid_ar1(&t_h, rec.temp_c, &runs, cfg.min_run_len),
        humidity: sinusoid_ar1(&t_h, rec.rh_pct, &runs, cfg.min_run_len),
        pressure: Fit::from_result(
            select_arima(rec.pressure_hpa, cfg.arima_max_p, cfg.arima_max_q, None, cfg.arima_criterion),
            UsedUnit::Samples,
            |s| s.best.n_obs,
        ),
        precipitation,
        wind,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::sinusoid::Harmonic;
    use rand::SeedableRng;
    use rand::rngs::StdRng;

    /// The temperature/humidity sampler round trip (issue 10): the Newark 2013 humidity model (mean 63 %,
    /// daily amplitude 11.8 %, annual 2.9 %, seasonal AR(1) residuals with phi 0.94-0.97 and stationary
    /// s.d. 15-20 %) is sampled for 30,000 hours per season and refitted with the estimator's own steps
    /// (`fit_sinusoids` with the annual harmonic, then the AR(1) by OLS on the residual). Bounds, 4
    /// standard errors each: phi 4 sqrt((1 - phi^2) / n); sigma_e^2 4 sigma_e^2 sqrt(2 / n); the mean
    /// 4 sigma_Y sqrt((1 + phi) / (n (1 - phi))); a harmonic amplitude 4 sqrt(2 sigma_Y^2 / n_eff),
    /// n_eff = n (1 - phi) / (1 + phi) (the AR(1) spectrum is largest at frequency 0, so this bounds the
    /// s.e. at the daily and annual frequencies from above).
    #[test]
    fn sinusoid_ar1_sampler_round_trip() {
        let det = Sinusoids {
            mean: 63.07,
            daily: Harmonic { amplitude: 11.77, phase_rad: 1.021 },
            annual: Some(Harmonic { amplitude: 2.90, phase_rad: -2.791 }),
            n: 0,
        };
        let res = [(0.1149, 0.9698, 21.52), (-0.0819, 0.9685, 24.47), (0.0804, 0.9446, 23.71), (-0.1170, 0.9613, 19.98)];
        let residual = PerSeason::from_fn(|s| {
            let (c, phi, sigma2_e) = res[s.index()];
            Fit::Fitted { params: Ar1 { c, phi, sigma2_e, n: 0 }, n_used: 0, unit: UsedUnit::Samples }
        });
        let model = SinusoidAr1 { deterministic: det, residual };
        let n = 30_000usize;
        let nf = n as f64;
        let t_h: Vec<f64> = (0..n).map(|k| 376_000.0 + k as f64).collect();
        for s in Season::ALL {
            let a = *model.residual.get(s).params().unwrap();
            let mut rng = StdRng::seed_from_u64(40 + s.index() as u64);
            let x = model.simulate(s, &t_h, &mut rng).unwrap();
            let fit = fit_sinusoids(&t_h, &x, true).unwrap();
            let r = fit_ols_segments(&[&fit.residuals(&t_h, &x)]).unwrap();
            let sd_y = a.variance().sqrt();
            let n_eff = nf * (1.0 - a.phi) / (1.0 + a.phi);
            let se_amp = (2.0 * a.variance() / n_eff).sqrt();
            assert!((r.phi - a.phi).abs() < 4.0 * ((1.0 - a.phi * a.phi) / nf).sqrt(), "{s:?} phi {} vs {}", r.phi, a.phi);
            assert!((r.sigma2_e / a.sigma2_e - 1.0).abs() < 4.0 * (2.0 / nf).sqrt(), "{s:?} sigma2 {} vs {}", r.sigma2_e, a.sigma2_e);
            let want_mean = det.mean + a.mean();
            assert!((fit.mean - want_mean).abs() < 4.0 * sd_y / n_eff.sqrt(), "{s:?} mean {} vs {want_mean}", fit.mean);
            assert!((fit.daily.amplitude - det.daily.amplitude).abs() < 4.0 * se_amp, "{s:?} daily {:?}", fit.daily);
            let ann = fit.annual.unwrap();
            assert!((ann.amplitude - 2.90).abs() < 4.0 * se_amp, "{s:?} annual {ann:?} se {se_amp}");
        }
        // A season whose residual was not fitted has no sampler.
        let mut missing = model.clone();
        *missing.residual.get_mut(Season::Jja) = Fit::NotFitted { reason: "test".into() };
        assert!(missing.simulate(Season::Jja, &t_h[..10], &mut StdRng::seed_from_u64(1)).is_none());
    }
}
