"""Validation of scene (and sweep) files: one :class:`TableValidator` and the
scene's sections read through it.

Validation is strict: unknown keys, wrong types, non-finite numbers,
out-of-range values and references to unknown boundaries, bodies, materials or
rigid bodies all raise :class:`SceneError`, whose message starts with
``<file>: <key.path>:`` (key paths as in :mod:`thermocontact.keypaths`).
"""

from __future__ import annotations

import copy
import math
import re
import tomllib
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from . import _core
from .errors import SceneError
from .inputfiles import NotRegularFileError, read_bytes
from .keypaths import join_key
from .meshfile import MeshFileError, read_mesh
from .scene_model import (
    DISCRETIZATIONS, FORMULATIONS, FREE_MODES, GAP_COORDINATES, MAX_BUDGET, MAX_DIVISIONS, MAX_GAUSS, MAX_GRADING_RATIO,
    MAX_INCREMENTS, MAX_NESTING, MAX_TOML_BYTES, METHODS, PRESETS, THERMAL_LAWS,
    AmplitudeSpec, BodySpec, ContactSpec, Convection, Displacement, FileMesh, Friction,
    GapConductance, GapTable, HeatFlux, Interference, LoadSpec, MaterialSpec, Motion, OutputSpec,
    PairSpec, RectangleMesh, RigidCylinder, RigidPlane, SceneInfo, SolverSpec, StepSpec,
    Temperature, ThermalLaw, Traction, mu_label,
)

__all__ = ["TableValidator", "describe", "read_toml", "scene_fields", "check_nesting"]

#: a name of a material, body or rigid body
NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_-]*$")


def describe(x: Any) -> str:
    """What kind of TOML value ``x`` is, for a message ('an integer', 'a table', ...)."""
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


def _magnitude(x: int) -> str:
    """An integer for a message: huge ones as their order of magnitude."""
    s = str(x)
    return s if len(s) <= 20 else f"{s[0]}.{s[1:4]}e{len(s) - 1} ({len(s)} digits)"


def read_toml(path: str | Path) -> tuple[str, dict[str, Any]]:
    """The text and the parsed content of a TOML file. Raises SceneError for a
    path that is not a regular file (a FIFO or a device would hang the reader) or
    is larger than :data:`MAX_TOML_BYTES` (key ``<file>``), for content that is not
    UTF-8, not TOML or nested deeper than :data:`MAX_NESTING` (key ``<toml>``);
    OSError if the file cannot be read (e.g. it does not exist)."""
    try:
        blob = read_bytes(path, MAX_TOML_BYTES)
    except NotRegularFileError as e:
        raise SceneError(str(path), "<file>", e.reason) from None
    try:
        text = blob.decode("utf-8")
        d = tomllib.loads(text)
    except UnicodeDecodeError as e:
        raise SceneError(str(path), "<toml>", f"not UTF-8 text: {e}") from None
    except tomllib.TOMLDecodeError as e:
        raise SceneError(str(path), "<toml>", f"invalid TOML: {e}") from None
    except RecursionError:  # the parser recurses once per level of nesting
        raise SceneError(str(path), "<toml>", f"arrays or tables nested too deeply (more than "
                                              f"{MAX_NESTING} levels)") from None
    check_nesting(d, str(path))
    return text, d


def check_nesting(d: Any, source: str, limit: int = MAX_NESTING) -> None:
    """Raises SceneError (naming the key path) if arrays and tables nest deeper than
    ``limit`` below ``d``; iterative, so any depth is checked without recursing."""
    stack: list[tuple[Any, str, int]] = [(d, "", 0)]
    while stack:
        x, path, depth = stack.pop()
        if isinstance(x, Mapping):
            items = ((join_key(path, str(k)), v) for k, v in x.items())
        elif isinstance(x, (list, tuple)):
            items = ((f"{path}[{i}]", v) for i, v in enumerate(x))
        else:
            continue
        for p, v in items:
            if isinstance(v, (Mapping, list, tuple)):
                if depth + 1 > limit:
                    raise SceneError(source, p, f"arrays or tables nested too deeply (more than "
                                                f"{limit} levels)")
                stack.append((v, p, depth + 1))


class TableValidator:
    """Typed accessors of a parsed TOML document that raise
    ``SceneError(file, key path, reason)`` on failure: the scene reader and the
    sweep loader check every value through one of these."""

    def __init__(self, file: str) -> None:
        self.file = file

    def fail(self, path: str, reason: str) -> SceneError:
        return SceneError(self.file, path or "<root>", reason)

    def table(self, x: Any, path: str, allowed: Sequence[str],
              required: Sequence[str] = ()) -> dict[str, Any]:
        """``x`` as a table whose keys are all in ``allowed`` and include ``required``."""
        if not isinstance(x, Mapping):
            raise self.fail(path, f"expected a table, got {describe(x)}")
        for k in x:
            if not isinstance(k, str):
                raise self.fail(path, f"key {k!r} is not a string")
        for k in x:
            if k not in allowed:
                raise self.fail(join_key(path, k),
                                f"unknown key '{k}' (allowed: {', '.join(allowed)})")
        for k in required:
            if k not in x:
                raise self.fail(join_key(path, k), "missing required key")
        return x

    def names(self, x: Any, path: str, what: str) -> dict[str, Any]:
        """A table of named sub-tables (materials, bodies, rigid)."""
        if not isinstance(x, dict):
            raise self.fail(path, f"expected a table of {what}, got {describe(x)}")
        for k in x:
            if not isinstance(k, str) or not NAME.match(k):
                raise self.fail(join_key(path, str(k)),
                                f"invalid {what[:-1]} name {k!r} (use letters, digits, _ and -, "
                                "starting with a letter or _)")
        return x

    def num(self, x: Any, path: str, *, gt: float | None = None, ge: float | None = None,
            lt: float | None = None) -> float:
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            raise self.fail(path, f"expected a number, got {describe(x)}")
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
        return self.num(d[key], join_key(path, key), **kw) if key in d else default

    def int_(self, x: Any, path: str, *, ge: int, le: int | None = None) -> int:
        if isinstance(x, bool) or not isinstance(x, int):
            raise self.fail(path, f"expected an integer, got {describe(x)}")
        if x < ge:
            raise self.fail(path, f"must be >= {ge}, got {_magnitude(x)}")
        if le is not None and x > le:
            raise self.fail(path, f"must be <= {le}, got {_magnitude(x)}")
        return int(x)

    def typed(self, x: Any, path: str, typ: type, what: str) -> Any:
        """``x`` if it is a ``typ`` (a boolean only when ``typ`` is bool), else an error
        'expected <what>'."""
        if not isinstance(x, typ) or (typ is not bool and isinstance(x, bool)):
            raise self.fail(path, f"expected {what}, got {describe(x)}")
        return x

    def str_(self, x: Any, path: str, choices: Sequence[str] | None = None) -> str:
        if not isinstance(x, str):
            raise self.fail(path, f"expected a string, got {describe(x)}")
        if choices is not None and x not in choices:
            raise self.fail(path, f"'{x}' is not one of: {', '.join(choices)}")
        return x

    def bool_(self, d: dict, key: str, path: str, default: bool) -> bool:
        if key not in d:
            return default
        x = d[key]
        if not isinstance(x, bool):
            raise self.fail(join_key(path, key), f"expected true or false, got {describe(x)}")
        return x

    def vec2(self, x: Any, path: str, *, unit: bool = False) -> tuple[float, float]:
        if not isinstance(x, (list, tuple)) or len(x) != 2:
            raise self.fail(path, f"expected an array of 2 numbers, got {describe(x)}"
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
            raise self.fail(path, f"expected an array of tables ([[{path}]]), got {describe(x)}")
        return list(x)

    def numbers(self, x: Any, path: str, *, min_len: int = 1, increasing: bool = False,
                **kw: float) -> tuple[float, ...]:
        """An array of at least ``min_len`` numbers (each checked as :meth:`num`),
        strictly increasing if ``increasing``."""
        if not isinstance(x, (list, tuple)):
            raise self.fail(path, f"expected an array of numbers, got {describe(x)}")
        if len(x) < min_len:
            raise self.fail(path, f"must list at least {min_len} number{'s' if min_len > 1 else ''}")
        vals = tuple(self.num(y, f"{path}[{i}]", **kw) for i, y in enumerate(x))
        if increasing:
            for i in range(1, len(vals)):
                if not vals[i] > vals[i - 1]:
                    raise self.fail(f"{path}[{i}]", f"must increase: {vals[i]:g} after {vals[i - 1]:g}")
        return vals

    def ref(self, x: Any, path: str, known: Sequence[str], what: str) -> str:
        s = self.str_(x, path)
        if s not in known:
            raise self.fail(path, f"unknown {what} '{s}' (known: {', '.join(sorted(known)) or 'none'})")
        return s


# --------------------------------------------------------------------------
# the scene's sections
# --------------------------------------------------------------------------
_TOP = ("scene", "materials", "bodies", "rigid", "contact", "load", "steps", "amplitudes",
        "solver", "output")
#: the keys that time a load: its amplitude (or the ramp/constant preset) and its step
_TIMING = ("ramp", "amplitude", "step")


class _Names:
    """The step and amplitude names a load may refer to."""

    def __init__(self, steps: Sequence[str], amplitudes: Sequence[str]) -> None:
        self.steps = tuple(steps)
        self.amplitudes = tuple(amplitudes)


def _timing(v: TableValidator, e: dict, p: str, names: _Names) -> dict[str, Any]:
    """``ramp``, ``step`` and ``amplitude`` of the load table ``e`` at ``p``: the
    presets come back as ``ramp`` (True: 'ramp', False: 'constant'), a named
    amplitude as ``amplitude``."""
    if "ramp" in e and "amplitude" in e:
        raise v.fail(p, 'give ramp or amplitude, not both (ramp = true is amplitude = "ramp", '
                        'ramp = false is amplitude = "constant")')
    ramp = v.bool_(e, "ramp", p, True)
    amp = None
    if "amplitude" in e:
        a = v.str_(e["amplitude"], f"{p}.amplitude")
        if a in PRESETS:
            ramp = a == "ramp"
        elif a in names.amplitudes:
            amp = a
        else:
            raise v.fail(f"{p}.amplitude", f"unknown amplitude '{a}' "
                                           f"(known: {', '.join(PRESETS + names.amplitudes)})")
    step = None
    if "step" in e:
        st = v.str_(e["step"], f"{p}.step")
        if not names.steps:
            raise v.fail(f"{p}.step", f"unknown step '{st}': the scene has no [[steps]]")
        if st not in names.steps:
            raise v.fail(f"{p}.step", f"unknown step '{st}' (known: {', '.join(names.steps)})")
        step = st
    return {"ramp": ramp, "step": step, "amplitude": amp}


def _load(v: TableValidator, d: dict) -> LoadSpec:
    """``[load]``, ``[[steps]]`` and ``[amplitudes.<name>]``."""
    ld = v.table(d.get("load", {}), "load", ("increments",))
    steps: list[StepSpec] = []
    if "steps" in d:
        items = v.tables(d["steps"], "steps")
        if not items:
            raise v.fail("steps", "must list at least one step ([[steps]] with increments)")
        if "increments" in ld:
            raise v.fail("load.increments", "not allowed with [[steps]]: give each step its "
                                            "increments (steps[i].increments)")
        total = 0
        for i, e in enumerate(items):
            p = f"steps[{i}]"
            v.table(e, p, ("name", "increments", "time"))
            if "increments" not in e:
                raise v.fail(f"{p}.increments", "missing required key: every step needs its number "
                                                "of increments (>= 1)")
            name = v.str_(e["name"], f"{p}.name") if "name" in e else f"step{i + 1}"
            if not name.strip():
                raise v.fail(f"{p}.name", "must not be empty")
            if name in (s.name for s in steps):
                raise v.fail(f"{p}.name", f"duplicate step name '{name}'")
            n = v.int_(e["increments"], f"{p}.increments", ge=1, le=MAX_INCREMENTS)
            total += n
            if total > MAX_INCREMENTS:
                raise v.fail(f"{p}.increments", f"the steps total {total} increments, "
                                                f"above {MAX_INCREMENTS}")
            steps.append(StepSpec(name, n, v.opt_num(e, "time", p, 1.0, gt=0.0)))
        increments = total
    else:
        increments = (v.int_(ld["increments"], "load.increments", ge=1, le=MAX_INCREMENTS)
                      if "increments" in ld else 1)
    amps = []
    for name, a in v.names(d.get("amplitudes", {}), "amplitudes", "amplitudes").items():
        p = join_key("amplitudes", name)
        if name in PRESETS:
            raise v.fail(p, f"'{name}' is a preset amplitude (ramp, constant): choose another name")
        v.table(a, p, ("time", "value", "reference"), required=("time", "value"))
        t = v.numbers(a["time"], f"{p}.time", increasing=True)
        val = v.numbers(a["value"], f"{p}.value")
        if len(val) != len(t):
            raise v.fail(f"{p}.value", f"has {len(val)} entries but time has {len(t)}")
        ref = v.str_(a["reference"], f"{p}.reference", ("total", "step")) if "reference" in a else "total"
        amps.append(AmplitudeSpec(name, t, val, ref))
    return LoadSpec(increments, tuple(steps), tuple(amps))


def scene_fields(d: Any, source: str, base: Path, mu_literals: list[str] | None) -> dict[str, Any]:
    """Validate a scene dict ``d``; returns the fields of a
    :class:`~thermocontact.scene.Scene` by name. ``source`` prefixes error messages,
    mesh files are read relative to ``base``, ``mu_literals`` are the friction
    coefficients as written (the folder labels) or None."""
    v = TableValidator(source)
    check_nesting(d, source)
    v.table(d, "", _TOP, required=("scene", "materials", "bodies"))
    s = v.table(d["scene"], "scene", ("name", "description"), required=("name",))
    info = SceneInfo(v.str_(s["name"], "scene.name"),
                     v.str_(s["description"], "scene.description") if "description" in s else "")

    mats = {}
    for name, m in v.names(d["materials"], "materials", "materials").items():
        p = join_key("materials", name)
        v.table(m, p, ("E", "nu", "k", "alpha"), required=("E", "nu", "k", "alpha"))
        mats[name] = MaterialSpec(
            name,
            E=v.num(m["E"], f"{p}.E", gt=0.0),
            nu=_nu(v, m["nu"], f"{p}.nu"),
            k=v.num(m["k"], f"{p}.k", gt=0.0),
            alpha=v.num(m["alpha"], f"{p}.alpha"),
        )

    load = _load(v, d)
    refs = _Names(load.step_names, tuple(a.name for a in load.amplitudes))

    bodies_d = v.names(d["bodies"], "bodies", "bodies")
    if not bodies_d:
        raise v.fail("bodies", "at least one body is required")
    bodies = tuple(_body(v, name, b, join_key("bodies", name), mats, base, refs)
                   for name, b in bodies_d.items())
    bmap = {b.name: b for b in bodies}

    rigid = {name: _rigid(v, name, r, join_key("rigid", name), refs)
             for name, r in v.names(d.get("rigid", {}), "rigid", "rigid bodies").items()}

    contact = _contact(v, d.get("contact", {}), bmap, rigid, mu_literals, refs)

    so = v.table(d.get("solver", {}), "solver",
                 ("method", "max_pivots", "max_restarts", "warm_start", "pairing", "memory_limit_mb",
                  "verify_tol", "max_iterations", "penalty_factor", "penetration_tol",
                  "thermal_tol", "max_thermal_iterations", "fallback", "max_cutbacks",
                  "fallback_seconds", "active_set_pairs"))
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
        thermal_tol=v.opt_num(so, "thermal_tol", "solver", gt=0.0),
        max_thermal_iterations=(v.int_(so["max_thermal_iterations"], "solver.max_thermal_iterations",
                                       ge=1, le=MAX_BUDGET)
                                if "max_thermal_iterations" in so else None),
        fallback=v.bool_(so, "fallback", "solver", True),
        max_cutbacks=(v.int_(so["max_cutbacks"], "solver.max_cutbacks", ge=0, le=10)
                      if "max_cutbacks" in so else None),
        fallback_seconds=v.opt_num(so, "fallback_seconds", "solver", gt=0.0),
        active_set_pairs=(v.int_(so["active_set_pairs"], "solver.active_set_pairs", ge=1, le=MAX_BUDGET)
                          if "active_set_pairs" in so else None),
    )
    _check_solver_options(v, solver)
    if solver.method == "penalty":
        for i, ps in enumerate(contact.pairs):
            if ps.thermal.nonlinear:
                raise v.fail("solver.method",
                             f"the penalty method supports perfect, insulated and constant-conductance "
                             f"thermal contact only, and contact.pairs[{i}].thermal depends on the "
                             "pressure or the gap: use lemke or staggered")

    ou = v.table(d.get("output", {}), "output", ("profiles", "fields", "figures", "fields_every"))
    profiles = []
    if "profiles" in ou:
        items = ou["profiles"]
        if not isinstance(items, (list, tuple)):
            raise v.fail("output.profiles", f"expected an array of strings, got {describe(items)}")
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
    fields, every = _fields(v, ou)
    output = OutputSpec(tuple(profiles), fields, v.bool_(ou, "figures", "output", True), every)

    return dict(source=source, base_dir=base, info=info, materials=mats, bodies=bodies,
                rigid=rigid, contact=contact, load=load, solver=solver, output=output,
                raw=copy.deepcopy(dict(d)))


def _fields(v: TableValidator, ou: dict) -> tuple[bool, int | str]:
    """``output.fields`` (true, false or "last") and ``output.fields_every`` (an
    integer >= 1 or "last"): whether VTU files are written, and of which increments."""
    every: int | str = 1
    fields = ou.get("fields", True)
    if fields == "last":
        if "fields_every" in ou:
            raise v.fail("output.fields_every", 'give fields = "last" or fields_every, not both')
        return True, "last"
    if not isinstance(fields, bool):
        raise v.fail("output.fields", f'expected true, false or "last", got {describe(fields)}'
                     + (f" '{fields}'" if isinstance(fields, str) else ""))
    if "fields_every" in ou:
        x = ou["fields_every"]
        if x == "last":
            every = "last"
        elif isinstance(x, int) and not isinstance(x, bool):
            every = v.int_(x, "output.fields_every", ge=1, le=MAX_INCREMENTS)
        else:
            raise v.fail("output.fields_every", f'expected an integer >= 1 or "last", got '
                                                f"{describe(x)}")
    return fields, every


def _nu(v: TableValidator, x: Any, path: str) -> float:
    nu = v.num(x, path)
    if not -1.0 < nu < 0.5:
        raise v.fail(path, f"must lie in (-1, 0.5), got {nu:g}")
    return nu


_MESH_RECT = ("type", "x", "y", "nx", "ny", "grading_x", "grading_y", "element")
_BODY = ("material", "mesh", "free_modes", "gauss",
         "displacement", "temperature", "traction", "heat_flux", "convection",
         "formulation", "thickness", "t_ref")
#: |x| at or below this fraction of a mesh's size counts as the axis r = 0 (the core's AXIS_TOL)
AXIS_TOL = 1e-10


def _mesh(v: TableValidator, m: Any, path: str, base: Path) -> RectangleMesh | FileMesh:
    if not isinstance(m, dict):
        raise v.fail(path, f"expected a table, got {describe(m)}")
    if "type" not in m:
        raise v.fail(join_key(path, "type"), "missing required key (rectangle or file)")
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


def _body(v: TableValidator, name: str, b: Any, path: str, mats: dict, base: Path,
          names: _Names) -> BodySpec:
    v.table(b, path, _BODY, required=("material", "mesh"))
    mat = v.ref(b["material"], f"{path}.material", list(mats), "material")
    mesh = _mesh(v, b["mesh"], f"{path}.mesh", base)
    known = mesh.boundary_names

    modes: list[str] = []
    if "free_modes" in b:
        fm = b["free_modes"]
        if not isinstance(fm, (list, tuple)):
            raise v.fail(f"{path}.free_modes", f"expected an array of strings, got {describe(fm)}")
        for i, x in enumerate(fm):
            s = v.str_(x, f"{path}.free_modes[{i}]", FREE_MODES)
            if s in modes:
                raise v.fail(f"{path}.free_modes[{i}]", f"duplicate mode '{s}'")
            modes.append(s)
    gauss = v.int_(b["gauss"], f"{path}.gauss", ge=1, le=MAX_GAUSS) if "gauss" in b else None
    formulation, thickness, t_ref = _formulation(v, name, b, path, mesh, modes)

    def bcs(key: str, allowed: tuple[str, ...], required: tuple[str, ...], make):
        out = []
        for i, e in enumerate(v.tables(b.get(key, []), f"{path}.{key}")):
            p = f"{path}.{key}[{i}]"
            v.table(e, p, ("boundary",) + allowed, required=("boundary",) + required)
            bnd = v.ref(e["boundary"], f"{p}.boundary", known, "boundary")
            out.append(make(e, p, bnd))
        return tuple(out)

    def timing(e, p):
        return _timing(v, e, p, names)

    def disp(e, p, bnd):
        if "x" not in e and "y" not in e:
            raise v.fail(p, "give x and/or y")
        return Displacement(bnd, v.opt_num(e, "x", p), v.opt_num(e, "y", p), **timing(e, p))

    def trac(e, p, bnd):
        if "pressure" in e:
            if "tx" in e or "ty" in e:
                raise v.fail(p, "give either pressure or tx/ty, not both")
            return Traction(bnd, pressure=v.num(e["pressure"], f"{p}.pressure"),
                            start=v.opt_num(e, "start", p, 0.0), **timing(e, p))
        if "tx" not in e and "ty" not in e:
            raise v.fail(p, "give tx and/or ty, or pressure")
        if "start" in e:
            raise v.fail(f"{p}.start", "start applies to a pressure only: write the traction's value "
                                       "before the step as a second entry (entries add up)")
        return Traction(bnd, v.opt_num(e, "tx", p, 0.0), v.opt_num(e, "ty", p, 0.0), **timing(e, p))

    displacement = bcs("displacement", ("x", "y") + _TIMING, (), disp)
    temperature = bcs("temperature", ("value", "start") + _TIMING, ("value",),
                      lambda e, p, bnd: Temperature(
                          bnd, v.num(e["value"], f"{p}.value"), start=v.opt_num(e, "start", p, 0.0),
                          **timing(e, p)))
    _no_repeats(v, path, "displacement", displacement, ("x", "y"))
    _no_repeats(v, path, "temperature", temperature, ("value",))
    return BodySpec(
        name, mat, mesh, tuple(modes), gauss,
        formulation=formulation, thickness=thickness, t_ref=t_ref,
        displacement=displacement,
        temperature=temperature,
        traction=bcs("traction", ("tx", "ty", "pressure", "start") + _TIMING, (), trac),
        heat_flux=bcs("heat_flux", ("q", "start") + _TIMING, ("q",), lambda e, p, bnd: HeatFlux(
            bnd, v.num(e["q"], f"{p}.q"), start=v.opt_num(e, "start", p, 0.0), **timing(e, p))),
        convection=bcs("convection", ("h", "t_inf", "start") + _TIMING, ("h", "t_inf"),
                       lambda e, p, bnd: Convection(
                           bnd, v.num(e["h"], f"{p}.h", gt=0.0), v.num(e["t_inf"], f"{p}.t_inf"),
                           start=v.opt_num(e, "start", p, 0.0), **timing(e, p))),
    )


def _formulation(v: TableValidator, name: str, b: dict, path: str, mesh: RectangleMesh | FileMesh,
                 modes: Sequence[str]) -> tuple[str, float | None, float]:
    """A body's ``formulation``, ``thickness`` (plane stress only, required there)
    and ``t_ref``; an axisymmetric body's mesh must lie in x = r >= 0 and may
    leave only its axial translation ``ty`` free."""
    form = (v.str_(b["formulation"], f"{path}.formulation", FORMULATIONS)
            if "formulation" in b else "plane_strain")
    thickness = None
    if form == "plane_stress":
        if "thickness" not in b:
            raise v.fail(f"{path}.thickness", "missing required key: a plane_stress body needs its "
                                              "thickness (mm, > 0)")
        thickness = v.num(b["thickness"], f"{path}.thickness", gt=0.0)
    elif "thickness" in b:
        raise v.fail(f"{path}.thickness", f"only for formulation = \"plane_stress\" (body '{name}' is "
                                          f"{form}: {'per unit thickness' if form == 'plane_strain' else 'a solid of revolution'})")
    t_ref = v.opt_num(b, "t_ref", path, 0.0)
    if form == "axisymmetric":
        if isinstance(mesh, FileMesh):
            X = mesh.data.coords
            size = float(np.hypot(*np.ptp(X, axis=0))) if len(X) else 0.0
            k = int(np.argmin(X[:, 0]))
            if X[k, 0] < -AXIS_TOL * size:
                raise v.fail(f"{path}.mesh", f"body '{name}' is axisymmetric (x is the radius r >= 0), but "
                                             f"node {k} lies at x = {X[k, 0]:.6g} (node ids 0-based)")
        elif mesh.x[0] < 0.0:
            raise v.fail(f"{path}.mesh.x", f"body '{name}' is axisymmetric (x is the radius r >= 0), but "
                                           f"its mesh starts at x = {mesh.x[0]:g}")
        for i, m in enumerate(modes):
            if m != "ty":
                raise v.fail(f"{path}.free_modes[{i}]", f"an axisymmetric body can move rigidly only along "
                                                        f"its axis (ty), not '{m}'")
    return form, thickness, t_ref


def _no_repeats(v: TableValidator, path: str, key: str, entries: Sequence[Any],
                comps: Sequence[str]) -> None:
    """Entries prescribing one boundary's value add up: an entry that repeats an
    earlier one (same boundary, component, value and timing) would double it."""
    seen: dict[tuple, int] = {}
    for i, e in enumerate(entries):
        for c in comps:
            val = getattr(e, c)
            if val is None or val == 0.0:
                continue
            ident = (e.boundary, c, val, getattr(e, "start", 0.0), e.shape, e.step)
            if ident in seen:
                raise v.fail(f"{path}.{key}[{i}]",
                             f"repeats {path}.{key}[{seen[ident]}] ({c} = {val:g} on boundary "
                             f"'{e.boundary}'): entries on one boundary add up, so this doubles the "
                             "load; give the total once")
            seen[ident] = i


def _rigid(v: TableValidator, name: str, r: Any, path: str,
           names: _Names) -> RigidPlane | RigidCylinder:
    if not isinstance(r, dict):
        raise v.fail(path, f"expected a table, got {describe(r)}")
    if "shape" not in r:
        raise v.fail(f"{path}.shape", "missing required key (plane or cylinder)")
    shape = v.str_(r["shape"], f"{path}.shape", ("plane", "cylinder"))
    common = ("shape", "temperature", "temperature_ramp", "motion")
    if shape == "plane":
        v.table(r, path, common + ("point", "normal"), required=("point", "normal"))
    else:
        v.table(r, path, common + ("center", "radius", "approximation"), required=("center", "radius"))
    temp: dict[str, Any] = {}
    if isinstance(r.get("temperature"), dict):
        p = f"{path}.temperature"
        e = v.table(r["temperature"], p, ("value", "start") + _TIMING, required=("value",))
        if "temperature_ramp" in r:
            raise v.fail(f"{path}.temperature_ramp",
                         f"not allowed with a temperature table: give ramp inside {p}")
        tm = _timing(v, e, p, names)
        temp = dict(temperature=v.num(e["value"], f"{p}.value"), temperature_ramp=tm["ramp"],
                    temperature_start=v.opt_num(e, "start", p, 0.0), temperature_step=tm["step"],
                    temperature_amplitude=tm["amplitude"])
    else:
        temp = dict(temperature=v.opt_num(r, "temperature", path),
                    temperature_ramp=v.bool_(r, "temperature_ramp", path, True))
    motion = _motion(v, r["motion"], f"{path}.motion", names) if "motion" in r else ()
    if shape == "plane":
        return RigidPlane(name, v.vec2(r["point"], f"{path}.point"),
                          v.vec2(r["normal"], f"{path}.normal", unit=True), motion=motion, **temp)
    approx = (v.str_(r["approximation"], f"{path}.approximation", ("parabolic", "exact"))
              if "approximation" in r else "parabolic")
    return RigidCylinder(name, v.vec2(r["center"], f"{path}.center"),
                         v.num(r["radius"], f"{path}.radius", gt=0.0), approx, motion=motion, **temp)


def _motion(v: TableValidator, x: Any, path: str, names: _Names) -> tuple[Motion, ...]:
    """A rigid body's ``motion``: one table or an array of tables (they add up)."""
    items = [(path, x)] if isinstance(x, dict) else [
        (f"{path}[{i}]", e) for i, e in enumerate(v.tables(x, path))]
    out = []
    for p, e in items:
        v.table(e, p, ("ux", "uy", "rotation", "center") + _TIMING)
        if not any(k in e for k in ("ux", "uy", "rotation")):
            raise v.fail(p, "give ux, uy and/or rotation")
        out.append(Motion(v.opt_num(e, "ux", p, 0.0), v.opt_num(e, "uy", p, 0.0),
                          v.opt_num(e, "rotation", p, 0.0),
                          v.vec2(e["center"], f"{p}.center") if "center" in e else None,
                          **_timing(v, e, p, names)))
    return tuple(out)


def _gap(v: TableValidator, x: Any, p: str) -> tuple[float | None, GapTable | None]:
    """A pair set's ``gap``: a number, or a table over x, y, s or node."""
    if not isinstance(x, dict):
        return v.num(x, p), None
    v.table(x, p, GAP_COORDINATES + ("value",), required=("value",))
    given = [k for k in GAP_COORDINATES if k in x]
    if len(given) != 1:
        raise v.fail(p, "give exactly one of x, y, s (arc length) or node with the values "
                        f"(got {', '.join(given) or 'none'})")
    key = given[0]
    if key == "node":
        ids = x["node"]
        if not isinstance(ids, (list, tuple)) or not ids:
            raise v.fail(f"{p}.node", f"expected a non-empty array of node ids, got {describe(ids)}")
        at = tuple(float(v.int_(n, f"{p}.node[{i}]", ge=0)) for i, n in enumerate(ids))
        for i, n in enumerate(at):
            if n in at[:i]:
                raise v.fail(f"{p}.node[{i}]", f"duplicate node {int(n)}")
    else:
        at = v.numbers(x[key], f"{p}.{key}", increasing=True)
    val = v.numbers(x["value"], f"{p}.value")
    if len(val) != len(at):
        raise v.fail(f"{p}.value", f"has {len(val)} entries but {key} has {len(at)}")
    return None, GapTable(key, at, val)


def _rows(v: TableValidator, x: Any, p: str, var: str) -> tuple[tuple[float, float], ...]:
    """A conductance table: rows [var, h], var >= 0 strictly increasing, h >= 0."""
    if not isinstance(x, (list, tuple)) or not x:
        raise v.fail(p, f"expected a non-empty array of [{var}, h] rows, got {describe(x)}")
    rows = []
    for i, r in enumerate(x):
        if not isinstance(r, (list, tuple)) or len(r) != 2:
            raise v.fail(f"{p}[{i}]", f"expected a row [{var}, h], got {describe(r)}")
        a = v.num(r[0], f"{p}[{i}][0]", ge=0.0)
        h = v.num(r[1], f"{p}[{i}][1]", ge=0.0)
        if rows and not a > rows[-1][0]:
            raise v.fail(f"{p}[{i}][0]", f"{var} must increase: {a:g} after {rows[-1][0]:g}")
        rows.append((a, h))
    return tuple(rows)


def _thermal(v: TableValidator, x: Any, p: str) -> ThermalLaw:
    """A pair set's ``thermal`` table: the thermal contact law."""
    e = v.table(x, p, ("law", "h", "h0", "p0", "m", "table", "gap"))
    forms = [k for k in ("h", "h0", "table") if k in e]
    if "law" in e:
        law = v.str_(e["law"], f"{p}.law", THERMAL_LAWS)
    else:
        law = "conductance" if forms or any(k in e for k in ("p0", "m", "gap")) else "perfect"
    if law != "conductance":
        for k in e:
            if k != "law":
                raise v.fail(f"{p}.{k}", f"not allowed with law = '{law}' (only conductance takes "
                                         "parameters)")
        return ThermalLaw(law)
    if len(forms) != 1:
        raise v.fail(p, "give one conductance of a closed pair: h, or h0, p0 and m, or table "
                        f"(got {', '.join(forms) or 'none'})")
    kw: dict[str, Any] = {}
    if forms == ["h"]:
        for k in ("p0", "m"):
            if k in e:
                raise v.fail(f"{p}.{k}", "belongs to the power law h0 (p/p0)^m, not to a constant h")
        kw["h"] = v.num(e["h"], f"{p}.h", gt=0.0)
    elif forms == ["h0"]:
        for k in ("p0", "m"):
            if k not in e:
                raise v.fail(f"{p}.{k}", "missing required key of the power law h0 (p/p0)^m")
        kw.update(h0=v.num(e["h0"], f"{p}.h0", gt=0.0), p0=v.num(e["p0"], f"{p}.p0", gt=0.0),
                  m=v.num(e["m"], f"{p}.m", gt=0.0))
    else:
        for k in ("p0", "m"):
            if k in e:
                raise v.fail(f"{p}.{k}", "belongs to the power law h0 (p/p0)^m, not to a table")
        kw["table"] = _rows(v, e["table"], f"{p}.table", "p")
    if "gap" in e:
        gp = f"{p}.gap"
        g = v.table(e["gap"], gp, ("h", "k_gas", "g0", "table"))
        gforms = [k for k in ("h", "k_gas", "table") if k in g]
        if len(gforms) != 1:
            raise v.fail(gp, "give one gap conductance: h, or k_gas and g0, or table "
                             f"(got {', '.join(gforms) or 'none'})")
        if "g0" in g and gforms != ["k_gas"]:
            raise v.fail(f"{gp}.g0", "belongs to k_gas / (g + g0)")
        if gforms == ["h"]:
            kw["gap"] = GapConductance(h=v.num(g["h"], f"{gp}.h", gt=0.0))
        elif gforms == ["k_gas"]:
            if "g0" not in g:
                raise v.fail(f"{gp}.g0", "missing required key of k_gas / (g + g0)")
            kw["gap"] = GapConductance(k_gas=v.num(g["k_gas"], f"{gp}.k_gas", gt=0.0),
                                       g0=v.num(g["g0"], f"{gp}.g0", gt=0.0))
        else:
            kw["gap"] = GapConductance(table=_rows(v, g["table"], f"{gp}.table", "g"))
    return ThermalLaw("conductance", **kw)


def _interference(v: TableValidator, x: Any, p: str, names: _Names) -> Interference:
    if not isinstance(x, dict):
        return Interference(v.num(x, p, ge=0.0))
    e = v.table(x, p, ("value",) + _TIMING, required=("value",))
    return Interference(v.num(e["value"], f"{p}.value", ge=0.0), **_timing(v, e, p, names))


_PAIR = ("body1", "boundary1", "rigid", "body2", "boundary2", "gap", "normal", "tolerance",
         "interference", "thermal", "discretization", "slave", "search_distance")
#: the keys of a body-body pair set only
_BODY_BODY = ("discretization", "slave", "search_distance")


def _contact(v: TableValidator, c: Any, bodies: dict[str, BodySpec], rigid: dict,
             mu_literals: list[str] | None, names: _Names) -> ContactSpec:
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
            f1, f2 = ((bodies[b].formulation, bodies[b].thickness) for b in (b1, b2))
            if f1 != f2:
                def said(b: str, f: tuple) -> str:
                    return f"'{b}' is {f[0]}" + (f" (thickness {f[1]:g} mm)" if f[1] is not None else "")
                raise v.fail(p, f"the bodies' formulations differ: {said(b1, f1)}, {said(b2, f2)}; "
                                "bodies in contact need the same formulation (and thickness)")
        else:
            raise v.fail(p, "give rigid, or body2 and boundary2")
        normal = v.vec2(e["normal"], f"{p}.normal", unit=True) if "normal" in e else None
        if normal is not None and rg is not None:
            rb = rigid[rg]
            if isinstance(rb, RigidPlane) or rb.approximation == "exact":
                raise v.fail(f"{p}.normal", f"not allowed: the normal follows from rigid.{rg}")
        gap, gap_table = _gap(v, e["gap"], f"{p}.gap") if "gap" in e else (None, None)
        thermal = _thermal(v, e["thermal"], f"{p}.thermal") if "thermal" in e else ThermalLaw()
        if rg is not None and rigid[rg].temperature is None and thermal.law == "conductance":
            raise v.fail(f"{p}.thermal", f"rigid body '{rg}' has no temperature (adiabatic): a "
                                         f"conductance needs one (rigid.{rg}.temperature)")
        inter = (_interference(v, e["interference"], f"{p}.interference", names)
                 if "interference" in e else None)
        disc, slave, search = _discretization(v, e, p, rg, gap, gap_table)
        pairs.append(PairSpec(b1, bd1, rg, b2, bd2, gap, normal,
                              v.opt_num(e, "tolerance", p, gt=0.0), gap_table, inter, thermal,
                              disc, slave, search))

    fr = v.table(c.get("friction", {}), "contact.friction", ("mu",))
    friction = _friction(v, fr["mu"], mu_literals) if "mu" in fr else Friction()
    return ContactSpec(tuple(pairs), friction)


def _discretization(v: TableValidator, e: dict, p: str, rigid: str | None, gap: float | None,
                    gap_table: GapTable | None) -> tuple[str, int | None, float | None]:
    """A pair set's ``discretization``, ``slave`` and ``search_distance``: body-body
    sets only (a rigid body's pairs are node-to-rigid)."""
    if rigid is not None:
        for k in _BODY_BODY:
            if k in e:
                raise v.fail(f"{p}.{k}", f"not allowed against a rigid body ('{rigid}'): its pairs are "
                                         "node-to-rigid; discretization, slave and search_distance are "
                                         "for pairs between two bodies")
        return "node", None, None
    disc = (v.str_(e["discretization"], f"{p}.discretization", DISCRETIZATIONS)
            if "discretization" in e else "auto")
    slave = None
    if "slave" in e:
        x = e["slave"]
        if isinstance(x, bool) or not isinstance(x, int) or x not in (1, 2):
            got = f"{x!r}" if isinstance(x, int) and not isinstance(x, bool) else describe(x)
            raise v.fail(f"{p}.slave", f"expected 1 (body1's nodes make the pairs) or 2 (body2's), got {got}")
        slave = int(x)
    search = v.opt_num(e, "search_distance", p, gt=0.0)
    if disc == "node" and search is not None:
        raise v.fail(f"{p}.search_distance", 'applies to discretization = "mortar" (or "auto" when it '
                                             'finds non-matching nodes), not to node-to-node pairs')
    if disc == "mortar":
        if "tolerance" in e:
            raise v.fail(f"{p}.tolerance", 'is the node-matching tolerance: not used with '
                                           'discretization = "mortar"')
        if gap is not None or gap_table is not None:
            raise v.fail(f"{p}.gap", 'not with discretization = "mortar": its gaps are the weighted '
                                     'geometric gaps; an overlap is an interference (interference = delta)')
    if gap_table is not None and slave == 2:
        raise v.fail(f"{p}.slave", "a gap table is given along boundary1, so its pairs must be body 1's "
                                   "nodes (slave = 1)")
    return disc, slave, search


def _friction(v: TableValidator, x: Any, literals: list[str] | None) -> Friction:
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


_OPTION_KEY = re.compile(r"solver option '(\w+)'")


def _check_solver_options(v: TableValidator, solver: SolverSpec) -> None:
    """The core's one validator of solver options, with its message placed at
    the offending key (``solver.<option>``)."""
    try:
        _core.check_options(solver.options())
    except _core.InputError as e:
        m = _OPTION_KEY.search(str(e))
        raise v.fail(f"solver.{m.group(1)}" if m else "solver", str(e)) from None
