//! Plain geometry of a task: rectangular obstacles and the regions things
//! are sampled in. The arm is `waymaker-robot`'s [`PlanarArm`], which the
//! planner's checker and the benchmark scenes use too.

use serde::{Deserialize, Serialize};
use waymaker_robot::scene::RectObstacle;
#[cfg(doc)]
use waymaker_robot::PlanarArm;

use waymaker::{Error, Result};

/// Largest number of arm joints the simulator supports (fixed-size scratch
/// buffers keep the step free of allocations).
pub const MAX_JOINTS: usize = 16;

/// A static rectangular obstacle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// Centre (m).
    pub center: [f64; 2],
    /// Half extents along the box axes (m).
    pub half_extents: [f64; 2],
    /// Counter-clockwise rotation (rad).
    #[serde(default)]
    pub angle: f64,
}

impl Obstacle {
    /// An axis-aligned box.
    pub fn axis_aligned(center: [f64; 2], half_extents: [f64; 2]) -> Self {
        Self {
            center,
            half_extents,
            angle: 0.0,
        }
    }

    /// Signed distance from point `p` to the rectangle (negative inside).
    pub fn signed_distance(&self, p: [f64; 2]) -> f64 {
        let (s, c) = self.angle.sin_cos();
        let dx = p[0] - self.center[0];
        let dy = p[1] - self.center[1];
        let lx = c * dx + s * dy;
        let ly = -s * dx + c * dy;
        let qx = lx.abs() - self.half_extents[0];
        let qy = ly.abs() - self.half_extents[1];
        let outside = (qx.max(0.0).powi(2) + qy.max(0.0).powi(2)).sqrt();
        outside + qx.max(qy).min(0.0)
    }

    /// The obstacle in the shared scene format.
    pub fn to_rect(&self) -> RectObstacle {
        RectObstacle {
            center: self.center,
            half_extents: self.half_extents,
            angle: self.angle,
        }
    }

    /// Corners, counter-clockwise.
    pub fn corners(&self) -> [[f64; 2]; 4] {
        let (s, c) = self.angle.sin_cos();
        let [hx, hy] = self.half_extents;
        [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)].map(|(x, y)| {
            [
                self.center[0] + c * x - s * y,
                self.center[1] + s * x + c * y,
            ]
        })
    }

    /// Checks the obstacle; `field` names it in errors.
    pub fn validate(&self, file: &str, field: &str) -> Result<()> {
        let finite = self.center.iter().all(|x| x.is_finite()) && self.angle.is_finite();
        if !finite {
            return Err(Error::config(
                file,
                field,
                "centre and angle must be finite numbers",
            ));
        }
        if !self.half_extents.iter().all(|h| h.is_finite() && *h > 0.0) {
            return Err(Error::config(
                file,
                format!("{field}.half_extents"),
                format!("is {:?}; expected two finite values > 0", self.half_extents),
            ));
        }
        Ok(())
    }
}

/// An axis-aligned rectangle `[min, max]` that goals and objects are sampled
/// in.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region {
    /// Lower-left corner.
    pub min: [f64; 2],
    /// Upper-right corner.
    pub max: [f64; 2],
}

impl Region {
    /// Checks `min <= max`, finite.
    pub fn validate(&self, file: &str, field: &str) -> Result<()> {
        let ok = (0..2).all(|i| {
            self.min[i].is_finite() && self.max[i].is_finite() && self.min[i] <= self.max[i]
        });
        if ok {
            Ok(())
        } else {
            Err(Error::config(
                file,
                field,
                format!(
                    "min {:?} / max {:?}: expected finite corners with min <= max",
                    self.min, self.max
                ),
            ))
        }
    }

    /// Whether `p` lies inside (boundary included).
    pub fn contains(&self, p: [f64; 2]) -> bool {
        (0..2).all(|i| p[i] >= self.min[i] && p[i] <= self.max[i])
    }

    /// The rectangle's centre.
    pub fn centre(&self) -> [f64; 2] {
        self.lerp(0.5, 0.5)
    }

    /// A point at fractions `(u, v)` in `[0, 1]^2` of the rectangle.
    pub fn lerp(&self, u: f64, v: f64) -> [f64; 2] {
        [
            self.min[0] + u * (self.max[0] - self.min[0]),
            self.min[1] + v * (self.max[1] - self.min[1]),
        ]
    }
}

/// Distance from point `p` to segment `a -> b`.
pub fn point_segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let ap = [p[0] - a[0], p[1] - a[1]];
    let len2 = ab[0] * ab[0] + ab[1] * ab[1];
    let t = if len2 > 0.0 {
        ((ap[0] * ab[0] + ap[1] * ab[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let d = [ap[0] - t * ab[0], ap[1] - t * ab[1]];
    (d[0] * d[0] + d[1] * d[1]).sqrt()
}

/// Euclidean distance of two points.
pub fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_distance_of_a_rotated_box() {
        let b = Obstacle {
            center: [1.0, 0.0],
            half_extents: [0.5, 0.1],
            angle: std::f64::consts::FRAC_PI_2,
        };
        assert!((b.signed_distance([1.0, 0.0]) + 0.1).abs() < 1e-12);
        assert!((b.signed_distance([1.0, 0.7]) - 0.2).abs() < 1e-12);
        assert!((b.signed_distance([1.3, 0.0]) - 0.2).abs() < 1e-12);
    }
}
