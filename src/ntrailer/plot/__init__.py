"""Figures (matplotlib; the headless 'Agg' backend unless the user chose one): one module per kind of figure, each a function that
returns the figure (and the numbers it draws); files are written through :mod:`ntrailer.io`.

A new kind of figure is one module here (``common`` holds the shared drawing helpers; ``figure_data`` the
numbers a figure draws, so that tests can check them without pixels)."""

from .common import save_figure, show
from .trajectory import plot_trajectory

__all__ = ["plot_trajectory", "save_figure", "show"]
