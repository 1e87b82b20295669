"""The scene keys of non-matching meshes (``contact.pairs[i].discretization``,
``slave``, ``search_distance``) and of the body formulations (``formulation``,
``thickness``, ``t_ref``): what they build, and every bad input as a SceneError
``file: key.path: reason`` naming the key (and the pair set, body or node)."""

from __future__ import annotations

import copy
import textwrap

import meshio
import numpy as np
import pytest

from conftest import ROOT
from thermocontact import SceneError, checks, load_scene, run_scene
from thermocontact import _core as c
from thermocontact.build import build_problem
from thermocontact.cli import main
from thermocontact.scene import Scene

STEEL = {"E": 206000.0, "nu": 0.3, "k": 0.052, "alpha": 1.7e-5}
EXAMPLES = ROOT / "examples"


def blocks(nx1=7, nx2=11, x1=(0.0, 10.0), x2=(0.0, 10.0), y1=(10.0, 20.0), element="Q8", body=None,
           **pair):
    """An upper block (body 1) pressed by 100 MPa onto a lower one (body 2)."""
    d = {
        "scene": {"name": "blocks"},
        "materials": {"steel": STEEL},
        "bodies": {
            "upper": {"material": "steel", "free_modes": ["ty"],
                      "mesh": {"type": "rectangle", "x": list(x1), "y": list(y1), "nx": nx1, "ny": 2,
                               "element": element},
                      "displacement": [{"boundary": "left", "x": 0.0}],
                      "traction": [{"boundary": "top", "pressure": 100.0}],
                      "temperature": [{"boundary": "top", "value": 0.0, "ramp": False}]},
            "lower": {"material": "steel",
                      "mesh": {"type": "rectangle", "x": list(x2), "y": [0.0, 10.0], "nx": nx2, "ny": 2,
                               "element": element},
                      "displacement": [{"boundary": "left", "x": 0.0}, {"boundary": "bottom", "y": 0.0}],
                      "temperature": [{"boundary": "bottom", "value": 0.0, "ramp": False}]},
        },
        "contact": {"pairs": [{"body1": "upper", "boundary1": "bottom", "body2": "lower",
                               "boundary2": "top", **pair}]},
    }
    for name, extra in (body or {}).items():
        d["bodies"][name].update(extra)
    return d


def scene(d, tmp_path=None):
    return Scene.from_dict(d, "s.toml", base_dir=tmp_path)


def error(d, tmp_path=None, build=False) -> SceneError:
    with pytest.raises(SceneError) as e:
        sc = scene(d, tmp_path)
        if build:
            build_problem(sc)
    return e.value


# --------------------------------------------------------------------------
# what the keys build
# --------------------------------------------------------------------------
def test_defaults_keep_node_to_node_where_the_nodes_match():
    sc = scene(blocks(nx1=10, nx2=10))
    ps = sc.contact.pairs[0]
    assert (ps.discretization, ps.slave, ps.search_distance) == ("auto", None, None)
    (p,) = build_problem(sc).pairs
    assert (p.discretization, p.slave, p.body1, p.body2) == ("node", 1, 0, 1)
    assert [b.formulation for b in sc.bodies] == ["plane_strain"] * 2
    assert [(b.thickness, b.t_ref) for b in sc.bodies] == [(None, 0.0)] * 2


def test_node_pairs_from_body2_when_body1_is_the_longer_side():
    # the upper block spans 0..20, the lower 0..10 with matching nodes: no more
    # "body 1 must be the shorter side": body 2's nodes make the pairs (slave 2)
    d = blocks(nx1=20, nx2=10, x1=(0.0, 20.0))
    (p,) = build_problem(scene(d)).pairs
    assert (p.discretization, p.slave, p.body1, p.body2, len(p.nodes1)) == ("node", 2, 1, 0, 21)
    np.testing.assert_allclose(p.normals, [[0.0, 1.0]] * 21)   # body 2's outward normal
    d["contact"]["pairs"][0]["discretization"] = "node"
    (q,) = build_problem(scene(d)).pairs
    assert (q.discretization, q.slave) == ("node", 2)
    # it solves as the mortar set on these matching meshes does, pair for pair
    rn = run_scene(scene(d), progress=False)[0]
    dm = copy.deepcopy(d)
    dm["contact"]["pairs"][0].update(discretization="mortar", slave=2)
    rm = run_scene(scene(dm), progress=False)[0]
    assert rn.layout.sets[0].body_name == "lower" == rm.layout.sets[0].body_name
    np.testing.assert_allclose(rn.P, rm.P, rtol=1e-9, atol=1e-9)
    assert rn.total_normal_force[-1] == pytest.approx(100.0 * 20.0, rel=1e-9)  # all of the top's load
    np.testing.assert_allclose(rn.s, rn.pair_x, atol=1e-12)
    assert checks.violations(rn, build_problem(scene(d))) == []
    d["contact"]["pairs"][0]["slave"] = 1
    e = error(d, build=True)
    assert e.key == "contact.pairs[0]" and "boundary1 nodes without a partner" in str(e)


def test_explicit_slave_and_search_distance_reach_the_mortar_pairs():
    d = blocks(discretization="mortar", slave=1, search_distance=0.5)
    (p,) = build_problem(scene(d)).pairs
    assert (p.discretization, p.slave, p.body1, p.body2) == ("mortar", 1, 0, 1)
    assert p.mortar["search_distance"] == 0.5 and len(p.nodes1) == 15
    np.testing.assert_allclose(p.normals, [[0.0, -1.0]] * 15)
    # mortar on matching meshes: the node-to-node pairs (same nodes, normals, gaps)
    dm = blocks(nx1=10, nx2=10, discretization="mortar", slave=1)
    dn = blocks(nx1=10, nx2=10)
    (pm,), (pn,) = build_problem(scene(dm)).pairs, build_problem(scene(dn)).pairs
    np.testing.assert_array_equal(pm.nodes1, pn.nodes1)
    np.testing.assert_allclose(pm.gaps, pn.gaps, atol=1e-14)
    rm, rn = run_scene(scene(dm), progress=False)[0], run_scene(scene(dn), progress=False)[0]
    np.testing.assert_allclose(rm.P, rn.P, rtol=1e-9, atol=1e-9)


def test_mortar_with_an_interference():
    """Both blocks held at their far faces, an overlap of 1 micron: every pair
    closed under the uniform compression p = E delta / ((1 - nu^2)(h1 + h2)) of
    uniaxial stress in plane strain (the sides are free)."""
    d = blocks(discretization="mortar", interference={"value": 0.001, "ramp": False})
    up = d["bodies"]["upper"]
    del up["traction"], up["free_modes"]
    up["displacement"].append({"boundary": "top", "y": 0.0})
    (r,) = run_scene(scene(d), progress=False)
    assert np.all(r.status[-1] > 0) and np.all(r.P[-1] > 0)
    p = STEEL["E"] / (1 - 0.3 ** 2) * 0.001 / 20.0
    np.testing.assert_allclose(r.pressure_lumped[-1], p, rtol=1e-8)


def _write_msh(path, x, y, nx, ny, element):
    """A rectangle's mesh as a gmsh 2.2 file written by meshio, boundaries as physical groups."""
    m = c.Mesh.rectangle(x[0], x[1], y[0], y[1], nx, ny, element=element)
    cells, tags = [("quad8" if element == "Q8" else "quad", np.asarray(m.elements))], [np.full(m.n_elements, 1)]
    field = {"body": np.array([1, 2])}
    for i, name in enumerate(m.boundary_names):
        e = np.asarray(m.boundary_edges(name))
        cells.append(("line3" if element == "Q8" else "line", e[:, [0, 2, 1]] if element == "Q8" else e))
        tags.append(np.full(len(e), 10 + i))
        field[name] = np.array([10 + i, 1])
    pts = np.column_stack([m.coords, np.zeros(m.n_nodes)])
    meshio.write(path, meshio.Mesh(pts, cells, cell_data={"gmsh:physical": tags, "gmsh:geometrical": tags},
                                   field_data=field), file_format="gmsh22", binary=False)


@pytest.mark.parametrize("element", ["Q8", "Q4"])
def test_mortar_with_meshes_from_files(tmp_path, element):
    _write_msh(tmp_path / "upper.msh", (0.0, 10.0), (10.0, 20.0), 7, 2, element)
    _write_msh(tmp_path / "lower.msh", (0.0, 10.0), (0.0, 10.0), 11, 2, element)
    d = blocks(element=element, body={"upper": {"mesh": {"type": "file", "path": "upper.msh"}},
                                      "lower": {"mesh": {"type": "file", "path": "lower.msh"}}})
    (r,) = run_scene(scene(d, tmp_path), progress=False)
    assert r.layout.sets[0].discretization == "mortar"
    np.testing.assert_allclose(r.pressure_lumped[-1], 100.0, rtol=1e-8)


def test_formulation_keys_reach_the_core():
    d = blocks(nx1=10, nx2=10, body={"upper": {"formulation": "plane_stress", "thickness": 2.5, "t_ref": 20.0},
                                     "lower": {"formulation": "plane_stress", "thickness": 2.5}})
    b = build_problem(scene(d))
    assert [(x.formulation, x.thickness, x.t_ref) for x in b.bodies] == [
        ("plane_stress", 2.5, 20.0), ("plane_stress", 2.5, 0.0)]
    (r,) = run_scene(scene(d), progress=False)
    assert checks.violations(r, build_problem(scene(d))) == []
    assert r.force_unit == "N"
    # plane stress: forces are totals over the thickness, the pressure stays 100 MPa
    assert r.total_normal_force[-1] == pytest.approx(100.0 * 10.0 * 2.5, rel=1e-9)
    np.testing.assert_allclose(r.pressure_lumped[-1], 100.0, rtol=1e-8)
    assert np.abs(r.body("upper").stress_out_of_plane).max() == 0.0


def test_t_ref_is_the_stress_free_temperature():
    """A block clamped in x at both ends and held at 50 degC: stress-free with
    t_ref = 50, s_xx = -E alpha (50 - t_ref)/(1 - nu) in plane strain with t_ref = 0."""
    def run(t_ref):
        d = {"scene": {"name": "clamped"}, "materials": {"steel": STEEL},
             "bodies": {"b": {"material": "steel", "t_ref": t_ref,
                              "mesh": {"type": "rectangle", "x": [0.0, 4.0], "y": [0.0, 1.0], "nx": 4, "ny": 1},
                              "displacement": [{"boundary": "left", "x": 0.0}, {"boundary": "right", "x": 0.0},
                                               {"boundary": "bottom", "y": 0.0}],
                              "temperature": [{"boundary": "bottom", "value": 50.0, "ramp": False}]}}}
        (r,) = run_scene(scene(d), progress=False)
        return r.body("b").stress[-1]
    assert np.abs(run(50.0)).max() < 1e-8
    s = run(0.0)
    # plane strain, eps_xx = eps_zz = 0, s_yy = 0: s_xx = s_zz = -E alpha dT / (1 - nu)
    assert s[:, 0].mean() == pytest.approx(-STEEL["E"] * STEEL["alpha"] * 50.0 / (1 - 0.3), rel=1e-6)


def test_cli_runs_the_examples(tmp_path, capsys):
    for name in ("patch_nonmatching", "shrink_fit"):
        assert main(["run", str(EXAMPLES / f"{name}.toml"), "--out", str(tmp_path / name),
                     "--no-figures"]) == 0
        assert (tmp_path / name / "mu_0" / "contact.csv").is_file()
    assert main(["check", str(EXAMPLES / "hertz_two_body.toml")]) == 0
    out = capsys.readouterr().out
    assert "mortar pairs along block.contact" in out
    assert "total normal force 0 N," in out     # shrink fit: loose at the end, forces in N


# --------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------
FORMULATION_CASES = [
    ({"formulation": "plane_strian"}, "bodies.upper.formulation",
     "'plane_strian' is not one of: plane_strain, plane_stress, axisymmetric"),
    ({"formulation": 3}, "bodies.upper.formulation", "expected a string"),
    ({"formulation": "plane_stress"}, "bodies.upper.thickness", "missing required key: a plane_stress body"),
    ({"formulation": "plane_stress", "thickness": 0.0}, "bodies.upper.thickness", "must be > 0"),
    ({"formulation": "plane_stress", "thickness": -2.0}, "bodies.upper.thickness", "must be > 0"),
    ({"formulation": "plane_stress", "thickness": "2"}, "bodies.upper.thickness", "expected a number"),
    ({"formulation": "plane_stress", "thickness": float("inf")}, "bodies.upper.thickness", "must be finite"),
    ({"thickness": 2.0}, "bodies.upper.thickness", 'only for formulation = "plane_stress"'),
    ({"formulation": "axisymmetric", "thickness": 2.0}, "bodies.upper.thickness", "a solid of revolution"),
    ({"t_ref": float("nan")}, "bodies.upper.t_ref", "must be finite"),
    ({"t_ref": "20"}, "bodies.upper.t_ref", "expected a number"),
    ({"formulation": "axisymmetric", "free_modes": ["tx"]}, "bodies.upper.free_modes[0]",
     "only along its axis (ty), not 'tx'"),
    ({"formulation": "axisymmetric", "mesh": {"type": "rectangle", "x": [-1.0, 10.0], "y": [10.0, 20.0],
                                              "nx": 7, "ny": 2}},
     "bodies.upper.mesh.x", "body 'upper' is axisymmetric (x is the radius r >= 0), but its mesh starts at x = -1"),
]


@pytest.mark.parametrize("extra,key,words", FORMULATION_CASES, ids=[c[1] + ":" + c[2][:20] for c in FORMULATION_CASES])
def test_bad_formulation_keys(extra, key, words):
    d = blocks(body={"upper": extra})
    if "free_modes" in extra:
        d["bodies"]["upper"]["free_modes"] = extra["free_modes"]
    e = error(d)
    assert e.key == key, str(e)
    assert str(e).startswith(f"s.toml: {key}: ") and words in str(e), str(e)


def test_axisymmetric_file_mesh_with_negative_radius(tmp_path):
    _write_msh(tmp_path / "m.msh", (-2.0, 10.0), (10.0, 20.0), 6, 2, "Q8")
    d = blocks(body={"upper": {"formulation": "axisymmetric", "mesh": {"type": "file", "path": "m.msh"}}})
    e = error(d, tmp_path)
    assert e.key == "bodies.upper.mesh"
    assert "body 'upper' is axisymmetric" in str(e) and "lies at x = -2" in str(e)


def test_bodies_in_contact_need_one_formulation():
    d = blocks(body={"upper": {"formulation": "plane_stress", "thickness": 2.0}})
    e = error(d)
    assert e.key == "contact.pairs[0]"
    assert "'upper' is plane_stress (thickness 2 mm), 'lower' is plane_strain" in str(e)
    d = blocks(body={"upper": {"formulation": "plane_stress", "thickness": 2.0},
                     "lower": {"formulation": "plane_stress", "thickness": 3.0}})
    assert "formulations differ" in str(error(d))


RIGID = {"floor": {"shape": "plane", "point": [0.0, 0.0], "normal": [0.0, 1.0]}}
PAIR_CASES = [
    ({"discretization": "mortr"}, "contact.pairs[0].discretization", "'mortr' is not one of: auto, node, mortar"),
    ({"slave": 3}, "contact.pairs[0].slave", "expected 1 (body1's nodes make the pairs) or 2 (body2's), got 3"),
    ({"slave": "2"}, "contact.pairs[0].slave", "got a string"),
    ({"slave": True}, "contact.pairs[0].slave", "got a boolean"),
    ({"slave": 1.0}, "contact.pairs[0].slave", "got a float"),
    ({"search_distance": 0.0}, "contact.pairs[0].search_distance", "must be > 0"),
    ({"search_distance": -1.0}, "contact.pairs[0].search_distance", "must be > 0"),
    ({"discretization": "node", "search_distance": 1.0}, "contact.pairs[0].search_distance",
     'applies to discretization = "mortar"'),
    ({"discretization": "mortar", "tolerance": 0.01}, "contact.pairs[0].tolerance", "not used with"),
    ({"discretization": "mortar", "gap": 0.01}, "contact.pairs[0].gap", "interference"),
    ({"slave": 2, "gap": {"x": [0.0, 10.0], "value": [0.0, 0.0]}}, "contact.pairs[0].slave",
     "a gap table is given along boundary1"),
]


@pytest.mark.parametrize("pair,key,words", PAIR_CASES, ids=[c[1] + ":" + c[2][:20] for c in PAIR_CASES])
def test_bad_pair_keys(pair, key, words):
    e = error(blocks(**pair))
    assert e.key == key, str(e)
    assert str(e).startswith(f"s.toml: {key}: ") and words in str(e), str(e)


@pytest.mark.parametrize("k,v", [("discretization", "mortar"), ("discretization", "node"), ("slave", 1),
                                 ("search_distance", 1.0)])
def test_mortar_keys_are_for_two_bodies(k, v):
    d = blocks()
    d["rigid"] = copy.deepcopy(RIGID)
    d["contact"]["pairs"] = [{"body1": "lower", "boundary1": "bottom", "rigid": "floor", k: v}]
    e = error(d)
    assert e.key == f"contact.pairs[0].{k}"
    assert "not allowed against a rigid body ('floor')" in str(e)


def test_non_matching_nodes_with_a_gap_are_refused():
    e = error(blocks(gap=0.01), build=True)
    assert e.key == "contact.pairs[0].gap"
    assert "mortar pairs" in str(e) and "interference" in str(e)


def test_mortar_boundaries_that_do_not_overlap():
    # the lower block moved to x = 20..30: no slave node has the master along its normal
    e = error(blocks(x2=(20.0, 30.0)), build=True)
    msg = str(e)
    assert e.key == "contact.pairs[0]"
    # neither side has nodes where the other lies: the default slave is body 1
    assert msg.startswith("s.toml: contact.pairs[0]: mortar pairs of slave upper.bottom (slave = 1) "
                          "against master lower.top: no slave node has a master"), msg
    assert "the boundaries do not overlap" in msg and "x in [20, 30]" in msg


def test_mortar_slave_node_beyond_the_search_distance():
    # the upper block 2 mm above the lower one: its nodes project at 2 mm > 0.5 mm
    e = error(blocks(y1=(12.0, 22.0), search_distance=0.5), build=True)
    msg = str(e)
    assert e.key == "contact.pairs[0]"
    assert "mortar pairs of slave lower.top (slave = 2) against master upper.bottom: slave node" in msg
    assert "(0, 10)" in msg or "(0.454545, 10)" in msg, msg    # the node with its coordinates
    assert "normal distance 2.000000e0 mm, beyond the search distance 5.000000e-1 mm" in msg
    # the default search distance (max(5 % of the slave boundary, its longest edge)) also refuses it
    assert "beyond the search distance" in str(error(blocks(y1=(12.0, 22.0)), build=True))
    # and a large enough one accepts the 2 mm gap
    (p,) = build_problem(scene(blocks(y1=(12.0, 22.0), search_distance=3.0))).pairs
    np.testing.assert_allclose(p.gaps, 2.0, rtol=1e-12)


def test_toml_file_errors_carry_the_file_name(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text(textwrap.dedent("""
        [scene]
        name = "bad"
        [materials.steel]
        E = 206000.0
        nu = 0.3
        k = 0.052
        alpha = 1.7e-5
        [bodies.b]
        material = "steel"
        formulation = "axisymetric"
        mesh = { type = "rectangle", x = [0.0, 1.0], y = [0.0, 1.0], nx = 1, ny = 1 }
    """))
    with pytest.raises(SceneError) as e:
        load_scene(f)
    assert str(e.value) == (f"{f}: bodies.b.formulation: 'axisymetric' is not one of: plane_strain, "
                            "plane_stress, axisymmetric")


def test_calculix_export_of_the_new_keys(tmp_path):
    from thermocontact.export_calculix import CalculixExportError, write_calculix

    # a mortar set is a surface-to-surface pair in CalculiX as any body-body set
    paths = write_calculix(EXAMPLES / "patch_nonmatching.toml", tmp_path / "patch")
    deck = paths[0].read_text()
    assert "*CONTACT PAIR" in deck.upper()
    with pytest.raises(CalculixExportError) as e:
        write_calculix(EXAMPLES / "shrink_fit.toml", tmp_path / "fit")
    assert e.value.key == "bodies.hub.formulation" and "plane-strain elements" in str(e.value)
    d = blocks(nx1=10, nx2=10, body={"upper": {"t_ref": 20.0}})
    with pytest.raises(CalculixExportError) as e:
        write_calculix(scene(d), tmp_path / "tref")
    assert e.value.key == "bodies.upper.t_ref"


@pytest.mark.parametrize("slave", [1, 2])
def test_mortar_with_a_conductance_law(slave):
    """examples/two_slabs.toml (a constant contact conductance between a steel and an
    aluminium slab) with the aluminium meshed 7 across instead of 10: one-dimensional
    heat flow, so the mortar pairs carry the same total heat flow, 2.9895 W/mm for a
    100 degC drop through three resistances in series, and the same jump."""
    sc = load_scene(EXAMPLES / "two_slabs.toml")
    (ref,) = run_scene(sc, progress=False)
    nm = sc.with_values({"bodies.aluminium.mesh.nx": 7, "contact.pairs[0].slave": slave})
    (r,) = run_scene(nm, progress=False)
    assert r.layout.sets[0].discretization == "mortar" and ref.layout.sets[0].discretization == "node"
    # Q is from the slave into the master: positive when the steel is the slave
    sign = 1.0 if slave == 1 else -1.0
    assert sign * r.total_heat_flow[-1] == pytest.approx(ref.total_heat_flow[-1], rel=1e-9)
    assert ref.total_heat_flow[-1] == pytest.approx(2.9895, abs=1e-4)
    np.testing.assert_allclose(sign * r.temperature_jump[-1], ref.temperature_jump[-1][0], rtol=1e-8)
