//! The tool's part of the check: the capsules fixed to the last link
//! ([`crate::planar_tool`]) against the obstacles and against the links
//! they must not touch. A tool has a handful of capsules, so this part runs
//! state by state with its own forward kinematics, the same in the single
//! and the batched check; it runs only on states whose links are free.

use crate::geometry::{capsule_touches_rect, capsules_touch};
use crate::planar_tool::{LastLinkPose, ToolCapsule};
use crate::scene::{PlanarArm, RectObstacle};

use super::{PlanarLink, MAX_STACK_LINKS};

/// The precomputed tool check of one checker.
#[derive(Clone, Debug)]
pub(super) struct ToolCheck {
    /// The arm the tool is on (its kinematics).
    arm: PlanarArm,
    capsules: Vec<ToolCapsule>,
    obstacles: Vec<RectObstacle>,
    /// `(link, link radius)` of each link a tool capsule must not touch.
    links: Vec<(usize, f64)>,
    margin: f64,
}

impl ToolCheck {
    /// The check of `capsules` on the last of `links`: against every
    /// obstacle, and (with `self_collision`) against every link not joined
    /// to the last one, except the pairs in `allowed_pairs`. Like the last
    /// link itself, the tool is not checked against the link before it:
    /// the two are jointed, and the physics does not collide jointed
    /// bodies.
    pub(super) fn new(
        base: [f64; 2],
        links: &[PlanarLink],
        capsules: Vec<ToolCapsule>,
        obstacles: &[RectObstacle],
        margin: f64,
        allowed_pairs: &[(usize, usize)],
        self_collision: bool,
    ) -> Self {
        let last = links.len() - 1;
        let checked = (0..last.saturating_sub(1))
            .filter(|&i| self_collision && !allowed_pairs.contains(&(i, last)))
            .map(|i| (i, links[i].radius))
            .collect();
        let arm = PlanarArm {
            base,
            link_lengths: links.iter().map(|l| l.length).collect(),
            link_radius: links[0].radius,
            joint_limits: links.iter().map(|l| [l.limits.0, l.limits.1]).collect(),
        };
        Self {
            arm,
            capsules,
            obstacles: obstacles.to_vec(),
            links: checked,
            margin,
        }
    }

    /// Whether the tool touches an obstacle or a link at state `q`.
    pub(super) fn touches(&self, q: &[f64]) -> bool {
        let n = self.arm.dof();
        let mut stack = [[0.0; 2]; MAX_STACK_LINKS + 1];
        let mut heap = Vec::new();
        let points = if n < MAX_STACK_LINKS {
            &mut stack[..n + 1]
        } else {
            heap.resize(n + 1, [0.0; 2]);
            &mut heap[..]
        };
        self.arm.joint_points_into(q, points);
        let theta = q.iter().fold(0.0, |t, &x| t + x);
        let pose = LastLinkPose {
            joint: points[n - 1],
            direction: [theta.cos(), theta.sin()],
        };
        self.capsules.iter().any(|c| {
            let (a, b) = (pose.place(c.a), pose.place(c.b));
            let reach = c.radius + self.margin;
            self.obstacles.iter().any(|ob| {
                capsule_touches_rect(ob.local_point(a), ob.local_point(b), ob.half_extents, reach)
            }) || self.links.iter().any(|&(i, r)| {
                let contact = reach + r;
                capsules_touch(a, b, points[i], points[i + 1], contact * contact)
            })
        })
    }
}
