//! Flat records of the bird's-eye view: one row per mission and one per matrix cell, the same columns in
//! Parquet, CSV and MCAP metadata (one place defines them).

use super::config::labels_lower_inclusive;
use super::config::{ClassifyConfig, labels_upper_inclusive};
use super::matrix::{MissionMatrix, ReferenceRole};
use super::mission::{MissionClass, ROAD_TYPES};

/// One value of a record.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// Text (empty = none).
    Text(String),
    /// A number (NaN = none).
    Num(f64),
    /// An integer.
    Int(i64),
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Text(s) => f.write_str(s),
            Value::Num(x) => write!(f, "{x}"),
            Value::Int(i) => write!(f, "{i}"),
        }
    }
}

/// A record: named columns in a fixed order.
pub type Record = Vec<(String, Value)>;

/// `<=50 km/h` becomes `le50_kmh`, `50-70 km/h` `50_70_kmh`, `>90 km/h` `gt90_kmh`: a column-name suffix.
fn slug(label: &str) -> String {
    label.replace("<=", "le").replace(">=", "ge").replace('>', "gt").replace(['-', ' ', '.'], "_").replace('/', "p")
}

/// Whether mission `i` is a reference of `m`: `class`, `mode_cell`, `class+mode_cell` or empty.
pub fn reference_role(m: &MissionMatrix, i: usize) -> String {
    let roles: Vec<&str> = m
        .references
        .iter()
        .filter(|r| r.mission == i)
        .map(|r| match r.role {
            ReferenceRole::Class => "class",
            ReferenceRole::ModeCell => "mode_cell",
        })
        .collect();
    roles.join("+")
}

/// The mission row (columns documented in docs/classify.md). `reference` is from [`reference_role`].
pub fn mission_record(c: &MissionClass, cfg: &ClassifyConfig, reference: &str) -> Record {
    use Value::{Int, Num, Text};
    let dl = labels_lower_inclusive(&cfg.distance_bins_km, "km");
    let tl = labels_lower_inclusive(&cfg.duration_bins_h, "h");
    let t = c.topography.as_ref();
    let tn = |f: &dyn Fn(&super::TopographyLabel) -> f64| Num(t.map_or(f64::NAN, f));
    let ts = |f: &dyn Fn(&super::TopographyLabel) -> String| Text(t.map_or(String::new(), f));
    let mut r: Record = vec![
        ("customer".into(), Text(c.id.customer.clone())),
        ("vehicle".into(), Text(c.id.vehicle.clone())),
        ("log".into(), Text(c.id.log.clone())),
        ("mission_index".into(), Int(c.id.index as i64)),
        ("start_ns".into(), Int(c.start_ns.min(i64::MAX as u64) as i64)),
        ("class".into(), ts(&|t| t.class.name().into())),
        ("class_raw".into(), ts(&|t| t.class_raw.name().into())),
        ("class_corrected".into(), ts(&|t| t.class_corrected.name().into())),
        ("class_low".into(), ts(&|t| t.class_low.name().into())),
        ("class_high".into(), ts(&|t| t.class_high.name().into())),
        ("variance_basis".into(), ts(&|t| serde_json::to_value(t.basis).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default())),
        ("topography_variance_pct2".into(), tn(&|t| t.variance_pct2)),
        ("topography_variance_raw_pct2".into(), tn(&|t| t.variance_raw_pct2)),
        ("topography_variance_corrected_pct2".into(), tn(&|t| t.variance_corrected_pct2)),
        ("topography_variance_se_pct2".into(), tn(&|t| t.variance_se_pct2)),
        ("grade_noise_var_pct2".into(), tn(&|t| t.noise_var_pct2)),
        ("topography_variance_ols_pct2".into(), tn(&|t| t.variance_ols_pct2)),
        ("topography_amplitude_pct".into(), tn(&|t| t.amplitude_pct)),
        ("hill_length_m".into(), tn(&|t| t.hill_length_m)),
        ("ar1_phi".into(), tn(&|t| t.phi)),
        ("ar1_phi_ols".into(), tn(&|t| t.phi_ols)),
        ("grid_spacing_m".into(), tn(&|t| t.spacing_m)),
        ("mean_grade_pct".into(), tn(&|t| t.mean_pct)),
        ("grade_coverage".into(), tn(&|t| t.coverage)),
        ("topography_note".into(), Text(c.topography_note.clone())),
        ("distance_km".into(), Num(c.distance_km)),
        ("duration_h".into(), Num(c.duration_h)),
        ("distance_bin".into(), Int(c.distance_bin as i64)),
        ("distance_label".into(), Text(dl.get(c.distance_bin).cloned().unwrap_or_default())),
        ("duration_bin".into(), Int(c.duration_bin as i64)),
        ("duration_label".into(), Text(tl.get(c.duration_bin).cloned().unwrap_or_default())),
        ("road_stops_per_km".into(), Num(c.road_stops_per_km)),
        ("mission_stops_per_km".into(), Num(c.mission_stops_per_km)),
        ("stops_per_km".into(), Num(c.stops_per_km)),
        ("moving_speed_kmh".into(), Num(c.moving_speed_kmh)),
    ];
    for (name, share) in ROAD_TYPES.iter().zip(&c.road_type_share) {
        r.push((format!("share_road_{name}"), Num(*share)));
    }
    let mut bands: Vec<String> = labels_upper_inclusive(&cfg.speed_limit_bands_kmh, "kmh").iter().map(|l| slug(l)).collect();
    bands.push("unknown".into());
    for (b, share) in bands.iter().zip(&c.speed_band_share) {
        r.push((format!("share_speed_{b}"), Num(*share)));
    }
    let gl = labels_upper_inclusive(&cfg.gcw_classes_t, "t");
    let w = c.weight.as_ref();
    r.push(("gcw_mean_kg".into(), Num(w.map_or(f64::NAN, |w| w.mean_kg))));
    r.push(("gcw_p95_kg".into(), Num(w.map_or(f64::NAN, |w| w.p95_kg))));
    r.push(("gcw_class".into(), Text(w.and_then(|w| gl.get(w.class).cloned()).unwrap_or_default())));
    r.push(("gcw_coverage".into(), Num(w.map_or(0.0, |w| w.coverage))));
    r.push(("reference".into(), Text(reference.to_string())));
    r
}

/// The matrix rows: every cell (zeros included) with its labels and mode flags.
pub fn matrix_records(m: &MissionMatrix) -> Vec<Record> {
    use Value::{Int, Text};
    m.cells
        .iter()
        .map(|c| {
            let is_class_mode = m.mode_cells.iter().any(|x| x == c);
            let is_mode = m.overall_mode.as_ref() == Some(c);
            let refs: Vec<String> = m
                .references
                .iter()
                .filter(|r| r.cell.class == c.class && r.cell.distance_bin == c.distance_bin && r.cell.duration_bin == c.duration_bin)
                .map(|r| r.id.stem())
                .collect();
            vec![
                ("customer".into(), Text(m.customer.clone())),
                ("class".into(), Text(c.class.name().into())),
                ("distance_bin".into(), Int(c.distance_bin as i64)),
                ("distance_label".into(), Text(m.distance_labels[c.distance_bin].clone())),
                ("duration_bin".into(), Int(c.duration_bin as i64)),
                ("duration_label".into(), Text(m.duration_labels[c.duration_bin].clone())),
                ("count".into(), Int(c.count as i64)),
                ("class_mode".into(), Int(i64::from(is_class_mode))),
                ("overall_mode".into(), Int(i64::from(is_mode))),
                ("references".into(), Text(refs.join(" "))),
            ]
        })
        .collect()
}
