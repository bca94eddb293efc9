//! Tutorial 4 (docs/tutorials/04-own-agent.md): an agent that is not SAC,
//! the cross-entropy method over linear policies, registered as
//! `type = "cem"` and trained by the experiment API on the planner-augmented
//! reacher-4obs. It learns from whole episodes: the return of an episode of
//! semi-MDP transitions discounts each transition by `gamma^t`, `t` the env
//! steps before it, so a planner action of duration `H` moves the discount
//! on by `gamma^H`.
//!
//! ```sh
//! cargo run --release -p waymaker-examples --example own_agent            # 100k env steps
//! cargo run --release -p waymaker-examples --example own_agent -- --quick # a few seconds
//! ```

use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use waymaker::error::require_positive;
use waymaker::{Agent, AgentConfig, AgentContext, Error, Metrics, Result, SeededRng, Transition};
use waymaker_experiment::{EvalRecord, ExperimentConfig, TrainObserver, Trainer};

const CONFIG: &str = "examples/own_agent.toml";

/// The `[agent]` table: the cross-entropy method's parameters.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CemConfig {
    /// Policies tried per generation, one training episode each.
    #[serde(default = "default_population")]
    pub population: usize,
    /// The best fraction of a generation that the next one is fitted to.
    #[serde(default = "default_elite_fraction")]
    pub elite_fraction: f64,
    /// Initial standard deviation of every policy weight.
    #[serde(default = "default_initial_std")]
    pub initial_std: f64,
    /// Added to the fitted standard deviation, so the search never stops.
    #[serde(default = "default_extra_std")]
    pub extra_std: f64,
}

fn default_population() -> usize {
    16
}
fn default_elite_fraction() -> f64 {
    0.25
}
fn default_initial_std() -> f64 {
    0.5
}
fn default_extra_std() -> f64 {
    0.02
}

#[typetag::serde(name = "cem")]
impl AgentConfig for CemConfig {
    fn build(&self, context: &AgentContext) -> Result<Box<dyn Agent>> {
        let bad = |field: &str, expected: &str| Err(Error::config("<config>", field, expected));
        if self.population < 2 {
            return bad("agent.population", "expected at least 2");
        }
        if !(0.0..=1.0).contains(&self.elite_fraction) || self.elite_fraction == 0.0 {
            return bad("agent.elite_fraction", "expected 0 < elite_fraction <= 1");
        }
        require_positive("<config>", "agent.initial_std", self.initial_std)?;
        if self.extra_std.is_nan() || self.extra_std < 0.0 {
            return bad("agent.extra_std", "expected a value >= 0");
        }
        Ok(Box::new(Cem::new(self.clone(), context)))
    }
}

/// The cross-entropy method over policies `a = tanh(W [s; 1])`.
#[derive(Debug, Serialize, Deserialize)]
pub struct Cem {
    config: CemConfig,
    observation_dim: usize,
    action_dim: usize,
    /// The semi-MDP's discount per env step (`[env] gamma`).
    gamma: f64,
    /// Mean and standard deviation of the weights' search distribution.
    mean: Vec<f64>,
    std: Vec<f64>,
    /// This generation's policies, the returns of those tried so far, and
    /// the one being tried.
    candidates: Vec<Vec<f64>>,
    returns: Vec<f64>,
    /// The running episode's discounted return and the discount its next
    /// transition gets.
    episode_return: f64,
    discount: f64,
    /// What the last refit measured, until `update` hands it on.
    fitted: Option<Metrics>,
    rng: SeededRng,
}

impl Cem {
    fn new(config: CemConfig, context: &AgentContext) -> Self {
        let weights = context.action_dim * (context.observation_dim + 1);
        let mut cem = Self {
            std: vec![config.initial_std; weights],
            mean: vec![0.0; weights],
            config,
            observation_dim: context.observation_dim,
            action_dim: context.action_dim,
            gamma: context.gamma,
            candidates: Vec::new(),
            returns: Vec::new(),
            episode_return: 0.0,
            discount: 1.0,
            fitted: None,
            rng: SeededRng::seed_from_u64(context.seed),
        };
        cem.sample_generation();
        cem
    }

    fn sample_generation(&mut self) {
        let (mean, std, rng) = (&self.mean, &self.std, &mut self.rng);
        self.candidates = (0..self.config.population)
            .map(|_| {
                mean.iter()
                    .zip(std)
                    .map(|(m, s)| {
                        let z: f64 = StandardNormal.sample(&mut *rng);
                        m + s * z
                    })
                    .collect()
            })
            .collect();
        self.returns.clear();
    }

    /// Every policy of the generation has had its episode: fits the search
    /// distribution to the best of them and draws the next ones.
    fn refit(&mut self) -> Metrics {
        let mut order: Vec<usize> = (0..self.returns.len()).collect();
        order.sort_by(|&a, &b| self.returns[b].total_cmp(&self.returns[a]));
        let elites =
            ((self.config.population as f64 * self.config.elite_fraction).ceil() as usize).max(1);
        let elite = &order[..elites];
        for k in 0..self.mean.len() {
            let values = elite.iter().map(|&i| self.candidates[i][k]);
            let mean = values.clone().sum::<f64>() / elites as f64;
            let var = values.map(|v| (v - mean).powi(2)).sum::<f64>() / elites as f64;
            self.mean[k] = mean;
            self.std[k] = var.sqrt() + self.config.extra_std;
        }
        let metrics = Metrics::from([
            ("best_return".to_string(), self.returns[order[0]]),
            ("elite_return".to_string(), self.returns[order[elites - 1]]),
            (
                "mean_std".to_string(),
                self.std.iter().sum::<f64>() / self.std.len() as f64,
            ),
        ]);
        self.sample_generation();
        metrics
    }

    /// `tanh(W [s; 1])` for the weights `w` (row-major, one row per action).
    fn policy(&self, w: &[f64], observation: &[f64]) -> Vec<f64> {
        w.chunks_exact(self.observation_dim + 1)
            .map(|row| {
                let bias = row[self.observation_dim];
                let z: f64 = row.iter().zip(observation).map(|(w, s)| w * s).sum();
                (z + bias).tanh()
            })
            .collect()
    }
}

impl Agent for Cem {
    fn name(&self) -> &str {
        "cem"
    }

    fn action_dim(&self) -> usize {
        self.action_dim
    }

    /// Training episodes try this generation's next policy; evaluation
    /// uses the mean.
    fn act(&mut self, observation: &[f64], explore: bool) -> Result<Vec<f64>> {
        Error::check_dim("cem observation", self.observation_dim, observation.len())?;
        let w = if explore {
            &self.candidates[self.returns.len()]
        } else {
            &self.mean
        };
        Ok(self.policy(w, observation))
    }

    /// One semi-MDP transition: its reward is already the discounted sum
    /// of the rewards along its `H` env steps, so the return adds it at the
    /// current discount and moves the discount on by `gamma^H`.
    fn observe(&mut self, t: Transition) -> Result<()> {
        if t.duration == 0 || !t.reward.is_finite() {
            return Err(Error::InvalidInput(format!(
                "cem: a transition of duration {} and reward {}",
                t.duration, t.reward
            )));
        }
        self.episode_return += self.discount * t.reward;
        self.discount *= self.gamma.powi(t.duration as i32);
        if t.terminated || t.truncated {
            self.returns.push(self.episode_return);
            self.episode_return = 0.0;
            self.discount = 1.0;
            if self.returns.len() == self.config.population {
                self.fitted = Some(self.refit());
            }
        }
        Ok(())
    }

    /// Hands on what the last refit measured, once per generation.
    fn update(&mut self) -> Result<Option<Metrics>> {
        Ok(self.fitted.take())
    }

    fn save(&self, dir: &Path) -> Result<()> {
        let state = serde_json::to_vec(self).map_err(|e| Error::InvalidInput(e.to_string()))?;
        waymaker::io::write_atomic(&dir.join("cem.json"), &state)
    }

    fn load(&mut self, dir: &Path) -> Result<()> {
        let path = dir.join("cem.json");
        let bytes = std::fs::read(&path).map_err(|e| Error::io(&path, e))?;
        let state: Cem = serde_json::from_slice(&bytes).map_err(|e| Error::Checkpoint {
            path: path.clone(),
            message: e.to_string(),
        })?;
        if (state.observation_dim, state.action_dim) != (self.observation_dim, self.action_dim) {
            return Err(Error::Checkpoint {
                path,
                message: "written for other observation or action dimensions".into(),
            });
        }
        *self = state;
        Ok(())
    }
}

/// Prints each evaluation as it comes.
struct PrintEvaluations;

impl TrainObserver for PrintEvaluations {
    fn on_eval(&mut self, r: &EvalRecord) {
        println!(
            "{:>6} env steps: success {:.2}, return {:.1}, planner share {:.2}",
            r.env_steps,
            r.deterministic.success_rate,
            r.deterministic.mean_return,
            r.deterministic.planner_ratio
        );
    }
}

fn main() -> anyhow::Result<()> {
    let quick = std::env::args().any(|a| a == "--quick");
    let out = std::env::args()
        .skip_while(|a| a != "--out")
        .nth(1)
        .map(PathBuf::from);
    waymaker_plugins::link();
    let mut config = ExperimentConfig::from_file(CONFIG.as_ref())?;
    if quick {
        config.schedule.total_env_steps = 4000;
        config.schedule.eval_interval = 2000;
        config.schedule.eval_episodes = 2;
    }
    let seed = config.seeds[0];
    let run_dir = out.unwrap_or_else(|| config.run_dir(seed));
    let mut trainer = Trainer::new(config, seed, &run_dir)?;
    let state = trainer.run(&mut PrintEvaluations)?;
    println!(
        "{} env steps, {} policy interactions, {} episodes; run directory {}",
        state.counters.env_steps,
        state.counters.policy_interactions,
        state.episodes,
        run_dir.display()
    );
    Ok(())
}
