//! Sampling weather and traffic over time for one dOC (thesis Sect. 2.3.3-2.3.4, Table 2.1-2.2), at the
//! resolution the sOC was fitted on (hourly weather, the traffic record's step), through the estimators'
//! own simulators.
//!
//! * Season (primary, Fig. 2.3): fixed by the start time when a reference mission fixes it; otherwise
//!   drawn from the seasonal distribution (`SeasonShares::sample`), and the start moved to a day drawn uniformly within that season
//!   (same year and time of day as the base start). Constant over the mission; every secondary model uses
//!   that season's parameters.
//! * Temperature and humidity: `SinusoidAr1::simulate`, the fitted sinusoids (eq. 2.27-2.28) evaluated at
//!   local time plus the season's AR(1) residual (eq. 2.29) started from its stationary distribution;
//!   humidity clipped to [0, 100] %.
//! * Pressure d: chosen by the ADF unit-root test at estimation; hourly pressure gives d = 0, sampled from
//!   the stationary ARIMA around its mean.
//! * Pressure: `simulate_arima` (eq. 2.30); for d = 1 the differences are integrated from a start level,
//!   `pressure_start_hpa` (default the ISA sea-level 1013.25 hPa: the sOC of a d = 1 model has no level).
//! * Precipitation: dry/wet chain started from its stationary wet share, Gamma amounts (eq. 2.31-2.34)
//!   left-truncated at the wet threshold as they were fitted (every sampled wet hour is wet again).
//! * Wind: the season's VAR (default on the wind vector (u, v); or on speed and direction relative to the
//!   mean direction) converted back to speed and direction (eq. 2.35-2.36, `simulate_wind`, from its
//!   stationary distribution), at the station's 10 m. Reduced to the vehicle's height `h` by the logarithmic profile of a neutral surface
//!   layer, `v(h) = v(10 m) ln(h / z0) / ln(10 m / z0)`, with roughness length `z0` (default 0.03 m, the
//!   Davenport-Wieringa class "open": flat open land, grass, isolated obstacles; WMO Guide No. 8, Annex 5)
//!   and `h` default 2 m (about half the height of a 4 m semi-trailer). The velocity vector is the air's
//!   motion: east and north components of the wind blowing *towards* `direction + 180 deg`.
//! * Traffic density per road type of the traffic sOC: sinusoid + AR(1) (eq. 2.37-2.38), season's model.

use rand::RngExt;

use super::SynthError;
use super::rng::{Stream, stream};
use crate::models::arima::simulate_arima;
use crate::models::fit::Fit;
use crate::models::markov2::simulate_precipitation;
use crate::models::season::{Season, civil_from_unix_s};
use crate::models::traffic::{TrafficSoc, simulate_density};
use crate::models::weather::WeatherSoc;
use crate::models::wind::simulate_wind;

/// Settings of the weather sampler.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WeatherSettings {
    /// Pressure level the d = 1 ARIMA is integrated from, hPa.
    pub pressure_start_hpa: f64,
    /// Height the wind is reduced to, m.
    pub vehicle_height_m: f64,
    /// Roughness length z0 of the log profile, m.
    pub roughness_length_m: f64,
}

impl Default for WeatherSettings {
    fn default() -> Self {
        WeatherSettings { pressure_start_hpa: 1013.25, vehicle_height_m: 2.0, roughness_length_m: 0.03 }
    }
}

/// Weather over time (hourly), each series as long as `t_s`; None where the sOC lacks the model.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SampledWeather {
    /// The season drawn (or fixed by the start time).
    pub season: Option<Season>,
    /// Hour starts, Unix s (UTC).
    pub t_s: Vec<i64>,
    /// Air temperature, deg C.
    pub temp_c: Option<Vec<f64>>,
    /// Relative humidity, %.
    pub rh_pct: Option<Vec<f64>>,
    /// Pressure, hPa.
    pub pressure_hpa: Option<Vec<f64>>,
    /// Precipitation per hour, mm.
    pub precip_mm: Option<Vec<f64>>,
    /// Wind speed at the station's 10 m, m/s.
    pub wind_speed_10m_mps: Option<Vec<f64>>,
    /// Wind direction (from), deg clockwise from north.
    pub wind_dir_deg: Option<Vec<f64>>,
    /// Wind speed at vehicle height, m/s.
    pub wind_speed_mps: Option<Vec<f64>>,
    /// East component of the air's velocity at vehicle height, m/s.
    pub wind_east_mps: Option<Vec<f64>>,
    /// North component of the air's velocity at vehicle height, m/s.
    pub wind_north_mps: Option<Vec<f64>>,
    /// Absent models (`weather.<model>: reason`).
    pub absent: Vec<String>,
}

/// Traffic density of one road type of the traffic sOC over time.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledTraffic {
    /// Road type label of the traffic sOC.
    pub road_type: String,
    /// The posted speed limit of its density model, km/h (None: the road type's pooled model).
    pub speed_limit_kmph: Option<f64>,
    /// Sample times, Unix s (UTC).
    pub t_s: Vec<f64>,
    /// Density, veh/km/lane.
    pub density_veh_per_km: Vec<f64>,
}

fn reason<T>(f: &Fit<T>) -> String {
    match f {
        Fit::NotFitted { reason } => reason.clone(),
        Fit::Fitted { .. } => String::new(),
    }
}

/// Season and start: `fixed` keeps the start (its season), else the season is drawn from the sOC's shares
/// and the start moved to a uniformly drawn day of that season (same year, same time of day).
pub fn season_and_start(soc: Option<&WeatherSoc>, utc_offset_s: i64, base_start_s: i64, fixed: bool, seed: u64, index: u64) -> (Option<Season>, i64) {
    let Some(shares) = soc.and_then(|w| w.seasons.params()) else {
        return (None, base_start_s);
    };
    if fixed {
        return (Some(Season::from_unix_s(base_start_s, utc_offset_s)), base_start_s);
    }
    let mut rng = stream(seed, index, Stream::Season);
    let season = shares.sample(&mut rng);
    let local = base_start_s + utc_offset_s;
    let (year, _, _) = civil_from_unix_s(local);
    let jan1 = crate::models::season::unix_s_from_civil(year, 1, 1, 0);
    let tod = (local - jan1).rem_euclid(86_400);
    let days: Vec<i64> =
        (0..366).map(|d| jan1 + d * 86_400).filter(|&t| civil_from_unix_s(t).0 == year && Season::from_unix_s(t, 0) == season).collect();
    if days.is_empty() {
        return (Some(season), base_start_s);
    }
    let day = days[rng.random_range(0..days.len())];
    (Some(season), day + tod - utc_offset_s)
}

/// Sample `hours` hourly values from the hour containing `start_s` (Unix s), local offset `utc_offset_s`.
#[allow(clippy::too_many_arguments)]
pub fn sample_weather(
    soc: &WeatherSoc,
    season: Season,
    utc_offset_s: i64,
    start_s: i64,
    hours: usize,
    set: &WeatherSettings,
    seed: u64,
    index: u64,
) -> Result<SampledWeather, SynthError> {
    let t0 = start_s.div_euclid(3600) * 3600;
    let t_s: Vec<i64> = (0..hours as i64).map(|k| t0 + 3600 * k).collect();
    let t_h: Vec<f64> = t_s.iter().map(|&t| (t + utc_offset_s) as f64 / 3600.0).collect();
    let mut w = SampledWeather { season: Some(season), t_s, ..Default::default() };
    let sname = ["djf", "mam", "jja", "son"][season.index()];
    for (name, f, tag) in [("temperature", &soc.temperature, Stream::Temperature), ("humidity", &soc.humidity, Stream::Humidity)] {
        let mut rng = stream(seed, index, tag);
        let v = match f.params() {
            Some(m) => match m.simulate(season, &t_h, &mut rng) {
                Some(v) => Some(v),
                None => {
                    w.absent.push(format!("weather.{name}.residual.{sname}: {}", reason(m.residual.get(season))));
                    None
                }
            },
            None => {
                w.absent.push(format!("weather.{name}: {}", reason(f)));
                None
            }
        };
        if name == "temperature" {
            w.temp_c = v;
        } else {
            w.rh_pct = v.map(|v| v.into_iter().map(|x| x.clamp(0.0, 100.0)).collect());
        }
    }
    match soc.pressure.params() {
        Some(sel) => {
            let y0 = sel.best.mean.unwrap_or(set.pressure_start_hpa);
            w.pressure_hpa = Some(simulate_arima(&sel.best, hours, y0, &mut stream(seed, index, Stream::Pressure)));
        }
        None => w.absent.push(format!("weather.pressure: {}", reason(&soc.pressure))),
    }
    match soc.precipitation.get(season) {
        Fit::Fitted { params, .. } => match params.amount.params() {
            Some(g) => {
                let mut rng = stream(seed, index, Stream::Precipitation);
                let wet0 = rng.random::<f64>() < params.occurrence.wet_share();
                let p = simulate_precipitation(&params.occurrence, g, hours, wet0, &mut rng)
                    .map_err(|e| SynthError::Model { model: format!("weather.precipitation.{sname}"), detail: e.to_string() })?;
                w.precip_mm = Some(p);
            }
            None => w.absent.push(format!("weather.precipitation.{sname}.amount: {}", reason(&params.amount))),
        },
        f => w.absent.push(format!("weather.precipitation.{sname}: {}", reason(f))),
    }
    match soc.wind.get(season) {
        Fit::Fitted { params, .. } => {
            let (v10, dir) = simulate_wind(params, hours, &mut stream(seed, index, Stream::Wind))
                .map_err(|e| SynthError::Model { model: format!("weather.wind.{sname}"), detail: e.to_string() })?;
            let f = log_profile_factor(set.vehicle_height_m, set.roughness_length_m);
            let v: Vec<f64> = v10.iter().map(|x| x * f).collect();
            // Air moves towards dir + 180 deg: velocity (east, north) = -v (sin dir, cos dir).
            w.wind_east_mps = Some(v.iter().zip(&dir).map(|(s, d)| -s * d.to_radians().sin()).collect());
            w.wind_north_mps = Some(v.iter().zip(&dir).map(|(s, d)| -s * d.to_radians().cos()).collect());
            w.wind_speed_mps = Some(v);
            w.wind_speed_10m_mps = Some(v10);
            w.wind_dir_deg = Some(dir);
        }
        f => w.absent.push(format!("weather.wind.{sname}: {}", reason(f))),
    }
    Ok(w)
}

/// Factor of the logarithmic wind profile from 10 m to `height_m` over roughness length `z0_m`:
/// `ln(h / z0) / ln(10 / z0)`; 0 at or below `z0`.
pub fn log_profile_factor(height_m: f64, z0_m: f64) -> f64 {
    if !(height_m > z0_m && z0_m > 0.0) {
        return 0.0;
    }
    (height_m / z0_m).ln() / (10.0 / z0_m).ln()
}

/// Sample the traffic density of every road type of the traffic sOC whose model for `season` is fitted,
/// from `start_s` (Unix s) over `duration_s`, at each model's step. Returns the series and the absent ones.
pub fn sample_traffic(
    soc: &TrafficSoc,
    season: Season,
    utc_offset_s: i64,
    start_s: i64,
    duration_s: f64,
    seed: u64,
    index: u64,
) -> (Vec<SampledTraffic>, Vec<String>) {
    let mut rng = stream(seed, index, Stream::Traffic);
    let sname = ["djf", "mam", "jja", "son"][season.index()];
    let (mut out, mut absent) = (Vec::new(), Vec::new());
    // Per road type: its pooled model, then one per posted speed limit (Sect. 2.3.4), in the sOC's
    // order, all from the one traffic stream (so a sOC without limits draws as before).
    for rt in &soc.road_types {
        let models = std::iter::once((None, rt.density.get(season)))
            .chain(rt.per_speed_limit.iter().map(|l| (Some(l.speed_limit_kmph), l.density.get(season))));
        for (limit, model) in models {
            match model {
                Fit::Fitted { params, .. } if params.step_h > 0.0 => {
                    let step_s = params.step_h * 3600.0;
                    let t0 = (start_s as f64 / step_s).floor() * step_s;
                    let n = (duration_s / step_s).ceil().max(0.0) as usize + 1;
                    let t_s: Vec<f64> = (0..n).map(|k| t0 + k as f64 * step_s).collect();
                    let t_h: Vec<f64> = t_s.iter().map(|t| (t + utc_offset_s as f64) / 3600.0).collect();
                    let d = simulate_density(params, &t_h, &mut rng);
                    out.push(SampledTraffic { road_type: rt.road_type.clone(), speed_limit_kmph: limit, t_s, density_veh_per_km: d });
                }
                f => match limit {
                    None => absent.push(format!("traffic.{}.density.{sname}: {}", rt.road_type, reason(f))),
                    Some(l) => absent.push(format!("traffic.{} at {l} km/h.density.{sname}: {}", rt.road_type, reason(f))),
                },
            }
        }
    }
    (out, absent)
}
