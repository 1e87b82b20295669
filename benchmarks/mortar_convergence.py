"""Mortar against node-to-node on Example 2 under mesh refinement.

    python benchmarks/mortar_convergence.py [--r 1 2 4 8] [--mu 0] [--repeat 3] [--no-doc]

For each refinement r (body 1: 10r x 5r Q8 elements, body 2: 15r x 5r, so the
interface nodes match, the scene's meshes at r = 1), the same scene is solved

* node-to-node (``discretization = "node"``),
* by dual mortar on the same matching meshes (``discretization = "mortar"``,
  slave = body 1), which must give the node-to-node answer to round-off
  (docs/formulation.md section 8: on matching meshes the weights are 1), and
* by dual mortar on non-matching meshes (body 1: 15r elements along the
  interface, body 2: 23r: no interior node of one lies opposite a node of the other),

and the table lists the final total normal force of each with their
differences, and side by side the cost: the pair operator (building the
pairs: node matching in Python and ``add_pairs``, or the core's mortar
integration in ``add_mortar``), the set-up's condensation, the LCP's size and
the LCP time over the 10 increments (fastest of ``--repeat`` runs each).
Writes benchmarks/results/mortar_convergence.{md,json} and rewrites the part
``mortar`` of docs/benchmarks.md (``--no-doc``: not).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from _common import ROOT, generated_names, header_lines, machine, update_doc, write_results  # noqa: E402

from thermocontact import _core, load_scene  # noqa: E402
from thermocontact.build import _MortarPlan, _add_mortar, _pair_set, build_problem, make_body  # noqa: E402
from thermocontact.history import plan as load_plan  # noqa: E402


def scene(r: int, nx1: int, nx2: int, disc: str, mu: float):
    sc = load_scene(ROOT / "examples" / "example2.toml")
    vals = {"bodies.body1.mesh.nx": nx1 * r, "bodies.body2.mesh.nx": nx2 * r,
            "bodies.body1.mesh.ny": 5 * r, "bodies.body2.mesh.ny": 5 * r,
            "contact.friction.mu": mu, "contact.pairs[0].discretization": disc}
    if disc == "mortar":
        vals["contact.pairs[0].slave"] = 1
    return sc.with_values(vals)


def pair_operator_s(sc) -> float:
    """Seconds to build the scene's pair set: node matching in Python and
    ``add_pairs``, or the mortar plan and ``add_mortar`` (the segment integration)."""
    lp = load_plan(sc)
    bodies = [make_body(b, sc.materials, lp.body_calls[b.name]) for b in sc.bodies]
    problem = _core.Problem(bodies)
    (ps,) = sc.contact.pairs
    t0 = time.perf_counter()
    pair = _pair_set(sc, bodies, ps, "contact.pairs[0]")
    if isinstance(pair, _MortarPlan):
        _add_mortar(problem, pair, {}, sc, bodies, "contact.pairs[0]")
    else:
        problem.add_pairs(pair.body1, pair.nodes1, pair.body2, pair.nodes2, pair.normals, pair.gaps)
    return time.perf_counter() - t0


def measure(sc, repeat: int) -> dict:
    """The final total normal force and first contact, and the fastest of ``repeat``
    runs of the pair operator's build, the condensation and the LCP."""
    best: dict | None = None
    for _ in range(repeat):
        t_pairs = pair_operator_s(sc)
        built = build_problem(sc)
        setup = built.problem.setup()
        d = built.problem.solve(sc.contact.friction.mu[0], built.increments, sc.solver.options(),
                                history=built.history)
        closed = (d["status"] > 0).any(axis=1)
        m = {"pairs": built.n_pairs, "force": float(d["P"][-1].sum()),
             "first_contact": int(closed.argmax()) + 1 if closed.any() else None,
             "pair_ms": 1e3 * t_pairs, "condensation_ms": 1e3 * setup["condensation"],
             "lcp_size": int(d["lcp_size"]), "lcp_ms": 1e3 * float(d["timings"]["lcp"]),
             "discretization": built.pairs[0].discretization}
        if best is None:
            best = m
        else:
            for k in ("pair_ms", "condensation_ms", "lcp_ms"):
                best[k] = min(best[k], m[k])
    return best


def chart(rows: list[dict], ref: float, r_ref: int, path: Path) -> None:
    """Accuracy against speed: the force's error against the node-to-node force at the
    finest r, over the time of the pair operator + condensation + LCP, per variant."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for key, label, st in (("node", "node-to-node (matching)", "o-"), ("mortar", "mortar (matching)", "s--"),
                           ("nonmatching", "mortar (non-matching, 15r : 23r)", "^-")):
        pts = [((x[key]["pair_ms"] + x[key]["condensation_ms"] + x[key]["lcp_ms"]) / 1e3,
                abs(x[key]["force"] - ref) / ref, x["r"]) for x in rows]
        # the reference itself, and mortar on the reference's matching mesh, equal it to round-off
        pts = [q for q in pts if q[1] > 1e-10]
        ax.loglog([q[0] for q in pts], [q[1] for q in pts], st, ms=6, label=label)
        dy = {"node": -11, "mortar": 5, "nonmatching": 5}[key]
        for t, e, r in pts:
            ax.annotate(f"r={r}", (t, e), textcoords="offset points", xytext=(4, dy), fontsize=7)
    ax.set_xlabel("pair operator + condensation + LCP (s)")
    ax.set_ylabel(f"|F - F_node(r = {r_ref})| / F_node(r = {r_ref})")
    ax.set_title("Example 2, mu = 0: total normal force, accuracy against time", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--r", type=int, nargs="+", default=[1, 2, 4, 8])
    ap.add_argument("--mu", type=float, default=0.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-doc", action="store_true")
    a = ap.parse_args(argv)
    rows = []
    for r in a.r:
        node = measure(scene(r, 10, 15, "node", a.mu), a.repeat)
        mort = measure(scene(r, 10, 15, "mortar", a.mu), a.repeat)
        nm = measure(scene(r, 15, 23, "auto", a.mu), a.repeat)
        assert node["discretization"] == "node" and mort["discretization"] == nm["discretization"] == "mortar"
        rows.append({"r": r, "node": node, "mortar": mort, "nonmatching": nm})
        print(f"r = {r}: node {node['force']:.6f}, mortar {mort['force']:.6f}, "
              f"non-matching mortar {nm['force']:.6f} N/mm", flush=True)
    ref = rows[-1]["node"]["force"]
    lines = [
        f"Example 2, mu = {a.mu:g}, final total normal force (N/mm) and first contact increment; "
        f"'matching' meshes: body 1 10r x 5r, body 2 15r x 5r Q8 elements; 'non-matching': "
        f"15r and 23r along x. Differences relative to the node-to-node force of the same r; "
        f"'vs finest' against node-to-node at r = {a.r[-1]}.",
        "",
        "| r | pairs node / mortar / non-matching | F node | F mortar (matching) | mortar - node | "
        "F mortar (non-matching) | non-matching - node | node vs finest | non-matching vs finest | "
        "first contact (node, mortar, non-matching) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        n, m, q = row["node"], row["mortar"], row["nonmatching"]
        lines.append(
            f"| {row['r']} | {n['pairs']} / {m['pairs']} / {q['pairs']} | {n['force']:.4f} | {m['force']:.4f} | "
            f"{(m['force'] - n['force']) / n['force']:.1e} | {q['force']:.4f} | "
            f"{(q['force'] - n['force']) / n['force']:+.2e} | {(n['force'] - ref) / ref:+.2e} | "
            f"{(q['force'] - ref) / ref:+.2e} | {n['first_contact']}, {m['first_contact']}, {q['first_contact']} |")
    lines += [
        "",
        f"Cost side by side (ms, fastest of {a.repeat} runs): the pair operator (node: node matching and "
        "`add_pairs`; mortar: `add_mortar`'s segment integration), the set-up's condensation onto the "
        "contact nodes (a mortar pair couples its slave node to every master node of the edges opposite its support), the LCP's size "
        "(rows) and its time over the 10 increments.",
        "",
        "| r | pair operator node / mortar / non-matching | condensation node / mortar / non-matching | "
        "LCP size node / mortar / non-matching | LCP time node / mortar / non-matching |",
        "|---|---|---|---|---|",
    ]
    for row in rows:
        n, m, q = row["node"], row["mortar"], row["nonmatching"]
        lines.append(
            f"| {row['r']} | {n['pair_ms']:.2f} / {m['pair_ms']:.2f} / {q['pair_ms']:.2f} | "
            f"{n['condensation_ms']:.1f} / {m['condensation_ms']:.1f} / {q['condensation_ms']:.1f} | "
            f"{n['lcp_size']} / {m['lcp_size']} / {q['lcp_size']} | "
            f"{n['lcp_ms']:.1f} / {m['lcp_ms']:.1f} / {q['lcp_ms']:.1f} |")
    info = machine()
    cmd = "python benchmarks/mortar_convergence.py" + ("" if a.r == [1, 2, 4, 8] else " --r " + " ".join(map(str, a.r)))
    lines += ["", *header_lines("mortar convergence", info)[1:], f"- regenerate: `{cmd}`"]
    md = "\n".join(lines) + "\n"
    print(md)
    write_results("mortar_convergence", md, {"machine": info, "mu": a.mu, "rows": rows})
    chart(rows, ref, a.r[-1], ROOT / "docs" / "img" / "mortar_error_vs_time.png")
    if not a.no_doc:
        doc = ROOT / "docs" / "benchmarks.md"
        others = [n for n in generated_names(doc.read_text()) if n != "mortar"]
        update_doc(doc, {"mortar": md}, keep=others)
    return 0


if __name__ == "__main__":
    sys.exit(main())
