"""Gymnasium environments on the exact inertial model (the extra ``[gym]``): what a reinforcement-learning user
imports. Importing this package registers them under Gymnasium's registry:

* ``ntrailer/BackIntoBay-v0`` -- back a steered tractor with any number of trailers into a bay
  (:class:`~ntrailer.gym.bay.BackIntoBayEnv`; ``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``
  gives :class:`~ntrailer.gym.vector.BackIntoBayVectorEnv`, which steps the whole batch in one call).

The task (observations, reward, termination) is :mod:`ntrailer.gym.task`, written once for both; the stepping
is :mod:`ntrailer.engines.stepping`.

Examples
--------
>>> import gymnasium
>>> import ntrailer.gym
>>> env = gymnasium.make("ntrailer/BackIntoBay-v0", preset="car-caravan")
>>> obs, info = env.reset(seed=3)
>>> obs.shape
(10,)
"""

from __future__ import annotations

import gymnasium

from .bay import BackIntoBayEnv
from .task import OUTCOMES, SUCCESS_DISTANCE, SUCCESS_HEADING, BayTask, Weights
from .vector import BackIntoBayVectorEnv

__all__ = ["BackIntoBayEnv", "BackIntoBayVectorEnv", "BayTask", "Weights", "OUTCOMES", "SUCCESS_DISTANCE",
           "SUCCESS_HEADING", "ENV_IDS"]

#: The environments this package registers, with their episode limits (steps of 0.1 s by default).
ENV_IDS = {"ntrailer/BackIntoBay-v0": 1000}

if "ntrailer/BackIntoBay-v0" not in gymnasium.registry:
    gymnasium.register(id="ntrailer/BackIntoBay-v0", entry_point="ntrailer.gym.bay:BackIntoBayEnv",
                       vector_entry_point="ntrailer.gym.vector:BackIntoBayVectorEnv",
                       max_episode_steps=ENV_IDS["ntrailer/BackIntoBay-v0"])
