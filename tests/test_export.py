"""`ntrailer export` and traj.ntrailer.export: a run as a table, one row per sample, units in the header."""

import csv
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from ntrailer import State, convoy, simulate
from ntrailer.cli import app


@pytest.fixture(scope="module")
def run():
    return simulate(convoy(2), State(1.0, 0.3, [0.1, -0.1]), 2.0, dt=0.1)


def test_the_csv_has_a_row_per_sample_and_every_column_s_unit(run, tmp_path):
    out = run.ntrailer.export(tmp_path / "r.csv")
    with open(out, newline="") as fh:
        rows = list(csv.reader(fh))
    header, body = rows[0], np.array(rows[1:], dtype=float)
    assert len(body) == run.sizes["time"]
    assert header[0] == "time [time]" and "axle_x_2 [length]" in header and "alpha_1 [rad]" in header
    col = header.index("axle_y_1 [length]")
    assert np.array_equal(body[:, col], run.axle_y.values[:, 1])  # repr round-trips every float exactly
    assert np.array_equal(body[:, header.index("energy [mass length^2 / time^2]")], run.energy.values)


def test_the_json_has_columns_units_and_rows(run, tmp_path):
    data = json.loads(run.ntrailer.export(tmp_path / "r.json").read_text())
    assert data["units"]["u"] == "length / time" and len(data["rows"]) == run.sizes["time"]
    assert data["rows"][3][data["columns"].index("theta")] == float(run.theta[3])


def test_the_command_writes_beside_the_run_and_refuses_what_it_cannot(run, tmp_path):
    nc = tmp_path / "r.nc"
    run.ntrailer.save(nc)
    res = CliRunner().invoke(app, ["export", str(nc), "--to", "json"])
    assert res.exit_code == 0 and (tmp_path / "r.json").exists(), res.output
    res = CliRunner().invoke(app, ["export", str(nc), "--to", "json"])
    assert res.exit_code == 2 and "exists" in res.output  # no silent overwrite
    res = CliRunner().invoke(app, ["export", str(nc), "--to", "xlsx", "--out", str(tmp_path / "r.xlsx")])
    assert res.exit_code == 2 and res.output.startswith("error:") and not (tmp_path / "r.xlsx").exists()
    assert "csv, json, parquet" in res.output


def test_the_parquet_table_carries_each_column_s_unit_in_name_and_metadata(run, tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    nc = tmp_path / "r.nc"
    run.ntrailer.save(nc)
    res = CliRunner().invoke(app, ["export", str(nc), "--to", "parquet"])
    assert res.exit_code == 0, res.output
    frame = pq.read_table(tmp_path / "r.parquet")
    assert frame.num_rows == run.sizes["time"] and frame.schema.metadata[b"unit_system"] == b"unit-free"
    field = frame.schema.field("axle_x_2 [length]")
    assert field.metadata[b"unit"] == b"length"
    assert np.array_equal(frame.column("axle_x_2 [length]").to_numpy(), run.axle_x.values[:, 2])


def test_parquet_without_pyarrow_is_one_clear_error_and_no_file(run, tmp_path, monkeypatch):
    import sys

    from ntrailer.errors import NTrailerError

    monkeypatch.setitem(sys.modules, "pyarrow", None)  # import pyarrow now raises ImportError
    with pytest.raises(NTrailerError, match=r"pyarrow: pip install \"ntrailer\[parquet\]\""):
        run.ntrailer.export(tmp_path / "r.parquet")
    assert not (tmp_path / "r.parquet").exists()
