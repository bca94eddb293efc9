"""Env steps/s through the Python environments against the same steps in Rust.

Prints one JSON object. For each config: the Rust loop
(``Env.run_actions``, no Python per step), the Gymnasium env stepped from
Python, and the vector env at N = 1, 2, 8, all on the same uniformly random
actions, with their ratios to the Rust loop. Each vector env is also
compared with the same N environments stepped in Rust on the same threads
with no Python and no barrier between steps (``VectorEnv.run_actions``):
``per_core_vs_rust`` divides the fastest of the repeats by the cores used
and the single-thread Rust loop, which a busy second core slows down by
itself (shared caches, clock, a virtual machine's neighbours);
``vs_rust_parallel`` is the median over the repeats of the vector env's
speed over Rust's at the same parallelism, run alternately. When the
``mujoco`` package is installed, Gymnasium's MuJoCo ``Pusher-v5`` (a 7-joint
arm pushing an object) on random actions, measured in the same process.

    python python/benchmarks/env_throughput.py --actions 2000 --repeats 5
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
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


def rust_parallel_loop(config: str, actions: np.ndarray, seed: int, n: int) -> tuple[int, float]:
    vec = waymaker.vector(config, n)
    vec.reset(seed=seed)
    rows = len(actions) // n
    return vec.unwrapped._env.run_actions(actions[: rows * n].reshape(rows, n, -1))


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


def fastest(repeats: int, loop, *args) -> tuple[int, float]:
    """The run with the most env steps per second of ``repeats`` runs of
    ``loop(*args)`` (as ``timeit`` reports its best: the others measured
    the machine's noise as well)."""
    runs = [loop(*args) for _ in range(repeats)]
    return max(runs, key=lambda r: r[0] / r[1])


def measure(config: str, n_actions: int, seed: int, repeats: int) -> dict:
    dim = waymaker.make(config).action_space.shape[0]
    actions = np.random.default_rng(seed).uniform(-1, 1, size=(n_actions, dim))
    rust_steps, rust_s = fastest(repeats, rust_loop, config, actions, seed)
    rust_rate = rust_steps / rust_s
    result = {"rust": {"env_steps": rust_steps, "seconds": rust_s, "env_steps_per_s": rust_rate}}
    steps, seconds = fastest(repeats, python_loop, config, actions, seed)
    rate = steps / seconds
    result["python_env"] = {
        "env_steps": steps,
        "seconds": seconds,
        "env_steps_per_s": rate,
        "slowdown_vs_rust": rust_rate / rate,
    }
    for n in (1, 2, 8):
        # Vector env and Rust at the same parallelism, alternated, so that
        # each pair meets the same state of a noisy machine (a virtual
        # machine's second core runs from 0.6x to 1x its own speed).
        pairs = []
        for _ in range(repeats):
            steps, seconds = vector_loop(config, actions, seed, n)
            ref_steps, ref_seconds = rust_parallel_loop(config, actions, seed, n)
            pairs.append((steps / seconds, ref_steps / ref_seconds))
        rate = max(p[0] for p in pairs)
        threads = min(n, os.cpu_count() or 1)
        result[f"vector_env_{n}"] = {
            "env_steps_per_s": rate,
            "per_core_vs_rust": rate / threads / rust_rate,
            "rust_parallel_env_steps_per_s": max(p[1] for p in pairs),
            "vs_rust_parallel": statistics.median(p[0] / p[1] for p in pairs),
        }
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("configs", nargs="*", default=["pusher-4obs-sac", "pusher-4obs-mp-sac"])
    parser.add_argument("--actions", type=int, default=3000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=3, help="runs of each loop (the fastest counts; vector/Rust pairs: the median ratio)")
    args = parser.parse_args()
    report = {
        "cores": os.cpu_count(),
        "actions": args.actions,
        "repeats": args.repeats,
        "configs": {c: measure(c, args.actions, args.seed, args.repeats) for c in args.configs},
        "mujoco_pusher_v5": mujoco_loop(args.actions, args.seed),
    }
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
