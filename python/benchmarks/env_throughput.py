"""Env steps/s through the Python environments against the same steps in Rust.

Prints one JSON object. For each config: the Rust loop
(``Env.run_actions``, no Python per step), the Gymnasium env stepped from
Python, and the vector env at N = 1, 2, 8, all on the same uniformly random
actions, with their ratios to the Rust loop. Each vector env is also
compared with the same N environments stepped in Rust on the same threads
with no Python, in lock-step (``VectorEnv.run_actions_lockstep``, the best
a lock-step ``step`` can do: each row waits for its slowest environment)
and with no barrier between steps (``VectorEnv.run_actions``). The
asynchronous API (``async_reset``/``send``/``recv``, a batch of N/2) is
measured at N = 2 and 8 against the latter.
``per_core_vs_rust`` divides the fastest of the repeats by the cores used
and the single-thread Rust loop, which a busy second core slows down by
itself (shared caches, clock, a virtual machine's neighbours);
``per_core_vs_rust_paired`` is the median over the repeats of the same
ratio with the Rust loop run in the same round, so that a slow spell of
the machine meets both sides of a ratio;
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


def rows_of(actions: np.ndarray, n: int) -> np.ndarray:
    """``actions`` as ``[rows, n, action_dim]``: copy ``i`` of a vector env
    takes column ``i``, in order, in every loop below."""
    rows = len(actions) // n
    return actions[: rows * n].reshape(rows, n, -1)


def vector_loop(config: str, actions: np.ndarray, seed: int, n: int) -> tuple[int, float]:
    vec = waymaker.vector(config, n)
    vec.reset(seed=seed)
    batched = rows_of(actions, n)
    # The durations are added up after the loop: a NumPy reduction per step
    # costs about 2 us, a tenth of a plain-SAC env step's share per core.
    durations = []
    started = time.perf_counter()
    for a in batched:
        _, _, _, _, info = vec.step(a)
        durations.append(info["duration"])
    seconds = time.perf_counter() - started
    return int(np.concatenate(durations).sum()), seconds


def async_loop(
    config: str, actions: np.ndarray, seed: int, n: int, batch: int
) -> tuple[int, float]:
    """The asynchronous API: each ``recv`` takes the first ``batch`` copies
    to finish and sends each its next action. Copy ``i`` takes column ``i``
    of the actions in order, as in ``vector_loop`` and the Rust references,
    so that every copy follows the same trajectory in all of them."""
    vec = waymaker.vector(config, n, batch_size=batch)
    vec.async_reset(seed=seed)
    columns = rows_of(actions, n).swapaxes(0, 1)
    rows = columns.shape[1]
    # Each copy's actions, contiguous; Python ints for the bookkeeping
    # (NumPy's fancy indexing costs microseconds a call, a tenth of a
    # direct step).
    per_copy = [np.ascontiguousarray(c) for c in columns]
    taken = [0] * n
    in_flight = n
    durations = []
    started = time.perf_counter()
    while in_flight:
        _, _, _, _, info = vec.recv(min(batch, in_flight))
        durations.append(info["duration"])
        ids = info["env_id"].tolist()
        in_flight -= len(ids)
        ids = [i for i in ids if taken[i] < rows]
        if ids:
            vec.send(np.stack([per_copy[i][taken[i]] for i in ids]), ids)
            for i in ids:
                taken[i] += 1
            in_flight += len(ids)
    seconds = time.perf_counter() - started
    return int(np.concatenate(durations).sum()), seconds


def rust_parallel_loop(config: str, actions: np.ndarray, seed: int, n: int) -> tuple[int, float]:
    vec = waymaker.vector(config, n)
    vec.reset(seed=seed)
    return vec.unwrapped._env.run_actions(rows_of(actions, n))


def rust_lockstep_loop(config: str, actions: np.ndarray, seed: int, n: int) -> tuple[int, float]:
    vec = waymaker.vector(config, n)
    vec.reset(seed=seed)
    return vec.unwrapped._env.run_actions_lockstep(rows_of(actions, n))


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


def rate(run: tuple[int, float]) -> float:
    """Env steps per second of a loop's ``(env_steps, seconds)``."""
    return run[0] / run[1]


def threads_used(n: int) -> int:
    """The threads a vector env of ``n`` copies steps on by default."""
    return min(n, os.cpu_count() or 1)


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
    result["python_env"] = {
        "env_steps": steps,
        "seconds": seconds,
        "env_steps_per_s": steps / seconds,
        "slowdown_vs_rust": rust_rate / (steps / seconds),
    }
    for n in (1, 2, 8):
        # Vector env and Rust at the same parallelism, alternated, so that
        # each run meets the same state of a noisy machine (a virtual
        # machine's second core runs from 0.6x to 1x its own speed).
        runs = [
            (
                rate(vector_loop(config, actions, seed, n)),
                rate(rust_parallel_loop(config, actions, seed, n)),
                rate(rust_lockstep_loop(config, actions, seed, n)),
                rate(rust_loop(config, actions, seed)),
            )
            for _ in range(repeats)
        ]
        vector, parallel, lockstep = (max(r[j] for r in runs) for j in range(3))
        per_core = threads_used(n)
        result[f"vector_env_{n}"] = {
            "env_steps_per_s": vector,
            "per_core_vs_rust": vector / per_core / rust_rate,
            "per_core_vs_rust_paired": statistics.median(r[0] / per_core / r[3] for r in runs),
            "rust_parallel_env_steps_per_s": parallel,
            "vs_rust_parallel": statistics.median(r[0] / r[1] for r in runs),
            "rust_lockstep_env_steps_per_s": lockstep,
            "rust_lockstep_per_core_vs_rust": lockstep / per_core / rust_rate,
            "rust_lockstep_per_core_vs_rust_paired": statistics.median(
                r[2] / per_core / r[3] for r in runs
            ),
        }
    for n in (2, 8):
        batch = n // 2
        runs = [
            (
                rate(async_loop(config, actions, seed, n, batch)),
                rate(rust_parallel_loop(config, actions, seed, n)),
                rate(rust_loop(config, actions, seed)),
            )
            for _ in range(repeats)
        ]
        vector = max(r[0] for r in runs)
        per_core = threads_used(n)
        result[f"async_vector_env_{n}"] = {
            "batch_size": batch,
            "env_steps_per_s": vector,
            "per_core_vs_rust": vector / per_core / rust_rate,
            "per_core_vs_rust_paired": statistics.median(r[0] / per_core / r[2] for r in runs),
            "vs_rust_parallel": statistics.median(r[0] / r[1] for r in runs),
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
