"""LCP benchmark: Lemke time and pivots per load increment, warm start (default)
against cold start, for Example 1, Example 2 and refined Example 1 meshes.

Regenerate the numbers in ``benchmarks/results/lcp.{md,json}`` with::

    python benchmarks/lcp.py            # refined meshes from ~50 up to ~2000 pairs
    python benchmarks/lcp.py --quick    # refined meshes up to ~200 pairs

(from the repository root, after ``pip install -e . --no-build-isolation``;
``--help`` lists the knobs).

Cases, all at mu = 0.3 with 10 load increments:

* ``example1`` / ``example2``: the scenes ``python/thermocontact/scenes/example{1,2}.toml``,
  loaded with ``thermocontact.load_scene`` and turned into a ``Problem`` with
  ``thermocontact.build.build`` (what ``run_scene`` does).
* ``example1 refined``: Example 1 (``thermocontact.catalogue.example``) with nx Q8
  elements along x (2 nx + 1 pairs) and ``--ny`` elements along y graded toward
  the contact edge y = 10 (``--grading-y`` < 1 shrinks them toward +y).

Every case runs in its own child process: ``Problem.setup()``, then
``Problem.solve(0.3, 10)`` (warm start, the default) and
``Problem.solve(0.3, 10, {"warm_start": False})`` on the same set-up problem.
Per increment the core reports ``lcp_seconds`` (Lemke alone), ``pivots`` and
``restarts``. The refined ladder stops growing once an increment takes longer than
``--stop-after`` seconds (or a case hits ``--case-timeout``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common  # noqa: E402
from _common import fmt, header_lines, machine, peak_rss_mb, run_guarded, write_results  # noqa: E402

MU = 0.3
INCREMENTS = 10
# nx along x -> 2 nx + 1 pairs: 51, 101, 201, 501, 1001, 2001
REFINED_NX = [25, 50, 100, 250, 500, 1000]
QUICK_MAX_PAIRS = 210
MARK = "RESULT "


# ------------------------------------------------------------------ problems
def scene_problem(name: str):
    from thermocontact import catalogue
    from thermocontact.build import build_problem

    scene = catalogue.example(name)
    built = build_problem(scene)
    return built.problem, scene.solver.options(), built.n_pairs, sum(b.mesh.n_nodes for b in built.bodies)


def refined_problem(nx: int, ny: int, grading_y: float, memory_limit_mb: float):
    from thermocontact import catalogue
    from thermocontact.build import build_problem

    sc = catalogue.example("example1", values={
        "bodies.plate.mesh.nx": nx, "bodies.plate.mesh.ny": ny,
        "bodies.plate.mesh.grading_y": grading_y, "solver.memory_limit_mb": memory_limit_mb})
    built = build_problem(sc)
    return built.problem, {}, built.n_pairs, built.bodies[0].mesh.n_nodes


def summarise(r: dict, wall: float) -> dict:
    import numpy as np

    t = np.asarray(r["lcp_seconds"], float)
    piv = np.asarray(r["pivots"], np.int64)
    rs = np.asarray(r["restarts"], np.int64)
    warm = np.asarray(r["warm"], bool)
    status = np.asarray(r["status"])
    tim = {k: float(v) for k, v in dict(r["timings"]).items()}
    return {"lcp_size": int(r["lcp_size"]), "friction_rows": int(r.get("friction_rows", -1)),
            "thermal_rows": int(r.get("thermal_rows", -1)),
            "lcp_seconds": t.tolist(), "pivots": piv.tolist(), "restarts": rs.tolist(),
            "warm": warm.tolist(), "total_pivots": int(piv.sum()), "total_restarts": int(rs.sum()),
            "mean_s": float(t.mean()), "max_s": float(t.max()), "first_s": float(t[0]),
            "solve_wall_s": wall, "timings": tim,
            "closed_pairs_last": int((status[-1] != 0).sum()),
            "max_residual": float(np.max(r["residual"]))}


REPEAT_BELOW_S = 1.0  # a case whose warm + cold solve takes less is repeated
REPEATS = 5           # (per-increment minimum over the repeats is reported)


def combine(runs: list[dict]) -> dict:
    """Per-increment minimum time over repeated solves of one mode."""
    import numpy as np

    d = dict(runs[0])
    t = np.min(np.array([r["lcp_seconds"] for r in runs]), axis=0)
    d.update(lcp_seconds=t.tolist(), mean_s=float(t.mean()), max_s=float(t.max()), first_s=float(t[0]),
             solve_wall_s=min(r["solve_wall_s"] for r in runs), repeats=len(runs),
             deterministic=all(r["pivots"] == runs[0]["pivots"] for r in runs))
    return d


def worker(spec: dict) -> None:
    """Set up one case and solve it warm, then cold; RESULT lines (a later line of
    the same kind supersedes an earlier one)."""
    def emit(kind, d):
        print(MARK + json.dumps({"kind": kind, **d}), flush=True)

    deadline = time.perf_counter() + spec.get("budget_s", float("inf"))
    t0 = time.perf_counter()
    if spec["kind"] == "scene":
        pb, opts, pairs, nodes = scene_problem(spec["scene"])
    else:
        pb, opts, pairs, nodes = refined_problem(spec["nx"], spec["ny"], spec["grading_y"],
                                                 spec["memory_limit_mb"])
    build_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    st = pb.setup()
    emit("setup", {"pairs": pairs, "nodes": nodes, "build_s": build_s,
                   "setup_wall_s": time.perf_counter() - t0,
                   "setup": {k: v for k, v in st.items() if isinstance(v, float)}})
    if spec.get("probe"):
        # one cold increment at the full load (lambda = 1): what one increment costs
        o = dict(opts, warm_start=False)
        t0 = time.perf_counter()
        r = pb.solve(MU, 1, o)
        emit("probe", summarise(r, time.perf_counter() - t0))
        emit("done", {"peak_mb": peak_rss_mb()})
        return
    runs = {"warm": [], "cold": []}
    first_call = None
    for rep in range(REPEATS):
        rep_wall = 0.0
        for mode, warm in (("warm", True), ("cold", False)):
            if mode == "cold" and rep == 0:
                pred = INCREMENTS * runs["warm"][0]["first_s"]
                if time.perf_counter() + pred > deadline:
                    emit("cold_skipped", {"predicted_s": pred, "reason":
                         f"cold run predicted {pred:.0f} s (10 x the first increment) > the time left"})
                    break
            o = dict(opts, warm_start=warm)
            t0 = time.perf_counter()
            r = pb.solve(MU, INCREMENTS, o)
            wall = time.perf_counter() - t0
            rep_wall += wall
            d = summarise(r, wall)
            if first_call is None:
                first_call = d["first_s"]
            runs[mode].append(d)
            if rep == 0:
                emit(mode, dict(d, first_call_s=first_call))
        if not runs["cold"] or rep_wall >= REPEAT_BELOW_S or time.perf_counter() > deadline:
            break
    for mode in ("warm", "cold"):
        if runs[mode]:
            emit(mode, dict(combine(runs[mode]), first_call_s=first_call))
    emit("done", {"peak_mb": peak_rss_mb()})


def run_case(spec: dict, timeout: float) -> dict:
    """One case in a child process (re-run if a build disturbed it)."""
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", json.dumps(spec)]
    p = run_guarded(cmd, timeout)
    res = {"spec": spec, "child_wall_s": p["wall_s"], "timed_out": p["timed_out"],
           "returncode": p["returncode"], "attempts": p["attempt"],
           "disturbed_by_builds": p["disturbed"], "foreign_cpu_share": p["foreign_cpu_share"], "child_cpu_s": p["child_cpu_s"], "waited_for_builds_s": p["waited_for_builds_s"]}
    for line in p["stdout"].splitlines():
        if line.startswith(MARK):
            d = json.loads(line[len(MARK):])
            res[d.pop("kind")] = d
    if p["timed_out"]:
        res["error"] = f"case timed out after {timeout:.0f} s"
    elif "done" not in res:
        lines = [ln.strip() for ln in p["stderr"].strip().splitlines() if ln.strip()]
        # the exception line (its class and message), not the traceback
        res["error"] = (lines[-1] if lines else f"exit code {p['returncode']}")[-600:]
    return res


# ------------------------------------------------------------------ report
def cell(d: dict | None, key: str, f=fmt) -> str:
    return f(d[key]) if d and key in d else "-"


def ms(v) -> str:
    return fmt(v * 1e3)


def parse_args(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="refined meshes only up to ~200 pairs")
    ap.add_argument("--nx", type=int, nargs="+", metavar="NX",
                    help=f"elements along x of the refined meshes (default {' '.join(map(str, REFINED_NX))})")
    ap.add_argument("--ny", type=int, default=6, help="elements along y of the refined meshes (default 6)")
    ap.add_argument("--grading-y", type=float, default=0.5,
                    help="ratio of consecutive element heights along +y (<1 shrinks toward the "
                         "contact edge y = 10; default 0.5)")
    ap.add_argument("--stop-after", type=float, default=60.0,
                    help="stop growing the pair count once one increment takes longer (s, default 60)")
    ap.add_argument("--case-timeout", type=float, default=300.0,
                    help="seconds allowed to one case (setup + warm + cold solve; default 300)")
    ap.add_argument("--budget", type=float, default=330.0,
                    help="seconds for the measured part of the run (default 330; waits for builds "
                         "and disturbed re-runs not counted): a refined case predicted not to "
                         "fit runs as a single-increment probe, a cold run predicted not to fit is skipped")
    ap.add_argument("--memory-limit-mb", type=float, default=8192.0,
                    help="Problem memory limit for the refined meshes (default 8192)")
    ap.add_argument("--attempts", type=int, default=5,
                    help="runs of a stage disturbed by a cargo/rustc/maturin build are retried up to "
                         "this many times in all (default 5)")
    ap.add_argument("--no-write", action="store_true", help="do not write benchmarks/results/")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    return ap.parse_args(argv)


def case_list(args: argparse.Namespace, nxs: list[int]) -> list[tuple[str, dict]]:
    """The paper's two scenes, then the refined Example 1 ladder."""
    cases = [("Example 1", {"kind": "scene", "scene": "example1"}),
             ("Example 2", {"kind": "scene", "scene": "example2"})]
    cases += [(f"Ex. 1 refined nx={nx}", {"kind": "refined", "nx": nx, "ny": args.ny,
                                          "grading_y": args.grading_y,
                                          "memory_limit_mb": args.memory_limit_mb}) for nx in nxs]
    return cases


def predict(history: list[tuple[int, float]], pairs: int) -> float | None:
    """One cold increment at `pairs`, from a power law through the last two refined cases
    of ``history`` ((pairs, seconds of one cold increment) of the refined cases run)."""
    import math

    if len(history) < 2:
        return None
    (n1, t1), (n2, t2) = history[-2], history[-1]
    e = math.log(t2 / t1) / math.log(n2 / n1) if t1 > 0 and t2 > 0 and n2 != n1 else 3.0
    return t2 * (pairs / n2) ** e


def run_ladder(cases: list[tuple[str, dict]], args: argparse.Namespace) -> tuple[list[dict], str | None, float]:
    """Run the cases in order within the time budget; the refined ladder stops growing
    once a case is too slow (or predicted to be). Returns (results, why it stopped or
    None, seconds of the accepted child runs)."""
    results = []
    stopped = None
    history: list[tuple[int, float]] = []
    used = 0.0  # seconds of the accepted (undisturbed or last) child runs
    for label, spec in cases:
        if stopped and spec["kind"] == "refined":
            results.append({"label": label, "spec": spec, "skipped": stopped})
            print(f"{label}: skipped ({stopped})", flush=True)
            continue
        left = args.budget - used
        spec = dict(spec, budget_s=max(left - 5.0, 1.0))
        pred = predict(history, 2 * spec["nx"] + 1) if spec["kind"] == "refined" else None
        if pred is not None and pred > left - 5.0:
            stopped = (f"nx = {spec['nx']} ({2 * spec['nx'] + 1} pairs) not run: one cold increment is "
                       f"predicted to take ~{pred:.0f} s (power law through the last two refined cases)"
                       + (f", > {args.stop_after:.0f} s" if pred > args.stop_after else "")
                       + f", more than the {left:.0f} s of budget left")
            results.append({"label": label, "spec": spec, "skipped": stopped, "predicted_increment_s": pred})
            print(f"{label}: {stopped}", flush=True)
            continue
        if pred is not None:
            # warm run ~ 1.7 first increments, cold run ~ 10, plus set-up
            if 1.7 * pred > left:
                spec["probe"] = True
                spec["probe_reason"] = (f"predicted {pred:.0f} s per cold increment: the 10-increment warm "
                                        f"run alone would not fit the {left:.0f} s left")
        if left < 5.0:
            results.append({"label": label, "spec": spec, "skipped": "time budget used up"})
            print(f"{label}: skipped (time budget used up)", flush=True)
            continue
        r = run_case(spec, min(args.case_timeout, max(left, 30.0)))
        used += r["child_wall_s"]
        r["label"] = label
        results.append(r)
        print(case_line(label, r, spec), flush=True)
        if spec["kind"] == "refined":
            stopped = _ladder_step(r, spec, args, history, stopped)
    return results, stopped, used


def case_line(label: str, r: dict, spec: dict) -> str:
    """The progress line of one case."""
    s, w, c, pr = r.get("setup"), r.get("warm"), r.get("cold"), r.get("probe")
    line = f"{label}: " + (f"{s['pairs']} pairs, " if s else "")
    if w:
        line += f"LCP n = {w['lcp_size']}, warm {w['total_pivots']} pivots / mean {ms(w['mean_s'])} ms"
    if c:
        line += f", cold {c['total_pivots']} pivots / mean {ms(c['mean_s'])} ms"
    if "cold_skipped" in r:
        line += f", cold skipped ({r['cold_skipped']['reason']})"
    if pr:
        line += (f"LCP n = {pr['lcp_size']}, single-increment probe ({spec['probe_reason']}): "
                 f"{pr['first_s']:.2f} s, {pr['total_pivots']} pivots")
    if "error" in r:
        line += f"  [{r['error']}]"
    return line


def _ladder_step(r: dict, spec: dict, args: argparse.Namespace, history: list, stopped: str | None) -> str | None:
    """Record a refined case's cold increment time; why the ladder stops here, if it does."""
    s, w, c, pr = r.get("setup"), r.get("warm"), r.get("cold"), r.get("probe")
    one = (c or {}).get("first_s") or (pr or {}).get("first_s") or (w or {}).get("first_s")
    if one and s:
        history.append((s["pairs"], one))
    worst = max([d["max_s"] for d in (w, c, pr) if d] or [0.0])
    if not stopped:
        if worst > args.stop_after:
            stopped = (f"an increment at {s['pairs'] if s else '?'} pairs (nx = {spec['nx']}) took "
                       f"{worst:.1f} s > {args.stop_after:.0f} s")
        elif r.get("timed_out") or "error" in r:
            stopped = f"nx = {spec['nx']}: {r.get('error', 'failed')}"
        elif pr:
            stopped = f"nx = {spec['nx']} could only be probed ({spec['probe_reason']})"
        r["stop_reason"] = stopped
    return stopped


TABLE_INTRO = [
    "## Time and pivots per increment, warm vs cold start", "",
    "Times are the core's `lcp_seconds` (Lemke alone) per increment, in ms. 'first w/c' is",
    "increment 1 of the warm / the cold run, which starts cold in both. A case whose warm + cold",
    "solves take under 1 s is repeated up to 5 times and the per-increment minimum is shown;",
    "'1st call' is increment 1 of the very first solve on the freshly set-up Problem (the warm",
    "run, solved first), which carries a one-off overhead. Pivot ratio = cold / warm total pivots",
    "over the 10 increments. 'n' is the LCP size; 'closed' the pairs in contact at the last",
    "increment; 'setup' is `Problem.setup()` wall time in s.",
    "",
    "| case | pairs | n | closed | pivots warm | pivots cold | ratio | restarts w/c "
    "| mean warm | max warm | mean cold | max cold | first w/c | 1st call | setup |",
    "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]


def table_lines(results: list[dict], stopped: str | None) -> list[str]:
    """The table of every case, its footnotes and the per-increment detail."""
    md = list(TABLE_INTRO)
    for r in results:
        md.append(table_row(r))
    failed = [r for r in results if "error" in r]
    if failed:
        md.append("")
        for r in failed:
            md.append(f"‡ {r['label']}: {r['error']}")
    for r in results:
        if "cold_skipped" in r:
            md.append(f"\n{r['label']}: cold run skipped: {r['cold_skipped']['reason']}.")
        if r.get("probe"):
            md.append(f"\n{r['label']}: only probed ({r['spec']['probe_reason']}).")
    if any(r.get("disturbed_by_builds") for r in results):
        md += ["", "† measured while cargo/rustc/maturin builds or other processes (> 15 % of the CPUs) "
               "were running, after all attempts to "
               "find a quiet moment: the times are suspect (too slow)."]
    md += ["", "Per-increment detail (ms / pivots), increments 1..10:", ""]
    for r in results:
        for mode in ("warm", "cold"):
            d = r.get(mode)
            if d:
                md.append(f"- {r['label']} {mode}: "
                          + ", ".join(f"{ms(t)}/{p}" for t, p in zip(d["lcp_seconds"], d["pivots"])))
    if stopped:
        md += ["", f"Refined ladder stopped: {stopped}."]
    return md


def table_row(r: dict) -> str:
    if "skipped" in r:
        return (f"| {r['label']} | {2 * r['spec']['nx'] + 1 if 'nx' in r['spec'] else '-'} | | | skipped: {r['skipped']} "
                "| | | | | | | | | | |")
    s, w, c, pr = r.get("setup"), r.get("warm"), r.get("cold"), r.get("probe")
    if pr:
        return (f"| {r['label']} | {cell(s, 'pairs')} | {pr['lcp_size']} | {pr['closed_pairs_last']} "
                f"| probe only: 1 cold increment at lambda = 1, {pr['total_pivots']} pivots, "
                f"{fmt(pr['first_s'])} s | | | | | | | | | | {fmt(s['setup_wall_s']) if s else '-'} |")
    ratio = (c["total_pivots"] / w["total_pivots"]) if (w and c and w["total_pivots"]) else None
    cold_txt = "skipped" if "cold_skipped" in r else "-"
    cc = (lambda key, f=fmt: cell(c, key, f)) if c else (lambda key, f=fmt: cold_txt)
    row = (f"| {r['label']} | {cell(s, 'pairs')} | {cell(w or c, 'lcp_size')} | {cell(w or c, 'closed_pairs_last')} "
           f"| {cell(w, 'total_pivots')} | {cc('total_pivots')} | {fmt(ratio)} "
           f"| {cell(w, 'total_restarts')}/{cc('total_restarts')} "
           f"| {cell(w, 'mean_s', ms)} | {cell(w, 'max_s', ms)} | {cc('mean_s', ms)} "
           f"| {cc('max_s', ms)} | {cell(w, 'first_s', ms)}/{cc('first_s', ms)} "
           f"| {cell(w, 'first_call_s', ms)} | {fmt(s['setup_wall_s']) if s else '-'} |")
    if r.get("disturbed_by_builds"):
        row += " †"
    if "error" in r:
        row += " ‡"
    return row


def target_lines(results: list[dict], quick: bool) -> tuple[list[str], dict]:
    """The stated targets (not asserted) and whether this run met them."""
    md = ["", "## Targets (stated, not asserted)", ""]
    tg = {}
    paper = [r for r in results if r.get("spec", {}).get("kind") == "scene" and r.get("warm")]
    for r in paper:
        w, c = r["warm"], r.get("cold")
        worst = max(w["max_s"], c["max_s"] if c else 0.0)
        ok = worst <= 1e-3
        tg[f"{r['label']}_le_1ms"] = {"max_warm_s": w["max_s"], "mean_warm_s": w["mean_s"],
                                       "max_cold_s": c["max_s"] if c else None,
                                       "first_call_s": w.get("first_call_s"), "met": ok}
        md.append(f"- <= 1 ms per increment at the paper's size ({r['label']}, {r['setup']['pairs']} pairs): "
                  f"max {ms(w['max_s'])} ms warm, {ms(c['max_s']) if c else '-'} ms cold -> "
                  f"{'met' if ok else 'NOT met'}; the very first increment on a fresh Problem took "
                  f"{ms(w['first_call_s'])} ms")
    k1000 = [r for r in results if r.get("setup") and 900 <= r["setup"]["pairs"] <= 1100]
    if k1000:
        r = k1000[0]
        c = r.get("cold") or r.get("probe")
        if c:
            ok = c["max_s"] <= 2.0
            tg["cold_le_2s_at_1000_pairs"] = {"pairs": r["setup"]["pairs"], "max_cold_s": c["max_s"],
                                              "mean_cold_s": c["mean_s"], "met": ok}
            md.append(f"- <= 2 s per increment at 1000 pairs from a cold start ({r['setup']['pairs']} pairs): "
                      f"cold max {fmt(c['max_s'])} s, mean {fmt(c['mean_s'])} s -> {'met' if ok else 'NOT met'}")
        else:
            w = r.get("warm")
            md.append("- <= 2 s per increment at 1000 pairs from a cold start: cold run not done"
                      + (f"; the warm run's first increment (a cold start) took {fmt(w['first_s'])} s "
                         f"-> {'met' if w['first_s'] <= 2 else 'NOT met'} for that increment" if w else "")
                      + (f" ({r.get('error')})" if r.get("error") else ""))
    else:
        md.append("- <= 2 s per increment at 1000 pairs from a cold start: no case with ~1000 pairs was run"
                  + (" (--quick)" if quick else ""))
    bad, good = [], []
    for r in results:
        w, c = r.get("warm"), r.get("cold")
        if w and c and w["total_pivots"]:
            (good if c["total_pivots"] >= 3 * w["total_pivots"] else bad).append(
                f"{r['label']} {c['total_pivots'] / w['total_pivots']:.2f}x")
    tg["warm_3x_fewer_pivots"] = {"met_in": good, "not_met_in": bad, "met": not bad}
    md.append("- warm start >= 3x fewer pivots than cold over the 10 increments: "
              + (f"met in {', '.join(good)}" if good else "met in none")
              + (f"; NOT met in {', '.join(bad)}" if bad else ""))
    md.append("")
    return md, tg


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.worker:
        worker(json.loads(args.worker))
        return 0

    nxs = sorted(set(args.nx or REFINED_NX))
    if args.quick:
        nxs = [n for n in nxs if 2 * n + 1 <= QUICK_MAX_PAIRS]
    _common.ATTEMPTS = max(1, args.attempts)
    info = machine()
    cmd = "python benchmarks/lcp.py" + (" --quick" if args.quick else "") + \
        (f" --nx {' '.join(map(str, args.nx))}" if args.nx else "")
    head = header_lines("LCP benchmark (benchmarks/lcp.py)", info)
    head += [f"- mu = {MU}, {INCREMENTS} increments; refined Example 1: ny = {args.ny}, "
             f"grading_y = {args.grading_y}",
             f"- command: `{cmd}`"]
    print("\n".join(head), flush=True)
    print()

    t_start = time.perf_counter()
    results, stopped, used = run_ladder(case_list(args, nxs), args)
    total = time.perf_counter() - t_start
    core_end = _common.core_fingerprint()
    if core_end != info["core"]:
        info["core_at_end"] = core_end
        head.append(f"- WARNING: the extension changed during the run (now {core_end}): "
                    "sizes/cases measured before and after may differ")

    md = head + [f"- total wall time: {total:.0f} s, of which {used:.0f} s in the measured child "
                 f"processes (the rest waiting for builds / re-running disturbed cases); budget "
                 f"{args.budget:.0f} s for the measured part", ""]
    md += table_lines(results, stopped)
    targets, tg = target_lines(results, args.quick)
    md += targets
    text = "\n".join(md)
    print()
    print("\n".join(md[len(head):]))
    if not args.no_write:
        data = {"benchmark": "lcp", "machine": info, "mu": MU, "increments": INCREMENTS,
                "args": {k: v for k, v in vars(args).items() if k != "worker"},
                "cases": results, "stopped": stopped, "targets": tg, "total_wall_s": total,
                "measured_wall_s": used}
        mdp, jsp = write_results("lcp", text, data)
        print(f"wrote {mdp} and {jsp}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
