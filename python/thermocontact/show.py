"""Summaries of finished runs, as ``thermocontact show DIR`` and ``run --verbose``
print them.

* :func:`show_dir` — the table of a case folder (``mu_<label>/``), of a scene
  folder (holding ``mu_*/``), of a folder of scene folders (``paper``) or of a
  sweep folder (``sweep.json``), read from the ``summary.json`` files (or
  ``sweep.json``) alone; ``increments=True`` adds one line per increment of
  every case (read from its ``results.npz``).
* :func:`increment_lines` — one line per increment of a result: time, step,
  pivots, restarts, start, residual, the pairs open / stick / slip, the total
  normal force and the LCP time.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .errors import ResultsError
from .files import read_sweep
from .inputfiles import NotRegularFileError, read_text
from .results import Results

__all__ = ["show_dir", "case_folders", "case_table", "sweep_table", "increment_lines", "table"]

_SETUP = ("assembly", "factorization", "condensation")


def _num(v: Any, fmt: str = ".6g") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return format(float(v), fmt)
    return str(v)


def table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """Plain text columns: text left-aligned, numbers right-aligned."""
    cols = list(zip(header, *rows)) if rows else [(h,) for h in header]
    width = [max(len(c) for c in col) for col in cols]

    def numeric(j: int) -> bool:
        vals = [r[j] for r in rows if r[j] != "-"]
        try:
            [float(v.split("/")[0]) for v in vals]
        except ValueError:
            return False
        return bool(vals)

    right = [numeric(j) for j in range(len(header))]

    def line(cells):
        return "  ".join(c.rjust(w) if r else c.ljust(w)
                         for c, w, r in zip(cells, width, right)).rstrip()

    return "\n".join([line(header), line(["-" * w for w in width]), *map(line, rows)])


def case_folders(folder: str | Path) -> list[Path]:
    """The case folders (holding ``summary.json``) of a case, scene or paper folder."""
    folder = Path(folder)
    if (folder / "summary.json").exists():  # (a FIFO too: reading it then says why not)
        return [folder]
    cases = sorted(p.parent for p in folder.glob("mu_*/summary.json"))
    if cases:
        return cases
    return sorted(p.parent for p in folder.glob("*/mu_*/summary.json"))


CASE_HEADER = ("case", "mu", "incr", "1st contact", "sum P (N/mm)", "peak p (MPa)", "at x (mm)",
               "peak P/A (MPa)", "stick to x (mm)", "sum Q (W/mm)", "open/stick/slip", "pivots", "restarts",
               "solve (s)")


def _last(v: Any) -> Any:
    return v[-1] if isinstance(v, list) and v else None


def case_row(case: Path, root: Path) -> list[str]:
    """The table row of one case folder, from its summary.json."""
    s = read_summary(case)
    try:
        return _case_row(s, case, root)
    except (TypeError, KeyError, IndexError, AttributeError, ValueError) as e:
        raise ResultsError(case / "summary.json", f"truncated or corrupt summary: "
                                                  f"{type(e).__name__}: {e}") from None


def _case_row(s: dict[str, Any], case: Path, root: Path) -> list[str]:
    counts = s.get("status_counts")
    status = ("/".join(str(counts[n][-1]) for n in ("open", "stick", "slip"))
              if counts and counts.get("open") else "-")
    t = s.get("timings_s") or {}
    solve = sum(v for k, v in t.items() if k not in _SETUP and v is not None)
    name = case.relative_to(root).as_posix() if case != root else case.name
    return [name, _num(s.get("mu")), _num(s.get("increments")),
            _num(s.get("first_contact_increment")), _num(_last(s.get("total_normal_force"))),
            _num(s.get("peak_pressure")), _num(s.get("peak_pressure_x")),
            _num(s.get("peak_pressure_lumped")), _num(s.get("stick_extent")), _num(_last(s.get("total_heat_flow"))), status,
            _num(sum(s.get("pivots") or [])), _num(sum(s.get("restarts") or [])),
            _num(solve, ".3g")]


def read_summary(case: Path) -> dict[str, Any]:
    """The content of ``case/summary.json`` (ResultsError naming it if unusable)."""
    p = Path(case) / "summary.json"
    try:
        s = json.loads(read_text(p))
    except NotRegularFileError as e:
        raise ResultsError(p, f"cannot read the summary: {e.reason}") from None
    except (OSError, ValueError, RecursionError) as e:
        why = e.strerror if isinstance(e, OSError) and e.strerror else " ".join(str(e).split())
        raise ResultsError(p, f"cannot read the summary: {why}") from None
    if not isinstance(s, dict):
        raise ResultsError(p, "not a thermocontact summary (truncated or corrupt)")
    return s


def case_table(folder: str | Path) -> str:
    folder = Path(folder)
    cases = case_folders(folder)
    # forces are N/mm per unit thickness (plane strain), N as totals (plane stress,
    # axisymmetric): summary.json's force_unit (absent in older runs: plane strain)
    units = {read_summary(c).get("force_unit", "N/mm") for c in cases}
    fu = units.pop() if len(units) == 1 else "N/mm or N"
    header = tuple(h.replace("(N/mm)", f"({fu})").replace("(W/mm)", f"({fu.replace('N', 'W')})")
                   for h in CASE_HEADER)
    return table(header, [case_row(c, folder) for c in cases])


def sweep_table(folder: str | Path) -> str:
    """The rows of a sweep folder's sweep.json, with a line of counts above them."""
    doc = read_sweep(folder)
    try:
        return _sweep_table(doc, folder)
    except (TypeError, KeyError, IndexError, AttributeError, ValueError) as e:
        raise ResultsError(Path(folder) / "sweep.json", f"truncated or corrupt sweep file: "
                                                        f"{type(e).__name__}: {e}") from None


def _sweep_table(doc: dict[str, Any], folder: str | Path) -> str:
    cols = [c for c in doc["columns"] if c not in ("error_class",)]
    keys = doc["sweep"].get("keys", [])
    rows = []
    for r in doc["rows"]:
        vals = r.get("values") or {}
        cells = []
        for c in cols:
            v = vals.get(c) if c in keys else r.get(c)
            if c == "error" and v:
                v = f"{r.get('error_class')}: {v}"
                v = v if len(v) <= 60 else v[:57] + "..."
            cells.append(_num(v))
        rows.append(cells)
    solved = sum(1 for r in doc["rows"] if r.get("status") == "solved")
    name = doc["sweep"].get("name", Path(folder).name)
    head = f"sweep {name}: {len(doc['rows'])} points, {solved} solved, {len(doc['rows']) - solved} failed"
    return head + "\n" + table(cols, rows)


def show_dir(folder: str | Path, increments: bool = False) -> str:
    """The summary of a finished run folder (see the module docstring)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"no such folder: {folder}")
    if (folder / "sweep.json").exists():
        return sweep_table(folder)
    cases = case_folders(folder)
    if not cases:
        raise FileNotFoundError(f"no results (summary.json, mu_*/summary.json or sweep.json) "
                                f"under {folder}")
    out = case_table(folder)
    if increments:
        for c in cases:
            if (c / "results.json").exists() or (c / "results.npz").exists():
                r = Results.load(c / "results")  # ResultsError names the missing one
                label = c.relative_to(folder).as_posix() if c != folder else c.name
                out += f"\n\n{label}:\n" + "\n".join(increment_lines(r))
    return out


def increment_lines(r: Results) -> list[str]:
    """One line per increment of ``r`` (see the module docstring)."""
    K = r.increments
    lcp = r.extra.get("lcp_seconds")
    it = r.extra.get("iterations")
    method = r.extra.get("method", "lemke")
    width = len(str(K))
    lines = []
    for k in range(K):
        st = r.status[k]
        s = (f"mu={r.mu_label} increment {k + 1:{width}d}/{K} (step {int(r.step[k])}, "
             f"time {r.time[k]:.4g}): {int(r.pivots[k])} pivots, {int(r.restarts[k])} restarts, "
             f"{'warm' if r.warm[k] else 'cold'}, residual {r.residual[k]:.2g}; "
             f"{int((st == 0).sum())} open, {int((st == 1).sum())} stick, "
             f"{int((st == 2).sum())} slip; sum P {r.total_normal_force[k]:.6g} {r.force_unit}")
        if method != "lemke" and it is not None:
            s += f"; {int(np.asarray(it)[k])} iterations"
        tc = r.thermal_change[k]
        if math.isfinite(tc) and tc > 0:
            s += f"; conductance change {tc:.2g}"
        if lcp is not None:
            s += f"; lcp {1e3 * float(np.asarray(lcp)[k]):.3g} ms"
        lines.append(s)
    return lines
