"""The vehicle: immutable, validated parameters (spec §1, §11), presets, TOML load/save.

In the source's form a car B0 (mass ``M``, inertia ``J0`` about its centre of mass, which lies a
distance ``a`` ahead of its axle midpoint) tows ``n`` identical trailers (mass ``m``, inertia ``J``
about the axle midpoint, where each trailer's centre of mass is), each hitched to the axle midpoint
of the body in front by a massless rod of length ``ell``. In general (spec §11) every body has its
own mass, inertia and centre of mass, every trailer its own drawbar, and a hitch may sit behind
(or ahead of) the axle of the body in front.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Mapping

import numpy as np

from .errors import NTrailerError, field_error
from .parsing import element, integer, moderate, read_toml
from .units import UNIT_FREE, check_system

__all__ = [
    "Vehicle",
    "PARAMETERS",
    "chaplygin_sleigh",
    "one_trailer",
    "convoy",
    "BUILT_IN",
    "built_in",
    "MAX_N",
    "BODY_FIELDS",
    "STEERING_FIELDS",
    "DEFAULT_STEER_MAX",
    "DEFAULT_STEER_RATE_MAX",
]

#: The longest convoy accepted: beyond it even one saved sample of every body is a memory hazard.
MAX_N = 1_000_000

#: Order of the vehicle parameters wherever they travel as one vector (heyoka's ``par[i]``).
PARAMETERS = ("M", "J0", "a", "m", "J", "ell")

_MEANING = {
    "n": "number of trailers",
    "M": "mass of the car B0",
    "J0": "moment of inertia of B0 about its centre of mass",
    "a": "distance from B0's axle midpoint forward to its centre of mass",
    "m": "mass of each trailer",
    "J": "moment of inertia of each trailer about its axle midpoint",
    "ell": "rod length",
}


def _count(n: Any) -> int:
    if isinstance(n, float) and n.is_integer():
        raise field_error("n", n, "an integer >= 0 (number of trailers)", "Write it without a decimal point.")
    n = integer("n", n, 0, "an integer >= 0 (number of trailers)")
    if n > MAX_N:
        raise field_error("n", n, f"at most {MAX_N:,} (number of trailers)")
    return int(n)


def _real(name: str, value: Any) -> float:
    return moderate(name, value, f"a finite real number ({_MEANING[name]})", lower=name in ("M", "m", "ell"))


#: The per-body fields of the general form (spec §11): lists over B0..Bn or over hitches 1..n.
BODY_FIELDS = ("mass", "inertia", "com", "drawbar", "hitch_offset")

_BODY_MEANING = {
    "mass": ("mass of each body B0..Bn", "> 0"),
    "inertia": ("moment of inertia of each body about its own centre of mass", ">= 0"),
    "com": ("distance from each body's axle midpoint forward to its centre of mass", "any real"),
    "drawbar": ("length from each trailer's axle forward to its hitch, l_1..l_n", "> 0"),
    "hitch_offset": ("distance of each hitch behind the axle of the body in front, b_1..b_n", "any real"),
}


#: A steered tractor's fields (spec §13); absent (None), B0 is the source's torque-steered sleigh.
STEERING_FIELDS = ("wheelbase", "steer_max", "steer_rate_max")

#: The steering lock and rate a steered tractor gets when none is given: 0.73 rad (42 degrees) and
#: 0.8 rad / time, the limits of the car-like tractor of Ljungqvist et al., J. Field Robotics 36 (2019).
DEFAULT_STEER_MAX = 0.73
DEFAULT_STEER_RATE_MAX = 0.8

_STEERING_MEANING = {
    "wheelbase": "distance from B0's rear axle forward to its steered front axle, L",
    "steer_max": "the steering lock: the largest |steering angle|, in rad, below pi/2",
    "steer_rate_max": "the largest |steering rate|, in rad per unit time",
}


def _steering(wheelbase: Any, steer_max: Any, steer_rate_max: Any) -> tuple:
    """The checked steering fields: all None (a torque-steered B0) or a wheelbase with its limits."""
    if wheelbase is None:
        given = [k for k, v in (("steer_max", steer_max), ("steer_rate_max", steer_rate_max)) if v is not None]
        if given:
            raise NTrailerError(f"`{given[0]}` needs `wheelbase` (a steered front axle): without it B0 is steered by a "
                                "yaw torque and has no steering angle", field=given[0], allowed="with wheelbase")
        return None, None, None
    L = moderate("wheelbase", wheelbase, f"a finite real number ({_STEERING_MEANING['wheelbase']})")
    if not L > 0:
        raise field_error("wheelbase", L, f"> 0 ({_STEERING_MEANING['wheelbase']})")
    dmax = DEFAULT_STEER_MAX if steer_max is None else moderate("steer_max", steer_max)
    if not 0 < dmax < np.pi / 2:
        raise field_error("steer_max", dmax, f"in (0, pi/2) = (0, {np.pi / 2:.6g}) ({_STEERING_MEANING['steer_max']})")
    rmax = DEFAULT_STEER_RATE_MAX if steer_rate_max is None else moderate("steer_rate_max", steer_rate_max)
    if not rmax > 0:
        raise field_error("steer_rate_max", rmax, f"> 0 ({_STEERING_MEANING['steer_rate_max']})")
    return L, dmax, rmax


def _body_list(name: str, values: Any, length: int) -> tuple[float, ...]:
    meaning, rule = _BODY_MEANING[name]
    if (isinstance(values, (str, bytes, Mapping, set, frozenset)) or not hasattr(values, "__iter__")
            or (isinstance(values, np.ndarray) and values.ndim != 1)):  # a set has no order; a 0-d array no entries
        # (each entry is checked below, by name: a nested list is refused as `mass[0]`, not by numpy's shape error)
        raise field_error(name, values, f"a list of {length} real numbers ({meaning})")
    values = list(values)
    if len(values) != length:
        raise field_error(name, values, f"a list of {length} real numbers ({meaning}; "
                          f"{'n + 1' if name in ('mass', 'inertia', 'com') else 'n'} entries)")
    out = []
    for i, v in enumerate(values):
        label = element(name, i)
        v = moderate(label, v, f"a finite real number ({meaning})", lower=name in ("mass", "drawbar"))
        if (rule == "> 0" and not v > 0) or (rule == ">= 0" and not v >= 0):
            raise NTrailerError(f"`{label}` = {v!r}: must be {rule} ({meaning})", field=label, value=v, allowed=rule)
        out.append(v)
    return tuple(out)


FOOTPRINT_MEANING = ("each body's rectangle around its axle midpoint: [front, rear, width], how far it reaches ahead "
                     "of and behind its axle and how wide it is (spec §14's f_i, r_i, w_i)")


def _footprint(values: Any, bodies: int) -> tuple[tuple[float, float, float], ...] | None:
    """``None``, or ``bodies`` rectangles ``(front, rear, width)``: front + rear > 0, width > 0."""
    if values is None:
        return None
    if (isinstance(values, (str, bytes, Mapping, set, frozenset)) or not hasattr(values, "__iter__")
            or np.ndim(values) != 2 or np.shape(values) != (bodies, 3)):
        raise field_error("footprint", values if np.size(values) < 50 else f"an array of shape {np.shape(values)}",
                          f"{bodies} rows [front, rear, width], one per body B0..Bn ({FOOTPRINT_MEANING})")
    out = []
    for k, row in enumerate(values):
        front, rear, width = (moderate(f"footprint[{k}][{j}]", x, f"a finite real number ({what})", lower=False)
                              for j, (x, what) in enumerate(zip(row, ("front", "rear", "width"))))
        if not front + rear > 0:
            raise NTrailerError(f"`footprint[{k}]` = [{front!r}, {rear!r}, {width!r}]: front + rear must be > 0 "
                                "(the body's length)", field=f"footprint[{k}]", value=[front, rear, width],
                                allowed="front + rear > 0")
        if not width > 0:
            raise NTrailerError(f"`footprint[{k}][2]` = {width!r}: the width must be > 0", field=f"footprint[{k}][2]",
                                value=width, allowed="> 0")
        out.append((front, rear, width))
    return tuple(out)


@dataclass(frozen=True, init=False)
class Vehicle:
    """An articulated convoy: a car B0 towing ``n`` trailers (spec §1, §11). Immutable, validated.

    Two equivalent ways to describe it:

    * **the source's form** (spec §1): ``Vehicle(n, M, J0, a, m, J, ell)`` -- identical trailers
      hitched at the axle midpoint of the body in front, each trailer's centre of mass on its axle;
    * **per body** (spec §11): ``Vehicle(mass=[m_0..m_n], inertia=[J_0..J_n], com=[a_0..a_n],
      drawbar=[l_1..l_n], hitch_offset=[b_1..b_n])``; ``com`` and ``hitch_offset`` default to 0.

    The source's form means ``mass = [M, m, ...]``, ``inertia = [J0, J, ...]``, ``com = [a, 0, ...]``,
    ``drawbar = [ell, ...]``, ``hitch_offset = [0, ...]``. Mixing the two forms is an error. Messages
    (and sweeps) name entries by body: ``mass[2]`` is B2's, ``drawbar[1]`` and ``hitch_offset[1]``
    belong to hitch 1 (the first entries of their lists).

    Parameters
    ----------
    n : int
        Number of trailers, ``n >= 0`` (``n = 0`` is the Chaplygin sleigh).
    M : float
        Mass of the car B0, ``> 0``.
    J0 : float
        Moment of inertia of B0 about its centre of mass, ``>= 0``.
    a : float
        Signed distance from B0's axle midpoint forward to its centre of mass [2.3]; any sign.
        ``J0 + M a**2`` must be ``> 0``.
    m : float
        Mass of each trailer, ``> 0`` when ``n >= 1``.
    J : float
        Moment of inertia of each trailer about its axle midpoint, ``>= 0``.
    ell : float
        Rod length [2.1], ``> 0``.
    mass, inertia, com : sequence of float, keyword only
        Per body B0..Bn (``n + 1`` entries): mass ``> 0``, moment of inertia about the body's own
        centre of mass ``>= 0``, and the centre of mass's distance ahead of the axle midpoint.
    drawbar, hitch_offset : sequence of float, keyword only
        Per hitch 1..n (``n`` entries): ``l_i > 0`` from B_i's axle forward to its hitch, and
        ``b_i``, the hitch this far behind B_(i-1)'s axle (0: on the axle; < 0: ahead of it).
    wheelbase : float, keyword only, optional
        ``L > 0``: B0 is a car-like tractor whose front axle, ``L`` ahead of its rear axle, is steered
        (spec §13); its inputs are then the steering angle (or rate) and traction. Absent: the source's
        B0, turned by a yaw torque.
    steer_max, steer_rate_max : float, keyword only, optional
        With a wheelbase: the steering lock (rad, in (0, pi/2); default ``DEFAULT_STEER_MAX`` = 0.73)
        and the steering rate limit (rad / time; default ``DEFAULT_STEER_RATE_MAX`` = 0.8).
    footprint : sequence of (front, rear, width), keyword only, optional
        Each body's rectangle around its axle midpoint (``n + 1`` rows): how far it reaches ahead of and
        behind its axle, and its width (spec §14). The planner keeps it off obstacles, and the drawings,
        animations and the explorer draw it. Absent: from the drawings' geometry (:attr:`footprints`).
        It does not enter the dynamics.
    units : {"unit-free", "SI"}, keyword only
        The unit system the numbers are in (:mod:`ntrailer.units`): ``"SI"`` (kg, m, s; every preset) makes
        figures, text, JSON and NetCDF say m, m/s, N, J and s. Default unit-free. It does not enter the dynamics
        (nor equality).
    preset : str, keyword only, optional
        The preset's name (:func:`ntrailer.presets.preset` sets it; a Trajectory records it). Any change
        through :meth:`replace` drops it.

    Raises
    ------
    NTrailerError
        A value out of range (the message names the field and body: ``mass[2] = -1.0: must be > 0``),
        lists of the wrong length, or both forms at once.

    Examples
    --------
    >>> v = Vehicle(n=2, M=1.0, J0=0.5, a=0.3, m=0.5, J=0.1, ell=1.0)
    >>> round(v.I0, 12), v.mass, v.is_source
    (0.59, (1.0, 0.5, 0.5), True)
    >>> Vehicle(n=1, M=1.0, J0=0.5, a=0.0, m=0.5, J=0.1, ell=-1.0)
    Traceback (most recent call last):
    ...
    ntrailer.errors.NTrailerError: `ell` must be > 0 (rod length); got -1.0
    >>> w = Vehicle(mass=[2, 1], inertia=[0.5, 0.2], drawbar=[1.5], hitch_offset=[0.3])
    >>> w.n, w.is_source, w.source_failure()
    (1, False, 'hitch_offset[1] = 0.3')
    """

    mass: tuple[float, ...]
    inertia: tuple[float, ...]
    com: tuple[float, ...]
    drawbar: tuple[float, ...]
    hitch_offset: tuple[float, ...]
    #: for ``n = 0`` in the source's form, its (unused) ``m, J, ell``, kept so that it round-trips
    _spare: tuple[float, float, float] = field(default=(1.0, 0.0, 1.0), compare=False, repr=False)
    #: a steered tractor (spec §13): the wheelbase L and the steering limits; None: torque-steered B0
    wheelbase: float | None = None
    steer_max: float | None = None
    steer_rate_max: float | None = None
    #: each body's rectangle (front, rear, width) as given; None: from the drawings' geometry (see ``footprints``)
    footprint: tuple[tuple[float, float, float], ...] | None = None
    #: the unit system of the numbers (labels only: not in the dynamics, nor in equality)
    units: str = field(default=UNIT_FREE, compare=False)
    #: the preset this vehicle is, by name (labels only)
    preset: str | None = field(default=None, compare=False)

    def __init__(self, n: Any = None, M: Any = None, J0: Any = None, a: Any = None, m: Any = None,
                 J: Any = None, ell: Any = None, *, mass: Any = None, inertia: Any = None, com: Any = None,
                 drawbar: Any = None, hitch_offset: Any = None, wheelbase: Any = None, steer_max: Any = None,
                 steer_rate_max: Any = None, footprint: Any = None, units: Any = UNIT_FREE,
                 preset: Any = None) -> None:
        for name, value in zip(STEERING_FIELDS, _steering(wheelbase, steer_max, steer_rate_max)):
            object.__setattr__(self, name, value)
        source = {k: v for k, v in zip(("M", "J0", "a", "m", "J", "ell"), (M, J0, a, m, J, ell)) if v is not None}
        general = {k: v for k, v in zip(BODY_FIELDS, (mass, inertia, com, drawbar, hitch_offset)) if v is not None}
        if source and general:
            raise NTrailerError(
                f"a vehicle is given either in the source's form (n, M, J0, a, m, J, ell) or per body "
                f"({', '.join(BODY_FIELDS)}), not both; got {sorted(source)} and {sorted(general)}",
                field=sorted(general)[0], value=general[sorted(general)[0]], allowed="one form")
        if general:
            self._init_general(n, general)
        else:
            self._init_source(n, source)
        object.__setattr__(self, "footprint", _footprint(footprint, self.n + 1))
        object.__setattr__(self, "units", check_system(units))
        if preset is not None and not isinstance(preset, str):
            raise field_error("preset", preset, "a preset's name (a string) or none")
        object.__setattr__(self, "preset", preset)

    def _init_source(self, n: Any, given: dict) -> None:
        missing = [k for k in PARAMETERS if k not in given]
        if n is None or missing:
            raise NTrailerError(f"missing vehicle field(s) {(['n'] if n is None else []) + missing}; the source's "
                                f"form needs {['n', *PARAMETERS]}", field=(["n"] + missing)[0])
        n = _count(n)
        v = {name: _real(name, given[name]) for name in PARAMETERS}
        if v["M"] <= 0:
            raise field_error("M", v["M"], "> 0 (mass of the car B0)")
        if n >= 1 and v["m"] <= 0:
            raise field_error("m", v["m"], "> 0 when n >= 1 (mass of each trailer)")
        if v["J0"] < 0:
            raise field_error("J0", v["J0"], ">= 0 (moment of inertia of B0)")
        if v["J"] < 0:
            raise field_error("J", v["J"], ">= 0 (moment of inertia of each trailer)")
        if v["ell"] <= 0:
            raise field_error("ell", v["ell"], "> 0 (rod length)")
        if not v["J0"] + v["M"] * v["a"] ** 2 > 0:
            raise NTrailerError(
                f"`J0 + M*a**2` must be > 0 (B0's inertia about its axle midpoint); got "
                f"J0={v['J0']!r}, M={v['M']!r}, a={v['a']!r}", field="J0", value=v["J0"], allowed="J0 + M*a**2 > 0")
        self._set((v["M"], *[v["m"]] * n), (v["J0"], *[v["J"]] * n), (v["a"], *[0.0] * n), (v["ell"],) * n,
                  (0.0,) * n, (v["m"], v["J"], v["ell"]))

    def _init_general(self, n: Any, given: dict) -> None:
        for name in ("mass", "inertia"):
            if name not in given:
                raise NTrailerError(f"missing vehicle field `{name}` (the per-body form needs mass, inertia and, "
                                    "with trailers, drawbar)", field=name)
        raw = given["mass"]
        if (isinstance(raw, (str, bytes, Mapping, set, frozenset)) or not hasattr(raw, "__len__")
                or (isinstance(raw, np.ndarray) and raw.ndim != 1) or len(raw) == 0):
            raise field_error("mass", raw, "a list of n + 1 >= 1 masses (B0..Bn)")  # each entry: _body_list
        count = len(raw) - 1
        if n is not None and _count(n) != count:
            raise field_error("n", n, f"{count}, the number of trailers that `mass` lists ({count + 1} bodies)")
        _count(count)
        if count and "drawbar" not in given:
            raise NTrailerError("missing vehicle field `drawbar` (l_1..l_n, one per trailer)", field="drawbar")
        mass = _body_list("mass", given["mass"], count + 1)
        inertia = _body_list("inertia", given["inertia"], count + 1)
        com = _body_list("com", given.get("com", [0.0] * (count + 1)), count + 1)
        drawbar = _body_list("drawbar", given.get("drawbar", []), count)
        hitch = _body_list("hitch_offset", given.get("hitch_offset", [0.0] * count), count)
        if not inertia[0] + mass[0] * com[0] ** 2 > 0:
            raise NTrailerError(f"`inertia[0] + mass[0]*com[0]**2` must be > 0 (B0's inertia about its axle "
                                f"midpoint); got inertia[0]={inertia[0]!r}, mass[0]={mass[0]!r}, com[0]={com[0]!r}",
                                field="inertia[0]", value=inertia[0], allowed="inertia[0] + mass[0]*com[0]**2 > 0")
        self._set(mass, inertia, com, drawbar, hitch, (1.0, 0.0, 1.0))

    def _set(self, mass, inertia, com, drawbar, hitch, spare) -> None:
        for name, value in zip((*BODY_FIELDS, "_spare"), (mass, inertia, com, drawbar, hitch, spare)):
            object.__setattr__(self, name, tuple(float(x) for x in value))

    # -- the source's form ----------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of trailers."""
        return len(self.mass) - 1

    @property
    def M(self) -> float:
        """Mass of the car B0 (``mass[0]``)."""
        return self.mass[0]

    @property
    def J0(self) -> float:
        """B0's moment of inertia about its centre of mass (``inertia[0]``)."""
        return self.inertia[0]

    @property
    def a(self) -> float:
        """Distance from B0's axle midpoint forward to its centre of mass (``com[0]``) [2.3]."""
        return self.com[0]

    def _trailer(self, index: int, name: str) -> float:
        if self.n == 0:
            return self._spare[index]
        self.require_source(f"`{name}` (one value for every trailer)")
        return (self.mass, self.inertia, self.drawbar)[index][-1]

    @property
    def m(self) -> float:
        """Mass of each trailer (the source's form only)."""
        return self._trailer(0, "m")

    @property
    def J(self) -> float:
        """Moment of inertia of each trailer about its axle midpoint (the source's form only)."""
        return self._trailer(1, "J")

    @property
    def ell(self) -> float:
        """Rod length (the source's form only)."""
        return self._trailer(2, "ell")

    def source_failure(self) -> str | None:
        """``None`` for a vehicle of the source's form; else the first per-body value that breaks it,
        e.g. ``"hitch_offset[1] = 0.3"`` or ``"mass[2] = 0.8 (mass[1] = 1.0)"``."""
        return self._source_failure

    @cached_property
    def _source_failure(self) -> str | None:
        # once per vehicle (it is immutable): ensembles ask it of every trajectory's vehicle, several times
        if self.wheelbase is not None:
            return f"wheelbase = {self.wheelbase!r}"
        return self._bodies_failure

    @cached_property
    def _bodies_failure(self) -> str | None:
        for i in range(1, self.n + 1):
            if self.hitch_offset[i - 1] != 0:
                return f"hitch_offset[{i}] = {self.hitch_offset[i - 1]!r}"
            if self.com[i] != 0:
                return f"com[{i}] = {self.com[i]!r}"
        for name, trailers in (("mass", self.mass[1:]), ("inertia", self.inertia[1:]), ("drawbar", self.drawbar)):
            for k, v in enumerate(trailers[1:], start=2):  # every trailer like the first
                if v != trailers[0]:
                    return f"{name}[{k}] = {v!r} ({name}[1] = {trailers[0]!r})"
        return None

    @property
    def is_source(self) -> bool:
        """Whether the vehicle is of the source's form (identical on-axle trailers, centres of mass on
        the axles): the theory of spec §4–§9 applies."""
        return self.source_failure() is None

    @property
    def steered(self) -> bool:
        """Whether B0 has a steered front axle (``wheelbase`` given, spec §13)."""
        return self.wheelbase is not None

    def steering_dict(self) -> dict[str, float]:
        """``{"wheelbase", "steer_max", "steer_rate_max"}`` of a steered tractor; ``{}`` otherwise."""
        return {k: getattr(self, k) for k in STEERING_FIELDS} if self.steered else {}

    @property
    def footprints(self) -> np.ndarray:
        """Each body's rectangle ``(front, rear, width)`` around its axle midpoint, shape ``(n + 1, 3)``: the
        ``footprint`` given, else from the drawings' geometry.

        The default: a body reaches ``0.45 s`` (B0; a steered tractor: past its front axle) or ``0.3 s`` ahead of
        its axle plus its centre of mass's lead, ``0.25 s`` behind it plus the hitch behind it, and is ``0.44 s``
        wide, ``s`` the mean drawbar (spec §14's ``f_i``, ``r_i``, ``w_i``). The planner, the drawings, the
        animation and the explorer all use this one.

        Examples
        --------
        >>> convoy(1).footprints.round(3).tolist()
        [[0.85, 0.25, 0.44], [0.3, 0.25, 0.44]]
        """
        if self.footprint is not None:
            return np.array(self.footprint, dtype=float)
        n = self.n
        ell = float(np.mean(self.drawbar)) if n else 1.0
        out = []
        for k in range(n + 1):
            a = self.com[k]
            front = (0.45 * ell if k == 0 else 0.3 * ell) + max(a, 0.0)
            if k == 0 and self.steered:
                front = max(front, self.wheelbase + 0.25 * ell)
            back = 0.25 * ell + max(-a, 0.0) + (max(self.hitch_offset[k], 0.0) if k < n else 0.0)
            out.append((front, back, 0.44 * ell))
        return np.array(out)

    def footprint_dict(self) -> dict[str, Any]:
        """``{"footprint": [[front, rear, width], ...]}`` when one was given; ``{}`` otherwise."""
        return {"footprint": [list(r) for r in self.footprint]} if self.footprint is not None else {}

    @property
    def on_axle(self) -> bool:
        """Every hitch at the axle midpoint of the body in front (``hitch_offset`` all 0)."""
        return not any(self.hitch_offset)

    def require_source(self, what: str) -> None:
        """Raise, naming ``what`` and the value that breaks it, unless the vehicle is of the source's form."""
        failure = self.source_failure()
        if failure is not None:
            name = failure.split(" ")[0]
            raise NTrailerError(f"{what} needs the source's vehicle (identical trailers hitched on the axle, "
                                f"centres of mass on the axles): {failure}", field=name,
                                value=failure, allowed="the source's form")

    # -- derived quantities -------------------------------------------------------------------
    @property
    def I0(self) -> float:
        """``J0 + M a**2``: B0's moment of inertia about its axle midpoint ([3.1], [3.17])."""
        return self.J0 + self.M * self.a**2

    @cached_property
    def source_params(self) -> np.ndarray:
        """The source's six parameters ``(M, J0, a, m, J, ell)`` as one float vector (the order of
        :data:`~ntrailer.vehicle.PARAMETERS`): what the source's field [3.1] takes. The general field (spec §11)
        takes :func:`ntrailer.mechanics.parameters` (5n + 3 values). Computed once per vehicle, read-only."""
        out = np.array([self.M, self.J0, self.a, self.m, self.J, self.ell], dtype=float)
        out.flags.writeable = False
        return out

    def replace(self, **changes: Any) -> "Vehicle":
        """A copy with some fields changed (validated again), in the form the changes use."""
        source = {"n", *PARAMETERS}
        units = changes.pop("units", self.units)
        given_fp = "footprint" in changes
        fp = changes.pop("footprint", self.footprint)
        steering = {k: changes.pop(k) for k in STEERING_FIELDS if k in changes}
        steer = {**self.steering_dict(), **steering}
        if "wheelbase" in steering and steering["wheelbase"] is None:  # back to a torque-steered B0
            steer = {}
        if fp is not None and not given_fp:  # another number of bodies: the kept rectangles no longer fit
            mass = changes.get("mass")
            bodies = (int(changes["n"]) + 1 if isinstance(changes.get("n"), (int, np.integer)) else
                      len(mass) if mass is not None and np.ndim(mass) == 1 else self.n + 1)
            fp = fp if bodies == self.n + 1 else None
        if set(changes) <= source and self._bodies_of_source_form():
            return Vehicle(**{**self._source_dict(), **changes, **steer}, footprint=fp, units=units)
        unknown = set(changes) - set(BODY_FIELDS)
        if unknown:
            raise NTrailerError(f"unknown vehicle field(s) {sorted(unknown)}; allowed: {['n', *PARAMETERS]} "
                                f"(source's form) or {list(BODY_FIELDS)} and {list(STEERING_FIELDS)}")
        return Vehicle(**{**self._body_lists(), **changes, **steer}, footprint=fp, units=units)

    def labelled(self, *, preset: str | None = None) -> "Vehicle":
        """The same vehicle named as preset ``preset`` (what :func:`ntrailer.presets.preset` returns)."""
        out = Vehicle.__new__(Vehicle)
        out.__dict__.update(self.__dict__)  # the same numbers (cached values included)
        if preset is not None and not isinstance(preset, str):
            raise field_error("preset", preset, "a preset's name (a string) or none")
        object.__setattr__(out, "preset", preset)
        return out

    def _bodies_of_source_form(self) -> bool:
        """Whether the bodies (steering aside) are of the source's form: ``replace`` keeps that form."""
        return self._bodies_failure is None

    def _source_dict(self) -> dict[str, Any]:
        return {"n": self.n, "M": self.M, "J0": self.J0, "a": self.a, "m": self._spare[0] if self.n == 0 else self.mass[1],
                "J": self._spare[1] if self.n == 0 else self.inertia[1],
                "ell": self._spare[2] if self.n == 0 else self.drawbar[0]}

    def _body_lists(self) -> dict[str, Any]:
        return {name: list(getattr(self, name)) for name in BODY_FIELDS}

    # -- serialisation ------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """TOML's ``[vehicle]`` table: ``{"n", "M", ...}`` in the source's form when the vehicle has
        it, else the per-body lists (:meth:`to_body_dict`)."""
        if self.is_source:
            return {"n": self.n, "M": self.M, "J0": self.J0, "a": self.a, "m": self.m, "J": self.J, "ell": self.ell,
                    **self.footprint_dict(), **self.units_dict()}
        return self.to_body_dict()

    def units_dict(self) -> dict[str, str]:
        """``{"units": "SI"}`` for an SI vehicle, ``{}`` for a unit-free one (the default, not written)."""
        return {} if self.units == UNIT_FREE else {"units": self.units}

    def to_body_dict(self) -> dict[str, Any]:
        """``{"mass": [...], "inertia": [...], "com": [...], "drawbar": [...], "hitch_offset": [...]}``, and a
        steered tractor's ``wheelbase``, ``steer_max`` and ``steer_rate_max``, a given ``footprint`` and an SI
        vehicle's ``units``."""
        return {**self._body_lists(), **self.steering_dict(), **self.footprint_dict(), **self.units_dict()}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, where: str = "vehicle") -> "Vehicle":
        """Build from a mapping in either form; unknown, missing or mixed keys are errors that name them."""
        allowed = ["n", *PARAMETERS, *BODY_FIELDS, *STEERING_FIELDS, "footprint", "units"]
        unknown = [k for k in data if k not in allowed]
        if unknown:
            raise NTrailerError(f"unknown key(s) {unknown} in [{where}]; allowed keys: {['n', *PARAMETERS]} "
                                f"(the source's form) or {['n', *BODY_FIELDS]} (per body)", field=unknown[0])
        if not any(k in data for k in BODY_FIELDS):
            missing = [k for k in ["n", *PARAMETERS] if k not in data]
            if missing:
                raise NTrailerError(f"missing key(s) {missing} in [{where}]; required keys: {['n', *PARAMETERS]} "
                                    f"(or the per-body lists {list(BODY_FIELDS)})", field=missing[0])
        return cls(**dict(data))

    @classmethod
    def from_toml(cls, path: str | os.PathLike[str]) -> "Vehicle":
        """Read a TOML file holding a ``[vehicle]`` table (or the bare keys)."""
        data = read_toml(path, "vehicle")
        return cls.from_dict(data.get("vehicle", data))


# -- presets (DESIGN.md rule 2: canonical models, shared by tests, docs and the CLI) -----------
def chaplygin_sleigh(*, M: float = 1.0, J0: float = 0.5, a: float = 0.5) -> Vehicle:
    """The Chaplygin sleigh: the car alone, ``n = 0``, [3.1] with no trailer (closed form in the tests; with
    ``a = 0`` it is the source's worked example [1.9]–[1.12]).

    Parameters
    ----------
    M, J0, a
        Mass, moment of inertia about the centre of mass, and the distance from the axle forward to the
        centre of mass.

    Returns
    -------
    Vehicle

    Examples
    --------
    >>> chaplygin_sleigh(a=0.3).n
    0
    """
    return Vehicle(n=0, M=M, J0=J0, a=a, m=1.0, J=0.0, ell=1.0)


def one_trailer(*, M: float = 1.0, J0: float = 0.5, a: float = 0.0, m: float = 1.0,
                J: float = 0.2, ell: float = 1.0) -> Vehicle:
    """A one-trailer vehicle; ``a = 0`` by default, the case of spec §8 (J < m ell**2 [3.35]).

    Parameters
    ----------
    M, J0, a
        B0's mass, moment of inertia about its centre of mass, and the distance from its axle forward to
        its centre of mass.
    m, J, ell
        Each trailer's mass, moment of inertia about its axle, and rod length.

    Returns
    -------
    Vehicle

    Examples
    --------
    >>> one_trailer().a, one_trailer(a=0.5).n
    (0.0, 1)
    """
    return Vehicle(n=1, M=M, J0=J0, a=a, m=m, J=J, ell=ell)


def convoy(n: int, *, M: float = 2.0, J0: float = 0.6, a: float = 0.4, m: float = 1.0,
           J: float = 0.2, ell: float = 1.0) -> Vehicle:
    """A car towing ``n`` trailers (spec §1), with parameters of order one and ``a > 0``.

    Parameters
    ----------
    n : int
        The number of trailers (>= 0).
    M, J0, a
        B0's mass, moment of inertia about its centre of mass, and the distance from its axle forward to
        its centre of mass.
    m, J, ell
        Each trailer's mass, moment of inertia about its axle, and rod length.

    Returns
    -------
    Vehicle

    Examples
    --------
    >>> convoy(3).source_params.tolist()
    [2.0, 0.6, 0.4, 1.0, 0.2, 1.0]
    """
    return Vehicle(n=n, M=M, J0=J0, a=a, m=m, J=J, ell=ell)


#: The canonical vehicles, by name (unit-free; the real ones in SI are :func:`ntrailer.presets.preset`): the
#: built-in defaults of the CLI, the scenario files and the explorer, and the tests' fixtures. ``demo`` is what
#: ``make demo`` and ``ntrailer simulate`` run; ``circles`` the a = 0 convoy of ``ntrailer circles``; ``one-trailer``
#: the case of spec §8.
BUILT_IN: dict[str, Vehicle] = {
    "demo": convoy(3),
    "circles": convoy(3, a=0.0),
    "one-trailer": one_trailer(),
    "sleigh": chaplygin_sleigh(),
}


def built_in(name: str) -> Vehicle:
    """The canonical vehicle called ``name`` (:data:`BUILT_IN`).

    Parameters
    ----------
    name : {"demo", "circles", "one-trailer", "sleigh"}
        A key of :data:`BUILT_IN`.

    Returns
    -------
    Vehicle

    Raises
    ------
    NTrailerError
        An unknown name.

    Examples
    --------
    >>> built_in("circles").a
    0.0
    """
    if not isinstance(name, str) or name not in BUILT_IN:
        raise field_error("vehicle", name, f"one of {sorted(BUILT_IN)}")
    return BUILT_IN[name]


#: Names renamed for one release: the canonical vehicles were ``PRESETS`` / ``preset()``, the same words as the
#: real vehicles' :func:`ntrailer.presets.preset` with another kind of value.
_RENAMED = {"PRESETS": "BUILT_IN", "preset": "built_in"}


def __getattr__(name: str) -> Any:
    if name in _RENAMED:
        warnings.warn(f"ntrailer.vehicle.{name} is now ntrailer.vehicle.{_RENAMED[name]} (ntrailer.presets.preset is "
                      "the real vehicles'); the old name goes in the next release", DeprecationWarning, stacklevel=2)
        return globals()[_RENAMED[name]]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
