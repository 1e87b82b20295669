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
    "RigidPlane", "RigidCylinder", "PairSpec", "Friction", "ContactSpec",
    "LoadSpec", "SolverSpec", "OutputSpec", "METHODS", "mu_label",
    "RECTANGLE_BOUNDARIES", "FREE_MODES", "MAX_INCREMENTS", "MAX_DIVISIONS", "MAX_BUDGET",
    "MAX_GAUSS", "MAX_GRADING_RATIO",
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
class Displacement:
    """Prescribed displacement (mm) of a boundary in x and/or y."""

    boundary: str
    x: float | None = None
    y: float | None = None
    ramp: bool = False


@dataclass(frozen=True)
class Temperature:
    """Prescribed temperature (degC at full load)."""

    boundary: str
    value: float
    ramp: bool = True


@dataclass(frozen=True)
class Traction:
    """Surface traction (tx, ty) in MPa, or a normal ``pressure`` (MPa, positive pushes in)."""

    boundary: str
    tx: float = 0.0
    ty: float = 0.0
    pressure: float | None = None
    ramp: bool = True


@dataclass(frozen=True)
class HeatFlux:
    """Heat flux into the body, W/mm^2."""

    boundary: str
    q: float
    ramp: bool = True


@dataclass(frozen=True)
class Convection:
    """Convection with film coefficient h (W/(mm^2 degC)) to ambient t_inf (degC)."""

    boundary: str
    h: float
    t_inf: float
    ramp: bool = False


@dataclass(frozen=True)
class BodySpec:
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


@dataclass(frozen=True)
class RigidPlane:
    """Fixed rigid half-space; ``normal`` is its outward unit normal (pointing at the body)."""

    name: str
    point: tuple[float, float]
    normal: tuple[float, float]
    temperature: float | None = None
    temperature_ramp: bool = False
    shape: str = "plane"


@dataclass(frozen=True)
class RigidCylinder:
    """Fixed rigid cylinder (a disc in 2-D); gaps parabolic (x^2/2R) or exact."""

    name: str
    center: tuple[float, float]
    radius: float
    approximation: str = "parabolic"
    temperature: float | None = None
    temperature_ramp: bool = False
    shape: str = "cylinder"


@dataclass(frozen=True)
class PairSpec:
    """A set of node-to-node pairs: body1.boundary1 against a rigid body or body2.boundary2.

    gap (mm) overrides the geometric gap; normal is body 1's outward normal;
    tolerance (mm) is the node-matching tolerance along the contact tangent.
    """

    body1: str
    boundary1: str
    rigid: str | None = None
    body2: str | None = None
    boundary2: str | None = None
    gap: float | None = None
    normal: tuple[float, float] | None = None
    tolerance: float | None = None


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
class LoadSpec:
    increments: int = 1


#: Solution methods of the contact conditions (docs/methods.md).
METHODS = ("lemke", "staggered", "penalty")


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

    def options(self) -> dict[str, Any]:
        """The ``options`` dict for ``Problem.solve`` (unset limits left to the core).
        ``memory_limit_mb`` is not among them: it goes to the ``Problem`` constructor."""
        o: dict[str, Any] = {"method": self.method, "warm_start": self.warm_start, "pairing": self.pairing}
        for k in ("max_pivots", "max_restarts", "verify_tol", "max_iterations", "penalty_factor", "penetration_tol"):
            if getattr(self, k) is not None:
                o[k] = getattr(self, k)
        return o


@dataclass(frozen=True)
class OutputSpec:
    """profiles: (body, boundary) pairs whose final displacement profile is written."""

    profiles: tuple[tuple[str, str], ...] = ()
    fields: bool = True
    figures: bool = True


def mu_label(mu: float) -> str:
    """Folder label of a friction coefficient that has no literal text:
    integers as ``str`` (0 -> '0'), floats as ``repr`` (0.0 -> '0.0', 0.1 -> '0.1')."""
    if isinstance(mu, (int, np.integer)) and not isinstance(mu, bool):
        return str(int(mu))
    return repr(float(mu))
