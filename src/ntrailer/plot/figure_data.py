"""What each figure draws, as frozen records (:class:`~ntrailer.records.Record`): the numbers tests check.

The source's figures (:mod:`ntrailer.plot.thesis`) and the degree maps (:mod:`ntrailer.plot.nonholonomy`)
return ``(figure, data)`` with ``data`` one of these. Records read as attributes and as mappings
(``data.level``, ``data["level"]``).

Examples
--------
>>> LineLimit(final_omega=0.0, final_alpha=1e-9, heading_limit=0.7)["heading_limit"]
0.7
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..records import Record

__all__ = ["Marked", "TorusPicture", "LineLimit", "Level", "CircleLevel", "InvariantCircles", "Orbit", "Cylinder",
           "Annulus", "Closing", "LimitPath", "LimitCircles", "DegreeMap"]


@dataclass(frozen=True, eq=False)
class Marked(Record):
    """An equilibrium marked on the torus (Fig. 3.2a), from :func:`ntrailer.analysis.equilibria`.

    Attributes
    ----------
    alpha, beta : float
        Its place on the torus (alpha_1, beta) [3.25].
    kind : str
        ``stable node``, ``unstable node`` or ``saddle``.
    sigma : tuple of int
        Its signs [3.30].

    Examples
    --------
    >>> Marked(0.0, 0.0, "stable node", (1, 1)).kind
    'stable node'
    """

    alpha: float
    beta: float
    kind: str
    sigma: tuple[int, ...]


@dataclass(frozen=True, eq=False)
class TorusPicture(Record):
    """What :func:`~ntrailer.plot.thesis.fig_3_2a` draws besides the field: the equilibria [3.28]–[3.30].

    Attributes
    ----------
    equilibria : tuple of Marked
        One per equilibrium on the energy level.

    Examples
    --------
    >>> len(TorusPicture((Marked(0.0, 0.0, "stable node", (1, 1)),)).equilibria)
    1
    """

    equilibria: tuple[Marked, ...]


@dataclass(frozen=True, eq=False)
class LineLimit(Record):
    """The end of :func:`~ntrailer.plot.thesis.fig_3_2b`'s run: B0 tends to a straight line.

    Attributes
    ----------
    final_omega, final_alpha : float
        The yaw rate and the shape angle at the end (both tend to 0).
    heading_limit : float
        B0's heading at the end.

    Examples
    --------
    >>> LineLimit(0.0, 0.0, 0.7).heading_limit
    0.7
    """

    final_omega: float
    final_alpha: float
    heading_limit: float


@dataclass(frozen=True, eq=False)
class Level(Record):
    """What :func:`~ntrailer.plot.thesis.fig_3_3` draws: ``f(alpha)`` meets the level of [3.41].

    Attributes
    ----------
    level : float
        ``ell^2 omega_0^2 / (2E - J0 omega_0^2)``.
    alpha_eq : list of float
        Where ``f`` meets it: the equilibria alpha^(1), alpha^(2).
    f_at_eq : list of float
        ``f`` there.

    Examples
    --------
    >>> Level(0.5, [0.8, 2.3], [0.5, 0.5]).alpha_eq
    [0.8, 2.3]
    """

    level: float
    alpha_eq: list[float]
    f_at_eq: list[float]


@dataclass(frozen=True, eq=False)
class CircleLevel(Record):
    """One invariant circle [3.37] of :func:`~ntrailer.plot.thesis.fig_3_5`.

    Attributes
    ----------
    E : float
        Its energy.
    max_u_sin_alpha : float
        The highest ``u sin alpha`` on it (it meets the line of equilibria ``u sin alpha = ell omega_0``
        only when ``E >= E_c``).
    alpha_eq : list of float, optional
        The equilibria on it (None below ``E_c``).

    Examples
    --------
    >>> CircleLevel(0.5, 0.9, None).alpha_eq is None
    True
    """

    E: float
    max_u_sin_alpha: float
    alpha_eq: list[float] | None


@dataclass(frozen=True, eq=False)
class InvariantCircles(Record):
    """What :func:`~ntrailer.plot.thesis.fig_3_5` draws: one circle below, at and above ``E_c``.

    Attributes
    ----------
    below, at, above : CircleLevel
        The circles of ``E = 0.8 E_c``, ``E_c`` and ``1.3 E_c``.

    Examples
    --------
    >>> c = CircleLevel(0.5, 0.9, None)
    >>> InvariantCircles(c, c, c).below.E
    0.5
    """

    below: CircleLevel
    at: CircleLevel
    above: CircleLevel


@dataclass(frozen=True, eq=False)
class Orbit(Record):
    """One orbit of :func:`~ntrailer.plot.thesis.fig_3_6` on the cylinder ``omega = omega_0``.

    Attributes
    ----------
    E : float
        Its energy.
    alpha_end : float
        The shape angle at the end of the run (unwrapped: it grows without bound when alpha turns round).

    Examples
    --------
    >>> Orbit(0.7, 13.2).alpha_end
    13.2
    """

    E: float
    alpha_end: float


@dataclass(frozen=True, eq=False)
class Cylinder(Record):
    """What :func:`~ntrailer.plot.thesis.fig_3_6` integrates: one orbit per regime with a flow.

    Attributes
    ----------
    periodic, asymptotic : Orbit
        The orbits of ``E = 0.8 E_c`` and ``1.3 E_c`` (the homoclinic level is drawn as its circle).

    Examples
    --------
    >>> Cylinder(Orbit(0.7, 13.2), Orbit(1.1, 0.8)).asymptotic.alpha_end
    0.8
    """

    periodic: Orbit
    asymptotic: Orbit


@dataclass(frozen=True, eq=False)
class Annulus(Record):
    """What :func:`~ntrailer.plot.thesis.fig_3_7a` draws: a quasi-periodic path and its annulus.

    Attributes
    ----------
    E : float
        The energy.
    motion : str
        The planar motion :func:`~ntrailer.analysis.one_trailer.one_trailer_analysis` finds.
    annulus : tuple of float
        Its inner and outer radii about the rotation centre.
    min_dist, max_dist : float
        The nearest and farthest the drawn path comes to the centre.

    Examples
    --------
    >>> Annulus(0.5, "quasi-periodic", (1.0, 2.0), 1.01, 1.99).annulus
    (1.0, 2.0)
    """

    E: float
    motion: str
    annulus: tuple[float, float]
    min_dist: float
    max_dist: float


@dataclass(frozen=True, eq=False)
class Closing(Record):
    """What :func:`~ntrailer.plot.thesis.fig_3_7b` draws: a path that closes after ``periods`` periods.

    Attributes
    ----------
    E : float
        The energy of rotation number ``p / q``.
    rotation_number : float
        Its rotation number.
    periods : int
        ``q``.
    closure, heading_closure, alpha_closure : float
        How far the position, B0's heading and the shape angle are from their start after ``q`` periods.

    Examples
    --------
    >>> Closing(0.5, 7 / 3, 3, 1e-12, 1e-13, 1e-13).periods
    3
    """

    E: float
    rotation_number: float
    periods: int
    closure: float
    heading_closure: float
    alpha_closure: float


@dataclass(frozen=True, eq=False)
class LimitPath(Record):
    """One path of :func:`~ntrailer.plot.thesis.fig_3_7c`, tending to its limit circle.

    Attributes
    ----------
    E : float
        Its energy (above ``E_c``).
    limit_radius : float
        ``ell / sin alpha^(1)``.
    alpha_limit, alpha_end : float
        alpha^(1) [3.41] and the shape angle at the end of the run.
    radius_spread : float
        The spread of the distance to the circle's centre over the run's last samples.

    Examples
    --------
    >>> LimitPath(1.2, 1.5, 0.7, 0.7, 1e-9).limit_radius
    1.5
    """

    E: float
    limit_radius: float
    alpha_limit: float
    alpha_end: float
    radius_spread: float


@dataclass(frozen=True, eq=False)
class LimitCircles(Record):
    """What :func:`~ntrailer.plot.thesis.fig_3_7c` draws.

    Attributes
    ----------
    paths : tuple of LimitPath
        The paths, one per energy.

    Examples
    --------
    >>> len(LimitCircles((LimitPath(1.2, 1.5, 0.7, 0.7, 1e-9),)).paths)
    1
    """

    paths: tuple[LimitPath, ...]


@dataclass(frozen=True, eq=False)
class DegreeMap(Record):
    """What :func:`~ntrailer.plot.nonholonomy.plot_degree_map` draws: the degree (spec §9) on a grid.

    Attributes
    ----------
    grid : numpy.ndarray
        The angles of both axes.
    degree : numpy.ndarray
        ``degree[j, i]`` at (alpha_1, alpha_2) = (grid[i], grid[j]).
    rest : list of float
        The other angles alpha_3..alpha_n.
    point : tuple of float, optional
        The configuration marked (alpha_1, alpha_2), if any.

    Examples
    --------
    >>> int(DegreeMap(np.zeros(2), np.full((2, 2), 4), [], None).degree.max())
    4
    """

    grid: np.ndarray
    degree: np.ndarray
    rest: list[float]
    point: tuple[float, float] | None = None
