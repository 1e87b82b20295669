"""FE core benchmark: assembly, sparse Cholesky factorisation (faer, in the Rust core)
and contact condensation of structured Q8 plates, against scipy's SuperLU and
(if installed) CHOLMOD on the same constrained stiffness matrix K_uu.

Regenerate the numbers in ``benchmarks/results/fe_core.{md,json}`` with::

    python benchmarks/fe_core.py            # full ladder, ~1e3 .. ~1e6 displacement DOFs
    python benchmarks/fe_core.py --quick    # sizes up to ~1e5 DOFs only

(from the repository root, after ``pip install -e . --no-build-isolation``;
SuperLU needs ``pip install scipy``, CHOLMOD ``apt-get install libsuitesparse-dev``
and ``pip install scikit-sparse``; ``--help`` lists the knobs).

Model: the square plate ``Mesh.rectangle(0, L, 0, L, n, n)`` (Q8; (2n+1)^2 - n^2
nodes, 2 displacement DOFs per node), u_x = 0 on 'left', u_y = 0 on 'bottom',
T ramped on 'bottom', and for the condensation stage a rigid, fixed, 0 degC body
touching 'top' through node-to-node pairs at the n+1 corner nodes of that edge
(as in Example 1).

A stage that takes under 1 s is repeated (best of 3). Every size runs in fresh child processes (one per stage) so that each stage's peak
resident memory (``getrusage`` ru_maxrss of that child) is its own:

* ``faer``: ``Body.solve`` of the plate *without* the temperature condition, so the
  core factorises K_uu only, the same matrix SuperLU and CHOLMOD get. The core's
  'factorization' time also includes building the constrained matrix K_ff from
  the assembled K (triplets -> CSC), the rigid-mode support search and faer's
  symbolic analysis (fill-reducing ordering), not only the numeric LL^T. Then
  ``Body.stiffness_csc()`` exports K_uu (to a temporary .npy set) for the others.
* ``superlu``: ``scipy.sparse.linalg.splu(K, permc_spec="COLAMD")``, timed alone
  (ordering + symbolic + numeric LU; index arrays converted to int32 beforehand).
* ``cholmod``: ``sksparse.cholmod.analyze`` + ``Factor.cholesky_inplace``
  (CHOLMOD's default ordering, supernodal), timed together.
* ``setup``: ``Problem.setup()`` of the full thermo-mechanical plate with the rigid
  pairs: assembly, factorisation (K_uu *and* K_thetatheta) and condensation. Run
  only while the condensation is predicted (from the previous size, ~n^3.5) to
  stay under ``--condense-limit`` seconds.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common  # noqa: E402
from _common import (fmt, header_lines, machine, mem_available_bytes, peak_rss_mb,  # noqa: E402
                     run_guarded, write_results)

L = 10.0  # mm
LADDER = [12, 25, 51, 102, 205, 410]  # ~1e3, 4e3, 1.6e4, 6.3e4, 2.5e5, 1.0e6 DOFs
QUICK_MAX_DOFS = 1.2e5
MARK = "RESULT "


def dofs(n: int) -> int:
    return 2 * ((2 * n + 1) ** 2 - n * n)


# ------------------------------------------------------------------ workers
def _plate(n: int, thermal: bool):
    import thermocontact._core as C

    mesh = C.Mesh.rectangle(0.0, L, 0.0, L, n, n)
    body = C.Body("plate", mesh, C.Material(206000.0, 0.3, 0.052, 1.7e-5))
    body.fix("left", "x", 0.0)
    body.fix("bottom", "y", 0.0)
    if thermal:
        body.temperature("bottom", 100.0, ramp=True)
    return mesh, body


def _limit_address_space(frac: float = 0.9) -> int | None:
    """Cap this process's address space so a huge factorisation fails with
    MemoryError instead of waking the OOM killer."""
    import resource

    avail = mem_available_bytes()
    if not avail:
        return None
    cap = int(avail * frac)
    resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
    return cap


def _load_k(tmp: Path):
    import numpy as np
    import scipy.sparse as sp

    meta = json.loads((tmp / "meta.json").read_text())
    N = meta["n"]
    ip = np.load(tmp / "indptr.npy").astype(np.int32)
    ix = np.load(tmp / "indices.npy").astype(np.int32)
    dv = np.load(tmp / "data.npy")
    A = sp.csc_matrix((dv, ix, ip), shape=(N, N))
    A.has_sorted_indices = True
    return A


def _residual(A, solve) -> float:
    import numpy as np

    x0 = np.linspace(1.0, 2.0, A.shape[0])
    b = A @ x0
    x = solve(b)
    return float(np.linalg.norm(A @ x - b) / np.linalg.norm(b))


REPEAT_BELOW_S = 1.0  # a stage faster than this is repeated (best of REPEATS)
REPEATS = 3


def _best_of(run) -> tuple[dict, list[dict]]:
    """run() -> dict of seconds; repeated while fast; the run with the smallest 'key' wins."""
    runs = [run()]
    while len(runs) < REPEATS and runs[0]["_total"] < REPEAT_BELOW_S:
        runs.append(run())
    return min(runs, key=lambda d: d["_key"]), runs


def worker_faer(n: int, tmp: Path) -> dict:
    import numpy as np

    t0 = time.perf_counter()
    mesh, body = _plate(n, thermal=False)
    t_mesh = time.perf_counter() - t0

    def run():
        t0 = time.perf_counter()
        r = body.solve(1.0)
        wall = time.perf_counter() - t0
        t = dict(r["timings"])
        return {**t, "wall": wall, "_total": wall, "_key": t["factorization"]}

    best, runs = _best_of(run)
    out = {"n_nodes": mesh.n_nodes, "n_elements": mesh.n_elements, "mesh_s": t_mesh,
           "assembly_s": min(r["assembly"] for r in runs), "factorization_s": best["factorization"],
           "solve_s": min(r["solve"] for r in runs), "body_solve_wall_s": best["wall"],
           "repeats": len(runs),
           "all_factorization_s": [r["factorization"] for r in runs],
           "all_assembly_s": [r["assembly"] for r in runs], "peak_mb": peak_rss_mb()}
    # export K_uu for the other solvers (not part of the measurement above)
    t0 = time.perf_counter()
    ip, ix, dv, N = body.stiffness_csc()
    out["stiffness_csc_s"] = time.perf_counter() - t0
    out["n_free"] = int(N)
    out["nnz_full"] = int(len(dv))
    np.save(tmp / "indptr.npy", np.asarray(ip))
    np.save(tmp / "indices.npy", np.asarray(ix))
    np.save(tmp / "data.npy", np.asarray(dv))
    (tmp / "meta.json").write_text(json.dumps({"n": int(N)}))
    return out


def worker_superlu(n: int, tmp: Path) -> dict:
    import scipy
    import scipy.sparse.linalg as sla

    A = _load_k(tmp)
    cap = _limit_address_space()
    box = {}

    def run():
        box.pop("lu", None)
        t0 = time.perf_counter()
        box["lu"] = sla.splu(A, permc_spec="COLAMD")
        dt = time.perf_counter() - t0
        return {"_total": dt, "_key": dt}

    best, runs = _best_of(run)
    lu = box["lu"]
    return {"factor_s": best["_key"], "repeats": len(runs), "all_factor_s": [r["_key"] for r in runs],
            "nnz_LU": int(lu.L.nnz + lu.U.nnz), "residual": _residual(A, lu.solve),
            "peak_mb": peak_rss_mb(), "scipy": scipy.__version__,
            "as_limit_gb": cap / 1024**3 if cap else None}


def _blas_of_process() -> str | None:
    try:
        libs = {ln.split()[-1] for ln in Path("/proc/self/maps").read_text().splitlines()
                if ("blas" in ln or "lapack" in ln) and "/" in ln}
        # numpy/scipy wheels bundle their own OpenBLAS; CHOLMOD uses the system one
        return ", ".join(sorted(os.path.realpath(p) for p in libs if "site-packages" not in p)) or None
    except OSError:
        return None


def worker_cholmod(n: int, tmp: Path) -> dict:
    from sksparse.cholmod import analyze

    A = _load_k(tmp)
    cap = _limit_address_space()
    box = {}

    def run():
        box.pop("F", None)
        t0 = time.perf_counter()
        F = analyze(A)
        t1 = time.perf_counter()
        F.cholesky_inplace(A)
        t2 = time.perf_counter()
        box["F"] = F
        return {"_total": t2 - t0, "_key": t2 - t0, "analyze": t1 - t0, "numeric": t2 - t1}

    best, runs = _best_of(run)
    return {"factor_s": best["_key"], "analyze_s": best["analyze"], "numeric_s": best["numeric"],
            "repeats": len(runs), "all_factor_s": [r["_key"] for r in runs],
            "residual": _residual(A, box["F"]), "peak_mb": peak_rss_mb(), "blas": _blas_of_process(),
            "as_limit_gb": cap / 1024**3 if cap else None}


def worker_setup(n: int, tmp: Path) -> dict:
    import numpy as np
    import thermocontact._core as C

    mesh, body = _plate(n, thermal=True)
    top = np.ascontiguousarray(mesh.boundary_nodes("top")[::2])  # the n+1 corner nodes
    pb = C.Problem([body])
    p = len(top)
    pb.add_pairs(0, top, None, None, normals=np.tile([0.0, 1.0], (p, 1)), gaps=np.zeros(p),
                 rigid_temperature=0.0)

    def run():
        t0 = time.perf_counter()
        s = pb.setup()
        wall = time.perf_counter() - t0
        return {**s, "wall": wall, "_total": wall, "_key": wall}

    s, runs = _best_of(run)
    return {"pairs": int(pb.n_pairs), "assembly_s": min(r["assembly"] for r in runs),
            "factorization_s": min(r["factorization"] for r in runs),
            "condensation_s": min(r["condensation"] for r in runs),
            "thermal": bool(s.get("thermal")), "setup_wall_s": s["wall"], "repeats": len(runs),
            "peak_mb": peak_rss_mb()}


WORKERS = {"faer": worker_faer, "superlu": worker_superlu, "cholmod": worker_cholmod,
           "setup": worker_setup}


def run_worker(stage: str, n: int, tmp: Path, timeout: float) -> dict:
    """Run one stage in a child process (re-run if a build disturbed it); {'ok': bool, ...}."""
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", stage, "--n", str(n),
           "--tmp", str(tmp)]
    p = run_guarded(cmd, timeout)
    meta = {"child_wall_s": p["wall_s"], "attempts": p["attempt"],
            "disturbed_by_builds": p["disturbed"], "foreign_cpu_share": p["foreign_cpu_share"], "child_cpu_s": p["child_cpu_s"]}
    if p["timed_out"]:
        return {"ok": False, "status": "timeout", "timeout_s": timeout, **meta}
    for line in reversed(p["stdout"].splitlines()):
        if line.startswith(MARK):
            d = json.loads(line[len(MARK):])
            d.update(ok=True, status="ok", **meta)
            return d
    err = (p["stderr"] or "").strip().splitlines()
    status = "error"
    if any("MemoryError" in e or "Not enough memory" in e for e in err) or p["returncode"] in (-9, 137):
        status = "out of memory"
    return {"ok": False, "status": status, "returncode": p["returncode"],
            "error": " | ".join(err[-3:])[-600:], **meta}


# ------------------------------------------------------------------ driver
def cholmod_available() -> tuple[bool, str]:
    try:
        import sksparse  # noqa: F401
        from sksparse.cholmod import analyze  # noqa: F401
    except Exception as e:  # ImportError or a broken shared library
        return False, f"{type(e).__name__}: {e}"
    try:
        from importlib.metadata import version

        return True, f"scikit-sparse {version('scikit-sparse')}"
    except Exception:
        return True, "scikit-sparse"


def scipy_available() -> tuple[bool, str]:
    try:
        import scipy
        import scipy.sparse.linalg  # noqa: F401
    except ImportError as e:
        return False, str(e)
    return True, f"scipy {scipy.__version__}"


def mb(d: dict | None) -> str:
    return f"{d['peak_mb']:.0f}" if d and d.get("ok") else "-"


def ratio(a, b):
    return a / b if (a is not None and b) else None


DAGGER = " †"  # measured while a cargo/rustc/maturin build was running (after all retries)


def mark(d: dict | None) -> str:
    return DAGGER if d and d.get("disturbed_by_builds") else ""


def stage_cell(d: dict | None, key: str = "factor_s") -> str:
    if d is None:
        return "n/a"
    if d.get("ok"):
        return fmt(d[key]) + mark(d)
    if d["status"] == "timeout":
        return f"> {d['timeout_s']:.0f} (timeout){mark(d)}"
    if d["status"] == "skipped":
        return "skipped"
    return d["status"]


def parse_args(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true",
                    help=f"only sizes up to ~1e5 DOFs (n <= {max(n for n in LADDER if dofs(n) <= QUICK_MAX_DOFS)})")
    ap.add_argument("--sizes", type=int, nargs="+", metavar="N",
                    help=f"elements per side (default {' '.join(map(str, LADDER))})")
    ap.add_argument("--superlu-timeout", type=float, default=150.0,
                    help="seconds allowed to one SuperLU factorisation child (default 150)")
    ap.add_argument("--condense-limit", type=float, default=60.0,
                    help="run Problem.setup only while condensation is predicted below this (s)")
    ap.add_argument("--attempts", type=int, default=5,
                    help="runs of a stage disturbed by a cargo/rustc/maturin build are retried up to "
                         "this many times in all (default 5)")
    ap.add_argument("--no-write", action="store_true", help="do not write benchmarks/results/")
    ap.add_argument("--worker", choices=sorted(WORKERS), help=argparse.SUPPRESS)
    ap.add_argument("--n", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--tmp", type=Path, help=argparse.SUPPRESS)
    return ap.parse_args(argv)


class Ladder:
    """The sizes run so far and what they decide for the next: SuperLU is skipped once
    it failed; Problem.setup once its condensation is predicted above the limit."""

    def __init__(self, args: argparse.Namespace, have_scipy: bool, have_chol: bool) -> None:
        self.args, self.have_scipy, self.have_chol = args, have_scipy, have_chol
        self.prev_cond = None  # (n, seconds) of the last measured condensation
        self.setup_stop = None  # why Problem.setup is no longer run
        self.superlu_gave_up = None
        self.blas = None

    def size(self, n: int) -> dict:
        """Every stage at n elements per side; prints a line per stage."""
        row = {"n": n, "dofs": dofs(n)}
        print(f"n = {n} ({dofs(n):,} DOFs):", flush=True)
        with tempfile.TemporaryDirectory(prefix="tc_fe_core_") as td:
            self.factorisations(row, n, Path(td))
        self.setup(row, n)
        f = row["faer"]
        if f["ok"]:
            row["faer_over_superlu"] = ratio(f["factorization_s"], row.get("superlu", {}).get("factor_s"))
            row["faer_over_cholmod"] = ratio(f["factorization_s"], row.get("cholmod", {}).get("factor_s"))
        return row

    def factorisations(self, row: dict, n: int, tmp: Path) -> None:
        """faer, then CHOLMOD and SuperLU on the same K_uu."""
        args, have_chol, have_scipy = self.args, self.have_chol, self.have_scipy
        row["faer"] = run_worker("faer", n, tmp, timeout=900)
        f = row["faer"]
        if f["ok"]:
            print(f"  faer     assembly {f['assembly_s']:.3f} s, factorisation {f['factorization_s']:.3f} s, "
                  f"peak {f['peak_mb']:.0f} MB (stiffness_csc export {f['stiffness_csc_s']:.2f} s)", flush=True)
        else:
            print(f"  faer     {f['status']}: {f.get('error', '')}", flush=True)
        if f["ok"] and have_chol:
            row["cholmod"] = c = run_worker("cholmod", n, tmp, timeout=600)
            self.blas = self.blas or c.get("blas")
            print(f"  CHOLMOD  {stage_cell(c)} s" + (f", peak {c['peak_mb']:.0f} MB, residual {c['residual']:.1e}"
                                                      if c["ok"] else f" {c.get('error', '')}"), flush=True)
        elif not have_chol:
            row["cholmod"] = {"ok": False, "status": "unavailable"}
        if f["ok"] and have_scipy:
            if self.superlu_gave_up is not None:
                row["superlu"] = {"ok": False, "status": "skipped",
                                  "reason": f"n = {self.superlu_gave_up} already failed/timed out"}
            else:
                row["superlu"] = s = run_worker("superlu", n, tmp, timeout=args.superlu_timeout)
                if not s["ok"]:
                    self.superlu_gave_up = n
                print(f"  SuperLU  {stage_cell(s)} s" + (f", peak {s['peak_mb']:.0f} MB, residual {s['residual']:.1e}"
                                                          if s["ok"] else f" {s.get('error', '')}"), flush=True)

    def setup(self, row: dict, n: int) -> None:
        """Problem.setup with condensation, while it stays below the limit."""
        args = self.args
        prev_cond = self.prev_cond
        pred = None if prev_cond is None else prev_cond[1] * (n / prev_cond[0]) ** 3.5
        if self.setup_stop is None and (pred is None or pred <= args.condense_limit):
            row["setup"] = st = run_worker("setup", n, Path(tempfile.gettempdir()),
                                           timeout=max(3 * args.condense_limit, 120))
            if st["ok"]:
                self.prev_cond = (n, st["condensation_s"])
                print(f"  setup    {st['pairs']} pairs: assembly {st['assembly_s']:.3f} s, factorisation "
                      f"{st['factorization_s']:.3f} s, condensation {st['condensation_s']:.3f} s, "
                      f"peak {st['peak_mb']:.0f} MB", flush=True)
            else:
                self.setup_stop = f"n = {n} failed ({st['status']})"
                print(f"  setup    {st['status']} {st.get('error', '')}", flush=True)
        else:
            if self.setup_stop is None:
                self.setup_stop = f"condensation predicted {pred:.0f} s > {args.condense_limit:.0f} s"
                reason = self.setup_stop
            else:
                reason = f"stopped at a smaller size: {self.setup_stop}"
            row["setup"] = {"ok": False, "status": "skipped", "predicted_condensation_s": pred,
                            "reason": reason}
            print(f"  setup    skipped ({reason})", flush=True)


FACTOR_INTRO = [
    "## Factorisation of K_uu: faer (core) vs SuperLU vs CHOLMOD", "",
    "All times in seconds: one run each, best of 3 (per column) for a stage under 1 s. faer = `Body.solve` timings of the plate without its",
    "temperature condition (so only K_uu is factorised); its *factorisation* time includes building",
    "the constrained matrix K_ff from the assembled K, the rigid-mode support search and the symbolic",
    "analysis (ordering), not only the numeric LL^T. SuperLU = `splu(K, permc_spec=\"COLAMD\")`;",
    "CHOLMOD = `analyze` + `cholesky_inplace` (default ordering, supernodal). Same K_uu",
    "(from `Body.stiffness_csc()`) for SuperLU and CHOLMOD. Peak = ru_maxrss of the stage's own",
    "child process, MB. Ratios < 1: faer is faster.", "",
    "| n | DOFs (free) | nnz(K_uu) | assembly | faer factor | SuperLU | CHOLMOD | faer/SuperLU | faer/CHOLMOD "
    "| peak faer | peak SuperLU | peak CHOLMOD |",
    "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
]
SETUP_INTRO = [
    "", "## Problem.setup of the thermo-mechanical plate with rigid top pairs", "",
    "`Problem.setup()` of the plate with T ramped on 'bottom' and node-to-node pairs against a",
    "rigid 0 degC body at the n+1 corner nodes of 'top'. Its factorisation covers K_uu *and*",
    "K_thetatheta (plus building both constrained matrices); condensation is the core's",
    "'condensation' stage. Sizes whose condensation was predicted above the limit are skipped.", "",
    "| n | DOFs | pairs | assembly | factorisation | condensation | setup wall | peak MB |",
    "|---:|---:|---:|---:|---:|---:|---:|---:|",
]


def factor_row(r: dict) -> str:
    f = r["faer"]
    s, c = r.get("superlu"), r.get("cholmod")
    if not f["ok"]:
        return f"| {r['n']} | {r['dofs']:,} | - | {f['status']} | | | | | | | | |"
    fs = r.get("faer_over_superlu")
    if fs is None and s and s["status"] == "timeout":
        fs_txt = f"< {fmt(f['factorization_s'] / s['timeout_s'])}"
    else:
        fs_txt = fmt(fs)
    return (f"| {r['n']} | {r['dofs']:,} ({f['n_free']:,}) | {f['nnz_full']:,} | {fmt(f['assembly_s'])}{mark(f)} "
            f"| {fmt(f['factorization_s'])}{mark(f)} | {stage_cell(s)} | {stage_cell(c)} | {fs_txt} "
            f"| {fmt(r.get('faer_over_cholmod'))} | {f['peak_mb']:.0f} "
            f"| {mb(s)} | {mb(c)} |")


def setup_row(r: dict) -> str:
    st = r.get("setup") or {}
    if st.get("ok"):
        return (f"| {r['n']} | {r['dofs']:,} | {st['pairs']} | {fmt(st['assembly_s'])}{mark(st)} "
                f"| {fmt(st['factorization_s'])}{mark(st)} | {fmt(st['condensation_s'])}{mark(st)} "
                f"| {fmt(st['setup_wall_s'])} | {st['peak_mb']:.0f} |")
    why = st.get("reason") or st.get("error") or ""
    return (f"| {r['n']} | {r['dofs']:,} | - | - | - | {st.get('status', 'n/a')}"
            f"{' (' + why + ')' if why else ''} | - | - |")


def table_lines(rows: list[dict]) -> list[str]:
    md = list(FACTOR_INTRO) + [factor_row(r) for r in rows]
    md += list(SETUP_INTRO) + [setup_row(r) for r in rows]
    if any(mark(r.get(k)) for r in rows for k in ("faer", "superlu", "cholmod", "setup")):
        md += ["", "† measured while cargo/rustc/maturin builds or other processes (> 15 % of the CPUs) "
               "were running, after all attempts to "
               "find a quiet moment: the number is suspect (too slow); a timeout marked † is no valid "
               "lower bound."]
    return md


def target_lines(rows: list[dict]) -> tuple[list[str], dict]:
    """The stated targets (not asserted) at the largest size run, and whether they were met."""
    md: list[str] = []
    big = [r for r in rows if r["faer"]["ok"]]
    last = big[-1] if big else None
    tg = {}
    md += ["", "## Targets (stated, not asserted)", ""]
    if last:
        lbl = f"n = {last['n']}, {last['dofs']:,} DOFs"
        at_1e6 = last["dofs"] >= 0.9e6
        note = "" if at_1e6 else " (largest size run; the target is stated for 10^6 DOFs)"
        fc = last.get("faer_over_cholmod")
        c = last.get("cholmod") or {}
        tg["faer_le_1.5x_cholmod"] = {"size": last["dofs"], "faer_over_cholmod": fc,
                                      "met": None if fc is None else fc <= 1.5}
        md.append(f"- faer factorisation <= 1.5x CHOLMOD at 10^6 DOFs: at {lbl}{note} faer/CHOLMOD = "
                  + (f"{fc:.2f} -> {'met' if fc <= 1.5 else 'NOT met'}" if fc is not None
                     else f"not measured (CHOLMOD {c.get('status', 'n/a')})"))
        fs = last.get("faer_over_superlu")
        s = last.get("superlu") or {}
        if fs is not None:
            tg["faer_ge_3x_faster_than_superlu"] = {"size": last["dofs"], "speedup": 1 / fs, "met": 1 / fs >= 3}
            md.append(f"- faer factorisation >= 3x faster than SuperLU at 10^6 DOFs: at {lbl}{note} "
                      f"SuperLU/faer = {1 / fs:.2f} -> {'met' if 1 / fs >= 3 else 'NOT met'}")
        elif s.get("status") == "timeout":
            lb = s["timeout_s"] / last["faer"]["factorization_s"]
            valid = not mark(s) and not mark(last["faer"])
            tg["faer_ge_3x_faster_than_superlu"] = {"size": last["dofs"], "speedup_lower_bound": lb,
                                                    "met": True if (lb >= 3 and valid) else None}
            md.append(f"- faer factorisation >= 3x faster than SuperLU at 10^6 DOFs: at {lbl}{note} SuperLU "
                      f"did not finish within {s['timeout_s']:.0f} s, so SuperLU/faer > {lb:.1f}"
                      + ((" -> met" if lb >= 3 else " (inconclusive)") if valid
                         else " (inconclusive: disturbed by a build)"))
        else:
            tg["faer_ge_3x_faster_than_superlu"] = {"size": last["dofs"], "met": None}
            md.append(f"- faer factorisation >= 3x faster than SuperLU at 10^6 DOFs: at {lbl}{note} "
                      f"not measured (SuperLU {s.get('status', 'n/a')})")
        slow = [r["n"] for r in big if r["faer"]["assembly_s"] >= r["faer"]["factorization_s"]]
        tg["assembly_faster_than_factorisation"] = {"violated_at_n": slow, "met": not slow}
        md.append("- assembly faster than factorisation (faer, K_uu): "
                  + ("met at every size" if not slow else
                     f"NOT met at n = {', '.join(map(str, slow))} ("
                     + "; ".join(f"n = {r['n']}: assembly {fmt(r['faer']['assembly_s'])} s vs factorisation "
                                 f"{fmt(r['faer']['factorization_s'])} s" for r in big if r['n'] in slow) + ")"))
    return md, tg


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.worker:
        out = WORKERS[args.worker](args.n, args.tmp)
        print(MARK + json.dumps(out), flush=True)
        return 0

    sizes = args.sizes or LADDER
    if args.quick:
        sizes = [n for n in sizes if dofs(n) <= QUICK_MAX_DOFS]
    sizes = sorted(set(sizes))
    _common.ATTEMPTS = max(1, args.attempts)
    info = machine()
    have_scipy, scipy_note = scipy_available()
    have_chol, chol_note = cholmod_available()
    info["scipy"] = scipy_note if have_scipy else f"unavailable ({scipy_note})"
    info["cholmod"] = chol_note if have_chol else f"unavailable ({chol_note})"
    head = header_lines("FE core benchmark (benchmarks/fe_core.py)", info)
    head += [f"- SuperLU: {info['scipy']}; CHOLMOD: {info['cholmod']}",
             f"- command: `python benchmarks/fe_core.py{' --quick' if args.quick else ''}"
             f"{' --sizes ' + ' '.join(map(str, args.sizes)) if args.sizes else ''}`"]
    print("\n".join(head), flush=True)
    print()

    t_start = time.perf_counter()
    ladder = Ladder(args, have_scipy, have_chol)
    rows = [ladder.size(n) for n in sizes]
    total = time.perf_counter() - t_start
    measured = sum(r[k]["child_wall_s"] for r in rows for k in ("faer", "superlu", "cholmod", "setup")
                   if isinstance(r.get(k), dict) and "child_wall_s" in r[k])
    core_end = _common.core_fingerprint()
    if core_end != info["core"]:
        info["core_at_end"] = core_end
        head.append(f"- WARNING: the extension changed during the run (now {core_end}): "
                    "sizes/cases measured before and after may differ")
    blas = ladder.blas
    info["cholmod_blas"] = blas

    md = head + ([f"- CHOLMOD's BLAS/LAPACK: {blas}"] if blas else []) + [
        f"- total wall time: {total:.0f} s, of which {measured:.0f} s in the measured child processes "
        "(the rest waiting for builds / re-running disturbed stages)", ""]
    md += table_lines(rows)
    targets, tg = target_lines(rows)
    md += targets
    md.append("")
    text = "\n".join(md)
    print()
    print("\n".join(md[len(head):]))
    if not args.no_write:
        data = {"benchmark": "fe_core", "machine": info,
                "args": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()
                         if k not in ("worker", "n", "tmp")},
                "sizes": rows, "targets": tg, "total_wall_s": total, "measured_wall_s": measured}
        mdp, jsp = write_results("fe_core", text, data)
        print(f"wrote {mdp} and {jsp}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
