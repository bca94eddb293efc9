//! The link-pair (self-collision) steps of the check: one link against the
//! earlier links of one group of [`LANES`] that it must not touch
//! (non-adjacent and not allowed), the link broadcast to every lane
//! (`PairStep`). The bounding boxes grown by the contact distance are
//! tested first, the exact segment distance only where one overlaps. The
//! steps are built here too.

use wide::f64x4;

use super::kinematics::{groups_of, LinkSegments};
use super::{PlanarLink, LANES};
use crate::geometry::capsules_touch_lanes;

/// One link against the earlier links of one [`LinkSegments`] group that
/// it must not touch (the lanes in `lanes`).
#[derive(Clone, Copy, Debug)]
pub(super) struct PairStep {
    /// The later link (group `link / LANES`, lane `link % LANES`).
    pub(super) link: u32,
    /// The group of the earlier links.
    pub(super) group: u32,
    /// Bit `l`: lane `l` of `group` is tested.
    pub(super) lanes: i32,
    /// `r_i + r_j + margin` per lane.
    pub(super) contact: f64x4,
    /// Its square.
    pub(super) contact2: f64x4,
}

impl PairStep {
    /// Whether the link touches one of the lanes' links: bounding boxes
    /// grown by the contact distance on every lane at once, then the exact
    /// segment distance where they overlap.
    #[inline(always)]
    pub(super) fn touched(&self, groups: &[LinkSegments]) -> bool {
        let (one, l) = (
            &groups[self.link as usize / LANES],
            self.link as usize % LANES,
        );
        let other = &groups[self.group as usize];
        let grown = one.bounds.lane(l).grown(self.contact);
        let overlap = other.bounds.overlap(&grown) & self.lanes;
        if overlap == 0 {
            return false;
        }
        let (a, b) = one.lane(l);
        let (c, d) = ((other.ax, other.ay), (other.bx, other.by));
        overlap & capsules_touch_lanes(c, d, a, b, self.contact2) != 0
    }
}

/// The pair steps of an arm: for each link in turn (none when
/// `self_collision` is off), one per group of earlier links it must not
/// touch.
pub(super) fn pair_steps(
    links: &[PlanarLink],
    allowed_pairs: &[(usize, usize)],
    margin: f64,
    self_collision: bool,
) -> Vec<PairStep> {
    let groups = groups_of(links.len());
    // One step per link and group of earlier links it must not touch:
    // the non-adjacent ones (`j + 2 <= i`) that are not allowed.
    let mut pair_steps = Vec::new();
    for (i, link) in links.iter().enumerate().filter(|_| self_collision) {
        for group in 0..groups {
            let mut step = PairStep {
                link: i as u32,
                group: group as u32,
                lanes: 0,
                contact: f64x4::ZERO,
                contact2: f64x4::ZERO,
            };
            let earlier = group * LANES..((group + 1) * LANES).min(i.saturating_sub(1));
            for j in earlier.filter(|&j| !allowed_pairs.contains(&(j, i))) {
                let contact = link.radius + links[j].radius + margin;
                step.lanes |= 1 << (j % LANES);
                step.contact.as_array_mut()[j % LANES] = contact;
                step.contact2.as_array_mut()[j % LANES] = contact * contact;
            }
            if step.lanes != 0 {
                pair_steps.push(step);
            }
        }
    }
    pair_steps
}
