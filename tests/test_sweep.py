"""Parameter sweeps on dask.distributed: sweep files, tasks, tables, resume, CLI, figures."""

from __future__ import annotations

import csv
import json
import os
import textwrap
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, SCENES

distributed = pytest.importorskip("dask.distributed")

from thermocontact import Results, SceneError, load_scene, run_scene  # noqa: E402
from thermocontact.cli import main  # noqa: E402
from thermocontact.sweep import (CSV_FIXED, POINT_FILE, load_sweep, read_sweep,  # noqa: E402
                                 run_sweep, sweep_from_dict)

EXAMPLES = ROOT / "examples"


@pytest.fixture(scope="module")
def client():
    """One in-process cluster for the module: a worker with two threads (the solver
    releases the GIL)."""
    with distributed.LocalCluster(processes=False, n_workers=1, threads_per_worker=2,
                                  dashboard_address=":0") as cl, distributed.Client(cl) as c:
        yield c


def write(tmp_path: Path, text: str, name: str = "sweep.toml") -> Path:
    f = tmp_path / name
    f.write_text(textwrap.dedent(text).replace("@SCENES@", str(SCENES)))
    return f


GRID = """
    [sweep]
    scene = "@SCENES@/example1.toml"
    mode = "grid"
    figures = false
    fields = false
    [axes]
    "contact.friction.mu" = [0, 0.3]
    "load.increments" = [5, 10]
"""


# ------------------------------------------------------------------ the file
def test_grid_points_in_order(tmp_path):
    sw = load_sweep(write(tmp_path, GRID))
    assert sw.mode == "grid" and sw.keys == ("contact.friction.mu", "load.increments")
    assert [p.values for p in sw.points] == [
        {"contact.friction.mu": 0, "load.increments": 5},
        {"contact.friction.mu": 0, "load.increments": 10},
        {"contact.friction.mu": 0.3, "load.increments": 5},
        {"contact.friction.mu": 0.3, "load.increments": 10}]
    assert [p.id for p in sw.points] == ["mu=0_increments=5", "mu=0_increments=10",
                                         "mu=0.3_increments=5", "mu=0.3_increments=10"]
    assert sw.name == "sweep" and sw.figures is False


def test_nested_tables_equal_dotted_keys(tmp_path):
    nested = """
        [sweep]
        scene = "@SCENES@/example1.toml"
        [axes.contact.friction]
        mu = [0, 0.3]
        [axes]
        load.increments = [5, 10]
        "bodies.plate.mesh.nx" = [4]
    """
    sw = load_sweep(write(tmp_path, nested))
    assert sw.keys == ("contact.friction.mu", "load.increments", "bodies.plate.mesh.nx")
    assert len(sw.points) == 4


def test_examples_load():
    mu = load_sweep(EXAMPLES / "sweep_mu.toml")
    assert [p.values["contact.friction.mu"] for p in mu.points] == pytest.approx(
        [0.05 * i for i in range(11)])
    assert mu.scene.name == "example1"
    path = load_sweep(EXAMPLES / "sweep_path.toml")
    assert path.scene.name == "example2"
    assert [p.values for p in path.points] == [
        {"contact.friction.mu": 0.1, "load.increments": n} for n in (5, 10, 20, 40, 80)]


@pytest.mark.parametrize("text, key, reason", [
    ('[sweep]\nscene = "@SCENES@/example1.toml"\nfoo = 1\n[axes]\n"load.increments" = [1]\n',
     "sweep.foo", "unknown key 'foo'"),
    ('[sweep]\nmode = "grid"\n[axes]\n"load.increments" = [1]\n', "sweep.scene",
     "missing required key"),
    ('[sweep]\nscene = "nope.toml"\n[axes]\n"load.increments" = [1]\n', "sweep.scene",
     "no such scene file"),
    ('[sweep]\nscene = "@SCENES@/example1.toml"\nmode = "random"\n[axes]\n"load.increments" = [1]\n',
     "sweep.mode", "must be 'grid' or 'points'"),
    ('[sweep]\nscene = "@SCENES@/example1.toml"\n[axes]\n"contact.friction.mu" = 0.1\n',
     'axes."contact.friction.mu"', "expected an array of values"),
    ('[sweep]\nscene = "@SCENES@/example1.toml"\n[axes]\n"contact.friction.mu" = []\n',
     'axes."contact.friction.mu"', "at least one value"),
    ('[sweep]\nscene = "@SCENES@/example1.toml"\n[axes]\n"contact.friction.mu" = [0.1, 0.1]\n',
     'axes."contact.friction.mu"[1]', "duplicate value 0.1"),
    ('[sweep]\nscene = "@SCENES@/example1.toml"\n[axes]\n"contact.friction.mu" = [[0, 0.1]]\n',
     'axes."contact.friction.mu"[0]', "one friction coefficient per point"),
    ('[sweep]\nscene = "@SCENES@/example1.toml"\n[axes]\n"contact.friction.muu" = [0.1]\n',
     'axes."contact.friction.muu"', "not a key of scene"),
    ('[sweep]\nscene = "@SCENES@/example1.toml"\n[axes]\n"bodies.plat.mesh.nx" = [4]\n',
     'axes."bodies.plat.mesh.nx"', "not a key of scene"),
    ('[sweep]\nscene = "@SCENES@/example1.toml"\n[axes]\n"load.increments" = [5]\n',
     "axes", "has 3 friction coefficients"),
    ('[sweep]\nscene = "@SCENES@/example1.toml"\nmode = "points"\n[[points]]\n'
     '"contact.friction.mu" = 0.1\n[[points]]\n"load.increments" = 5\n',
     "points[1]", "has 3 friction coefficients"),
    ('[sweep]\nscene = "@SCENES@/example1.toml"\nmode = "points"\n[[points]]\n'
     '"contact.friction.mu" = 0.1\n[[points]]\n"contact.friction.mu" = 0.1\n',
     "points[1]", "duplicate of points[0]"),
    ('[sweep]\nscene = "@SCENES@/example1.toml"\nmode = "points"\n[axes]\n"load.increments" = [5]\n',
     "axes", "not allowed with mode = 'points'"),
    ('[sweep]\nscene = "@SCENES@/example1.toml"\n[axes]\n"load.increments" = [5]\n[extra]\n',
     "extra", "unknown key 'extra'"),
    ('[sweep\n', "<toml>", "invalid TOML"),
])
def test_bad_sweep_file_names_file_and_key(tmp_path, text, key, reason):
    f = write(tmp_path, text)
    with pytest.raises(SceneError) as ei:
        load_sweep(f)
    e = ei.value
    assert e.file == str(f) and e.key == key, str(e)
    assert reason in e.reason
    assert str(e).startswith(f"{f}: {key}: ")


def test_bad_base_scene_reports_the_scene_file(tmp_path):
    scene = tmp_path / "bad.toml"
    scene.write_text((SCENES / "example1.toml").read_text().replace("nu = 0.3", "nu = 0.7"))
    f = write(tmp_path, '[sweep]\nscene = "bad.toml"\n[axes]\n"contact.friction.mu" = [0]\n')
    with pytest.raises(SceneError, match=r"bad\.toml: materials\.steel\.nu: must lie in"):
        load_sweep(f)


# ------------------------------------------------------------------ running
def test_sweep_equals_points_run_one_by_one(tmp_path, client):
    sw = load_sweep(write(tmp_path, GRID))
    out = tmp_path / "out"
    run = run_sweep(sw, out, client=client, progress=False)
    assert run.submitted == [p.id for p in sw.points] and run.resumed == []
    assert [r["status"] for r in run.rows] == ["solved"] * 4
    base = load_scene(SCENES / "example1.toml")
    for p, row in zip(sw.points, run.rows):
        (ref,) = run_scene(base.with_values(p.values), progress=False)
        assert row["point"] == p.id and row["values"] == p.values
        assert row["total_normal_force"] == ref.total_normal_force[-1]
        assert row["peak_pressure"] == ref.peak_pressure
        assert row["stick_extent"] == ref.stick_extent()
        assert row["total_tangential_force"] == np.abs(ref.S_T[-1]).sum()
        assert row["pivots"] == int(ref.pivots.sum())
        assert row["wall_s"] > 0
        # the point folder holds the per-case output contract, with the same numbers
        folder = out / "points" / p.id / f"mu_{ref.mu_label}"
        for f in ("contact.csv", "summary.json", "results.npz", "results.json"):
            assert (folder / f).is_file()
        got = Results.load(folder / "results")
        for k in ("P", "S_T", "Q", "gap", "slip", "status"):
            np.testing.assert_array_equal(getattr(got, k), getattr(ref, k))
        assert got.increments == p.values["load.increments"]
        assert json.loads((folder / "summary.json").read_text())["mu"] == ref.mu
    # sweep.csv: one row per point, axes by their dotted keys, then the fixed columns
    with open(out / "sweep.csv", newline="") as f:
        table = list(csv.DictReader(f))
    assert list(table[0]) == ["point", "contact.friction.mu", "load.increments", *CSV_FIXED]
    assert [t["point"] for t in table] == [p.id for p in sw.points]
    for t, row in zip(table, run.rows):
        assert t["status"] == "solved" and t["error_class"] == "" and t["error"] == ""
        assert float(t["peak_pressure"]) == row["peak_pressure"]  # full precision
        assert int(t["pivots"]) == row["pivots"]
    doc = read_sweep(out)
    assert doc["sweep"]["mode"] == "grid" and doc["sweep"]["keys"] == list(sw.keys)
    assert doc["sweep"]["axes"] == {"contact.friction.mu": [0, 0.3], "load.increments": [5, 10]}
    assert [r["point"] for r in doc["rows"]] == [p.id for p in sw.points]
    assert doc["rows"][2]["peak_pressure"] == run.rows[2]["peak_pressure"]


def test_failed_points_are_recorded_and_others_complete(tmp_path, client):
    f = write(tmp_path, """
        [sweep]
        scene = "@SCENES@/example1.toml"
        mode = "points"
        figures = false
        fields = false
        [[points]]
        "contact.friction.mu" = 0.1
        [[points]]
        "contact.friction.mu" = -1
        [[points]]
        "contact.friction.mu" = 0.3
        "load.increments" = 0
        [[points]]
        "contact.friction.mu" = 0.3
        "bodies.plate.mesh.nx" = 4
    """)
    sw = load_sweep(f)
    out = tmp_path / "out"
    run = run_sweep(sw, out, client=client, progress=False)
    st = {r["point"]: r for r in run.rows}
    assert [r["status"] for r in run.rows] == ["solved", "failed", "failed", "solved"]
    bad_mu, bad_inc = run.rows[1], run.rows[2]
    assert bad_mu["error_class"] == "SceneError"
    assert "contact.friction.mu: must be >= 0" in bad_mu["error"]
    assert bad_inc["error_class"] == "SceneError"
    assert "load.increments: must be >= 1" in bad_inc["error"]
    for r in (bad_mu, bad_inc):
        assert r["peak_pressure"] is None and r["pivots"] is None
        assert not (out / "points" / r["point"]).exists()  # a failed point writes no folder
    assert st["mu=0.3_nx=4"]["peak_pressure"] > 0
    # columns of points mode: every key some point sets; unset ones show the base value
    with open(out / "sweep.csv", newline="") as fh:
        table = list(csv.DictReader(fh))
    assert [t["load.increments"] for t in table] == ["10", "10", "0", "10"]
    assert [t["bodies.plate.mesh.nx"] for t in table] == ["8", "8", "8", "4"]
    assert [t["error_class"] for t in table] == ["", "SceneError", "SceneError", ""]
    # typed core errors are recorded by their class too (a pivot limit of 1)
    g = write(tmp_path, """
        [sweep]
        scene = "@SCENES@/example1.toml"
        mode = "points"
        figures = false
        fields = false
        [[points]]
        "contact.friction.mu" = 0.3
        "solver.max_pivots" = 1
        "solver.fallback" = false
        [[points]]
        "contact.friction.mu" = 0.3
    """, "pivots.toml")
    run = run_sweep(load_sweep(g), tmp_path / "out2", client=client, progress=False)
    assert run.rows[0]["status"] == "failed" and run.rows[1]["status"] == "solved"
    import thermocontact as tc

    assert issubclass(getattr(tc, run.rows[0]["error_class"]), tc.SolverError)


def test_resume_runs_nothing_twice(tmp_path, client):
    sw = load_sweep(write(tmp_path, GRID))
    out = tmp_path / "out"
    first = run_sweep(sw, out, client=client, progress=False)
    pdir = out / "points"
    stamp = {p: p.stat().st_mtime_ns for p in pdir.rglob("*")}
    again = run_sweep(sw, out, client=client, progress=False, resume=True)
    assert again.submitted == [] and again.resumed == [p.id for p in sw.points]
    assert {p: p.stat().st_mtime_ns for p in pdir.rglob("*")} == stamp
    assert again.rows == first.rows
    # a resume needs no cluster at all when everything is complete
    assert run_sweep(sw, out, progress=False, resume=True).submitted == []

    # remove one folder (an interrupted point never has one): only it runs again
    import shutil

    gone = sw.points[2].id
    shutil.rmtree(pdir / gone)
    (pdir / f".{gone}.tmp-12345").mkdir()  # leftover of an interrupted write: cleaned up
    third = run_sweep(sw, out, client=client, progress=False, resume=True)
    assert third.submitted == [gone]
    assert not (pdir / f".{gone}.tmp-12345").exists()
    kept = [p for p in stamp if gone not in str(p)]
    assert all(p.stat().st_mtime_ns == stamp[p] for p in kept)
    assert third.rows[2]["peak_pressure"] == first.rows[2]["peak_pressure"]

    # a folder made from another base scene (or other values) is stale: run again
    pj = pdir / sw.points[0].id / POINT_FILE
    rec = json.loads(pj.read_text())
    rec["fingerprint"] = "0" * 16
    pj.write_text(json.dumps(rec))
    fourth = run_sweep(sw, out, client=client, progress=False, resume=True)
    assert fourth.submitted == [sw.points[0].id]
    # without --resume every point runs
    assert len(run_sweep(sw, out, client=client, progress=False).submitted) == 4


def test_failed_points_run_again_on_resume(tmp_path, client):
    d = {"sweep": {"mode": "points", "figures": False, "fields": False},
         "points": [{"contact.friction.mu": 0.1}, {"contact.friction.mu": -1}]}
    sw = sweep_from_dict(d, "inline", scene=load_scene(SCENES / "example1.toml"))
    out = tmp_path / "out"
    run_sweep(sw, out, client=client, progress=False)
    again = run_sweep(sw, out, client=client, progress=False, resume=True)
    assert again.submitted == ["mu=-1"] and again.resumed == ["mu=0.1"]
    assert [r["status"] for r in again.rows] == ["solved", "failed"]


# ------------------------------------------------------------------ CLI and figures
def test_cli_sweep_local_cluster_and_plot(tmp_path, capsys):
    f = write(tmp_path, """
        [sweep]
        scene = "@SCENES@/example2.toml"
        fields = false
        [axes]
        "contact.friction.mu" = [0.1, 0.3]
        "load.increments" = [10, 20]
    """)
    out = tmp_path / "out"
    code = main(["sweep", str(f), "--out", str(out), "--workers", "1"])
    o = capsys.readouterr()
    assert code == 0, o.err
    assert "4 points, 4 solved, 0 failed (0 resumed, 4 run on 1 worker)" in o.out
    assert len(list((out / "points").iterdir())) == 4
    assert (out / "points" / "mu=0.1_increments=20" / "pressure.png").is_file()  # figures on
    code = main(["sweep", str(f), "--out", str(out), "--resume"])
    o = capsys.readouterr()
    assert code == 0 and "(4 resumed, 0 run on no tasks)" in o.out
    code = main(["plot", str(out)])
    o = capsys.readouterr()
    assert code == 0, o.err
    for name in ("sweep_vs_mu.png", "sweep_vs_increments.png", "sweep_outcome.png"):
        png = out / name
        assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert png.stat().st_size > 10_000


def test_cli_sweep_bad_input_one_line(tmp_path, capsys):
    f = write(tmp_path, '[sweep]\nscene = "@SCENES@/example1.toml"\n[axes]\n"load.increment" = [5]\n')
    code = main(["sweep", str(f), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith("error: ")
    assert f'{f}: axes."load.increment": not a key of scene' in err
    assert not (tmp_path / "o").exists()
    code = main(["sweep", str(tmp_path / "missing.toml")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    g = write(tmp_path, GRID, "ok.toml")
    code = main(["sweep", str(g), "--workers", "0"])
    err = capsys.readouterr().err
    assert code == 2 and err == "error: --workers must be >= 1, got 0\n"


def test_outcome_map_with_error_classes(tmp_path, client):
    f = write(tmp_path, """
        [sweep]
        scene = "@SCENES@/example1.toml"
        figures = false
        fields = false
        [axes]
        "contact.friction.mu" = [-1, 0.2]
        "solver.max_pivots" = [1, 1000]
        "solver.fallback" = [false]
    """)
    out = tmp_path / "out"
    run = run_sweep(load_sweep(f), out, client=client, progress=False)
    classes = [r["error_class"] for r in run.rows]
    assert classes[:2] == ["SceneError", "SceneError"] and classes[3] is None
    assert classes[2] not in (None, "SceneError")  # a solver error at 1 pivot
    from thermocontact.plots import plot_dir

    files = plot_dir(out)
    assert [p.name for p in files] == ["sweep_vs_mu.png", "sweep_vs_max_pivots.png",
                                       "sweep_outcome.png"]


def test_lost_worker_task_is_retried(tmp_path):
    """Kill the worker process while it writes a point folder: the task is retried on
    the restarted worker, every point completes, the half-written folder is removed."""
    import re
    import signal
    import threading
    import time

    f = write(tmp_path, """
        [sweep]
        scene = "@SCENES@/example1.toml"
        figures = false
        [axes]
        "contact.friction.mu" = [0.1, 0.2, 0.3]
        "load.increments" = [400]
    """)
    out = tmp_path / "out"
    pdir = out / "points"
    killed: list[tuple[str, int]] = []

    def killer():
        end = time.monotonic() + 120
        while time.monotonic() < end and not killed:
            for q in (pdir.glob(".*.tmp-*") if pdir.is_dir() else ()):
                m = re.fullmatch(r"\.(.+)\.tmp-(\d+)", q.name)
                if m:
                    killed.append((m.group(1), int(m.group(2))))
                    os.kill(int(m.group(2)), signal.SIGKILL)
                    break
            time.sleep(0.01)

    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cl, distributed.Client(cl) as c:
        t = threading.Thread(target=killer, daemon=True)
        t.start()
        run = run_sweep(load_sweep(f), out, client=c, progress=False)
        t.join(1)
    assert killed, "no point folder was seen being written"
    pid, victim = killed[0][1], killed[0][0]
    assert [r["status"] for r in run.rows] == ["solved"] * 3
    rec = json.loads((pdir / victim / POINT_FILE).read_text())
    assert rec["pid"] != pid  # written by the restarted worker
    assert sorted(q.name for q in pdir.iterdir()) == sorted(r["point"] for r in run.rows)
