//! The semi-MDP's action space: the map from the policy's output to a
//! joint displacement and the rule that routes each displacement to a
//! direct step or to the planner, owned together.
//!
//! The two share parameters (the piecewise map's `eta` is the threshold
//! the paper's router applies), so they are configured in one table,
//! `[action_space]`, with the map under `mapping` and the rule under
//! `router`, and built together: a threshold the map defines is written
//! once, and a rule that would give the map's parameters no meaning is
//! refused. Trajectory reuse relabels executed sub-paths through the same
//! object ([`ActionSpace::relabel`]).

use serde::{Deserialize, Serialize};

use crate::space::linf_norm;
use crate::{ActionMapping, ActionRouter, NormThreshold, Result, Route, RouterConfig};

/// The action space of an [`AugmentedEnv`](crate::AugmentedEnv): mapping
/// and router.
///
/// ```
/// use waymaker::{ActionSpace, Route};
/// // MoPA-RL's: |a| <= 0.5 are direct steps of at most 0.1 rad, beyond it
/// // planner goals of up to 1 rad.
/// let space = ActionSpace::piecewise(0.5, 0.1, 1.0).unwrap();
/// let (route, d) = space.decode(&[0.25, 1.0], 2);
/// assert_eq!(route, Route::Plan);
/// assert!((d[0] - 0.05).abs() < 1e-12 && (d[1] - 1.0).abs() < 1e-12);
/// // A sub-path of 0.6 rad is relabelled as the planner action that asks for it.
/// let a = space.relabel(&[0.6, 0.0], &[]).unwrap();
/// assert_eq!(space.decode(&a, 2).0, Route::Plan);
/// // One of 0.05 rad would be a direct step, so it is no planner action.
/// assert!(space.relabel(&[0.05, 0.0], &[]).is_none());
/// ```
#[derive(Debug)]
pub struct ActionSpace {
    mapping: ActionMapping,
    router: Box<dyn ActionRouter>,
}

impl Default for ActionSpace {
    /// The paper's: the linear map with `A = 2` and the norm threshold
    /// `eta = 0.1`.
    fn default() -> Self {
        Self {
            mapping: ActionMapping::default(),
            router: Box::new(NormThreshold::default()),
        }
    }
}

impl ActionSpace {
    /// An action space of `mapping` routed by `router`; both are checked.
    pub fn new(mapping: ActionMapping, router: Box<dyn ActionRouter>) -> Result<Self> {
        mapping.validate()?;
        router.validate()?;
        Ok(Self { mapping, router })
    }

    /// MoPA-RL's action space: the piecewise map (`omega`, `eta`,
    /// `action_range`) routed by the norm threshold at the map's own `eta`.
    pub fn piecewise(omega: f64, eta: f64, action_range: f64) -> Result<Self> {
        Self::new(
            ActionMapping::Piecewise {
                omega,
                eta,
                action_range,
            },
            Box::new(NormThreshold { eta }),
        )
    }

    /// The map from policy output to displacement.
    pub fn mapping(&self) -> &ActionMapping {
        &self.mapping
    }

    /// The routing rule.
    pub fn router(&self) -> &dyn ActionRouter {
        self.router.as_ref()
    }

    /// The policy's action length for an arm of `dof` joints: one per joint
    /// plus the router's own dimensions (a gate).
    pub fn dim(&self, dof: usize) -> usize {
        dof + self.router.extra_action_dims()
    }

    /// Whether any action can be routed to the planner.
    pub fn may_plan(&self) -> bool {
        self.router.may_plan()
    }

    /// The displacement of `action`'s first `dof` components.
    pub fn displacement(&self, action: &[f64], dof: usize) -> Vec<f64> {
        self.mapping.to_displacement(&action[..dof])
    }

    /// The route of `action` when the displacement actually executed (after
    /// clamping into the joint limits) is `executed`.
    pub fn route(&self, action: &[f64], executed: &[f64]) -> Route {
        self.router.route(action, executed)
    }

    /// The route and the displacement of `action`, before any clamping.
    pub fn decode(&self, action: &[f64], dof: usize) -> (Route, Vec<f64>) {
        let d = self.displacement(action, dof);
        (self.route(action, &d), d)
    }

    /// The action that asks the planner for `displacement`, with `extra`
    /// as the router's own components (a gate value), or `None` when no
    /// planner action gives it: a component beyond the action range, or a
    /// displacement the router would execute directly.
    pub fn relabel(&self, displacement: &[f64], extra: &[f64]) -> Option<Vec<f64>> {
        if linf_norm(displacement) > self.mapping.action_range() {
            return None;
        }
        let mut action = self.mapping.to_action(displacement);
        action.extend_from_slice(extra);
        (self.route(&action, displacement) == Route::Plan).then_some(action)
    }
}

/// The `[action_space]` table: the map (`mapping`, default the paper's
/// linear map with `A = 2`) and the routing rule (`router`, by `type`).
///
/// ```
/// use waymaker::{ActionSpaceConfig, Route};
/// let text = r#"
///     mapping = { type = "piecewise", omega = 0.5, eta = 0.1, action_range = 1.0 }
///     router = { type = "norm_threshold" }
/// "#;
/// let config: ActionSpaceConfig = waymaker::config::from_toml_str(text, "a.toml").unwrap();
/// let space = config.build().unwrap();
/// assert_eq!(space.decode(&[0.6], 1).0, Route::Plan);
/// // The gated rule ignores eta, so it is refused with the piecewise map.
/// let text = text.replace("norm_threshold\"", "gated\", threshold = 0.0");
/// let config: ActionSpaceConfig = waymaker::config::from_toml_str(&text, "a.toml").unwrap();
/// let err = config.build().unwrap_err().to_string();
/// assert!(err.contains("action_space.mapping.type"), "{err}");
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActionSpaceConfig {
    /// Policy output to joint displacement.
    #[serde(default)]
    pub mapping: ActionMapping,
    /// Direct step or planner call, per action.
    pub router: Box<dyn RouterConfig>,
}

impl ActionSpaceConfig {
    /// Builds the action space; errors name the field within
    /// `action_space`.
    pub fn build(&self) -> Result<ActionSpace> {
        let build = || {
            let router = self.router.build(&self.mapping)?;
            ActionSpace::new(self.mapping, router)
        };
        build().map_err(|e| e.in_table("action_space"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{AlwaysPlan, GatedThreshold, NeverPlan};

    #[test]
    fn relabelling_gives_back_the_displacement_as_a_planner_action() {
        let space = ActionSpace::piecewise(0.5, 0.1, 1.0).unwrap();
        let d = [0.7, -0.3, 0.05];
        let a = space.relabel(&d, &[]).unwrap();
        let (route, back) = space.decode(&a, 3);
        assert_eq!(route, Route::Plan);
        for (x, y) in back.iter().zip(&d) {
            assert!((x - y).abs() < 1e-12);
        }
        assert!(
            space.relabel(&[1.2, 0.0, 0.0], &[]).is_none(),
            "beyond the range"
        );
    }

    #[test]
    fn the_gate_is_appended_and_routes_the_relabelled_action() {
        let mapping = ActionMapping::Linear { action_range: 1.0 };
        let space = ActionSpace::new(mapping, Box::new(GatedThreshold { threshold: 0.0 })).unwrap();
        assert_eq!(space.dim(2), 3);
        let a = space.relabel(&[0.05, 0.0], &[0.5]).unwrap();
        assert_eq!(a.len(), 3);
        assert_eq!(a[2], 0.5);
        assert!(space.relabel(&[0.5, 0.0], &[-0.5]).is_none(), "gate closed");
    }

    #[test]
    fn a_rule_that_never_plans_relabels_nothing() {
        let linear = ActionMapping::Linear { action_range: 1.0 };
        let never = ActionSpace::new(linear, Box::new(NeverPlan)).unwrap();
        assert!(!never.may_plan());
        assert!(never.relabel(&[0.5], &[]).is_none());
        let always = ActionSpace::new(linear, Box::new(AlwaysPlan)).unwrap();
        assert!(always.relabel(&[0.01], &[]).is_some());
    }

    #[test]
    fn bad_parts_are_refused_with_the_field() {
        let bad = ActionMapping::Piecewise {
            omega: 1.5,
            eta: 0.1,
            action_range: 1.0,
        };
        let err = ActionSpace::new(bad, Box::new(NeverPlan)).unwrap_err();
        assert!(err.to_string().contains("mapping.omega"), "{err}");
        let err = ActionSpace::piecewise(0.5, 0.0, 1.0).unwrap_err();
        assert!(err.to_string().contains("mapping.eta"), "{err}");
    }
}
