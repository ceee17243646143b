"""What every command shares: the Typer app, input parsing, error handling, progress, options."""

from __future__ import annotations

import contextlib
import importlib
import re
import signal
import sys
import time
from enum import Enum
from pathlib import Path
from typing import Annotated, Any, Callable, Optional

import typer
import typer.core

from .. import registry
from ..errors import NTrailerError
from ..parsing import parse_floats
from ..interrupts import Terminated, report, seen

__all__ = ["app", "parse_floats", "run_guarded", "ProgressBar", "Stages", "show_progress", "vehicle_overrides",
           "vehicle_from", "fmt_values", "choice", "value_of", "renamed", "unit_text", "CHOICES", "PANELS",
           "OPTION_UNITS"]

# The names the choice options offer (--help shows them as [a|b|c], and the shell completes them): the built-ins'
# from ntrailer.registry (one table, no numerics imported); the symbolic forms are written here (tests/test_cli_help.py
# holds them equal to ntrailer.symbolic.display.FORMS, whose module imports SymPy).
CHOICES: dict[str, tuple[str, ...]] = {
    "maneuver": registry.names("maneuver"),
    "scene": registry.names("scene"),
    "preset": registry.names("preset"),
    "engine": ("auto", *registry.names("engine")),
    "form": ("reduced", "cse", "auto"),
    "direction": ("forward", "reverse"),
    "method": ("flat", "optimal"),
    "feedback": ("path", "time"),
    "follower": registry.names("follower"),
    "joints": ("encoders", "pose", "last"),
    "steering": ("rate", "servo"),
    "antenna": ("tractor", "last"),
}


def choice(name: str) -> type[Enum]:
    """The Typer choice type of option ``name`` (its values :data:`CHOICES` ``[name]``)."""
    return Enum(name.title(), {v.replace("-", "_"): v for v in CHOICES[name]}, type=str)


def value_of(option: Any) -> Any:
    """A choice option's plain string (``None`` stays ``None``)."""
    return getattr(option, "value", option)


Maneuver, Scene, Preset, EngineName, Form, Direction, Method, Feedback, Follower, Joints, SteeringMode, Antenna = (
    choice(k) for k in ("maneuver", "scene", "preset", "engine", "form", "direction", "method", "feedback",
                        "follower", "joints", "steering", "antenna"))

@contextlib.contextmanager
def _whole_words():
    """While help is formatted: wrap whole words, so that ``--axle-drag`` or ``reverse-into-bay`` is never split at
    its hyphen across two lines (click's wrapper breaks on hyphens, and its ``wrap_text`` has no option)."""
    try:  # the text wrapper of the click Typer formats with (its own copy, or click)
        textwrap = importlib.import_module(typer.Context.formatter_class.__module__.rsplit(".", 1)[0] + "._textwrap")
        base = textwrap.TextWrapper
    except (ImportError, AttributeError):  # another layout: its own wrapping
        yield
        return

    class WholeWords(base):
        def __init__(self, *args, **kwargs):
            kwargs["break_on_hyphens"] = False
            super().__init__(*args, **kwargs)
    textwrap.TextWrapper = WholeWords
    try:
        yield
    finally:
        textwrap.TextWrapper = base


#: Every option's group in ``--help``, by its parameter's name: one table for every command, so that a flag is
#: found under the same heading wherever it appears (tests/test_cli_help.py holds every option to a group).
PANELS: dict[str, tuple[str, ...]] = {
    "Vehicle": ("config", "preset", "n", "M", "J0", "a", "m", "J", "ell", "mass", "inertia", "com", "drawbar",
                "hitch_offset", "wheelbase", "steer_max", "steer_rate_max"),
    "Initial state": ("u", "omega", "alpha", "energy", "beta", "x", "y", "theta", "s_front", "initial_steer"),
    "Applied inputs": ("force", "torque", "axle_drag", "axle_force", "schedule", "steer", "steer_rate"),
    "Maneuver": ("method", "scene_name", "scene_file", "model", "search", "waypoints", "maneuver", "width", "length",
                 "radius", "lead", "depth", "direction", "speed", "duration", "ramp"),
    "Limits": ("margin", "max_force", "max_speed", "steer_reserve", "friction", "allow_infeasible", "mu"),
    "Following": ("replay_", "feedback", "follower", "offset", "sensor_noise", "sensor_delay", "joints", "antenna",
                  "filter_", "steering", "steer_lag", "actuator_delay", "predict", "control_period", "geometry_error",
                  "model_error", "mass_error", "tolerance", "runs"),
    "Analysis": ("physical_only", "stream", "drag", "sigma", "n_max", "threshold", "form", "general", "latex", "var"),
    "Run": ("t_final", "dt", "engine", "tol", "lateral_forces", "time_limit", "seed", "workers", "scheduler", "port",
            "verbose"),
    "Output": ("out", "plot", "to", "follow", "fps", "frames", "size", "panel", "pdf", "overwrite", "json_", "quiet"),
}
_PANEL_OF = {name: panel for panel, names in PANELS.items() for name in names}

#: What each numerical option measures: a quantity of :data:`ntrailer.units.QUANTITIES` (a comma-separated list's
#: entries in order, the last repeated), ``"wall"`` (seconds of the computer's clock, whatever the vehicle's
#: units) or ``"number"`` (a count, a share, a ratio, a tolerance: no unit). Every option's help shows its unit the
#: same way, ``[unit: m (SI) or length]`` (:class:`_Command`); tests/test_cli_help.py holds every numerical option
#: of every command to this table.
OPTION_UNITS: dict[str, tuple[str, ...]] = {
    **{k: ("mass",) for k in ("M", "m", "mass")},
    **{k: ("inertia",) for k in ("J0", "J", "inertia")},
    **{k: ("length",) for k in ("a", "ell", "com", "drawbar", "hitch_offset", "wheelbase", "x", "y", "width",
                                "length", "radius", "lead", "depth", "offset")},
    **{k: ("angle",) for k in ("alpha", "beta", "theta", "initial_steer", "steer", "steer_max", "margin")},
    **{k: ("angular_rate",) for k in ("omega", "steer_rate", "steer_rate_max")},
    **{k: ("speed",) for k in ("u", "s_front", "speed", "max_speed")},
    **{k: ("time",) for k in ("t_final", "dt", "duration", "steer_lag", "control_period")},
    **{k: ("force",) for k in ("force", "max_force", "axle_force")},
    **{k: ("damping",) for k in ("axle_drag", "drag")},
    "torque": ("torque",), "energy": ("energy",),
    "sensor_noise": ("length", "angle", "angle"), "sigma": ("length", "angle", "angle", "angle"),
    "tolerance": ("length", "angle"), "time_limit": ("wall",),
    **{k: ("number",) for k in ("n", "n_max", "runs", "seed", "workers", "port", "frames", "fps", "size",
                                "sensor_delay", "actuator_delay", "mu", "friction", "ramp", "steer_reserve",
                                "mass_error", "model_error", "geometry_error", "tol", "threshold")},
}


_DEFAULT_PROSE = re.compile(r"\s*Default: (.*?)\.?\s*$", re.S)


def unit_text(name: str) -> str | None:
    """The unit an option's help shows (:data:`OPTION_UNITS`): ``"m (SI) or length"``, ``"rad"``, ``"m (SI) or
    length, rad, rad"``; None for a number without a unit or an option that is not numerical."""
    from ..units import QUANTITIES

    kinds = OPTION_UNITS.get(name)
    if not kinds or kinds == ("number",):
        return None
    parts = []
    for q in kinds:
        if q == "wall":
            parts.append("s of wall-clock time")
            continue
        words, si = QUANTITIES[q]
        parts.append(si if words == si else f"{si} (SI) or {words}")
    return ", ".join(parts)


class _Command(typer.core.TyperCommand):
    """A command whose help wraps whole words, writes a required argument bare and groups its options under the
    headings of :data:`PANELS`."""

    def format_help(self, ctx, formatter):
        with _whole_words():
            super().format_help(ctx, formatter)

    def format_options(self, ctx, formatter):
        """Arguments first, then each group of :data:`PANELS` in its order, the help flag last."""
        groups: dict[str, list] = {}
        for param in self.get_params(ctx):
            record = param.get_help_record(ctx)
            if record is None:
                continue
            if "[default:" not in record[1]:  # a default said in words ends the help: shown as Typer shows a value
                record = (record[0], _DEFAULT_PROSE.sub(r"  [default: \1]", record[1]))
            shown = unit_text(param.name or "") if param.param_type_name == "option" else None
            if shown:  # every unit in one place and one style, after the help and its default
                record = (record[0], f"{record[1]}  [unit: {shown}]")
            heading = ("Arguments" if param.param_type_name == "argument" else
                       _PANEL_OF.get(param.name or "", "Options"))
            groups.setdefault(heading, []).append(record)
        for heading in ("Arguments", *PANELS, "Options"):
            if heading in groups:
                with formatter.section(heading):
                    formatter.write_dl(groups[heading])

    def collect_usage_pieces(self, ctx):
        """The usage line as click and POSIX write it: a required argument bare (``RUN.nc``), an optional one in
        brackets; Typer's braces (``{RUN.nc}``) read as a placeholder to fill in."""
        return [re.sub(r"^\{(.+)\}((?:\.\.\.)?)$", r"\1\2", piece) for piece in super().collect_usage_pieces(ctx)]


class _Group(typer.core.TyperGroup):
    """The root: its help wraps whole words."""

    def format_help(self, ctx, formatter):
        with _whole_words():
            super().format_help(ctx, formatter)


class _Typer(typer.Typer):
    """The app: every command a :class:`_Command`."""

    def command(self, *args, cls=None, **kwargs):
        return super().command(*args, cls=cls or _Command, **kwargs)


app = _Typer(
    cls=_Group,
    name="ntrailer",
    # default_map: the root's own --help flag gets a bool when absent, so Typer does not build a pydantic
    # adapter to coerce its None (that import was a third of every `ntrailer CMD --help`)
    context_settings={"show_default": True, "max_content_width": 100, "default_map": {"help": False}},
    help="Articulated vehicles (a tractor towing n trailers, every body on no-slip axles) under their own inertia "
         "and applied forces: simulate and animate a convoy, plan and replay its maneuvers, explore it in a "
         "browser, sweep its parameters, and compute the theory's answers (equilibria, circles, the one-trailer "
         "regimes, the degree of nonholonomy) and check them against first principles.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # help text is plain: [vehicle] and [3.1] are shown, not read as markup
)


def _show_version(value: bool) -> None:
    if value:
        from .. import __version__

        typer.echo(f"ntrailer {__version__}")
        raise typer.Exit()


@app.callback()
def _root(version: Annotated[bool, typer.Option("--version", is_eager=True, callback=_show_version,
                                                help="Print the version and exit.")] = False) -> None:
    """Dynamics of an articulated n-trailer vehicle: simulate, verify and analyse."""


def renamed(value: Any, old_value: Any, name: str, old: str, *, default: Any = None, required: bool = False) -> Any:
    """A flag's value, given under its name or under its old one (``--figure`` for ``--plot``, ``--u0`` for ``--u``):
    the old names stay, hidden from ``--help``, for a release, with a warning. Both at once, or a required flag under
    neither, is an error naming the flag."""
    if old_value is not None:
        if value is not None:
            raise NTrailerError(f"{old} is the old name of {name}: give one of them", field=name.lstrip("-"),
                                value=old_value, allowed=name)
        typer.echo(f"warning: {old} is now {name} (the old name goes in a later release)", err=True)
        value = old_value
    if value is None and required:
        raise NTrailerError(f"missing option {name}", field=name.lstrip("-"), value=None, allowed=name)
    return default if value is None else value


def as_flags(msg: str) -> str:
    """The library names its arguments (`` `overwrite=True` ``); on the command line that is the flag
    of the same name (``--overwrite``, ``--physical-only``).

    >>> as_flags("pass `overwrite=True` to replace it")
    'pass --overwrite to replace it'
    """
    return re.sub(r"`([a-z_]+)=True`", lambda m: "--" + m.group(1).replace("_", "-"), msg)


def run_guarded(fn: Callable[[], Any]) -> Any:
    """Run a command body: bad input becomes ``error: ...`` and exit 2; Ctrl-C exit 130 and
    SIGTERM exit 143, each with one line saying that nothing was written. Library warnings are held and
    shown after a run that succeeds, one ``warning: ...`` line each; a run that fails shows only its error."""
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        try:
            out = fn()
        except NTrailerError as exc:
            if seen():  # a library turned the signal into a failure of its own (IPOPT: NonIpopt_Exception_Thrown)
                raise typer.Exit(report(seen()[0])) from None
            typer.echo(f"error: {as_flags(str(exc))}", err=True)
            raise typer.Exit(2) from None
        except Terminated:
            raise typer.Exit(report(signal.SIGTERM)) from None
        except KeyboardInterrupt:
            raise typer.Exit(report(signal.SIGINT)) from None
        except typer.Exit:  # a command that said its own last line (an interrupted sweep: what it kept)
            raise
        except Exception:
            # a signal that landed inside a library's import or C code can surface as another error
            if seen():
                raise typer.Exit(report(seen()[0])) from None
            raise
    if seen():  # a signal that a library swallowed (an exception ignored in a gc callback): the run still ends so
        raise typer.Exit(report(seen()[0]))
    for w in caught:
        typer.echo(f"warning: {' '.join(str(w.message).split())}", err=True)
    return out


class ProgressBar:
    """Progress over simulated time, frames or chunks: on a terminal a rich bar with a spinner, after a moment,
    whether or not the work has reported yet (a first run's compile, a solver's start: the spinner and the clock
    move while nothing else can); piped (standard error not a terminal), one line when a stage that took its moment
    ends well (``integrating: 40 in 3.1 s``), so that a log shows what a long wait was, while a run that fails says
    only its one ``error:`` line; ``--quiet``, nothing (``enabled`` is :func:`show_progress`'s answer). Close it in a
    ``finally``."""

    def __init__(self, total: float, *, enabled: bool | str, label: str = "integrating", delay: float = 0.5,
                 console=None):
        """``console``: where to draw (a ``rich.console.Console``; default standard error)."""
        import threading

        self.total, self.label, self.delay, self.console = total, label, delay, console
        self.lines = enabled == "lines"
        self.enabled = bool(enabled) and not self.lines
        self._start = time.perf_counter()
        self._progress = None
        self._task = None
        self._said = False
        self._closed = False
        self._lock = threading.Lock()
        self._timer = None
        if self.enabled:  # the bar appears after its moment even if no progress has come by then
            self._timer = threading.Timer(max(self.delay, 0.0), self._show)
            self._timer.daemon = True
            self._timer.start()

    def _show(self) -> None:
        with self._lock:
            if self._progress is not None or self._closed:
                return
            from rich.console import Console
            from rich.progress import BarColumn, Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

            self._progress = Progress(SpinnerColumn(), TextColumn(self.label), BarColumn(),
                                      TextColumn("{task.completed:.4g} / {task.total:.4g}"),
                                      TimeElapsedColumn(), transient=True,
                                      console=self.console or Console(stderr=True))  # stdout stays clean for --json
            self._progress.start()
            self._task = self._progress.add_task(self.label, total=self.total)

    def __call__(self, t: float) -> None:
        if self.lines:
            self._said = True  # the stage ran: said at its end (close), where it ends well
            return
        if not self.enabled:
            return
        if self._progress is None:  # the timer draws the bar after its moment; a report that comes first, too
            if time.perf_counter() - self._start < self.delay:
                return
            self._show()
        with self._lock:
            if self._progress is not None and not self._closed:
                self._progress.update(self._task, completed=t)

    def close(self) -> None:
        took = time.perf_counter() - self._start
        if self._said and took >= self.delay and sys.exc_info()[0] is None:  # (called from a finally: no error)
            typer.echo(f"{self.label}: {self.total:.4g} in {took:.3g} s", err=True)
        if self._timer is not None:
            self._timer.cancel()
        with self._lock:
            self._closed = True
            if self._progress is not None:
                self._progress.stop()


class Stages:
    """A long command's stages (planning's straight start, the search, each mesh, the replay, the writing), said
    as they come: on a terminal each stage's line is kept and a spinner under it names what the command is doing
    (:meth:`tick`: the mesh and IPOPT's iteration) and for how long, cleared at the end; piped, the lines
    alone on standard error; ``--quiet``, nothing (``enabled`` is :func:`show_progress`'s answer). Use as a context
    manager and call it with each line."""

    def __init__(self, label: str, *, enabled: bool | str, console=None):
        """``console``: where to draw (a ``rich.console.Console``; default standard error)."""
        self.label, self.enabled, self.console = label, enabled, console
        self._live = None

    def __enter__(self) -> "Stages":
        if self.enabled is True:
            from rich.console import Console
            from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

            self.console = self.console or Console(stderr=True)  # stdout stays clean for --json
            self._live = Progress(SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn(),
                                  transient=True, console=self.console)
            self._live.start()
            self._task = self._live.add_task(self.label, total=None)
        return self

    def __call__(self, line: str) -> None:
        if self._live is not None:
            self._live.console.print(f"  {line}", highlight=False, markup=False)
            self._live.update(self._task, description=self.label)  # (a tick's text was the stage before)
        elif self.enabled:
            typer.echo(f"  {line}", err=True)

    def tick(self, text: str) -> None:
        """What the spinner says now (IPOPT's iteration); piped or quiet, nothing."""
        if self._live is not None:
            self._live.update(self._task, description=f"{self.label}: {text}")

    def __exit__(self, *exc) -> None:
        if self._live is not None:
            self._live.stop()


def show_progress(quiet: bool) -> bool | str:
    """How to show progress: a bar on a terminal (True), lines when standard error is piped (``"lines"``), or
    nothing with ``--quiet`` (False)."""
    if quiet:
        return False
    return True if sys.stderr.isatty() else "lines"


# -- shared options -------------------------------------------------------------------------------
# Vehicle flags default to the command's built-in vehicle (its value shown in --help), or to the --config
# file's value when one is given; flags override the file.
def config_option(reads: str):
    """The ``--config`` option of a command that reads the scenario file's tables ``reads`` (said in its help)."""
    return Annotated[Optional[Path], typer.Option(
        "--config", help=f"Scenario TOML; this command reads {reads}; flags override it. Default: none (built-in "
        "values).")]


Config = config_option("its tables [vehicle], [initial], [run] and [inputs]")
#: plan: a plan starts at rest on its path and finds its own traction
PlanConfig = config_option("[vehicle] and [inputs]'s axle_drag and axle_force (a file with [initial] or [run] is "
                           "refused: a plan starts at rest on its path and finds its own inputs)")
#: the analyses: the vehicle alone
VehicleConfig = config_option("[vehicle] (the other tables are not used)")

#: The built-in vehicles of the analysis and run commands, in the source's form (``ntrailer.vehicle.preset``'s
#: ``demo``, ``circles`` and ``one-trailer``; tests/test_cli_help.py holds them equal). Written out here so that
#: --help stays free of the numerical stack.
BUILT_IN = {"demo": {"n": 3, "M": 2.0, "J0": 0.6, "a": 0.4, "m": 1.0, "J": 0.2, "ell": 1.0},
            "circles": {"n": 3, "M": 2.0, "J0": 0.6, "a": 0.0, "m": 1.0, "J": 0.2, "ell": 1.0},
            "one-trailer": {"n": 1, "M": 1.0, "J0": 0.5, "a": 0.0, "m": 1.0, "J": 0.2, "ell": 1.0}}
_VEHICLE_HELP = {"n": "Number of trailers (an integer >= 0).", "M": "Mass of the car B0 (> 0).",
                 "J0": "B0's moment of inertia about its centre of mass (>= 0).",
                 "a": "Distance from B0's axle forward to its centre of mass (any sign).",
                 "m": "Mass of each trailer (> 0).", "J": "Each trailer's moment of inertia about its axle (>= 0).",
                 "ell": "Rod length (> 0)."}


class VehicleOptions:
    """The seven source-form vehicle flags of a command, their help giving the command's built-in values
    (``BUILT_IN[name]``): use as ``V = VehicleOptions("demo")`` and ``n: V.n = None`` in the command."""

    def __init__(self, name: str) -> None:
        for key, value in BUILT_IN[name].items():
            text = _VEHICLE_HELP[key] + f" Default: {value:g} (the built-in vehicle), or the --config file's value."
            if key == "n":  # parsed by the Vehicle, so that a bad count gets its message (see parse_count)
                kind = Annotated[Optional[str], typer.Option("--n", metavar="<int>", help=text)]
            else:
                kind = Annotated[Optional[float], typer.Option(f"--{key}", help=text)]
            setattr(self, key, kind)


Json = Annotated[bool, typer.Option("--json", help="Print a JSON object instead of text.")]


def parse_count(text: str | None) -> Any:
    """``--n`` as given: an int when it is one, else the number or text, for the Vehicle to reject."""
    if text is None:
        return None
    if "_" in text:  # int() reads 1_0 as 10
        return text
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def vehicle_overrides(n, M, J0, a, m, J, ell) -> dict[str, Any]:
    return {"n": parse_count(n), "M": M, "J0": J0, "a": a, "m": m, "J": J, "ell": ell}


def vehicle_from(config, n, M, J0, a, m, J, ell, *, defaults=None):
    from .. import scenario as sc

    file = sc.load_scenario(config) if config is not None else None
    return sc.build_vehicle(file, vehicle_overrides(n, M, J0, a, m, J, ell), defaults=defaults)


def fmt_values(values, limit: int = 8) -> str:
    values = list(values)
    if len(values) > limit:
        return fmt_values(values[:3])[:-1] + f", ... ({len(values)} values) ..., " + fmt_values(values[-2:])[1:]
    return "[" + ", ".join(f"{v:+.4g}" if not isinstance(v, complex) else f"{v.real:+.4g}{v.imag:+.4g}i" for v in values) + "]"


