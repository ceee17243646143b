"""Shared by the tests and the doctests (``src/ntrailer``).

Compiled integrators are cached per checkout (``.pytest_cache/ntrailer``), not in the user's home, whichever
of tests and doctests a worker runs first. Every figure a test or an example draws is closed after it, so that
no run accumulates open figures (matplotlib warns past 20, and warnings are errors here).
"""

import os
import sys
from pathlib import Path

import pytest

os.environ.setdefault("NTRAILER_CACHE", str(Path(__file__).parent / ".pytest_cache" / "ntrailer"))


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")
