"""Scale benchmark: Example 1 refined uniformly from the paper mesh up to ~10^6
displacement DOFs, one thread against two: per stage seconds, peak memory and the
fitted growth of each stage.

Regenerate ``benchmarks/results/scale.{md,json}`` (and, with ``--write-doc``, the
table in docs/benchmarks.md § Scale) with::

    python benchmarks/scale.py               # r = 1 .. 55 (398 .. 1.02e6 DOFs), 1 and 2 threads
    python benchmarks/scale.py --quick       # r up to 16 (~9e4 DOFs)
    python benchmarks/scale.py --write-doc   # also fill <!-- generated:scale --> in docs/benchmarks.md

(from the repository root, after ``pip install .``; ``--help`` lists the knobs).
``--baseline OLD.json`` adds a table of this run against an earlier one (e.g. of
another build: ``PYTHONPATH=<old package dir> python benchmarks/scale.py --label old``
writes ``results/scale_old.json``).

Model: ``thermocontact.catalogue.example("example1", r)`` — the plate of Example 1
with 8r x 7r Q8 elements (2 (16r+1)(14r+1) - 112 r^2 displacement DOFs) and its
16r + 1 contact pairs against the rigid plane, thermal; mu = 0.3, 10 increments,
Lemke (the scene's solver settings, warm start). Every (r, threads) runs in a
fresh child process with ``RAYON_NUM_THREADS`` set (faer's global parallelism
follows it): build (scene to core objects), ``Problem.setup()``, ``Problem.solve``.
Stage seconds are the core's own ``timings`` (assembly, factorisation — ordering,
symbolic and numeric, of K_uu and K_thetatheta —, condensation, LCP = lcp_build +
lcp, recovery); 'wall' is build + setup + solve in the child; 'peak' its VmHWM
(/proc/self/status), MB. The ladder stops before a rung predicted (power law through
the last two rungs) to take longer than ``--stop-after`` seconds.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common  # noqa: E402
from _common import ROOT, fmt, header_lines, machine, run_guarded, update_doc_part, write_results  # noqa: E402

MU = 0.3
INCREMENTS = 10
LADDER = [1, 2, 4, 8, 16, 32, 55]  # 398, 1.5e3, 5.6e3, 2.2e4, 8.7e4, 3.5e5, 1.02e6 DOFs
QUICK_MAX_R = 16
THREADS = [1, 2]
MARK = "RESULT "
DOC = ROOT / "docs" / "benchmarks.md"
STAGES = ["assembly", "factorization", "condensation", "lcp", "recovery", "wall"]
FIT_MIN_DOFS = 1e4  # growth exponents are fitted over the rungs from here up


def dofs(r: int) -> int:
    """Displacement DOFs of Example 1 at refinement r (8r x 7r Q8)."""
    nx, ny = 8 * r, 7 * r
    return 2 * ((2 * nx + 1) * (2 * ny + 1) - nx * ny)


def pairs(r: int) -> int:
    return 16 * r + 1


# ------------------------------------------------------------------ worker
def vmhwm_mb() -> float | None:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return None


def worker(spec: dict) -> None:
    """One (r, threads): build, set up, solve; one RESULT line."""
    os.environ["RAYON_NUM_THREADS"] = str(spec["threads"])  # before the core starts its thread pool
    t0 = time.perf_counter()
    from thermocontact import catalogue
    from thermocontact.build import build_problem

    t_import = time.perf_counter() - t0
    t0 = time.perf_counter()
    scene = catalogue.example("example1", r=spec["r"], values={"solver.memory_limit_mb": spec["memory_limit_mb"]})
    built = build_problem(scene)
    pb = built.problem
    t1 = time.perf_counter()
    st = pb.setup()
    t2 = time.perf_counter()
    res = pb.solve(MU, INCREMENTS, scene.solver.options())
    t3 = time.perf_counter()
    tim = {k: float(v) for k, v in dict(res["timings"]).items()}
    out = {"r": spec["r"], "threads": spec["threads"], "dofs": 2 * built.bodies[0].mesh.n_nodes,
           "pairs": int(pb.n_pairs), "import_s": t_import, "build_s": t1 - t0, "setup_wall_s": t2 - t1,
           "solve_wall_s": t3 - t2, "wall": t3 - t0,
           "assembly": tim["assembly"], "factorization": tim["factorization"],
           "condensation": tim["condensation"], "lcp": tim["lcp_build"] + tim["lcp"],
           "lcp_solve": tim["lcp"], "lcp_build": tim["lcp_build"], "recovery": tim["recovery"],
           "setup_timings": {k: float(v) for k, v in st.items() if isinstance(v, float)},
           "pivots": int(sum(int(p) for p in res["pivots"])), "peak_mb": vmhwm_mb(),
           "total_normal_force": float(res["P"][-1].sum())}
    print(MARK + json.dumps(out), flush=True)


def run_one(r: int, threads: int, args: argparse.Namespace) -> dict:
    spec = {"r": r, "threads": threads, "memory_limit_mb": args.memory_limit_mb}
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", json.dumps(spec)]
    p = run_guarded(cmd, args.timeout)
    meta = {"child_wall_s": p["wall_s"], "attempts": p["attempt"], "disturbed": p["disturbed"],
            "foreign_cpu_share": p["foreign_cpu_share"], "waited_for_builds_s": p["waited_for_builds_s"]}
    for line in reversed(p["stdout"].splitlines()):
        if line.startswith(MARK):
            return {**json.loads(line[len(MARK):]), "ok": True, **meta}
    err = [ln for ln in (p["stderr"] or "").strip().splitlines() if ln.strip()]
    why = f"timed out after {args.timeout:.0f} s" if p["timed_out"] else (err[-1] if err else f"exit code {p['returncode']}")
    return {"r": r, "threads": threads, "dofs": dofs(r), "pairs": pairs(r), "ok": False, "error": why[-400:], **meta}


# ------------------------------------------------------------------ driver
def predict(rows: list[dict], r: int) -> float | None:
    """Wall time at r from a power law in DOFs through the last two finished rungs."""
    done = [x for x in rows if x["ok"]]
    if not done:
        return None
    last = done[-1]
    prev = [x for x in done if x["dofs"] < last["dofs"]]
    e = 1.5
    if prev and prev[-1]["wall"] > 0.05:
        e = max(1.0, math.log(last["wall"] / prev[-1]["wall"]) / math.log(last["dofs"] / prev[-1]["dofs"]))
    return last["wall"] * (dofs(r) / last["dofs"]) ** e


def run_ladder(args: argparse.Namespace) -> tuple[list[dict], str | None]:
    rows: list[dict] = []
    stopped = None
    for r in args.r:
        for threads in args.threads:
            mine = [x for x in rows if x["threads"] == threads]
            pred = predict(mine, r)
            if pred is not None and pred > args.stop_after:
                stopped = (f"r = {r} ({dofs(r):,} DOFs) not run: predicted {pred:.0f} s with {threads} "
                           f"thread(s) > {args.stop_after:.0f} s")
                print(stopped, flush=True)
                return rows, stopped
            x = run_one(r, threads, args)
            rows.append(x)
            if x["ok"]:
                print(f"r = {r:3d} ({x['dofs']:>9,} DOFs, {x['pairs']} pairs), {threads} thread(s): "
                      + ", ".join(f"{k} {x[k]:.3f}" for k in STAGES)
                      + f" s, peak {x['peak_mb']:.0f} MB, {x['pivots']} pivots", flush=True)
            else:
                print(f"r = {r}, {threads} thread(s): FAILED: {x['error']}", flush=True)
                return rows, f"r = {r} with {threads} thread(s) failed: {x['error']}"
    return rows, stopped


def growth(rows: list[dict], threads: int) -> dict[str, float | None]:
    """Least-squares slope of log(seconds) against log(DOFs) per stage, rungs >= FIT_MIN_DOFS."""
    pts = [x for x in rows if x["ok"] and x["threads"] == threads and x["dofs"] >= FIT_MIN_DOFS]
    out: dict[str, float | None] = {}
    for k in STAGES + ["peak_mb"]:
        xy = [(math.log(x["dofs"]), math.log(x[k])) for x in pts if x.get(k) and x[k] > 0]
        if len(xy) < 2:
            out[k] = None
            continue
        mx = sum(a for a, _ in xy) / len(xy)
        my = sum(b for _, b in xy) / len(xy)
        sxx = sum((a - mx) ** 2 for a, _ in xy)
        out[k] = sum((a - mx) * (b - my) for a, b in xy) / sxx if sxx > 0 else None
    return out


def dagger(x: dict) -> str:
    return " †" if x.get("disturbed") else ""


def table(rows: list[dict]) -> list[str]:
    md = ["| r | DOFs | pairs | threads | assembly | factorisation | condensation | cond./fact. | LCP "
          "| recovery | wall | peak MB | pivots |",
          "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for x in rows:
        if not x["ok"]:
            md.append(f"| {x['r']} | {x['dofs']:,} | {x['pairs']} | {x['threads']} | failed: {x['error']} "
                      "| | | | | | | | |")
            continue
        ratio = x["condensation"] / x["factorization"] if x["factorization"] > 0 else None
        md.append(f"| {x['r']} | {x['dofs']:,} | {x['pairs']} | {x['threads']} | {fmt(x['assembly'])} "
                  f"| {fmt(x['factorization'])} | {fmt(x['condensation'])} | {fmt(ratio)} | {fmt(x['lcp'])} "
                  f"| {fmt(x['recovery'])} | {fmt(x['wall'])}{dagger(x)} | {x['peak_mb']:.0f} | {x['pivots']:,} |")
    return md


def growth_lines(rows: list[dict], threads: list[int]) -> list[str]:
    md = ["", f"Fitted growth exponent e (seconds ~ DOFs^e, least squares over the rungs from "
          f"{FIT_MIN_DOFS:.0e} DOFs up):", "",
          "| threads | " + " | ".join(STAGES + ["peak MB"]) + " |",
          "|---:|" + "---:|" * (len(STAGES) + 1)]
    for t in threads:
        g = growth(rows, t)
        md.append(f"| {t} | " + " | ".join("-" if g[k] is None else f"{g[k]:.2f}" for k in STAGES + ["peak_mb"]) + " |")
    return md


def threads_lines(rows: list[dict]) -> list[str]:
    """Two threads over one, per rung and stage (< 1: two threads are faster)."""
    by = {(x["r"], x["threads"]): x for x in rows if x["ok"]}
    rs = sorted({r for r, t in by if (r, 1) in by and (r, 2) in by})
    if not rs:
        return []
    md = ["", "Two threads over one (time ratio; < 1: two threads are faster):", "",
          "| r | DOFs | " + " | ".join(["factorisation", "condensation", "recovery", "wall"]) + " |",
          "|---:|---:|---:|---:|---:|---:|"]
    for r in rs:
        a, b = by[(r, 1)], by[(r, 2)]
        md.append(f"| {r} | {a['dofs']:,} | " + " | ".join(
            fmt(b[k] / a[k]) if a[k] > 0 else "-" for k in ["factorization", "condensation", "recovery", "wall"]) + " |")
    return md


def baseline_lines(rows: list[dict], base: dict, label: str) -> list[str]:
    """This run against an earlier one (same r and threads)."""
    old = {(x["r"], x["threads"]): x for x in base["rows"] if x["ok"]}
    md = ["", f"Against {base.get('label') or 'the baseline'} ({base['machine'].get('git', '?')}, "
          f"{base['machine'].get('date', '?')}): old / {label}", "",
          "| r | DOFs | threads | factorisation | condensation | cond./fact. | wall | peak MB |",
          "|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for x in rows:
        o = old.get((x["r"], x["threads"]))
        if not (x["ok"] and o):
            continue
        rat = lambda d: fmt(d["condensation"] / d["factorization"]) if d["factorization"] > 0 else "-"  # noqa: E731
        md.append(f"| {x['r']} | {x['dofs']:,} | {x['threads']} | {fmt(o['factorization'])} / {fmt(x['factorization'])} "
                  f"| {fmt(o['condensation'])} / {fmt(x['condensation'])} | {rat(o)} / {rat(x)} "
                  f"| {fmt(o['wall'])} / {fmt(x['wall'])} | {o['peak_mb']:.0f} / {x['peak_mb']:.0f} |")
    return md


def target_lines(rows: list[dict]) -> tuple[list[str], dict]:
    md = ["", "Targets (stated, not asserted):", ""]
    tg: dict = {}
    big = [x for x in rows if x["ok"] and x["dofs"] >= FIT_MIN_DOFS]
    worst = max(big, key=lambda x: x["condensation"] / max(x["factorization"], 1e-12), default=None)
    if worst:
        q = worst["condensation"] / worst["factorization"]
        tg["condensation_le_factorisation"] = {"worst_ratio": q, "at_r": worst["r"], "threads": worst["threads"],
                                               "met": q <= 1.0}
        md.append(f"- condensation <= 1x factorisation at every size from 1e4 DOFs up: worst "
                  f"{q:.2f} (r = {worst['r']}, {worst['threads']} thread(s)) -> {'met' if q <= 1.0 else 'NOT met'}")
    top = [x for x in rows if x["ok"] and x["dofs"] >= 0.9e6]
    if top:
        best = min(top, key=lambda x: x["wall"])
        ok_t, ok_m = best["wall"] <= 30.0, best["peak_mb"] <= 4096.0
        tg["1e6_wall_le_30s_peak_le_4GB"] = {"r": best["r"], "threads": best["threads"], "wall": best["wall"],
                                             "peak_mb": best["peak_mb"], "met": ok_t and ok_m}
        md.append(f"- the ~10^6-DOF, {best['pairs']}-pair, 10-increment solve <= 30 s wall with peak <= 4 GB: "
                  f"{best['wall']:.1f} s, {best['peak_mb']:.0f} MB ({best['threads']} thread(s)) -> "
                  f"{'met' if ok_t and ok_m else 'NOT met'} (LCP {best['lcp']:.1f} s of it)")
    else:
        md.append("- the ~10^6-DOF solve: not run")
    return md, tg


def parse_args(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help=f"only r <= {QUICK_MAX_R}")
    ap.add_argument("--r", type=int, nargs="+", default=LADDER, help=f"refinements (default {LADDER})")
    ap.add_argument("--threads", type=int, nargs="+", default=THREADS, help="thread counts (default 1 2)")
    ap.add_argument("--stop-after", type=float, default=600.0,
                    help="do not start a rung predicted to take longer (s, default 600)")
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds allowed to one child (default 900)")
    ap.add_argument("--memory-limit-mb", type=float, default=16000.0,
                    help="the scenes' solver.memory_limit_mb (default 16000)")
    ap.add_argument("--attempts", type=int, default=3,
                    help="runs disturbed by builds or other load are retried up to this many times (default 3)")
    ap.add_argument("--label", default="", help="name of this run (results/scale_<label>.json)")
    ap.add_argument("--baseline", type=Path, help="an earlier run's JSON to compare against")
    ap.add_argument("--write-doc", action="store_true", help="fill the generated:scale part of docs/benchmarks.md")
    ap.add_argument("--no-write", action="store_true", help="do not write benchmarks/results/")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    return ap.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.worker:
        worker(json.loads(args.worker))
        return 0
    if args.quick:
        args.r = [r for r in args.r if r <= QUICK_MAX_R]
    _common.ATTEMPTS = max(1, args.attempts)
    info = machine()
    cmd = "python benchmarks/scale.py" + (" --quick" if args.quick else "") + \
        (f" --r {' '.join(map(str, args.r))}" if args.r != LADDER and not args.quick else "")
    head = header_lines("Scale benchmark (benchmarks/scale.py)", info)
    head += [f"- Example 1 refined by r (8r x 7r Q8), mu = {MU}, {INCREMENTS} increments, Lemke; "
             f"threads {', '.join(map(str, args.threads))} (RAYON_NUM_THREADS)",
             f"- command: `{cmd}`"]
    print("\n".join(head) + "\n", flush=True)
    t0 = time.perf_counter()
    rows, stopped = run_ladder(args)
    total = time.perf_counter() - t0
    body = ["Seconds per stage (the core's timings; LCP = building r and M plus Lemke), wall = build + "
            "set-up + solve in the child, peak = the child's VmHWM.", ""]
    body += table(rows)
    if any(x.get("disturbed") for x in rows):
        body += ["", "† other processes used the CPUs during the run after all attempts: suspect (too slow)."]
    if stopped:
        body += ["", f"Ladder stopped: {stopped}."]
    body += growth_lines(rows, args.threads) + threads_lines(rows)
    tl, tg = target_lines(rows)
    body += tl
    base = json.loads(args.baseline.read_text()) if args.baseline else None
    if base:
        body += baseline_lines(rows, base, args.label or "this run")
    md = head + [f"- total wall time: {total:.0f} s", ""] + body
    print("\n".join(body))
    if not args.no_write:
        stem = "scale" + (f"_{args.label}" if args.label else "")
        data = {"benchmark": "scale", "label": args.label, "machine": info, "mu": MU, "increments": INCREMENTS,
                "args": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items() if k != "worker"},
                "rows": rows, "stopped": stopped, "targets": tg,
                "growth": {str(t): growth(rows, t) for t in args.threads}, "total_wall_s": total}
        mdp, jsp = write_results(stem, "\n".join(md), data)
        print(f"wrote {mdp} and {jsp}")
    if args.write_doc:
        doc_md = [f"- {info['cpu']}, {info['cores']} cores, {info['memory_gb']} GB; {info['date']}; "
                  f"git {info['git']}; `{cmd}`", ""] + body
        # the other parts of benchmarks.md are accuracy_speed.py's, calculix.py's, mortar_convergence.py's
        # and lcp_methods.py's
        update_doc_part(DOC, "scale", "\n".join(doc_md))
        print(f"updated {DOC}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
