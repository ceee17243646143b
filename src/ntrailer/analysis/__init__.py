"""Analyses built on the dynamics: equilibria (spec §6), circles for a = 0 (§7), the one-trailer theory
(§8), nonholonomy (§9), and the linearisation they share (``linear``).

A new analysis is one module here: it calls the dynamics and the engines (never the presentation), cites
the spec's equations it implements, and is re-exported below when it is public."""

from .circles import Circle, CircleSet, circles
from .equilibria import Equilibrium, equilibria, iter_equilibria

__all__ = ["equilibria", "iter_equilibria", "Equilibrium", "circles", "Circle", "CircleSet"]
