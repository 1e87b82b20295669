"""Large contact problems: Lemke's method against the exact active-set method,
side by side in one run, on Example 1 refined along the contact (51 to 4001 pairs).

Regenerate ``benchmarks/results/lcp_methods.{md,json}``, the chart
``docs/img/lcp_methods.png`` and the part ``generated:lcp_methods`` of
``docs/benchmarks.md`` with::

    python benchmarks/lcp_methods.py --write-doc      # 51 ... 4001 pairs (~15 min)
    python benchmarks/lcp_methods.py --quick          # up to 501 pairs

(from the repository root, after ``pip install .``). Each size runs in its own
child process: ``Problem.setup()`` once, then ``Problem.solve(0.3, 10, options)``
with Lemke alone, the active set alone (``fallback = false``: the method's own
answer, verified, or its error) and the default configuration (which picks the
method by size and falls back on the others). Per increment the core reports the
contact stage's seconds (``lcp_seconds``), Lemke's pivots and the active set's
iterations; "first" is the first increment (a cold start), "warm" the median
of increments 3-10 (the sets, or the basis, carried from the increment before).
Lemke is not run beyond ``--lemke-max-pairs`` (its cold increment grows like
pairs³ and its basis drifts past ~1750 pairs: docs/benchmarks.md).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import ROOT, fmt, header_lines, machine, peak_rss_mb, run_guarded, update_doc_part, write_results  # noqa: E402

MU = 0.3
INCREMENTS = 10
# nx along x -> 2 nx + 1 pairs
NX = [25, 50, 100, 250, 500, 1000, 2000]
QUICK_NX = [25, 50, 100, 250]
MARK = "RESULT "
DOC = ROOT / "docs" / "benchmarks.md"
FIG = ROOT / "docs" / "img" / "lcp_methods.png"
RUNS = {"lemke": {"method": "lemke", "fallback": False},
        "active_set": {"method": "active_set", "fallback": False},
        "default": {}}


def worker(spec: dict) -> None:
    from thermocontact import catalogue
    from thermocontact.build import build_problem

    def emit(kind, d):
        print(MARK + json.dumps({"kind": kind, **d}), flush=True)

    sc = catalogue.example("example1", values={
        "bodies.plate.mesh.nx": spec["nx"], "bodies.plate.mesh.ny": 6,
        "bodies.plate.mesh.grading_y": 0.5, "solver.memory_limit_mb": spec["memory_limit_mb"]})
    built = build_problem(sc)
    pb = built.problem
    t0 = time.perf_counter()
    pb.setup()
    emit("setup", {"pairs": built.n_pairs, "setup_s": time.perf_counter() - t0})
    for name, opts in RUNS.items():
        if name == "lemke" and built.n_pairs > spec["lemke_max_pairs"]:
            emit(name, {"skipped": f"not run beyond {spec['lemke_max_pairs']} pairs"})
            continue
        t0 = time.perf_counter()
        try:
            r = pb.solve(MU, INCREMENTS, dict(opts))
        except Exception as e:  # the method's refusal is a result of the study
            emit(name, {"error": f"{type(e).__name__}: {str(e).splitlines()[0][:300]}",
                        "wall_s": time.perf_counter() - t0})
            continue
        t = [float(v) for v in r["lcp_seconds"]]
        emit(name, {"wall_s": time.perf_counter() - t0, "lcp_seconds": t,
                    "first_s": t[0], "warm_s": statistics.median(t[2:]) if len(t) > 2 else None,
                    "pivots": [int(v) for v in r["pivots"]], "iterations": [int(v) for v in r["iterations"]],
                    "methods": sorted(set(str(m) for m in r["method_used"])),
                    "normal_force": float(r["P"][-1].sum()),
                    "timings": {k: float(v) for k, v in dict(r["timings"]).items()}})
    emit("done", {"peak_mb": peak_rss_mb()})


def run_case(nx: int, args) -> dict:
    spec = {"nx": nx, "memory_limit_mb": args.memory_limit_mb, "lemke_max_pairs": args.lemke_max_pairs}
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", json.dumps(spec)]
    p = run_guarded(cmd, args.case_timeout)
    res = {"nx": nx, "pairs": 2 * nx + 1, "timed_out": p["timed_out"], "child_wall_s": p["wall_s"]}
    for line in p["stdout"].splitlines():
        if line.startswith(MARK):
            d = json.loads(line[len(MARK):])
            res[d.pop("kind")] = d
    if "done" not in res:
        lines = [ln.strip() for ln in p["stderr"].strip().splitlines() if ln.strip()]
        res["error"] = f"timed out after {args.case_timeout:.0f} s" if p["timed_out"] else (lines[-1] if lines else "no output")[-300:]
    return res


def outcome(d: dict | None) -> str:
    if not d:
        return "-"
    if "skipped" in d:
        return "not run"
    if "error" in d:
        return d["error"].split(":")[0]
    return "verified"


def ms(v) -> str:
    return "-" if v is None else fmt(v * 1e3)


def sec(v) -> str:
    return "-" if v is None else fmt(v)


def ratio(a: dict | None, b: dict | None, key: str) -> str:
    if not a or not b or a.get(key) is None or b.get(key) is None or b[key] <= 0:
        return "-"
    return f"{a[key] / b[key]:.2f}"


def table(rows: list[dict]) -> list[str]:
    out = ["| pairs | Lemke: first s | Lemke: warm ms | Lemke | active set: first s (iterations) | active set: warm ms | active set | "
           "first: Lemke / active set | warm: Lemke / active set | default: first s, warm ms, method | set-up s | peak MB |",
           "|---:|---:|---:|---|---:|---:|---|---:|---:|---|---:|---:|"]
    for r in rows:
        lk, a, d = r.get("lemke"), r.get("active_set"), r.get("default")
        it = f" ({a['iterations'][0]})" if a and "iterations" in a else ""
        dflt = "-" if not d or "error" in d else f"{sec(d['first_s'])}, {ms(d['warm_s'])}, {'/'.join(d['methods'])}"
        if d and "error" in d:
            dflt = outcome(d)
        out.append(f"| {r['pairs']} | {sec(lk and lk.get('first_s'))} | {ms(lk and lk.get('warm_s'))} | {outcome(lk)} | "
                   f"{sec(a and a.get('first_s'))}{it} | {ms(a and a.get('warm_s'))} | {outcome(a)} | "
                   f"{ratio(lk, a, 'first_s')} | {ratio(lk, a, 'warm_s')} | {dflt} | "
                   f"{sec(r.get('setup', {}).get('setup_s'))} | {fmt(r.get('done', {}).get('peak_mb'))} |")
    return out


def figure(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 4.6))
    for name, color in (("lemke", "C0"), ("active_set", "C1")):
        for key, style, label in (("first_s", "-o", "first increment (cold)"), ("warm_s", "--s", "warm increment (median 3-10)")):
            pts = [(r["pairs"], r[name][key]) for r in rows if r.get(name) and r[name].get(key)]
            if pts:
                ax.loglog(*zip(*pts), style, color=color, label=f"{name.replace('_', ' ')}: {label}")
        bad = [r["pairs"] for r in rows if r.get(name) and "error" in r[name]]
        for x in bad:
            ax.axvline(x, color=color, ls=":", lw=1)
            ax.annotate(f"{name.replace('_', ' ')} refused", (x, 0.02), color=color, rotation=90, fontsize=8,
                        xytext=(3, 0), textcoords="offset points")
    ax.set_xlabel("contact pairs (Example 1 refined, μ = 0.3)")
    ax.set_ylabel("contact stage per increment (s)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Lemke against the active set, same problems, one run")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="only up to 501 pairs")
    ap.add_argument("--nx", type=int, nargs="+", help=f"elements along x (default {' '.join(map(str, NX))})")
    ap.add_argument("--lemke-max-pairs", type=int, default=2001, help="Lemke is not run beyond (default 2001)")
    ap.add_argument("--case-timeout", type=float, default=1500.0, help="seconds per size (default 1500)")
    ap.add_argument("--memory-limit-mb", type=float, default=16384.0, help="Problem memory limit (default 16384)")
    ap.add_argument("--write-doc", action="store_true", help="also fill generated:lcp_methods in docs/benchmarks.md and the chart")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        worker(json.loads(args.worker))
        return 0
    nxs = args.nx or (QUICK_NX if args.quick else NX)
    info = machine()
    t0 = time.perf_counter()
    rows = []
    for nx in nxs:
        r = run_case(nx, args)
        rows.append(r)
        print("\n".join(table([r])[2:]), flush=True)
    total = time.perf_counter() - t0
    cmd = "python benchmarks/lcp_methods.py" + (" --quick" if args.quick else "")
    body = table(rows)
    md = header_lines("Lemke against the active set on large contact problems", info) + ["", f"`{cmd}`, {total:.0f} s", ""] + body
    write_results("lcp_methods", "\n".join(md), {"benchmark": "lcp_methods", "machine": info, "mu": MU,
                                                 "increments": INCREMENTS, "rows": rows, "total_s": total})
    if args.write_doc:
        figure(rows, FIG)
        doc = [f"- {info['cpu']}, {info['cores']} cores; {info['date']}; git {info['git']}; `{cmd} --write-doc`, {total:.0f} s", ""] + body
        update_doc_part(DOC, "lcp_methods", "\n".join(doc))
        print(f"updated {DOC} and {FIG}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
