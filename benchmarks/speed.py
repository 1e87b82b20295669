"""Speed of the paper examples.

    python benchmarks/speed.py [--repeat 20]

Measures, in one run: (1) one paper example, 10 increments, one mu, solved
in-process after import and after set-up — the stage timings the core reports
(the ones written to summary.json) and the wall time of ``Problem.solve``;
(2) ``thermocontact paper`` end to end (both examples, three mu each, every
figure and file) as a subprocess. Prints a table and writes
benchmarks/results/speed.json.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import thermocontact as tc
from thermocontact.build import build_problem

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import cpu_model  # noqa: E402  (shared with the other benchmarks)

HERE = Path(__file__).resolve().parent
SCENES = Path(tc.__file__).resolve().parent / "scenes"


def in_process(scene: str, mu: float, repeat: int) -> dict:
    sc = tc.load_scene(SCENES / scene)
    b = build_problem(sc)
    t0 = time.perf_counter()
    setup = b.problem.setup()
    t_setup = time.perf_counter() - t0
    walls, stages = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = b.problem.solve(mu, sc.load.increments, sc.solver.options())
        walls.append(time.perf_counter() - t0)
        stages = res["timings"]
    solve_stages = {k: stages[k] for k in ("lcp_build", "lcp", "recovery")}
    return {
        "scene": scene, "mu": mu, "increments": sc.load.increments,
        "setup_s": t_setup, "setup_stages": {k: v for k, v in setup.items() if isinstance(v, float)},
        "solve_wall_s_min": min(walls), "solve_wall_s_median": sorted(walls)[len(walls) // 2],
        "solve_stages_s": solve_stages,
        "setup_plus_solve_stages_s": sum(v for k, v in stages.items()),
        "pivots": int(res["pivots"].sum()),
    }


def paper_end_to_end() -> float:
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "thermocontact", "paper", "--out", d], check=True,
                       stdout=subprocess.DEVNULL)
        return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20)
    a = ap.parse_args()
    print(f"# speed — {cpu_model()}, {os.cpu_count()} cores, {time.strftime('%Y-%m-%d')}")
    rows = [in_process(s, 0.3, a.repeat) for s in ("example1.toml", "example2.toml")]
    print("| scene | mu | set-up (s) | solve wall, min (ms) | stages lcp_build+lcp+recovery (ms) | all stages incl. set-up (ms) | pivots |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        st = sum(r["solve_stages_s"].values())
        print(f"| {r['scene']} | {r['mu']} | {r['setup_s']:.4f} | {1e3 * r['solve_wall_s_min']:.2f} | {1e3 * st:.2f} | "
              f"{1e3 * r['setup_plus_solve_stages_s']:.2f} | {r['pivots']} |")
    t_paper = paper_end_to_end()
    print(f"\n`thermocontact paper` end to end (2 examples x 3 mu, all figures and files): {t_paper:.2f} s  (target < 10 s)")
    print("target: one example (10 increments, one mu) < 10 ms in-process after import")
    out = HERE / "results"
    out.mkdir(exist_ok=True)
    (out / "speed.json").write_text(json.dumps({"cpu": cpu_model(), "date": time.strftime("%Y-%m-%d"), "in_process": rows,
                                                 "paper_end_to_end_s": t_paper}, indent=2))


if __name__ == "__main__":
    main()
