"""Sweep benchmark: a 64-point sweep on this machine.

    python benchmarks/sweep.py [--workers 2] [--configs full,light]

Example 1 over a grid of 8 friction coefficients x 8 load-increment counts.
For each output configuration — ``full`` (the scene's output: fields and
figures) and ``light`` (no figures, no VTU fields: contact.csv, summary.json,
results.npz only) — in the same run:

* sequential: every point through :func:`thermocontact.sweep.run_point` in this
  one process (the same task function and output as the sweep), one after
  the other;
* dask: :func:`thermocontact.sweep.run_sweep` on a ``LocalCluster`` of
  ``--workers`` processes with one thread each (started and warmed up before
  the clock starts; its start-up time is reported apart).

dask's overhead: ``wall - sum(task walls) / workers`` over the sweep (per task:
``(workers * wall - sum(task walls)) / points``), and an empty task's round
trip (submit + result, one at a time) and throughput (1000 at once). Prints a
markdown table and writes benchmarks/results/sweep.md.
"""

from __future__ import annotations

import argparse
import sys
import logging
import os
import resource
import shutil
import statistics
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import cpu_model  # noqa: E402  (shared with the other benchmarks)

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
MU = [0, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5]
INCREMENTS = [5, 10, 15, 20, 30, 40, 60, 80]
CONFIGS = {"full": {"figures": None, "fields": None}, "light": {"figures": False, "fields": False}}


def noop(i: int) -> int:
    return i


def warm_up() -> None:
    """Imports a task needs (matplotlib, meshio), so that no side pays them in the timing."""
    import meshio  # noqa: F401

    import thermocontact.plots  # noqa: F401
    import thermocontact.sweep  # noqa: F401


def the_sweep():
    from thermocontact.sweep import sweep_from_dict

    d = {"sweep": {"scene": "example1.toml", "mode": "grid", "name": "bench64"},
         "axes": {"contact.friction.mu": MU, "load.increments": INCREMENTS}}
    return sweep_from_dict(d, "benchmarks/sweep.py", base_dir=ROOT / "examples")


def sequential(sw, out: Path, figures, fields) -> tuple[float, list[dict]]:
    from thermocontact.sweep import run_point, write_tables

    pdir = out / "points"
    pdir.mkdir(parents=True)
    fp = sw.fingerprint
    t0 = time.perf_counter()
    rows = [run_point(sw.scene, p, pdir, figures=figures, fields=fields, columns=sw.columns(p),
                      fingerprint=fp) for p in sw.points]
    write_tables(sw, rows, out)
    return time.perf_counter() - t0, rows


def on_dask(sw, out: Path, client, figures, fields) -> tuple[float, list[dict]]:
    from thermocontact.sweep import run_sweep

    t0 = time.perf_counter()
    run = run_sweep(sw, out, client=client, progress=False, figures=figures, fields=fields)
    return time.perf_counter() - t0, run.rows


def empty_tasks(client, n_latency: int = 200, n_batch: int = 1000) -> tuple[float, float]:
    for i in range(20):  # warm the path
        client.submit(noop, i, pure=False).result()
    t0 = time.perf_counter()
    for i in range(n_latency):
        client.submit(noop, i, pure=False).result()
    latency = (time.perf_counter() - t0) / n_latency
    t0 = time.perf_counter()
    futs = client.map(noop, range(n_batch), pure=False)
    client.gather(futs)
    batch = (time.perf_counter() - t0) / n_batch
    return latency, batch


def busy_core_s() -> float:
    """CPU time (core-seconds) the whole machine has spent busy since boot (/proc/stat)."""
    try:
        f = [int(x) for x in open("/proc/stat").readline().split()[1:]]
    except OSError:
        return float("nan")
    idle = f[3] + (f[4] if len(f) > 4 else 0)
    return (sum(f[:8]) - idle) / os.sysconf("SC_CLK_TCK")


def own_cpu_s() -> float:
    """CPU time of this process (user + system)."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def workers_cpu_s(client) -> float:
    return sum(client.run(own_cpu_s).values())


def measured(fn, client):
    """Run fn(); return its result, its wall time, the CPU time of this process and the
    workers, and the CPU time every other process on the machine used meanwhile."""
    b0, s0, w0 = busy_core_s(), own_cpu_s(), workers_cpu_s(client)
    t0 = time.perf_counter()
    res = fn()
    wall = time.perf_counter() - t0
    b1, s1, w1 = busy_core_s(), own_cpu_s(), workers_cpu_s(client)
    return res, wall, s1 - s0, w1 - w0, (b1 - b0) - (s1 - s0) - (w1 - w0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--configs", default="full,light")
    a = ap.parse_args()
    from dask.distributed import Client, LocalCluster

    import thermocontact as tc

    sw = the_sweep()
    n = len(sw.points)
    warm_up()
    results = []
    tmp = Path(tempfile.mkdtemp(prefix="tc-sweep-bench-"))
    try:
        t0 = time.perf_counter()
        with LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True,
                          dashboard_address=":0", silence_logs=logging.ERROR) as cl, \
                Client(cl) as c:
            c.wait_for_workers(a.workers)
            t_start = time.perf_counter() - t0
            t0 = time.perf_counter()
            c.run(warm_up)
            t_warm = time.perf_counter() - t0
            latency, batch = empty_tasks(c)
            for name in a.configs.split(","):
                o = CONFIGS[name]
                r_seq, w_seq, cpu_seq, _, other_seq = measured(
                    lambda: sequential(sw, tmp / f"{name}-seq", **o)[1], c)
                r_dask, w_dask, cpu_client, cpu_dask, other_dask = measured(
                    lambda: on_dask(sw, tmp / f"{name}-dask", c, **o)[1], c)
                same = all(x["status"] == y["status"] == "solved"
                           and all(x[k] == y[k] for k in ("peak_pressure", "total_normal_force",
                                                          "total_tangential_force", "stick_extent",
                                                          "pivots"))
                           for x, y in zip(r_seq, r_dask))
                s_seq = sum(r["wall_s"] for r in r_seq)
                s_dask = sum(r["wall_s"] for r in r_dask)
                results.append({
                    "config": name, "seq_wall": w_seq, "seq_task_sum": s_seq,
                    "dask_wall": w_dask, "dask_task_sum": s_dask,
                    "speedup": w_seq / w_dask,
                    "overhead": w_dask - s_dask / a.workers,
                    "overhead_per_task": (a.workers * w_dask - s_dask) / n,
                    "task_median_seq": statistics.median(r["wall_s"] for r in r_seq),
                    "task_median_dask": statistics.median(r["wall_s"] for r in r_dask),
                    "cpu_seq": cpu_seq, "cpu_dask": cpu_dask, "cpu_client": cpu_client,
                    "other_seq": other_seq, "other_dask": other_dask, "same": same})
                shutil.rmtree(tmp / f"{name}-seq")
                shutil.rmtree(tmp / f"{name}-dask")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    import dask

    W = a.workers
    lines = [
        f"# sweep benchmark — {n} points (Example 1, {len(MU)} mu x {len(INCREMENTS)} increments)",
        "",
        f"{cpu_model()}, {os.cpu_count()} cores; LocalCluster of {W} worker processes x 1 "
        f"thread; thermocontact {tc.__version__}, dask {dask.__version__}; "
        f"{time.strftime('%Y-%m-%d %H:%M')}.",
        "",
        "Regenerate: `python benchmarks/sweep.py` (options `--workers N`, `--configs full,light`).",
        "",
        "| output | sequential, 1 process (s) | dask LocalCluster (s) | speed-up | "
        "median task, seq / dask (s) | Σ task walls, seq / dask (s) | "
        "task CPU, seq / dask (core-s) | other processes' CPU, seq / dask (core-s) | "
        "dask overhead: wall − Σ/workers (s) | per task (ms) | same numbers |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        lines.append(
            f"| {r['config']} | {r['seq_wall']:.2f} | {r['dask_wall']:.2f} | {r['speedup']:.2f}× | "
            f"{r['task_median_seq']:.3f} / {r['task_median_dask']:.3f} | "
            f"{r['seq_task_sum']:.2f} / {r['dask_task_sum']:.2f} | "
            f"{r['cpu_seq']:.1f} / {r['cpu_dask']:.1f} | {r['other_seq']:.1f} / {r['other_dask']:.1f} | "
            f"{r['overhead']:.2f} | {1e3 * r['overhead_per_task']:.1f} | "
            f"{'yes' if r['same'] else 'NO'} |")
    lines += [
        "",
        f"* cluster start-up ({W} processes): {t_start:.2f} s, plus {t_warm:.2f} s to "
        "import the package and matplotlib on the workers (not in the walls above);",
        "* dask's CPU overhead (worker + client/scheduler CPU − sequential CPU) / points: "
        + ", ".join(f"{1e3 * (r['cpu_dask'] + r['cpu_client'] - r['cpu_seq']) / n:.1f} ms "
                    f"({r['config']})" for r in results)
        + " per task (process start-up excluded; CPU times too grow when other jobs compete "
        "for the cores and caches);",
        f"* empty task, submit + result one at a time: {1e3 * latency:.2f} ms per round trip; "
        f"1000 empty tasks at once: {1e3 * batch:.3f} ms per task;",
        "* `full` = the scene's output (VTU fields per increment and PNG figures), `light` = "
        "figures and fields off (contact.csv, summary.json, results.npz/json);",
        "* Σ task walls: the sum of the points' `wall_s` (build, solve, write) measured inside "
        "the tasks; task CPU: this process (sequential) or the worker processes (dask); the "
        "client and scheduler process used "
        + ", ".join(f"{r['cpu_client']:.1f} core-s ({r['config']})" for r in results)
        + " during the dask runs;",
        "* other processes' CPU: the machine's busy time (/proc/stat) minus ours, i.e. what "
        "other jobs on this shared machine took from the "
        f"{os.cpu_count()} cores meanwhile; the ideal dask wall is Σ seq task walls / "
        f"{W} = " + ", ".join(f"{r['seq_task_sum'] / W:.2f} s ({r['config']})" for r in results)
        + ".",
    ]
    text = "\n".join(lines) + "\n"
    print(text)
    (HERE / "results").mkdir(exist_ok=True)
    (HERE / "results" / "sweep.md").write_text(text)


if __name__ == "__main__":
    main()
