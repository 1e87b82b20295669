"""Barber's paradox: with perfect conduction / perfect insulation, heat flowing
out of a body into a rigid conductor can admit no steady state. The paired
LCP must then stop with a typed error, never return a state.

Every contact status C (closed set) is enumerated: closed nodes are held at the
conductor's temperature, open ones insulated; the mechanical contact problem is
solved for that temperature field; C is *consistent* when the mechanical
solution closes exactly C. The paired solver must find a consistent state when
one exists and raise a SolverError when none does.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from thermocontact import _core as c
from thermocontact.catalogue import barber_block_problem


def problem(nx: int, closed=None, thermal_floor=True):
    """The Barber block (thermocontact.catalogue) and its number of bottom pairs."""
    pb = barber_block_problem(nx, thermal_floor=thermal_floor, closed=closed)
    return pb, pb.n_pairs


def consistent_states(nx: int) -> list[tuple[int, ...]]:
    _, p = problem(nx, thermal_floor=False)
    found = []
    for k in range(1, p + 1):
        for C in itertools.combinations(range(p), k):
            pb, _ = problem(nx, C, thermal_floor=False)
            r = pb.solve(0.0, 1)
            if tuple(np.flatnonzero(r["status"][-1] > 0)) == C:
                found.append(C)
    return found


@pytest.mark.parametrize("nx", [1, 2])
def test_paired_solver_agrees_with_enumeration(nx):
    states = consistent_states(nx)
    pb, _ = problem(nx)
    if states:
        r = pb.solve(0.0, 1)
        closed = tuple(np.flatnonzero(r["status"][-1] > 0))
        assert closed in states
    else:
        with pytest.raises(c.SolverError, match="increment 1"):
            pb.solve(0.0, 1)
