"""The driving world as a gymnasium environment, and the map-based MPPI expert.

``airl.sim.TrackEnv`` is registered as ``airl/Track-v0``:

>>> import gymnasium as gym
>>> import airl.sim
>>> env = gym.make("airl/Track-v0", track="B")
"""

import gymnasium

from airl.sim.env import TrackEnv
from airl.sim.expert import MapExpert, expert_config, expert_costs

__all__ = ["MapExpert", "TrackEnv", "expert_config", "expert_costs"]

if "airl/Track-v0" not in gymnasium.registry:
    gymnasium.register(id="airl/Track-v0", entry_point="airl.sim.env:TrackEnv", max_episode_steps=50 * 300)
