//! The counters the paper distinguishes, and what became of planner actions.

use serde::{Deserialize, Serialize};

/// Policy interactions (one per action, whatever its duration) versus
/// environment steps (one per executed simulator step), and every planner
/// action by outcome.
///
/// Every planner action ends in exactly one of `straight_line_actions`,
/// `sampling_planner_solutions` or one of the `failed_*` counts;
/// `targets_adjusted` and `start_escapes` say how the query was prepared and
/// overlap with those.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct Counters {
    /// Actions the policy chose.
    pub policy_interactions: u64,
    /// Simulator steps executed (a planner action counts each sample).
    pub env_steps: u64,
    /// Actions routed to the planner.
    pub planner_actions: u64,
    /// Planner actions whose straight line was free (no sampling planner).
    pub straight_line_actions: u64,
    /// Planner actions solved by the sampling planner (the line was blocked).
    pub sampling_planner_solutions: u64,
    /// Planner actions that failed (any status below).
    pub planner_failures: u64,
    /// Failed: the start state was invalid and no escape was found.
    pub failed_invalid_start: u64,
    /// Failed: no valid goal was found near the target.
    pub failed_invalid_goal: u64,
    /// Failed: the planner's budget ran out.
    pub failed_timeout: u64,
    /// Failed: the planner proved there is no path, or the time
    /// parameterizer found no trajectory.
    pub failed_no_solution: u64,
    /// Planner actions whose target was invalid and was replaced by a
    /// valid goal (back-off or projection).
    pub targets_adjusted: u64,
    /// Planner actions that started in a contact the physics allows and
    /// escaped it first.
    pub start_escapes: u64,
    /// Environment steps executed by successful planner actions (the sum
    /// of their `H`).
    pub planner_env_steps: u64,
    /// Successful planner actions by duration `H`.
    pub planner_durations: DurationHistogram,
    /// Episodes started.
    pub episodes: u64,
}

impl Counters {
    /// Counts accumulated since `earlier` (field by field).
    ///
    /// ```
    /// let mut a = waymaker::Counters::default();
    /// let before = a;
    /// a.env_steps += 3;
    /// assert_eq!(a.since(&before).env_steps, 3);
    /// ```
    pub fn since(&self, earlier: &Counters) -> Counters {
        Counters {
            policy_interactions: self.policy_interactions - earlier.policy_interactions,
            env_steps: self.env_steps - earlier.env_steps,
            planner_actions: self.planner_actions - earlier.planner_actions,
            straight_line_actions: self.straight_line_actions - earlier.straight_line_actions,
            sampling_planner_solutions: self.sampling_planner_solutions
                - earlier.sampling_planner_solutions,
            planner_failures: self.planner_failures - earlier.planner_failures,
            failed_invalid_start: self.failed_invalid_start - earlier.failed_invalid_start,
            failed_invalid_goal: self.failed_invalid_goal - earlier.failed_invalid_goal,
            failed_timeout: self.failed_timeout - earlier.failed_timeout,
            failed_no_solution: self.failed_no_solution - earlier.failed_no_solution,
            targets_adjusted: self.targets_adjusted - earlier.targets_adjusted,
            start_escapes: self.start_escapes - earlier.start_escapes,
            planner_env_steps: self.planner_env_steps - earlier.planner_env_steps,
            planner_durations: self.planner_durations.since(&earlier.planner_durations),
            episodes: self.episodes - earlier.episodes,
        }
    }

    /// Mean duration `H` of the successful planner actions (0 when none).
    pub fn mean_planner_duration(&self) -> f64 {
        let solved = self.straight_line_actions + self.sampling_planner_solutions;
        if solved == 0 {
            0.0
        } else {
            self.planner_env_steps as f64 / solved as f64
        }
    }
}

/// Counts of planner-action durations `H` in power-of-two bins.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct DurationHistogram {
    /// `H = 1`.
    pub h1: u64,
    /// `2 <= H <= 3`.
    pub h2_3: u64,
    /// `4 <= H <= 7`.
    pub h4_7: u64,
    /// `8 <= H <= 15`.
    pub h8_15: u64,
    /// `16 <= H <= 31`.
    pub h16_31: u64,
    /// `32 <= H <= 63`.
    pub h32_63: u64,
    /// `H >= 64`.
    pub h64_up: u64,
}

impl DurationHistogram {
    /// Bin labels, in the order of [`DurationHistogram::counts`].
    pub const LABELS: [&'static str; 7] = ["1", "2-3", "4-7", "8-15", "16-31", "32-63", "64+"];

    /// Counts one action of `duration` env steps.
    ///
    /// ```
    /// let mut h = waymaker::counters::DurationHistogram::default();
    /// h.record(12);
    /// assert_eq!(h.h8_15, 1);
    /// ```
    pub fn record(&mut self, duration: usize) {
        let bin = match duration {
            0 | 1 => &mut self.h1,
            2..=3 => &mut self.h2_3,
            4..=7 => &mut self.h4_7,
            8..=15 => &mut self.h8_15,
            16..=31 => &mut self.h16_31,
            32..=63 => &mut self.h32_63,
            _ => &mut self.h64_up,
        };
        *bin += 1;
    }

    /// The counts, shortest bin first.
    pub fn counts(&self) -> [u64; 7] {
        [
            self.h1,
            self.h2_3,
            self.h4_7,
            self.h8_15,
            self.h16_31,
            self.h32_63,
            self.h64_up,
        ]
    }

    /// Bin-wise sum.
    pub fn add(&mut self, other: &DurationHistogram) {
        let c = other.counts();
        for (bin, n) in [
            &mut self.h1,
            &mut self.h2_3,
            &mut self.h4_7,
            &mut self.h8_15,
            &mut self.h16_31,
            &mut self.h32_63,
            &mut self.h64_up,
        ]
        .into_iter()
        .zip(c)
        {
            *bin += n;
        }
    }

    fn since(&self, earlier: &DurationHistogram) -> DurationHistogram {
        let (a, b) = (self.counts(), earlier.counts());
        DurationHistogram {
            h1: a[0] - b[0],
            h2_3: a[1] - b[1],
            h4_7: a[2] - b[2],
            h8_15: a[3] - b[3],
            h16_31: a[4] - b[4],
            h32_63: a[5] - b[5],
            h64_up: a[6] - b[6],
        }
    }
}
