"""Figures of a sweep folder, drawn from its ``sweep.json``
(:func:`sweep_figures`): ``sweep_vs_<axis>.png`` per numeric axis,
``sweep_outcome.png`` over two axes."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Sequence

import numpy as np

from .figures import new_figure, save_png
from .files import read_sweep, safe_name

__all__ = ["sweep_figures", "sweep_lines", "outcome_map", "axis_label", "SWEEP_QUANTITIES"]

#: quantities of a sweep row drawn against an axis: key, label with unit
SWEEP_QUANTITIES = (
    ("peak_pressure", "peak contact pressure (MPa)"),
    ("stick_extent", "stick zone from x = 0 to x (mm)"),
    ("total_normal_force", "total normal force \u03a3P (N/mm)"),
    ("total_tangential_force", "total tangential force \u03a3|S_T| (N/mm)"),
)
# axis labels with units, by the full dotted key or by its last component
_AXIS_NAMES = {
    "contact.friction.mu": "friction coefficient \u03bc (\u2013)",
    "load.increments": "number of load increments (\u2013)",
    "solver.method": "solver method",
}
_LAST_UNITS = {
    "nx": "\u2013", "ny": "\u2013", "gauss": "\u2013", "grading_x": "\u2013", "grading_y": "\u2013",
    "increments": "\u2013", "max_pivots": "\u2013", "max_restarts": "\u2013", "mu": "\u2013",
    "nu": "\u2013", "E": "MPa", "k": "W/(mm\u00b7\u00b0C)", "alpha": "1/\u00b0C", "gap": "mm",
    "tolerance": "mm", "radius": "mm", "x": "mm", "y": "mm", "tx": "MPa", "ty": "MPa",
    "pressure": "MPa", "q": "W/mm\u00b2", "h": "W/(mm\u00b2\u00b7\u00b0C)", "t_inf": "\u00b0C",
    "temperature": "\u00b0C", "memory_limit_mb": "MB", "verify_tol": "\u2013",
}
_OUTCOME_COLORS = ["tab:red", "tab:orange", "tab:purple", "tab:brown", "tab:pink", "tab:olive",
                   "tab:cyan", "tab:blue"]


def axis_label(key: str) -> str:
    """Label with unit of a sweep axis (a dotted scene key)."""
    if key in _AXIS_NAMES:
        return _AXIS_NAMES[key]
    last = key.rsplit(".", 1)[-1]
    if last == "value" and ".temperature[" in key:
        unit = "\u00b0C"
    else:
        unit = _LAST_UNITS.get(last.split("[", 1)[0])
    return f"{key} ({unit})" if unit else key


def _short(key: str) -> str:
    return "\u03bc" if key == "contact.friction.mu" else key.rsplit(".", 1)[-1]


def _vtext(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def _is_num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _fnum(v) -> float:
    return float(v) if _is_num(v) else float("nan")


def sweep_figures(folder: str | Path) -> list[Path]:
    """Figures of a sweep folder (from its ``sweep.json``), written into it:

    * ``sweep_vs_<axis>.png`` for every numeric axis with more than one value:
      peak pressure, stick extent, total normal and tangential force against
      that axis, one curve per value of the other varying axes;
    * ``sweep_outcome.png``: solved / error class of every point over the first
      two varying axes (one row if only one varies)."""
    folder = Path(folder)
    doc = read_sweep(folder)
    rows = doc["rows"]
    keys = list(doc["sweep"]["keys"])
    name = doc["sweep"].get("name") or doc["sweep"].get("scene_name", "sweep")
    varying = [k for k in keys if len({json.dumps(r["values"].get(k), sort_keys=True)
                                       for r in rows}) > 1]
    short = {k: _short_file(k) for k in varying}
    files = []
    for x in varying:
        if all(_is_num(r["values"].get(x)) for r in rows):
            stem = short[x] if list(short.values()).count(short[x]) == 1 else x
            files.append(sweep_lines(rows, x, [k for k in varying if k != x], name,
                                     folder / f"sweep_vs_{safe_name(stem)}.png"))
    files.append(outcome_map(rows, varying[:2], name, folder / "sweep_outcome.png"))
    return files


def _short_file(key: str) -> str:
    return "mu" if key == "contact.friction.mu" else key.rsplit(".", 1)[-1]


def _groups(rows, by: Sequence[str]):
    """Rows grouped by the values of the keys ``by`` (in order of first appearance)."""
    out: dict[str, list] = {}
    labels: dict[str, str] = {}
    for r in rows:
        g = json.dumps([r["values"].get(k) for k in by], sort_keys=True)
        out.setdefault(g, []).append(r)
        labels[g] = ", ".join(f"{_short(k)} = {_vtext(r['values'].get(k))}" for k in by)
    return [(labels[g], rs) for g, rs in out.items()]


def sweep_lines(rows, x: str, others: Sequence[str], name: str, path: Path) -> Path:
    """2 x 2 panels of :data:`SWEEP_QUANTITIES` against axis ``x``; failed points are gaps."""
    fig = new_figure(figsize=(9.6, 7.0), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True).ravel()
    groups = _groups(rows, others)
    for ax, (q, label) in zip(axes, SWEEP_QUANTITIES):
        for glabel, rs in groups:
            rs = sorted(rs, key=lambda r: _fnum(r["values"][x]))
            xs = [_fnum(r["values"][x]) for r in rs]
            ys = [_fnum(r.get(q)) if r.get("status") == "solved" else float("nan") for r in rs]
            ax.plot(xs, ys, "o-", ms=3.5, label=glabel or None)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    xv = [_fnum(r["values"][x]) for r in rows]
    if min(xv) > 0 and max(xv) >= 10 * min(xv):  # e.g. increments 5, 10, ..., 80
        for ax in axes:
            ax.set_xscale("log")
            ax.set_xticks(sorted(set(xv)), [f"{v:g}" for v in sorted(set(xv))])
            ax.minorticks_off()
    for ax in axes[2:]:
        ax.set_xlabel(axis_label(x))
    if len(groups) > 1:
        h, lab = axes[0].get_legend_handles_labels()
        fig.legend(h, lab, loc="outside right upper", fontsize=8)
    n_fail = sum(r.get("status") != "solved" for r in rows)
    fig.suptitle(f"{name}: results at the final increment against {_short(x)}"
                 + (f" ({n_fail} failed points not drawn)" if n_fail else ""), fontsize=11)
    return save_png(fig, path)


def outcome_map(rows, axes2: Sequence[str], name: str, path: Path) -> Path:
    """Categorical map of the outcome (solved or the error class) of every point over
    the axes ``axes2`` (x, then y; fewer than two give one row / one cell). A cell
    holding points of different outcomes (more axes vary) is 'mixed'."""
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    xk = axes2[0] if len(axes2) > 0 else None
    yk = axes2[1] if len(axes2) > 1 else None

    def cats(k):
        if k is None:
            return [None]
        vals = []
        for r in rows:
            v = r["values"].get(k)
            if v not in vals:
                vals.append(v)
        if all(_is_num(v) for v in vals):
            vals.sort()
        return vals

    xs, ys = cats(xk), cats(yk)
    cell: dict[tuple[int, int], set] = {}
    for r in rows:
        i = xs.index(r["values"].get(xk)) if xk else 0
        j = ys.index(r["values"].get(yk)) if yk else 0
        cell.setdefault((i, j), set()).add(
            "solved" if r.get("status") == "solved" else (r.get("error_class") or "failed"))
    outcome = {ij: (next(iter(s)) if len(s) == 1 else "mixed") for ij, s in cell.items()}
    errs = sorted({o for o in outcome.values() if o not in ("solved", "mixed")})
    names = ["solved", *errs] + (["mixed"] if "mixed" in outcome.values() else [])
    colors = ["tab:green"] + [_OUTCOME_COLORS[i % len(_OUTCOME_COLORS)] for i in range(len(errs))]
    colors += ["0.6"] if "mixed" in names else []
    grid = np.full((len(ys), len(xs)), np.nan)
    for (i, j), o in outcome.items():
        grid[j, i] = names.index(o)
    fig = new_figure(figsize=(max(4.8, 1.2 + 0.55 * len(xs)) + 1.6, max(2.4, 1.4 + 0.45 * len(ys))),
                  layout="constrained")
    ax = fig.add_subplot()
    ax.pcolormesh(np.arange(len(xs) + 1) - 0.5, np.arange(len(ys) + 1) - 0.5,
                  np.ma.masked_invalid(grid), cmap=ListedColormap(colors), vmin=-0.5,
                  vmax=len(names) - 0.5, edgecolors="white", linewidth=1.5)
    ax.set_xticks(range(len(xs)), [_vtext(v) for v in xs] if xk else [""])
    ax.set_yticks(range(len(ys)), [_vtext(v) for v in ys] if yk else [""])
    ax.set_xlabel(axis_label(xk) if xk else "(single point)")
    if yk:
        ax.set_ylabel(axis_label(yk))
    ax.set_title(f"{name}: outcome of {len(rows)} points", fontsize=11)
    handles = [Patch(facecolor=c, label=n) for n, c in zip(names, colors)]
    if np.isnan(grid).any():
        handles.append(Patch(facecolor="white", edgecolor="0.6", label="no point"))
    fig.legend(handles=handles, loc="outside right upper", fontsize=8)
    return save_png(fig, path)
