//! A planner action: the path to a valid goal near the target (escaping an
//! allowed contact at the start, the straight line first, the planner only
//! when that is blocked), its timing, and its execution as one semi-MDP
//! transition of `H` env steps; or, when no path is found, the configured
//! failure step.

use std::time::Instant;

use super::{
    start_escape, AugmentedEnv, AugmentedInfo, AugmentedStep, ExecutedSample,
    PlannerFailureHandling, RewardAggregation,
};
use crate::planner::straight_line_if_valid;
use crate::space::linf_norm;
use crate::{
    JointPath, MotionValidator, PlannerStatus, PlanningProblem, Result, Route, StepOutcome,
};

impl AugmentedEnv {
    /// Finds the path of a planner action: escape from an allowed contact,
    /// a valid goal near the target, the straight line, and only when that
    /// is blocked the planner.
    fn plan_path(&mut self, q: &[f64], target: &[f64], query: &mut PlannerQuery) -> PathResult {
        let limits = self.sim.joint_limits();
        let checker = self.validator.state_checker();
        let mut start = q.to_vec();
        if !checker.is_valid(q) {
            let escaped = match (
                &self.tolerant_validator,
                self.settings.start_escape_distance,
            ) {
                (Some(tolerant), d) if d > 0.0 => start_escape::escape_start(
                    checker,
                    tolerant,
                    limits,
                    q,
                    target,
                    d,
                    &mut self.planner_rng,
                ),
                _ => None,
            };
            match escaped {
                Some(e) => {
                    query.start_escaped = true;
                    start = e;
                }
                None => return Err(PlannerStatus::InvalidStart),
            }
        }
        let (goal, tried) = self.settings.invalid_target.valid_goal(
            checker,
            limits,
            &start,
            target,
            &mut self.planner_rng,
        );
        query.goal_candidates_tried = tried;
        let Some(goal) = goal else {
            return Err(PlannerStatus::InvalidGoal);
        };
        query.target_adjusted = tried > 0;
        let problem = PlanningProblem {
            start: &start,
            goal: &goal,
            validator: &self.validator,
        };
        let straight = if self.settings.interpolate_first {
            straight_line_if_valid(&problem)
        } else {
            None
        };
        let mut path = match straight {
            Some(path) => {
                query.straight_line = true;
                path
            }
            None => {
                let planner = self
                    .planner
                    .as_mut()
                    .expect("checked by the builder: a planning router has a planner");
                let outcome = planner.plan(
                    &problem,
                    &self.settings.planning_budget,
                    &mut self.planner_rng,
                );
                // A planner may try the straight line itself (as the
                // interpolate_first wrapper does); its stats say so.
                query.straight_line = outcome.stats.straight_line;
                match (outcome.status, outcome.path) {
                    (PlannerStatus::ExactSolution, Some(path)) => path,
                    (PlannerStatus::ExactSolution, None) => return Err(PlannerStatus::NoSolution),
                    (status, _) => return Err(status),
                }
            }
        };
        if query.start_escaped {
            path.states.insert(0, q.to_vec());
        }
        Ok(path)
    }

    pub(super) fn planner_step(&mut self, q: &[f64], target: Vec<f64>) -> Result<AugmentedStep> {
        self.counters.planner_actions += 1;
        let started = Instant::now();
        let mut query = PlannerQuery::default();
        let planned = self.plan_path(q, &target, &mut query);
        let planned = planned.and_then(|path| match self.time_parameterize(&path) {
            Ok(t) if !t.is_empty() => Ok((path, t)),
            _ => Err(PlannerStatus::NoSolution),
        });
        let planning_time_s = started.elapsed().as_secs_f64();
        self.counters.targets_adjusted += query.target_adjusted as u64;
        self.counters.start_escapes += query.start_escaped as u64;
        let (path, samples) = match planned {
            Ok(p) => p,
            Err(status) => {
                return self.failed_planner_step(q, &target, status, planning_time_s, &query)
            }
        };
        if query.straight_line {
            self.counters.straight_line_actions += 1;
        } else {
            self.counters.sampling_planner_solutions += 1;
        }
        let Execution {
            mut reward,
            mut undiscounted_reward,
            last,
            recorded,
            executed,
        } = self.execute(&samples)?;
        self.counters.env_steps += executed as u64;
        self.counters.planner_env_steps += executed as u64;
        self.counters.planner_durations.record(executed);
        let ee = self.end_effector_after(&last);
        if query.target_adjusted {
            reward += self.settings.adjusted_target_penalty;
            undiscounted_reward += self.settings.adjusted_target_penalty;
        }
        Ok(AugmentedStep {
            observation: self.sim.observation(),
            reward,
            undiscounted_reward,
            terminated: last.terminated,
            truncated: last.truncated,
            duration: executed,
            info: AugmentedInfo {
                route: Route::Plan,
                planned: true,
                planner_status: Some(PlannerStatus::ExactSolution),
                straight_line: query.straight_line,
                planner_failed: false,
                planning_time_s,
                goal_candidates_tried: query.goal_candidates_tried,
                target_adjusted: query.target_adjusted,
                start_escaped: query.start_escaped,
                env_steps: executed,
                target: path.goal().map(|g| g.to_vec()),
                success: last.info.success,
                end_effector: ee,
                samples: recorded,
            },
        })
    }

    /// Executes a planned trajectory's samples, one env step each, until the
    /// last or until the episode ends, aggregating the rewards as
    /// configured.
    fn execute(&mut self, samples: &[Vec<f64>]) -> Result<Execution> {
        let mut reward = 0.0;
        let mut undiscounted_reward = 0.0;
        let mut discount = 1.0;
        let mut last = StepOutcome::default();
        let mut recorded = Vec::new();
        let mut executed = 0;
        for sample in samples {
            last = self.sim.step(sample)?;
            executed += 1;
            reward += discount * last.reward;
            undiscounted_reward += last.reward;
            if self.settings.reward_aggregation == RewardAggregation::Discounted {
                discount *= self.settings.gamma;
            }
            if self.settings.record_samples {
                recorded.push(ExecutedSample {
                    joint_positions: self.joint_positions(),
                    observation: self.sim.observation(),
                    reward: last.reward,
                    end_effector: self.end_effector_after(&last),
                });
            }
            if last.terminated || last.truncated {
                break;
            }
        }
        Ok(Execution {
            reward,
            undiscounted_reward,
            last,
            recorded,
            executed,
        })
    }

    fn time_parameterize(&mut self, path: &JointPath) -> Result<Vec<Vec<f64>>> {
        let limits = self.sim.motion_limits();
        let dt = self.sim.control_period();
        let p = self
            .parameterizer
            .as_mut()
            .expect("checked by the builder: a planning router has a time parameterizer");
        let mut trajectory = p.parameterize(path, &limits, dt)?;
        // The goal is reached exactly: the last sample is the path's end.
        if let (Some(last), Some(goal)) = (trajectory.positions.last_mut(), path.goal()) {
            last.copy_from_slice(goal);
        }
        Ok(trajectory.positions)
    }

    /// The env steps a planner action moving in a straight line from `from`
    /// to `to` takes when executed from rest (the time parameterizer's
    /// sample count); 1 for a router that never plans. Trajectory reuse
    /// labels relabelled segments with it.
    pub fn straight_line_duration(&mut self, from: &[f64], to: &[f64]) -> Result<usize> {
        let limits = self.sim.motion_limits();
        let dt = self.sim.control_period();
        match self.parameterizer.as_mut() {
            None => Ok(1),
            Some(p) => Ok(p.straight_line_samples(from, to, &limits, dt)?.max(1)),
        }
    }

    fn failed_planner_step(
        &mut self,
        q: &[f64],
        target: &[f64],
        status: PlannerStatus,
        planning_time_s: f64,
        query: &PlannerQuery,
    ) -> Result<AugmentedStep> {
        self.counters.planner_failures += 1;
        match status {
            PlannerStatus::InvalidStart => self.counters.failed_invalid_start += 1,
            PlannerStatus::InvalidGoal => self.counters.failed_invalid_goal += 1,
            PlannerStatus::Timeout => self.counters.failed_timeout += 1,
            PlannerStatus::NoSolution | PlannerStatus::ExactSolution => {
                self.counters.failed_no_solution += 1
            }
        }
        let step_target = match self.settings.planner_failure {
            PlannerFailureHandling::Hold => q.to_vec(),
            PlannerFailureHandling::ClippedStep { max_step } => {
                let delta: Vec<f64> = target.iter().zip(q).map(|(g, s)| g - s).collect();
                let scale = (max_step / linf_norm(&delta).max(f64::MIN_POSITIVE)).min(1.0);
                let t: Vec<f64> = q.iter().zip(&delta).map(|(s, d)| s + scale * d).collect();
                self.sim.joint_limits().clamp(&t)
            }
        };
        let mut step = self.direct_step(&step_target, Route::Plan)?;
        step.reward += self.settings.failure_penalty;
        step.undiscounted_reward += self.settings.failure_penalty;
        step.info.planner_status = Some(status);
        step.info.planner_failed = true;
        step.info.planning_time_s = planning_time_s;
        step.info.goal_candidates_tried = query.goal_candidates_tried;
        step.info.target_adjusted = query.target_adjusted;
        step.info.start_escaped = query.start_escaped;
        step.info.target = Some(target.to_vec());
        Ok(step)
    }
}

/// How one planner query was prepared and solved.
#[derive(Default)]
pub(super) struct PlannerQuery {
    goal_candidates_tried: usize,
    target_adjusted: bool,
    start_escaped: bool,
    straight_line: bool,
}

type PathResult = std::result::Result<JointPath, PlannerStatus>;

/// A planned trajectory as executed.
struct Execution {
    /// The aggregated reward (discounted or summed).
    reward: f64,
    /// The plain sum of the rewards.
    undiscounted_reward: f64,
    /// The last env step's outcome.
    last: StepOutcome,
    /// Every executed sample, when recorded.
    recorded: Vec<ExecutedSample>,
    /// Env steps executed.
    executed: usize,
}
