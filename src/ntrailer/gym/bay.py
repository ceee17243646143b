"""``ntrailer/BackIntoBay-v0``: back a convoy on the exact inertial model into a bay (one environment).

The truck backer-upper (Nguyen & Widrow 1989) on the model of spec §11 and §13 instead of a kinematic one: the
agent sets the traction and the steering rate of a steered tractor with any number of trailers; the convoy moves
under its own inertia (heyoka, :class:`ntrailer.engines.stepping.Stepper`) for ``dt`` seconds with both held.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from ..drive import hold_steering
from ..engines.stepping import Stepper
from ..errors import field_error
from ..parsing import real
from .render import Renderer
from .task import OUTCOMES, BayTask, Weights, task_vehicle

__all__ = ["BackIntoBayEnv", "spaces_of", "DEFAULT_SPREAD"]

#: The default spread of the seeded starts around the scene's: (m along x, m along y, rad of heading).
DEFAULT_SPREAD = (2.0, 0.5, 0.1)


def spaces_of(task: BayTask) -> tuple[spaces.Box, spaces.Box]:
    """The observation and action spaces of one environment of ``task``.

    Parameters
    ----------
    task : ntrailer.gym.task.BayTask

    Returns
    -------
    observation_space, action_space : gymnasium.spaces.Box
        Observations as :meth:`ntrailer.gym.task.BayTask.observe` lists them (angles within [-pi, pi], the steering angle within
        the lock); actions ``(F, deltadot)``: traction within ``+-max_force`` N and steering rate within the
        vehicle's ``+-steer_rate_max`` rad/s.

    Examples
    --------
    >>> from ntrailer import presets
    >>> obs, act = spaces_of(BayTask(presets.preset("car-caravan")))
    >>> obs.shape, act.high.round(3).tolist()
    ((10,), [1450.0, 1.0])
    """
    v, n = task.vehicle, task.n
    inf, pi = np.inf, np.pi
    low = np.array([-inf, -inf, -pi, *([-pi] * n), -inf, -inf, -v.steer_max, -inf, -inf, -pi])
    obs = spaces.Box(low=low, high=-low, dtype=np.float64)
    high = np.array([task.max_force, v.steer_rate_max])
    return obs, spaces.Box(low=-high, high=high, dtype=np.float64)


class BackIntoBayEnv(gymnasium.Env):
    """Back the convoy's last body into the scene's bay (a Gymnasium environment).

    Parameters
    ----------
    preset : str, optional
        A preset of :data:`ntrailer.presets.PRESETS` (default ``"tractor-semitrailer"``).
    n : int, optional
        Trailers, for a preset whose trailers are alike (the tugger train); default the preset's own.
    vehicle : Vehicle, optional
        Any convoy with a steered tractor, instead of a preset.
    scene : str or Scene
        Default ``"reverse-into-bay"`` (sized from the vehicle); any built-in scene or a Scene.
    dt : float
        Seconds each action is held (default 0.1: a 10 Hz agent).
    start_spread : (float, float, float)
        Uniform spread of the seeded starts about the scene's (:data:`~ntrailer.gym.bay.DEFAULT_SPREAD`).
    max_force : float, optional
        The traction bound, N (default: the scene's, else half the total mass times 1 m/s^2).
    weights : Weights, optional
        The reward's terms.
    render_mode : {None, "rgb_array"}
    tol : float, optional
        heyoka's tolerance (default 1e-12).

    Raises
    ------
    NTrailerError
        A bad preset, ``n``, vehicle or scene (:func:`~ntrailer.gym.task.task_vehicle`, :class:`~ntrailer.gym.task.BayTask`), a ``dt``
        outside (0, 10], a bad ``start_spread`` or ``render_mode``; at a step, an action that is not two finite
        numbers.

    Notes
    -----
    Each step returns ``info`` with ``outcome`` (one of :data:`ntrailer.gym.task.OUTCOMES`), ``reward_terms``
    (the reward's parts: progress, time, success, jackknife, collision, left_yard), ``distance`` (m) and ``time``
    (s). An episode terminates on success, a jack-knife, a collision or leaving the yard (checked at the end of
    each step); it is truncated by the registration's ``max_episode_steps``.

    Examples
    --------
    >>> env = BackIntoBayEnv(preset="car-caravan")
    >>> obs, info = env.reset(seed=1)
    >>> obs2, reward, terminated, truncated, info = env.step(np.array([-500.0, 0.0]))
    >>> bool(obs2[env.task.n + 3] < 0), info["outcome"]          # reversing: u < 0
    (True, 'running')
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, preset: str | None = None, n: int | None = None, *, vehicle: Any = None,
                 scene: Any = "reverse-into-bay", dt: float = 0.1, start_spread=DEFAULT_SPREAD,
                 max_force: float | None = None, weights: Weights | None = None, render_mode: str | None = None,
                 tol: float | None = None) -> None:
        self.task = BayTask(task_vehicle(preset, n, vehicle), scene, max_force=max_force, weights=weights)
        self.dt = real("dt", dt)
        if not 0 < self.dt <= 10:
            raise field_error("dt", dt, "in (0, 10] seconds")
        self.start_spread = tuple(real(f"start_spread[{i}]", s) for i, s in enumerate(start_spread))
        if len(self.start_spread) != 3 or min(self.start_spread) < 0:
            raise field_error("start_spread", start_spread, "three numbers >= 0: (m, m, rad)")
        if render_mode not in (None, "rgb_array"):
            raise field_error("render_mode", render_mode, "None or 'rgb_array'")
        self.render_mode = render_mode
        self.observation_space, self.action_space = spaces_of(self.task)
        self.stepper = Stepper(self.task.vehicle, tol)
        self.state = self.task.start.copy()
        self.time = 0.0
        self._renderer: Renderer | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode: the scene's start moved by a seeded draw within ``start_spread``, at rest.

        Parameters
        ----------
        seed : int, optional
            Seeds the draws (this episode's and the following ones').
        options : dict, optional
            Not used.

        Returns
        -------
        observation : numpy.ndarray
        info : dict
            ``distance`` (m) and ``time`` (s).
        """
        super().reset(seed=seed)
        self.state = self.task.starts(self.np_random, 1, self.start_spread)[0]
        self.time = 0.0
        distance = float(self.task.distance(self.state[None])[0])
        return self.task.observe(self.state[None])[0], {"distance": distance, "time": 0.0}

    def step(self, action):
        """Hold ``action`` for ``dt`` seconds on the exact model.

        Parameters
        ----------
        action : array_like, shape (2,)
            Traction ``F`` (N, clipped to ``+-max_force``) and steering rate (rad/s, clipped to the vehicle's
            rate limit, and cut so that the angle stops at the lock).

        Returns
        -------
        observation : numpy.ndarray
        reward : float
            The sum of ``info["reward_terms"]``.
        terminated : bool
            Success, a jack-knife, a collision or leaving the yard.
        truncated : bool
            Always False here (the registration's episode limit truncates).
        info : dict
            ``outcome``, ``reward_terms``, ``distance`` (m), ``time`` (s).

        Raises
        ------
        NTrailerError
            An action that is not two finite numbers.
        """
        a = np.asarray(action, dtype=float).reshape(-1)
        if a.shape != (2,) or not np.all(np.isfinite(a)):
            raise field_error("action", np.asarray(action).tolist(), "two finite numbers: (F in N, steering rate in rad/s)")
        task, v = self.task, self.task.vehicle
        force = float(np.clip(a[0], -task.max_force, task.max_force))
        rate = float(hold_steering(v, self.state[1], a[1], self.dt))
        before = task.distance(self.state[None])  # from the state itself, so a state set by hand counts
        y = self.stepper.step(self.state, force, rate, self.dt)
        y[1] = float(np.clip(y[1], -v.steer_max, v.steer_max))  # rounding at the lock stays on it
        self.state, self.time = y, self.time + self.dt
        obs, code, after, terms = task.evaluate(y[None], before)
        code = int(code[0])
        terms = {k: float(t[0]) for k, t in terms.items()}
        info = {"outcome": OUTCOMES[code], "reward_terms": terms, "distance": float(after[0]), "time": self.time}
        return obs[0], float(sum(terms.values())), code != 0, False, info

    def render(self):
        """The frame of the current state (``render_mode="rgb_array"``), or None.

        Returns
        -------
        numpy.ndarray or None
            ``(480, 640, 3)`` uint8.
        """
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = Renderer(self.task)
        return self._renderer.draw(self.state, self.time)

    def close(self):
        """Let the figure go."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
