"""Motion primitives of the kinematic model (spec §15): B0 on arcs of a few curvatures, forward and in reverse,
the trailers' response integrated exactly from any shape.

B0's arcs are fixed per vehicle geometry; the trailers' motion along them depends on the shape a node starts from,
so each node's primitives are integrated together, one lane each, by the compiled batch integrator
:mod:`ntrailer.engines.arc_batch` (compiled once per process for ``n`` and the number of primitives)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...bodies import axles, headings
from ...engines.arc_batch import arc_batch
from ...errors import field_error
from ...model import model
from ...vehicle import Vehicle

__all__ = ["Primitives", "primitives", "Expander", "turning_radius", "body_poses"]


@dataclass(frozen=True)
class Primitives:
    """B0's arcs: each primitive's curvature and direction, the arc length it covers and where it is sampled.

    Parameters
    ----------
    kappa, direction : array, shape (P,)
        B0's curvature (1 / length) and direction (``+1`` forward, ``-1`` reverse).
    step : float
        B0's arc length per primitive.
    sigma : array, shape (S,)
        The arc lengths (from 0 to ``step``) where each primitive is sampled.

    Examples
    --------
    >>> p = Primitives(np.array([0.0]), np.array([1.0]), 1.0, np.array([0.0, 1.0]))
    >>> p.step
    1.0
    """

    kappa: np.ndarray
    direction: np.ndarray
    step: float
    sigma: np.ndarray


def turning_radius(vehicle: Vehicle, lock_share: float = 0.9, steer_reserve: float = 0.0) -> float:
    """B0's tightest turn the search uses: ``L / tan(share x steer_max)`` for a steered tractor (``share`` the lock's
    part it may use, less the plan's steering reserve), two mean drawbars (one without trailers) for a torque-steered
    B0, which has no lock.

    Parameters
    ----------
    vehicle : Vehicle
    lock_share : float
        The share of the steering lock the search's arcs use (the rest is the optimiser's room).
    steer_reserve : float
        The plan's reserve (:class:`ntrailer.plan.limits.Limits`).

    Returns
    -------
    float

    Examples
    --------
    >>> from ntrailer import presets
    >>> truck = presets.preset("tractor-semitrailer")   # L = 3.7 m, steer_max = 0.7 rad
    >>> bool(np.isclose(turning_radius(truck, lock_share=1.0), 3.7 / math.tan(0.7)))
    True
    """
    return model(vehicle).turning_radius(lock_share * (1 - steer_reserve))


def primitives(radius: float, step: float, spacing: float, *, curvatures: int = 5,
               direction: str | None = None) -> Primitives:
    """``curvatures`` arcs from ``-1 / radius`` to ``1 / radius`` (straight among them when odd), each forward and in
    reverse (or only one way), ``step`` long, sampled every ``spacing`` or closer.

    Parameters
    ----------
    radius, step, spacing : float
    curvatures : int
        Arcs per direction (at least 2).
    direction : {None, "forward", "reverse"}

    Returns
    -------
    Primitives

    Raises
    ------
    NTrailerError
        Fewer than 2 curvatures.

    Examples
    --------
    >>> p = primitives(5.0, 1.0, 0.25, curvatures=3)
    >>> p.kappa.tolist(), p.direction.tolist(), len(p.sigma)
    ([-0.2, 0.0, 0.2, -0.2, 0.0, 0.2], [1.0, 1.0, 1.0, -1.0, -1.0, -1.0], 5)
    """
    if int(curvatures) < 2:
        raise field_error("curvatures", curvatures, "at least 2 arcs per direction")
    k = np.linspace(-1.0 / radius, 1.0 / radius, int(curvatures))
    dirs = {"forward": [1.0], "reverse": [-1.0]}.get(direction or "", [1.0, -1.0])
    kappa = np.concatenate([k for _ in dirs])
    d = np.concatenate([np.full(len(k), s) for s in dirs])
    samples = max(2, int(math.ceil(step / spacing)))
    return Primitives(kappa=kappa, direction=d, step=float(step), sigma=np.linspace(0.0, step, samples + 1))


def body_poses(vehicle: Vehicle, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every body's axle and heading from kinematic states ``z = (x, y, theta_0, alpha...)`` (spec §11's geometry,
    :mod:`ntrailer.bodies`).

    Parameters
    ----------
    vehicle : Vehicle
    z : array, shape (..., n + 3)

    Returns
    -------
    ax, ay, heading : arrays, shape (..., n + 1)

    Examples
    --------
    >>> from ntrailer import convoy
    >>> ax, ay, h = body_poses(convoy(1), np.array([0.0, 0.0, 0.0, 0.0]))
    >>> ax.round(12).tolist(), h.tolist()
    ([0.0, -1.0], [0.0, 0.0])
    """
    z = np.asarray(z, float)
    h = headings(z[..., 2], z[..., 3:])
    ax, ay = axles(z[..., 0], z[..., 1], h, np.asarray(vehicle.drawbar, float),
                   hitch_offset=np.asarray(vehicle.hitch_offset, float))
    return ax, ay, h


class Expander:
    """A node's children: every primitive from its state, integrated, checked against the jack-knife limit, the
    region and every obstacle at every instant (:meth:`ntrailer.plan.search.world.World.sweep`).

    Parameters
    ----------
    vehicle : Vehicle
    prims : Primitives
    world : World
    alpha_max : float
        The jack-knife limit ``pi/2 - margin`` (rad).
    kappa_max : float, optional
        B0's tightest curvature (its lock), which a run steered by feedback (:meth:`steer`) is held within.

    Examples
    --------
    >>> from ntrailer import convoy
    >>> from ntrailer.plan.search.world import World
    >>> v = convoy(1)
    >>> ex = Expander(v, primitives(2.0, 0.5, 0.25), World([], v.footprints, (-9, -9, 9, 9), 0.25), 1.3)
    >>> Z, ok = ex.expand(np.zeros(4))
    >>> Z.shape, bool(ok.all())      # 10 arcs, 3 samples each, all free in an empty world
    ((10, 3, 4), True)
    """

    def __init__(self, vehicle: Vehicle, prims: Primitives, world, alpha_max: float,
                 kappa_max: float = math.inf) -> None:
        self.vehicle, self.prims, self.world, self.alpha_max = vehicle, prims, world, float(alpha_max)
        self.kappa_max = float(kappa_max)
        self.arcs = arc_batch(vehicle, len(prims.kappa))
        self.single = self.steered = None

    def valid(self, Z: np.ndarray) -> np.ndarray:
        """Whether each run of samples ``Z`` (groups, samples, n + 3) keeps the shape, the region and the walls."""
        ok = np.all(np.abs(Z[..., 3:]) <= self.alpha_max, axis=(1, 2)) if self.vehicle.n else np.ones(len(Z), bool)
        ax, ay, h = body_poses(self.vehicle, Z)
        ok &= np.all(self.world.inside(ax[..., 0], ay[..., 0]), axis=1)
        ok &= np.all(np.isfinite(Z), axis=(1, 2))
        if ok.any():
            hit = np.zeros(len(Z), bool)
            hit[ok] = self.world.sweep(ax[ok], ay[ok], h[ok])
            ok &= ~hit
        return ok

    def expand(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Every primitive from ``z``: its samples (P, S, n + 3) and whether it is free (P,)."""
        P = len(self.prims.kappa)
        Z = self.arcs.run(np.repeat(np.asarray(z, float)[None], P, 0), self.prims.direction, self.prims.kappa,
                          self.prims.sigma)
        return Z, self.valid(Z)

    def steer(self, z: np.ndarray, direction: float, length: float, spacing: float, gain: np.ndarray,
              line: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """B0 ``length`` along its path from ``z`` steered by the feedback ``(gain, line)``
        (:func:`ntrailer.plan.search.approach.line_lane`), its curvature held within the lock: the samples,
        shape (S, n + 3), and B0's arc length at each."""
        if not math.isfinite(self.kappa_max):
            raise ValueError("a run steered by feedback needs B0's lock (kappa_max)")
        if self.steered is None:
            self.steered = arc_batch(self.vehicle, 1, feedback=True)
        sigma = np.linspace(0.0, length, max(2, int(math.ceil(length / spacing))) + 1)
        Z = self.steered.run(np.asarray(z, float)[None], np.array([direction]), np.zeros(1), sigma,
                             np.asarray(gain, float)[None], np.asarray(line, float)[None], self.kappa_max)[0]
        return Z, sigma

    def follow(self, z: np.ndarray, pieces, spacing: float) -> np.ndarray:
        """B0 along ``pieces`` ``(direction, kappa, length)`` from ``z`` (a Reeds-Shepp path): the samples, shape
        (S, n + 3)."""
        if self.single is None:
            self.single = arc_batch(self.vehicle, 1)
        out = [np.asarray(z, float)[None]]
        for d, k, length in pieces:
            if length <= 0:
                continue
            sigma = np.linspace(0.0, length, max(2, int(math.ceil(length / spacing))) + 1)
            Z = self.single.run(out[-1][-1][None], np.array([d]), np.array([k]), sigma)[0]
            out.append(Z[1:])
        return np.concatenate(out)
