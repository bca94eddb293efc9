"""A two-trial Ray Tune sweep of the CLI finishes and writes its table."""

from __future__ import annotations

import csv
import os
from pathlib import Path

import pytest
from conftest import load_example


def waymaker_binary() -> str:
    explicit = os.environ.get("WAYMAKER_BIN")
    if explicit:
        assert Path(explicit).is_file(), f"WAYMAKER_BIN={explicit} does not exist"
        return explicit
    built = Path(__file__).resolve().parents[2] / "target" / "release" / "waymaker"
    if not built.is_file():
        pytest.skip("no waymaker binary: run `cargo build --release` or set WAYMAKER_BIN")
    return str(built)


def test_a_two_trial_sweep_finishes_and_produces_its_table(tmp_path: Path) -> None:
    import waymaker

    sweep = load_example("ray_sweep")
    # The preset, evaluated every 1,000 env steps on 4 episodes.
    text = waymaker.preset_text("reacher-4obs-sac")
    schedule = text[text.index("[schedule]") :]
    short = "[schedule]\ntotal_env_steps = 2000\neval_interval = 1000\neval_episodes = 4\n"
    config = tmp_path / "reacher-4obs-sac.toml"
    config.write_text(text.replace(schedule, short))
    table = sweep.sweep([str(config)], 2, 2000, tmp_path / "sweep", waymaker_binary())
    text = table.read_text()
    assert text.count("| reacher-4obs-sac |") == 2, text
    rows = list(csv.DictReader(open(tmp_path / "sweep" / "sweep.csv")))
    assert sorted(int(r["seed"]) for r in rows) == [0, 1]
    assert all(float(r["env_steps"]) >= 2000 for r in rows), rows
    for seed in (0, 1):
        assert (tmp_path / "sweep" / "reacher-4obs-sac" / str(seed) / "eval.csv").is_file()
    assert (tmp_path / "sweep" / "compare.png").is_file()
