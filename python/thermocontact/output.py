"""Output folder of one friction case, ``DIR/mu_<label>/`` (every file, column and
key with its unit and sign convention: docs/output.md):

* ``contact.csv``   one row per pair per increment (increments 1-based, pairs 0-based)
* ``summary.json``  scalar results and per-increment solver statistics
* ``profile_<body>_<boundary>.csv``  final-increment boundary profiles
* ``fields.pvd`` + ``fields_<k>_<body>.vtu`` + ``contact_<k>.vtu``  per increment
  (or every N-th and the last, or the last only: ``fields_every``): nodal fields
  of every body and the contact line (a part of its own); the collection's
  times are the load times
* ``results.npz`` + ``results.json``  everything, for ``thermocontact plot``/``show``
* ``temperature.png``, ``deformed.png``, ``pressure_history.png``,
  ``status_history.png`` and, for thermal problems, ``heat_flux_history.png``
  when figures are on

``<label>`` is the friction coefficient as written in the scene (``mu = 0`` ->
``mu_0``, ``0.10`` -> ``mu_0.10``); values without literal text (dicts,
``--mu`` floats) use ``str`` for integers and ``repr`` for floats
(0.0 -> ``mu_0.0``).

The folder is written as ``DIR/.mu_<label>.tmp-<pid>/`` and renamed into place
at the end, replacing an older folder of the same name; on any error or
interrupt the temporary folder is removed and the exception re-raised, so
``DIR/mu_<label>/`` is always either the old complete folder or the new one.
It lists what it holds in ``.thermocontact-files``: a rerun replaces only those
files and moves everything else of the older folder into the new one
(:class:`thermocontact.files.atomic_dir`). :func:`write_case` holds the lock of
``DIR`` (:class:`thermocontact.files.output_lock`) while it writes.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Sequence

import numpy as np

from .files import (atomic_dir, atomic_file, case_dirname, output_lock,  # noqa: F401  (atomic_file: re-exported)
                    profile_filename, profile_filenames, safe_name)
from .results import STATUS, Results, finite_or_none
from .vtk_files import (TENSOR_COMPONENTS, VTK_LINE, VTK_QUAD, VTK_QUADRATIC_EDGE,
                        VTK_QUADRATIC_QUAD, VTK_VERTEX, write_pvd, write_vtu)

__all__ = ["CONTACT_HEADER", "atomic_file", "case_dirname", "write_case", "write_contact_csv", "summary",
           "write_summary", "write_profile", "write_fields", "write_pvd", "atomic_dir",
           "profile_filename", "contact_vtu_name", "field_increments"]

#: columns of contact.csv; new ones are appended, none is renamed or removed
CONTACT_HEADER = ("increment", "pair", "x", "y", "P", "S_T", "Q", "pressure", "shear", "gap",
                  "slip", "status", "T1", "T2",
                  "slip_total", "pressure_lumped", "step", "time", "conductance",
                  "temperature_jump", "s", "shear_lumped")


# --------------------------------------------------------------------------
def write_case(res: Results, out: str | Path, *, profiles: Sequence[tuple[str, str]] | None = None,
               fields: bool = True, figures: bool = True,
               fields_every: int | str = 1) -> Path:
    """Write the complete, atomic output folder of ``res`` under ``out``; returns it.

    ``fields_every``: write the VTU files of every N-th increment and of the
    last one (1: all), or ``"last"``: of the last increment only."""
    out = Path(out)
    final = out / case_dirname(res.mu_label)
    profiles = res.profiles if profiles is None else tuple(profiles)
    names = profile_filenames(profiles)
    with output_lock(out), atomic_dir(final) as tmp:
        write_contact_csv(res, tmp / "contact.csv")
        write_summary(res, tmp / "summary.json")
        for body, bnd in profiles:
            write_profile(res, body, bnd, tmp / names[(body, bnd)])
        if fields:
            write_fields(res, tmp, every=fields_every)
        res.save(tmp / "results")
        if figures:
            from . import plots  # matplotlib only when figures are wanted

            plots.case_figures(res, tmp)
    return final


def field_increments(K: int, every: int | str = 1) -> list[int]:
    """The increments (1-based) whose fields are written: every ``every``-th and
    the last (K), or the last only for ``"last"``."""
    if every == "last":
        return [K] if K >= 1 else []
    n = int(every)
    if n < 1:
        raise ValueError(f"fields_every must be >= 1 or 'last', got {every!r}")
    ks = list(range(n, K + 1, n))
    if K >= 1 and (not ks or ks[-1] != K):
        ks.append(K)
    return ks


# --------------------------------------------------------------------------
def write_contact_csv(res: Results, path: Path) -> None:
    """The columns of :data:`CONTACT_HEADER`; status as open/stick/slip; numbers
    with full (round-trip) precision (``nan``, ``inf`` as Python writes them)."""
    K, p = res.status.shape
    cols = [np.repeat(np.arange(1, K + 1), p), np.tile(np.arange(p), K),
            np.tile(res.pair_x, K), np.tile(res.pair_y, K)]
    cols += [getattr(res, k).ravel() for k in ("P", "S_T", "Q", "pressure", "shear", "gap", "slip")]
    status = np.asarray(STATUS, dtype=object)[res.status.ravel()]
    cols += [status, res.T1.ravel(), res.T2.ravel()]
    cols += [res.slip_total.ravel(), res.pressure_lumped.ravel(), np.repeat(res.step, p),
             np.repeat(res.time, p), res.conductance.ravel(), res.temperature_jump.ravel(),
             np.tile(res.s, K), res.shear_lumped.ravel()]
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(CONTACT_HEADER)
        w.writerows(zip(*(c.tolist() for c in cols)))


def summary(res: Results) -> dict:
    """The content of ``summary.json`` (NaN/inf become null)."""
    return {
        "scene": res.scene,
        "mu": res.mu,
        "increments": res.increments,
        "total_normal_force": [finite_or_none(v) for v in res.total_normal_force.tolist()],
        "peak_pressure": finite_or_none(res.peak_pressure),
        "peak_pressure_x": finite_or_none(res.peak_pressure_x),
        "stick_extent": finite_or_none(res.stick_extent()),
        "first_contact_increment": res.first_contact_increment,
        "pivots": res.pivots.tolist(),
        "restarts": res.restarts.tolist(),
        "timings_s": {k: finite_or_none(v) for k, v in res.stage_timings().items()},
        "thermal_violations": res.thermal_violations.tolist(),
        "residual_max": finite_or_none(float(res.residual.max())) if len(res.residual) else None,
        # the method and its own error measures (penalty: penetration, elastic slip)
        "method": res.extra.get("method", "lemke"),
        "iterations": _int_list(res.extra.get("iterations")),
        "penetration": _float_list(res.extra.get("penetration")),
        "elastic_slip": _float_list(res.extra.get("elastic_slip")),
        # the load history and the contact resultants per increment
        "step": res.step.tolist(),
        "time": _float_list(res.time),
        "thermal_change": _float_list(res.thermal_change),
        "resultant_tangential_force": _float_list(res.resultant_tangential_force),
        "total_heat_flow": _float_list(res.total_heat_flow),
        "status_counts": {name: (res.status == code).sum(axis=1).tolist()
                          for code, name in enumerate(STATUS)},
        "peak_pressure_lumped": finite_or_none(float(res.pressure_lumped[-1].max()))
        if res.n_pairs else None,
        # per pair set: its largest initial overlap (mm, at which pair), its
        # interference and the strain they take (None when unknown)
        "initial_overclosure": res.extra.get("initial_overclosure"),
        # which method of the fallback chain solved each increment, in how many pieces
        "method_used": _str_list(res.extra.get("method_used")),
        "sub_increments": _int_list(res.extra.get("sub_increments")),
        # each body whose temperature only its contacts fix: its level per increment
        "thermal_modes": _thermal_modes(res),
        # which scene: `thermocontact plot` combines only case folders of one scene
        "scene_fingerprint": res.scene_fingerprint,
        # the bodies' formulations, the unit of the forces, and how each contact set is paired
        "formulations": res.formulations,
        "force_unit": res.force_unit,
        "contact_sets": [{"label": cs.label, "body": cs.body_name, "boundary": cs.boundary,
                          "discretization": cs.discretization, "pairs": int(len(cs.pairs))}
                         for cs in (res.layout.sets if res.layout is not None else ())],
    }


def _thermal_modes(res: Results) -> dict | None:
    """{body: {"node", "level"}} of the bodies with a thermal mode ({} when no
    body has one, None for results older than the key): the level (degC per
    increment) is the body's temperature at its artificial-support node, the
    uniform rise its contacts set (docs/formulation.md §9.1)."""
    names = res.extra.get("thermal_mode_bodies")
    if names is None:
        return None
    levels = np.asarray(res.extra.get("thermal_modes"), dtype=float).reshape(res.increments, len(names))
    nodes = list(res.extra.get("thermal_mode_nodes") or [-1] * len(names))
    return {str(n): {"node": int(nodes[i]), "level": _float_list(levels[:, i])} for i, n in enumerate(names)}


def _str_list(v) -> list | None:
    return None if v is None else [str(x) for x in np.asarray(v).ravel()]


def _int_list(v) -> list | None:
    return None if v is None else [int(x) for x in np.asarray(v).ravel()]


def _float_list(v) -> list | None:
    return None if v is None else [finite_or_none(float(x)) for x in np.asarray(v).ravel()]


def write_summary(res: Results, path: Path) -> None:
    Path(path).write_text(json.dumps(summary(res), indent=2) + "\n")


def write_profile(res: Results, body: str, boundary: str, path: Path) -> None:
    """``x,y,u_x,u_y,T`` of a boundary at the final increment, sorted along it."""
    pr = res.profile(body, boundary)
    keys = ("x", "y", "u_x", "u_y", "T")
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(keys)
        w.writerows(zip(*(pr[k].tolist() for k in keys)))


# --------------------------------------------------------------------------
_CELL = {"Q8": VTK_QUADRATIC_QUAD, "Q4": VTK_QUAD}
_STRESS_COMPONENTS = ("sxx", "syy", "sxy", "szz")
_XYZ = ("X", "Y", "Z")


def contact_vtu_name(k: int, K: int) -> str:
    """File of the contact line at increment k (1-based) of K."""
    return f"contact_{k:0{len(str(K))}d}.vtu"


def write_fields(res: Results, folder: Path, every: int | str = 1) -> list[Path]:
    """Per increment, one VTU per body (``fields_<k>_<body>.vtu``) and one of the
    contact line (``contact_<k>.vtu``, when there are pairs), grouped by
    ``fields.pvd`` with the load time of each increment; ``every``: only the
    increments of :func:`field_increments` (the names keep k and its width)."""
    folder = Path(folder)
    K = res.increments
    width = len(str(K))
    incs = [k - 1 for k in field_increments(K, every)]
    entries, files = [], []
    for part, b in enumerate(res.bodies):
        m = res.meshes[b.name]
        cells = [(_CELL[m.kind], m.elements)]
        zeros = np.zeros((len(m.coords), 1))
        tensor, mises = b.stress_tensor, b.von_mises
        body_id = np.full(len(m.elements), part, dtype=np.int64)
        for k in incs:
            name = f"fields_{k + 1:0{width}d}_{safe_name(b.name)}.vtu"
            pd = {
                "displacement": np.hstack([b.u[k], zeros]),
                "temperature": b.T[k],
                "stress": b.stress[k],
                "heat_flux": np.hstack([b.flux[k], zeros]),
                "stress_tensor": tensor[k],
                "von_mises": mises[k],
                "stress_out_of_plane": b.stress_out_of_plane[k],
            }
            if b.formulation == "axisymmetric":
                pd["hoop_stress"] = b.hoop_stress[k]
            write_vtu(folder / name, m.coords, cells, point_data=pd,
                      cell_data={"body_id": body_id}, field_data=_when(res, k),
                      components={"displacement": _XYZ, "heat_flux": _XYZ, "stress": _STRESS_COMPONENTS,
                                  "stress_tensor": TENSOR_COMPONENTS})
            entries.append((res.time[k], part, b.name, name))
            files.append(folder / name)
    if res.n_pairs:
        part = len(res.bodies)
        cells, cell_data = _contact_cells(res)
        disp = _contact_displacement(res)
        for k in incs:
            name = contact_vtu_name(k + 1, K)
            write_vtu(folder / name, np.column_stack([res.pair_x, res.pair_y]), cells,
                      point_data=_contact_point_data(res, k, disp), cell_data=cell_data,
                      field_data=_when(res, k), components={"displacement": _XYZ})
            entries.append((res.time[k], part, "contact", name))
            files.append(folder / name)
    entries.sort(key=lambda e: (e[0], e[1]))
    write_pvd(entries, folder / "fields.pvd")
    return files


def _when(res: Results, k: int) -> dict[str, np.ndarray]:
    return {"TimeValue": np.array([res.time[k]]), "increment": np.array([k + 1]),
            "step": np.array([int(res.step[k])])}


def _contact_cells(res: Results) -> tuple[list, dict[str, np.ndarray]]:
    """Line cells along each contact set (quadratic edges [start, end, mid] in
    VTK's order), a vertex for every pair on no edge; cell data: set and body."""
    blocks, set_id, body_id = [], [], []
    on_edge = np.zeros(res.n_pairs, dtype=bool)
    lay = res.layout
    for i, cs in enumerate(lay.sets if lay is not None else ()):
        c = cs.cells
        if len(c):
            if c.shape[1] == 3:
                blocks.append((VTK_QUADRATIC_EDGE, c[:, [0, 2, 1]]))
            else:
                blocks.append((VTK_LINE, c))
            on_edge[c.ravel()] = True
            set_id.append(np.full(len(c), i))
            body_id.append(np.full(len(c), cs.body))
    alone = np.flatnonzero(~on_edge)
    if len(alone):
        blocks.append((VTK_VERTEX, alone[:, None]))
        set_id.append(lay.set_of()[alone] if lay is not None else np.full(len(alone), -1))
        body_id.append(lay.body[alone] if lay is not None else np.full(len(alone), -1))
    return blocks, {"contact_set": np.concatenate(set_id).astype(np.int64),
                    "body_id": np.concatenate(body_id).astype(np.int64)}


def _contact_displacement(res: Results) -> np.ndarray | None:
    """(K,p,3) displacement of each pair's body-1 node, None without a layout."""
    lay = res.layout
    if lay is None:
        return None
    d = np.zeros((res.increments, res.n_pairs, 3))
    for i, b in enumerate(res.bodies):
        sel = lay.body == i
        d[:, sel, :2] = b.u[:, lay.node[sel], :]
    return d


def _contact_point_data(res: Results, k: int, disp: np.ndarray | None) -> dict[str, np.ndarray]:
    pd = {name: getattr(res, name)[k] for name in (
        "P", "S_T", "Q", "pressure", "shear", "pressure_lumped", "shear_lumped", "gap", "slip",
        "slip_total", "T1", "T2", "temperature_jump", "conductance")}
    pd["status"] = res.status[k].astype(np.int8)
    pd["s"] = res.s
    pd["area"] = res.area
    pd["pair"] = np.arange(res.n_pairs, dtype=np.int64)
    if disp is not None:
        pd["displacement"] = disp[k]
    return pd
