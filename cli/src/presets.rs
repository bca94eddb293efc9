//! The preset experiment configs of `configs/`, embedded in the binary.

use anyhow::Result;
use waymaker::experiment::ExperimentConfig;

use crate::commands::usage;

/// `(name, TOML)` of every preset, `<task>-mp-sac` and `<task>-sac`.
pub const PRESETS: &[(&str, &str)] = &[
    (
        "pusher-4obs-mp-sac",
        include_str!("../../configs/pusher-4obs-mp-sac.toml"),
    ),
    (
        "pusher-4obs-sac",
        include_str!("../../configs/pusher-4obs-sac.toml"),
    ),
    (
        "pusher-4obs-sac-large",
        include_str!("../../configs/pusher-4obs-sac-large.toml"),
    ),
    (
        "pusher-2obs-mp-sac",
        include_str!("../../configs/pusher-2obs-mp-sac.toml"),
    ),
    (
        "pusher-2obs-sac",
        include_str!("../../configs/pusher-2obs-sac.toml"),
    ),
    (
        "reacher-4obs-mp-sac",
        include_str!("../../configs/reacher-4obs-mp-sac.toml"),
    ),
    (
        "reacher-4obs-sac",
        include_str!("../../configs/reacher-4obs-sac.toml"),
    ),
];

/// The experiment `train` runs when given no config.
pub const DEFAULT_PRESET: &str = "pusher-4obs-mp-sac";

/// The TOML of a preset.
pub fn preset_text(name: &str) -> Option<&'static str> {
    PRESETS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// Loads `spec`: a path to a TOML file, or a preset name.
pub fn load(spec: &str) -> Result<ExperimentConfig> {
    let path = std::path::Path::new(spec);
    if path.exists() {
        return Ok(ExperimentConfig::from_file(path)?);
    }
    if let Some(text) = preset_text(spec) {
        return Ok(ExperimentConfig::from_toml_str(
            text,
            &format!("configs/{spec}.toml (embedded)"),
        )?);
    }
    if spec.ends_with(".toml") || spec.contains('/') {
        return Err(waymaker::Error::io(
            path,
            std::io::Error::new(std::io::ErrorKind::NotFound, "no such config file"),
        )
        .into());
    }
    let names: Vec<&str> = PRESETS.iter().map(|(n, _)| *n).collect();
    usage(format!(
        "'{spec}' is neither a config file nor a preset; presets: {}",
        names.join(", ")
    ))
}
