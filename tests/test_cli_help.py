"""Every command's --help: a description, every option explained with its default, no bracket lost."""

import re
import subprocess
import sys

import pytest
import typer
from typer.testing import CliRunner

from ntrailer.cli import app
from ntrailer.scenario import DEFAULTS, default_alpha

runner = CliRunner(env={"COLUMNS": "100", "NO_COLOR": "1"})
COMMANDS = typer.main.get_command(app).commands


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_help_describes_every_option_and_keeps_every_bracket(name):
    cmd = COMMANDS[name]
    res = runner.invoke(app, [name, "--help"])
    assert res.exit_code == 0, res.output
    text = " ".join(res.output.split())
    assert cmd.help and cmd.help.strip(), f"{name} has no description"
    for p in cmd.params:
        if p.param_type_name != "option" or p.name == "help" or p.hidden:  # hidden: an old name, kept for a release
            continue
        assert p.help and p.help.strip(), f"{name} {p.opts[0]} has no help"
        if not p.is_flag and not p.required and p.default is None:
            assert "Default:" in p.help or p.help.endswith("Required."), \
                f"{name} {p.opts[0]}: say what happens without it ('Default: ...', or that it is required)"
        elif not p.is_flag and not p.required:
            assert "[default:" in text.split(p.opts[0], 1)[1][:400], f"{name} {p.opts[0]}: default not shown"
    for source in [cmd.help] + [p.help for p in cmd.params if p.param_type_name == "option" and p.help]:
        for bracket in re.findall(r"\[[^\]\n]*\]", source):
            assert " ".join(bracket.split()) in text, f"{name}: {bracket!r} was lost from --help"


def test_root_help_lists_every_command():
    res = runner.invoke(app, ["--help"])
    assert res.exit_code == 0
    for name in COMMANDS:
        assert name in res.output


def test_simulate_help_states_the_built_in_scenario():
    """The defaults quoted in --help are the code's (they cannot drift apart silently)."""
    text = " ".join(runner.invoke(app, ["simulate", "--help"]).output.split())
    v, ini = DEFAULTS["vehicle"], DEFAULTS["initial"]
    for k in ("n", "M", "J0", "a", "m", "J", "ell"):
        assert f"{k} = {v[k]:g}" in text, k
    assert f"u = {ini['u']:g}" in text and f"omega = {ini['omega']:g}" in text
    assert f"t_final = {DEFAULTS['run']['t_final']:g}" in text
    assert "alpha = " + ", ".join(f"{x:g}" for x in default_alpha(v["n"])) in text


def test_help_does_not_import_the_numerical_stack():
    code = ("import sys; from ntrailer.cli import main\n"
            "try:\n    main(['simulate', '--help'])\nexcept SystemExit:\n    pass\n"
            # pydantic: Typer's coercion layer, which --help does not need (cli.common's default_map)
            "heavy = [m for m in ('xarray', 'scipy', 'heyoka', 'jax', 'matplotlib', 'sympy', 'numpy', 'pydantic')"
            " if m in sys.modules]\n"
            "print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.stdout.strip().splitlines()[-1] == "[]", out.stdout + out.stderr


@pytest.mark.parametrize("name,preset_name", [("circles", "circles"), ("one-trailer", "one-trailer"),
                                              ("equilibria", "demo"), ("simulate", "demo")])
def test_help_states_the_built_in_vehicle(name, preset_name):
    from ntrailer.vehicle import built_in as preset

    v = preset(preset_name).to_dict()
    text = " ".join(runner.invoke(app, [name, "--help"]).output.split())
    for k in ("M", "J0", "a", "m", "J", "ell"):
        assert f"{k} = {v[k]:g}" in text, (name, k)


@pytest.mark.parametrize("args,needle", [(["simulate", "--bogus"], "No such option"), ([], "COMMAND [ARGS]"),
                                         (["nosuch"], "No such command"), (["simulate", "--t-final", "abc"],
                                                                          "Invalid value for '--t-final'")])
def test_usage_errors_through_the_console_entry_point(args, needle):
    """What the installed `ntrailer` prints (its main(), not the test runner): click's message, exit 2."""
    out = subprocess.run([sys.executable, "-m", "ntrailer.cli", *args], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2, out.stderr
    assert needle in out.stdout + out.stderr and "Traceback" not in out.stderr


def test_the_choices_the_command_line_offers_are_the_librarys():
    """cli.common takes the built-ins' names from ntrailer.registry (so that --help loads no numerics); they must be
    the library's tables, each entry the object the table holds."""
    from ntrailer import presets
    from ntrailer.cli.common import CHOICES
    from ntrailer.engines import ENGINES
    from ntrailer.plan.maneuvers import MANEUVERS
    from ntrailer.plan.optimal import SCENES
    from ntrailer.symbolic.display import FORMS

    assert CHOICES["maneuver"] == tuple(MANEUVERS) and CHOICES["scene"] == tuple(SCENES)
    assert CHOICES["preset"] == tuple(presets.PRESETS) and CHOICES["form"] == FORMS
    assert set(CHOICES["engine"]) == {"auto", *ENGINES}
    from ntrailer import registry

    from ntrailer.plan.closed_loop import ANTENNAS, JOINTS
    from ntrailer.plan.following import LateralFollower
    from ntrailer.plan.predictive import PredictiveFollower
    from ntrailer.plan.rate_lqr import RateFollower

    assert CHOICES["joints"] == JOINTS and CHOICES["antenna"] == ANTENNAS
    tables = {"maneuver": {k: f for k, (f, _) in MANEUVERS.items()}, "scene": SCENES, "preset": presets.PRESETS,
              "engine": ENGINES, "follower": {"lqr": LateralFollower, "nmpc": PredictiveFollower,
                                              "rate-lqr": RateFollower}}
    assert set(tables) == set(registry.ENTRIES)
    for kind, table in tables.items():
        assert set(registry.names(kind)) == set(table), kind
        for name in registry.names(kind):
            assert registry.load(kind, name) is table[name], (kind, name)
    for cmd, option, values in [("plan", "--maneuver", "lane-change|u-turn|reverse-into-bay"),
                                ("simulate", "--engine", "auto|heyoka|scipy|jax"), ("plan", "--feedback", "path|time")]:
        text = runner.invoke(app, [cmd, "--help"]).output
        assert f"{option} <{values}>" in " ".join(text.split()), (cmd, option)


@pytest.mark.parametrize("name,preset_name", [("circles", "circles"), ("one-trailer", "one-trailer"),
                                              ("equilibria", "demo"), ("simulate", "demo")])
def test_every_vehicle_flag_shows_its_built_in_value(name, preset_name):
    from ntrailer.cli.common import BUILT_IN
    from ntrailer.vehicle import built_in as preset

    v = preset(preset_name).to_dict()
    assert {k: float(v[k]) for k in BUILT_IN[preset_name]} == {k: float(x) for k, x in BUILT_IN[preset_name].items()}
    cmd = COMMANDS[name]
    for p in cmd.params:
        key = p.opts[0].lstrip("-")
        if p.param_type_name == "option" and key in BUILT_IN[preset_name]:
            assert f"Default: {v[key]:g} (the built-in vehicle)" in p.help, (name, key, p.help)
    assert "<int>" in runner.invoke(app, [name, "--help"]).output or name == "one-trailer"  # --n is an integer


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_help_has_no_brace_placeholders_and_every_fixed_set_is_a_choice(name):
    out = runner.invoke(app, [name, "--help"]).output
    assert not re.search(r"\{[a-z_]+\}", out), out  # Typer's {run}: an argument without a metavar
    usage = out.split("\n\n", 1)[0]
    assert "{" not in usage and "}" not in usage, usage  # Typer's {RUN.nc}: a required argument in braces
    for p in COMMANDS[name].params:
        if p.param_type_name == "option" and re.search(r"\bone of\b", p.help or ""):
            assert hasattr(p.type, "choices"), f"{name} {p.opts[0]} lists its values in prose, not as a choice"


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_help_at_80_columns_never_splits_a_word_at_its_hyphen(name):
    out = runner.invoke(app, [name, "--help"], terminal_width=80).output
    wide = [line for line in out.splitlines() if len(line) > 80]
    assert all(len(line.split()) <= 2 for line in wide), wide  # only an option and its choices, unbreakable
    split = [line for line in out.splitlines() if re.search(r"[A-Za-z]-$", line)]
    assert not split, split  # e.g. "--axle-" at a line's end and "drag" on the next


# -- one vocabulary (the first ten minutes): the same flag for the same thing in every command ----------------------

#: The commands that draw a picture: each names its file (or folder) --plot.
DRAWING = ("simulate", "plan", "montecarlo", "circles", "nonholonomy", "animate", "plot-sweep", "figures")
#: The commands that take a vehicle: each states its built-in one in one line at the top of its help.
WITH_VEHICLE = ("simulate", "plan", "equilibria", "circles", "one-trailer")


def _sections(text: str) -> dict[str, list[str]]:
    """A help text's sections (``Heading:`` lines) and the flags listed under each."""
    out, current = {}, None
    for line in text.splitlines():
        if re.match(r"^[A-Z][A-Za-z ]+:$", line):
            current = out.setdefault(line[:-1], [])
        elif current is not None and line.startswith("  -"):
            current.append(line.split()[0])
    return out


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_option_sits_in_a_named_group_and_says_its_default_once(name):
    res = runner.invoke(app, [name, "--help"])
    sections = _sections(res.output)
    assert sections.get("Options") == ["--help"], f"{name}: options outside the groups: {sections.get('Options')}"
    for p in COMMANDS[name].params:
        if p.param_type_name == "option" and not p.hidden and p.help:
            shown = p.show_default is not False and not p.is_flag and p.default is not None and not p.required
            assert not (shown and "Default:" in p.help), f"{name} {p.opts[0]}: its default said twice"


@pytest.mark.parametrize("name", DRAWING)
def test_every_drawing_command_names_its_picture_plot(name):
    visible = {o for p in COMMANDS[name].params if p.param_type_name == "option" and not p.hidden for o in p.opts}
    assert "--plot" in visible and "--figure" not in visible, name
    if name in ("animate", "plot-sweep", "figures"):  # the picture is all they write: no --out beside --plot
        assert "--out" not in visible, name


def test_one_name_for_each_initial_quantity_and_the_old_names_still_work_with_a_warning(tmp_path):
    for name, cmd in COMMANDS.items():
        visible = {o for p in cmd.params if p.param_type_name == "option" and not p.hidden for o in p.opts}
        assert not visible & {"--u0", "--omega0", "--figure"}, name
    new = runner.invoke(app, ["circles", "--u", "2", "--omega", "0.5", "--plot", str(tmp_path / "c.png")])
    old = runner.invoke(app, ["circles", "--u0", "2", "--omega0", "0.5", "--figure", str(tmp_path / "o.png")])
    assert new.exit_code == old.exit_code == 0, old.output
    assert new.stdout == old.stdout.replace("o.png", "c.png")
    assert old.stderr.count("warning:") == 3 and "--figure is now --plot" in old.stderr
    both = runner.invoke(app, ["circles", "--u", "2", "--u0", "2", "--omega", "0.5"])
    assert both.exit_code == 2 and "--u0 is the old name of --u" in both.output
    missing = runner.invoke(app, ["one-trailer", "--energy", "1"])
    assert missing.exit_code == 2 and "missing option --omega" in missing.output


@pytest.mark.parametrize("name", WITH_VEHICLE)
def test_each_command_states_its_built_in_vehicle_at_the_top_of_its_help(name):
    paragraphs = [" ".join(p.split()) for p in COMMANDS[name].help.split("\n\n")]
    assert paragraphs[1].startswith("Built-in vehicle:"), (name, paragraphs[1][:80])


NUMERIC = re.compile(r"<(float|int|int range)>|WxH")


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_numerical_option_shows_its_unit_in_one_style(name):
    """Every option that takes a number (or a comma-separated list of them) is in cli.common.OPTION_UNITS, and one
    that measures something shows ``[unit: ...]`` after its help: SI's unit and the unit-free words; every default
    is shown one way, ``[default: ...]``, a value or words."""
    from ntrailer.cli.common import OPTION_UNITS, unit_text

    cmd = COMMANDS[name]
    entries, current = {}, None  # each option's whole entry in --help, from its line to the next option's
    for line in runner.invoke(app, [name, "--help"]).output.splitlines():
        start = re.match(r"^  (--[\w-]+)", line)
        if start or not line.startswith("   "):
            current = start.group(1) if start else None
        if current:
            entries[current] = entries.get(current, "") + " " + line.strip()
    ctx = typer.Context(cmd, info_name=name)
    for p in cmd.params:
        if p.param_type_name != "option" or p.hidden or p.is_flag or p.name == "help":
            continue
        metavar = p.get_help_record(ctx)[0]
        listed = "comma-separated" in (p.help or "") or re.match(r"[A-Z0-9_]+(,|\[,)[A-Z]", p.help or "")
        if NUMERIC.search(metavar) or listed:
            assert p.name in OPTION_UNITS, f"{name} {p.opts[0]}: say what it measures in cli.common.OPTION_UNITS"
        shown = unit_text(p.name)
        after = entries[p.opts[0]]
        assert "Default:" not in after, f"{name} {p.opts[0]}: its default in words, not as [default: ...]"
        if shown:
            assert f"[unit: {shown}]" in after, f"{name} {p.opts[0]}: its unit is not shown"
        else:
            assert "[unit:" not in after, f"{name} {p.opts[0]}: a unit shown for a number without one"


def test_the_units_shown_are_the_si_units_and_the_unit_free_words():
    from ntrailer.cli.common import unit_text

    assert unit_text("width") == "m (SI) or length"
    assert unit_text("margin") == "rad"
    assert unit_text("max_force") == "N (SI) or mass length / time^2"
    assert unit_text("sensor_noise") == "m (SI) or length, rad, rad"
    assert unit_text("time_limit") == "s of wall-clock time"
    assert unit_text("seed") is None and unit_text("out") is None
