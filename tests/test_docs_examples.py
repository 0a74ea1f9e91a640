"""The code blocks of the README and of the user guide run, so that the examples cannot rot.

Each Markdown page is one test; its blocks run in order in one namespace, as a reader would run
them:

* ``python`` blocks are executed;
* ``pycon`` blocks are doctests (``>>>`` lines and the output they must print; ``...`` stands
  for any text in an output, whitespace is normalized);
* ``console`` blocks are ``$ tethercontrol ...`` commands, run by the CLI's own ``main`` in a
  temporary folder: each must exit 0, or 2 where the output lines that follow it say
  ``error:``; output lines under a command must match what it printed;
* ``toml`` blocks must parse, and a case, controller design or estimator design must pass its
  reader's checks.

Other blocks (``sh`` set-up commands, ``text``) are not run.
"""

from __future__ import annotations

import doctest
import re
import shlex
import tomllib
from pathlib import Path

import matplotlib.pyplot as plt
import pytest

from tethercontrol.app.cli import main
from tethercontrol.design.files import design_from_dict, estimator_from_dict
from tethercontrol.problem.casefile import system_from_dict

ROOT = Path(__file__).resolve().parents[1]
#: the README and the hand-written pages (not the notes that ``make demo`` writes)
PAGES = [ROOT / "README.md"] + sorted(p for p in (ROOT / "docs").rglob("*.md")
                                      if not p.relative_to(ROOT / "docs").parts[0].startswith(
                                          ("validation", "api", "_")))
FENCE = re.compile(r"^```([\w-]*)[^\n]*\n(.*?)^```\s*$", re.M | re.S)


def blocks(path: Path):
    """The fenced code blocks of a Markdown file: ``(language, text, line number)``."""
    text = path.read_text(encoding="utf-8")
    for m in FENCE.finditer(text):
        yield m.group(1), m.group(2), text.count("\n", 0, m.start()) + 1


def _run_python(code: str, namespace: dict, where: str) -> None:
    exec(compile(code, where, "exec"), namespace)


def _run_pycon(code: str, namespace: dict, where: str) -> None:
    test = doctest.DocTestParser().get_doctest(code, namespace, where, where, 0)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    report = []
    runner.run(test, out=report.append, clear_globs=False)
    namespace.update(test.globs)  # DocTest works on a copy: later blocks see what this defined
    assert runner.failures == 0, "".join(report)


def _commands(code: str):
    """``(argv, expected output lines)`` for each ``$ tethercontrol ...`` line."""
    out = []
    for line in code.splitlines():
        if line.startswith("$ "):
            argv = shlex.split(line[2:])
            assert argv[0] == "tethercontrol", f"a console block runs only tethercontrol: {line}"
            out.append((argv[1:], []))
        elif line.strip():
            assert out, f"output before any command: {line!r}"
            out[-1][1].append(line.strip())
    return out


def _run_console(code: str, capsys, where: str) -> None:
    for argv, expected in _commands(code):
        try:
            status = main(argv)
        except SystemExit as exc:  # argparse's own exits
            status = exc.code
        captured = capsys.readouterr()
        printed = [line.strip() for line in (captured.out + captured.err).splitlines()]
        wanted = 2 if any("error:" in line for line in expected) else 0
        assert status == wanted, f"{where}: tethercontrol {' '.join(argv)} exited {status}\n" \
                                 f"{captured.err}"
        for line in expected:
            assert line in printed, f"{where}: {line!r} not in the output of {argv}:\n{printed}"


def _check_toml(code: str, where: str) -> None:
    data = tomllib.loads(code)
    if "orbit" in data:
        system_from_dict(data, where)
    elif "law" in data:
        design_from_dict(data, where)
    elif "estimator" in data:
        estimator_from_dict(data, where)


@pytest.mark.parametrize("page", PAGES, ids=[str(p.relative_to(ROOT)) for p in PAGES])
def test_the_code_blocks_of_a_page_run(page, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # the examples' output folders go here
    namespace: dict = {"__name__": "__docs__"}
    ran = set()
    for lang, code, line in blocks(page):
        where = f"{page.name}:{line}"
        if lang == "python":
            _run_python(code, namespace, where)
        elif lang == "pycon":
            _run_pycon(code, namespace, where)
        elif lang == "console":
            _run_console(code, capsys, where)
        elif lang == "toml":
            _check_toml(code, where)
        else:
            continue
        ran.add("console" if lang == "console" else "python" if lang in ("python", "pycon")
                else lang)
        plt.close("all")
    if page.name in ("README.md", "getting-started.md"):
        # the front door and the first page show Python and the command line, both run here
        assert {"python", "console"} <= ran


def test_every_page_is_in_a_toctree():
    # every hand-written page of docs/ is listed in its folder's index (the root index for the
    # root's pages), so that the built docs reach it, and it is tested above
    for page in PAGES[1:]:
        if page.stem == "index" and page.parent == ROOT / "docs":
            continue
        index = page.parent / "index.md" if page.stem != "index" else ROOT / "docs" / "index.md"
        entry = page.stem if page.stem != "index" else f"{page.parent.name}/index"
        assert re.search(rf"^{re.escape(entry)}$", index.read_text(encoding="utf-8"), re.M), \
            f"{page.relative_to(ROOT)} is not in {index.relative_to(ROOT)}'s toctree"
