"""Never a wrong answer, never a refusal of a solvable scene: the user scenes
that were answered wrongly or refused, each with its verified answer or the
clear error it must give (the scenes are built from the packaged examples)."""

from __future__ import annotations

import threading

import numpy as np
import pytest

import thermocontact as tc
from thermocontact import Scene, load_scene, run_scene
from thermocontact import _core as c
from conftest import ROOT

EXAMPLE1 = ROOT / "examples" / "example1.toml"
STEEL = {"E": 206e3, "nu": 0.3, "k": 0.052, "alpha": 1.7e-5}


def example1(**values):
    sc = load_scene(EXAMPLE1).with_mu(0.3)
    return sc.with_values(values) if values else sc


def test_a_rigid_cylinder_smaller_than_the_contact_zone_is_an_error_not_open_pairs():
    sc = example1(**{"rigid.upper": {"shape": "cylinder", "center": [0.0, 10.0000000001], "radius": 1e-10,
                                     "temperature": 0.0}})
    with pytest.raises(tc.ContactError, match=r"contact pair 1: the initial gap .* linearised"):
        run_scene(sc, progress=False)


def test_a_flipped_rigid_normal_is_an_error_not_no_contact():
    with pytest.raises(tc.ContactError, match="points into body 'plate'"):
        run_scene(example1(**{"rigid.upper.normal": [0.0, 1.0]}), progress=False)


def test_a_far_second_plane_neither_hides_the_near_contact_nor_fails():
    b = c.Body("plate", c.Mesh.rectangle(0, 10, 0, 10, 8, 7), c.Material(**STEEL))
    b.fix("left", "x")
    b.fix("bottom", "y")
    b.temperature("bottom", 100.0)
    top = b.mesh.boundary_nodes("top")
    right = [v for v in b.mesh.boundary_nodes("right") if v not in set(top)]
    for far, ok in ((1e12, False), (1e9, False), (20.0, True)):
        pb = c.Problem([b])
        pb.add_pairs(0, top, None, None, [0.0, 1.0], 0.0, rigid_temperature=0.0)
        pb.add_pairs(0, right, None, None, [1.0, 0.0], far)
        if ok:
            r = pb.solve(0.3, 10)
            assert (r["status"][-1][:17] > 0).all() and r["gap"][-1][:17].min() > -1e-12
        else:
            with pytest.raises(c.ContactError, match="more than 10 times the bodies' size"):
                pb.solve(0.3, 10)


def test_an_element_listed_twice_is_rejected():
    m = c.Mesh.rectangle(0, 1, 0, 1, 2, 2)
    el = np.vstack([m.elements, m.elements[:1]])
    with pytest.raises(c.MeshError, match="elements 0 and 4 have the same nodes"):
        c.Mesh(m.coords, el, {"top": m.boundary_edges("top")})


def test_overlapping_elements_are_rejected():
    xy = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0], [1.5, 0], [1.5, 1], [0.5, 1.0]])
    with pytest.raises(c.MeshError, match="overlap"):
        c.Mesh(xy, [[0, 1, 2, 3], [4, 5, 6, 7]])


@pytest.mark.parametrize("key", ["kn", "kt", "hc"])
def test_a_zero_penalty_stiffness_is_rejected(key):
    with pytest.raises(c.InputError, match=f"'{key}'"):
        c.check_options({"method": "penalty", key: 0.0})


def test_a_body_changed_after_it_joined_a_problem_applies():
    b = c.Body("plate", c.Mesh.rectangle(0, 10, 0, 10, 4, 4), c.Material(**STEEL))
    b.fix("left", "x")
    b.fix("bottom", "y")
    pb = c.Problem([b])
    top = b.mesh.boundary_nodes("top")
    pb.add_pairs(0, top, None, None, [0.0, 1.0], 0.0)
    assert pb.solve(0.0, 1)["P"].sum() == 0.0
    b.temperature("bottom", 100.0)          # after the Problem was made
    pb.add_pairs  # (the pairs stay)
    r = pb.solve(0.0, 1, {"fallback": False})
    assert r["P"].sum() > 100.0, "the heating applies"


def test_the_refined_punch_solves():
    """A steel punch (150 x 6 Q8) pushed and heated on an aluminium foundation
    (600 x 8 Q8), 151 pairs: refused with a VerificationError before."""
    alu = {"E": 70e3, "nu": 0.33, "k": 0.237, "alpha": 2.3e-5}
    d = {"scene": {"name": "punch"}, "materials": {"steel": STEEL, "alu": alu},
         "bodies": {
             "punch": {"material": "steel",
                       "mesh": {"type": "rectangle", "x": [0, 5], "y": [10, 20], "nx": 150, "ny": 6},
                       "displacement": [{"boundary": "top", "x": 0.0, "y": -0.01}, {"boundary": "left", "x": 0.0}],
                       "temperature": [{"boundary": "top", "value": 200.0}]},
             "found": {"material": "alu",
                       "mesh": {"type": "rectangle", "x": [0, 20], "y": [0, 10], "nx": 600, "ny": 8},
                       "displacement": [{"boundary": "bottom", "y": 0.0}, {"boundary": "left", "x": 0.0}],
                       "temperature": [{"boundary": "bottom", "value": 20.0, "ramp": False}]}},
         "contact": {"pairs": [{"body1": "punch", "boundary1": "bottom", "body2": "found", "boundary2": "top"}],
                     "friction": {"mu": [0.2, 0.1]}},
         "load": {"increments": 20}}
    for r in run_scene(Scene.from_dict(d, "punch"), progress=False):
        assert r.n_pairs == 301 and (r.status[-1] > 0).all()
        assert abs(r.S_T[-1]).max() <= r.mu * r.P[-1].max() * (1 + 1e-9)


@pytest.mark.parametrize("mu", [1.5, 2.0, 5.0])
def test_example1_at_large_friction_sticks_everywhere(mu):
    """The all-stick state of mu = 1 stays a solution for every larger mu: found."""
    r, = run_scene(load_scene(EXAMPLE1).with_mu(mu), progress=False)
    assert (r.status == 1).all()
    one, = run_scene(load_scene(EXAMPLE1).with_mu(1.0), progress=False)
    assert np.allclose(r.P, one.P, rtol=1e-8, atol=1e-8)


def test_a_free_block_whose_trailing_edge_lifts_solves_every_increment():
    b = {"material": "steel", "free_modes": ["tx", "ty", "rz"],
         "mesh": {"type": "rectangle", "x": [0, 10], "y": [0, 20], "nx": 10, "ny": 8},
         "traction": [{"boundary": "top", "pressure": 10.0, "ramp": False}, {"boundary": "top", "tx": 2.2}]}
    d = {"scene": {"name": "tip"}, "materials": {"steel": STEEL}, "bodies": {"block": b},
         "rigid": {"floor": {"shape": "plane", "point": [0, 0], "normal": [0, 1]}},
         "contact": {"pairs": [{"body1": "block", "boundary1": "bottom", "rigid": "floor"}],
                     "friction": {"mu": 0.3}},
         "load": {"increments": 40}}
    r, = run_scene(Scene.from_dict(d, "tip"), progress=False)
    opened = (r.status == 0).sum(axis=1)
    assert opened[0] == 0 and opened[-1] > 0 and np.all(np.diff(opened) >= 0)
    # tipped a step further it has no equilibrium: said so, naming the body
    d["bodies"]["block"]["traction"][1]["tx"] = 3.0
    with pytest.raises(tc.NoEquilibrium, match="body 'block'"):
        run_scene(Scene.from_dict(d, "tip"), progress=False)


def test_an_overflowing_modulus_says_so():
    with pytest.raises(tc.InputError, match="overflow double precision"):
        run_scene(example1(**{"materials.steel.E": 1e308}), progress=False)


def test_a_contradictory_contact_temperature_names_the_node_and_both_temperatures():
    b = c.Body("plate", c.Mesh.rectangle(0, 10, 0, 10, 4, 4), c.Material(**STEEL))
    b.fix("left", "x")
    b.fix("bottom", "y")
    b.temperature("bottom", 100.0)
    b.temperature("top", 50.0, ramp=False)
    pb = c.Problem([b])
    pb.add_pairs(0, b.mesh.boundary_nodes("top"), None, None, [0.0, 1.0], 0.0, rigid_temperature=0.0)
    with pytest.raises(c.ContactError, match=r"slave node \d+ of body 'plate'.*\(50 degC\).*\(0 degC\)"):
        pb.solve(0.0, 1)


def test_a_problem_shared_between_threads_serialises():
    b = c.Body("plate", c.Mesh.rectangle(0, 10, 0, 10, 8, 7), c.Material(**STEEL))
    b.fix("left", "x")
    b.fix("bottom", "y")
    b.temperature("bottom", 100.0)
    pb = c.Problem([b])
    pb.add_pairs(0, b.mesh.boundary_nodes("top"), None, None, [0.0, 1.0], 0.0, rigid_temperature=0.0)
    out, errors = [], []

    def work():
        try:
            out.append(pb.solve(0.3, 10)["P"][-1].sum())
        except Exception as e:  # pragma: no cover - what the test guards against
            errors.append(e)

    threads = [threading.Thread(target=work) for _ in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors and len(out) == 6 and np.allclose(out, out[0], rtol=0, atol=0)


def test_an_initial_overclosure_is_reported_and_a_large_one_warns(tmp_path):
    """The rigid plane 1 mm into Example 1's plate: solved (an interference is
    legitimate), summary.json says by how much and where, and a warning names the
    pair set; Example 1 as published starts touching (0 mm) without a warning."""
    import json
    import warnings

    sc = example1(**{"rigid.upper.point": [0.0, 9.0]})
    with pytest.warns(UserWarning, match=r"pair set plate.top - upper starts overclosed \(1 mm at pair 0\)"):
        run_scene(sc, out=tmp_path / "a", progress=False, figures=False, fields=False)
    s = json.loads((tmp_path / "a" / "mu_0.3" / "summary.json").read_text())
    o = s["initial_overclosure"]["plate.top - upper"]
    assert o["mm"] == pytest.approx(1.0) and o["interference"] == 0.0
    assert o["strain"] == pytest.approx(1.0 / np.hypot(10.0, 10.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = run_scene(example1(), progress=False)
    assert res[0].extra["initial_overclosure"]["plate.top - upper"]["mm"] == 0.0


def test_summary_names_the_method_and_pieces_of_every_increment(tmp_path):
    import json

    run_scene(example1(), out=tmp_path, progress=False, figures=False, fields=False)
    s = json.loads((tmp_path / "mu_0.3" / "summary.json").read_text())
    assert s["method_used"] == ["lemke"] * s["increments"]
    assert s["sub_increments"] == [1] * s["increments"]
