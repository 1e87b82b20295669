"""Scene files: a TOML description of bodies, loads, contact and solver options.

:func:`load_scene` reads a file, :meth:`Scene.from_dict` validates a plain dict
(what ``tomllib`` returns); both return a :class:`Scene`. The parts of a scene
are the dataclasses of :mod:`thermocontact.scene_model` (re-exported here),
the checks are :mod:`thermocontact.validation`'s, and key paths
(``bodies.plate.displacement[1].boundary``, array entries indexed from 0) are
:mod:`thermocontact.keypaths`'s; the same paths address values in
:meth:`Scene.with_values`.

Folder labels keep the friction coefficients as written: ``mu = 0.10`` names
its case ``mu_0.10``, so the literal text of ``contact.friction.mu`` is read
back from the file (:func:`_mu_literals`).

:attr:`Scene.fingerprint` is a hash of what the scene describes (its parsed
content, not its text), written into every case folder's ``summary.json`` so
that case folders of different scenes are not combined.

Units: mm, N, MPa, degC, W (conductivity W/(mm degC), heat flux W/mm^2).
"""

from __future__ import annotations

import copy
import hashlib
import json
import re
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .errors import SceneError
from .keypaths import set_path
from .meshfile import MeshData, MeshFileError, read_mesh  # noqa: F401  (re-exported)
from .scene_model import (  # noqa: F401  (re-exported: thermocontact.scene.X keeps working)
    FREE_MODES, MAX_BUDGET, MAX_DIVISIONS, MAX_GAUSS, MAX_GRADING_RATIO, MAX_INCREMENTS, METHODS,
    PRESETS, RECTANGLE_BOUNDARIES, AmplitudeSpec, BodySpec, ContactSpec, Convection, Displacement,
    FileMesh, Friction, GapConductance, GapTable, HeatFlux, Interference, LoadSpec, MaterialSpec,
    Motion, OutputSpec, PairSpec, RectangleMesh, RigidCylinder, RigidPlane, SceneInfo, SolverSpec,
    StepSpec, Temperature, ThermalLaw, Traction, mu_label,
)
from .history import plan as _plan
from .validation import read_toml, scene_fields

__all__ = [
    "Scene", "FINGERPRINT_EXCLUDES", "SceneInfo", "MaterialSpec", "RectangleMesh", "FileMesh", "BodySpec",
    "Displacement", "Temperature", "Traction", "HeatFlux", "Convection",
    "RigidPlane", "RigidCylinder", "Motion", "PairSpec", "GapTable", "Interference",
    "ThermalLaw", "GapConductance", "Friction", "ContactSpec",
    "StepSpec", "AmplitudeSpec", "LoadSpec", "SolverSpec", "OutputSpec", "load_scene", "mu_label",
]


#: what may differ between the case folders of one scene folder, so it is left out
#: of :attr:`Scene.fingerprint`: the friction coefficient (one per case), the
#: solver settings (``run --method``) and the output switches
FINGERPRINT_EXCLUDES = ("contact.friction.mu", "solver", "output")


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

    @property
    def increments(self) -> int:
        """The total number of increments over all steps (``load.increments``)."""
        return self.load.increments

    def history(self) -> dict[str, Any]:
        """The load history for ``Problem.solve(..., history=...)``: ``time`` (K,),
        ``step`` (K,) 1-based, ``amplitudes`` (K, C) (:mod:`thermocontact.history`)."""
        return _plan(self).history()

    @cached_property
    def fingerprint(self) -> str:
        """SHA-256 (hex) of the scene's canonical content: the parsed TOML without
        :data:`FINGERPRINT_EXCLUDES`, keys sorted, integers as floats (``E = 206000``
        and ``206000.0`` are one scene), the bodies' order (it is the core's body
        index) and the content of every mesh file (not its path alone)."""
        raw = copy.deepcopy(self.raw)
        raw.pop("solver", None)
        raw.pop("output", None)
        fr = raw.get("contact", {}).get("friction") if isinstance(raw.get("contact"), dict) else None
        if isinstance(fr, dict):
            fr.pop("mu", None)
        meshes = {b.name: _mesh_digest(b.mesh.data) for b in self.bodies
                  if isinstance(b.mesh, FileMesh)}
        doc = {"scene": _canonical(raw), "bodies": [b.name for b in self.bodies],
               "mesh_files": meshes}
        blob = json.dumps(doc, sort_keys=True, separators=(",", ":"), ensure_ascii=True)
        return hashlib.sha256(blob.encode()).hexdigest()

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
        return cls(**scene_fields(d, str(source), Path(base_dir), None))

    def with_values(self, values: Mapping[str, Any]) -> "Scene":
        """A new scene with the values at the given dotted key paths replaced
        (e.g. ``{"contact.friction.mu": 0.3, "load.increments": 20}``), validated anew."""
        raw = copy.deepcopy(self.raw)
        for path, value in values.items():
            set_path(raw, path, value, self.source)
        lits = None if "contact.friction.mu" in values else list(self.contact.friction.labels)
        return Scene(**scene_fields(raw, self.source, self.base_dir, lits))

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
        set_path(raw, "contact.friction.mu", vals, self.source)
        return Scene(**scene_fields(raw, self.source, self.base_dir, lits))


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene file. Mesh file paths are relative to its folder.

    Raises SceneError for malformed content, OSError if the file cannot be read."""
    text, d = read_toml(path)
    return Scene(**scene_fields(d, str(path), Path(path).parent, _mu_literals(text)))


def _canonical(x: Any) -> Any:
    """``x`` with every number a float (or its text when no float holds it)."""
    if isinstance(x, dict):
        return {str(k): _canonical(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_canonical(v) for v in x]
    if isinstance(x, bool) or x is None or isinstance(x, str):
        return x
    if isinstance(x, int):
        return float(x) if abs(x) < 2**53 else str(x)
    if isinstance(x, float):
        return x if x == x and abs(x) != float("inf") else repr(x)
    return str(x)  # datetimes and other TOML values


def _mesh_digest(m: MeshData) -> str:
    h = hashlib.sha256(m.kind.encode())
    h.update(np.ascontiguousarray(m.coords, dtype="<f8").tobytes())
    h.update(np.ascontiguousarray(m.elements, dtype="<i8").tobytes())
    for name in sorted(m.boundaries):
        h.update(name.encode() + b"\0")
        h.update(np.ascontiguousarray(m.boundaries[name], dtype="<i8").tobytes())
    return h.hexdigest()


# --------------------------------------------------------------------------
# literal text of contact.friction.mu (for folder names)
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
