//! The adapter to the Rerun SDK (`rerun` 0.36.3, cargo feature `view`): the ONLY code that names the
//! `rerun` crate (`tests/it/arrows.rs` checks). It logs a [`Scene`] into a recording, with its
//! blueprint, and saves it as `.rrd` or streams it to a spawned viewer.
//!
//! Mapping: `Series` -> `Scalars` sent as columns on the `distance` (sequence, m) and/or `time`
//! (timestamp) timelines, with a static `SeriesLines` carrying the legend name, colour and width;
//! `Log` -> `TextLog`; `GeoLine` -> static `GeoLineStrings`; `GeoPoints` -> static `GeoPoints` with a
//! class id whose label and colour come from a static `AnnotationContext`; `Bars` -> static
//! `BarChart` with abscissa and widths; `Markdown` -> static `TextDocument`. The layout becomes a
//! `Blueprint` (containers and views), opening paused on the scene's timeline.

use std::path::Path;

use rerun::blueprint::components::{self as bpc, PanelState, PlayState};
use rerun::external::re_log_types;
use rerun::external::re_sdk_types::blueprint::archetypes as bpa;
use rerun::{RecordingStream, RecordingStreamBuilder, TimeColumn};

use crate::view::scene::{Axis, Content, Entity, Layout, Level, Scene, ViewKind};

/// What was logged.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Logged {
    /// Entities.
    pub entities: usize,
    /// Scalar points.
    pub points: usize,
}

fn colour(c: [u8; 4]) -> rerun::Color {
    rerun::Color::from_unmultiplied_rgba(c[0], c[1], c[2], c[3])
}

fn time_column(axis: Axis, xs: &[i64]) -> TimeColumn {
    match axis {
        Axis::Distance => TimeColumn::new_sequence(axis.timeline(), xs.iter().copied()),
        Axis::Time => TimeColumn::new_timestamp_nanos_since_epoch(axis.timeline(), xs.iter().copied()),
    }
}

fn log_entity(rec: &RecordingStream, e: &Entity) -> Result<usize, rerun::RecordingStreamError> {
    let path = e.path.as_str();
    match &e.content {
        Content::Series { name, colour: c, width, points } => {
            rec.log_static(path, &rerun::SeriesLines::new().with_names([name.as_str()]).with_colors([colour(*c)]).with_widths([*width]))?;
            // One chunk per combination of timelines present.
            let mut both = (Vec::new(), Vec::new(), Vec::new());
            let mut dist = (Vec::new(), Vec::new());
            let mut time = (Vec::new(), Vec::new());
            for &(d, t, v) in points {
                if !v.is_finite() {
                    continue;
                }
                match (d, t) {
                    (Some(d), Some(t)) => {
                        both.0.push(d);
                        both.1.push(t);
                        both.2.push(v);
                    }
                    (Some(d), None) => {
                        dist.0.push(d);
                        dist.1.push(v);
                    }
                    (None, Some(t)) => {
                        time.0.push(t);
                        time.1.push(v);
                    }
                    (None, None) => {}
                }
            }
            let n = both.2.len() + dist.1.len() + time.1.len();
            if !both.2.is_empty() {
                let cols = rerun::Scalars::new(both.2).columns_of_unit_batches()?;
                rec.send_columns(path, [time_column(Axis::Distance, &both.0), time_column(Axis::Time, &both.1)], cols)?;
            }
            if !dist.1.is_empty() {
                rec.send_columns(path, [time_column(Axis::Distance, &dist.0)], rerun::Scalars::new(dist.1).columns_of_unit_batches()?)?;
            }
            if !time.1.is_empty() {
                rec.send_columns(path, [time_column(Axis::Time, &time.0)], rerun::Scalars::new(time.1).columns_of_unit_batches()?)?;
            }
            Ok(n)
        }
        Content::Log(lines) => {
            for (d, t, level, text) in lines {
                rec.reset_time();
                if let Some(d) = d {
                    rec.set_time_sequence(Axis::Distance.timeline(), *d);
                }
                if let Some(t) = t {
                    rec.set_timestamp_nanos_since_epoch(Axis::Time.timeline(), *t);
                }
                let level = match level {
                    Level::Info => rerun::TextLogLevel::INFO,
                    Level::Warn => rerun::TextLogLevel::WARN,
                    Level::Error => rerun::TextLogLevel::ERROR,
                };
                if d.is_none() && t.is_none() {
                    rec.log_static(path, &rerun::TextLog::new(text.as_str()).with_level(level))?;
                } else {
                    rec.log(path, &rerun::TextLog::new(text.as_str()).with_level(level))?;
                }
            }
            rec.reset_time();
            Ok(0)
        }
        Content::GeoLine { lat_lon, colour: c, width } => {
            rec.log_static(
                path,
                &rerun::GeoLineStrings::from_lat_lon([lat_lon.clone()]).with_radii([rerun::Radius::new_ui_points(*width)]).with_colors([colour(*c)]),
            )?;
            Ok(0)
        }
        Content::GeoPoints { lat_lon, label, colour: c, radius } => {
            let rgba = rerun::Rgba32::from_unmultiplied_rgba(c[0], c[1], c[2], c[3]);
            rec.log_static(path, &rerun::AnnotationContext::new([(0u16, label.as_str(), rgba)]))?;
            rec.log_static(
                path,
                &rerun::GeoPoints::from_lat_lon(lat_lon.iter().copied())
                    .with_radii([rerun::Radius::new_ui_points(*radius)])
                    .with_colors([colour(*c)])
                    .with_class_ids(vec![0u16; lat_lon.len()]),
            )?;
            Ok(0)
        }
        Content::Bars { values, abscissa, widths, colour: c } => {
            rec.log_static(
                path,
                &rerun::BarChart::new(values.clone()).with_abscissa(abscissa.clone()).with_widths(widths.iter().copied()).with_color(colour(*c)),
            )?;
            Ok(0)
        }
        Content::Markdown(text) => {
            rec.log_static(path, &rerun::TextDocument::from_markdown(text.as_str()))?;
            Ok(0)
        }
    }
}

/// A deterministic blueprint id (a UUID) for the `k`-th container or view.
fn uuid(k: u64) -> ([u8; 16], String) {
    let mut b = [0u8; 16];
    b[..8].copy_from_slice(b"opcycle\0");
    b[8..].copy_from_slice(&k.to_be_bytes());
    b[6] = (b[6] & 0x0f) | 0x40;
    b[8] = (b[8] & 0x3f) | 0x80;
    let h: String = b.iter().map(|x| format!("{x:02x}")).collect();
    (b, format!("{}-{}-{}-{}-{}", &h[..8], &h[8..12], &h[12..16], &h[16..20], &h[20..]))
}

/// The map zoom that shows the lines (the route) under `paths` (Web Mercator: a 256-px tile covers
/// 360 deg at zoom 0; the view is several tiles wide), or `None` without geo data.
fn map_zoom(scene: &Scene, paths: &[String]) -> Option<f64> {
    let mut lat = (f64::INFINITY, f64::NEG_INFINITY);
    let mut lon = (f64::INFINITY, f64::NEG_INFINITY);
    for e in scene.entities.iter().filter(|e| paths.iter().any(|p| e.path == *p || e.path.starts_with(&format!("{p}/")))) {
        let pts = match &e.content {
            Content::GeoLine { lat_lon, .. } => lat_lon,
            _ => continue,
        };
        for p in pts {
            lat = (lat.0.min(p[0]), lat.1.max(p[0]));
            lon = (lon.0.min(p[1]), lon.1.max(p[1]));
        }
    }
    if !lat.0.is_finite() {
        return None;
    }
    let span = (lon.1 - lon.0).max((lat.1 - lat.0) / lat.0.to_radians().cos().max(0.1)).max(1e-4);
    Some(((360.0 * 2.0 / span).log2() - 1.0).clamp(1.0, 18.0).floor())
}

/// Logs `layout` into the blueprint stream `bp`; returns its blueprint path.
fn log_layout(bp: &RecordingStream, scene: &Scene, layout: &Layout, next: &mut u64) -> Result<String, rerun::RecordingStreamError> {
    let (_, id) = uuid(*next);
    *next += 1;
    match layout {
        Layout::View { kind, name, paths } => {
            let path = format!("view/{id}");
            let class = match kind {
                ViewKind::TimeSeries => "TimeSeries",
                ViewKind::BarChart => "BarChart",
                ViewKind::Map => "Map",
                ViewKind::TextLog => "TextLog",
                ViewKind::Document => "TextDocument",
            };
            let queries: Vec<String> = paths.iter().flat_map(|p| [format!("+ /{p}"), format!("+ /{p}/**")]).collect();
            bp.log(format!("{path}/ViewContents"), &bpa::ViewContents::new(queries.into_iter().map(|q| bpc::QueryExpression(q.into()))))?;
            bp.log(
                path.as_str(),
                &bpa::ViewBlueprint::new(bpc::ViewClass(class.into()))
                    .with_display_name(rerun::components::Name(name.as_str().into()))
                    .with_space_origin("/"),
            )?;
            match kind {
                // The whole file on the x axis (any timeline), independent of the other plots.
                ViewKind::TimeSeries => bp.log(
                    format!("{path}/TimeAxis"),
                    &bpa::TimeAxis::new().with_link(bpc::LinkAxis::Independent).with_view_range(bpc::TimeRange(rerun::datatypes::TimeRange {
                        start: rerun::datatypes::TimeRangeBoundary::Infinite,
                        end: rerun::datatypes::TimeRangeBoundary::Infinite,
                    })),
                )?,
                ViewKind::Map => {
                    if let Some(z) = map_zoom(scene, paths) {
                        bp.log(format!("{path}/MapZoom"), &bpa::MapZoom::new(bpc::ZoomLevel(z.into())))?;
                    }
                }
                _ => {}
            }
            Ok(path)
        }
        Layout::Horizontal(name, c, shares) => log_container(bp, scene, bpc::ContainerKind::Horizontal, name, c, shares, &id, next),
        Layout::Vertical(name, c, shares) => log_container(bp, scene, bpc::ContainerKind::Vertical, name, c, shares, &id, next),
        Layout::Tabs(name, c) => log_container(bp, scene, bpc::ContainerKind::Tabs, name, c, &[], &id, next),
    }
}

#[allow(clippy::too_many_arguments)]
fn log_container(
    bp: &RecordingStream,
    scene: &Scene,
    kind: bpc::ContainerKind,
    name: &str,
    c: &[Layout],
    shares: &[f32],
    id: &str,
    next: &mut u64,
) -> Result<String, rerun::RecordingStreamError> {
    let mut children = Vec::new();
    for child in c {
        children.push(log_layout(bp, scene, child, next)?);
    }
    let path = format!("container/{id}");
    let mut arch = bpa::ContainerBlueprint::new(kind)
        .with_display_name(rerun::components::Name(name.into()))
        .with_contents(children.iter().map(|p| bpc::IncludedContent(p.as_str().into())));
    if shares.len() == c.len() && !shares.is_empty() {
        arch = match kind {
            bpc::ContainerKind::Horizontal => arch.with_col_shares(shares.iter().map(|&x| bpc::ColumnShare(x.into()))),
            _ => arch.with_row_shares(shares.iter().map(|&x| bpc::RowShare(x.into()))),
        };
    }
    bp.log(path.as_str(), &arch)?;
    Ok(path)
}

/// Sends the scene's blueprint (layout, panels, time panel: paused on the scene's timeline) through
/// `rec`, active and the application's default.
fn send_blueprint(rec: &RecordingStream, scene: &Scene, app_id: &'static str) -> Result<(), rerun::RecordingStreamError> {
    let (bp, storage) = RecordingStreamBuilder::new(app_id).recording_id(re_log_types::RecordingId::random()).blueprint().memory()?;
    bp.set_time_sequence("blueprint", 0);
    let mut next = 0;
    // The viewport's root must be a container.
    let root = match &scene.layout {
        Layout::View { .. } => Layout::Tabs("opcycle".into(), vec![scene.layout.clone()]),
        l => l.clone(),
    };
    log_layout(&bp, scene, &root, &mut next)?;
    let (root_id, _) = uuid(0);
    bp.log(
        "viewport",
        &bpa::ViewportBlueprint::new()
            .with_root_container(bpc::RootContainer(rerun::datatypes::Uuid { bytes: root_id }))
            .with_auto_layout(bpc::AutoLayout(false.into()))
            .with_auto_views(bpc::AutoViews(false.into())),
    )?;
    bp.log("blueprint_panel", &bpa::PanelBlueprint::new().with_state(PanelState::Collapsed))?;
    bp.log("selection_panel", &bpa::PanelBlueprint::new().with_state(PanelState::Collapsed))?;
    let mut time = bpa::TimePanelBlueprint::new()
        .with_state(PanelState::Collapsed)
        .with_timeline(bpc::TimelineName(scene.axis.timeline().into()))
        .with_play_state(PlayState::Paused);
    if let Some((a, b)) = scene.range {
        time = time.with_time_selection(rerun::datatypes::AbsoluteTimeRange { min: a.into(), max: b.into() });
    }
    bp.log("time_panel", &time)?;
    drop(bp);
    let msgs = storage.take();
    let Some(id) = msgs.iter().find_map(|m| match m {
        re_log_types::LogMsg::SetStoreInfo(info) => Some(info.info.store_id.clone()),
        _ => None,
    }) else {
        return Ok(());
    };
    rec.send_blueprint(msgs, re_log_types::BlueprintActivationCommand { blueprint_id: id, make_active: true, make_default: true });
    Ok(())
}

fn log_scene(rec: &RecordingStream, scene: &Scene, app_id: &'static str) -> Result<Logged, String> {
    send_blueprint(rec, scene, app_id).map_err(|e| format!("blueprint: {e}"))?;
    let mut out = Logged::default();
    for e in &scene.entities {
        out.points += log_entity(rec, e).map_err(|err| format!("{}: {err}", e.path))?;
        out.entities += 1;
    }
    Ok(out)
}

/// Writes `scene` as a recording at `dest` (the caller makes it atomic); `app_id` names the
/// application (the viewer keeps one layout per application id).
pub fn save(scene: &Scene, app_id: &'static str, dest: &Path) -> Result<Logged, String> {
    let rec = RecordingStreamBuilder::new(app_id).save(dest).map_err(|e| format!("{}: {e}", dest.display()))?;
    let logged = log_scene(&rec, scene, app_id)?;
    rec.flush_blocking().map_err(|e| format!("{}: {e}", dest.display()))?;
    drop(rec);
    Ok(logged)
}

/// Spawns a viewer (`rerun` on the PATH) and streams `scene` to it.
pub fn spawn(scene: &Scene, app_id: &'static str) -> Result<Logged, String> {
    let rec = RecordingStreamBuilder::new(app_id)
        .spawn()
        .map_err(|e| format!("cannot start the Rerun viewer ({e}): install it with `pip install rerun-sdk==0.36.3` or use --save FILE.rrd"))?;
    let logged = log_scene(&rec, scene, app_id)?;
    rec.flush_blocking().map_err(|e| format!("viewer: {e}"))?;
    Ok(logged)
}
