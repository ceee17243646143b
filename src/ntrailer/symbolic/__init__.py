"""Symbolic mechanics (SymPy): Hamel's equations with nonholonomic constraints, Lie brackets,
and the derivation of the reduced equations [3.1] for a given n.

``hamel`` owns the machinery, ``examples`` the mechanical systems built with it, ``display`` the readable
forms ``ntrailer derive`` prints. A new symbolic derivation goes in ``examples`` (a system) or a module
of its own here, imported below."""

from .examples import chaplygin_sleigh, n_trailer, n_trailer_lagrangian, pendulum
from .hamel import HamelSystem, hamel_equations, lie_bracket

__all__ = ["lie_bracket", "hamel_equations", "HamelSystem", "pendulum", "chaplygin_sleigh", "n_trailer",
           "n_trailer_lagrangian"]
