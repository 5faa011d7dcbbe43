//! What `estimate weather` says and shows: the fitted / not-fitted lines of the JSON, and the
//! contents of the MCAP file (observed series, fitted sinusoids, residuals, parameters, log).

use std::collections::BTreeMap;

use super::{HourlyRecord, WeatherSocFile, WeatherStageConfig};
use crate::mcapio::ros2::LogLevel;
use crate::mcapio::soc::{LogLine, ScalarSeries, SocMcap, flatten_json};
use crate::models::fit::{Fit, PerSeason};
use crate::models::season::Season;
use crate::models::weather::{SinusoidAr1, WeatherSoc};

/// Topic prefix of the weather sOC file.
pub const PREFIX: &str = "/weather";

fn season_name(s: Season) -> &'static str {
    ["DJF", "MAM", "JJA", "SON"][s.index()]
}

fn per_season<T>(p: &PerSeason<Fit<T>>, what: &str, eq: &str, ok: &mut Vec<String>, no: &mut Vec<String>, line: impl Fn(&T) -> String) {
    for s in Season::ALL {
        match p.get(s) {
            Fit::Fitted { params, n_used, .. } => ok.push(format!("{what} {}: {} from {n_used} samples ({eq})", season_name(s), line(params))),
            Fit::NotFitted { reason } => no.push(format!("{what} {}: {reason}", season_name(s))),
        }
    }
}

fn sinusoid_lines(f: &Fit<SinusoidAr1>, what: &str, unit: &str, ok: &mut Vec<String>, no: &mut Vec<String>) {
    match f {
        Fit::Fitted { params, n_used, .. } => {
            let d = &params.deterministic;
            let annual = d.annual.map(|a| format!(", annual amplitude {:.3} {unit}", a.amplitude)).unwrap_or_default();
            ok.push(format!(
                "{what}: mean {:.3} {unit}, daily amplitude {:.3} {unit}{annual} from {n_used} hours (eq. 2.27)",
                d.mean, d.daily.amplitude
            ));
            per_season(&params.residual, &format!("{what} residual AR(1)"), "eq. 2.29", ok, no, |a| {
                format!("phi {:.4}, sigma2_e {:.4} {unit}^2", a.phi, a.sigma2_e)
            });
        }
        Fit::NotFitted { reason } => no.push(format!("{what}: {reason}")),
    }
}

/// (fitted, not fitted) lines: which model from how much data, and why not.
pub fn summarise(soc: &WeatherSoc) -> (Vec<String>, Vec<String>) {
    let (mut ok, mut no) = (Vec::new(), Vec::new());
    match &soc.seasons {
        Fit::Fitted { params, n_used, .. } => ok.push(format!(
            "seasons: stationary distribution DJF {:.4}, MAM {:.4}, JJA {:.4}, SON {:.4} from {n_used} hours (Sect. 2.3.1)",
            params.share[0], params.share[1], params.share[2], params.share[3]
        )),
        Fit::NotFitted { reason } => no.push(format!("seasons: {reason}")),
    }
    sinusoid_lines(&soc.temperature, "temperature", "degC", &mut ok, &mut no);
    sinusoid_lines(&soc.humidity, "humidity", "%", &mut ok, &mut no);
    match &soc.pressure {
        Fit::Fitted { params, .. } => {
            let b = &params.best;
            let tried = params.candidates.len();
            let failed = params.candidates.iter().filter(|c| c.value.is_none()).count();
            let d_by = match &params.unit_root {
                Some(t) => format!("d = {} by the ADF test (statistic {:.2}, p {:.2e}, {} lags)", b.d, t.statistic, t.p_value, t.lags),
                None => format!("d = {} given", b.d),
            };
            ok.push(format!(
                "pressure: ARIMA({},{},{}) chosen by {:?} among {tried} candidates ({failed} failed), {d_by}, sigma2_e {:.5} hPa^2, from {} hours ({} missing) (eq. 2.30)",
                b.p, b.d, b.q, params.criterion, b.sigma2_e, b.n_obs, b.n_missing
            ));
        }
        Fit::NotFitted { reason } => no.push(format!("pressure: {reason}")),
    }
    for s in Season::ALL {
        match soc.precipitation.get(s) {
            Fit::Fitted { params, n_used, .. } => {
                let o = &params.occurrence;
                ok.push(format!(
                    "precipitation {}: dry/wet chain p_H11 {:.4}, p_H22 {:.4} from {n_used} transitions (eq. 2.31-2.33)",
                    season_name(s),
                    o.p_h11,
                    o.p_h22
                ));
                match &params.amount {
                    Fit::Fitted { params: g, n_used, .. } => ok.push(format!(
                        "precipitation {} amount: Gamma shape {:.4}, rate {:.4} 1/mm, truncated at {} mm, {}, from {n_used} wet hours (eq. 2.34)",
                        season_name(s),
                        g.shape,
                        g.rate,
                        g.lower,
                        if g.resolution > 0.0 {
                            format!("amounts recorded in steps of {} mm (interval-censored fit)", g.resolution)
                        } else {
                            "exact amounts".into()
                        }
                    )),
                    Fit::NotFitted { reason } => no.push(format!("precipitation {} amount: {reason}", season_name(s))),
                }
            }
            Fit::NotFitted { reason } => no.push(format!("precipitation {}: {reason}", season_name(s))),
        }
    }
    per_season(&soc.wind, "wind VAR", "eq. 2.35-2.36", &mut ok, &mut no, |w| {
        format!(
            "{:?}, order {} by AIC, mean direction {:.1} deg (R {:.3}), spectral radius {:.4}",
            w.representation, w.var.p, w.mean_direction_deg, w.mean_resultant_length, w.var.spectral_radius
        )
    });
    (ok, no)
}

/// The MCAP contents of a weather sOC.
pub fn mcap_contents(rec: &HourlyRecord, file: &WeatherSocFile, cfg: &WeatherStageConfig) -> SocMcap {
    let t_ns: Vec<u64> = rec.t_s.iter().map(|&t| (t.max(0) as u64) * 1_000_000_000).collect();
    let off_s = (cfg.local_utc_offset_h * 3600.0).round() as i64;
    let t_h: Vec<f64> = rec.t_s.iter().map(|&t| (t + off_s) as f64 / 3600.0).collect();
    let mut series = Vec::new();
    let mut push = |topic: String, values: Vec<f64>| series.push(ScalarSeries { topic, points: t_ns.iter().copied().zip(values).collect() });
    let names = ["temperature", "humidity", "pressure", "precipitation", "wind_speed", "wind_direction"];
    let soc = &file.soc;
    for (k, name) in names.iter().enumerate() {
        if !rec.mapped[k] {
            continue;
        }
        push(format!("{PREFIX}/{name}/observed"), rec.cols[k].clone());
        let sin = match k {
            0 => soc.temperature.params(),
            1 => soc.humidity.params(),
            _ => None,
        };
        if let Some(p) = sin {
            let det: Vec<f64> = t_h.iter().map(|&t| p.deterministic.eval(t)).collect();
            push(format!("{PREFIX}/{name}/deterministic"), det);
            push(format!("{PREFIX}/{name}/residual"), p.deterministic.residuals(&t_h, &rec.cols[k]));
        }
        if k == 2
            && let Some(sel) = soc.pressure.params()
        {
            push(format!("{PREFIX}/pressure/residual"), sel.best.residuals(&rec.cols[2]));
        }
    }
    let season: Vec<f64> = rec.t_s.iter().map(|&t| Season::from_unix_s(t, off_s).index() as f64).collect();
    push(format!("{PREFIX}/season"), season);

    let mut params = BTreeMap::new();
    flatten_json("", &serde_json::to_value(soc).unwrap_or_default(), &mut params);
    let mut source = BTreeMap::new();
    let mut head = serde_json::to_value(file).unwrap_or_default();
    if let Some(m) = head.as_object_mut() {
        m.remove("soc");
    }
    flatten_json("", &head, &mut source);
    let t0 = t_ns.first().copied().unwrap_or(0);
    let line = |level, name: &str, msg: &str| LogLine { t_ns: t0, level, name: name.to_string(), text: msg.to_string() };
    let model_of = |s: &str| s.split([' ', ':']).next().unwrap_or("weather").to_string();
    let mut log = Vec::new();
    log.extend(file.fitted.iter().map(|s| line(LogLevel::Info, &model_of(s), &format!("fitted: {s}"))));
    log.extend(file.not_fitted.iter().map(|s| line(LogLevel::Warn, &model_of(s), &format!("not fitted: {s}"))));
    log.extend(file.warnings.iter().map(|s| line(LogLevel::Warn, "data", s)));
    SocMcap {
        series,
        metadata: vec![("opcycle.soc.weather".into(), params), ("opcycle.soc.weather.inputs".into(), source)],
        logs: vec![(format!("{PREFIX}/log"), log)],
    }
}
