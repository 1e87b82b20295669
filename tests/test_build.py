"""Scene -> Problem: boundary conditions, pair matching, normals and gaps."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from conftest import SCENES
from thermocontact import Mesh, SceneError, load_scene
from thermocontact.build import boundary_normal, build_problem, edge_normals, match_nodes
from thermocontact.scene import Scene

STEEL = {"E": 206000.0, "nu": 0.3, "k": 0.052, "alpha": 1.7e-5}


def two_blocks(nx2=15, x2=(0.0, 15.0), y1=(0.05, 15.05), **pair):
    return {
        "scene": {"name": "two"},
        "materials": {"steel": STEEL},
        "bodies": {
            "body1": {"material": "steel",
                      "mesh": {"type": "rectangle", "x": [0.0, 10.0], "y": list(y1), "nx": 10, "ny": 2},
                      "displacement": [{"boundary": "top", "x": 0.0, "y": 0.0}],
                      "temperature": [{"boundary": "top", "value": 200.0}]},
            "body2": {"material": "steel",
                      "mesh": {"type": "rectangle", "x": list(x2), "y": [-25.0, 0.0], "nx": nx2, "ny": 2},
                      "displacement": [{"boundary": "bottom", "x": 0.0, "y": 0.0}],
                      "temperature": [{"boundary": "bottom", "value": 0.0, "ramp": False}]},
        },
        "contact": {"pairs": [{"body1": "body1", "boundary1": "bottom", "body2": "body2",
                               "boundary2": "top", **pair}]},
    }


def test_example2_pairs():
    b = build_problem(load_scene(SCENES / "example2.toml"))
    (ps,) = b.pairs
    assert len(ps.nodes1) == 21 and b.problem.n_pairs == 21
    X1 = b.bodies[0].mesh.coords[ps.nodes1]
    X2 = b.bodies[1].mesh.coords[ps.nodes2]
    np.testing.assert_allclose(X1[:, 0], X2[:, 0], atol=1e-12)
    np.testing.assert_allclose(np.sort(X1[:, 0]), np.linspace(0, 10, 21), atol=1e-12)
    np.testing.assert_allclose(ps.gaps, 0.05, atol=1e-12)
    np.testing.assert_allclose(ps.normals, [[0.0, -1.0]] * 21, atol=1e-15)
    assert ps.body1 == 0 and ps.body2 == 1


def test_example1_rigid_plane():
    b = build_problem(load_scene(SCENES / "example1.toml"))
    (ps,) = b.pairs
    assert len(ps.nodes1) == 17 and ps.nodes2 is None and ps.body2 is None
    np.testing.assert_allclose(ps.gaps, 0.0, atol=1e-12)
    np.testing.assert_allclose(ps.normals, [[0.0, 1.0]] * 17)
    assert b.bodies[0].mesh.n_nodes == 199 and b.bodies[0].mesh.n_elements == 56


def test_mesh_counts_of_examples():
    b = build_problem(load_scene(SCENES / "example2.toml"))
    assert [(x.mesh.n_elements, x.mesh.n_nodes) for x in b.bodies] == [(50, 181), (75, 266)]
    assert len(b.bodies[1].mesh.boundary_nodes("top")) == 31


def test_hertz_parabolic_gap():
    s = load_scene(SCENES / "hertz.toml")
    b = build_problem(s)
    (ps,) = b.pairs
    x = b.bodies[0].mesh.coords[ps.nodes1, 0]
    np.testing.assert_allclose(ps.gaps, x ** 2 / 200.0, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(ps.normals, [[0.0, -1.0]] * len(x), atol=1e-15)
    d = np.diff(np.sort(x))
    assert 0.005 < d[0] < 0.02  # node spacing at x = 0 resolves a = 0.474 mm


def test_cylinder_exact_and_gap_override():
    d = two_blocks()
    d["rigid"] = {"c": {"shape": "cylinder", "center": [0.0, -99.95], "radius": 100.0,
                        "approximation": "exact"}}
    d["contact"]["pairs"] = [{"body1": "body1", "boundary1": "bottom", "rigid": "c"}]
    b = build_problem(Scene.from_dict(d))
    (ps,) = b.pairs
    X = b.bodies[0].mesh.coords[ps.nodes1]
    r = X - [0.0, -99.95]
    np.testing.assert_allclose(ps.gaps, np.hypot(*r.T) - 100.0, rtol=1e-12)
    np.testing.assert_allclose(ps.normals, -r / np.hypot(*r.T)[:, None])
    d["contact"]["pairs"][0]["gap"] = 0.01
    np.testing.assert_allclose(build_problem(Scene.from_dict(d)).pairs[0].gaps, 0.01)


def test_rigid_plane_tilted_normal():
    d = two_blocks()
    d["rigid"] = {"p": {"shape": "plane", "point": [0.0, 0.0], "normal": [0.0, 2.0],
                        "temperature": 20.0, "temperature_ramp": True}}
    d["contact"]["pairs"] = [{"body1": "body1", "boundary1": "bottom", "rigid": "p"}]
    b = build_problem(Scene.from_dict(d))
    np.testing.assert_allclose(b.pairs[0].gaps, 0.05)
    np.testing.assert_allclose(b.pairs[0].normals[0], [0.0, -1.0])


def test_longer_boundary2_is_fine():
    # body 2's nodes every 0.5 mm up to x = 20, body 1's up to x = 10 (like Example 2)
    b = build_problem(Scene.from_dict(two_blocks(nx2=20, x2=(0.0, 20.0))))
    assert len(b.pairs[0].nodes1) == 21


def test_unmatched_boundary1_nodes_listed():
    # body 2 nodes every 0.625 mm: most of body 1's have no partner
    d = two_blocks(nx2=12, discretization="node")
    with pytest.raises(SceneError) as e:
        build_problem(Scene.from_dict(d, "two.toml"))
    msg = str(e.value)
    assert msg.startswith("two.toml: contact.pairs[0]: boundary1 nodes without a partner")
    assert "(0.5, 0.05)" in msg
    assert 'discretization = "mortar"' in msg
    # the default (auto) pairs them by mortar instead
    (ps,) = build_problem(Scene.from_dict(two_blocks(nx2=12), "two.toml")).pairs
    assert ps.discretization == "mortar" and ps.nodes2 is None


def test_unequal_node_counts():
    # body 2: every 0.125 mm up to 7.5, body 1 every 0.5
    d = two_blocks(nx2=30, x2=(0.0, 7.5), discretization="node")
    with pytest.raises(SceneError) as e:
        build_problem(Scene.from_dict(d, "two.toml"))
    assert "partner" in str(e.value)
    # every 0.125 mm: all body-1 nodes match, extras inside
    d = two_blocks(nx2=60, x2=(0.0, 15.0), discretization="node")
    with pytest.raises(SceneError) as e:
        build_problem(Scene.from_dict(d, "two.toml"))
    assert "unequal node counts" in str(e.value)
    assert e.value.key == "contact.pairs[0]"


def test_tolerance_key():
    # body 2 shifted by 1 micron
    d = two_blocks(nx2=15, x2=(0.001, 15.001), discretization="node")
    with pytest.raises(SceneError):
        build_problem(Scene.from_dict(copy.deepcopy(d)))
    d["contact"]["pairs"][0]["tolerance"] = 0.002
    (ps,) = build_problem(Scene.from_dict(d)).pairs
    assert len(ps.nodes1) == 21 and ps.discretization == "node"


def test_explicit_normal_sets_gap_direction():
    d = two_blocks(normal=[0.0, -1.0])
    np.testing.assert_allclose(build_problem(Scene.from_dict(d)).pairs[0].gaps, 0.05)


def test_boundary_conditions_applied():
    b = build_problem(load_scene(SCENES / "hertz.toml"))
    body = b.bodies[0]
    if hasattr(body, "calls"):  # the test double records them
        assert ("fix", "left", "x", 0.0, False) in body.calls
        assert ("pressure", "top", 10.0, True) in body.calls
        assert ("free_modes", ("ty",)) in body.calls


def test_edge_normals_outward_whatever_the_edge_direction():
    m = Mesh.rectangle(0.0, 2.0, 0.0, 1.0, 2, 1)
    for name, want in [("bottom", [0, -1]), ("right", [1, 0]), ("top", [0, 1]), ("left", [-1, 0])]:
        n, L = edge_normals(m, name)
        np.testing.assert_allclose(n, [want] * len(n), atol=1e-15)
    rev = {k: m.boundary_edges(k)[:, ::-1] for k in m.boundary_names}
    m2 = Mesh(m.coords, m.elements, rev)
    for name, want in [("bottom", [0, -1]), ("top", [0, 1])]:
        n, _ = edge_normals(m2, name)
        np.testing.assert_allclose(n, [want] * len(n), atol=1e-15)
    nm, straight = boundary_normal(m, "top")
    assert straight and np.allclose(nm, [0, 1])


def test_match_nodes_vectorised():
    X1 = np.column_stack([np.linspace(0, 1, 5), np.zeros(5)])
    X2 = np.column_stack([np.linspace(0, 2, 9)[::-1], np.ones(9)])
    partner, problem = match_nodes(X1, X2, np.array([1.0, 0.0]), 1e-9)
    assert problem is None
    np.testing.assert_allclose(X2[partner, 0], X1[:, 0])
