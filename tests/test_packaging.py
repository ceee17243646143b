"""The package installs what it imports, ships its static files, and has one version string."""

import ast
import re
import subprocess
import sys
import tomllib
import zipfile
from importlib.metadata import packages_distributions, version
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent
SRC = ROOT / "src" / "ntrailer"
#: Used by name rather than imported: xarray's NetCDF and Zarr back-ends.
BACKENDS = {"netCDF4", "zarr"}


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


#: The optional extras and the only modules that may import them (a user without the extra has the rest).
EXTRA_MODULES = {"gym": ("gym/",), "commonroad": ("plan/commonroad.py",), "parquet": ("io/parquet.py",)}


def _names(requirements) -> set[str]:
    return {_norm(re.split(r"[<>=!~\[; ]", d, maxsplit=1)[0]) for d in requirements}


def _declared(extra: str | None = None) -> set[str]:
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    return _names(meta["dependencies"] if extra is None else meta["optional-dependencies"][extra])


def _imported_top_level(where=lambda rel: True) -> set[str]:
    names = set()
    for path in SRC.rglob("*.py"):
        if not where(path.relative_to(SRC).as_posix()):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return names


def _extra_of(rel: str) -> str | None:
    return next((e for e, prefixes in EXTRA_MODULES.items() if rel.startswith(prefixes)), None)


def test_every_third_party_import_is_a_declared_dependency():
    dists = packages_distributions()
    missing = {}
    for extra in (None, *EXTRA_MODULES):
        declared = _declared() | (_declared(extra) if extra else set())
        imported = _imported_top_level(lambda rel: _extra_of(rel) == extra)
        for mod in sorted((imported | BACKENDS) - set(sys.stdlib_module_names) - {"ntrailer"}):
            owners = {_norm(d) for d in dists.get(mod, [])}
            assert owners, f"{mod} is imported but no installed distribution provides it"
            if not owners & declared:
                missing[mod] = (extra or "dependencies", sorted(owners))
    assert not missing, f"imported but not declared where it is imported (module: (extra, owners)): {missing}"


def test_the_extras_are_in_all_and_the_lock():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert set(EXTRA_MODULES) <= set(re.findall(r"\w+", meta["optional-dependencies"]["all"][0].split("[")[1]))
    locked = _names(line for line in (ROOT / "requirements.lock").read_text().splitlines()
                    if line and not line.startswith("#"))
    for extra in EXTRA_MODULES:
        assert _declared(extra) <= locked, f"the lock pins none of [{extra}]'s {sorted(_declared(extra))}"


def test_one_version_string():
    import ntrailer

    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert ntrailer.__version__ == version("ntrailer") == meta
    assert "__version__ =" not in (SRC / "__init__.py").read_text()


@pytest.mark.slow
def test_the_wheel_carries_the_explorer_page_and_the_entry_point(tmp_path):
    subprocess.run([sys.executable, "-m", "build", "--wheel", "--outdir", str(tmp_path), str(ROOT)], check=True,
                   capture_output=True, timeout=600)
    (wheel,) = tmp_path.glob("ntrailer-*.whl")
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        entry = next(z.read(n).decode() for n in names if n.endswith("entry_points.txt"))
        requires = [ln for n in names if n.endswith("METADATA") for ln in z.read(n).decode().splitlines()
                    if ln.startswith("Requires-Dist:")]
    assert {"ntrailer/explorer/static/index.html", "ntrailer/explorer/static/app.js"} <= names
    assert "ntrailer = ntrailer.cli:main" in entry
    for dep in ("dask", "distributed", "zarr", "netCDF4", "heyoka"):
        assert any(dep in r for r in requires), dep


SWEEP = '[base.vehicle]\nn = 1\n[base.run]\nt_final = 1.0\n[vary]\n"initial.omega" = [0.5, 1.0]\n'


@pytest.mark.slow
def test_a_fresh_venv_with_the_wheel_runs_every_command(tmp_path):
    """The wheel alone, installed into a fresh virtual environment outside the dev tree, runs: simulate, a tiny
    sweep, and the explorer serving its page (its package data, entry points and static files are in it).

    The wheel goes in with ``--no-deps``; its dependencies are the test environment's own (the lock's, which
    ``make test`` installed), seen through a path file. Resolving the dependencies from the package's metadata
    without the lock is ``make check-install``'s part (CI, every admitted Python): here it would download and
    install the whole lock again (three minutes) to prove it a second time."""
    import os
    import re
    import urllib.request

    # nothing of the dev tree on any path, pip's included (it would take the tree's metadata for an install)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["NTRAILER_CACHE"] = str(tmp_path / "cache")
    subprocess.run([sys.executable, "-m", "build", "--wheel", "--outdir", str(tmp_path / "dist"), str(ROOT)],
                   check=True, capture_output=True, timeout=600, env=env)
    (wheel,) = (tmp_path / "dist").glob("ntrailer-*.whl")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300, env=env)
    import sysconfig

    here = sysconfig.get_paths()["purelib"]  # the test environment's packages (a path line: its own .pth files,
    # the editable install of the dev tree among them, are not read)
    there = subprocess.run([str(venv / "bin" / "python"), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                           capture_output=True, text=True, check=True, timeout=120).stdout.strip()
    Path(there, "locked-dependencies.pth").write_text(here + "\n")
    res = subprocess.run([str(venv / "bin" / "pip"), "install", "-q", "--no-deps", str(wheel)],
                         capture_output=True, text=True, timeout=1200, env=env)
    assert res.returncode == 0, res.stderr[-2000:]
    run_dir = tmp_path / "work"
    run_dir.mkdir()
    exe = str(venv / "bin" / "ntrailer")
    found = subprocess.run([str(venv / "bin" / "python"), "-c", "import ntrailer; print(ntrailer.__file__)"],
                           cwd=run_dir, env=env, capture_output=True, text=True)
    assert found.returncode == 0, found.stderr
    where = found.stdout
    assert str(venv) in where and str(ROOT / "src") not in where
    sim = subprocess.run([exe, "simulate", "--t-final", "1", "--out", "x.nc", "--json"], cwd=run_dir, env=env,
                         capture_output=True, text=True, timeout=300)
    assert sim.returncode == 0, sim.stderr
    (run_dir / "s.toml").write_text(SWEEP)
    sw = subprocess.run([exe, "sweep", "s.toml", "--out", "r.zarr", "--workers", "1", "--quiet"], cwd=run_dir, env=env,
                        capture_output=True, text=True, timeout=300)
    assert sw.returncode == 0, sw.stderr
    proc = subprocess.Popen([exe, "explore", "--port", "0"], cwd=run_dir, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        url = re.search(r"http://127\.0\.0\.1:\d+/\?token=\S+", line).group(0)
        with urllib.request.urlopen(url, timeout=30) as r:
            assert r.status == 200 and b"ntrailer explorer" in r.read()
    finally:
        proc.terminate()
        proc.wait(timeout=120)  # a ceiling for a loaded machine (as in test_explorer), not a timing assumption
