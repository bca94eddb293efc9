//! The preset experiment configs of `configs/`, embedded in the library so
//! that every program linking it (the CLI, the Python package, a user's
//! binary) loads the same presets by name.
//!
//! ```
//! use waymaker_experiment::presets;
//! assert!(presets::names().any(|n| n == presets::DEFAULT_PRESET));
//! assert!(presets::preset_text("pusher-4obs-sac").unwrap().contains("[agent]"));
//! ```

/// `(name, TOML)` of every preset, `<task>-mp-sac` and `<task>-sac`.
pub const PRESETS: &[(&str, &str)] = &[
    (
        "pusher-4obs-mp-sac",
        include_str!("../../../configs/pusher-4obs-mp-sac.toml"),
    ),
    (
        "pusher-4obs-sac",
        include_str!("../../../configs/pusher-4obs-sac.toml"),
    ),
    (
        "pusher-4obs-sac-large",
        include_str!("../../../configs/pusher-4obs-sac-large.toml"),
    ),
    (
        "pusher-2obs-mp-sac",
        include_str!("../../../configs/pusher-2obs-mp-sac.toml"),
    ),
    (
        "pusher-2obs-sac",
        include_str!("../../../configs/pusher-2obs-sac.toml"),
    ),
    (
        "reacher-4obs-mp-sac",
        include_str!("../../../configs/reacher-4obs-mp-sac.toml"),
    ),
    (
        "reacher-4obs-sac",
        include_str!("../../../configs/reacher-4obs-sac.toml"),
    ),
];

/// The experiment `train` runs when given no config.
pub const DEFAULT_PRESET: &str = "pusher-4obs-mp-sac";

/// The TOML of a preset.
pub fn preset_text(name: &str) -> Option<&'static str> {
    PRESETS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// The preset names, in the order of [`PRESETS`].
pub fn names() -> impl Iterator<Item = &'static str> {
    PRESETS.iter().map(|(n, _)| *n)
}

/// Where a preset's text came from, for error messages.
pub fn origin(name: &str) -> String {
    format!("configs/{name}.toml (embedded)")
}
