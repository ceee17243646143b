"""Every command and Python block in the README and the docs runs (a doctest-like runner over the fenced blocks).

Each document's commands run in order, in independent groups (:func:`units`: a ``##`` section's blocks that name a
file in common, and its Python blocks), each group in its own scratch folder (a later command may read what an
earlier one of its group wrote),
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


#: A file a command writes or reads (what ties one block of commands to another); ``examples/`` files are inputs only.
FILE = re.compile(r"(?<![\w/])(?!examples/)[\w.-]+\.(?:nc|png|gif|mp4|csv|json|zarr|xml|parquet|pdf|svg)\b")


def units(path: str, text: str | None = None) -> list[list[tuple[str, str]]]:
    """The document's blocks in independent groups, each run as its own test in its own folder: a Markdown
    document's ``##`` sections, and within one, the blocks that name a file in common (a plan written, then
    animated) stay together, as do its Python blocks (a later one may use an earlier one's names)."""
    text = (ROOT / path).read_text() if text is None else text
    rst = path.endswith(".rst")
    out = []
    for section in ([text] if rst else [p for p in re.split(r"^(?=## )", text, flags=re.M) if p.strip()]):
        blocks = [b for b in _blocks(section, rst) if b[0] == "python" or b[0] in SHELL]
        group = list(range(len(blocks)))  # union-find over the blocks

        def root(i):
            while group[i] != i:
                i = group[i]
            return i
        seen: dict[str, int] = {}
        for i, (lang, body) in enumerate(blocks):
            for key in ({"<python>"} if lang == "python" else set()) | set(FILE.findall(body)):
                if key in seen:
                    group[root(i)] = root(seen[key])
                else:
                    seen[key] = i
        for r in sorted({root(i) for i in range(len(blocks))}):
            out.append([b for i, b in enumerate(blocks) if root(i) == r])
    return out


def commands(path: str, blocks: list[tuple[str, str]] | None = None) -> list[tuple[str, object]]:
    """The steps of a document (or of some of its blocks) in order: ``("ntrailer", argv)`` for each command,
    ``("python", source)`` for each Python block."""
    if blocks is None:
        blocks = _blocks((ROOT / path).read_text(), path.endswith(".rst"))
    steps = []
    for lang, body in blocks:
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


PARTS = [(d, k) for d in DOCUMENTS for k, blocks in enumerate(units(d)) if commands(d, blocks)]


def test_blocks_that_share_a_file_run_together_and_the_others_apart():
    blocks = [("console", "ntrailer plan --out p.nc\n"), ("console", "ntrailer animate p.nc --plot p.gif\n"),
              ("console", "ntrailer simulate --config examples/demo.toml --out q.nc\n"), ("python", "x = 1\n"),
              ("python", "print(x)\n")]
    text = "## one\n" + "\n".join(f"```{lang}\n{body}```\n" for lang, body in blocks)
    assert [len(g) for g in units("probe.md", text)] == [2, 1, 2]


@pytest.mark.parametrize("document,part", PARTS, ids=[f"{d}#{k}" for d, k in PARTS])
def test_every_command_of_the_document_runs(document, part, tmp_path, monkeypatch):
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    monkeypatch.chdir(tmp_path)
    runner = CliRunner(env={"COLUMNS": "120", "NO_COLOR": "1"})
    names = {"__name__": "__doc_block__"}  # a group's Python blocks share their names, as a reader's session does
    for kind, step in commands(document, units(document)[part]):
        if kind == "python":
            exec(compile(step, f"<{document}>", "exec"), names)
            continue
        res = runner.invoke(app, step)
        assert res.exit_code == 0, f"{document}: ntrailer {' '.join(step)}\n{res.output[-3000:]}"
    import matplotlib.pyplot as plt

    plt.close("all")
