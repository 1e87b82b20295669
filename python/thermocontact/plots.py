"""Figures (PNG, Agg, no pyplot state) of contact results, after the paper's Figs 5-13.

Scene level (one curve / row per friction case), written to the scene folder:
``pressure.png`` p(x), ``stick_slip.png`` status per pair, ``shear.png`` tau(x),
``profile_<body>_<boundary>.png`` u_y(x) of each listed profile; all at the final
increment. Per case, in its ``mu_<label>`` folder: ``temperature.png`` (filled
map of every body) and ``deformed.png`` (mesh, magnification in the title).

Sweep level (:func:`sweep_figures`, from ``sweep.json``): ``sweep_vs_<axis>.png``
per numeric axis, ``sweep_outcome.png`` over two axes.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator
from matplotlib.tri import Triangulation

from .output import atomic_file, profile_filename
from .results import MeshInfo, Results

__all__ = ["scene_figures", "case_figures", "plot_dir", "sweep_figures", "outcome_map", "triangles", "outline", "magnification"]

_STATUS_STYLE = {0: ("open", "white", "0.4"), 1: ("stick", "tab:blue", "tab:blue"),
                 2: ("slip", "tab:red", "tab:red")}
# Q8 split into 6 triangles through its mid-side nodes (4 corners + inner 2)
_Q8_TRI = np.array([[0, 4, 7], [1, 5, 4], [2, 6, 5], [3, 7, 6], [4, 5, 6], [4, 6, 7]])
_Q4_TRI = np.array([[0, 1, 2], [0, 2, 3]])
_Q8_RING = [0, 4, 1, 5, 2, 6, 3, 7]  # boundary of a Q8 through its mid-side nodes


def _figure(**kw) -> Figure:
    fig = Figure(**kw)
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path: Path) -> Path:
    """Save atomically so a reader never sees half a PNG."""
    return atomic_file(path, lambda tmp: fig.savefig(tmp, dpi=130, format="png"), suffix=".png")


def _mu(r: Results) -> str:
    return f"\u03bc = {r.mu_label}"


def _title(rs: Sequence[Results], what: str) -> str:
    return f"{rs[0].scene}: {what} at increment {rs[0].increments}"


# ------------------------------------------------------------------ scene level
def scene_figures(results: Sequence[Results], out: str | Path) -> list[Path]:
    """Multi-mu figures of one scene into ``out``; returns the files written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rs = sorted(results, key=lambda r: r.mu)
    files = []
    if rs and rs[0].n_pairs:
        files.append(_line_plot(rs, "pressure", "contact pressure p (MPa)", "contact pressure",
                                out / "pressure.png"))
        files.append(_line_plot(rs, "shear", "frictional shear stress \u03c4 (MPa)",
                                "frictional shear stress", out / "shear.png"))
        files.append(stick_slip(rs, out / "stick_slip.png"))
    for body, bnd in rs[0].profiles if rs else ():
        files.append(profile_plot(rs, body, bnd, out / profile_filename(body, bnd, "png")))
    return files


def _line_plot(rs: Sequence[Results], key: str, ylabel: str, what: str, path: Path) -> Path:
    fig = _figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.add_subplot()
    for r in rs:
        o = np.argsort(r.pair_x, kind="stable")
        ax.plot(r.pair_x[o], getattr(r, key)[-1][o], "o-", ms=3.5, label=_mu(r))
    ax.set_xlabel("x (mm)")
    ax.set_ylabel(ylabel)
    ax.set_title(_title(rs, what))
    ax.grid(alpha=0.3)
    ax.legend()
    return _save(fig, path)


def stick_slip(rs: Sequence[Results], path: Path) -> Path:
    """Status of every pair at the final increment, one row per friction case."""
    fig = _figure(figsize=(6.4, 0.9 + 0.75 * len(rs)), layout="constrained")
    axes = fig.subplots(len(rs), 1, sharex=True, squeeze=False)[:, 0]
    for ax, r in zip(axes, rs):
        st = r.status[-1]
        for s, (_, face, edge) in _STATUS_STYLE.items():
            m = st == s
            ax.scatter(r.pair_x[m], np.zeros(m.sum()), s=36, c=face, edgecolors=edge, zorder=3)
        ax.axhline(0.0, color="0.8", lw=1, zorder=1)
        ax.set_yticks([])
        ax.set_ylabel(_mu(r), rotation=0, ha="right", va="center")
    axes[-1].set_xlabel("x (mm)")
    axes[0].set_title(_title(rs, "stick / slip zones"))
    handles = [Line2D([], [], ls="", marker="o", mfc=f, mec=e, label=n)
               for n, f, e in _STATUS_STYLE.values()]
    fig.legend(handles=handles, loc="outside lower center", ncols=3)
    return _save(fig, path)


def profile_plot(rs: Sequence[Results], body: str, boundary: str, path: Path) -> Path:
    """u_y(x) of a boundary at the final increment (paper Fig 13)."""
    fig = _figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.add_subplot()
    for r in rs:
        pr = r.profile(body, boundary)
        ax.plot(pr["x"], pr["u_y"], "-", marker=".", label=_mu(r))
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("vertical displacement u_y (mm)")
    ax.set_title(_title(rs, f"profile of {body}.{boundary}"))
    ax.grid(alpha=0.3)
    ax.legend()
    return _save(fig, path)


# ------------------------------------------------------------------- per case
def triangles(m: MeshInfo) -> np.ndarray:
    """Node triples (6m,3) for Q8 or (2m,3) for Q4 covering the mesh."""
    return m.elements[:, _Q8_TRI if m.kind == "Q8" else _Q4_TRI].reshape(-1, 3)


def outline(m: MeshInfo) -> np.ndarray:
    """Element outlines as node rings (m,8) for Q8 (through mid-sides) or (m,4)."""
    return m.elements[:, _Q8_RING] if m.kind == "Q8" else m.elements


def magnification(size: float, umax: float, frac: float = 0.1) -> float:
    """A 1-2-5 number making the largest displacement about ``frac`` of ``size``."""
    if not umax > 0.0 or not size > 0.0:
        return 1.0
    raw = frac * size / umax
    e = math.floor(math.log10(raw))
    for f in (5.0, 2.0, 1.0):
        if f * 10.0 ** e <= raw:
            return f * 10.0 ** e
    return 10.0 ** e


def _map_figure(r: Results, extra_w: float) -> Figure:
    """A figure whose axes roughly fit the models' bounding box (equal aspect)."""
    X = np.vstack([r.meshes[b.name].coords for b in r.bodies])
    w, h = np.ptp(X, axis=0)
    a = float(h / w) if w > 0 else 1.0
    W = 5.2  # inches for the axes of a wide model
    H = float(np.clip(W * a, 2.0, 7.0))
    W = float(np.clip(H / a, 2.5, 5.2)) if a > 0 else W
    # at least 4.8 in wide so that the two-line titles fit above a tall model
    return _figure(figsize=(max(W + extra_w, 4.8), H + 1.3), layout="constrained")


def case_figures(r: Results, out: str | Path) -> list[Path]:
    out = Path(out)
    return [temperature_map(r, out / "temperature.png"), deformed(r, out / "deformed.png")]


def temperature_map(r: Results, path: Path, k: int = -1) -> Path:
    """Filled temperature map of every body at increment index k (default the last)."""
    X, tri, T, off = [], [], [], 0
    for b in r.bodies:
        m = r.meshes[b.name]
        X.append(m.coords)
        tri.append(triangles(m) + off)
        T.append(b.T[k])
        off += len(m.coords)
    X, tri, T = np.vstack(X), np.vstack(tri), np.concatenate(T)
    fig = _map_figure(r, 1.6)
    ax = fig.add_subplot()
    tr = Triangulation(X[:, 0], X[:, 1], tri)
    lo, hi = float(T.min()), float(T.max())
    if hi - lo > 1e-12 * max(1.0, abs(hi)):
        cs = ax.tricontourf(tr, T, levels=MaxNLocator(20).tick_values(lo, hi), cmap="inferno")
    else:  # uniform field: contouring needs a range
        cs = ax.tripcolor(tr, T, cmap="inferno", vmin=lo - 0.5, vmax=hi + 0.5)
    fig.colorbar(cs, ax=ax, label="temperature T (\u00b0C)")
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    inc = k + 1 if k >= 0 else r.increments + 1 + k
    ax.set_title(f"{r.scene}, {_mu(r)}\ntemperature at increment {inc}", fontsize=10)
    return _save(fig, path)


def deformed(r: Results, path: Path, k: int = -1) -> Path:
    """Undeformed (grey) and magnified deformed meshes at increment index k."""
    size = max(float(np.hypot(*np.ptp(r.meshes[b.name].coords, axis=0))) for b in r.bodies)
    umax = max(float(np.hypot(b.u[k, :, 0], b.u[k, :, 1]).max()) for b in r.bodies)
    mag = magnification(size, umax)
    fig = _map_figure(r, 0.4)
    ax = fig.add_subplot()
    colors = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple"]
    for i, b in enumerate(r.bodies):
        m = r.meshes[b.name]
        ring = outline(m)
        Xd = m.coords + mag * b.u[k]
        c = colors[i % len(colors)]
        ax.add_collection(PolyCollection(Xd[ring], facecolors=c, alpha=0.3, edgecolors=c,
                                         linewidths=0.6, label=b.name, zorder=2))
        # undeformed mesh on top, thin and dashed, so both stay visible
        ax.add_collection(PolyCollection(m.coords[ring], facecolors="none", edgecolors="0.35",
                                         linewidths=0.4, linestyles="--", zorder=3))
    ax.autoscale_view()
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    inc = k + 1 if k >= 0 else r.increments + 1 + k
    ax.set_title(f"{r.scene}, {_mu(r)}: deformed shape at increment {inc}\n"
                 f"(displacements \u00d7{mag:g})", fontsize=10)
    if len(r.bodies) > 1:
        ax.legend(fontsize=8)
    return _save(fig, path)


# ------------------------------------------------------------------- redraw
def plot_dir(folder: str | Path) -> list[Path]:
    """Redraw every figure from saved results: ``folder`` is a scene folder
    (holding ``mu_*/results.json``), a folder of scene folders (``paper``), or a
    sweep folder (holding ``sweep.json``: the sweep figures, see :func:`sweep_figures`)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"no such folder: {folder}")
    if (folder / "sweep.json").is_file():
        return sweep_figures(folder)
    cases = sorted(folder.glob("mu_*/results.json"))
    if cases:
        rs = [Results.load(c.with_suffix("")) for c in cases]
        files = scene_figures(rs, folder)
        for r, c in zip(rs, cases):
            files += case_figures(r, c.parent)
        return files
    subs = sorted(p for p in folder.iterdir() if p.is_dir() and any(p.glob("mu_*/results.json")))
    if not subs:
        raise FileNotFoundError(f"no results (mu_*/results.json) under {folder}")
    return [f for s in subs for f in plot_dir(s)]


# ------------------------------------------------------------------- sweeps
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
    from .sweep import read_sweep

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
                                     folder / f"sweep_vs_{_safe_name(stem)}.png"))
    files.append(outcome_map(rows, varying[:2], name, folder / "sweep_outcome.png"))
    return files


def _short_file(key: str) -> str:
    return "mu" if key == "contact.friction.mu" else key.rsplit(".", 1)[-1]


def _safe_name(s: str) -> str:
    import re

    return re.sub(r"[^A-Za-z0-9_.+-]", "_", s)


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
    fig = _figure(figsize=(9.6, 7.0), layout="constrained")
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
    return _save(fig, path)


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
    fig = _figure(figsize=(max(4.8, 1.2 + 0.55 * len(xs)) + 1.6, max(2.4, 1.4 + 0.45 * len(ys))),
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
    return _save(fig, path)
