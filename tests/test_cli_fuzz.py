"""Every option of every command, fuzzed with extreme and malformed values (hypothesis): exit 0 or a usage or
input error (2), never a traceback, and never a run past its budget (each engine's step budget ends a hopeless
run with an IntegrationError). The options are read from the command line itself, so a new option is fuzzed
the day it is added."""


import pytest
import typer
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from ntrailer.cli import app

runner = CliRunner(env={"COLUMNS": "250", "NO_COLOR": "1"})
COMMANDS = typer.main.get_command(app).commands

TINY_SWEEP = """[base.vehicle]
n = 1
[base.run]
t_final = 1.0
[vary]
"initial.omega" = { start = 0.2, stop = 0.8, num = 2 }
[sweep]
observables = ["energy_error"]
"""
# a valid, quick run of each command; "{name}" is a file of the fixture below
BASE = {
    "simulate": ["--n", "2", "--t-final", "0.5", "--json", "--quiet"],
    "plan": ["--config", "{vehicle}", "--json", "--quiet"],
    "equilibria": ["--n", "2", "--energy", "1.0", "--json"],
    "circles": ["--n", "2", "--a", "0", "--u", "1.0", "--omega", "0.3", "--json"],
    "one-trailer": ["--energy", "1.0", "--omega", "0.3", "--json"],
    "nonholonomy": ["--n", "2", "--json"],
    "verify": ["--n-max", "0", "--t-final", "0.1", "--json"],
    "derive": ["--n", "1"],
    "figures": ["--plot", "{figures}"],
    "animate": ["{run}", "--plot", "{gif}", "--frames", "2", "--overwrite"],
    "export": ["{run}", "--out", "{csv}", "--overwrite"],
    "sweep": ["{spec}", "--out", "{store}", "--scheduler", "synchronous", "--quiet"],
    "plot-sweep": ["{store}", "--plot", "{png}", "--overwrite"],
    "montecarlo": ["{plan}", "--runs", "2", "--scheduler", "synchronous", "--json", "--quiet"],
    "identify": ["{log}", "--config", "{vehicle}", "--json"],
    "explore": [],  # it serves until stopped: only values that are not a port are given (below)
}
# options whose fuzzing needs a partner option to mean anything
PARTNERS = {("plan", "--offset"): ["--replay"], ("plan", "--model-error"): ["--replay"],
            ("plan", "--scene"): ["--method", "optimal"], ("plan", "--scene-file"): ["--method", "optimal"],
            ("plan", "--preset"): ["--method", "optimal"]}
NUMBERS = ["0", "-0", "5e-324", "1e-320", "1e-300", "-1e-300", "1e-20", "1e20", "1e300", "-1e300", "1.7e308", "inf",
           "-inf", "nan", "1_0", "9" * 400, "-1", "pi/0", "1,2", "1,nan"]
STRINGS = ["", "x", " ", "\t", "a" * 5000, "--", "../" * 20 + "etc/passwd", "/dev/zero", "/", ".", "/nonexistent/x.nc",
           "x.nc", "é", "1e300", "nan"]
VALUES = st.sampled_from(NUMBERS + STRINGS)
TARGETS = sorted((name, p.opts[0]) for name, cmd in COMMANDS.items() for p in cmd.params
                 if p.param_type_name == "option" and not p.is_flag and p.name != "help")


def test_every_command_has_a_base_and_every_option_is_a_target():
    assert set(BASE) == set(COMMANDS)
    assert len(TARGETS) > 90 and ("sweep", "--scheduler") in TARGETS and ("explore", "--port") in TARGETS


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("fuzz")
    f = {"vehicle": root / "v.toml", "spec": root / "tiny.toml", "store": root / "t.zarr", "run": root / "r.nc",
         "gif": root / "a.gif", "png": root / "p.png", "figures": root / "figures", "csv": root / "r.csv",
         "plan": root / "plan.nc", "log": root / "log.nc"}
    f["vehicle"].write_text("[vehicle]\nn = 1\na = 0.0\n")  # plan takes its vehicle from a file (it has no --n)
    f["spec"].write_text(TINY_SWEEP)
    assert runner.invoke(app, ["sweep", str(f["spec"]), "--out", str(f["store"]), "--scheduler", "synchronous",
                               "--quiet"]).exit_code == 0
    assert runner.invoke(app, ["simulate", "--n", "1", "--t-final", "1", "--out", str(f["run"]),
                               "--quiet"]).exit_code == 0
    assert runner.invoke(app, ["simulate", "--n", "1", "--t-final", "2", "--dt", "0.1", "--force", "0.1", "--torque",
                               "0.05", "--out", str(f["log"]), "--quiet"]).exit_code == 0
    assert runner.invoke(app, ["plan", "--config", str(f["vehicle"]), "--maneuver", "lane-change", "--length", "8",
                               "--width", "1", "--out", str(f["plan"]), "--quiet"]).exit_code == 0
    return {k: str(v) for k, v in f.items()} | {"root": root}


def args_of(files, cmd, extra=()):
    return [cmd, *[files[a[1:-1]] if a.startswith("{") else a for a in BASE[cmd]], *extra]


def test_the_base_commands_run(files, monkeypatch):
    """The base of each command is a valid run, so that a fuzzed option is what an error answers."""
    monkeypatch.chdir(files["root"])
    for cmd in BASE:
        if cmd == "explore":
            continue
        res = runner.invoke(app, args_of(files, cmd))
        assert res.exit_code == 0, (cmd, res.output[-500:])


def is_a_port(value: str) -> bool:
    try:
        return 0 <= int(value) <= 65535
    except ValueError:
        return False


@settings(max_examples=150, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(target=st.sampled_from(TARGETS), value=VALUES)
def test_no_option_value_gives_a_traceback(files, monkeypatch, target, value):
    cmd, flag = target
    if cmd == "explore" and is_a_port(value):
        value = "65536"  # a valid port would start the server; the range is what is probed
    monkeypatch.chdir(files["root"])  # relative outputs land in the fixture's folder
    args = args_of(files, cmd, [*PARTNERS.get(target, []), flag, value])
    res = runner.invoke(app, args)
    if cmd == "verify" and res.exit_code == 1:  # its documented answer to a threshold the check does not meet
        assert '"ok": false' in res.output, res.output[-500:]
        return
    assert res.exit_code in (0, 2), (args, res.exit_code, res.output[-500:], repr(res.exception))
    assert "Traceback" not in res.output, (args, res.output[-500:])
    if res.exit_code == 2 and res.exception is not None and not isinstance(res.exception, SystemExit):
        pytest.fail(f"{args}: {res.exception!r}")
