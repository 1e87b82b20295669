"""Solve a scene over its load history, as the driver does once it passes the
history: ``built.problem.solve(mu, built.increments, scene.solver.options(),
history=built.history)``, one :class:`Results` per friction case."""

from __future__ import annotations

from thermocontact import Scene, build_problem
from thermocontact.build import BuiltProblem
from thermocontact.results import MeshInfo, Results


def solve(scene: Scene, **options) -> tuple[BuiltProblem, list[Results]]:
    """(built, [Results per mu]); ``options`` override the scene's solver options."""
    built = build_problem(scene)
    meshes = {b.name: MeshInfo.from_core(b.mesh) for b in built.bodies}
    opts = {**scene.solver.options(), **options}
    out = []
    for mu, label in zip(scene.contact.friction.mu, scene.contact.friction.labels):
        data = built.problem.solve(mu, built.increments, opts, history=built.history)
        out.append(Results(data, scene.name, meshes, mu_label=label))
    return built, out
