"""A scene as CalculiX input decks, to cross-check thermocontact with an independent FE code.

:func:`write_calculix` writes one deck per friction case of the scene,
``<folder>/mu_<label>/<scene>.inp`` (the folder names of ``thermocontact run``),
so that ``cd <folder>/mu_<label> && ccx -i <scene>`` solves that case. Each deck
is complete in itself (no include files); its header says which thermocontact
version and scene wrote it and which approximations it makes. Every deck is
assembled in memory first, so a scene with a feature that has no CalculiX
counterpart raises :class:`CalculixExportError` (a :class:`SceneError` naming the
key) before anything is written; each file is then written atomically
(:func:`thermocontact.files.atomic_file`), and nothing else in ``folder`` is
touched (results of an earlier ``ccx`` run stay).

Translation (units stay mm, N, MPa, degC, W; plane strain, thickness 1, so forces
are N/mm as in thermocontact), checked against CalculiX 2.20:

* mesh: nodes at z = 0; Q8 -> ``CPE8`` (3 x 3 Gauss points, like the core's default;
  ``gauss = 2`` -> ``CPE8R``), Q4 -> ``CPE4`` (2 x 2). CalculiX expands them into one
  layer of C3D20 / C3D8 elements held in plane strain by equations; the node
  and element numbers are the bodies' own, offset body after body (1-based).
* analysis: ``*COUPLED TEMPERATURE-DISPLACEMENT, STEADY STATE, DIRECT`` with
  n = ``load.increments`` x ``substeps`` fixed increments of length 1 over a
  step of length n (``INC`` = n + 1: CalculiX sums the increments as fractions of
  the step, n of them may fall 1e-16 short of its end, and it then tries one
  more); the amplitudes reach 1 at step time n, so the load factor is step
  time / n, k/N at the end of the scene's increment k.
  Initial and stress-free reference temperature 0 degC (``*INITIAL CONDITIONS``,
  ``*EXPANSION, ZERO=0``). CalculiX builds its surface-to-surface contact
  elements from the configuration at the start of an increment and keeps them
  through it, so a gap that closes within an increment carries no force until
  the next one (Example 2 touches at increment 8 in thermocontact, at 9 in
  CalculiX with the scene's 10 increments); ``substeps > 1`` shortens that lag.
* materials: ``*ELASTIC``, ``*EXPANSION``, ``*CONDUCTIVITY``.
* loads: a ramped value uses ``*AMPLITUDE`` ``RAMP`` (0 at t = 0, 1 at t = n), a
  constant one ``CONSTANT`` (1 throughout). Displacements: ``*BOUNDARY`` DOF 1 / 2
  on the boundary's node set; temperatures: ``*BOUNDARY`` DOF 11; pressures:
  ``*DLOAD`` ``P<face>``; tractions (tx, ty): the consistent nodal forces
  (``*CLOAD``, CalculiX 2.20 has no traction-vector face load); heat fluxes:
  ``*DFLUX`` ``S<face>``; convection: ``*FILM`` ``F<face>`` (the amplitude scales
  the ambient temperature, as in the core).
* rigid bodies (plane, cylinder; fixed in thermocontact): a strip of elements of
  body 1's kind behind the rigid surface, covering the contact boundary with a
  margin, every node held (DOFs 1, 2 and 11 at the rigid temperature, or at 0
  with no heat path for an adiabatic rigid body). Its contact face follows the
  plane, the parabola s^2/(2R) (``approximation = "parabolic"``) or the circle
  (``"exact"``, quadratic edges). CalculiX 2.20 has no analytical rigid surface
  for contact, and ``*RIGID BODY`` would only add a reference node to hold.
* contact: each pair set -> ``*CONTACT PAIR, TYPE=SURFACE TO SURFACE`` (penalty),
  slave = body 1's boundary1, master = body 2's boundary2 or the rigid strip;
  ``*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR`` with K = ``penalty`` x E / h
  (MPa/mm; E the largest Young's modulus of the pair, h the shortest slave edge),
  ``*FRICTION`` mu with stick slope ``stick`` x K (omitted for mu = 0), and
  ``*GAP CONDUCTANCE`` h_c = ``conductance`` x k / h (W/(mm^2 degC)) for "a closed
  pair conducts perfectly" (an open pair has no contact element: insulated). A
  ``gap`` override -> ``*CLEARANCE``.
* output: ``*NODE FILE`` U, NT, RF; ``*EL FILE`` S, HFL; ``*CONTACT FILE`` CDIS,
  CSTR (nodal contact pressure and shear in the .frd, every increment);
  ``*CONTACT PRINT`` CF (total contact force of each pair set in the .dat) and
  ``*NODE PRINT`` RF totals of each rigid strip.

Approximations (also in each deck's header): penalty contact (overclosure p/K,
elastic slip tau/stick slope while sticking) instead of thermocontact's exact
complementarity; surface-to-surface contact over the slave faces instead of
node-to-node pairs (the pairing ``tolerance`` has no role); a finite gap
conductance instead of perfect conduction (temperature jump q/h_c); and
CalculiX switches geometric nonlinearity on once gap conductance is present,
where thermocontact is small-strain. ``free_modes`` are left unsupported, so
the contact alone holds those motions, as in thermocontact. ``solver.*`` and
``output.*`` are thermocontact's own settings and have no CalculiX meaning.

A load history is not exported: more than one step, a step time other than 1,
named amplitudes, a load's ``start`` or ``step``, rigid-body motion, an
``interference``, a gap table and thermal contact laws other than 'perfect'
raise :class:`CalculixExportError` naming the key. A zero displacement or
temperature is held with the ``CONSTANT`` amplitude whatever its ramp (the same
load, as in the core).

Raised for what has no counterpart (key named in the message): a ``gauss``
order CalculiX does not integrate with, a pair ``normal`` that differs from
the geometry's, loads that CalculiX would replace rather than add (two
tractions on one node, two films on one face, ramped and constant loads of one
kind on one face), and names that collide once made CalculiX names.

:func:`export_command` is the ``thermocontact export SCENE.toml --calculix DIR``
entry point.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

import numpy as np

from ._core import __version__
from .build import BuiltProblem, PairSet, boundary_normal, build_problem
from .errors import SceneError
from .files import atomic_file, case_dirname
from .scene import RigidCylinder, RigidPlane, Scene, load_scene

__all__ = ["CalculixExportError", "write_calculix", "calculix_decks", "export_command",
           "DEFAULT_PENALTY", "DEFAULT_STICK", "DEFAULT_CONDUCTANCE", "CALCULIX_VERSION"]

#: the CalculiX version the decks were written for and checked with
CALCULIX_VERSION = "2.20"
#: K = DEFAULT_PENALTY x E / h (h: the shortest slave edge of the pair set)
DEFAULT_PENALTY = 50.0
#: stick slope = DEFAULT_STICK x K
DEFAULT_STICK = 0.1
#: h_c = DEFAULT_CONDUCTANCE x k / h
DEFAULT_CONDUCTANCE = 1e4
#: rigid strip: margin beyond the contact boundary's ends and thickness, as
#: fractions of its span along the tangent
RIGID_MARGIN = 0.1
RIGID_THICKNESS = 0.1
#: largest |n_given - n_geometric| of a body-body pair's explicit normal
NORMAL_TOL = 1e-6
#: CalculiX reads numbers as 20-character fields: 12 significant digits fit
_NUM = "{:.12g}"
_PER_LINE = 8


class CalculixExportError(SceneError):
    """A scene uses something that has no CalculiX counterpart (or that the
    export cannot express): ``<file>: <key.path>: <what and why>``."""


# --------------------------------------------------------------------------
def write_calculix(scene: Scene | str | Path, folder: str | Path, *,
                   penalty: float = DEFAULT_PENALTY, stick: float = DEFAULT_STICK,
                   conductance: float = DEFAULT_CONDUCTANCE, substeps: int = 1) -> list[Path]:
    """Write ``folder/mu_<label>/<scene>.inp`` for every friction case; returns the paths.

    ``penalty``, ``stick`` and ``conductance`` scale the contact stiffness, the
    stick slope and the gap conductance; ``substeps`` splits each of the scene's
    increments into that many CalculiX increments (module docstring). Raises
    :class:`CalculixExportError` before writing anything when the scene has no
    CalculiX counterpart, and SceneError for a scene thermocontact cannot build."""
    decks = calculix_decks(scene, penalty=penalty, stick=stick, conductance=conductance,
                           substeps=substeps)
    folder = Path(folder)
    out = []
    for rel, text in decks.items():
        path = folder / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_file(path, lambda tmp, t=text: tmp.write_text(t, encoding="ascii"))
        out.append(path)
    return out


def calculix_decks(scene: Scene | str | Path, *, penalty: float = DEFAULT_PENALTY,
                   stick: float = DEFAULT_STICK, conductance: float = DEFAULT_CONDUCTANCE,
                   substeps: int = 1) -> dict[str, str]:
    """The decks :func:`write_calculix` writes: relative path -> text."""
    sc = scene if isinstance(scene, Scene) else load_scene(scene)
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ValueError(f"substeps must be an integer >= 1, not {substeps!r}")
    for name, v in (("penalty", penalty), ("stick", stick), ("conductance", conductance)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a finite number > 0, not {v!r}")
    _check_history(sc)
    model = _Model(sc, build_problem(sc), penalty, stick, conductance)
    model.substeps = substeps
    job = _job_name(sc)
    return {f"{case_dirname(label)}/{job}.inp": model.deck(mu, label)
            for mu, label in zip(sc.contact.friction.mu, sc.contact.friction.labels)}


def export_command(scene_path: str | Path, calculix_dir: str | Path) -> int:
    """``thermocontact export SCENE.toml --calculix DIR``: write the decks, print
    one line per file and how to run them; 0 on success. Errors propagate (the CLI
    prints them as one line); nothing is written when the scene is rejected."""
    try:
        paths = write_calculix(scene_path, calculix_dir)
    except BaseException as e:
        if not hasattr(e, "thermocontact_written"):
            try:
                e.thermocontact_written = f"nothing was written to {calculix_dir}"  # type: ignore[attr-defined]
            except AttributeError:
                pass
        raise
    for p in paths:
        print(p)
    if paths:
        print(f"run one with: cd {paths[0].parent} && ccx -i {paths[0].stem}")
    return 0


def _check_history(sc: Scene) -> None:
    """Rejects what the decks do not translate: a load history beyond one step of
    time 1 with the ramp and constant presets, rigid motion, interference, gap
    tables and thermal contact laws."""
    def fail(key: str, what: str) -> CalculixExportError:
        return CalculixExportError(sc.source, key, f"{what}: the CalculiX export writes one static "
                                                   "step with RAMP and CONSTANT amplitudes only")

    for b in sc.bodies:
        if b.formulation != "plane_strain":
            raise CalculixExportError(sc.source, f"bodies.{b.name}.formulation",
                                      f"'{b.formulation}': the CalculiX export writes plane-strain "
                                      "elements (CPE8/CPE4) only")
        if b.t_ref != 0.0:
            raise CalculixExportError(sc.source, f"bodies.{b.name}.t_ref",
                                      f"t_ref = {b.t_ref:g}: the CalculiX export writes the initial "
                                      "temperature 0 as the stress-free one")
    if len(sc.load.steps) > 1:
        raise fail("steps", f"{len(sc.load.steps)} steps")
    if sc.load.steps and sc.load.steps[0].time != 1.0:
        raise fail("steps[0].time", f"a step time of {sc.load.steps[0].time:g}")
    for b in sc.bodies:
        for kind in ("displacement", "temperature", "traction", "heat_flux", "convection"):
            for i, e in enumerate(getattr(b, kind)):
                key = f"bodies.{b.name}.{kind}[{i}]"
                if e.amplitude is not None:
                    raise fail(f"{key}.amplitude", f"the amplitude table '{e.amplitude}'")
                if getattr(e, "start", 0.0) != 0.0:
                    raise fail(f"{key}.start", "a start value")
        seen: dict[tuple, str] = {}
        for kind, comps in (("displacement", ("x", "y")), ("temperature", ("value",))):
            for i, e in enumerate(getattr(b, kind)):
                for c in comps:
                    if getattr(e, c) is None:
                        continue
                    key = f"bodies.{b.name}.{kind}[{i}]"
                    if (kind, e.boundary, c) in seen:
                        raise CalculixExportError(
                            sc.source, key, f"a second {kind} of boundary '{e.boundary}' (also "
                            f"{seen[(kind, e.boundary, c)]}): thermocontact adds them, CalculiX's "
                            "*BOUNDARY replaces")
                    seen[(kind, e.boundary, c)] = key
    for name, rb in sc.rigid.items():
        key = f"rigid.{name}"
        if rb.temperature_amplitude is not None or rb.temperature_start != 0.0:
            raise fail(f"{key}.temperature", "a rigid temperature with an amplitude table or a start")
        if rb.motion:
            raise fail(f"{key}.motion", "a moving rigid body")
    for i, ps in enumerate(sc.contact.pairs):
        key = f"contact.pairs[{i}]"
        if ps.interference is not None:
            raise fail(f"{key}.interference", "an interference")
        if ps.gap_table is not None:
            raise fail(f"{key}.gap", "a gap table")
        if ps.thermal.law != "perfect":
            raise fail(f"{key}.thermal", f"the thermal law '{ps.thermal.law}'")


# --------------------------------------------------------------------------
_CCX_NAME = re.compile(r"[^A-Z0-9_]")


def _ident(*parts: str) -> str:
    """A CalculiX name (upper case; letters, digits and _ only)."""
    return _CCX_NAME.sub("_", "_".join(parts).upper())


def _job_name(sc: Scene) -> str:
    return re.sub(r"[^A-Za-z0-9_.+-]", "_", sc.name) or "scene"


def _num(v: float) -> str:
    s = _NUM.format(float(v))
    return "0" if s == "-0" else s


def _lines(values: Iterable, per_line: int = _PER_LINE) -> list[str]:
    v = [str(x) for x in values]
    return [", ".join(v[i:i + per_line]) for i in range(0, len(v), per_line)]


@dataclass
class _Body:
    name: str
    index: int
    kind: str
    etype: str
    node0: int          # 1-based number of node 0 minus 1
    elem0: int
    coords: np.ndarray
    elements: np.ndarray
    mesh: object
    faces: dict = field(default_factory=dict)  # boundary -> [(element number, face)]


class _Model:
    """Everything of the deck but the friction coefficient, checked once."""

    def __init__(self, sc: Scene, built: BuiltProblem, penalty: float, stick: float,
                 conductance: float) -> None:
        self.sc, self.built = sc, built
        self.penalty, self.stick_factor, self.conductance = penalty, stick, conductance
        self.names: dict[str, str] = {}      # CalculiX name -> key path it came from
        self.amplitudes: set[str] = set()
        self.bodies: list[_Body] = []
        n0 = e0 = 0
        for i, (spec, core) in enumerate(zip(sc.bodies, built.bodies)):
            m = core.mesh
            kind = m.kind
            etype = self._etype(spec, kind)
            b = _Body(spec.name, i, kind, etype, n0, e0, np.asarray(m.coords, float),
                      np.asarray(m.elements, np.int64), m)
            self._claim(_ident("N", spec.name), f"bodies.{spec.name}")
            for bd in m.boundary_names:
                self._claim(_ident("N", spec.name, bd), f"bodies.{spec.name}.mesh (boundary '{bd}')")
                self._claim(_ident("S", spec.name, bd), f"bodies.{spec.name}.mesh (boundary '{bd}')")
            self.bodies.append(b)
            n0 += len(b.coords)
            e0 += len(b.elements)
        self.n_nodes, self.n_elements = n0, e0
        self.rigid_nodes: list[tuple[float, float]] = []
        self.rigid_elements: list[tuple[str, list[int]]] = []
        self.pairs = [self._pair(i, ps, spec) for i, (ps, spec) in
                      enumerate(zip(built.pairs, sc.contact.pairs))]
        self.model_cards = self._mesh_cards() + self._material_cards() + self._contact_cards()
        self.step_cards = self._load_cards()

    # ---------------------------------------------------------------- checks
    def _claim(self, name: str, key: str) -> None:
        if name in self.names and self.names[name] != key:
            raise CalculixExportError(
                self.sc.source, key,
                f"its CalculiX name {name} is also that of {self.names[name]} (CalculiX names "
                "are upper case, letters, digits and _ only): rename one of them")
        self.names[name] = key

    def _etype(self, spec, kind: str) -> str:
        g = spec.gauss
        table = {("Q8", None): "CPE8", ("Q8", 3): "CPE8", ("Q8", 2): "CPE8R",
                 ("Q4", None): "CPE4", ("Q4", 2): "CPE4"}
        if (kind, g) not in table:
            raise CalculixExportError(
                self.sc.source, f"bodies.{spec.name}.gauss",
                f"{g} Gauss points per direction on {kind} elements has no CalculiX element "
                f"(CPE8: 3, CPE8R: 2, CPE4: 2)")
        return table[(kind, g)]

    # ---------------------------------------------------------------- faces
    def faces(self, b: _Body, boundary: str) -> list[tuple[int, int]]:
        """(element number, face 1..4) of each edge of a boundary, in its order."""
        if boundary not in b.faces:
            C = b.elements[:, :4]
            where = {}
            for e, c in enumerate(C):
                for f in range(4):
                    where[frozenset((int(c[f]), int(c[(f + 1) % 4])))] = (b.elem0 + e + 1, f + 1)
            edges = np.asarray(b.mesh.boundary_edges(boundary), np.int64)
            b.faces[boundary] = [where[frozenset((int(ed[0]), int(ed[-1])))] for ed in edges]
        return b.faces[boundary]

    def nset(self, b: _Body, boundary: str) -> str:
        return _ident("N", b.name, boundary)

    def surface(self, b: _Body, boundary: str) -> str:
        return _ident("S", b.name, boundary)

    def amp(self, ramp: bool) -> str:
        name = "RAMP" if ramp else "CONSTANT"
        self.amplitudes.add(name)
        return name

    # ---------------------------------------------------------------- pairs
    def _pair(self, i: int, ps: PairSet, spec) -> dict:
        key = f"contact.pairs[{i}]"
        # the scene's body1 and body2 (a set's pairs may sit on body 2's nodes: slave = 2,
        # or be mortar pairs; CalculiX pairs the two surfaces either way)
        i1 = self.sc.body_index(spec.body1)
        b1 = self.bodies[i1]
        E = self.sc.materials[self.sc.bodies[i1].material].E
        k = self.sc.materials[self.sc.bodies[i1].material].k
        X = b1.coords
        edges = np.asarray(b1.mesh.boundary_edges(spec.boundary1), np.int64)
        h = float(np.min(np.hypot(*(X[edges[:, -1]] - X[edges[:, 0]]).T)))
        slave = self.surface(b1, spec.boundary1)
        self._claim(slave, f"bodies.{b1.name}.mesh (boundary '{spec.boundary1}')")
        pair = {"key": key, "slave": slave, "slave_body": b1, "slave_boundary": spec.boundary1,
                "gap": spec.gap, "label": ps.label}
        thermal = True
        if ps.rigid is None:
            i2 = self.sc.body_index(spec.body2)
            b2 = self.bodies[i2]
            m2 = self.sc.materials[self.sc.bodies[i2].material]
            E, k = max(E, m2.E), max(k, m2.k)
            master = self.surface(b2, spec.boundary2)
            self._claim(master, f"bodies.{b2.name}.mesh (boundary '{spec.boundary2}')")
            pair.update(master=master, master_body=b2, master_boundary=spec.boundary2)
            if spec.normal is not None:
                n, straight = boundary_normal(b1.mesh, spec.boundary1)
                if not straight or np.hypot(*(np.asarray(spec.normal) - n)) > NORMAL_TOL:
                    raise CalculixExportError(
                        self.sc.source, f"{key}.normal",
                        f"the pair normal {list(spec.normal)} differs from boundary "
                        f"'{spec.boundary1}''s own outward normal: CalculiX takes the contact "
                        "normal from the surfaces' geometry, so it has no counterpart")
        else:
            rb = self.sc.rigid[ps.rigid]
            strip = _ident("RIGID", ps.rigid, f"P{i}")
            self._claim(strip, f"rigid.{ps.rigid}")
            self._claim("N" + strip, f"rigid.{ps.rigid}")
            self._claim("S" + strip, f"rigid.{ps.rigid}")
            first = len(self.rigid_elements)
            nodes = self._rigid_strip(strip, rb, ps, b1)
            pair.update(master="S" + strip, rigid=ps.rigid, strip=strip, strip_nodes=nodes,
                        strip_elements=list(range(first, len(self.rigid_elements))),
                        rigid_temperature=rb.temperature, rigid_ramp=rb.temperature_ramp)
            thermal = rb.temperature is not None
        K = self.penalty * E / h
        pair.update(K=K, stick=self.stick_factor * K, h_min=h, E=E, k=k,
                    hc=self.conductance * k / h if thermal else None,
                    interaction=_ident("SI", f"P{i}"))
        return pair

    def _rigid_strip(self, name: str, rb, ps: PairSet, b1: _Body) -> list[int]:
        """Append a strip of elements of body 1's kind behind the rigid surface; its
        face 1 (nodes 1-2) is the contact face. Returns its node numbers."""
        X1 = b1.coords[ps.nodes1]
        if isinstance(rb, RigidPlane):
            m = np.asarray(rb.normal, float)           # points at the body
            t = np.array([-m[1], m[0]])
            p = np.asarray(rb.point, float)
            s = (X1 - p) @ t

            def at(sv, d):                              # depth d behind the plane
                return p + sv * t - d * m
        elif rb.approximation == "parabolic":
            u = -ps.normals[0]
            t = np.array([-u[1], u[0]])
            R = rb.radius
            a = np.asarray(rb.center, float) + R * u
            s = (X1 - a) @ t

            def at(sv, d):
                return a + sv * t - (sv * sv / (2.0 * R) + d) * u
        else:
            c = np.asarray(rb.center, float)
            R = rb.radius
            r = X1 - c
            mid = r.mean(axis=0)
            if np.hypot(*mid) == 0.0:
                mid = r[0]
            u = mid / np.hypot(*mid)
            t = np.array([-u[1], u[0]])
            s = R * np.arctan2(r @ t, r @ u)            # arc length from the u direction

            def at(sv, d):
                th = sv / R
                return c + (R - d) * (math.cos(th) * u + math.sin(th) * t)
        s0, s1 = float(s.min()), float(s.max())
        span = max(s1 - s0, float(np.ptp(b1.coords, axis=0).max()) * 1e-3)
        s0, s1 = s0 - RIGID_MARGIN * span, s1 + RIGID_MARGIN * span
        if isinstance(rb, RigidCylinder) and rb.approximation == "exact":
            lim = math.pi * rb.radius * 0.95
            s0, s1 = max(s0, -lim), min(s1, lim)
        depth = RIGID_THICKNESS * span
        if isinstance(rb, RigidCylinder):
            depth = min(depth, 0.5 * rb.radius)
        n_el = max(len(ps.nodes1) - 1, 4)
        if b1.kind == "Q8":
            n_el = max(n_el // 2, 4)
        quad = b1.kind == "Q8"
        steps = 2 * n_el if quad else n_el
        rows = 3 if quad else 2
        base = self.n_nodes + len(self.rigid_nodes)
        grid = {}
        for j in range(rows):
            for ii in range(steps + 1):
                if quad and j == 1 and ii % 2 == 1:
                    continue                            # serendipity: no centre node
                x = at(s0 + (s1 - s0) * ii / steps, depth * j / (rows - 1))
                self.rigid_nodes.append((float(x[0]), float(x[1])))
                grid[(ii, j)] = base + len(self.rigid_nodes)
        for e in range(n_el):
            if quad:
                a = 2 * e
                conn = [grid[(a, 0)], grid[(a + 2, 0)], grid[(a + 2, 2)], grid[(a, 2)],
                        grid[(a + 1, 0)], grid[(a + 2, 1)], grid[(a + 1, 2)], grid[(a, 1)]]
            else:
                conn = [grid[(e, 0)], grid[(e + 1, 0)], grid[(e + 1, 1)], grid[(e, 1)]]
            self.rigid_elements.append((name, conn))
        return sorted(grid.values())

    # ---------------------------------------------------------------- cards
    def _mesh_cards(self) -> list[str]:
        L = ["**", "** ---- mesh: nodes (z = 0), elements, sets"]
        for b in self.bodies:
            L.append(f"** body '{b.name}': {b.kind}, {len(b.coords)} nodes "
                     f"{b.node0 + 1}-{b.node0 + len(b.coords)}, {len(b.elements)} elements "
                     f"{b.elem0 + 1}-{b.elem0 + len(b.elements)}")
            L.append(f"*NODE, NSET={_ident('N', b.name)}")
            L += [f"{b.node0 + i + 1}, {_num(x)}, {_num(y)}, 0" for i, (x, y) in enumerate(b.coords)]
        strips = {}
        for name, conn in self.rigid_elements:
            strips.setdefault(name, []).append(conn)
        if self.rigid_nodes:
            L.append(f"** rigid strips: nodes {self.n_nodes + 1}-{self.n_nodes + len(self.rigid_nodes)}")
            L.append("*NODE")
            L += [f"{self.n_nodes + i + 1}, {_num(x)}, {_num(y)}, 0"
                  for i, (x, y) in enumerate(self.rigid_nodes)]
        L.append(f"*NSET, NSET=NALL, GENERATE\n1, {self.n_nodes + len(self.rigid_nodes)}, 1")
        for b in self.bodies:
            L.append(f"*ELEMENT, TYPE={b.etype}, ELSET={_ident('E', b.name)}")
            L += [f"{b.elem0 + e + 1}, " + ", ".join(str(b.node0 + int(n) + 1) for n in c)
                  for e, c in enumerate(b.elements)]
        e_next = self.n_elements
        self.strip_elsets = {}
        for name, conns in strips.items():
            etype = "CPE8" if len(conns[0]) == 8 else "CPE4"
            L.append(f"*ELEMENT, TYPE={etype}, ELSET=E{name}")
            nums = []
            for conn in conns:
                e_next += 1
                nums.append(e_next)
                L.append(f"{e_next}, " + ", ".join(str(n) for n in conn))
            self.strip_elsets[name] = nums
        for b in self.bodies:
            for bd in b.mesh.boundary_names:
                L.append(f"*NSET, NSET={self.nset(b, bd)}")
                L += _lines(b.node0 + int(n) + 1 for n in b.mesh.boundary_nodes(bd))
        for p in self.pairs:
            if "strip" in p:
                L.append(f"*NSET, NSET=N{p['strip']}")
                L += _lines(p["strip_nodes"])
        done = set()
        for p in self.pairs:
            sides = [(p["slave"], p["slave_body"], p["slave_boundary"])]
            if "master_body" in p:
                sides.append((p["master"], p["master_body"], p["master_boundary"]))
            for sname, b, bd in sides:
                if sname in done:
                    continue
                done.add(sname)
                L.append(f"*SURFACE, NAME={sname}, TYPE=ELEMENT")
                L += [f"{e}, S{f}" for e, f in self.faces(b, bd)]
            if "strip" in p:
                L.append(f"*SURFACE, NAME=S{p['strip']}, TYPE=ELEMENT")
                L += [f"{e}, S1" for e in self.strip_elsets[p["strip"]]]
        return L

    def _material_cards(self) -> list[str]:
        L = ["**", "** ---- materials and sections (plane strain, thickness 1: forces per mm)"]
        used = []
        for spec in self.sc.bodies:
            if spec.material not in used:
                used.append(spec.material)
        for name in used:
            self._claim(_ident("M", name), f"materials.{name}")
            m = self.sc.materials[name]
            L += [f"*MATERIAL, NAME={_ident('M', name)}", "*ELASTIC", f"{_num(m.E)}, {_num(m.nu)}",
                  "*EXPANSION, ZERO=0", _num(m.alpha), "*CONDUCTIVITY", _num(m.k)]
        for b, spec in zip(self.bodies, self.sc.bodies):
            L += [f"*SOLID SECTION, ELSET={_ident('E', b.name)}, MATERIAL={_ident('M', spec.material)}",
                  "1."]
        for p in self.pairs:
            if "strip" in p:
                mat = self.sc.bodies[p["slave_body"].index].material
                L += [f"** rigid '{p['rigid']}': every node held, so its material plays no part",
                      f"*SOLID SECTION, ELSET=E{p['strip']}, MATERIAL={_ident('M', mat)}", "1."]
        L += ["*INITIAL CONDITIONS, TYPE=TEMPERATURE", "NALL, 0."]
        if self.rigid_nodes:
            L += ["*BOUNDARY"]
            for p in self.pairs:
                if "strip" in p:
                    L.append(f"N{p['strip']}, 1, 2, 0.")
        return L

    def _contact_cards(self) -> list[str]:
        L = ["**", "** ---- contact (the friction card is written per case)"]
        for p in self.pairs:
            L.append(f"** {p['key']} ({p['label']}): K = {self._fmt(p['K'])} MPa/mm = "
                     f"{_num(self.penalty)} x E / h with E = {_num(p['E'])} MPa, h = {_num(p['h_min'])} mm")
            L += [f"*CONTACT PAIR, INTERACTION={p['interaction']}, TYPE=SURFACE TO SURFACE",
                  f"{p['slave']}, {p['master']}"]
            if p["gap"] is not None:
                L.append(f"*CLEARANCE, SLAVE={p['slave']}, MASTER={p['master']}, "
                         f"VALUE={_num(p['gap'])}")
        return L

    def _interaction_cards(self, mu: float) -> list[str]:
        L = []
        for p in self.pairs:
            L += [f"*SURFACE INTERACTION, NAME={p['interaction']}",
                  "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR",
                  # K, tension at large clearances (node-to-surface only), c0 (default)
                  f"{self._fmt(p['K'])}, {self._fmt(p['E'] / 70000.0)}"]
            if mu > 0.0:
                L += ["*FRICTION", f"{_num(mu)}, {self._fmt(p['stick'])}"]
            if p["hc"] is not None:
                L += [f"** h_c = {_num(self.conductance)} x k / h, k = {_num(p['k'])} W/(mm degC): "
                      "a closed pair conducts (almost) perfectly",
                      "*GAP CONDUCTANCE", f"{self._fmt(p['hc'])}, 0., 0.",
                      f"{self._fmt(p['hc'])}, {self._fmt(1e6 * p['E'])}, 0."]
            else:
                L.append(f"** rigid '{p['rigid']}' is adiabatic: no gap conductance, no heat path")
        return L

    @staticmethod
    def _fmt(v: float) -> str:
        return "{:.6g}".format(v)

    def _load_cards(self) -> list[str]:
        L: list[str] = []
        sc = self.sc
        bounds, cloads, dloads, dfluxes, films = [], {}, {}, {}, {}
        for b, spec in zip(self.bodies, sc.bodies):
            base = f"bodies.{spec.name}"
            for i, d in enumerate(spec.displacement):
                for dof, v in ((1, d.x), (2, d.y)):
                    if v is not None:
                        bounds.append((self.nset(b, d.boundary), dof, v, self.amp(d.ramp and v != 0.0)))
            for i, t in enumerate(spec.temperature):
                bounds.append((self.nset(b, t.boundary), 11, t.value, self.amp(t.ramp and t.value != 0.0)))
            for i, t in enumerate(spec.traction):
                key = f"{base}.traction[{i}]"
                if t.pressure is not None:
                    for e, f in self.faces(b, t.boundary):
                        self._add(dloads, (e, f), t.pressure, t.ramp, key, "pressure")
                else:
                    self._traction(b, t, key, cloads)
            for i, q in enumerate(spec.heat_flux):
                for e, f in self.faces(b, q.boundary):
                    self._add(dfluxes, (e, f), q.q, q.ramp, f"{base}.heat_flux[{i}]", "heat flux")
            for i, c in enumerate(spec.convection):
                key = f"{base}.convection[{i}]"
                for e, f in self.faces(b, c.boundary):
                    if (e, f) in films:
                        raise CalculixExportError(
                            sc.source, key,
                            f"a second convection on face {f} of element {e} (boundary "
                            f"'{c.boundary}', also {films[(e, f)][3]}): CalculiX's *FILM replaces, "
                            "it does not add")
                    films[(e, f)] = (c.h, c.t_inf, c.ramp, key)
        for p in self.pairs:
            if "strip" in p:
                v = p["rigid_temperature"]
                bounds.append((f"N{p['strip']}", 11, 0.0 if v is None else v,
                               self.amp(bool(p["rigid_ramp"]) and v is not None and v != 0.0)))
        L.append("** prescribed displacements (DOF 1, 2) and temperatures (DOF 11)")
        for nset, dof, v, amp in bounds:
            L += [f"*BOUNDARY, AMPLITUDE={amp}", f"{nset}, {dof}, {dof}, {_num(v)}"]
        for ramp in (False, True):
            cl = [(n, d, v) for (n, d), (v, r, _, _) in sorted(cloads.items()) if r == ramp]
            if cl:
                L += ["** tractions as consistent nodal forces (N/mm)",
                      f"*CLOAD, AMPLITUDE={self.amp(ramp)}"] + [f"{n}, {d}, {_num(v)}" for n, d, v in cl]
            dl = [(e, f, v) for (e, f), (v, r, _, _) in sorted(dloads.items()) if r == ramp]
            if dl:
                L += ["** pressures (MPa, positive pushes into the body)",
                      f"*DLOAD, AMPLITUDE={self.amp(ramp)}"] + [f"{e}, P{f}, {_num(v)}" for e, f, v in dl]
            df = [(e, f, v) for (e, f), (v, r, _, _) in sorted(dfluxes.items()) if r == ramp]
            if df:
                L += ["** heat fluxes into the body (W/mm^2)",
                      f"*DFLUX, AMPLITUDE={self.amp(ramp)}"] + [f"{e}, S{f}, {_num(v)}" for e, f, v in df]
            fl = [(e, f, h, t) for (e, f), (h, t, r, _) in sorted(films.items()) if r == ramp]
            if fl:
                L += ["** convection: ambient temperature (degC), film coefficient (W/(mm^2 degC))",
                      f"*FILM, AMPLITUDE={self.amp(ramp)}"] + [f"{e}, F{f}, {_num(t)}, {_num(h)}"
                                                             for e, f, h, t in fl]
        return L

    def _add(self, table: dict, where, value: float, ramp: bool, key: str, what: str) -> None:
        if where in table:
            v0, r0, k0, _ = table[where]
            if r0 != ramp:
                raise CalculixExportError(
                    self.sc.source, key,
                    f"a {'ramped' if ramp else 'constant'} {what} where {k0} puts a "
                    f"{'ramped' if r0 else 'constant'} one: CalculiX holds one amplitude per "
                    "face or node and load")
            table[where] = (v0 + value, ramp, k0, what)
        else:
            table[where] = (value, ramp, key, what)

    def _traction(self, b: _Body, t, key: str, cloads: dict) -> None:
        X = b.coords
        gp = [(-math.sqrt(0.6), 5.0 / 9.0), (0.0, 8.0 / 9.0), (math.sqrt(0.6), 5.0 / 9.0)]
        for ed in np.asarray(b.mesh.boundary_edges(t.boundary), np.int64):
            xe = X[ed]
            w = np.zeros(len(ed))
            for xi, wt in gp:
                if len(ed) == 3:
                    N = np.array([0.5 * xi * (xi - 1.0), 1.0 - xi * xi, 0.5 * xi * (xi + 1.0)])
                    dN = np.array([xi - 0.5, -2.0 * xi, xi + 0.5])
                else:
                    N = np.array([0.5 * (1.0 - xi), 0.5 * (1.0 + xi)])
                    dN = np.array([-0.5, 0.5])
                w += wt * N * float(np.hypot(*(dN @ xe)))
            for a, n in enumerate(ed):
                for dof, comp in ((1, t.tx), (2, t.ty)):
                    if comp != 0.0:
                        self._add(cloads, (b.node0 + int(n) + 1, dof), comp * w[a], t.ramp, key,
                                  "traction")

    # ---------------------------------------------------------------- the deck
    def deck(self, mu: float, label: str) -> str:
        sc = self.sc
        N = sc.load.increments
        n = N * self.substeps
        head = self._header(mu, label)
        inter = self._interaction_cards(mu)
        L = list(head)
        L += self.model_cards
        amps = {"RAMP": f"0., 0., {n}., 1.", "CONSTANT": f"0., 1., {n}., 1."}
        L += ["**", f"** ---- amplitudes over the step: the load factor is step time / {n}"]
        for name in sorted(self.amplitudes):
            L += [f"*AMPLITUDE, NAME={name}", amps[name]]
        L += inter
        sub = "" if self.substeps == 1 else (
            f" ({self.substeps} per increment of the scene: its increment k ends "
            f"at step time {self.substeps}k)")
        L += ["**", f"** ---- one step of {n} fixed increments of length 1 (whole numbers add up "
              "exactly){sub}".replace("{sub}", sub),
              "** (INC is one more than the increments: CalculiX adds them as fractions of the",
              "** step, n of 1/n may fall 1e-16 short of its end, and it then tries one more)",
              f"*STEP, INC={n + 1}",
              "*COUPLED TEMPERATURE-DISPLACEMENT, STEADY STATE, DIRECT",
              f"1., {n}."]
        L += self.step_cards
        L += ["** ---- output: every increment",
              "*NODE FILE", "U, NT, RF",
              "*EL FILE", "S, HFL",
              "*CONTACT FILE", "CDIS, CSTR"]
        for p in self.pairs:
            L += [f"*CONTACT PRINT, SLAVE={p['slave']}, MASTER={p['master']}", "CF"]
        for p in self.pairs:
            if "strip" in p:
                L += [f"*NODE PRINT, NSET=N{p['strip']}, TOTALS=ONLY", "RF"]
        L += ["*END STEP"]
        return "\n".join(L) + "\n"

    def _header(self, mu: float, label: str) -> list[str]:
        sc = self.sc
        src = sc.source
        lines = [
            f"*HEADING",
            f"{sc.name} mu={label} (thermocontact {__version__} export)"[:120],
            f"** Written by thermocontact {__version__} (thermocontact export --calculix) for",
            f"** CalculiX {CALCULIX_VERSION} (ccx -i {_job_name(sc)}).",
            f"** Scene '{sc.name}' from {src}; friction case mu = {label}; "
            f"{sc.load.increments} increments.",
        ]
        if sc.info.description:
            lines.append(f"** {sc.info.description}"[:130])
        lines += [
            "** Units mm, N, MPa, degC, W; plane strain, thickness 1 (forces N/mm).",
            "** Approximations of thermocontact's model made here:",
            "**  - penalty contact (SURFACE TO SURFACE, PRESSURE-OVERCLOSURE=LINEAR): the",
            "**    surfaces overlap by p/K; thermocontact enforces no penetration exactly",
            "**    on node-to-node pairs",
            "**  - Coulomb friction with a stick slope: elastic slip tau/slope while sticking",
            "**  - perfect conduction of a closed pair as a large *GAP CONDUCTANCE h_c",
            "**    (temperature jump q/h_c); an open pair is insulated in both codes",
            "**  - CalculiX turns geometric nonlinearity on with *GAP CONDUCTANCE;",
            "**    thermocontact is small-strain",
            "**  - CPE8/CPE4 are expanded by CalculiX into one layer of C3D20/C3D8",
            "**  - CalculiX builds its contact elements from the configuration at the start",
            "**    of each increment: a gap that closes within an increment carries no force",
            "**    before the next one (see substeps of thermocontact.export_calculix)",
        ]
        if any("strip" in p for p in self.pairs):
            lines += ["**  - rigid bodies: strips of elements with every node held (DOFs 1, 2, 11)"]
        if any(b.free_modes for b in sc.bodies):
            lines += ["**  - free modes (" + "; ".join(f"{b.name}: {', '.join(b.free_modes)}"
                                                    for b in sc.bodies if b.free_modes)
                      + ") are left unsupported: only the contact holds them"]
        lines += ["** Not translated (thermocontact's own settings): solver.*, output.*, pair tolerance."]
        return [ln[:132] for ln in lines]
