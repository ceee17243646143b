"""The engines' one run loop (ntrailer.engines.base.Engine): what every engine now shares.

Blow-ups end in IntegrationError (library) or one ``error:`` line, exit 2, nothing written (CLI); each
engine has a step budget; jax takes schedules; ``auto`` chooses by the work and says why. Expected values
come from another engine (scipy's DOP853, the reference) or from the inputs themselves, never from the
engine under test.
"""

import subprocess
import sys

import numpy as np
import pytest

from ntrailer import Heyoka, Inputs, Jax, Schedule, Scipy, Sine, State, Vehicle, convoy, simulate
from ntrailer.ensemble import ensemble
from ntrailer.engines import ENGINES, choose
from ntrailer.engines.base import Engine, state_names
from ntrailer.errors import IntegrationError, NTrailerError

TRUCK = Vehicle(mass=[2.0, 1.0, 0.8], inertia=[0.5, 0.2, 0.1], com=[0.3, 0.1, 0.0], drawbar=[1.2, 1.0],
                hitch_offset=[0.3, -0.2])
START = State(1.0, 0.2, [0.1, 0.0])
CLI = [sys.executable, "-m", "ntrailer.cli"]


def capped_child(args, cwd, timeout=120, memory=6 << 30):
    """Run ``args`` under a memory cap (prlimit) and a timeout: no probe can take the machine down."""
    return subprocess.run(["prlimit", f"--as={memory}", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout)


def test_every_engine_is_a_subclass_of_the_one_skeleton_and_declares_what_it_takes():
    for name, cls in ENGINES.items():
        assert issubclass(cls, Engine) and cls.name == name
        assert "integrate" not in vars(cls), f"{name} writes its own run loop"
        assert set(cls.signals) <= {"constant", "sine", "schedule", "function"}


@pytest.mark.parametrize("engine", ["heyoka", "scipy", "jax"])
def test_a_blow_up_is_an_integration_error_with_the_time_and_the_component(engine):
    # a state whose energy overflows a float at once (the public State refuses such speeds up front; the
    # engines' own guard is what is tested here)
    eng = ENGINES[engine]()
    y0 = np.array([1e160, 1e160, 0.1, 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(IntegrationError) as info:
        eng.integrate(TRUCK, y0, np.linspace(0.0, 5.0, 11), eng.default_tol, inputs=Inputs(force=1.0))
    err = info.value
    assert isinstance(err, NTrailerError)
    assert 0.0 <= err.time <= 5.0
    assert err.component in state_names(2, work=True)
    assert "too large for this convoy" in str(err)


def test_huge_traction_or_speeds_are_refused_before_any_work():
    for build in (lambda: Inputs(force=1e200), lambda: State(1e200, 0.0, [0.0, 0.0]),
                  lambda: TRUCK.replace(mass=[1e-200, 1.0, 1.0]), lambda: Inputs(force=Sine(0.0, 1.0, 1e-300))):
        with pytest.raises(NTrailerError, match="rescale the units"):
            build()


@pytest.mark.parametrize("engine", ["heyoka", "scipy", "jax"])
@pytest.mark.parametrize("flags", [["--force", "1e200"], ["--u", "1e20", "--t-final", "1"], ["--omega", "1e300"],
                                   ["--axle-drag", "1e300"]])
def test_the_cli_shows_an_extreme_run_as_one_line_exit_2_and_writes_nothing(engine, flags, tmp_path):
    if engine == "scipy" and flags[0] == "--u":
        pytest.skip("scipy spends its whole step budget on u = 1e20 (half a minute): the budget test covers it")
    res = capped_child([*CLI, "simulate", *flags, "--engine", engine, "--out", "run.nc", "--quiet"], tmp_path)
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    if res.returncode == 0:  # a run that is extreme but finite (u = 1e20) may succeed: then its file is whole
        assert (tmp_path / "run.nc").is_file() and not lines, res.stderr
        return
    assert res.returncode == 2, res.stderr
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    assert "Traceback" not in res.stderr and "Warning" not in res.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("engine", [Heyoka(max_steps=5), Scipy(max_steps=5), Jax(max_steps=5)])
def test_every_engine_stops_at_its_step_budget(engine):
    # t = 200 of a forced truck needs hundreds of steps on every engine
    with pytest.raises(IntegrationError, match="needed more than (its budget of )?5 steps"):
        simulate(TRUCK, START, 200.0, engine=engine, inputs=Inputs(force=Sine(0.1, 0.3, 7.0)))


def test_a_budget_must_be_a_positive_integer():
    for bad in (0, -3, 2.5, True):
        with pytest.raises(NTrailerError, match="max_steps"):
            Scipy(max_steps=bad)


def test_a_python_input_that_returns_nan_is_an_error_at_once():
    with pytest.raises(IntegrationError, match="non-finite at t = 0"):
        simulate(TRUCK, START, 0.5, engine="scipy", inputs=Inputs(force=lambda t, y: float("nan")))


def test_the_jax_engine_takes_a_schedule_and_matches_scipy():
    inputs = Inputs(force=Schedule((0.0, 1.5, 4.0, 6.0), (0.0, 0.8, -0.4, 0.2)),
                    torque=Schedule((0.5, 3.0), (0.05, -0.05)), axle_drag=0.03)
    a = simulate(TRUCK, START, 8.0, dt=0.25, engine=Jax(tol=1e-13), inputs=inputs)
    b = simulate(TRUCK, START, 8.0, dt=0.25, engine=Scipy(tol=1e-13), inputs=inputs)
    for name in ("u", "omega", "alpha", "x", "y", "theta", "work"):
        np.testing.assert_allclose(a[name].values, b[name].values, rtol=0, atol=1e-9, err_msg=name)
    # the schedule's work is its own: work = integral of F u + tau omega - sum c u_i^2, by the trapezoid rule on
    # a fine replay of scipy's samples would be less exact than this; the force replayed is the schedule's
    np.testing.assert_allclose(a.force.values, np.interp(a.time.values, inputs.force.times, inputs.force.values))


def test_auto_takes_the_engine_a_callable_needs_and_ensembles_default_to_auto():
    eng, _ = choose("auto", 2, inputs=Inputs(force=lambda t, y: 0.0))
    assert eng.name == "scipy"
    ds = ensemble(convoy(1), np.array([[1.0, 0.2, 0.1, 0, 0, 0]] * 3), 2.0)
    assert ds.sizes["trajectory"] == 3
    with pytest.raises(NTrailerError, match="engine"):
        ensemble(convoy(1), np.array([[1.0, 0.2, 0.1, 0, 0, 0]] * 3), 2.0, engine="scipy")


def test_auto_says_which_engine_and_which_heyoka_code_it_chose_and_why():
    short = simulate(convoy(2), State(1.0, 0.2, [0.1, 0.0]), 1.0)
    assert short.attrs["engine_mode"] == "unrolled" and "compiles quickly" in short.attrs["engine_choice"]
    given = simulate(TRUCK, START, 1.0, engine=Heyoka(compact_mode=True), inputs=Inputs(force=0.1))
    assert given.attrs["engine_mode"] == "compact" and given.attrs["engine_choice"] == "given"
    long_ = simulate(convoy(120), State(1.0, 0.0, [0.0] * 120), 0.5, dt=0.25)
    assert long_.attrs["engine"] == "jax" and "n = 120" in long_.attrs["engine_choice"]


def test_auto_uses_unrolled_code_once_it_is_compiled(tmp_path, monkeypatch):
    from ntrailer.engines import heyoka_engine

    monkeypatch.setenv("NTRAILER_CACHE", str(tmp_path))
    v = Vehicle(mass=[2.0, 1.0, 0.8], inertia=[0.5, 0.2, 0.1], drawbar=[1.2, 1.0], hitch_offset=[0.25, 0.0])
    inputs = Inputs(force=0.3)
    code, why = heyoka_engine.auto_mode(v, inputs, 1e-10)
    if code == "unrolled":  # this process compiled it already (another test)
        assert "already" in why
        return
    assert code == "unrolled-O0"  # n = 2: the quick compile
    simulate(v, START, 0.5, engine=Heyoka(tol=1e-10, compact_mode=False), inputs=inputs)
    traj = simulate(v, START, 0.5, tol=1e-10, inputs=inputs)
    assert traj.attrs["engine_mode"] == "unrolled" and "already" in traj.attrs["engine_choice"]


def test_auto_weighs_the_runs_length_against_compact_codes_compile():
    from ntrailer.engines import heyoka_engine as he

    v = Vehicle(mass=[1.0] * (he.GENERAL_QUICK_N + 2), inertia=[0.3] * (he.GENERAL_QUICK_N + 2), drawbar=[1.0] * (he.GENERAL_QUICK_N + 1),
                hitch_offset=[0.1] * (he.GENERAL_QUICK_N + 1))
    short, why_short = he.auto_mode(v, None, 1e-10, duration=10.0)
    long_, why_long = he.auto_mode(v, None, 1e-10, duration=10 * he.QUICK_RUN)
    assert (short, long_) == ("unrolled-O0", "compact") and "10 time units" in why_short
    assert he.auto_mode(v, None, 1e-10)[0] == "compact"  # a length not known counts as long
    assert he.auto_mode(convoy(he.QUICK_N), None, 1e-10, duration=1e6)[0] == "unrolled-O0"  # the source's field


def test_every_engine_reads_the_inputs_from_one_layout():
    """heyoka's runtime parameters, the jax engine's and scipy's field arguments all come from
    ``engines.packing.input_parameters`` / ``field_inputs`` / ``input_values``: one definition of how inputs enter the field."""
    import math

    from ntrailer import mechanics
    from ntrailer.engines.packing import field_inputs, input_parameters, input_values
    from ntrailer.engines.heyoka_system import general_system
    from ntrailer.engines.jax_engine import general_parameters

    steered = Vehicle(mass=[2.0, 1.0], inertia=[0.8, 0.4], com=[0.5, 0.2], drawbar=[1.5], hitch_offset=[0.4],
                      wheelbase=1.2, steer_max=0.6, steer_rate_max=1.0)
    cases = [(TRUCK, Inputs(force=Sine(0.2, 0.1, 3.0, 0.4), torque=Schedule((0.0, 2.0), (0.1, -0.3)),
                            axle_drag=[0.0, 0.05, 0.02], axle_force=[0.1, 0.0, 0.0])),
             (steered, Inputs(force=0.3, steer=Sine(0.0, 0.2, 4.0, 0.0), axle_drag=0.02))]
    for vehicle, inputs in cases:
        inputs = inputs.for_vehicle(vehicle.n)
        t = 1.3
        q = input_parameters(inputs, vehicle, t)
        gs = general_system(vehicle, inputs)
        np.testing.assert_array_equal(gs.pars(vehicle, inputs, t)[gs.size:], q)
        k = mechanics.parameter_count(vehicle.n)
        np.testing.assert_array_equal(general_parameters(vehicle, inputs, t)[k:], q)
        from_pars = field_inputs(q, vehicle.n, vehicle.steered, t, math.sin)
        direct = input_values(inputs, vehicle)(t, None)
        assert from_pars.keys() == direct.keys()
        for key, value in direct.items():  # the signals themselves, evaluated (scipy's route), agree
            np.testing.assert_allclose(from_pars[key], value, rtol=1e-14, atol=1e-15, err_msg=key)


def test_the_schedule_pieces_of_a_long_schedule_are_found_by_bisection():
    # 20,000 knots, 41 samples: the run loop must not scan the samples once per knot (O(rows x samples))
    t = np.linspace(0.0, 4.0, 20_001)
    inputs = Inputs(force=Schedule(tuple(t), tuple(0.1 * np.sin(t))))
    traj = simulate(Vehicle(mass=[1.0], inertia=[0.5]), State(1.0, 0.0, []), 4.0, dt=0.1, engine="heyoka",
                    inputs=inputs)
    # a single body under F: m du/dt = F, so u(4) = 1 + integral of F = 1 + 0.1 (1 - cos 4), up to the
    # piecewise-linear interpolation's error (h^2/12 * max|F''| * 4 ~ 1e-9)
    assert abs(float(traj.u[-1]) - (1 + 0.1 * (1 - np.cos(4.0)))) < 1e-8


def test_one_index_convention_for_every_list_in_every_message():
    """Per-trailer lists (alpha, drawbar, hitch_offset) count from 1 as the spec does; per-body lists from 0."""
    from typer.testing import CliRunner

    from ntrailer.cli import app

    runner = CliRunner(env={"COLUMNS": "250", "NO_COLOR": "1"})
    for args, label in ((["--hitch-offset", "0.1,x", "--mass", "1,1,1", "--inertia", "1,1,1", "--drawbar", "1,1"],
                         "`hitch_offset[2]`"),
                        (["--drawbar", "inf,1", "--mass", "1,1,1", "--inertia", "1,1,1"], "`drawbar[1]`"),
                        (["--drawbar", "-1,1", "--mass", "1,1,1", "--inertia", "1,1,1"], "`drawbar[1]`"),
                        (["--n", "2", "--alpha", "0.1,zz"], "`alpha[2]`")):
        res = runner.invoke(app, ["simulate", *args])
        assert res.exit_code == 2 and label in res.output, (args, res.output)
    with pytest.raises(NTrailerError, match=r"`hitch_offset\[2\]`"):
        Vehicle(mass=[1, 1, 1], inertia=[1, 1, 1], drawbar=[1, 1], hitch_offset=[0.1, "x"])
    with pytest.raises(NTrailerError, match=r"`alpha\[2\]`"):
        State(1.0, 0.0, [0.1, float("nan")])
    with pytest.raises(NTrailerError, match=r"`mass\[0\]`"):
        Vehicle(mass=[-1, 1], inertia=[1, 1], drawbar=[1])


@pytest.mark.parametrize("engine", ["heyoka", "scipy"])
def test_a_start_at_map_coordinates_keeps_machine_precision(engine):
    # the dynamics do not depend on position: the shape and speeds must not change with where the convoy starts
    v, s = convoy(3), dict(u=1.0, omega=0.4, alpha=[0.3, -0.2, 0.1])
    near = simulate(v, State(**s), 40.0, engine=engine)
    for X in (5e6, 1e12):
        far = simulate(v, State(**s, x=X, y=X), 40.0, engine=engine)
        np.testing.assert_array_equal(far.alpha.values, near.alpha.values)
        np.testing.assert_array_equal(far.energy.values, near.energy.values)
        np.testing.assert_allclose(far.x.values - X, near.x.values, rtol=0, atol=4 * np.spacing(X))


def test_a_python_input_sees_the_absolute_position():
    seen = []

    def force(t, y):
        seen.append(float(y[-3]))  # x of B0's axle midpoint (the state is u, omega, alpha, x, y, theta)
        return 0.0

    simulate(TRUCK, State(1.0, 0.0, [0.0, 0.0], x=7.0), 0.5, engine="scipy", inputs=Inputs(force=force))
    assert seen[0] == 7.0 and 7.0 <= max(seen) <= 7.5 + 1e-9


@pytest.mark.parametrize("engine", ["scipy", "heyoka", "jax"])
def test_a_run_past_its_time_budget_is_an_integration_error_naming_it(engine):
    # a run that needs minutes (scipy's forced general field over a long time), cut at its stated budget
    from ntrailer import Heyoka, Inputs, Scipy, Vehicle
    from ntrailer.errors import IntegrationError

    v = Vehicle(mass=[2.0, 1.0], inertia=[1.0, 0.5], com=[0.3, 0.1], drawbar=[1.0], hitch_offset=[0.2])
    eng = {"scipy": lambda: Scipy(max_seconds=1.0, max_steps=10**9), "heyoka": lambda: Heyoka(max_seconds=1.0,
           max_steps=10**12), "jax": lambda: Jax(max_seconds=1.0, max_steps=10**12)}[engine]()
    with pytest.raises(IntegrationError, match="time budget of 1 s") as err:
        # (jax: samples close enough that no one compiled solve needs more than its static bound of steps)
        T, dt = (1e7, 100.0) if engine == "jax" else (1e9, 1e6)
        simulate(v, State(1.0, 0.2, [0.1]), T, dt=dt, engine=eng, inputs=Inputs(force=0.01, axle_drag=0.01))
    assert err.value.field == "max_seconds"
    assert Scipy().default_max_seconds == 60.0  # a hopeless scipy run ends within a minute by default
