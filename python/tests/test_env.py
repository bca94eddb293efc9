"""The Gymnasium environment: checker, seeding, semi-MDP info, errors."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import waymaker

from conftest import short_config


@pytest.mark.parametrize("env_id", sorted(waymaker.ENV_IDS))
def test_every_registered_id_passes_the_gymnasium_checker(env_id: str) -> None:
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.unwrapped.config == waymaker.ENV_IDS[env_id]
    assert env.observation_space.dtype == np.float32
    assert env.action_space.dtype == np.float32
    assert np.all(env.action_space.low == -1.0) and np.all(env.action_space.high == 1.0)


def test_the_planner_and_plain_ids_differ_in_their_action_space() -> None:
    planner = gym.make("waymaker/Pusher4ObsMotionPlanner-v0")
    plain = gym.make("waymaker/Pusher4Obs-v0")
    planner.reset(seed=0)
    plain.reset(seed=0)
    big = np.ones(4, dtype=np.float32)
    assert planner.step(big)[4]["route"] == "plan"
    assert plain.step(big)[4]["route"] == "direct"


def rollout(env: waymaker.WaymakerEnv, seed: int, actions: np.ndarray) -> list[np.ndarray]:
    obs, _ = env.reset(seed=seed)
    seen = [obs]
    for a in actions:
        obs, _, terminated, truncated, _ = env.step(a)
        seen.append(obs)
        if terminated or truncated:
            obs, _ = env.reset()
            seen.append(obs)
    return seen


def test_a_seeded_reset_replays_the_same_episode(short_pusher: str) -> None:
    actions = np.random.default_rng(7).uniform(-1, 1, size=(60, 4))
    env = waymaker.make(short_pusher)
    first = rollout(env, 3, actions)
    second = rollout(waymaker.make(short_pusher), 3, actions)
    again = rollout(env, 3, actions)
    assert len(first) == len(second) > 60
    for a, b, c in zip(first, second, again):
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, c)
    other = rollout(env, 4, actions)
    assert not np.array_equal(first[0], other[0])


def test_a_planner_action_reports_its_duration_and_discounted_rewards() -> None:
    env = waymaker.make("pusher-4obs-mp-sac")
    env.reset(seed=1)
    obs, reward, _, _, info = env.step(np.array([0.0, 0.0, 0.0, 1.0]))
    assert info["route"] == "plan"
    assert info["planner_status"] == "exact_solution"
    assert info["duration"] > 1
    rewards = info["rewards"]
    assert len(rewards) == info["duration"]
    discounted = sum(env.gamma**k * r for k, r in enumerate(rewards))
    assert info["discounted_reward"] == pytest.approx(discounted, rel=1e-12)
    # The presets aggregate by discounting, so the step's reward is that sum.
    assert reward == pytest.approx(discounted, rel=1e-12)
    assert info["undiscounted_reward"] == pytest.approx(float(np.sum(rewards)), rel=1e-12)
    assert len(info["target"]) == 4
    obs, reward, _, _, info = env.step(np.array([0.1, 0.0, 0.0, 0.0]))
    assert info["route"] == "direct" and info["duration"] == 1
    assert info["planner_status"] is None
    assert list(info["rewards"]) == [reward]


def test_bad_configs_raise_value_errors_that_name_the_field() -> None:
    bad_field = waymaker.preset_text("pusher-4obs-mp-sac").replace(
        "eta = 0.1", "eta = -0.1", 1
    )
    with pytest.raises(ValueError, match="eta"):
        waymaker.make(bad_field)
    unknown = short_config("pusher-4obs-mp-sac", 40).replace(
        "[task]\n", "[task]\nhorizn = 3\n", 1
    )
    with pytest.raises(ValueError, match="horizn"):
        waymaker.make(unknown)
    with pytest.raises(ValueError, match="presets: "):
        waymaker.make("no-such-preset")
    with pytest.raises(ValueError, match="no such config file"):
        waymaker.make("/nonexistent/config.toml")
    env = waymaker.make("pusher-4obs-mp-sac")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="non-finite"):
        env.step(np.array([np.nan, 0.0, 0.0, 0.0]))


def test_a_config_file_builds_the_same_environment_as_its_preset(tmp_path) -> None:
    path = tmp_path / "pusher.toml"
    path.write_text(waymaker.preset_text("pusher-4obs-mp-sac"))
    a, b = waymaker.make(str(path)), waymaker.make("pusher-4obs-mp-sac")
    np.testing.assert_array_equal(a.reset(seed=5)[0], b.reset(seed=5)[0])
    action = np.array([0.8, -0.6, 0.2, 0.0])
    np.testing.assert_array_equal(a.step(action)[0], b.step(action)[0])
