"""Body formulations and the stress-free temperature through the bindings:
keywords, read-only properties, the named errors, and two analytic checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from thermocontact import _core as c

STEEL = dict(E=206e3, nu=0.3, k=0.052, alpha=1.7e-5)


def test_defaults_are_todays_plane_strain():
    b = c.Body("p", c.Mesh.rectangle(0, 1, 0, 1, 1, 1), c.Material(**STEEL))
    assert (b.formulation, b.thickness, b.t_ref) == ("plane_strain", None, 0.0)
    with pytest.raises(AttributeError):
        b.formulation = "axisymmetric"


def test_plane_stress_reaction_is_a_total_over_the_thickness():
    b = c.Body("bar", c.Mesh.rectangle(0, 4, 0, 1.5, 4, 2), c.Material(**STEEL),
               formulation="plane_stress", thickness=2.5)
    assert (b.formulation, b.thickness) == ("plane_stress", 2.5)
    b.fix("left", "x")
    b.fix("bottom", "y")
    b.traction("right", 12.0, 0.0)
    res = b.solve(1.0)
    assert res["reaction"][0] == pytest.approx(-12.0 * 1.5 * 2.5, rel=1e-12)
    assert np.abs(res["stress"][:, 3]).max() == 0.0  # s_out = 0 in plane stress


def test_axisymmetric_free_cylinder_and_t_ref():
    m = c.Mesh.rectangle(0, 3, 0, 5, 3, 3)
    b = c.Body("cyl", m, c.Material(**STEEL), formulation="axisymmetric", t_ref=20.0)
    assert (b.formulation, b.thickness, b.t_ref) == ("axisymmetric", None, 20.0)
    b.fix_nodes([0], "y")
    b.temperature_nodes(np.arange(m.n_nodes), 80.0)
    res = b.solve(1.0)
    e = 1.7e-5 * (80.0 - 20.0)
    assert np.allclose(res["u"], e * m.coords, rtol=0, atol=1e-10 * e * 5)
    assert np.abs(res["stress"]).max() < 1e-10 * 206e3 * e  # hoop stress s_out too, axis nodes included


def test_axisymmetric_tension_reaction_is_a_total_over_the_circumference():
    b = c.Body("cyl", c.Mesh.rectangle(0, 3, 0, 4, 3, 3), c.Material(**STEEL), formulation="axisymmetric")
    b.fix("bottom", "y")
    b.traction("top", 0.0, 30.0)
    res = b.solve(1.0)
    assert res["reaction"][1] == pytest.approx(-30.0 * math.pi * 9.0, rel=1e-12)


@pytest.mark.parametrize("kw,cls,words", [
    (dict(formulation="plane_stress"), c.InputError, ["body 'b'", "needs a thickness"]),
    (dict(formulation="plane_stress", thickness=0.0), c.InputError, ["body 'b'", "thickness = 0"]),
    (dict(formulation="plane_stress", thickness=-1.0), c.InputError, ["body 'b'", "thickness = -1"]),
    (dict(formulation="plane_strain", thickness=1.0), c.InputError, ["body 'b'", "only for 'plane_stress'"]),
    (dict(formulation="shell"), c.InputError, ["body 'b'", "unknown formulation 'shell'"]),
    (dict(formulation="axisymmetric"), c.MeshError, ["body 'b'", "node 0 has r = -1"]),
    (dict(t_ref=float("nan")), c.InputError, ["body 'b'", "t_ref"]),
])
def test_bad_formulations_are_named(kw, cls, words):
    with pytest.raises(cls) as e:
        c.Body("b", c.Mesh.rectangle(-1, 1, 0, 1, 2, 1), c.Material(**STEEL), **kw)
    assert all(w in str(e.value) for w in words), str(e.value)


def test_formulation_is_keyword_only():
    with pytest.raises(TypeError):
        c.Body("b", c.Mesh.rectangle(0, 1, 0, 1, 1, 1), c.Material(**STEEL), None, "plane_stress")
