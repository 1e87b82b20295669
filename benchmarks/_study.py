"""Helpers shared by the methods study (benchmarks/accuracy_speed.py, benchmarks/stability.py).

Scenes at a refinement level, one timed run of a method, the accuracy measures
against a reference, and the wait for a quiet machine before timing.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import ROOT, build_processes  # noqa: E402

import thermocontact as tc  # noqa: E402
from thermocontact import _core, catalogue  # noqa: E402
from thermocontact.build import build_problem  # noqa: E402
from thermocontact.results import Results  # noqa: E402

SCENES = catalogue.SCENES
METHODS = ("lemke", "staggered", "penalty")
ELEMENTS = ("Q8", "Q4")
#: stages reported by Problem.solve's ``timings``, in pipeline order
STAGES = ("assembly", "factorization", "condensation", "lcp_build", "lcp", "recovery")
#: p(x) is compared on this many points over the contact span
GRID_POINTS = 200
#: the interior L2 measure leaves out the last 20 % of the span (the singular contact edge)
INTERIOR = 0.8


def scene(example: str, r: int = 1, element: str = "Q8", mu: float = 0.3,
          increments: int = 10, method: str = "lemke") -> tc.Scene:
    """Example 1 or 2 refined uniformly by r (:func:`thermocontact.catalogue.example`),
    one friction case ``mu``."""
    return catalogue.example(example, r, element, {"contact.friction.mu": [mu],
                                                   "load.increments": increments,
                                                   "solver.method": method})


#: the Barber block as a core Problem (thermocontact.catalogue)
barber_block = catalogue.barber_block_problem


def mesh_size(built) -> dict[str, int]:
    nodes = sum(b.mesh.n_nodes for b in built.bodies)
    return {"elements": sum(b.mesh.n_elements for b in built.bodies), "nodes": nodes,
            "dofs": 3 * nodes, "pairs": built.n_pairs}


@dataclass
class Run:
    """One build + setup + solve. ``error`` is the exception class name when it failed."""

    ok: bool
    error: str | None = None
    message: str | None = None
    wall: float = 0.0                  # build + setup + solve, s
    build_s: float = 0.0               # Python: meshes, bodies, pairs
    stages: dict[str, float] = field(default_factory=dict)
    data: dict[str, Any] | None = None
    size: dict[str, int] = field(default_factory=dict)


def timed_run(sc: tc.Scene, options: dict[str, Any] | None = None) -> Run:
    """Build, set up and solve ``sc`` (its single friction case) from scratch."""
    mu = sc.contact.friction.mu[0]
    opts = sc.solver.options()
    opts.update(options or {})
    t0 = time.perf_counter()
    built = build_problem(sc)
    t1 = time.perf_counter()
    setup = built.problem.setup()
    try:
        data = built.problem.solve(mu, sc.load.increments, opts)
    except _core.SolverError as e:
        t2 = time.perf_counter()
        st = {k: float(v) for k, v in setup.items() if isinstance(v, float)}
        return Run(False, type(e).__name__, str(e), t2 - t0, t1 - t0, st, None, mesh_size(built))
    t2 = time.perf_counter()
    stages = {k: float(data["timings"].get(k, 0.0)) for k in STAGES}
    return Run(True, None, None, t2 - t0, t1 - t0, stages, data, mesh_size(built))


def best_of(sc: tc.Scene, repeat: int, options: dict[str, Any] | None = None) -> Run:
    """The fastest of ``repeat`` runs (all runs give the same numbers; only times vary)."""
    best = None
    for _ in range(max(1, repeat)):
        r = timed_run(sc, options)
        if best is None or r.wall < best.wall:
            best = r
        if not r.ok:
            break
    return best


# ------------------------------------------------------------------ accuracy
def results_of(data: dict[str, Any], name: str = "case") -> Results:
    return Results(data, name, {})


def pressure_on_grid(data: dict[str, Any], x0: float, x1: float, n: int = GRID_POINTS) -> np.ndarray:
    """Final-increment contact pressure p(x), interpolated linearly onto n points over [x0, x1]."""
    x = np.asarray(data["pair_x"], float)
    p = np.asarray(data["pressure"], float)[-1]
    o = np.argsort(x, kind="stable")
    return np.interp(np.linspace(x0, x1, n), x[o], p[o])


def measures(data: dict[str, Any]) -> dict[str, float | None]:
    r = results_of(data)
    return {"force": float(r.total_normal_force[-1]), "peak": r.peak_pressure,
            "stick": r.stick_extent(), "tangential": float(r.S_T[-1].sum())}


def errors(data: dict[str, Any], ref: dict[str, Any]) -> dict[str, float | None]:
    """Errors against the reference solution (final increment):
    force, peak: relative; l2: ||p - p_ref|| / ||p_ref|| on the common grid;
    l2_interior: the same over the first 80 % of the span (away from the contact's end);
    stick: |extent - extent_ref| in mm (a missing stick zone counts as extent 0)."""
    a, b = measures(data), measures(ref)
    x = np.asarray(ref["pair_x"], float)
    x0, x1 = float(x.min()), float(x.max())
    pa, pb = pressure_on_grid(data, x0, x1), pressure_on_grid(ref, x0, x1)
    xi = x0 + INTERIOR * (x1 - x0)
    qa, qb = pressure_on_grid(data, x0, xi), pressure_on_grid(ref, x0, xi)
    return {
        "force": abs(a["force"] - b["force"]) / abs(b["force"]),
        "peak": abs(a["peak"] - b["peak"]) / abs(b["peak"]),
        "l2": float(np.linalg.norm(pa - pb) / np.linalg.norm(pb)),
        "l2_interior": float(np.linalg.norm(qa - qb) / np.linalg.norm(qb)),
        "stick": abs((a["stick"] or 0.0) - (b["stick"] or 0.0)),
    }


# ------------------------------------------------------------------ machine
def other_jobs() -> list[str]:
    """Other heavy jobs: build tools, or other benchmark scripts (``benchmarks/`` in the
    command line, as in ``pgrep -fa "cargo|rustc|maturin|benchmarks/"``), not us."""
    me = {str(os.getpid()), str(os.getppid())}
    out = list(build_processes())
    r = subprocess.run(["pgrep", "-f", "benchmarks/"], capture_output=True, text=True)
    for p in r.stdout.split():
        if p in me or p in out:
            continue
        try:
            argv = Path(f"/proc/{p}/cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        cmd = " ".join(a.decode(errors="replace") for a in argv if a)
        # pgrep's own shell wrappers and our parents are not jobs
        if "pgrep" in cmd or not cmd:
            continue
        if any(Path(a.decode(errors="replace")).name in ("python", "python3") or
               a.decode(errors="replace").endswith(".py") for a in argv[:2] if a):
            out.append(p)
    return sorted(set(out))


def wait_quiet(max_wait: float = 600.0, poll: float = 10.0, log=print) -> dict[str, Any]:
    """Wait (up to ``max_wait`` s) until no other heavy job runs; returns what was seen."""
    t0 = time.perf_counter()
    first = other_jobs()
    seen = set(first)
    if first:
        log(f"  waiting for other jobs to finish before timing: {', '.join(first)}")
    jobs = first
    cmds = {p: _cmdline(p) for p in first}
    while jobs and time.perf_counter() - t0 < max_wait:
        time.sleep(poll)
        jobs = other_jobs()
        seen.update(jobs)
        cmds.update({p: _cmdline(p) for p in jobs if p not in cmds})
    waited = time.perf_counter() - t0
    if jobs:
        log(f"  other jobs still running after {waited:.0f} s: timing anyway ({', '.join(jobs)})")
    return {"waited_s": round(waited, 1), "busy_at_start": first, "still_busy": jobs,
            "commands": {p: cmds.get(p, "(ended)") for p in sorted(seen)}}


def _cmdline(pid: str) -> str:
    try:
        argv = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
        return " ".join(a.decode(errors="replace") for a in argv if a)[:160]
    except OSError:
        return "(ended)"


def rel(p: Path, start: Path) -> str:
    return os.path.relpath(p, start)


__all__ = ["ROOT", "SCENES", "METHODS", "ELEMENTS", "STAGES", "scene", "barber_block", "Run",
           "timed_run", "best_of", "measures", "errors", "pressure_on_grid", "wait_quiet",
           "other_jobs", "mesh_size", "rel"]
