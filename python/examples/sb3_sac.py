"""Stable-Baselines3 SAC on a waymaker environment, with the semi-MDP's gamma^H.

A planner action executes ``H = info["duration"]`` env steps and returns
their discounted reward sum, so its critic target must discount the next
state's value by ``gamma**H``, not ``gamma``. SB3's SAC computes
``r + (1 - done) * gamma * Q'``; :class:`SemiMdpReplayBuffer` stores ``H``
with each transition and hands SAC ``done' = 1 - (1 - done) * gamma**(H - 1)``,
which turns that target into ``r + (1 - done) * gamma**H * Q'`` without
touching SAC itself. For direct steps (``H = 1``) nothing changes.

Train the planner-augmented agent and plain SAC on the 4-obstacle Pusher
and write ``<out>/<preset>/eval.csv`` (env steps, policy interactions,
success rate, mean return), the columns ``waymaker compare`` plots:

    python python/examples/sb3_sac.py pusher-4obs-mp-sac pusher-4obs-sac \\
        --total-env-steps 300000 --out runs/sb3
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np
from stable_baselines3 import SAC
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.type_aliases import ReplayBufferSamples

import waymaker


class SemiMdpReplayBuffer(ReplayBuffer):
    """A replay buffer that discounts each transition by ``gamma**H``.

    ``gamma`` must be the agent's discount (pass it through
    ``replay_buffer_kwargs``). One environment (``n_envs == 1``).
    """

    def __init__(self, *args, gamma: float, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        if self.n_envs != 1:
            raise ValueError("SemiMdpReplayBuffer: expected one environment")
        self.gamma = gamma
        self.durations = np.ones((self.buffer_size, self.n_envs), dtype=np.float32)

    def add(self, obs, next_obs, action, reward, done, infos) -> None:
        self.durations[self.pos] = [info.get("duration", 1) for info in infos]
        super().add(obs, next_obs, action, reward, done, infos)

    def _get_samples(self, batch_inds, env=None) -> ReplayBufferSamples:
        samples = super()._get_samples(batch_inds, env)
        durations = self.durations[batch_inds, 0].reshape(-1, 1)
        extra = self.to_torch(self.gamma ** (durations - 1))
        dones = 1.0 - (1.0 - samples.dones) * extra
        return ReplayBufferSamples(
            samples.observations, samples.actions, samples.next_observations, dones, samples.rewards
        )


class EnvStepEvaluation(BaseCallback):
    """Evaluates every ``interval`` env steps (counting each planner
    action's ``H``) and appends a row to ``eval.csv``."""

    def __init__(self, config: str, path: Path, interval: int, episodes: int, total: int) -> None:
        super().__init__()
        self.eval_env = waymaker.make(config)
        self.path, self.interval, self.episodes, self.total = path, interval, episodes, total
        self.env_steps = 0
        self.next_eval = 0
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "w", newline="") as f:
            csv.writer(f).writerow(
                ["env_steps", "policy_interactions", "stochastic_success_rate", "stochastic_mean_return"]
            )

    def _evaluate(self) -> None:
        successes, returns = 0, []
        for k in range(self.episodes):
            obs, _ = self.eval_env.reset(seed=10_000 + k)
            total, done, info = 0.0, False, {}
            while not done:
                action, _ = self.model.predict(obs, deterministic=False)
                obs, _, terminated, truncated, info = self.eval_env.step(action)
                total += info["undiscounted_reward"]
                done = terminated or truncated
            successes += bool(info.get("success", False))
            returns.append(total)
        with open(self.path, "a", newline="") as f:
            csv.writer(f).writerow(
                [self.env_steps, self.num_timesteps, successes / self.episodes, float(np.mean(returns))]
            )
        self.next_eval += self.interval

    def _on_step(self) -> bool:
        if self.env_steps >= self.next_eval:
            self._evaluate()
        self.env_steps += sum(int(i.get("duration", 1)) for i in self.locals["infos"])
        return self.env_steps < self.total


def train(preset: str, total_env_steps: int, out: Path, seed: int, eval_interval: int, eval_episodes: int) -> Path:
    """Trains SB3 SAC on ``preset``'s environment; returns its ``eval.csv``."""
    env = waymaker.make(preset)
    model = SAC(
        "MlpPolicy",
        env,
        gamma=env.gamma,
        learning_rate=3e-4,
        buffer_size=1_000_000,
        batch_size=256,
        tau=0.005,
        learning_starts=min(10_000, total_env_steps // 2),
        policy_kwargs={"net_arch": [256, 256]},
        replay_buffer_class=SemiMdpReplayBuffer,
        replay_buffer_kwargs={"gamma": env.gamma},
        seed=seed,
        verbose=0,
    )
    path = out / preset / str(seed) / "eval.csv"
    callback = EnvStepEvaluation(preset, path, eval_interval, eval_episodes, total_env_steps)
    # Policy interactions are at most the env steps; the callback stops at the env-step budget.
    model.learn(total_timesteps=total_env_steps, callback=callback)
    callback._evaluate()
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("presets", nargs="+")
    parser.add_argument("--total-env-steps", type=int, default=300_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--eval-interval", type=int, default=10_000)
    parser.add_argument("--eval-episodes", type=int, default=20)
    parser.add_argument("--out", type=Path, default=Path("runs/sb3"))
    args = parser.parse_args()
    for preset in args.presets:
        path = train(preset, args.total_env_steps, args.out, args.seed, args.eval_interval, args.eval_episodes)
        print(f"{preset}: {path}")


if __name__ == "__main__":
    main()
