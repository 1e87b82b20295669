"""Output contract of a friction case folder, on a fabricated result (no solver needed)."""

from __future__ import annotations

import csv
import json
import os
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest

from thermocontact import Results
from thermocontact import files as files_mod
from thermocontact import output as out_mod
from thermocontact.output import CONTACT_HEADER, case_dirname, summary, write_case
from thermocontact.results import MeshInfo

# one Q8 element on [0, 2] x [0, 1]; contact along its bottom (nodes 0, 4, 1)
X = np.array([[0, 0], [2, 0], [2, 1], [0, 1], [1, 0], [2, .5], [1, 1], [0, .5]], float)
MESH = MeshInfo("Q8", X, np.array([[0, 1, 2, 3, 4, 5, 6, 7]]),
                {"bottom": np.array([0, 4, 1]), "top": np.array([2, 6, 3])})
K, P_ = 3, 3


def fabricated(**over):
    rng = np.random.default_rng(0)
    status = np.array([[0, 0, 0], [1, 2, 0], [1, 1, 2]], dtype=np.int8)
    P = np.where(status > 0, rng.uniform(1, 2, (K, P_)), 0.0)
    d = dict(
        mu=0.1, increments=K, load_factor=np.arange(1, K + 1) / K,
        pair_x=np.array([0.0, 1.0, 2.0]), pair_y=np.zeros(3),
        P=P, S_T=0.05 * P, Q=0.1 * P, gap=np.where(status == 0, 1e-3, 0.0),
        slip=np.where(status == 2, 1e-4, 0.0), pressure=P / 0.5, shear=0.05 * P / 0.5,
        T1=rng.uniform(0, 50, (K, P_)), T2=rng.uniform(0, 50, (K, P_)), status=status,
        pivots=np.array([0, 4, 6]), restarts=np.array([0, 0, 1]),
        warm=np.array([False, True, True]), residual=np.array([0.0, 1e-13, 2e-12]),
        thermal_violations=np.array([0, 0, 1]),
        bodies=[dict(name="slab", u=rng.normal(size=(K, 8, 2)) * 1e-3,
                     T=rng.uniform(0, 100, (K, 8)), stress=rng.normal(size=(K, 8, 4)),
                     flux=rng.normal(size=(K, 8, 2)), reaction=rng.normal(size=(K, 2)))],
        timings=dict(assembly=0.0, factorization=0.0, condensation=0.0, lcp_build=0.01,
                     lcp=0.02, recovery=0.005),
    )
    d.update(over)
    return d


def results(**over):
    return Results(fabricated(**over), "fab", {"slab": MESH}, mu_label="0.1",
                   setup_timings={"assembly": 0.1, "factorization": 0.2, "condensation": 0.3},
                   profiles=[("slab", "top")])


# ------------------------------------------------------------------ Results
def test_derived_quantities():
    r = results()
    np.testing.assert_allclose(r.total_normal_force, r.P.sum(axis=1))
    assert r.peak_pressure == pytest.approx(r.pressure[-1].max())
    assert r.peak_pressure_x == r.pair_x[np.argmax(r.pressure[-1])]
    assert r.first_contact_increment == 2
    assert r.stick_extent() == 1.0        # x = 0 and 1 stick, 2 slips
    assert r.stick_extent(k=1) == 0.0     # only x = 0 sticks at increment 2
    assert r.stick_extent(k=0) is None    # all open
    st = fabricated()["status"].copy()
    st[-1] = [1, 1, 1]
    assert results(status=st).stick_extent() == 2.0
    st[-1] = [2, 1, 1]
    assert results(status=st).stick_extent() is None
    assert results(status=np.zeros((K, P_), np.int8)).first_contact_increment is None


def test_stick_extent_unsorted_pairs():
    d = fabricated(pair_x=np.array([2.0, 0.0, 1.0]),
                   status=np.array([[0, 0, 0], [0, 0, 0], [2, 1, 1]], np.int8))
    r = Results(d, "fab", {"slab": MESH})
    assert r.stick_extent() == 1.0


def test_shape_mismatch_is_reported():
    with pytest.raises(ValueError, match="'P' has shape"):
        results(P=np.zeros((K, 2)))
    d = fabricated()
    del d["gap"]
    with pytest.raises(ValueError, match="lacks keys: gap"):
        Results(d, "fab", {"slab": MESH})


def test_save_load_lossless(tmp_path):
    r = results(extra_array=np.arange(4.0), note="kept")
    r.save(tmp_path / "res")
    q = Results.load(tmp_path / "res.npz")
    for k in ("load_factor", "pair_x", "pair_y", "P", "S_T", "Q", "gap", "slip", "pressure",
              "shear", "T1", "T2", "status", "pivots", "restarts", "warm", "residual",
              "thermal_violations"):
        a, b = getattr(r, k), getattr(q, k)
        assert a.dtype == b.dtype and np.array_equal(a, b), k
    for a, b in zip(r.bodies, q.bodies):
        assert a.name == b.name
        for k in ("u", "T", "stress", "flux", "reaction"):
            assert np.array_equal(getattr(a, k), getattr(b, k))
    assert (q.mu, q.mu_label, q.scene, q.increments) == (r.mu, r.mu_label, r.scene, r.increments)
    assert q.timings == r.timings and q.setup_timings == r.setup_timings
    assert q.profiles == r.profiles
    assert np.array_equal(q.extra["extra_array"], np.arange(4.0)) and q.extra["note"] == "kept"
    m = q.meshes["slab"]
    assert m.kind == "Q8" and np.array_equal(m.coords, X)
    assert np.array_equal(m.boundary_nodes["top"], MESH.boundary_nodes["top"])


# ------------------------------------------------------------------- folder
def test_case_folder_contract(tmp_path):
    r = results()
    folder = write_case(r, tmp_path, fields=True, figures=True)
    assert folder == tmp_path / "mu_0.1"
    names = sorted(os.listdir(folder))
    for f in ("contact.csv", "summary.json", "profile_slab_top.csv", "fields.pvd",
              "fields_1_slab.vtu", "fields_3_slab.vtu", "results.npz", "results.json",
              "temperature.png", "deformed.png"):
        assert f in names, f
    assert not [n for n in os.listdir(tmp_path) if n.startswith(".")]

    rows = list(csv.reader(open(folder / "contact.csv")))
    assert tuple(rows[0]) == CONTACT_HEADER
    assert len(rows) == 1 + K * P_
    body = rows[1:]
    assert [int(x[0]) for x in body] == [1, 1, 1, 2, 2, 2, 3, 3, 3]
    assert [int(x[1]) for x in body] == [0, 1, 2] * 3
    assert [x[11] for x in body] == ["open"] * 3 + ["stick", "slip", "open", "stick", "stick", "slip"]
    assert float(body[4][4]) == r.P[1, 1]  # full precision
    assert float(body[8][12]) == r.T1[2, 2]

    s = json.loads((folder / "summary.json").read_text())
    assert set(s) == {"scene", "mu", "increments", "total_normal_force", "peak_pressure",
                      "peak_pressure_x", "stick_extent", "first_contact_increment", "pivots",
                      "restarts", "timings_s", "thermal_violations", "residual_max",
                      "method", "iterations", "penetration", "elastic_slip"}
    assert s["scene"] == "fab" and s["mu"] == 0.1 and s["increments"] == 3
    assert s["total_normal_force"] == pytest.approx(r.total_normal_force.tolist())
    assert s["stick_extent"] == 1.0 and s["first_contact_increment"] == 2
    assert s["pivots"] == [0, 4, 6] and s["restarts"] == [0, 0, 1]
    assert s["thermal_violations"] == [0, 0, 1] and s["residual_max"] == 2e-12
    assert s["timings_s"]["factorization"] == 0.2 and s["timings_s"]["lcp"] == 0.02

    prof = list(csv.reader(open(folder / "profile_slab_top.csv")))
    assert prof[0] == ["x", "y", "u_x", "u_y", "T"]
    xs = [float(p[0]) for p in prof[1:]]
    assert xs == [0.0, 1.0, 2.0]  # sorted along the boundary from its lower-left end
    assert float(prof[1][3]) == r.bodies[0].u[-1, 3, 1]  # node 3 = (0, 1)

    pvd = ET.parse(folder / "fields.pvd").getroot()
    sets = pvd.findall("./Collection/DataSet")
    assert [d.get("timestep") for d in sets] == ["1", "2", "3"]
    for d in sets:
        assert (folder / d.get("file")).exists()
    m = meshio.read(folder / "fields_2_slab.vtu")
    assert m.cells[0].type == "quad8"
    assert m.point_data["displacement"].shape == (8, 3)
    np.testing.assert_allclose(m.point_data["displacement"][:, :2], r.bodies[0].u[1])
    assert m.point_data["stress"].shape == (8, 4)
    assert m.point_data["heat_flux"].shape == (8, 3)
    np.testing.assert_allclose(m.point_data["temperature"], r.bodies[0].T[1])

    q = Results.load(folder / "results")
    assert np.array_equal(q.P, r.P)


def test_summary_nan_becomes_null():
    r = results(residual=np.array([0.0, np.nan, 1.0]))
    assert summary(r)["residual_max"] is None
    json.dumps(summary(r), allow_nan=False)


def test_no_pairs():
    d = fabricated()
    for k in ("P", "S_T", "Q", "gap", "slip", "pressure", "shear", "T1", "T2"):
        d[k] = np.zeros((K, 0))
    d.update(pair_x=np.zeros(0), pair_y=np.zeros(0), status=np.zeros((K, 0), np.int8))
    r = Results(d, "fab", {"slab": MESH})
    s = summary(r)
    assert s["peak_pressure"] is None and s["stick_extent"] is None
    assert s["first_contact_increment"] is None


def test_replaces_old_folder(tmp_path):
    old = tmp_path / "mu_0.1"
    old.mkdir()
    (old / "stale.txt").write_text("old")
    write_case(results(), tmp_path, fields=False, figures=False)
    assert not (old / "stale.txt").exists() and (old / "contact.csv").exists()
    assert sorted(os.listdir(tmp_path)) == ["mu_0.1"]


@pytest.mark.parametrize("exc", [RuntimeError("disk on fire"), KeyboardInterrupt()])
def test_failure_leaves_old_folder_and_no_temp(tmp_path, monkeypatch, exc):
    old = tmp_path / "mu_0.1"
    old.mkdir()
    (old / "contact.csv").write_text("old")

    def boom(*a, **k):
        raise exc

    monkeypatch.setattr(out_mod, "write_summary", boom)
    with pytest.raises(type(exc)):
        write_case(results(), tmp_path, fields=False, figures=False)
    assert sorted(os.listdir(tmp_path)) == ["mu_0.1"]
    assert (old / "contact.csv").read_text() == "old"


def test_failed_swap_restores_old(tmp_path, monkeypatch):
    old = tmp_path / "mu_0.1"
    old.mkdir()
    (old / "contact.csv").write_text("old")
    real = os.replace
    calls = []

    def flaky(a, b):
        calls.append((a, b))
        if len(calls) == 2:  # the rename of the new folder into place
            raise OSError("rename failed")
        return real(a, b)

    monkeypatch.setattr(files_mod.os, "replace", flaky)
    with pytest.raises(OSError):
        write_case(results(), tmp_path, fields=False, figures=False)
    monkeypatch.setattr(files_mod.os, "replace", real)
    assert sorted(os.listdir(tmp_path)) == ["mu_0.1"]
    assert (old / "contact.csv").read_text() == "old"


def test_case_dirname():
    assert case_dirname("0") == "mu_0"
    assert case_dirname("0.0") == "mu_0.0"
    assert case_dirname("1e-05") == "mu_1e-05"
    assert case_dirname("a/b") == "mu_a_b"


def test_scene_figures_and_plot_dir(tmp_path):
    from thermocontact.plots import plot_dir, scene_figures

    rs = [results(), Results(fabricated(mu=0.3), "fab", {"slab": MESH}, mu_label="0.3",
                             profiles=[("slab", "top")])]
    for r in rs:
        write_case(r, tmp_path, fields=False, figures=False)
    files = scene_figures(rs, tmp_path)
    assert {f.name for f in files} == {"pressure.png", "shear.png", "stick_slip.png",
                                       "profile_slab_top.png"}
    redrawn = plot_dir(tmp_path)
    assert len(redrawn) == 4 + 2 * 2
    assert all(f.exists() and f.stat().st_size > 1000 for f in redrawn)
    with pytest.raises(FileNotFoundError):
        plot_dir(tmp_path / "mu_0.1")


def test_q4_triangles_and_magnification():
    from thermocontact.plots import magnification, outline, triangles

    q4 = MeshInfo("Q4", X[:4], np.array([[0, 1, 2, 3]]), {})
    assert triangles(q4).shape == (2, 3) and outline(q4).shape == (1, 4)
    assert triangles(MESH).shape == (6, 3) and sorted(set(triangles(MESH).ravel())) == list(range(8))
    assert magnification(10.0, 0.01) == 100.0
    assert magnification(10.0, 0.003) == 200.0
    assert magnification(10.0, 0.0) == 1.0
