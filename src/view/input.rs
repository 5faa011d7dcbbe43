//! The plain contents of one opcycle output file as the view core reads it (the runner fills it from
//! `mcapio::dump`), and which kind of file it is.

use std::collections::BTreeMap;

use crate::oc::{Event, GnssFix};

/// One text-log line.
#[derive(Clone, Debug, PartialEq)]
pub struct Line {
    /// Log time, ns.
    pub t_ns: u64,
    /// Level byte (`rcl_interfaces/Log`).
    pub level: u8,
    /// Logger name.
    pub name: String,
    /// Text.
    pub text: String,
}

/// Everything one file holds.
#[derive(Clone, Debug, Default)]
pub struct FileData {
    /// The file's name as shown (relative to the input folder when one was given).
    pub label: String,
    /// Metadata records by name.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Numeric topics: `(log time ns, values)`.
    pub series: BTreeMap<String, Vec<(u64, Vec<f64>)>>,
    /// Text-log topics.
    pub logs: BTreeMap<String, Vec<Line>>,
    /// GNSS topics.
    pub fixes: BTreeMap<String, Vec<GnssFix>>,
    /// Mission events.
    pub events: Vec<Event>,
}

impl FileData {
    /// A metadata value.
    pub fn meta(&self, record: &str, key: &str) -> Option<&str> {
        self.metadata.get(record).and_then(|m| m.get(key)).map(String::as_str)
    }

    /// A numeric metadata value.
    pub fn meta_f64(&self, record: &str, key: &str) -> Option<f64> {
        self.meta(record, key).and_then(|v| v.parse().ok())
    }

    /// The first value of every message of a topic: `(t ns, value)`.
    pub fn first_values(&self, topic: &str) -> Vec<(u64, f64)> {
        self.series.get(topic).map(|v| v.iter().map(|(t, x)| (*t, x.first().copied().unwrap_or(f64::NAN))).collect()).unwrap_or_default()
    }
}

/// The kinds of file `opcycle view` knows, told apart by their metadata records.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Kind {
    /// A mission OC (`ingest`, `import-vecto`) or a synthetic dOC (`synth`).
    Mission,
    /// A mission's bird's-eye view (`classify`).
    Bev,
    /// A customer's mission matrix (`classify`).
    Matrix,
    /// A road and mission sOC (`estimate road`).
    RoadSoc,
    /// A weather sOC (`estimate weather`).
    WeatherSoc,
    /// A traffic sOC (`estimate traffic`).
    TrafficSoc,
    /// One simulated run (`sim`).
    SimRun,
    /// The fuel distributions of a sim run (`sim`).
    FuelDistribution,
}

impl Kind {
    /// The stage that writes it (the values of `--stage`).
    pub fn stage(self) -> &'static str {
        match self {
            Kind::Mission => "ingest",
            Kind::Bev | Kind::Matrix => "classify",
            Kind::RoadSoc | Kind::WeatherSoc | Kind::TrafficSoc => "estimate",
            Kind::SimRun | Kind::FuelDistribution => "sim",
        }
    }

    /// The stage names `--stage` accepts.
    pub const STAGES: [&'static str; 5] = ["ingest", "classify", "estimate", "synth", "sim"];

    /// Which kind `d` is; `None` for a file no stage of opcycle wrote.
    pub fn of(d: &FileData) -> Option<Kind> {
        let has = |n: &str| d.metadata.contains_key(n);
        Some(if has("opcycle.mission") {
            Kind::Mission
        } else if has("opcycle.bev") {
            Kind::Bev
        } else if has("opcycle.matrix") {
            Kind::Matrix
        } else if has("opcycle.soc") {
            Kind::RoadSoc
        } else if has("opcycle.soc.weather") {
            Kind::WeatherSoc
        } else if has("opcycle.soc.traffic") {
            Kind::TrafficSoc
        } else if has("opcycle.sim") {
            Kind::SimRun
        } else if d.metadata.keys().any(|k| k.starts_with("opcycle.sim.distribution.")) {
            Kind::FuelDistribution
        } else {
            return None;
        })
    }

    /// The stage of this file, telling synthetic dOCs (`synth`) from ingested missions.
    pub fn stage_of(self, d: &FileData) -> &'static str {
        if self == Kind::Mission && d.metadata.contains_key("opcycle.synth") { "synth" } else { self.stage() }
    }
}
