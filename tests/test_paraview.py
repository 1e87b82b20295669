"""The ParaView files of real solves, read back by meshio and by VTK's own XML
reader (the ``vtk`` package, a test dependency; without it those tests skip and
say so), and the arc length s of a contact line that runs along y."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest

from thermocontact import Scene, run_scene

from conftest import SCENES

WALL = {
    "scene": {"name": "wall"},
    "materials": {"steel": {"E": 206000.0, "nu": 0.3, "k": 0.052, "alpha": 1.7e-5}},
    "bodies": {"block": {
        "material": "steel",
        "mesh": {"type": "rectangle", "x": [0.0, 4.0], "y": [0.0, 10.0], "nx": 3, "ny": 8},
        "displacement": [{"boundary": "bottom", "y": 0.0},
                         {"boundary": "left", "x": 2e-3, "ramp": True}],
        "temperature": [{"boundary": "left", "value": 50.0}]}},
    "rigid": {"wall": {"shape": "plane", "point": [4.0, 0.0], "normal": [-1.0, 0.0],
                       "temperature": 0.0}},
    "contact": {"pairs": [{"body1": "block", "boundary1": "right", "rigid": "wall"}],
                "friction": {"mu": [0.2]}},
    "load": {"increments": 4},
}


@pytest.fixture(scope="module")
def example2(tmp_path_factory):
    out = tmp_path_factory.mktemp("ex2")
    (r,) = run_scene(SCENES / "example2.toml", mu=["0.3"], out=out, progress=False, figures=False)
    return r, out / "mu_0.3"


def _pvd(folder):
    return [(float(d.get("timestep")), int(d.get("part")), d.get("name"), d.get("file"))
            for d in ET.parse(folder / "fields.pvd").getroot().findall("./Collection/DataSet")]


def test_pvd_parts_and_times(example2):
    r, folder = example2
    entries = _pvd(folder)
    assert len(entries) == 3 * r.increments
    assert {(p, n) for _, p, n, _ in entries} == {(0, "body1"), (1, "body2"), (2, "contact")}
    for k in range(r.increments):
        assert [t for t, *_ in entries[3 * k:3 * k + 3]] == [r.time[k]] * 3
    assert entries[-1][3] == "contact_10.vtu"


def test_meshio_round_trip(example2):
    r, folder = example2
    c = meshio.read(folder / "contact_10.vtu")
    assert [b.type for b in c.cells] == ["line3"] and len(c.cells[0].data) == 10
    for k in ("pressure", "pressure_lumped", "shear", "gap", "slip", "slip_total", "Q",
              "temperature_jump", "s"):
        np.testing.assert_array_equal(c.point_data[k], getattr(r, k)[-1] if getattr(r, k).ndim == 2
                                      else getattr(r, k), err_msg=k)
    assert c.point_data["status"].tolist() == r.status[-1].tolist()
    b = meshio.read(folder / "fields_10_body2.vtu")
    assert b.cell_data["body_id"][0].tolist() == [1] * 75
    np.testing.assert_array_equal(b.point_data["stress_tensor"], r.bodies[1].stress_tensor[-1])


def test_vtk_reads_every_file(example2):
    vtk = pytest.importorskip("vtkmodules.vtkIOXML", reason="the vtk package is not installed "
                              "(pip install vtk): VTK's own reader is not tested")
    from vtkmodules.util.numpy_support import vtk_to_numpy

    r, folder = example2
    for t, part, name, file in _pvd(folder):
        rd = vtk.vtkXMLUnstructuredGridReader()
        rd.SetFileName(str(folder / file))
        rd.Update()
        g = rd.GetOutput()
        pd = g.GetPointData()
        assert g.GetFieldData().GetArray("TimeValue").GetValue(0) == t
        k = int(vtk_to_numpy(g.GetFieldData().GetArray("increment"))[0]) - 1
        if name == "contact":
            assert g.GetNumberOfPoints() == r.n_pairs
            assert {g.GetCellType(i) for i in range(g.GetNumberOfCells())} == {21}  # quadratic edge
            np.testing.assert_array_equal(vtk_to_numpy(pd.GetArray("pressure_lumped")),
                                          r.pressure_lumped[k])
            np.testing.assert_array_equal(vtk_to_numpy(pd.GetArray("slip_total")), r.slip_total[k])
            assert vtk_to_numpy(pd.GetArray("status")).tolist() == r.status[k].tolist()
        else:
            b = r.body(name)
            assert g.GetNumberOfCells() == len(r.meshes[name].elements)
            assert g.GetCellType(0) == 23  # quadratic quad
            st = pd.GetArray("stress_tensor")
            assert st.GetNumberOfComponents() == 6
            assert [st.GetComponentName(i) for i in range(6)] == ["XX", "YY", "ZZ", "XY", "YZ", "XZ"]
            np.testing.assert_array_equal(vtk_to_numpy(st), b.stress_tensor[k])
            np.testing.assert_array_equal(vtk_to_numpy(pd.GetArray("von_mises")), b.von_mises[k])
            np.testing.assert_array_equal(vtk_to_numpy(pd.GetArray("temperature")), b.T[k])
            assert vtk_to_numpy(g.GetCellData().GetArray("body_id")).tolist() == [part] * g.GetNumberOfCells()


def test_contact_along_y_uses_arc_length(tmp_path):
    (r,) = run_scene(Scene.from_dict(WALL, "wall.toml"), out=tmp_path, progress=False)
    np.testing.assert_allclose(r.s, r.pair_y)  # boundary 'right' starts at (4, 0)
    assert np.all(r.pair_x == 4.0) and (r.status[-1] != 0).all()
    c = meshio.read(tmp_path / "mu_0.2" / "contact_4.vtu")
    np.testing.assert_allclose(c.point_data["s"], r.pair_y)
    for f in ("pressure.png", "history.png", "mu_0.2/pressure_history.png",
              "mu_0.2/status_history.png"):
        assert (tmp_path / f).stat().st_size > 1000, f
