//! The mission matrix of one customer: missions counted per cell of topography class x distance bin x
//! duration bin (thesis Sect. 3.2, Table 3.1, Fig. 3.1), the mode cell per class, and the reference missions.
//!
//! Reference rule (the thesis picks "one mission from each topography class" and one from the mode cell,
//! Sect. 3.2, by judgement; this rule is ours and deterministic):
//! - class reference: for each class with missions, the mission nearest to the class's median in
//!   (topography variance, distance, duration), each coordinate divided by the class's median absolute
//!   deviation of it (1 where that is 0); ties go to the earlier start, then the smaller mission id;
//! - mode-cell reference: the overall mode cell is the (class, distance bin, duration bin) cell with the most
//!   missions (ties: flatter class, then shorter distance bin, then shorter duration bin, so the thesis's
//!   "first cell" wins a tie); its reference is the mission nearest to the cell's median by the same metric,
//!   skipping missions already chosen as a class reference when the cell holds another one.

use serde::{Deserialize, Serialize};

use super::config::{ClassifyConfig, labels_lower_inclusive};
use super::gta::GtaClass;
use super::mission::MissionClass;
use crate::oc::MissionId;

/// One cell of the matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Cell {
    /// Topography class.
    pub class: GtaClass,
    /// Distance bin index.
    pub distance_bin: usize,
    /// Duration bin index.
    pub duration_bin: usize,
    /// Missions in the cell.
    pub count: usize,
}

/// Why a mission is a reference.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceRole {
    /// The representative of its topography class.
    Class,
    /// The representative of the overall mode cell.
    ModeCell,
}

/// A reference mission.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Reference {
    /// Why it was picked.
    pub role: ReferenceRole,
    /// Its index in the mission list given to [`build_matrix`].
    pub mission: usize,
    /// Its identity.
    pub id: MissionId,
    /// Its cell.
    pub cell: Cell,
    /// Its topography variance (the class basis), %^2.
    pub variance_pct2: f64,
    /// Its distance, km.
    pub distance_km: f64,
    /// Its duration, h.
    pub duration_h: f64,
}

/// The mission matrix of one customer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionMatrix {
    /// Customer.
    pub customer: String,
    /// Distance bin labels.
    pub distance_labels: Vec<String>,
    /// Duration bin labels.
    pub duration_labels: Vec<String>,
    /// Every cell (all classes x bins, zeros included), class-major, then distance, then duration.
    pub cells: Vec<Cell>,
    /// Missions without a topography class (not in the cells).
    pub unclassified: usize,
    /// The mode cell of each class that has missions (flat to very hilly).
    pub mode_cells: Vec<Cell>,
    /// The overall mode cell.
    pub overall_mode: Option<Cell>,
    /// Reference missions: one per class present, then the mode-cell reference.
    pub references: Vec<Reference>,
}

impl MissionMatrix {
    /// The count of one cell.
    pub fn count(&self, class: GtaClass, distance_bin: usize, duration_bin: usize) -> usize {
        let (nd, nt) = (self.distance_labels.len(), self.duration_labels.len());
        self.cells[(class.index() * nd + distance_bin) * nt + duration_bin].count
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn coords(m: &MissionClass) -> [f64; 3] {
    [m.topography.as_ref().map_or(f64::NAN, |t| t.variance_pct2), m.distance_km, m.duration_h]
}

/// Index (into `all`) of the member nearest the members' scaled median; `skip` members are avoided when
/// another member exists.
fn nearest_to_median(all: &[MissionClass], members: &[usize], skip: &[usize]) -> Option<usize> {
    let pts: Vec<[f64; 3]> = members.iter().map(|&i| coords(&all[i])).collect();
    let mut med = [0.0; 3];
    let mut scale = [1.0; 3];
    for k in 0..3 {
        let mut col: Vec<f64> = pts.iter().map(|p| p[k]).collect();
        med[k] = median(&mut col);
        let mut dev: Vec<f64> = pts.iter().map(|p| (p[k] - med[k]).abs()).collect();
        let mad = median(&mut dev);
        scale[k] = if mad > 0.0 { mad } else { 1.0 };
    }
    let score = |p: &[f64; 3]| (0..3).map(|k| ((p[k] - med[k]) / scale[k]).powi(2)).sum::<f64>();
    let pick = |allow_skipped: bool| {
        members
            .iter()
            .zip(&pts)
            .filter(|(i, _)| allow_skipped || !skip.contains(i))
            .min_by(|(i, p), (j, q)| {
                score(p).total_cmp(&score(q)).then(all[**i].start_ns.cmp(&all[**j].start_ns)).then(all[**i].id.cmp(&all[**j].id))
            })
            .map(|(i, _)| *i)
    };
    pick(false).or_else(|| pick(true))
}

/// Builds the matrix of one customer's classified missions (rules in the module doc).
pub fn build_matrix(customer: &str, missions: &[MissionClass], cfg: &ClassifyConfig) -> MissionMatrix {
    let distance_labels = labels_lower_inclusive(&cfg.distance_bins_km, "km");
    let duration_labels = labels_lower_inclusive(&cfg.duration_bins_h, "h");
    let (nd, nt) = (distance_labels.len(), duration_labels.len());
    let mut cells = Vec::with_capacity(4 * nd * nt);
    for class in GtaClass::ALL {
        for distance_bin in 0..nd {
            for duration_bin in 0..nt {
                cells.push(Cell { class, distance_bin, duration_bin, count: 0 });
            }
        }
    }
    let cell_index = |c: GtaClass, d: usize, t: usize| (c.index() * nd + d.min(nd - 1)) * nt + t.min(nt - 1);
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); cells.len()];
    let mut unclassified = 0;
    for (i, m) in missions.iter().enumerate() {
        match m.class() {
            Some(c) => {
                let k = cell_index(c, m.distance_bin, m.duration_bin);
                cells[k].count += 1;
                members[k].push(i);
            }
            None => unclassified += 1,
        }
    }
    // Ties: the first maximum in class-major, distance, duration order (flatter, shorter first).
    let first_max = |range: std::ops::Range<usize>| {
        range.filter(|&k| cells[k].count > 0).fold(None::<usize>, |best, k| match best {
            Some(b) if cells[b].count >= cells[k].count => Some(b),
            _ => Some(k),
        })
    };
    let per_class = nd * nt;
    let mode_cells: Vec<Cell> =
        GtaClass::ALL.iter().filter_map(|c| first_max(c.index() * per_class..(c.index() + 1) * per_class).map(|k| cells[k])).collect();
    let overall = first_max(0..cells.len());
    let reference = |role, i: usize| {
        let m = &missions[i];
        let c = m.class().unwrap_or(GtaClass::Flat);
        let mut cell = cells[cell_index(c, m.distance_bin, m.duration_bin)];
        cell.class = c;
        Reference { role, mission: i, id: m.id.clone(), cell, variance_pct2: coords(m)[0], distance_km: m.distance_km, duration_h: m.duration_h }
    };
    let mut references = Vec::new();
    for c in GtaClass::ALL {
        let of_class: Vec<usize> = (0..missions.len()).filter(|&i| missions[i].class() == Some(c)).collect();
        if let Some(i) = nearest_to_median(missions, &of_class, &[]) {
            references.push(reference(ReferenceRole::Class, i));
        }
    }
    if let Some(k) = overall {
        let chosen: Vec<usize> = references.iter().map(|r| r.mission).collect();
        if let Some(i) = nearest_to_median(missions, &members[k], &chosen) {
            references.push(reference(ReferenceRole::ModeCell, i));
        }
    }
    let overall_mode = overall.map(|k| cells[k]);
    MissionMatrix { customer: customer.to_string(), distance_labels, duration_labels, cells, unclassified, mode_cells, overall_mode, references }
}
