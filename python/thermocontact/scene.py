"""Scene files: a TOML description of bodies, loads, contact and solver options.

:func:`load_scene` reads a file, :meth:`Scene.from_dict` validates a plain dict
(what ``tomllib`` returns). Validation is strict: unknown keys, wrong types,
non-finite numbers, out-of-range values and references to unknown boundaries,
bodies, materials or rigid bodies all raise :class:`SceneError`, whose message
starts with ``<file>: <key.path>:``. Key paths are dotted, array-of-table
entries are indexed from 0 (``bodies.plate.displacement[1].boundary``), and
the same paths address values in :meth:`Scene.with_values`.

Units: mm, N, MPa, degC, W (conductivity W/(mm degC), heat flux W/mm^2).
"""

from __future__ import annotations

import copy
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .errors import SceneError
from .meshfile import MeshData, MeshFileError, read_mesh

__all__ = [
    "Scene", "SceneInfo", "MaterialSpec", "RectangleMesh", "FileMesh", "BodySpec",
    "Displacement", "Temperature", "Traction", "HeatFlux", "Convection",
    "RigidPlane", "RigidCylinder", "PairSpec", "Friction", "ContactSpec",
    "LoadSpec", "SolverSpec", "OutputSpec", "load_scene", "mu_label",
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
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_-]*$")
_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


# --------------------------------------------------------------------------
# the scene model
# --------------------------------------------------------------------------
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


@dataclass(frozen=True)
class Scene:
    """A validated scene. ``bodies`` keep the file's order (it is the core's body index)."""

    source: str
    base_dir: Path
    info: SceneInfo
    materials: dict[str, MaterialSpec]
    bodies: tuple[BodySpec, ...]
    rigid: dict[str, RigidPlane | RigidCylinder]
    contact: ContactSpec
    load: LoadSpec
    solver: SolverSpec
    output: OutputSpec
    raw: dict[str, Any] = field(repr=False, compare=False)

    @property
    def name(self) -> str:
        return self.info.name

    def body(self, name: str) -> BodySpec:
        return self.bodies[self.body_index(name)]

    def body_index(self, name: str) -> int:
        for i, b in enumerate(self.bodies):
            if b.name == name:
                return i
        raise KeyError(name)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], source: str = "<dict>", *,
                  base_dir: str | Path | None = None) -> "Scene":
        """Validate ``d`` (the parsed TOML). ``source`` prefixes error messages;
        mesh file paths are relative to ``base_dir`` (default: the directory of
        ``source`` when it names a file, else the current directory)."""
        if base_dir is None:
            p = Path(source)
            base_dir = p.parent if source != "<dict>" and p.suffix else Path.cwd()
        return _build(d, str(source), Path(base_dir), None)

    def with_values(self, values: Mapping[str, Any]) -> "Scene":
        """A new scene with the values at the given dotted key paths replaced
        (e.g. ``{"contact.friction.mu": 0.3, "load.increments": 20}``), validated anew."""
        raw = copy.deepcopy(self.raw)
        for path, value in values.items():
            _set_path(raw, path, value, self.source)
        lits = None if "contact.friction.mu" in values else list(self.contact.friction.labels)
        return _build(raw, self.source, self.base_dir, lits)

    def with_mu(self, mu: float | str | Sequence[float | str]) -> "Scene":
        """A new scene with the friction cases replaced. Strings keep their text
        as the folder label (``"0.10"`` -> ``mu_0.10``)."""
        items = [mu] if isinstance(mu, (str, int, float)) else list(mu)
        vals, lits = [], []
        for s in items:
            if isinstance(s, str):
                try:
                    vals.append(float(s))
                except ValueError:
                    raise SceneError(self.source, "contact.friction.mu",
                                     f"not a number: {s!r}") from None
                lits.append(s.strip())
            else:
                vals.append(s)
                lits.append(mu_label(s))
        raw = copy.deepcopy(self.raw)
        _set_path(raw, "contact.friction.mu", vals, self.source)
        return _build(raw, self.source, self.base_dir, lits)


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene file. Mesh file paths are relative to its folder.

    Raises SceneError for malformed content, OSError if the file cannot be read."""
    p = Path(path)
    blob = p.read_bytes()
    try:
        text = blob.decode("utf-8")
        d = tomllib.loads(text)
    except UnicodeDecodeError as e:
        raise SceneError(str(path), "<toml>", f"not UTF-8 text: {e}") from None
    except tomllib.TOMLDecodeError as e:
        raise SceneError(str(path), "<toml>", f"invalid TOML: {e}") from None
    return _build(d, str(path), p.parent, _mu_literals(text))


def mu_label(mu: float) -> str:
    """Folder label of a friction coefficient that has no literal text:
    integers as ``str`` (0 -> '0'), floats as ``repr`` (0.0 -> '0.0', 0.1 -> '0.1')."""
    if isinstance(mu, (int, np.integer)) and not isinstance(mu, bool):
        return str(int(mu))
    return repr(float(mu))


# --------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------
def _join(path: str, key: str) -> str:
    k = key if _BARE.match(key) else '"' + key.replace('"', '\\"') + '"'
    return f"{path}.{k}" if path else k


def _short(x: int) -> str:
    """An integer for a message: huge ones as their order of magnitude."""
    s = str(x)
    return s if len(s) <= 20 else f"{s[0]}.{s[1:4]}e{len(s) - 1} ({len(s)} digits)"


def _kind(x: Any) -> str:
    if isinstance(x, bool):
        return "a boolean"
    if isinstance(x, int):
        return "an integer"
    if isinstance(x, float):
        return "a float"
    if isinstance(x, str):
        return "a string"
    if isinstance(x, (list, tuple)):
        return "an array"
    if isinstance(x, dict):
        return "a table"
    return f"a {type(x).__name__}"


class _V:
    """Typed accessors that raise SceneError(file, path, ...) on failure."""

    def __init__(self, file: str) -> None:
        self.file = file

    def fail(self, path: str, reason: str) -> SceneError:
        return SceneError(self.file, path or "<root>", reason)

    def table(self, x: Any, path: str, allowed: Sequence[str],
              required: Sequence[str] = ()) -> dict[str, Any]:
        if not isinstance(x, dict):
            raise self.fail(path, f"expected a table, got {_kind(x)}")
        for k in x:
            if not isinstance(k, str):
                raise self.fail(path, f"key {k!r} is not a string")
        for k in x:
            if k not in allowed:
                raise self.fail(_join(path, k),
                                f"unknown key '{k}' (allowed: {', '.join(allowed)})")
        for k in required:
            if k not in x:
                raise self.fail(_join(path, k), "missing required key")
        return x

    def names(self, x: Any, path: str, what: str) -> dict[str, Any]:
        """A table of named sub-tables (materials, bodies, rigid)."""
        if not isinstance(x, dict):
            raise self.fail(path, f"expected a table of {what}, got {_kind(x)}")
        for k in x:
            if not isinstance(k, str) or not _NAME.match(k):
                raise self.fail(_join(path, str(k)),
                                f"invalid {what[:-1]} name {k!r} (use letters, digits, _ and -, "
                                "starting with a letter or _)")
        return x

    def num(self, x: Any, path: str, *, gt: float | None = None, ge: float | None = None,
            lt: float | None = None) -> float:
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            raise self.fail(path, f"expected a number, got {_kind(x)}")
        try:
            v = float(x)
        except OverflowError:
            raise self.fail(path, f"number {x} is too large") from None
        if not math.isfinite(v):
            raise self.fail(path, f"must be finite, got {v}")
        if gt is not None and not v > gt:
            raise self.fail(path, f"must be > {gt:g}, got {v:g}")
        if ge is not None and not v >= ge:
            raise self.fail(path, f"must be >= {ge:g}, got {v:g}")
        if lt is not None and not v < lt:
            raise self.fail(path, f"must be < {lt:g}, got {v:g}")
        return v

    def opt_num(self, d: dict, key: str, path: str, default: float | None = None,
                **kw: float) -> float | None:
        return self.num(d[key], _join(path, key), **kw) if key in d else default

    def int_(self, x: Any, path: str, *, ge: int, le: int | None = None) -> int:
        if isinstance(x, bool) or not isinstance(x, int):
            raise self.fail(path, f"expected an integer, got {_kind(x)}")
        if x < ge:
            raise self.fail(path, f"must be >= {ge}, got {_short(x)}")
        if le is not None and x > le:
            raise self.fail(path, f"must be <= {le}, got {_short(x)}")
        return int(x)

    def str_(self, x: Any, path: str, choices: Sequence[str] | None = None) -> str:
        if not isinstance(x, str):
            raise self.fail(path, f"expected a string, got {_kind(x)}")
        if choices is not None and x not in choices:
            raise self.fail(path, f"'{x}' is not one of: {', '.join(choices)}")
        return x

    def bool_(self, d: dict, key: str, path: str, default: bool) -> bool:
        if key not in d:
            return default
        x = d[key]
        if not isinstance(x, bool):
            raise self.fail(_join(path, key), f"expected true or false, got {_kind(x)}")
        return x

    def vec2(self, x: Any, path: str, *, unit: bool = False) -> tuple[float, float]:
        if not isinstance(x, (list, tuple)) or len(x) != 2:
            raise self.fail(path, f"expected an array of 2 numbers, got {_kind(x)}"
                            + (f" of length {len(x)}" if isinstance(x, (list, tuple)) else ""))
        v = (self.num(x[0], f"{path}[0]"), self.num(x[1], f"{path}[1]"))
        if unit:
            n = math.hypot(*v)
            if not n > 0.0:
                raise self.fail(path, "must be a non-zero vector")
            v = (v[0] / n, v[1] / n)
        return v

    def tables(self, x: Any, path: str) -> list[Any]:
        if not isinstance(x, (list, tuple)):
            raise self.fail(path, f"expected an array of tables ([[{path}]]), got {_kind(x)}")
        return list(x)

    def ref(self, x: Any, path: str, known: Sequence[str], what: str) -> str:
        s = self.str_(x, path)
        if s not in known:
            raise self.fail(path, f"unknown {what} '{s}' (known: {', '.join(sorted(known)) or 'none'})")
        return s


# --------------------------------------------------------------------------
# sections
# --------------------------------------------------------------------------
_TOP = ("scene", "materials", "bodies", "rigid", "contact", "load", "solver", "output")


def _build(d: Any, source: str, base: Path, mu_literals: list[str] | None) -> Scene:
    v = _V(source)
    v.table(d, "", _TOP, required=("scene", "materials", "bodies"))
    s = v.table(d["scene"], "scene", ("name", "description"), required=("name",))
    info = SceneInfo(v.str_(s["name"], "scene.name"),
                     v.str_(s["description"], "scene.description") if "description" in s else "")

    mats = {}
    for name, m in v.names(d["materials"], "materials", "materials").items():
        p = _join("materials", name)
        v.table(m, p, ("E", "nu", "k", "alpha"), required=("E", "nu", "k", "alpha"))
        mats[name] = MaterialSpec(
            name,
            E=v.num(m["E"], f"{p}.E", gt=0.0),
            nu=_nu(v, m["nu"], f"{p}.nu"),
            k=v.num(m["k"], f"{p}.k", gt=0.0),
            alpha=v.num(m["alpha"], f"{p}.alpha"),
        )

    bodies_d = v.names(d["bodies"], "bodies", "bodies")
    if not bodies_d:
        raise v.fail("bodies", "at least one body is required")
    bodies = tuple(_body(v, name, b, _join("bodies", name), mats, base)
                   for name, b in bodies_d.items())
    bmap = {b.name: b for b in bodies}

    rigid = {name: _rigid(v, name, r, _join("rigid", name))
             for name, r in v.names(d.get("rigid", {}), "rigid", "rigid bodies").items()}

    contact = _contact(v, d.get("contact", {}), bmap, rigid, mu_literals)

    ld = v.table(d.get("load", {}), "load", ("increments",))
    load = LoadSpec(v.int_(ld["increments"], "load.increments", ge=1, le=MAX_INCREMENTS)
                    if "increments" in ld else 1)

    so = v.table(d.get("solver", {}), "solver",
                 ("method", "max_pivots", "max_restarts", "warm_start", "pairing", "memory_limit_mb",
                  "verify_tol", "max_iterations", "penalty_factor", "penetration_tol"))
    solver = SolverSpec(
        method=v.str_(so["method"], "solver.method", METHODS) if "method" in so else "lemke",
        max_pivots=(v.int_(so["max_pivots"], "solver.max_pivots", ge=1, le=MAX_BUDGET)
                    if "max_pivots" in so else None),
        max_restarts=(v.int_(so["max_restarts"], "solver.max_restarts", ge=0, le=MAX_BUDGET)
                      if "max_restarts" in so else None),
        warm_start=v.bool_(so, "warm_start", "solver", True),
        pairing=v.bool_(so, "pairing", "solver", True),
        memory_limit_mb=v.opt_num(so, "memory_limit_mb", "solver", gt=0.0),
        verify_tol=v.opt_num(so, "verify_tol", "solver", gt=0.0),
        max_iterations=(v.int_(so["max_iterations"], "solver.max_iterations", ge=1, le=MAX_BUDGET)
                        if "max_iterations" in so else None),
        penalty_factor=v.opt_num(so, "penalty_factor", "solver", gt=0.0),
        penetration_tol=v.opt_num(so, "penetration_tol", "solver", gt=0.0),
    )

    ou = v.table(d.get("output", {}), "output", ("profiles", "fields", "figures"))
    profiles = []
    if "profiles" in ou:
        items = ou["profiles"]
        if not isinstance(items, (list, tuple)):
            raise v.fail("output.profiles", f"expected an array of strings, got {_kind(items)}")
        for i, it in enumerate(items):
            p = f"output.profiles[{i}]"
            s = v.str_(it, p)
            bname, dot, bnd = s.partition(".")
            if not dot:
                raise v.fail(p, f"expected 'body.boundary', got '{s}'")
            if bname not in bmap:
                raise v.fail(p, f"unknown body '{bname}' (known: {', '.join(sorted(bmap))})")
            names = bmap[bname].mesh.boundary_names
            if bnd not in names:
                raise v.fail(p, f"unknown boundary '{bnd}' of body '{bname}' "
                                f"(known: {', '.join(sorted(names))})")
            if (bname, bnd) in profiles:
                raise v.fail(p, f"duplicate profile '{s}'")
            profiles.append((bname, bnd))
    output = OutputSpec(tuple(profiles), v.bool_(ou, "fields", "output", True),
                        v.bool_(ou, "figures", "output", True))

    return Scene(source, base, info, mats, bodies, rigid, contact, load, solver, output,
                 raw=copy.deepcopy(dict(d)))


def _nu(v: _V, x: Any, path: str) -> float:
    nu = v.num(x, path)
    if not -1.0 < nu < 0.5:
        raise v.fail(path, f"must lie in (-1, 0.5), got {nu:g}")
    return nu


_MESH_RECT = ("type", "x", "y", "nx", "ny", "grading_x", "grading_y", "element")
_BODY = ("material", "mesh", "free_modes", "gauss",
         "displacement", "temperature", "traction", "heat_flux", "convection")


def _mesh(v: _V, m: Any, path: str, base: Path) -> RectangleMesh | FileMesh:
    if not isinstance(m, dict):
        raise v.fail(path, f"expected a table, got {_kind(m)}")
    if "type" not in m:
        raise v.fail(_join(path, "type"), "missing required key (rectangle or file)")
    kind = v.str_(m["type"], f"{path}.type", ("rectangle", "file"))
    if kind == "file":
        v.table(m, path, ("type", "path"), required=("path",))
        rel = v.str_(m["path"], f"{path}.path")
        fp = base / rel
        try:
            data = read_mesh(fp)
        except MeshFileError as e:
            raise v.fail(f"{path}.path", str(e)) from None
        return FileMesh(fp, data)
    v.table(m, path, _MESH_RECT, required=("x", "y", "nx", "ny"))
    xs = v.vec2(m["x"], f"{path}.x")
    ys = v.vec2(m["y"], f"{path}.y")
    for key, (a, b) in (("x", xs), ("y", ys)):
        if not b > a:
            raise v.fail(f"{path}.{key}", f"must be increasing [min, max], got [{a:g}, {b:g}]")
    nx = v.int_(m["nx"], f"{path}.nx", ge=1, le=MAX_DIVISIONS)
    ny = v.int_(m["ny"], f"{path}.ny", ge=1, le=MAX_DIVISIONS)
    gx = v.opt_num(m, "grading_x", path, 1.0, gt=0.0)
    gy = v.opt_num(m, "grading_y", path, 1.0, gt=0.0)
    for key, g, n in (("grading_x", gx, nx), ("grading_y", gy, ny)):
        # size ratio of the last to the first element: g^(n-1); overflow would give NaN nodes
        if (n - 1) * abs(math.log10(g)) > math.log10(MAX_GRADING_RATIO):
            raise v.fail(f"{path}.{key}",
                         f"{key} = {g:g} over {n} elements gives a size ratio of "
                         f"1e{(n - 1) * math.log10(g):+.0f}, above {MAX_GRADING_RATIO:g}")
    return RectangleMesh(
        xs, ys, nx, ny, grading_x=gx, grading_y=gy,
        element=v.str_(m["element"], f"{path}.element", ("Q8", "Q4")) if "element" in m else "Q8",
    )


def _body(v: _V, name: str, b: Any, path: str, mats: dict, base: Path) -> BodySpec:
    v.table(b, path, _BODY, required=("material", "mesh"))
    mat = v.ref(b["material"], f"{path}.material", list(mats), "material")
    mesh = _mesh(v, b["mesh"], f"{path}.mesh", base)
    known = mesh.boundary_names

    modes: list[str] = []
    if "free_modes" in b:
        fm = b["free_modes"]
        if not isinstance(fm, (list, tuple)):
            raise v.fail(f"{path}.free_modes", f"expected an array of strings, got {_kind(fm)}")
        for i, x in enumerate(fm):
            s = v.str_(x, f"{path}.free_modes[{i}]", FREE_MODES)
            if s in modes:
                raise v.fail(f"{path}.free_modes[{i}]", f"duplicate mode '{s}'")
            modes.append(s)
    gauss = v.int_(b["gauss"], f"{path}.gauss", ge=1, le=MAX_GAUSS) if "gauss" in b else None

    def bcs(key: str, allowed: tuple[str, ...], required: tuple[str, ...], make):
        out = []
        for i, e in enumerate(v.tables(b.get(key, []), f"{path}.{key}")):
            p = f"{path}.{key}[{i}]"
            v.table(e, p, ("boundary",) + allowed, required=("boundary",) + required)
            bnd = v.ref(e["boundary"], f"{p}.boundary", known, "boundary")
            out.append(make(e, p, bnd))
        return tuple(out)

    def disp(e, p, bnd):
        if "x" not in e and "y" not in e:
            raise v.fail(p, "give x and/or y")
        return Displacement(bnd, v.opt_num(e, "x", p), v.opt_num(e, "y", p),
                            v.bool_(e, "ramp", p, False))

    def trac(e, p, bnd):
        if "pressure" in e:
            if "tx" in e or "ty" in e:
                raise v.fail(p, "give either pressure or tx/ty, not both")
            return Traction(bnd, pressure=v.num(e["pressure"], f"{p}.pressure"),
                            ramp=v.bool_(e, "ramp", p, True))
        if "tx" not in e and "ty" not in e:
            raise v.fail(p, "give tx and/or ty, or pressure")
        return Traction(bnd, v.opt_num(e, "tx", p, 0.0), v.opt_num(e, "ty", p, 0.0),
                        ramp=v.bool_(e, "ramp", p, True))

    return BodySpec(
        name, mat, mesh, tuple(modes), gauss,
        displacement=bcs("displacement", ("x", "y", "ramp"), (), disp),
        temperature=bcs("temperature", ("value", "ramp"), ("value",), lambda e, p, bnd: Temperature(
            bnd, v.num(e["value"], f"{p}.value"), v.bool_(e, "ramp", p, True))),
        traction=bcs("traction", ("tx", "ty", "pressure", "ramp"), (), trac),
        heat_flux=bcs("heat_flux", ("q", "ramp"), ("q",), lambda e, p, bnd: HeatFlux(
            bnd, v.num(e["q"], f"{p}.q"), v.bool_(e, "ramp", p, True))),
        convection=bcs("convection", ("h", "t_inf", "ramp"), ("h", "t_inf"),
                       lambda e, p, bnd: Convection(
                           bnd, v.num(e["h"], f"{p}.h", gt=0.0), v.num(e["t_inf"], f"{p}.t_inf"),
                           v.bool_(e, "ramp", p, False))),
    )


def _rigid(v: _V, name: str, r: Any, path: str) -> RigidPlane | RigidCylinder:
    if not isinstance(r, dict):
        raise v.fail(path, f"expected a table, got {_kind(r)}")
    if "shape" not in r:
        raise v.fail(f"{path}.shape", "missing required key (plane or cylinder)")
    shape = v.str_(r["shape"], f"{path}.shape", ("plane", "cylinder"))
    common = ("shape", "temperature", "temperature_ramp")
    t = v.opt_num(r, "temperature", path)
    ramp = v.bool_(r, "temperature_ramp", path, False)
    if shape == "plane":
        v.table(r, path, common + ("point", "normal"), required=("point", "normal"))
        return RigidPlane(name, v.vec2(r["point"], f"{path}.point"),
                          v.vec2(r["normal"], f"{path}.normal", unit=True), t, ramp)
    v.table(r, path, common + ("center", "radius", "approximation"), required=("center", "radius"))
    approx = (v.str_(r["approximation"], f"{path}.approximation", ("parabolic", "exact"))
              if "approximation" in r else "parabolic")
    return RigidCylinder(name, v.vec2(r["center"], f"{path}.center"),
                         v.num(r["radius"], f"{path}.radius", gt=0.0), approx, t, ramp)


_PAIR = ("body1", "boundary1", "rigid", "body2", "boundary2", "gap", "normal", "tolerance")


def _contact(v: _V, c: Any, bodies: dict[str, BodySpec], rigid: dict,
             mu_literals: list[str] | None) -> ContactSpec:
    v.table(c, "contact", ("pairs", "friction"))
    pairs = []
    for i, e in enumerate(v.tables(c.get("pairs", []), "contact.pairs")):
        p = f"contact.pairs[{i}]"
        v.table(e, p, _PAIR, required=("body1", "boundary1"))
        b1 = v.ref(e["body1"], f"{p}.body1", list(bodies), "body")
        bd1 = v.ref(e["boundary1"], f"{p}.boundary1", bodies[b1].mesh.boundary_names, "boundary")
        rg = b2 = bd2 = None
        if "rigid" in e:
            if "body2" in e or "boundary2" in e:
                raise v.fail(p, "give either rigid or body2 and boundary2, not both")
            rg = v.ref(e["rigid"], f"{p}.rigid", list(rigid), "rigid body")
        elif "body2" in e or "boundary2" in e:
            for k in ("body2", "boundary2"):
                if k not in e:
                    raise v.fail(f"{p}.{k}", "missing required key")
            b2 = v.ref(e["body2"], f"{p}.body2", list(bodies), "body")
            if b2 == b1:
                raise v.fail(f"{p}.body2", f"must differ from body1 ('{b1}')")
            bd2 = v.ref(e["boundary2"], f"{p}.boundary2", bodies[b2].mesh.boundary_names, "boundary")
        else:
            raise v.fail(p, "give rigid, or body2 and boundary2")
        normal = v.vec2(e["normal"], f"{p}.normal", unit=True) if "normal" in e else None
        if normal is not None and rg is not None:
            rb = rigid[rg]
            if isinstance(rb, RigidPlane) or rb.approximation == "exact":
                raise v.fail(f"{p}.normal", f"not allowed: the normal follows from rigid.{rg}")
        pairs.append(PairSpec(b1, bd1, rg, b2, bd2, v.opt_num(e, "gap", p), normal,
                              v.opt_num(e, "tolerance", p, gt=0.0)))

    fr = v.table(c.get("friction", {}), "contact.friction", ("mu",))
    friction = _friction(v, fr["mu"], mu_literals) if "mu" in fr else Friction()
    return ContactSpec(tuple(pairs), friction)


def _friction(v: _V, x: Any, literals: list[str] | None) -> Friction:
    path = "contact.friction.mu"
    if isinstance(x, (list, tuple)):
        if not x:
            raise v.fail(path, "must list at least one value")
        items = [(f"{path}[{i}]", y) for i, y in enumerate(x)]
    else:
        items = [(path, x)]
    vals = tuple(v.num(y, p, ge=0.0) for p, y in items)
    for i, m in enumerate(vals):
        if m in vals[:i]:
            raise v.fail(items[i][0], f"duplicate value {m:g} (each mu is one run)")
    labels = tuple(mu_label(y) for _, y in items)
    if literals is not None and len(literals) == len(vals):
        try:
            if all(float(s.replace("_", "")) == m for s, m in zip(literals, vals)):
                labels = tuple(_clean_label(s) for s in literals)
        except ValueError:
            pass  # the text was not what tomllib parsed: keep the repr labels
    return Friction(vals, labels)


def _clean_label(s: str) -> str:
    return s.strip().lstrip("+").replace("_", "")


# --------------------------------------------------------------------------
# literal text of contact.friction.mu (for folder names) and dotted-path edits
# --------------------------------------------------------------------------
_HEADER = re.compile(r"^\s*\[\s*([A-Za-z0-9_.\s-]+?)\s*\]\s*(?:#.*)?$")
_KEYLINE = re.compile(r"^\s*((?:[A-Za-z0-9_-]+\s*\.\s*)*mu)\s*=\s*(.*)$")
_NUMBER = re.compile(r"[+-]?(?:inf|nan|\d[\d_]*(?:\.\d[\d_]*)?(?:[eE][+-]?\d[\d_]*)?)")


def _mu_literals(text: str) -> list[str] | None:
    """The number tokens of ``contact.friction.mu`` as written, or None if not found
    in a simple form (header table or dotted key; inline tables are not scanned)."""
    table = ""
    lines = text.splitlines()
    for i, line in enumerate(lines):
        if line.lstrip().startswith("[["):
            table = "\0"  # inside an array of tables: no friction key there
            continue
        h = _HEADER.match(line)
        if h:
            table = re.sub(r"\s+", "", h.group(1))
            continue
        m = _KEYLINE.match(line)
        if not m:
            continue
        key = re.sub(r"\s+", "", m.group(1))
        if (f"{table}.{key}" if table else key) != "contact.friction.mu":
            continue
        val = m.group(2).split("#", 1)[0]
        if val.lstrip().startswith("["):
            j = i
            while val.count("[") > val.count("]") and j + 1 < len(lines):
                j += 1
                val += " " + lines[j].split("#", 1)[0]
        return _NUMBER.findall(val)
    return None


_TOKEN = re.compile(r'\.?([A-Za-z0-9_-]+|"(?:[^"\\]|\\.)*")|\[(\d+)\]')


def _set_path(d: dict, path: str, value: Any, source: str) -> None:
    keys: list[str | int] = []
    pos = 0
    while pos < len(path):
        m = _TOKEN.match(path, pos)
        if not m or (pos == 0 and path.startswith(".")):
            raise SceneError(source, path, "invalid key path")
        keys.append(int(m.group(2)) if m.group(2) is not None
                    else m.group(1).strip('"'))
        pos = m.end()
    if not keys or not isinstance(keys[0], str):
        raise SceneError(source, path, "invalid key path")
    cur: Any = d
    for k, nxt in zip(keys[:-1], keys[1:]):
        if isinstance(k, int):
            if not isinstance(cur, list) or k >= len(cur):
                raise SceneError(source, path, f"no array entry [{k}]")
            cur = cur[k]
        else:
            if not isinstance(cur, dict):
                raise SceneError(source, path, f"'{k}' is not inside a table")
            cur = cur.setdefault(k, [] if isinstance(nxt, int) else {})
    last = keys[-1]
    if isinstance(last, int):
        if not isinstance(cur, list) or last >= len(cur):
            raise SceneError(source, path, f"no array entry [{last}]")
        cur[last] = value
    else:
        if not isinstance(cur, dict):
            raise SceneError(source, path, f"'{last}' is not inside a table")
        cur[last] = value

