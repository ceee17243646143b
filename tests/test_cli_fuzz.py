"""Every numeric flag of the running commands, fuzzed with extreme values (hypothesis): exit 0 or a usage or
input error (2), never a traceback, and never a run past its budget (each engine's step budget ends a hopeless
run with an IntegrationError)."""

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from ntrailer.cli import app

runner = CliRunner(env={"COLUMNS": "250", "NO_COLOR": "1"})

BASE = {
    "simulate": ["--n", "2", "--t-final", "0.5", "--json", "--quiet"],
    "plan": ["--config", "{vehicle}", "--json", "--quiet"],
    "equilibria": ["--n", "2", "--energy", "1.0", "--json"],
    "circles": ["--n", "2", "--a", "0", "--u0", "1.0", "--omega0", "0.3", "--json"],
}
FLAGS = {
    "simulate": ["--u", "--omega", "--alpha", "--energy", "--beta", "--x", "--theta", "--t-final", "--dt", "--tol", "--M",
                 "--J0", "--a", "--m", "--J", "--ell", "--force", "--torque", "--axle-drag", "--axle-force"],
    "plan": ["--width", "--length", "--speed", "--duration", "--ramp", "--dt", "--margin", "--offset"],
    "equilibria": ["--energy", "--M", "--ell"],
    "circles": ["--u0", "--omega0", "--m", "--ell"],
}
VALUES = st.sampled_from(["0", "-0", "5e-324", "1e-320", "1e-300", "-1e-300", "1e-20", "1e20", "1e300", "-1e300",
                          "1.7e308", "inf", "-inf", "nan", "1_0", "9" * 400, "", "x", "pi/0", "1,2", "-1"])
TARGETS = [(cmd, flag) for cmd, flags in FLAGS.items() for flag in flags]


@pytest.fixture(scope="module")
def vehicle_file(tmp_path_factory):
    f = tmp_path_factory.mktemp("fuzz") / "v.toml"
    f.write_text("[vehicle]\nn = 1\na = 0.0\n")  # plan takes its vehicle from a file (it has no --n)
    return str(f)


def test_the_base_commands_run():
    """The base of each command is a valid run, so that a fuzzed flag is what an error answers."""
    import tempfile
    from pathlib import Path

    f = Path(tempfile.mkdtemp()) / "v.toml"
    f.write_text("[vehicle]\nn = 1\na = 0.0\n")
    for cmd, base in BASE.items():
        res = runner.invoke(app, [cmd, *[str(f) if a == "{vehicle}" else a for a in base]])
        assert res.exit_code == 0, (cmd, res.output[-500:])


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                  HealthCheck.function_scoped_fixture])
@given(target=st.sampled_from(TARGETS), value=VALUES)
def test_no_flag_value_gives_a_traceback(vehicle_file, target, value):
    cmd, flag = target
    base = [vehicle_file if a == "{vehicle}" else a for a in BASE[cmd]]
    if cmd == "plan" and flag in ("--offset",):
        args = [cmd, *base, "--replay", flag, value]
    else:
        args = [cmd, *base, flag, value]
    res = runner.invoke(app, args)
    assert res.exit_code in (0, 2), (args, res.exit_code, res.output[-500:], repr(res.exception))
    assert "Traceback" not in res.output, (args, res.output[-500:])
    if res.exit_code == 2 and res.exception is not None and not isinstance(res.exception, SystemExit):
        pytest.fail(f"{args}: {res.exception!r}")
