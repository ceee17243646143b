"""Integration engines behind one interface: the run loop of ``engines.base`` and one module per integrator.

Only this package imports an ODE integrator. A new engine is one module here: a subclass of
:class:`~ntrailer.engines.base.Engine` (its capabilities as class attributes, its integrator as a
:class:`~ntrailer.engines.base.Run`), imported below; the run loop is the base class's.

``heyoka`` (Taylor method at machine precision), ``jax`` (diffrax Dopri8, long convoys and
batches) and ``scipy`` (``solve_ivp`` DOP853, the reference). ``auto`` (the default) picks, among the
engines that take the run's inputs (a Python callable: scipy) and have what it needs (batches,
events), heyoka up to :data:`AUTO_JAX_N` trailers and jax above, read off ``benchmarks/bench_threshold.py`` (2-core
reference machine): heyoka's first compile (once per machine, cached on disk afterwards) grows by
about 25 ms per trailer -- 1.0 s at n = 30, 3 s at n = 100, 5 s at n = 200, 7 s at n = 300 --
while jax compiles in about 1.3 s for any n. Per simulated time unit at the same tolerance (1e-12,
t = 100) the two are even at n ~ 30 and jax is ahead beyond (2x at n = 100), but both cost well
under a millisecond there, and heyoka integrates at machine precision (relative energy error
~1e-15, against jax's 1e-14 to 4e-13 in the same runs), so heyoka stays the default up to n = 100.
"""

from __future__ import annotations

from ..errors import field_error
from .base import REGISTRY, Engine, EngineResult, check_tol
from .heyoka_engine import HeyokaEngine, auto_mode
from .jax_engine import JaxEngine
from .scipy_engine import ScipyEngine

__all__ = ["Engine", "EngineResult", "ENGINES", "get_engine", "check_tol", "resolve_engine", "AUTO_JAX_N",
           "engines_that", "choose", "Heyoka", "Jax", "Scipy"]

# The engines as option objects (diffrax's solver objects): ``simulate(..., engine=Heyoka(tol=1e-12))``.
Heyoka, Jax, Scipy = HeyokaEngine, JaxEngine, ScipyEngine

#: ``engine="auto"`` uses heyoka for n <= AUTO_JAX_N and jax above.
AUTO_JAX_N = 100

#: Every engine by name (each registers itself by subclassing :class:`~ntrailer.engines.base.Engine`).
ENGINES: dict[str, type] = REGISTRY


def resolve_engine(name: str, n: int, inputs=None, needs: tuple[str, ...] = ()) -> str:
    """``auto`` -> the engine a run needs; other names unchanged.

    ``auto`` takes heyoka up to :data:`AUTO_JAX_N` trailers and jax above, among the engines that take
    the inputs (a Python callable: scipy) and have the capabilities in ``needs``.

    Parameters
    ----------
    name : str
        ``auto`` or an engine's name.
    n : int
        Trailers.
    inputs : Inputs, optional
        The run's applied forces.
    needs : tuple of str
        Capabilities the run needs (``"batch"``, ``"events"``).

    Returns
    -------
    str

    Raises
    ------
    NTrailerError
        When no engine has what the run needs.

    Examples
    --------
    >>> from ntrailer import Inputs
    >>> resolve_engine("auto", 3), resolve_engine("auto", 200), resolve_engine("scipy", 3)
    ('heyoka', 'jax', 'scipy')
    >>> resolve_engine("auto", 3, Inputs(force=lambda t, y: 1.0))
    'scipy'
    """
    return _resolve(name, n, inputs, needs)[0]


def _resolve(name: str, n: int, inputs, needs: tuple[str, ...]) -> tuple[str, str]:
    """:func:`resolve_engine`'s choice and its reason, in words."""
    if name != "auto":
        return name, "named"
    order = ["heyoka", "jax"] if n <= AUTO_JAX_N else ["jax", "heyoka"]
    order += [e for e in ENGINES if e not in order]
    fit = [e for e in order if ENGINES[e]().takes(inputs) is None and all(getattr(ENGINES[e], c) for c in needs)]
    if not fit:
        raise field_error("engine", name, "an engine that takes these inputs" + (f" and has {', '.join(needs)}"
                          if needs else "") + "; none does")
    chosen = fit[0]
    if chosen == order[0]:
        why = f"{chosen} for n = {n} (heyoka up to n = {AUTO_JAX_N}, jax above)"
    elif inputs is not None and inputs.calls_python:
        why = f"{chosen}, the engine that calls Python inputs"
    else:
        why = f"{chosen}, the engine with {', '.join(needs) or 'these inputs'}"
    return chosen, f"auto: {why}"


def engines_that(capability: str) -> list[str]:
    """Names of the engines with ``capability`` (``"batch"`` or ``"events"``), e.g. for error messages.

    Parameters
    ----------
    capability : {"batch", "events"}

    Returns
    -------
    list of str

    Examples
    --------
    >>> engines_that("batch"), engines_that("events")
    (['heyoka', 'jax'], ['heyoka'])
    """
    return [name for name, cls in ENGINES.items() if getattr(cls, capability, False)]


def choose(engine, n: int, tol: float | None = None, *, vehicle=None, inputs=None,
           needs: tuple[str, ...] = (), duration: float | None = None) -> tuple[Engine, float]:
    """The engine and tolerance of a run: ``engine`` is a name (``"auto"``: by the work) or an engine
    object such as ``Heyoka(tol=1e-12)``; ``tol`` may be given here or in the object, not in both.

    The chosen engine's ``choice`` attribute says how it was chosen (``auto``'s reasons: the engine by
    :func:`resolve_engine`; heyoka's compact or unrolled code by
    :func:`~ntrailer.engines.heyoka_engine.auto_mode` when ``vehicle`` is given).

    Parameters
    ----------
    engine : str or Engine
        A name, ``"auto"``, or an engine object with its options.
    n : int
        Trailers (for ``auto``).
    tol : float, optional
        The tolerance, if the engine object does not carry one.
    vehicle : Vehicle, optional
        The run's vehicle (for heyoka's mode under ``auto``).
    inputs : Inputs, optional
        The run's applied forces (``auto`` picks an engine that takes them).
    needs : tuple of str
        Capabilities the run needs (``"batch"``, ``"events"``).
    duration : float, optional
        The run's length in time units (for heyoka's code under ``auto``).

    Returns
    -------
    engine : Engine
    tol : float

    Raises
    ------
    NTrailerError
        An unknown engine, a bad tolerance, or a tolerance given twice.

    Examples
    --------
    >>> from ntrailer import Heyoka, Inputs, convoy
    >>> [(e.name, t) for e, t in (choose("auto", 3), choose(Heyoka(tol=1e-10), 3))]
    [('heyoka', 2.220446049250313e-16), ('heyoka', 1e-10)]
    >>> choose("auto", 2, inputs=Inputs(force=lambda t, y: 0.1))[0].name
    'scipy'
    """
    if isinstance(engine, str):
        name, why = _resolve(engine, n, inputs, needs)
        eng = get_engine(name)
        eng.choice = why
    elif isinstance(engine, tuple(ENGINES.values())):
        eng = engine
        eng.choice = "given"
        if engine.tol is not None:
            if tol is not None and tol != engine.tol:
                raise field_error("tol", tol, f"given once: {engine!r} already sets the tolerance")
            tol = engine.tol
    else:
        raise field_error("engine", engine, f"a name among {sorted(ENGINES) + ['auto']} or an engine object "
                          "(Heyoka(), Jax(), Scipy())")
    tol = check_tol(eng, tol)
    if engine == "auto" and eng.name == "heyoka" and vehicle is not None and not needs:
        eng.code, mode = auto_mode(vehicle, inputs, tol, duration)
        eng.choice += f"; {mode}"
    return eng, tol


def get_engine(name: str) -> Engine:
    """The engine called ``name``; an unknown name is an error listing the known ones.

    Parameters
    ----------
    name : {"heyoka", "jax", "scipy"}

    Returns
    -------
    Engine

    Raises
    ------
    NTrailerError
        An unknown name (the message lists the known ones).

    Examples
    --------
    >>> type(get_engine("scipy")).__name__
    'ScipyEngine'
    """
    if name not in ENGINES:
        raise field_error("engine", name, f"one of {sorted(ENGINES) + ['auto']}")
    return ENGINES[name]()
