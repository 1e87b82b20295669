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
from thermocontact.contact_line import contact_layout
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


LAYOUT = contact_layout([MESH], ["slab"], [(0, [0, 4, 1], "slab.bottom - floor")])
#: the columns contact.csv had before any was appended: never renamed, never removed
OLD_HEADER = ("increment", "pair", "x", "y", "P", "S_T", "Q", "pressure", "shear", "gap",
              "slip", "status", "T1", "T2")
OLD_SUMMARY = {"scene", "mu", "increments", "total_normal_force", "peak_pressure",
               "peak_pressure_x", "stick_extent", "first_contact_increment", "pivots",
               "restarts", "timings_s", "thermal_violations", "residual_max",
               "method", "iterations", "penetration", "elastic_slip"}


def results(layout=LAYOUT, **over):
    return Results(fabricated(**over), "fab", {"slab": MESH}, mu_label="0.1",
                   setup_timings={"assembly": 0.1, "factorization": 0.2, "condensation": 0.3},
                   profiles=[("slab", "top")], layout=layout)


def with_history(**over):
    """A result with the keys of a load history: two steps, times 0.5, 1, 3."""
    return results(time=np.array([0.5, 1.0, 3.0]), step=np.array([1, 1, 2]),
                   conductance=np.where(fabricated()["status"] > 0, np.inf, 0.0),
                   area=np.array([1 / 6, 2 / 3, 1 / 6]), thermal_change=np.zeros(K), **over)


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
    r = with_history(extra_array=np.arange(4.0), note="kept")
    r.save(tmp_path / "res")
    q = Results.load(tmp_path / "res.npz")
    for k in ("load_factor", "pair_x", "pair_y", "P", "S_T", "Q", "gap", "slip", "pressure",
              "shear", "T1", "T2", "status", "pivots", "restarts", "warm", "residual",
              "thermal_violations", "time", "step", "conductance", "area", "thermal_change",
              "s", "pressure_lumped", "slip_total"):
        a, b = getattr(r, k), getattr(q, k)
        assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True), k
    assert [c.label for c in q.layout.sets] == ["slab.bottom - floor"]
    assert np.array_equal(q.layout.sets[0].cells, LAYOUT.sets[0].cells)
    assert q.meshes["slab"].boundary_edges is None  # the fabricated mesh has none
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
              "fields_1_slab.vtu", "fields_3_slab.vtu", "contact_1.vtu", "contact_3.vtu",
              "results.npz", "results.json", "temperature.png", "deformed.png",
              "pressure_history.png", "status_history.png"):
        assert f in names, f
    assert not [n for n in os.listdir(tmp_path) if n.startswith(".")]

    rows = list(csv.reader(open(folder / "contact.csv")))
    assert tuple(rows[0]) == CONTACT_HEADER
    assert CONTACT_HEADER[:len(OLD_HEADER)] == OLD_HEADER
    assert CONTACT_HEADER[len(OLD_HEADER):] == ("slip_total", "pressure_lumped", "step", "time",
                                                "conductance", "temperature_jump", "s",
                                                "shear_lumped")
    assert len(rows) == 1 + K * P_
    body = rows[1:]
    assert [int(x[0]) for x in body] == [1, 1, 1, 2, 2, 2, 3, 3, 3]
    assert [int(x[1]) for x in body] == [0, 1, 2] * 3
    assert [x[11] for x in body] == ["open"] * 3 + ["stick", "slip", "open", "stick", "stick", "slip"]
    assert float(body[4][4]) == r.P[1, 1]  # full precision
    assert float(body[8][12]) == r.T1[2, 2]

    s = json.loads((folder / "summary.json").read_text())
    assert set(s) == OLD_SUMMARY | {"step", "time", "thermal_change", "resultant_tangential_force",
                                    "total_heat_flow", "status_counts", "peak_pressure_lumped",
                                    "initial_overclosure", "method_used", "sub_increments", "thermal_modes",
                                    "scene_fingerprint",
                                    "formulations", "force_unit", "contact_sets"}
    assert s["thermal_modes"] is None  # a hand-made dict without the key
    assert s["formulations"] == {"slab": "plane_strain"} and s["force_unit"] == "N/mm"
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
    # without a history the load time is the load factor
    assert [float(d.get("timestep")) for d in sets] == [1 / 3] * 2 + [2 / 3] * 2 + [1.0] * 2
    assert [(d.get("part"), d.get("name")) for d in sets[:2]] == [("0", "slab"), ("1", "contact")]
    for d in sets:
        assert (folder / d.get("file")).exists()
    m = meshio.read(folder / "fields_2_slab.vtu")
    assert m.cells[0].type == "quad8"
    assert m.point_data["displacement"].shape == (8, 3)
    np.testing.assert_allclose(m.point_data["displacement"][:, :2], r.bodies[0].u[1])
    assert m.point_data["stress"].shape == (8, 4)
    np.testing.assert_array_equal(m.point_data["stress"], r.bodies[0].stress[1])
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
    # the tool's own files of the older folder are replaced; a file it did not
    # write is kept (moved into the new folder: tests/test_safe_output.py)
    old = tmp_path / "mu_0.1"
    old.mkdir()
    (old / "stale.txt").write_text("old")
    (old / "contact.csv").write_text("old")
    (old / "fields_1_slab.vtu").write_text("old")
    write_case(results(), tmp_path, fields=False, figures=False)
    assert (old / "stale.txt").read_text() == "old"
    assert (old / "contact.csv").read_text().startswith("increment,")
    assert not (old / "fields_1_slab.vtu").exists()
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
    assert case_dirname("a/b") == "mu_a%2Fb"  # injective: "a_b" stays mu_a_b


def test_scene_figures_and_plot_dir(tmp_path):
    from thermocontact.plots import plot_dir, scene_figures

    rs = [results(), Results(fabricated(mu=0.3), "fab", {"slab": MESH}, mu_label="0.3",
                             profiles=[("slab", "top")])]
    for r in rs:
        write_case(r, tmp_path, fields=False, figures=False)
    files = scene_figures(rs, tmp_path)
    assert {f.name for f in files} == {"pressure.png", "shear.png", "stick_slip.png",
                                       "history.png", "profile_slab_top.png", "heat_flux.png"}
    redrawn = plot_dir(tmp_path)
    assert len(redrawn) == 6 + 2 * 5   # the fabricated cases carry heat: heat-flux figures too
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


# ------------------------------------------------- appended columns and keys
def test_appended_contact_columns(tmp_path):
    r = with_history()
    folder = write_case(r, tmp_path, fields=False, figures=False)
    rows = list(csv.DictReader(open(folder / "contact.csv")))
    col = {k: np.array([float(x[k]) for x in rows]).reshape(K, P_)
           for k in ("P", "S_T", "slip", "slip_total", "pressure_lumped", "shear_lumped", "step",
                     "time", "conductance", "temperature_jump", "s", "T1", "T2")}
    assert [x["status"] for x in rows][:3] == ["open"] * 3
    st = fabricated()["status"]
    area = np.array([1 / 6, 2 / 3, 1 / 6])
    np.testing.assert_array_equal(col["pressure_lumped"], np.where(st > 0, col["P"] / area, 0.0))
    np.testing.assert_array_equal(col["shear_lumped"], np.where(st > 0, col["S_T"] / area, 0.0))
    assert (col["pressure_lumped"] >= 0).all()
    np.testing.assert_array_equal(col["slip_total"], np.cumsum(np.where(st > 0, col["slip"], 0), 0))
    np.testing.assert_array_equal(col["step"][:, 0], [1, 1, 2])
    np.testing.assert_array_equal(col["time"][:, 0], [0.5, 1.0, 3.0])
    assert np.isinf(col["conductance"][st > 0]).all() and (col["conductance"][st == 0] == 0).all()
    np.testing.assert_array_equal(col["temperature_jump"], col["T1"] - col["T2"])
    np.testing.assert_array_equal(col["s"], np.tile([0.0, 1.0, 2.0], (K, 1)))

    s = json.loads((folder / "summary.json").read_text())
    assert s["step"] == [1, 1, 2] and s["time"] == [0.5, 1.0, 3.0]
    assert s["thermal_change"] == [0.0, 0.0, 0.0]
    assert s["status_counts"] == {"open": [3, 1, 0], "stick": [0, 1, 2], "slip": [0, 1, 1]}
    assert s["total_heat_flow"] == pytest.approx(r.Q.sum(axis=1).tolist())
    assert s["resultant_tangential_force"] == pytest.approx(r.S_T.sum(axis=1).tolist())


def test_results_without_history_keys_default_to_a_ramp():
    r = results()
    np.testing.assert_array_equal(r.time, r.load_factor)
    np.testing.assert_array_equal(r.step, [1, 1, 1])
    assert np.isnan(r.area).all() and np.isnan(r.conductance).all()
    # without areas the lumped pressure is unknown where closed, still 0 where open
    assert (r.pressure_lumped[r.status == 0] == 0).all()
    assert np.isnan(r.pressure_lumped[r.status > 0]).all()
    assert np.isnan(results(layout=None).s).all()


def test_results_reads_like_the_solve_dict():
    r = with_history()
    assert r["P"] is r.P and r["time"] is r.time and r["bodies"][0]["name"] == "slab"
    assert "conductance" in r and "nope" not in r and "P" in list(r)
    with pytest.raises(KeyError):
        r["nope"]


def test_paraview_files(tmp_path):
    r = with_history()
    folder = write_case(r, tmp_path, fields=True, figures=False)
    sets = ET.parse(folder / "fields.pvd").getroot().findall("./Collection/DataSet")
    assert [float(d.get("timestep")) for d in sets] == [0.5, 0.5, 1.0, 1.0, 3.0, 3.0]
    assert [d.get("file") for d in sets[:2]] == ["fields_1_slab.vtu", "contact_1.vtu"]

    m = meshio.read(folder / "fields_3_slab.vtu")
    b = r.bodies[0]
    sxx, syy, sxy, szz = b.stress[2].T
    np.testing.assert_array_equal(m.point_data["stress_tensor"],
                                  np.column_stack([sxx, syy, szz, sxy, 0 * sxx, 0 * sxx]))
    vm = np.sqrt(((sxx - syy) ** 2 + (syy - szz) ** 2 + (szz - sxx) ** 2) / 2 + 3 * sxy ** 2)
    np.testing.assert_allclose(m.point_data["von_mises"], vm, rtol=1e-14)
    assert m.cell_data["body_id"][0].tolist() == [0]
    assert m.field_data["TimeValue"].tolist() == [3.0]
    text = (folder / "fields_3_slab.vtu").read_text()
    assert 'Name="stress_tensor" NumberOfComponents="6" ComponentName0="XX"' in text
    assert 'ComponentName3="XY"' in text and 'ComponentName5="XZ"' in text

    c = meshio.read(folder / "contact_3.vtu")
    assert [blk.type for blk in c.cells] == ["line3"]
    assert c.cells[0].data.tolist() == [[0, 2, 1]]  # VTK order: ends, then the mid-side node
    np.testing.assert_array_equal(c.points[:, :2], np.column_stack([r.pair_x, r.pair_y]))
    for k in ("P", "S_T", "Q", "pressure", "shear", "pressure_lumped", "gap", "slip",
              "slip_total", "T1", "T2", "temperature_jump", "conductance", "s", "area"):
        np.testing.assert_array_equal(c.point_data[k], getattr(r, k)[2] if getattr(r, k).ndim == 2
                                      else getattr(r, k), err_msg=k)
    assert c.point_data["status"].dtype == np.int8
    assert c.point_data["status"].tolist() == r.status[2].tolist()
    np.testing.assert_array_equal(c.point_data["displacement"][:, :2], b.u[2, [0, 4, 1]])
    assert c.cell_data["contact_set"][0].tolist() == [0]


def test_paraview_contact_without_layout_is_points(tmp_path):
    folder = write_case(results(layout=None), tmp_path, fields=True, figures=False)
    c = meshio.read(folder / "contact_1.vtu")
    assert [blk.type for blk in c.cells] == ["vertex"] and len(c.cells[0].data) == P_


def test_history_figures(tmp_path):
    from thermocontact.plots import scene_figures

    rs = [with_history(), with_history(mu=0.3)]
    files = scene_figures(rs, tmp_path)
    assert "history.png" in {f.name for f in files}
    write_case(rs[0], tmp_path, fields=False, figures=True)
    for f in ("pressure_history.png", "status_history.png"):
        assert (tmp_path / "mu_0.1" / f).stat().st_size > 1000


def test_heat_flux_figures_only_for_thermal_cases(tmp_path):
    """The interface heat flux q = Q/A along s: heat_flux.png (scene) and
    heat_flux_history.png (case) for a thermal scene, neither for a mechanical one."""
    from thermocontact import catalogue, run_scene
    from thermocontact.scene import Scene

    thermal = tmp_path / "slabs"
    (r,) = run_scene(catalogue.scene_file("two_slabs"), out=thermal, progress=False, fields=False)
    assert r.extra["thermal_rows"] > 0
    np.testing.assert_allclose(r.interface_heat_flux, r.Q / r.area)
    assert (thermal / "heat_flux.png").stat().st_size > 1000
    assert (thermal / "mu_0" / "heat_flux_history.png").stat().st_size > 1000
    mech = tmp_path / "block"
    (m,) = run_scene(Scene.from_dict(catalogue.pressed_block(), "block"), out=mech, progress=False,
                     fields=False)
    assert m.extra["thermal_rows"] == 0 and not m.Q.any()
    assert (mech / "pressure.png").is_file()
    assert not list(mech.rglob("heat_flux*.png"))
    # plot redraws the same set
    from thermocontact.plots import plot_dir

    assert {f.name for f in plot_dir(thermal)} >= {"heat_flux.png", "heat_flux_history.png"}
    assert not [f for f in plot_dir(mech) if f.name.startswith("heat_flux")]
