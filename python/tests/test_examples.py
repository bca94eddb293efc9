"""The Stable-Baselines3 example trains a few hundred steps and applies gamma^H."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
from conftest import load_example


def test_the_replay_buffer_discounts_planner_transitions_by_gamma_to_the_h() -> None:
    pytest.importorskip("stable_baselines3")
    from gymnasium import spaces

    sb3 = load_example("sb3_sac")
    box = spaces.Box(-1, 1, (2,), np.float32)
    buffer = sb3.SemiMdpReplayBuffer(8, box, box, device="cpu", gamma=0.9)
    for h, done in [(1, False), (5, False), (3, True)]:
        z = np.zeros((1, 2), np.float32)
        buffer.add(z, z, z, np.array([1.0]), np.array([done]), [{"duration": h}])
    dones = buffer._get_samples(np.array([0, 1, 2])).dones.numpy().ravel()
    # SAC's target r + (1 - done') gamma Q' must equal r + (1 - done) gamma^H Q'.
    np.testing.assert_allclose((1 - dones) * 0.9, [0.9, 0.9**5, 0.0], rtol=1e-6)


def test_the_sb3_example_trains_and_writes_its_curve(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    sb3 = load_example("sb3_sac")
    path = sb3.train("reacher-4obs-mp-sac", 600, tmp_path, seed=0, eval_interval=300, eval_episodes=1)
    rows = list(csv.DictReader(open(path)))
    assert len(rows) >= 2
    assert int(rows[-1]["env_steps"]) >= 600
    assert all(0.0 <= float(r["stochastic_success_rate"]) <= 1.0 for r in rows)
