"""The source's equation numbers as link targets: ``[3.6]`` on the specification page is an anchor (``eq-3-6``,
a label of Sphinx's standard domain), and every ``[3.6]`` in a docstring's prose links to it.

The specification (``docs/spec.md``, a copy of the contract) is not edited: its numbers become targets when the
page is read. Docstrings are rewritten as autodoc reads them; doctest lines and literals are left alone, and only
the numbers the specification has are linked (a list such as ``[0.5]`` in prose stays text).
"""

from __future__ import annotations

import re
from pathlib import Path

from docutils import nodes

NUMBER = re.compile(r"\[([1-9]\.\d+)\]")
SPEC_DOC = "spec"


def label(number: str) -> str:
    return "eq-" + number.replace(".", "-")


def _numbers(app) -> set[str]:
    return set(NUMBER.findall((Path(app.srcdir) / f"{SPEC_DOC}.md").read_text()))


def anchor_numbers(app, doctree) -> None:
    """On the specification page, wrap each equation number's first occurrence in a span with its label's id."""
    env = app.env
    if env.docname != SPEC_DOC:
        return
    std = env.get_domain("std")
    seen: set[str] = set()
    for text in list(doctree.findall(nodes.Text)):
        parent = text.parent
        if isinstance(parent, (nodes.literal, nodes.literal_block, nodes.math, nodes.math_block, nodes.raw)):
            continue
        value = str(text)
        if not NUMBER.search(value):
            continue
        pieces, last = [], 0
        for m in NUMBER.finditer(value):
            pieces.append(nodes.Text(value[last:m.start()]))
            number = m.group(1)
            if number in seen:
                pieces.append(nodes.Text(m.group(0)))
            else:
                seen.add(number)
                ident = label(number)
                span = nodes.inline(m.group(0), m.group(0), ids=[ident], classes=["equation-number"])
                pieces.append(span)
                std.anonlabels[ident] = (SPEC_DOC, ident)
                std.labels[ident] = (SPEC_DOC, ident, f"[{number}]")
            last = m.end()
        pieces.append(nodes.Text(value[last:]))
        parent.replace(text, pieces)


def link_docstrings(app, what, name, obj, options, lines) -> None:
    """``[3.6]`` in a docstring's prose becomes a reference to the specification's equation."""
    known = app.env.ntrailer_equations
    literal = re.compile(r"``.*?``")

    def swap(m: re.Match) -> str:
        number = m.group(1)
        # escaped spaces around the role: it may stand between characters ("[3.1]+[3.12]") in the docstring
        return f"\\ :ref:`[{number}] <{label(number)}>`\\ " if number in known else m.group(0)

    for i, line in enumerate(lines):
        stripped = line.lstrip()
        if stripped.startswith((">>>", "...")) or not NUMBER.search(line):
            continue
        parts, last = [], 0  # leave ``literals`` as they are
        for lit in literal.finditer(line):
            parts.append(NUMBER.sub(swap, line[last:lit.start()]))
            parts.append(lit.group(0))
            last = lit.end()
        parts.append(NUMBER.sub(swap, line[last:]))
        lines[i] = "".join(parts)


def _remember(app) -> None:
    app.env.ntrailer_equations = _numbers(app)


def setup(app):
    app.connect("builder-inited", _remember)
    app.connect("env-before-read-docs", lambda app, env, docnames: setattr(env, "ntrailer_equations", _numbers(app)))
    app.connect("doctree-read", anchor_numbers)
    app.connect("autodoc-process-docstring", link_docstrings, priority=600)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
