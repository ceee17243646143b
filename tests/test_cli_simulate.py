"""`ntrailer simulate`: configuration, overrides, outputs, and every bad input of the issue."""

import json
import os

import pytest
import xarray as xr
from typer.testing import CliRunner

from ntrailer.cli import app

runner = CliRunner(env={"COLUMNS": "250", "NO_COLOR": "1"})


def run(*args):
    return runner.invoke(app, ["simulate", *map(str, args)])


def write(path, text):
    path.write_text(text)
    return path


def test_config_and_flag_overrides(tmp_path):
    cfg = write(tmp_path / "s.toml", """
[vehicle]
n = 2
M = 1.5
J0 = 0.5
a = 0.2
m = 0.8
J = 0.1
ell = 1.2
[initial]
u = 1.0
omega = 0.3
alpha = [0.1, -0.2]
[run]
t_final = 5.0
dt = 0.5
engine = "scipy"
""")
    out = tmp_path / "run.nc"
    res = run("--config", cfg, "--M", 2.5, "--engine", "heyoka", "--out", out, "--json", "--quiet")
    assert res.exit_code == 0, res.output
    info = json.loads(res.stdout)
    assert info["engine"] == "heyoka"
    for key in ("energy_initial", "energy_final", "max_rel_energy_error", "steps", "engine", "tol", "compile_s", "wall_s"):
        assert key in info
    ds = xr.open_dataset(out)
    assert ds.attrs["M"] == 2.5 and ds.attrs["ell"] == 1.2 and ds.sizes["time"] == 11
    assert abs(info["energy_initial"] - float(ds.energy[0])) < 1e-15
    ds.close()


def test_energy_and_torus_angles(tmp_path):
    res = run("--n", 1, "--energy", 2.0, "--beta", 0.3, "--alpha", "0.4", "--t-final", 1, "--json")
    assert res.exit_code == 0, res.output
    assert abs(json.loads(res.stdout)["energy_initial"] - 2.0) < 1e-13


def test_plot_written(tmp_path):
    png = tmp_path / "run.png"
    res = run("--n", 2, "--t-final", 3, "--plot", png)
    assert res.exit_code == 0, res.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


BAD = [
    (["--n", -1], ["`n`", "-1", ">= 0"]),
    (["--n", "1.5"], ["`n`", "1.5", "integer"]),
    (["--M", 0], ["`M`", "0.0", "> 0"]),
    (["--M", -2], ["`M`", "-2.0", "> 0"]),
    (["--n", 1, "--alpha", "0.1", "--m", 0], ["`m`", "0.0", "> 0 when n >= 1"]),
    (["--J", -0.1], ["`J`", "-0.1", ">= 0"]),
    (["--J0", -0.1], ["`J0`", "-0.1", ">= 0"]),
    (["--J0", 0, "--a", 0], ["J0 + M*a**2", "> 0"]),
    (["--ell", 0], ["`ell`", "0.0", "> 0"]),
    (["--M", "nan"], ["`M`", "nan", "finite"]),
    (["--u", "inf"], ["`u`", "inf", "finite"]),
    (["--alpha", "0.1,0.2"], ["`alpha`", "n = 3", "got 2"]),
    (["--alpha", "0.1,zz,0.3"], ["alpha[2]", "zz"]),
    (["--t-final", 0], ["`t_final`", "0.0", "> 0"]),
    (["--t-final", -5], ["`t_final`", "-5.0", "> 0"]),
    (["--dt", 0], ["`dt`", "0.0", "(0, t_final]"]),
    (["--t-final", 1, "--dt", 2], ["`dt`", "2.0", "(0, t_final]"]),
    (["--t-final", 1e6, "--dt", 1e-6], ["`dt`", "GiB", "samples"]),
    (["--engine", "rk4"], ["'rk4' is not one of 'auto', 'heyoka', 'scipy', 'jax'"]),
    (["--engine", "scipy", "--tol", 1e-20], ["`tol`", "1e-20"]),
    (["--energy", 0, "--n", 0], ["`energy`", "0.0", "> 0"]),
    (["--energy", -1], ["`energy`", "-1.0", "> 0"]),
    (["--energy", 1, "--u", 1], ["[initial]", "energy", "u", "(energy, omega, alpha)"]),
    (["--energy", 1, "--omega", 5, "--n", 0], ["`omega`", "5.0", "at most"]),
]


@pytest.mark.parametrize("args,needles", BAD, ids=[" ".join(map(str, a)) for a, _ in BAD])
def test_bad_input(tmp_path, args, needles):
    out, png = tmp_path / "run.nc", tmp_path / "run.png"
    res = run(*args, "--out", out, "--plot", png)
    assert res.exit_code != 0
    text = res.output
    for needle in needles:
        assert needle in text, (needle, text)
    assert sorted(os.listdir(tmp_path)) == []


TOML_BAD = [
    ("[vehicle]\nn = 2\nweight = 1.0\n", ["unknown key", "'weight'", "[vehicle]", "allowed"]),
    ("[vehicel]\nn = 2\n", ["unknown table", "'vehicel'"]),
    ("[initial]\nalpah = [0.1]\n", ["unknown key", "'alpah'", "[initial]"]),
    ("[run]\nt_finall = 3.0\n", ["unknown key", "'t_finall'", "[run]"]),
    ("[vehicle]\nM = \"heavy\"\n", ["`M`", "'heavy'", "real number"]),
    ("[vehicle]\nn = 1.5\n", ["`n`", "1.5", "integer"]),
    ("[vehicle]\nn = \"3\"\n", ["`n`", "'3'", "integer"]),
    ("[initial]\nalpha = 0.3\n", ["`alpha`", "0.3", "list"]),
    ("[run]\nt_final = \"long\"\n", ["`t_final`", "'long'", "real number"]),
    ("[run]\nengine = 3\n", ["`engine`", "3", "string"]),
    ("[vehicle\nn = 2\n", ["not valid TOML"]),
]


@pytest.mark.parametrize("text,needles", TOML_BAD, ids=[t.split("\n")[1] or t for t, _ in TOML_BAD])
def test_bad_toml(tmp_path, text, needles):
    cfg = write(tmp_path / "s.toml", text)
    out = tmp_path / "run.nc"
    res = run("--config", cfg, "--out", out)
    assert res.exit_code != 0
    for needle in needles:
        assert needle in res.output, (needle, res.output)
    assert not out.exists()


def test_existing_output_needs_overwrite(tmp_path):
    out = tmp_path / "run.nc"
    out.write_text("precious")
    res = run("--t-final", 1, "--out", out)
    assert res.exit_code != 0 and "--overwrite" in res.output
    assert out.read_text() == "precious"
    res = run("--t-final", 1, "--out", out, "--overwrite")
    assert res.exit_code == 0, res.output
    assert xr.open_dataset(out).sizes["time"] == 1001


def test_interrupted_write_leaves_nothing(tmp_path, monkeypatch):
    def boom(self, path, *a, **k):
        with open(path, "wb") as fh:
            fh.write(b"partial")
        raise KeyboardInterrupt

    monkeypatch.setattr(xr.Dataset, "to_netcdf", boom)
    res = run("--t-final", 1, "--out", tmp_path / "run.nc")
    assert res.exit_code == 130 and "interrupted" in res.output
    assert os.listdir(tmp_path) == []


# Ctrl-C and SIGTERM during a real run: tests/test_reliability.py (the signal follows the progress line).


def test_progress_bar_renders():
    """What a terminal shows: the label and the time reached over the total; nothing when disabled."""
    import io

    from rich.console import Console

    from ntrailer.cli import ProgressBar

    screen = io.StringIO()
    bar = ProgressBar(10.0, enabled=True, delay=0.0, console=Console(file=screen, force_terminal=True, width=100))
    for t in (1.0, 5.0, 10.0):
        bar(t)
    bar.close()
    assert "integrating" in screen.getvalue() and "10 / 10" in screen.getvalue()
    quiet_screen = io.StringIO()
    quiet = ProgressBar(10.0, enabled=False, delay=0.0, console=Console(file=quiet_screen, force_terminal=True))
    quiet(5.0)
    quiet.close()
    assert quiet_screen.getvalue() == ""


def test_a_bar_appears_on_a_terminal_before_any_progress_has_come():
    """A first run's compile reports nothing for a while: the bar (its spinner and clock) is drawn all the same once
    its moment has passed, and goes when closed."""
    import io
    import threading

    from rich.console import Console

    from ntrailer.cli.common import ProgressBar

    screen = io.StringIO()
    bar = ProgressBar(40.0, enabled=True, delay=0.0, console=Console(file=screen, force_terminal=True, width=100))
    shown = threading.Event()
    for _ in range(1000):  # wait for the drawing itself (an observable event), bounded
        if "integrating" in screen.getvalue():
            shown.set()
            break
        shown.wait(0.01)
    bar.close()
    assert shown.is_set() and "0 / 40" in screen.getvalue()
    bar.close()  # closing twice is harmless


def test_stages_keep_their_lines_under_a_spinner_on_a_terminal_and_are_lines_when_piped(capsys):
    """A terminal sees each stage's line kept and a spinner naming the command with its elapsed time (cleared at the
    end); piped, the lines alone on stderr; --quiet, nothing."""
    import io

    from rich.console import Console

    from ntrailer.cli.common import Stages

    screen = io.StringIO()
    with Stages("planning", enabled=True, console=Console(file=screen, force_terminal=True, width=100)) as say:
        say("straight start: objective 12.3")
        say("mesh of 40 intervals: 34 IPOPT iterations in 0.78 s")
    shown = screen.getvalue()
    assert "planning" in shown and "0:00:0" in shown  # the spinner's label and its clock
    assert shown.index("straight start") < shown.index("mesh of 40")
    assert capsys.readouterr().err == ""
    with Stages("planning", enabled="lines") as say:
        say("straight start: objective 12.3")
    assert capsys.readouterr().err == "  straight start: objective 12.3\n"
    with Stages("planning", enabled=False) as say:
        say("straight start")
    assert capsys.readouterr().err == ""


def test_energy_with_yaw_rate(tmp_path):
    res = run("--n", 1, "--a", 0, "--energy", 1.5, "--omega", 0.8, "--alpha", "0.2", "--t-final", 1, "--json")
    assert res.exit_code == 0, res.output
    info = json.loads(res.stdout)
    assert abs(info["energy_initial"] - 1.5) < 1e-13


def test_piped_progress_says_a_stage_that_ended_well_and_nothing_for_one_that_failed(capsys):
    """A failing command's stderr stays its one ``error:`` line; a stage that ended well is one line."""
    from ntrailer.cli.common import ProgressBar

    bar = ProgressBar(40.0, enabled="lines", delay=0.0)
    bar(20.0)
    bar(40.0)
    bar.close()
    assert capsys.readouterr().err.startswith("integrating: 40 in ")
    bar = ProgressBar(40.0, enabled="lines", delay=0.0)
    with pytest.raises(RuntimeError):
        try:
            bar(20.0)
            raise RuntimeError("the run failed")
        finally:
            bar.close()
    assert capsys.readouterr().err == ""
    bar = ProgressBar(40.0, enabled=False, delay=0.0)  # --quiet
    bar(40.0)
    bar.close()
    assert capsys.readouterr().err == ""
