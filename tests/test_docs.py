"""The API reference's promises (issue: docs): numpydoc sections and a doctested example per public module.

Read with numpydoc's own parser, so a section that numpydoc would not render does not count.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil
import re
import textwrap
from pathlib import Path

import pytest
from numpydoc.docscrape import ClassDoc, FunctionDoc

ROOT = Path(__file__).resolve().parent.parent
API = ROOT / "docs" / "api.rst"
#: the specification as the site shows it: a copy of the contract (../shared/spec/MODEL.md where present)
SPEC = ROOT / "docs" / "spec.md"
CONTRACT = ROOT.parent / "shared" / "spec" / "MODEL.md"
#: modules whose every public function and class has its sections; a module joins when it is complete
COMPLETE = ["ntrailer", "ntrailer.mechanics", "ntrailer.bodies", "ntrailer.drive", "ntrailer.plan", "ntrailer.plan.paths",
            "ntrailer.plan.maneuvers", "ntrailer.plan.timing", "ntrailer.plan.flat", "ntrailer.plan.playback",
            "ntrailer.plan.feedback", "ntrailer.plan.limits", "ntrailer.plan.optimal", "ntrailer.plan.following", "ntrailer.presets", "ntrailer.analysis", "ntrailer.analysis.nonholonomy", "ntrailer.applied",
            "ntrailer.simulation", "ntrailer.parsing", "ntrailer.vehicle", "ntrailer.state", "ntrailer.dynamics",
            "ntrailer.errors", "ntrailer.analysis.one_trailer", "ntrailer.verify", "ntrailer.verify.maximal",
            "ntrailer.scenario", "ntrailer.ensemble", "ntrailer.plot", "ntrailer.engines", "ntrailer.plot.thesis",
            "ntrailer.io", "ntrailer.symbolic", "ntrailer.sweep", "ntrailer.sweep.schema", "ntrailer.sweep.store",
            "ntrailer.sweep.runner", "ntrailer.plot.plan", "ntrailer.analysis.linear", "ntrailer.engines.base",
            "ntrailer.engines.cache", "ntrailer.verify.brackets", "ntrailer.lateral", "ntrailer.engines.scipy_engine",
            "ntrailer.records", "ntrailer.engines.heyoka_engine", "ntrailer.engines.heyoka_batch",
            "ntrailer.engines.jax_engine", "ntrailer.accessor", "ntrailer.analysis.equilibria",
            "ntrailer.analysis.circles", "ntrailer.plot.common", "ntrailer.plot.trajectory", "ntrailer.plot.animate",
            "ntrailer.plot.circles", "ntrailer.plot.nonholonomy", "ntrailer.plot.sweep",
            "ntrailer.symbolic.hamel", "ntrailer.symbolic.examples", "ntrailer.symbolic.display", "ntrailer.plot.figure_data",
            "ntrailer.schema", "ntrailer.version", "ntrailer.engines.heyoka_system", "ntrailer.plan.planner",
            "ntrailer.plan.samples", "ntrailer.plan.sampled", "ntrailer.engines.stepping", "ntrailer.gym",
            "ntrailer.gym.task", "ntrailer.gym.bay", "ntrailer.gym.vector", "ntrailer.gym.render", "ntrailer.plan.commonroad", "ntrailer.kinematic",
            "ntrailer.kinematic_simulation", "ntrailer.engines.kinematic_engine", "ntrailer.plan.scenes",
            "ntrailer.analysis.grip", "ntrailer.export", "ntrailer.engines.arc_batch", "ntrailer.plan.search",
            "ntrailer.plan.search.world", "ntrailer.plan.search.primitives", "ntrailer.plan.search.approach",
            "ntrailer.plan.search.hybrid_astar",
            "ntrailer.plan.pipeline", "ntrailer.plan.closed_loop", "ntrailer.model", "ntrailer.engines.packing",
            "ntrailer.registry", "ntrailer.plan.kinematic_plan",
            "ntrailer.io.atomic", "ntrailer.io.formats", "ntrailer.io.parquet", "ntrailer.plan.montecarlo",
            "ntrailer.plot.montecarlo", "ntrailer.analysis.identification", "ntrailer.plan.estimation",
            "ntrailer.plan.predictive", "ntrailer.plan.rate_lqr", "ntrailer.plan.collocation", "ntrailer.units"]

#: the front-ends: they parse, call the library and format; documented by their --help and the guide
FRONT_ENDS = ("ntrailer.cli", "ntrailer.explorer", "ntrailer.interrupts")  # explorer.api and explorer.drive with it


def documented_modules() -> list[str]:
    """The modules the API reference lists (``ntrailer.x.y`` entries of docs/api.rst that are modules)."""
    names = re.findall(r"^\s{3}(ntrailer(?:\.\w+)*)\s*$", API.read_text(), re.M)
    out = []
    for name in names:
        try:
            importlib.import_module(name)
        except ImportError:  # a name inside the package (ntrailer.Vehicle), not a module
            continue
        out.append(name)
    return out


def public(module):
    for name in getattr(module, "__all__", []):
        obj = getattr(module, name, None)
        if inspect.isfunction(obj) or inspect.isclass(obj):
            yield name, obj


@pytest.mark.parametrize("name", documented_modules())
def test_every_public_module_has_a_doctested_example(name):
    mod = importlib.import_module(name)
    docs = [mod.__doc__ or ""] + [obj.__doc__ or "" for _, obj in public(mod)]
    assert any(">>>" in d for d in docs), f"{name}: no example (>>>) in its docstring or its public names'"


@pytest.mark.parametrize("name", COMPLETE)
def test_public_functions_and_classes_have_numpydoc_sections(name):
    mod = importlib.import_module(name)
    lacking = []
    for attr, obj in public(mod):
        parsed = (ClassDoc if inspect.isclass(obj) else FunctionDoc)(obj, config={"show_class_members": False})
        try:
            params = [p for p in inspect.signature(obj).parameters if p not in ("self", "cls")]
        except (TypeError, ValueError):
            params = []
        if getattr(obj, "_is_protocol", False):  # an interface (typing.Protocol) is not constructed
            params = []
        if params and not (parsed["Parameters"] or (inspect.isclass(obj) and parsed["Attributes"])):
            lacking.append(f"{attr}: Parameters")
        returns_none = inspect.isfunction(obj) and inspect.signature(obj).return_annotation in (None, "None")
        if inspect.isfunction(obj) and not returns_none and not (parsed["Returns"] or parsed["Yields"]):
            lacking.append(f"{attr}: Returns")
        if not parsed["Examples"] and ">>>" not in (obj.__doc__ or ""):
            lacking.append(f"{attr}: Examples")
    assert not lacking, f"{name}: " + ", ".join(lacking)


def _own_raises(fn: ast.AST) -> list[str]:
    """The ``raise`` statements in a function's own body (not in functions defined inside it)."""
    found = []

    def visit(node, top):
        if not top and isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)):
            return
        if isinstance(node, ast.Raise) and node.exc is not None:
            found.append(ast.unparse(node))
        for child in ast.iter_child_nodes(node):
            visit(child, False)

    visit(fn, True)
    return found


@pytest.mark.parametrize("name", COMPLETE)
def test_what_raises_says_so(name):
    """A public function (or a class's ``__init__``/``__post_init__``) whose body raises has a Raises section."""
    lacking = []
    for attr, obj in public(importlib.import_module(name)):
        try:
            node = ast.parse(textwrap.dedent(inspect.getsource(inspect.unwrap(obj)))).body[0]
        except (OSError, TypeError):
            continue
        if inspect.isclass(obj):
            bodies = [f for f in node.body if isinstance(f, ast.FunctionDef) and f.name in ("__init__", "__post_init__")]
        else:
            bodies = [node]
        raises = [r for b in bodies for r in _own_raises(b)]
        parsed = (ClassDoc if inspect.isclass(obj) else FunctionDoc)(obj, config={"show_class_members": False})
        if raises and not parsed["Raises"]:
            lacking.append(f"{attr} ({raises[0][:60]})")
    assert not lacking, f"{name}: no Raises section: " + ", ".join(lacking)


def test_the_reference_lists_every_library_module():
    """Every module of the package is in the API reference (with its sections checked) or is a front-end;
    the two submodules the analysis package's functions shadow have their other public names listed."""
    import ntrailer

    listed = set(documented_modules())
    text = API.read_text()
    missing = []
    for info in pkgutil.walk_packages(ntrailer.__path__, "ntrailer."):
        name = info.name
        if name.startswith(FRONT_ENDS) or name == "ntrailer.cli.__main__":
            continue
        if name in ("ntrailer.analysis.equilibria", "ntrailer.analysis.circles"):
            mod = importlib.import_module(name)
            shown = set(importlib.import_module("ntrailer.analysis").__all__)
            missing += [f"{name}.{a}" for a in mod.__all__ if a not in shown and f"   {name}.{a}\n" not in text]
        elif name not in listed:
            missing.append(name)
        if name not in COMPLETE:
            missing.append(f"{name} (not in COMPLETE)")
    assert not missing, f"not in docs/api.rst: {missing}"


#: ``§11``: a citation of a section of the spec
SECTION = re.compile(r"§\s?(\d+)")
#: ``[3.26]``: a citation of an equation number (the spec's are the source's, chapters 1 to 3 and its appendix)
CITATION = re.compile(r"(?<![\w=(\[,.])\[([1-9]\.\d+)\](?![\w(])")


def _prose(text: str) -> str:
    """``text`` without its doctest examples (the lines from ``>>>`` to the next blank line)."""
    out, example = [], False
    for line in text.splitlines():
        if line.strip().startswith(">>>"):
            example = True
        elif not line.strip():
            example = False
        if not example:
            out.append(line)
    return "\n".join(out)


def _citations(pattern: re.Pattern = CITATION) -> dict[str, set[str]]:
    """Each equation number (or section, with ``SECTION``) cited in the package's docstrings and comments, and where."""
    import ntrailer

    found: dict[str, set[str]] = {}
    for path in sorted(Path(ntrailer.__file__).parent.rglob("*.py")):
        source = path.read_text()
        texts = [ast.get_docstring(node, clean=False) or "" for node in ast.walk(ast.parse(source))
                 if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))]
        texts += [line.split("#", 1)[1] for line in source.splitlines() if "#" in line]
        for text in texts:
            for number in pattern.findall(_prose(text)):
                found.setdefault(number, set()).add(path.name)
    return found


def test_every_cited_equation_is_in_the_specification():
    equations = set(re.findall(r"\[([1-9]\.\d+)\]", SPEC.read_text()))
    cited = _citations()
    assert len(cited) > 30, sorted(cited)  # the pattern finds the citations (the package cites about 40 numbers)
    dangling = {number: sorted(where) for number, where in cited.items() if number not in equations}
    assert not dangling, f"cited but not in docs/spec.md: {dangling}"


@pytest.mark.skipif(not CONTRACT.exists(), reason="the contract (../shared/spec/MODEL.md) is not beside this checkout")
def test_the_specification_page_is_the_contract():
    assert SPEC.read_text() == CONTRACT.read_text(), "docs/spec.md differs from ../shared/spec/MODEL.md: copy it again"


def test_every_cited_section_is_in_the_specification():
    sections = set(re.findall(r"^## (\d+)\.", SPEC.read_text(), re.M))
    cited = _citations(SECTION)
    assert {"6", "11", "12"} <= set(cited), sorted(cited)
    dangling = {number: sorted(where) for number, where in cited.items() if number not in sections}
    assert not dangling, f"sections cited but not in docs/spec.md: {dangling}"


def test_the_units_page_gives_every_trajectory_variable_its_units():
    """docs/guide/units.md is written by hand: it must name every variable of the schema with its units."""
    from pathlib import Path

    from ntrailer.schema import VARIABLES
    from ntrailer.units import unit

    text = (Path(__file__).resolve().parents[1] / "docs" / "guide" / "units.md").read_text()
    for name, (dims, meaning, quantity) in VARIABLES.items():
        row = f"| `{name}` | {' × '.join(dims)} | {meaning} | {unit(quantity)} | {unit(quantity, 'SI')} |"
        assert row in text, row


def test_every_gallery_script_shows_or_saves_its_figures_and_the_pages_print_no_reprs(tmp_path):
    """Run alone, a gallery script ends in ntrailer.plot.show (headless: its figures saved, each path said); the
    built pages capture no reprs of the last expression (no stray ``Text(...)`` under a figure)."""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    scripts = sorted((root / "examples" / "gallery").glob("plot_*.py"))
    assert len(scripts) >= 15
    for script in scripts:
        assert "\nshow()\n" in script.read_text(), script.name
    titles = " ".join(s.read_text().split('"""')[1] for s in scripts)
    for topic in ("truck", "dock", "Driving"):  # the steered preset, planning among walls, driving by the API
        assert topic in titles, topic
    conf = (root / "docs" / "conf.py").read_text()
    assert '"capture_repr": ()' in conf and '"matplotlib_animations": (True, "jshtml")' in conf
    res = subprocess.run([sys.executable, str(scripts[0])], cwd=tmp_path, capture_output=True, text=True,
                         timeout=300, env={**__import__("os").environ, "MPLBACKEND": "Agg"})
    assert res.returncode == 0, res.stderr
    said = [line.split("figure: ")[1] for line in res.stdout.splitlines() if line.startswith("figure: ")]
    assert said and all((tmp_path / p).exists() for p in said), res.stdout
