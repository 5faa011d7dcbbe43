//! `opcycle view` (`docs/view.md`): any opcycle output as one Rerun recording that a fleet engineer
//! can read at a glance: a distance timeline beside time, fits overlaid on what they fit, the
//! mission matrix and the fuel distributions as bar charts, the route on the map, and a layout
//! (blueprint) per kind of file.
//!
//! Stage shape: the core ([`input`] the plain contents of a file, [`scene`] what to log, and one
//! builder per kind of file: [`mission`], [`soc`], [`customer`], [`sim`]) is pure; [`run`] reads the
//! files through `mcapio::dump` and hands the [`scene::Scene`] to `run/rrd.rs`, the only code that
//! names the `rerun` crate (behind the cargo feature `view`).

pub mod customer;
pub mod input;
pub mod mission;
pub mod names;
pub mod run;
pub mod scene;
pub mod sim;
pub mod soc;

use input::{FileData, Kind};
use scene::{Part, Scene, part};

/// The entity-path root of a file from its label (`a/b/c.oc.mcap` -> `a/b/c.oc`).
pub fn root_of(label: &str) -> String {
    let label = label.strip_suffix(".mcap").unwrap_or(label);
    label.split('/').filter(|s| !s.is_empty()).map(part).collect::<Vec<_>>().join("/")
}

/// The view of one file of a known kind.
pub fn part_of(d: &FileData, kind: Kind) -> Part {
    let root = root_of(&d.label);
    match kind {
        Kind::Mission => mission::build(d, &root),
        Kind::Bev => customer::bev(d, &root),
        Kind::Matrix => customer::matrix(d, &root),
        Kind::RoadSoc | Kind::WeatherSoc | Kind::TrafficSoc => soc::build(d, &root, kind),
        Kind::SimRun => sim::run(d, &root),
        Kind::FuelDistribution => sim::distribution(d, &root),
    }
}

/// The whole recording: one tab per file in the order given (a bird's-eye view is folded into the
/// documents, not a tab, when there are other files), then the vehicle comparisons of sim runs.
pub fn build(files: &[(FileData, Kind)]) -> Scene {
    let mut parts = Vec::new();
    let others = files.iter().any(|(_, k)| *k != Kind::Bev);
    let mut bevs = Vec::new();
    for (d, k) in files {
        let p = part_of(d, *k);
        if *k == Kind::Bev && others {
            bevs.push(p);
        } else {
            parts.push(p);
        }
    }
    if !bevs.is_empty() {
        // All bird's-eye views in one tab of documents.
        let mut ents = Vec::new();
        let mut views = Vec::new();
        for b in bevs {
            ents.extend(b.entities);
            views.push(b.layout);
        }
        parts.push(Part {
            kind: "bird's-eye views",
            entities: ents,
            layout: scene::Layout::Tabs("bird's-eye views".into(), views),
            axis: scene::Axis::Time,
            range: None,
        });
    }
    let runs: Vec<(&FileData, String)> = files.iter().filter(|(_, k)| *k == Kind::SimRun).map(|(d, _)| (d, root_of(&d.label))).collect();
    parts.extend(sim::compare(&runs, "sim_comparison"));
    scene::scene(parts)
}
