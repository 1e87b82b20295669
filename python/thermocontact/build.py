"""Scene -> ``_core.Problem``: meshes, bodies with their boundary conditions, and
node-to-node contact pairs with their normals and initial gaps.

Pair geometry (all lengths mm; n is body 1's outward unit normal at a pair):

* body-body: every node of boundary1 is matched with the node of boundary2 at
  the same position s = x.t along the contact tangent t (|s1 - s2| <= tol);
  gap = (x2 - x1).n.
* rigid plane (point p, outward normal m pointing at the body): gap = (x1 - p).m,
  n = -m.
* rigid cylinder (centre c, radius R), u = unit vector from c toward the body:
  parabolic: apex a = c + R u, gap = (x1 - a).u + s^2/(2R) with s = (x1 - a).t,
  n = -u; exact: gap = |x1 - c| - R, n = (c - x1)/|c - x1|.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from . import _core
from .errors import SceneError
from .scene import BodySpec, FileMesh, MaterialSpec, PairSpec, RigidCylinder, RigidPlane, Scene

__all__ = ["BuiltProblem", "PairSet", "build_problem", "make_mesh", "make_body", "edge_normals",
           "boundary_normal", "match_nodes", "assembly_mb", "check_memory", "Built", "build"]

#: largest deviation |n_edge - n_mean| for a boundary to count as straight
STRAIGHT_TOL = 1e-3
#: the core's default Problem memory limit (MB), used when the scene sets none
DEFAULT_MEMORY_LIMIT_MB = 2048.0
#: bytes of the assembly triplets per element: (16x16 + 16x8 + 8x8) for Q8,
#: (8x8 + 8x4 + 4x4) for Q4, 24 bytes each; all three lists live at once
ASSEMBLY_BYTES = {"Q8": 24 * (16 * 16 + 16 * 8 + 8 * 8), "Q4": 24 * (8 * 8 + 8 * 4 + 4 * 4)}


@dataclass(frozen=True, eq=False)
class PairSet:
    """One ``add_pairs`` call: p pairs of body ``body1``'s ``nodes1`` (p,) against
    body ``body2``'s ``nodes2`` (p,) or a rigid body; ``normals`` (p,2), ``gaps`` (p,) mm."""

    label: str
    body1: int
    body2: int | None
    rigid: str | None
    nodes1: np.ndarray
    nodes2: np.ndarray | None
    normals: np.ndarray
    gaps: np.ndarray


@dataclass(eq=False)
class BuiltProblem:
    """A core Problem ready for ``setup``/``solve``, with the scene, the core bodies
    and the pair sets that went into it."""

    scene: Scene
    problem: "_core.Problem"
    bodies: list["_core.Body"]
    pairs: list[PairSet]

    @property
    def n_pairs(self) -> int:
        return sum(len(p.nodes1) for p in self.pairs)

    def summary(self) -> str:
        """One paragraph: bodies, nodes, elements, pairs, friction cases, increments."""
        sc = self.scene

        def count(n: int, one: str, many: str) -> str:
            return f"{n} {one if n == 1 else many}"

        bodies = "; ".join(
            f"{b.name}: {b.mesh.kind}, {count(b.mesh.n_elements, 'element', 'elements')}, "
            f"{count(b.mesh.n_nodes, 'node', 'nodes')}" for b in self.bodies)
        n_nodes = sum(b.mesh.n_nodes for b in self.bodies)
        n_el = sum(b.mesh.n_elements for b in self.bodies)
        s = (f"Scene '{sc.name}' ({sc.source}): {count(len(self.bodies), 'body', 'bodies')} "
             f"[{bodies}] with {n_nodes} nodes and {n_el} elements in all")
        if sc.rigid:
            s += (f", {count(len(sc.rigid), 'rigid body', 'rigid bodies')} ["
                  + "; ".join(f"{k}: {r.shape}" for k, r in sc.rigid.items()) + "]")
        if self.pairs:
            s += (f", {count(self.n_pairs, 'contact pair', 'contact pairs')} in "
                  f"{count(len(self.pairs), 'set', 'sets')} ["
                  + "; ".join(f"{p.label}: {len(p.nodes1)}" for p in self.pairs) + "]")
        else:
            s += ", no contact pairs"
        fr = sc.contact.friction
        return (s + f"; mu = {', '.join(fr.labels)}; "
                f"{count(sc.load.increments, 'load increment', 'load increments')}.")


# --------------------------------------------------------------------------
def make_mesh(spec) -> "_core.Mesh":
    """The core mesh of a RectangleMesh or FileMesh spec."""
    if isinstance(spec, FileMesh):
        d = spec.data
        return _core.Mesh(d.coords, d.elements, d.boundaries)
    return _core.Mesh.rectangle(spec.x[0], spec.x[1], spec.y[0], spec.y[1], spec.nx, spec.ny,
                                spec.grading_x, spec.grading_y, spec.element)


def make_body(spec: BodySpec, materials: dict[str, MaterialSpec]) -> "_core.Body":
    """A core Body with every boundary condition of ``spec`` applied."""
    m = materials[spec.material]
    body = _core.Body(spec.name, make_mesh(spec.mesh), _core.Material(m.E, m.nu, m.k, m.alpha),
                      spec.gauss)
    for d in spec.displacement:
        for dof, val in (("x", d.x), ("y", d.y)):
            if val is not None:
                body.fix(d.boundary, dof, val, d.ramp)
    for t in spec.temperature:
        body.temperature(t.boundary, t.value, t.ramp)
    for t in spec.traction:
        if t.pressure is not None:
            body.pressure(t.boundary, t.pressure, t.ramp)
        else:
            body.traction(t.boundary, t.tx, t.ty, t.ramp)
    for q in spec.heat_flux:
        body.heat_flux(q.boundary, q.q, q.ramp)
    for c in spec.convection:
        body.convection(c.boundary, c.h, c.t_inf, c.ramp)
    if spec.free_modes:
        body.free_modes(list(spec.free_modes))
    return body


# --------------------------------------------------------------------------
def edge_normals(mesh: "_core.Mesh", boundary: str) -> tuple[np.ndarray, np.ndarray]:
    """Outward unit normals (e,2) and chord lengths (e,) of a boundary's edges.

    Orientation comes from the element owning each edge (the normal points away
    from its centroid), so it does not depend on the edges' stored direction."""
    X = mesh.coords
    E = mesh.boundary_edges(boundary)
    a, b = E[:, 0], E[:, -1]
    t = X[b] - X[a]
    L = np.hypot(t[:, 0], t[:, 1])
    if np.any(L <= 0.0):
        raise ValueError(f"boundary '{boundary}' has a zero-length edge")
    n = np.column_stack([t[:, 1], -t[:, 0]]) / L[:, None]

    C = mesh.elements[:, :4]
    n_nodes = len(X)
    ea, eb = C.ravel(), np.roll(C, -1, axis=1).ravel()  # element edges (c_i, c_i+1)
    keys = np.minimum(ea, eb) * n_nodes + np.maximum(ea, eb)
    order = np.argsort(keys)
    want = np.minimum(a, b) * n_nodes + np.maximum(a, b)
    pos = np.clip(np.searchsorted(keys[order], want), 0, len(keys) - 1)
    found = keys[order][pos] == want
    if not np.all(found):
        raise ValueError(f"boundary '{boundary}' has edges that are not element edges")
    owner = order[pos] // 4
    centroid = X[C[owner]].mean(axis=1)
    side = np.einsum("ij,ij->i", 0.5 * (X[a] + X[b]) - centroid, n)
    n[side < 0.0] *= -1.0
    return n, L


def boundary_normal(mesh: "_core.Mesh", boundary: str) -> tuple[np.ndarray, bool]:
    """Length-weighted mean outward unit normal (2,) and whether the boundary is straight."""
    n, L = edge_normals(mesh, boundary)
    m = (n * L[:, None]).sum(axis=0)
    m /= np.hypot(*m)
    straight = bool(np.max(np.hypot(*(n - m).T)) <= STRAIGHT_TOL)
    return m, straight


def match_nodes(X1: np.ndarray, X2: np.ndarray, t: np.ndarray, tol: float,
                ids1: np.ndarray | None = None,
                ids2: np.ndarray | None = None) -> tuple[np.ndarray, str | None]:
    """Partner (index into X2) of every point of X1 at equal tangential position s = x.t.

    Returns (partner (p1,), problem) where ``problem`` is None or the text of
    the first violation: an X1 point without a partner within ``tol``, two X1
    points sharing a partner, or an X2 point inside X1's span left unmatched.
    ``ids1``/``ids2`` (mesh node ids of the points) are what the text lists."""
    ids1 = np.arange(len(X1)) if ids1 is None else ids1
    ids2 = np.arange(len(X2)) if ids2 is None else ids2
    s1, s2 = X1 @ t, X2 @ t
    order = np.argsort(s2, kind="stable")
    ss = s2[order]
    j = np.searchsorted(ss, s1)
    lo, hi = np.clip(j - 1, 0, len(ss) - 1), np.clip(j, 0, len(ss) - 1)
    pick = np.where(np.abs(ss[lo] - s1) <= np.abs(ss[hi] - s1), lo, hi)
    partner = order[pick]
    bad = np.abs(s2[partner] - s1) > tol
    if np.any(bad):
        return partner, ("boundary1 nodes without a partner on boundary2 "
                         f"(within {tol:.3g} mm along the tangent): {_list(np.flatnonzero(bad), X1, ids1)}")
    u, cnt = np.unique(partner, return_counts=True)
    if np.any(cnt > 1):
        dup = np.flatnonzero(np.isin(partner, u[cnt > 1]))
        return partner, f"boundary1 nodes sharing one partner on boundary2: {_list(dup, X1, ids1)}"
    inside = (s2 >= s1.min() - tol) & (s2 <= s1.max() + tol)
    inside[partner] = False
    if np.any(inside):
        return partner, ("boundary2 nodes inside boundary1's span without a partner "
                         f"(unequal node counts): {_list(np.flatnonzero(inside), X2, ids2)}")
    return partner, None


def _list(idx: np.ndarray, X: np.ndarray, ids: np.ndarray, limit: int = 10) -> str:
    """'id (x, y)' for the first ``limit`` points idx of X (node ids 0-based)."""
    s = ", ".join(f"{int(ids[k])} ({X[k, 0]:.6g}, {X[k, 1]:.6g})" for k in idx[:limit])
    return s + (f", ... ({len(idx) - limit} more)" if len(idx) > limit else "")


# --------------------------------------------------------------------------
def assembly_mb(spec) -> float:
    """A lower bound of the memory (MB) the core needs to assemble a body's mesh."""
    if isinstance(spec, FileMesh):
        n_el = len(spec.data.elements)
    else:
        n_el = spec.nx * spec.ny
    return n_el * ASSEMBLY_BYTES[spec.element] / 1e6


def check_memory(scene: Scene) -> None:
    """Rejects a body whose assembly alone would exceed the memory limit, before
    anything is allocated (the core's own checks cover the dense condensed
    matrices, the factors and the condensation; an allocation failure in the
    assembly would abort the process)."""
    lim = scene.solver.memory_limit_mb
    limit = DEFAULT_MEMORY_LIMIT_MB if lim is None else lim
    for b in scene.bodies:
        mb = assembly_mb(b.mesh)
        if mb > limit:
            n_el = len(b.mesh.data.elements) if isinstance(b.mesh, FileMesh) else b.mesh.nx * b.mesh.ny
            raise _core.MemoryLimitError(
                f"{scene.source}: bodies.{b.name}.mesh: assembling {n_el} {b.mesh.element} elements "
                f"needs at least {mb:.1f} MB, above the memory limit of {limit:.1f} MB "
                "(solver.memory_limit_mb)")


def build_problem(scene: Scene, *,
                  prepare: Callable[[list["_core.Body"]], None] | None = None) -> BuiltProblem:
    """Create the core bodies and the Problem with every contact pair set added.
    ``prepare(bodies)``, if given, is called with the core bodies before the Problem
    takes them, for conditions no scene key expresses (e.g. node temperatures).

    Raises MemoryLimitError (before allocating) when a body's assembly would
    exceed the memory limit; the core checks the rest of the set-up (dense
    condensed matrices, factors, condensation) at setup."""
    check_memory(scene)
    bodies = [make_body(b, scene.materials) for b in scene.bodies]
    if prepare is not None:
        prepare(bodies)
    lim = scene.solver.memory_limit_mb
    problem = _core.Problem(bodies) if lim is None else _core.Problem(bodies, lim)
    pairs = []
    for i, ps in enumerate(scene.contact.pairs):
        pair = _pair_set(scene, bodies, ps, f"contact.pairs[{i}]")
        kw = {}
        if pair.rigid is not None:
            rb = scene.rigid[pair.rigid]
            kw = dict(rigid_temperature=rb.temperature, rigid_temperature_ramp=rb.temperature_ramp)
        problem.add_pairs(pair.body1, pair.nodes1, pair.body2, pair.nodes2,
                          pair.normals, pair.gaps, **kw)
        pairs.append(pair)
    return BuiltProblem(scene, problem, bodies, pairs)


#: the same under their shorter names, which scripts import
Built = BuiltProblem
build = build_problem


def _pair_set(scene: Scene, bodies: list, ps: PairSpec, path: str) -> PairSet:
    i1 = scene.body_index(ps.body1)
    m1 = bodies[i1].mesh
    nodes1 = np.asarray(m1.boundary_nodes(ps.boundary1), dtype=np.int64)
    X1 = m1.coords[nodes1]
    p = len(nodes1)
    try:
        n1, straight = boundary_normal(m1, ps.boundary1)
    except ValueError as e:
        raise SceneError(scene.source, f"{path}.boundary1", str(e)) from None
    given = None if ps.normal is None else np.asarray(ps.normal, dtype=float)

    if ps.rigid is None:
        i2 = scene.body_index(ps.body2)
        m2 = bodies[i2].mesh
        cand = np.asarray(m2.boundary_nodes(ps.boundary2), dtype=np.int64)
        X2all = m2.coords[cand]
        if given is None and not straight:
            raise SceneError(scene.source, f"{path}.boundary1",
                             f"boundary '{ps.boundary1}' of body '{ps.body1}' is not straight: "
                             "give the pair normal explicitly (normal = [nx, ny])")
        n = n1 if given is None else given
        t = np.array([-n[1], n[0]])
        tol = ps.tolerance if ps.tolerance is not None else 1e-6 * max(_size(m1.coords),
                                                                        _size(m2.coords))
        partner, problem = match_nodes(X1, X2all, t, tol, nodes1, cand)
        if problem is not None:
            raise SceneError(scene.source, path, problem + " (node ids 0-based)")
        nodes2 = cand[partner]
        gaps = (m2.coords[nodes2] - X1) @ n
        normals = np.broadcast_to(n, (p, 2)).copy()
        label = f"{ps.body1}.{ps.boundary1} - {ps.body2}.{ps.boundary2}"
        body2, rigid = i2, None
    else:
        rb = scene.rigid[ps.rigid]
        if isinstance(rb, RigidPlane):
            m = np.asarray(rb.normal)
            gaps = (X1 - np.asarray(rb.point)) @ m
            normals = np.broadcast_to(0.0 - m, (p, 2)).copy()  # 0.0 - m: no -0.0
        else:
            normals, gaps = _cylinder(rb, X1, n1, straight, given, scene.source, path)
        nodes2, body2, rigid = None, None, ps.rigid
        label = f"{ps.body1}.{ps.boundary1} - {ps.rigid}"

    if ps.gap is not None:
        gaps = np.full(p, ps.gap)
    return PairSet(label, i1, body2, rigid, nodes1, nodes2, normals,
                   np.ascontiguousarray(gaps, dtype=float))


def _cylinder(rb: RigidCylinder, X1: np.ndarray, n1: np.ndarray, straight: bool,
              given: np.ndarray | None, source: str, path: str) -> tuple[np.ndarray, np.ndarray]:
    c, R = np.asarray(rb.center), rb.radius
    if rb.approximation == "exact":
        r = X1 - c
        d = np.hypot(r[:, 0], r[:, 1])
        if np.any(d == 0.0):
            raise SceneError(source, path, f"a node of boundary1 lies at the centre of '{rb.name}'")
        return -r / d[:, None], d - R
    if given is not None:
        u = -given
    elif straight:
        u = -n1
    else:
        # curved boundary: aim at the body's node nearest the axis
        r = X1 - c
        k = np.argmin(np.hypot(r[:, 0], r[:, 1]))
        u = r[k] / np.hypot(*r[k])
    t = np.array([-u[1], u[0]])
    d = X1 - (c + R * u)
    s = d @ t
    return np.broadcast_to(-u, (len(X1), 2)).copy(), d @ u + s * s / (2.0 * R)


def _size(X: np.ndarray) -> float:
    return float(np.hypot(*np.ptp(X, axis=0)))

