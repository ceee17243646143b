"""The batched ``ntrailer/BackIntoBay-v0``: ``num_envs`` convoys stepped in one call (JAX + diffrax,
:class:`ntrailer.engines.stepping.BatchStepper`), for ``gymnasium.make_vec(..., vectorization_mode=
"vector_entry_point")``. The task, its observations and its rewards are the single environment's
(:class:`ntrailer.gym.task.BayTask`), evaluated over the batch."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..drive import hold_steering
from ..engines.stepping import BatchStepper
from ..errors import field_error
from ..parsing import integer, real
from .bay import DEFAULT_SPREAD, spaces_of
from .render import Renderer
from .task import BayTask, Weights, task_vehicle

__all__ = ["BackIntoBayVectorEnv"]


class BackIntoBayVectorEnv(VectorEnv):
    """``num_envs`` copies of :class:`~ntrailer.gym.bay.BackIntoBayEnv`, stepped together.

    Parameters
    ----------
    num_envs : int
        Copies (1 to 1,000,000).
    preset, n, vehicle, scene, dt, start_spread, max_force, weights
        As for :class:`~ntrailer.gym.bay.BackIntoBayEnv`.
    max_episode_steps : int
        Steps before an episode is truncated (default 1000: 100 s at 10 Hz).
    tol : float
        The batch integrator's tolerance (default 1e-9).
    render_mode : {None, "rgb_array"}
        Draws the first copy.

    Raises
    ------
    NTrailerError
        As for :class:`~ntrailer.gym.bay.BackIntoBayEnv`, and a ``num_envs`` outside [1, 1000000]; at a step,
        actions that are not ``(num_envs, 2)`` finite numbers.

    Notes
    -----
    An episode that ends is reset on the next step (Gymnasium's ``NEXT_STEP`` autoreset): that step ignores its
    action and returns the new start with reward 0. ``infos`` holds arrays: ``outcome`` (indices of
    :data:`ntrailer.gym.task.OUTCOMES`), ``distance`` (m), ``time`` (s) and the reward's terms.

    Examples
    --------
    >>> envs = BackIntoBayVectorEnv(4, preset="car-caravan")
    >>> obs, info = envs.reset(seed=0)
    >>> obs, rewards, terminated, truncated, info = envs.step(np.tile([-500.0, 0.0], (4, 1)))
    >>> obs.shape, terminated.tolist()
    ((4, 10), [False, False, False, False])
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 16, preset: str | None = None, n: int | None = None, *, vehicle: Any = None,
                 scene: Any = "reverse-into-bay", dt: float = 0.1, start_spread=DEFAULT_SPREAD,
                 max_force: float | None = None, weights: Weights | None = None, max_episode_steps: int = 1000,
                 tol: float = 1e-9, render_mode: str | None = None) -> None:
        self.num_envs = integer("num_envs", num_envs, 1, "an integer in [1, 1000000]")
        if self.num_envs > 1_000_000:
            raise field_error("num_envs", num_envs, "an integer in [1, 1000000]")
        self.task = BayTask(task_vehicle(preset, n, vehicle), scene, max_force=max_force, weights=weights)
        self.dt = real("dt", dt)
        if not 0 < self.dt <= 10:
            raise field_error("dt", dt, "in (0, 10] seconds")
        self.start_spread = tuple(float(s) for s in start_spread)
        if len(self.start_spread) != 3 or min(self.start_spread) < 0:
            raise field_error("start_spread", start_spread, "three numbers >= 0: (m, m, rad)")
        self.max_episode_steps = integer("max_episode_steps", max_episode_steps, 1, "an integer >= 1")
        if render_mode not in (None, "rgb_array"):
            raise field_error("render_mode", render_mode, "None or 'rgb_array'")
        self.render_mode = render_mode
        self.single_observation_space, self.single_action_space = spaces_of(self.task)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.stepper = BatchStepper(self.task.vehicle, tol)
        self.states = np.repeat(self.task.start[None], self.num_envs, axis=0)
        self.times = np.zeros(self.num_envs)
        self.steps = np.zeros(self.num_envs, dtype=int)
        self._ended = np.zeros(self.num_envs, dtype=bool)
        self._renderer: Renderer | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start every copy's episode (seeded draws about the scene's start, at rest).

        Parameters
        ----------
        seed : int, optional
        options : dict, optional
            Not used.

        Returns
        -------
        observations : numpy.ndarray, shape (num_envs, n + 9)
        infos : dict
            ``distance`` (m) and ``time`` (s), arrays.
        """
        super().reset(seed=seed)
        self.states = self.task.starts(self.np_random, self.num_envs, self.start_spread)
        self.times[:] = 0.0
        self.steps[:] = 0
        self._ended[:] = False
        return self.task.observe(self.states), {"distance": self.task.distance(self.states), "time": self.times.copy()}

    def step(self, actions):
        """Hold each copy's action for ``dt`` seconds; copies that ended at the last step start again instead.

        Parameters
        ----------
        actions : array_like, shape (num_envs, 2)
            Traction (N) and steering rate (rad/s) per copy.

        Returns
        -------
        observations, rewards, terminated, truncated : numpy.ndarray
        infos : dict
            Arrays: ``outcome``, ``distance``, ``time`` and the reward's terms.

        Raises
        ------
        NTrailerError
            Actions of the wrong shape or not finite.
        """
        A = np.asarray(actions, dtype=float)
        if A.shape != (self.num_envs, 2) or not np.all(np.isfinite(A)):
            raise field_error("actions", A.shape, f"({self.num_envs}, 2) finite numbers: (F in N, steering rate in rad/s)")
        task, v = self.task, self.task.vehicle
        force = np.clip(A[:, 0], -task.max_force, task.max_force)
        rate = hold_steering(v, self.states[:, 1], A[:, 1], self.dt)
        before = task.distance(self.states)  # from the states themselves, so states set by hand count
        Y = self.stepper.step(self.states, force, rate, self.dt)
        Y[:, 1] = np.clip(Y[:, 1], -v.steer_max, v.steer_max)
        self.times += self.dt
        self.steps += 1
        obs, code, after, terms = task.evaluate(Y, before)
        rewards = sum(terms.values())
        terminated = code != 0
        truncated = ~terminated & (self.steps >= self.max_episode_steps)
        # NEXT_STEP autoreset: the copies that ended last step start again now, reward 0, not ended
        again = self._ended
        if again.any():
            k = int(again.sum())
            Y[again] = task.starts(self.np_random, k, self.start_spread)
            after[again] = task.distance(Y[again])
            obs[again] = task.observe(Y[again])
            self.times[again], self.steps[again] = 0.0, 0
            rewards[again], terminated[again], truncated[again], code[again] = 0.0, False, False, 0
            for t in terms.values():
                t[again] = 0.0
        self.states = Y
        self._ended = terminated | truncated
        infos = {"outcome": code, "distance": after.copy(), "time": self.times.copy(), **terms}
        return obs, rewards, terminated, truncated, infos

    def render(self):
        """The first copy's frame (``render_mode="rgb_array"``), or None.

        Returns
        -------
        numpy.ndarray or None
        """
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = Renderer(self.task)
        return self._renderer.draw(self.states[0], float(self.times[0]))

    def close_extras(self, **kwargs):
        """Let the figure go."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

