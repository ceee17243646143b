"""The package's layer rules (DESIGN.md, "The next shape"), read off its own source, in the manner of
python-control's meta-tests: each rule is checked on the import statements and calls themselves."""

import ast
import functools
from pathlib import Path

import pytest

SRC = Path(__file__).parent.parent / "src" / "ntrailer"
#: ODE integrators: only ntrailer.engines may import them.
INTEGRATORS = {"heyoka", "diffrax"}
SCIPY_INTEGRATORS = {"solve_ivp", "odeint", "ode", "DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA"}
#: Calls that write files: only ntrailer.io makes them. The engines' compiled-integrator cache writes
#: its own files (a cache, not an output, with its own safety rules: engines/cache.py).
WRITERS = {"savefig", "to_netcdf", "to_zarr", "mkstemp", "write_text", "write_bytes", "os.replace", "os.rename",
           "tomli_w.dump", "pickle.dump", "json.dump", "shutil.rmtree", "os.unlink", "os.remove"}
WRITER_EXCEPTIONS = {"engines/cache.py"}


def modules():
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC)
        parts = ["ntrailer", *rel.with_suffix("").parts]
        if parts[-1] == "__init__":
            parts = parts[:-1]
        yield ".".join(parts), rel.as_posix(), ast.parse(path.read_text()), path.name == "__init__.py"


def resolve(name: str, node: ast.ImportFrom, is_package: bool) -> str:
    """The absolute module of a relative ``from ... import``."""
    if node.level == 0:
        return node.module or ""
    base = name.split(".") if is_package else name.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def imports(name, tree, is_package, *, top_level_only=False):
    """``(module imported, names, node)`` for every import (or only those run at import time)."""
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    if top_level_only:  # also imports under module-level try / if blocks
        nodes = [n for stmt in tree.body for n in ast.walk(stmt)
                 if not isinstance(stmt, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))]
    for node in nodes:
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, [], node
        elif isinstance(node, ast.ImportFrom):
            yield resolve(name, node, is_package), [a.name for a in node.names], node


ALL = list(modules())


@pytest.mark.parametrize("name,rel,tree,is_package", ALL, ids=[m[1] for m in ALL])
def test_only_engines_import_an_ode_integrator(name, rel, tree, is_package):
    if name.startswith("ntrailer.engines"):
        return
    for mod, names, node in imports(name, tree, is_package):
        assert mod.split(".")[0] not in INTEGRATORS, f"{rel}:{node.lineno} imports {mod}"
        if mod == "scipy.integrate":
            assert not set(names) & SCIPY_INTEGRATORS, f"{rel}:{node.lineno} imports {names} from scipy.integrate"


@pytest.mark.parametrize("name,rel,tree,is_package", ALL, ids=[m[1] for m in ALL])
def test_nothing_outside_cli_imports_the_cli(name, rel, tree, is_package):
    if name.startswith("ntrailer.cli"):
        return
    for mod, names, node in imports(name, tree, is_package):
        assert not mod.startswith("ntrailer.cli"), f"{rel}:{node.lineno} imports {mod}"
        if mod == "ntrailer":
            assert "cli" not in names, f"{rel}:{node.lineno} imports the cli"


@pytest.mark.parametrize("name,rel,tree,is_package", ALL, ids=[m[1] for m in ALL])
def test_no_private_name_is_imported_across_modules(name, rel, tree, is_package):
    for mod, names, node in imports(name, tree, is_package):
        if mod.startswith("ntrailer") or getattr(node, "level", 0):
            private = [n for n in names if n.startswith("_") and not n.startswith("__")]
            assert not private, f"{rel}:{node.lineno} imports {private} from {mod}"


@pytest.mark.parametrize("name,rel,tree,is_package", ALL, ids=[m[1] for m in ALL])
def test_only_io_writes_files(name, rel, tree, is_package):
    if rel.startswith("io/") or rel in WRITER_EXCEPTIONS:  # the package ntrailer.io
        return
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            f = node.func
            called = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else None
            if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name):
                qualified = f"{f.value.id}.{f.attr}"
                assert qualified not in WRITERS, f"{rel}:{node.lineno} calls {qualified}: file writes belong to ntrailer.io"
            assert called not in WRITERS, f"{rel}:{node.lineno} calls {called}: file writes belong to ntrailer.io"
            if called == "open" and len(node.args) > 1 and isinstance(node.args[1], ast.Constant):
                assert not set(str(node.args[1].value)) & set("wax+"), f"{rel}:{node.lineno} opens a file to write"


def test_no_import_time_cycle():
    known = {m[0] for m in ALL}
    graph = {}
    for name, rel, tree, is_package in ALL:
        edges = set()
        for mod, names, node in imports(name, tree, is_package, top_level_only=True):
            subs = {f"{mod}.{n}" for n in names if f"{mod}.{n}" in known}  # `from . import x` of a submodule
            edges |= subs
            if mod in known and mod != name and (not names or len(subs) < len(names)):
                edges.add(mod)
        graph[name] = edges
    state, stack = {}, []

    def visit(m):
        state[m] = "open"
        stack.append(m)
        for d in sorted(graph.get(m, ())):
            if state.get(d) == "open":
                raise AssertionError("import-time cycle: " + " -> ".join(stack[stack.index(d):] + [d]))
            if d not in state:
                visit(d)
        stack.pop()
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m)


def test_each_package_says_what_goes_in_it():
    """DESIGN-style notes: every package's docstring says what belongs there."""
    for init in SRC.rglob("__init__.py"):
        doc = ast.get_docstring(ast.parse(init.read_text())) or ""
        assert len(doc.split()) >= 12, f"{init.relative_to(SRC)} needs a note on what goes in it"


# -- every import, at any depth (imports inside functions included) -----------------------------------------

#: The layers, lowest first (DESIGN.md, "The shape now"): a module imports only its own layer or those below.
LAYERS = [
    ("base", ["ntrailer.errors", "ntrailer.version", "ntrailer.records", "ntrailer.parsing", "ntrailer.interrupts",
              "ntrailer.registry", "ntrailer.units"]),
    ("model", ["ntrailer.vehicle", "ntrailer.applied", "ntrailer.state", "ntrailer.dynamics", "ntrailer.mechanics",
               "ntrailer.bodies", "ntrailer.lateral", "ntrailer.presets", "ntrailer.kinematic", "ntrailer.model"]),
    ("engines", ["ntrailer.engines"]),
    ("results", ["ntrailer.schema", "ntrailer.export", "ntrailer.io"]),
    ("runs", ["ntrailer.simulation", "ntrailer.ensemble", "ntrailer.scenario", "ntrailer.drive",
              "ntrailer.kinematic_simulation"]),
    ("analyses", ["ntrailer.analysis", "ntrailer.verify", "ntrailer.symbolic", "ntrailer.plan", "ntrailer.sweep"]),
    ("presentation", ["ntrailer.plot", "ntrailer.accessor", "ntrailer.explorer", "ntrailer.cli", "ntrailer",
                      "ntrailer.gym"]),
]
#: Third-party libraries heavy enough that importing them lazily (or a module of ours that imports them at the
#: top) is worth an import inside a function.
HEAVY = {"matplotlib", "jax", "diffrax", "heyoka", "dask", "distributed", "sympy", "casadi", "xarray", "scipy",
         "netCDF4", "zarr", "control", "shapely"}
#: Where imports inside functions are the design: the command line (its help must not import the numerics)
#: and the accessor (the top of the presentation, registered by the package; its methods call down when called).
LAZY_BY_DESIGN = ("ntrailer.cli", "ntrailer.accessor", "ntrailer")


def layer_of(module: str) -> int:
    best, rank = -1, None
    for i, (_, prefixes) in enumerate(LAYERS):
        for p in prefixes:
            if (module == p or module.startswith(p + ".")) and len(p) > best:
                best, rank = len(p), i
    assert rank is not None, f"{module} is in no layer of tests/test_layers.py: add it to LAYERS"
    return rank


@functools.lru_cache(maxsize=None)
def graph(top_level_only=False):
    known = {m[0] for m in ALL}
    out = {}
    for name, rel, tree, is_package in ALL:
        edges = {}
        for mod, names, node in imports(name, tree, is_package, top_level_only=top_level_only):
            targets = {f"{mod}.{n}" for n in names if f"{mod}.{n}" in known} or ({mod} if mod in known else set())
            for t in targets - {name}:
                edges.setdefault(t, node)
        out[name] = edges
    return out


def package_of(module: str) -> str:
    is_package = any(m[0] == module and m[3] for m in ALL)
    return module if is_package else module.rsplit(".", 1)[0]


def test_no_cycle_between_packages_imports_in_functions_included():
    g = {m: set(e) for m, e in graph().items()}
    index, low, stack, on, comps, counter = {}, {}, [], set(), [], [0]

    def strong(v):  # Tarjan's strongly connected components
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(g[v]):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            comps.append(sorted(comp))

    for v in sorted(g):
        if v not in index:
            strong(v)
    crossing = [c for c in comps if len(c) > 1 and len({package_of(m) for m in c}) > 1]
    assert not crossing, f"import cycles across packages (at any depth): {crossing}"


def test_each_module_imports_only_its_layer_or_below():
    bad = []
    for name, edges in graph().items():
        for target, node in edges.items():
            if layer_of(target) > layer_of(name):
                bad.append(f"{name}:{node.lineno} ({LAYERS[layer_of(name)][0]}) imports {target} "
                           f"({LAYERS[layer_of(target)][0]})")
    assert not bad, "up-calls:\n" + "\n".join(bad)


def test_imports_inside_functions_only_defer_a_heavy_dependency():
    trees = {m[0]: m for m in ALL}

    def heavy_at_top(module):
        name, rel, tree, is_package = trees[module]
        return any(mod.split(".")[0] in HEAVY for mod, _, _ in imports(name, tree, is_package, top_level_only=True))

    bad = []
    for name, rel, tree, is_package in ALL:
        if name in LAZY_BY_DESIGN or any(name.startswith(p + ".") for p in LAZY_BY_DESIGN if p != "ntrailer"):
            continue
        top = set(graph(top_level_only=True)[name])
        for target, node in graph()[name].items():
            if target in top:
                continue
            if not heavy_at_top(target):
                bad.append(f"{rel}:{node.lineno} imports {target} inside a function, which defers nothing heavy")
    assert not bad, "\n".join(bad)
