"""Every command and Python block in the README and the docs runs (a doctest-like runner over the fenced blocks).

Each document's commands run in order, section by section (``##``), each section in its own scratch folder (a later
command may read what an earlier one of its section wrote),
in this process (compiled integrators and solved plans are shared, as a user's shell session would not, but the
commands are the same), with ``examples/`` linked in. A bracketed part of a command (``[--json]``) is optional: it is
dropped. ``ntrailer explore`` serves until it is stopped: its ``--help`` runs here, and tests/test_explorer.py starts
the server. A command that fails fails its document's test, which names the command and shows its output.
"""

from __future__ import annotations

import re
import shlex
import textwrap
from pathlib import Path

import pytest
from typer.testing import CliRunner

from ntrailer.cli import app

ROOT = Path(__file__).resolve().parents[1]
#: The documents whose commands run: the README and every page a user reads (the specification has none; the
#: generated API pages and the gallery's own scripts are run by `make docs`).
DOCUMENTS = sorted(["README.md", *(str(p.relative_to(ROOT)) for p in (ROOT / "docs").rglob("*.md")
                                   if p.name != "spec.md" and "generated" not in p.parts),
                    *(str(p.relative_to(ROOT)) for p in (ROOT / "docs").glob("*.rst"))])
SHELL = {"", "console", "bash", "sh", "shell"}


def _blocks(text: str, rst: bool) -> list[tuple[str, str]]:
    """``(language, body)`` of every fenced block (Markdown) or code-block directive (reStructuredText)."""
    if not rst:  # a fence may be indented (inside a list item): its body is, by as much
        return [(lang, textwrap.dedent(body)) for lang, body in
                re.findall(r"^[ \t]*```([a-z]*)\n(.*?)^[ \t]*```", text, re.M | re.S)]
    out = []
    for m in re.finditer(r"^\.\. code-block:: (\w+)\n((?:\n|[ \t]+.*\n)+)", text, re.M):
        lines = m.group(2).splitlines()
        indent = min((len(line) - len(line.lstrip()) for line in lines if line.strip()), default=0)
        out.append((m.group(1), "\n".join(line[indent:] for line in lines)))
    return out


def sections(path: str) -> list[str]:
    """A Markdown document's ``##`` sections (each runs as its own test, in its own folder: a section reads only
    what its own commands wrote), or the whole document."""
    text = (ROOT / path).read_text()
    if path.endswith(".rst"):
        return [text]
    parts = re.split(r"^(?=## )", text, flags=re.M)
    return [p for p in parts if p.strip()]


def commands(path: str, text: str | None = None) -> list[tuple[str, object]]:
    """The document's (or one section's) steps in order: ``("ntrailer", argv)`` for each command, ``("python",
    source)`` for each Python block."""
    text = (ROOT / path).read_text() if text is None else text
    steps = []
    for lang, body in _blocks(text, path.endswith(".rst")):
        if lang == "python":
            steps.append(("python", body))
            continue
        if lang not in SHELL:
            continue
        for line in re.sub(r"\\\n\s*", " ", body).splitlines():  # continuation lines joined
            line = line.strip().removeprefix("$ ")
            if not line.startswith("ntrailer "):
                continue
            line = re.sub(r"\s+#.*$", "", line)  # a comment
            line = re.sub(r"\s*\[[^\]]*\]", "", line)  # an optional part
            for part in line.split("&&"):
                argv = shlex.split(part)
                assert argv[0] == "ntrailer", part
                steps.append(("ntrailer", argv[1:] if argv[1:2] != ["explore"] else ["explore", "--help"]))
    return steps


def test_the_runner_finds_the_tour_and_reads_both_markups():
    steps = commands("README.md")
    argvs = [s for kind, s in steps if kind == "ntrailer"]
    assert ["explore", "--help"] in argvs and any(a[:2] == ["plan", "--method"] for a in argvs)
    assert any(kind == "python" for kind, _ in steps)
    rst = commands("docs/getting-started.rst")
    assert any(kind == "ntrailer" for kind, _ in rst) and any(kind == "python" for kind, _ in rst)


PARTS = [(d, k) for d in DOCUMENTS for k, text in enumerate(sections(d)) if commands(d, text)]


@pytest.mark.parametrize("document,section", PARTS, ids=[f"{d}#{k}" for d, k in PARTS])
def test_every_command_of_the_document_runs(document, section, tmp_path, monkeypatch):
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    monkeypatch.chdir(tmp_path)
    runner = CliRunner(env={"COLUMNS": "120", "NO_COLOR": "1"})
    for kind, step in commands(document, sections(document)[section]):
        if kind == "python":
            exec(compile(step, f"<{document}>", "exec"), {"__name__": "__doc_block__"})
            continue
        res = runner.invoke(app, step)
        assert res.exit_code == 0, f"{document}: ntrailer {' '.join(step)}\n{res.output[-3000:]}"
    import matplotlib.pyplot as plt

    plt.close("all")
