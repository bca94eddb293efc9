//! Reading configuration data (TOML) with errors that name the file, the line
//! and the field.

use serde::de::DeserializeOwned;

use crate::{Error, Result};

/// Parses `text` (the contents of `file`) as TOML into `T`. Errors name the
/// file, the line and the dotted path of the offending field; an unknown
/// `type` lists the known ones.
///
/// ```
/// #[derive(serde::Deserialize, Debug)]
/// #[serde(deny_unknown_fields)]
/// struct Schedule { total_env_steps: u64 }
/// let ok: Schedule = waymaker::config::from_toml_str("total_env_steps = 5", "a.toml").unwrap();
/// assert_eq!(ok.total_env_steps, 5);
/// let err = waymaker::config::from_toml_str::<Schedule>("total_env_step = 5", "a.toml").unwrap_err();
/// assert!(err.to_string().starts_with("a.toml: line 1"));
/// ```
pub fn from_toml_str<T: DeserializeOwned>(text: &str, file: &str) -> Result<T> {
    let de = toml::Deserializer::new(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let line = inner
            .span()
            .map(|span| text[..span.start.min(text.len())].matches('\n').count() + 1);
        let field = match (line, path.as_str()) {
            (Some(l), ".") => format!("line {l}"),
            (Some(l), p) => format!("line {l}: {p}"),
            (None, p) => p.to_string(),
        };
        Error::config(file, field, inner.message().trim().to_string())
    })
}

/// Reads and parses a TOML file into `T`.
pub fn from_toml_file<T: DeserializeOwned>(path: &std::path::Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    from_toml_str(&text, &path.display().to_string())
}
