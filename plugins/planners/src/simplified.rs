//! A planner whose paths are simplified before they are returned.

use rand::SeedableRng;
use serde::{Deserialize, Serialize};
use waymaker::{
    Planner, PlannerConfig, PlannerOutcome, PlanningBudget, PlanningProblem, Result, SeededRng,
};

use crate::simplify::{PathSimplifier, SimplifierConfig};

/// Parameters of [`Simplified`] (`type = "simplified"`): an inner planner and
/// the simplifier applied to its paths.
///
/// ```
/// use waymaker::PlannerConfig;
/// use waymaker_planners::{RrtConnectConfig, SimplifiedConfig, SimplifierConfig};
/// // In a config file: `type = "simplified"`, `[inner]` and `[simplifier]` tables.
/// let cfg = SimplifiedConfig { inner: Box::new(RrtConnectConfig::default()), simplifier: SimplifierConfig::default() };
/// assert_eq!(cfg.build().unwrap().name(), "simplified");
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimplifiedConfig {
    /// The planner whose paths are simplified.
    pub inner: Box<dyn PlannerConfig>,
    /// Simplifier parameters.
    #[serde(default)]
    pub simplifier: SimplifierConfig,
}

#[typetag::serde(name = "simplified")]
impl PlannerConfig for SimplifiedConfig {
    fn build(&self) -> Result<Box<dyn Planner>> {
        Ok(Box::new(Simplified::new(
            self.inner.build()?,
            PathSimplifier::new(self.simplifier.clone())?,
        )))
    }
}

/// Runs the inner planner, then simplifies its path (OMPL's
/// `SimpleSetup::simplifySolution`). Simplification draws from a stream
/// seeded from `rng`, so runs stay reproducible.
pub struct Simplified {
    inner: Box<dyn Planner>,
    simplifier: PathSimplifier,
}

impl Simplified {
    /// Wraps `inner`.
    pub fn new(inner: Box<dyn Planner>, simplifier: PathSimplifier) -> Self {
        Self { inner, simplifier }
    }
}

impl Planner for Simplified {
    fn name(&self) -> &str {
        "simplified"
    }

    fn plan(
        &mut self,
        problem: &PlanningProblem<'_>,
        budget: &PlanningBudget,
        rng: &mut SeededRng,
    ) -> PlannerOutcome {
        let mut outcome = self.inner.plan(problem, budget, rng);
        if let Some(path) = &outcome.path {
            let mut stream = SeededRng::seed_from_u64(rand::Rng::random(rng));
            outcome.path = Some(
                self.simplifier
                    .simplify(path, problem.validator, &mut stream),
            );
        }
        outcome
    }

    fn clear(&mut self) {
        self.inner.clear();
    }
}
