"""The enumeration of the contact statuses (methods/enumeration.rs): an exact
method for small problems, the last resort of an increment nothing else solved,
and the proof, when no status is consistent, that no state exists; the errors
of an unsolved increment name the increment and mu, and say what to try."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

import thermocontact as tc
from thermocontact.build import build_problem
from thermocontact.catalogue import barber_block, barber_block_problem, pressed_block
from thermocontact.scene import Scene

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def built(d: dict):
    return build_problem(Scene.from_dict(d, "test")).problem


@pytest.mark.parametrize("mu", [0.0, 0.3])
def test_enumeration_agrees_with_lemke_where_both_solve(mu):
    """The pressed block (5 pairs): every increment's forces equal Lemke's."""
    d = pressed_block()
    pb = built(d)
    a = pb.solve(mu, 2)
    b = pb.solve(mu, 2, method="enumeration")
    assert set(b["method_used"]) == {"enumeration"}
    scale = np.abs(a["P"]).max()
    assert np.abs(a["P"] - b["P"]).max() <= 1e-9 * scale
    assert np.abs(a["S_T"] - b["S_T"]).max() <= 1e-9 * scale
    assert (a["status"] == b["status"]).all()


def two_slabs(nx: int, mu: float = 0.0) -> dict:
    """examples/two_slabs.toml (constant conductance) with nx elements along the interface."""
    d = tomllib.loads((EXAMPLES / "two_slabs.toml").read_text())
    for b in d["bodies"].values():
        b["mesh"]["nx"] = nx
    d["contact"]["friction"]["mu"] = mu
    return d


@pytest.mark.parametrize("mu", [0.0, 0.2])
def test_enumeration_with_a_constant_conductance_agrees_with_lemke(mu):
    """Two slabs through h = 0.01 W/(mm^2 degC) (one LCP, body against body): the
    same forces and heat flows."""
    pb = built(two_slabs(2, mu))
    a, b = pb.solve(mu, 1), pb.solve(mu, 1, method="enumeration")
    for key in ("P", "Q", "S_T"):
        scale = max(np.abs(a[key]).max(), 1e-300)
        assert np.abs(a[key] - b[key]).max() <= 1e-9 * scale, key
    assert np.isclose(a["Q"][-1].sum(), b["Q"][-1].sum(), rtol=1e-12)


def test_a_constant_conductance_does_not_restore_barber():
    """h constant while closed, insulated while open: still no steady state (the
    conductance must vanish with the pressure), and the proof says which law."""
    d = barber_block(2)
    d["contact"]["pairs"][0]["thermal"] = {"law": "conductance", "h": 0.01}
    with pytest.raises(tc.CyclingError, match=r"closed pairs conduct, open ones insulate\) no steady state"):
        built(d).solve(0.0, 1)


@pytest.mark.parametrize("mu", [0.0, 0.5, 1.0])
def test_barber_is_proven_with_and_without_friction(mu):
    """Perfect thermal contact, the heated block on the cold conductor: every
    status assignment (with friction: open, stick, slip either way) is checked, so
    the error is a proof, with the friction coefficient and the way out."""
    pb = barber_block_problem(2)
    with pytest.raises(tc.CyclingError) as info:
        pb.solve(mu, 1)
    e = info.value
    assert e.increment == 1 and e.mu == mu
    msg = str(e)
    assert msg.startswith(f"increment 1 (mu = {mu:g}): ")
    assert "proven: none of the" in msg and "Barber's paradox" in msg
    assert "try a thermal contact law whose conductance vanishes with the pressure" in msg
    # the cutbacks are summarised, not listed one by one
    assert "every method again on halves of the increment down to 1/16" in msg
    assert len(msg) < 1500


def test_enumeration_as_the_method_raises_its_own_class_with_the_proof():
    pb = barber_block_problem(2)
    with pytest.raises(tc.NoContactState, match=r"increment 1 \(mu = 0.5\): enumeration: no contact state found \(proven"):
        pb.solve(0.5, 1, method="enumeration")


def test_without_fallback_nothing_is_enumerated_and_no_proof_claimed():
    pb = barber_block_problem(2)
    with pytest.raises(tc.CyclingError) as info:
        pb.solve(0.0, 1, fallback=False)
    assert "proven" not in str(info.value) and info.value.mu == 0.0


def test_errors_outside_the_solve_have_no_increment():
    with pytest.raises(tc.MeshError) as info:
        tc._core.Mesh.rectangle(0.0, 1.0, 0.0, 1.0, 0, 1)
    assert info.value.increment is None and info.value.mu is None


def test_the_enumeration_searches_nonlinear_conductances_where_it_can():
    """With a pressure-dependent law each assignment is solved by Newton's method:
    the state is the outer iteration's; beyond 4096 assignments the search is
    refused as unproven, naming the limit."""
    d = barber_block(2)
    d["contact"]["pairs"][0]["thermal"] = {"law": "conductance", "h0": 0.01, "p0": 5.0, "m": 1.0}
    pb = built(d)
    ref = pb.solve(0.0, 1)
    e = pb.solve(0.0, 1, method="enumeration", fallback=False)
    assert e["method_used"] == ["enumeration"]
    np.testing.assert_allclose(e["Q"], ref["Q"], rtol=0, atol=1e-9 * np.abs(ref["Q"]).max())
    d = barber_block(8)                             # 17 pairs with friction: 4^17 assignments
    d["contact"]["pairs"][0]["thermal"] = {"law": "conductance", "h0": 0.01, "p0": 5.0, "m": 1.0}
    with pytest.raises(tc.NoContactState, match=r"unproven: 17 pairs have \d+ status assignments, too many "
                                               r"to search with a pressure- or gap-dependent conductance"):
        built(d).solve(0.5, 1, method="enumeration", fallback=False)
