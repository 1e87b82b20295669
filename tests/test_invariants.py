"""The contact invariants (thermocontact.checks) on solved cases, and the checker
itself: it passes correct solutions and names each kind of violation."""

from __future__ import annotations

import numpy as np
import pytest

from thermocontact import Results, catalogue
from thermocontact.build import build_problem
from thermocontact.checks import InvariantError, Tolerances, check_results, violations


@pytest.fixture(scope="module")
def example1():
    built = build_problem(catalogue.example("example1"))
    return built, Results(built.problem.solve(0.3, 10), "example1", {})


def test_example1_contact_invariants_and_equilibrium(example1):
    """Example 1 at mu = 0.3: every invariant, with tolerances tighter than the soak's
    (sticking pairs without any slip, equilibrium to 1e-9 of the force scale)."""
    built, r = example1
    assert (r.residual <= 1e-9).all()
    check_results(r, built, tol=Tolerances(force_slack=1e-13, force=1e-9, slip=0.0))
    # closed pairs conduct to the rigid body at 0 degC
    assert np.allclose(r.T1[r.status > 0], 0.0, atol=1e-8)


def _corrupt(r: Results, **arrays) -> Results:
    d = r.to_dict()
    for k, f in arrays.items():
        d[k] = f(np.array(d[k], dtype=float))
    return Results(d, r.scene, {})


@pytest.mark.parametrize("change, words", [
    (dict(S_T=lambda a: a * 1.5), "Coulomb violated"),
    (dict(P=lambda a: np.where(np.arange(a.shape[1]) == 0, -1.0, a)), "negative P"),
    (dict(gap=lambda a: a + 1e-3), "with a gap"),
    (dict(residual=lambda a: a + 1e-6), "LCP residual"),
    (dict(T1=lambda a: a + 1.0), "T1 != T2"),
    (dict(P=lambda a: a * 1.01), "out of equilibrium"),
])
def test_checker_names_each_violation(example1, change, words):
    built, r = example1
    bad = violations(_corrupt(r, **change), built)
    assert bad and any(words in b for b in bad), bad
    with pytest.raises(InvariantError, match=words):
        check_results(_corrupt(r, **change), built)


def test_friction_direction_is_checked_at_slipping_pairs(example1):
    built, r = example1
    slipping = r.status == 2
    assert slipping.any()
    flipped = _corrupt(r, S_T=lambda a: np.where(slipping, -a, a))
    bad = violations(flipped, built)
    assert any("friction force along the slip" in b for b in bad), bad
    assert not any("along the slip" in b for b in violations(flipped, built, friction_direction=False))
