"""heyoka's systems and compiled integrators: the source's field and the general one, built once, cached.

What the single runs (:mod:`ntrailer.engines.heyoka_engine`) and the batches and events
(:mod:`ntrailer.engines.heyoka_batch`) share. The field is :func:`ntrailer.dynamics.field_expressions` with the vehicle parameters as runtime
parameters ``par[0..5]``, so every vehicle with the same ``n`` shares one compiled integrator.
Integrators are cached per ``(n, tol)`` in memory and, pickled with their compiled code, on disk
(``$NTRAILER_CACHE`` or ``~/.cache/ntrailer``; signed and owner-only, :mod:`ntrailer.engines.cache`), so a new
process does not compile again.
"""

from __future__ import annotations

import copy
import hashlib
import time

import numpy as np

from .. import dynamics, mechanics
from ..applied import COASTING, drag_force_arrays
from .packing import (LIVE_SLOTS, SIGNAL_SLOTS, field_inputs, input_count, input_layout, input_parameters,
                      signal_parameters)
from ..errors import NTrailerError
from ..vehicle import Vehicle
from .base import uses_source_field
from .cache import cache_dir, load as load_cached, store as store_cached

__all__ = ["build_integrator", "build_general", "general_system", "GeneralSystem", "cache_dir", "system", "auto_mode",
           "default_code", "code_for", "CODES", "COMPACT_MODE_N", "GENERAL_COMPACT_MODE_N", "QUICK_N",
           "GENERAL_QUICK_N", "QUICK_RUN", "SOURCES"]

#: Above this many trailers heyoka's compact mode is used: compile time grows slowly with n.
COMPACT_MODE_N = 3
#: ... and for the general field, whose expressions are larger: a first compile of the n = 3 truck of
#: examples/truck.toml (forces on) takes 13 s in full mode and 1.8 s in compact mode.
GENERAL_COMPACT_MODE_N = 1

#: heyoka's code for one integrator: compact mode, unrolled code optimised by LLVM (the fastest steps, the longest
#: first compile), and unrolled code without LLVM's optimisation passes ("unrolled-O0"). Measured here for n = 10
#: (``benchmarks/bench_general.py`` (f), (g); t = 1000, tol 1e-10): the off-axle convoy with forces compiles in 1.2 s
#: unrolled-O0, 4.8 s compact, 36 s unrolled, and runs 0.14 s, 0.15 s, 0.07 s; coasting 0.014 s, 0.037 s, 0.003 s.
CODES = {"compact": {"compact_mode": True}, "unrolled": {"compact_mode": False},
         "unrolled-O0": {"compact_mode": False, "opt_level": 0}}
#: Up to this many trailers unrolled-O0 code compiles faster than compact code and steps at least as fast: the
#: source's field (n = 100: 2.9 s against 12 s to compile, 0.18 s against 0.29 s to run) ...
QUICK_N = 100
#: ... and the general field (n = 45 with forces: 4.7 s against 22 s, 4.2 s against 5.2 s for t = 300). Above it
#: unrolled-O0 code still compiles 3x faster but steps up to 2.5x slower (n = 60: 8.7 s against 30 s to compile,
#: 1.65 s against 0.66 s for t = 300), so it is chosen for runs up to QUICK_RUN time units and compact code after.
GENERAL_QUICK_N = 45
QUICK_RUN = 3000.0

_MEMORY: dict[tuple[int, float], object] = {}
#: Where this process's integrators came from: counts of "memory", "disk" and "compiled".
SOURCES = {"memory": 0, "disk": 0, "compiled": 0}


def system(n: int) -> list:
    """heyoka's form of the source's field [3.1] (:func:`ntrailer.dynamics.field_expressions`).

    State ``(u, omega, alpha_1..alpha_n, x, y, theta)``, parameters ``par[0..5]`` (the vehicle's
    ``source_params``). Every heyoka integrator of the source's vehicle (engine, ensembles, events) is
    built from this one system.

    Parameters
    ----------
    n : int
        The number of trailers.

    Returns
    -------
    list of (heyoka.expression, heyoka.expression)
        ``[(variable, rhs), ...]``, ``n + 5`` pairs, in the state's order.

    Examples
    --------
    >>> sys_ = system(2)
    >>> len(sys_), str(sys_[0][0]), str(sys_[-1][0])
    (7, 'u', 'theta')
    """
    import heyoka as hy

    names = ["u", "omega", *[f"alpha_{k}" for k in range(1, n + 1)], "x", "y", "theta"]
    vs = hy.make_vars(*names)
    vs = list(vs) if isinstance(vs, (list, tuple)) else [vs]
    u, omega, alpha, theta = vs[0], vs[1], vs[2 : 2 + n], vs[-1]
    p = [hy.par[i] for i in range(6)]
    rhs = dynamics.field_expressions(u, omega, alpha, theta, p, hy)
    return list(zip(vs, rhs))


class GeneralSystem:
    """heyoka's form of the general field (spec §11, :func:`ntrailer.mechanics.field_expressions`)
    for one *structure*.

    A structure is ``n``, which vehicle parameters and axle loads are zero (structural zeros, left
    out of the expressions) and the kind of each input signal. :meth:`pars` maps a vehicle and its
    inputs to the runtime parameters; every vehicle and input of one structure shares one compiled
    integrator.

    Parameter layout: the :func:`~ntrailer.mechanics.parameters` vector, ``1/l_1..1/l_n``, the
    combinations ``J_i + m_i a_i^2``, ``m_i a_i`` (i = 0..n) and ``b_i / l_i`` (i = 1..n), then the
    inputs' parameters in the layout every engine shares (:func:`ntrailer.engines.packing.input_layout`); the
    slots a signal's kind does not use and the axle loads no vehicle has are structural zeros.

    Parameters
    ----------
    vehicle : Vehicle
        A vehicle of the structure.
    inputs : Inputs or None
        Its applied forces (None: coasting).
    others : sequence of Vehicle, optional
        More vehicles (same ``n``) that the system must serve too (batches): a zero is structural
        only where all have it.
    other_inputs : sequence of Inputs, optional
        Their inputs; a constant signal rides in a sine slot (amplitude 0) where another
        trajectory's signal is a sine.

    Attributes
    ----------
    n : int
        The number of trailers.
    key : tuple
        What identifies the structure (the cache key of its integrators).
    kinds : dict
        The kind of the ``force`` and ``torque`` slots: ``"zero"``, ``"constant"``, ``"sine"`` or
        ``"schedule"``.
    work : bool
        Whether the state carries a last component, the work of the applied forces.

    Raises
    ------
    NTrailerError
        When a batch mixes schedules with other signals.

    Examples
    --------
    >>> from ntrailer import Inputs, Sine, Vehicle
    >>> truck = Vehicle(mass=[2.0, 1.0], inertia=[1.0, 0.5], com=[0.3, 0.1], drawbar=[1.0], hitch_offset=[0.2])
    >>> gs = GeneralSystem(truck, Inputs(force=Sine(offset=0.5, amplitude=0.2, period=3.0)))
    >>> gs.kinds, gs.work
    ({'force': 'sine', 'torque': 'zero'}, True)
    """

    def __init__(self, vehicle: Vehicle, inputs, *, others=(), other_inputs=()) -> None:
        n = vehicle.n
        p = mechanics.parameters(vehicle)
        for w in others:
            p = np.where(mechanics.parameters(w) != 0, 1.0, p)  # a structural zero only where all are zero
        all_inputs = [(i or COASTING).for_vehicle(n) for i in (inputs, *other_inputs)]
        loads = np.array([drag_force_arrays(i, n) for i in all_inputs]) != 0  # (inputs, c / f, axle)
        c, f = loads[:, 0].any(axis=0), loads[:, 1].any(axis=0)
        rank = {"zero": 0, "constant": 1, "sine": 2}

        steered = {v.steered for v in (vehicle, *others)}
        if len(steered) > 1:
            raise NTrailerError("one batch mixes steered tractors (with a wheelbase) and torque-steered ones; run them "
                                "as separate batches", field="wheelbase", value="mixed")
        self.steered = vehicle.steered
        self.labels = ("force", "steer_rate") if self.steered else ("force", "torque")

        def kind(label):
            kinds = {self._kind(self.signal(i, label)) for i in all_inputs}
            if len(kinds) == 1:
                return kinds.pop()
            if not kinds <= set(rank):
                raise NTrailerError(f"one batch mixes {sorted(kinds)} signals for `{label}`; batches take "
                                    "constants and sines", field=label, value=sorted(kinds))
            return max(kinds, key=rank.get)

        self.n, self.size = n, len(p) + 4 * n + 2
        self.kinds = {label: kind(label) for label in self.labels}
        self.key = (n, tuple(p == 0), *[self.kinds[k] for k in self.labels], tuple(~c), tuple(~f), self.steered)
        #: with applied forces the state carries one more component, the work (integral of the power)
        self.work = not all(i.coasting for i in all_inputs)
        self.count = self.size + input_count(n, self.steered)

    def slot(self, label: str) -> int:
        """The first runtime parameter of input ``label`` (:func:`ntrailer.engines.packing.input_layout`)."""
        return self.size + input_layout(self.n, self.steered)[label].start

    @staticmethod
    def signal(inputs, label: str):
        """The signal in slot ``label``: ``force``, ``torque``, or ``steer_rate`` (spec §13: the rate of the
        steering angle, a prescribed angle's derivative)."""
        return inputs.rate if label == "steer_rate" else getattr(inputs, label)

    @staticmethod
    def _kind(s) -> str:
        return "zero" if s.kind == "constant" and s.value == 0 else s.kind

    def system(self) -> list:
        """The heyoka system (built once; building it also assigns the parameter slots)."""
        if getattr(self, "_system", None) is None:
            self._system = self._build()
        return self._system

    def _build(self) -> list:
        import heyoka as hy

        n, (_, zero_p, kf, kt, zero_c, zero_f, steered) = self.n, self.key
        names = ["s" if steered else "u", "delta" if steered else "omega", *[f"alpha_{k}" for k in range(1, n + 1)],
                 "x", "y", "theta"]
        vs = hy.make_vars(*names, *(["work"] if self.work else []))
        vs = list(vs) if isinstance(vs, (list, tuple)) else [vs]
        k = len(zero_p)
        p = [0 if z else hy.par[i] for i, z in enumerate(zero_p)]
        inv = [hy.par[k + i] for i in range(n)]
        zJ, za, zb = zero_p[n + 1 : 2 * n + 2], zero_p[2 * n + 2 : 3 * n + 3], zero_p[4 * n + 3 :]
        j0 = k + n
        derived = {"axis": [0 if zJ[i] and za[i] else hy.par[j0 + i] for i in range(n + 1)],
                   "ma": [0 if za[i] else hy.par[j0 + n + 1 + i] for i in range(n + 1)],
                   "ilb": [0 if zb[i] else hy.par[j0 + 2 * n + 2 + i] for i in range(n)]}
        # the inputs' parameters in the one layout the engines share (ntrailer.engines.packing.input_layout), a literal 0
        # where structurally zero: a signal's slots its kind does not use, an axle load no vehicle has
        lay = input_layout(n, steered)
        q: list = [hy.par[i] for i in range(self.size, self.count)]
        for label, kind in zip(self.labels, (kf, kt)):
            live = LIVE_SLOTS[kind]
            for j in range(len(SIGNAL_SLOTS)):
                if j not in live:
                    q[lay[label].start + j] = 0
        for label, zeros in (("axle_drag", zero_c), ("axle_force", zero_f)):
            for j, z in enumerate(zeros):
                if z:
                    q[lay[label].start + j] = 0
        kw = field_inputs(q, n, steered, hy.time, hy.sin)
        if steered and isinstance(kw["steer_rate"], int):  # a held angle: deltadot = 0, as an expression
            kw["steer_rate"] = hy.expression(0.0)
        rhs = mechanics.field_expressions(vs[0], vs[1], vs[2 : 2 + n], vs[n + 4], p, hy, inv_drawbar=inv,
                                          with_power=self.work, derived=derived, **kw)
        return list(zip(vs, rhs))

    def pars(self, vehicle: Vehicle, inputs, t: float) -> np.ndarray:
        """The runtime parameters for ``vehicle`` and ``inputs`` on the piece of the schedules after ``t``."""
        m, J, a = (np.asarray(x) for x in (vehicle.mass, vehicle.inertia, vehicle.com))
        ell, b = np.asarray(vehicle.drawbar), np.asarray(vehicle.hitch_offset)
        return np.concatenate([mechanics.parameters(vehicle), 1.0 / ell, J + m * a * a, m * a, b / ell,
                               input_parameters(inputs, vehicle, t)])

    def reload(self, pars: np.ndarray, inputs, t: float) -> None:
        """Load the schedules' pieces after ``t`` into ``pars`` (from :meth:`pars`), in place: what changes at a
        knot, without building the rest again (a schedule of many rows restarts at every one)."""
        if inputs is None:
            return
        for label in self.labels:
            if self.kinds[label] == "schedule":
                i = self.slot(label)
                pars[i : i + len(SIGNAL_SLOTS)] = signal_parameters(self.signal(inputs, label), t)


def _file_name(sys_, n: int, tol: float, code: str) -> str:
    """The disk cache's name for an integrator: a digest of the equations, so a changed field never loads a
    stale integrator."""
    import heyoka as hy

    digest = hashlib.sha256(repr(sys_).encode()).hexdigest()[:16]
    return f"heyoka-{hy.__version__}-n{n}-tol{tol:.6e}-{code}-{digest}.pkl"


def auto_mode(vehicle: Vehicle, inputs, tol: float, duration: float | None = None) -> tuple[str, str]:
    """heyoka's code (``CODES``) for ``engine="auto"``, and why, from the work asked: ``n``, the run's
    ``duration`` and what is compiled already.

    Optimised unrolled code steps fastest but its first compile is the longest (36 s for the forced off-axle n = 10
    convoy of ``benchmarks/bench_general.py`` (f), against 1.2 s unrolled-O0), so it is used where it compiles
    quickly (a few trailers) or is compiled already for this structure (in this process or in the disk cache;
    ``Heyoka(compact_mode=False)`` compiles it once). Otherwise unrolled-O0 code up to ``QUICK_N`` trailers
    (the general field: ``GENERAL_QUICK_N``, and above it for runs up to ``QUICK_RUN`` time units), and
    compact code for the longer runs of longer convoys.

    Parameters
    ----------
    vehicle : Vehicle
    inputs : Inputs or None
    tol : float
    duration : float, optional
        The run's length in time units (None: not known, taken as long).

    Returns
    -------
    code : str
        A key of ``CODES``.
    reason : str

    Examples
    --------
    >>> from ntrailer import convoy
    >>> auto_mode(convoy(2), None, 1e-12)
    ('unrolled', 'unrolled code: n = 2 compiles quickly')
    """
    general = not uses_source_field(vehicle, inputs)
    if general:
        gs = general_system(vehicle, inputs)
        key, build = ("general", gs.key, float(tol)), gs.system
    else:
        key, build = (vehicle.n, float(tol)), lambda: system(vehicle.n)
    n = vehicle.n
    if n <= (GENERAL_COMPACT_MODE_N if general else COMPACT_MODE_N):
        return "unrolled", f"unrolled code: n = {n} compiles quickly"
    if (*key, "unrolled") in _MEMORY:
        return "unrolled", "unrolled code: compiled in this process already"
    folder = cache_dir()
    if folder is not None and (folder / _file_name(build(), n, tol, "unrolled")).is_file():
        return "unrolled", "unrolled code: in the disk cache already"
    if n <= (GENERAL_QUICK_N if general else QUICK_N):
        return "unrolled-O0", (f"unrolled-O0 code: at n = {n} it compiles several times faster than compact code and "
                               "steps as fast; Heyoka(compact_mode=False) compiles optimised unrolled code once (for "
                               "long runs), and auto uses it from then on")
    if duration is not None and duration <= QUICK_RUN:
        return "unrolled-O0", (f"unrolled-O0 code: a run of {duration:g} time units at n = {n}, where its quicker "
                               "compile outweighs its slower steps")
    length = "of unknown length" if duration is None else f"of {duration:g} time units"
    return "compact", (f"compact code: a run {length} at n = {n}, long enough that compact code's faster steps repay "
                       "its longer compile")


def default_code(n: int, general: bool) -> str:
    """heyoka's code for ``n`` trailers when nothing else decides (``CODES``): unrolled for a few trailers,
    unrolled-O0 up to ``QUICK_N`` (the general field: ``GENERAL_QUICK_N``), compact above.

    Parameters
    ----------
    n : int
    general : bool
        The general field (spec §11) rather than the source's [3.1].

    Returns
    -------
    str
        A key of ``CODES``.

    Examples
    --------
    >>> default_code(2, False), default_code(10, True), default_code(60, True)
    ('unrolled', 'unrolled-O0', 'compact')
    """
    if n <= (GENERAL_COMPACT_MODE_N if general else COMPACT_MODE_N):
        return "unrolled"
    return "unrolled-O0" if n <= (GENERAL_QUICK_N if general else QUICK_N) else "compact"


def code_for(n: int, general: bool, compact: bool | None = None, code: str | None = None) -> str:
    """The code (``CODES``) an integrator is built in: ``code`` if given, else ``compact`` (True: compact, False:
    optimised unrolled), else :func:`default_code`.

    Parameters
    ----------
    n : int
    general : bool
    compact : bool, optional
    code : str, optional

    Returns
    -------
    str

    Examples
    --------
    >>> code_for(10, True), code_for(10, True, compact=False), code_for(10, True, code="compact")
    ('unrolled-O0', 'unrolled', 'compact')
    """
    if code is not None:
        return code
    return default_code(n, general) if compact is None else ("compact" if compact else "unrolled")


def _cached(key: tuple, build_system, n: int, tol: float, extra: int = 0, code: str = "compact"):
    """An integrator for ``key`` in heyoka's ``code`` (``CODES``) from memory, disk or a fresh compile;
    ``(integrator, seconds)``."""
    import heyoka as hy

    key = (*key, code)
    t0 = time.perf_counter()
    if key in _MEMORY:
        SOURCES["memory"] += 1
        return copy.deepcopy(_MEMORY[key]), time.perf_counter() - t0
    sys_ = build_system()
    name = _file_name(sys_, n, tol, code)
    ta = load_cached(name)
    if ta is not None and not hasattr(ta, "propagate_grid"):  # signed by us, but not an integrator
        ta = None
    if ta is not None:
        SOURCES["disk"] += 1
    if ta is None:
        SOURCES["compiled"] += 1
        # heyoka counts parameters up to the highest index used; structural zeros at the end drop out
        ta = hy.taylor_adaptive(sys_, np.zeros(n + 5 + extra), tol=tol, **CODES[code])
        store_cached(name, ta)  # the cache is an optimisation; a read-only or unsafe one is skipped
    _MEMORY[key] = ta
    return copy.deepcopy(ta), time.perf_counter() - t0


def build_integrator(n: int, tol: float, *, compact: bool | None = None, code: str | None = None):
    """A heyoka integrator of the source's field [3.1] for ``n`` trailers, and its build time.

    Looked up in memory, then on disk (:mod:`ntrailer.engines.cache`), and compiled only when
    neither has it.

    Parameters
    ----------
    n : int
        The number of trailers.
    tol : float
        The Taylor method's tolerance.
    compact : bool, optional
        heyoka's compact mode (True) or optimised unrolled code (False); None: :func:`default_code`.
    code : str, optional
        A key of ``CODES``, instead of ``compact``.

    Returns
    -------
    integrator : heyoka.taylor_adaptive
        A copy of the cached integrator (its state and parameters are the caller's to set).
    seconds : float
        The time the lookup or the compile took.

    Examples
    --------
    >>> ta, seconds = build_integrator(1, 1e-12)
    >>> len(ta.state), ta.tol
    (6, 1e-12)
    """
    return _cached((n, float(tol)), lambda: system(n), n, tol, code=code_for(n, False, compact, code))


_GENERAL: dict[tuple, GeneralSystem] = {}


def general_system(vehicle: Vehicle, inputs, *, others=(), other_inputs=()) -> GeneralSystem:
    """The :class:`GeneralSystem` of this structure, built once per process (its expressions too).

    Parameters
    ----------
    vehicle, inputs, others, other_inputs
        As for :class:`GeneralSystem`.

    Returns
    -------
    GeneralSystem
        The process's one system of this structure, its expressions built.

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> truck = Vehicle(mass=[2.0, 1.0], inertia=[1.0, 0.5], com=[0.3, 0.1], drawbar=[1.0], hitch_offset=[0.2])
    >>> general_system(truck, None) is general_system(truck.replace(hitch_offset=[0.4]), None)
    True
    """
    gs = GeneralSystem(vehicle, inputs, others=others, other_inputs=other_inputs)
    gs = _GENERAL.setdefault(gs.key, gs)
    gs.system()
    return gs


def build_general(vehicle: Vehicle, inputs, tol: float, *, compact: bool | None = None, code: str | None = None):
    """heyoka on the general field (spec §11) for the structure of ``vehicle`` and ``inputs``.

    Parameters
    ----------
    vehicle : Vehicle
        Any convoy.
    inputs : Inputs or None
        Its applied forces (None: coasting).
    tol : float
        The Taylor method's tolerance.
    compact : bool, optional
        heyoka's compact mode (True) or optimised unrolled code (False); None: :func:`default_code`.
    code : str, optional
        A key of ``CODES``, instead of ``compact``.

    Returns
    -------
    integrator : heyoka.taylor_adaptive
        A copy of the cached integrator; set its parameters with ``system.pars(vehicle, inputs, t)``.
    system : GeneralSystem
        The structure's system.
    seconds : float
        The time the lookup or the compile took.

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> truck = Vehicle(mass=[2.0, 1.0], inertia=[1.0, 0.5], com=[0.3, 0.1], drawbar=[1.0], hitch_offset=[0.2])
    >>> ta, gs, seconds = build_general(truck, None, 1e-12)
    >>> len(ta.state), gs.work
    (6, False)
    """
    gs = general_system(vehicle, inputs)
    ta, seconds = _cached(("general", gs.key, float(tol)), gs.system, vehicle.n, tol, int(gs.work),
                          code_for(vehicle.n, True, compact, code))
    return ta, gs, seconds
