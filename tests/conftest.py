import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

from ntrailer import Vehicle  # noqa: E402


def random_vehicle(rng: np.random.Generator, n: int, a_sign: int) -> Vehicle:
    """A random vehicle with ``sign(a) = a_sign`` (parameters of order one)."""
    a = {1: rng.uniform(0.1, 0.8), 0: 0.0, -1: -rng.uniform(0.1, 0.8)}[a_sign]
    return Vehicle(n=n, M=rng.uniform(0.5, 3), J0=rng.uniform(0.1, 1), a=a, m=rng.uniform(0.3, 2),
                   J=rng.uniform(0.01, 0.5), ell=rng.uniform(0.5, 2))


@pytest.fixture
def rng():
    return np.random.default_rng(20261212)
