"""Figures of the load history (PNG, Agg, no pyplot state).

Per case, in its ``mu_<label>`` folder:

* ``pressure_history.png`` — the contact pressure P/A (``pressure_lumped``)
  along the contact for every increment (every m-th of a history longer than
  :data:`MAX_LINES`), one colour per increment (by load time);
* ``status_history.png`` — open / stick / slip of every pair over the
  increments: a map of increment against the position along the contact;
* ``heat_flux_history.png`` (thermal problems only, :func:`is_thermal`) — the
  interface heat flux q = Q/A (``Results.interface_heat_flux``) along the contact for
  every increment, coloured like ``pressure_history.png``.

Per scene, beside the other multi-mu figures: ``history.png`` — the total
normal force, the resultant tangential force and the total heat flow against
the load time, one line per friction case.

Every plot along the contact uses the arc length s of the pairs along their
contact boundary (:mod:`thermocontact.contact_line`), one panel or line style
per contact set; results without a contact layout fall back to x.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib import colormaps
from matplotlib.cm import ScalarMappable
from matplotlib.colors import BoundaryNorm, ListedColormap, Normalize
from matplotlib.patches import Patch

from .figures import new_figure, save_png
from .results import Results

__all__ = ["Along", "along", "along_label", "closed_window", "zoom", "case_history_figures", "pressure_history",
           "heat_flux_history", "status_history", "load_history", "is_thermal", "STATUS_COLORS"]

#: face colours of open, stick, slip in every status figure
STATUS_COLORS = ("0.93", "tab:blue", "tab:red")
#: most pressure curves in one pressure_history.png (longer histories show every m-th)
MAX_LINES = 60


@dataclass(frozen=True)
class Along:
    """One contact set as plotted: its pairs in order along it and their positions."""

    label: str
    order: np.ndarray
    pos: np.ndarray
    axis: str


def along(r: Results) -> list[Along]:
    """The contact sets of ``r`` with their pairs sorted by s (by x without a layout)."""
    lay = r.layout
    if lay is None or not lay.sets or np.isnan(lay.s).any():
        o = np.argsort(r.pair_x, kind="stable")
        return [Along("contact", o, r.pair_x[o], "x (mm)")]
    out = []
    for cs in lay.sets:
        o = cs.pairs[np.argsort(lay.s[cs.pairs], kind="stable")]
        where = f"{cs.body_name}.{cs.boundary}" if cs.boundary else f"the pairs of {cs.label}"
        out.append(Along(cs.label, o, lay.s[o], f"s (mm) along {where}"))
    return out


def closed_window(pos: np.ndarray, closed: np.ndarray, margin: int = 3,
                  fill: float = 0.6) -> tuple[float, float] | None:
    """x limits that zoom on the pairs that close (``closed`` (n,) along ``pos``),
    ``margin`` pairs beyond them on each side; None when they span more than
    ``fill`` of the contact (or none closes): then the whole contact is shown."""
    idx = np.flatnonzero(closed)
    if len(idx) == 0 or len(pos) < 2:
        return None
    lo, hi = pos[max(idx[0] - margin, 0)], pos[min(idx[-1] + margin, len(pos) - 1)]
    full = float(pos[-1] - pos[0])
    if full <= 0 or (hi - lo) > fill * full:
        return None
    pad = 0.02 * float(hi - lo)
    return float(lo - pad), float(hi + pad)


def zoom(ax, pos: np.ndarray, closed: np.ndarray, label: str) -> str:
    """Zoom ``ax`` on the closed pairs (:func:`closed_window`); the x label, marked when zoomed."""
    w = closed_window(pos, closed)
    if w is None:
        return label
    ax.set_xlim(*w)
    return f"{label}, zoomed on the pairs that close"


def along_label(sets: Sequence[Along]) -> str:
    """The axis label of positions along one or several contact sets."""
    names = {a.axis for a in sets}
    return names.pop() if len(names) == 1 else "s (mm) along each contact boundary"


def _mu(r: Results) -> str:
    return f"\u03bc = {r.mu_label}"


def is_thermal(rs: Sequence[Results]) -> bool:
    """Whether the contact of these results carries heat: the problem has thermal
    contact rows (the solve dict's ``thermal_rows``), or some pair a heat flow."""
    return any(int(r.extra.get("thermal_rows", 0) or 0) > 0 or bool(np.any(r.Q != 0)) for r in rs)


def case_history_figures(r: Results, out: str | Path) -> list[Path]:
    """The per-case history figures of ``r`` into ``out`` (none without pairs;
    ``heat_flux_history.png`` only for a thermal problem)."""
    out = Path(out)
    if not r.n_pairs:
        return []
    files = [pressure_history(r, out / "pressure_history.png"),
             status_history(r, out / "status_history.png")]
    if is_thermal([r]):
        files.append(heat_flux_history(r, out / "heat_flux_history.png"))
    return files


def _time_norm(r: Results) -> Normalize:
    t = r.time
    lo, hi = float(t.min()), float(t.max())
    return Normalize(lo, hi if hi > lo else lo + 1.0)


def pressure_history(r: Results, path: Path) -> Path:
    """P/A along the contact at every increment, coloured by load time."""
    return _profile_history(r, r.pressure_lumped, r.status != 0, "contact pressure P/A (MPa)",
                            "contact pressure", path)


def heat_flux_history(r: Results, path: Path) -> Path:
    """The interface heat flux q = Q/A along the contact at every increment, coloured by
    load time (zoomed on the pairs that close or conduct)."""
    return _profile_history(r, r.interface_heat_flux, (r.status != 0) | (r.Q != 0),
                            "heat flux q = Q/A (W/mm\u00b2), body 1 \u2192 2",
                            "interface heat flux", path, zero_line=True)


def _profile_history(r: Results, p: np.ndarray, active: np.ndarray, ylabel: str, what: str,
                     path: Path, zero_line: bool = False) -> Path:
    """A (K,p) quantity along the contact at every increment, coloured by load time,
    zoomed on the pairs ``active`` (K,p) at some increment."""
    sets = along(r)
    fig = new_figure(figsize=(6.8, 1.2 + 3.2 * len(sets)), layout="constrained")
    axes = fig.subplots(len(sets), 1, squeeze=False)[:, 0]
    norm = _time_norm(r)
    cmap = colormaps["viridis"]
    K = r.increments
    every = max(1, -(-K // MAX_LINES))  # at most MAX_LINES lines, the last increment always
    shown = sorted(set(range(every - 1, K, every)) | {K - 1})
    for ax, a in zip(axes, sets):
        for k in shown:
            ax.plot(a.pos, p[k, a.order], "-", marker="o", ms=2.2, lw=1.1,
                    color=cmap(norm(r.time[k])))
        ax.set_xlabel(zoom(ax, a.pos, active[:, a.order].any(axis=0), a.axis))
        ax.set_ylabel(ylabel)
        if zero_line:
            ax.axhline(0.0, color="0.5", lw=0.8)
        ax.grid(alpha=0.3)
        if len(sets) > 1:
            ax.set_title(a.label, fontsize=9)
    sm = ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(sm, ax=list(axes), label="load time")
    which = (f"each of {K} increments" if every == 1
             else f"{len(shown)} of {K} increments (one in {every})")
    fig.suptitle(f"{r.scene}, {_mu(r)}: {what} at {which}", fontsize=10)
    return save_png(fig, path)


def _edges(v: np.ndarray) -> np.ndarray:
    """Cell edges around the points v (sorted): midpoints, and half a spacing beyond the ends."""
    v = np.asarray(v, dtype=float)
    if len(v) == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def status_history(r: Results, path: Path) -> Path:
    """Status of every pair (columns, along the contact) at every increment (rows)."""
    sets = along(r)
    K = r.increments
    fig = new_figure(figsize=(6.8, 1.3 + (1.0 + min(0.22 * K, 4.5)) * len(sets)),
                     layout="constrained")
    axes = fig.subplots(len(sets), 1, squeeze=False)[:, 0]
    cmap = ListedColormap(STATUS_COLORS)
    norm = BoundaryNorm([-0.5, 0.5, 1.5, 2.5], 3)
    rows = np.arange(1, K + 1)
    for ax, a in zip(axes, sets):
        st = r.status[:, a.order]
        closed = (st != 0).any(axis=0)
        w = closed_window(a.pos, closed)
        shown = len(a.pos) if w is None else int(((a.pos >= w[0]) & (a.pos <= w[1])).sum())
        ax.pcolormesh(_edges(a.pos), _edges(rows), st, cmap=cmap, norm=norm,
                      edgecolors="white", linewidth=0.3 if shown <= 80 and K <= 60 else 0.0)
        ax.set_xlabel(zoom(ax, a.pos, closed, a.axis))
        ax.set_ylabel("increment")
        ax.set_ylim(K + 0.5, 0.5)  # first increment on top: the history reads downwards
        _increment_ticks(ax, r)
        if len(sets) > 1:
            ax.set_title(a.label, fontsize=9)
    fig.legend(handles=[Patch(facecolor=c, edgecolor="0.5", label=n)
                        for n, c in zip(("open", "stick", "slip"), STATUS_COLORS)],
               loc="outside lower center", ncols=3)
    fig.suptitle(f"{r.scene}, {_mu(r)}: contact status over the increments", fontsize=10)
    return save_png(fig, path)


def _increment_ticks(ax, r: Results) -> None:
    """Increment numbers on the left, their load times on the right."""
    K = r.increments
    step = max(1, int(np.ceil(K / 12)))
    ticks = np.arange(1, K + 1, step)
    ax.set_yticks(ticks)
    right = ax.secondary_yaxis("right")
    right.set_yticks(ticks)
    right.set_yticklabels([f"{r.time[k - 1]:.3g}" for k in ticks], fontsize=8)
    right.set_ylabel("load time", fontsize=9)


def load_history(rs: Sequence[Results], path: Path) -> Path:
    """Total normal force, resultant tangential force and (thermal problems)
    total heat flow against the load time, one line per friction case."""
    thermal = is_thermal(rs)
    fu, qu = rs[0].force_unit, rs[0].heat_unit  # N/mm, W/mm per unit thickness; N, W totals
    rows = [("total_normal_force", f"\u03a3 P ({fu})"),
            ("resultant_tangential_force", f"\u03a3 S_T ({fu})")]
    if thermal:
        rows.append(("total_heat_flow", f"\u03a3 Q ({qu})"))
    fig = new_figure(figsize=(6.4, 1.0 + 2.1 * len(rows)), layout="constrained")
    axes = fig.subplots(len(rows), 1, sharex=True, squeeze=False)[:, 0]
    for ax, (key, label) in zip(axes, rows):
        for r in rs:
            ax.plot(r.time, getattr(r, key), "o-", ms=3, label=_mu(r))
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        for t in _step_ends(rs[0]):
            ax.axvline(t, color="0.5", ls=":", lw=0.9)
    axes[-1].set_xlabel("load time")
    axes[0].legend(fontsize=8)
    what = "contact forces and heat flow" if thermal else "contact forces"
    axes[0].set_title(f"{rs[0].scene}: {what} over the load history", fontsize=10)
    return save_png(fig, path)


def _step_ends(r: Results) -> list[float]:
    """Load times at which one step ends and the next begins."""
    k = np.flatnonzero(np.diff(r.step) != 0)
    return [float(r.time[i]) for i in k]
