"""Long convoys and batches: JAX + diffrax on the array definition of [3.1] (float64).

The field is :func:`ntrailer.dynamics.vector_field` with ``xp = jax.numpy`` (adapted for XLA's CPU
compiler by :func:`array_namespace`): O(n) per evaluation, vectorised over the trailers, so a convoy
of 10,000 trailers costs a few array passes per stage and compiles in about a second (heyoka's
compile time grows with n). A run's sample grid goes through one compiled solve in pieces of a
fixed number of sample times (:func:`slots`); progress and Ctrl-C land between pieces.
``integrate_batch`` is the same solve under ``jax.vmap``: many states (and vehicles) of one n at
once, on an accelerator when one is present, and on the CPU otherwise.
"""

from __future__ import annotations

import time
from functools import lru_cache

import numpy as np

from .. import dynamics, mechanics
from ..applied import COASTING
from .packing import field_inputs, input_count, input_layout, input_parameters
from ..errors import IntegrationError, NTrailerError
from ..interrupts import held
from ..vehicle import Vehicle
from . import base
from .base import Engine, uses_source_field

__all__ = ["JaxEngine", "array_namespace", "integrate_batch", "slots", "solver_stats", "general_parameters"]

#: Sample times per compiled solve. Each piece of a run must end on a step, and each padded slot of a
#: run's last piece (repeats of its final time) costs a dense-output evaluation (about 5 us at
#: n = 1000, 40 us at n = 10000). So runs of at most SHORT samples use a short solve, and longer runs
#: pieces of up to LONG_FLOATS / (n + 5) samples (64 to 1024); pieces after the first start from
#: the previous piece's mean step size (measured: 101 steps where one solve takes 98; 240 for 228).
SHORT = 16
LONG_FLOATS = 1 << 20
#: A piece spans at most its slots' worth of sample intervals and, when the samples are sparse, about
#: this many progress intervals of wall time (1 s): progress and Ctrl-C land between pieces.
PIECE_INTERVALS = 10
#: Steps one compiled solve may take (a static bound of diffrax's loop): a piece that needs more stops the
#: run with an IntegrationError (a blow-up ends within seconds instead of running on).
MAX_STEPS = 100_000


def _jax():
    with held():  # a signal during jaxlib's import crashes it: hold it until the import is done
        import jax

    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    return jax, jnp


class _XlaCpuNumpy:
    """``jax.numpy`` as :func:`ntrailer.dynamics.vector_field` sees it on XLA's CPU backend.

    Two changes, neither of them to the arithmetic (measured by ``benchmarks/bench_jax.py``:
    together about 2.2x per evaluation at n = 1000 and at n = 10,000):

    * XLA's CPU fusion recomputes an elementwise cosine or sine inside every fusion that reads it
      (up to five times each here); a conditional boundary makes each be computed once (tested by
      counting them in the compiled program).
    * ``cumprod`` is a sequential ``lax.scan`` rather than XLA's reduce-window scan, which is slower
      on a CPU. (An accelerator keeps ``jax.numpy`` unchanged.)
    """

    def __init__(self):
        self._jax, self._jnp = _jax()

    def __getattr__(self, name):
        return getattr(self._jnp, name)

    def _once(self, fx, x):
        # The identity on fx = f(x); the false branch (a non-finite first argument, where fx is NaN
        # anyway) only keeps XLA from fusing across. The predicate reads the argument, not fx, or
        # XLA computes f over the whole array a second time to find fx's first entry.
        jnp = self._jnp
        if fx.size <= 1:
            return fx
        return self._jax.lax.cond(jnp.isfinite(jnp.ravel(x)[0]), lambda v: v, lambda v: v + 0.0, fx)

    def cos(self, x):
        return self._once(self._jnp.cos(x), x)

    def sin(self, x):
        return self._once(self._jnp.sin(x), x)

    def cumprod(self, v, axis=-1):
        jnp = self._jnp
        w = jnp.moveaxis(v, axis, 0)

        def step(q, x):
            q = q * x
            return q, q

        _, out = self._jax.lax.scan(step, jnp.ones(w.shape[1:], w.dtype), w, unroll=8)
        return jnp.moveaxis(out, 0, axis)


def array_namespace():
    """The namespace the jax engine evaluates the field with: ``jax.numpy``, adapted on a CPU.

    On a CPU, ``cos``, ``sin`` and ``cumprod`` are routed around XLA's slow paths for them; on an
    accelerator it is ``jax.numpy`` itself.

    Returns
    -------
    module or object
        An array namespace with NumPy's names, for :func:`ntrailer.dynamics.vector_field`'s ``xp``.

    Examples
    --------
    >>> import numpy as np
    >>> from ntrailer import convoy, dynamics
    >>> y = np.array([1.0, 0.2, 0.1, -0.1, 0.0, 0.0, 0.3])
    >>> p = convoy(2).source_params
    >>> bool(np.allclose(dynamics.vector_field(y, p, xp=array_namespace()), dynamics.vector_field(y, p), rtol=1e-14))
    True
    """
    jax, jnp = _jax()
    return _XlaCpuNumpy() if jax.default_backend() == "cpu" else jnp


def general_parameters(vehicle: Vehicle, inputs, t: float = 0.0) -> np.ndarray:
    """The general field's parameters (spec §11) for the jax engine.

    Parameters
    ----------
    vehicle : Vehicle
        Any convoy.
    inputs : Inputs or None
        Its applied forces: constants, sines and schedules (None: coasting).
    t : float
        For a schedule: the time whose piece is loaded (the piece that holds just after ``t``).

    Returns
    -------
    numpy.ndarray
        :func:`ntrailer.mechanics.parameters`, then the inputs' parameters in the layout every engine
        shares (:func:`ntrailer.engines.packing.input_parameters`): force and torque (a steered tractor's steering
        rate, spec §13) as ``(offset, amplitude, 2 pi / period, phase, slope)``, ``c_0..c_n``, ``f_0..f_n``
        (and a steered tractor's wheelbase and its inverse).

    Raises
    ------
    NTrailerError
        When an input is a Python callable, naming the engine that takes it.

    Examples
    --------
    >>> from ntrailer import Inputs, Schedule, convoy, mechanics
    >>> p = general_parameters(convoy(1), Inputs(force=0.5, axle_drag=[0.0, 0.1]))
    >>> k = mechanics.parameter_count(1)
    >>> p[k:k + 5].tolist(), p[k + 10:].tolist()
    ([0.5, 0.0, 0.0, 0.0, 0.0], [0.0, 0.1, 0.0, 0.0])
    >>> general_parameters(convoy(1), Inputs(force=Schedule((0.0, 2.0), (1.0, 5.0))), 1.0)[k:k + 5].tolist()
    [1.0, 0.0, 0.0, 0.0, 2.0]
    """
    if (inputs or COASTING).calls_python:
        raise NTrailerError("engine 'jax' takes constant, sine and schedule inputs, not a Python callable; use "
                            "engine 'scipy'", field="engine", value="jax", allowed="scipy")
    return np.concatenate([mechanics.parameters(vehicle), input_parameters(inputs, vehicle, t)])


@lru_cache(maxsize=None)
def _solver(n: int, quadratures: bool = False, general: bool = False, work: bool = False, steered: bool = False):
    """A jitted ``solve(y0, p, ts, tol) -> (ys, accepted_steps)`` for ``n`` trailers, and its vmap.

    With ``quadratures`` the state carries ``n + 2`` more components, the integrals of ``u``,
    ``omega`` and ``alpha`` (time averages for :func:`ntrailer.ensemble.ensemble`). With ``general``
    the field is the general convoy's (:mod:`ntrailer.mechanics`) with the parameters of
    :func:`general_parameters`, and with ``work`` the state carries the work of the applied forces.
    """
    jax, jnp = _jax()
    import diffrax

    xp = array_namespace()
    if general:
        k = mechanics.parameter_count(n)
        wheelbase = input_layout(n, steered)["wheelbase"].start if steered else None

        def general_field(t, y, p):
            kw = field_inputs(p[k:], n, steered, t, jnp.sin)
            return mechanics.vector_field(y, p[:k], xp=jnp, with_power=work, **kw)

        if quadratures:
            def field(t, z, p):
                y = z[..., : n + 5]
                q = y[..., : n + 2]
                if steered:  # the integrals of u and omega, not of s and delta (spec §13)
                    u, w = mechanics.steered_speeds(y[..., 0], y[..., 1], p[k + wheelbase], xp=jnp)
                    q = jnp.concatenate([u[..., None], w[..., None], y[..., 2 : n + 2]], axis=-1)
                return jnp.concatenate([general_field(t, y, p), q], axis=-1)
        else:
            field = general_field
    elif quadratures:
        def field(t, z, p):
            y = z[..., : n + 5]
            return jnp.concatenate([dynamics.vector_field(y, p, xp=xp), y[..., : n + 2]], axis=-1)
    else:
        def field(t, y, p):
            return dynamics.vector_field(y, p, xp=xp)
    term = diffrax.ODETerm(field)
    solver = diffrax.Dopri8()

    def solve(y0, p, ts, tol, dt0=0.0):
        # dt0 > 0 continues a run with the step size it had reached; otherwise diffrax chooses one
        ctrl = diffrax.PIDController(rtol=tol, atol=tol)

        def guess():  # diffrax's own initial step (two field evaluations), only when not continuing
            return ctrl.init(term, ts[0], ts[-1], y0, None, p, solver.func, solver.error_order(term))[0] - ts[0]

        dt = jax.lax.cond(dt0 > 0, lambda: jnp.asarray(dt0, dtype=ts.dtype), guess)
        sol = diffrax.diffeqsolve(term, solver, ts[0], ts[-1], dt, y0, args=p,
                                  saveat=diffrax.SaveAt(ts=ts), stepsize_controller=ctrl,
                                  max_steps=MAX_STEPS, adjoint=diffrax.ForwardMode(), throw=False)
        # not thrown: a failed solve (its step bound reached) is reported by a negative step count
        ok = sol.result == diffrax.RESULTS.successful
        return sol.ys, jnp.where(ok, sol.stats["num_accepted_steps"], -1)

    return jax.jit(solve), jax.jit(jax.vmap(solve, in_axes=(0, 0, None, None)))


def slots(n: int, samples: int) -> int:
    """Sample slots of the compiled solve that integrates ``samples`` sample times for ``n`` trailers.

    Parameters
    ----------
    n : int
        The number of trailers.
    samples : int
        The run's number of sample times.

    Returns
    -------
    int
        ``SHORT`` for short runs; otherwise ``LONG_FLOATS / (n + 5)`` clipped to 64..1024.

    Examples
    --------
    >>> slots(3, 10), slots(3, 10_000), slots(10_000, 10_000)
    (16, 1024, 104)
    """
    return SHORT if samples <= SHORT else int(min(1024, max(64, LONG_FLOATS // (n + 5))))


_COMPILED: dict[tuple, object] = {}


def _compiled(n: int, size: int, general: bool = False, work: bool = False, steered: bool = False):
    """The solve for ``n`` trailers compiled for ``size`` sample times; ``(executable, seconds compiling)``."""
    key = (n, size, general, work, steered)
    if key in _COMPILED:
        return _COMPILED[key], 0.0
    _, jnp = _jax()
    solve, _ = _solver(n, general=general, work=work, steered=steered)
    c0 = time.perf_counter()
    npar = mechanics.parameter_count(n) + input_count(n, steered) if general else 6
    exe = solve.lower(jnp.zeros(n + 5 + int(work)), jnp.ones(npar), jnp.linspace(0.0, 1.0, size), 1e-12, 0.0).compile()
    _COMPILED[key] = exe
    return exe, time.perf_counter() - c0


class JaxEngine(Engine):
    """Dormand–Prince 8(7) in diffrax, float64, ``rtol = atol = tol``: long convoys, batches, accelerators.

    Parameters
    ----------
    tol : float, optional
        ``rtol = atol`` (default 1e-12).
    max_steps : int, optional
        The run's step budget (default 1,000,000; one compiled solve takes at most ``MAX_STEPS``).

    Examples
    --------
    >>> from ntrailer import Jax
    >>> Jax(tol=1e-10)
    JaxEngine(tol=1e-10)
    """

    name = "jax"
    default_tol = 1e-12
    min_tol = 1e-15
    default_max_steps = 1_000_000
    batch = True
    events = False

    def final_states(self, vehicles: list[Vehicle], Y0: np.ndarray, t_final: float, tol: float, *,
                     max_workers: int | None = None, inputs=None) -> np.ndarray:
        """States at ``t_final`` with the integrals of u, omega, alpha appended (vmapped solve)."""
        per = inputs if isinstance(inputs, (list, tuple)) else [inputs]
        if any(i is not None and not i.coasting for i in per):
            raise NTrailerError("the jax engine's ensembles are coasting; ensembles with applied forces run on "
                                "engine 'heyoka'", field="engine", value="jax", allowed="heyoka")
        return integrate_batch(vehicles, Y0, np.array([0.0, float(t_final)]), tol, quadratures=True)[0][:, -1]

    def start(self, vehicle: Vehicle, inputs, tol: float, times: np.ndarray) -> base.Run:
        return _JaxRun(vehicle, inputs, tol, len(times))


class _JaxRun(base.Run):
    """The compiled solve, fed the run's sample times in slots (:func:`slots`); a schedule's piece is a
    line in the force and torque parameters (reloaded at each knot)."""

    def __init__(self, vehicle: Vehicle, inputs, tol: float, samples: int) -> None:
        _, self.jnp = _jax()
        self.vehicle, self.inputs, self.general = vehicle, inputs, not uses_source_field(vehicle, inputs)
        self.work = self.general and inputs is not None and not inputs.coasting
        self.tol, self.dt0 = self.jnp.asarray(tol, dtype=self.jnp.float64), 0.0
        self.size = self.k = slots(vehicle.n, samples)
        _, self.compile_s = _compiled(vehicle.n, self.size, self.general, self.work, vehicle.steered)

    def advance(self, y, a, b, samples, budget, tick):
        jnp = self.jnp
        n = self.vehicle.n
        targets = samples if samples.size and samples[-1] == b else np.append(samples, b)
        solve, _ = _compiled(n, self.size, self.general, self.work, self.vehicle.steered)
        p = jnp.asarray(general_parameters(self.vehicle, self.inputs, a) if self.general else self.vehicle.source_params)
        times = np.concatenate([[a], targets])
        out, steps, i, last, yj = [], 0, 0, len(times) - 1, jnp.asarray(y, dtype=jnp.float64)
        while i < last:
            # the next piece: k sample intervals (sized from the last piece's wall time), padded
            # with its final time to the compiled length
            k = max(1, min(self.k, self.size - 1, last - i))
            piece = np.concatenate([times[i : i + k + 1], np.full(self.size - k - 1, times[i + k])])
            c0 = time.perf_counter()
            ys, nacc = solve(yj, p, jnp.asarray(piece), self.tol, jnp.asarray(self.dt0))
            ys, nacc = np.asarray(ys), int(nacc)
            if nacc < 0:
                raise base.Stop(times[i], np.asarray(yj), "budget", f"{MAX_STEPS:,}")
            wall = time.perf_counter() - c0
            if not np.isfinite(ys[: k + 1]).all():
                r = int(np.argmax(~np.isfinite(ys[: k + 1]).all(axis=1)))
                raise base.Stop(times[i + r], ys[r], "nonfinite")
            out.append(ys[1 : k + 1])
            yj = jnp.asarray(ys[k])
            steps += nacc
            if steps > budget:
                raise base.Stop(times[i + k], ys[k], "budget")
            # the next piece starts from this one's mean step (its last step was cut short to land on
            # the piece's end), not from diffrax's initial guess
            self.dt0 = (times[i + k] - times[i]) / max(nacc, 1)
            i += k
            if tick is not None:
                tick(times[i])
            self.k = int(k * PIECE_INTERVALS * base.PROGRESS_INTERVAL / wall) if wall > 0 else self.size
        ys = np.concatenate(out) if out else np.empty((0, len(y)))
        return ys[: samples.size], ys[-1], steps


def integrate_batch(vehicles: list[Vehicle] | Vehicle, Y0: np.ndarray, times: np.ndarray, tol: float = 1e-12,
                    *, quadratures: bool = False):
    """Integrate many coasting states of one n at once (``jax.vmap``).

    Runs on an accelerator when JAX sees one, on the CPU otherwise. The batch is padded (repeating its last row) to the next size of the form 2^k or 3 2^k, so that
    batches of varying size (a sweep's blocks) share a few compiled solves instead of compiling one
    each, for at most a third more work.

    Parameters
    ----------
    vehicles : Vehicle or sequence of Vehicle
        One for all states, or one per state (all of one ``n``).
    Y0 : numpy.ndarray
        Initial states ``(B, n + 5)``.
    times : numpy.ndarray
        Sample times, increasing.
    tol : float, optional
        ``rtol = atol`` of the step controller (default 1e-12).
    quadratures : bool, optional
        Whether each state carries ``n + 2`` more components, the integrals of ``u``, ``omega`` and
        ``alpha`` from ``times[0]`` (what :func:`ntrailer.ensemble.ensemble` turns into time averages).

    Returns
    -------
    states : numpy.ndarray
        ``(B, len(times), n + 5)`` (``2 n + 7`` with quadratures).
    steps : numpy.ndarray
        ``(B,)``, accepted steps per trajectory.

    Raises
    ------
    ValueError
        When the vehicles and states do not match.
    IntegrationError
        When a trajectory needs more than ``MAX_STEPS`` steps.

    Examples
    --------
    >>> import numpy as np
    >>> from ntrailer import convoy
    >>> Y, steps = integrate_batch(convoy(2), np.array([[1.0, 0.2, 0.1, 0.0, 0, 0, 0]] * 3), np.linspace(0, 1, 5))
    >>> Y.shape
    (3, 5, 7)
    """
    _, jnp = _jax()
    Y0 = np.atleast_2d(np.asarray(Y0, dtype=float))
    vs = [vehicles] * len(Y0) if isinstance(vehicles, Vehicle) else list(vehicles)
    if len(vs) != len(Y0) or len({v.n for v in vs}) != 1 or Y0.shape[1] != vs[0].n + 5:
        raise ValueError("integrate_batch needs one vehicle or one per state, all with the same n, "
                         f"and states of length n + 5; got {len(vs)} vehicles for {Y0.shape} states")
    n, N = vs[0].n, len(Y0)
    Z0 = np.concatenate([Y0, np.zeros((N, n + 2))], axis=1) if quadratures else Y0
    general = not all(v.is_source for v in vs)
    steered = {v.steered for v in vs}
    if len(steered) > 1:
        raise ValueError("integrate_batch needs all vehicles steered (with a wheelbase) or none")
    steered = steered.pop()
    P = np.stack([general_parameters(v, None) if general else v.source_params for v in vs])
    size = min(b for b in (1 << (N - 1).bit_length(), 3 << max(0, (N - 1).bit_length() - 2)) if b >= N)
    rows = np.minimum(np.arange(size), N - 1)
    _, vsolve = _solver(n, quadratures, general, steered=steered)
    ys, steps = vsolve(jnp.asarray(Z0[rows]), jnp.asarray(P[rows]), jnp.asarray(np.asarray(times, dtype=float)), tol)
    failed = np.flatnonzero(np.asarray(steps)[:N] < 0)
    if failed.size:
        raise IntegrationError(f"{failed.size} of {N} trajectories needed more than {MAX_STEPS:,} steps (the first: "
                               f"trajectory {failed[0]}): {base.HINT}", time=float(times[0]))
    return np.asarray(ys)[:N], np.asarray(steps)[:N]


def solver_stats() -> dict:
    """Which JAX backend is in use and its devices.

    Returns
    -------
    dict
        ``{"backend": "cpu" | "gpu" | ..., "devices": [str, ...]}``.

    Examples
    --------
    >>> sorted(solver_stats())
    ['backend', 'devices']
    """
    jax, _ = _jax()
    return {"backend": jax.default_backend(), "devices": [str(d) for d in jax.devices()]}
