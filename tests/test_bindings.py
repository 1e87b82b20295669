"""The compiled core through Python: FE checks, typed errors, failure modes."""

from __future__ import annotations

import numpy as np
import pytest

from thermocontact import _core as c

STEEL = dict(E=206e3, nu=0.3, k=0.052, alpha=1.7e-5)


def plate(lx=10.0, nx=8, ny=7):
    b = c.Body("plate", c.Mesh.rectangle(0, lx, 0, 10, nx, ny), c.Material(**STEEL))
    b.fix("left", "x")
    b.fix("bottom", "y")
    return b


def test_free_plate_uniform_temperature_rise():
    m = c.Mesh.rectangle(0, 3, 0, 2, 3, 2)
    b = c.Body("p", m, c.Material(**STEEL))
    b.fix("left", "x")
    b.fix("bottom", "y")
    for name in m.boundary_names:
        b.temperature(name, 60.0)
    # interior nodes too: prescribe every node through a uniform field
    res = b.solve(1.0)
    x = m.coords
    e = (1 + 0.3) * 1.7e-5 * 60.0
    assert np.allclose(res["T"], 60.0, atol=1e-9)
    assert np.allclose(res["u"], e * x, atol=1e-10 * e * 3)
    assert np.abs(res["stress"][:, :3]).max() < 1e-8
    assert np.allclose(res["stress"][:, 3], -206e3 * 1.7e-5 * 60.0, rtol=1e-9)


@pytest.mark.parametrize("kw,cls", [
    (dict(E=0.0), c.MaterialError), (dict(nu=0.5), c.MaterialError), (dict(k=-1.0), c.MaterialError),
    (dict(alpha=float("nan")), c.MaterialError),
])
def test_bad_material(kw, cls):
    with pytest.raises(cls):
        c.Material(**{**STEEL, **kw})


def test_floating_body_names_body_and_mode():
    b = c.Body("block", c.Mesh.rectangle(0, 1, 0, 1, 2, 2), c.Material(**STEEL))
    b.fix("left", "x")
    with pytest.raises(c.RigidBodyError, match=r"body 'block'.*\(ty\)"):
        b.solve()
    b.free_modes(["tx"])
    with pytest.raises(c.RigidBodyError, match="'tx' is declared free"):
        b.solve()


def test_inverted_and_bad_meshes():
    xy = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])
    with pytest.raises(c.MeshError, match="out of range"):
        c.Mesh(xy, np.array([[0, 1, 2, 9]]))
    with pytest.raises(c.MeshError, match="zero area"):
        c.Mesh(np.array([[0, 0], [1, 0], [2, 0], [3, 0.0]]), np.array([[0, 1, 2, 3]]))
    with pytest.raises(c.BoundaryError, match="unknown boundary 'tpo'"):
        plate().fix("tpo", "x")
    with pytest.raises(c.InputError, match="non-finite"):
        c.Mesh(np.array([[0, 0], [1, 0], [1, np.inf], [0, 1.0]]), np.array([[0, 1, 2, 3]]))


def rigid_top(b, pb, gap=0.0, temperature=0.0):
    top = b.mesh.boundary_nodes("top")
    pb.add_pairs(0, top, None, None, np.tile([0.0, 1.0], (len(top), 1)), np.full(len(top), gap),
                 rigid_temperature=temperature)
    return top


def heated_plate(**kw):
    """Example 1: the plate heated from below against a rigid body at 0 degC."""
    b = plate(**kw)
    b.temperature("bottom", 100.0)
    pb = c.Problem([b])
    rigid_top(b, pb)
    return pb


def test_pivot_limit_is_a_typed_error_naming_the_increment():
    pb = heated_plate()
    with pytest.raises(c.PivotLimit, match="increment 1"):
        pb.solve(0.3, 10, {"max_pivots": 2, "fallback": False})


def test_ray_termination_names_the_pairs():
    # the top is held in y and starts 0.01 mm inside the rigid body: no solution
    b = plate()
    b.fix("top", "y")
    pb = c.Problem([b])
    rigid_top(b, pb, gap=-0.01, temperature=None)
    with pytest.raises(c.LcpRayTermination, match=r"increment 1.*pairs involved"):
        pb.solve(0.0, 1)


def test_no_equilibrium_when_tangential_load_exceeds_friction():
    m = c.Mesh.rectangle(0, 4, 0, 2, 4, 2)
    b = c.Body("slider", m, c.Material(**STEEL))
    b.free_modes(["tx", "ty", "rz"])
    b.traction("top", 3.0, -10.0)        # |tx| / |ty| = 0.3 > mu = 0.2
    pb = c.Problem([b])
    bot = m.boundary_nodes("bottom")
    pb.add_pairs(0, bot, None, None, np.tile([0.0, -1.0], (len(bot), 1)), np.zeros(len(bot)))
    with pytest.raises(c.NoEquilibrium, match=r"increment 1: no equilibrium exists for body 'slider'"):
        pb.solve(0.2, 2)
    ok = pb.solve(0.5, 2)
    assert np.isclose(ok["P"][-1].sum(), 40.0, rtol=1e-8)
    assert np.isclose(ok["S_T"][-1].sum(), -12.0, rtol=1e-8)


def test_unknown_option_and_bad_increments():
    pb = heated_plate()
    with pytest.raises(c.InputError, match="unknown solver option 'max_pivot'"):
        pb.solve(0.1, 10, {"max_pivot": 3})
    with pytest.raises(c.InputError, match="increments"):
        pb.solve(0.1, 0)
    with pytest.raises(c.InputError, match="mu"):
        pb.solve(-0.1, 10)


def test_memory_limit_rejected_before_allocating():
    b = plate(nx=40)
    pb = c.Problem([b], memory_limit_mb=0.5)
    rigid_top(b, pb)
    with pytest.raises(c.MemoryLimitError, match="memory limit"):
        pb.setup()


def test_add_pairs_accepts_array_likes_and_broadcasts():
    b = plate()
    b.temperature("bottom", 100.0)
    pb = c.Problem([b])
    top = b.mesh.boundary_nodes("top")
    pb.add_pairs(0, list(top), None, None, [0, 1], 0, rigid_temperature=0.0)  # lists, ints, one normal
    ref = heated_plate()
    assert np.allclose(pb.solve(0.3, 10)["P"], ref.solve(0.3, 10)["P"], rtol=1e-12, atol=1e-9)
    with pytest.raises(c.ContactError, match="nodes1 must hold integer node indices"):
        pb.add_pairs(0, [1.5], None, None, [0, 1], 0)
    with pytest.raises(c.ContactError, match="normals cannot be broadcast"):
        pb.add_pairs(0, [1], None, None, [[0, 1, 2]], 0)
