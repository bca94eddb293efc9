//! Loading a config given on the command line: a file, or a preset name
//! (the presets live in [`waymaker_experiment::presets`]).

use anyhow::Result;
use waymaker_experiment::presets::{self, preset_text};
use waymaker_experiment::ExperimentConfig;

use crate::commands::usage;

/// Loads `spec`: a path to a TOML file, or a preset name.
pub fn load(spec: &str) -> Result<ExperimentConfig> {
    let path = std::path::Path::new(spec);
    if path.exists() {
        return Ok(ExperimentConfig::from_file(path)?);
    }
    if let Some(text) = preset_text(spec) {
        return Ok(ExperimentConfig::from_toml_str(
            text,
            &presets::origin(spec),
        )?);
    }
    if spec.ends_with(".toml") || spec.contains('/') {
        return Err(waymaker::Error::io(
            path,
            std::io::Error::new(std::io::ErrorKind::NotFound, "no such config file"),
        )
        .into());
    }
    let names: Vec<&str> = presets::names().collect();
    usage(format!(
        "'{spec}' is neither a config file nor a preset; presets: {}",
        names.join(", ")
    ))
}
