//! The configurations of [`Prm`]: [`PrmConfig`] (`type = "prm"`) and
//! [`LazyPrmConfig`] (`type = "lazy_prm"`), and the [`PlannerConfig`]
//! impls that build them.

use serde::{Deserialize, Serialize};
use waymaker::{Planner, PlannerConfig, Result};

use super::Prm;
use crate::motion::MotionChecking;

/// Parameters of [`Prm`] (`type = "prm"`).
///
/// ```
/// use waymaker::PlannerConfig;
/// use waymaker_planners::PrmConfig;
/// // In a config file: `type = "prm"` and these fields.
/// let cfg: PrmConfig = toml::from_str("k_neighbors = 8").unwrap();
/// assert_eq!(cfg.build().unwrap().name(), "prm");
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PrmConfig {
    /// Neighbours each milestone tries to connect to (OMPL's default 10).
    pub k_neighbors: usize,
    /// Neighbours in the same connected component that are still connected
    /// (cycles); 0 is the 1996 paper's forest.
    pub max_redundant_edges: usize,
    /// Milestones the roadmap is grown to before the first query is
    /// answered (the learning phase); 0 grows only on demand.
    pub roadmap_milestones: usize,
    /// Longest extension of the expansion that joins a query's start and
    /// goal components when the roadmap does not connect them. `None`:
    /// RRT-Connect's default, 0.2 × the joint limits' maximum extent.
    pub expansion_range: Option<f64>,
    /// Keep every milestone the expansion adds (`true`), or only those on
    /// the path that joined the components (`false`, the default: the
    /// roadmap keeps the bridge and stays small, so later queries search a
    /// smaller graph).
    pub keep_expansion_trees: bool,
    /// The expansion checks its edges at `expansion_coarse_factor` × the
    /// resolution while it grows (bisection order) and the edges of the
    /// path that joins the components at the full resolution before it is
    /// returned (a blocked one is dropped and the expansion goes on). 1 or
    /// less checks every expansion edge fully.
    pub expansion_coarse_factor: f64,
    /// How segments are checked.
    pub motion_checking: MotionChecking,
}

impl Default for PrmConfig {
    fn default() -> Self {
        Self {
            k_neighbors: 10,
            max_redundant_edges: 2,
            roadmap_milestones: 2000,
            expansion_range: None,
            keep_expansion_trees: false,
            expansion_coarse_factor: crate::rrt_connect::DEFAULT_COARSE_FACTOR,
            motion_checking: MotionChecking::Bisection,
        }
    }
}

/// Parameters of the lazy variant (`type = "lazy_prm"`).
///
/// ```
/// use waymaker::PlannerConfig;
/// use waymaker_planners::LazyPrmConfig;
/// // In a config file: `type = "lazy_prm"` and these fields.
/// let cfg: LazyPrmConfig = toml::from_str("roadmap_milestones = 500").unwrap();
/// assert_eq!(cfg.build().unwrap().name(), "lazy_prm");
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LazyPrmConfig {
    /// Neighbours each milestone is joined to, unchecked.
    pub k_neighbors: usize,
    /// Milestones the roadmap is grown to before the first query.
    pub roadmap_milestones: usize,
    /// Edges are pre-filtered when added by a check at `coarse_factor` ×
    /// the resolution (bisection order, so a blocked edge usually fails in a
    /// few checks); the full-resolution check still happens only along
    /// candidate paths. 0 or 1 adds every edge unchecked (Bohlin & Kavraki's
    /// pure lazy PRM).
    pub coarse_factor: f64,
    /// How segments are checked.
    pub motion_checking: MotionChecking,
}

impl Default for LazyPrmConfig {
    fn default() -> Self {
        Self {
            k_neighbors: 10,
            roadmap_milestones: 4000,
            coarse_factor: 8.0,
            motion_checking: MotionChecking::Bisection,
        }
    }
}

#[typetag::serde(name = "prm")]
impl PlannerConfig for PrmConfig {
    fn build(&self) -> Result<Box<dyn Planner>> {
        Ok(Box::new(Prm::new(self.clone())?))
    }
}

#[typetag::serde(name = "lazy_prm")]
impl PlannerConfig for LazyPrmConfig {
    fn build(&self) -> Result<Box<dyn Planner>> {
        Ok(Box::new(Prm::lazy(self.clone())?))
    }
}
