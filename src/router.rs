//! Action routers: per action, a direct step or a planner call.

use serde::{Deserialize, Serialize};

use crate::space::linf_norm;

/// How one action is executed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Route {
    /// Execute `q + a` as one simulator step.
    Direct,
    /// Plan to `g = q + a` and execute the trajectory.
    Plan,
}

/// Decides per action whether it is a direct step or a planner call.
///
/// `action` is the policy's raw output in `[-1, 1]` (including any extra
/// dimensions the router asks for); `displacement` is the joint-space
/// displacement it maps to.
#[typetag::serde(tag = "type")]
pub trait ActionRouter: std::fmt::Debug + Send + Sync {
    /// Chooses the route.
    fn route(&self, action: &[f64], displacement: &[f64]) -> Route;
    /// Extra policy output dimensions this router reads (beyond one per joint).
    fn extra_action_dims(&self) -> usize {
        0
    }
    /// Whether this router can ever choose [`Route::Plan`] (an environment
    /// without a planner is only allowed for routers that cannot).
    fn may_plan(&self) -> bool {
        true
    }
    /// Checks the parameters; errors name the field.
    fn validate(&self) -> crate::Result<()> {
        Ok(())
    }
}

/// The paper's rule: plan when `||a||_inf > eta`.
///
/// ```
/// use waymaker::{ActionRouter, NormThreshold, Route};
/// let r = NormThreshold { eta: 0.1 };
/// assert_eq!(r.route(&[], &[0.05, -0.09]), Route::Direct);
/// assert_eq!(r.route(&[], &[0.05, -0.2]), Route::Plan);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NormThreshold {
    /// Threshold on the L-infinity norm of the displacement (paper: 0.1).
    pub eta: f64,
}

impl Default for NormThreshold {
    fn default() -> Self {
        Self { eta: 0.1 }
    }
}

#[typetag::serde(name = "norm_threshold")]
impl ActionRouter for NormThreshold {
    fn validate(&self) -> crate::Result<()> {
        if self.eta > 0.0 && self.eta.is_finite() {
            Ok(())
        } else {
            Err(crate::Error::config(
                "<config>",
                "router.eta",
                format!("eta = {} must be a finite value > 0", self.eta),
            ))
        }
    }
    fn route(&self, _action: &[f64], displacement: &[f64]) -> Route {
        if linf_norm(displacement) > self.eta {
            Route::Plan
        } else {
            Route::Direct
        }
    }
}

/// Every action is a planner goal.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AlwaysPlan;

#[typetag::serde(name = "always_plan")]
impl ActionRouter for AlwaysPlan {
    fn route(&self, _: &[f64], _: &[f64]) -> Route {
        Route::Plan
    }
}

/// No action is ever planned: the plain-RL baseline.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NeverPlan;

#[typetag::serde(name = "never_plan")]
impl ActionRouter for NeverPlan {
    fn route(&self, _: &[f64], _: &[f64]) -> Route {
        Route::Direct
    }
    fn may_plan(&self) -> bool {
        false
    }
}

/// The policy decides explicitly: one extra action dimension (the last) is a
/// gate; the action is planned when the gate exceeds `threshold`.
///
/// ```
/// use waymaker::{ActionRouter, GatedThreshold, Route};
/// let r = GatedThreshold { threshold: 0.0 };
/// assert_eq!(r.extra_action_dims(), 1);
/// assert_eq!(r.route(&[0.9, 0.9, -0.5], &[1.8, 1.8]), Route::Direct);
/// assert_eq!(r.route(&[0.0, 0.0, 0.5], &[0.0, 0.0]), Route::Plan);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GatedThreshold {
    /// Gate value above which the action is planned, in `[-1, 1]`.
    pub threshold: f64,
}

#[typetag::serde(name = "gated")]
impl ActionRouter for GatedThreshold {
    fn validate(&self) -> crate::Result<()> {
        if (-1.0..1.0).contains(&self.threshold) {
            Ok(())
        } else {
            Err(crate::Error::config(
                "<config>",
                "router.threshold",
                format!("threshold = {} must lie in [-1, 1)", self.threshold),
            ))
        }
    }
    fn route(&self, action: &[f64], _: &[f64]) -> Route {
        match action.last() {
            Some(&g) if g > self.threshold => Route::Plan,
            _ => Route::Direct,
        }
    }
    fn extra_action_dims(&self) -> usize {
        1
    }
}
