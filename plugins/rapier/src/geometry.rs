//! Plain geometry of a task: the regions things are sampled in, and point
//! distances. The arm is `waymaker-robot`'s [`PlanarArm`] and the obstacles
//! its [`RectObstacle`], which the planner's checker and the benchmark
//! scenes use too.

use serde::{Deserialize, Serialize};
#[cfg(doc)]
use waymaker_robot::{PlanarArm, RectObstacle};

use waymaker::{Error, Result};

/// Largest number of arm joints the simulator supports (fixed-size scratch
/// buffers keep the step free of allocations).
pub const MAX_JOINTS: usize = 16;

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
