"""Where each solution method fails, and how.

    python benchmarks/stability.py            # full grid: docs/stability.md, docs/img/stability_*.png
    python benchmarks/stability.py --quick    # a corner of the grid, into $TMPDIR/thermocontact_quick/ (not the repository)

Grid: Example 1, Example 2 (scenes, refined by r) and the Barber block
(thermocontact.catalogue's heated block, nx = 4r) at mesh levels
r = 1, 2; mu in {0, 0.1, 0.3, 0.5, 1, 2}; increments in {1, 2, 5, 10, 50};
for the penalty method also the factor 1e0 ... 1e16 (k_n, k_t, h_c = factor /
mean compliance), always with penetration_tol = 1 % of the peak displacement
(max |u| of the Lemke solution at mu = 0, 10 increments; for the Barber block,
which has none, at mu = 2). Each cell records the outcome: converged (with the
LCP residual, the penetration, the iterations) or the exception class.

Beside the grid: a fine mu scan of Example 1 in one increment (where Lemke's
guarantee ends), the path dependence of friction in the number of increments
(Example 2 closes its gap during the load path), the penalty's error against
its factor (1/factor down to round-off, then the active set decided by
round-off), and the enumeration of the Barber block's contact states (which
closed sets are consistent with their own temperature field).
"""

from __future__ import annotations

import argparse
import datetime as dt
import itertools
import json
import re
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
DOC = ROOT / "docs" / "stability.md"

from thermocontact import _core  # noqa: E402
from thermocontact.build import build_problem  # noqa: E402

MUS = (0.0, 0.1, 0.3, 0.5, 1.0, 2.0)
INCS = (1, 2, 5, 10, 50)
FACTORS = tuple(10.0 ** k for k in range(0, 17))
LEVELS = (1, 2)
SCENES = ("example1", "example2", "barber")
DEFAULT_FACTOR = 1e4
OUTCOMES = ("converged", "LcpRayTermination", "PivotLimit", "CyclingError", "StatusOscillation",
            "NewtonDivergence", "PenetrationError", "NoEquilibrium", "VerificationError", "other")
COLOR = {"converged": "#4daf4a", "LcpRayTermination": "#e41a1c", "PivotLimit": "#ff7f00",
         "CyclingError": "#984ea3", "StatusOscillation": "#a65628", "NewtonDivergence": "#377eb8",
         "PenetrationError": "#f781bf", "NoEquilibrium": "#999999", "VerificationError": "#ffff33",
         "other": "#000000"}
SHORT = {"converged": "ok", "LcpRayTermination": "ray", "PivotLimit": "piv", "CyclingError": "cyc",
         "StatusOscillation": "osc", "NewtonDivergence": "newt", "PenetrationError": "pen",
         "NoEquilibrium": "noeq", "VerificationError": "ver", "other": "?"}


# ------------------------------------------------------------------ problems
def problem(name: str, r: int):
    if name == "barber":
        return S.barber_block(4 * r)
    b = build_problem(S.scene(name, r))
    b.problem.setup()
    return b.problem


def peak_displacement(pb, name: str) -> float:
    d = pb.solve(2.0 if name == "barber" else 0.0, 10)
    return float(max(np.linalg.norm(b["u"][-1], axis=1).max() for b in d["bodies"]))


def outcome(pb, mu: float, inc: int, opts: dict) -> dict:
    t0 = time.perf_counter()
    try:
        d = pb.solve(mu, inc, opts)
    except _core.ThermocontactError as e:
        m = re.search(r"increment (\d+)", str(e))
        cls = type(e).__name__
        return {"outcome": cls if cls in OUTCOMES else "other", "class": cls, "message": str(e),
                "at_increment": int(m.group(1)) if m else None,
                "seconds": time.perf_counter() - t0}
    st = np.asarray(d["status"])
    closed = np.flatnonzero((st != 0).any(axis=1))
    return {"outcome": "converged", "seconds": time.perf_counter() - t0,
            "residual": float(np.max(d["residual"])), "penetration": float(np.max(d["penetration"])),
            "elastic_slip": float(np.max(d["elastic_slip"])),
            "iterations": int(np.max(d["iterations"])), "pivots": int(np.sum(d["pivots"])),
            "restarts": int(np.sum(d["restarts"])), "force": float(np.sum(d["P"][-1])),
            "tangential": float(np.sum(d["S_T"][-1])),
            "first_contact": int(closed[0]) + 1 if len(closed) else None,
            "status": "".join(str(int(s)) for s in st[-1]),
            "thermal_violations": int(np.sum(d["thermal_violations"]))}


def grid(scenes, levels, mus, incs, factors, log=print) -> tuple[list[dict], dict]:
    rows, tols = [], {}
    for name in scenes:
        for r in levels:
            pb = problem(name, r)
            tol = 0.01 * peak_displacement(pb, name)
            tols[f"{name} r={r}"] = tol
            n = 0
            for mu, inc in itertools.product(mus, incs):
                for m in ("lemke", "staggered"):
                    rows.append({"scene": name, "r": r, "method": m, "mu": mu, "increments": inc,
                                 "factor": None, **outcome(pb, mu, inc, {"method": m})})
                    n += 1
                for f in factors:
                    rows.append({"scene": name, "r": r, "method": "penalty", "mu": mu,
                                 "increments": inc, "factor": f,
                                 **outcome(pb, mu, inc, {"method": "penalty", "penalty_factor": f,
                                                         "penetration_tol": tol})})
                    n += 1
            log(f"  {name} r={r}: {n} runs (penetration_tol {tol:.2e} mm)")
    return rows, tols


# ------------------------------------------------------------------ side studies
def mu_scan(levels, log=print) -> list[dict]:
    out = []
    for r in levels:
        pb = problem("example1", r)
        for mu in np.round(np.arange(1.0, 2.51, 0.1), 2):
            row = {"r": r, "mu": float(mu)}
            for m in S.METHODS:
                o = outcome(pb, float(mu), 1, {"method": m})
                row[m] = o["outcome"] if o["outcome"] != "converged" else "ok " + o["status"]
            out.append(row)
    log(f"  mu scan: {len(out)} rows")
    return out


def path_dependence(incs=(1, 2, 3, 4, 5, 8, 10, 20, 40, 50, 100, 200), mus=(0.1, 0.3, 1.0), log=print):
    out = []
    for name in ("example1", "example2"):
        pb = problem(name, 1)
        for mu in mus:
            for n in incs:
                for m in ("lemke", "staggered"):
                    o = outcome(pb, mu, n, {"method": m})
                    out.append({"scene": name, "mu": mu, "increments": n, "method": m, **o,
                                "first_contact_lambda": (o.get("first_contact") or 0) / n
                                if o["outcome"] == "converged" else None})
    log(f"  path dependence: {len(out)} runs")
    return out


def degeneracy(gaps=(0.0, 1e-12, -1e-12, 1e-9), mus=(0.0, 0.3, 1.0), log=print) -> list[dict]:
    """Example 1 with its zero initial gaps, and with the gaps perturbed: the lexicographic
    rule resolves the degenerate pivots as a perturbation would."""
    out = []
    for g in gaps:
        b = build_problem(S.scene("example1", 1).with_values({"contact.pairs[0].gap": g}))
        b.problem.setup()
        for mu in mus:
            try:
                d = b.problem.solve(mu, 10)
            except _core.SolverError as e:
                out.append({"gap": g, "mu": mu, "outcome": type(e).__name__})
                continue
            out.append({"gap": g, "mu": mu, "outcome": "converged",
                        "pivots": [int(v) for v in d["pivots"]], "restarts": int(np.sum(d["restarts"])),
                        "force": float(np.sum(d["P"][-1])), "residual": float(np.max(d["residual"])),
                        "status": "".join(str(int(v)) for v in d["status"][-1])})
    log(f"  degeneracy: {len(out)} runs")
    return out


def stiffness_ratio(levels=(1, 2)) -> list[dict]:
    """k_n and k_t of the penalty at factor 1 recovered from its own output (P = k_n * penetration,
    S = -k_t * slip on Example 1 in one increment at mu = 2, every pair sticking): their ratio is
    mean(W_nn) / mean(W_tt), which sets the one-pair copositivity bound mu < 2 sqrt(W_nn / W_tt)."""
    out = []
    for r in levels:
        pb = problem("example1", r)
        d = pb.solve(2.0, 1, {"method": "penalty", "penalty_factor": 1.0})
        P, g, St, sl = (np.asarray(d[k][-1]) for k in ("P", "gap", "S_T", "slip"))
        c = P > 0
        m = np.abs(sl) > 0
        kn = float(np.median(P[c] / -g[c]))
        kt = float(np.median(-St[m] / sl[m]))
        out.append({"r": r, "kn": kn, "kt": kt, "bound": 2 * np.sqrt(kt / kn)})
    return out


def penalty_factor_study(factors=FACTORS, log=print) -> list[dict]:
    out = []
    for name, mu in (("example1", 0.0), ("example1", 0.3), ("example2", 0.0)):
        pb = problem(name, 1)
        ref = pb.solve(mu, 10)
        F = float(np.sum(ref["P"][-1]))
        for f in factors:
            o = outcome(pb, mu, 10, {"method": "penalty", "penalty_factor": f})
            row = {"scene": name, "mu": mu, "factor": f, **o}
            if o["outcome"] == "converged":
                row["force_error"] = abs(o["force"] - F) / F
            out.append(row)
    log(f"  penalty factor study: {len(out)} runs")
    return out


def barber_enumeration(nxs=(1, 2, 4), mus=(0.0, 0.3, 1.0, 1.5, 2.0), log=print) -> list[dict]:
    """Every closed set C of the block's bottom pairs: closed nodes held at the floor's 0 degC,
    open ones insulated, the mechanical contact problem solved (one increment); C is consistent
    when that solution closes exactly C. Then what each method says on the thermal problem."""
    out = []
    for nx in nxs:
        p = 2 * nx + 1
        for mu in mus:
            found = []
            for k in range(1, p + 1):
                for C in itertools.combinations(range(p), k):
                    pb = S.barber_block(nx, thermal_floor=False, closed=C)
                    try:
                        d = pb.solve(mu, 1)
                    except _core.SolverError:
                        continue
                    if tuple(np.flatnonzero(d["status"][-1] > 0)) == C:
                        found.append(C)
            pb = S.barber_block(nx)
            says = {m: outcome(pb, mu, 1, {"method": m}) for m in S.METHODS}
            out.append({"nx": nx, "pairs": p, "mu": mu, "subsets": 2 ** p - 1,
                        "consistent": [list(map(int, c)) for c in found],
                        **{m: (o["outcome"] if o["outcome"] != "converged" else "ok " + o["status"])
                           for m, o in says.items()}})
    log(f"  Barber enumeration: {len(out)} rows")
    return out


# ------------------------------------------------------------------ charts
def _cell_map(ax, rows, xkey, xs, ykey, ys, xfmt, yfmt, title, detail=True):
    from matplotlib.colors import to_rgb

    img = np.ones((len(ys), len(xs), 3))
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            c = [r for r in rows if r[xkey] == x and r[ykey] == y]
            if not c:
                continue
            o = c[0]["outcome"]
            img[i, j] = to_rgb(COLOR[o])
            txt = SHORT[o]
            if not detail:
                pass
            elif o == "converged":
                txt = f"ok\n{c[0]['iterations']}" if c[0]["iterations"] > 1 else "ok"
            elif c[0].get("at_increment"):
                txt += f"\n@{c[0]['at_increment']}"
            ax.text(j, i, txt, ha="center", va="center", fontsize=5.5,
                    color="white" if o in ("LcpRayTermination", "CyclingError", "NewtonDivergence",
                                           "StatusOscillation") else "black")
    ax.imshow(img, origin="lower", aspect="auto")
    ax.set_xticks(range(len(xs)), [xfmt(x) for x in xs], fontsize=7)
    ax.set_yticks(range(len(ys)), [yfmt(y) for y in ys], fontsize=7)
    ax.set_title(title, fontsize=8)


def charts(data: dict, img: Path) -> dict[str, Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    img.mkdir(parents=True, exist_ok=True)
    rows = data["grid"]
    files = {}
    present = [o for o in OUTCOMES if any(r["outcome"] == o for r in rows)]
    legend = [Patch(color=COLOR[o], label=f"{SHORT[o]} = {o}") for o in present]
    fmu = lambda v: f"{v:g}"  # noqa: E731
    fint = lambda v: str(v)  # noqa: E731
    fexp = lambda v: f"1e{int(round(np.log10(v)))}"  # noqa: E731
    levels = sorted({r["r"] for r in rows})
    scenes = [s for s in SCENES if any(r["scene"] == s for r in rows)]
    for m in ("lemke", "staggered"):
        fig, axes = plt.subplots(len(scenes), len(levels), figsize=(4.6 * len(levels), 3.2 * len(scenes)),
                                 squeeze=False)
        for i, sc in enumerate(scenes):
            for j, r in enumerate(levels):
                sub = [x for x in rows if x["method"] == m and x["scene"] == sc and x["r"] == r]
                _cell_map(axes[i][j], sub, "mu", data["mus"], "increments", data["incs"], fmu, fint,
                          f"{sc}, r = {r}")
                axes[i][j].set_xlabel("friction coefficient mu", fontsize=7)
                axes[i][j].set_ylabel("increments", fontsize=7)
        fig.legend(handles=legend, loc="lower center", ncol=min(5, len(legend)), fontsize=7)
        fig.suptitle(f"{m}: outcome over mu x increments (cell text: ok + iterations when > 1, "
                     "or failure @ increment)", fontsize=9)
        fig.tight_layout(rect=(0, 0.06, 1, 0.96))
        files[m] = img / f"stability_{m}.png"
        fig.savefig(files[m], dpi=120)
        plt.close(fig)
    # penalty: mu x increments at the default factor, and factor x mu at 10 increments
    fig, axes = plt.subplots(len(scenes), 2 * len(levels), figsize=(4.4 * 2 * len(levels), 4.6 * len(scenes)),
                             squeeze=False)
    inc_fixed = 10 if 10 in data["incs"] else data["incs"][-1]
    for i, sc in enumerate(scenes):
        for j, r in enumerate(levels):
            sub = [x for x in rows if x["method"] == "penalty" and x["scene"] == sc and x["r"] == r]
            a = axes[i][2 * j]
            _cell_map(a, [x for x in sub if x["factor"] == DEFAULT_FACTOR], "mu", data["mus"],
                      "increments", data["incs"], fmu, fint,
                      f"{sc}, r = {r}: factor {DEFAULT_FACTOR:g}")
            a.set_xlabel("mu", fontsize=7)
            a.set_ylabel("increments", fontsize=7)
            a = axes[i][2 * j + 1]
            _cell_map(a, [x for x in sub if x["increments"] == inc_fixed], "mu", data["mus"],
                      "factor", data["factors"], fmu, fexp,
                      f"{sc}, r = {r}: {inc_fixed} increments", detail=len(data["factors"]) <= 8)
            a.set_xlabel("mu", fontsize=7)
            a.set_ylabel("penalty factor", fontsize=7)
    fig.legend(handles=legend, loc="lower center", ncol=min(5, len(legend)), fontsize=7)
    fig.suptitle("penalty: outcome over mu x increments (default factor) and mu x factor "
                 f"({inc_fixed} increments); penetration_tol = 1 % of the peak displacement", fontsize=9)
    fig.tight_layout(rect=(0, 0.05, 1, 0.97))
    files["penalty"] = img / "stability_penalty.png"
    fig.savefig(files["penalty"], dpi=120)
    plt.close(fig)

    # path dependence
    pdep = data["path"]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2), squeeze=False)
    for k, key in enumerate(("tangential", "force")):
        ax = axes[0][k]
        for sc, ls in (("example1", "--"), ("example2", "-")):
            for mu, col in zip(sorted({x["mu"] for x in pdep}), ("tab:blue", "tab:orange", "tab:green")):
                sub = [x for x in pdep if x["scene"] == sc and x["mu"] == mu and x["method"] == "lemke"
                       and x["outcome"] == "converged"]
                if sub:
                    ax.semilogx([x["increments"] for x in sub], [x[key] for x in sub], ls,
                                marker="o", ms=3, color=col, label=f"{sc}, mu = {mu:g}")
        ax.set_xlabel("increments (load path 0 -> 1 in equal steps)")
        ax.set_ylabel("final total tangential force (N/mm)" if key == "tangential"
                      else "final total normal force (N/mm)")
        ax.grid(True, which="both", lw=0.3, alpha=0.5)
    axes[0][0].legend(fontsize=7)
    fig.suptitle("Path dependence of friction: the final state against the number of increments (Lemke, r = 1)",
                 fontsize=9)
    fig.tight_layout()
    files["path"] = img / "stability_path_dependence.png"
    fig.savefig(files["path"], dpi=120)
    plt.close(fig)

    # penalty error against factor
    fig, ax = plt.subplots(figsize=(7, 4.3))
    for (sc, mu), col in zip(sorted({(x["scene"], x["mu"]) for x in data["penalty_factor"]}),
                             ("tab:blue", "tab:orange", "tab:green")):
        sub = [x for x in data["penalty_factor"] if x["scene"] == sc and x["mu"] == mu]
        ok = [x for x in sub if x["outcome"] == "converged"]
        ax.loglog([x["factor"] for x in ok], [max(x["force_error"], 1e-17) for x in ok], "o-", ms=3,
                  color=col, label=f"{sc}, mu = {mu:g}: |F - F_Lemke| / F")
        ax.loglog([x["factor"] for x in ok], [x["penetration"] for x in ok], "s:", ms=3, color=col,
                  label=f"{sc}, mu = {mu:g}: penetration (mm)")
        bad = [x for x in sub if x["outcome"] != "converged"]
        if bad:
            ax.scatter([x["factor"] for x in bad], [1e-16] * len(bad), marker="x", color=col)
    ax.text(0.98, 0.04, "x: NewtonDivergence", transform=ax.transAxes, ha="right", fontsize=7)
    ax.set_xlabel("penalty factor (k = factor / mean compliance)")
    ax.set_ylabel("error")
    ax.set_title("Penalty: error against the factor (10 increments, r = 1)", fontsize=9)
    ax.grid(True, which="both", lw=0.3, alpha=0.5)
    ax.legend(fontsize=6)
    fig.tight_layout()
    files["factor"] = img / "stability_penalty_factor.png"
    fig.savefig(files["factor"], dpi=120)
    plt.close(fig)
    return files


# ------------------------------------------------------------------ report
def counts_table(rows) -> list[str]:
    L = ["| method | scene | runs | " + " | ".join(SHORT[o] for o in OUTCOMES if o != "other") + " |",
         "|---|---|---|" + "---|" * (len(OUTCOMES) - 1)]
    for m in S.METHODS:
        for sc in SCENES:
            sub = [r for r in rows if r["method"] == m and r["scene"] == sc]
            if not sub:
                continue
            L.append(f"| {m} | {sc} | {len(sub)} | " + " | ".join(
                str(sum(r["outcome"] == o for r in sub) or "") for o in OUTCOMES if o != "other") + " |")
    return L


def cell_table(rows, method, scene, r, factor=None) -> list[str]:
    sub = [x for x in rows if x["method"] == method and x["scene"] == scene and x["r"] == r
           and x["factor"] == factor]
    mus = sorted({x["mu"] for x in sub})
    incs = sorted({x["increments"] for x in sub})
    L = ["| increments \\ mu | " + " | ".join(f"{m:g}" for m in mus) + " |",
         "|---|" + "---|" * len(mus)]
    for n in incs:
        cells = []
        for mu in mus:
            c = next(x for x in sub if x["mu"] == mu and x["increments"] == n)
            if c["outcome"] == "converged":
                work = (f"{c['pivots']} piv" + (f", {c['restarts']} restarts" if c["restarts"] else "")
                        if method == "lemke" else f"{c['iterations']} it")
                cells.append(f"ok ({work}, res {c['residual']:.0e}"
                             + (f", pen {c['penetration']:.0e}" if method == "penalty" else "") + ")")
            else:
                cells.append(f"**{c['outcome']}** @{c.get('at_increment')}")
        L.append(f"| {n} | " + " | ".join(cells) + " |")
    return L


#: number formats of the generated parts that are single numbers
FORMATS = {"elapsed_min": ".1f", "example1_S1": ".3f", "example1_S50": ".3f", "example2_S1": ".3f",
           "example2_S50": ".3f", "example2_S200": ".3f", "example2_dF": ".1%"}
#: numbers derived() computes along that the prose does not quote
UNQUOTED = ("lemke_ok", "lemke_n", "staggered_ok", "staggered_n", "penalty_ok", "penalty_n",
            "example1_S200", "example1_F1", "example1_F50", "example2_F1", "example2_F50",
            "scan_penalty_r1", "scan_penalty_r2")


def generated(data: dict, cmd: str) -> dict[str, str]:
    """The generated parts of docs/stability.md: tables and the numbers the prose quotes."""
    rows = data["grid"]
    info = data["machine"]
    ctx = {k: v for k, v in derived(data).items() if k not in UNQUOTED}
    ctx.update({
        "machine": f"{info['cpu']}, {info['cores']} cores; date: {info['date']}; "
                   f"thermocontact git {info['git']}",
        "cmd": f"`{cmd}`", "elapsed_min": data["elapsed_s"] / 60, "n_runs": len(rows),
        "counts_table": "\n".join(counts_table(rows)),
        "tols": ", ".join(f"{k}: {v:.2e} mm" for k, v in data["tols"].items()),
        "mu_scan_table": "\n".join(mu_scan_table(data["mu_scan"])),
        "path_table": "\n".join(path_table(data["path"])),
        "factor_table": "\n".join(factor_table(data["penalty_factor"])),
        "barber_table": "\n".join(barber_table(data["barber"])),
        "degeneracy_table": "\n".join(degeneracy_table(data["degeneracy"])),
        "lemke_e2_table": "\n".join(cell_table(rows, "lemke", "example2", 1)),
        "staggered_e2_table": "\n".join(cell_table(rows, "staggered", "example2", 1)),
        "penalty_e1_table": "\n".join(cell_table(rows, "penalty", "example1", 1, DEFAULT_FACTOR)),
        "penalty_e2_table": "\n".join(cell_table(rows, "penalty", "example2", 1, DEFAULT_FACTOR)),
    })
    return {k: _text(v, FORMATS.get(k, "")) for k, v in ctx.items()}


def _text(v, spec: str) -> str:
    """A generated number as the prose quotes it; a text (e.g. 'n/a') as it is."""
    if isinstance(v, str):
        return v
    try:
        return format(v, spec)
    except (TypeError, ValueError):
        return "n/a"


def mu_scan_table(rows) -> list[str]:
    L = ["| r | mu | lemke | staggered | penalty |", "|---|---|---|---|---|"]
    for x in rows:
        L.append(f"| {x['r']} | {x['mu']:.1f} | {x['lemke']} | {x['staggered']} | {x['penalty']} |")
    return L


def path_table(rows) -> list[str]:
    """Rows: increments; columns: the final total normal and tangential force per (scene, mu)."""
    keys = sorted({(x["scene"], x["mu"]) for x in rows}, key=lambda k: (k[0] != "example2", k[1]))
    keys = [k for k in keys if k[0] == "example2"] + [k for k in keys if k[0] == "example1" and k[1] == 0.3]
    L = ["| increments | Example 2: first contact at load factor | "
         + " | ".join(f"{'Ex. 2' if sc == 'example2' else 'Ex. 1'}, mu = {mu:g}: F / S (N/mm)" for sc, mu in keys)
         + " |", "|---|---|" + "---|" * len(keys)]
    for n in sorted({x["increments"] for x in rows}):
        cells = []
        lam = None
        for sc, mu in keys:
            x = next((y for y in rows if y["scene"] == sc and y["mu"] == mu and y["increments"] == n
                      and y["method"] == "lemke"), None)
            st = next((y for y in rows if y["scene"] == sc and y["mu"] == mu and y["increments"] == n
                       and y["method"] == "staggered"), None)
            if x is None:
                cells.append("–")
            elif x["outcome"] == "converged":
                if sc == "example2" and lam is None:
                    lam = x["first_contact_lambda"]
                same = st is not None and st["outcome"] == "converged" and abs(st["tangential"] - x["tangential"]) <= 1e-6 * max(1.0, abs(x["tangential"]))
                cells.append(f"{x['force']:.2f} / {x['tangential']:.2f}" + ("" if same else " (staggered: "
                             + (f"{st['tangential']:.2f}" if st and st["outcome"] == "converged" else (st or {}).get("outcome", "–")) + ")"))
            else:
                alt = (f"; staggered {st['force']:.2f} / {st['tangential']:.2f}"
                       if st and st["outcome"] == "converged" else "")
                cells.append(f"**{x['outcome']}** @{x.get('at_increment')}{alt}")
        L.append(f"| {n} | {'%.3f' % lam if lam is not None else '–'} | " + " | ".join(cells) + " |")
    return L


def degeneracy_table(rows) -> list[str]:
    L = ["| initial gap (mm) | mu | outcome | pivots, increment 1 | pivots, increments 2-10 | restarts | F (N/mm) | residual |",
         "|---|---|---|---|---|---|---|---|"]
    for x in rows:
        if x["outcome"] != "converged":
            L.append(f"| {x['gap']:g} | {x['mu']:g} | **{x['outcome']}** | | | | | |")
            continue
        L.append(f"| {x['gap']:g} | {x['mu']:g} | ok | {x['pivots'][0]} | {sum(x['pivots'][1:])} | "
                 f"{x['restarts']} | {x['force']:.6f} | {x['residual']:.0e} |")
    return L


def factor_table(rows) -> list[str]:
    scen = sorted({(x["scene"], x["mu"]) for x in rows})
    L = ["| factor | " + " | ".join(f"{s}, mu = {m:g}: err F / penetration (mm) / its" for s, m in scen) + " |",
         "|---|" + "---|" * len(scen)]
    for f in sorted({x["factor"] for x in rows}):
        cells = []
        for s, m in scen:
            x = next(y for y in rows if y["scene"] == s and y["mu"] == m and y["factor"] == f)
            cells.append(f"{x['force_error']:.1e} / {x['penetration']:.1e} / {x['iterations']}"
                         if x["outcome"] == "converged" else f"**{x['outcome']}**")
        L.append(f"| 1e{int(round(np.log10(f)))} | " + " | ".join(cells) + " |")
    return L


def barber_table(rows) -> list[str]:
    L = ["| nx | pairs | mu | closed sets tried | consistent closed sets | lemke | staggered | penalty |",
         "|---|---|---|---|---|---|---|---|"]
    for x in rows:
        cons = ", ".join("{" + ",".join(map(str, c)) + "}" for c in x["consistent"]) or "none"
        L.append(f"| {x['nx']} | {x['pairs']} | {x['mu']:g} | {x['subsets']} | {cons} | {x['lemke']} | "
                 f"{x['staggered']} | {x['penalty']} |")
    return L


def derived(data: dict) -> dict:
    """Numbers the explanation quotes, computed from this run."""
    rows = data["grid"]
    c = {}

    def n_of(**kw):
        return sum(all(r.get(k) == v for k, v in kw.items()) for r in rows)

    for m in S.METHODS:
        sub = [r for r in rows if r["method"] == m]
        c[f"{m}_ok"] = sum(r["outcome"] == "converged" for r in sub)
        c[f"{m}_n"] = len(sub)
    # Example 1 path independence, Example 2 path dependence (Lemke, r = 1)
    p = data["path"]

    def S_of(sc, mu, n):
        x = next((y for y in p if y["scene"] == sc and y["mu"] == mu and y["increments"] == n
                  and y["method"] == "lemke"), None)
        return x["tangential"] if x and x["outcome"] == "converged" else float("nan")

    def F_of(sc, mu, n):
        x = next((y for y in p if y["scene"] == sc and y["mu"] == mu and y["increments"] == n
                  and y["method"] == "lemke"), None)
        return x["force"] if x and x["outcome"] == "converged" else float("nan")

    for sc in ("example1", "example2"):
        c[f"{sc}_S1"] = S_of(sc, 0.3, 1)
        c[f"{sc}_S50"] = S_of(sc, 0.3, 50)
        c[f"{sc}_S200"] = S_of(sc, 0.3, 200)
        c[f"{sc}_F1"] = F_of(sc, 0.3, 1)
        c[f"{sc}_F50"] = F_of(sc, 0.3, 50)
    c["example2_dF"] = abs(c["example2_F1"] - c["example2_F50"]) / c["example2_F50"]
    # first mu of the scan where Lemke / staggered fail
    for m in ("lemke", "staggered", "penalty"):
        for r in sorted({x["r"] for x in data["mu_scan"]}):
            bad = [x["mu"] for x in data["mu_scan"] if x["r"] == r and not x[m].startswith("ok")]
            c[f"scan_{m}_r{r}"] = f"{min(bad):.1f}" if bad else "none up to 2.5"
    # penalty factor range that converged
    pf = data["penalty_factor"]
    badf = [x["factor"] for x in pf if x["outcome"] != "converged" and x["factor"] > 1e6]
    allok = [f for f in sorted({x["factor"] for x in pf})
             if all(x["outcome"] == "converged" for x in pf if x["factor"] == f)]
    c["factor_max_ok"] = f"1e{int(round(np.log10(max(allok))))}" if allok else "-"
    c["factor_min_bad"] = f"1e{int(round(np.log10(min(badf))))}" if badf else "none"
    # penetration errors in the grid
    c["pen_errors"] = n_of(outcome="PenetrationError")
    c["bound"] = ", ".join(f"{x['bound']:.2f} (r = {x['r']})" for x in data["stiffness"])
    c["kratio"] = ", ".join(f"{x['kt'] / x['kn']:.3f}" for x in data["stiffness"])
    c["newton_e2_friction"] = sum(1 for r in rows if r["method"] == "penalty" and r["scene"] == "example2"
                                  and r["mu"] > 0 and r["outcome"] == "NewtonDivergence")
    c["penalty_e2_friction"] = sum(1 for r in rows if r["method"] == "penalty" and r["scene"] == "example2"
                                   and r["mu"] > 0)
    return c


def write_json(path: Path, data: dict) -> None:
    """Compact: one grid row per line, messages cut to 200 characters."""
    rows = [{**r, "message": r["message"][:200]} if r.get("message") else r for r in data["grid"]]
    rest = {k: v for k, v in data.items() if k != "grid"}
    body = json.dumps(rest, indent=1, default=float)
    grid = ",\n".join(json.dumps(r, default=float) for r in rows)
    path.write_text(body[:-2] + ',\n "grid": [\n' + grid + "\n ]\n}\n")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="r = 1, mu 0/0.3/2, increments 1/10, 4 factors")
    a = ap.parse_args()
    if a.quick:
        levels, mus, incs, factors = (1,), (0.0, 0.3, 2.0), (1, 10), (1.0, 1e4, 1e8, 1e15)
        doc, img = QUICK / "stability.md", QUICK / "img"
    else:
        levels, mus, incs, factors = LEVELS, MUS, INCS, FACTORS
        doc, img = DOC, ROOT / "docs" / "img"
    t0 = time.perf_counter()
    print("grid")
    rows, tols = grid(SCENES, levels, mus, incs, factors)
    print("side studies")
    data = {"grid": rows, "tols": tols, "mus": list(mus), "incs": list(incs), "factors": list(factors),
            "mu_scan": mu_scan(levels),
            "path": path_dependence(incs=(1, 2, 10, 50) if a.quick else
                                    (1, 2, 3, 4, 5, 8, 10, 20, 40, 50, 100, 200)),
            "penalty_factor": penalty_factor_study(factors if a.quick else FACTORS),
            "degeneracy": degeneracy(),
            "stiffness": stiffness_ratio(levels),
            "barber": barber_enumeration(nxs=(1, 2) if a.quick else (1, 2, 4),
                                         mus=(0.0, 2.0) if a.quick else (0.0, 0.3, 1.0, 1.5, 2.0))}
    data["elapsed_s"] = time.perf_counter() - t0
    data["machine"] = machine()
    files = charts(data, img)
    assert all(f.parent == doc.parent / "img" for f in files.values()), "docs/stability.md links img/"
    cmd = "python benchmarks/stability.py" + (" --quick" if a.quick else "")
    update_doc(doc, generated(data, cmd), template=DOC, missing="n/a")
    stem = "stability" + ("_quick" if a.quick else "")
    out_json = (QUICK if a.quick else RESULTS) / f"{stem}.json"
    out_json.parent.mkdir(parents=True, exist_ok=True)
    write_json(out_json, data)
    print(f"wrote {doc}, {', '.join(str(f) for f in files.values())}, {out_json}")
    print(f"elapsed {data['elapsed_s']:.1f} s, {dt.datetime.now():%Y-%m-%d %H:%M}")


if __name__ == "__main__":
    main()
