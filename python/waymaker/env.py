"""The planner-augmented environment as a ``gymnasium.Env``."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from waymaker import _waymaker


class WaymakerEnv(gym.Env):
    """One waymaker environment: each ``step`` is one semi-MDP transition.

    ``config`` is a preset name (``waymaker.preset_names()``), the path of
    a TOML experiment config or TOML text; its ``[task]``, ``[planner]``,
    ``[time_parameterizer]``, ``[action_space]`` and ``[env]`` tables build the environment exactly as ``waymaker train``
    does (``[agent]`` and ``[schedule]`` are ignored).

    ``step`` returns the semi-MDP reward of ``[env] reward_aggregation``
    (the discounted sum of the executed steps' rewards in the presets), and
    ``info`` with:

    - ``duration``: env steps the action took (``H``; 1 for a direct step),
      so an agent forms the target ``r + gamma**H * V(s')``;
    - ``route``: ``"direct"`` or ``"plan"``; ``planner_status``: the
      planner's outcome for planner actions (``"exact_solution"``,
      ``"invalid_start"``, ``"invalid_goal"``, ``"timeout"``,
      ``"no_solution"``) and ``None`` for direct steps; ``straight_line``,
      ``planner_failed``, ``target_adjusted``, ``start_escaped``;
    - ``rewards``: the per-step rewards, ``discounted_reward``: their sum
      discounted by ``gamma`` (``env.unwrapped.gamma``),
      ``undiscounted_reward``: their plain sum;
    - ``target``: the planner goal (joint positions) or ``None``;
      ``success``: the task is solved.

    Seeding follows Gymnasium: ``reset(seed=s)`` restarts the stream of
    episode seeds, so the episode and the ones after it replay exactly.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, config: str = "pusher-4obs-mp-sac") -> None:
        self._env = _waymaker.Env(str(config))
        self.config = str(config)
        self.gamma: float = self._env.gamma
        self.task: str = self._env.task
        self.observation_space = spaces.Box(
            -np.inf, np.inf, shape=(self._env.observation_dim,), dtype=np.float32
        )
        self.action_space = spaces.Box(
            -1.0, 1.0, shape=(self._env.action_dim,), dtype=np.float32
        )
        self._seeded = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if seed is None and not self._seeded:
            seed = int(self.np_random.integers(0, 2**63 - 1))
        self._seeded = True
        return self._env.reset(seed), {}

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        obs, reward, terminated, truncated, info = self._env.step(a)
        return obs, float(reward), bool(terminated), bool(truncated), info

    def joint_positions(self) -> np.ndarray:
        """The arm's measured joint positions (rad)."""
        return self._env.joint_positions()


def make(config: str = "pusher-4obs-mp-sac") -> WaymakerEnv:
    """The environment of ``config`` (a preset name, a TOML path or text)."""
    return WaymakerEnv(config)
