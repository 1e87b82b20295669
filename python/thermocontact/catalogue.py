"""The scenes that tests, benchmarks and studies share, in one place.

Every number follows ``shared/scenes.md`` (units mm, N, MPa, degC, W):

* the paper's examples (the packaged ``scenes/example1.toml``, ``example2.toml``,
  ``hertz.toml``, ...), optionally refined uniformly: :func:`example`,
  :func:`example_dict`. Example 1: plate [0, 10] x [0, 10] mm, 8 x 7 Q8 at
  r = 1, heated to 100 degC at its mid-plane y = 0, against a rigid 0 degC plane
  at y = 10. Example 2: body 1 [0, 10] x [0.05, 15.05] (10 x 5 Q8) heated to
  200 degC on top, 0.05 mm above body 2 [0, 15] x [-25, 0] (15 x 5 Q8) held at
  0 degC at its bottom. A refinement level r multiplies both element counts by r
  (elements x r^2); Q4 keeps the Q8 node spacing (twice the elements per
  direction), hence the same contact pairs.
* the Barber block (:func:`barber_block`): a 10 x 5 mm steel block, nx x 2 Q8,
  held at 100 degC on top and pressed by 5 MPa onto a rigid floor at 0 degC
  (y = 0), held only by its contact (free mode ``ty``), symmetric about x = 0
  (u_x = 0 there). Heat flows out of the block into the conductor: with perfect
  conduction / perfect insulation this may admit no steady state (Barber's
  paradox). :func:`barber_block_problem` builds it with some bottom nodes held at
  0 degC, the contact status imposed for enumerating the consistent states.
* the pressed block (:func:`pressed_block`): a 4 x 2 mm plate 0.01 mm above a rigid
  plane, pushed down 0.02 mm by its top; the small scene of the input and
  error-message tests.

All steel: E = 206 000 MPa, nu = 0.3, k = 0.052 W/(mm degC), alpha = 1.7e-5 /degC.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any, Mapping, Sequence

from . import _core
from .build import BuiltProblem, build_problem
from .scene import Scene, load_scene

__all__ = ["STEEL", "SCENES", "PAPER_MESHES", "scene_file", "refinement", "example",
           "example_dict", "barber_block", "barber_block_problem", "barber_block_built",
           "pressed_block"]

#: the steel of every reference scene (a ``[materials.<name>]`` table)
STEEL = {"E": 206000.0, "nu": 0.3, "k": 0.052, "alpha": 1.7e-5}
#: the packaged scene files (also in the repository's examples/)
SCENES = Path(__file__).resolve().parent / "scenes"
#: the paper meshes (Q8 elements along x, y of each body) at refinement level 1
PAPER_MESHES = {"example1": {"plate": (8, 7)}, "example2": {"body1": (10, 5), "body2": (15, 5)}}


def scene_file(name: str) -> Path:
    """The packaged scene file ``name`` (``"example1"``, ``"hertz"``, ...)."""
    return SCENES / f"{name}.toml"


def refinement(name: str, r: int = 1, element: str = "Q8") -> dict[str, Any]:
    """The key-path values that refine Example ``name`` uniformly by ``r``
    with ``element`` ("Q8" or "Q4" at the Q8 node spacing)."""
    f = 1 if element == "Q8" else 2
    v: dict[str, Any] = {}
    for body, (nx, ny) in PAPER_MESHES[name].items():
        v[f"bodies.{body}.mesh.nx"] = nx * r * f
        v[f"bodies.{body}.mesh.ny"] = ny * r * f
        v[f"bodies.{body}.mesh.element"] = element
    return v


def example(name: str, r: int | None = None, element: str = "Q8",
            values: Mapping[str, Any] | None = None) -> Scene:
    """The packaged scene ``name``, refined by ``r`` (Examples 1 and 2; None: as
    packaged) and with ``values`` (key path -> value) applied."""
    v: dict[str, Any] = dict(values or {})
    if r is not None:
        v = {**v, **refinement(name, r, element)}
    sc = load_scene(scene_file(name))
    return sc.with_values(v) if v else sc


def example_dict(name: str, r: int | None = None, element: str = "Q8") -> dict[str, Any]:
    """The scene dict of :func:`example` (what ``tomllib`` reads from the file,
    refined by ``r``), for :meth:`Scene.from_dict` or to edit."""
    d = tomllib.loads(scene_file(name).read_text(encoding="utf-8"))
    if r is not None:
        for body, (nx, ny) in PAPER_MESHES[name].items():
            f = 1 if element == "Q8" else 2
            d["bodies"][body]["mesh"].update(nx=nx * r * f, ny=ny * r * f, element=element)
    return d


def barber_block(nx: int = 4, *, thermal_floor: bool = True, mu: float = 0.0,
                 increments: int = 1) -> dict[str, Any]:
    """The Barber block's scene dict: nx x 2 Q8 over 10 x 5 mm (module docstring).
    ``thermal_floor=False`` makes the floor insulate (no rigid temperature)."""
    floor: dict[str, Any] = {"shape": "plane", "point": [0.0, 0.0], "normal": [0.0, 1.0]}
    if thermal_floor:
        floor["temperature"] = 0.0
    return {
        "scene": {"name": "barber_block",
                  "description": "heated block pressed on a cold rigid conductor"},
        "materials": {"steel": dict(STEEL)},
        "bodies": {"block": {
            "material": "steel",
            "mesh": {"type": "rectangle", "x": [0.0, 10.0], "y": [0.0, 5.0], "nx": nx, "ny": 2},
            "free_modes": ["ty"],
            "displacement": [{"boundary": "left", "x": 0.0}],
            "traction": [{"boundary": "top", "pressure": 5.0}],
            "temperature": [{"boundary": "top", "value": 100.0}],
        }},
        "rigid": {"floor": floor},
        "contact": {"pairs": [{"body1": "block", "boundary1": "bottom", "rigid": "floor"}],
                    "friction": {"mu": mu}},
        "load": {"increments": increments},
    }


def barber_block_problem(nx: int = 4, *, thermal_floor: bool = True,
                         closed: Sequence[int] | None = None) -> "_core.Problem":
    """The Barber block as a core Problem. ``closed``: positions (along the bottom
    edge, 0-based) of bottom nodes held at 0 degC, a contact status imposed for the
    enumeration of consistent states (no scene key says that)."""
    return barber_block_built(nx, thermal_floor=thermal_floor, closed=closed).problem


def barber_block_built(nx: int = 4, *, thermal_floor: bool = True,
                       closed: Sequence[int] | None = None) -> BuiltProblem:
    """:func:`barber_block_problem` with the scene and pair sets it was built from."""
    def hold(bodies: list) -> None:
        if closed is not None and len(closed):
            bot = bodies[0].mesh.boundary_nodes("bottom")
            bodies[0].temperature_nodes(bot[list(closed)], 0.0, ramp=False)

    sc = Scene.from_dict(barber_block(nx, thermal_floor=thermal_floor), "barber_block")
    return build_problem(sc, prepare=hold)


def pressed_block(**body: Any) -> dict[str, Any]:
    """A small plate (4 x 2 Q8 over [0, 4] x [0.01, 2] mm) above a rigid plane,
    pushed down 0.02 mm by its top over 2 increments, mu = 0.2; ``body`` replaces
    keys of its ``bodies.plate`` table."""
    b = {"material": "steel",
         "mesh": {"type": "rectangle", "x": [0.0, 4.0], "y": [0.01, 2.0], "nx": 4, "ny": 2},
         "displacement": [{"boundary": "top", "x": 0.0, "y": -0.02, "ramp": True}]}
    b.update(body)
    return {"scene": {"name": "block"}, "materials": {"steel": dict(STEEL)},
            "bodies": {"plate": b},
            "rigid": {"floor": {"shape": "plane", "point": [0.0, 0.0], "normal": [0.0, 1.0]}},
            "contact": {"pairs": [{"body1": "plate", "boundary1": "bottom", "rigid": "floor"}],
                        "friction": {"mu": 0.2}},
            "load": {"increments": 2}}
