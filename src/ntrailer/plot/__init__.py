"""Figures (matplotlib, headless 'Agg' backend): one module per kind of figure, each a function that
returns the figure (and the numbers it draws); files are written through :mod:`ntrailer.io`."""

from .common import save_figure
from .trajectory import plot_trajectory

__all__ = ["plot_trajectory", "save_figure"]
