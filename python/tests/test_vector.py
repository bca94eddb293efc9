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


def single_env_rows(config: str, seed: int, actions: np.ndarray) -> list[tuple]:
    """What ``WaymakerEnv(config)`` reset with ``seed`` returns for
    ``actions`` under next-step autoreset: its first observation, then a row
    per action, an action after an episode's end giving the next episode's
    first observation."""
    env = waymaker.make(config)
    obs, _ = env.reset(seed=seed)
    rows = [(obs, 0.0, False, False, 0, False)]
    done = False
    for a in actions:
        if done:
            obs, _ = env.reset()
            rows.append((obs, 0.0, False, False, 0, True))
            done = False
            continue
        obs, r, term, trunc, info = env.step(a)
        rows.append((obs, r, term, trunc, info["duration"], False))
        done = term or trunc
    return rows


@pytest.mark.parametrize(
    "preset,num_envs,num_threads,batch_size",
    [
        # With a planner every thread is a worker and recv only waits ...
        ("pusher-4obs-mp-sac", 1, None, 1),
        ("pusher-4obs-mp-sac", 3, 2, 1),
        ("pusher-4obs-mp-sac", 4, 2, 2),
        ("pusher-4obs-mp-sac", 3, 1, 3),
        # ... with direct steps only recv steps queued copies too.
        ("pusher-4obs-sac", 3, 2, 1),
        ("pusher-4obs-sac", 4, 2, 2),
        ("pusher-4obs-sac", 3, 1, 3),
    ],
)
def test_the_asynchronous_api_replays_each_single_env(
    preset: str, num_envs: int, num_threads: int | None, batch_size: int
) -> None:
    # Copies come back in the order they finish, each on its own trajectory.
    config = short_config(preset, 25)
    per_env = 30
    rng = np.random.default_rng(2)
    actions = rng.uniform(-1, 1, size=(num_envs, per_env, 4))
    vec = waymaker.vector(config, num_envs, num_threads, batch_size=batch_size)
    vec.async_reset(seed=7)
    sent = [0] * num_envs
    in_flight = set(range(num_envs))  # async_reset queued every first observation
    got: list[list[tuple]] = [[] for _ in range(num_envs)]
    while in_flight:
        # The last few results come back in a smaller batch.
        obs, rewards, terminated, truncated, info = vec.recv(min(batch_size, len(in_flight)))
        assert obs.shape == (len(info["env_id"]), 20) and obs.dtype == np.float32
        for k, i in enumerate(info["env_id"]):
            in_flight.remove(i)
            row = (obs[k], rewards[k], terminated[k], truncated[k])
            got[i].append((*row, info["duration"][k], info["autoreset"][k]))
        ids = [i for i in info["env_id"] if sent[i] < per_env]
        if ids:
            vec.send(np.stack([actions[i, sent[i]] for i in ids]), ids)
            for i in ids:
                sent[i] += 1
                in_flight.add(i)
    resets = 0
    for i in range(num_envs):
        expected = single_env_rows(config, 7 + i, actions[i])
        assert len(got[i]) == len(expected) == per_env + 1
        for g, e in zip(got[i], expected):
            np.testing.assert_array_equal(g[0], e[0])
            assert tuple(g[1:]) == pytest.approx(tuple(e[1:]))
        resets += sum(e[5] for e in expected)
    assert resets >= num_envs, "episodes of 25 env steps must end within 30 actions"


def test_the_asynchronous_api_refuses_what_it_cannot_do() -> None:
    vec = waymaker.vector("pusher-4obs-mp-sac", 2, batch_size=1)
    with pytest.raises(ValueError, match="async_reset"):
        vec.send(np.zeros((1, 4)), [0])
    with pytest.raises(ValueError, match="batch_size"):
        waymaker.vector("pusher-4obs-mp-sac", 2, batch_size=3)
    vec.async_reset(seed=0)
    with pytest.raises(ValueError, match="recv"):
        vec.step(np.zeros((2, 4)))
    obs, *_, info = vec.recv(2)
    assert sorted(info["env_id"]) == [0, 1]
    with pytest.raises(ValueError, match="batch_size"):
        vec.recv(1)  # nothing in flight: it would wait forever
    with pytest.raises(ValueError, match="env_id"):
        vec.send(np.zeros((1, 4)), [2])
    with pytest.raises(ValueError, match="shape"):
        vec.send(np.zeros((2, 4)), [0])
    vec.send(np.zeros((1, 4)), [0])
    with pytest.raises(ValueError, match="env_id: environment 0"):
        vec.send(np.zeros((1, 4)), [0])
    with pytest.raises(ValueError, match="recv"):
        vec.reset(seed=0)
    vec.recv(1)
    vec.reset(seed=0)  # nothing in flight: the lock-step API again


@pytest.mark.parametrize("reference", ["run_actions", "run_actions_lockstep"])
def test_the_rust_references_take_the_steps_of_the_vector_env(reference: str) -> None:
    # The benchmark's references: copy i runs column i of the actions, an
    # ended episode reset by the next row, as step does.
    config = short_config("pusher-4obs-mp-sac", 25)
    actions = np.random.default_rng(4).uniform(-1, 1, size=(30, 3, 4))
    vec = waymaker.vector(config, 3, 2)
    vec.reset(seed=5)
    expected = sum(int(vec.step(row)[4]["duration"].sum()) for row in actions)
    vec.reset(seed=5)
    run = getattr(vec.unwrapped._env, reference)
    steps, seconds = run(actions)
    assert steps == expected and seconds > 0
    with pytest.raises(ValueError, match="shape"):
        run(np.zeros((5, 2, 4)))
