"""The contact invariants every solved friction case must satisfy.

:func:`violations` lists, as text, every invariant that some increment of a
:class:`~thermocontact.results.Results` breaks; :func:`check_results` raises
:class:`InvariantError` with that list. Checked at every increment:

* every field finite, and the LCP residual <= ``residual``;
* P >= 0; Coulomb |S_T| <= mu P; slipping pairs at |S_T| = mu P, their friction
  force against their slip; sticking pairs without slip;
* open pairs: P = Q = 0 exactly (Q: unless a gap conductance applies), S_T = 0,
  gap >= 0; closed pairs: gap = 0;
* T1 = T2 at closed pairs that conduct perfectly (body-body, or a rigid body
  with a temperature, under the default thermal law 'perfect') when the problem
  is thermal; at pairs of another law Q = h A (T1 - T2), h evaluated from the
  scene's law (:func:`law_conductance`: h(p) closed, the gap law's h_g(g) or 0
  open, 0 insulated) to ``heat`` x max |Q|;
* every body in equilibrium: support reactions + external loads + contact
  forces = 0 in x and y (axisymmetric bodies: in y, the axial direction), and
  the artificial supports of free rigid-body modes unloaded.

Tolerances are relative to the data: forces to the largest of the contact
forces, the reactions, the loads and each body's internal force scales E |u|
and E alpha |T| L (L: the model size); lengths to L; temperatures to the
largest |T|. Round-off of a zero force is relative to that force scale.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .build import BuiltProblem
from .history import plan
from .results import Results
from .scene import Scene

__all__ = ["Tolerances", "InvariantError", "violations", "check_results", "external_force",
           "pair_tangents", "law_conductance"]

#: outward normals of a rectangle's sides
_SIDES = {"bottom": (0.0, -1.0), "top": (0.0, 1.0), "left": (-1.0, 0.0), "right": (1.0, 0.0)}


@dataclass(frozen=True)
class Tolerances:
    """Relative tolerances of :func:`violations` (see the module docstring)."""

    residual: float = 1e-9     # LCP residual, absolute
    coulomb: float = 1e-9      # |S_T| against mu P, relative
    force_slack: float = 1e-12  # a zero force, relative to the force scale
    force: float = 1e-8        # equilibrium, relative to the force scale
    temperature: float = 1e-6  # T1 = T2, relative to max |T| (at least 1 degC)
    length: float = 1e-10      # gap, relative to the model size
    slip: float = 1e-10        # slip of sticking pairs, relative to the model size
    heat: float = 1e-6         # Q = h A (T1 - T2) of a conductance law, relative to max |Q|


class InvariantError(ValueError):
    """Some increment of a solved case breaks a contact invariant; ``violations``
    lists them as text."""

    def __init__(self, violations: Sequence[str]) -> None:
        self.violations = list(violations)
        more = f" (+{len(self.violations) - 10} more)" if len(self.violations) > 10 else ""
        super().__init__("; ".join(self.violations[:10]) + more)


def pair_tangents(normals: np.ndarray) -> np.ndarray:
    """The core's pair tangents: (-n_y, n_x), flipped so that t_x > 0 (or t_y > 0)."""
    t = np.column_stack([-normals[:, 1], normals[:, 0]])
    flip = ~((t[:, 0] > 1e-14) | ((np.abs(t[:, 0]) <= 1e-14) & (t[:, 1] > 0.0)))
    t[flip] *= -1.0
    return t


def _edge_integrals(mesh, boundary: str, axisymmetric: bool) -> tuple[np.ndarray, float]:
    """(∫ n ds, ∫ ds) over a boundary of a core mesh with straight edges, n the
    outward normal (away from the element the edge belongs to); axisymmetric:
    both weighted by 2 pi r."""
    X = np.asarray(mesh.coords)
    E = np.asarray(mesh.elements)
    owner: dict = {}
    for e, conn in enumerate(E):
        corners = conn[:4]
        for a, b in zip(corners, np.roll(corners, -1)):
            owner[(min(a, b), max(a, b))] = e
    nds, length = np.zeros(2), 0.0
    be = mesh.boundary_edges   # a core Mesh's method or a results mesh's dict
    for edge in np.asarray(be[boundary] if isinstance(be, dict) else be(boundary)):
        # the edge's two corners (a Q8 edge lists its midside node too, in either place)
        ends = [(int(u), int(v)) for i, u in enumerate(edge) for v in edge[i + 1:]]
        a, b = next(((u, v) for u, v in ends if (min(u, v), max(u, v)) in owner), ends[0])
        d = X[b] - X[a]
        n = np.array([d[1], -d[0]])
        e = owner.get((min(a, b), max(a, b)))
        if e is not None and np.dot(n, (X[a] + X[b]) / 2 - X[E[e][:4]].mean(axis=0)) < 0:
            n = -n
        w = 2.0 * np.pi * (X[a, 0] + X[b, 0]) / 2 if axisymmetric else 1.0
        nds += w * n
        length += w * float(np.hypot(*d))
    return nds, length


def external_force(scene: Scene, body: str, lam: float,
                   amps: np.ndarray | None = None, terms: dict | None = None,
                   mesh=None) -> np.ndarray:
    """Resultant (x, y) in N/mm of the tractions and pressures on a body at load
    factor ``lam`` of a single step, or at the channel amplitudes ``amps`` (a row
    of the history's amplitudes, :mod:`thermocontact.history`); ``terms``: the
    scene's ``plan(scene).terms`` if already at hand. A rectangle from its corners;
    a mesh file from ``mesh`` (the body's core mesh: its boundary edges, taken
    straight). Plane stress: N, over the thickness; axisymmetric: N over the
    circumference, the axial (y) component only being a resultant."""
    spec = scene.body(body)
    if spec.traction and not hasattr(spec.mesh, "x") and mesh is None:
        raise ValueError(f"external_force: body '{body}' is read from a file; pass its mesh")
    if amps is None:
        amps = np.array([1.0, lam])
    if terms is None:
        terms = plan(scene).terms if spec.traction else {}

    def at(key: str) -> float:
        return sum(v * (amps[c] if c < len(amps) else 0.0) for c, v in terms[key])

    f = np.zeros(2)
    for i, t in enumerate(spec.traction):
        key = f"bodies.{body}.traction[{i}]"
        nds, length = _boundary_integrals(spec, t.boundary, mesh)
        if t.pressure is not None:
            f -= at(f"{key}.pressure") * nds
        else:
            f += np.array([at(f"{key}.tx"), at(f"{key}.ty")]) * length
    return f


def _boundary_integrals(spec, boundary: str, mesh) -> tuple[np.ndarray, float]:
    """(∫ n ds, ∫ ds) over one boundary of a body: a rectangle's side from its
    corners, a mesh file's boundary from ``mesh``; plane stress times the
    thickness, axisymmetric over the circumference (a face z = const is a disc
    ring, a face r = const a cylinder, whose radial resultant has no meaning)."""
    m = spec.mesh
    axi = spec.formulation == "axisymmetric"
    if hasattr(m, "x"):
        L = (m.x[1] - m.x[0]) if boundary in ("top", "bottom") else (m.y[1] - m.y[0])
        if axi:
            r = m.x[0] if boundary == "left" else m.x[1]
            L = np.pi * (m.x[1] ** 2 - m.x[0] ** 2) if boundary in ("top", "bottom") else 2.0 * np.pi * r * L
        nds, length = np.asarray(_SIDES[boundary], float) * L, L
    else:
        nds, length = _edge_integrals(mesh, boundary, axi)
    scale = spec.thickness if spec.formulation == "plane_stress" else 1.0
    return nds * scale, length * scale


def _amplitudes(r: Results, scene: Scene) -> np.ndarray:
    """The channel amplitudes (K, C) of the increments of ``r``: the scene's history
    when it has r's increments, else the single-step ramp at r's load factors."""
    lp = plan(scene)
    if lp.increments == r.increments:
        return lp.history()["amplitudes"]
    return np.column_stack([np.ones(r.increments), r.load_factor])


def model_size(built: BuiltProblem) -> float:
    """The largest extent (mm) of any body along x or y."""
    return max(float(np.ptp(b.mesh.coords, axis=0).max()) for b in built.bodies)


def violations(results: Results | Sequence[Results], built: BuiltProblem, *,
               scene: Scene | None = None, size: float | None = None,
               tol: Tolerances = Tolerances(), residual: bool = True,
               friction_direction: bool = True) -> list[str]:
    """Every violated invariant of the solved case(s) ``results`` of ``built``, as
    text (empty: all hold). ``scene`` (default ``built.scene``) gives the loads;
    ``size`` the model size (default :func:`model_size`); ``residual=False`` skips
    the LCP residual (to judge a solution the core's verification rejected);
    ``friction_direction=False`` skips the check that slipping pairs' friction
    opposes their slip."""
    rs = [results] if isinstance(results, Results) else list(results)
    scene = built.scene if scene is None else scene
    size = model_size(built) if size is None else size
    pairs = _Pairs(built, scene)
    bad: list[str] = []
    for r in rs:
        amps = _amplitudes(r, scene)
        for k in range(r.increments):
            bad += _increment(r, k, f"mu={r.mu_label} increment {k + 1}", pairs, scene, size,
                              tol, residual, friction_direction, amps[k])
    return bad


def check_results(results: Results | Sequence[Results], built: BuiltProblem, **kw) -> None:
    """Raise :class:`InvariantError` unless every invariant holds (keywords as for
    :func:`violations`)."""
    bad = violations(results, built, **kw)
    if bad:
        raise InvariantError(bad)


class _Pairs:
    """Per pair of ``built``: normal, tangent, body on each side (-1: rigid) and
    whether it conducts heat."""

    def __init__(self, built: BuiltProblem, scene: Scene) -> None:
        self.terms = plan(scene).terms
        ps = built.pairs
        if ps:
            self.normals = np.concatenate([p.normals for p in ps])
            self.side1 = np.concatenate([np.full(len(p.nodes1), p.body1) for p in ps])
            self.side2 = np.concatenate([np.full(len(p.nodes1), -1 if p.body2 is None else p.body2)
                                         for p in ps])
            conducts = [p.body2 is not None or scene.rigid[p.rigid].temperature is not None for p in ps]
            law = [scene.contact.pairs[i].thermal if i < len(scene.contact.pairs) else None
                   for i in range(len(ps))]
            self.thermal = np.concatenate([
                np.full(len(p.nodes1), conducts[i] and (law[i] is None or law[i].law == "perfect"))
                for i, p in enumerate(ps)])
            # the law of each pair that follows one other than 'perfect' (None: perfect or adiabatic)
            self.laws = [law[i] if conducts[i] and law[i] is not None and law[i].law != "perfect" else None
                         for i, p in enumerate(ps) for _ in range(len(p.nodes1))]
        else:
            self.normals = np.zeros((0, 2))
            self.side1 = self.side2 = np.zeros(0, int)
            self.thermal = np.zeros(0, bool)
            self.laws = []
        self.gap_conducts = np.array([lw is not None and lw.gap is not None for lw in self.laws], bool)
        self.tangents = pair_tangents(self.normals)
        self.thermal_problem = (any(b.temperature or b.heat_flux or b.convection for b in scene.bodies)
                                or any(r.temperature not in (None, 0.0) for r in scene.rigid.values()))


def _increment(r: Results, k: int, inc: str, pairs: _Pairs, scene: Scene, size: float,
               tol: Tolerances, residual: bool, friction_direction: bool,
               amps: np.ndarray) -> list[str]:
    bad = _finite(r, k, inc)
    if residual and not r.residual[k] <= tol.residual:
        bad.append(f"{inc}: LCP residual {r.residual[k]:.3e} > {tol.residual:g}")
    if r.n_pairs == 0:
        return bad
    fscale = _force_scale(r, k, scene, size, amps, pairs.terms)
    bad += _contact_laws(r, k, inc, tol.force_slack * fscale, tol.length * size,
                         tol.slip * size, tol, friction_direction, pairs.gap_conducts)
    if pairs.thermal_problem:
        bad += _thermal_continuity(r, k, inc, pairs, tol)
        bad += _thermal_laws(r, k, inc, pairs, tol)
    bad += _equilibrium(r, k, inc, pairs, scene, tol.force * fscale, amps)
    return bad


def _finite(r: Results, k: int, inc: str) -> list[str]:
    arrays = {"P": r.P[k], "S_T": r.S_T[k], "Q": r.Q[k], "gap": r.gap[k], "slip": r.slip[k]}
    for b in r.bodies:
        arrays.update({f"{b.name}.u": b.u[k], f"{b.name}.T": b.T[k],
                       f"{b.name}.stress": b.stress[k], f"{b.name}.reaction": b.reaction[k]})
    return [f"{inc}: {key} has non-finite values" for key, a in arrays.items()
            if not np.all(np.isfinite(a))]


def _force_scale(r: Results, k: int, scene: Scene, size: float, amps: np.ndarray,
                 terms: dict) -> float:
    """The contact forces, the loads, and the internal forces E u and E alpha T L of
    every body: round-off of a zero force is relative to these."""
    fscale = max(float(np.abs(r.P[k]).sum()), float(np.abs(r.S_T[k]).sum()), 1e-300)
    for spec, b in zip(scene.bodies, r.bodies):
        m = scene.materials[spec.material]
        fscale = max(fscale, float(np.abs(b.reaction[k]).max()),
                     float(np.abs(external_force(scene, spec.name, 0.0, amps, terms,
                                                 r.meshes.get(spec.name))).max()),
                     m.E * float(np.abs(b.u[k]).max()),
                     m.E * abs(m.alpha) * float(np.abs(b.T[k]).max()) * size)
    return fscale


def _first(mask: np.ndarray) -> list[int]:
    return np.flatnonzero(mask)[:8].tolist()


def _contact_laws(r: Results, k: int, inc: str, ftol: float, lscale: float, sscale: float,
                  tol: Tolerances, friction_direction: bool, gap_conducts: np.ndarray) -> list[str]:
    """Signorini and Coulomb at every pair, consistent with its status."""
    mu = r.mu
    P, S, Q, gap, slip, st = r.P[k], r.S_T[k], r.Q[k], r.gap[k], r.slip[k], r.status[k]
    closed, stick, slipping, open_ = st > 0, st == 1, st == 2, st == 0
    bad = []
    if np.any(P < -ftol):
        bad.append(f"{inc}: negative P at pairs {_first(P < -ftol)}")
    over = np.abs(S) > mu * np.maximum(P, 0.0) * (1 + tol.coulomb) + ftol
    if np.any(over):
        i = int(np.flatnonzero(over)[0])
        bad.append(f"{inc}: Coulomb violated at pairs {_first(over)} "
                   f"(pair {i}: |S_T| = {abs(S[i]):.6e} > mu P = {mu * P[i]:.6e})")
    sl = slipping & (np.abs(np.abs(S) - mu * P) > tol.coulomb * (mu * P) + ftol)
    if np.any(sl):
        i = int(np.flatnonzero(sl)[0])
        bad.append(f"{inc}: slipping pairs {_first(sl)} below the friction "
                   f"limit (pair {i}: |S_T| = {abs(S[i]):.6e}, mu P = {mu * P[i]:.6e})")
    along = friction_direction & slipping & (np.abs(slip) > sscale) & (np.sign(slip) * S > ftol)
    if np.any(along):
        i = int(np.flatnonzero(along)[0])
        bad.append(f"{inc}: slipping pairs {_first(along)} with the friction force along "
                   f"the slip (pair {i}: S_T = {S[i]:.6e}, slip = {slip[i]:.3e} mm)")
    sk = stick & (np.abs(slip) > sscale)
    if np.any(sk):
        bad.append(f"{inc}: sticking pairs {_first(sk)} slip (max {np.abs(slip[sk]).max():.3e} mm)")
    # heat across an open gap is the gap conductance's (checked with the thermal laws)
    op = open_ & ((np.abs(P) > 0.0) | ((np.abs(Q) > 0.0) & ~gap_conducts) | (np.abs(S) > ftol))
    if np.any(op):
        bad.append(f"{inc}: open pairs {_first(op)} carry load or heat")
    if np.any(gap < -lscale):
        bad.append(f"{inc}: penetration at pairs {_first(gap < -lscale)} "
                   f"(min gap {gap.min():.3e} mm)")
    cg = closed & (np.abs(gap) > lscale)
    if np.any(cg):
        bad.append(f"{inc}: closed pairs {_first(cg)} with a gap "
                   f"(max {np.abs(gap[cg]).max():.3e} mm)")
    return bad


def _thermal_continuity(r: Results, k: int, inc: str, pairs: _Pairs, tol: Tolerances) -> list[str]:
    T1, T2 = r.T1[k], r.T2[k]
    tscale = max(1.0, max(float(np.nanmax(np.abs(b.T[k]))) for b in r.bodies))
    th = (r.status[k] > 0) & pairs.thermal & (np.abs(T1 - T2) > tol.temperature * tscale)
    if not np.any(th):
        return []
    i = int(np.flatnonzero(th)[0])
    return [f"{inc}: closed pairs {_first(th)} with T1 != T2 (pair {i}: {T1[i]:.9g} vs {T2[i]:.9g})"]


def _table(t, x: float) -> float:
    """Linear interpolation in rows (x, h), held beyond the ends."""
    xs, hs = zip(*t)
    return float(np.interp(x, xs, hs))


def law_conductance(law, closed: bool, p: float, g: float) -> float:
    """h (W/(mm^2 degC)) of a thermal contact law (scene_model.ThermalLaw) at the
    pressure p (MPa) of a closed pair or the gap g (mm) of an open one: the
    formulas of docs/scene_format.md, evaluated here independently of the core."""
    if law.law == "insulated":
        return 0.0
    if closed:
        p = max(p, 0.0)
        if law.table is not None:
            return _table(law.table, p)
        if law.h0 is not None:
            return law.h0 * (p / law.p0) ** law.m
        return float(law.h)
    gl = law.gap
    if gl is None:
        return 0.0
    g = max(g, 0.0)
    if gl.table is not None:
        return _table(gl.table, g)
    if gl.k_gas is not None:
        return gl.k_gas / (g + gl.g0)
    return float(gl.h)


def _thermal_laws(r: Results, k: int, inc: str, pairs: _Pairs, tol: Tolerances) -> list[str]:
    """Q = h A (T1 - T2) at every pair of a law other than 'perfect'."""
    idx = [i for i, lw in enumerate(pairs.laws) if lw is not None]
    if not idx:
        return []
    P, Q, gap, st, A = r.P[k], r.Q[k], r.gap[k], r.status[k], r.area
    jump = r.T1[k] - r.T2[k]
    want = np.zeros(len(Q))
    for i in idx:
        closed = bool(st[i] > 0)
        h = law_conductance(pairs.laws[i], closed, P[i] / A[i] if A[i] > 0 else 0.0, gap[i])
        want[i] = h * A[i] * jump[i]
    qscale = max(float(np.abs(Q).max(initial=0.0)), float(np.abs(want).max(initial=0.0)), 1e-300)
    sel = np.zeros(len(Q), bool)
    sel[idx] = True
    off = sel & (np.abs(Q - want) > tol.heat * qscale)
    if not np.any(off):
        return []
    i = int(np.flatnonzero(off)[0])
    return [f"{inc}: pairs {_first(off)} break their thermal contact law "
            f"(pair {i}: Q = {Q[i]:.6e}, h A (T1 - T2) = {want[i]:.6e})"]


def _equilibrium(r: Results, k: int, inc: str, pairs: _Pairs, scene: Scene, ftol: float,
                 amps: np.ndarray) -> list[str]:
    """Reactions + external loads + contact forces = 0 for every body."""
    bad = []
    fc = -r.P[k][:, None] * pairs.normals + r.S_T[k][:, None] * pairs.tangents
    for bi, (spec, b) in enumerate(zip(scene.bodies, r.bodies)):
        contact = fc[pairs.side1 == bi].sum(axis=0) - fc[pairs.side2 == bi].sum(axis=0)
        fext = external_force(scene, spec.name, 0.0, amps, pairs.terms, r.meshes.get(spec.name))
        tot = b.reaction[k] + fext + contact
        if spec.formulation == "axisymmetric":
            tot = np.array([0.0, tot[1]])  # radial forces balance the hoop stresses, not each other
        if np.abs(tot).max() > ftol:
            bad.append(f"{inc}: body '{b.name}' out of equilibrium: reaction "
                       f"{b.reaction[k].tolist()} + loads {fext.tolist()} + contact "
                       f"{contact.tolist()} = {tot.tolist()}")
    sr = r.extra.get("support_residual")
    if sr is not None and sr[k] > ftol:
        bad.append(f"{inc}: artificial supports carry {sr[k]:.3e} N/mm")
    return bad
