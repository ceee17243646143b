"""The bay task that every ntrailer environment shares, written once for a batch of convoys (NumPy over a leading
axis): observations, footprints and collisions, the outcome of a step and its reward.

States are the engines' ``(s, delta, alpha_1..alpha_n, x, y, theta)`` of a steered tractor (spec §13): ``s`` the
front wheels' speed, ``delta`` the steering angle, ``(x, y, theta)`` B0's rear axle and heading. The geometry is
the model's (:func:`ntrailer.bodies.headings`, :func:`ntrailer.bodies.axles`: spec §11's hitch recursion) and
each body's footprint rectangle (spec §14) is tested against each obstacle polygon with shapely, exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..bodies import axles, footprint_corners, headings
from ..errors import field_error
from ..mechanics import steered_speeds
from ..plan.scenes import SCENES, Scene, scene as built_in_scene
from ..presets import PRESETS, preset as preset_vehicle
from ..vehicle import Vehicle

__all__ = ["BayTask", "Weights", "SUCCESS_DISTANCE", "SUCCESS_HEADING", "OUTCOMES", "task_vehicle"]

#: Success: the last axle within 15 cm and 0.1 rad of the goal (the truck backer-upper's criterion, as in
#: gym-truck-backerupper).
SUCCESS_DISTANCE, SUCCESS_HEADING = 0.15, 0.1
#: How a step can end an episode (``info["outcome"]``); "running" does not end it.
OUTCOMES = ("running", "success", "jackknife", "collision", "left_yard")


@dataclass(frozen=True)
class Weights:
    """The reward's terms, each of them reported in ``info["reward_terms"]``.

    Parameters
    ----------
    progress : float
        Per metre the last axle's distance to the goal shrinks (the distance counts ``heading`` m per rad of
        heading error).
    heading : float
        Metres of distance per radian of the last axle's heading error.
    time : float
        Per step (a cost: subtracted).
    success, jackknife, collision, left_yard : float
        Once, at the step that ends the episode so (success added, the others subtracted).

    Examples
    --------
    >>> Weights().success
    100.0
    """

    progress: float = 1.0
    heading: float = 1.0
    time: float = 0.01
    success: float = 100.0
    jackknife: float = 50.0
    collision: float = 50.0
    left_yard: float = 50.0


def _wrap(a):
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def task_vehicle(preset: str | None, n: int | None, vehicle: Vehicle | None) -> Vehicle:
    """The convoy of an environment: ``vehicle`` itself, or the preset (default ``"tractor-semitrailer"``),
    lengthened or shortened to ``n`` trailers where its trailers are all alike (the tugger train's carts; a single
    trailer, repeated: a road train).

    Parameters
    ----------
    preset : str, optional
        A key of :data:`ntrailer.presets.PRESETS`.
    n : int, optional
        Trailers (default: the preset's own).
    vehicle : Vehicle, optional
        Instead of a preset.

    Returns
    -------
    Vehicle

    Raises
    ------
    NTrailerError
        Both a preset and a vehicle; an unknown preset; an ``n`` a preset of unlike trailers cannot take; a
        vehicle without a steered front axle.

    Examples
    --------
    >>> task_vehicle("tugger-train", 2, None).n
    2
    """
    if vehicle is not None and (preset is not None or n is not None):
        raise field_error("vehicle", "given with preset or n", "either vehicle, or preset (and n)")
    if vehicle is None:
        name = "tractor-semitrailer" if preset is None else preset
        if not isinstance(name, str) or name not in PRESETS:
            raise field_error("preset", name, f"one of {sorted(PRESETS)}")
        vehicle = preset_vehicle(name)
        if n is not None and n != vehicle.n:
            if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 0 <= n <= 64:
                raise field_error("n", n, "an integer in [0, 64] (trailers)")
            rows = [(vehicle.mass[i], vehicle.inertia[i], vehicle.com[i], vehicle.drawbar[i - 1],
                     vehicle.hitch_offset[i - 1], tuple(vehicle.footprints[i])) for i in range(1, vehicle.n + 1)]
            if vehicle.n == 0 or len(set(rows)) != 1:
                raise field_error("n", n, f"{vehicle.n} for preset {name!r}, whose trailers differ (pass a "
                                  "Vehicle as `vehicle` for another convoy)")
            k = int(n)
            vehicle = vehicle.replace(mass=[vehicle.mass[0]] + [vehicle.mass[1]] * k,
                                      inertia=[vehicle.inertia[0]] + [vehicle.inertia[1]] * k,
                                      com=[vehicle.com[0]] + [vehicle.com[1]] * k,
                                      drawbar=[vehicle.drawbar[0]] * k, hitch_offset=[vehicle.hitch_offset[0]] * k,
                                      footprint=[tuple(vehicle.footprints[0])] + [tuple(vehicle.footprints[1])] * k)
    if not isinstance(vehicle, Vehicle):
        raise field_error("vehicle", type(vehicle).__name__, "a ntrailer.Vehicle")
    if not vehicle.steered:
        raise field_error("vehicle", "torque-steered (no wheelbase)", "a steered tractor (a wheelbase), as every preset")
    return vehicle


class BayTask:
    """One task -- a convoy, a scene, its yard and its reward -- evaluated for a batch of states.

    Parameters
    ----------
    vehicle : Vehicle
        A steered tractor with any trailers.
    scene : str or Scene
        A built-in scene's name (:data:`ntrailer.plan.scenes.SCENES`, sized from the vehicle; default
        ``"reverse-into-bay"``) or a :class:`~ntrailer.plan.scenes.Scene`.
    max_force : float, optional
        ``|F| <=`` this, N (default: the scene's ``max_force``, else half the total mass times 1 m/s^2).
    weights : Weights, optional
        The reward's terms.

    Raises
    ------
    NTrailerError
        An unknown scene, or a traction bound that is not a finite number > 0.

    Attributes
    ----------
    yard : (float, float, float, float)
        ``(x_min, x_max, y_min, y_max)``: the scene's obstacles, start and goal, padded by the convoy's length;
        B0's axle leaving it ends the episode.
    alpha_max : float
        The jack-knife limit ``pi/2 - margin`` (rad) that ends the episode.

    Examples
    --------
    >>> from ntrailer import presets
    >>> task = BayTask(presets.preset("tractor-semitrailer"))
    >>> task.obs_size, round(task.max_force)
    (10, 20000)
    """

    def __init__(self, vehicle: Vehicle, scene: str | Scene = "reverse-into-bay", *, max_force: float | None = None,
                 weights: Weights | None = None) -> None:
        if isinstance(scene, str):
            if scene not in SCENES:
                raise field_error("scene", scene, f"one of {sorted(SCENES)} or a ntrailer.plan.scenes.Scene")
            scene = built_in_scene(scene, vehicle)
        if not isinstance(scene, Scene):
            raise field_error("scene", type(scene).__name__, "a built-in scene's name or a Scene")
        self.vehicle, self.scene, self.n = vehicle, scene, vehicle.n
        self.weights = weights or Weights()
        force = max_force if max_force is not None else scene.limits.max_force
        self.max_force = float(0.5 * sum(vehicle.mass) if force is None else force)
        if not (math.isfinite(self.max_force) and self.max_force > 0):
            raise field_error("max_force", max_force, "a finite number > 0 (N)")
        self.alpha_max = 0.5 * math.pi - scene.limits.jackknife
        self.footprints = np.asarray(vehicle.footprints, dtype=float)
        self.goal = np.asarray(scene.goal, dtype=float)
        self.obstacles = [np.asarray(o, dtype=float) for o in scene.obstacles]
        self._obstacle_boxes = np.array([[o[:, 0].min(), o[:, 0].max(), o[:, 1].min(), o[:, 1].max()]
                                         for o in self.obstacles]).reshape(-1, 4)
        self.start = np.asarray(scene.start.vector(vehicle), dtype=float)[: vehicle.n + 5]  # the engines' state
        pts = [self.goal[None, :2], self.corners(self.start[None])[0].reshape(-1, 2), *self.obstacles]
        allp = np.concatenate(pts)
        pad = float(np.sum(self.footprints[:, :2]) + sum(vehicle.drawbar))
        self.yard = (allp[:, 0].min() - pad, allp[:, 0].max() + pad, allp[:, 1].min() - pad, allp[:, 1].max() + pad)
        self.obs_size = self.n + 9

    # -- geometry ------------------------------------------------------------------------------------------------
    def poses(self, Y: np.ndarray):
        """Every body's axle ``(x, y)`` and heading: arrays of shape ``(batch, n + 1)`` (spec §11's recursion)."""
        n = self.n
        h = headings(Y[:, n + 4], Y[:, 2 : 2 + n])
        ax, ay = axles(Y[:, n + 2], Y[:, n + 3], h, np.asarray(self.vehicle.drawbar),
                       hitch_offset=np.asarray(self.vehicle.hitch_offset))
        return ax, ay, h

    def corners(self, Y: np.ndarray, poses=None) -> np.ndarray:
        """Every body's footprint rectangle: shape ``(batch, n + 1, 4, 2)``, counter-clockwise (``poses``: those
        of :meth:`poses`, where the caller has them)."""
        ax, ay, h = self.poses(Y) if poses is None else poses
        return footprint_corners(self.footprints, ax, ay, h)

    def collisions(self, corners: np.ndarray) -> np.ndarray:
        """Whether any body's rectangle touches any obstacle, per state (exact: shapely, after a bounding-box
        filter that only skips pairs whose boxes do not overlap)."""
        out = np.zeros(corners.shape[0], dtype=bool)
        if not self.obstacles:
            return out
        import shapely

        c = [corners[:, :, i] for i in range(4)]  # four corners: elementwise, faster than a reduce over 4
        lo = np.minimum(np.minimum(c[0], c[1]), np.minimum(c[2], c[3]))  # (batch, body, 2)
        hi = np.maximum(np.maximum(c[0], c[1]), np.maximum(c[2], c[3]))
        ob = self._obstacle_boxes
        near = ((lo[..., None, 0] <= ob[:, 1]) & (hi[..., None, 0] >= ob[:, 0])
                & (lo[..., None, 1] <= ob[:, 3]) & (hi[..., None, 1] >= ob[:, 2]))  # (batch, body, obstacle)
        b, k, j = np.nonzero(near)
        if b.size:
            rects = shapely.polygons(corners[b, k])
            polys = np.array([shapely.Polygon(o) for o in self.obstacles], dtype=object)[j]
            hit = shapely.intersects(rects, polys)
            out[b[hit]] = True
        return out

    # -- what the agent sees -------------------------------------------------------------------------------------
    def observe(self, Y: np.ndarray, poses=None) -> np.ndarray:
        """``(x, y, theta, alpha_1..alpha_n, u, omega, delta, gx, gy, gheading)`` per state: B0's rear axle (m) and
        heading (rad), the shape (rad), B0's rear-axle speed (m/s) and yaw rate (rad/s), the steering angle (rad),
        and the goal in the last axle's frame (m, m, rad)."""
        n = self.n
        ax, ay, h = self.poses(Y) if poses is None else poses
        u, omega = steered_speeds(Y[:, 0], Y[:, 1], self.vehicle.wheelbase)
        dx, dy = self.goal[0] - ax[:, n], self.goal[1] - ay[:, n]
        c, s = np.cos(h[:, n]), np.sin(h[:, n])
        return np.column_stack([Y[:, n + 2], Y[:, n + 3], _wrap(Y[:, n + 4]), _wrap(Y[:, 2 : 2 + n]), u, omega,
                                Y[:, 1], c * dx + s * dy, -s * dx + c * dy, _wrap(self.goal[2] - h[:, n])])

    def distance(self, Y: np.ndarray, poses=None) -> np.ndarray:
        """The last axle's distance to the goal (m), counting ``weights.heading`` m per rad of heading error."""
        ax, ay, h = self.poses(Y) if poses is None else poses
        n = self.n
        return (np.hypot(ax[:, n] - self.goal[0], ay[:, n] - self.goal[1])
                + self.weights.heading * np.abs(_wrap(h[:, n] - self.goal[2])))

    def outcome(self, Y: np.ndarray, poses=None) -> np.ndarray:
        """Each state's :data:`~ntrailer.gym.task.OUTCOMES` index: success before collision before jack-knife before leaving the yard."""
        n = self.n
        poses = self.poses(Y) if poses is None else poses
        ax, ay, h = poses
        near = np.hypot(ax[:, n] - self.goal[0], ay[:, n] - self.goal[1]) <= SUCCESS_DISTANCE
        aligned = np.abs(_wrap(h[:, n] - self.goal[2])) <= SUCCESS_HEADING
        folded = np.any(np.abs(Y[:, 2 : 2 + n]) > self.alpha_max, axis=1)
        x0, x1, y0, y1 = self.yard
        out = ~((ax[:, 0] >= x0) & (ax[:, 0] <= x1) & (ay[:, 0] >= y0) & (ay[:, 0] <= y1))
        code = np.zeros(len(Y), dtype=int)
        code[out] = OUTCOMES.index("left_yard")
        code[folded] = OUTCOMES.index("jackknife")
        code[self.collisions(self.corners(Y, poses))] = OUTCOMES.index("collision")
        code[near & aligned] = OUTCOMES.index("success")
        return code

    def evaluate(self, Y: np.ndarray, before: np.ndarray):
        """What a step that ended at states ``Y`` gives, the geometry built once: ``(observations, outcome
        indices, distances, reward terms)``, from the distances ``before`` the step."""
        poses = self.poses(Y)
        code, after = self.outcome(Y, poses), self.distance(Y, poses)
        return self.observe(Y, poses), code, after, self.reward(before, after, code)

    def reward(self, before: np.ndarray, after: np.ndarray, code: np.ndarray) -> dict[str, np.ndarray]:
        """The reward's terms for steps from distances ``before`` to ``after`` ending with outcomes ``code``."""
        w = self.weights
        terms = {"progress": w.progress * (before - after), "time": np.full(len(code), -w.time)}
        for name in OUTCOMES[1:]:
            sign = 1.0 if name == "success" else -1.0
            terms[name] = np.where(code == OUTCOMES.index(name), sign * getattr(w, name), 0.0)
        return terms

    def starts(self, rng: np.random.Generator, count: int, spread) -> np.ndarray:
        """``count`` starting states: the scene's start, at rest, moved by uniform draws within ``spread`` =
        ``(dx, dy, dtheta)`` (m, m, rad) and redrawn (up to 100 times) where a body would touch an obstacle."""
        spread = np.asarray(spread, dtype=float)
        n = self.n
        Y = np.repeat(self.start[None], count, axis=0)
        todo = np.arange(count)
        for _ in range(100):
            draw = rng.uniform(-1.0, 1.0, size=(todo.size, 3)) * spread
            Y[todo, n + 2 : n + 5] = self.start[n + 2 : n + 5] + draw
            bad = self.collisions(self.corners(Y[todo]))
            todo = todo[bad]
            if not todo.size:
                return Y
        raise field_error("start_spread", spread.tolist(), "a spread that leaves room for a start clear of the obstacles")
