//! The path-file format (`docs/bench-formats.md`): a planner's solutions to
//! a scene's queries, one entry per query in query order, `states: null` for
//! a query not solved.

use std::path::Path;

use serde::{Deserialize, Serialize};
use waymaker::{Error, MotionValidator, Result};

use crate::scene::{parse_json, PlanningScene};

/// A planner's solutions to the queries of one scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathFile {
    /// The scene's `name`.
    pub scene: String,
    /// The planner's name (`"rrt_connect"`).
    pub planner: String,
    /// One entry per query, in query order.
    pub paths: Vec<PathEntry>,
}

/// The solution of one query.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathEntry {
    /// Index of the query in the scene.
    pub query: usize,
    /// The states from start to goal, or `None` (`null`) when not solved.
    pub states: Option<Vec<Vec<f64>>>,
}

/// What an independent check of one path entry found.
#[derive(Clone, Debug, PartialEq)]
pub enum PathVerdict {
    /// The query was not solved (`states: null`).
    Unsolved,
    /// The path is a solution: exact start and goal, every motion valid.
    Valid,
    /// The path is not a solution; the reason says why.
    Invalid(String),
}

impl PathFile {
    /// Reads a path file; errors name the file and the field.
    pub fn from_json_file(path: &Path) -> Result<PathFile> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let origin = path.display().to_string();
        let file: PathFile = parse_json(&text, &origin)?;
        file.validate(&origin)?;
        Ok(file)
    }

    /// Writes the path file as JSON.
    pub fn to_json_file(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| Error::model(path.display().to_string(), "<paths>", e.to_string()))?;
        std::fs::write(path, text + "\n").map_err(|e| Error::io(path, e))
    }

    /// Checks that entries are in query order, one per query index.
    pub fn validate(&self, file: &str) -> Result<()> {
        for (k, entry) in self.paths.iter().enumerate() {
            if entry.query != k {
                return Err(Error::model(
                    file,
                    format!("paths[{k}].query"),
                    format!(
                        "expected {k} (one entry per query, in query order), got {}",
                        entry.query
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Verifies every entry against `scene` with its own motion validator
    /// (the scene's semantics, independent of the planner that wrote it).
    pub fn verify(&self, scene: &PlanningScene) -> Vec<PathVerdict> {
        let validator = scene.motion_validator();
        self.paths
            .iter()
            .map(|entry| verify_entry(entry, scene, &validator))
            .collect()
    }
}

fn verify_entry(
    entry: &PathEntry,
    scene: &PlanningScene,
    validator: &dyn MotionValidator,
) -> PathVerdict {
    let Some(states) = &entry.states else {
        return PathVerdict::Unsolved;
    };
    let Some(query) = scene.queries.get(entry.query) else {
        return PathVerdict::Invalid(format!("scene has no query {}", entry.query));
    };
    if states.first() != Some(&query.start) {
        return PathVerdict::Invalid("first state is not the query's start".into());
    }
    if states.last() != Some(&query.goal) {
        return PathVerdict::Invalid("last state is not the query's goal".into());
    }
    if let Some(k) = states.iter().position(|s| s.len() != scene.dof()) {
        return PathVerdict::Invalid(format!("state {k} does not have {} joints", scene.dof()));
    }
    if states.len() == 1 && !validator.state_checker().is_valid(&states[0]) {
        return PathVerdict::Invalid("state 0 is invalid".into());
    }
    for (k, w) in states.windows(2).enumerate() {
        if !validator.is_motion_valid(&w[0], &w[1]) {
            return PathVerdict::Invalid(format!("motion {k} -> {} is invalid", k + 1));
        }
    }
    PathVerdict::Valid
}
