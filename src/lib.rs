//! # waymaker
//!
//! Motion-planner-augmented action spaces for reinforcement learning, after
//! Yamada et al., *Motion Planner Augmented Action Spaces for Reinforcement
//! Learning*.
//!
//! The policy outputs a joint-space displacement `a`. The [`ActionSpace`]
//! maps the policy's output to it and its [`ActionRouter`] decides whether `a` is executed directly as one simulator step or whether
//! `g = q + a` becomes a goal for a [`Planner`]; a planned path is
//! time-parameterized by a [`TimeParameterizer`], executed sample by sample,
//! and its rewards are folded into one semi-MDP transition of duration `H`.
//! [`AugmentedEnv`] is that loop (the paper's Algorithm 1) as a reusable,
//! Gymnasium-like environment.
//!
//! This crate holds the traits, the environment, the routers, the action
//! mappings and the config registry. Implementations (planners, simulators,
//! agents, parameterizers) live in plugin crates, the experiment runner
//! (configs, trainer, run directories) in `waymaker-experiment`.
//!
//! ```
//! use waymaker::prelude::*;
//! use waymaker::testing::{PointRobotSim, StraightLinePlanner, FixedStepParameterizer};
//!
//! let sim = PointRobotSim::builder().build();
//! let mut env = AugmentedEnv::builder(Box::new(sim))
//!     .planner(Box::new(StraightLinePlanner))
//!     .time_parameterizer(Box::new(FixedStepParameterizer::new(0.05)))
//!     .action_space(ActionSpace::new(ActionMapping::default(), Box::new(NormThreshold { eta: 0.1 })).unwrap())
//!     .build()
//!     .unwrap();
//! let obs = env.reset(7);
//! assert_eq!(obs.len(), env.observation_dim());
//! let step = env.step(&[0.3, 0.0]).unwrap();
//! assert!(step.info.planned && step.duration > 1);
//! ```
#![warn(missing_docs)]

pub mod action_mapping;
pub mod action_space;
pub mod agent;
pub mod augmented_env;
pub mod config;
pub mod counters;
pub mod episode_renderer;
pub mod error;
pub mod io;
pub mod path;
pub mod planner;
pub mod rng;
pub mod router;
pub mod simulator;
pub mod space;
#[cfg(feature = "testing")]
pub mod testing;
pub mod timing;
pub mod validity;

pub use action_mapping::ActionMapping;
pub use action_space::{ActionSpace, ActionSpaceConfig};
pub use agent::{
    Agent, AgentConfig, AgentContext, Metrics, RandomAgent, Transition, GRADIENT_STEPS,
};
pub use augmented_env::{
    AugmentedEnv, AugmentedEnvBuilder, AugmentedEnvSettings, AugmentedInfo, AugmentedStep,
    ExecutedSample, InvalidTargetHandling, PlannerFailureHandling, RewardAggregation,
};
pub use counters::Counters;
pub use episode_renderer::EpisodeRenderer;
pub use error::{Error, Result};
pub use path::JointPath;
pub use planner::{
    Planner, PlannerConfig, PlannerOutcome, PlannerStats, PlannerStatus, PlanningBudget,
    PlanningProblem,
};
pub use rng::SeededRng;
pub use router::{
    ActionRouter, AlwaysPlan, GatedThreshold, NeverPlan, NormThreshold, NormThresholdConfig, Route,
    RouterConfig,
};
pub use simulator::{Simulator, StepInfo, StepOutcome, TaskConfig};
pub use space::JointLimits;
pub use timing::{MotionLimits, TimeParameterizer, TimeParameterizerConfig, Trajectory};
pub use validity::{DiscreteMotionValidator, MotionCheck, MotionValidator, StateValidityChecker};

/// Everything a plugin or an experiment usually needs, in one import.
pub mod prelude {
    pub use crate::{
        ActionMapping, ActionRouter, ActionSpace, ActionSpaceConfig, Agent, AgentConfig,
        AgentContext, AlwaysPlan, AugmentedEnv, AugmentedEnvSettings, AugmentedStep,
        DiscreteMotionValidator, Error, GatedThreshold, JointLimits, JointPath, MotionCheck,
        MotionLimits, MotionValidator, NeverPlan, NormThreshold, NormThresholdConfig, Planner,
        PlannerConfig, PlannerOutcome, PlannerStatus, PlanningBudget, PlanningProblem, Result,
        Route, RouterConfig, SeededRng, Simulator, StateValidityChecker, StepOutcome, TaskConfig,
        TimeParameterizer, TimeParameterizerConfig, Trajectory, Transition,
    };
}
