//! The bird's-eye view of one mission: GTA topography class with its AR(1) parameters, and the labels a
//! fleet analyst expects. Pure: a [`MissionOc`] in, a [`MissionClass`] out.
//!
//! | label | rule | source |
//! |---|---|---|
//! | topography variance | sigma_Y^2 = sigma_e^2 / (1 - phi^2) of an AR(1) fitted to the stored grade (eq. 2.22, 2.24) by Yule-Walker on the stored grid spacing, pooled over the finite runs (no pair spans a GNSS outage); equals the grade's sample variance ([`topography_ar1`]) | thesis (estimator ours) |
//! | noise-corrected variance | max(sigma_Y^2 - `grade_noise_var_pct2`, 0), the noise term estimated by ingest | ours |
//! | GTA class | Table 2.3 on the variance chosen by `variance` (default noise-corrected) | thesis / GTA |
//! | class range | classes of `[raw - f * noise, raw]`, f = `noise_band_factor` | ours |
//! | hill length | L_h = 4 pi L_s / (pi - 2 arcsin phi) (eq. 2.23) | thesis |
//! | distance, duration bin | `distance_bins_km`, `duration_bins_h`, lower-inclusive | thesis (Table 3.1, Fig. 3.1), edges ours |
//! | stops per km | road stops, mission stops and both, per km of the mission distance | ours (events of Table 2.2) |
//! | road type share | share of the grid distance per map road type (0 urban, 1 rural, 2 motorway; `ingest` codes) | ours (road type, Sect. 2.3.1) |
//! | speed-limit band share | share of the grid distance per band of `speed_limit_bands_kmh` | ours |
//! | mean moving speed | distance / time moving (speed above the ingest standstill threshold) | ours |
//! | GCW class | 95th percentile over distance of the measured gross combination weight, classes `gcw_classes_t` | GTA parameter, edges ours |

use serde::{Deserialize, Serialize};

use super::config::{ClassifyConfig, VarianceBasis, bin_lower_inclusive, bin_upper_inclusive};
use super::gta::GtaClass;
use crate::models::road::Fit;
use crate::models::road::fused_grade::{AltitudeFix, FusedTopography, FusionSettings, fuse_fixes};
use crate::models::road::grade_fusion::{
    Dominant, DriveBin, ForceCells, FusedGrade, FusionRules, MissionCells, VehiclePriors, fit_scale, force_cells, fuse, slope_kernel,
};
use crate::models::road::topography::{fit_topography_ols, grade_moments, hill_length_m};
use crate::oc::{GridSignal, MissionId, MissionOc};

/// Names of the road-type codes ingest writes (`ingest::accumulate::road_type_code`), then `other`, `unknown`.
pub const ROAD_TYPES: [&str; 5] = ["urban", "rural", "motorway", "other", "unknown"];

/// The topography part of a mission's bird's-eye view.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TopographyLabel {
    /// Grid spacing L_s the AR(1) refers to, m.
    pub spacing_m: f64,
    /// Grid cells with a finite grade.
    pub graded_cells: usize,
    /// Share of the grid's cells with a finite grade.
    pub coverage: f64,
    /// AR(1) coefficient phi at L_s (eq. 2.22), Yule-Walker.
    pub phi: f64,
    /// Hill length L_h (eq. 2.23), m.
    pub hill_length_m: f64,
    /// Mean grade, %.
    pub mean_pct: f64,
    /// Topography amplitude sigma_Y^2 of the stored grade (eq. 2.24, Yule-Walker: the sample variance of the
    /// graded cells), %^2: the raw variance.
    pub variance_raw_pct2: f64,
    /// Asymptotic standard error of sigma_Y^2 as an estimate of the process variance,
    /// `sqrt(2 (1 + phi^2) / (n (1 - phi^2))) sigma_Y^2`, %^2.
    pub variance_se_pct2: f64,
    /// phi of the sOC estimator's OLS fit (NaN when not fitted), for comparison.
    pub phi_ols: f64,
    /// sigma_Y^2 of the sOC estimator's OLS fit, %^2 (NaN when not fitted), for comparison.
    pub variance_ols_pct2: f64,
    /// Grade variance added by GNSS altitude noise, estimated by ingest, %^2 (0 for an exact profile; NaN unknown).
    pub noise_var_pct2: f64,
    /// max(raw - noise, 0), %^2 (raw when the noise is unknown).
    pub variance_corrected_pct2: f64,
    /// Which variance the class is taken from.
    pub basis: VarianceBasis,
    /// The variance the class is taken from, %^2.
    pub variance_pct2: f64,
    /// Amplitude as a standard deviation, sqrt(variance_pct2), %.
    pub amplitude_pct: f64,
    /// GTA class of the raw variance.
    pub class_raw: GtaClass,
    /// GTA class of the noise-corrected variance.
    pub class_corrected: GtaClass,
    /// The class (of `variance_pct2`, Table 2.3).
    pub class: GtaClass,
    /// Lowest class of the noise band `[raw - f noise, raw]`.
    pub class_low: GtaClass,
    /// Highest class of the noise band (the raw class).
    pub class_high: GtaClass,
    /// The grade fused from the raw GNSS fixes and the force balance, where the log has the CAN signals
    /// (absent otherwise, and then the label is exactly the GNSS one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fusion: Option<FusionLabel>,
}

/// The fused topography of a mission (`models::road::fused_grade`): one serialized shape, documented in
/// docs/classify.md.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FusionLabel {
    /// Fused sigma_Y^2 (posterior mean of the cells' grade variance), %^2.
    pub variance_pct2: f64,
    /// Its standard error (posterior spread, hyperparameters and K), %^2; NaN when unknown.
    pub variance_se_pct2: f64,
    /// GTA class of the fused variance.
    pub class: GtaClass,
    /// Whether the fused class is the mission's class (only when its standard error is known).
    pub decides_class: bool,
    /// Force share of the information added over the prior.
    pub force_share: f64,
    /// The source that dominated.
    pub dominant: Dominant,
    /// sigma_Y^2 of the same state space on the fixes alone, %^2.
    pub gnss_only_variance_pct2: f64,
    /// Its standard error, %^2.
    pub gnss_only_variance_se_pct2: f64,
    /// GTA class of the GNSS-only variance.
    pub gnss_only_class: GtaClass,
    /// GTA class of the GNSS grade's variance (the class without the fusion).
    pub gnss_grade_class: GtaClass,
    /// K = eta T_ref from the driving runs, Nm.
    pub k_nm: f64,
    /// Its standard error, Nm.
    pub k_se_nm: f64,
    /// The full estimate (hyperparameters and their SEs).
    pub estimate: FusedTopography,
}

/// Distance-weighted mass statistics (only where the combination weight is measured).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WeightLabel {
    /// Share of the grid distance with a measured weight.
    pub coverage: f64,
    /// Mean gross combination weight over distance, kg.
    pub mean_kg: f64,
    /// 95th percentile over distance, kg (the loaded weight; robust to CVW estimation spikes).
    pub p95_kg: f64,
    /// GCW class index into the labels of `gcw_classes_t` (by `p95_kg`).
    pub class: usize,
}

/// The bird's-eye view of one mission.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionClass {
    /// Identity.
    pub id: MissionId,
    /// Start, ns since the Unix epoch.
    pub start_ns: u64,
    /// Mission distance, km.
    pub distance_km: f64,
    /// Mission duration (start to end), h.
    pub duration_h: f64,
    /// Distance bin index (labels: [`ClassifyConfig::distance_bins_km`]).
    pub distance_bin: usize,
    /// Duration bin index.
    pub duration_bin: usize,
    /// Topography, when the grade allows it.
    pub topography: Option<TopographyLabel>,
    /// Why there is no topography class (empty when there is one).
    pub topography_note: String,
    /// Road stops per km.
    pub road_stops_per_km: f64,
    /// Mission stops per km.
    pub mission_stops_per_km: f64,
    /// All stops per km.
    pub stops_per_km: f64,
    /// Mean speed while moving, km/h.
    pub moving_speed_kmh: f64,
    /// Share of the grid distance per road type, in the order of [`ROAD_TYPES`].
    pub road_type_share: Vec<f64>,
    /// Share of the grid distance per speed-limit band (labels of `speed_limit_bands_kmh`), then unknown.
    pub speed_band_share: Vec<f64>,
    /// Weight, where measured.
    pub weight: Option<WeightLabel>,
}

impl MissionClass {
    /// The GTA class, if any.
    pub fn class(&self) -> Option<GtaClass> {
        self.topography.as_ref().map(|t| t.class)
    }
}

fn per_km(n: usize, km: f64) -> f64 {
    if km > 0.0 { n as f64 / km } else { f64::NAN }
}

fn topography(oc: &MissionOc, cfg: &ClassifyConfig) -> Result<TopographyLabel, String> {
    let g = &oc.grid;
    let Some(grade) = g.get(GridSignal::GradePct) else {
        return Err("no grade on the grid (the GNSS gives no altitude)".into());
    };
    if let Some(i) = grade.iter().position(|x| x.is_infinite()) {
        return Err(format!("infinite grade at {:.0} m", g.dist_m(i)));
    }
    let graded = grade.iter().filter(|x| x.is_finite()).count();
    let coverage = if grade.is_empty() { 0.0 } else { graded as f64 / grade.len() as f64 };
    let graded_km = graded as f64 * g.spacing_m / 1000.0;
    if coverage < cfg.min_grade_coverage || graded_km < cfg.min_grade_km {
        return Err(format!(
            "grade known on {:.0} % of the grid ({graded_km:.2} km); need {:.0} % and {} km (min_grade_coverage, min_grade_km)",
            coverage * 100.0,
            cfg.min_grade_coverage * 100.0,
            cfg.min_grade_km
        ));
    }
    let t = topography_ar1(grade, g.spacing_m)?;
    let n = t.n_cells as f64;
    let raw = t.variance_pct2;
    let noise = oc.summary.grade_noise_var_pct2;
    let corrected = if noise.is_finite() { (raw - noise).max(0.0) } else { raw };
    let used = match cfg.variance {
        VarianceBasis::NoiseCorrected => corrected,
        VarianceBasis::Raw => raw,
    };
    let low = if noise.is_finite() { (raw - cfg.noise_band_factor * noise).max(0.0) } else { raw };
    let cls = |v: f64| GtaClass::from_variance(v).ok_or_else(|| format!("topography variance {v} is not a variance"));
    let p2 = t.phi * t.phi;
    let fusion = if cfg.grade_fusion { fusion_label(oc, cls(used)?) } else { None };
    let (used, low_class, high_class) = match &fusion {
        Some(f) if f.decides_class => (f.variance_pct2, cls(low)?.min(f.class), cls(raw)?.max(f.class)),
        _ => (used, cls(low)?, cls(raw)?),
    };
    Ok(TopographyLabel {
        spacing_m: g.spacing_m,
        graded_cells: graded,
        coverage,
        phi: t.phi,
        hill_length_m: t.hill_length_m,
        mean_pct: t.mean_pct,
        variance_raw_pct2: raw,
        variance_se_pct2: (2.0 * (1.0 + p2) / (n * (1.0 - p2))).sqrt() * raw,
        phi_ols: t.phi_ols,
        variance_ols_pct2: t.variance_ols_pct2,
        noise_var_pct2: noise,
        variance_corrected_pct2: corrected,
        basis: cfg.variance,
        variance_pct2: used,
        amplitude_pct: used.sqrt(),
        class_raw: cls(raw)?,
        class_corrected: cls(corrected)?,
        class: cls(used)?,
        class_low: low_class.min(cls(used)?),
        class_high: high_class.max(cls(used)?),
        fusion,
    })
}

/// The fusion label of a mission, `None` where the log lacks the fixes or the CAN signals or the fusion
/// fails (the label is then exactly the GNSS one).
fn fusion_label(oc: &MissionOc, gnss_grade_class: GtaClass) -> Option<FusionLabel> {
    let f = fuse_topography(oc, &VehiclePriors::default(), &FusionRules::default(), &FusionSettings::default()).ok()?;
    let class = GtaClass::from_variance(f.fused.variance_pct2)?;
    let gnss_only_class = GtaClass::from_variance(f.gnss_only.variance_pct2)?;
    let se = f.fused.variance_se_pct2;
    Some(FusionLabel {
        variance_pct2: f.fused.variance_pct2,
        variance_se_pct2: se,
        class,
        decides_class: se.is_finite() && se >= 0.0,
        force_share: f.force_share,
        dominant: f.dominant,
        gnss_only_variance_pct2: f.gnss_only.variance_pct2,
        gnss_only_variance_se_pct2: f.gnss_only.variance_se_pct2,
        gnss_only_class,
        gnss_grade_class,
        k_nm: f.scale.k_nm,
        k_se_nm: f.scale.k_se_nm,
        estimate: f,
    })
}

/// The AR(1) topography parameters the class rests on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TopographyAr1 {
    /// Yule-Walker phi = r_1 / r_0 at the grid spacing.
    pub phi: f64,
    /// sigma_Y^2 (eq. 2.24) of the Yule-Walker fit, = r_0, the sample variance of the graded cells, %^2.
    pub variance_pct2: f64,
    /// Hill length (eq. 2.23) from the Yule-Walker phi, m.
    pub hill_length_m: f64,
    /// Mean grade, %.
    pub mean_pct: f64,
    /// Graded cells.
    pub n_cells: usize,
    /// phi of the pooled OLS fit (the sOC's first estimator, for comparison); NaN when it is not fitted.
    pub phi_ols: f64,
    /// sigma_Y^2 of the pooled OLS fit, %^2; NaN when not fitted (e.g. phi >= 1).
    pub variance_ols_pct2: f64,
}

/// sigma_Y^2, phi and L_h of a grade grid signal (NaN = gap), pooled over the finite runs (no pair spans a
/// gap). The class uses the Yule-Walker (method-of-moments) fit of eq. 2.22: phi = r_1 / r_0 and
/// sigma_e^2 = r_0 (1 - phi^2), so eq. 2.24 gives sigma_Y^2 = r_0, the sample variance, for any record. These
/// are the moments of the sOC's grade fit (`models::road::topography::grade_moments`), so the class and the
/// sOC report one sigma_Y^2 and phi. The OLS fit (the sOC's first estimator) is reported beside it: its
/// implied sigma_e^2 / (1 - phi^2) is unstable when a mission is only a few hill lengths long (phi near 1):
/// on the sample fleet it gave 2.6 %^2 for a mission whose grade variance is 7.5 %^2, 10.3 for one of 6.1,
/// and no value at all (phi >= 1) for another.
pub fn topography_ar1(grade_pct: &[f64], spacing_m: f64) -> Result<TopographyAr1, String> {
    if let Some(i) = grade_pct.iter().position(|x| x.is_infinite()) {
        return Err(format!("infinite grade at cell {i}"));
    }
    let m = grade_moments(&[grade_pct]).map_err(|e| e.to_string())?;
    let n = m.n_cells;
    if n < 3 {
        return Err(format!("{n} graded cells, need at least 3"));
    }
    if m.r0.is_nan() || m.r0 <= 0.0 {
        return Err("constant grade: no topography variance to estimate".into());
    }
    let phi = m.phi();
    let (phi_ols, variance_ols_pct2) = match fit_topography_ols(&[grade_pct], spacing_m, 10) {
        Ok(Fit::Fitted { params, .. }) => (params.phi, params.variance_pct2),
        _ => (f64::NAN, f64::NAN),
    };
    Ok(TopographyAr1 {
        phi,
        variance_pct2: m.r0,
        hill_length_m: hill_length_m(phi, spacing_m),
        mean_pct: m.mean,
        n_cells: n,
        phi_ols,
        variance_ols_pct2,
    })
}

/// Share of grid cells per category; `cat` maps a value to a category index below `n`.
fn shares(values: Option<&[f64]>, len: usize, n: usize, unknown: usize, cat: impl Fn(f64) -> usize) -> Vec<f64> {
    let mut out = vec![0.0; n];
    if len == 0 {
        return out;
    }
    match values {
        Some(v) => {
            for &x in v {
                out[if x.is_finite() { cat(x) } else { unknown }] += 1.0;
            }
        }
        None => out[unknown] = len as f64,
    }
    out.iter_mut().for_each(|s| *s /= len as f64);
    out
}

fn weight(oc: &MissionOc, cfg: &ClassifyConfig) -> Option<WeightLabel> {
    let m = oc.grid.get(GridSignal::MassKg)?;
    let mut v: Vec<f64> = m.iter().copied().filter(|x| x.is_finite() && *x > 0.0).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let mean_kg = v.iter().sum::<f64>() / v.len() as f64;
    // Nearest-rank 95th percentile over grid cells (= over distance: the grid is regular).
    let p95_kg = v[((0.95 * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
    Some(WeightLabel {
        coverage: v.len() as f64 / m.len() as f64,
        mean_kg,
        p95_kg,
        class: bin_upper_inclusive(&cfg.gcw_classes_t, p95_kg / 1000.0).unwrap_or(0),
    })
}

/// The bird's-eye view of one mission (rules in the module table). Never fails: what cannot be labelled is
/// NaN or `None` with a note.
pub fn classify_mission(oc: &MissionOc, cfg: &ClassifyConfig) -> MissionClass {
    let s = &oc.summary;
    let distance_km = s.distance_m / 1000.0;
    let duration_h = s.duration_s() / 3600.0;
    let (topography, topography_note) = match topography(oc, cfg) {
        Ok(t) => (Some(t), String::new()),
        Err(e) => (None, e),
    };
    let len = oc.grid.len();
    let road_type_share = shares(oc.grid.get(GridSignal::RoadTypeCode), len, ROAD_TYPES.len(), 4, |c| match c {
        0.0 => 0,
        1.0 => 1,
        2.0 => 2,
        _ => 3,
    });
    let nb = cfg.speed_limit_bands_kmh.len() + 1;
    let speed_band_share = shares(oc.grid.get(GridSignal::SpeedLimitMps), len, nb + 1, nb, |v| {
        bin_upper_inclusive(&cfg.speed_limit_bands_kmh, v * 3.6 - 1e-6).unwrap_or(nb)
    });
    MissionClass {
        id: s.id.clone(),
        start_ns: s.start_ns,
        distance_km,
        duration_h,
        distance_bin: bin_lower_inclusive(&cfg.distance_bins_km, distance_km.max(0.0)).unwrap_or(0),
        duration_bin: bin_lower_inclusive(&cfg.duration_bins_h, duration_h.max(0.0)).unwrap_or(0),
        topography,
        topography_note,
        road_stops_per_km: per_km(s.road_stops, distance_km),
        mission_stops_per_km: per_km(s.mission_stops, distance_km),
        stops_per_km: per_km(s.road_stops + s.mission_stops, distance_km),
        moving_speed_kmh: if s.moving_s > 0.0 { s.distance_m / s.moving_s * 3.6 } else { f64::NAN },
        road_type_share,
        speed_band_share,
        weight: weight(oc, cfg),
    }
}

/// The mission's time bins as the grade fusion reads them (`models::road::grade_fusion`), or why not: it
/// needs wheel speed, engine speed, actual engine percent torque and the combination weight over time; the
/// gear, when logged, marks shifts; pressure and temperature, when logged, give the air density (eq. 2.13).
pub fn drive_bins(oc: &MissionOc) -> Result<Vec<DriveBin>, String> {
    use crate::oc::Signal;
    let t = &oc.time;
    let need = |s: Signal| t.get(s).filter(|v| v.iter().any(|x| x.is_finite())).ok_or_else(|| format!("no {} over time", s.name()));
    let v = need(Signal::WheelSpeedMps)?;
    let rpm = need(Signal::EngineSpeedRpm)?;
    let pct = need(Signal::EngineTorquePct)?;
    let mass = need(Signal::CombinationWeightKg)?;
    let gear = t.get(Signal::CurrentGear);
    let (kpa, temp) = (t.get(Signal::BarometricPressureKpa), t.get(Signal::AmbientTempC));
    let n = t.t_ns.len();
    let dt = t.step_s;
    // The last measured mass carries forward (CVW is sent once a second, or once per weighing).
    let mut last_mass = f64::NAN;
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        if mass[k].is_finite() && mass[k] > 0.0 {
            last_mass = mass[k];
        }
        let accel = if k > 0 && k + 1 < n { (v[k + 1] - v[k - 1]) / (2.0 * dt) } else { f64::NAN };
        let steady_gear = match gear {
            Some(g) => k > 0 && k + 1 < n && g[k].is_finite() && g[k] == g[k - 1] && g[k] == g[k + 1] && g[k] > 0.0,
            None => true,
        };
        let rho = match (kpa, temp) {
            (Some(p), Some(c)) => p[k] * 1000.0 / (287.05 * (c[k] + 273.15)),
            _ => f64::NAN,
        };
        out.push(DriveBin {
            dist_m: t.dist_m[k],
            speed_mps: v[k],
            accel_mps2: accel,
            engine_rpm: rpm[k],
            torque_pct: pct[k],
            mass_kg: last_mass,
            air_density_kgpm3: rho,
            steady_gear,
        });
    }
    Ok(out)
}

/// The force feature of a mission on its grid, or why there is none.
pub fn mission_force(oc: &MissionOc, p: &VehiclePriors, r: &FusionRules) -> Result<ForceCells, String> {
    let bins = drive_bins(oc)?;
    let f = force_cells(&bins, oc.time.step_s, oc.grid.spacing_m, oc.grid.len(), p, r);
    if f.bins == 0 {
        return Err("no bin in which the engine drives".into());
    }
    Ok(f)
}

/// The fused grade of a mission, with K and b fitted on `pool` (missions of the same vehicle, this one
/// included; each with its force feature), or why not.
pub fn fuse_mission(
    oc: &MissionOc,
    force: &ForceCells,
    pool: &[(&MissionOc, &ForceCells)],
    window_m: f64,
    r: &FusionRules,
) -> Result<FusedGrade, String> {
    let grade = oc.grid.get(GridSignal::GradePct).ok_or("no GNSS grade")?;
    let alt = oc.grid.get(GridSignal::AltitudeM).ok_or("no GNSS altitude")?;
    let kernel = slope_kernel(window_m, oc.grid.spacing_m);
    let cells: Vec<MissionCells<'_>> =
        pool.iter().filter_map(|(o, f)| o.grid.get(GridSignal::GradePct).map(|g| MissionCells { gnss_grade_pct: g, force: f })).collect();
    let scale = fit_scale(&cells, &kernel, r)?;
    fuse(alt, grade, force, oc.grid.spacing_m, &scale)
}

/// The mission's raw GNSS altitude fixes as the fusion reads them: the cleaned track ingest stored
/// (`/gnss/track`, jumps removed, each fix with its own time and altitude), each placed at the vehicle
/// distance of its time, linear between the time bins' centres (ingest places the fixes on the distance the
/// same way, linear within bins: the two differ by at most a quarter of a bin's change of speed times the
/// step, centimetres).
pub fn altitude_fixes(oc: &MissionOc) -> Vec<AltitudeFix> {
    let t = &oc.time;
    let Some(&t0) = t.t_ns.first() else { return Vec::new() };
    let ts: Vec<f64> = t.t_ns.iter().map(|&x| (x as f64 - t0 as f64) * 1e-9).collect();
    oc.track
        .iter()
        .filter(|f| f.valid && f.alt_m.is_finite())
        .map(|f| {
            let x = (f.t_ns as f64 - t0 as f64) * 1e-9;
            let k = ts.partition_point(|&s| s <= x);
            let dist_m = if k == 0 {
                t.dist_m[0]
            } else if k >= ts.len() {
                t.dist_m[ts.len() - 1]
            } else {
                let fr = (x - ts[k - 1]) / (ts[k] - ts[k - 1]);
                t.dist_m[k - 1] + fr * (t.dist_m[k] - t.dist_m[k - 1])
            };
            AltitudeFix { t_s: x, dist_m, alt_m: f.alt_m }
        })
        .collect()
}

/// The grade of the mission fused from its raw fixes and its force balance
/// (`models::road::fused_grade`), or why not (no altitude, or no CAN signals of the force balance).
pub fn fuse_topography(oc: &MissionOc, p: &VehiclePriors, r: &FusionRules, s: &FusionSettings) -> Result<FusedTopography, String> {
    let bins = drive_bins(oc)?;
    let fixes = altitude_fixes(oc);
    fuse_fixes(&bins, oc.time.step_s, &fixes, oc.grid.spacing_m, oc.grid.len(), p, r, s)
}
