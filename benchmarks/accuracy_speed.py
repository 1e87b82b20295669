"""Accuracy against speed of the three solution methods.

    python benchmarks/accuracy_speed.py            # full run: docs/benchmarks.md, docs/img/*.png
    python benchmarks/accuracy_speed.py --quick    # r = 1, 2 only, 1 repeat, into $TMPDIR/thermocontact_quick/ (not the repository)

Examples 1 and 2 at mu = 0.3 (10 increments, the scenes' load path), meshes
refined uniformly by r = 1, 2, 4 (elements x1, x4, x16; Example 1 nx = 8r,
ny = 7r; Example 2 both bodies), Q8 and the Q4 mesh with the same node spacing
(2x the elements per direction, hence the same contact pairs), each method
("lemke", "staggered", "penalty" at its default factor). Reference: the Q8
Lemke solution at r = 6 (quick: r = 4). Errors of the final increment against
it: total normal force, peak pressure, L2 of p(x) on 200 points over the
contact span, stick-zone extent. Times: the fastest of ``--repeat`` runs of
build + set-up + solve from scratch, with the stage times the core reports;
the methods run side by side (interleaved) in the same process.

Rewrites the generated parts of docs/benchmarks.md (tables, quoted numbers; the prose
stays), draws the charts and writes benchmarks/results/accuracy_speed.json.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _study as S  # noqa: E402
from _common import RESULTS, ROOT, machine, update_doc  # noqa: E402

import tempfile  # noqa: E402

QUICK = Path(tempfile.gettempdir()) / "thermocontact_quick"
#: the prose; this script rewrites its generated parts (tables, quoted numbers)
DOC = ROOT / "docs" / "benchmarks.md"

EXAMPLES = ("example1", "example2")
MU = 0.3
INCREMENTS = 10
COLORS = {"lemke": "tab:blue", "staggered": "tab:orange", "penalty": "tab:green"}
STYLE = {"Q8": "-", "Q4": "--"}
MARK = {"Q8": "o", "Q4": "s"}
STAGE_COLORS = {"assembly": "tab:purple", "factorization": "tab:brown", "condensation": "tab:red",
                "lcp_build": "tab:gray", "lcp": "tab:blue", "recovery": "tab:olive"}
ERR_LABEL = {"force": "total normal force, relative", "peak": "peak pressure, relative",
             "l2": "L2 of p(x), relative", "l2_interior": "L2 of p(x) on the first 80 %, relative",
             "stick": "stick-zone extent, mm"}


def run_all(levels, ref_level, repeat, log=print) -> dict:
    out = {"cases": [], "reference": {}}
    for ex in EXAMPLES:
        log(f"{ex}: reference Q8 r = {ref_level} (lemke)")
        ref = S.best_of(S.scene(ex, ref_level, "Q8", MU, INCREMENTS, "lemke"), 1)
        if not ref.ok:
            raise SystemExit(f"reference failed: {ref.error}: {ref.message}")
        out["reference"][ex] = {"r": ref_level, "size": ref.size, "wall_s": ref.wall,
                                "stages": ref.stages, **S.measures(ref.data)}
        for el in S.ELEMENTS:
            for r in levels:
                # methods interleaved repeat by repeat, so drifts of the machine hit all alike
                runs: dict[str, S.Run | None] = {m: None for m in S.METHODS}
                stage_min: dict[str, dict[str, float]] = {m: {} for m in S.METHODS}
                for _ in range(repeat):
                    for m in S.METHODS:
                        if runs[m] is not None and not runs[m].ok:
                            continue
                        x = S.timed_run(S.scene(ex, r, el, MU, INCREMENTS, m))
                        for k, v in x.stages.items():
                            stage_min[m][k] = min(v, stage_min[m].get(k, v))
                        stage_min[m]["build"] = min(x.build_s, stage_min[m].get("build", x.build_s))
                        if runs[m] is None or (x.ok and x.wall < runs[m].wall):
                            runs[m] = x
                for m in S.METHODS:
                    x = runs[m]
                    row = {"example": ex, "element": el, "r": r, "method": m, **x.size,
                           "ok": x.ok, "error": x.error, "message": x.message,
                           "wall_s": x.wall, "build_s": stage_min[m].pop("build"),
                           "stages": stage_min[m], "stages_of_fastest": x.stages}
                    if x.ok:
                        d = x.data
                        row.update(S.measures(d))
                        row["err"] = S.errors(d, ref.data)
                        row["pivots"] = int(np.sum(d["pivots"]))
                        row["iterations"] = int(np.sum(d["iterations"]))
                        row["penetration"] = float(np.max(d["penetration"]))
                        row["elastic_slip"] = float(np.max(d["elastic_slip"]))
                        row["residual"] = float(np.max(d["residual"]))
                        row["status"] = np.asarray(d["status"][-1]).tolist()
                        row["pair_x"] = np.asarray(d["pair_x"]).tolist()
                        row["pressure"] = np.asarray(d["pressure"][-1]).tolist()
                    out["cases"].append(row)
                    msg = (f"F={row['force']:.3f} L2={row['err']['l2']:.2e} wall={x.wall * 1e3:.0f} ms"
                           if x.ok else f"{x.error}")
                    log(f"  {ex} {el} r={r} {m:9s} {x.size['pairs']:4d} pairs {x.size['dofs']:6d} dofs  {msg}")
    out["reference_pressure"] = {}
    return out


# ------------------------------------------------------------------ charts
def charts(data: dict, img: Path, stem: str) -> dict[str, Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    img.mkdir(parents=True, exist_ok=True)
    files = {}
    cases = data["cases"]
    floors = {"force": 1e-8, "peak": 1e-6, "l2": 1e-6, "l2_interior": 1e-6, "stick": 1e-3}
    # 1. error against time
    from matplotlib.ticker import NullFormatter

    fig, axes = plt.subplots(2, 5, figsize=(21, 8), squeeze=False)
    for i, ex in enumerate(EXAMPLES):
        for j, e in enumerate(("force", "peak", "l2", "l2_interior", "stick")):
            ax = axes[i][j]
            floor = floors[e]
            any_zero = False
            for m in S.METHODS:
                for el in S.ELEMENTS:
                    rows = [c for c in cases if c["example"] == ex and c["method"] == m
                            and c["element"] == el and c["ok"]]
                    if not rows:
                        continue
                    t = [c["wall_s"] for c in rows]
                    v = [max(c["err"][e], floor) for c in rows]
                    any_zero |= any(c["err"][e] < floor for c in rows)
                    ax.loglog(t, v, STYLE[el], marker=MARK[el], color=COLORS[m],
                              label=f"{m} {el}", alpha=0.85)
                    for c, tt, vv in zip(rows, t, v):
                        if m == "lemke":
                            ax.annotate(f"r={c['r']}", (tt, vv), textcoords="offset points",
                                        xytext=(3, 3), fontsize=7, color="0.3")
            failed = sorted({f"{c['method']} {c['element']}" for c in cases
                             if c["example"] == ex and not c["ok"]})
            title = f"{ex}: {ERR_LABEL[e]}"
            ax.set_title(title, fontsize=9)
            ax.set_xlabel("wall time, build + set-up + solve (s)")
            ax.set_ylabel("error vs reference")
            if any_zero:
                ax.axhline(floor, color="0.6", lw=0.6, ls=":")
                ax.text(0.02, 0.02, f"zero errors drawn at {floor:g}" + (" mm" if e == "stick" else ""),
                        transform=ax.transAxes,
                        fontsize=7, color="0.4")
            if failed:
                ax.text(0.02, 0.95, "failed: " + ", ".join(failed), transform=ax.transAxes,
                        fontsize=7, color="tab:red", va="top")
            ax.grid(True, which="both", lw=0.3, alpha=0.5)
            ax.xaxis.set_minor_formatter(NullFormatter())
    axes[0][0].legend(fontsize=7, loc="lower left")
    fig.suptitle(f"Error against time, mu = {MU}, {INCREMENTS} increments; reference: Q8 Lemke "
                 f"r = {data['reference']['example1']['r']}; points r = 1, 2, 4 (left to right)")
    fig.tight_layout()
    files["error_time"] = img / f"{stem}_error_vs_time.png"
    fig.savefig(files["error_time"], dpi=110)
    plt.close(fig)

    # 2./3. time against DOFs and against contact pairs, stage by stage (per-stage minima)
    for xkey, xlabel in (("dofs", "DOFs (u_x, u_y, T per node, all bodies)"),
                         ("pairs", "contact pairs")):
        fig, axes = plt.subplots(2, 3, figsize=(16, 8.5), squeeze=False, sharey="row")
        for i, ex in enumerate(EXAMPLES):
            for j, m in enumerate(S.METHODS):
                ax = axes[i][j]
                ticks = set()
                for el in S.ELEMENTS:
                    rows = sorted((c for c in cases if c["example"] == ex and c["method"] == m
                                   and c["element"] == el), key=lambda c: c[xkey])
                    if not rows:
                        continue
                    x = [c[xkey] for c in rows]
                    ticks.update(x)
                    for st in S.STAGES:
                        pts = [(c[xkey], max(c["stages"][st], 1e-6)) for c in rows if st in c["stages"]]
                        if pts:
                            ax.loglog(*zip(*pts), STYLE[el], marker=MARK[el], ms=3, color=STAGE_COLORS[st],
                                      label=f"{st}" if el == "Q8" else None)
                    ok = [c for c in rows if c["ok"]]
                    if ok:
                        ax.loglog([c[xkey] for c in ok], [max(c["build_s"], 1e-6) for c in ok], STYLE[el],
                                  marker=MARK[el], ms=3, color="tab:cyan",
                                  label="build (Python)" if el == "Q8" else None)
                        other = [max(c["wall_s"] - c["build_s"] - sum(c["stages"].values()), 1e-6) for c in ok]
                        ax.loglog([c[xkey] for c in ok], other, STYLE[el], marker=MARK[el], ms=3,
                                  color="tab:pink", label="other (wall − build − stages)" if el == "Q8" else None)
                        ax.loglog([c[xkey] for c in ok], [c["wall_s"] for c in ok], STYLE[el],
                                  marker=MARK[el], color="k", lw=1.8,
                                  label="total (wall)" if el == "Q8" else None)
                fails = [c for c in cases if c["example"] == ex and c["method"] == m and not c["ok"]]
                if fails:
                    ax.text(0.03, 0.95, f"failed on every mesh in the contact stage ({fails[0]['error']}):"
                            "\nonly the set-up stages are drawn", transform=ax.transAxes,
                            color="tab:red", fontsize=8, va="top")
                if ticks:
                    ax.set_xticks(sorted(ticks), [str(t) for t in sorted(ticks)], fontsize=7,
                                  rotation=45 if xkey == "dofs" else 0)
                ax.set_title(f"{ex}, {m} (solid Q8, dashed Q4)", fontsize=9)
                ax.set_xlabel(xlabel)
                ax.set_ylabel("time (s)")
                ax.grid(True, which="both", lw=0.3, alpha=0.5)
                ax.xaxis.set_minor_formatter(NullFormatter())
        h, lab = axes[0][0].get_legend_handles_labels()
        fig.legend(h, lab, loc="lower center", ncol=len(lab), fontsize=8)
        fig.suptitle(f"Time per stage against {xlabel.split(' (')[0]}, mu = {MU}, "
                     f"{INCREMENTS} increments (each stage: minimum over the repeats; total: fastest repeat)")
        fig.tight_layout(rect=(0, 0.04, 1, 1))
        files[f"time_{xkey}"] = img / f"{stem}_time_vs_{xkey}.png"
        fig.savefig(files[f"time_{xkey}"], dpi=110)
        plt.close(fig)

    # 4. pressure profiles of the finest level against the reference
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.2), squeeze=False)
    for i, ex in enumerate(EXAMPLES):
        ax = axes[0][i]
        rmax = max(c["r"] for c in cases)
        for m in S.METHODS:
            for el in S.ELEMENTS:
                c = next((c for c in cases if c["example"] == ex and c["method"] == m
                          and c["element"] == el and c["r"] == 1 and c["ok"]), None)
                if c is not None:
                    ax.plot(c["pair_x"], c["pressure"], STYLE[el], color=COLORS[m], lw=1,
                            marker=MARK[el], ms=2.5, label=f"{m} {el} r=1")
        ref = data["reference_pressure"].get(ex)
        if ref:
            ax.plot(ref["x"], ref["p"], "k-", lw=1.5, label=f"reference Q8 r={ref['r']}")
        ax.set_title(f"{ex}: contact pressure, final increment (coarsest level vs reference)",
                     fontsize=9)
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("p (MPa)")
        ax.grid(True, lw=0.3, alpha=0.5)
        _ = rmax
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    files["profiles"] = img / f"{stem}_pressure_profiles.png"
    fig.savefig(files["profiles"], dpi=110)
    plt.close(fig)
    return files


# ------------------------------------------------------------------ report
def f3(v, unit=""):
    if v is None:
        return "–"
    if v == 0:
        return "0"
    a = abs(v)
    s = f"{v:.2e}" if a < 1e-3 or a >= 1e5 else f"{v:.4g}"
    return s + unit


def ms(v):
    return f"{1e3 * v:.1f}"


def tables(data: dict) -> list[str]:
    L = []
    for ex in EXAMPLES:
        ref = data["reference"][ex]
        L += [f"### {ex}", "",
              f"Reference: Q8, r = {ref['r']} ({ref['size']['elements']} elements, "
              f"{ref['size']['dofs']} DOFs, {ref['size']['pairs']} pairs), Lemke: total normal "
              f"force {ref['force']:.4f} N/mm, peak pressure {ref['peak']:.2f} MPa, stick zone "
              f"x ≤ {f3(ref['stick'])} mm, total tangential force {ref['tangential']:.3f} N/mm.", "",
              "Accuracy (final increment) and work:", "",
              "| element | r | elements | DOFs | pairs | method | F (N/mm) | err F | err p_max | "
              "err L2 p(x) | err L2, first 80 % | stick zone (mm) | err stick (mm) | pivots | "
              "iterations | penetration (mm) | elastic slip (mm) |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for c in data["cases"]:
            if c["example"] != ex:
                continue
            head = (f"| {c['element']} | {c['r']} | {c['elements']} | {c['dofs']} | {c['pairs']} | "
                    f"{c['method']} |")
            if not c["ok"]:
                L.append(head + f" **{c['error']}** | – | – | – | – | – | – | – | – | – | – |")
                continue
            e = c["err"]
            L.append(head + f" {c['force']:.3f} | {f3(e['force'])} | {f3(e['peak'])} | "
                     f"{f3(e['l2'])} | {f3(e['l2_interior'])} | {f3(c['stick'])} | {f3(e['stick'])} | {c['pivots']} | "
                     f"{c['iterations']} | {f3(c['penetration'])} | {f3(c['elastic_slip'])} |")
        L += ["", "Time (ms; each stage the minimum over the repeats, total the fastest repeat's wall "
              "time of build + set-up + solve; stages as reported by the core, "
              "'lcp' is the contact solve of each method: Lemke, status iterations + mechanical "
              "LCP, or Newton):", "",
              "| element | r | pairs | method | build (Python) | assembly | factorization | "
              "condensation | lcp_build | lcp | recovery | total wall |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for c in data["cases"]:
            if c["example"] != ex:
                continue
            st = c["stages"]
            cells = " | ".join(ms(st[k]) if k in st else "–" for k in S.STAGES)
            tail = ms(c["wall_s"]) if c["ok"] else f"({ms(c['wall_s'])}, failed)"
            L.append(f"| {c['element']} | {c['r']} | {c['pairs']} | {c['method']} | "
                     f"{ms(c['build_s'])} | {cells} | {tail} |")
        L.append("")
    return L


def reading(data: dict) -> list[str]:
    """Numbers for the comparison, computed from this run."""
    cases = data["cases"]
    L = []
    for ex in EXAMPLES:
        for el in S.ELEMENTS:
            levels = sorted({c["r"] for c in cases if c["example"] == ex and c["element"] == el})
            parts = []
            for r in levels:
                row = {c["method"]: c for c in cases if c["example"] == ex and c["element"] == el
                       and c["r"] == r}
                lem = row["lemke"]
                bits = []
                for m in ("staggered", "penalty"):
                    c = row[m]
                    if not c["ok"]:
                        bits.append(f"{m} failed ({c['error']})")
                        continue
                    tot = lem["wall_s"] / c["wall_s"]
                    lcp = lem["stages"]["lcp"] / max(c["stages"]["lcp"], 1e-9)
                    df = abs(c["force"] - lem["force"]) / lem["force"]
                    bits.append(f"{m} total ×{tot:.2f}, contact stage ×{lcp:.2f} "
                                f"(|ΔF| vs Lemke {df:.1e})")
                setup = sum(lem["stages"][k] for k in ("assembly", "factorization", "condensation"))
                parts.append(f"r = {r} ({lem['pairs']} pairs): Lemke {ms(lem['wall_s'])} ms "
                             f"(set-up {100 * setup / lem['wall_s']:.0f} %, contact stage "
                             f"{100 * lem['stages']['lcp'] / lem['wall_s']:.0f} %); "
                             + "; ".join(bits))
            L.append(f"* **{ex}, {el}** — speed-up over Lemke (>1 = faster than Lemke): "
                     + " · ".join(parts))
    # Q8 against Q4 at the same node spacing
    L.append("")
    for ex in EXAMPLES:
        bits = []
        for r in sorted({c["r"] for c in cases}):
            q8 = next((c for c in cases if c["example"] == ex and c["element"] == "Q8" and c["r"] == r
                       and c["method"] == "lemke"), None)
            q4 = next((c for c in cases if c["example"] == ex and c["element"] == "Q4" and c["r"] == r
                       and c["method"] == "lemke"), None)
            if q8 and q4 and q8["ok"] and q4["ok"]:
                bits.append(f"r = {r}: L2 error Q8 {f3(q8['err']['l2'])} vs Q4 {f3(q4['err']['l2'])}, "
                            f"force error {f3(q8['err']['force'])} vs {f3(q4['err']['force'])}, "
                            f"time {ms(q8['wall_s'])} vs {ms(q4['wall_s'])} ms")
        L.append(f"* **{ex}, Q8 against Q4 (Lemke, same node spacing and pairs)**: " + "; ".join(bits))
    return L


def _job_name(cmd: str) -> str:
    """'benchmarks/lcp.py' or 'cargo test' out of a command line."""
    for w in cmd.split():
        if w.endswith(".py"):
            return w.split("/work/main/")[-1]
    w = cmd.split()
    return " ".join(Path(x).name for x in w[:2]) if w else "?"


def generated(data: dict, cmd: str) -> dict[str, str]:
    """The generated parts of docs/benchmarks.md: the run header, the tables, the
    side-by-side comparison and the numbers the prose quotes."""
    n = {k: str(v) for k, v in reading_numbers(data).items()}
    n.update({
        "run": "\n".join(run_header(data, cmd)),
        "mu": f"{MU}", "increments": f"{INCREMENTS}",
        "ref_r": f"{data['reference']['example1']['r']}", "repeat": f"{data['repeat']}",
        "tables": "\n".join(tables(data)).strip("\n"),
        "side_by_side": "\n".join(reading(data)),
    })
    n.pop("example2_ref_r")  # equal to example1_ref_r, which the prose quotes
    return n


def run_header(data: dict, cmd: str) -> list[str]:
    """Machine, date, the other jobs seen, how to regenerate."""
    info = data["machine"]
    q = data["quiet"]
    during = data.get("during") or []
    names = sorted({_job_name(c) for c in q["commands"].values()})
    busy = ("no other heavy job was running at the start" if not q["busy_at_start"] else
            f"other jobs were running at the start ({', '.join(names)}); waited "
            f"{q['waited_s']:.0f} s" + (", then timed anyway while they still ran"
                                         if q["still_busy"] else " until they ended"))
    busy += (f"; other job processes running when it ended: {len(during)}" if during
             else "; none was running when it ended")
    return [
        f"- machine: {info['cpu']}, {info['cores']} cores ({info['cores_usable']} usable), "
        f"{info['memory_gb']} GB RAM, shared with other agents' jobs; {busy}",
        f"- date: {info['date']}; python {info['python']}; thermocontact {info['thermocontact']} "
        f"(git {info['git']})",
        f"- regenerate: `{cmd}` ({data['elapsed_s']:.0f} s of runs after the wait for a quiet "
        "machine; `--quick` for a smoke run)",
        f"- data: `benchmarks/results/{data.get('stem', 'accuracy_speed')}.json`",
    ]


def reading_numbers(data: dict) -> dict:
    """The numbers the reading quotes, from this run."""
    cases = data["cases"]
    ok = [c for c in cases if c["ok"]]

    def get(ex, el, r, m):
        return next((c for c in cases if c["example"] == ex and c["element"] == el and c["r"] == r
                     and c["method"] == m), None)

    levels = sorted({c["r"] for c in cases})
    lo, hi = levels[0], levels[-1]
    n = {}
    dls = [abs(get(c["example"], c["element"], c["r"], "staggered")["force"] - c["force"]) / c["force"]
           for c in ok if c["method"] == "lemke" and get(c["example"], c["element"], c["r"], "staggered")["ok"]]
    n["stag_dF"] = f"{max(dls):.0e}" if dls else "n/a"
    same = all(get(c["example"], c["element"], c["r"], "staggered")["status"] == c["status"]
               for c in ok if c["method"] == "lemke" and get(c["example"], c["element"], c["r"], "staggered")["ok"])
    n["stag_status"] = "the same status at every pair" if same else "statuses that differ somewhere"
    dp = [abs(get(c["example"], c["element"], c["r"], "penalty")["force"] - c["force"]) / c["force"]
          for c in ok if c["method"] == "lemke" and get(c["example"], c["element"], c["r"], "penalty")["ok"]]
    n["pen_dF"] = f"{min(dp):.1e} – {max(dp):.1e}" if dp else "n/a"
    e1 = {m: (get("example1", "Q8", lo, m), get("example1", "Q8", hi, m)) for m in S.METHODS}
    n["e1_force_lo"] = f"{e1['lemke'][0]['err']['force']:.1e}"
    n["e1_force_hi"] = f"{e1['lemke'][1]['err']['force']:.1e}"
    n["e1_force_hi_pen"] = f"{e1['penalty'][1]['err']['force']:.1e}" if e1["penalty"][1]["ok"] else "failed"
    n["lo"], n["hi"] = lo, hi
    for ex in EXAMPLES:
        ref = data["reference"][ex]
        top = get(ex, "Q8", hi, "lemke")
        n[f"{ex}_peak_ref"] = f"{ref['peak']:.0f}"
        n[f"{ex}_peak_hi"] = f"{top['peak']:.0f}"
        n[f"{ex}_ref_r"] = ref["r"]
        for el in S.ELEMENTS:
            a, b = get(ex, el, lo, "lemke"), get(ex, el, hi, "lemke")
            n[f"{ex}_{el}_l2i"] = f"{a['err']['l2_interior']:.1e} → {b['err']['l2_interior']:.1e}"
            n[f"{ex}_{el}_l2"] = f"{a['err']['l2']:.2f} → {b['err']['l2']:.2f}"
            n[f"{ex}_{el}_F"] = f"{a['err']['force']:.1e} → {b['err']['force']:.1e}"
    # speed
    def ratios(m, key):
        out = []
        for c in ok:
            if c["method"] != "lemke":
                continue
            o = get(c["example"], c["element"], c["r"], m)
            if o and o["ok"]:
                out.append(c["wall_s"] / o["wall_s"] if key == "total" else
                           c["stages"]["lcp"] / max(o["stages"]["lcp"], 1e-9))
        return out

    for m in ("staggered", "penalty"):
        for key in ("total", "lcp"):
            v = ratios(m, key)
            n[f"{m}_{key}"] = f"×{min(v):.2f} – ×{max(v):.2f}" if v else "n/a"
    # which contact stage is cheapest, counted over the cases where all three converged
    wins = {m: 0 for m in S.METHODS}
    for c in ok:
        if c["method"] != "lemke":
            continue
        trio = [get(c["example"], c["element"], c["r"], m) for m in S.METHODS]
        if all(t and t["ok"] for t in trio):
            best = min(trio, key=lambda t: t["stages"]["lcp"])
            wins[best["method"]] += 1
    n["lcp_wins"] = ", ".join(f"{m} {k}" for m, k in sorted(wins.items(), key=lambda kv: -kv[1]))
    top_m = max(wins, key=wins.get)
    n["lcp_winner"] = {"lemke": "Lemke's contact stage is the cheapest",
                       "staggered": "the staggered method's contact stage is the cheapest",
                       "penalty": "the penalty's contact stage is the cheapest"}[top_m]
    setup = [sum(c["stages"][k] for k in ("assembly", "factorization", "condensation")) / c["wall_s"]
             for c in ok if c["method"] == "lemke"]
    n["setup_share"] = f"{100 * min(setup):.0f} – {100 * max(setup):.0f} %"
    top = [c for c in ok if c["method"] == "lemke" and c["r"] == hi]
    n["setup_share_hi"] = f"{100 * min(sum(c['stages'][k] for k in ('assembly', 'factorization', 'condensation')) / c['wall_s'] for c in top):.0f} – {100 * max(sum(c['stages'][k] for k in ('assembly', 'factorization', 'condensation')) / c['wall_s'] for c in top):.0f} %"
    # noise: the same work (condensation) timed in the three methods' runs of one mesh
    spread = []
    for c in cases:
        if c["method"] != "lemke":
            continue
        v = [get(c["example"], c["element"], c["r"], m)["stages"].get("condensation") for m in S.METHODS]
        v = [x for x in v if x]
        if len(v) > 1 and c["r"] == hi:
            spread.append(max(v) / min(v) - 1)
    n["noise_hi"] = f"{100 * max(spread):.0f} %" if spread else "n/a"
    return n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="r = 1, 2; reference r = 4; 1 repeat")
    ap.add_argument("--repeat", type=int, default=None, help="runs per case (default 5, quick 1)")
    ap.add_argument("--ref-level", type=int, default=None, help="reference r (default 6, quick 4)")
    ap.add_argument("--no-wait", action="store_true", help="do not wait for other jobs")
    ap.add_argument("--from-json", type=Path, default=None,
                    help="redraw the charts and the report from a saved run (no solving)")
    a = ap.parse_args()
    levels = (1, 2) if a.quick else (1, 2, 4)
    ref_level = a.ref_level or (4 if a.quick else 6)
    repeat = a.repeat or (1 if a.quick else 5)
    if a.quick:
        doc = QUICK / "benchmarks.md"
        img = QUICK / "img"
    else:
        doc = DOC
        img = ROOT / "docs" / "img"
    stem = "accuracy_speed" + ("_quick" if a.quick else "")
    if a.from_json:
        data = json.loads(a.from_json.read_text())
    else:
        if a.no_wait:
            jobs = S.other_jobs()
            quiet = {"waited_s": 0.0, "busy_at_start": jobs, "still_busy": jobs,
                     "commands": {p: S._cmdline(p) for p in jobs}}
        else:
            quiet = S.wait_quiet()
        t0 = time.perf_counter()
        data = run_all(levels, ref_level, repeat)
        data["elapsed_s"] = time.perf_counter() - t0
        data["machine"] = machine()
        data["quiet"] = quiet
        data["during"] = S.other_jobs()
        data["repeat"] = repeat
        data["levels"] = list(levels)
        data["stem"] = stem
        # the reference profiles, for the chart
        for ex in EXAMPLES:
            ref = S.timed_run(S.scene(ex, ref_level, "Q8", MU, INCREMENTS, "lemke"))
            data["reference_pressure"][ex] = {"r": ref_level, "x": np.asarray(ref.data["pair_x"]).tolist(),
                                              "p": np.asarray(ref.data["pressure"][-1]).tolist()}
    files = charts(data, img, "benchmarks")
    assert all(f.parent == doc.parent / "img" for f in files.values()), "docs/benchmarks.md links img/"
    cmd = "python benchmarks/accuracy_speed.py" + (" --quick" if a.quick else "")
    # the 'calculix', 'mortar' and 'scale' parts of benchmarks.md are benchmarks/calculix.py's,
    # mortar_convergence.py's and scale.py's
    update_doc(doc, generated(data, cmd), template=DOC, keep=("calculix", "mortar", "scale"))
    out_json = (QUICK if a.quick else RESULTS) / f"{stem}.json"
    out_json.parent.mkdir(parents=True, exist_ok=True)
    if not a.from_json:
        out_json.write_text(json.dumps(data, indent=1, default=float) + "\n")
    print(f"wrote {doc}, {', '.join(str(f) for f in files.values())}, {out_json}")
    print(f"elapsed {data['elapsed_s']:.1f} s, {dt.datetime.now():%Y-%m-%d %H:%M}")


if __name__ == "__main__":
    main()
