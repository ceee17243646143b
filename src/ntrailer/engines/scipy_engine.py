"""The reference engine: scipy's DOP853 (the method behind ``solve_ivp(method="DOP853")``) on the NumPy field."""

from __future__ import annotations

import numpy as np
from scipy.integrate import DOP853

from .. import dynamics, mechanics
from ..errors import IntegrationError
from ..vehicle import Vehicle
from . import base
from ..applied import COASTING
from .packing import input_values
from .base import Engine, uses_source_field

__all__ = ["ScipyEngine"]


class ScipyEngine(Engine):
    """Dormand–Prince 8(5,3) with ``rtol = atol = tol``; the reference implementation.

    One integration over the whole run, stepped as ``solve_ivp`` steps it, with the samples taken
    from each step's dense output (so the step count is the method's own, and a progress report
    or Ctrl-C can come between steps).

    Parameters
    ----------
    tol : float, optional
        ``rtol = atol`` (default 1e-12).
    max_steps : int, optional
        The run's step budget (default 50,000; the demo's run takes about 2,000).
    max_seconds : float, optional
        The run's budget of wall-clock seconds (default 60: a hopeless run ends within a minute).

    Examples
    --------
    >>> from ntrailer import Scipy, State, convoy, simulate
    >>> simulate(convoy(1), State(1.0, 0.2, [0.1]), 1.0, engine=Scipy()).attrs["engine"]
    'scipy'
    """

    name = "scipy"
    default_tol = 1e-12
    min_tol = 100 * float(np.finfo(float).eps)  # scipy's own lower bound on rtol
    default_max_steps = 50_000  # 15-35 s of DOP853 steps on small convoys; a long run asks for more
    default_max_seconds = 60.0  # the forced general field's 50,000 steps take minutes: a hopeless run ends sooner
    batch = False
    events = False
    signals = ("constant", "sine", "schedule", "function")

    @staticmethod
    def integrate_rhs(rhs, y0: np.ndarray, times: np.ndarray, tol: float) -> np.ndarray:
        """Any first-order system ``rhs(t, y)`` by DOP853 (``rtol = atol = tol``), sampled at ``times``:
        the route of the first-principles solver (:mod:`ntrailer.verify`), independent of the field."""
        from scipy.integrate import solve_ivp

        sol = solve_ivp(rhs, (times[0], times[-1]), np.asarray(y0, dtype=float), method="DOP853", t_eval=times,
                        rtol=tol, atol=tol)
        if not sol.success:
            raise IntegrationError(f"DOP853 failed at t = {sol.t[-1]:.6g}: {sol.message}", time=float(sol.t[-1]))
        return sol.y.T

    def start(self, vehicle: Vehicle, inputs, tol: float, times: np.ndarray) -> base.Run:
        return _ScipyRun(vehicle, inputs, tol)


class _ScipyRun(base.Run):
    """DOP853 on the NumPy field, one solver per piece; the field is checked finite at every evaluation
    (a NaN from a Python input would otherwise stall DOP853's step-size loop)."""

    def __init__(self, vehicle: Vehicle, inputs, tol: float) -> None:
        self.tol = tol
        if uses_source_field(vehicle, inputs):
            p = vehicle.source_params
            field = lambda _t, y: dynamics.vector_field(y, p)  # noqa: E731
        else:
            inputs = (inputs or COASTING).for_vehicle(vehicle.n)
            p, k = mechanics.parameters(vehicle), vehicle.n + 5
            self.work = work = not inputs.coasting
            xy = slice(vehicle.n + 2, vehicle.n + 4)
            values = input_values(inputs, vehicle)

            def field(t, y):
                state = y[:k]
                if inputs.calls_python:  # the callable sees the absolute state (the run's is relative to its start)
                    state = state.copy()
                    state[xy] += self.origin
                return mechanics.vector_field(y, p, with_power=work, **values(t, state))

        def rhs(t, y):
            dy = field(t, y)
            if not np.isfinite(dy).all():
                raise base.Stop(t, y, "nonfinite")
            return dy

        self.rhs = rhs

    def advance(self, y, a, b, samples, budget, tick):
        out = np.empty((len(samples), len(y)))
        with np.errstate(all="ignore"):  # a blow-up is reported as an IntegrationError, not as warnings
            return self._advance(y, a, b, samples, budget, tick, out)

    def _advance(self, y, a, b, samples, budget, tick, out):
        i, steps = 0, 0
        solver = DOP853(self.rhs, a, y, b, rtol=self.tol, atol=self.tol)
        while solver.status == "running":
            message = solver.step()
            if solver.status == "failed":
                raise base.Stop(solver.t, solver.y, "failed", f"DOP853: {message}")
            steps += 1
            if steps > budget:
                raise base.Stop(solver.t, solver.y, "budget")
            j = len(samples) if solver.status == "finished" else int(np.searchsorted(samples, solver.t, side="right"))
            if j > i:
                out[i:j] = solver.dense_output()(samples[i:j]).T
                i = j
            if tick is not None:
                tick(solver.t)
        if len(samples) and samples[-1] == b:
            out[-1] = solver.y
        return out, solver.y, steps
