"""The scene model: frozen dataclasses of a validated scene's parts.

A :class:`thermocontact.scene.Scene` holds these; :mod:`thermocontact.validation`
reads them from a scene dict. Units: mm, N, MPa, degC, W (conductivity
W/(mm degC), heat flux W/mm^2).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .meshfile import MeshData

__all__ = [
    "SceneInfo", "MaterialSpec", "RectangleMesh", "FileMesh", "BodySpec",
    "Displacement", "Temperature", "Traction", "HeatFlux", "Convection",
    "RigidPlane", "RigidCylinder", "Motion", "PairSpec", "GapTable", "Interference",
    "GapConductance", "ThermalLaw", "Friction", "ContactSpec",
    "StepSpec", "AmplitudeSpec", "LoadSpec", "SolverSpec", "OutputSpec", "METHODS", "mu_label",
    "RECTANGLE_BOUNDARIES", "FREE_MODES", "PRESETS", "THERMAL_LAWS", "GAP_COORDINATES",
    "FORMULATIONS", "DISCRETIZATIONS",
    "MAX_INCREMENTS", "MAX_DIVISIONS", "MAX_BUDGET", "MAX_GAUSS", "MAX_GRADING_RATIO",
    "MAX_NESTING", "MAX_TOML_BYTES",
]

RECTANGLE_BOUNDARIES = ("bottom", "left", "right", "top")
FREE_MODES = ("tx", "ty", "rz")
#: upper bounds of integer settings: beyond them the core would fail to allocate
#: (the process aborts) or the integer would not fit its machine type
MAX_INCREMENTS = 100_000
MAX_DIVISIONS = 1_000_000     # nx, ny of a rectangle
MAX_BUDGET = 1_000_000_000    # solver.max_pivots, solver.max_restarts
MAX_GAUSS = 4
#: largest ratio of the largest to the smallest element of a graded rectangle
MAX_GRADING_RATIO = 1e12
#: deepest nesting of arrays and tables below a scene's (or sweep's) root table:
#: a scene needs 5; Python's TOML parser recurses and fails at about 500
MAX_NESTING = 32
#: largest scene or sweep file read (bytes): a scene is a few kB, long tables a few MB
MAX_TOML_BYTES = 64 * 2**20
#: the preset amplitudes: 0 -> 1 over the load's step then held, and 1 from the step on
PRESETS = ("ramp", "constant")
#: thermal contact laws of a pair set (``contact.pairs[i].thermal.law``)
THERMAL_LAWS = ("perfect", "insulated", "conductance")
#: what a gap table is over: x, y, arc length s along boundary1, or node ids
GAP_COORDINATES = ("x", "y", "s", "node")
#: body formulations (``bodies.<b>.formulation``): per unit thickness, a plate of
#: ``thickness`` (mm), a solid of revolution about the y axis (x = r >= 0)
FORMULATIONS = ("plane_strain", "plane_stress", "axisymmetric")
#: how a body-body pair set is discretised (``contact.pairs[i].discretization``):
#: 'node' (node-to-node), 'mortar' (dual mortar, non-matching meshes) or 'auto'
DISCRETIZATIONS = ("auto", "node", "mortar")


class Timed:
    """When a load acts and how it follows time (mixed into every load).

    ``step``: the name of the step where it is applied (None: the first);
    ``amplitude``: the name of an ``[amplitudes]`` table, or None for the preset
    that ``ramp`` chooses ('ramp': 0 -> 1 over the step, then held; 'constant':
    1 from the step on). Before its step a load is at its ``start`` value (0)."""

    @property
    def shape(self) -> str:
        """'ramp', 'constant' or the name of an amplitude table."""
        amp = getattr(self, "amplitude", None)
        return amp if amp is not None else ("ramp" if getattr(self, "ramp", True) else "constant")


@dataclass(frozen=True)
class SceneInfo:
    name: str
    description: str = ""


@dataclass(frozen=True)
class MaterialSpec:
    """Isotropic thermo-elastic material: E (MPa), nu (-), k (W/(mm degC)), alpha (1/degC)."""

    name: str
    E: float
    nu: float
    k: float
    alpha: float


@dataclass(frozen=True)
class RectangleMesh:
    """Structured mesh of [x0, x1] x [y0, y1] (mm), nx by ny elements."""

    x: tuple[float, float]
    y: tuple[float, float]
    nx: int
    ny: int
    grading_x: float = 1.0
    grading_y: float = 1.0
    element: str = "Q8"

    @property
    def boundary_names(self) -> tuple[str, ...]:
        return RECTANGLE_BOUNDARIES


@dataclass(frozen=True, eq=False)
class FileMesh:
    """A mesh read from ``path`` (already parsed, so boundary names are known)."""

    path: Path
    data: MeshData = field(repr=False)

    @property
    def element(self) -> str:
        return self.data.kind

    @property
    def boundary_names(self) -> tuple[str, ...]:
        return tuple(sorted(self.data.boundaries))


@dataclass(frozen=True)
class Displacement(Timed):
    """Prescribed displacement (mm) of a boundary in x and/or y: value * a(t).
    Entries on one boundary and component add up."""

    boundary: str
    x: float | None = None
    y: float | None = None
    ramp: bool = True
    step: str | None = None
    amplitude: str | None = None


@dataclass(frozen=True)
class Temperature(Timed):
    """Prescribed temperature (degC): start + (value - start) * a(t). Entries on
    one boundary add up."""

    boundary: str
    value: float
    ramp: bool = True
    start: float = 0.0
    step: str | None = None
    amplitude: str | None = None


@dataclass(frozen=True)
class Traction(Timed):
    """Surface traction (tx, ty) in MPa times a(t), or a normal ``pressure`` (MPa,
    positive pushes in) start + (pressure - start) * a(t)."""

    boundary: str
    tx: float = 0.0
    ty: float = 0.0
    pressure: float | None = None
    ramp: bool = True
    start: float = 0.0
    step: str | None = None
    amplitude: str | None = None


@dataclass(frozen=True)
class HeatFlux(Timed):
    """Heat flux into the body, W/mm^2: start + (q - start) * a(t)."""

    boundary: str
    q: float
    ramp: bool = True
    start: float = 0.0
    step: str | None = None
    amplitude: str | None = None


@dataclass(frozen=True)
class Convection(Timed):
    """Convection with film coefficient h (W/(mm^2 degC)) to an ambient temperature
    start + (t_inf - start) * a(t) (degC)."""

    boundary: str
    h: float
    t_inf: float
    ramp: bool = True
    start: float = 0.0
    step: str | None = None
    amplitude: str | None = None


@dataclass(frozen=True)
class BodySpec:
    """A body: its material and mesh, supports and loads, and its formulation:
    'plane_strain' (per unit thickness, the default), 'plane_stress' (a plate of
    ``thickness`` mm) or 'axisymmetric' (x = r >= 0, y = z); ``t_ref`` (degC) is
    the stress-free temperature."""

    name: str
    material: str
    mesh: RectangleMesh | FileMesh
    free_modes: tuple[str, ...] = ()
    gauss: int | None = None
    displacement: tuple[Displacement, ...] = ()
    temperature: tuple[Temperature, ...] = ()
    traction: tuple[Traction, ...] = ()
    heat_flux: tuple[HeatFlux, ...] = ()
    convection: tuple[Convection, ...] = ()
    formulation: str = "plane_strain"
    thickness: float | None = None
    t_ref: float = 0.0


@dataclass(frozen=True)
class Motion(Timed):
    """A prescribed motion of a rigid obstacle: translation (ux, uy) mm and a small
    rotation (rad, counter-clockwise) about ``center`` (None: the plane's point or
    the cylinder's centre), each times a(t). Entries add up."""

    ux: float = 0.0
    uy: float = 0.0
    rotation: float = 0.0
    center: tuple[float, float] | None = None
    ramp: bool = True
    step: str | None = None
    amplitude: str | None = None


class _RigidTemperature:
    """The rigid body's temperature start + (temperature - start) * a(t) (None:
    adiabatic) and its timing (``temperature_ramp``/``_step``/``_amplitude``)."""

    @property
    def temperature_shape(self) -> str:
        if self.temperature_amplitude is not None:
            return self.temperature_amplitude
        return "ramp" if self.temperature_ramp else "constant"


@dataclass(frozen=True)
class RigidPlane(_RigidTemperature):
    """Rigid half-space; ``normal`` is its outward unit normal (pointing at the body).
    Fixed unless ``motion`` moves it."""

    name: str
    point: tuple[float, float]
    normal: tuple[float, float]
    temperature: float | None = None
    temperature_ramp: bool = True
    shape: str = "plane"
    temperature_start: float = 0.0
    temperature_step: str | None = None
    temperature_amplitude: str | None = None
    motion: tuple[Motion, ...] = ()

    @property
    def reference_point(self) -> tuple[float, float]:
        return self.point


@dataclass(frozen=True)
class RigidCylinder(_RigidTemperature):
    """Rigid cylinder (a disc in 2-D); gaps parabolic (x^2/2R) or exact. Fixed
    unless ``motion`` moves it."""

    name: str
    center: tuple[float, float]
    radius: float
    approximation: str = "parabolic"
    temperature: float | None = None
    temperature_ramp: bool = True
    shape: str = "cylinder"
    temperature_start: float = 0.0
    temperature_step: str | None = None
    temperature_amplitude: str | None = None
    motion: tuple[Motion, ...] = ()

    @property
    def reference_point(self) -> tuple[float, float]:
        return self.center


@dataclass(frozen=True)
class GapTable:
    """Initial gaps (mm) given as data along boundary1: ``value`` at ``at``, where
    ``coordinate`` is 'x' or 'y' (the node's coordinate), 's' (arc length along
    boundary1 from its end of smallest x, then smallest y) or 'node' (body 1's node
    ids, 0-based, one per node of boundary1). Linear interpolation."""

    coordinate: str
    at: tuple[float, ...]
    value: tuple[float, ...]


@dataclass(frozen=True)
class Interference(Timed):
    """An overlap ``value`` >= 0 (mm) taken off every gap of the pair set times a(t):
    the shrink fit, resolved in the first increment (``ramp = false``) or ramped."""

    value: float
    ramp: bool = True
    step: str | None = None
    amplitude: str | None = None


@dataclass(frozen=True)
class GapConductance:
    """Conductance (W/(mm^2 degC)) across an open gap g (mm): constant ``h``,
    ``k_gas / (g + g0)``, or a ``table`` of (g, h) rows."""

    h: float | None = None
    k_gas: float | None = None
    g0: float | None = None
    table: tuple[tuple[float, float], ...] | None = None

    def core(self) -> dict[str, Any]:
        if self.table is not None:
            return {"table": [list(r) for r in self.table]}
        if self.k_gas is not None:
            return {"k_gas": self.k_gas, "g0": self.g0}
        return {"h": self.h}


@dataclass(frozen=True)
class ThermalLaw:
    """The thermal contact law of a pair set: 'perfect' (a closed pair conducts
    perfectly, an open one insulates: the paper's), 'insulated', or 'conductance'
    h (W/(mm^2 degC)) of a closed pair: constant ``h``, ``h0 (p/p0)^m`` (p: contact
    pressure, MPa) or a ``table`` of (p, h) rows; ``gap``: the conductance of an
    open pair (None: insulated)."""

    law: str = "perfect"
    h: float | None = None
    h0: float | None = None
    p0: float | None = None
    m: float | None = None
    table: tuple[tuple[float, float], ...] | None = None
    gap: GapConductance | None = None

    @property
    def nonlinear(self) -> bool:
        """Pressure- or gap-dependent: the core iterates on the conductances."""
        return self.law == "conductance" and (self.h is None or self.gap is not None)

    def core(self) -> dict[str, Any]:
        """The ``thermal=`` dict of ``Problem.add_pairs``."""
        if self.law != "conductance":
            return {"law": self.law}
        d: dict[str, Any] = {"law": "conductance"}
        if self.table is not None:
            d["table"] = [list(r) for r in self.table]
        elif self.h0 is not None:
            d.update(h0=self.h0, p0=self.p0, m=self.m)
        else:
            d["h"] = self.h
        if self.gap is not None:
            d["gap"] = self.gap.core()
        return d


@dataclass(frozen=True)
class PairSpec:
    """A set of pairs: body1.boundary1 against a rigid body or body2.boundary2.

    gap (mm) overrides the geometric gap of every pair (negative: an interference
    resolved in the first increment), gap_table gives it as data along the
    boundary; interference takes an overlap off every gap over the history;
    normal is body 1's outward normal; tolerance (mm) is the node-matching
    tolerance along the contact tangent; thermal the thermal contact law.

    Body-body sets only: discretization is 'node' (node-to-node), 'mortar'
    (dual mortar: one pair per slave node, for non-matching meshes) or 'auto'
    (node-to-node when the nodes match, mortar otherwise); slave (1 or 2, None:
    chosen) is the side whose nodes make the pairs; search_distance (mm) the
    mortar projection's limit (None: the core's default).
    """

    body1: str
    boundary1: str
    rigid: str | None = None
    body2: str | None = None
    boundary2: str | None = None
    gap: float | None = None
    normal: tuple[float, float] | None = None
    tolerance: float | None = None
    gap_table: GapTable | None = None
    interference: Interference | None = None
    thermal: ThermalLaw = ThermalLaw()
    discretization: str = "auto"
    slave: int | None = None
    search_distance: float | None = None


@dataclass(frozen=True)
class Friction:
    """Friction coefficients, one run each; ``labels`` name the output folders (mu_<label>)."""

    mu: tuple[float, ...] = (0.0,)
    labels: tuple[str, ...] = ("0",)


@dataclass(frozen=True)
class ContactSpec:
    pairs: tuple[PairSpec, ...] = ()
    friction: Friction = Friction()


@dataclass(frozen=True)
class StepSpec:
    """One step of the load history: ``increments`` equal increments over ``time``."""

    name: str
    increments: int
    time: float = 1.0


@dataclass(frozen=True)
class AmplitudeSpec:
    """An amplitude table: ``value`` at ``time`` (strictly increasing), linear in
    between, held beyond the ends. ``reference``: 'total' (time from the start of
    the history) or 'step' (from the start of the load's step; held at its value
    at the step's end afterwards)."""

    name: str
    time: tuple[float, ...]
    value: tuple[float, ...]
    reference: str = "total"

    def at(self, t: Any) -> np.ndarray:
        return np.interp(np.asarray(t, dtype=float), self.time, self.value)


@dataclass(frozen=True)
class LoadSpec:
    """The load history: ``steps`` (empty: one step of ``increments`` over time 1,
    the scene without ``[[steps]]``), the named ``amplitudes``; ``increments`` is
    the total over all steps."""

    increments: int = 1
    steps: tuple[StepSpec, ...] = ()
    amplitudes: tuple[AmplitudeSpec, ...] = ()

    @property
    def step_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.steps)

    def amplitude(self, name: str) -> AmplitudeSpec:
        for a in self.amplitudes:
            if a.name == name:
                return a
        raise KeyError(name)


#: Solution methods of the contact conditions (docs/methods.md).
METHODS = ("lemke", "staggered", "penalty", "active_set", "enumeration")


@dataclass(frozen=True)
class SolverSpec:
    method: str = "lemke"
    max_pivots: int | None = None
    max_restarts: int | None = None
    warm_start: bool = True
    pairing: bool = True
    memory_limit_mb: float | None = None
    verify_tol: float | None = None
    max_iterations: int | None = None
    penalty_factor: float | None = None
    penetration_tol: float | None = None
    thermal_tol: float | None = None
    max_thermal_iterations: int | None = None
    fallback: bool = True
    max_cutbacks: int | None = None
    fallback_seconds: float | None = None
    active_set_pairs: int | None = None

    def options(self) -> dict[str, Any]:
        """The ``options`` dict for ``Problem.solve`` (unset limits left to the core).
        ``memory_limit_mb`` is not among them: it goes to the ``Problem`` constructor."""
        o: dict[str, Any] = {"method": self.method, "warm_start": self.warm_start, "pairing": self.pairing}
        if not self.fallback:
            o["fallback"] = False
        for k in ("max_pivots", "max_restarts", "verify_tol", "max_iterations", "penalty_factor", "penetration_tol",
                  "thermal_tol", "max_thermal_iterations", "max_cutbacks", "fallback_seconds",
                  "active_set_pairs"):
            if getattr(self, k) is not None:
                o[k] = getattr(self, k)
        return o


@dataclass(frozen=True)
class OutputSpec:
    """profiles: (body, boundary) pairs whose final displacement profile is written;
    fields, figures: write the VTU files, the PNG figures; fields_every: the VTU
    files of every N-th increment and of the last one (1: every increment), or
    ``"last"``: of the last increment only."""

    profiles: tuple[tuple[str, str], ...] = ()
    fields: bool = True
    figures: bool = True
    fields_every: int | str = 1


def mu_label(mu: float) -> str:
    """Folder label of a friction coefficient that has no literal text:
    integers as ``str`` (0 -> '0'), floats as ``repr`` (0.0 -> '0.0', 0.1 -> '0.1')."""
    if isinstance(mu, (int, np.integer)) and not isinstance(mu, bool):
        return str(int(mu))
    return repr(float(mu))
