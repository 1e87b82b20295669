"""Thermal contact laws per pair set (``[contact.pairs.thermal]``,
docs/scene_format.md): the packaged examples two_slabs and barber_conductance,
the laws' relations pair by pair, and the errors of bad input."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from conftest import ROOT, SCENES
from history_run import solve
from thermocontact import (ConductanceDivergence, CyclingError, Results, SceneError, ThermocontactError, build_problem, checks,
                           load_scene, run_scene)
from thermocontact.scene import Scene

L1, K1, L2, K2, H = 10.0, 0.052, 10.0, 0.237, 0.01


def test_two_slabs_series_resistance():
    """Constant conductance: Q = 10 * 100 / (L1/k1 + 1/h + L2/k2) W/mm through the
    10 mm contact, and a jump q/h at every pair."""
    (r,) = run_scene(SCENES / "two_slabs.toml", progress=False)
    q = 100.0 / (L1 / K1 + 1.0 / H + L2 / K2)
    assert 10.0 * q == pytest.approx(2.9895, abs=5e-5)
    assert (r.status[-1] > 0).all()
    assert r.Q[-1].sum() == pytest.approx(10.0 * q, rel=1e-8)
    np.testing.assert_allclose(r.T1[-1] - r.T2[-1], q / H, rtol=1e-8)
    assert q / H == pytest.approx(29.90, abs=5e-3)
    np.testing.assert_allclose(r.conductance[-1], H, rtol=0, atol=0)
    np.testing.assert_allclose(r.Q[-1], H * r.area * (r.T1[-1] - r.T2[-1]), rtol=1e-10)
    built = build_problem(load_scene(SCENES / "two_slabs.toml"))
    assert checks.violations(r, built) == []      # T1 != T2 is the law, not a violation


def h_of(p):
    return 0.01 * (np.maximum(p, 0.0) / 5.0) ** 1.0


def test_barber_conductance_every_mu_solves():
    """A conductance vanishing with the pressure gives the Barber block a steady
    state for every friction coefficient, with Q = h(p) A (T1 - T2) at each pair
    (p = P/A, the pair's normal force over its tributary area, as the core evaluates
    the law; the ``pressure`` column is the consistent edge pressure)."""
    sc = load_scene(SCENES / "barber_conductance.toml")
    assert sc.contact.friction.mu == (0.0, 0.5, 1.0, 1.5)
    assert sc.solver.options()["thermal_tol"] == 1e-10
    assert sc.solver.options()["max_thermal_iterations"] == 200
    rs = run_scene(sc, progress=False)
    assert [r.mu_label for r in rs] == ["0", "0.5", "1", "1.5"]
    for r in rs:
        A = r.area
        closed = r.status[-1] > 0
        assert closed.any()
        h = r.conductance[-1]
        p = r.P[-1] / A
        np.testing.assert_allclose(h[closed], h_of(p[closed]), rtol=1e-9)
        expect = np.where(closed, h_of(p), 0.0) * A * (r.T1[-1] - r.T2[-1])
        qscale = np.abs(r.Q[-1]).max()
        np.testing.assert_allclose(r.Q[-1], expect, rtol=0, atol=1e-8 * qscale)
        assert r.Q[-1].sum() > 0.0                 # heat leaves the block into the floor


def test_barber_conductance_state_is_verified_where_perfect_contact_has_none():
    """docs/stability.md section 7: for each mu in {0, 0.5, 1, 1.5} the power law gives a
    state that meets every contact invariant (thermocontact.checks; an open pair may keep
    a heat flow of the outer iteration's tolerance, thermal_tol = 1e-10, instead of an
    exact 0), solved by the chosen method itself at the user's increment; the same block
    with perfect contact has none, and the enumeration proves it."""
    sc = load_scene(SCENES / "barber_conductance.toml")
    built = build_problem(sc)
    perfect = build_problem(sc.with_values({"contact.pairs[0].thermal": {"law": "perfect"}})).problem
    opts = sc.solver.options()
    for mu in sc.contact.friction.mu:
        d = built.problem.solve(mu, 1, opts)
        assert d["method_used"] == ["lemke"] and d["sub_increments"].tolist() == [1]
        assert 1 < d["iterations"][0] < opts["max_thermal_iterations"]
        assert d["thermal_change"][0] <= opts["thermal_tol"]
        r = Results(d, sc.name, {})
        bad = [v for v in checks.violations(r, built) if "open pairs" not in v or "carry load or heat" not in v]
        assert bad == [], bad
        open_ = r.status[-1] == 0
        assert np.all(r.P[-1][open_] == 0.0) and np.all(r.S_T[-1][open_] == 0.0)
        assert np.abs(r.Q[-1][open_]).max(initial=0.0) <= 10 * opts["thermal_tol"] * np.abs(r.Q[-1]).max()
        with pytest.raises(CyclingError, match=r"proven: none of the .*\(Barber's paradox\)"):
            perfect.solve(mu, 1)


def test_enumeration_with_a_pressure_dependent_law_finds_the_outer_iterations_state():
    """The enumeration searches the statuses with a pressure-dependent law too: each
    assignment's equations solved by Newton's method on Q = h(p) A (T1 - T2). On the
    Barber block without friction (9 pairs, 512 assignments) it finds the state of the
    outer iteration (which is unique there: docs/stability.md section 7)."""
    sc = load_scene(SCENES / "barber_conductance.toml")
    built = build_problem(sc)
    opts = sc.solver.options()
    ref = built.problem.solve(0.0, 1, opts)
    d = built.problem.solve(0.0, 1, {**opts, "method": "enumeration", "fallback": False})
    assert d["method_used"] == ["enumeration"]
    np.testing.assert_array_equal(d["status"], ref["status"])
    for k in ("P", "Q", "T1"):
        np.testing.assert_allclose(d[k], ref[k], rtol=0, atol=1e-8 * np.abs(ref[k]).max())
    r = Results(d, sc.name, {})
    assert checks.violations(r, built) == []


def _soak_817() -> dict:
    """benchmarks/soak.py seed 817 with h = h0 (p/p0): a 1-element-wide Q4 column
    (E 7191.5, k 0.0118) with its top at 109.58 degC (ramped) and under 0.288 MPa,
    free in y, on a Q8 slab held at 148.75 degC below: heat flows up into the
    column, whose bottom's expansion lifts it off one corner (3 pairs, mu 0.338)."""
    return {
        "scene": {"name": "soak-817"},
        "materials": {"m1": {"E": 7191.5, "nu": 0.143, "k": 0.0118, "alpha": 2.31e-05},
                      "m2": {"E": 94043.9, "nu": 0.35, "k": 0.0162, "alpha": 1.52e-05}},
        "bodies": {
            "upper": {"material": "m1",
                      "mesh": {"type": "rectangle", "x": [1.256, 21.20705240701049],
                               "y": [0.037450480572677414, 11.2879485139947], "nx": 1, "ny": 7,
                               "element": "Q4"},
                      "traction": [{"boundary": "top", "pressure": 0.28771561044817967}],
                      "free_modes": ["ty"], "displacement": [{"boundary": "left", "x": 0.0}],
                      "temperature": [{"boundary": "top", "value": 109.58}]},
            "lower": {"material": "m2",
                      "mesh": {"type": "rectangle", "x": [1.256, 41.15810481402098],
                               "y": [-3.1421565369274966, 0.0], "nx": 2, "ny": 4, "element": "Q8"},
                      "displacement": [{"boundary": "bottom", "x": 0.0, "y": 0.0}],
                      "temperature": [{"boundary": "bottom", "value": 148.75, "ramp": False}]}},
        "contact": {"pairs": [{"body1": "upper", "boundary1": "bottom", "body2": "lower", "boundary2": "top",
                               "thermal": {"h0": 0.00105, "p0": 1.0, "m": 1.0}}],
                    "friction": {"mu": 0.338}},
        "load": {"increments": 4},
        "output": {"fields": False, "figures": False},
    }


def test_a_barber_scene_the_iterations_miss_is_found_by_the_status_search():
    """The soak's last Barber case (perfect contact: proven to have no state) that the
    conductance law did not rescue: the outer iteration and the active-set method both
    stop at increment 1; the chain's last resort, the status search with Newton per
    assignment, finds a state, and it meets every invariant."""
    sc = Scene.from_dict(_soak_817(), "soak-817")
    built = build_problem(sc)
    opts = sc.solver.options()
    for method in ("lemke", "active_set"):
        with pytest.raises(ThermocontactError):
            built.problem.solve(0.338, 4, {**opts, "method": method, "fallback": False})
    (r,) = run_scene(sc, progress=False)
    assert r.extra["method_used"][0] == "enumeration"
    assert (r.status[-1] > 0).any() and (r.status[-1] == 0).any()
    assert checks.violations(r, built, scene=sc) == []
    A = r.area
    closed = r.status[-1] > 0
    h = 0.00105 * np.maximum(r.P[-1], 0.0) / A
    np.testing.assert_allclose(r.Q[-1], np.where(closed, h, 0.0) * A * (r.T1[-1] - r.T2[-1]),
                               rtol=0, atol=1e-8 * np.abs(r.Q[-1]).max())
    # the slave side (body 1 of the pairs) is the finer slab: the heat flows from it up
    assert (r.Q[-1] >= 0.0).all() and r.Q[-1].sum() > 0.0


def test_cut_back_increments_reach_the_finer_paths_state():
    """docs/stability.md section 8: the conductance block with h0 = 1 at mu = 1 in 10
    increments. The outer iteration alone (fallback = false) gives up at the first increment;
    the default chain solves it in pieces (sub_increments > 1), reports them at the user's
    increments, and the state satisfies the law at every pair."""
    sc = load_scene(SCENES / "barber_conductance.toml")
    sc = sc.with_values({"contact.pairs[0].thermal.h0": 1.0})
    pb = build_problem(sc).problem
    opts = sc.solver.options()
    with pytest.raises(ConductanceDivergence) as e:
        pb.solve(1.0, 10, {**opts, "fallback": False})
    k = e.value.increment
    d = pb.solve(1.0, 10, opts)
    assert len(d["method_used"]) == 10 and d["load_factor"].tolist() == [i / 10 for i in range(1, 11)]
    sub = d["sub_increments"]
    assert sub[: k - 1].tolist() == [1] * (k - 1) and sub.max() > 1
    A = d["area"]
    closed = d["status"][-1] > 0
    h = 1.0 * (np.maximum(d["P"][-1], 0.0) / A) / 5.0
    expect = np.where(closed, h, 0.0) * A * (d["T1"][-1] - d["T2"][-1])
    np.testing.assert_allclose(d["Q"][-1], expect, rtol=0, atol=1e-8 * np.abs(d["Q"][-1]).max())


def _slabs(**thermal):
    d = load_scene(SCENES / "two_slabs.toml").raw
    d = copy.deepcopy(d)
    d["contact"]["pairs"][0]["thermal"] = thermal
    return d


def test_table_law_equals_the_power_law_it_tabulates():
    """h = h0 p/p0 as a power law and as a (p, h) table give the same state."""
    power = Scene.from_dict(_slabs(h0=0.01, p0=50.0, m=1.0))
    table = Scene.from_dict(_slabs(table=[[0.0, 0.0], [1000.0, 0.2]]))
    assert power.contact.pairs[0].thermal.law == "conductance"   # law inferred from its keys
    assert power.contact.pairs[0].thermal.nonlinear
    _, (a,) = solve(power)
    _, (b,) = solve(table)
    np.testing.assert_allclose(b.Q, a.Q, rtol=1e-8)
    np.testing.assert_allclose(b.T1, a.T1, rtol=1e-8)
    h = 0.01 * (a.P[-1] / a.area) / 50.0
    np.testing.assert_allclose(a.Q[-1], h * a.area * (a.T1[-1] - a.T2[-1]), rtol=1e-8)


def test_insulated_law():
    _, (r,) = solve(Scene.from_dict(_slabs(law="insulated")))
    assert (r.status[-1] > 0).all() and np.all(r.Q == 0.0)
    np.testing.assert_allclose(r.T2[-1], 0.0, atol=1e-9)   # the aluminium stays at its 0 degC
    np.testing.assert_allclose(r.T1[-1], 100.0, rtol=1e-9)


def test_gap_conductance_across_an_open_gap():
    """The slabs 0.002 mm apart, not pushed: every pair open, Q = k_gas/(g + g0) A (T1 - T2)."""
    d = _slabs(h=0.01, gap={"k_gas": 2.6e-5, "g0": 1e-3})
    d["bodies"]["steel"]["displacement"][1]["y"] = 0.0
    d["contact"]["pairs"][0]["gap"] = 0.002
    _, (r,) = solve(Scene.from_dict(d))
    assert (r.status[-1] == 0).all()
    hg = 2.6e-5 / (r.gap[-1] + 1e-3)
    np.testing.assert_allclose(r.Q[-1], hg * r.area * (r.T1[-1] - r.T2[-1]), rtol=1e-8)
    # in series with the slabs: q = 100 / (L1/k1 + 1/h_g + L2/k2)
    q = 100.0 / (L1 / K1 + (0.002 + 1e-3) / 2.6e-5 + L2 / K2)
    assert r.Q[-1].sum() == pytest.approx(10.0 * q, rel=1e-8)
    d["contact"]["pairs"][0]["thermal"]["gap"] = {"table": [[0.0, 2.6e-5 / 1e-3], [0.01, 2.6e-5 / 0.011]]}
    _, (t,) = solve(Scene.from_dict(d))
    assert (t.Q[-1] > 0).all()


def test_thermal_law_reaches_add_pairs():
    b = build_problem(Scene.from_dict(_slabs(h0=0.01, p0=5.0, m=0.5, gap={"h": 1e-4})))
    assert b.scene.contact.pairs[0].thermal.core() == {
        "law": "conductance", "h0": 0.01, "p0": 5.0, "m": 0.5, "gap": {"h": 1e-4}}


BASE = _slabs(h=0.01)


def _with(key, value, where=("contact", "pairs", 0, "thermal")):
    def f(d):
        cur = d
        for k in where:
            cur = cur[k]
        if value is None:
            del cur[key]
        else:
            cur[key] = value
        return d
    return f


def _thermal(t):
    def f(d):
        d["contact"]["pairs"][0]["thermal"] = t
        return d
    return f


def _penalty(d):
    d["contact"]["pairs"][0]["thermal"] = {"h0": 0.01, "p0": 5.0, "m": 1.0}
    d["solver"] = {"method": "penalty"}
    return d


def _adiabatic_rigid(d):
    d = load_scene(SCENES / "barber_conductance.toml").raw
    d = copy.deepcopy(d)
    del d["rigid"]["floor"]["temperature"]
    return d


T = "contact.pairs[0].thermal"
BAD = [
    (_thermal({"law": "radiation"}), f"{T}.law", "perfect, insulated, conductance"),
    (_thermal({"law": "perfect", "h": 0.01}), f"{T}.h", "not allowed with law = 'perfect'"),
    (_thermal({"law": "insulated", "gap": {"h": 1.0}}), f"{T}.gap", "not allowed"),
    (_thermal({"law": "conductance"}), T, "give one conductance"),
    (_thermal({"h": 0.01, "table": [[0, 1]]}), T, "give one conductance"),
    (_thermal({"h": 0.0}), f"{T}.h", "> 0"),
    (_thermal({"h": -1.0}), f"{T}.h", "> 0"),
    (_thermal({"h": 0.01, "m": 1.0}), f"{T}.m", "power law"),
    (_thermal({"h0": 0.01, "p0": 5.0}), f"{T}.m", "missing"),
    (_thermal({"h0": 0.01, "p0": 0.0, "m": 1.0}), f"{T}.p0", "> 0"),
    (_thermal({"table": []}), f"{T}.table", "non-empty"),
    (_thermal({"table": [[0.0, 0.1], [0.0, 0.2]]}), f"{T}.table[1][0]", "must increase"),
    (_thermal({"table": [[0.0, 0.1, 3.0]]}), f"{T}.table[0]", "row [p, h]"),
    (_thermal({"table": [[-1.0, 0.1]]}), f"{T}.table[0][0]", ">= 0"),
    (_thermal({"table": [[1.0, -0.1]]}), f"{T}.table[0][1]", ">= 0"),
    (_thermal({"h": 0.01, "gap": {}}), f"{T}.gap", "give one gap conductance"),
    (_thermal({"h": 0.01, "gap": {"k_gas": 1e-5}}), f"{T}.gap.g0", "missing"),
    (_thermal({"h": 0.01, "gap": {"h": 1e-4, "g0": 1e-3}}), f"{T}.gap.g0", "belongs to k_gas"),
    (_thermal({"h": 0.01, "gap": {"table": [[0.0, 1.0], [-1.0, 2.0]]}}), f"{T}.gap.table[1][0]", ">= 0"),
    (_thermal({"h": 0.01, "gap": {"k": 1.0}}), f"{T}.gap.k", "unknown key"),
    (_thermal(0.01), T, "expected a table"),
    (_penalty, "solver.method", "use lemke or staggered"),
    (_adiabatic_rigid, T, "no temperature (adiabatic)"),
    (_with("thermal_tol", 0.0, ("solver",)), "solver.thermal_tol", "> 0"),
    (_with("max_thermal_iterations", 0, ("solver",)), "solver.max_thermal_iterations", ">= 1"),
    (_with("max_thermal_iterations", 2.5, ("solver",)), "solver.max_thermal_iterations", "integer"),
]


@pytest.mark.parametrize("mutate,key,words", BAD, ids=[f"{c[1]}-{i}" for i, c in enumerate(BAD)])
def test_bad_thermal_input_names_the_key(mutate, key, words):
    with pytest.raises(SceneError) as e:
        Scene.from_dict(mutate(copy.deepcopy(BASE)), "t.toml")
    assert e.value.key == key, str(e.value)
    assert words in e.value.reason, str(e.value)


def _example2(r: int, **thermal):
    """Example 2 (examples/example2.toml, mu = 0) with both bodies refined r times."""
    sc = load_scene(ROOT / "examples" / "example2.toml")
    vals = {"bodies.body1.mesh.nx": 10 * r, "bodies.body2.mesh.nx": 15 * r,
            "bodies.body1.mesh.ny": 5 * r, "bodies.body2.mesh.ny": 5 * r, "contact.friction.mu": 0.0}
    if thermal:
        vals["contact.pairs[0].thermal"] = thermal
    return sc.with_values(vals)


@pytest.mark.parametrize("h", [0.01, 1.0])
def test_example2_constant_conductance_converges_under_refinement(h):
    """Example 2 with a constant conductance h: the total heat through the interface at
    the last increment converges under refinement (measured: r = 1 is within 3.2e-4
    (h = 0.01) and 8e-4 (h = 1) of r = 4, r = 2 within a third of that), the law holds
    at every pair (thermocontact.checks) and the first contact is still at increment 8."""
    heat = {}
    for r in (1, 2, 4):
        sc = _example2(r, h=h)
        built = build_problem(sc)
        (res,) = run_scene(sc, progress=False, figures=False, fields=False)
        assert checks.violations(res, built) == []
        closed = (res.status > 0).any(axis=1)
        assert int(closed.argmax()) + 1 == 8
        heat[r] = float(res.Q[-1].sum())
    assert abs(heat[1] - heat[4]) <= 2e-3 * heat[4]
    assert abs(heat[2] - heat[4]) <= 0.5 * abs(heat[1] - heat[4])


def test_example2_large_conductance_is_perfect_contact():
    """As h grows the constant law approaches the paper's perfect contact (h = 100:
    the heat within 1e-4, measured 2e-5)."""
    (perfect,) = run_scene(_example2(1), progress=False, figures=False, fields=False)
    (stiff,) = run_scene(_example2(1, h=100.0), progress=False, figures=False, fields=False)
    q0, q1 = float(perfect.Q[-1].sum()), float(stiff.Q[-1].sum())
    assert abs(q1 - q0) <= 1e-4 * q0
