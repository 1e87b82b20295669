"""Figures (PNG, Agg, no pyplot state) of contact results, after the paper's Figs 5-13.

Scene level (one curve / row per friction case), written to the scene folder:
``pressure.png`` p(s), ``stick_slip.png`` status per pair, ``shear.png`` tau(s),
``heat_flux.png`` q(s) = Q/A (thermal problems only), all at the final
increment, ``history.png`` the contact forces and heat flow
against the load time, and ``profile_<body>_<boundary>.png`` u_y(x) of each
listed profile. Per case, in its ``mu_<label>`` folder: ``temperature.png``
(filled map of every body), ``deformed.png`` (mesh, magnification in the
title), ``pressure_history.png``, ``status_history.png`` and, for thermal
problems, ``heat_flux_history.png`` (:mod:`thermocontact.history_plots`).

Along the contact the figures use the arc length s of the pairs along their
contact boundary, and show the lumped tractions P/A and S_T/A
(``pressure_lumped``, ``shear_lumped``: what ABAQUS and CalculiX report as
CPRESS and CSHEAR, never negative and exactly 0 where open) rather than the
consistent recovery ``pressure``/``shear``, which oscillates in sign next to
the edge of the contact zone (docs/output.md).

Sweep level: :mod:`thermocontact.sweep_plots` (its names are re-exported here);
:func:`plot_dir` redraws either kind from saved results.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator
from matplotlib.tri import Triangulation

from .figures import new_figure, save_png
from .errors import ResultsError
from .files import (atomic_file, output_lock, profile_filename,  # noqa: F401  (atomic_file: re-exported)
                    profile_filenames, record_files)
from .history_plots import (STATUS_COLORS, along, along_label, case_history_figures,  # noqa: F401
                            heat_flux_history, is_thermal, load_history, pressure_history,
                            status_history, zoom)
from .results import MeshInfo, Results
from .sweep_plots import (  # noqa: F401  (re-exported: thermocontact.plots.X keeps working)
    SWEEP_QUANTITIES, axis_label, outcome_map, sweep_figures, sweep_lines,
)

__all__ = ["scene_figures", "case_figures", "plot_dir", "sweep_figures", "outcome_map", "triangles",
           "outline", "magnification", "load_history", "pressure_history", "status_history",
           "heat_flux_history"]

_STATUS_STYLE = {0: ("open", "white", "0.4"), 1: ("stick", "tab:blue", "tab:blue"),
                 2: ("slip", "tab:red", "tab:red")}
# Q8 split into 6 triangles through its mid-side nodes (4 corners + inner 2)
_Q8_TRI = np.array([[0, 4, 7], [1, 5, 4], [2, 6, 5], [3, 7, 6], [4, 5, 6], [4, 6, 7]])
_Q4_TRI = np.array([[0, 1, 2], [0, 2, 3]])
_Q8_RING = [0, 4, 1, 5, 2, 6, 3, 7]  # boundary of a Q8 through its mid-side nodes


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
        files.append(_line_plot(rs, "pressure_lumped", "contact pressure p = P/A (MPa)",
                                "contact pressure", out / "pressure.png"))
        files.append(_line_plot(rs, "shear_lumped", "frictional shear stress \u03c4 = S_T/A (MPa)",
                                "frictional shear stress", out / "shear.png"))
        if is_thermal(rs):
            files.append(_line_plot(rs, "interface_heat_flux", "interface heat flux q = Q/A (W/mm\u00b2), "
                                    "body 1 \u2192 2", "interface heat flux", out / "heat_flux.png",
                                    active=lambda r: (r.status[-1] != 0) | (r.Q[-1] != 0),
                                    zero_line=True))
        files.append(stick_slip(rs, out / "stick_slip.png"))
        files.append(load_history(rs, out / "history.png"))
    profiles = rs[0].profiles if rs else ()
    names = profile_filenames(profiles, "png")
    for body, bnd in profiles:
        files.append(profile_plot(rs, body, bnd, out / names[(body, bnd)]))
    return files


def _line_plot(rs: Sequence[Results], key: str, ylabel: str, what: str, path: Path,
               active=lambda r: r.status[-1] != 0, zero_line: bool = False) -> Path:
    """``key`` (a (K,p) attribute) along the contact at the final increment, one line per
    friction case, zoomed on the pairs ``active(r)`` (p,) when they are a small part of it."""
    fig = new_figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.add_subplot()
    styles = ("-", "--", ":", "-.")
    for i, r in enumerate(rs):
        sets = along(r)
        for j, a in enumerate(sets):
            label = _mu(r) if len(sets) == 1 else f"{_mu(r)}, {a.label}"
            ax.plot(a.pos, getattr(r, key)[-1][a.order], "o", ls=styles[j % len(styles)], ms=3.5,
                    color=f"C{i}", label=label)
    xlabel = along_label(along(rs[0]))
    if all(len(along(r)) == 1 for r in rs):  # one contact set: zoom on where it is closed
        a = along(rs[0])[0]
        xlabel = zoom(ax, a.pos, np.any([active(r)[a.order] for r in rs], axis=0), xlabel)
    if zero_line:
        ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(_title(rs, what))
    ax.grid(alpha=0.3)
    ax.legend()
    return save_png(fig, path)


def stick_slip(rs: Sequence[Results], path: Path) -> Path:
    """Status of every pair at the final increment, one row per friction case."""
    fig = new_figure(figsize=(6.4, 0.9 + 0.75 * len(rs)), layout="constrained")
    axes = fig.subplots(len(rs), 1, sharex=True, squeeze=False)[:, 0]
    for ax, r in zip(axes, rs):
        sets = along(r)
        for j, a in enumerate(sets):
            st = r.status[-1][a.order]
            y = -float(j)  # one row per contact set
            for s, (_, face, edge) in _STATUS_STYLE.items():
                m = st == s
                ax.scatter(a.pos[m], np.full(m.sum(), y), s=36, c=face, edgecolors=edge, zorder=3)
            ax.axhline(y, color="0.8", lw=1, zorder=1)
        ax.set_ylim(-len(sets) + 0.5, 0.5)
        ax.set_yticks([])
        ax.set_ylabel(_mu(r), rotation=0, ha="right", va="center")
    xlabel = along_label(along(rs[0]))
    if all(len(along(r)) == 1 for r in rs):
        a = along(rs[0])[0]
        xlabel = zoom(axes[-1], a.pos, np.any([r.status[-1][a.order] != 0 for r in rs], axis=0),
                      xlabel)
    axes[-1].set_xlabel(xlabel)
    axes[0].set_title(_title(rs, "stick / slip zones"))
    handles = [Line2D([], [], ls="", marker="o", mfc=f, mec=e, label=n)
               for n, f, e in _STATUS_STYLE.values()]
    fig.legend(handles=handles, loc="outside lower center", ncols=3)
    return save_png(fig, path)


def profile_plot(rs: Sequence[Results], body: str, boundary: str, path: Path) -> Path:
    """u_y(x) of a boundary at the final increment (paper Fig 13)."""
    fig = new_figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.add_subplot()
    for r in rs:
        pr = r.profile(body, boundary)
        ax.plot(pr["x"], pr["u_y"], "-", marker=".", label=_mu(r))
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("vertical displacement u_y (mm)")
    ax.set_title(_title(rs, f"profile of {body}.{boundary}"))
    ax.grid(alpha=0.3)
    ax.legend()
    return save_png(fig, path)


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
    return new_figure(figsize=(max(W + extra_w, 4.8), H + 1.3), layout="constrained")


def case_figures(r: Results, out: str | Path) -> list[Path]:
    out = Path(out)
    return [temperature_map(r, out / "temperature.png"), deformed(r, out / "deformed.png"),
            *case_history_figures(r, out)]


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
    return save_png(fig, path)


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
    return save_png(fig, path)


# ------------------------------------------------------------------- redraw
def plot_dir(folder: str | Path) -> list[Path]:
    """Redraw every figure from saved results: ``folder`` is a scene folder
    (holding ``mu_*/results.json``), a folder of scene folders (``paper``), or a
    sweep folder (holding ``sweep.json``: the sweep figures, see :func:`sweep_figures`).

    Holds the folder's lock while it writes. The case folders of a scene folder
    must come from one scene (the ``scene_fingerprint`` of their results, else
    their scene names): :class:`~thermocontact.errors.ResultsError` names the
    folders otherwise, as it names a truncated or corrupt results file."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"no such folder: {folder}")
    if (folder / "sweep.json").exists():
        with output_lock(folder):
            try:
                return sweep_figures(folder)
            except (TypeError, KeyError, IndexError, AttributeError) as e:
                raise ResultsError(folder / "sweep.json", f"truncated or corrupt sweep file: "
                                                          f"{type(e).__name__}: {e}") from None
    cases = _cases(folder)
    if cases:
        with output_lock(folder):
            # a case folder missing one of its results files is an error naming it
            rs = [Results.load(c / "results") for c in cases]
            check_one_scene(folder, rs, cases)
            files = scene_figures(rs, folder)
            for r, c in zip(rs, cases):
                made = case_figures(r, c)
                record_files(c, [f.name for f in made])
                files += made
        return files
    subs = sorted(p for p in folder.iterdir() if p.is_dir() and _cases(p))
    if not subs:
        raise FileNotFoundError(f"no results (mu_*/results.json) under {folder}")
    return [f for s in subs for f in plot_dir(s)]


def _cases(folder: Path) -> list[Path]:
    """The case folders ``mu_*/`` of a scene folder that hold results (either file)."""
    return sorted(p for p in folder.glob("mu_*") if p.is_dir() and any(
        (p / n).exists() for n in ("results.json", "results.npz")))


def check_one_scene(folder: Path, rs: Sequence[Results], cases: Sequence[Path]) -> None:
    """Raises ResultsError unless the results ``rs`` (of the case folders ``cases``)
    come from one scene: equal fingerprints where known, else equal scene names."""
    def groups(key) -> dict:
        g: dict = {}
        for r, c in zip(rs, cases):
            k = key(r)
            if k is not None:
                g.setdefault(k, []).append(c.name)
        return g

    by_fp = groups(lambda r: r.scene_fingerprint)
    by_name = groups(lambda r: r.scene)
    if len(by_fp) > 1:
        what = "; ".join(f"{', '.join(v)} (scene {_scene_of(rs, cases, v[0])}, fingerprint "
                         f"{k[:12]})" for k, v in by_fp.items())
    elif len(by_name) > 1:
        what = "; ".join(f"{', '.join(v)} (scene {k})" for k, v in by_name.items())
    else:
        return
    raise ResultsError(folder, f"its case folders come from different scenes: {what}; the "
                               "figures would mix them: move the cases of one scene to a "
                               "folder of their own")


def _scene_of(rs: Sequence[Results], cases: Sequence[Path], name: str) -> str:
    return next(r.scene for r, c in zip(rs, cases) if c.name == name)
