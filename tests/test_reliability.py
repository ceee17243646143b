"""Nothing deleted, nothing half-written, no hang, no traceback: the probes of the reliability issue.

Signals are delivered at exact points by the hooks of ``interrupt_hooks.py`` (the process signals
itself there) or after an observable event (a progress line on a terminal); no test sleeps and
hopes.
"""

import os
import pty
import select
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from ntrailer import NTrailerError, State, convoy, simulate
from ntrailer.cli import app
from ntrailer.io import TMP_TAG, atomic_outputs, remove_stale

runner = CliRunner(env={"COLUMNS": "250", "NO_COLOR": "1"})
HOOKS = str(Path(__file__).parent)
SRC = str(Path(__file__).parent.parent / "src")


def cli(*args):
    return runner.invoke(app, [str(a) for a in args])


def one_error_line(res, *needles):
    """Exit 2, exactly one line ``error: ...`` holding every needle, and no traceback."""
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), res.output
    assert "Traceback" not in res.output
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])


def hooked(code: str, cwd, timeout=120):
    """Run ``code`` (with ``interrupt_hooks`` importable) in a fresh interpreter."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([HOOKS, SRC, os.environ.get("PYTHONPATH", "")])}
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout)


# -- 1. --overwrite never deletes what is not ours ----------------------------------------------
SWEEP = """
[base.vehicle]
n = 1
a = 0.0
[base.run]
t_final = 2.0
[vary]
"initial.omega" = [0.5, 1.0]
[sweep]
observables = ["final_state"]
"""


@pytest.fixture
def sweep_file(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(SWEEP)
    return p


def test_sweep_overwrite_refuses_a_folder_of_user_files(tmp_path, sweep_file):
    user = tmp_path / "mine"
    user.mkdir()
    (user / "thesis.tex").write_text("precious")
    for out in (user, tmp_path / "thesis.tex"):
        if out.name == "thesis.tex":
            out.write_text("also precious")
        res = cli("sweep", sweep_file, "--out", out, "--overwrite", "--quiet")
        one_error_line(res, "not a sweep store written by ntrailer", "refusing")
    assert (user / "thesis.tex").read_text() == "precious"
    assert (tmp_path / "thesis.tex").read_text() == "also precious"


def test_sweep_overwrite_refuses_another_programs_zarr_store(tmp_path, sweep_file):
    other = tmp_path / "other.zarr"
    xr.Dataset({"v": ("x", np.arange(3.0))}).to_zarr(other, consolidated=False)
    one_error_line(cli("sweep", sweep_file, "--out", other, "--overwrite", "--quiet"), "not a sweep store")
    assert xr.open_zarr(other, consolidated=False)["v"].values.tolist() == [0.0, 1.0, 2.0]


def test_sweep_overwrite_replaces_only_its_own_store(tmp_path, sweep_file):
    out = tmp_path / "r.zarr"
    assert cli("sweep", sweep_file, "--out", out, "--quiet", "--workers", "1").exit_code == 0
    other = tmp_path / "t.toml"
    other.write_text(SWEEP.replace("[0.5, 1.0]", "[0.25, 0.75, 1.25]"))
    one_error_line(cli("sweep", other, "--out", out, "--quiet"), "different sweep", "--overwrite")
    res = cli("sweep", other, "--out", out, "--quiet", "--overwrite", "--workers", "1")
    assert res.exit_code == 0, res.output
    assert xr.open_zarr(out, consolidated=False).sizes["omega"] == 3


def test_sweep_overwrite_says_what_else_the_store_holds_and_deletes_nothing(tmp_path, sweep_file):
    out = tmp_path / "r.zarr"
    assert cli("sweep", sweep_file, "--out", out, "--quiet", "--workers", "1").exit_code == 0
    (out / "NOTES.txt").write_text("mine")
    other = tmp_path / "t.toml"
    other.write_text(SWEEP.replace("[0.5, 1.0]", "[0.25, 0.75, 1.25]"))
    one_error_line(cli("sweep", other, "--out", out, "--quiet", "--overwrite", "--workers", "1"), "NOTES.txt",
                   "not part of the sweep")
    assert (out / "NOTES.txt").read_text() == "mine"
    assert not [p for p in os.listdir(tmp_path) if TMP_TAG in p]


# -- 2. Ctrl-C anywhere: exit 130, one line, no file; never a hang --------------------------------
SIM = ["simulate", "--n", "2", "--t-final", "5", "--quiet"]


def test_ctrl_c_inside_the_netcdf_writer_exits_without_hanging(tmp_path):
    """The writer's combined lock half-held when the signal lands: today's deadlock."""
    res = hooked(f"import interrupt_hooks as h; h.netcdf_lock(); h.cli(*{SIM + ['--out', 'w.nc']!r})", tmp_path,
                 timeout=60)
    assert res.returncode == 130, res.stderr
    assert res.stderr.strip().splitlines()[-1] == "error: interrupted; no output was written"
    assert res.stderr.count("no output was written") == 1  # one line, wherever the signal was caught
    assert os.listdir(tmp_path) == []


def test_a_second_ctrl_c_inside_the_writer_exits_at_once(tmp_path):
    res = hooked(f"import interrupt_hooks as h; h.netcdf_lock(times=2); h.cli(*{SIM + ['--out', 'w.nc']!r})",
                 tmp_path, timeout=60)
    assert res.returncode == 130, res.stderr
    assert res.stderr.strip().splitlines()[-1] == "error: interrupted; no output was written"
    assert res.stderr.count("no output was written") == 1  # one line, wherever the signal was caught
    assert os.listdir(tmp_path) == []


def test_sigterm_inside_the_netcdf_writer_exits_143_and_leaves_nothing(tmp_path):
    res = hooked("import signal, interrupt_hooks as h; h.netcdf_lock(signal.SIGTERM); "
                 f"h.cli(*{SIM + ['--out', 'w.nc', '--plot', 'w.png']!r})", tmp_path, timeout=60)
    assert res.returncode == 143, res.stderr
    assert "terminated; no output was written" in res.stderr and "Traceback" not in res.stderr
    assert res.stderr.count("no output was written") == 1
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("module", ["heyoka", "heyoka._core", "heyoka.model", "xarray", "typer"])
def test_ctrl_c_while_a_library_imports(tmp_path, module):
    res = hooked(f"import interrupt_hooks as h; h.during_import({module!r}); h.cli(*{SIM + ['--out', 'w.nc']!r})",
                 tmp_path)
    assert res.returncode == 130, res.stderr
    assert "Traceback" not in res.stderr and res.stderr.count("interrupted; no output was written") == 1
    assert os.listdir(tmp_path) == []


def _wait_for(fd, needle: bytes, proc, limit_s=120) -> bytes:
    seen = b""
    while needle not in seen:
        ready, _, _ = select.select([fd], [], [], limit_s)
        assert ready and proc.poll() is None, seen.decode(errors="replace")
        seen += os.read(fd, 4096)
    return seen


@pytest.mark.parametrize("args", [["--n", "3", "--t-final", "3e7", "--dt", "100"],
                                  ["--n", "1", "--t-final", "1e300", "--dt", "1e299"]],
                         ids=["long run", "absurd t_final"])
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_once_the_run_reports_progress(tmp_path, args, signum):
    """On a terminal the run shows its progress; the signal is sent once it has (no sleep)."""
    main, other = pty.openpty()
    env = {**os.environ, "COLUMNS": "100", "TERM": "xterm"}
    proc = subprocess.Popen([sys.executable, "-m", "ntrailer.cli", "simulate", *args, "--out", str(tmp_path / "r.nc")],
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=other, env=env)
    os.close(other)
    try:
        _wait_for(main, b"integrating", proc)
        proc.send_signal(signum)
        rest = b""
        while proc.poll() is None or select.select([main], [], [], 0)[0]:
            if select.select([main], [], [], 1)[0]:
                try:
                    rest += os.read(main, 4096)
                except OSError:
                    break
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(main)
    assert proc.returncode == 128 + signum
    assert (b"interrupted" if signum == signal.SIGINT else b"terminated") in rest
    assert os.listdir(tmp_path) == []


# -- 3. SIGKILL leaves a temporary file; the next run that writes there removes it ---------------
def test_sigkill_during_a_save_is_cleaned_by_the_next_run(tmp_path):
    res = hooked(f"import interrupt_hooks as h; h.kill_during_write(); h.cli(*{SIM + ['--out', 'w.nc']!r})", tmp_path)
    assert res.returncode == -signal.SIGKILL
    left = os.listdir(tmp_path)
    assert len(left) == 1 and TMP_TAG in left[0] and left[0].startswith(".w.nc")
    (tmp_path / "notes.ntrailer-tmp-1.txt").write_text("not ours: a name we never make")
    res = cli(*SIM, "--out", tmp_path / "other.nc")
    assert res.exit_code == 0, res.output
    assert sorted(os.listdir(tmp_path)) == ["notes.ntrailer-tmp-1.txt", "other.nc"]


def test_remove_stale_keeps_live_processes_files(tmp_path):
    mine = tmp_path / f".x.nc{TMP_TAG}{os.getppid()}-0123456789ab.nc"  # a live process (our parent)
    mine.write_text("in progress")
    assert remove_stale(tmp_path) == [] and mine.exists()


# -- 4. a sweep store killed while being created is rebuilt -------------------------------------
def test_sweep_killed_while_creating_its_store_is_rebuilt(tmp_path, sweep_file):
    out = tmp_path / "r.zarr"
    res = hooked("import interrupt_hooks as h; h.kill_during_store_creation(); "
                 f"h.cli('sweep', {str(sweep_file)!r}, '--out', {str(out)!r}, '--quiet')", tmp_path)
    assert res.returncode == -signal.SIGKILL
    assert not out.exists()  # only a temporary folder, recognisably unfinished
    assert [p for p in os.listdir(tmp_path) if TMP_TAG in p]
    one_error_line(cli("plot-sweep", out), "does not exist")
    res = cli("sweep", sweep_file, "--out", out, "--quiet", "--workers", "1")
    assert res.exit_code == 0, res.output
    assert sorted(os.listdir(tmp_path)) == ["r.zarr", "s.toml"]
    assert cli("plot-sweep", out).exit_code == 0


# -- 5. two runs racing for one new file: one wins, one errors ----------------------------------
def test_publish_fails_if_the_file_appeared_meanwhile(tmp_path):
    target = tmp_path / "run.nc"
    with pytest.raises(NTrailerError, match="appeared while this run was working"):
        with atomic_outputs([target]) as (tmp,):
            tmp.write_text("ours")
            target.write_text("the other run's")  # the other run finished first
    assert target.read_text() == "the other run's"
    assert os.listdir(tmp_path) == ["run.nc"]


def test_two_simulate_processes_race_for_one_file(tmp_path):
    out = tmp_path / "race.nc"
    cmd = [sys.executable, "-m", "ntrailer.cli", *SIM, "--out", str(out)]
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    results = [(p.wait(timeout=120), p.stderr.read()) for p in procs]
    codes = sorted(r for r, _ in results)
    assert codes == [0, 2], results
    assert "exists" in next(e for r, e in results if r == 2)
    assert xr.open_dataset(out).sizes["time"] == 1001
    assert os.listdir(tmp_path) == ["race.nc"]


# -- 6. all or nothing --------------------------------------------------------------------------
def test_simulate_checks_every_target_before_the_work(tmp_path):
    (tmp_path / "afile").write_text("x")
    for plot in (tmp_path / "missing" / "x.png", tmp_path / "afile" / "x.png"):
        one_error_line(cli(*SIM, "--out", tmp_path / "a.nc", "--plot", plot), "output folder")
    assert sorted(os.listdir(tmp_path)) == ["afile"]


def test_a_failed_second_output_undoes_the_first(tmp_path, monkeypatch):
    (tmp_path / "old.png").write_text("old figure")
    real_link, real_open = os.link, os.open

    def link(src, dst, *a, **k):
        if str(dst).endswith("new.png"):
            raise OSError(28, "No space left on device")
        return real_link(src, dst, *a, **k)

    def open_(path, *a, **k):
        if str(path).endswith("new.png"):
            raise OSError(28, "No space left on device")
        return real_open(path, *a, **k)

    monkeypatch.setattr(os, "link", link)
    monkeypatch.setattr(os, "open", open_)
    with pytest.raises(OSError):
        with atomic_outputs([tmp_path / "a.nc", tmp_path / "new.png"]) as temps:
            for t in temps:
                t.write_text("data")
    assert sorted(os.listdir(tmp_path)) == ["old.png"]


def test_figures_refuse_before_drawing_when_one_exists(tmp_path):
    d = tmp_path / "figs"
    d.mkdir()
    (d / "fig_3_5.png").write_text("mine")
    one_error_line(cli("figures", "--plot", d, "--quiet"), "fig_3_5.png", "exists")
    assert os.listdir(d) == ["fig_3_5.png"] and (d / "fig_3_5.png").read_text() == "mine"


def test_sweep_with_a_bad_base_run_creates_nothing(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(SWEEP.replace("t_final = 2.0", "t_final = -1.0"))
    one_error_line(cli("sweep", bad, "--out", tmp_path / "r.zarr", "--quiet"), "`t_final`", "> 0")
    assert sorted(os.listdir(tmp_path)) == ["bad.toml"]


# -- bad input: one `error:` line, exit 2, nothing written ---------------------------------------
BAD_SIMULATE = [
    (["--alpha", "pi/0,0,0"], ["`alpha[1]`", "'pi/0'", "finite"]),
    (["--alpha", ".pi,0,0"], ["`alpha[1]`", "'.pi'"]),
    (["--alpha", "-.pi,0,0"], ["`alpha[1]`", "'-.pi'"]),
    (["--dt", "1e-320"], ["`dt`", "infinitely many samples"]),
    (["--t-final", "1e308", "--dt", "1e-10"], ["`dt`", "samples"]),
    (["--n", "1000000000000"], ["`n`", "at most 1,000,000"]),
]


@pytest.mark.parametrize("args,needles", BAD_SIMULATE, ids=[" ".join(a) for a, _ in BAD_SIMULATE])
def test_bad_simulate_input_is_one_error_line(tmp_path, args, needles):
    one_error_line(cli("simulate", *args, "--out", tmp_path / "r.nc", "--plot", tmp_path / "r.png"), *needles)
    assert os.listdir(tmp_path) == []


def test_tiny_dt_message_is_short():
    res = cli("simulate", "--dt", "1e-300")
    one_error_line(res, "`dt`", "samples")
    assert len(res.output) < 300, res.output


def test_huge_n_in_a_scenario_file(tmp_path):
    cfg = tmp_path / "s.toml"
    cfg.write_text("[vehicle]\nn = 1000000000000\n")
    one_error_line(cli("simulate", "--config", cfg), "`n`", "at most")


@pytest.mark.parametrize("alpha", ["pi/0", ".pi", "-.pi"])
def test_nonholonomy_bad_alpha(alpha):
    one_error_line(cli("nonholonomy", "--n", "2", "--alpha", f"{alpha},0"), "`alpha[1]`")


@pytest.mark.parametrize("kind", ["binary", "latin-1", "folder"])
def test_config_that_is_not_a_toml_text_file(tmp_path, kind):
    cfg = tmp_path / "c.toml"
    if kind == "binary":
        cfg.write_bytes(bytes(range(256)))
    elif kind == "latin-1":
        cfg.write_bytes("[vehicle]\n# caf\u00e9\nn = 2\n".encode("latin-1"))
    else:
        cfg.mkdir()
    one_error_line(cli("simulate", "--config", cfg, "--out", tmp_path / "r.nc"),
                   {"binary": "UTF-8", "latin-1": "UTF-8", "folder": "is a folder"}[kind])
    assert not (tmp_path / "r.nc").exists()
    res = cli("sweep", cfg, "--out", tmp_path / "r.zarr")
    one_error_line(res, {"binary": "UTF-8", "latin-1": "UTF-8", "folder": "is a folder"}[kind])


def test_out_an_existing_folder(tmp_path):
    one_error_line(cli(*SIM, "--out", tmp_path), "not an existing folder")


def _traj_file(tmp_path, name="run.nc"):
    p = tmp_path / name
    simulate(convoy(2), State(1.0, 0.2, [0.1, 0.2]), 2.0, dt=0.1).to_netcdf(p)
    return p


def _without_ell(ds):
    del ds.attrs["ell"]
    return ds


def _edited(tmp_path, fn):
    p = tmp_path / "edited.nc"
    with xr.open_dataset(_traj_file(tmp_path)) as ds:
        ds = fn(ds.load())
    ds.to_netcdf(p)
    return p


def _written(path, data: bytes):
    path.write_bytes(data)
    return path


ANIMATE_BAD = {
    "not netcdf": (lambda tmp: _written(tmp / "x.nc", b"hello"), "not a readable NetCDF"),
    "truncated": (lambda tmp: _written(tmp / "t.nc", _traj_file(tmp).read_bytes()[:2000]), "not a readable NetCDF"),
    "missing variable": (lambda tmp: _edited(tmp, lambda ds: ds.drop_vars("axle_x")), "['axle_x'] are missing"),
    "missing attribute": (lambda tmp: _edited(tmp, _without_ell), "does not record a valid vehicle"),
    "nan data": (lambda tmp: _edited(tmp, lambda ds: ds.assign(axle_x=ds.axle_x.where(ds.time < 1.0))),
                 "non-finite values in `axle_x`"),
    "folder": (lambda tmp: (tmp / "d.nc").mkdir() or tmp / "d.nc", "not a folder"),
}


@pytest.mark.parametrize("case", list(ANIMATE_BAD))
def test_animate_bad_input(tmp_path, case):
    make, needle = ANIMATE_BAD[case]
    src = make(tmp_path)
    before = sorted(os.listdir(tmp_path))
    one_error_line(cli("animate", src, "--plot", tmp_path / "a.gif", "--quiet"), needle)
    assert sorted(os.listdir(tmp_path)) == before


SWEEP_BAD = [
    (SWEEP.replace('[0.5, 1.0]', '{ start = "a", stop = 1.0, num = 3 }'), ["`vary.initial.omega.start`", "'a'"]),
    (SWEEP + "settle_eps = \"x\"\n", ["`sweep.settle_eps`", "'x'"]),
    (SWEEP.replace('[0.5, 1.0]', '{ random = 3, low = 0.1, high = 1.0, seed = "s" }'),
     ["`vary.initial.omega.seed`", "'s'"]),
    ('base = 3\n[vary]\n"initial.omega" = [1.0]\n', ["`base`", "3"]),
    (SWEEP.replace('[0.5, 1.0]', '["x", 1.0]'), ["`vary.initial.omega[0]`", "'x'"]),
]


@pytest.mark.parametrize("text,needles", SWEEP_BAD, ids=["start", "settle_eps", "seed", "base", "list"])
def test_sweep_values_of_the_wrong_type(tmp_path, text, needles):
    f = tmp_path / "s.toml"
    f.write_text(text)
    one_error_line(cli("sweep", f, "--out", tmp_path / "r.zarr", "--quiet"), *needles)
    assert os.listdir(tmp_path) == ["s.toml"]


def test_equilibria_prints_nothing_but_the_error():
    one_error_line(cli("equilibria", "--energy", "-1"), "`energy`")


def test_derive_refuses_beyond_its_limit():
    one_error_line(cli("derive", "--n", "40"), "`n` = 40", "n <= 8")


# -- the cache -----------------------------------------------------------------------------------
def _fresh_cache_process(cache, tmp_path, code):
    env = {**os.environ, "NTRAILER_CACHE": str(cache)}
    return subprocess.run([sys.executable, "-W", "always", "-c", code], env=env, cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)


RUN_N0 = ("from ntrailer import State, chaplygin_sleigh, simulate; from ntrailer.engines import heyoka_engine as h; "
          "simulate(chaplygin_sleigh(), State(1.0, 0.2, []), 1.0); print(h.SOURCES)")


def test_cache_is_owner_only_and_signed(tmp_path):
    cache = tmp_path / "cache"
    res = _fresh_cache_process(cache, tmp_path, RUN_N0)
    assert res.returncode == 0, res.stderr
    assert (os.stat(cache).st_mode & 0o777) == 0o700
    assert (os.stat(cache / "key").st_mode & 0o777) == 0o600
    entries = [p for p in cache.iterdir() if p.suffix == ".pkl"]
    assert entries and all((os.stat(p).st_mode & 0o077) == 0 for p in entries)
    res = _fresh_cache_process(cache, tmp_path, RUN_N0)
    assert "'disk': 1" in res.stdout, res.stdout + res.stderr


def test_a_planted_pickle_is_not_loaded(tmp_path):
    import pickle

    cache = tmp_path / "cache"
    assert _fresh_cache_process(cache, tmp_path, RUN_N0).returncode == 0
    marker = tmp_path / "pwned"

    class Payload:
        def __reduce__(self):
            return (open, (str(marker), "w"))

    for entry in [p for p in cache.iterdir() if p.suffix == ".pkl"]:
        entry.write_bytes(pickle.dumps(Payload()))  # unsigned (or signed by nobody)
    res = _fresh_cache_process(cache, tmp_path, RUN_N0)
    assert res.returncode == 0, res.stderr
    assert not marker.exists()
    assert "'compiled': 1" in res.stdout  # compiled afresh, and the entry rewritten signed
    assert "'disk': 1" in _fresh_cache_process(cache, tmp_path, RUN_N0).stdout


def test_a_cache_folder_others_can_write_is_refused(tmp_path):
    cache = tmp_path / "cache"
    assert _fresh_cache_process(cache, tmp_path, RUN_N0).returncode == 0
    os.chmod(cache, 0o777)
    res = _fresh_cache_process(cache, tmp_path, RUN_N0)
    assert res.returncode == 0 and "can be written by other users" in res.stderr
    assert "'compiled': 1" in res.stdout


def test_an_unwritable_output_folder_is_found_before_the_work(tmp_path, monkeypatch):
    """(As root every folder is writable, so the permission answer is stood in for.)"""
    import ntrailer.simulation as simulation

    real_access = os.access
    monkeypatch.setattr(os, "access", lambda p, mode, **k: False if Path(p) == tmp_path else real_access(p, mode, **k))
    ran = []
    monkeypatch.setattr(simulation, "simulate", lambda *a, **k: ran.append(1))
    one_error_line(cli(*SIM, "--out", tmp_path / "r.nc"), "is not writable")
    assert ran == [] and os.listdir(tmp_path) == []


def test_an_unfinished_store_of_ours_is_rebuilt_not_used(tmp_path, sweep_file):
    """A store with its mark but a variable missing (as a killed creation left it before stores were built
    under a temporary name): plot-sweep says so, and the same sweep rebuilds it."""
    import shutil

    out = tmp_path / "r.zarr"
    assert cli("sweep", sweep_file, "--out", out, "--quiet", "--workers", "1").exit_code == 0
    shutil.rmtree(out / "block_done")
    one_error_line(cli("plot-sweep", out), "unfinished", "run the same `ntrailer sweep` again")
    res = cli("sweep", sweep_file, "--out", out, "--quiet", "--workers", "1")
    assert res.exit_code == 0, res.output
    assert cli("plot-sweep", out, "--overwrite").exit_code == 0


def test_publishing_on_a_file_system_without_hard_links(tmp_path, monkeypatch):
    def no_links(*a, **k):
        raise OSError(1, "Operation not permitted")

    monkeypatch.setattr(os, "link", no_links)
    target = tmp_path / "run.nc"
    with atomic_outputs([target]) as (tmp,):
        tmp.write_text("ours")
    assert target.read_text() == "ours"
    with pytest.raises(NTrailerError, match="exists"):
        with atomic_outputs([tmp_path / "b.nc"]) as (tmp,):
            tmp.write_text("late")
            (tmp_path / "b.nc").write_text("the other run's")
    assert (tmp_path / "b.nc").read_text() == "the other run's"
    with atomic_outputs([target], overwrite=True) as (tmp,):
        tmp.write_text("replaced")
    assert target.read_text() == "replaced"
    assert sorted(os.listdir(tmp_path)) == ["b.nc", "run.nc"]


def test_a_steep_lane_change_is_a_jack_knife_not_a_cusp_and_an_absurd_one_is_refused_by_name():
    """Only the given path can have a cusp: for an on-axle chain |p_{k-1}'|^2 = |p_k'|^2 + d_k^2 theta_k'^2, so a
    body ahead that swings fast between two samples is not one (measured here on the planner's own chain), and a
    lane change a million times wider than long is refused by its width before any planning."""
    from ntrailer.plan import lane_change, motion
    from ntrailer.plan.maneuvers import STEEPEST_LANE

    v = convoy(3, a=0.0)
    mo = motion(v, lane_change(3e5, 30.0), speed=1.0)
    out = mo.at(np.linspace(0.0, mo.law.duration, 2001))
    rates = out["rates"]  # |p_k'| for bodies 0..n
    assert np.all(rates[:, :-1] >= rates[:, 1:] * (1 - 1e-12))
    res = cli("plan", "--width", "1e7", "--length", "30", "--quiet")
    one_error_line(res, "jack-knife", "alpha_")
    assert "cusp" not in res.output
    with pytest.raises(NTrailerError, match="times as wide as it is long") as info:
        lane_change(30.0 * STEEPEST_LANE * 1.01, 30.0)
    assert info.value.field == "width"
    one_error_line(cli("plan", "--width", "1e29", "--quiet"), "1e+29 wide")


def test_verify_and_sweep_refuse_a_bad_seed_or_scheduler_by_name(tmp_path):
    from ntrailer.sweep.runner import check_scheduler
    from ntrailer.verify import verify_suite

    with pytest.raises(NTrailerError, match="`seed` must be an integer >= 0"):
        verify_suite(0, seed=-1)
    res = cli("verify", "--seed", "-1")  # a usage error (the console entry point prints it as one line)
    assert res.exit_code == 2 and "Invalid value for '--seed'" in res.output, res.output
    for bad, needle in [("x", "missing port"), ("tcp://127.0.0.1:99999", "not in 1..65535"), ("", "not an address")]:
        with pytest.raises(NTrailerError, match=needle) as info:
            check_scheduler(bad)
        assert info.value.field == "scheduler"
    spec = Path(__file__).parent.parent / "examples" / "sweeps" / "one_trailer_rotation.toml"
    out = tmp_path / "r.zarr"
    one_error_line(cli("sweep", spec, "--out", out, "--scheduler", "x", "--quiet"), "`scheduler` = 'x'")
    assert not out.exists()  # refused before the store is made


def test_a_store_whose_metadata_declare_a_huge_array_is_refused_before_it_is_opened(tmp_path):
    """A Zarr store may declare any shape, and xarray loads index coordinates on opening: plot-sweep reads the
    arrays' metadata first and refuses one beyond a quarter of this machine's memory, naming it."""
    import json

    spec = tmp_path / "tiny.toml"
    spec.write_text('[base.vehicle]\nn = 1\n[base.run]\nt_final = 1.0\n[vary]\n"initial.omega" = { start = 0.2, '
                    'stop = 0.8, num = 2 }\n[sweep]\nobservables = ["energy_error"]\n')
    store = tmp_path / "r.zarr"
    assert cli("sweep", spec, "--out", store, "--scheduler", "synchronous", "--quiet").exit_code == 0
    assert cli("plot-sweep", store, "--plot", tmp_path / "ok.png").exit_code == 0
    meta = store / "omega" / "zarr.json"  # the index coordinate: opening the store would load it
    info = json.loads(meta.read_text())
    info["shape"] = [10**12]
    meta.write_text(json.dumps(info))
    res = cli("plot-sweep", store, "--plot", tmp_path / "big.png")
    one_error_line(res, "declares an array `omega` of shape [1000000000000]", "the limit is")
    assert not (tmp_path / "big.png").exists()


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_inside_ipopt_is_an_interrupt_not_a_failed_plan(tmp_path, signum):
    # CasADi turns the interrupt into "NonIpopt_Exception_Thrown"; the command must still say interrupted
    args = ["plan", "--method", "optimal", "--preset", "car-caravan", "--scene", "loading-dock", "--out", "p.nc",
            "--quiet"]
    res = hooked(f"import interrupt_hooks as h; h.inside_ipopt({int(signum)}); h.cli(*{args!r})", tmp_path,
                 timeout=300)
    assert res.returncode == 128 + signum, res.stderr
    word = "interrupted" if signum == signal.SIGINT else "terminated"
    assert res.stderr.strip().splitlines()[-1] == f"error: {word}; no output was written", res.stderr
    assert "no plan" not in res.stderr and os.listdir(tmp_path) == []


@pytest.mark.parametrize("where,signum", [("compile", signal.SIGTERM), ("run", signal.SIGTERM), ("run", signal.SIGINT)],
                         ids=["SIGTERM inside XLA's compile", "SIGTERM inside the compiled solve",
                              "SIGINT inside the compiled solve"])
def test_a_signal_inside_jaxs_native_code_ends_the_run_with_its_code_and_one_line(tmp_path, where, signum):
    # the report: SIGTERM 5-7 s into a jax run printed the line, then died by SIGSEGV (139) in 3 of 5 trials
    args = ["simulate", "--engine", "jax", "--n", "3", "--t-final", "300", "--out", "j.nc", "--plot", "j.png",
            "--quiet"]
    res = hooked(f"import interrupt_hooks as h; h.inside_xla({int(signum)}, 1, {where!r}); h.cli(*{args!r})",
                 tmp_path, timeout=300)
    assert res.returncode == 128 + signum, res.stderr
    word = "interrupted" if signum == signal.SIGINT else "terminated"
    assert res.stderr.strip().splitlines() == [f"error: {word}; no output was written"], res.stderr
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_an_interrupted_sweep_says_in_one_line_that_it_kept_its_store_and_resumes(tmp_path, signum):
    # the report: 3-61 lines of the cluster's shutdown on stderr, and "no output was written" beside a partial store
    (tmp_path / "s.toml").write_text(SWEEP.replace("[0.5, 1.0]", "[0.1, 0.2, 0.3, 0.4, 0.5, 0.6]")
                                     .replace('observables = ["final_state"]', 'observables = ["final_state"]\nchunk = 1'))
    args = ["sweep", "s.toml", "--out", "s.zarr", "--workers", "2", "--quiet"]
    res = hooked(f"import interrupt_hooks as h; h.after_first_chunk({int(signum)}); h.cli(*{args!r})", tmp_path,
                 timeout=300)
    word = "interrupted" if signum == signal.SIGINT else "terminated"
    assert res.returncode == 128 + signum, res.stderr
    assert res.stderr.strip().splitlines() == [f"error: {word}; s.zarr holds the chunks done so far: the same command "
                                               "resumes it"], res.stderr
    again = subprocess.run([sys.executable, "-m", "ntrailer.cli", *args], cwd=tmp_path, capture_output=True, text=True,
                           timeout=300)
    assert again.returncode == 0 and "already done" in again.stdout and "0 already done" not in again.stdout
