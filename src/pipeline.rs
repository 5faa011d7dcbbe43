//! The pipeline TOML: one table per stage, each validated once (without I/O) before any work.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::Deserialize;

use crate::ingest::IngestConfig;

/// The pipeline TOML: one table per stage.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pipeline {
    /// Ingest settings.
    #[serde(default)]
    pub ingest: IngestConfig,
    /// Estimate settings (`[estimate.weather]`, `[estimate.traffic]`, ...).
    #[serde(default)]
    pub estimate: crate::estimate::EstimateConfig,
    /// Bird's-eye-view settings.
    #[serde(default)]
    pub classify: crate::classify::ClassifyConfig,
    /// Synthesis settings.
    #[serde(default)]
    pub synth: crate::synth::config::SynthConfig,
    /// Simulation settings.
    #[serde(default)]
    pub sim: crate::sim::config::SimConfig,
    /// The fleet run (`opcycle run`).
    #[serde(default)]
    pub run: crate::fleet::config::RunConfig,
}

/// Reads and validates a pipeline TOML.
pub fn load_pipeline(path: Option<&Path>) -> Result<(Pipeline, PathBuf)> {
    let Some(path) = path else {
        return Ok((Pipeline::default(), PathBuf::from(".")));
    };
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read the pipeline", path.display()))?;
    let p = parse_pipeline(&text).with_context(|| format!("{}", path.display()))?;
    Ok((p, path.parent().map(Path::to_path_buf).unwrap_or_default()))
}

/// Parses and validates the text of a pipeline TOML (no I/O; [`load_pipeline`] adds the path to errors).
pub fn parse_pipeline(text: &str) -> Result<Pipeline> {
    let p: Pipeline = toml::from_str(text).context("invalid pipeline TOML")?;
    p.ingest.validate()?;
    p.estimate.validate()?;
    p.classify.validate()?;
    p.synth.validate()?;
    p.sim.validate().map_err(anyhow::Error::msg)?;
    p.run.validate(false).map_err(anyhow::Error::msg)?;
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_commented_default_pipeline_is_the_defaults() {
        let path = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/pipelines/default.toml"));
        let (p, base) = load_pipeline(Some(path)).unwrap();
        assert_eq!(p.ingest, IngestConfig::default());
        assert_eq!(p.synth, crate::synth::config::SynthConfig::default());
        assert!(base.ends_with("pipelines"));
    }

    #[test]
    fn invalid_pipelines_name_the_file_and_field() {
        let dir = std::env::temp_dir().join(format!("opcycle-cli-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("bad.toml");
        std::fs::write(&p, "[ingest]\ngrid_spacing_m = -1\n").unwrap();
        let e = format!("{:#}", load_pipeline(Some(&p)).unwrap_err());
        assert!(e.contains("bad.toml") && e.contains("grid_spacing_m"), "{e}");
        std::fs::write(&p, "[ingest]\ngrid_spacing = 5\n").unwrap();
        let e = format!("{:#}", load_pipeline(Some(&p)).unwrap_err());
        assert!(e.contains("bad.toml") && e.contains("unknown field"), "{e}");
    }
}
