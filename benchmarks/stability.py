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

Each method of the grid and of the side studies runs ALONE (``fallback: False``):
the maps show where that method fails. The default configuration (no options:
``lemke`` with the fallback chain, cutbacks and the enumeration) is a fourth
row of the grid ("default"), with the method that solved each increment
(``method_used``), the sub-increments, and the verdict of a refusal (proven or
unproven). Two more studies: the Barber block with a pressure-dependent
conductance (examples/barber_conductance.toml: the profiles per mu, a sweep of
h0, a constant conductance for comparison), and what the fallback and the
cutbacks change (Example 2 at mu = 1 with 100 ... 800 increments; a cut-back
increment of the conductance block).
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
from _common import RESULTS, ROOT, generated_names, machine, update_doc  # noqa: E402

import tempfile  # noqa: E402

QUICK = Path(tempfile.gettempdir()) / "thermocontact_quick"
#: the prose; this script rewrites its generated parts (tables, quoted numbers)
DOC = ROOT / "docs" / "stability.md"

from thermocontact import _core  # noqa: E402
from thermocontact.build import build_problem  # noqa: E402

#: each method alone: the fallback chain (docs/methods.md) would hide its failures
ALONE = {"fallback": False}
#: the rows of the grid: each method alone, then the default configuration
GRID_METHODS = (*S.METHODS, "default")
#: the conductance scene of section 7 (the Barber block, h = h0 (p/p0)^m)
CONDUCTANCE_SCENE = ROOT / "examples" / "barber_conductance.toml"
MUS = (0.0, 0.1, 0.3, 0.5, 1.0, 2.0)
INCS = (1, 2, 5, 10, 50)
FACTORS = tuple(10.0 ** k for k in range(0, 17))
LEVELS = (1, 2)
SCENES = ("example1", "example2", "barber")
DEFAULT_FACTOR = 1e4
OUTCOMES = ("converged", "LcpRayTermination", "PivotLimit", "CyclingError", "StatusOscillation",
            "NewtonDivergence", "PenetrationError", "NoEquilibrium", "VerificationError",
            "ConductanceDivergence", "other")
#: the columns of the outcome table (the conductance iteration is not in the grid)
TABLE_OUTCOMES = tuple(o for o in OUTCOMES if o not in ("ConductanceDivergence", "other"))
COLOR = {"converged": "#4daf4a", "LcpRayTermination": "#e41a1c", "PivotLimit": "#ff7f00",
         "CyclingError": "#984ea3", "StatusOscillation": "#a65628", "NewtonDivergence": "#377eb8",
         "PenetrationError": "#f781bf", "NoEquilibrium": "#999999", "VerificationError": "#ffff33",
         "ConductanceDivergence": "#66c2a5", "other": "#000000"}
SHORT = {"converged": "ok", "LcpRayTermination": "ray", "PivotLimit": "piv", "CyclingError": "cyc",
         "StatusOscillation": "osc", "NewtonDivergence": "newt", "PenetrationError": "pen",
         "NoEquilibrium": "noeq", "VerificationError": "ver", "ConductanceDivergence": "cond",
         "other": "?"}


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


def verdict(message: str) -> str | None:
    """'proven' or 'unproven': the enumeration's verdict on an increment nothing
    solved, as the default's error message states it (None: not enumerated)."""
    m = re.search(r"\b(unproven|proven):", message)
    return m.group(1) if m else None


#: the core's names of the methods of the fallback chain (``method_used``)
CHAIN = ("lemke", "lemke from a cold start", "active set", "staggered", "enumeration")


def chain_summary(d: dict) -> dict:
    """Which method solved each increment and in how many pieces (the default's chain):
    the increments another method than the chosen one solved, the cut-back ones."""
    chosen = str(d.get("method", "lemke")).replace("_", " ")
    used = [str(m) for m in d.get("method_used", [])]
    sub = [int(v) for v in d.get("sub_increments", [1] * len(used))]
    counts = {m: used.count(m) for m in dict.fromkeys(used)}
    return {"method_used": counts,
            "fallback_increments": [k + 1 for k, m in enumerate(used) if m != chosen],
            "cut_increments": [[k + 1, n] for k, n in enumerate(sub) if n > 1],
            "sub_max": max(sub, default=1)}


def outcome(pb, mu: float, inc: int, opts: dict) -> dict:
    return run(pb, mu, inc, opts)[0]


def run(pb, mu: float, inc: int, opts: dict) -> tuple[dict, dict | None]:
    """One solve: its grid row and the solve dict (None when it failed)."""
    t0 = time.perf_counter()
    try:
        d = pb.solve(mu, inc, opts)
    except _core.ThermocontactError as e:
        m = re.search(r"increment (\d+)", str(e))
        cls = type(e).__name__
        return {"outcome": cls if cls in OUTCOMES else "other", "class": cls, "message": str(e), "increments": inc,
                "at_increment": int(m.group(1)) if m else None, "verdict": verdict(str(e)),
                "seconds": time.perf_counter() - t0}, None
    st = np.asarray(d["status"])
    closed = np.flatnonzero((st != 0).any(axis=1))
    return {"outcome": "converged", "seconds": time.perf_counter() - t0, "increments": inc, **chain_summary(d),
            "residual": float(np.max(d["residual"])), "penetration": float(np.max(d["penetration"])),
            "elastic_slip": float(np.max(d["elastic_slip"])),
            "iterations": int(np.max(d["iterations"])), "pivots": int(np.sum(d["pivots"])),
            "restarts": int(np.sum(d["restarts"])), "force": float(np.sum(d["P"][-1])),
            "tangential": float(np.sum(d["S_T"][-1])),
            "heat": float(np.sum(d["Q"][-1])),
            "first_contact": int(closed[0]) + 1 if len(closed) else None,
            "status": "".join(str(int(s)) for s in st[-1]),
            "thermal_violations": int(np.sum(d["thermal_violations"]))}, d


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
                                 "factor": None, **outcome(pb, mu, inc, {"method": m, **ALONE})})
                    n += 1
                for f in factors:
                    rows.append({"scene": name, "r": r, "method": "penalty", "mu": mu,
                                 "increments": inc, "factor": f,
                                 **outcome(pb, mu, inc, {"method": "penalty", "penalty_factor": f,
                                                         "penetration_tol": tol, **ALONE})})
                    n += 1
                # the default configuration: no options (lemke, the fallback chain, cutbacks)
                rows.append({"scene": name, "r": r, "method": "default", "mu": mu, "increments": inc,
                             "factor": None, **outcome(pb, mu, inc, {})})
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
                o = outcome(pb, float(mu), 1, {"method": m, **ALONE})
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
                    o = outcome(pb, mu, n, {"method": m, **ALONE})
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
                d = b.problem.solve(mu, 10, {"method": "lemke", **ALONE})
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
        d = pb.solve(2.0, 1, {"method": "penalty", "penalty_factor": 1.0, **ALONE})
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
            o = outcome(pb, mu, 10, {"method": "penalty", "penalty_factor": f, **ALONE})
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
            says = {m: outcome(pb, mu, 1, {"method": m, **ALONE}) for m in S.METHODS}
            out.append({"nx": nx, "pairs": p, "mu": mu, "subsets": 2 ** p - 1,
                        "consistent": [list(map(int, c)) for c in found],
                        **{m: (o["outcome"] if o["outcome"] != "converged" else "ok " + o["status"])
                           for m, o in says.items()}})
    log(f"  Barber enumeration: {len(out)} rows")
    return out


def _with_law(sc, law: dict):
    """``sc`` with its (only) contact pair set's thermal law replaced by ``law``, set up."""
    b = build_problem(sc.with_values({"contact.pairs[0].thermal": dict(law)}))
    b.problem.setup()
    return b


def conductance_study(mus=(0.0, 0.5, 1.0, 1.5), sweep_mus=(0.0, 0.5, 1.0, 1.5, 2.0),
                      h0s=tuple(10.0 ** (k / 2) for k in range(-8, 5)),
                      constant_hs=(1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1), log=print) -> dict:
    """Section 7: the Barber block of examples/barber_conductance.toml (h = h0 (p/p0)^m),
    solved as a user would (the scene's solver options, the default fallback chain):
    the profiles along the bottom per mu, each state checked against the contact
    invariants (thermocontact.checks); the same block with perfect contact and with
    a constant conductance; a sweep of h0 (the perfect-contact limit where it exists)."""
    from thermocontact import checks, load_scene
    from thermocontact.results import Results

    sc = load_scene(CONDUCTANCE_SCENE)
    law = dict(sc.raw["contact"]["pairs"][0]["thermal"])
    opts = sc.solver.options()
    n = sc.load.increments
    built = _with_law(sc, law)
    profiles = []
    for mu in mus:
        o, d = run(built.problem, mu, n, opts)
        o["mu"] = mu
        if d is not None:
            A = np.asarray(d["area"])
            order = np.argsort(d["pair_x"])
            st = np.asarray(d["status"][-1])[order]
            o.update({
                "x": np.asarray(d["pair_x"])[order].tolist(),
                "p": (np.asarray(d["P"][-1]) / A)[order].tolist(),
                "q": (np.asarray(d["Q"][-1]) / A)[order].tolist(),
                "h": np.asarray(d["conductance"][-1])[order].tolist(),
                "jump": (np.asarray(d["T1"][-1]) - np.asarray(d["T2"][-1]))[order].tolist(),
                "closed": (st != 0).tolist(), "status_x": "".join(str(int(v)) for v in st),
                "thermal_change": float(d["thermal_change"][-1]),
                "open_heat": float(np.abs(np.asarray(d["Q"][-1])[np.asarray(d["status"][-1]) == 0]).max(initial=0.0)),
                "heat_max": float(np.abs(d["Q"][-1]).max()),
                "violations": checks.violations(Results(d, sc.name, {}), built)})
        profiles.append(o)
    # the same block with perfect contact (the default law) and with a constant conductance
    perfect = _with_law(sc, {"law": "perfect"})
    constant = {h: _with_law(sc, {"law": "conductance", "h": h}) for h in constant_hs}
    compare = []
    for mu in sweep_mus:
        compare.append({"mu": mu, "law": "perfect", "h": None, **outcome(perfect.problem, mu, n, {})})
        for h, b in constant.items():
            compare.append({"mu": mu, "law": "constant", "h": h, **outcome(b.problem, mu, n, {})})
    # h0 from 1e-4 to 1e2: the power law of the scene with another coefficient
    sweep = []
    for h0 in h0s:
        b = _with_law(sc, {**law, "h0": h0})
        for mu in sweep_mus:
            o, d = run(b.problem, mu, n, opts)
            o.update(h0=h0, mu=mu)
            if d is not None:
                closed = np.asarray(d["status"][-1]) != 0
                jump = np.asarray(d["T1"][-1]) - np.asarray(d["T2"][-1])
                o["jump_closed"] = float(np.abs(jump[closed]).max()) if closed.any() else None
            sweep.append(o)
    # more increments: where (at which load factor) the outer iteration gives up
    more = []
    for h0 in (h for h in h0s if 0.2 <= h <= 1.5):
        b = _with_law(sc, {**law, "h0": h0})
        for k in (10, 50):
            more.append({"h0": h0, "mu": 0.0, "increments": k, **outcome(b.problem, 0.0, k, opts)})
    log(f"  conductance study: {len(profiles)} profiles, {len(compare)} comparisons, "
        f"{len(sweep)} sweep runs")
    return {"law": law, "options": {k: opts[k] for k in ("thermal_tol", "max_thermal_iterations")
                                    if k in opts},
            "profiles": profiles, "compare": compare, "sweep": sweep, "more_increments": more}


def fallback_study(incs=(100, 200, 400, 800), cut_incs=(10, 20, 40, 80, 160), cut_h0=1.0,
                   cut_mu=1.0, log=print) -> dict:
    """Section 8. Example 2 (r = 1) at mu = 1: the default configuration, Lemke alone and
    the staggered method alone over 100 ... 800 increments (the final F / S, which
    method solved which increment). Then cut-back increments: the conductance block
    of section 7 with h0 = ``cut_h0`` at mu = ``cut_mu``, whose last increments of 10 the
    chain solves only in pieces, against the same block in more increments."""
    from thermocontact import load_scene

    pb = problem("example2", 1)
    ex2 = []
    for n in incs:
        for label, opts in (("default", {}), ("lemke", {"method": "lemke", **ALONE}),
                            ("staggered", {"method": "staggered", **ALONE})):
            ex2.append({"increments": n, "config": label, **outcome(pb, 1.0, n, opts)})
    from thermocontact import checks
    from thermocontact.results import Results

    sc = load_scene(CONDUCTANCE_SCENE)
    b = _with_law(sc, {**sc.raw["contact"]["pairs"][0]["thermal"], "h0": cut_h0})
    opts = sc.solver.options()
    cut = []
    for n in cut_incs:
        for label, o in (("default", opts), ("lemke", {**opts, **ALONE})):
            row, d = run(b.problem, cut_mu, n, o)
            row.update(increments=n, config=label)
            if d is not None:
                row["status_x"] = "".join(str(int(v)) for v in
                                          np.asarray(d["status"][-1])[np.argsort(d["pair_x"])])
                row["violations"] = checks.violations(Results(d, sc.name, {}), b)
                op = np.asarray(d["status"]) == 0
                Q, P, St = (np.abs(np.asarray(d[k])) for k in ("Q", "P", "S_T"))
                row["open_load"] = float(max(P[op].max(initial=0.0), St[op].max(initial=0.0)))
                row["open_heat_rel"] = float(Q[op].max(initial=0.0) / Q.max())
            cut.append(row)
    log(f"  fallback study: {len(ex2) + len(cut)} runs")
    return {"example2": ex2, "mu": 1.0, "cut": cut, "cut_h0": cut_h0, "cut_mu": cut_mu}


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


#: the colour of a default run solved with a fallback method at some increment (the
#: method that solved most of those increments)
FALLBACK_COLOR = {"lemke": COLOR["converged"], "lemke from a cold start": "#b3de69",
                  "active set": "#1b9e77", "staggered": "#e6ab02", "enumeration": "#fdb462"}


def _default_cell(c: dict) -> tuple[str, str]:
    """Colour and text of one cell of the default map."""
    if c["outcome"] == "converged":
        extra = {m: n for m, n in c["method_used"].items() if m != "lemke"}
        m = max(extra, key=extra.get) if extra else "lemke"
        txt = "ok" if m == "lemke" else {"lemke from a cold start": "cold", "active set": "AS",
                                         "staggered": "stag", "enumeration": "enum"}.get(m, m)
        if extra:
            txt += f" {sum(extra.values())}/{c['increments']}"
        if c["cut_increments"]:
            txt += f"\n\u00f7{c['sub_max']}"
        return FALLBACK_COLOR.get(m, COLOR["converged"]), txt
    return COLOR[c["outcome"]], f"{SHORT[c['outcome']]}\n{c.get('verdict') or 'no verdict'}"


def _default_map(ax, rows, mus, incs, title):
    from matplotlib.colors import to_rgb
    from matplotlib.patches import Rectangle

    img = np.ones((len(incs), len(mus), 3))
    for i, n in enumerate(incs):
        for j, mu in enumerate(mus):
            c = next((x for x in rows if x["mu"] == mu and x["increments"] == n), None)
            if c is None:
                continue
            col, txt = _default_cell(c)
            img[i, j] = to_rgb(col)
            if c.get("verdict") == "unproven":  # hatched: refused without a proof
                ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch="//",
                                       edgecolor=(1.0, 1.0, 1.0, 0.45), lw=0, zorder=2))
            ax.text(j, i, txt, ha="center", va="center", fontsize=6, zorder=3,
                    bbox=dict(facecolor=col, edgecolor="none", pad=0.6),
                    color="white" if col in (COLOR["CyclingError"], COLOR["LcpRayTermination"],
                                             FALLBACK_COLOR["active set"]) else "black")
    ax.imshow(img, origin="lower", aspect="auto")
    ax.set_xticks(range(len(mus)), [f"{m:g}" for m in mus], fontsize=7)
    ax.set_yticks(range(len(incs)), [str(n) for n in incs], fontsize=7)
    ax.set_title(title, fontsize=8)
    ax.set_xlabel("friction coefficient mu", fontsize=7)
    ax.set_ylabel("increments", fontsize=7)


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
        fig.suptitle(f"{m} alone (fallback = false): outcome over mu x increments (cell text: ok + "
                     "iterations when > 1, or failure @ increment)", fontsize=9)
        fig.tight_layout(rect=(0, 0.06, 1, 0.96))
        files[m] = img / f"stability_{m}.png"
        fig.savefig(files[m], dpi=120)
        plt.close(fig)
    # the default configuration: what solved each cell, or the verdict of a refusal
    dflt = [x for x in rows if x["method"] == "default"]
    if dflt:
        fig, axes = plt.subplots(len(scenes), len(levels), figsize=(4.6 * len(levels), 3.2 * len(scenes)),
                                 squeeze=False)
        for i, sc in enumerate(scenes):
            for j, r in enumerate(levels):
                _default_map(axes[i][j], [x for x in dflt if x["scene"] == sc and x["r"] == r],
                             data["mus"], data["incs"], f"{sc}, r = {r}")
        used = sorted({m for x in dflt if x["outcome"] == "converged" for m in x["method_used"]},
                      key=CHAIN.index)
        bad = [o for o in OUTCOMES if o != "converged" and any(x["outcome"] == o for x in dflt)]
        handles = ([Patch(color=FALLBACK_COLOR[m], label=("solved by lemke" if m == "lemke" else
                                                          f"some increments by {m}")) for m in used]
                   + [Patch(color=COLOR[o], label=f"refused: {o}") for o in bad])
        if any(x.get("verdict") == "unproven" for x in dflt):
            handles.append(Patch(facecolor="0.6", hatch="///", edgecolor="white",
                                 label="hatched: refused, unproven"))
        fig.legend(handles=handles, loc="lower center", ncol=min(3, len(handles)), fontsize=7)
        fig.suptitle("default configuration (lemke + fallback chain): outcome over mu x increments\n"
                     "cell text: the fallback method (AS = active set, cold = lemke from a cold start, "
                     "stag = staggered) and the increments it solved,\n\u00f7n = the most pieces of a "
                     "cut-back increment; or the refusal and the enumeration's verdict", fontsize=8)
        fig.tight_layout(rect=(0, 0.06, 1, 0.95))
        files["default"] = img / "stability_default.png"
        fig.savefig(files["default"], dpi=120)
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
    fig.suptitle("penalty alone (fallback = false): outcome over mu x increments (default factor) and mu x factor "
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

    if "conductance" in data:
        files["conductance"] = conductance_chart(data["conductance"], img / "stability_conductance.png")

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


def conductance_chart(c: dict, path: Path) -> Path:
    """Section 7: along the block's bottom per mu the pressure, the heat flux, the
    conductance and the temperature jump; over h0 the heat flow and the outer iterations."""
    import matplotlib.pyplot as plt

    law = c["law"]
    fig, axes = plt.subplots(2, 3, figsize=(13.5, 7.6))
    prof = [o for o in c["profiles"] if o["outcome"] == "converged"]
    panels = (("p", "contact pressure p = P/A (MPa)", True),
              ("q", "interface heat flux q = Q/A (W/mm$^2$)", True),
              ("h", "conductance h used (W/(mm$^2$ \u00b0C))", True),
              ("jump", "temperature jump T1 \u2212 T2 (\u00b0C)", False))
    where = ((0, 0), (0, 1), (0, 2), (1, 0))
    for (key, label, logy), (i, j) in zip(panels, where):
        ax = axes[i][j]
        for k, o in enumerate(prof):
            x, v, closed = (np.asarray(o[n], float) for n in ("x", key, "closed"))
            closed = closed.astype(bool)
            col = f"C{k}"
            if logy:  # the line breaks where a pair is open (p = q = h = 0 there)
                ax.semilogy(x, np.where(closed, v, np.nan), "o-", ms=4, color=col, label=f"mu = {o['mu']:g}")
            else:
                ax.plot(x, v, "o-", ms=4, color=col, label=f"mu = {o['mu']:g}")
                ax.plot(x[~closed], v[~closed], "s", ms=8, mfc="none", color=col)
        if logy:
            lo = ax.get_ylim()[0] / 3.0
            for k, o in enumerate(prof):
                x, closed = np.asarray(o["x"], float), np.asarray(o["closed"], bool)
                ax.plot(x[~closed], np.full((~closed).sum(), lo * 1.35 ** (k + 1)), "x", ms=6, mew=1.5,
                        color=f"C{k}")
            ax.set_ylim(bottom=lo)
            ax.text(0.02, 0.03, "\u00d7: open pairs (0 there)", transform=ax.transAxes, fontsize=7)
        ax.set_xlabel("x (mm) along the bottom of the block")
        ax.set_ylabel(label, fontsize=9)
        ax.grid(True, which="both", lw=0.3, alpha=0.5)
    axes[0][0].legend(fontsize=8, loc="upper left")
    axes[1][0].legend(fontsize=8, loc="lower left")
    axes[1][0].text(0.02, 0.30, "hollow squares: open pairs (insulated)", transform=axes[1][0].transAxes,
                    fontsize=7)
    # the sweep of h0
    sw = c["sweep"]
    mus = sorted({x["mu"] for x in sw})
    perfect = {x["mu"]: x for x in c["compare"] if x["law"] == "perfect"}
    ax, ax2 = axes[1][1], axes[1][2]
    for k, mu in enumerate(mus):
        sub = sorted((x for x in sw if x["mu"] == mu), key=lambda x: x["h0"])
        ok = [x for x in sub if x["outcome"] == "converged"]
        bad = [x for x in sub if x["outcome"] != "converged"]
        col = f"C{k}"
        ax.semilogx([x["h0"] for x in ok], [x["heat"] for x in ok], "o-", ms=4, color=col, label=f"mu = {mu:g}")
        ax2.loglog([x["h0"] for x in ok], [x["iterations"] for x in ok], "o-", ms=4, color=col,
                   label=f"mu = {mu:g}")
        if bad:
            lim = c["options"].get("max_thermal_iterations", 200)
            ax2.plot([x["h0"] for x in bad], [lim * 1.12 ** k] * len(bad), "x", ms=6, mew=1.5, color=col)
        pf = perfect.get(mu)
        if pf is not None and pf["outcome"] == "converged":
            ax.axhline(pf["heat"], color=col, ls="--", lw=1)
            ax.text(1.5e2, pf["heat"] * 1.04, f"perfect contact, mu = {mu:g}", color=col, fontsize=7,
                    ha="right", va="bottom")
    ax.set_xlabel("h0 (W/(mm$^2$ \u00b0C)) at p0 = %g MPa" % law["p0"])
    ax.set_ylabel("heat flow into the floor \u03a3 Q (W/mm)", fontsize=9)
    ax.grid(True, which="both", lw=0.3, alpha=0.5)
    ax.legend(fontsize=7, loc="upper left")
    ax.text(0.98, 0.03, "a curve ends where the default chain\n(outer iteration, active set, cutbacks)\nfinds no state", ha="right",
            transform=ax.transAxes, fontsize=7)
    ax2.set_xlabel("h0 (W/(mm$^2$ \u00b0C))")
    ax2.set_ylabel("iterations of the method that solved it", fontsize=9)
    ax2.text(0.98, 0.52, "\u00d7: refused by the default chain\n(ConductanceDivergence; the outer iteration\nstops at %d, the active set after Newton)"
             % c["options"].get("max_thermal_iterations", 200), ha="right", transform=ax2.transAxes, fontsize=7)
    ax2.legend(fontsize=7, loc="lower right", bbox_to_anchor=(1.0, 0.07))
    ax2.grid(True, which="both", lw=0.3, alpha=0.5)
    fig.suptitle(f"Barber block (examples/barber_conductance.toml), h = h0 (p/p0)^m, m = {law['m']:g}: "
                 f"top row and bottom left at h0 = {law['h0']:g}; bottom middle and right: h0 swept",
                 fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


# ------------------------------------------------------------------ report
def counts_table(rows) -> list[str]:
    L = ["| method | scene | runs | " + " | ".join(SHORT[o] for o in TABLE_OUTCOMES) + " |",
         "|---|---|---|" + "---|" * len(TABLE_OUTCOMES)]
    for m in GRID_METHODS:
        for sc in SCENES:
            sub = [r for r in rows if r["method"] == m and r["scene"] == sc]
            if not sub:
                continue
            name = f"{m} alone" if m != "default" else "**default** (lemke + fallback)"
            L.append(f"| {name} | {sc} | {len(sub)} | " + " | ".join(
                str(sum(r["outcome"] == o for r in sub) or "") for o in TABLE_OUTCOMES) + " |")
    return L


def _used(c: dict) -> str:
    """What solved a default run: the fallback methods and the increments they solved."""
    extra = {m: n for m, n in c["method_used"].items() if m != "lemke"}
    parts = [f"{m} at {n} of {c['increments']} increments" for m, n in extra.items()]
    if c["cut_increments"]:
        parts.append(f"{len(c['cut_increments'])} increments cut back (at most {c['sub_max']} pieces)")
    return ", ".join(parts) or "lemke"


def default_table(rows) -> list[str]:
    """The default configuration per scene and level: what solved, what it refused and why."""
    L = ["| scene | r | runs | solved | every increment by lemke | with a fallback method (which) | with cutbacks | "
         "refused: proven no state | refused: unproven |", "|---|---|---|---|---|---|---|---|---|"]
    for sc in SCENES:
        for r in sorted({x["r"] for x in rows}):
            sub = [x for x in rows if x["method"] == "default" and x["scene"] == sc and x["r"] == r]
            if not sub:
                continue
            ok = [x for x in sub if x["outcome"] == "converged"]
            fb = [x for x in ok if x["fallback_increments"]]
            used: dict[str, int] = {}
            for x in fb:
                for m in x["method_used"]:
                    if m != "lemke":
                        used[m] = used.get(m, 0) + 1
            cut = [x for x in ok if x["cut_increments"]]
            bad = [x for x in sub if x["outcome"] != "converged"]

            def refused(v):
                b = [x for x in bad if x.get("verdict") == v]
                if not b:
                    return ""
                cls = sorted({x["outcome"] for x in b})
                mus = sorted({x["mu"] for x in b})
                return f"{len(b)} ({', '.join(cls)}; mu = {', '.join(f'{m:g}' for m in mus)})"

            other = [x for x in bad if x.get("verdict") is None]
            plain = [x for x in ok if not x["fallback_increments"] and not x["cut_increments"]]
            L.append(f"| {sc} | {r} | {len(sub)} | {len(ok)} | {len(plain)} | "
                     f"{len(fb) or ''}" + (f" ({', '.join(f'{m}: {n}' for m, n in used.items())})" if used else "")
                     + f" | {len(cut) or ''} | {refused('proven')} | {refused('unproven')}"
                     + (f"; no verdict: {len(other)}" if other else "") + " |")
    return L


def rescued(rows) -> dict:
    """Cells of the grid a method alone refused and the default solved (verified), on the
    paper's examples and on the Barber block: ``{"<method>_<group>": (solved, refused)}``;
    method "none": the cells no method alone solved (penalty at its default factor)."""
    key = lambda x: (x["scene"], x["r"], x["mu"], x["increments"])  # noqa: E731
    default = {key(x): x for x in rows if x["method"] == "default"}
    groups = {"examples": ("example1", "example2"), "barber": ("barber",)}
    refused: dict[str, set] = {}
    for x in rows:
        if x["method"] == "default" or (x["method"] == "penalty" and x["factor"] != DEFAULT_FACTOR):
            continue
        if x["outcome"] != "converged":
            refused.setdefault(x["method"], set()).add(key(x))
    solved_alone = {key(x) for x in rows if x["method"] != "default" and x["outcome"] == "converged"
                    and (x["method"] != "penalty" or x["factor"] == DEFAULT_FACTOR)}
    refused["none"] = {k for k in default if k not in solved_alone}
    out = {}
    for m, cells in refused.items():
        for g, scenes in groups.items():
            c = [k for k in cells if k[0] in scenes]
            out[f"{m}_{g}"] = (sum(default[k]["outcome"] == "converged" for k in c), len(c))
    return out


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
           "example2_S50": ".3f", "example2_S200": ".3f", "example2_dF": ".1%",
           "e2_F100": ".2f", "e2_S100": ".2f", "e2_F200": ".2f", "e2_S200": ".2f", "e2_F400": ".2f",
           "e2_S400": ".2f", "e2_F800": ".2f", "e2_S800": ".2f", "e2_default_vs_staggered": ".0e",
           "e2_dS_100_200": ".1f", "e2_dS_200_800": ".2f", "e2_dF_200_800": ".2f",
           "perfect_heat_mu2": ".5f", "top_heat_mu2": ".5f", "top_rel_mu2": ".0e"}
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
        "default_table": "\n".join(default_table(rows)),
        "conductance_table": "\n".join(conductance_table(data["conductance"])),
        "constant_table": "\n".join(constant_table(data["conductance"])),
        "h0_table": "\n".join(h0_table(data["conductance"])),
        "fallback_e2_table": "\n".join(fallback_e2_table(data["fallback"])),
        "cutback_table": "\n".join(cutback_table(data["fallback"])),
    })
    # the numbers sections 7 and 8 quote (those the prose has a part for)
    quoted = set(generated_names(DOC.read_text()))
    ctx.update({k: v for k, v in fallback_numbers(data).items() if k in quoted})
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


def _refusal(x: dict) -> str:
    """A refused run as the tables print it: the class and the verdict."""
    return f"**{x['outcome']}**" + (f", {x['verdict']}" if x.get("verdict") else "")


def conductance_table(c: dict) -> list[str]:
    """Per mu: perfect contact, a constant conductance and the power law of the scene."""
    law = c["law"]
    h_const = law["h0"]
    comp = {(x["mu"], x["law"], x["h"]): x for x in c["compare"]}
    L = [f"| mu | perfect contact | constant h = {h_const:g} | h = {law['h0']:g} (p/{law['p0']:g})^{law['m']:g}: "
         "status (x = 0 → 10) | Σ Q (W/mm) | peak p = P/A (MPa) | outer iterations | last relative change of h "
         "| thermocontact.checks |", "|---|---|---|---|---|---|---|---|---|"]
    for o in c["profiles"]:
        mu = o["mu"]
        pf, ct = comp.get((mu, "perfect", None)), comp.get((mu, "constant", h_const))

        def show(x):
            return "–" if x is None else ("a state" if x["outcome"] == "converged" else _refusal(x))

        if o["outcome"] != "converged":
            L.append(f"| {mu:g} | {show(pf)} | {show(ct)} | {_refusal(o)} | | | | | |")
            continue
        chk = "no violation" if not o["violations"] else (
            f"an open pair carries Q = {o['open_heat']:.1e} W/mm ({o['open_heat'] / o['heat_max']:.0e} of the "
            "largest Q; see below)" if o["open_heat"] > 0 else "; ".join(o["violations"]))
        L.append(f"| {mu:g} | {show(pf)} | {show(ct)} | ok {o['status_x']} | {o['heat']:.4f} | "
                 f"{max(o['p']):.2f} | {o['iterations']} | {o['thermal_change']:.1e} | {chk} |")
    return L


def constant_table(c: dict) -> list[str]:
    mus = sorted({x["mu"] for x in c["compare"]})
    L = ["| thermal law | " + " | ".join(f"mu = {m:g}" for m in mus) + " |", "|---|" + "---|" * len(mus)]

    def cell(x):
        return f"ok, Σ Q = {x['heat']:.3g} W/mm" if x["outcome"] == "converged" else _refusal(x)

    rows = [("perfect", None)] + sorted({("constant", x["h"]) for x in c["compare"] if x["law"] == "constant"},
                                        key=lambda k: k[1])
    for law, h in rows:
        xs = {x["mu"]: x for x in c["compare"] if x["law"] == law and x["h"] == h}
        name = "perfect (closed: T1 = T2)" if law == "perfect" else f"constant h = {h:g} W/(mm² °C)"
        L.append(f"| {name} | " + " | ".join(cell(xs[m]) for m in mus) + " |")
    return L


def h0_table(c: dict) -> list[str]:
    sw = c["sweep"]
    mus = sorted({x["mu"] for x in sw})
    L = ["| h0 (W/(mm² °C)) | " + " | ".join(f"mu = {m:g}: Σ Q (W/mm) / iterations / max jump at a closed pair (°C)"
                                             for m in mus) + " |", "|---|" + "---|" * len(mus)]
    for h0 in sorted({x["h0"] for x in sw}):
        cells = []
        for mu in mus:
            x = next(y for y in sw if y["h0"] == h0 and y["mu"] == mu)
            if x["outcome"] == "converged":
                extra = "" if not x["fallback_increments"] and not x["cut_increments"] else f" ({_used(x)})"
                cells.append(f"{x['heat']:.4f} / {x['iterations']} / {x['jump_closed']:.3g}{extra}")
            else:
                cells.append(_refusal(x))
        L.append(f"| {h0:.0e} | " + " | ".join(cells) + " |")
    perfect = {x["mu"]: x for x in c["compare"] if x["law"] == "perfect"}
    L.append("| perfect contact | " + " | ".join(
        (f"{perfect[m]['heat']:.4f} / – / 0" if perfect[m]["outcome"] == "converged" else
         "no state: " + _refusal(perfect[m])) if m in perfect else "–" for m in mus) + " |")
    return L


def fallback_e2_table(f: dict) -> list[str]:
    L = ["| increments | default: F / S (N/mm) | default: increments another method solved | "
         "default: most sub-increments | lemke alone | staggered alone: F / S (N/mm) |",
         "|---|---|---|---|---|---|"]
    for n in sorted({x["increments"] for x in f["example2"]}):
        by = {x["config"]: x for x in f["example2"] if x["increments"] == n}
        d, lm, st = by["default"], by["lemke"], by["staggered"]

        def fs(x):
            return f"{x['force']:.2f} / {x['tangential']:.2f}" if x["outcome"] == "converged" else _refusal(x)

        if d["outcome"] == "converged":
            fb = d["fallback_increments"]
            which = (", ".join(f"{m} ({n_}×)" for m, n_ in d["method_used"].items() if m != "lemke")
                     + f": {', '.join(map(str, fb))}") if fb else "none"
            L.append(f"| {n} | {fs(d)} | {which} | {d['sub_max']} | "
                     + (fs(lm) if lm["outcome"] == "converged" else f"{_refusal(lm)} @{lm['at_increment']}")
                     + f" | {fs(st)} |")
        else:
            L.append(f"| {n} | {_refusal(d)} @{d['at_increment']} | | | {fs(lm)} | {fs(st)} |")
    return L


def _ranges(ks: list[int]) -> str:
    """1, 2, 3, 5, 7, 8 -> '1-3, 5, 7-8'."""
    out, run = [], []
    for k in sorted(ks):
        if run and k == run[-1] + 1:
            run.append(k)
            continue
        if run:
            out.append(f"{run[0]}-{run[-1]}" if len(run) > 1 else str(run[0]))
        run = [k]
    if run:
        out.append(f"{run[0]}-{run[-1]}" if len(run) > 1 else str(run[0]))
    return ", ".join(out)


def cutback_table(f: dict) -> list[str]:
    L = ["| increments | default: Σ Q (W/mm) / S (N/mm) / status (x = 0 → 10) | cut-back increments (pieces) "
         "| increments another method solved | lemke alone (no fallback) |", "|---|---|---|---|---|"]
    for n in sorted({x["increments"] for x in f["cut"]}):
        by = {x["config"]: x for x in f["cut"] if x["increments"] == n}
        d, lm = by["default"], by["lemke"]
        alone = (f"{lm['heat']:.6f} / {lm['tangential']:.4f}" if lm["outcome"] == "converged"
                 else f"{_refusal(lm)} @{lm['at_increment']}")
        if d["outcome"] != "converged":
            L.append(f"| {n} | {_refusal(d)} @{d['at_increment']} | | | {alone} |")
            continue
        cuts = ", ".join(f"{k} ({p})" for k, p in d["cut_increments"]) or "none"
        fb = d["fallback_increments"]
        which = (", ".join(f"{m} ({n_}×)" for m, n_ in d["method_used"].items() if m != "lemke")
                 + f": {_ranges(fb)}") if fb else "none"
        L.append(f"| {n} | {d['heat']:.6f} / {d['tangential']:.4f} / {d['status_x']} | {cuts} | "
                 f"{which} | {alone} |")
    return L


def fallback_numbers(data: dict) -> dict:
    """The numbers sections 7 and 8 quote."""
    c, f, rows = data["conductance"], data["fallback"], data["grid"]
    out = {}
    dflt = [x for x in rows if x["method"] == "default"]
    out["default_runs"] = len(dflt)
    out["default_ok"] = sum(x["outcome"] == "converged" for x in dflt)
    out["default_fallback"] = sum(1 for x in dflt if x["outcome"] == "converged" and x["fallback_increments"])
    out["default_cut"] = sum(1 for x in dflt if x["outcome"] == "converged" and x["cut_increments"])
    out["default_proven"] = sum(x.get("verdict") == "proven" for x in dflt)
    out["default_unproven"] = sum(x.get("verdict") == "unproven" for x in dflt)
    res = rescued(rows)
    for m, (a, b) in res.items():
        out[f"rescued_{m}"] = f"{a} of {b}"
        out[f"refused_{m}"] = b
    # Example 2, mu = 1
    e2 = {(x["increments"], x["config"]): x for x in f["example2"]}

    def val(n, cfg, key):
        x = e2.get((n, cfg))
        return x[key] if x and x["outcome"] == "converged" else float("nan")

    ns = sorted({x["increments"] for x in f["example2"]})
    for n in ns:
        out[f"e2_F{n}"], out[f"e2_S{n}"] = val(n, "default", "force"), val(n, "default", "tangential")
        x = e2.get((n, "lemke"))
        out[f"e2_lemke_at{n}"] = x.get("at_increment") if x and x["outcome"] != "converged" else "none"
        out[f"e2_fb{n}"] = ", ".join(map(str, e2[(n, "default")].get("fallback_increments") or [])) or "none"
    same = [abs(val(n, "default", "tangential") - val(n, "staggered", "tangential")) for n in ns]
    out["e2_default_vs_staggered"] = max(same)
    out["e2_dS_100_200"] = abs(out["e2_S100"] - out["e2_S200"]) if 100 in ns and 200 in ns else float("nan")
    out["e2_dS_200_800"] = abs(out["e2_S200"] - out["e2_S800"]) if 800 in ns and 200 in ns else float("nan")
    out["e2_dF_200_800"] = abs(out["e2_F200"] - out["e2_F800"]) if 800 in ns and 200 in ns else float("nan")
    # the conductance block
    sw = c["sweep"]
    for mu in sorted({x["mu"] for x in sw}):
        ok = [x["h0"] for x in sw if x["mu"] == mu and x["outcome"] == "converged"]
        bad = [x["h0"] for x in sw if x["mu"] == mu and x["outcome"] != "converged"]
        out[f"h0_ok_mu{mu:g}"] = f"{max(ok):.0e}" if ok else "none"
        out[f"h0_bad_mu{mu:g}"] = f"{min(bad):.0e}" if bad else f"none up to {max(ok):.0e}"
    pf2 = next((x for x in c["compare"] if x["law"] == "perfect" and x["mu"] == 2.0), None)
    top = max((x for x in sw if x["mu"] == 2.0 and x["outcome"] == "converged"), key=lambda x: x["h0"], default=None)
    if pf2 and pf2["outcome"] == "converged" and top:
        out["perfect_heat_mu2"] = pf2["heat"]
        out["top_h0_mu2"] = f"{top['h0']:.0e}"
        out["top_heat_mu2"] = top["heat"]
        out["top_rel_mu2"] = abs(top["heat"] - pf2["heat"]) / pf2["heat"]
    prof = [o for o in c["profiles"] if o["outcome"] == "converged"]
    out["cond_solved"] = f"{len(prof)} of {len(c['profiles'])}"
    out["cond_clean"] = ", ".join(f"{o['mu']:g}" for o in prof if not o["violations"]) or "none"
    flagged = [o for o in prof if o["violations"]]
    out["cond_flagged"] = ", ".join(
        f"mu = {o['mu']:g} (Q = {o['open_heat']:.1e} W/mm at an open pair, {o['open_heat'] / o['heat_max']:.0e} "
        "of the largest Q)" for o in flagged) or "none"
    out["more_increments"] = "; ".join(
        f"h0 = {x['h0']:.1g}, {x['increments']} increments: "
        + (f"fails at increment {x['at_increment']} (λ = {x['at_increment'] / x['increments']:.2f}, "
           f"h0 λ = {x['h0'] * x['at_increment'] / x['increments']:.2f})"
           if x["outcome"] != "converged" else "converges")
        for x in c.get("more_increments", [])) or "n/a"
    ok = [x for x in f["cut"] if x["outcome"] == "converged"]
    clean = all(not x["violations"] and x["open_load"] == 0.0 and x["open_heat_rel"] == 0.0 for x in ok)
    out["cut_checks"] = (f"nothing in {len(ok)} runs (open pairs carry exactly P = S = Q = 0)"
                         if clean and ok else "see benchmarks/results/stability.json: "
                         + "; ".join(v for x in ok for v in x["violations"])[:300])
    out["cut_law"] = f"h0 = {f['cut_h0']:g} at μ = {f['cut_mu']:g}"
    bad = [x for x in f["cut"] if x["config"] == "default" and x["outcome"] != "converged"]
    out["cut_refused"] = ("; ".join(f"{x['increments']} increments: `{x['class']}` at increment "
                                    f"{x['at_increment']} ({x['verdict']})" for x in bad) or "none")
    cut = {(x["increments"], x["config"]): x for x in f["cut"]}
    d10 = cut.get((min(x["increments"] for x in f["cut"]), "default"))
    out["cut_first"] = ", ".join(f"{k} in {p} pieces" for k, p in d10["cut_increments"]) if d10 and \
        d10["outcome"] == "converged" and d10["cut_increments"] else "none"
    return out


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
    # the penalty's states the verification on the model refuses
    ver = [r for r in rows if r["method"] == "penalty" and r["outcome"] == "VerificationError"]
    c["penalty_ver"] = len(ver)
    c["penalty_ver_factors"] = ", ".join(f"1e{int(round(np.log10(f)))}"
                                         for f in sorted({r["factor"] for r in ver})) or "none"
    excess = [float(a) / float(b) - 1.0 for r in ver for a, b in
              re.findall(r"\|S\| = ([-0-9.e+]+) exceeds mu P = ([-0-9.e+]+)", r.get("message", ""))]
    c["penalty_ver_excess"] = f"{max(excess):.0%}" if excess else "n/a"
    # penetration errors in the grid
    c["pen_errors"] = n_of(outcome="PenetrationError")
    c["bound"] = ", ".join(f"{x['bound']:.2f} (r = {x['r']})" for x in data["stiffness"])
    c["kratio"] = ", ".join(f"{x['kt'] / x['kn']:.3f}" for x in data["stiffness"])
    c["newton_e2_friction"] = sum(1 for r in rows if r["method"] == "penalty" and r["scene"] == "example2"
                                  and r["mu"] > 0 and r["outcome"] == "NewtonDivergence")
    c["penalty_e2_friction"] = sum(1 for r in rows if r["method"] == "penalty" and r["scene"] == "example2"
                                   and r["mu"] > 0)
    return c


def _trim(v):
    """``v`` with every "message" cut to 200 characters, the verdict kept (dicts and lists)."""
    if isinstance(v, dict):
        return {k: (x[:200] if k == "message" and isinstance(x, str) else _trim(x)) for k, x in v.items()}
    if isinstance(v, list):
        return [_trim(x) for x in v]
    return v


def write_json(path: Path, data: dict) -> None:
    """Compact: one grid row per line, messages cut to 200 characters."""
    rows = _trim(data["grid"])
    rest = _trim({k: v for k, v in data.items() if k != "grid"})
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
                                         mus=(0.0, 2.0) if a.quick else (0.0, 0.3, 1.0, 1.5, 2.0)),
            "conductance": conductance_study(**({"h0s": (1e-4, 1e-2, 1.0, 1e2), "constant_hs": (1e-4, 1e-2)}
                                                if a.quick else {})),
            "fallback": fallback_study(**({"incs": (100, 200), "cut_incs": (10, 20)} if a.quick else {}))}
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
