"""A body heated only through its contacts (no prescribed temperature, no
convection): its temperature level is fixed by the pairs, not refused at
set-up (docs/formulation.md §9.1). examples/two_slabs.toml with the steel's top
temperature replaced by a heat flux: the heat crosses the interface in full
and the temperatures are those of two slabs in series."""
from __future__ import annotations

import copy
import tomllib

import numpy as np
import pytest

from conftest import SCENES
from thermocontact import NoEquilibrium, build_problem, checks, run_scene
from thermocontact.output import summary as summary_of
from thermocontact.scene import Scene

FLUX, WIDTH, K1, K2 = 0.1, 10.0, 0.052, 0.237


def heated_through_contact(law: dict | None = None, press: float = -0.02, gap: float = 0.0) -> dict:
    d = tomllib.loads((SCENES / "two_slabs.toml").read_text())
    d = copy.deepcopy(d)
    d["materials"]["steel"]["alpha"] = 1.7e-5       # the level's expansion counts
    d["materials"]["aluminium"]["alpha"] = 2.3e-5
    steel = d["bodies"]["steel"]
    del steel["temperature"]
    steel["heat_flux"] = [{"boundary": "top", "q": FLUX, "ramp": True}]
    steel["displacement"][1]["y"] = press
    pair = d["contact"]["pairs"][0]
    if law is None:
        pair.pop("thermal", None)                   # perfect contact
    else:
        pair["thermal"] = law
    if gap:
        pair["gap"] = gap
    d["load"]["increments"] = 2
    d["output"] = {"fields": False, "figures": False}
    return d


def exact(y: np.ndarray, h: float | None = None, upper: bool = True) -> np.ndarray:
    """T(y) of the 1-D series: slope q/k in each block, the jump q/h at y = 10
    (the steel, `upper`, is the hot side)."""
    jump = 0.0 if h is None else FLUX / h
    if not upper:
        return FLUX * y / K2
    return FLUX * 10.0 / K2 + jump + FLUX * (y - 10.0) / K1


@pytest.mark.parametrize("h", [None, 0.01])
def test_a_body_heated_through_its_contact_is_solved_and_checked(h):
    law = None if h is None else {"law": "conductance", "h": h}
    sc = Scene.from_dict(heated_through_contact(law), "heated")
    (r,) = run_scene(sc, progress=False)
    assert (r.status[-1] > 0).all()
    assert r.Q[-1].sum() == pytest.approx(FLUX * WIDTH, rel=1e-10)
    assert r.Q[0].sum() == pytest.approx(FLUX * WIDTH / 2, rel=1e-10)
    if h is None:
        np.testing.assert_allclose(r.T1[-1], r.T2[-1], rtol=0, atol=1e-10 * exact(np.array(20.0)))
    else:
        np.testing.assert_allclose(r.T1[-1] - r.T2[-1], FLUX / h, rtol=1e-8)
    for b in r.bodies:
        y = r.meshes[b.name].coords[:, 1]
        np.testing.assert_allclose(b.T[-1], exact(y, h, b.name == "steel"), rtol=0,
                                   atol=1e-8 * exact(np.array(20.0), h))
    built = build_problem(sc)
    assert checks.violations(r, built) == []
    # the level: the steel's temperature at its support node, in the summary too
    assert r.extra["thermal_mode_bodies"] == ["steel"]
    node = r.extra["thermal_mode_nodes"][0]
    steel = r.body("steel")
    np.testing.assert_allclose(r.extra["thermal_modes"][:, 0], steel.T[:, node], rtol=0, atol=1e-12)
    y = r.meshes["steel"].coords[node, 1]
    assert r.extra["thermal_modes"][-1, 0] == pytest.approx(exact(np.array(y), h), rel=1e-8)
    modes = summary_of(r)["thermal_modes"]
    assert modes["steel"]["node"] == node
    assert modes["steel"]["level"] == pytest.approx(list(steel.T[:, node]), rel=1e-12)


def test_a_body_heated_across_a_gap_its_expansion_closes_is_not_called_trapped():
    """Its top held, the heated steel would grow downward onto the aluminium (a
    Barber-type scene with perfect contact): whatever the chain concludes, it
    does not claim the heat has nowhere to go."""
    sc = Scene.from_dict(heated_through_contact(press=0.0, gap=0.1), "gap")
    try:
        (r,) = run_scene(sc, progress=False)
    except NoEquilibrium:
        pytest.fail("expansion can close the gap: not a trapped heat")
    except Exception:
        return
    assert r.Q[-1].sum() == pytest.approx(FLUX * WIDTH, rel=1e-9)
    assert checks.violations(r, build_problem(sc)) == []


@pytest.mark.parametrize("gap", [0.01, 0.1, 0.3])
def test_a_body_its_expansion_presses_on_with_a_pressure_dependent_law(gap):
    """Its top held, the heated steel hangs above the aluminium by `gap`: at first no
    pair conducts, so it warms until its expansion closes the gap and presses hard
    enough that h(p) = h0 p/p0 carries its heat away. The steady state exists (the
    law vanishes continuously at p = 0); the chain finds it: all the heat crosses,
    the law holds at every pair, every invariant of thermocontact.checks, and the
    level rises with the gap it has to close (about gap / (alpha H) of uniform rise)."""
    h0 = 0.01
    law = {"law": "conductance", "h0": h0, "p0": 1.0, "m": 1.0}
    sc = Scene.from_dict(heated_through_contact(law, press=0.0, gap=gap), "gap")
    (r,) = run_scene(sc, progress=False)
    for k in range(r.increments):
        assert r.Q[k].sum() == pytest.approx(FLUX * WIDTH * (k + 1) / r.increments, rel=1e-9)
    closed = r.status[-1] > 0
    assert closed.any()
    h = h0 * np.maximum(r.P[-1], 0.0) / r.area
    np.testing.assert_allclose(r.Q[-1], np.where(closed, h, 0.0) * r.area * (r.T1[-1] - r.T2[-1]),
                               rtol=0, atol=1e-8 * np.abs(r.Q[-1]).max())
    assert checks.violations(r, build_problem(sc)) == []
    # the steel's mean rise above the aluminium closes the gap by plane-strain
    # expansion, (1 + nu) alpha H per degree (less what the pressure and the
    # aluminium's own expansion take: 0.79 of it at 0.01 mm, 0.97 at 0.1 and 0.3)
    rise = r.body("steel").T[-1].mean() - r.body("aluminium").T[-1].max()
    assert 0.7 < rise / (gap / (1.3 * 1.7e-5 * 10.0)) < 1.05


def test_a_body_heated_through_open_pairs_names_it():
    d = heated_through_contact(press=0.0, gap=0.1)
    d["materials"]["steel"]["alpha"] = 0.0          # no expansion can close the gap
    sc = Scene.from_dict(d, "trapped")
    with pytest.raises(NoEquilibrium, match="body 'steel'.*nowhere to go"):
        run_scene(sc, progress=False)


def test_a_scene_without_thermal_modes_reports_none():
    d = tomllib.loads((SCENES / "two_slabs.toml").read_text())
    d["output"] = {"fields": False, "figures": False}
    (r,) = run_scene(Scene.from_dict(d, "slabs"), progress=False)
    assert r.extra["thermal_mode_bodies"] == [] and r.extra["thermal_modes"].shape == (r.increments, 0)
    assert summary_of(r)["thermal_modes"] == {}
