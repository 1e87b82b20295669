"""Type stub for the compiled extension ``thermocontact._core`` (crates/tc-py).

Units: mm, N, MPa, degC, W. Arrays are numpy float64 / int64 unless noted.
Every error raised by the core is a subclass of :class:`ThermocontactError`.
"""

from typing import Any, Literal, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

__version__: str
#: names of the exception classes below, in declaration order
EXCEPTIONS: list[str]
#: names of the solver options ``Problem.solve`` accepts
OPTIONS: list[str]

def check_options(options: dict[str, Any]) -> None:
    """Checks solver options without solving: raises InputError naming the first bad one."""

# --- exception hierarchy ---------------------------------------------------
class ThermocontactError(Exception):
    increment: int | None
    """The 1-based increment an error of the solve belongs to; None elsewhere."""
    mu: float | None
    """The friction coefficient of an increment no method solved; None elsewhere."""

class InputError(ThermocontactError): ...
class MaterialError(InputError): ...
class MeshError(InputError): ...
class BoundaryError(InputError): ...
class ContactError(InputError): ...
class RigidBodyError(InputError): ...
class MemoryLimitError(InputError): ...
class SolverError(ThermocontactError): ...
class FactorizationError(SolverError): ...
class LcpRayTermination(SolverError): ...
class PivotLimit(SolverError): ...
class CyclingError(SolverError): ...
class NoEquilibrium(SolverError): ...
class VerificationError(SolverError): ...
class StatusOscillation(SolverError): ...
class NewtonDivergence(SolverError): ...
class PenetrationError(SolverError): ...
class ConductanceDivergence(SolverError): ...
class ActiveSetDivergence(SolverError): ...
class NoContactState(SolverError): ...

class Mesh:
    """2-D mesh of Q8 (8-node serendipity) or Q4 quadrilaterals.

    ``elements`` is (n_elements, 8) for Q8 (corners counter-clockwise, then the
    mid-side nodes of edges 1-2, 2-3, 3-4, 4-1) or (n_elements, 4) for Q4.
    ``boundaries`` maps a name to its edges, (n_edges, 3) ``[start, mid, end]``
    for Q8 or (n_edges, 2) for Q4. Elements given clockwise are re-oriented.
    """

    def __init__(
        self,
        coords: ArrayLike,
        elements: ArrayLike,
        boundaries: dict[str, ArrayLike] | None = None,
    ) -> None: ...
    @staticmethod
    def rectangle(
        x0: float, x1: float, y0: float, y1: float, nx: int, ny: int,
        grading_x: float = 1.0, grading_y: float = 1.0,
        element: Literal["Q8", "Q4"] | None = None, *,
        kind: Literal["Q8", "Q4"] | None = None,
        memory_limit_mb: float = 2048.0,
    ) -> Mesh:
        """Structured mesh; boundaries 'bottom', 'right', 'top', 'left'.
        ``grading_*`` is the ratio of consecutive element sizes (>1 grows along +axis);
        ``element`` is "Q8" (default) or "Q4" (``kind`` is its older name). A mesh
        above ``memory_limit_mb`` raises MemoryLimitError before anything is allocated."""
    @property
    def coords(self) -> NDArray[np.float64]: ...
    @property
    def elements(self) -> NDArray[np.int64]: ...
    @property
    def kind(self) -> str: ...
    @property
    def n_nodes(self) -> int: ...
    @property
    def n_elements(self) -> int: ...
    @property
    def boundary_names(self) -> list[str]: ...
    def boundary_edges(self, name: str) -> NDArray[np.int64]: ...
    def boundary_nodes(self, name: str) -> NDArray[np.int64]:
        """Unique nodes of a boundary, ordered along it when its edges form a chain."""
    def boundary_normals(self, name: str) -> NDArray[np.float64]:
        """Averaged outward unit normals at the nodes of ``boundary_nodes(name)``, (n, 2)."""

class Material:
    """Isotropic thermo-elastic material; immutable."""

    def __init__(self, E: float, nu: float, k: float, alpha: float) -> None: ...
    @property
    def E(self) -> float: ...
    @property
    def nu(self) -> float: ...
    @property
    def k(self) -> float: ...
    @property
    def alpha(self) -> float: ...

class Body:
    """A deformable body: mesh, material, boundary conditions.

    ``formulation`` is "plane_strain" (default, per unit thickness),
    "plane_stress" (needs ``thickness``, mm; forces are totals over it) or
    "axisymmetric" (x = r >= 0, y = z; forces and heat flows are totals over
    the circumference, 2*pi*r). ``t_ref`` is the stress-free temperature
    (degC): stresses follow theta - t_ref.

    Every load value is ``constant + ramped * lambda`` where lambda is the
    load factor k/N of increment k; ``ramp=True`` puts ``value`` in the ramped
    part, ``ramp=False`` in the constant part.
    """

    def __init__(
        self, name: str, mesh: Mesh, material: Material, gauss: int | None = None, *,
        formulation: Literal["plane_strain", "plane_stress", "axisymmetric"] = "plane_strain",
        thickness: float | None = None,
        t_ref: float = 0.0,
    ) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def mesh(self) -> Mesh: ...
    @property
    def material(self) -> Material: ...
    @property
    def formulation(self) -> Literal["plane_strain", "plane_stress", "axisymmetric"]: ...
    @property
    def thickness(self) -> float | None:
        """Plane-stress thickness (mm); None for the other formulations."""
    @property
    def t_ref(self) -> float:
        """Stress-free (reference) temperature, degC."""
    @property
    def revision(self) -> int:
        """Number of changes made to the body since it was created."""
    def fix(self, boundary: str, dof: Literal["x", "y"], value: float = 0.0, ramp: bool = False, *,
            amplitude: int | None = None, base: float = 0.0) -> None:
        """Prescribed displacement ``base + value*a(t)``; a is the ramp, the
        constant 1, or the history's amplitude channel ``amplitude``."""
    def fix_nodes(self, nodes: ArrayLike, dof: Literal["x", "y"], value: float = 0.0, ramp: bool = False, *,
                  amplitude: int | None = None, base: float = 0.0) -> None: ...
    def temperature(self, boundary: str, value: float, ramp: bool = True, *,
                    amplitude: int | None = None, base: float = 0.0) -> None: ...
    def temperature_nodes(self, nodes: ArrayLike, value: float, ramp: bool = True, *,
                          amplitude: int | None = None, base: float = 0.0) -> None: ...
    def traction(self, boundary: str, tx: float, ty: float, ramp: bool = True, *,
                 amplitude: int | None = None) -> None: ...
    def pressure(self, boundary: str, p: float, ramp: bool = True, *, amplitude: int | None = None) -> None:
        """Normal pressure p (positive pushes into the body)."""
    def heat_flux(self, boundary: str, q: float, ramp: bool = True, *, amplitude: int | None = None) -> None:
        """Prescribed heat flux into the body, W/mm^2."""
    def convection(self, boundary: str, h: float, t_inf: float, ramp: bool = False, *,
                   amplitude: int | None = None, base: float = 0.0) -> None: ...
    def free_modes(self, modes: Sequence[Literal["tx", "ty", "rz"]]) -> None:
        """Declare the rigid-body motions the supports leave free (eq 1, 45-49)."""
    def solve(self, load_factor: float = 1.0) -> dict[str, Any]:
        """Plain thermo-elastic solve without contact.
        Returns u (n,2), T (n,), stress (n,4) [sxx, syy, sxy, s_out], flux (n,2),
        reaction (2,), timings (dict). s_out is szz (plane strain), 0 (plane
        stress) or the hoop stress s_tt (axisymmetric)."""
    def stiffness_csc(self) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64], int]:
        """Constrained K_uu (free DOFs) as CSC (indptr, indices, data, n), full symmetric."""

class Problem:
    """Bodies plus node-to-node contact pairs; setup factorises and condenses once.

    The bodies are held by reference: a body changed after it joined makes the
    next setup/solve build the problem again. Safe to use from several threads."""

    def __init__(self, bodies: Sequence[Body], memory_limit_mb: float = 2048.0) -> None: ...
    def add_pairs(
        self,
        body1: int,
        nodes1: ArrayLike,
        body2: int | None,
        nodes2: ArrayLike | None,
        normals: ArrayLike,
        gaps: ArrayLike,
        rigid_temperature: float | Sequence[Sequence[float]] | None = None,
        rigid_temperature_ramp: bool = False,
        *,
        thermal: dict[str, Any] | None = None,
        areas: ArrayLike | None = None,
        rigid_motion: dict[str, Any] | None = None,
        gap_change: float | Sequence[Sequence[float]] | None = None,
    ) -> None:
        """Pairs between body1's nodes and body2's (or a rigid fixed body when
        body2 is None). normals (p,2) or one (2,) for all: outward unit normal of
        body1 at each pair; gaps (p,) or one value. Array-likes are accepted.
        Q is the heat flowing from body 1 into body 2 (either sign). ``thermal``:
        the thermal contact law, a dict: ``{"law": "perfect"}`` (default),
        ``{"law": "insulated"}``, ``{"law": "conductance", "h": h}`` (W/(mm^2 degC))
        or ``h0, p0, m`` (h = h0 (p/p0)^m) or ``table`` ([[p, h], ...]), optionally
        with ``"gap": {"h": ..} | {"k_gas": .., "g0": ..} | {"table": [[g, h], ...]}``.
        ``areas``: each pair's tributary area (mm), default from body 1's contact edges.
        Loads over a history are a number or ``[[channel, value], ...]``: ``rigid_motion``
        ``{"ux", "uy", "rotation", "center"}`` moves a rigid obstacle; ``gap_change`` is
        added to every gap (e.g. an interference ramped over a step)."""
    def add_mortar(
        self, slave: int, slave_boundary: str, master: int, master_boundary: str, *,
        normal: Sequence[float] | None = None, search_distance: float | None = None,
        thermal: dict[str, Any] | None = None,
        gap_change: float | Sequence[Sequence[float]] | None = None,
    ) -> dict[str, Any]:
        """Pairs of a non-matching interface by dual mortar: one pair per covered slave
        node of ``slave_boundary``, its partner the master nodes with their weights.
        Returns {pairs, uncovered, partial, max_distance, search_distance, slave_nodes,
        normals, gaps}: the number of pairs added; the slave nodes left out (uncovered:
        no master along their normals; partial: [node, coverage] below min_coverage);
        the largest normal distance met and the search distance used (mm); and per
        added pair, in order, its slave node, its outward unit normal [nx, ny] and its
        initial weighted gap (mm). ContactError (naming both boundaries and the slave
        node) for a point beyond the search distance or no covered slave node."""
    @property
    def n_pairs(self) -> int: ...
    @property
    def thermal(self) -> bool:
        """Whether the problem solves for temperature (sets the problem up)."""
    def setup(self) -> dict[str, float]:
        """Assemble, factorise, condense (again only if something changed);
        returns the stage timings in seconds."""
    def solve(
        self, mu: float, increments: int, options: dict[str, Any] | None = None, *,
        method: Literal["lemke", "staggered", "penalty", "active_set", "enumeration"] | None = None,
        max_pivots: int | None = None, max_restarts: int | None = None,
        warm_start: bool | None = None, pairing: bool | None = None,
        verify_tol: float | None = None, max_iterations: int | None = None,
        penalty_factor: float | None = None, kn: float | None = None,
        kt: float | None = None, hc: float | None = None,
        penetration_tol: float | None = None,
        thermal_tol: float | None = None, max_thermal_iterations: int | None = None,
        fallback: bool | None = None, max_cutbacks: int | None = None,
        fallback_seconds: float | None = None,
        active_set_pairs: int | None = None,
        history: dict[str, Any] | None = None,
        on_increment: Any | None = None,
    ) -> dict[str, Any]:
        """Solve the load increments k = 1..increments (load factor k/increments).

        Options, as keywords or in ``options``: method ("lemke" | "staggered" | "penalty"), max_pivots (int),
        max_restarts (int), warm_start (bool, True), pairing (bool, True),
        verify_tol (float, 1e-9), max_iterations (int, 50: staggered/penalty),
        penalty_factor (float, 1e4), kn, kt, hc (explicit penalty stiffnesses),
        penetration_tol (mm), thermal_tol (1e-10) and max_thermal_iterations (200) of the
        outer iteration on pressure- or gap-dependent conductances.
        ``history``: ``{"time": (K,), "step": (K,) 1-based, "amplitudes": (K, C)}``
        with column 0 the constant 1 (channel c's amplitude per increment); then
        ``increments`` must be K. ``on_increment(k, n, info)`` is called after each
        increment (info: time, step, pivots, restarts, residual, method,
        sub_increments, lcp_seconds, open/stick/slip counts); an exception it
        raises, or Ctrl-C, stops the solve and is raised.
        Unknown or invalid options raise InputError naming the option.
        Returns a dict: see python/thermocontact/results.py for the keys."""
