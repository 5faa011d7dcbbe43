//! The one integration-test binary (a cold build links once): one module per area, shared fixtures
//! in [`support`]. Run with `./scripts/test.sh` (sets the Python venv and the data folder).

mod support;

mod arrows;
mod bootstrap;
mod classify;
mod classify_viewer;
mod convert_candump_long;
mod convert_css;
mod css_real;
mod deploy;
mod estimate_reference;
mod estimate_road;
mod estimate_road_truth;
mod estimate_stage;
mod fleet;
mod fuzz_regressions;
mod ingest_bad_input;
mod ingest_e2e;
mod ingest_sample_truth;
mod ingest_viewer;
mod ref_road;
mod road_soc;
mod samplegen;
mod sim_doc;
mod sim_traffic;
mod sim_vecto;
mod soc_real_data;
mod synth_viewer;
mod topography_altitude;
mod topography_intervals;
mod uncertainty;
mod untrusted;
mod vecto_topography;
mod view;
mod vin_ingest;
mod weather_bootstrap;
mod weather_simulation;
