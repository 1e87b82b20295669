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

STEEL = c.Material(206e3, 0.3, 0.052, 1.7e-5)


def block(nx: int, closed=None):
    m = c.Mesh.rectangle(0, 10, 0, 5, nx, 2)
    b = c.Body("block", m, STEEL)
    b.fix("left", "x")
    b.free_modes(["ty"])
    b.pressure("top", 5.0)
    b.temperature("top", 100.0)
    bot = m.boundary_nodes("bottom")
    if closed is not None and len(closed):
        b.temperature_nodes(bot[list(closed)], 0.0, ramp=False)
    return b, bot


def problem(nx: int, closed=None, thermal_floor=True):
    b, bot = block(nx, closed)
    pb = c.Problem([b])
    n = np.tile([0.0, -1.0], (len(bot), 1))
    pb.add_pairs(0, bot, None, None, n, np.zeros(len(bot)), rigid_temperature=0.0 if thermal_floor else None)
    return pb, len(bot)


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
