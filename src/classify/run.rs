//! The `classify` stage: mission OC files in, the bird's-eye view out (docs/classify.md).
//!
//! Per mission `<out>/<customer>/<vehicle>/<log>.m<k>.bev.mcap` (beside the mission's `.oc.mcap` when `--out`
//! is the ingest output); per customer `<out>/<customer>/missions.{parquet,csv}`, `matrix.{parquet,csv}` and
//! `mission-matrix.mcap`; for the run `<out>/classify-report.json`. Files are read and classified in
//! parallel (rayon); a file that cannot be read is reported and skipped.

pub mod tables;
pub mod view;

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;

use crate::classify::record::{matrix_records, mission_record, reference_role};
use crate::classify::{ClassifyConfig, MissionClass, MissionMatrix, ReferenceRole, build_matrix, classify_mission};
use crate::io::report::Outcome;
use crate::mcapio::{McapIoError, contract};
use tables::write_tables;

/// Arguments of `opcycle classify`.
#[derive(clap::Args, Debug)]
pub struct ClassifyArgs {
    /// Mission OC files (`.oc.mcap`, written by `opcycle ingest` or `import-vecto`) or folders searched
    /// recursively for `*.oc.mcap`.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output folder: `<out>/<customer>/<vehicle>/<log>.m<k>.bev.mcap`, `<out>/<customer>/missions.*`,
    /// `matrix.*`, `mission-matrix.mcap`, `<out>/classify-report.json`.
    #[arg(long)]
    pub out: PathBuf,
    /// Pipeline TOML (its `[classify]` table); defaults apply without it.
    #[arg(long)]
    pub pipeline: Option<PathBuf>,
}

/// Errors of the classify stage that stop the run (a bad input file does not: it is skipped).
#[derive(Debug, thiserror::Error)]
pub enum ClassifyError {
    /// An input path does not exist or a folder cannot be listed.
    #[error("{path}: {detail}")]
    Input {
        /// The path.
        path: PathBuf,
        /// What is wrong.
        detail: String,
    },
    /// No mission file was found.
    #[error("no mission files (*.oc.mcap) found under {0}; run `opcycle ingest` first")]
    NoInputs(String),
    /// An MCAP output could not be written.
    #[error(transparent)]
    Mcap(#[from] McapIoError),
    /// A Parquet or CSV table could not be written.
    #[error("{path}: cannot write the table: {detail}")]
    Table {
        /// The table file.
        path: PathBuf,
        /// What failed.
        detail: String,
    },
    /// The report could not be written.
    #[error("{path}: cannot write the report: {detail}")]
    Report {
        /// The report file.
        path: PathBuf,
        /// What failed.
        detail: String,
    },
}

/// One mission classified.
#[derive(Clone, Debug, Serialize)]
pub struct Classified {
    /// The input file.
    pub input: PathBuf,
    /// The mission's bird's-eye-view MCAP.
    pub output: PathBuf,
    /// The label set.
    pub mission: MissionClass,
}

/// The outputs of one customer.
#[derive(Clone, Debug, Serialize)]
pub struct CustomerOutput {
    /// The matrix with its mode cells and references.
    pub matrix: MissionMatrix,
    /// Files written (tables and the matrix MCAP).
    pub files: Vec<PathBuf>,
}

/// What a run did.
#[derive(Clone, Debug, Serialize)]
pub struct ClassifyReport {
    /// The configuration used.
    pub config: ClassifyConfig,
    /// Missions classified (with or without a topography class).
    pub classified: Vec<Classified>,
    /// Inputs skipped, with the reason.
    pub skipped: Vec<(PathBuf, String)>,
    /// Per customer.
    pub customers: BTreeMap<String, CustomerOutput>,
}

/// Mission files under `inputs`: files as given, folders searched recursively for `*.oc.mcap`; sorted.
pub fn discover(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, ClassifyError> {
    let found = crate::io::inputs::discover(inputs, ".oc.mcap")
        .map_err(|e| ClassifyError::Input { path: inputs.first().cloned().unwrap_or_default(), detail: e.to_string() })?;
    Ok(found.into_iter().map(|(p, _)| p).collect())
}

/// Where a mission's bird's-eye view goes.
pub fn bev_path(out: &Path, m: &MissionClass) -> PathBuf {
    crate::io::paths::mission_file(out, &m.id, ".bev.mcap")
}

fn f1(x: f64, digits: usize) -> String {
    if x.is_finite() { format!("{x:.digits$}") } else { "n/a".into() }
}

/// The one-line text of a mission (the `/bev/log` message and the console line).
pub fn mission_line(m: &MissionClass, cfg: &ClassifyConfig, reference: &str) -> String {
    let dl = crate::classify::config::labels_lower_inclusive(&cfg.distance_bins_km, "km");
    let tl = crate::classify::config::labels_lower_inclusive(&cfg.duration_bins_h, "h");
    let topo = match &m.topography {
        Some(t) => format!(
            "{} (sigma_Y^2 {} %^2 {}; raw {} {}, GNSS noise {}, range {}..{}), hill length {} m",
            t.class,
            f1(t.variance_pct2, 2),
            if t.basis == crate::classify::VarianceBasis::Raw { "raw" } else { "noise-corrected" },
            f1(t.variance_raw_pct2, 2),
            t.class_raw,
            f1(t.noise_var_pct2, 2),
            t.class_low,
            t.class_high,
            f1(t.hill_length_m, 0)
        ),
        None => format!("no topography class ({})", m.topography_note),
    };
    let gl = crate::classify::config::labels_upper_inclusive(&cfg.gcw_classes_t, "t");
    let gcw = m.weight.as_ref().map_or("GCW unknown".to_string(), |w| format!("GCW p95 {} t [{}]", f1(w.p95_kg / 1000.0, 1), gl[w.class]));
    format!(
        "{}/{}/{}: {topo}; {} km [{}], {} h [{}]; {} stops/km; {} km/h moving; {gcw}{}",
        m.id.customer,
        m.id.vehicle,
        m.id.stem(),
        f1(m.distance_km, 1),
        dl[m.distance_bin],
        f1(m.duration_h, 2),
        tl[m.duration_bin],
        f1(m.stops_per_km, 2),
        f1(m.moving_speed_kmh, 1),
        if reference.is_empty() { String::new() } else { format!("; reference: {reference}") }
    )
}

fn matrix_lines(m: &MissionMatrix, missions: &[&Classified]) -> Vec<String> {
    let cell = |c: &crate::classify::Cell| {
        format!("{}, {}, {} ({} mission(s))", c.class, m.distance_labels[c.distance_bin], m.duration_labels[c.duration_bin], c.count)
    };
    let mut lines: Vec<String> = m.mode_cells.iter().map(|c| format!("mode cell of {}: {}", c.class, cell(c))).collect();
    if let Some(c) = &m.overall_mode {
        lines.push(format!("overall mode cell: {}", cell(c)));
    }
    for r in &m.references {
        let role = match r.role {
            ReferenceRole::Class => format!("class {}", r.cell.class),
            ReferenceRole::ModeCell => "mode cell".to_string(),
        };
        lines.push(format!(
            "reference ({role}): {}/{}/{}: {} km, {} h, sigma_Y^2 {} %^2{}",
            r.id.customer,
            r.id.vehicle,
            r.id.stem(),
            f1(r.distance_km, 1),
            f1(r.duration_h, 2),
            f1(r.variance_pct2, 2),
            missions.get(r.mission).map(|c| format!(" ({})", c.input.display())).unwrap_or_default()
        ));
    }
    lines.push(format!("{} missions without a topography class", m.unclassified));
    lines
}

fn matrix_meta(m: &MissionMatrix, lines: &[String], as_of_ns: u64) -> BTreeMap<String, String> {
    let mut meta = BTreeMap::new();
    meta.insert("customer".into(), m.customer.clone());
    meta.insert("classified".into(), m.cells.iter().map(|c| c.count).sum::<usize>().to_string());
    meta.insert("unclassified".into(), m.unclassified.to_string());
    meta.insert("distance_labels".into(), m.distance_labels.join("|"));
    meta.insert("duration_labels".into(), m.duration_labels.join("|"));
    meta.insert("cell_order".into(), "distance_bin * n_duration_bins + duration_bin (the values of /matrix/count/<class>)".into());
    meta.insert("as_of_ns".into(), as_of_ns.to_string());
    // Machine-readable marks (one `CLASS<TAB>distance_bin<TAB>duration_bin<TAB>text` row each) for
    // `opcycle view`, which draws them on the bar charts.
    let row = |c: &crate::classify::Cell, text: String| format!("{}\t{}\t{}\t{text}", c.class, c.distance_bin, c.duration_bin);
    meta.insert("mode_cells".into(), m.mode_cells.iter().map(|c| row(c, format!("{} mission(s)", c.count))).collect::<Vec<_>>().join("\n"));
    meta.insert("overall_mode".into(), m.overall_mode.iter().map(|c| row(c, format!("{} mission(s)", c.count))).collect::<Vec<_>>().join("\n"));
    meta.insert(
        "references".into(),
        m.references
            .iter()
            .map(|r| {
                let role = match r.role {
                    ReferenceRole::Class => "class reference",
                    ReferenceRole::ModeCell => "mode-cell reference",
                };
                row(
                    &r.cell,
                    format!(
                        "{role} {}/{}/{}: {:.1} km, {:.2} h, sigma_Y^2 {:.2} %^2",
                        r.id.customer,
                        r.id.vehicle,
                        r.id.stem(),
                        r.distance_km,
                        r.duration_h,
                        r.variance_pct2
                    ),
                )
            })
            .collect::<Vec<_>>()
            .join("\n"),
    );
    meta.insert("summary".into(), lines.join("\n"));
    meta
}

/// Classifies mission files: pure library entry point of the stage (no printing).
pub fn classify_files(files: &[PathBuf], cfg: &ClassifyConfig, out: &Path) -> Result<ClassifyReport, ClassifyError> {
    let results: Vec<Result<Classified, (PathBuf, String)>> = files
        .par_iter()
        .map(|p| match contract::read_mission(p) {
            Ok(oc) => {
                let mission = classify_mission(&oc, cfg);
                Ok(Classified { input: p.clone(), output: bev_path(out, &mission), mission })
            }
            Err(e) => Err((p.clone(), e.to_string())),
        })
        .collect();
    let mut classified = Vec::new();
    let mut skipped = Vec::new();
    let mut seen: HashMap<crate::oc::MissionId, PathBuf> = HashMap::new();
    for r in results {
        match r {
            Ok(c) => {
                if let Some(first) = seen.get(&c.mission.id) {
                    skipped.push((
                        c.input.clone(),
                        format!(
                            "duplicate mission {}/{}/{} (already read from {})",
                            c.mission.id.customer,
                            c.mission.id.vehicle,
                            c.mission.id.stem(),
                            first.display()
                        ),
                    ));
                } else {
                    seen.insert(c.mission.id.clone(), c.input.clone());
                    classified.push(c);
                }
            }
            Err(e) => skipped.push(e),
        }
    }
    classified.sort_by(|a, b| a.mission.id.cmp(&b.mission.id));
    let mut by_customer: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for (i, c) in classified.iter().enumerate() {
        by_customer.entry(c.mission.id.customer.clone()).or_default().push(i);
    }
    let mut roles = vec![String::new(); classified.len()];
    let mut customers = BTreeMap::new();
    for (name, idx) in &by_customer {
        let ms: Vec<MissionClass> = idx.iter().map(|&i| classified[i].mission.clone()).collect();
        let matrix = build_matrix(name, &ms, cfg);
        for (k, &i) in idx.iter().enumerate() {
            roles[i] = reference_role(&matrix, k);
        }
        let dir = crate::io::paths::customer_dir(out, name);
        let mut files = Vec::new();
        let recs: Vec<_> = idx.iter().map(|&i| mission_record(&classified[i].mission, cfg, &roles[i])).collect();
        files.extend(write_tables(&recs, &dir.join("missions"))?);
        files.extend(write_tables(&matrix_records(&matrix), &dir.join("matrix"))?);
        let members: Vec<&Classified> = idx.iter().map(|&i| &classified[i]).collect();
        let lines = matrix_lines(&matrix, &members);
        let mcap = dir.join("mission-matrix.mcap");
        // The matrix's "as of" time: the end of the customer's last mission.
        let as_of_ns = ms.iter().map(|m| m.start_ns.saturating_add((m.duration_h.max(0.0) * 3.6e12) as u64)).max().unwrap_or(0);
        view::write_matrix(&mcap, &matrix, matrix_meta(&matrix, &lines, as_of_ns), &lines, as_of_ns)?;
        files.push(mcap);
        customers.insert(name.clone(), CustomerOutput { matrix, files });
    }
    let written: Vec<Result<(), ClassifyError>> = classified
        .par_iter()
        .zip(&roles)
        .map(|(c, role)| {
            let rec = mission_record(&c.mission, cfg, role);
            let line = mission_line(&c.mission, cfg, role);
            view::write_mission_bev(&c.output, &c.mission.id, c.mission.start_ns, &rec, c.mission.class(), &line).map_err(ClassifyError::from)
        })
        .collect();
    written.into_iter().collect::<Result<Vec<()>, _>>()?;
    Ok(ClassifyReport { config: cfg.clone(), classified, skipped, customers })
}

/// Runs `opcycle classify` with the validated `[classify]` table: prints one line per mission, the skipped
/// files, the matrix summary per customer and the counts; writes `classify-report.json`.
pub fn run(args: &ClassifyArgs, cfg: &ClassifyConfig) -> Result<Outcome, ClassifyError> {
    let files = discover(&args.inputs)?;
    if files.is_empty() {
        return Err(ClassifyError::NoInputs(args.inputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")));
    }
    let rep = classify_files(&files, cfg, &args.out)?;
    for c in &rep.classified {
        let role = reference_role_of(&rep, c);
        crate::io::report::ok_line(mission_line(&c.mission, &rep.config, &role));
    }
    for (path, why) in &rep.skipped {
        crate::io::report::fail_line(path.display(), why);
    }
    for (name, c) in &rep.customers {
        let members: Vec<&Classified> = rep.classified.iter().filter(|m| &m.mission.id.customer == name).collect();
        for l in matrix_lines(&c.matrix, &members) {
            println!("     {name}: {l}");
        }
    }
    let with_class = rep.classified.iter().filter(|c| c.mission.class().is_some()).count();
    let mut why: BTreeMap<&str, usize> = BTreeMap::new();
    for c in rep.classified.iter().filter(|c| c.mission.class().is_none()) {
        *why.entry(c.mission.topography_note.split(" (").next().unwrap_or("")).or_default() += 1;
    }
    let why: Vec<String> = why.iter().map(|(k, n)| format!("{n} ({k})")).collect();
    println!(
        "classified {} of {} file(s) ({with_class} with a topography class{}), {} skipped; {} customer(s) under {}",
        rep.classified.len(),
        files.len(),
        if why.is_empty() { String::new() } else { format!(", without one: {}", why.join("; ")) },
        rep.skipped.len(),
        rep.customers.len(),
        args.out.display()
    );
    let report = args.out.join("classify-report.json");
    crate::io::report::write_json_atomic(&report, &rep).map_err(|e| ClassifyError::Report { path: report.clone(), detail: format!("{e:#}") })?;
    Ok(if rep.skipped.is_empty() { Outcome::Success } else { Outcome::Partial })
}

fn reference_role_of(rep: &ClassifyReport, c: &Classified) -> String {
    rep.customers.get(&c.mission.id.customer).map_or(String::new(), |cu| {
        let roles: Vec<&str> = cu
            .matrix
            .references
            .iter()
            .filter(|r| r.id == c.mission.id)
            .map(|r| if r.role == ReferenceRole::Class { "class" } else { "mode_cell" })
            .collect();
        roles.join("+")
    })
}
