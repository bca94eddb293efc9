"""waymaker: motion-planner-augmented action spaces as Gymnasium environments.

The policy outputs a joint-space displacement; a large one becomes the goal
of a collision-free motion plan that is executed step by step and returned
as one semi-MDP transition of duration ``info["duration"]`` (Yamada et al.,
*Motion Planner Augmented Action Spaces for Reinforcement Learning*). The
environments are built from the same TOML experiment configs that
``waymaker train`` reads, by the same Rust code.

>>> import waymaker
>>> env = waymaker.make("pusher-4obs-mp-sac")
>>> obs, info = env.reset(seed=0)
>>> obs.shape
(20,)
"""

from waymaker._waymaker import preset_names, preset_text
from waymaker.env import WaymakerEnv, make
from waymaker.registration import ENV_IDS, register_envs
from waymaker.vector import WaymakerVectorEnv, vector

register_envs()

__all__ = [
    "ENV_IDS",
    "WaymakerEnv",
    "WaymakerVectorEnv",
    "make",
    "preset_names",
    "preset_text",
    "register_envs",
    "vector",
]
