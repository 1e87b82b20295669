"""End-to-end checks of the reference scenes against shared/scenes.md (need the real core)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import SCENES
import thermocontact as tc
from thermocontact import load_scene, run_scene


E, NU, ALPHA = 206000.0, 0.3, 1.7e-5


def test_example1_long_full_contact_limit():
    (r,) = run_scene(SCENES / "example1_long.toml", progress=False)
    p0 = r.pressure[-1][np.argmin(np.abs(r.pair_x))]
    assert p0 == pytest.approx(E * ALPHA * 50.0 / (1 - NU), rel=0.02)  # 250.14 MPa


def test_example1_paper_observations():
    rs = {r.mu_label: r for r in run_scene(SCENES / "example1.toml", progress=False)}
    assert set(rs) == {"0", "0.1", "0.3"}
    for r in rs.values():
        closed = r.status[-1] > 0
        # the rigid body is at 0 degC and conducts perfectly where closed
        np.testing.assert_allclose(r.T1[-1][closed], 0.0, atol=1e-6)
        assert np.all(r.thermal_violations == 0)
    assert rs["0.1"].stick_extent() == 0.0          # all slide except the origin
    assert (rs["0.3"].stick_extent() or 0.0) > 0.0  # a stick zone near the origin


def test_example2_first_contact_at_increment_8():
    rs = run_scene(SCENES / "example2.toml", progress=False)
    for r in rs:
        assert r.first_contact_increment == 8
        assert np.all(r.status[:7] == 0) and np.all(r.Q[:7] == 0.0)
        assert r.total_normal_force[-1] > 0
        assert np.all(r.thermal_violations == 0)


def test_hertz():
    (r,) = run_scene(SCENES / "hertz.toml", progress=False)
    P = 400.0
    Es = E / (1 - NU ** 2)
    a = math.sqrt(4 * P * 100.0 / (math.pi * Es))
    p0 = 2 * P / (math.pi * a)
    assert r.total_normal_force[-1] == pytest.approx(200.0, rel=1e-6)  # q * 20 on the half model
    closed = r.pair_x[r.status[-1] > 0]
    assert closed.max() == pytest.approx(a, rel=0.07)
    assert r.peak_pressure == pytest.approx(p0, rel=0.07)
    assert r.peak_pressure_x == pytest.approx(0.0, abs=0.05)


def test_check_builds_every_scene():
    from thermocontact.build import build_problem

    for name in ("example1", "example1_long", "example2", "hertz"):
        b = build_problem(load_scene(SCENES / f"{name}.toml"))
        assert b.problem.n_pairs == b.n_pairs > 0


def test_free_mode_with_thermal_rigid_contact():
    """A block held only by its contact (free ty), pressed by 5 MPa and heated on top,
    on a rigid floor held at 0 degC. Heat flows out of the block into the rigid
    conductor: no contact status is consistent with its own thermal field
    (tests/test_thermal_existence.py enumerates them on coarser meshes), so the
    solve must stop with a typed error rather than return a state; with 21
    conducting pairs the core does not enumerate them and says so."""
    from thermocontact.scene import Scene

    scene = Scene.from_dict({
        "scene": {"name": "heated_block"},
        "materials": {"steel": {"E": E, "nu": NU, "k": 0.052, "alpha": ALPHA}},
        "bodies": {"block": {
            "material": "steel", "free_modes": ["ty"],
            "mesh": {"type": "rectangle", "x": [0.0, 10.0], "y": [0.0, 5.0], "nx": 10, "ny": 5},
            "displacement": [{"boundary": "left", "x": 0.0}],
            "traction": [{"boundary": "top", "pressure": 5.0}],
            "temperature": [{"boundary": "top", "value": 100.0}]}},
        "rigid": {"floor": {"shape": "plane", "point": [0.0, 0.0], "normal": [0.0, 1.0],
                            "temperature": 0.0}},
        "contact": {"pairs": [{"body1": "block", "boundary1": "bottom", "rigid": "floor"}]},
        "load": {"increments": 1},
    })
    with pytest.raises(tc.CyclingError, match="increment 1.*unproven: 21 conducting pairs"):
        run_scene(scene, progress=False)


def test_examples_folder_holds_the_packaged_scenes():
    """examples/ holds real copies of the scenes the package ships (python/thermocontact/scenes,
    which the wheel includes): byte for byte the same, so either can be edited and this test
    says when the other was forgotten."""
    examples = SCENES.parents[2] / "examples"
    packaged = sorted(p.name for p in SCENES.glob("*.toml"))
    assert packaged, SCENES
    for name in packaged:
        mine = examples / name
        assert mine.is_file() and not mine.is_symlink(), f"examples/{name} must be a real file"
        assert mine.read_bytes() == (SCENES / name).read_bytes(), \
            f"examples/{name} differs from python/thermocontact/scenes/{name}: copy one onto the other"
