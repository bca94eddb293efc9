"""Several environments of one config, stepped together in Rust."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from waymaker import _waymaker


class WaymakerVectorEnv(VectorEnv):
    """``num_envs`` copies of a waymaker environment.

    One ``step`` steps every copy on Rust threads with the GIL released (the
    calling thread and ``num_threads - 1`` helpers that wait for work
    spinning, so a hand-over costs microseconds, not a wake-up) and
    returns NumPy arrays (no per-environment Python objects). A copy whose
    episode ended is reset by the next ``step``, which ignores its action
    and returns its first observation with reward 0 (Gymnasium's
    next-step autoreset). ``info`` holds the arrays ``duration``,
    ``planned``, ``planner_failed``, ``success``, ``discounted_reward`` and
    ``autoreset``. ``reset(seed=s)`` seeds copy ``i`` with ``s + i``, so
    copy ``i`` replays ``WaymakerEnv(config)`` reset with ``seed=s + i``.

    ``step`` waits for the slowest copy. A semi-MDP step lasts from one env
    step to dozens, so the asynchronous API of EnvPool is there too:
    ``async_reset(seed=s)`` resets every copy, ``recv()`` returns the first
    ``batch_size`` copies to finish (``info["env_id"]`` names them; their
    first observations after ``async_reset``), and ``send(actions,
    env_id)`` steps those copies on while the caller works::

        vec = waymaker.vector("pusher-4obs-mp-sac", 8, batch_size=4)
        vec.async_reset(seed=0)
        for _ in range(1000):
            obs, reward, terminated, truncated, info = vec.recv()
            vec.send(policy(obs), info["env_id"])

    Each copy's trajectory depends only on its own actions (copy ``i``
    still replays ``WaymakerEnv(config)`` seeded ``s + i``); only the order
    in which the copies come back depends on timing. ``step`` and
    ``reset`` are refused while copies sent are not yet received. With a
    planner in the action space ``send`` hands the copies to
    ``num_threads`` worker threads and ``recv`` only waits; with direct
    steps only, ``recv`` steps queued copies itself beside
    ``num_threads - 1`` workers.
    """

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        config: str = "pusher-4obs-mp-sac",
        num_envs: int = 1,
        num_threads: int | None = None,
        batch_size: int | None = None,
    ) -> None:
        if batch_size is not None and not 1 <= int(batch_size) <= int(num_envs):
            raise ValueError(f"batch_size: expected 1..={num_envs} (num_envs), got {batch_size}")
        self.batch_size = int(num_envs if batch_size is None else batch_size)
        self._env = _waymaker.VectorEnv(
            str(config), int(num_envs), None if num_threads is None else int(num_threads)
        )
        self.config = str(config)
        self.num_envs = int(num_envs)
        self.gamma: float = self._env.gamma
        self.single_observation_space = spaces.Box(
            -np.inf, np.inf, shape=(self._env.observation_dim,), dtype=np.float32
        )
        self.single_action_space = spaces.Box(
            -1.0, 1.0, shape=(self._env.action_dim,), dtype=np.float32
        )
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._seeded = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        return self._env.reset(self._first_seed(seed)), {}

    def _first_seed(self, seed: int | None) -> int | None:
        """The seed of copy 0 for a reset with ``seed`` (Gymnasium's
        seeding: the first reset without one draws one), or ``None`` to go
        on with each copy's stream of episode seeds."""
        if seed is not None and not isinstance(seed, (int, np.integer)):
            raise ValueError(f"seed: expected one int (copy i gets seed + i), got {seed!r}")
        self._np_random, self._np_random_seed = seeding.np_random(seed)
        if seed is None and not self._seeded:
            seed = int(self._np_random.integers(0, 2**62))
        self._seeded = True
        return None if seed is None else int(seed)

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        a = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, -1)
        return self._env.step(a)

    def async_reset(self, *, seed: int | None = None) -> None:
        """Resets every copy as ``reset`` does and queues their first
        observations for ``recv``."""
        self._env.async_reset(self._first_seed(seed))

    def send(self, actions: np.ndarray, env_id: np.ndarray) -> None:
        """Steps copy ``env_id[k]`` with ``actions[k]``, returning at once."""
        ids = np.asarray(env_id, dtype=np.int64).reshape(-1)
        a = np.asarray(actions, dtype=np.float64).reshape(len(ids), -1)
        self._env.send(a, ids)

    def recv(
        self, batch_size: int | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """The first ``batch_size`` (default: the constructor's) copies to
        finish, as ``step`` returns them, with ``info["env_id"]``."""
        return self._env.recv(self.batch_size if batch_size is None else int(batch_size))


def vector(
    config: str = "pusher-4obs-mp-sac",
    num_envs: int = 1,
    num_threads: int | None = None,
    batch_size: int | None = None,
) -> WaymakerVectorEnv:
    """``num_envs`` environments of ``config``, stepped on ``num_threads``
    threads (the calling one included; default: the cores, at most one per
    environment); ``recv`` returns ``batch_size`` of them (default: all)."""
    return WaymakerVectorEnv(config, num_envs, num_threads, batch_size)
