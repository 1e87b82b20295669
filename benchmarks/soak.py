"""Soak test: random scenes end to end.

    python benchmarks/soak.py [--n 1000] [--seed S]     # the full soak, writes the reports
    python benchmarks/soak.py --case SEED                # re-run one case, print everything

Case ``i`` of a run uses the seed ``S + i``; every scene is a pure function of
its seed (:func:`make_scene`). Each scene goes through ``Scene.from_dict`` and
``run_scene`` and then either

* solves, and every result satisfies the contact invariants of
  :mod:`thermocontact.checks` (LCP residual, Coulomb, stick / slip / open
  consistency, thermal continuity, equilibrium of every body, finite fields); or
* raises a typed error: a *subclass* of ThermocontactError (SceneError, one
  of the core's InputError/SolverError subclasses).

Anything else is a defect: a residual or invariant violation, an untyped
exception, the base ThermocontactError (the bindings' "internal error" of a
caught Rust panic) or a crash of the process. Scenes run in a worker process
that is replaced when it dies, so a crash is counted (with its seed) instead of
ending the soak.

Rewrites the generated parts of docs/robustness.md (the prose stays) and writes
benchmarks/results/soak.json (the full run only; ``--no-write`` skips them).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
import traceback
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import cpu_model, mem_total_gb, update_doc  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
DOC = ROOT / "docs" / "robustness.md"



# --------------------------------------------------------------------------
# random scenes
# --------------------------------------------------------------------------
def _logu(rng, lo: float, hi: float) -> float:
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def _material(rng) -> dict:
    return {"E": round(_logu(rng, 1e3, 4e5), 1), "nu": round(float(rng.uniform(0.0, 0.45)), 3),
            "k": round(_logu(rng, 0.01, 0.4), 4), "alpha": float(f"{rng.uniform(1e-6, 3e-5):.3g}")}


def _thermal_law(rng) -> dict:
    """A conductance law of the scene format (docs/scene_format.md)."""
    kind = str(rng.choice(["constant", "power", "table"]))
    if kind == "constant":
        law: dict[str, Any] = {"h": float(f"{_logu(rng, 1e-5, 1e-1):.3g}")}
    elif kind == "power":
        law = {"h0": float(f"{_logu(rng, 1e-4, 1e-1):.3g}"), "p0": float(f"{_logu(rng, 1.0, 100.0):.3g}"),
               "m": round(float(rng.uniform(0.5, 1.5)), 2)}
    else:
        p1 = float(f"{_logu(rng, 1.0, 100.0):.3g}")
        law = {"table": [[0.0, 0.0], [p1, float(f"{_logu(rng, 1e-4, 1e-1):.3g}")],
                         [10 * p1, float(f"{_logu(rng, 1e-3, 1.0):.3g}")]]}
    if rng.random() < 0.3:
        law["gap"] = {"k_gas": 2.6e-5, "g0": float(f"{_logu(rng, 1e-4, 1e-2):.3g}")}
    return law


def make_scene(seed: int) -> tuple[dict, dict]:
    """A random scene dict and what the checks need to know about it.

    Body ``upper`` ([x0, x0 + W] x [gap, gap + H], W, H in 1-50 mm, nx, ny in 1-12,
    Q8 or Q4; 6% of the scenes refined to 60-250 elements along x, up to 500 pairs)
    rests above y = 0 on a rigid plane, a rigid cylinder, or a second body
    ``lower`` (same element size, possibly wider). It is pushed down by a
    prescribed displacement of its top, or by a pressure with ``ty`` (or all three
    rigid motions) declared free. mu in [0, 1], 15% of the time in [1, 5]. Thermal
    scenes heat the top of ``upper``; a second body has its own bottom temperature
    (0-200 degC, so heat may flow either way); a few add convection or a
    tangential traction; 35% of thermal pair sets carry a conductance law
    (constant, power law, table, optionally a gap conductance)."""
    rng = np.random.default_rng(seed)
    kind = str(rng.choice(["Q8", "Q4"]))
    W, H = _logu(rng, 1.0, 50.0), _logu(rng, 1.0, 50.0)
    nx, ny = int(rng.integers(1, 13)), int(rng.integers(1, 13))
    gap = 0.0 if rng.random() < 0.2 else float(rng.uniform(0.0, 0.05))
    mode = str(rng.choice(["disp", "pressure", "free"], p=[0.5, 0.35, 0.15]))
    thermal = bool(rng.random() < 0.5)
    counter = str(rng.choice(["plane", "body", "cylinder"], p=[0.45, 0.45, 0.10]))
    n_mu = 1 if rng.random() < 0.8 else 2
    mus = sorted({0.0 if rng.random() < 0.15 else round(float(rng.uniform(0.0, 1.0)), 3)
                  for _ in range(n_mu)})
    increments = int(rng.integers(1, 21))
    x0 = round(float(rng.uniform(-5.0, 5.0)), 3)
    override_gap = bool(rng.random() < 0.15)
    y0 = 0.0 if override_gap else gap
    # the families added to the first soak draw from their own stream, so the
    # first soak's scenes stay what they were where none of them applies
    extra = np.random.default_rng([seed, 1])
    refined = bool(extra.random() < 0.06)
    if refined:  # at most 2 nx + 1 pairs: 121-499
        nx = int(extra.integers(60, 250))
        ny = int(extra.integers(2, 5))
        mode = "disp" if mode == "free" else mode
        counter = "cylinder" if counter == "cylinder" else str(extra.choice(["plane", "body"]))
    if extra.random() < 0.15:
        mus = sorted({round(float(extra.uniform(1.0, 5.0)), 3) for _ in range(n_mu)})
    law = None
    if thermal and extra.random() < 0.35:
        law = _thermal_law(extra)
    t_low = round(float(extra.uniform(0.0, 200.0)), 2) if extra.random() < 0.5 else 0.0

    materials = {"m1": _material(rng)}
    upper: dict[str, Any] = {
        "material": "m1",
        "mesh": {"type": "rectangle", "x": [x0, x0 + W], "y": [y0, y0 + H], "nx": nx, "ny": ny,
                 "element": kind},
    }
    ext: dict[str, list] = {"upper": [], "lower": []}  # (boundary, (fx, fy) per unit length, ramp)
    if mode == "disp":
        d = float(rng.uniform(0.0, 0.1))
        disp = [{"boundary": "top", "y": -d, "ramp": True}]
        if rng.random() < 0.5:
            disp[0]["x"] = 0.0
        else:
            disp.append({"boundary": "left", "x": 0.0})
        upper["displacement"] = disp
    else:
        p = _logu(rng, 0.1, 50.0)
        upper["traction"] = [{"boundary": "top", "pressure": p}]
        ext["upper"].append(("top", (0.0, -p), True))
        if mode == "pressure":
            upper["free_modes"] = ["ty"]
            upper["displacement"] = [{"boundary": "left", "x": 0.0}]
        else:
            upper["free_modes"] = ["tx", "ty", "rz"]
            if rng.random() < 0.3:  # a tangential load, sometimes above the friction capacity
                tx = float(rng.uniform(0.0, 1.5)) * max(mus) * p
                upper["traction"] = [{"boundary": "top", "tx": tx, "ty": -p}]
                ext["upper"] = [("top", (tx, -p), True)]
    t_hot = round(float(rng.uniform(20.0, 200.0)), 2)
    heat = None
    if thermal:
        heat = str(rng.choice(["temperature", "flux"], p=[0.85, 0.15]))
        if heat == "temperature":
            upper["temperature"] = [{"boundary": "top", "value": t_hot}]
        else:  # heat flux alone: the temperature is fixed only through the contact
            upper["heat_flux"] = [{"boundary": "top", "q": round(float(rng.uniform(1e-3, 0.1)), 4)}]
        if rng.random() < 0.2:
            upper["convection"] = [{"boundary": "right", "h": float(f"{_logu(rng, 1e-6, 1e-3):.3g}"),
                                    "t_inf": round(float(rng.uniform(0.0, 20.0)), 1),
                                    "ramp": False}]  # ramp's default is true: keep the soak's scenes

    d: dict[str, Any] = {"scene": {"name": f"soak-{seed}"}, "materials": materials,
                         "bodies": {"upper": upper}}
    pair: dict[str, Any] = {"body1": "upper", "boundary1": "bottom"}
    if counter == "body":
        materials["m2"] = _material(rng)
        h = W / nx
        extra = int(rng.integers(0, 7))
        kl = int(rng.integers(0, extra + 1))
        nx2 = nx + extra
        H2 = _logu(rng, 1.0, 50.0)
        kind2 = kind if rng.random() < 0.95 else ("Q4" if kind == "Q8" else "Q8")
        lower: dict[str, Any] = {
            "material": "m2",
            "mesh": {"type": "rectangle", "x": [x0 - kl * h, x0 + W + (extra - kl) * h],
                     "y": [-H2, 0.0], "nx": nx2, "ny": int(rng.integers(1, 13)), "element": kind2},
            "displacement": [{"boundary": "bottom", "x": 0.0, "y": 0.0}],
        }
        if thermal:
            lower["temperature"] = [{"boundary": "bottom", "value": t_low, "ramp": False}]
        d["bodies"]["lower"] = lower
        pair.update(body2="lower", boundary2="top")
    else:
        rigid: dict[str, Any]
        if counter == "plane":
            rigid = {"shape": "plane", "point": [0.0, 0.0], "normal": [0.0, 1.0]}
        else:
            R = _logu(rng, 5.0, 1000.0)
            rigid = {"shape": "cylinder", "center": [x0 + W * float(rng.uniform(0, 1)), -R],
                     "radius": R}
        if thermal and rng.random() < 0.85:
            rigid["temperature"] = 0.0
        d["rigid"] = {"floor": rigid}
        pair["rigid"] = "floor"
    if override_gap:
        pair["gap"] = gap
    if law is not None and (counter == "body" or d.get("rigid", {}).get("floor", {}).get("temperature") is not None):
        pair["thermal"] = law
    d["contact"] = {"pairs": [pair], "friction": {"mu": mus if len(mus) > 1 else mus[0]}}
    d["load"] = {"increments": increments}
    meta = {"seed": seed, "kind": kind, "W": W, "H": H, "nx": nx, "ny": ny, "gap": gap,
            "mode": mode, "thermal": thermal, "heat": heat, "counter": counter, "mu": mus,
            "refined": refined, "law": pair.get("thermal"),
            "increments": increments, "ext": ext,
            "size": max(W, H, d["bodies"].get("lower", {}).get("mesh", {}).get("y", [0, 0])[1]
                        - d["bodies"].get("lower", {}).get("mesh", {}).get("y", [0, 0])[0])}
    return d, meta


# --------------------------------------------------------------------------
# one case
# --------------------------------------------------------------------------
def run_case(seed: int, write_every: int = 29) -> dict:
    """Build and solve the scene of ``seed``; classify the outcome."""
    import thermocontact as tc
    from thermocontact import SceneError, ThermocontactError
    from thermocontact.build import build_problem
    from thermocontact.checks import violations

    d, meta = make_scene(seed)
    info: dict[str, Any] = {"seed": seed, "scene": _brief(meta), "thermal": meta["thermal"],
                            "mode": meta["mode"], "counter": meta["counter"],
                            "families": families(meta)}
    t0 = time.perf_counter()
    tmp = None
    try:
        try:
            scene = tc.Scene.from_dict(d, f"soak-{seed}")
            built = build_problem(scene)  # for the pair normals and body sides the checks need
            out = None
            if write_every and seed % write_every == 0:
                tmp = Path(tempfile.mkdtemp(prefix="tc-soak-"))
                out = tmp / "out"
                info["writes_output"] = True
            results = tc.run_scene(scene, out=out, progress=False, figures=False, fields=False)
        except ThermocontactError as e:
            info["seconds"] = time.perf_counter() - t0
            cls = type(e).__name__
            info["error_class"] = cls
            info["message"] = " ".join(str(e).split())[:400]
            if type(e) is ThermocontactError:
                info["outcome"] = "defect"
                info["defect"] = "base ThermocontactError (a caught panic)"
            else:
                info["outcome"] = "typed error"
                info["scene_error"] = isinstance(e, SceneError)
                if isinstance(e, tc.SolverError):
                    info["verdict"] = refusal_verdict(e)
                    if isinstance(e, tc.VerificationError):
                        info.update(second_opinion(scene, built, meta["size"]))
                    if info["verdict"] == "unproven":
                        info.update(other_methods(scene, built, meta["size"]))
                        if info.get("solved_by"):
                            info["outcome"] = "defect"
                            info["defect"] = f"refused, but {info['solved_by']} alone solves it (verified)"
                elif isinstance(e, tc.InputError) and "temperature is not determined" in str(e):
                    # no pair can conduct to the body (formulation.md §9.1): its level is
                    # undetermined whatever the statuses, so no state exists
                    info["verdict"] = "proven"
            return info
        info["seconds"] = time.perf_counter() - t0
        info["pairs"] = int(built.n_pairs)
        info["pivots"] = int(sum(int(r.pivots.sum()) for r in results))
        info["restarts"] = int(sum(int(r.restarts.sum()) for r in results))
        info["lcp_size"] = int(results[0].extra.get("lcp_size", 0)) if results else 0
        info["closed"] = int(sum(int((r.status[-1] > 0).sum()) for r in results))
        info["thermal_violations"] = int(sum(int(r.thermal_violations.sum()) for r in results))
        bad = violations(results, built, scene=scene, size=meta["size"])
        if out is not None:
            bad += _check_folders(out, [r.mu_label for r in results])
        if bad:
            info["outcome"] = "defect"
            info["defect"] = "invariant violated"
            info["violations"] = bad[:20]
        else:
            info["outcome"] = "solved"
        return info
    except Exception as e:  # noqa: BLE001 - an untyped exception is what we are looking for
        info["seconds"] = time.perf_counter() - t0
        info["outcome"] = "defect"
        info["defect"] = f"untyped exception {type(e).__name__}"
        info["error_class"] = type(e).__name__
        info["message"] = " ".join(str(e).split())[:400]
        info["traceback"] = traceback.format_exc()[-2000:]
        return info
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


def families(meta: dict) -> list[str]:
    """The soak's families a scene belongs to (a scene may be in several)."""
    f = []
    if meta["refined"]:
        f.append("refined (60-500 pairs)")
    if max(meta["mu"]) > 1.0:
        f.append("large mu (1-5)")
    if meta["thermal"] and meta["counter"] == "body":
        f.append("thermal, deformable partner")
    if meta["law"] is not None:
        f.append("conductance law")
    if meta["heat"] == "flux":
        f.append("heated by a flux only")
    return f or ["basic"]


def with_conductance(seed: int) -> tuple[dict, dict]:
    """The scene of ``seed`` with a conductance that vanishes with the pressure
    instead of perfect contact: h = h0 (p/p0), h0 = k/H (the upper body's own
    conductance per unit area through its height, so that the interface and the
    body resist about equally at p0), p0 = 1 MPa."""
    d, meta = make_scene(seed)
    k = d["materials"]["m1"]["k"]
    d["contact"]["pairs"][0]["thermal"] = {"h0": float(f"{k / meta['H']:.3g}"), "p0": 1.0, "m": 1.0}
    meta = {**meta, "law": d["contact"]["pairs"][0]["thermal"]}
    return d, meta


def conductance_rerun(cases: list[dict]) -> list[dict]:
    """Every CyclingError of a perfect-contact thermal scene, solved again with the
    pressure-dependent conductance of :func:`with_conductance`."""
    import thermocontact as tc
    from thermocontact.build import build_problem
    from thermocontact.checks import violations

    rows = []
    for c in cases:
        if c.get("error_class") != "CyclingError" or "conductance law" in c.get("families", []):
            continue
        d, meta = with_conductance(c["seed"])
        row = {"seed": c["seed"], "verdict_perfect": c.get("verdict"), "law": meta["law"]}
        t0 = time.perf_counter()
        try:
            sc = tc.Scene.from_dict(d, f"soak-{c['seed']}-h")
            built = build_problem(sc)
            rs = tc.run_scene(sc, progress=False, figures=False, fields=False)
            bad = violations(rs, built, scene=sc, size=meta["size"])
            row["outcome"] = "solved" if not bad else "invariant violated"
            if bad:
                row["violations"] = bad[:3]
        except tc.ThermocontactError as e:
            row["outcome"] = type(e).__name__
            row["message"] = " ".join(str(e).split())[:300]
        row["seconds"] = time.perf_counter() - t0
        rows.append(row)
    return rows


def rerun_table(rows: list[dict]) -> list[str]:
    if not rows:
        return ["No CyclingError in perfect-contact scenes."]
    by = Counter((r["verdict_perfect"], r["outcome"]) for r in rows)
    L = ["| perfect contact: CyclingError | scenes | solved with h = h0 (p/p0) | still refused (class) |",
         "|---|---:|---:|---|"]
    for v in ("proven", "unproven"):
        sub = [r for r in rows if r["verdict_perfect"] == v]
        if not sub:
            continue
        ref = Counter(r["outcome"] for r in sub if r["outcome"] != "solved")
        L.append(f"| {v} (no state with perfect contact{'' if v == 'proven' else ' not shown'}) | {len(sub)} | "
                 f"{sum(r['outcome'] == 'solved' for r in sub)} | "
                 + (", ".join(f"{k} {n}" for k, n in ref.items()) or "none") + " |")
    return L


def refusal_verdict(e) -> str:
    """``proven`` when the error carries a proof that no state exists (the status
    enumeration, or a load on free rigid-body modes above the friction capacity),
    else ``unproven``."""
    import thermocontact as tc

    msg = str(e)
    if isinstance(e, tc.NoEquilibrium) or re.search(r"(^|[^n])proven: ", msg):
        return "proven"
    return "unproven"


#: the methods tried alone on an unproven refusal (solver.fallback = false)
ALONE = ("lemke", "staggered", "active_set", "penalty")


def other_methods(scene, built, size: float) -> dict:
    """After an unproven refusal: each method alone. A verified state that meets
    every invariant of :mod:`thermocontact.checks` means the default refused a
    solvable scene (a defect); the penalty method's state, approximate by
    construction, is judged by the core's own penalty verification."""
    import thermocontact as tc
    from thermocontact.checks import violations

    tried = {}
    for m in ALONE:
        try:
            sc = scene.with_values({"solver.method": m, "solver.fallback": False})
            rs = tc.run_scene(sc, progress=False, figures=False, fields=False)
        except tc.ThermocontactError as e:
            tried[m] = type(e).__name__
            continue
        if m != "penalty":
            bad = violations(rs, built, scene=sc, size=size)
            if bad:
                tried[m] = "invariant violated: " + bad[0][:200]
                continue
        tried[m] = "solved"
        return {"alone": tried, "solved_by": m}
    return {"alone": tried, "solved_by": None}


def second_opinion(scene, built, size: float) -> dict:
    """After a VerificationError: solve again accepting any residual and check
    the physics of what the solver had found. If every invariant holds, the
    core rejected a valid solution (a false alarm of its verification)."""
    import thermocontact as tc
    from thermocontact.checks import violations

    try:
        sc = scene.with_values({"solver.verify_tol": 1e300})
        rs = tc.run_scene(sc, progress=False, figures=False, fields=False)
    except tc.ThermocontactError as e:
        return {"false_alarm": False, "second_opinion": f"{type(e).__name__}: {e}"[:300]}
    bad = violations(rs, built, scene=sc, size=size, residual=False, friction_direction=False)
    worst = max(float(r.residual.max()) for r in rs)
    if bad:
        return {"false_alarm": False, "second_opinion": f"residual {worst:.3e}; " + bad[0][:300]}
    return {"false_alarm": True,
            "second_opinion": f"the rejected solution (residual {worst:.3e}) satisfies every check"}


def _check_folders(out: Path, labels: list[str]) -> list[str]:
    bad = []
    names = sorted(p.name for p in out.iterdir())
    want = sorted(f"mu_{lab}" for lab in labels)
    if names != want:
        bad.append(f"output folder holds {names}, expected {want}")
    for lab in labels:
        if not (out / f"mu_{lab}" / "contact.csv").exists():
            bad.append(f"mu_{lab}/contact.csv missing")
    return bad


def _brief(m: dict) -> str:
    ext = ""
    if m["counter"] == "body":
        ext = " on a second body"
    elif m["counter"] == "plane":
        ext = " on a rigid plane"
    else:
        ext = " on a rigid cylinder"
    law = ""
    if m["law"] is not None:
        law = ", " + ", ".join(f"{k} {v}" for k, v in m["law"].items())
    return (f"{m['kind']} {m['nx']}x{m['ny']} {m['W']:.3g}x{m['H']:.3g} mm{ext}, {m['mode']}, "
            f"gap {m['gap']:.3g}, mu {m['mu']}, {m['increments']} increments"
            + (f", thermal ({m['heat']}{law})" if m["thermal"] else ""))


# --------------------------------------------------------------------------
# the soak: a worker process that is replaced when it dies
# --------------------------------------------------------------------------
def _worker(conn) -> None:
    run_case(0, write_every=0)  # warm-up (imports, thread pools): not timed as a case
    while True:
        seed = conn.recv()
        if seed is None:
            return
        conn.send(run_case(seed))


def soak(seeds: list[int], progress=None, timeout: float = 600.0) -> list[dict]:
    """Run every seed in a child process; a child that dies is a 'crash' defect."""
    import multiprocessing as mp

    ctx = mp.get_context("spawn")  # the parent never loads the core: no fork after threads
    out: list[dict] = []
    proc = conn = None

    def start():
        a, b = ctx.Pipe()
        p = ctx.Process(target=_worker, args=(b,), daemon=True)
        p.start()
        return p, a

    try:
        for i, seed in enumerate(seeds):
            if proc is None or not proc.is_alive():
                proc, conn = start()
            t0 = time.perf_counter()
            conn.send(seed)
            if conn.poll(timeout):
                try:
                    res = conn.recv()
                except (EOFError, OSError):
                    res = None
            else:
                res = {"outcome": "defect", "defect": f"timeout after {timeout:g} s"}
                proc.kill()
                proc = None
            if res is None:
                proc.join(5)
                code = proc.exitcode if proc is not None else None
                res = {"outcome": "defect", "defect": f"crash (worker exit code {code})"}
                proc = None
            res.setdefault("seed", seed)
            res.setdefault("seconds", time.perf_counter() - t0)
            if "scene" not in res:
                res["scene"] = _brief(make_scene(seed)[1])
            out.append(res)
            if progress:
                progress(i, res)
    finally:
        if proc is not None and proc.is_alive():
            try:
                conn.send(None)
                proc.join(10)
            except OSError:
                proc.kill()
    return out


def summarize(cases: list[dict]) -> dict:
    outcomes = Counter(c["outcome"] for c in cases)
    errors = Counter(c["error_class"] for c in cases if c["outcome"] == "typed error")
    defects = [c for c in cases if c["outcome"] == "defect"]
    false_alarms = [c for c in cases if c.get("false_alarm")]
    slow = sorted(cases, key=lambda c: -c.get("seconds", 0.0))[:10]
    verdicts = Counter((c["error_class"], c["verdict"]) for c in cases if c.get("verdict"))
    fam: dict[str, Counter] = {}
    for c in cases:
        for f in c.get("families", ["basic"]):
            fam.setdefault(f, Counter())[c["outcome"] if not c.get("verdict") else c["verdict"]] += 1
    return {"n": len(cases), "outcomes": dict(outcomes), "typed_errors": dict(errors),
            "verdicts": {f"{k[0]}|{k[1]}": v for k, v in verdicts.items()},
            "unproven": [c for c in cases if c.get("verdict") == "unproven"],
            "families": {k: dict(v) for k, v in fam.items()},
            "defects": defects, "false_alarms": false_alarms, "slowest": slow,
            "total_seconds": sum(c.get("seconds", 0.0) for c in cases)}


# --------------------------------------------------------------------------
def _machine() -> dict:
    cpu = cpu_model()
    mt = mem_total_gb()
    mem = round(mt, 1) if mt else None
    try:
        git = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                             capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain",
                                "--untracked-files=no"], capture_output=True, text=True,
                               timeout=10).stdout.strip()
        git = git + (" + uncommitted changes" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        git = "unknown"
    return {"cpu": cpu, "cores": os.cpu_count(), "memory_gb": mem,
            "date": _dt.datetime.now().astimezone().isoformat(timespec="seconds"),
            "python": platform.python_version(), "platform": platform.platform(), "git": git}


def generated(summary: dict, args, machine: dict) -> dict[str, str]:
    """The generated parts of docs/robustness.md (the prose around them is the doc's)."""
    from thermocontact.checks import Tolerances

    tol = Tolerances()
    n = summary["n"]
    cases = summary.get("all", [])
    fa = summary.get("false_alarms", [])
    return {
        "command": f"```\npython benchmarks/soak.py --n {args.n} --seed {args.seed}\n```",
        "run": "\n".join([
            f"- machine: {machine['cpu']}, {machine['cores']} cores, {machine['memory_gb']} GB RAM; "
            f"python {machine['python']} on {machine['platform']}",
            f"- date: {machine['date']}; git {machine['git']}",
            f"- {n} scenes, {summary['total_seconds']:.1f} s in all (case i uses the seed "
            f"{args.seed} + i; `python benchmarks/soak.py --case SEED` re-runs one and prints it)"]),
        "tol_residual": f"{tol.residual:g}", "tol_coulomb": f"{tol.coulomb:g}",
        "tol_length": f"{tol.length:g}", "tol_temperature": f"{tol.temperature:g}",
        "tol_force": f"{tol.force:g}",
        "outcomes": "\n".join(outcome_table(summary["outcomes"])),
        "typed_errors": "\n".join(typed_error_table(summary["typed_errors"], cases)),
        "defects": "\n".join(defect_list(summary["defects"])),
        "false_alarms": str(len(fa)),
        "verification_errors": str(summary["typed_errors"].get("VerificationError", 0)),
        "false_alarm_seeds": (", ".join(str(c["seed"]) for c in fa[:40]) + (" ..." if len(fa) > 40 else "")
                              if fa else "none"),
        "ray_terminations": str(summary["typed_errors"].get("LcpRayTermination", 0)),
        "examples": "\n".join(example_list(cases)),
        "refusals": "\n".join(refusal_table(summary["verdicts"])),
        "unproven_count": str(len(summary["unproven"])),
        "unproven_share": f"{100.0 * len(summary['unproven']) / max(n, 1):.1f}%",
        "unproven_list": "\n".join(unproven_list(summary["unproven"])),
        "families": "\n".join(family_table(summary["families"])),
        "conductance_rerun": "\n".join(rerun_table(summary.get("conductance_rerun", []))),
        "slowest": "\n".join(slowest_table(summary["slowest"])),
    }


def refusal_table(verdicts: dict) -> list[str]:
    classes = sorted({k.split("|")[0] for k in verdicts})
    L = ["| class | proven (no state exists) | unproven |", "|---|---:|---:|"]
    for c in classes:
        L.append(f"| `{c}` | {verdicts.get(c + '|proven', 0)} | {verdicts.get(c + '|unproven', 0)} |")
    return L


def unproven_list(cases: list[dict]) -> list[str]:
    if not cases:
        return ["None."]
    L = []
    for c in cases[:30]:
        alone = c.get("alone")
        tried = ("; alone: " + ", ".join(f"{m} {o}" for m, o in alone.items())) if alone else ""
        L.append(f"- seed {c['seed']} ({c['scene']}): `{c['error_class']}`{tried}; "
                 f"{c.get('message', '')[:240]}")
    if len(cases) > 30:
        L.append(f"- ... and {len(cases) - 30} more (benchmarks/results/soak.json)")
    return L


def family_table(fam: dict) -> list[str]:
    cols = ["solved", "typed error", "proven", "unproven", "defect"]
    L = ["| family | scenes | " + " | ".join(cols) + " |", "|---|---:|" + "---:|" * len(cols)]
    for f in sorted(fam, key=lambda k: (k != "basic", k)):
        v = fam[f]
        L.append(f"| {f} | {sum(v.values())} | " + " | ".join(str(v.get(c, 0)) for c in cols) + " |")
    return L


def outcome_table(outcomes: dict) -> list[str]:
    return ["| outcome | scenes |", "|---|---:|"] + [
        f"| {k} | {outcomes.get(k, 0)} |" for k in ("solved", "typed error", "defect")]


def typed_error_table(typed: dict, cases: list[dict]) -> list[str]:
    lines = ["| class | scenes | thermal | not thermal | false alarms |", "|---|---:|---:|---:|---:|"]
    for k, v in sorted(typed.items(), key=lambda kv: -kv[1]):
        cs = [c for c in cases if c["outcome"] == "typed error" and c["error_class"] == k]
        th = sum(1 for c in cs if c.get("thermal"))
        fa = sum(1 for c in cs if c.get("false_alarm"))
        lines.append(f"| `{k}` | {v} | {th} | {v - th} | {fa if k == 'VerificationError' else '-'} |")
    if not typed:
        lines.append("| - | 0 | | | |")
    return lines


def defect_list(defects: list[dict]) -> list[str]:
    if not defects:
        return ["None: no crash, no untyped exception, no caught panic, no violated check."]
    lines = []
    for c in defects:
        lines.append(f"- seed {c['seed']} ({c.get('scene', '')}): {c.get('defect')}"
                     + (f": `{c['error_class']}: {c.get('message', '')}`" if "error_class" in c else ""))
        lines += [f"  - {v}" for v in c.get("violations", [])[:5]]
    return lines


def example_list(cases: list[dict]) -> list[str]:
    """One scene per typed error class, the first of the run."""
    lines, seen = [], set()
    for c in cases:
        if c["outcome"] != "typed error" or c["error_class"] in seen:
            continue
        seen.add(c["error_class"])
        lines.append(f"- `{c['error_class']}` (seed {c['seed']}, {c['scene']}): {c['message']}")
    return lines


def slowest_table(slowest: list[dict]) -> list[str]:
    lines = ["| seed | scene | outcome | seconds | pairs | LCP size | pivots |",
             "|---:|---|---|---:|---:|---:|---:|"]
    for c in slowest:
        out = c["outcome"] + (f" ({c['error_class']})" if c["outcome"] != "solved" and "error_class" in c else "")
        out += ", output folders written" if c.get("writes_output") else ""
        lines.append(f"| {c['seed']} | {c.get('scene', '')} | {out} | "
                     f"{c.get('seconds', 0.0):.3f} | {c.get('pairs', '-')} | {c.get('lcp_size', '-')} | "
                     f"{c.get('pivots', '-')} |")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=1000, help="number of scenes (default 1000)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the first scene (default 0)")
    ap.add_argument("--case", type=int, help="run only the scene of this seed and print it")
    ap.add_argument("--no-write", action="store_true", help="do not write the reports")
    args = ap.parse_args(argv)

    if args.case is not None:
        d, meta = make_scene(args.case)
        print(json.dumps(d, indent=2))
        res = run_case(args.case)
        print(json.dumps(res, indent=2, default=str))
        return 0 if res["outcome"] != "defect" else 1

    seeds = list(range(args.seed, args.seed + args.n))
    t0 = time.perf_counter()

    def progress(i, res):
        if res["outcome"] == "defect":
            print(f"DEFECT seed {res['seed']}: {res.get('defect')} "
                  f"{res.get('error_class', '')} {res.get('message', '')}", flush=True)
            for v in res.get("violations", [])[:3]:
                print(f"    {v}", flush=True)
        if (i + 1) % 100 == 0:
            print(f"  {i + 1}/{len(seeds)} scenes, {time.perf_counter() - t0:.0f} s", flush=True)

    cases = soak(seeds, progress)
    s = summarize(cases)
    s["conductance_rerun"] = conductance_rerun(cases)
    rr = s["conductance_rerun"]
    print(f"  conductance rerun of {len(rr)} CyclingErrors: {sum(r['outcome'] == 'solved' for r in rr)} solved")
    s["all"] = cases
    oc = s["outcomes"]
    print(f"{s['n']} scenes: {oc.get('solved', 0)} solved, {oc.get('typed error', 0)} typed errors "
          f"({', '.join(f'{k} {v}' for k, v in sorted(s['typed_errors'].items()))}), "
          f"{oc.get('defect', 0)} defects; {time.perf_counter() - t0:.0f} s")
    print(f"  refusals: {s['verdicts']}; unproven {len(s['unproven'])} "
          f"({100.0 * len(s['unproven']) / max(s['n'], 1):.1f}%)")
    for f, v in sorted(s["families"].items()):
        print(f"  {f}: {v}")
    for c in s["defects"]:
        print(f"  defect: seed {c['seed']}: {c.get('defect')} {c.get('message', '')}")
    if s["false_alarms"]:
        print(f"  {len(s['false_alarms'])} VerificationErrors are false alarms (typed; see the report)")
    if not args.no_write:
        mach = _machine()
        RESULTS.mkdir(parents=True, exist_ok=True)
        data = {"command": f"python benchmarks/soak.py --n {args.n} --seed {args.seed}",
                "machine": mach, "n": s["n"], "outcomes": s["outcomes"],
                "typed_errors": s["typed_errors"], "defects": s["defects"],
                "verdicts": s["verdicts"], "families": s["families"],
                "conductance_rerun": s["conductance_rerun"],
                "slowest": s["slowest"], "total_seconds": s["total_seconds"], "cases": cases}
        (RESULTS / "soak.json").write_text(json.dumps(data, indent=1, default=str) + "\n")
        update_doc(DOC, generated(s, args, mach))
        print(f"wrote {DOC.relative_to(ROOT)} and {(RESULTS / 'soak.json').relative_to(ROOT)}")
    return 1 if oc.get("defect", 0) else 0


if __name__ == "__main__":
    sys.exit(main())
