"""thermocontact against CalculiX: Example 1 (mu = 0.3) and Example 2 (mu = 0).

Each case is exported with :func:`thermocontact.export_calculix.write_calculix`,
solved by ``ccx`` on one thread (OMP_NUM_THREADS=1, CCX_NPROC_EQUATION_SOLVER=1)
and by :func:`thermocontact.run_scene`, and compared at the final increment:
total normal contact force (CalculiX: the ``*CONTACT PRINT`` CF normal force of
each pair set in the .dat), the stick zone (the last node of the sticking zone
that starts at x = 0; CalculiX: from the nodal CPRESS / CSHEAR of the .frd, a
node sticks where |tau| < (1 - STICK_TOL) mu p), the first increment with a
closed pair, and the wall times (thermocontact: build + set-up + solve in this
process; CalculiX: the ccx process).

Besides the default deck, two variants show where the differences come from:
Example 1 with a 10x softer penalty (the force error scales with 1/K, so the
two give the rigid-contact limit by extrapolation), and Example 2 with 10
CalculiX increments per scene increment (CalculiX builds its contact elements
at the start of an increment, so a gap that closes within one carries no
force until the next).

Without ``ccx`` on PATH it prints one line and exits 0 (``apt-get install
calculix-ccx`` provides it). Writes benchmarks/results/calculix.{md,json} and the
``calculix`` part of docs/benchmarks.md.

    python benchmarks/calculix.py [--keep DIR]
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import ROOT, fmt, generated_names, machine, update_doc, write_results  # noqa: E402

DOC = ROOT / "docs" / "benchmarks.md"
#: a node sticks where |tau| < (1 - STICK_TOL) mu p (nodal values are extrapolated
#: from the integration points, so a slipping node shows |tau| / (mu p) of 1 +- 1 %)
STICK_TOL = 0.02
#: (label, scene, mu, write_calculix options)
CASES = [
    ("Example 1, mu = 0.3", "example1", "0.3", {}),
    ("Example 1, mu = 0.3, K / 10", "example1", "0.3", {"penalty": 5.0}),
    ("Example 2, mu = 0", "example2", "0", {}),
    ("Example 2, mu = 0, 10 substeps", "example2", "0", {"substeps": 10}),
]


def ccx_version(ccx: str) -> str:
    r = subprocess.run([ccx, "-v"], capture_output=True, text=True, timeout=60)
    m = re.search(r"Version\s+(\S+)", r.stdout + r.stderr)
    return m.group(1) if m else "unknown"


def run_ccx(ccx: str, inp: Path) -> float:
    env = dict(os.environ, OMP_NUM_THREADS="1", CCX_NPROC_EQUATION_SOLVER="1")
    t0 = time.perf_counter()
    r = subprocess.run([ccx, "-i", inp.stem], cwd=inp.parent, env=env, capture_output=True,
                       text=True, timeout=3600)
    wall = time.perf_counter() - t0
    (inp.parent / "ccx.log").write_text(r.stdout + r.stderr)
    if r.returncode != 0 or "Job finished" not in r.stdout:
        tail = "\n".join((r.stdout + r.stderr).strip().splitlines()[-8:])
        raise RuntimeError(f"ccx failed on {inp} (exit {r.returncode}):\n{tail}")
    return wall


# ------------------------------------------------------------------ CalculiX results
_FLOAT = r"[-+]?\d*\.?\d+(?:[eE][-+]?\d+)?"


def dat_forces(dat: Path) -> dict[float, tuple[float, float]]:
    """Step time -> (total compressive normal force, total shear force) over every
    pair set (N/mm), from the '*CONTACT PRINT' CF statistics ('normal force
    (+ = tension) and shear force (size)')."""
    out: dict[float, tuple[float, float]] = {}
    lines = dat.read_text().splitlines()
    t = None
    for i, ln in enumerate(lines):
        m = re.match(r"\s*statistics for slave set .* and time\s+(" + _FLOAT + ")", ln)
        if m:
            t = float(m.group(1))
            continue
        if t is not None and "normal force (+ = tension)" in ln:
            vals = next(lines[j] for j in range(i + 1, len(lines)) if lines[j].strip()).split()
            fn, fs = (0.0 if v != v else v for v in map(float, vals[1:3]))  # NaN: no contact
            n0, s0 = out.get(t, (0.0, 0.0))
            out[t] = (n0 - fn, s0 + fs)
            t = None
    return out


def frd_contact(frd: Path) -> dict[float, dict[int, tuple[float, float, float]]]:
    """Step time -> node -> (CPRESS, CSHEAR1, CSHEAR2) of every CONTACT block (a
    repeated time keeps its last block)."""
    out: dict[float, dict[int, tuple[float, float, float]]] = {}
    t = None
    block = None
    with open(frd) as f:
        for ln in f:
            if ln.startswith("  100CL"):
                t = float(ln[12:24])
                block = None
            elif ln.startswith(" -4  CONTACT"):
                block = out.setdefault(t, {})
                block.clear()
            elif block is not None and ln.startswith(" -1"):
                node = int(ln[3:13])
                v = [float(ln[13 + 12 * k:25 + 12 * k]) for k in range(6)]
                block[node] = (v[3], v[4], v[5])
            elif ln.startswith(" -3"):
                block = None
    return out


def stick_extent(x: list[float], p: list[float], tau: list[float], mu: float) -> float | None:
    """Largest x of the contiguous stick zone containing x = 0 (Results.stick_extent)."""
    if mu <= 0.0:
        return None
    order = sorted(range(len(x)), key=lambda i: x[i])
    stick = [p[i] > 0.0 and abs(tau[i]) < (1.0 - STICK_TOL) * mu * p[i] for i in order]
    if not order or abs(x[order[0]]) > 1e-9 or not stick[0]:
        return None
    end = 0
    while end + 1 < len(order) and stick[end + 1]:
        end += 1
    return x[order[end]]


# ------------------------------------------------------------------ one case
def case(ccx: str, label: str, name: str, mu: str, opts: dict, work: Path) -> dict:
    import numpy as np

    import thermocontact as tc
    from thermocontact.build import build_problem
    from thermocontact.catalogue import scene_file
    from thermocontact.export_calculix import write_calculix

    sc = tc.load_scene(scene_file(name)).with_mu(mu)
    t0 = time.perf_counter()
    res = tc.run_scene(sc)[0]
    t_tc = time.perf_counter() - t0

    folder = work / re.sub(r"[^A-Za-z0-9]+", "_", label).strip("_")
    inp = write_calculix(sc, folder, **opts)[0]
    t_ccx = run_ccx(ccx, inp)
    both = dat_forces(inp.with_suffix(".dat"))
    forces = {t: v[0] for t, v in both.items()}
    contact = frd_contact(inp.with_suffix(".frd"))
    sub = opts.get("substeps", 1)
    N = sc.load.increments
    t_end = max(forces)
    F_ccx = forces[t_end]
    F_tc = float(res.total_normal_force[-1])
    closed = [t for t in sorted(forces) if forces[t] > 1e-9 * max(abs(F_ccx), 1.0)]
    first = int(np.ceil(round(closed[0] / sub, 9))) if closed else None

    # the slave nodes of every pair set, as CalculiX numbers them (bodies in order, 1-based)
    built = build_problem(sc)
    offsets = np.cumsum([0] + [b.mesh.n_nodes for b in built.bodies])
    x, p, tau = [], [], []
    last = contact[max(contact)]
    for ps in built.pairs:
        X = built.bodies[ps.body1].mesh.coords
        for n in ps.nodes1:
            cp, s1, s2 = last.get(int(offsets[ps.body1] + n + 1), (0.0, 0.0, 0.0))
            x.append(float(X[n, 0]))
            p.append(cp)
            tau.append(float(np.hypot(s1, s2)))
    st_ccx = stick_extent(x, p, tau, float(mu))
    st_tc = res.stick_extent() if float(mu) > 0 else None
    return {"label": label, "scene": name, "mu": mu, "options": opts,
            "increments": N, "ccx_increments": N * sub, "deck": str(inp.relative_to(work)),
            "F_tc": F_tc, "F_ccx": F_ccx, "rel_diff": (F_ccx - F_tc) / F_tc,
            "Ft_tc": float(abs(res.S_T[-1].sum())), "Ft_ccx": both[t_end][1],
            "stick_tc": st_tc, "stick_ccx": st_ccx,
            "first_tc": res.first_contact_increment, "first_ccx": first,
            "F_path_tc": [float(v) for v in res.total_normal_force],
            "F_path_ccx": [forces.get(float(sub * k), None) for k in range(1, N + 1)],
            "time_tc_s": t_tc, "time_ccx_s": t_ccx}


def table(rows: list[dict]) -> str:
    head = ("| case | CalculiX increments | F thermocontact (N/mm) | F CalculiX (N/mm) | "
            "difference | stick zone thermocontact (mm) | stick zone CalculiX (mm) | "
            "first contact thermocontact | first contact CalculiX | time thermocontact (s) | "
            "time CalculiX (s) |")
    out = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        out.append(
            f"| {r['label']} | {r['ccx_increments']} | {r['F_tc']:.2f} | {r['F_ccx']:.2f} | "
            f"{100 * r['rel_diff']:+.2f} % | {fmt(r['stick_tc'])} | {fmt(r['stick_ccx'])} | "
            f"{fmt(r['first_tc'])} | {fmt(r['first_ccx'])} | {r['time_tc_s']:.3f} | "
            f"{r['time_ccx_s']:.1f} |")
    return "\n".join(out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--keep", type=Path, metavar="DIR",
                    help="write the decks and CalculiX results into DIR (default: a temporary folder)")
    a = ap.parse_args()
    ccx = shutil.which("ccx")
    if ccx is None:
        print("benchmarks/calculix.py: skipped, ccx (CalculiX) is not on PATH "
              "(apt-get install calculix-ccx provides it)")
        return 0
    version = ccx_version(ccx)
    with tempfile.TemporaryDirectory(prefix="tc-ccx-") as tmp:
        work = a.keep or Path(tmp)
        rows = []
        for label, name, mu, opts in CASES:
            print(f"  {label} ...", flush=True)
            rows.append(case(ccx, label, name, mu, opts, work))
    e1 = {r["label"]: r for r in rows}
    F50, F5 = e1["Example 1, mu = 0.3"]["F_ccx"], e1["Example 1, mu = 0.3, K / 10"]["F_ccx"]
    F_inf = F50 + (F50 - F5) / 9.0            # F(K) = F_inf - c/K, K and K/10
    F_tc = e1["Example 1, mu = 0.3"]["F_tc"]
    info = machine()
    md = table(rows)
    md += (f"\n\nExample 1, extrapolated to a rigid penalty from K and K/10: {F_inf:.2f} N/mm, "
           f"{100 * (F_inf - F_tc) / F_tc:+.3f} % from thermocontact. "
           "Example 1's total tangential force |F_t|: thermocontact "
           f"{e1['Example 1, mu = 0.3']['Ft_tc']:.1f} N/mm, CalculiX "
           f"{e1['Example 1, mu = 0.3']['Ft_ccx']:.1f} N/mm (K) and "
           f"{e1['Example 1, mu = 0.3, K / 10']['Ft_ccx']:.1f} N/mm (K / 10).")
    path = [r for r in rows if r["scene"] == "example2"]
    for r in path:
        md += (f"\n\n{r['label']}, total normal force per scene increment 7-10 (N/mm): "
               + "; ".join(f"k = {k}: thermocontact {r['F_path_tc'][k - 1]:.1f}, CalculiX "
                           f"{fmt(r['F_path_ccx'][k - 1]) if r['F_path_ccx'][k - 1] is not None else '-'}"
                           for k in range(7, r["increments"] + 1)))
    md += (f"\n\n- CalculiX {version} (`{ccx}`), one thread; thermocontact {info['thermocontact']} "
           f"(git {info['git']}); {info['cpu']}, {info['date']}\n"
           "- regenerate: `python benchmarks/calculix.py` (about a minute; data: "
           "`benchmarks/results/calculix.json`)")
    print(md)
    write_results("calculix", md, {"machine": info, "calculix": version, "rows": rows,
                                   "extrapolated_F_example1": F_inf, "stick_tol": STICK_TOL})
    keep = [n for n in generated_names(DOC.read_text()) if n != "calculix"]
    update_doc(DOC, {"calculix": md}, keep=keep)
    print(f"wrote {DOC}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
