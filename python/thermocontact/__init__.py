"""thermocontact: 2-D thermo-mechanical frictional contact as a linear
complementarity problem (Lemke), after "Formulation of thermo-mechanical
frictional contact based on complementarity relations" (docs/formulation.md).

The numerical core is the compiled extension ``thermocontact._core``; this
package adds scene files (:func:`load_scene`), problem building
(:func:`build_problem`), a driver (:func:`run_scene`), results
(:class:`Results`; :class:`Problem` is the core's Problem whose ``solve``
returns them), output files and figures.
Units: mm, N, MPa, degC, W.
"""

from ._core import (
    Body,
    ActiveSetDivergence,
    NoContactState,
    BoundaryError,
    ConductanceDivergence,
    ContactError,
    CyclingError,
    FactorizationError,
    InputError,
    LcpRayTermination,
    MaterialError,
    MemoryLimitError,
    Mesh,
    MeshError,
    Material,
    NewtonDivergence,
    NoEquilibrium,
    PenetrationError,
    PivotLimit,
    RigidBodyError,
    SolverError,
    StatusOscillation,
    ThermocontactError,
    VerificationError,
    __version__,
    check_options,
)
from .errors import OutputBusyError, OutputError, ResultsError, SceneError
from .scene import Scene, load_scene
from .build import BuiltProblem, build_problem
from .results import Results
from .problem import Problem
from .driver import run_scene

__all__ = [
    "Body", "Material", "Mesh", "Problem",
    "ThermocontactError", "InputError", "MaterialError", "MeshError", "BoundaryError",
    "ContactError", "RigidBodyError", "MemoryLimitError", "SolverError", "FactorizationError",
    "LcpRayTermination", "PivotLimit", "CyclingError", "NoEquilibrium", "VerificationError",
    "StatusOscillation", "NewtonDivergence", "PenetrationError", "ConductanceDivergence", "ActiveSetDivergence", "NoContactState",
    "check_options",
    "SceneError", "OutputError", "OutputBusyError", "ResultsError", "Scene", "load_scene", "run_scene", "Results", "__version__",
    "BuiltProblem", "build_problem",
]
