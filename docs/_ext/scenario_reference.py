"""``.. scenario-reference::``: every key of a scenario file, its default and its meaning, generated from the code.

The tables and keys are :data:`ntrailer.scenario.TABLES`, the defaults :data:`ntrailer.scenario.DEFAULTS`,
and each key's meaning is the help of the ``ntrailer simulate`` option of the same name, so the page
cannot drift from what the program accepts.
"""

from __future__ import annotations

from docutils import nodes
from docutils.parsers.rst import Directive


def _help_by_key() -> dict[str, str]:
    import typer

    from ntrailer.cli import app

    cmd = typer.main.get_command(app).commands["simulate"]
    out = {}
    for p in cmd.params:
        if p.param_type_name == "option" and p.help:
            out[p.name] = p.help
    return out


def _table(rows: list[tuple[str, str, str]]) -> nodes.table:
    table = nodes.table()
    group = nodes.tgroup(cols=3)
    table += group
    for width in (14, 18, 68):
        group += nodes.colspec(colwidth=width)
    head = nodes.thead()
    group += head
    body = nodes.tbody()
    group += body
    for target, cells in ((head, [("key", "default", "meaning")]), (body, rows)):
        for cells_ in cells:
            row = nodes.row()
            for text in cells_:
                entry = nodes.entry()
                entry += nodes.paragraph(text=text)
                row += entry
            target += row
    return table


class ScenarioReference(Directive):
    has_content = False

    def run(self):
        from ntrailer.scenario import DEFAULTS, TABLES

        from ntrailer.scenario import default_alpha

        helps = _help_by_key()
        out = []
        for table, keys in TABLES.items():
            section = nodes.section(ids=[f"table-{table}"])
            section += nodes.title(text=f"[{table}]")
            rows = []
            for key in keys:
                default = DEFAULTS.get(table, {}).get(key)
                shown = "—" if default is None else repr(default)
                if (table, key) == ("initial", "alpha"):
                    shown = f"{default_alpha(4)[:2]} ... (n values)"
                meaning = helps.get(key, "")
                rows.append((key, shown, meaning))
            section += _table(rows)
            out.append(section)
        return out


def setup(app):
    app.add_directive("scenario-reference", ScenarioReference)
    return {"parallel_read_safe": True, "version": "1"}
