"""Writing a run's output files so that a folder is never half old and half new.

* :func:`atomic_write`: one file, written under a temporary name in its folder and renamed over
  the old one (``os.replace``), so that a reader sees the old file or the whole new one.
* :class:`OutputFolder`: the files of one command. They are written into a hidden staging folder
  inside the output folder; :meth:`OutputFolder.commit` then removes every file the command may
  write (the old run's, including ones this run does not write) and moves the new ones in, the
  summary last with ``"complete": true``. Until then the folder holds the previous run's files
  unchanged; if anything fails or Ctrl-C is pressed first, the staging folder is removed.

The commit itself is a handful of renames with no interrupt check in between
(:mod:`tethercontrol.interrupts`), so Ctrl-C cannot split it.
"""

from __future__ import annotations

import json
import math
import os
import shutil
from pathlib import Path

from .. import interrupts

__all__ = ["atomic_write", "finite_json", "write_text", "save_figure", "OutputFolder"]

#: the staging folder's name, before the process id
STAGING_PREFIX = ".tethercontrol-partial-"
#: folders this process changed (committed, or a file replaced in them): the CLI says whether an
#: interrupted command wrote anything
committed: list[Path] = []


def atomic_write(path, write) -> None:
    """Call ``write(tmp_path)`` and rename the result to ``path``; on any error remove it."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        write(tmp)
        os.replace(tmp, path)
        if not path.parent.name.startswith(STAGING_PREFIX):  # (staged files are not in place yet)
            committed.append(path.parent)
    finally:
        if tmp.exists():
            tmp.unlink()


def finite_json(obj):
    """``obj`` with every non-finite float replaced by None, for strict JSON (RFC 8259 has no
    NaN or Infinity; ``json.dumps(..., allow_nan=False)`` then never fails)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: finite_json(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [finite_json(v) for v in obj]
    return obj


def write_text(path, text: str) -> None:
    """:func:`atomic_write` of a UTF-8 text."""
    atomic_write(path, lambda p: Path(p).write_text(text, encoding="utf-8"))


def save_figure(path, fig, **kw) -> None:
    """:func:`atomic_write` of a matplotlib figure (format from the suffix), then close it."""
    import matplotlib.pyplot as plt

    path = Path(path)
    atomic_write(path, lambda p: fig.savefig(p, format=path.suffix.lstrip(".") or "png", **kw))
    plt.close(fig)


class OutputFolder:
    """The output files of one command, committed together (see the module docstring).

    Parameters
    ----------
    path : path-like
        The output folder (created if missing).
    names : iterable of str
        Every file name the command may write, summary included: on commit the old ones go,
        whether or not this run writes them again.
    summary : str
        The file written last, by :meth:`commit`.
    """

    def __init__(self, path, names, summary: str = "summary.json"):
        self.path = Path(path)
        self.names = set(names) | {summary}
        self.summary = summary
        self.staging = self.path / f"{STAGING_PREFIX}{os.getpid()}"

    def __enter__(self):
        if self.path.exists() and not self.path.is_dir():
            raise NotADirectoryError(f"output folder {str(self.path)!r} is a file")
        self.staging.mkdir(parents=True, exist_ok=True)
        return self

    def __exit__(self, *exc):
        shutil.rmtree(self.staging, ignore_errors=True)
        return False

    def file(self, name: str) -> Path:
        """Where to write ``name`` (in the staging folder); a Ctrl-C is taken before each file."""
        if name not in self.names or name == self.summary:
            raise ValueError(f"{name!r} is not one of this folder's files")
        interrupts.check(None)
        return self.staging / name

    def savefig(self, name: str, fig, **kw) -> None:
        """Save a matplotlib figure as ``name`` and close it."""
        save_figure(self.file(name), fig, **kw)

    def commit(self, summary: dict, indent=None) -> None:
        """Write ``summary`` (with ``"complete": true``; non-finite numbers as null) and move
        everything into the folder."""
        interrupts.check(None)
        (self.staging / self.summary).write_text(
            json.dumps(finite_json({**summary, "complete": True}), indent=indent, allow_nan=False)
            + "\n",
            encoding="utf-8")
        old = self.path / self.summary
        if old.exists():
            old.unlink()  # first: a folder without its summary is visibly incomplete
        for name in self.names - {self.summary}:
            target = self.path / name
            if (self.staging / name).exists():
                os.replace(self.staging / name, target)
            elif target.exists():
                target.unlink()
        os.replace(self.staging / self.summary, old)
        committed.append(self.path)
