"""Env steps/s through the Python environments against the same steps in Rust.

Prints one JSON object. For each config: the Rust loop
(``Env.run_actions``, no Python per step), the Gymnasium env stepped from
Python, and the vector env at N = 1, 2, 8, all on the same uniformly random
actions, with their ratios to the Rust loop; when the ``mujoco`` package is
installed, Gymnasium's MuJoCo ``Pusher-v5`` (a 7-joint arm pushing an
object) on random actions, measured in the same process.

    python python/benchmarks/env_throughput.py --actions 3000
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

import waymaker


def python_loop(config: str, actions: np.ndarray, seed: int) -> tuple[int, float]:
    env = waymaker.make(config)
    env.reset(seed=seed)
    steps = 0
    started = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, info = env.step(a)
        steps += info["duration"]
        if terminated or truncated:
            env.reset()
    return steps, time.perf_counter() - started


def rust_loop(config: str, actions: np.ndarray, seed: int) -> tuple[int, float]:
    env = waymaker.make(config)
    env.reset(seed=seed)
    return env.unwrapped._env.run_actions(actions)


def vector_loop(config: str, actions: np.ndarray, seed: int, n: int) -> tuple[int, float]:
    vec = waymaker.vector(config, n)
    vec.reset(seed=seed)
    rows = len(actions) // n
    batched = actions[: rows * n].reshape(rows, n, -1)
    steps = 0
    started = time.perf_counter()
    for a in batched:
        _, _, _, _, info = vec.step(a)
        steps += int(info["duration"].sum())
    return steps, time.perf_counter() - started


def mujoco_loop(actions: int, seed: int) -> dict | None:
    try:
        import gymnasium as gym

        env = gym.make("Pusher-v5")
    except Exception as e:  # the mujoco package is optional
        return {"skipped": f"Pusher-v5 unavailable: {e.__class__.__name__}: {e}"}
    env.reset(seed=seed)
    env.action_space.seed(seed)
    started = time.perf_counter()
    for _ in range(actions):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
    seconds = time.perf_counter() - started
    return {"env_steps": actions, "seconds": seconds, "env_steps_per_s": actions / seconds}


def measure(config: str, n_actions: int, seed: int) -> dict:
    dim = waymaker.make(config).action_space.shape[0]
    actions = np.random.default_rng(seed).uniform(-1, 1, size=(n_actions, dim))
    rust_steps, rust_s = rust_loop(config, actions, seed)
    rust_rate = rust_steps / rust_s
    result = {"rust": {"env_steps": rust_steps, "seconds": rust_s, "env_steps_per_s": rust_rate}}
    steps, seconds = python_loop(config, actions, seed)
    rate = steps / seconds
    result["python_env"] = {
        "env_steps": steps,
        "seconds": seconds,
        "env_steps_per_s": rate,
        "slowdown_vs_rust": rust_rate / rate,
    }
    for n in (1, 2, 8):
        steps, seconds = vector_loop(config, actions, seed, n)
        rate = steps / seconds
        threads = min(n, os.cpu_count() or 1)
        result[f"vector_env_{n}"] = {
            "env_steps": steps,
            "seconds": seconds,
            "env_steps_per_s": rate,
            "per_core_vs_rust": rate / threads / rust_rate,
        }
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("configs", nargs="*", default=["pusher-4obs-sac", "pusher-4obs-mp-sac"])
    parser.add_argument("--actions", type=int, default=3000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    report = {
        "cores": os.cpu_count(),
        "actions": args.actions,
        "configs": {c: measure(c, args.actions, args.seed) for c in args.configs},
        "mujoco_pusher_v5": mujoco_loop(args.actions, args.seed),
    }
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
