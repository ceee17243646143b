"""The trajectory's accessor: one import for the Python quick start."""

import xarray as xr

from ntrailer import State, convoy, simulate, summary
from ntrailer.io import load_trajectory


def test_accessor_round_trip(tmp_path):
    traj = simulate(convoy(2), State(1.0, 0.3, [0.1, -0.1]), 3.0, dt=0.1)
    acc = traj.ntrailer
    assert acc.vehicle == convoy(2)
    assert acc.summary() == summary(traj)
    fig = acc.plot(tmp_path / "run.png")
    assert (tmp_path / "run.png").stat().st_size > 0 and fig.axes
    acc.save(tmp_path / "run.nc")
    back = load_trajectory(tmp_path / "run.nc")
    assert back.ntrailer.vehicle == convoy(2)
    xr.testing.assert_allclose(back.axle_x, traj.axle_x)
    acc.animate(tmp_path / "run.gif", frames=3)
    assert (tmp_path / "run.gif").read_bytes()[:3] == b"GIF"


def test_results_are_frozen_records_that_read_as_mappings():
    import dataclasses
    import json

    import pytest

    traj = simulate(convoy(1), State(1.0, 0.2, [0.1]), 1.0)
    info = summary(traj)
    assert info.steps == info["steps"] and dict(info) == info.to_dict() and {**info}["n"] == 1
    assert json.loads(json.dumps(info.to_dict()))["samples"] == 1001
    with pytest.raises(dataclasses.FrozenInstanceError):
        info.steps = 0
    with pytest.raises(KeyError):
        info["no such field"]
