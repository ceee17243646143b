"""Integration engines behind one interface (:class:`~ntrailer.engines.base.Engine`).

Only this package imports an ODE integrator. A new engine is one module here with an Engine
class (its capabilities as class attributes), added to ``ENGINES``.

``heyoka`` (Taylor method at machine precision), ``jax`` (diffrax Dopri8, long convoys and
batches) and ``scipy`` (``solve_ivp`` DOP853, the reference). ``auto`` (the default) picks heyoka
up to :data:`AUTO_JAX_N` trailers and jax above, read off ``benchmarks/bench_threshold.py`` (2-core
reference machine): heyoka's first compile (once per machine, cached on disk afterwards) grows by
about 25 ms per trailer -- 1.0 s at n = 30, 3 s at n = 100, 5 s at n = 200, 7 s at n = 300 --
while jax compiles in about 1.3 s for any n. Per simulated time unit at the same tolerance (1e-12,
t = 100) the two are even at n ~ 30 and jax is ahead beyond (2x at n = 100), but both cost well
under a millisecond there, and heyoka integrates at machine precision (relative energy error
~1e-15, against jax's 1e-14 to 4e-13 in the same runs), so heyoka stays the default up to n = 100.
"""

from __future__ import annotations

from ..errors import field_error
from .base import Engine, EngineResult, check_tol
from .heyoka_engine import HeyokaEngine
from .jax_engine import JaxEngine
from .scipy_engine import ScipyEngine

__all__ = ["Engine", "EngineResult", "ENGINES", "get_engine", "check_tol", "resolve_engine", "AUTO_JAX_N",
           "engines_that", "choose", "Heyoka", "Jax", "Scipy"]

# The engines as option objects (diffrax's solver objects): ``simulate(..., engine=Heyoka(tol=1e-12))``.
Heyoka, Jax, Scipy = HeyokaEngine, JaxEngine, ScipyEngine

#: ``engine="auto"`` uses heyoka for n <= AUTO_JAX_N and jax above.
AUTO_JAX_N = 100

ENGINES: dict[str, type] = {"heyoka": HeyokaEngine, "scipy": ScipyEngine, "jax": JaxEngine}


def resolve_engine(name: str, n: int) -> str:
    """``auto`` -> ``heyoka`` or ``jax`` by the number of trailers; other names unchanged.

    Parameters
    ----------
    name : str
        ``auto`` or an engine's name.
    n : int
        Trailers.

    Returns
    -------
    str

    Examples
    --------
    >>> resolve_engine("auto", 3), resolve_engine("auto", 200), resolve_engine("scipy", 3)
    ('heyoka', 'jax', 'scipy')
    """
    if name == "auto":
        return "heyoka" if n <= AUTO_JAX_N else "jax"
    return name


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


def choose(engine, n: int, tol: float | None = None) -> tuple[Engine, float]:
    """The engine and tolerance of a run: ``engine`` is a name (``"auto"`` by ``n``) or an engine
    object such as ``Heyoka(tol=1e-12)``; ``tol`` may be given here or in the object, not in both.

    Parameters
    ----------
    engine : str or Engine
        A name, ``"auto"``, or an engine object with its options.
    n : int
        Trailers (for ``auto``).
    tol : float, optional
        The tolerance, if the engine object does not carry one.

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
    >>> from ntrailer import Heyoka
    >>> [(e.name, t) for e, t in (choose("auto", 3), choose(Heyoka(tol=1e-10), 3))]
    [('heyoka', 2.220446049250313e-16), ('heyoka', 1e-10)]
    """
    if isinstance(engine, str):
        eng = get_engine(resolve_engine(engine, n))
    elif isinstance(engine, tuple(ENGINES.values())):
        eng = engine
        if engine.tol is not None:
            if tol is not None and tol != engine.tol:
                raise field_error("tol", tol, f"given once: {engine!r} already sets the tolerance")
            tol = engine.tol
    else:
        raise field_error("engine", engine, f"a name among {sorted(ENGINES) + ['auto']} or an engine object "
                          "(Heyoka(), Jax(), Scipy())")
    return eng, check_tol(eng, tol)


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
