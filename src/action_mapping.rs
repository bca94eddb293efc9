//! From the policy's `[-1, 1]` output to a joint-space displacement.

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// Maps each normalized action component to a displacement.
///
/// * `linear`: `a -> A a` (the paper: `A = 2`, `eta = 0.1`).
/// * `piecewise`: MoPA-RL's map. `|a| <= omega` maps linearly to at most
///   `eta` (a direct step); beyond `omega` it maps linearly from `eta` up to
///   `action_range` (planner goals).
///
/// ```
/// use waymaker::ActionMapping;
/// let m = ActionMapping::Piecewise { omega: 0.5, eta: 0.1, action_range: 1.0 };
/// let d = m.to_displacement(&[0.25, 1.0, -0.75]);
/// assert!((d[0] - 0.05).abs() < 1e-12 && (d[1] - 1.0).abs() < 1e-12 && (d[2] + 0.55).abs() < 1e-12);
/// let a = m.to_action(&d);
/// assert!((a[2] + 0.75).abs() < 1e-12);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ActionMapping {
    /// `displacement = action_range * a`.
    Linear {
        /// Largest displacement `A` (rad).
        action_range: f64,
    },
    /// MoPA-RL's piecewise-linear map.
    Piecewise {
        /// Fraction of the normalized range mapped to direct steps.
        omega: f64,
        /// Largest direct displacement (rad).
        eta: f64,
        /// Largest displacement overall (rad).
        action_range: f64,
    },
}

impl Default for ActionMapping {
    /// The paper's linear map with `A = 2`.
    fn default() -> Self {
        ActionMapping::Linear { action_range: 2.0 }
    }
}

impl ActionMapping {
    /// Checks the parameters; errors name the field as one of the
    /// `[action_space]` table's `mapping`.
    pub fn validate(&self) -> Result<()> {
        let bad = |f: &str, m: &str| Err(Error::config("<config>", format!("mapping.{f}"), m));
        match *self {
            ActionMapping::Linear { action_range } => {
                crate::error::require_positive("<config>", "mapping.action_range", action_range)
            }
            ActionMapping::Piecewise { omega, .. } if !(omega > 0.0 && omega < 1.0) => {
                bad("omega", "expected 0 < omega < 1")
            }
            ActionMapping::Piecewise {
                eta, action_range, ..
            } if !(eta > 0.0 && action_range > eta) => {
                bad("eta", "expected 0 < eta < action_range")
            }
            _ => Ok(()),
        }
    }

    /// The largest displacement this mapping produces.
    pub fn action_range(&self) -> f64 {
        match *self {
            ActionMapping::Linear { action_range }
            | ActionMapping::Piecewise { action_range, .. } => action_range,
        }
    }

    /// Displacement for a normalized action (components clipped to `[-1, 1]`).
    pub fn to_displacement(&self, action: &[f64]) -> Vec<f64> {
        action
            .iter()
            .map(|&a| {
                let a = a.clamp(-1.0, 1.0);
                match *self {
                    ActionMapping::Linear { action_range } => action_range * a,
                    ActionMapping::Piecewise {
                        omega,
                        eta,
                        action_range,
                    } => {
                        let m = a.abs();
                        let d = if m <= omega {
                            m / omega * eta
                        } else {
                            eta + (m - omega) / (1.0 - omega) * (action_range - eta)
                        };
                        d.copysign(a)
                    }
                }
            })
            .collect()
    }

    /// The normalized action that maps to `displacement` (clipped to the
    /// range); the inverse of [`ActionMapping::to_displacement`], used to
    /// relabel executed sub-paths as actions.
    pub fn to_action(&self, displacement: &[f64]) -> Vec<f64> {
        displacement
            .iter()
            .map(|&d| match *self {
                ActionMapping::Linear { action_range } => (d / action_range).clamp(-1.0, 1.0),
                ActionMapping::Piecewise {
                    omega,
                    eta,
                    action_range,
                } => {
                    let m = d.abs().min(action_range);
                    let a = if m <= eta {
                        m / eta * omega
                    } else {
                        omega + (m - eta) / (action_range - eta) * (1.0 - omega)
                    };
                    a.copysign(d)
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests;
