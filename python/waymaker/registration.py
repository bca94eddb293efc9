"""Gymnasium ids for the shipped tasks, with and without the planner."""

from __future__ import annotations

import gymnasium as gym

#: ``gymnasium.make`` id -> the preset whose environment it builds.
#: ``...MotionPlanner-v0`` is the planner-augmented action space of the
#: paper; ``-v0`` the plain direct action space of the SAC baseline;
#: ``...Large-v0`` the large direct action range without a planner.
ENV_IDS: dict[str, str] = {
    "waymaker/Reacher4ObsMotionPlanner-v0": "reacher-4obs-mp-sac",
    "waymaker/Reacher4Obs-v0": "reacher-4obs-sac",
    "waymaker/Pusher2ObsMotionPlanner-v0": "pusher-2obs-mp-sac",
    "waymaker/Pusher2Obs-v0": "pusher-2obs-sac",
    "waymaker/Pusher4ObsMotionPlanner-v0": "pusher-4obs-mp-sac",
    "waymaker/Pusher4Obs-v0": "pusher-4obs-sac",
    "waymaker/Pusher4ObsLarge-v0": "pusher-4obs-sac-large",
}


def register_envs() -> None:
    """Registers :data:`ENV_IDS` with Gymnasium (idempotent)."""
    for env_id, preset in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point="waymaker.env:WaymakerEnv",
                kwargs={"config": preset},
                # The task's horizon ends episodes (``truncated``); planner
                # actions take several env steps, so a step-count limit
                # here would cut episodes at the wrong time.
                max_episode_steps=None,
                disable_env_checker=True,
            )
