"""Scene -> ``_core.Problem``: meshes, bodies with their boundary conditions and
formulations, and the contact pairs with their normals and initial gaps.

Pair geometry (all lengths mm; n is body 1's outward unit normal at a pair):

* body-body, node-to-node: every node of boundary1 is matched with the node of
  boundary2 at the same position s = x.t along the contact tangent t
  (|s1 - s2| <= tol); gap = (x2 - x1).n. With ``slave = 2`` the roles swap:
  body 2's nodes make the pairs, with body 2's outward normal.
* body-body, mortar (``discretization = "mortar"``, or ``"auto"`` when the
  nodes do not match): ``Problem.add_mortar`` makes one pair per slave node
  covered by the master boundary, its partner the master nodes with their dual
  mortar weights (docs/formulation.md section 8); normals and weighted gaps
  come from the core. The slave is ``slave`` or, by default, the side with
  more nodes where the two boundaries overlap along t (the finer side).
* rigid plane (point p, outward normal m pointing at the body): gap = (x1 - p).m,
  n = -m.
* rigid cylinder (centre c, radius R), u = unit vector from c toward the body:
  parabolic: apex a = c + R u, gap = (x1 - a).u + s^2/(2R) with s = (x1 - a).t,
  n = -u; exact: gap = |x1 - c| - R, n = (c - x1)/|c - x1|.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from . import _core
from .errors import SceneError
from .history import LoadPlan, plan as load_plan
from .scene import (BodySpec, FileMesh, GapTable, MaterialSpec, PairSpec, RigidCylinder, RigidPlane,
                    Scene)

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
    """One ``add_pairs`` or ``add_mortar`` call: p pairs of body ``body1``'s
    ``nodes1`` (p,) against body ``body2``'s ``nodes2`` (p,) or a rigid body;
    ``normals`` (p,2) body 1's outward normals, ``gaps`` (p,) mm.

    ``body1`` is the body whose nodes make the pairs: the scene's body1, or its
    body2 when ``slave`` is 2. ``discretization`` is 'node' or 'mortar'; a mortar
    set has ``nodes2 = None`` (each pair's partner is a stencil of master nodes)
    and ``mortar``, the report of ``Problem.add_mortar`` (slave nodes left out:
    ``uncovered``, ``partial``; ``max_distance``, ``search_distance`` mm)."""

    label: str
    body1: int
    body2: int | None
    rigid: str | None
    nodes1: np.ndarray
    nodes2: np.ndarray | None
    normals: np.ndarray
    gaps: np.ndarray
    discretization: str = "node"
    slave: int = 1
    mortar: dict | None = None


@dataclass(frozen=True)
class _MortarPlan:
    """A pair set to add by ``Problem.add_mortar``: slave body and boundary (the
    scene's side ``slave``), master body and boundary, a constant normal (the
    slave's outward one) or None, the search distance or None."""

    label: str
    slave: int
    slave_body: int
    slave_boundary: str
    master_body: int
    master_boundary: str
    normal: tuple[float, float] | None
    search_distance: float | None


@dataclass(eq=False)
class BuiltProblem:
    """A core Problem ready for ``setup``/``solve``, with the scene, the core bodies,
    the pair sets and the load plan (channels and history) that went into it.

    Solve a friction case ``mu`` as
    ``problem.solve(mu, built.increments, scene.solver.options(), history=built.history)``."""

    scene: Scene
    problem: "_core.Problem"
    bodies: list["_core.Body"]
    pairs: list[PairSet]
    plan: LoadPlan | None = None
    _history: dict | None = field(default=None, init=False, repr=False)

    @property
    def n_pairs(self) -> int:
        return sum(len(p.nodes1) for p in self.pairs)

    @property
    def increments(self) -> int:
        """The total number of increments over all steps."""
        return self.plan.increments if self.plan is not None else self.scene.load.increments

    @property
    def history(self) -> dict[str, np.ndarray]:
        """The ``history=`` of ``Problem.solve`` (time, step, amplitudes of every channel),
        made once."""
        if self._history is None:
            lp = self.plan if self.plan is not None else load_plan(self.scene)
            self._history = lp.history()
        return self._history

    def initial_overclosure(self) -> dict[str, dict[str, float | int]]:
        """Per pair set (its label): the largest initial overclosure of its pairs
        (``mm`` = max(0, -gap); the pair ``index`` within the set), the set's
        ``interference`` (mm, taken off every gap over the history; 0 without) and
        ``strain``: the larger of the two overlaps over the size of the smallest
        body involved (its bounding-box diagonal), the elastic strain it takes to
        resolve them. An overclosure is legitimate (a shrink fit); a large one is
        usually a mistake (bodies that overlap, a gap of the wrong sign)."""
        sizes = [float(np.hypot(*np.ptp(np.asarray(b.mesh.coords), axis=0))) for b in self.bodies]
        inter = {i: ps.interference.value for i, ps in enumerate(self.scene.contact.pairs)
                 if ps.interference is not None}
        out = {}
        for i, ps in enumerate(self.pairs):
            over = np.maximum(-np.asarray(ps.gaps, float), 0.0)
            k = int(np.argmax(over)) if len(over) else 0
            mm = float(over[k]) if len(over) else 0.0
            it = float(inter.get(i, 0.0)) if len(self.pairs) == len(self.scene.contact.pairs) else 0.0
            size = min(sizes[ps.body1], sizes[ps.body2] if ps.body2 is not None else np.inf)
            worst = max(mm, float(np.max(over + it)) if len(over) else it)
            out[ps.label] = {"mm": mm, "index": k, "interference": it,
                             "strain": worst / size if size > 0 else 0.0}
        return out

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
                  + "; ".join(f"{p.label}: {len(p.nodes1)}"
                              + (" mortar" if p.discretization == "mortar" else "")
                              for p in self.pairs) + "]")
        else:
            s += ", no contact pairs"
        fr = sc.contact.friction
        s += f"; mu = {', '.join(fr.labels)}; {count(sc.load.increments, 'load increment', 'load increments')}"
        if sc.load.steps:
            s += (f" in {count(len(sc.load.steps), 'step', 'steps')} ["
                  + "; ".join(f"{st.name}: {st.increments} over time {st.time:g}"
                              for st in sc.load.steps) + "]")
        return s + "."


# --------------------------------------------------------------------------
def make_mesh(spec, memory_limit_mb: float | None = None) -> "_core.Mesh":
    """The core mesh of a RectangleMesh or FileMesh spec; ``memory_limit_mb``
    (the scene's ``solver.memory_limit_mb``) bounds a rectangle's mesh (None: the
    core's default), as it bounds the rest of the problem."""
    if isinstance(spec, FileMesh):
        d = spec.data
        return _core.Mesh(d.coords, d.elements, d.boundaries)
    kw = {} if memory_limit_mb is None else {"memory_limit_mb": memory_limit_mb}
    return _core.Mesh.rectangle(spec.x[0], spec.x[1], spec.y[0], spec.y[1], spec.nx, spec.ny,
                                spec.grading_x, spec.grading_y, spec.element, **kw)


def make_body(spec: BodySpec, materials: dict[str, MaterialSpec],
              calls: list[tuple[str, tuple, dict]] | None = None, *,
              memory_limit_mb: float | None = None) -> "_core.Body":
    """A core Body with every boundary condition of ``spec`` applied: ``calls``, the
    body's entry of :attr:`LoadPlan.body_calls <thermocontact.history.LoadPlan>`
    (None: the body's loads in a single step, without named amplitudes);
    ``memory_limit_mb``: see :func:`make_mesh`."""
    m = materials[spec.material]
    form: dict = {}  # only what differs from the core's defaults (plane strain, T_ref = 0)
    if spec.formulation != "plane_strain":
        form["formulation"] = spec.formulation
    if spec.thickness is not None:
        form["thickness"] = spec.thickness
    if spec.t_ref != 0.0:
        form["t_ref"] = spec.t_ref
    body = _core.Body(spec.name, make_mesh(spec.mesh, memory_limit_mb), _core.Material(m.E, m.nu, m.k, m.alpha),
                      spec.gauss, **form)
    if calls is None:
        from types import SimpleNamespace

        from .scene import LoadSpec

        one = SimpleNamespace(source="<body>", load=LoadSpec(), bodies=(spec,), rigid={},
                              contact=SimpleNamespace(pairs=()))
        calls = load_plan(one).body_calls[spec.name]
    for method, args, kwargs in calls:
        getattr(body, method)(*args, **kwargs)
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
                ids2: np.ndarray | None = None, *,
                names: tuple[str, str] = ("boundary1", "boundary2")) -> tuple[np.ndarray, str | None]:
    """Partner (index into X2) of every point of X1 at equal tangential position s = x.t.

    Returns (partner (p1,), problem) where ``problem`` is None or the text of
    the first violation: an X1 point without a partner within ``tol``, two X1
    points sharing a partner, or an X2 point inside X1's span left unmatched.
    ``ids1``/``ids2`` (mesh node ids of the points) are what the text lists,
    ``names`` what it calls the two sets of points."""
    b1, b2 = names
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
        return partner, (f"{b1} nodes without a partner on {b2} "
                         f"(within {tol:.3g} mm along the tangent): {_list(np.flatnonzero(bad), X1, ids1)}")
    u, cnt = np.unique(partner, return_counts=True)
    if np.any(cnt > 1):
        dup = np.flatnonzero(np.isin(partner, u[cnt > 1]))
        return partner, f"{b1} nodes sharing one partner on {b2}: {_list(dup, X1, ids1)}"
    inside = (s2 >= s1.min() - tol) & (s2 <= s1.max() + tol)
    inside[partner] = False
    if np.any(inside):
        return partner, (f"{b2} nodes inside {b1}'s span without a partner "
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
    lp = load_plan(scene)
    bodies = [make_body(b, scene.materials, lp.body_calls[b.name],
                        memory_limit_mb=scene.solver.memory_limit_mb) for b in scene.bodies]
    if prepare is not None:
        prepare(bodies)
    lim = scene.solver.memory_limit_mb
    problem = _core.Problem(bodies) if lim is None else _core.Problem(bodies, lim)
    pairs = []
    for i, ps in enumerate(scene.contact.pairs):
        path = f"contact.pairs[{i}]"
        pair = _pair_set(scene, bodies, ps, path)
        kw: dict = {}
        if ps.thermal.law != "perfect":
            kw["thermal"] = ps.thermal.core()
        if lp.gap_change[i] is not None:
            kw["gap_change"] = lp.gap_change[i]
        if isinstance(pair, _MortarPlan):
            pair = _add_mortar(problem, pair, kw, scene, bodies, path)
        else:
            if pair.rigid is not None:
                kw["rigid_temperature"] = lp.rigid_temperature[pair.rigid]
                if lp.rigid_motion[pair.rigid] is not None:
                    kw["rigid_motion"] = lp.rigid_motion[pair.rigid]
            problem.add_pairs(pair.body1, pair.nodes1, pair.body2, pair.nodes2,
                              pair.normals, pair.gaps, **kw)
        pairs.append(pair)
    return BuiltProblem(scene, problem, bodies, pairs, lp)


#: the same under their shorter names, which scripts import
Built = BuiltProblem
build = build_problem


def _pair_set(scene: Scene, bodies: list, ps: PairSpec, path: str) -> PairSet | _MortarPlan:
    if ps.rigid is None:
        return _body_pairs(scene, bodies, ps, path)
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

    rb = scene.rigid[ps.rigid]
    if isinstance(rb, RigidPlane):
        m = np.asarray(rb.normal)
        gaps = (X1 - np.asarray(rb.point)) @ m
        normals = np.broadcast_to(0.0 - m, (p, 2)).copy()  # 0.0 - m: no -0.0
    else:
        normals, gaps = _cylinder(rb, X1, n1, straight, given, scene.source, path)
    label = f"{ps.body1}.{ps.boundary1} - {ps.rigid}"
    gaps = _given_gaps(scene, ps, m1, nodes1, gaps, path)
    return PairSet(label, i1, None, ps.rigid, nodes1, None, normals,
                   np.ascontiguousarray(gaps, dtype=float))


def _given_gaps(scene: Scene, ps: PairSpec, m1: "_core.Mesh", nodes1: np.ndarray, gaps: np.ndarray,
                path: str) -> np.ndarray:
    """The pair set's ``gap`` (one number) or gap table in place of the geometric gaps."""
    if ps.gap is not None:
        return np.full(len(nodes1), ps.gap)
    if ps.gap_table is not None:
        return _gap_table(m1, ps.boundary1, nodes1, ps.gap_table, scene.source, f"{path}.gap")
    return gaps


def _body_pairs(scene: Scene, bodies: list, ps: PairSpec, path: str) -> PairSet | _MortarPlan:
    """A body-body pair set: node-to-node pairs when the discretization allows them
    and the nodes match (body 1's nodes first, then body 2's unless ``slave``
    says which), else the plan of a mortar set."""
    i1, i2 = scene.body_index(ps.body1), scene.body_index(ps.body2)
    m1, m2 = bodies[i1].mesh, bodies[i2].mesh
    given = None if ps.normal is None else np.asarray(ps.normal, dtype=float)
    if ps.discretization != "mortar":
        sides = [ps.slave] if ps.slave is not None else ([1] if ps.gap_table is not None else [1, 2])
        problems = []
        for side in sides:
            res = _node_pairs(scene, bodies, ps, path, side, given)
            if isinstance(res, PairSet):
                return res
            problems.append(res)
        if ps.discretization == "node":
            key, text = problems[0]
            if len(problems) > 1 and problems[1][0] == path:
                text += f"; nor do body2's nodes match (slave = 2): {problems[1][1]}"
            raise SceneError(scene.source, key, text + ' (node ids 0-based); discretization = "mortar" '
                                                       "pairs non-matching meshes")
        if ps.gap is not None or ps.gap_table is not None:
            key, text = problems[0]
            raise SceneError(scene.source, f"{path}.gap",
                             f"the nodes do not match ({text}; node ids 0-based), so the pairs are "
                             "mortar pairs, which take their weighted gaps from the geometry: give an "
                             "interference (interference = delta) instead of a gap, or make the nodes match")
    slave = ps.slave or _finer_side(m1, ps.boundary1, m2, ps.boundary2, scene.source, path)
    sides = {1: (i1, ps.body1, ps.boundary1), 2: (i2, ps.body2, ps.boundary2)}
    (si, sname, sb), (mi, mname, mb) = sides[slave], sides[3 - slave]
    normal = None
    if given is not None:
        n = given if slave == 1 else 0.0 - given
        normal = (float(n[0]), float(n[1]))
    return _MortarPlan(f"{sname}.{sb} - {mname}.{mb}", slave, si, sb, mi, mb, normal,
                       ps.search_distance)


def _node_pairs(scene: Scene, bodies: list, ps: PairSpec, path: str, side: int,
                given: np.ndarray | None) -> PairSet | tuple[str, str]:
    """Node-to-node pairs of side ``side``'s boundary nodes (1: body1's, today's
    pairs) against the other side's, or (key, problem) when they do not match."""
    sides = {1: (ps.body1, ps.boundary1, "boundary1"), 2: (ps.body2, ps.boundary2, "boundary2")}
    (na, ba, ka), (nb, bb, kb) = sides[side], sides[3 - side]
    ia, ib = scene.body_index(na), scene.body_index(nb)
    ma, mb = bodies[ia].mesh, bodies[ib].mesh
    nodes1 = np.asarray(ma.boundary_nodes(ba), dtype=np.int64)
    X1 = ma.coords[nodes1]
    p = len(nodes1)
    try:
        n1, straight = boundary_normal(ma, ba)
    except ValueError as e:
        raise SceneError(scene.source, f"{path}.{ka}", str(e)) from None
    cand = np.asarray(mb.boundary_nodes(bb), dtype=np.int64)
    X2all = mb.coords[cand]
    if given is None and not straight:
        return (f"{path}.{ka}", f"boundary '{ba}' of body '{na}' is not straight: "
                                "give the pair normal explicitly (normal = [nx, ny])")
    n = n1 if given is None else (given if side == 1 else 0.0 - given)
    t = np.array([-n[1], n[0]])
    tol = ps.tolerance if ps.tolerance is not None else 1e-6 * max(_size(ma.coords), _size(mb.coords))
    partner, problem = match_nodes(X1, X2all, t, tol, nodes1, cand, names=(ka, kb))
    if problem is not None:
        return (path, problem)
    nodes2 = cand[partner]
    gaps = (mb.coords[nodes2] - X1) @ n
    normals = np.broadcast_to(n, (p, 2)).copy()
    label = f"{na}.{ba} - {nb}.{bb}"
    if side == 1:
        gaps = _given_gaps(scene, ps, ma, nodes1, gaps, path)
    elif ps.gap is not None:
        gaps = np.full(p, ps.gap)
    return PairSet(label, ia, ib, None, nodes1, nodes2, normals,
                   np.ascontiguousarray(gaps, dtype=float), "node", side)


def _finer_side(m1: "_core.Mesh", b1: str, m2: "_core.Mesh", b2: str, source: str, path: str) -> int:
    """The default mortar slave: the side with more boundary nodes where the two
    boundaries overlap along the contact tangent (the finer side); 1 on a tie."""
    try:
        n, _ = boundary_normal(m1, b1)
    except ValueError as e:
        raise SceneError(source, f"{path}.boundary1", str(e)) from None
    t = np.array([-n[1], n[0]])
    s1 = m1.coords[m1.boundary_nodes(b1)] @ t
    s2 = m2.coords[m2.boundary_nodes(b2)] @ t
    tol = 1e-9 * max(_size(m1.coords), _size(m2.coords))
    c1 = int(np.count_nonzero((s1 >= s2.min() - tol) & (s1 <= s2.max() + tol)))
    c2 = int(np.count_nonzero((s2 >= s1.min() - tol) & (s2 <= s1.max() + tol)))
    return 2 if c2 > c1 else 1


_MORTAR_NODE = re.compile(r"slave node (\d+)")


def _add_mortar(problem: "_core.Problem", plan: _MortarPlan, kw: dict, scene: Scene, bodies: list,
                path: str) -> PairSet:
    """``Problem.add_mortar`` for ``plan``; its errors become SceneErrors at the pair
    set's key, naming the slave and master (body.boundary) and the slave node."""
    sm = bodies[plan.slave_body].mesh
    try:
        rep = dict(problem.add_mortar(plan.slave_body, plan.slave_boundary, plan.master_body,
                                      plan.master_boundary, normal=plan.normal,
                                      search_distance=plan.search_distance, **kw))
    except _core.ContactError as e:
        msg = str(e)
        if not msg.startswith("mortar "):
            raise
        prefix = f"mortar slave '{plan.slave_boundary}' against master '{plan.master_boundary}': "
        reason = msg[len(prefix):] if msg.startswith(prefix) else msg

        def where(m: re.Match) -> str:
            k = int(m.group(1))
            x, y = sm.coords[k] if k < sm.n_nodes else (float("nan"), float("nan"))
            return f"slave node {k} ({x:.6g}, {y:.6g})"

        reason = _MORTAR_NODE.sub(where, reason, count=1)
        if "no slave node has a master" in reason:
            reason += _overlap_hint(sm, plan.slave_boundary, bodies[plan.master_body].mesh,
                                    plan.master_boundary)
        sname, mname = plan.label.split(" - ")
        raise SceneError(scene.source, path, f"mortar pairs of slave {sname} (slave = {plan.slave}) "
                                             f"against master {mname}: {reason} (node ids 0-based)") from None
    nodes = np.asarray(rep.get("slave_nodes", ()), dtype=np.int64)
    if len(nodes) != rep["pairs"]:
        raise RuntimeError("the core's add_mortar does not report its slave nodes: rebuild the extension")
    normals = np.asarray(rep["normals"], dtype=float).reshape(len(nodes), 2)
    gaps = np.asarray(rep["gaps"], dtype=float).reshape(len(nodes))
    return PairSet(plan.label, plan.slave_body, plan.master_body, None, nodes, None, normals, gaps,
                   "mortar", plan.slave, rep)


def _overlap_hint(ms: "_core.Mesh", bs: str, mm: "_core.Mesh", bm: str) -> str:
    """Where the two boundaries lie, for the error of a mortar set without overlap."""
    def box(m, b):
        X = m.coords[m.boundary_nodes(b)]
        lo, hi = X.min(axis=0), X.max(axis=0)
        return f"x in [{lo[0]:.6g}, {hi[0]:.6g}], y in [{lo[1]:.6g}, {hi[1]:.6g}]"
    return (f": the boundaries do not overlap along the slave's normals (slave '{bs}': {box(ms, bs)}; "
            f"master '{bm}': {box(mm, bm)})")


def _gap_table(mesh: "_core.Mesh", boundary: str, nodes: np.ndarray, table: GapTable,
               source: str, path: str) -> np.ndarray:
    """The gap of every node of ``nodes`` (boundary1's, in order) from a gap table."""
    key = f"{path}.{table.coordinate}"
    if table.coordinate == "node":
        ids = np.asarray(table.at, dtype=np.int64)
        missing = np.setdiff1d(nodes, ids)
        extra = np.setdiff1d(ids, nodes)
        if len(extra):
            raise SceneError(source, key, f"nodes not on boundary '{boundary}': "
                                          f"{', '.join(map(str, extra[:10]))} (node ids 0-based)")
        if len(missing):
            raise SceneError(source, key, f"every node of boundary '{boundary}' needs a gap; missing: "
                                          f"{', '.join(map(str, missing[:10]))}"
                                          + (f", ... ({len(missing) - 10} more)" if len(missing) > 10 else "")
                                          + " (node ids 0-based)")
        value = dict(zip(ids.tolist(), table.value))
        return np.array([value[int(n)] for n in nodes], dtype=float)
    X = mesh.coords[nodes]
    if table.coordinate == "s":
        coord = _arc_length(mesh, boundary, nodes, source, key)
    else:
        coord = X[:, 0 if table.coordinate == "x" else 1]
    at = np.asarray(table.at)
    tol = 1e-9 * max(_size(mesh.coords), 1.0)
    if coord.min() < at[0] - tol or coord.max() > at[-1] + tol:
        raise SceneError(source, key, f"the table covers [{at[0]:g}, {at[-1]:g}] but boundary "
                                      f"'{boundary}' spans [{coord.min():g}, {coord.max():g}]: "
                                      "the gap must be given along all of it")
    return np.interp(coord, at, np.asarray(table.value))


def _arc_length(mesh: "_core.Mesh", boundary: str, nodes: np.ndarray, source: str,
                key: str) -> np.ndarray:
    """Arc length (mm) of each node along the chain of boundary nodes, from the end
    of smallest x (then smallest y)."""
    E = mesh.boundary_edges(boundary)
    adjacent = {frozenset((int(a), int(b))) for e in E for a, b in zip(e[:-1], e[1:])}
    if any(frozenset((int(a), int(b))) not in adjacent for a, b in zip(nodes[:-1], nodes[1:])):
        raise SceneError(source, key, f"boundary '{boundary}' is not one chain of edges: the arc "
                                      "length s is not defined (give the gap over x, y or node)")
    X = mesh.coords[nodes]
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(X, axis=0).T))])
    (x0, y0), (x1, y1) = X[0], X[-1]
    tol = 1e-9 * max(_size(mesh.coords), 1.0)
    if x1 < x0 - tol or (abs(x1 - x0) <= tol and y1 < y0):
        s = s[-1] - s
    return s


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

