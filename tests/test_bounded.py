"""Bounded work (the reliability issue, round two): every file read is bounded, every CSV error names its line.

The probes that could take the machine down (``/dev/zero``, huge files) run in a child process under a memory
cap (prlimit) and a timeout.
"""

import subprocess
import sys

import pytest

from ntrailer import NTrailerError
from ntrailer.applied import from_schedule_csv
from ntrailer.parsing import SIZE_LIMITS, read_csv_columns, read_toml
from ntrailer.plan.paths import from_waypoints_csv

CLI = [sys.executable, "-m", "ntrailer.cli"]


def capped(args, cwd, timeout=120, memory=2 << 30):
    return subprocess.run(["prlimit", f"--as={memory}", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout)


def one_line(res, *needles):
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert res.returncode == 2, res.stderr
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in res.stderr, res.stderr
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])


@pytest.mark.parametrize("flag", ["--config", "--schedule"])
def test_a_device_is_refused_before_it_is_read(flag, tmp_path):
    res = capped([*CLI, "simulate", flag, "/dev/zero", "--out", "x.nc"], tmp_path)
    one_line(res, "/dev/zero", "not a regular file")
    assert not (tmp_path / "x.nc").exists()


def test_each_reader_refuses_a_file_over_its_limit_saying_how_large(tmp_path):
    big = tmp_path / "big.csv"
    with open(big, "wb") as fh:  # sparse: no disk used
        fh.truncate(SIZE_LIMITS["csv"] + 1)
    for read in (lambda: from_schedule_csv(big), lambda: from_waypoints_csv(big),
                 lambda: read_csv_columns(big, ("x",), field="f")):
        with pytest.raises(NTrailerError, match=r"is 50 MB; the limit is 50 MB"):
            read()
    toml = tmp_path / "big.toml"
    with open(toml, "wb") as fh:
        fh.truncate(SIZE_LIMITS["toml"] + 1)
    with pytest.raises(NTrailerError, match=r"the limit is 1 MB"):
        read_toml(toml, "`config`")


def test_a_huge_trajectory_file_is_refused_before_it_is_opened(tmp_path, monkeypatch):
    from ntrailer import io
    from ntrailer.io import formats

    f = tmp_path / "run.nc"
    with open(f, "wb") as fh:
        fh.truncate(1 << 30)
    monkeypatch.setattr(formats, "TRAJECTORY_MEMORY_FRACTION", 1e-12)  # the reader's bound, where it lives
    with pytest.raises(NTrailerError, match="the limit is"):
        io.load_trajectory(f)
    with pytest.raises(NTrailerError, match="not a device or a pipe"):
        io.load_trajectory("/dev/zero")


@pytest.mark.parametrize("content,needles", [
    (b"t,force,torque\n0,1,0\n\x00\x01\x02", ["binary", "NUL"]),
    (b"t,force,torque\n0,1,0\n1,\xe9,0\n", ["line 3", "not UTF-8"]),
    (b"t,force,torque\n0,1,0\n1," + b"9" * 200_000 + b",0\n", ["line 3"]),
    (b"t,force,torque\n0,1,0\n\n1,2,zz\n", ["line 4", "column 'torque'", "'zz'"]),
    (b"t,force,torque\n0,nan,0\n", ["line 2", "column 'force'", "not a finite number"]),
    (b"t,force,torque\n0,1_0,0\n", ["line 2", "'1_0'", "not a number"]),
    (b"t,force,force,torque\n0,1,2,0\n", ["'force' twice"]),
])
def test_csv_errors_name_the_file_line_and_column(tmp_path, content, needles):
    f = tmp_path / "s.csv"
    f.write_bytes(content)
    with pytest.raises(NTrailerError) as info:
        from_schedule_csv(f)
    for needle in needles:
        assert needle in str(info.value), (needle, str(info.value))


def test_a_byte_order_mark_is_read_as_utf8(tmp_path):
    f = tmp_path / "s.csv"
    f.write_bytes(b"\xef\xbb\xbft,force,torque\n0,1,0\n2,3,0\n")
    force, torque = from_schedule_csv(f)
    assert force.values == (1.0, 3.0)


def test_a_long_schedule_is_read_in_compact_memory_and_run(tmp_path):
    # 100,000 rows (2 MB, one knot each): read and integrated under a 2 GiB cap, each knot found in O(log rows)
    f = tmp_path / "s.csv"
    with open(f, "w") as fh:
        fh.write("t,force,torque\n")
        for i in range(100_000):
            fh.write(f"{i * 4e-5:.5f},0.1,0\n")
    res = capped([*CLI, "simulate", "--mass", "1", "--inertia", "1", "--schedule", str(f), "--t-final", "4",
                  "--json", "--quiet"], tmp_path, timeout=600)
    assert res.returncode == 0, res.stderr


def test_the_unit_vector_series_matches_high_precision_differentiation():
    """The chain's one nonlinear step, e = v / |v|, against mpmath's Taylor coefficients (numerical
    differentiation at 60 digits) of a random polynomial path, to order 12."""
    import math

    import mpmath as mp
    import numpy as np

    from ntrailer.plan.flat import unit_series

    rng = np.random.default_rng(5)
    coef = rng.uniform(-1, 1, (2, 7))
    coef[:, 0] += (2.0, 1.0)
    K = 12
    V = [np.array([math.factorial(k) * coef[i, k] if k < 7 else 0.0 for i in range(2)]) for k in range(K + 1)]
    got = unit_series(V)
    mp.mp.dps = 60
    poly = [[mp.mpf(float(c)) for c in coef[i]] for i in range(2)]

    def e(i, x):
        vx, vy = (sum(c * x**k for k, c in enumerate(poly[j])) for j in range(2))
        return (vx, vy)[i] / mp.sqrt(vx * vx + vy * vy)

    for i in range(2):
        taylor = mp.taylor(lambda x: e(i, x), 0, K)
        for k in range(K + 1):
            want = float(taylor[k] * mp.factorial(k))
            assert abs(got[k][i] - want) <= 1e-9 * max(1.0, abs(want)), (k, i, got[k][i], want)


def test_planning_a_long_convoy_fits_in_memory(tmp_path):
    # the flat chain is polynomial in n: n = 16 plans under a 3 GiB cap (it ran out of memory with jet's rule)
    code = ("from ntrailer import convoy; from ntrailer.plan import plan, lane_change; "
            "p = plan(convoy(16, a=0.0), lane_change(3.0, 80.0), speed=1.0, allow_infeasible=True); "
            "print(p.sizes['body'])")
    res = capped([sys.executable, "-c", code], tmp_path, timeout=600, memory=3 << 30)
    assert res.returncode == 0 and res.stdout.strip() == "17", res.stderr[-2000:]


def test_a_long_legal_output_name_is_written_and_one_too_long_is_refused_before_the_work(tmp_path):
    ok = "r" * 237 + ".nc"  # 240 bytes: legal; its temporary name is cut short to fit
    res = capped([*CLI, "simulate", "--t-final", "1", "--out", ok, "--quiet"], tmp_path)
    assert res.returncode == 0, res.stderr
    assert [p.name for p in tmp_path.iterdir()] == [ok]
    (tmp_path / ok).unlink()
    res = capped([*CLI, "simulate", "--t-final", "1", "--out", "r" * 257 + ".nc"], tmp_path)
    one_line(res, "260 bytes")
    assert list(tmp_path.iterdir()) == []


def test_a_dangling_link_as_output_is_refused_before_the_work(tmp_path):
    (tmp_path / "gc.nc").symlink_to(tmp_path / "missing" / "x.nc")
    res = capped([*CLI, "plan", "--out", "gc.nc", "--quiet"], tmp_path)
    one_line(res, "dangling")


def test_a_random_sweep_with_low_above_high_is_refused_by_name():
    from ntrailer.sweep.schema import parse_sweep

    for spec, field in (({"random": 4, "low": 1.0, "high": -1.0}, "low"),
                        ({"random": 4, "low": -1.7e308, "high": 1.7e308}, "high")):
        with pytest.raises(NTrailerError) as info:
            parse_sweep({"base": {}, "vary": {"initial.omega": spec}})
        assert info.value.field == f"vary.initial.omega.{field}"


def _signal_at_jax_mapping(args, cwd, signum):
    """Start ``args``, wait until jaxlib's ``_jax`` library is mapped into it (read from /proc), signal it."""
    import os

    p = subprocess.Popen(args, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        mapped = False
        while p.poll() is None and not mapped:  # an observable event: the mapping appears in /proc/PID/maps
            try:
                with open(f"/proc/{p.pid}/maps") as fh:
                    mapped = "_jax" in fh.read()
            except (FileNotFoundError, ProcessLookupError):
                break
        assert mapped, "the run ended before jaxlib was mapped"
        p.send_signal(signum)
        out, err = p.communicate(timeout=300)
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()
    return p.returncode, err, os.listdir(cwd)


@pytest.mark.parametrize("command", [["simulate", "--engine", "jax"], ["plan"]])
@pytest.mark.parametrize("signum,code,word", [(15, 143, "terminated"), (2, 130, "interrupted")])
def test_a_signal_during_jaxs_import_ends_the_run_and_writes_nothing(tmp_path, command, signum, code, word):
    rc, err, left = _signal_at_jax_mapping([*CLI, *command, "--quiet", "--out", "gc.nc"], tmp_path, signum)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == code, err
    assert lines == [f"error: {word}; no output was written"], err
    assert left == []


def _cpu_seconds(pid: int) -> float:
    import os

    with open(f"/proc/{pid}/stat") as fh:
        fields = fh.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


@pytest.mark.parametrize("signum,code", [(15, 143), (2, 0)])
def test_the_explorer_stopped_mid_run_exits_with_the_signals_code(tmp_path, signum, code):
    # Ctrl-C is how the explorer's banner says to stop it: exit 0 and one line; SIGTERM is 143
    import json
    import re
    import threading
    import urllib.request

    p = subprocess.Popen([*CLI, "explore", "--port", "0"], cwd=tmp_path, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        url = re.search(r"http://127\.0\.0\.1:(\d+)/\?token=(\S+)", p.stdout.readline())
        port, token = url.group(1), url.group(2)
        req = urllib.request.Request(f"http://127.0.0.1:{port}/api/simulate", method="POST",
                                     data=json.dumps({"vehicle": {"n": 3}, "run": {"t_final": 1e9, "dt": 1e6}}).encode(),
                                     headers={"Content-Type": "application/json", "X-Ntrailer-Token": token})
        def ask():
            try:
                urllib.request.urlopen(req, timeout=300)
            except OSError:  # the server goes away mid-request: what this test does
                pass

        threading.Thread(target=ask, daemon=True).start()
        start = _cpu_seconds(p.pid)
        while _cpu_seconds(p.pid) < start + 1.0:  # observable: the run is computing (a second of CPU time spent)
            assert p.poll() is None
        p.send_signal(signum)
        _, err = p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()
    assert p.returncode == code, err
    assert "terminate called" not in err and "Traceback" not in err, err
    assert err.strip().splitlines()[-1] == ("ntrailer explorer: stopped" if signum == 2 else
                                            "error: terminated; no output was written"), err


@pytest.mark.parametrize("args,needle", [(["simulate", "--force", "abc"], "'--force'"),
                                         (["animate", "--fps", "0", "x.nc"], "'--fps'"),
                                         (["verify", "--n-max", "-1"], "'--n-max'"),
                                         (["simulate", "--n", "1_0"], "'1_0'")])
def test_a_usage_error_is_one_line(tmp_path, args, needle):
    one_line(capped([*CLI, *args], tmp_path), needle)


def test_the_cache_survives_a_folder_an_empty_setting_and_a_renamed_entry(tmp_path, monkeypatch):
    import os

    from ntrailer.engines import cache

    monkeypatch.setenv("NTRAILER_CACHE", str(tmp_path / "c"))
    assert cache.store("a", {"x": 1}) and cache.store("b", {"x": 2})
    os.replace(tmp_path / "c" / "a", tmp_path / "c" / "b")  # entry a's signed bytes under b's name
    assert cache.load("b") is None  # the signature covers the name
    (tmp_path / "c" / "d").mkdir()  # a folder where an entry would be
    with pytest.warns(cache.CacheWarning, match="not a file"):
        assert cache.load("d") is None
    assert cache.store("d", {"x": 3}) is False  # refused quietly: a run goes on without its cache
    monkeypatch.setenv("NTRAILER_CACHE", "")
    monkeypatch.chdir(tmp_path)
    assert cache.cache_dir() != tmp_path and cache.cache_dir().name == "ntrailer"


def test_an_optimal_plan_of_a_needle_shaped_body_is_refused_before_it_allocates(tmp_path):
    """The planner covers each footprint with discs as wide as the body: a centre of mass 1e20 ahead of the axle
    made a body 1e20 long (2e20 discs, MemoryError under a cap, the OOM killer without). Refused by name first,
    in a child under a memory cap; the explorer's endpoint the same way (no 5xx)."""
    (tmp_path / "v.toml").write_text("[vehicle]\nn = 1\nM = 1.0\nJ0 = 0.5\na = 1e20\nm = 1.0\nJ = 0.2\nell = 1.0\n")
    res = capped([*CLI, "plan", "--method", "optimal", "--config", "v.toml", "--scene", "loading-dock", "--quiet"],
                 tmp_path, memory=3 << 30)
    one_line(res, "B0's footprint is 1e+20 long", "more than 32 times as long as wide")
    from ntrailer.explorer.sessions import optimal_payload

    with pytest.raises(NTrailerError) as info:
        optimal_payload({"vehicle": {"n": 1, "a": 1e20}, "scene": "loading-dock"})
    assert info.value.field == "footprint[0]"
