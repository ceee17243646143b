"""The reference engine: scipy's DOP853 (the method behind ``solve_ivp(method="DOP853")``) on the NumPy field."""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import DOP853

from .. import dynamics, mechanics
from ..vehicle import Vehicle
from . import base
from .base import EngineOptions, EngineResult, Progress, uses_source_field

__all__ = ["ScipyEngine"]


class ScipyEngine(EngineOptions):
    """Dormand–Prince 8(5,3) with ``rtol = atol = tol``; the reference implementation.

    One integration over the whole run, stepped as ``solve_ivp`` steps it, with the samples taken
    from each step's dense output (so the step count is the method's own, and a progress report
    or Ctrl-C can come between steps).

    Parameters
    ----------
    tol : float, optional
        ``rtol = atol`` (default 1e-12).

    Examples
    --------
    >>> from ntrailer import Scipy, State, convoy, simulate
    >>> simulate(convoy(1), State(1.0, 0.2, [0.1]), 1.0, engine=Scipy()).attrs["engine"]
    'scipy'
    """

    name = "scipy"
    default_tol = 1e-12
    min_tol = 100 * float(np.finfo(float).eps)  # scipy's own lower bound on rtol
    batch = False
    events = False

    @staticmethod
    def integrate_rhs(rhs, y0: np.ndarray, times: np.ndarray, tol: float) -> np.ndarray:
        """Any first-order system ``rhs(t, y)`` by DOP853 (``rtol = atol = tol``), sampled at ``times``:
        the route of the first-principles solver (:mod:`ntrailer.verify`), independent of the field."""
        from scipy.integrate import solve_ivp

        sol = solve_ivp(rhs, (times[0], times[-1]), np.asarray(y0, dtype=float), method="DOP853", t_eval=times,
                        rtol=tol, atol=tol)
        if not sol.success:
            raise RuntimeError(f"DOP853 failed: {sol.message}")
        return sol.y.T

    def integrate(self, vehicle: Vehicle, y0: np.ndarray, times: np.ndarray, tol: float,
                  progress: Progress | None = None, inputs=None) -> EngineResult:
        if uses_source_field(vehicle, inputs):
            p = vehicle.params
            rhs = lambda _t, y: dynamics.vector_field(y, p)  # noqa: E731
        else:
            from ..applied import COASTING, drag_force_arrays

            inputs = (inputs or COASTING).for_vehicle(vehicle.n)
            p = mechanics.parameters(vehicle)
            c, f = drag_force_arrays(inputs, vehicle.n)
            F, T, k = inputs.force, inputs.torque, vehicle.n + 5
            work = not inputs.coasting
            if work:
                y0 = np.append(y0, 0.0)  # the work done since times[0], integrated beside the state

            def rhs(t, y):
                return mechanics.vector_field(y, p, force=F(t, y[:k]), torque=T(t, y[:k]), drag=c, axle_force=f,
                                              with_power=work)
        t0 = time.perf_counter()
        out = np.empty((len(times), len(y0)))
        out[0] = y0
        if len(times) == 1:
            return EngineResult(out, 0, 0.0, 0.0)
        i, steps, next_report = 1, 0, time.perf_counter() + base.PROGRESS_INTERVAL
        y = np.asarray(y0, dtype=float)
        # schedules: one solver per piece, restarted at each knot where a schedule changes slope
        for a, b in base.pieces(times, () if inputs is None else inputs.knots()):
            solver = DOP853(rhs, a, y, b, rtol=tol, atol=tol)
            while solver.status == "running":
                solver.step()
                if solver.status == "failed":
                    raise RuntimeError(f"DOP853 failed at t = {solver.t}")
                steps += 1
                j = int(np.searchsorted(times, solver.t, side="right"))
                if solver.status == "finished":
                    j = int(np.searchsorted(times, b, side="right"))
                if j > i:
                    out[i:j] = solver.dense_output()(times[i:j]).T
                    i = j
                if progress is not None and time.perf_counter() > next_report:
                    progress(float(solver.t))
                    next_report = time.perf_counter() + base.PROGRESS_INTERVAL
            y = solver.y
        out[-1] = y
        if progress is not None:
            progress(float(times[-1]))
        return EngineResult(out, steps, 0.0, time.perf_counter() - t0)
