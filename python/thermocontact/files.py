"""File helpers of the output contract: atomic writes, folder and file names.

* :func:`atomic_file` writes one file through a temporary name beside it;
  :class:`atomic_dir` builds a folder under a temporary name and swaps it in.
* :func:`case_dirname` (``mu_<label>``), :func:`profile_filename`
  (``profile_<body>_<boundary>.<ext>``) and :func:`safe_name` name what
  :mod:`thermocontact.output` writes.
* :func:`read_sweep` reads a sweep folder's ``sweep.json``.
"""

from __future__ import annotations

import json
import os
import re
import shutil
from pathlib import Path
from typing import Any

__all__ = ["atomic_file", "atomic_dir", "safe_name", "case_dirname", "profile_filename",
           "SWEEP_FORMAT", "read_sweep"]

_UNSAFE = re.compile(r"[^A-Za-z0-9_.+-]")
#: the ``format`` of sweep.json
SWEEP_FORMAT = "thermocontact-sweep"


def atomic_file(path: Path, write, suffix: str = "") -> Path:
    """Write ``path`` through ``write(tmp)`` into a temporary name beside it, then
    rename: a reader never sees half a file, a failure leaves nothing behind."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}{suffix}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


class atomic_dir:
    """Context manager yielding a temporary sibling of ``final`` that replaces it on success."""

    def __init__(self, final: Path) -> None:
        self.final = Path(final)
        self.tmp = self.final.with_name(f".{self.final.name}.tmp-{os.getpid()}")

    def __enter__(self) -> Path:
        self.final.parent.mkdir(parents=True, exist_ok=True)
        _remove(self.tmp)  # a leftover of an earlier run with the same pid
        self.tmp.mkdir()
        return self.tmp

    def __exit__(self, et, ev, tb) -> bool:
        if et is not None:
            _remove(self.tmp)
            return False
        try:
            _swap(self.tmp, self.final)
        except BaseException:
            _remove(self.tmp)
            raise
        return False


def _swap(tmp: Path, final: Path) -> None:
    """Rename tmp to final; an existing final is moved aside first (rename cannot
    replace a non-empty directory) and restored if the second rename fails."""
    old = final.with_name(f".{final.name}.old-{os.getpid()}")
    _remove(old)
    moved = False
    try:
        if final.exists() or final.is_symlink():
            os.replace(final, old)
            moved = True
        os.replace(tmp, final)
    except BaseException:
        if moved and not final.exists():
            os.replace(old, final)
        raise
    if moved:
        _remove(old)


def _remove(p: Path) -> None:
    if p.is_symlink() or p.is_file():
        p.unlink()
    elif p.exists():
        shutil.rmtree(p)


def safe_name(s: str) -> str:
    """``s`` with every character but letters, digits and ``_.+-`` replaced by ``_``."""
    return _UNSAFE.sub("_", s)


def case_dirname(label: str) -> str:
    """Folder name of a friction case: ``mu_<label>``."""
    return f"mu_{safe_name(label)}"


def profile_filename(body: str, boundary: str, ext: str = "csv") -> str:
    return f"profile_{safe_name(body)}_{safe_name(boundary)}.{ext}"


def read_sweep(folder: str | Path) -> dict[str, Any]:
    """The content of ``folder/sweep.json``."""
    p = Path(folder) / "sweep.json"
    doc = json.loads(p.read_text())
    if doc.get("format") != SWEEP_FORMAT:
        raise ValueError(f"{p} is not a thermocontact sweep file")
    return doc
