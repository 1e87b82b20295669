"""The shared scene catalogue (thermocontact.catalogue): its scenes are what
shared/scenes.md and the tests that use them say."""

from __future__ import annotations

import numpy as np
import pytest

from thermocontact import Scene, catalogue
from thermocontact.build import build_problem


@pytest.mark.parametrize("name, r, element", [("example1", 1, "Q8"), ("example1", 2, "Q4"),
                                              ("example2", 2, "Q8")])
def test_example_dict_is_the_refined_example(name, r, element):
    a = catalogue.example(name, r, element)
    b = Scene.from_dict(catalogue.example_dict(name, r, element), name)
    assert a.bodies == b.bodies and a.contact.pairs == b.contact.pairs
    f = 1 if element == "Q8" else 2
    for body, (nx, ny) in catalogue.PAPER_MESHES[name].items():
        m = a.body(body).mesh
        assert (m.nx, m.ny, m.element) == (nx * r * f, ny * r * f, element)


def test_refined_q4_keeps_the_q8_pairs():
    q8 = build_problem(catalogue.example("example1", 2, "Q8"))
    q4 = build_problem(catalogue.example("example1", 2, "Q4"))
    assert q8.n_pairs == q4.n_pairs == 33


def test_barber_block_numbers():
    sc = Scene.from_dict(catalogue.barber_block(4), "barber")
    (b,) = sc.bodies
    assert (b.mesh.x, b.mesh.y, b.mesh.nx, b.mesh.ny) == ((0.0, 10.0), (0.0, 5.0), 4, 2)
    assert b.free_modes == ("ty",) and b.traction[0].pressure == 5.0
    assert b.temperature[0].value == 100.0 and sc.rigid["floor"].temperature == 0.0
    assert sc.materials["steel"].E == 206000.0


def test_barber_block_closed_nodes_are_held_at_the_floor_temperature():
    pb = catalogue.barber_block_problem(2, thermal_floor=False, closed=(0, 4))
    r = pb.solve(0.0, 1)
    assert np.allclose(r["T1"][-1][[0, 4]], 0.0) and np.all(r["T1"][-1][1:4] > 0.0)
