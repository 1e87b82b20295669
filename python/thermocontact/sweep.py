"""Parameter sweeps: one scene, many points, run as tasks on ``dask.distributed``.

A sweep file (TOML) names a base scene and the values to vary, by the dotted
key paths of :meth:`Scene.with_values` (see docs/sweeps.md)::

    [sweep]
    scene = "example1.toml"        # relative to the sweep file
    mode = "grid"                  # "grid" (all combinations) or "points"

    [axes]
    "contact.friction.mu" = [0, 0.1, 0.3]
    "load.increments" = [5, 10]

or, with ``mode = "points"``, explicit points::

    [[points]]
    "contact.friction.mu" = 0.1
    "load.increments" = 5

Every point is the base scene with its values applied and solves exactly one
friction coefficient. Each point is one task (:func:`run_point`) that writes
``DIR/points/<point-id>/`` — the scene-level figures and ``mu_<label>/`` of
the output contract (:mod:`thermocontact.output`) plus ``point.json`` (its row)
— as one atomic folder: it is renamed into place only when complete, so an
existing point folder *is* a complete point (what ``resume`` relies on). A
point that fails (bad input, solver error, anything else) returns its error
class and message instead and does not stop the sweep; it writes no folder.

:func:`run_sweep` writes ``DIR/sweep.csv`` (one row per point) and
``DIR/sweep.json`` (the definition and the rows). Malformed sweep files raise
:class:`SceneError` naming the sweep file and the key path.
"""

from __future__ import annotations

import copy
import csv
import hashlib
import io
import itertools
import json
import logging
import math
import os
import re
import shutil
import sys
import time
import uuid
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence

from ._core import __version__
from .driver import run_scene
from .errors import SceneError
from .files import SWEEP_FORMAT, atomic_dir, atomic_file, output_lock, read_sweep, settle_leftover
from .inputfiles import not_regular
from .keypaths import get_path, quote_key, split_path
from .results import finite_or_none
from .scene import Scene, load_scene
from .validation import TableValidator, describe, read_toml

__all__ = ["Sweep", "Point", "SweepRun", "load_sweep", "sweep_from_dict", "run_point",
           "run_sweep", "write_tables", "read_sweep", "METRICS", "CSV_FIXED", "POINT_FILE"]

FORMAT = SWEEP_FORMAT
POINT_FILE = "point.json"
#: scalar results of a solved point (final increment), in sweep.csv order
METRICS = ("total_normal_force", "peak_pressure", "stick_extent", "total_tangential_force",
           "pivots")
#: sweep.csv columns: "point", then the axes (dotted keys), then these
CSV_FIXED = ("status", "error_class", "error") + METRICS + ("wall_s",)
MU = "contact.friction.mu"

_SWEEP_KEYS = ("scene", "mode", "name", "description", "figures", "fields")
_STRUCTURAL = ("unknown key", "invalid key path", "no array entry")
_UNSAFE = re.compile(r"[^A-Za-z0-9_.+=-]")
_MAX_ID = 80


# --------------------------------------------------------------------------
# the sweep model
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class Point:
    """One run: ``values`` (dotted key -> value) applied to the base scene."""

    index: int
    id: str
    values: dict[str, Any]


@dataclass(frozen=True)
class Sweep:
    """A validated sweep. ``keys`` are the columns (the axes, or every key some
    point sets, in order of appearance); ``axes`` maps each key to its distinct
    values in order."""

    source: str
    name: str
    description: str
    scene: Scene
    scene_path: Path
    mode: str
    keys: tuple[str, ...]
    axes: dict[str, tuple[Any, ...]]
    points: tuple[Point, ...]
    figures: bool | None = None
    fields: bool | None = None
    raw: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    def columns(self, p: Point) -> dict[str, Any]:
        """Every key's value at point ``p``: its own, else the base scene's (None if unset)."""
        return {k: p.values[k] if k in p.values else get_path(self.scene.raw, k)
                for k in self.keys}

    @property
    def fingerprint(self) -> str:
        """Hash of the base scene's content: a point folder made from another base is stale."""
        blob = json.dumps(self.scene.raw, sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def definition(self) -> dict[str, Any]:
        """What sweep.json records of the sweep itself."""
        d: dict[str, Any] = {"file": self.source, "name": self.name,
                             "description": self.description, "scene": str(self.scene_path),
                             "scene_name": self.scene.name, "mode": self.mode,
                             "keys": list(self.keys),
                             "axes": {k: list(v) for k, v in self.axes.items()},
                             "figures": self.figures, "fields": self.fields,
                             "fingerprint": self.fingerprint, "n_points": len(self.points)}
        if self.mode == "points":
            d["points"] = [dict(p.values) for p in self.points]
        return d


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file; its ``scene`` is relative to the file's folder."""
    _, d = read_toml(path)
    return sweep_from_dict(d, str(path), base_dir=Path(path).parent)


def sweep_from_dict(d: Mapping[str, Any], source: str = "<dict>", *,
                    base_dir: str | Path | None = None, scene: Scene | None = None) -> Sweep:
    """Validate a sweep dict. ``sweep.scene`` is read relative to ``base_dir``
    (default: the current directory); pass ``scene`` to use a scene object instead
    (``sweep.scene`` may then be omitted)."""
    base_dir = Path.cwd() if base_dir is None else Path(base_dir)
    v = TableValidator(source)
    fail = v.fail

    v.table(d, "", ("sweep", "axes", "points"))
    if "sweep" not in d:
        raise fail("sweep", "missing required table [sweep]")
    s = v.table(d["sweep"], "sweep", _SWEEP_KEYS)

    def opt(key: str, typ: type, what: str) -> Any:
        return v.typed(s.get(key), f"sweep.{key}", typ, what) if key in s else None

    if scene is None:
        rel = opt("scene", str, "a string (the base scene file)")
        if rel is None:
            raise fail("sweep.scene", "missing required key (the base scene file)")
        scene_path = base_dir / rel
        if not scene_path.exists():
            raise fail("sweep.scene", f"no such scene file: {scene_path}")
        if not scene_path.is_file():  # a FIFO or a device would hang the reader
            raise fail("sweep.scene", f"{scene_path}: {not_regular(scene_path)}")
        scene = load_scene(scene_path)  # its own errors name the scene file
    else:
        scene_path = Path(scene.source)
    mode = opt("mode", str, "a string")
    if mode is not None and mode not in ("grid", "points"):
        raise fail("sweep.mode", f"must be 'grid' or 'points', got '{mode}'")
    if mode is None:
        if "axes" in d and "points" in d:
            raise fail("sweep.mode", "missing: give mode = 'grid' ([axes]) or 'points' ([[points]])")
        mode = "points" if "points" in d else "grid"
    name = opt("name", str, "a string")
    if name is None:
        name = Path(source).stem if source != "<dict>" else scene.name
    description = opt("description", str, "a string") or ""
    figures = opt("figures", bool, "true or false")
    fields = opt("fields", bool, "true or false")

    if mode == "grid":
        if "points" in d:
            raise fail("points", "not allowed with mode = 'grid' (use [axes])")
        if "axes" not in d:
            raise fail("axes", "missing required table [axes] (mode = 'grid')")
        axes_d = d["axes"]
        if not isinstance(axes_d, Mapping):
            raise fail("axes", f"expected a table, got {describe(axes_d)}")
        flat = _flatten(axes_d, "axes", fail)
        if not flat:
            raise fail("axes", "give at least one axis")
        axes: dict[str, tuple[Any, ...]] = {}
        for key, vals in flat.items():
            ek = f"axes.{quote_key(key)}"
            if not isinstance(vals, (list, tuple)):
                raise fail(ek, f"expected an array of values, got {describe(vals)}")
            if not vals:
                raise fail(ek, "must list at least one value")
            seen: list[str] = []
            for i, v in enumerate(vals):
                t = _canon(v)
                if t in seen:
                    raise fail(f"{ek}[{i}]", f"duplicate value {_text(v)}")
                seen.append(t)
                if key == MU and isinstance(v, (list, tuple)):
                    raise fail(f"{ek}[{i}]", "one friction coefficient per point (a number)")
            axes[key] = tuple(vals)
        keys = tuple(axes)
        values = [dict(zip(keys, combo)) for combo in itertools.product(*axes.values())]
        where = [f"axes.{quote_key(k)}" for k in keys]
        _check_keys(scene, {k: axes[k][0] for k in keys}, dict(zip(keys, where)), fail)
    else:
        if "axes" in d:
            raise fail("axes", "not allowed with mode = 'points' (use [[points]])")
        if "points" not in d:
            raise fail("points", "missing required array of tables [[points]] (mode = 'points')")
        pts = d["points"]
        if not isinstance(pts, (list, tuple)) or not all(isinstance(x, Mapping) for x in pts):
            raise fail("points", f"expected an array of tables ([[points]]), got {describe(pts)}")
        if not pts:
            raise fail("points", "give at least one point")
        values, keys_l, first, seen = [], [], {}, []
        for i, pt in enumerate(pts):
            flat = _flatten(pt, f"points[{i}]", fail)
            for key, v in flat.items():
                if key == MU and isinstance(v, (list, tuple)):
                    raise fail(f"points[{i}].{quote_key(key)}",
                               "one friction coefficient per point (a number)")
                if key not in first:
                    first[key] = (v, f"points[{i}].{quote_key(key)}")
                    keys_l.append(key)
            t = _canon(flat)
            if t in seen:
                raise fail(f"points[{i}]", f"duplicate of points[{seen.index(t)}]")
            seen.append(t)
            values.append(flat)
        keys = tuple(keys_l)
        _check_keys(scene, {k: v for k, (v, _) in first.items()},
                    {k: w for k, (_, w) in first.items()}, fail)
        axes = {}
        for k in keys:
            distinct: list[Any] = []
            for pv in values:
                v = pv[k] if k in pv else get_path(scene.raw, k)
                if _canon(v) not in map(_canon, distinct):
                    distinct.append(v)
            axes[k] = tuple(distinct)

    n_mu = len(scene.contact.friction.mu)
    if n_mu != 1:
        for i, pv in enumerate(values):
            if MU not in pv:
                where = "axes" if mode == "grid" else f"points[{i}]"
                raise fail(where, f"the base scene {scene.source} has {n_mu} friction coefficients; "
                                  f"a sweep point solves exactly one: set \"{MU}\" "
                                  + ("as an axis" if mode == "grid" else "in every point"))

    ids = _point_ids(keys, values)
    points = tuple(Point(i, pid, pv) for i, (pid, pv) in enumerate(zip(ids, values)))
    return Sweep(source, name, description, scene, scene_path, mode, keys, axes, points,
                 figures, fields, raw=copy.deepcopy(dict(d)))


def _check_keys(scene: Scene, sample: Mapping[str, Any], where: Mapping[str, str], fail) -> None:
    """Reject key paths that address nothing a scene can hold (typos), once per key.
    Values are not checked here: a point with a bad value fails when it runs."""
    for key, v in sample.items():
        if split_path(key) is not None and get_path(scene.raw, key) is not None:
            continue  # the base scene has this key: any error is the value's
        try:
            scene.with_values({key: v})
        except SceneError as e:
            structural = e.reason.startswith(_STRUCTURAL) or "is not inside a table" in e.reason
            at_key = e.key == key or e.key.startswith((key + ".", key + "["))
            if structural or not at_key:
                raise fail(where[key], f"not a key of scene {scene.source} "
                                       f"({e.key}: {e.reason})") from None


def _flatten(t: Mapping[str, Any], path: str, fail) -> dict[str, Any]:
    """Nested tables -> dotted keys: both ``"a.b" = x`` and ``[..a] b = x`` give ``a.b``."""
    out: dict[str, Any] = {}

    def walk(x: Mapping[str, Any], prefix: str) -> None:
        for k, v in x.items():
            if not isinstance(k, str) or not k.strip():
                raise fail(f"{path}.{quote_key(str(k))}", "invalid key path")
            key = f"{prefix}.{k}" if prefix else k
            if isinstance(v, Mapping):
                walk(v, key)
            else:
                if key in out:
                    raise fail(f"{path}.{quote_key(key)}", "given twice")
                out[key] = v

    walk(t, "")
    return out


def _point_ids(keys: Sequence[str], values: Sequence[Mapping[str, Any]]) -> list[str]:
    """Readable folder names from the values (``mu=0.1_increments=5``); the last key
    component names a value unless two keys share it. Long or colliding names get a hash."""
    short = {}
    for k in keys:
        parts = split_path(k) or [k]
        last = str(parts[-1])
        if isinstance(parts[-1], int):
            last = f"{parts[-2]}[{parts[-1]}]" if len(parts) > 1 else last
        short[k] = last
    for k in keys:
        if list(short.values()).count(short[k]) > 1:
            short[k] = k
    ids = []
    for pv in values:
        slug = "_".join(f"{short[k]}={_text(pv[k])}" for k in keys if k in pv) or "base"
        slug = _UNSAFE.sub("_", slug).lstrip(".")
        if len(slug) > _MAX_ID:
            slug = f"{slug[:_MAX_ID - 9]}-{_hash(pv)}"
        ids.append(slug)
    for i, s in enumerate(ids):
        if ids.count(s) > 1:
            ids[i] = f"{s}-{_hash(values[i])}"
    return ids


# --------------------------------------------------------------------------
# one task
# --------------------------------------------------------------------------
def run_point(scene: Scene, point: Point, points_dir: str | Path, *,
              figures: bool | None = None, fields: bool | None = None,
              columns: Mapping[str, Any] | None = None, fingerprint: str = "") -> dict[str, Any]:
    """Solve one sweep point and write ``points_dir/<point.id>/`` atomically.

    Never raises for a failing point (any ``Exception``): the row then has
    status ``failed``, the exception's class name and its one-line message, and
    no folder is written. Returns the row (see :data:`CSV_FIXED`)."""
    t0 = time.perf_counter()
    row = _row(point, columns)
    final = Path(points_dir) / point.id
    try:
        sc = scene.with_values(point.values)
        if len(sc.contact.friction.mu) != 1:
            raise SceneError(scene.source, MU, f"a sweep point solves exactly one friction "
                                               f"coefficient, got {len(sc.contact.friction.mu)}")
        with atomic_dir(final) as tmp:
            (r,) = run_scene(sc, out=tmp, progress=False, figures=figures, fields=fields)
            row.update(_metrics(r), status="solved", mu_folder=f"mu_{r.mu_label}")
            row["wall_s"] = time.perf_counter() - t0
            rec = {**row, "applied": dict(point.values), "fingerprint": fingerprint,
                   "host": os.uname().nodename, "pid": os.getpid()}
            (tmp / POINT_FILE).write_text(json.dumps(rec, indent=1, default=_json) + "\n")
    except Exception as e:  # noqa: BLE001 - a failing point is recorded, not raised
        row.update({k: None for k in METRICS}, status="failed", mu_folder=None,
                   error_class=type(e).__name__, error=_one_line(e))
        row["wall_s"] = time.perf_counter() - t0
    return row


def _row(point: Point, columns: Mapping[str, Any] | None) -> dict[str, Any]:
    return {"point": point.id, "values": dict(point.values if columns is None else columns),
            "status": None, "error_class": None, "error": None,
            **{k: None for k in METRICS}, "wall_s": None}


def _metrics(r) -> dict[str, Any]:
    if r.n_pairs == 0:
        return {"total_normal_force": 0.0, "peak_pressure": None, "stick_extent": None,
                "total_tangential_force": 0.0, "pivots": int(r.pivots.sum())}
    return {
        "total_normal_force": finite_or_none(float(r.total_normal_force[-1])),
        "peak_pressure": finite_or_none(r.peak_pressure),
        "stick_extent": finite_or_none(r.stick_extent()),
        "total_tangential_force": finite_or_none(float(abs(r.S_T[-1]).sum())),
        "pivots": int(r.pivots.sum()),
    }


def _one_line(e: BaseException) -> str:
    return " ".join(str(e).split()) or type(e).__name__


# --------------------------------------------------------------------------
# the sweep
# --------------------------------------------------------------------------
@dataclass
class SweepRun:
    """What :func:`run_sweep` did: the rows (in point order), the ids of the points
    submitted as tasks and of those resumed from complete folders, the wall time."""

    sweep: Sweep
    out: Path
    rows: list[dict[str, Any]]
    submitted: list[str]
    resumed: list[str]
    wall_s: float
    workers: int | None = None

    @property
    def solved(self) -> list[dict[str, Any]]:
        return [r for r in self.rows if r["status"] == "solved"]

    @property
    def failed(self) -> list[dict[str, Any]]:
        return [r for r in self.rows if r["status"] != "solved"]


def run_sweep(sweep: Sweep | str | Path, out: str | Path, *, client: Any = None,
              scheduler: str | None = None, workers: int | None = None, resume: bool = False,
              progress: bool | None = None, figures: bool | None = None,
              fields: bool | None = None, retries: int = 2) -> SweepRun:
    """Run every point of ``sweep`` as a dask task and write ``out/sweep.csv``,
    ``out/sweep.json`` and ``out/points/<id>/``.

    Where the tasks run: ``client`` (a ``dask.distributed.Client``), else the
    scheduler at ``scheduler`` (its workers must see ``out`` at the same path),
    else a new ``LocalCluster`` of ``workers`` processes (default one per core)
    with one thread each. ``resume``: points whose folder is complete (and was
    made from the same base scene and values) are not run again; their rows are
    read back. ``figures``/``fields`` override the sweep file's and the scene's
    switches. ``retries``: how often dask re-runs a task whose worker was lost.
    ``progress``: a tqdm bar (None: on a TTY). Holds the lock of ``out``
    (:class:`~thermocontact.files.output_lock`): a second sweep into it raises
    :class:`~thermocontact.errors.OutputBusyError`."""
    sw = sweep if isinstance(sweep, Sweep) else load_sweep(sweep)
    out = Path(out)
    with output_lock(out):
        return _run_sweep(sw, out, client, scheduler, workers, resume, progress, figures, fields,
                          retries)


def _run_sweep(sw: Sweep, out: Path, client: Any, scheduler: str | None, workers: int | None,
               resume: bool, progress: bool | None, figures: bool | None, fields: bool | None,
               retries: int) -> SweepRun:
    pdir = out / "points"
    pdir.mkdir(parents=True, exist_ok=True)
    _clean_leftovers(pdir)
    figures = sw.figures if figures is None else figures
    fields = sw.fields if fields is None else fields
    fp = sw.fingerprint
    t0 = time.perf_counter()

    rows: dict[str, dict[str, Any]] = {}
    todo: list[Point] = []
    for p in sw.points:
        done = _read_complete(pdir / p.id, p, fp) if resume else None
        if done is not None:
            done["values"] = sw.columns(p)
            rows[p.id] = done
        else:
            todo.append(p)
    resumed = [p.id for p in sw.points if p.id in rows]

    n_workers = None
    if todo:
        with _client(client, scheduler, workers) as c:
            n_workers = _n_workers(c)
            rows.update(_submit_all(c, sw, todo, pdir, figures, fields, fp, retries, progress))
        _clean_leftovers(pdir)  # e.g. the half-written folder of a task whose worker died
    ordered = [rows[p.id] for p in sw.points]
    wall = time.perf_counter() - t0
    write_tables(sw, ordered, out, meta={"wall_s": wall, "workers": n_workers,
                                         "submitted": len(todo), "resumed": len(resumed)})
    return SweepRun(sw, out, ordered, [p.id for p in todo], resumed, wall, n_workers)


def _submit_all(c, sw: Sweep, todo: list[Point], pdir: Path, figures, fields, fp: str,
                retries: int, progress: bool | None) -> dict[str, dict[str, Any]]:
    from dask.distributed import as_completed

    run_id = uuid.uuid4().hex[:8]
    futs = {}
    for p in todo:
        f = c.submit(run_point, sw.scene, p, str(pdir.resolve()), figures=figures, fields=fields,
                     columns=sw.columns(p), fingerprint=fp, retries=retries, pure=False,
                     key=f"tc-point-{p.id}-{run_id}")
        futs[f] = p
    rows = {}
    bar = _bar(len(todo), progress, sw.name)
    try:
        for f in as_completed(futs):
            p = futs[f]
            try:
                row = f.result()
            except Exception as e:  # noqa: BLE001 - e.g. KilledWorker after the retries
                row = _row(p, sw.columns(p))
                row.update(status="failed", error_class=type(e).__name__, error=_one_line(e))
            rows[p.id] = row
            if bar is not None:
                bar.update(1)
                if row["status"] != "solved":
                    bar.set_postfix_str(f"{sum(r['status'] != 'solved' for r in rows.values())} failed")
    except BaseException:
        for f in futs:
            f.cancel()
        raise
    finally:
        if bar is not None:
            bar.close()
    return rows


def _bar(total: int, progress: bool | None, name: str):
    if progress is False or (progress is None and not sys.stderr.isatty()):
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=name, unit="point", file=sys.stderr, leave=False,
                delay=0.0 if progress else 1.0)


@contextmanager
def _client(client: Any, scheduler: str | None, workers: int | None) -> Iterator[Any]:
    if client is not None:
        yield client
        return
    from dask.distributed import Client, LocalCluster

    if scheduler is not None:
        with Client(scheduler, timeout="10s") as c:
            yield c
        return
    n = workers or os.cpu_count() or 1
    if n < 1:
        raise ValueError(f"workers must be >= 1, got {n}")
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                      dashboard_address=":0", silence_logs=logging.ERROR) as cl, \
            Client(cl) as c:
        yield c


def _n_workers(c: Any) -> int | None:
    try:
        return len(c.scheduler_info().get("workers", {}))
    except Exception:  # noqa: BLE001 - informational only
        return None


def _read_complete(folder: Path, p: Point, fingerprint: str) -> dict[str, Any] | None:
    """The row of a complete point folder made from the same base and values, else None."""
    f = folder / POINT_FILE
    try:
        rec = json.loads(f.read_text())
    except (OSError, ValueError):
        return None
    if (not isinstance(rec, dict) or rec.get("status") != "solved"
            or rec.get("fingerprint") != fingerprint
            or _canon(rec.get("applied")) != _canon(p.values)
            or not (folder / str(rec.get("mu_folder"))).is_dir()):
        return None
    row = _row(p, None)
    row.update({k: rec.get(k) for k in (*row, "mu_folder") if k in rec})
    row["point"] = p.id
    return row


def _clean_leftovers(pdir: Path) -> None:
    """Settle the temporary folders of interrupted point writes (``.<id>.tmp-<pid>``,
    ``.<id>.old-<pid>``): no task is running (the sweep holds the folder's lock),
    so each is a leftover; a point folder moved aside is restored, files the tool
    did not write are kept (:func:`thermocontact.files.settle_leftover`)."""
    for q in sorted(pdir.glob(".*"), key=lambda q: ".old-" not in q.name):
        m = re.fullmatch(r"\.(.+)\.(tmp|old)-\d+", q.name)
        if m and q.is_dir():
            try:
                settle_leftover(q, pdir / m.group(1))
            except OSError:
                shutil.rmtree(q, ignore_errors=True)


# --------------------------------------------------------------------------
# tables
# --------------------------------------------------------------------------
def write_tables(sw: Sweep, rows: Sequence[Mapping[str, Any]], out: str | Path, *,
                 meta: Mapping[str, Any] | None = None) -> tuple[Path, Path]:
    """``out/sweep.csv`` and ``out/sweep.json``, each written atomically."""
    out = Path(out)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(("point", *sw.keys, *CSV_FIXED))
    for r in rows:
        w.writerow([r["point"], *(_cell(r["values"].get(k)) for k in sw.keys),
                    *(_cell(r.get(k)) for k in CSV_FIXED)])
    doc = {"format": FORMAT, "version": 1, "thermocontact": __version__,
           "sweep": sw.definition(), "run": dict(meta or {}),
           "columns": ["point", *sw.keys, *CSV_FIXED], "rows": [dict(r) for r in rows]}
    return (_atomic_write(out / "sweep.csv", buf.getvalue()),
            _atomic_write(out / "sweep.json", json.dumps(doc, indent=1, default=_json) + "\n"))


def _atomic_write(path: Path, text: str) -> Path:
    return atomic_file(path, lambda tmp: tmp.write_text(text))


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ""
    if isinstance(v, (int, str)):
        return str(v)
    return json.dumps(v, default=_json)


# --------------------------------------------------------------------------
# small helpers
# --------------------------------------------------------------------------
def _text(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (int, str)):
        return str(v)
    return json.dumps(v, separators=(",", ":"), default=_json)


def _canon(v: Any) -> str:
    return json.dumps(v, sort_keys=True, default=_json)


def _hash(v: Any) -> str:
    return hashlib.sha1(_canon(v).encode()).hexdigest()[:8]


def _json(x: Any) -> Any:
    try:
        import numpy as np

        if isinstance(x, np.generic):
            return x.item()
        if isinstance(x, np.ndarray):
            return x.tolist()
    except ImportError:  # pragma: no cover
        pass
    if isinstance(x, Path):
        return str(x)
    raise TypeError(f"cannot store {type(x).__name__} in json")
