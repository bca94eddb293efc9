//! Action routers: per action, a direct step or a planner call.
//!
//! A router is built from its table ([`RouterConfig`], `router` in
//! `[action_space]`) together with the action mapping it routes, so that a
//! threshold the mapping already defines (the piecewise map's `eta`) is
//! written once: the `norm_threshold` router reads it from there, and a
//! router whose rule would give the mapping's parameters no meaning is
//! refused. [`ActionSpace`](crate::ActionSpace) owns the two together.

use serde::{Deserialize, Serialize};

use crate::space::linf_norm;
use crate::{ActionMapping, Error, Result};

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
    fn validate(&self) -> Result<()> {
        Ok(())
    }
}

/// A router's configuration (`router` in the `[action_space]` table),
/// selectable in TOML by `type`.
#[typetag::serde(tag = "type")]
pub trait RouterConfig: std::fmt::Debug + Send + Sync {
    /// Builds the router for the actions `mapping` produces; errors name
    /// the field (a missing threshold, or one that contradicts the
    /// mapping's).
    fn build(&self, mapping: &ActionMapping) -> Result<Box<dyn ActionRouter>>;
}

/// The error of a router that cannot be used with the piecewise map:
/// its rule ignores the map's `eta`, so displacements the map meant as
/// planner goals would be executed directly (or the reverse).
fn piecewise_unused(router: &str) -> Error {
    Error::config(
        "<config>",
        "mapping.type",
        format!(
            "the `{router}` router does not route by the piecewise map's eta, so omega and \
             eta would mean nothing; use the linear map (`mapping = {{ type = \"linear\", \
             action_range = ... }}`) with this router, or `router = {{ type = \
             \"norm_threshold\" }}` with the piecewise map"
        ),
    )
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

impl ActionRouter for NormThreshold {
    fn validate(&self) -> Result<()> {
        crate::error::require_positive("<config>", "router.eta", self.eta)
    }
    fn route(&self, _action: &[f64], displacement: &[f64]) -> Route {
        if linf_norm(displacement) > self.eta {
            Route::Plan
        } else {
            Route::Direct
        }
    }
}

/// The `router` table of [`NormThreshold`] (`type = "norm_threshold"`).
///
/// With the piecewise map the threshold is the map's own `eta` (leave
/// `eta` out here; a value that differs is an error); with the linear map
/// `eta` is required.
///
/// ```
/// use waymaker::{ActionMapping, NormThresholdConfig, Route, RouterConfig};
/// let piecewise = ActionMapping::Piecewise { omega: 0.5, eta: 0.1, action_range: 1.0 };
/// let router = NormThresholdConfig { eta: None }.build(&piecewise).unwrap();
/// assert_eq!(router.route(&[], &[0.2]), Route::Plan);
/// let linear = ActionMapping::Linear { action_range: 2.0 };
/// assert!(NormThresholdConfig { eta: None }.build(&linear).is_err());
/// assert!(NormThresholdConfig { eta: Some(0.2) }.build(&piecewise).is_err());
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NormThresholdConfig {
    /// Threshold on the L-infinity norm of the displacement (rad); only
    /// with the linear map (the paper: 0.1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eta: Option<f64>,
}

#[typetag::serde(name = "norm_threshold")]
impl RouterConfig for NormThresholdConfig {
    fn build(&self, mapping: &ActionMapping) -> Result<Box<dyn ActionRouter>> {
        let eta = match (*mapping, self.eta) {
            (ActionMapping::Piecewise { eta, .. }, None) => eta,
            (ActionMapping::Piecewise { eta, .. }, Some(e)) if e == eta => eta,
            (ActionMapping::Piecewise { eta, .. }, Some(e)) => {
                return Err(Error::config(
                    "<config>",
                    "router.eta",
                    format!(
                        "eta = {e} contradicts mapping.eta = {eta}: with the piecewise map \
                         the planner threshold is the map's eta, written once; remove \
                         router.eta"
                    ),
                ))
            }
            (ActionMapping::Linear { .. }, Some(e)) => e,
            (ActionMapping::Linear { .. }, None) => {
                return Err(Error::config(
                    "<config>",
                    "router.eta",
                    "expected the threshold (rad, a finite value > 0): the linear map has \
                     no eta of its own",
                ))
            }
        };
        let router = NormThreshold { eta };
        router.validate()?;
        Ok(Box::new(router))
    }
}

/// Every action is a planner goal.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AlwaysPlan;

#[typetag::serde(name = "always_plan")]
impl RouterConfig for AlwaysPlan {
    fn build(&self, mapping: &ActionMapping) -> Result<Box<dyn ActionRouter>> {
        match mapping {
            ActionMapping::Piecewise { .. } => Err(piecewise_unused("always_plan")),
            ActionMapping::Linear { .. } => Ok(Box::new(*self)),
        }
    }
}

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
impl RouterConfig for NeverPlan {
    fn build(&self, mapping: &ActionMapping) -> Result<Box<dyn ActionRouter>> {
        match mapping {
            ActionMapping::Piecewise { .. } => Err(piecewise_unused("never_plan")),
            ActionMapping::Linear { .. } => Ok(Box::new(*self)),
        }
    }
}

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
impl RouterConfig for GatedThreshold {
    fn build(&self, mapping: &ActionMapping) -> Result<Box<dyn ActionRouter>> {
        match mapping {
            ActionMapping::Piecewise { .. } => Err(piecewise_unused("gated")),
            ActionMapping::Linear { .. } => {
                self.validate()?;
                Ok(Box::new(*self))
            }
        }
    }
}

impl ActionRouter for GatedThreshold {
    fn validate(&self) -> Result<()> {
        if (-1.0..1.0).contains(&self.threshold) {
            Ok(())
        } else {
            Err(Error::config(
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
