//! Uncertainty of the weather and traffic sOC parameters (issue 13): the asymptotic standard errors of
//! `models::uncertainty` against statsmodels (the ARIMA's observed information) and by the coverage of
//! known truth; the weather block bootstrap's determinism.

use std::collections::HashMap;

use crate::support::python::{jv, num, rel, run_cases};
use crate::support::weather as common;

use opcycle::estimate::weather::bootstrap::{WeatherBootstrap, WeatherBootstrapConfig};
use opcycle::estimate::weather::run::{HourlyRecord, WeatherStageConfig, bootstrap_document, fit_record};
use opcycle::models::ar1::{Ar1, fit_ols_segments};
use opcycle::models::arima::fit_arima;
use opcycle::models::fit::{Fit, PerSeason, UsedUnit};
use opcycle::models::gamma::GammaFit;
use opcycle::models::markov2::{DryWetChain, simulate_precipitation};
use opcycle::models::season::{Season, season_runs};
use opcycle::models::sinusoid::{Harmonic, Sinusoids};
use opcycle::models::uncertainty::{ar1_se, arima_se, weather_standard_errors};
use opcycle::models::weather::{SinusoidAr1, WeatherConfig, WeatherRecord, fit_weather_soc};
use rand::SeedableRng;
use rand::rngs::StdRng;
use serde_json::json;

/// The ARIMA's observed-information SEs equal statsmodels' `filter(params, cov_type='approx').bse` at the
/// same parameters, on Newark 2013 pressure (d = 0, the selected (2, 0, 2)) and on Jokioinen 2013 (2, 1, 1)
/// (d = 1, leading missing hours). statsmodels differentiates by complex steps; ours are central
/// differences of a likelihood that is smooth only to ~1e-9 relative, so their accuracy is set by the step
/// (the printed step study: 0.2 % at the best single step, 3e-5 to 3e-4 with the adaptive Richardson
/// steps of `arima_se`). Tolerance 1e-3 relative: an SE off by 0.1 % moves the coverage of a 95 %
/// interval by less than 0.01 %.
#[test]
fn arima_se_matches_statsmodels() {
    let w = common::nyc("EWR");
    let nyc = fit_arima(&w.pressure_hpa, 2, 0, 2).unwrap();
    let j = common::jokioinen();
    let y13: Vec<f64> = j.t_s.iter().zip(&j.pressure_hpa).filter(|(t, _)| (1_356_998_400..1_388_534_400).contains(*t)).map(|p| *p.1).collect();
    let jok = fit_arima(&y13, 2, 1, 1).unwrap();
    let cases = json!({
        "nyc": {"kind": "arima_bse", "y": jv(&w.pressure_hpa), "order": [2, 0, 2], "params": nyc.statsmodels_params()},
        "jok": {"kind": "arima_bse", "y": jv(&y13), "order": [2, 1, 1], "params": jok.statsmodels_params()},
    });
    let r = run_cases("ref_soc.py", &cases);
    for (name, y, m) in [("nyc", &w.pressure_hpa, &nyc), ("jok", &y13, &jok)] {
        let ours = arima_se(y, m).unwrap_or_else(|| panic!("{name}: no SE"));
        let theirs = r[name]["bse"].as_array().unwrap();
        // The step study behind arima_se's choice (printed): the largest relative difference to statsmodels.
        for (rel, richardson) in [(1e-3, false), (1e-4, false), (1e-5, false), (1e-6, false), (1e-3, true), (3e-4, true), (1e-4, true), (3e-5, true)]
        {
            let worst = opcycle::models::uncertainty::arima_se_steps(y, m, rel, richardson)
                .map(|s| s.iter().zip(theirs).map(|(o, t)| rel_diff(*o, num(t))).fold(0.0, f64::max));
            println!("{name}: step {rel:e}, richardson {richardson}: worst relative difference {worst:?}");
        }
        assert_eq!(ours.len(), theirs.len(), "{name}");
        for (i, (o, t)) in ours.iter().zip(theirs).enumerate() {
            let t = num(t);
            println!(
                "{name} {}: estimate {:.6} se ours {o:.6e} statsmodels {t:.6e} ({:.1e} relative)",
                r[name]["names"][i],
                m.statsmodels_params()[i],
                rel(*o, t)
            );
            assert!(rel(*o, t) < TOL_SE, "{name} {}: se {o} vs statsmodels {t}", r[name]["names"][i]);
        }
    }
}

fn rel_diff(a: f64, b: f64) -> f64 {
    rel(a, b)
}

/// Tolerance of the ARIMA SE comparison (see the test's doc).
const TOL_SE: f64 = 1e-3;

/// The known-truth weather of the coverage check: temperature (mean 8 degC, daily amplitude 4, annual
/// 9, AR(1) residuals phi 0.95-0.98 per season) and precipitation (dry/wet chain p11 0.95-0.97, p22
/// 0.6-0.7; wet amounts Ga(shape 0.7-1.1, rate 0.6-1.0) truncated at 0.1 mm).
pub(crate) struct Truth {
    pub(crate) temp: SinusoidAr1,
    pub(crate) chain: [DryWetChain; 4],
    pub(crate) gamma: [GammaFit; 4],
}

pub(crate) fn truth() -> Truth {
    let det = Sinusoids {
        mean: 8.0,
        daily: Harmonic { amplitude: 4.0, phase_rad: -2.0 },
        annual: Some(Harmonic { amplitude: 9.0, phase_rad: -1.9 }),
        n: 0,
    };
    let ar = [(0.98, 0.6), (0.97, 0.8), (0.95, 0.7), (0.975, 0.9)];
    let residual = PerSeason::from_fn(|s| {
        let (phi, sigma2_e) = ar[s.index()];
        Fit::Fitted { params: Ar1 { c: 0.0, phi, sigma2_e, n: 0 }, n_used: 0, unit: UsedUnit::Samples }
    });
    let chain = [(950, 50, 40, 60), (960, 40, 35, 65), (970, 30, 30, 70), (955, 45, 38, 62)]
        .map(|(a, b, c, d)| DryWetChain::from_counts(a, b, c, d, 0.1).unwrap());
    let gamma = [(0.7, 0.6), (0.9, 0.8), (1.1, 1.0), (0.8, 0.7)].map(|(shape, rate)| GammaFit::new(shape, rate, 0.1));
    Truth { temp: SinusoidAr1 { deterministic: det, residual }, chain, gamma }
}

/// One simulated record of `hours` from 2021-01-01 UTC: every season run simulated from its own season's
/// models (started from their stationary distributions), as the estimator's season runs see them.
pub(crate) fn simulate(t: &Truth, hours: usize, seed: u64) -> (Vec<i64>, Vec<f64>, Vec<f64>) {
    let t_s: Vec<i64> = (0..hours as i64).map(|k| 1_609_459_200 + 3600 * k).collect();
    let seasons: Vec<Season> = t_s.iter().map(|&s| Season::from_unix_s(s, 0)).collect();
    let mut rng = StdRng::seed_from_u64(seed);
    let (mut temp, mut precip) = (vec![f64::NAN; hours], vec![f64::NAN; hours]);
    for (s, r) in season_runs(&seasons) {
        let t_h: Vec<f64> = t_s[r.clone()].iter().map(|&x| x as f64 / 3600.0).collect();
        temp[r.clone()].copy_from_slice(&t.temp.simulate(s, &t_h, &mut rng).unwrap());
        let c = &t.chain[s.index()];
        let wet0 = rand::RngExt::random::<f64>(&mut rng) < c.wet_share();
        precip[r.clone()].copy_from_slice(&simulate_precipitation(c, &t.gamma[s.index()], r.len(), wet0, &mut rng).unwrap());
    }
    (t_s, temp, precip)
}

pub(crate) fn env(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// Coverage of the known truth by estimate +- 1.96 SE (issue 13: a nominal 95 % interval should contain
/// the truth in 93-97 % of known-truth replications), through the whole weather sOC: `OPCYCLE_UNC_REPS`
/// (default 120) simulated years of temperature and precipitation from [`truth`], each refitted by
/// `fit_weather_soc` with its SEs from `weather_standard_errors`. Checked per family of parameters
/// pooled over the four seasons (AR phi, p_H11, p_H22, Gamma shape: 4 x 120 = 480 intervals each) and for
/// the daily amplitude and the mean (120 each). Bounds: with 480 intervals the coverage of a correct 95 %
/// interval has a standard deviation of 1.0 %, so [0.91, 0.985] is 4 sd below and 3.5 sd above, and an
/// SE 20 % too small (coverage 90 %) fails; with 120 intervals (sd 2.0 %) [0.87, 1.0]. The enlarged run's
/// figures (`OPCYCLE_UNC_REPS=1000`) are in the session report.
#[test]
fn asymptotic_intervals_cover_the_truth() {
    let reps = env("OPCYCLE_UNC_REPS", 120);
    let hours = env("OPCYCLE_UNC_HOURS", 8760) as usize;
    let t = truth();
    let mut want: Vec<(String, &str, f64)> = vec![
        ("soc.temperature.params.deterministic.mean".into(), "temperature mean", t.temp.deterministic.mean),
        ("soc.temperature.params.deterministic.daily.amplitude".into(), "temperature daily amplitude", 4.0),
    ];
    for s in Season::ALL {
        let k = opcycle::models::uncertainty::key(s);
        want.push((format!("soc.temperature.params.residual.{k}.params.phi"), "temperature AR phi", t.temp.residual.get(s).params().unwrap().phi));
        want.push((format!("soc.precipitation.{k}.params.occurrence.p_h11"), "Markov p_H11", t.chain[s.index()].p_h11));
        want.push((format!("soc.precipitation.{k}.params.occurrence.p_h22"), "Markov p_H22", t.chain[s.index()].p_h22));
        want.push((format!("soc.precipitation.{k}.params.amount.params.shape"), "Gamma shape", t.gamma[s.index()].shape));
    }
    let mut hits: HashMap<&str, (u64, u64, f64)> = HashMap::new();
    let cfg = WeatherConfig::default();
    for rep in 0..reps {
        let (t_s, temp, precip) = simulate(&t, hours, 1000 + rep);
        let nan = vec![f64::NAN; hours];
        let rec = WeatherRecord {
            t_s: &t_s,
            utc_offset_s: 0,
            temp_c: &temp,
            rh_pct: &nan,
            pressure_hpa: &nan,
            precip_mm: &precip,
            wind_speed_mps: &nan,
            wind_dir_deg: None,
        };
        let soc = fit_weather_soc(&rec, &cfg).unwrap();
        let se: HashMap<String, (f64, f64)> = weather_standard_errors(&rec, &soc).into_iter().map(|e| (e.path, (e.estimate, e.se))).collect();
        for (path, fam, truth) in &want {
            let (est, s) = se.get(path).copied().unwrap_or_else(|| panic!("replication {rep}: no SE for {path}"));
            let h = hits.entry(fam).or_default();
            h.0 += u64::from((est - truth).abs() <= 1.96 * s);
            h.1 += 1;
            h.2 += (est - truth).powi(2) / (s * s);
        }
    }
    let mut fams: Vec<_> = hits.into_iter().collect();
    fams.sort_by_key(|f| f.0);
    for (fam, (hit, n, z2)) in &fams {
        let cov = *hit as f64 / *n as f64;
        println!("{fam}: coverage {:.1} % of {n} intervals, mean z^2 {:.3} (1 for a correct SE)", 100.0 * cov, z2 / *n as f64);
        let lo = if *n >= 400 { 0.91 } else { 0.87 };
        assert!(cov >= lo && (*n < 400 || cov <= 0.985), "{fam}: coverage {cov} of {n}");
    }
}

/// The AR(1) OLS SE of phi is its sampling spread: over 400 series of 2000 samples (phi 0.9) the
/// standard deviation of the estimates agrees with the mean reported SE within 10 % (the sd of a sample
/// sd from 400 draws is 3.5 %: about 3 sd).
#[test]
fn ar1_se_matches_the_spread() {
    let a = Ar1 { c: 1.0, phi: 0.9, sigma2_e: 2.0, n: 0 };
    let mut rng = StdRng::seed_from_u64(5);
    let (mut est, mut ses) = (Vec::new(), Vec::new());
    for _ in 0..400 {
        let x = opcycle::models::ar1::simulate(&a, 2000, a.mean(), &mut rng);
        let f = fit_ols_segments(&[&x]).unwrap();
        est.push(f.phi);
        ses.push(ar1_se(&[&x], &f).unwrap()[1]);
    }
    let n = est.len() as f64;
    let m = est.iter().sum::<f64>() / n;
    let sd = (est.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let se = ses.iter().sum::<f64>() / n;
    println!("AR(1) phi: spread {sd:.5}, mean SE {se:.5}");
    assert!((sd / se - 1.0).abs() < 0.1, "spread {sd} vs SE {se}");
}

pub(crate) fn stage_cfg(replicates: usize, seed: u64) -> WeatherStageConfig {
    WeatherStageConfig {
        local_utc_offset_h: 0.0,
        model: WeatherConfig::default(),
        csv: None,
        mcap: None,
        bootstrap: WeatherBootstrapConfig { replicates, seed, ..Default::default() },
    }
}

/// A simulated known-truth year as the runner's hourly record (temperature and precipitation mapped).
pub(crate) fn truth_record(seed: u64) -> HourlyRecord {
    let (t_s, temp, precip) = simulate(&truth(), 8760, seed);
    let nan = vec![f64::NAN; t_s.len()];
    HourlyRecord {
        t_s,
        cols: [temp, nan.clone(), nan.clone(), precip, nan.clone(), nan],
        mapped: [true, false, false, true, false, false],
        reports: Vec::new(),
        warnings: Vec::new(),
    }
}

pub(crate) fn boot(rec: &HourlyRecord, cfg: &WeatherStageConfig) -> (opcycle::estimate::weather::run::WeatherSocFile, WeatherBootstrap) {
    let p = std::path::Path::new("truth.csv");
    let soc = fit_record(p, rec, cfg).unwrap();
    let b = bootstrap_document(p, rec, &soc, cfg);
    (soc, b)
}

/// The weather block bootstrap: same seed, same bytes with 1 and 2 threads; every replicate fits;
/// pressure is not resampled; another seed gives other replicates.
#[test]
fn weather_bootstrap_is_deterministic() {
    let rec = truth_record(77);
    let c = stage_cfg(6, 3);
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| boot(&rec, &c).1);
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap().install(|| boot(&rec, &c).1);
    assert_eq!(serde_json::to_string(&one).unwrap(), serde_json::to_string(&two).unwrap());
    assert!(one.failed.is_empty(), "{:?}", one.failed);
    assert_eq!(one.replicate_socs.len(), 6);
    assert!(one.parameters.iter().all(|p| !p.path.starts_with("soc.pressure")));
    let p = one.parameters.iter().find(|p| p.path == "soc.temperature.params.residual.jja.params.phi").unwrap();
    assert!(p.n == 6 && p.se > 0.0 && p.ci95[0] <= p.ci95[1], "{p:?}");
    let other = boot(&rec, &stage_cfg(6, 4)).1;
    assert_ne!(other.parameters.iter().find(|q| q.path == p.path).unwrap().se, p.se);
}

/// Where an asymptotic SE exists, the bootstrap SE agrees with it: one known-truth year, 150
/// replicates. The bootstrap SE from B replicates has a relative sampling error of 1 / sqrt(2 B) = 6 %;
/// the block bootstrap of an AR(1) with 7-day blocks is biased low by about the share of the memory cut at
/// the seams (1 / ((1 - phi) block_h) <= 15 %). Bound: the ratio in [0.7, 1.35], about 3 combined errors
/// either side. Printed per parameter.
#[test]
fn weather_bootstrap_se_agrees_with_asymptotic_se() {
    let rec = truth_record(91);
    // Exploration of the settings (printed only): OPCYCLE_UNC_BOOT_EXPLORE=1.
    if std::env::var("OPCYCLE_UNC_BOOT_EXPLORE").is_ok() {
        for (block_h, window_days) in [(168, 15.0), (168, 45.0), (168, 183.0), (72, 45.0), (336, 45.0)] {
            let mut c = stage_cfg(150, 5);
            c.bootstrap.block_h = block_h;
            c.bootstrap.window_days = window_days;
            let (soc, b) = boot(&rec, &c);
            let asym: HashMap<&str, f64> = soc.standard_errors.iter().map(|e| (e.path.as_str(), e.se)).collect();
            let r: Vec<String> = b
                .parameters
                .iter()
                .filter(|p| {
                    p.path.ends_with(".phi")
                        || p.path.ends_with("p_h11")
                        || p.path.ends_with("p_h22")
                        || p.path.ends_with("daily.amplitude")
                        || p.path.ends_with("annual.amplitude")
                        || p.path.ends_with("shape")
                })
                .filter_map(|p| asym.get(p.path.as_str()).map(|a| format!("{} {:.2}", p.path.trim_start_matches("soc."), p.se / a)))
                .collect();
            println!("block {block_h} h, window {window_days} d: {}", r.join(", "));
        }
    }
    let (soc, b) = boot(&rec, &stage_cfg(150, 5));
    let asym: HashMap<&str, f64> = soc.standard_errors.iter().map(|e| (e.path.as_str(), e.se)).collect();
    let mut checked = 0;
    for s in Season::ALL {
        let k = opcycle::models::uncertainty::key(s);
        for path in [
            format!("soc.temperature.params.residual.{k}.params.phi"),
            format!("soc.precipitation.{k}.params.occurrence.p_h11"),
            format!("soc.precipitation.{k}.params.occurrence.p_h22"),
        ] {
            let p = b.parameters.iter().find(|p| p.path == path).unwrap();
            let ratio = p.se / asym[path.as_str()];
            println!("{path}: estimate {:.5}, bootstrap SE {:.3e}, asymptotic SE {:.3e}, ratio {ratio:.3}", p.estimate, p.se, asym[path.as_str()]);
            assert!((0.7..=1.35).contains(&ratio), "{path}: ratio {ratio}");
            checked += 1;
        }
    }
    assert_eq!(checked, 12);
}
