"""Vehicle validation, presets, TOML round trip; states and torus angles [3.25]."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ntrailer import NTrailerError, State, Vehicle, chaplygin_sleigh, convoy, from_torus, one_trailer, to_torus
from ntrailer.dynamics import inertia_R


def test_presets():
    assert chaplygin_sleigh().n == 0
    assert one_trailer().n == 1 and one_trailer().a == 0.0
    assert one_trailer().J < one_trailer().m * one_trailer().ell ** 2  # [3.35]
    assert convoy(7).n == 7


def test_vehicle_is_immutable():
    v = convoy(2)
    with pytest.raises(Exception):
        v.M = 3.0
    assert v.replace(M=3.0).M == 3.0 and v.M == 2.0


@pytest.mark.parametrize("field,value,needle", [
    ("n", -1, "`n`"), ("n", 2.0, "without a decimal point"), ("n", True, "`n`"), ("M", 0.0, "`M`"),
    ("m", -1.0, "`m`"), ("J", -1e-3, "`J`"), ("J0", -1.0, "`J0`"), ("ell", 0.0, "`ell`"),
    ("a", math.inf, "finite"), ("J", math.nan, "finite"), ("M", "1", "real number"),
])
def test_vehicle_rejects(field, value, needle):
    with pytest.raises(NTrailerError, match=needle.replace("`", "`?")):
        convoy(2).replace(**{field: value})


def test_sleigh_may_have_any_trailer_mass():
    assert Vehicle(n=0, M=1, J0=1, a=0, m=0, J=0, ell=1).n == 0


def test_toml_round_trip(tmp_path):
    from ntrailer.io import save_vehicle

    v = convoy(4, a=-0.25)
    save_vehicle(v, tmp_path / "v.toml")
    assert Vehicle.from_toml(tmp_path / "v.toml") == v
    (tmp_path / "bad.toml").write_text("[vehicle]\nn = 1\nM = 1\nJ0 = 1\na = 0\nm = 1\nJ = 0\nell = 1\nwheels = 4\n")
    with pytest.raises(NTrailerError, match="unknown key"):
        Vehicle.from_toml(tmp_path / "bad.toml")


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 6), st.floats(0.01, 10), st.floats(-math.pi, math.pi), st.data())
def test_torus_round_trip(n, E, beta, data):
    v = convoy(n)
    alpha = data.draw(st.lists(st.floats(-math.pi, math.pi), min_size=n, max_size=n))
    s = from_torus(v, E, beta, alpha)
    # [3.25] by hand
    R = float(inertia_R(np.array(alpha), v.source_params))
    assert math.isclose(s.u, math.sqrt(2 * E / R) * math.cos(beta), rel_tol=1e-14, abs_tol=1e-14)
    assert math.isclose(0.5 * (R * s.u**2 + v.I0 * s.omega**2), E, rel_tol=1e-13)
    t = to_torus(v, s)
    assert math.isclose(t.energy, E, rel_tol=1e-13)
    assert abs(math.remainder(t.beta - beta, 2 * math.pi)) < 1e-9
    assert t.alpha == tuple(alpha)


def test_state_checks_alpha_length():
    with pytest.raises(NTrailerError, match="n = 2"):
        State(1.0, 0.0, [0.1]).check(convoy(2))
    with pytest.raises(NTrailerError, match=r"alpha\[2\]"):
        State(1.0, 0.0, [0.1, math.nan])


def test_a_vehicle_carries_its_footprint_through_files_datasets_and_the_explorer(tmp_path):
    """The footprint (spec §14's f_i, r_i, w_i) is the vehicle's: validated by name, kept by TOML, NetCDF and
    replace, given by every preset, and the one the explorer draws (the planner's: tests/test_optimal.py)."""
    import json

    from ntrailer import presets, simulate
    from ntrailer.explorer.api import bodies
    from ntrailer.io import load_trajectory, save_vehicle, write_netcdf
    from ntrailer.schema import vehicle_of

    rows = [[1.5, 0.5, 1.0], [0.6, 0.4, 0.9]]
    v = Vehicle(mass=[2.0, 1.0], inertia=[1.0, 0.5], com=[0.2, 0.0], drawbar=[1.2], hitch_offset=[0.3], footprint=rows)
    assert v.footprints.tolist() == rows and v.to_dict()["footprint"] == rows
    assert convoy(1).footprint is None and convoy(1).footprints.shape == (2, 3)  # the drawings' default
    save_vehicle(v, tmp_path / "v.toml")
    assert Vehicle.from_toml(tmp_path / "v.toml") == v
    write_netcdf(simulate(v, State(0.5, 0.0, [0.0]), 1.0, dt=0.5), tmp_path / "r.nc")
    assert vehicle_of(load_trajectory(tmp_path / "r.nc")) == v
    assert v.replace(mass=[3.0, 1.0]).footprint == v.footprint and v.replace(footprint=None).footprint is None
    for bad, field in [([[1.0, 0.5, 1.0]], "footprint"), ([[1.0, -1.0, 1.0], [1, 1, 1]], "footprint[0]"),
                       ([[1.0, 0.5, 1.0], [1, 1, -1]], "footprint[1][2]"), ("wide", "footprint")]:
        with pytest.raises(NTrailerError) as info:
            v.replace(footprint=bad)
        assert info.value.field == field
    for name in presets.PRESETS:  # every preset has its rectangles, and the planner's scene uses them
        p = presets.preset(name)
        want = [[f.front, f.rear, f.width] for f in presets.FOOTPRINTS[name]]
        assert p.footprints.tolist() == want
        assert bodies(p)["footprints"] == want
        json.dumps(bodies(p))
