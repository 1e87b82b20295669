"""The three solution methods through Python: agreement, the output contract, and
every failure mode the methods study (docs/stability.md) reports, each as its
documented exception on a small case."""

from __future__ import annotations

import json

import numpy as np
import pytest

from thermocontact import Results, SceneError, catalogue
from thermocontact import _core as c
from thermocontact.build import build_problem
from thermocontact.catalogue import barber_block_problem
from thermocontact.checks import Tolerances, check_results
from thermocontact.cli import main

from conftest import SCENES

METHODS = ("lemke", "staggered", "penalty")


def scene_built(name: str, **values):
    b = build_problem(catalogue.example(name, values=values))
    b.problem.setup()
    return b


def scene_problem(name: str, **values):
    return scene_built(name, **values).problem


@pytest.fixture(scope="module")
def example1():
    return scene_problem("example1")


@pytest.fixture(scope="module")
def example2_built():
    return scene_built("example2")


@pytest.fixture(scope="module")
def example2(example2_built):
    return example2_built.problem


def barber_block(nx: int = 2):
    """The Barber block (thermocontact.catalogue): heated on top, pressed on a rigid floor
    at 0 degC, held only by its contact (free mode ty)."""
    return barber_block_problem(nx)


# ---------------------------------------------------------------- agreement
def test_three_methods_agree_on_example1_mu_03(example1):
    """Paper mesh (8 x 7 Q8), mu = 0.3, 10 increments; penalty at its default factor (1e4)."""
    res = {m: example1.solve(0.3, 10, {"method": m}) for m in METHODS}
    ref = res["lemke"]
    F = ref["P"][-1].sum()
    st = ref["status"][-1]
    # the stick/slip zone boundary: nodes next to a change of Lemke's status
    x = ref["pair_x"]
    order = np.argsort(x)
    change = np.flatnonzero(np.diff(st[order]) != 0)
    boundary = set(order[change]) | set(order[change + 1])
    for m in ("staggered", "penalty"):
        r = res[m]
        assert r["method"] == m
        assert abs(r["P"][-1].sum() - F) <= 0.01 * F, m
        differ = np.flatnonzero(r["status"][-1] != st)
        assert len(differ) <= 1 and set(differ) <= boundary, (m, r["status"][-1], st)
    assert (res["staggered"]["iterations"] >= 1).all() and (res["lemke"]["iterations"] == 1).all()
    pen = res["penalty"]
    # the penalty's own errors are reported, and at the default factor they are small
    assert 0 < pen["penetration"].max() < 1e-5 and pen["elastic_slip"].max() < 1e-6
    assert (ref["penetration"] == 0).all() and (ref["elastic_slip"] == 0).all()


@pytest.mark.parametrize("method", METHODS)
def test_summary_contract_via_cli(method, tmp_path, capsys):
    out = tmp_path / method
    code = main(["run", str(SCENES / "example1.toml"), "--mu", "0.3", "--method", method,
                 "--out", str(out), "--no-figures"])
    err = capsys.readouterr().err
    assert code == 0, err
    s = json.loads((out / "mu_0.3" / "summary.json").read_text())
    assert s["method"] == method
    for k in ("iterations", "penetration", "elastic_slip"):
        assert isinstance(s[k], list) and len(s[k]) == s["increments"] == 10, k
    assert all(i >= 1 for i in s["iterations"])
    if method == "penalty":
        assert max(s["penetration"]) > 0
    else:
        assert max(s["penetration"]) == 0 and max(s["elastic_slip"]) == 0


# ---------------------------------------------------------------- failure modes
def test_lemke_guarantee_ends_as_mu_grows(example1):
    """Example 1 in one increment: at mu = 1 every pair sticks, so that state is a solution
    for every larger mu, yet the mechanical LCP (staggered) ends on a ray at mu = 2 and the
    paired one stops too: M is not copositive-plus with that much friction. The default
    chain then finds the all-stick state (the active-set method)."""
    one = example1.solve(1.0, 1)
    assert (one["status"][-1] == 1).all()
    with pytest.raises(c.LcpRayTermination, match="increment 1"):
        example1.solve(2.0, 1, {"method": "staggered", "fallback": False})
    with pytest.raises((c.LcpRayTermination, c.CyclingError), match="increment 1"):
        example1.solve(2.0, 1, {"fallback": False})
    two = example1.solve(2.0, 1)
    assert (two["status"][-1] == 1).all() and two["method_used"] == ["active set"]
    assert np.allclose(two["P"][-1], one["P"][-1], rtol=1e-8)
    pen = example1.solve(2.0, 1, {"method": "penalty"})       # the state exists
    assert (pen["status"][-1] == 1).all()
    assert np.isclose(pen["P"][-1].sum(), one["P"][-1].sum(), rtol=1e-4)


def test_fallback_solves_the_users_increment(example2):
    """Example 2 at mu = 1 (docs/stability.md section 8): with some numbers of increments
    Lemke alone stops (a CyclingError or a ray termination); the default chain solves that
    increment with another method at full size (no cutback), and the final state is the one
    the staggered method alone reaches on the same increments. Which numbers Lemke refuses
    depends on round-off (this LCP is degenerate and its pivoting path follows the last bits
    of the condensed matrices: 100 increments before the contact-last factors, 60 after), so
    the first refused count of a few is taken."""
    for n in (100, 60, 110, 120, 150, 200):
        try:
            example2.solve(1.0, n, {"fallback": False})
        except (c.CyclingError, c.LcpRayTermination) as e:
            k = e.increment
            break
    else:
        pytest.fail("Lemke alone solved every count tried: the test needs one it refuses")
    d = example2.solve(1.0, n)
    assert d["method_used"][: k - 1] == ["lemke"] * (k - 1) and d["method_used"][k - 1] != "lemke"
    assert (d["sub_increments"] == 1).all()
    st = example2.solve(1.0, n, {"method": "staggered", "fallback": False})
    scale = np.abs(d["P"][-1]).max()
    for key in ("P", "S_T", "Q"):
        np.testing.assert_allclose(d[key][-1], st[key][-1], rtol=0, atol=1e-9 * np.abs(st[key][-1]).max())
    assert (d["status"][-1] == st["status"][-1]).all() and scale > 0


def test_barber_block_each_method_fails_with_its_error():
    pb = barber_block(2)
    with pytest.raises(c.CyclingError, match="Barber"):
        pb.solve(0.0, 1)
    with pytest.raises(c.StatusOscillation, match=r"increment 1 \(mu = 0\): staggered method: the contact status oscillates"):
        pb.solve(0.0, 1, {"method": "staggered"})
    with pytest.raises(c.NewtonDivergence, match="increment 1"):
        pb.solve(0.0, 1, {"method": "penalty"})


def test_barber_block_has_a_state_with_enough_friction():
    """With mu = 2 the corner pair alone, slipping at |S| = mu P, is consistent with its own
    temperature field (docs/stability.md enumerates it): Lemke and staggered find it."""
    pb = barber_block(2)
    for m in ("lemke", "staggered"):
        r = pb.solve(2.0, 1, {"method": m})
        assert r["status"][-1].tolist() == [0, 0, 0, 0, 2], m
        assert np.isclose(r["P"][-1].sum(), 50.0) and np.isclose(abs(r["S_T"][-1].sum()), 100.0)


def test_penalty_starts_a_body_held_only_by_contact():
    """The first Newton iterate closes the pairs whose gap under the external load alone
    is closed: with every pair open a free rigid mode would make the system singular."""
    pb = scene_problem("hertz", **{"bodies.block.mesh.nx": 12, "bodies.block.mesh.ny": 6})
    lem = pb.solve(0.0, 2)
    pen = pb.solve(0.0, 2, {"method": "penalty"})
    assert np.isclose(lem["P"][-1].sum(), 200.0) and np.isclose(pen["P"][-1].sum(), 200.0, rtol=1e-8)
    assert np.array_equal(lem["status"][-1] > 0, pen["status"][-1] > 0)


def test_penalty_converges_after_first_contact_with_friction(example2):
    """Example 2 with friction: a slipping pair whose trial force reverses returns to
    stick (flipping straight to the opposite slip made the active set oscillate)."""
    lem = example2.solve(0.3, 10)
    for f in (1e2, 1e4):
        pen = example2.solve(0.3, 10, {"method": "penalty", "penalty_factor": f})
        assert np.isclose(pen["P"][-1].sum(), lem["P"][-1].sum(), rtol=1e-2 if f < 1e3 else 1e-3)
        assert (pen["iterations"] <= 20).all()
    differ = np.count_nonzero(pen["status"][-1] != lem["status"][-1])
    assert differ <= 1, (pen["status"][-1], lem["status"][-1])


def test_penalty_penetration_above_tolerance(example1):
    """factor 1: penetration ~ the contact's own deflection, far above 1 % of the peak
    displacement (about 2e-4 mm here)."""
    with pytest.raises(c.PenetrationError, match="increment 1"):
        example1.solve(0.3, 10, {"method": "penalty", "penalty_factor": 1.0, "penetration_tol": 2e-4})
    r = example1.solve(0.3, 10, {"method": "penalty", "penalty_factor": 100.0, "penetration_tol": 2e-4})
    assert r["penetration"].max() < 2e-4


def test_penalty_error_falls_as_one_over_factor_until_round_off(example1):
    ref = example1.solve(0.0, 10)["P"][-1].sum()
    err = {}
    for f in (1e2, 1e4, 1e6):
        r = example1.solve(0.0, 10, {"method": "penalty", "penalty_factor": f})
        err[f] = abs(r["P"][-1].sum() - ref) / ref
    assert 80 < err[1e2] / err[1e4] < 120 and 80 < err[1e4] / err[1e6] < 120
    # far beyond, the penetration (~1e-17 mm) is below the round-off of the gap and the
    # active set is decided by round-off: it oscillates or runs into the iteration limit
    with pytest.raises(c.NewtonDivergence, match=r"increment 1 \(mu = 0\): penalty method"):
        example1.solve(0.0, 10, {"method": "penalty", "penalty_factor": 1e16})


def test_friction_path_dependence_under_large_increments(example1, example2):
    """Example 1 is closed from the first increment and loads proportionally: the final
    state does not depend on the increments. Example 2 closes its gap on the way: the
    increment that closes it counts the whole increment's tangential motion as slip, so the
    final tangential force depends on the increment size (even its sign, 1 vs 50)."""
    a, b = example1.solve(0.3, 1), example1.solve(0.3, 50)
    assert np.isclose(a["S_T"][-1].sum(), b["S_T"][-1].sum(), rtol=1e-9)
    a, b = example2.solve(0.3, 1), example2.solve(0.3, 50)
    s1, s50 = a["S_T"][-1].sum(), b["S_T"][-1].sum()
    assert s1 < 0 < s50
    assert abs(a["P"][-1].sum() - b["P"][-1].sum()) > 0.01 * b["P"][-1].sum()


def test_lemke_at_large_mu_on_example2_obeys_coulomb_or_is_rejected(example2_built):
    """Example 2, mu = 2, 5 increments (beyond where M is copositive): Lemke's answer is
    verified, and every pair obeys Coulomb's law with its friction force against its slip
    (thermocontact.checks)."""
    mu = 2.0
    pb = example2_built.problem
    r = pb.solve(mu, 5)
    assert r["residual"].max() <= 1e-9
    check_results(Results(r, "example2", {}), example2_built,
                  tol=Tolerances(force_slack=1e-14, slip=0.0))
    ok = pb.solve(mu, 5, {"method": "staggered"})
    assert ok["residual"].max() <= 1e-9


def test_verification_rejects_what_misses_the_tolerance(example2):
    """A Lemke candidate above verify_tol is an error naming the increment, never an
    answer (fallback = false: the chain's active-set methods do not use the LCP's
    residual tolerance and would answer instead)."""
    with pytest.raises(c.VerificationError, match=r"increment 8 \(mu = 0.3\): LCP solution failed verification"):
        example2.solve(0.3, 10, {"verify_tol": 1e-300, "fallback": False})


def test_warm_start_predictor_on_example2(example2):
    """The first contact (increment 8) starts from the all-open basis of increment 7; the
    predictor closes the pairs whose gap the new load made negative in one block, so the
    warm run needs at least 3x fewer pivots than cold starts, for the same states."""
    w = example2.solve(0.3, 10)
    cold = example2.solve(0.3, 10, {"warm_start": False})
    assert cold["pivots"].sum() >= 3 * w["pivots"].sum()
    assert w["pivots"][7] < cold["pivots"][7]
    np.testing.assert_allclose(w["P"], cold["P"], rtol=1e-8, atol=1e-8 * np.abs(cold["P"]).max())
    np.testing.assert_array_equal(w["status"], cold["status"])


def test_fallback_time_limit_stops_the_chain_and_says_so(example2):
    """solver.fallback_seconds bounds the fallbacks once the chosen method failed: with
    a budget below one method's time, Lemke's refusal (a pivot limit) is the error and it
    names the limit; with the default budget the chain solves the same increments."""
    with pytest.raises(c.PivotLimit, match=r"stopped at their time limit \(solver.fallback_seconds = 1e-9 s\)"):
        example2.solve(0.3, 10, {"max_pivots": 2, "fallback_seconds": 1e-9})
    d = example2.solve(0.3, 10, {"max_pivots": 2})
    assert set(d["method_used"]) - {"lemke"}
    with pytest.raises(c.InputError, match="fallback_seconds"):
        example2.solve(0.3, 10, {"fallback_seconds": 0.0})


def test_default_chain_starts_with_the_active_set_from_active_set_pairs(example1):
    """solver.active_set_pairs: from that many pairs the default chain (lemke with the
    fallback on) solves with the exact active set first; on the paper's Example 1 it
    returns Lemke's state (forces to 1e-9 of the largest, the same statuses). Without
    the fallback the method is the one asked for, alone; 0 is refused naming the key."""
    ref = example1.solve(0.3, 10)
    assert ref["method_used"] == ["lemke"] * 10
    d = example1.solve(0.3, 10, {"active_set_pairs": 1})
    assert d["method_used"] == ["active set"] * 10
    np.testing.assert_allclose(d["P"], ref["P"], rtol=0, atol=1e-9 * np.abs(ref["P"]).max())
    np.testing.assert_allclose(d["S_T"], ref["S_T"], rtol=0, atol=1e-9 * np.abs(ref["P"]).max())
    np.testing.assert_array_equal(d["status"], ref["status"])
    alone = example1.solve(0.3, 10, {"active_set_pairs": 1, "fallback": False})
    assert alone["method_used"] == ["lemke"] * 10
    with pytest.raises(c.InputError, match="active_set_pairs"):
        example1.solve(0.3, 10, {"active_set_pairs": 0})
    with pytest.raises(SceneError, match=r"solver\.active_set_pairs"):
        catalogue.example("example1", values={"solver.active_set_pairs": 0})


def test_active_set_updates_of_its_factors_give_lemkes_state():
    """Example 1 refined to 201 pairs (nx = 100): the active set's systems are large
    enough (over 64 unknowns) for its low-rank updates of kept factors and for the
    thermal/mechanical block split; its states equal Lemke's (an independent algorithm)
    at every increment — forces to 1e-9 of the largest, statuses identical — its warm
    increments take one iteration, and every invariant of thermocontact.checks holds."""
    built = build_problem(catalogue.example("example1", values={
        "bodies.plate.mesh.nx": 100, "bodies.plate.mesh.ny": 4, "bodies.plate.mesh.grading_y": 0.5}))
    pb = built.problem
    pb.setup()
    lk = pb.solve(0.3, 10, {"method": "lemke", "fallback": False})
    a = pb.solve(0.3, 10, {"method": "active_set", "fallback": False})
    assert a["P"].shape == (10, 201)
    scale = np.abs(lk["P"]).max()
    np.testing.assert_allclose(a["P"], lk["P"], rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(a["S_T"], lk["S_T"], rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(a["Q"], lk["Q"], rtol=0, atol=1e-9 * np.abs(lk["Q"]).max())
    np.testing.assert_array_equal(a["status"], lk["status"])
    assert a["iterations"][0] > 1 and (a["iterations"][2:] == 1).all()
    check_results(Results(a, "example1", {}), built)


def test_memory_limit_covers_each_methods_dense_matrices():
    """The methods' own dense matrices are checked against solver.memory_limit_mb before
    they are built: at 201 pairs and an 18 MB limit the set-up fits (4.4 MB held), Lemke's
    LCP matrices (19.8 MB with them) do not and Lemke alone is refused before its first
    increment, naming what does not fit; the active set's (16 MB) fit, and the default
    chain, whose Lemke does not fit, solves with it."""
    built = build_problem(catalogue.example("example1", values={
        "bodies.plate.mesh.nx": 100, "bodies.plate.mesh.ny": 4, "solver.memory_limit_mb": 18}))
    pb = built.problem
    pb.setup()
    with pytest.raises(c.MemoryLimitError, match=r"the dense matrices of the lemke method .* above the memory limit of 18\.0 MB"):
        pb.solve(0.3, 2, {"fallback": False})
    a = pb.solve(0.3, 2, {"method": "active_set", "fallback": False})
    d = pb.solve(0.3, 2)
    assert d["method_used"] == ["active set"] * 2
    np.testing.assert_allclose(d["P"], a["P"], rtol=0, atol=1e-12 * np.abs(a["P"]).max())
