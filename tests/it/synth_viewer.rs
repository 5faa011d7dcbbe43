//! A synthetic dOC opens in Rerun with no set-up: grade, altitude, speed limit and curvature plotted, the
//! route on the map, events in the text log, weather and traffic series plotted; CRCs valid for the Python
//! `mcap` reader.

use crate::support::logs as common;
use crate::support::viewer;

use opcycle::mcapio::synth::{Series, write_doc};
use opcycle::synth::core::{SynthInputs, SynthSettings, synthesize};
use opcycle::synth::route::RouteOrigin;
use opcycle::synth::weather::WeatherSettings;

#[test]
fn synth_outputs_open_in_rerun() {
    let dir = common::tmpdir("synth-viewer");
    let (road, mission) = opcycle::synth::truth::truth();
    let root = env!("CARGO_MANIFEST_DIR");
    let w: opcycle::estimate::weather::run::WeatherSocFile =
        serde_json::from_str(&std::fs::read_to_string(format!("{root}/examples/soc/weather_nyc_ewr.json")).unwrap()).unwrap();
    let t: opcycle::estimate::traffic::run::TrafficSocFile =
        serde_json::from_str(&std::fs::read_to_string(format!("{root}/examples/soc/traffic_adot_mainline.json")).unwrap()).unwrap();
    let inp = SynthInputs {
        road: &road,
        mission: &mission,
        weather: Some((&w.soc, (w.local_utc_offset_h * 3600.0) as i64)),
        traffic: Some((&t.soc, (t.local_utc_offset_h * 3600.0) as i64)),
        reference: None,
    };
    let set = SynthSettings {
        seed: 5,
        distance_m: Some(20_000.0),
        days: None,
        start_s: 1_704_096_000,
        origin: RouteOrigin { lat_deg: 57.7, lon_deg: 12.0, heading_deg: 0.0 },
        start_altitude_m: 0.0,
        default_speed_kmh: 80.0,
        weather: WeatherSettings::default(),
        track_every: 10,
        traffic_road_types: Default::default(),
        customer: "c".into(),
        vehicle: "v".into(),
        log: "viewer-synth".into(),
    };
    let docs = synthesize(&inp, &set, 0, true).unwrap();
    assert_eq!(docs.len(), 2);
    for d in &docs {
        let dest = dir.join(format!("{}.oc.mcap", d.oc.summary.id.stem()));
        let series: Vec<Series<'_>> = d.series.iter().map(|s| Series { topic: &s.topic, t_ns: &s.t_ns, values: &s.values }).collect();
        write_doc(&dest, &d.oc, &d.grid_extra, &series, d.traffic.as_ref(), Default::default()).unwrap();
        let got = viewer::check_viewer(
            &dest,
            &[
                ("/grid/grade_pct", "Scalars:scalars"),
                ("/grid/altitude_m", "Scalars:scalars"),
                ("/grid/speed_limit_mps", "Scalars:scalars"),
                ("/grid/curvature_1pm", "Scalars:scalars"),
                ("/gnss/track", "GeoPoints:positions"),
                ("/events", "TextLog:text"),
                ("/weather/temperature_c", "Scalars:scalars"),
                ("/traffic/mainline/density_veh_per_km", "Scalars:scalars"),
            ],
        );
        eprintln!("{got}");
    }
}
