"""``thermocontact.Problem``: the core's Problem, whose ``solve`` returns
:class:`~thermocontact.results.Results` (the dict stays behind ``solve_dict``)."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from . import _core
from .contact_line import ContactLayout, contact_layout
from .results import MeshInfo, Results

__all__ = ["Problem"]


class Problem(_core.Problem):
    """Bodies plus contact pairs (node-to-node, node-to-rigid, mortar); ``setup`` factorises and condenses
    once, ``solve`` runs the load increments for one friction coefficient and
    returns :class:`Results` (meshes from the bodies, the pairs' arc lengths
    along their contact boundaries). ``solve_dict`` returns the core's dict.

    Everything else is :class:`thermocontact._core.Problem` (see its stub).
    ``name`` is the scene name the results carry (default ``"problem"``)."""

    def __init__(self, bodies: Sequence[_core.Body], memory_limit_mb: float = 2048.0) -> None:
        # the core's __new__ has taken the arguments; keep what Results needs
        self._bodies = list(bodies)
        self._sets: list[tuple] = []
        self.name = "problem"

    def add_pairs(self, body1: int, nodes1: Any, body2: int | None, nodes2: Any, normals: Any,
                  gaps: Any, rigid_temperature: Any = None, rigid_temperature_ramp: bool = False,
                  **kw: Any) -> None:
        """Pairs between body1's nodes and body2's or a rigid body: the arguments
        of :meth:`thermocontact._core.Problem.add_pairs`."""
        super().add_pairs(body1, nodes1, body2, nodes2, normals, gaps, rigid_temperature,
                          rigid_temperature_ramp, **kw)
        b = self._bodies
        other = "rigid" if body2 is None else b[body2].name
        self._sets.append((int(body1), np.asarray(nodes1).astype(np.int64).ravel(),
                           f"{b[body1].name} - {other}"))

    def add_mortar(self, slave: int, slave_boundary: str, master: int, master_boundary: str,
                   **kw: Any) -> dict[str, Any]:
        """Pairs of a non-matching interface by dual mortar, one per covered slave
        node: the arguments and the report of
        :meth:`thermocontact._core.Problem.add_mortar`."""
        rep = super().add_mortar(slave, slave_boundary, master, master_boundary, **kw)
        b = self._bodies
        self._sets.append((int(slave), np.asarray(rep["slave_nodes"], dtype=np.int64).ravel(),
                           f"{b[slave].name}.{slave_boundary} - {b[master].name}.{master_boundary}",
                           "mortar"))
        return rep

    def solve_dict(self, mu: float, increments: int, options: dict[str, Any] | None = None,
                   **kw: Any) -> dict[str, Any]:
        """The core's solve: the same arguments, the dict of thermocontact.results."""
        return super().solve(mu, increments, options, **kw)

    def solve(self, mu: float, increments: int, options: dict[str, Any] | None = None,  # type: ignore[override]
              **kw: Any) -> Results:
        """Solve the load increments (the arguments of
        :meth:`thermocontact._core.Problem.solve`: options as keywords or in
        ``options``, ``history``) and return them as :class:`Results`."""
        data = self.solve_dict(mu, increments, options, **kw)
        setup = {k: v for k, v in self.setup().items() if isinstance(v, float)}
        meshes = {b.name: MeshInfo.from_core(b.mesh) for b in self._bodies}
        return Results(data, self.name, meshes, setup_timings=setup, layout=self.layout(meshes),
                       formulations={b.name: b.formulation for b in self._bodies})

    def layout(self, meshes: dict[str, MeshInfo] | None = None) -> ContactLayout | None:
        """Where the pairs lie (body, node, arc length s), or None when pairs were
        added other than through this object's ``add_pairs``."""
        if sum(len(e[1]) for e in self._sets) != self.n_pairs:
            return None
        meshes = meshes or {b.name: MeshInfo.from_core(b.mesh) for b in self._bodies}
        return contact_layout([meshes[b.name] for b in self._bodies],
                              [b.name for b in self._bodies], self._sets)
