//! The view of `classify`'s outputs: a customer's mission matrix as one bar chart per topography
//! class (x = duration bin, one bar colour per distance bin, the mode cell in yellow and the reference
//! missions marked by a white bar; thesis Table 3.1 / Fig. 3.1) beside the missions per class and the legend, and a mission's
//! bird's-eye view as a document.

use super::input::FileData;
use super::scene::{Axis, Content, Entity, Layout, Part, ViewKind, colour, part};

/// Class topic slugs in class order (`classify::run::view::class_slug`) and their names.
const CLASSES: [(&str, &str); 4] = [("flat", "FLAT"), ("p_flat", "P-FLAT"), ("hilly", "HILLY"), ("v_hilly", "V-HILLY")];

/// A marked cell: class name, distance bin, duration bin, and a text.
#[derive(Clone, Debug, PartialEq)]
pub struct Mark {
    /// Class name (`P-FLAT`).
    pub class: String,
    /// Distance bin.
    pub d: usize,
    /// Duration bin.
    pub t: usize,
    /// What it is.
    pub text: String,
}

/// Parses the matrix file's `mode_cells` / `references` rows: `CLASS<TAB>d<TAB>t<TAB>text` per line.
pub fn marks(v: Option<&str>) -> Vec<Mark> {
    v.unwrap_or("")
        .lines()
        .filter_map(|l| {
            let mut it = l.splitn(4, '\t');
            Some(Mark {
                class: it.next()?.to_string(),
                d: it.next()?.parse().ok()?,
                t: it.next()?.parse().ok()?,
                text: it.next().unwrap_or("").to_string(),
            })
        })
        .collect()
}

/// The counts of one class as `[distance bin][duration bin]`: from one message holding every cell
/// (distance-major), or (older files) one message per cell at log time = cell index seconds.
fn counts(d: &FileData, slug: &str, nd: usize, nt: usize) -> Option<Vec<Vec<f64>>> {
    let msgs = d.series.get(&format!("/matrix/count/{slug}"))?;
    let mut cells = vec![0.0; nd * nt];
    if msgs.len() == 1 && msgs[0].1.len() == nd * nt {
        cells.copy_from_slice(&msgs[0].1);
    } else {
        for (t, v) in msgs {
            let k = (*t / 1_000_000_000) as usize;
            if k < cells.len() {
                cells[k] = v.first().copied().unwrap_or(0.0);
            }
        }
    }
    Some(cells.chunks(nt.max(1)).map(<[f64]>::to_vec).collect())
}

/// Builds the part of a customer's matrix file under `root`.
pub fn matrix(d: &FileData, root: &str) -> Part {
    let rec = "opcycle.matrix";
    let split = |k: &str| -> Vec<String> { d.meta(rec, k).map(|v| v.split('|').map(str::to_string).collect()).unwrap_or_default() };
    let (dl, tl) = (split("distance_labels"), split("duration_labels"));
    let (nd, nt) = (dl.len(), tl.len());
    let modes = marks(d.meta(rec, "mode_cells"));
    let refs = marks(d.meta(rec, "references"));
    let mut ents = Vec::new();
    let mut charts = Vec::new();
    // Bars of one duration bin sit side by side, one per distance bin, within 0.8 of the x unit
    // centred on the duration bin's tick (the viewer draws a bar from its abscissa to abscissa +
    // width). The mode cell's bar is its own entity in red (so it never hides behind another bar);
    // a reference mission's cell gets a narrow white bar over its bar.
    let w = 0.8 / nd.max(1) as f64;
    let x = |di: usize, ti: usize| ti as f64 - 0.4 + di as f64 * w;
    let mut totals = Vec::new();
    for (ci, (slug, name)) in CLASSES.iter().enumerate() {
        let Some(c) = counts(d, slug, nd, nt) else { continue };
        let base = format!("{root}/matrix/{slug}");
        let is_mode = |di: usize, ti: usize| modes.iter().any(|m| m.class == *name && m.d == di && m.t == ti);
        for (di, row) in c.iter().enumerate() {
            ents.push(Entity {
                path: format!("{base}/d{di}_{}", part(&dl[di])),
                content: Content::Bars {
                    values: row.iter().enumerate().map(|(ti, v)| if is_mode(di, ti) { 0.0 } else { *v }).collect(),
                    abscissa: (0..nt).map(|ti| x(di, ti)).collect(),
                    widths: vec![w as f32; nt],
                    colour: colour::PALETTE[di % colour::PALETTE.len()],
                },
            });
        }
        let total: f64 = c.iter().flatten().sum();
        totals.push((ci, *name, total));
        for (m, what, left, width, col) in [(&modes, "mode_cell", 0.0, 1.0, colour::HIGHLIGHT), (&refs, "reference", 0.7, 0.2, [240, 240, 240, 255])]
        {
            let ms: Vec<&Mark> = m.iter().filter(|k| k.class == *name && k.d < nd && k.t < nt).collect();
            if !ms.is_empty() {
                ents.push(Entity {
                    path: format!("{base}/{what}"),
                    content: Content::Bars {
                        values: ms.iter().map(|k| c[k.d][k.t]).collect(),
                        abscissa: ms.iter().map(|k| x(k.d, k.t) + left * w).collect(),
                        widths: vec![(w * width) as f32; ms.len()],
                        colour: col,
                    },
                });
            }
        }
        charts.push(Layout::view(
            ViewKind::BarChart,
            format!("{name}: missions per duration bin (x) and distance bin (colour), total {total}"),
            &[&base],
        ));
    }
    for (ci, name, total) in &totals {
        ents.push(Entity {
            path: format!("{root}/per_class/{}", part(name)),
            content: Content::Bars { values: vec![*total], abscissa: vec![*ci as f64 - 0.4], widths: vec![0.8], colour: colour::CLASSES[*ci] },
        });
    }
    ents.push(Entity { path: format!("{root}/legend"), content: Content::Markdown(legend(d, &dl, &tl, &modes, &refs)) });
    let grid = if charts.len() > 2 {
        let b = charts.split_off(2);
        Layout::Vertical(
            "matrix".into(),
            vec![Layout::Horizontal("matrix 1".into(), charts, vec![]), Layout::Horizontal("matrix 2".into(), b, vec![])],
            vec![],
        )
    } else {
        Layout::Horizontal("matrix".into(), charts, vec![])
    };
    let side = Layout::Vertical(
        "classes and references".into(),
        vec![
            Layout::view(ViewKind::BarChart, "missions per class (x: 0 FLAT, 1 P-FLAT, 2 HILLY, 3 V-HILLY)", &[&format!("{root}/per_class")]),
            Layout::view(ViewKind::Document, "legend, mode cells, reference missions", &[&format!("{root}/legend")]),
        ],
        vec![1.0, 2.0],
    );
    let customer = d.meta(rec, "customer").unwrap_or("?");
    Part {
        kind: "mission matrix",
        entities: ents,
        layout: Layout::Horizontal(format!("matrix {customer}"), vec![grid, side], vec![3.0, 2.0]),
        axis: Axis::Time,
        range: None,
    }
}

fn legend(d: &FileData, dl: &[String], tl: &[String], modes: &[Mark], refs: &[Mark]) -> String {
    let rec = "opcycle.matrix";
    let mut s = format!(
        "## mission matrix of {}\n\n{} missions with a topography class, {} without.\n\n**x axis: duration bin**\n\n| x | duration |\n|---|---|\n",
        d.meta(rec, "customer").unwrap_or("?"),
        d.meta(rec, "classified").unwrap_or("?"),
        d.meta(rec, "unclassified").unwrap_or("?")
    );
    for (i, l) in tl.iter().enumerate() {
        s.push_str(&format!("| {i} | {l} |\n"));
    }
    s.push_str("\n**bar colour: distance bin** (left to right within a duration bin)\n\n| bar | distance | colour |\n|---|---|---|\n");
    let names = ["blue", "orange", "green", "red", "purple", "brown", "pink", "grey"];
    for (i, l) in dl.iter().enumerate() {
        s.push_str(&format!("| d{i} | {l} | {} |\n", names[i % names.len()]));
    }
    s.push_str("\nThe class's **mode cell** is drawn in **yellow** (in place of its distance colour), a reference mission's cell carries a **narrow white** bar.\n");
    let cell = |m: &Mark| format!("{}, {}, {}", m.class, dl.get(m.d).map_or("?", |s| s.as_str()), tl.get(m.t).map_or("?", |s| s.as_str()));
    if !modes.is_empty() {
        s.push_str("\n**mode cells**\n\n");
        for m in modes {
            s.push_str(&format!("- {}: {}\n", cell(m), m.text));
        }
    }
    if let Some(o) = d.meta(rec, "overall_mode").and_then(|v| marks(Some(v)).into_iter().next()) {
        s.push_str(&format!("- overall mode cell: {}: {}\n", cell(&o), o.text));
    }
    if !refs.is_empty() {
        s.push_str("\n**reference missions** (Sect. 3.2)\n\n");
        for m in refs {
            s.push_str(&format!("- {}: {}\n", cell(m), m.text));
        }
    }
    if modes.is_empty()
        && refs.is_empty()
        && let Some(sum) = d.meta(rec, "summary")
    {
        s.push_str("\n**summary**\n\n");
        for l in sum.lines() {
            s.push_str(&format!("- {l}\n"));
        }
    }
    s
}

/// Builds the part of a mission's bird's-eye-view file under `root`.
pub fn bev(d: &FileData, root: &str) -> Part {
    let mut s = String::from("## bird's-eye view\n\n");
    for l in d.logs.get("/bev/log").into_iter().flatten() {
        s.push_str(&format!("{}\n\n", l.text));
    }
    s.push_str("| key | value |\n|---|---|\n");
    for (k, v) in d.metadata.get("opcycle.bev").into_iter().flatten() {
        s.push_str(&format!("| {k} | {} |\n", v.replace('|', "/")));
    }
    Part {
        kind: "bird's-eye view",
        entities: vec![Entity { path: format!("{root}/bev"), content: Content::Markdown(s) }],
        layout: Layout::view(ViewKind::Document, format!("bird's-eye view {root}"), &[&format!("{root}/bev")]),
        axis: Axis::Time,
        range: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn matrix_file(per_cell_messages: bool) -> FileData {
        let mut d = FileData::default();
        let mut m = std::collections::BTreeMap::new();
        m.insert("customer".to_string(), "acme".to_string());
        m.insert("distance_labels".to_string(), "<=25 km|>25 km".to_string());
        m.insert("duration_labels".to_string(), "<=1 h|1-2 h|>2 h".to_string());
        m.insert("mode_cells".to_string(), "P-FLAT\t1\t2\t3 missions".to_string());
        m.insert("references".to_string(), "P-FLAT\t0\t1\tacme/v/log.m0 (class)\nbad line".to_string());
        d.metadata.insert("opcycle.matrix".into(), m);
        let cells = [0.0, 1.0, 0.0, 0.0, 2.0, 3.0];
        let msgs = if per_cell_messages {
            cells.iter().enumerate().map(|(k, c)| (k as u64 * 1_000_000_000, vec![*c])).collect()
        } else {
            vec![(1_700_000_000_000_000_000, cells.to_vec())]
        };
        d.series.insert("/matrix/count/p_flat".into(), msgs);
        d
    }

    #[test]
    fn matrix_bars_per_distance_bin_with_marks() {
        for per_cell in [false, true] {
            let p = matrix(&matrix_file(per_cell), "acme");
            let bars = |path: &str| match &p.entities.iter().find(|e| e.path == path).unwrap_or_else(|| panic!("{path}")).content {
                Content::Bars { values, abscissa, .. } => (values.clone(), abscissa.clone()),
                c => panic!("{c:?}"),
            };
            // Two distance bins, 0.4 wide each, from t - 0.4; the mode cell (d1, t2) is its own bar.
            let close = |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
            let (v, x) = bars("acme/matrix/p_flat/d0___25_km");
            assert!(v == [0.0, 1.0, 0.0] && close(&x, &[-0.4, 0.6, 1.6]), "{v:?} {x:?}");
            let (v, x) = bars("acme/matrix/p_flat/d1__25_km");
            assert!(v == [0.0, 2.0, 0.0] && close(&x, &[0.0, 1.0, 2.0]), "{v:?} {x:?}");
            let (v, x) = bars("acme/matrix/p_flat/mode_cell");
            assert!(v == [3.0] && close(&x, &[2.0]), "{v:?} {x:?}");
            let (v, x) = bars("acme/matrix/p_flat/reference");
            assert!(v == [1.0] && close(&x, &[0.6 + 0.7 * 0.4]), "{v:?} {x:?}");
            assert_eq!(bars("acme/per_class/P-FLAT"), (vec![6.0], vec![0.6]));
            assert_eq!(p.layout.views().iter().filter(|v| matches!(v, Layout::View { kind: ViewKind::BarChart, .. })).count(), 2);
            let Content::Markdown(doc) = &p.entities.last().unwrap().content else { panic!() };
            assert!(doc.contains("| 2 | >2 h |") && doc.contains("P-FLAT, >25 km, >2 h: 3 missions"), "{doc}");
        }
    }
}
