"""A grid of waymaker presets x seeds as Ray Tune trials.

Each trial runs ``waymaker train`` (the Rust CLI) for one preset and seed
and reports every evaluation row of its ``eval.csv`` to Tune as it appears.
When all trials are done, the last evaluation of each is written to
``<out>/sweep.md`` and ``<out>/sweep.csv``, and ``waymaker compare
--plot-only`` draws the learning curves of the collected runs
(``<out>/compare.png|svg``, with its own ``compare.md``). Ray runs locally (``ray.init()``) unless ``RAY_ADDRESS`` names
an existing cluster; Ray schedules the trials, one CPU each.

    python python/examples/ray_sweep.py pusher-4obs-mp-sac pusher-4obs-sac \\
        --seeds 2 --total-env-steps 300000 --out runs/sweep
"""

from __future__ import annotations

import argparse
import csv
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import ray
from ray import tune

#: The columns of ``eval.csv`` reported to Tune and written to the table.
REPORTED = [
    "env_steps",
    "policy_interactions",
    "stochastic_success_rate",
    "deterministic_success_rate",
    "stochastic_mean_return",
    "deterministic_mean_return",
]


def find_waymaker(explicit: str | None) -> str:
    """The ``waymaker`` binary: ``--waymaker``, ``$WAYMAKER_BIN``, the
    repository's release build, or ``waymaker`` on the ``PATH``."""
    repo_build = Path(__file__).resolve().parents[2] / "target" / "release" / "waymaker"
    for candidate in (explicit, os.environ.get("WAYMAKER_BIN"), str(repo_build)):
        if candidate and Path(candidate).is_file():
            return str(Path(candidate).resolve())
    found = shutil.which("waymaker")
    if found:
        return found
    sys.exit(
        "ray_sweep: no waymaker binary; build it with `cargo build --release` "
        "or pass --waymaker PATH"
    )


def read_rows(path: Path) -> list[dict[str, float]]:
    """The complete rows of an ``eval.csv`` (a row being written is skipped)."""
    if not path.is_file():
        return []
    text = path.read_text()
    if not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    rows = list(csv.DictReader(text.splitlines()))
    return [{k: float(r[k]) for k in REPORTED if r.get(k) not in (None, "")} for r in rows]


def run_trial(config: dict) -> None:
    """One Tune trial: ``waymaker train`` for one preset and seed."""
    name = config["names"][config["preset"]]
    run_dir = Path(config["out"]) / name / str(config["seed"])
    cmd = [
        config["waymaker"], "train", config["preset"],
        "--seed", str(config["seed"]),
        "--out", str(run_dir),
        "--total-env-steps", str(config["total_env_steps"]),
        "--quiet",
    ]
    if (run_dir / "checkpoint").is_dir():
        cmd = [config["waymaker"], "train", "--resume", str(run_dir), "--quiet"]
    env = dict(os.environ, OMP_NUM_THREADS="1")
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    reported = 0
    while True:
        finished = proc.poll() is not None
        rows = read_rows(run_dir / "eval.csv")
        for row in rows[reported:]:
            tune.report(dict(row, name=name, seed=config["seed"]))
        reported = len(rows)
        if finished:
            break
        time.sleep(1.0)
    output = proc.stdout.read() if proc.stdout else ""
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}):\n{output}")
    if reported == 0:
        raise RuntimeError(f"{run_dir}/eval.csv has no evaluation")


def config_name(waymaker: str, preset: str) -> str:
    """The run name of a preset or config file (its ``name``)."""
    text = subprocess.run(
        [waymaker, "config", "show", preset], check=True, capture_output=True, text=True
    ).stdout if not Path(preset).is_file() else Path(preset).read_text()
    for line in text.splitlines():
        if line.startswith("name"):
            return line.split("=", 1)[1].strip().strip('"')
    raise ValueError(f"{preset}: no `name` in the config")


def write_table(out: Path, results: list[dict]) -> Path:
    """The last evaluation of every trial as Markdown and CSV."""
    results = sorted(results, key=lambda r: (r["name"], r["seed"]))
    with open(out / "sweep.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=["name", "seed", *REPORTED])
        writer.writeheader()
        for r in results:
            writer.writerow({k: r.get(k, "") for k in ["name", "seed", *REPORTED]})
    lines = [
        "| config | seed | env steps | success (stochastic) | success (deterministic) | return (stochastic) |",
        "|---|---|---|---|---|---|",
    ]
    for r in results:
        lines.append(
            f"| {r['name']} | {r['seed']} | {int(r['env_steps'])} | "
            f"{r['stochastic_success_rate']:.2f} | {r['deterministic_success_rate']:.2f} | "
            f"{r['stochastic_mean_return']:.1f} |"
        )
    table = out / "sweep.md"
    table.write_text("\n".join(lines) + "\n")
    return table


def sweep(presets: list[str], seeds: int, total_env_steps: int, out: Path, waymaker: str) -> Path:
    """Runs the grid on Ray Tune; returns the path of the Markdown table."""
    out = out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    names = {p: config_name(waymaker, p) for p in presets}
    ray.init(ignore_reinit_error=True, include_dashboard=False, log_to_driver=False)
    tuner = tune.Tuner(
        tune.with_resources(run_trial, {"cpu": 1}),
        param_space={
            "preset": tune.grid_search(presets),
            "names": names,
            "seed": tune.grid_search(list(range(seeds))),
            "total_env_steps": total_env_steps,
            "out": str(out),
            "waymaker": waymaker,
        },
        run_config=tune.RunConfig(name="waymaker-sweep", storage_path=str(out / "ray"), verbose=0),
    )
    grid = tuner.fit()
    errors = [r.error for r in grid if r.error is not None]
    if errors:
        raise RuntimeError(f"{len(errors)} trial(s) failed; first: {errors[0]}")
    results = [dict(r.metrics) for r in grid]
    table = write_table(out, results)
    subprocess.run(
        [waymaker, "compare", "--plot-only", "--out", str(out), "--seeds", str(seeds), *presets],
        check=True,
        capture_output=True,
    )
    return table


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("presets", nargs="+", help="preset names or config files")
    parser.add_argument("--seeds", type=int, default=4, help="seeds 0..N-1 per preset")
    parser.add_argument("--total-env-steps", type=int, default=300_000)
    parser.add_argument("--out", type=Path, default=Path("runs/sweep"))
    parser.add_argument("--waymaker", help="path of the waymaker binary")
    args = parser.parse_args()
    table = sweep(args.presets, args.seeds, args.total_env_steps, args.out, find_waymaker(args.waymaker))
    print(table.read_text(), end="")
    print(f"table: {table}; learning curves: {args.out}/compare.png")


if __name__ == "__main__":
    main()
