"""The vector environment agrees with single environments."""

from __future__ import annotations

import numpy as np
import pytest

import waymaker

from conftest import short_config


@pytest.mark.parametrize("num_envs,num_threads", [(1, None), (3, None), (3, 1), (4, 2), (2, 8)])
def test_the_vector_env_agrees_step_for_step_with_single_envs(
    num_envs: int, num_threads: int | None
) -> None:
    config = short_config("pusher-4obs-mp-sac", 25)
    vec = waymaker.vector(config, num_envs, num_threads)
    singles = [waymaker.make(config) for _ in range(num_envs)]
    seed = 11
    obs, _ = vec.reset(seed=seed)
    assert obs.shape == (num_envs, 20) and obs.dtype == np.float32
    for i, env in enumerate(singles):
        np.testing.assert_array_equal(obs[i], env.reset(seed=seed + i)[0])
    rng = np.random.default_rng(0)
    done = [False] * num_envs
    resets = 0
    for _ in range(80):
        actions = rng.uniform(-1, 1, size=(num_envs, 4))
        obs, rewards, terminated, truncated, info = vec.step(actions)
        for i, env in enumerate(singles):
            if done[i]:
                # Next-step autoreset: this row was reset, not stepped.
                assert info["autoreset"][i]
                expected, _ = env.reset()
                np.testing.assert_array_equal(obs[i], expected)
                assert rewards[i] == 0.0 and info["duration"][i] == 0
                done[i] = False
                resets += 1
                continue
            o, r, term, trunc, single_info = env.step(actions[i])
            np.testing.assert_array_equal(obs[i], o)
            assert rewards[i] == r
            assert terminated[i] == term and truncated[i] == trunc
            assert info["duration"][i] == single_info["duration"]
            assert info["planned"][i] == (single_info["route"] == "plan")
            assert info["discounted_reward"][i] == pytest.approx(single_info["discounted_reward"])
            done[i] = term or trunc
    assert resets >= num_envs, "episodes of 25 env steps must end within 80 actions"


def test_the_vector_env_checks_the_action_shape() -> None:
    vec = waymaker.vector("pusher-4obs-mp-sac", 2)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        vec.step(np.zeros((3, 4)))
    with pytest.raises(ValueError, match="num_envs"):
        waymaker.vector("pusher-4obs-mp-sac", 0)
    with pytest.raises(ValueError, match="num_threads"):
        waymaker.vector("pusher-4obs-mp-sac", 2, 0)


def test_the_rust_reference_loop_takes_the_steps_of_single_envs() -> None:
    # The benchmark's reference: copy i runs column i of the actions.
    config = short_config("pusher-4obs-mp-sac", 25)
    actions = np.random.default_rng(3).uniform(-1, 1, size=(30, 3, 4))
    vec = waymaker.vector(config, 3, 2)
    vec.reset(seed=5)
    steps, seconds = vec.unwrapped._env.run_actions(actions)
    expected = 0
    for i in range(3):
        env = waymaker.make(config)
        env.reset(seed=5 + i)
        single_steps, _ = env.unwrapped._env.run_actions(np.ascontiguousarray(actions[:, i]))
        expected += single_steps
    assert steps == expected and seconds > 0
    with pytest.raises(ValueError, match="shape"):
        vec.unwrapped._env.run_actions(np.zeros((5, 2, 4)))
