"""Output folder of one friction case, ``DIR/mu_<label>/``:

* ``contact.csv``   one row per pair per increment (increments 1-based, pairs 0-based)
* ``summary.json``  scalar results and per-increment solver statistics
* ``profile_<body>_<boundary>.csv``  final-increment boundary profiles
* ``fields.pvd`` + ``fields_<k>_<body>.vtu``  nodal fields per increment and body
* ``results.npz`` + ``results.json``  everything, for ``thermocontact plot``
* ``temperature.png``, ``deformed.png``  when figures are on

``<label>`` is the friction coefficient as written in the scene (``mu = 0`` ->
``mu_0``, ``0.10`` -> ``mu_0.10``); values without literal text (dicts,
``--mu`` floats) use ``str`` for integers and ``repr`` for floats
(0.0 -> ``mu_0.0``).

The folder is written as ``DIR/.mu_<label>.tmp-<pid>/`` and renamed into place
at the end, replacing an older folder of the same name; on any error or
interrupt the temporary folder is removed and the exception re-raised, so
``DIR/mu_<label>/`` is always either the old complete folder or the new one.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Iterable, Sequence
from xml.sax.saxutils import quoteattr

import numpy as np

from .files import atomic_dir, atomic_file, case_dirname, profile_filename, safe_name  # noqa: F401  (atomic_file: re-exported)
from .results import STATUS, Results, finite_or_none

__all__ = ["CONTACT_HEADER", "atomic_file", "case_dirname", "write_case", "write_contact_csv", "summary",
           "write_summary", "write_profile", "write_fields", "write_pvd", "atomic_dir",
           "profile_filename"]

CONTACT_HEADER = ("increment", "pair", "x", "y", "P", "S_T", "Q", "pressure", "shear", "gap",
                  "slip", "status", "T1", "T2")


# --------------------------------------------------------------------------
def write_case(res: Results, out: str | Path, *, profiles: Sequence[tuple[str, str]] | None = None,
               fields: bool = True, figures: bool = True) -> Path:
    """Write the complete, atomic output folder of ``res`` under ``out``; returns it."""
    out = Path(out)
    final = out / case_dirname(res.mu_label)
    profiles = res.profiles if profiles is None else tuple(profiles)
    with atomic_dir(final) as tmp:
        write_contact_csv(res, tmp / "contact.csv")
        write_summary(res, tmp / "summary.json")
        for body, bnd in profiles:
            write_profile(res, body, bnd, tmp / profile_filename(body, bnd))
        if fields:
            write_fields(res, tmp)
        res.save(tmp / "results")
        if figures:
            from . import plots  # matplotlib only when figures are wanted

            plots.case_figures(res, tmp)
    return final


# --------------------------------------------------------------------------
def write_contact_csv(res: Results, path: Path) -> None:
    """``increment,pair,x,y,P,S_T,Q,pressure,shear,gap,slip,status,T1,T2``;
    status as open/stick/slip; numbers with full (round-trip) precision."""
    K, p = res.status.shape
    cols = [np.repeat(np.arange(1, K + 1), p), np.tile(np.arange(p), K),
            np.tile(res.pair_x, K), np.tile(res.pair_y, K)]
    cols += [getattr(res, k).ravel() for k in ("P", "S_T", "Q", "pressure", "shear", "gap", "slip")]
    status = np.asarray(STATUS, dtype=object)[res.status.ravel()]
    cols += [status, res.T1.ravel(), res.T2.ravel()]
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
    }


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
_CELL = {"Q8": "quad8", "Q4": "quad"}


def write_fields(res: Results, folder: Path) -> list[Path]:
    """One VTU per increment and body plus ``fields.pvd`` grouping them (time = increment)."""
    import meshio

    folder = Path(folder)
    K = res.increments
    width = len(str(K))
    entries, files = [], []
    for part, b in enumerate(res.bodies):
        m = res.meshes[b.name]
        pts = np.column_stack([m.coords, np.zeros(len(m.coords))])
        cells = [(_CELL[m.kind], m.elements)]
        zeros = np.zeros((len(m.coords), 1))
        for k in range(K):
            name = f"fields_{k + 1:0{width}d}_{safe_name(b.name)}.vtu"
            mesh = meshio.Mesh(pts, cells, point_data={
                "displacement": np.hstack([b.u[k], zeros]),
                "temperature": b.T[k],
                "stress": b.stress[k],
                "heat_flux": np.hstack([b.flux[k], zeros]),
            })
            meshio.write(folder / name, mesh, file_format="vtu")
            entries.append((k + 1, part, b.name, name))
            files.append(folder / name)
    write_pvd(entries, folder / "fields.pvd")
    return files


def write_pvd(entries: Iterable[tuple[float, int, str, str]], path: Path) -> None:
    """ParaView collection: entries (timestep, part, name, file)."""
    rows = "\n".join(
        f'    <DataSet timestep="{t}" group="" part="{part}" name={quoteattr(name)} '
        f"file={quoteattr(file)}/>" for t, part, name, file in entries)
    Path(path).write_text('<?xml version="1.0"?>\n'
                          '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
                          f"  <Collection>\n{rows}\n  </Collection>\n</VTKFile>\n")
