"""The API reference's promises (issue: docs): numpydoc sections and a doctested example per public module.

Read with numpydoc's own parser, so a section that numpydoc would not render does not count.
"""

from __future__ import annotations

import importlib
import inspect
import re
from pathlib import Path

import pytest
from numpydoc.docscrape import ClassDoc, FunctionDoc

API = Path(__file__).resolve().parent.parent / "docs" / "api.rst"
#: modules whose every public function and class has its sections; a module joins when it is complete
COMPLETE = ["ntrailer", "ntrailer.mechanics", "ntrailer.bodies", "ntrailer.drive", "ntrailer.plan", "ntrailer.plan.paths",
            "ntrailer.plan.maneuvers", "ntrailer.plan.timing", "ntrailer.plan.flat", "ntrailer.plan.playback",
            "ntrailer.plan.feedback", "ntrailer.analysis", "ntrailer.analysis.nonholonomy", "ntrailer.applied",
            "ntrailer.simulation", "ntrailer.inputs", "ntrailer.vehicle", "ntrailer.state", "ntrailer.dynamics",
            "ntrailer.errors", "ntrailer.analysis.one_trailer", "ntrailer.verify", "ntrailer.verify.maximal",
            "ntrailer.scenario", "ntrailer.ensemble", "ntrailer.plot", "ntrailer.engines", "ntrailer.plot.thesis",
            "ntrailer.io", "ntrailer.symbolic", "ntrailer.sweep", "ntrailer.sweep.schema", "ntrailer.sweep.store",
            "ntrailer.sweep.runner", "ntrailer.plot.plan", "ntrailer.analysis.linear", "ntrailer.engines.base",
            "ntrailer.engines.cache", "ntrailer.verify.brackets", "ntrailer.forces", "ntrailer.engines.scipy_engine",
            "ntrailer.records"]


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
