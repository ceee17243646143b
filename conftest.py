"""Shared by the tests and the doctests (``src/ntrailer``): every figure a test or an example draws is closed
after it, so that no run accumulates open figures (matplotlib warns past 20, and warnings are errors here)."""

import sys

import pytest


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")
