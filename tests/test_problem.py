"""thermocontact.Problem: the core's Problem whose solve returns Results."""

from __future__ import annotations

import numpy as np
import pytest

import thermocontact as tc
from thermocontact import _core


def plate_problem():
    steel = tc.Material(E=206e3, nu=0.3, k=0.052, alpha=1.7e-5)
    plate = tc.Body("plate", tc.Mesh.rectangle(0, 10, 0, 10, 8, 7), steel)
    plate.fix("left", "x")
    plate.fix("bottom", "y")
    plate.temperature("bottom", 100.0)
    pb = tc.Problem([plate])
    top = plate.mesh.boundary_nodes("top")
    pb.add_pairs(0, top.tolist(), None, None, normals=[0.0, 1.0], gaps=0.0,
                 rigid_temperature=0.0)
    return pb


def test_problem_solve_returns_results_and_solve_dict_the_dict():
    pb = plate_problem()
    assert isinstance(pb, _core.Problem) and tc.Problem is not _core.Problem
    r = pb.solve(0.3, 10)
    d = pb.solve_dict(0.3, 10)
    assert isinstance(r, tc.Results) and isinstance(d, dict)
    np.testing.assert_array_equal(r.P, d["P"])
    np.testing.assert_array_equal(r.time, d["time"])
    np.testing.assert_array_equal(r.conductance, d["conductance"])
    np.testing.assert_array_equal(r.area, d["area"])
    assert "time" not in r.extra and "area" not in r.extra
    assert r.meshes["plate"].kind == "Q8" and len(r.bodies[0].T[0]) == 199
    np.testing.assert_allclose(r.s, r.pair_x)  # the top runs from x = 0
    assert r.layout.sets[0].boundary == "top" and len(r.layout.sets[0].cells) == 8
    assert set(r.setup_timings) == {"assembly", "factorization", "condensation"}
    assert r.pressure[-1].shape == (17,) and r["pressure"] is r.pressure


def test_problem_options_and_errors_pass_through():
    pb = plate_problem()
    r = pb.solve(0.0, 2, {"method": "lemke"}, warm_start=False)
    assert r.increments == 2 and not r.warm.any()
    with pytest.raises(tc.InputError, match="bogus"):
        pb.solve(0.1, 2, {"bogus": 1})
    with pytest.raises(tc.ContactError):
        pb.add_pairs(0, [0, 1], None, None, normals=[[0.0, 1.0]] * 3, gaps=0.0)


def test_results_write_like_a_scene_case(tmp_path):
    from thermocontact.output import write_case

    r = plate_problem().solve(0.1, 3)
    folder = write_case(r, tmp_path, figures=False)
    assert (folder / "contact_3.vtu").exists() and folder.name == "mu_0.1"


def test_array_likes_are_accepted_everywhere():
    """Mesh() and fix_nodes take lists and integer arrays of any width (the issue's
    item): what the stub's ArrayLike promises."""
    X = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
    for elements, edges in (([[0, 1, 2, 3]], {"bottom": [[0, 1]]}),
                            (np.array([[0, 1, 2, 3]], np.int32), {"bottom": np.array([[0, 1]], np.uint8)})):
        m = tc.Mesh(X, elements, edges)
        assert m.n_nodes == 4 and m.boundary_nodes("bottom").tolist() == [0, 1]
        b = tc.Body("b", m, tc.Material(1e3, 0.3, 1.0, 1e-5))
        b.fix_nodes([0, 1], "y")
        b.fix_nodes(np.array([0], np.int16), "x")
        b.temperature_nodes((0, 1), 1.0)
