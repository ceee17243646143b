"""Parameters from a log (ntrailer.analysis.identification): logs simulated here by the heyoka engine from
parameters this file draws and hides, with noise of its own; the expected zero directions written out by hand
from the kinetic energy (König's theorem and the hitch's speed), never read from the code under test."""

import json
import subprocess
import sys

import numpy as np
import pytest

from ntrailer import State, Vehicle, presets, simulate
from ntrailer.analysis.identification import excitation, identify
from ntrailer.applied import Inputs, Schedule
from ntrailer.errors import NTrailerError

SIGMA = dict(position=0.05, heading=0.01, articulation=0.005, steer=0.002)


def _noisy(log, seed, sigma=SIGMA):
    rng = np.random.default_rng(seed)
    out = log[["x", "y", "theta", "alpha", *(["steer", "steer_rate"] if "steer" in log else ["torque"]), "force"]]
    out.attrs = {}
    for k, key in (("x", "position"), ("y", "position"), ("theta", "heading"), ("alpha", "articulation"),
                   ("steer", "steer")):
        if k in out:
            out[k] = out[k] + rng.normal(size=out[k].shape) * sigma[key]
    return out


def _drawn(v, seed):
    rng = np.random.default_rng(seed)
    f = lambda x: tuple(float(a) * rng.uniform(0.8, 1.2) for a in x)  # noqa: E731
    return v.replace(mass=f(v.mass), inertia=f(v.inertia), com=f(v.com)), [16.0 * rng.uniform(0.8, 1.2),
                                                                           13.0 * rng.uniform(0.8, 1.2)]


@pytest.fixture(scope="module")
def caravan_log():
    v = presets.preset("car-caravan")
    truth, drag = _drawn(v, 11)
    commands = excitation(v, 30.0, drag=[16.0, 13.0], seed=2)  # designed on the nominal vehicle
    log = simulate(truth, State(s=2.0, steer=0.0, alpha=[0.0]), 30.0, dt=0.1, inputs=_with_drag(commands, drag))
    return v, truth, drag, log


def _with_drag(inputs, drag):
    return Inputs(force=inputs.force, steer_rate=inputs.steer_rate, torque=inputs.torque, axle_drag=drag)


def _hand_null_directions(v, theta):
    """The zero directions of a convoy's inertial parameters (m_0..m_n, J_0..J_n, a_0..a_n, c_0..c_n), written out
    from 2 T = sum_k m_k v_k^2 + (J_k + m_k a_k^2) omega_k^2 and |hitch velocity|^2 = v_{k-1}^2 + b_k^2 omega_{k-1}^2
    = v_k^2 + l_k^2 omega_k^2: a centre of mass moved against its inertia (J_k + m_k a_k^2 kept), and a share of
    mass moved from body k to body k + 1 with the inertias that keep every coefficient."""
    nb = v.n + 1
    m, J, a = theta[:nb], theta[nb:2 * nb], theta[2 * nb:3 * nb]
    out = []
    for k in range(nb):
        d = np.zeros(4 * nb)
        d[2 * nb + k], d[nb + k] = 1.0, -2 * m[k] * a[k]
        out.append(d)
    for k in range(v.n):
        b, l = v.hitch_offset[k], v.drawbar[k]
        d = np.zeros(4 * nb)
        d[k], d[k + 1] = -1.0, 1.0
        d[nb + k] = a[k] ** 2 - b ** 2
        d[nb + k + 1] = l ** 2 - a[k + 1] ** 2
        out.append(d)
    return out


def test_the_zero_directions_of_the_fit_are_those_of_the_kinetic_energy(caravan_log):
    v, truth, drag, log = caravan_log
    fit = identify(_noisy(log, 0), v, drag=[16.0, 13.0], sigma=SIGMA)
    F = fit.fisher
    lam = np.linalg.eigvalsh(F)
    for d in _hand_null_directions(v, fit.estimate):
        u = d / fit.scale
        u /= np.linalg.norm(u)
        assert abs(u @ F @ u) <= 1e-12 * lam[-1]
    assert len(fit.null_directions) == 2 * v.n + 1  # and no more: the rest is determined
    assert lam[2 * v.n + 1] > 1e-6 * lam[-1]


def test_a_noisy_log_gives_the_hidden_total_mass_and_axle_inertias_within_their_intervals(caravan_log):
    v, truth, drag, log = caravan_log
    fit = identify(_noisy(log, 1), v, drag=[16.0, 13.0])  # the noise estimated from the residuals
    for k, s in SIGMA.items():
        assert fit.sigma[k] == pytest.approx(s, rel=0.15)
    M = sum(truth.mass)
    m, J, a, b, l = truth.mass, truth.inertia, truth.com, truth.hitch_offset[0], truth.drawbar[0]
    want = {"M": M, "K_0": J[0] + m[0] * a[0] ** 2 + b ** 2 * m[1], "K_1": J[1] + m[1] * a[1] ** 2 - l ** 2 * m[1]}
    for k, value in want.items():
        est, std = fit.combinations[k]
        assert abs(est - value) <= 3 * std, k
    est, std = fit.combinations["M"]
    assert std <= 0.02 * M and abs(est - M) <= 0.02 * M
    assert abs(sum(v.mass) - M) > 4 * std  # the nominal vehicle was off: the log moved the fit
    for k in range(len(fit.names)):
        assert fit.low[k] <= fit.estimate[k] <= fit.high[k]


def test_a_noise_free_log_is_fitted_with_the_noise_floored_and_gives_the_hidden_combinations(caravan_log):
    """A simulated log has no noise: the residuals' estimate is floored (SIGMA_FLOOR), not divided by."""
    from ntrailer.analysis.identification import SIGMA_FLOOR

    v, truth, drag, log = caravan_log
    clean = log[["x", "y", "theta", "alpha", "steer", "steer_rate", "force"]]
    clean.attrs = {}
    fit = identify(clean, v, drag=[16.0, 13.0])
    assert fit.sigma["position"] == pytest.approx(SIGMA_FLOOR * 0.05)
    M = sum(truth.mass)
    est, std = fit.combinations["M"]
    assert abs(est - M) <= max(3 * std, 1e-6 * M) and std < 1e-3 * M


def test_a_straight_run_determines_only_the_total_mass_and_the_total_drag():
    # driven straight with the trailer straight, the convoy is one body of mass sum m_i and drag sum c_i
    v = presets.preset("car-caravan")
    truth = v.replace(mass=(1700.0, 1150.0))
    t = tuple(np.arange(0.0, 20.01, 1.0))
    force = Schedule(t, tuple(600.0 * np.sin(0.7 * np.array(t)) + 80.0))
    log = simulate(truth, State(s=2.0, steer=0.0, alpha=[0.0]), 20.0, dt=0.1,
                   inputs=Inputs(force=force, steer_rate=0.0, axle_drag=[20.0, 15.0]))
    fit = identify(_noisy(log, 2), v, drag=[10.0, 10.0], sigma=SIGMA)
    assert len(fit.null_directions) == 4 * (v.n + 1) - 2
    est, std = fit.combinations["M"]
    assert abs(est - 2850.0) <= 3 * std and std < 0.02 * 2850.0


def test_a_torque_steered_convoy_shows_more_than_its_energy_and_recovers_its_hidden_parameters():
    # a sleigh B0 (two degrees of freedom): its dynamics sees m_0 a_0 itself (the Chaplygin sleigh's
    # udot = a omega^2), so the centre of mass against the inertia is no zero direction there
    nominal = Vehicle(mass=[2.0, 1.0, 1.5], inertia=[0.4, 0.3, 0.5], com=[0.3, 0.2, 0.1], drawbar=[1.0, 1.2],
                      hitch_offset=[0.4, 0.3])
    rng = np.random.default_rng(21)
    f = lambda x: tuple(float(a) * rng.uniform(0.8, 1.2) for a in x)  # noqa: E731
    truth = nominal.replace(mass=f(nominal.mass), inertia=f(nominal.inertia), com=f(nominal.com))
    drag = [0.1, 0.2, 0.1]
    log = simulate(truth, State(u=1.0, omega=0.0, alpha=[0.0, 0.0]), 15.0, dt=0.05,
                   inputs=_with_drag(excitation(nominal, 15.0, speed=1.0, seed=4), drag))
    small = dict(position=0.005, heading=0.002, articulation=0.002)
    fit = identify(_noisy(log, 3, dict(SIGMA, **small)), nominal, drag=drag, sigma=small)
    lam = np.linalg.eigvalsh(fit.fisher)
    u = _hand_null_directions(nominal, fit.estimate)[0] / fit.scale
    u /= np.linalg.norm(u)
    assert u @ fit.fisher @ u > 1e-3 * lam[-1]
    want = np.array([*truth.mass, *truth.inertia, *truth.com, *drag])
    assert np.all(np.abs(fit.estimate - want) <= 3 * fit.std)


@pytest.mark.parametrize("change,field", [
    (lambda log: log.drop_vars("time"), "time"),
    (lambda log: log.drop_sel(time=log.time.values[40:50]), "time"),
    (lambda log: log.isel(time=slice(0, 5)), "time"),
    (lambda log: log.drop_vars("force"), "force"),
    (lambda log: log.drop_vars("alpha"), "alpha"),
])
def test_a_log_that_is_not_one_is_refused_naming_what(caravan_log, change, field):
    v, *_, log = caravan_log
    with pytest.raises(NTrailerError) as err:
        identify(change(_noisy(log, 0)), v, sigma=SIGMA)
    assert err.value.field == field


@pytest.mark.parametrize("kwargs,field", [
    (dict(sigma=dict(SIGMA, heading=-1.0)), "sigma.heading"),
    (dict(sigma=dict(SIGMA, heading=float("nan"))), "sigma.heading"),
    (dict(sigma={"position": 0.05}), "sigma.heading"),
    (dict(drag=[1.0]), "drag"),
    (dict(drag=[-1.0, 1.0]), "drag"),
    (dict(prior=0.0), "prior"),
    (dict(max_iter=0), "max_iter"),
])
def test_bad_settings_are_refused_naming_the_field(caravan_log, kwargs, field):
    v, *_, log = caravan_log
    with pytest.raises(NTrailerError) as err:
        identify(log, v, **kwargs)
    assert err.value.field == field


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "ntrailer.cli", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=300)


def test_the_command_line_fits_a_log_and_refuses_a_bad_one_writing_nothing(caravan_log, tmp_path):
    v, truth, drag, log = caravan_log
    _noisy(log, 4).to_netcdf(tmp_path / "log.nc")
    _noisy(log, 4).drop_sel(time=log.time.values[40:50]).to_netcdf(tmp_path / "gap.nc")
    r = _cli("identify", "log.nc", "--preset", "car-caravan", "--drag", "16,13", "--sigma", "0.05,0.01,0.005,0.002",
             "--out", "fit.json", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stderr.startswith("  round 1 of 1: ") and "IPOPT iterations in" in r.stderr  # piped: its one round
    printed, written = json.loads(r.stdout), json.loads((tmp_path / "fit.json").read_text())
    assert written["combinations"] == printed["combinations"]
    M = written["combinations"]["M"]
    assert abs(M["estimate"] - sum(truth.mass)) <= 3 * M["std"]
    assert written["parameters"]["mass[0]"]["units"] == "kg"
    assert len(written["null_directions"]) == 3
    for args, word in ((["gap.nc", "--preset", "car-caravan"], "gap"),
                       (["log.nc"], "--preset"),
                       (["log.nc", "--preset", "car-caravan", "--sigma", "0.05,-1,0.01"], "sigma.heading"),
                       (["missing.nc", "--preset", "car-caravan"], "does not exist")):
        r = _cli("identify", *args, "--out", "bad.json", cwd=tmp_path)
        assert r.returncode == 2 and word in r.stderr and r.stderr.count("\n") == 1, (args, r.stderr)
        assert not (tmp_path / "bad.json").exists()
