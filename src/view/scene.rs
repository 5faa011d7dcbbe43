//! What to log, as plain data: entities (series on a timeline, text logs, map lines and points, bar
//! charts, documents) and the layout (the blueprint) that opens on them. The adapter
//! (`view/run/rrd.rs`) turns this into a Rerun recording; nothing here knows Rerun.

/// The x axis of a logged value: the two timelines of a recording.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Axis {
    /// Distance along the mission, whole metres (timeline [`DISTANCE_TIMELINE`], a sequence).
    Distance,
    /// Time, ns since the Unix epoch (timeline [`TIME_TIMELINE`], a timestamp).
    Time,
}

/// Name of the distance timeline (metres).
pub const DISTANCE_TIMELINE: &str = "distance";
/// Name of the time timeline.
pub const TIME_TIMELINE: &str = "time";

impl Axis {
    /// The timeline's name.
    pub fn timeline(self) -> &'static str {
        match self {
            Axis::Distance => DISTANCE_TIMELINE,
            Axis::Time => TIME_TIMELINE,
        }
    }
}

/// An RGBA colour.
pub type Rgba = [u8; 4];

/// Colours used throughout (observed data dark, fits warm, draws light).
pub mod colour {
    use super::Rgba;
    /// Observed data.
    pub const OBSERVED: Rgba = [31, 119, 180, 255];
    /// A fitted or deterministic part.
    pub const FITTED: Rgba = [214, 39, 40, 255];
    /// A limit or second quantity.
    pub const LIMIT: Rgba = [255, 127, 14, 255];
    /// Draws (simulated from a fitted model).
    pub const DRAWS: [Rgba; 4] = [[44, 160, 44, 200], [148, 103, 189, 200], [140, 86, 75, 200], [227, 119, 194, 200]];
    /// Neutral (altitude, other signals).
    pub const NEUTRAL: Rgba = [80, 80, 80, 255];
    /// Highlight (mode cells): a yellow no palette colour uses.
    pub const HIGHLIGHT: Rgba = [250, 210, 0, 255];
    /// Per topography class FLAT, P-FLAT, HILLY, V-HILLY.
    pub const CLASSES: [Rgba; 4] = [[44, 160, 44, 255], [31, 119, 180, 255], [255, 127, 14, 255], [148, 103, 189, 255]];
    /// A categorical palette (vehicles, bins).
    pub const PALETTE: [Rgba; 8] = [
        [31, 119, 180, 255],
        [255, 127, 14, 255],
        [44, 160, 44, 255],
        [214, 39, 40, 255],
        [148, 103, 189, 255],
        [140, 86, 75, 255],
        [227, 119, 194, 255],
        [127, 127, 127, 255],
    ];
}

/// Text-log level.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    /// Information.
    Info,
    /// Warning.
    Warn,
    /// Error.
    Error,
}

impl Level {
    /// From an `rcl_interfaces/Log` level byte.
    pub fn from_ros(level: u8) -> Level {
        match level {
            0..=29 => Level::Info,
            30..=39 => Level::Warn,
            _ => Level::Error,
        }
    }
}

/// What one entity holds.
#[derive(Clone, Debug, PartialEq)]
pub enum Content {
    /// A named series of scalars on one or both timelines: `(distance m, time ns)` per point (a
    /// missing coordinate is `None`); points with a non-finite value are not logged.
    Series {
        /// Legend name, with its unit (`speed (km/h)`).
        name: String,
        /// Colour.
        colour: Rgba,
        /// Line width, ui points.
        width: f32,
        /// `(distance m, time ns, value)`.
        points: Vec<(Option<i64>, Option<i64>, f64)>,
    },
    /// Text-log lines `(distance m, time ns, level, text)`.
    Log(Vec<(Option<i64>, Option<i64>, Level, String)>),
    /// A line on the map (static): `[lat, lon]` in degrees.
    GeoLine {
        /// Vertices.
        lat_lon: Vec<[f64; 2]>,
        /// Colour.
        colour: Rgba,
        /// Width, ui points.
        width: f32,
    },
    /// Labelled points on the map (static), all of one class.
    GeoPoints {
        /// Points `[lat, lon]`.
        lat_lon: Vec<[f64; 2]>,
        /// The class label shown for the points (annotation context).
        label: String,
        /// Colour.
        colour: Rgba,
        /// Radius, ui points.
        radius: f32,
    },
    /// A bar chart (static): bar heights at the abscissae, with widths.
    Bars {
        /// Heights.
        values: Vec<f64>,
        /// x of each bar.
        abscissa: Vec<f64>,
        /// Width of each bar (x units).
        widths: Vec<f32>,
        /// Colour.
        colour: Rgba,
    },
    /// A Markdown document (static).
    Markdown(String),
}

/// One logged entity.
#[derive(Clone, Debug, PartialEq)]
pub struct Entity {
    /// Entity path, `/`-separated, each part already safe (see [`part`]).
    pub path: String,
    /// What it holds.
    pub content: Content,
}

/// The kind of a view of the layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewKind {
    /// Scalars against the active timeline.
    TimeSeries,
    /// Bar charts.
    BarChart,
    /// The map.
    Map,
    /// A text log.
    TextLog,
    /// A Markdown document.
    Document,
}

/// The layout (blueprint): containers of views; each view shows the entities under its paths.
#[derive(Clone, Debug, PartialEq)]
pub enum Layout {
    /// A view.
    View {
        /// Kind.
        kind: ViewKind,
        /// Title.
        name: String,
        /// Entity paths shown (each with everything below it).
        paths: Vec<String>,
    },
    /// Side by side, with relative widths (empty = equal).
    Horizontal(String, Vec<Layout>, Vec<f32>),
    /// Stacked, with relative heights (empty = equal).
    Vertical(String, Vec<Layout>, Vec<f32>),
    /// Tabs.
    Tabs(String, Vec<Layout>),
}

impl Layout {
    /// A view of `kind` titled `name` on `paths`.
    pub fn view(kind: ViewKind, name: impl Into<String>, paths: &[&str]) -> Layout {
        Layout::View { kind, name: name.into(), paths: paths.iter().map(|p| p.to_string()).collect() }
    }

    /// Every view of the layout, depth first.
    pub fn views(&self) -> Vec<&Layout> {
        match self {
            Layout::View { .. } => vec![self],
            Layout::Horizontal(_, c, _) | Layout::Vertical(_, c, _) | Layout::Tabs(_, c) => c.iter().flat_map(Layout::views).collect(),
        }
    }
}

/// The view of one file: its entities, its layout and the timeline it is best read on.
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    /// What kind of file it was (`mission`, `road sOC`, ...).
    pub kind: &'static str,
    /// Entities.
    pub entities: Vec<Entity>,
    /// Layout of the file's tab.
    pub layout: Layout,
    /// The timeline its plots are drawn against.
    pub axis: Axis,
    /// The x range of the plots on that axis (the whole file, so it opens fully visible).
    pub range: Option<(i64, i64)>,
}

/// A whole recording.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Entities of every part.
    pub entities: Vec<Entity>,
    /// Root layout.
    pub layout: Layout,
    /// The timeline the viewer opens on.
    pub axis: Axis,
    /// The time selection it opens with (the first part's range).
    pub range: Option<(i64, i64)>,
}

/// Joins the parts: one tab per part (the first one active), entities concatenated.
pub fn scene(parts: Vec<Part>) -> Scene {
    let axis = parts.first().map_or(Axis::Distance, |p| p.axis);
    let range = parts.first().and_then(|p| p.range);
    let mut entities = Vec::new();
    let mut tabs = Vec::new();
    for p in parts {
        entities.extend(p.entities);
        tabs.push(p.layout);
    }
    let layout =
        if tabs.len() == 1 { tabs.pop().unwrap_or_else(|| Layout::Tabs("opcycle".into(), Vec::new())) } else { Layout::Tabs("opcycle".into(), tabs) };
    Scene { entities, layout, axis, range }
}

/// An entity-path part from arbitrary text: ASCII letters, digits, `-`, `_` and `.` kept, anything
/// else becomes `_` (so a hostile name cannot add path levels).
pub fn part(s: &str) -> String {
    let p: String = s.chars().map(|c| if c.is_ascii_alphanumeric() || "-_.".contains(c) { c } else { '_' }).collect();
    if p.is_empty() || p.chars().all(|c| c == '.') { "_".into() } else { p }
}

/// The `(min, max)` of the values, `None` when there are none.
pub fn span(xs: impl IntoIterator<Item = i64>) -> Option<(i64, i64)> {
    xs.into_iter().fold(None, |acc, x| Some(acc.map_or((x, x), |(a, b): (i64, i64)| (a.min(x), b.max(x)))))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_are_safe_and_scene_tabs_parts() {
        assert_eq!(part("a/b c"), "a_b_c");
        assert_eq!(part(".."), "_");
        assert_eq!(part(""), "_");
        assert_eq!(span([3, -1, 7]), Some((-1, 7)));
        assert_eq!(span([]), None);
        let p = |k| Part { kind: k, entities: vec![], layout: Layout::view(ViewKind::Map, k, &["x"]), axis: Axis::Time, range: Some((1, 2)) };
        let s = scene(vec![p("a"), p("b")]);
        assert!(matches!(&s.layout, Layout::Tabs(_, t) if t.len() == 2));
        assert_eq!((s.axis, s.range), (Axis::Time, Some((1, 2))));
        assert_eq!(s.layout.views().len(), 2);
        assert!(matches!(scene(vec![p("a")]).layout, Layout::View { .. }));
    }
}
