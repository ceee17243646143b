"""Linearisation helpers shared by the analyses: Jacobians and the stability of equilibria (spec §6, §7)."""

from __future__ import annotations

from typing import Callable

import numpy as np

__all__ = ["complex_step_jacobian", "classify"]


def complex_step_jacobian(f: Callable[[np.ndarray], np.ndarray], x: np.ndarray, h: float = 1e-30) -> np.ndarray:
    """Jacobian of an analytic ``f`` at ``x`` by complex steps: ``Im f(x + i h e_j) / h``.

    Exact to rounding (no subtractive cancellation). ``f`` must accept complex arrays of shape
    ``(k, len(x))`` and return ``(k, m)``; all columns are evaluated in one call.

    Parameters
    ----------
    f : callable
        ``(k, len(x))`` complex arrays to ``(k, m)``.
    x : array_like
        Where.
    h : float
        The step (default 1e-30).

    Returns
    -------
    numpy.ndarray, shape (m, len(x))

    Examples
    --------
    >>> complex_step_jacobian(lambda X: X**2, np.array([1.0, 3.0])).tolist()
    [[2.0, 0.0], [0.0, 6.0]]
    """
    x = np.asarray(x, dtype=float)
    X = x[None, :] + 1j * h * np.eye(len(x))
    return (np.imag(f(X)) / h).T


def classify(eigenvalues: np.ndarray, tol: float = 1e-9) -> str:
    """``stable node``, ``unstable node``, ``saddle`` or ``non-hyperbolic`` from real parts
    (real eigenvalues; complex ones are labelled by the signs of their real parts as well).

    Parameters
    ----------
    eigenvalues : array_like
    tol : float
        Real parts within ``tol`` (relative to the largest) count as zero.

    Returns
    -------
    str

    Examples
    --------
    >>> classify([-1.0, -2.0]), classify([1.0, -2.0]), classify([0.0, -1.0])
    ('stable node', 'saddle', 'non-hyperbolic')
    """
    re = np.real(np.asarray(eigenvalues))
    scale = max(1.0, float(np.max(np.abs(re)))) if re.size else 1.0
    if re.size == 0 or np.any(np.abs(re) <= tol * scale):
        return "non-hyperbolic"
    if np.all(re < 0):
        return "stable node"
    if np.all(re > 0):
        return "unstable node"
    return "saddle"
