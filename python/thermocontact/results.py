"""Results of one friction case: a typed wrapper of the dict ``Problem.solve`` returns.

Keys of that dict (K increments, p contact pairs, n nodes of a body); every key,
file and column with its unit and sign convention: docs/output.md.

=====================  ==========  ============================================
mu                     float       friction coefficient
increments             int         K
load_factor            (K,)        time / end time of the history (k/K for a ramp)
time, step             (K,)        load time; 1-based step of each increment
pair_x, pair_y         (p,)        mm, position of body 1's node of each pair
P, S_T, Q              (K,p)       normal force (N/mm, compressive > 0),
                                   tangential force on body 1 along t (N/mm),
                                   heat flow from body 1 into body 2 (W/mm, either sign)
gap                    (K,p)       mm, > 0 open
slip                   (K,p)       mm, signed, incremental: this increment's
                                   tangential motion of body 1 relative to body 2 along t
pressure, shear        (K,p)       MPa, recovered by the consistent edge matrix
                                   (M p = P; may oscillate in sign near the contact edge)
T1, T2                 (K,p)       degC at body 1's and body 2's node (NaN: mechanical only)
conductance            (K,p)       W/(mm^2 degC): inf closed perfect pair, 0 open/insulated
area                   (p,)        mm, tributary area of each pair's body-1 node
status                 (K,p) int8  0 open, 1 stick, 2 slip
pivots, restarts       (K,) int    Lemke pivots and restarts per increment
warm                   (K,) bool   increment started from the previous basis
residual               (K,)        complementarity residual of the solution
thermal_violations     (K,) int    pairs with Q < 0 (heat from body 2 into body 1: legitimate)
thermal_change         (K,)        last relative change of the conductances (outer iteration)
thermal_modes          (K,m)       degC, level of each body whose temperature only its
                                   contacts fix (its temperature at its
                                   thermal_mode_nodes node; m = 0 without)
thermal_mode_bodies    list (m)    their names
bodies                 list        {name, u (K,n,2) mm, T (K,n) degC,
                                   stress (K,n,4) MPa [sxx, syy, sxy, s_out],
                                   flux (K,n,2) W/mm^2, reaction (K,2) N/mm}
                                   (s_out: the out-of-plane stress, szz in plane
                                   strain, 0 in plane stress, the hoop stress
                                   s_tt when axisymmetric)
timings                dict        seconds per stage
=====================  ==========  ============================================

Forces and heat flows are per unit thickness (N/mm, W/mm) in plane strain and
totals (N, W) in plane stress (over the thickness) and axisymmetric bodies
(over the circumference 2 pi r); :attr:`Results.force_unit` says which. The
bodies' formulations come with the results (:attr:`Results.formulations`).

t is the pair tangent: the normal n of body 1 turned by 90 degrees, oriented
with t_x > 0 (t_y > 0 on a contact along y). Derived per pair
(:class:`Results` properties): ``pressure_lumped`` = max(P, 0)/area (0 where
open), ``shear_lumped`` = S_T/area (0 where open), ``slip_total`` (the
increments' slips summed while closed), ``temperature_jump`` = T1 - T2,
``interface_heat_flux`` = Q/area (W/mm^2, either sign), and
``s``, the arc length along the contact boundary (:mod:`thermocontact.contact_line`).
Any other key is kept in :attr:`Results.extra` and survives save/load.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .contact_line import ContactLayout
from .errors import ResultsError
from .inputfiles import NotRegularFileError, check_regular, read_text

__all__ = ["Results", "BodyResult", "MeshInfo", "STATUS"]

STATUS = ("open", "stick", "slip")
PAIR_KEYS = ("P", "S_T", "Q", "gap", "slip", "pressure", "shear", "T1", "T2")
INC_KEYS = {"pivots": np.int64, "restarts": np.int64, "warm": bool, "residual": float,
            "thermal_violations": np.int64}
BODY_KEYS = {"u": (2,), "T": (), "stress": (4,), "flux": (2,)}
#: keys a solve dict has had since load histories and thermal laws; results
#: without them (older files, hand-made dicts) get the values of a plain ramp
#: (time = load_factor, step 1) and NaN for what was not computed
OPTIONAL_INC = {"time": float, "step": np.int64, "thermal_change": float}
OPTIONAL_PAIR = {"conductance": float}
_REQUIRED = {"mu", "increments", "load_factor", "pair_x", "pair_y", "status", "bodies", "timings",
             *PAIR_KEYS, *INC_KEYS}
_KNOWN = _REQUIRED | {*OPTIONAL_INC, *OPTIONAL_PAIR, "area"}
_ARRAYS = ("load_factor", "pair_x", "pair_y", "status", *PAIR_KEYS, *INC_KEYS, *OPTIONAL_INC,
           *OPTIONAL_PAIR, "area")
_FORMAT = "thermocontact-results"


@dataclass(frozen=True, eq=False)
class MeshInfo:
    """What output needs of a mesh: kind 'Q8'/'Q4', coords (n,2) mm, elements (m,8|4),
    each boundary's nodes sorted along it and (when known) its edges, (e,3)
    ``[start, mid, end]`` for Q8 or (e,2)."""

    kind: str
    coords: np.ndarray
    elements: np.ndarray
    boundary_nodes: dict[str, np.ndarray]
    boundary_edges: dict[str, np.ndarray] | None = None

    @classmethod
    def from_core(cls, mesh: Any) -> "MeshInfo":
        names = mesh.boundary_names
        return cls(mesh.kind, np.asarray(mesh.coords, float), np.asarray(mesh.elements, np.int64),
                   {b: np.asarray(mesh.boundary_nodes(b), np.int64) for b in names},
                   {b: np.asarray(mesh.boundary_edges(b), np.int64) for b in names})


@dataclass(frozen=True, eq=False)
class BodyResult:
    """Fields of one body at every increment (shapes in the module docstring)."""

    name: str
    u: np.ndarray
    T: np.ndarray
    stress: np.ndarray
    flux: np.ndarray
    reaction: np.ndarray
    formulation: str = "plane_strain"

    @property
    def stress_out_of_plane(self) -> np.ndarray:
        """(K,n) MPa, the stress normal to the model plane: szz in plane strain,
        0 in plane stress, the hoop stress s_tt of an axisymmetric body."""
        return self.stress[..., 3]

    @property
    def hoop_stress(self) -> np.ndarray | None:
        """(K,n) MPa, s_tt of an axisymmetric body (None for the planar formulations)."""
        return self.stress[..., 3] if self.formulation == "axisymmetric" else None

    @property
    def stress_tensor(self) -> np.ndarray:
        """(K,n,6) MPa in VTK's order of a symmetric tensor: xx, yy, zz, xy, yz, xz."""
        s = self.stress
        z = np.zeros(s.shape[:-1])
        return np.stack([s[..., 0], s[..., 1], s[..., 3], s[..., 2], z, z], axis=-1)

    @property
    def von_mises(self) -> np.ndarray:
        """(K,n) MPa, von Mises stress with the out-of-plane component (szz in plane
        strain, 0 in plane stress, s_tt axisymmetric: a principal stress in all three)."""
        sx, sy, sxy, sz = (self.stress[..., i] for i in range(4))
        return np.sqrt(0.5 * ((sx - sy) ** 2 + (sy - sz) ** 2 + (sz - sx) ** 2) + 3.0 * sxy ** 2)


class Results:
    """One ``Problem.solve`` result plus the scene name, the meshes and output settings.

    ``mu_label`` is the folder label (``mu_<label>``); ``profiles`` lists the
    (body, boundary) profiles to write and plot; ``setup_timings`` are the
    stage times of ``Problem.setup`` (shared by all friction cases); ``layout``
    says where the pairs lie (body, node, arc length s, line cells), None when
    unknown (then :attr:`s` is NaN and figures plot against x).

    ``results["key"]`` reads a key of the solve dict (:meth:`to_dict`), for
    code written when ``Problem.solve`` returned the dict."""

    def __init__(self, data: Mapping[str, Any], scene: str, meshes: Mapping[str, MeshInfo], *,
                 mu_label: str | None = None, setup_timings: Mapping[str, float] | None = None,
                 profiles: Sequence[tuple[str, str]] = (),
                 layout: ContactLayout | None = None,
                 scene_fingerprint: str | None = None,
                 formulations: Mapping[str, str] | None = None) -> None:
        miss = [k for k in sorted(_REQUIRED) if k not in data]
        if miss:
            raise ValueError(f"solve result lacks keys: {', '.join(miss)}")
        self.scene = str(scene)
        self.mu = float(data["mu"])
        self.mu_label = mu_label if mu_label is not None else repr(self.mu)
        self.increments = int(data["increments"])
        self.load_factor = _arr(data, "load_factor", float)
        self.pair_x = _arr(data, "pair_x", float)
        self.pair_y = _arr(data, "pair_y", float)
        K, p = len(self.load_factor), len(self.pair_x)
        _shape("load_factor", self.load_factor, (self.increments,))
        _shape("pair_y", self.pair_y, (p,))
        for k in PAIR_KEYS:
            a = _arr(data, k, float)
            _shape(k, a, (K, p))
            setattr(self, k, a)
        self.status = _arr(data, "status", np.int8)
        _shape("status", self.status, (K, p))
        for k, dt in INC_KEYS.items():
            a = _arr(data, k, dt)
            _shape(k, a, (K,))
            setattr(self, k, a)
        ramp = {"time": self.load_factor, "step": np.ones(K), "thermal_change": np.full(K, np.nan)}
        for k, dt in OPTIONAL_INC.items():
            a = _arr(data, k, dt) if k in data else ramp[k].astype(dt)
            _shape(k, a, (K,))
            setattr(self, k, a)
        for k, dt in OPTIONAL_PAIR.items():
            a = _arr(data, k, dt) if k in data else np.full((K, p), np.nan)
            _shape(k, a, (K, p))
            setattr(self, k, a)
        self.area = _arr(data, "area", float) if "area" in data else np.full(p, np.nan)
        _shape("area", self.area, (p,))
        self.bodies: list[BodyResult] = []
        forms = dict(formulations or {})
        for i, b in enumerate(data["bodies"]):
            name = str(b["name"])
            f = {k: np.asarray(b[k], dtype=float) for k in (*BODY_KEYS, "reaction")}
            n = f["T"].shape[1] if f["T"].ndim == 2 else -1
            for k, tail in BODY_KEYS.items():
                _shape(f"bodies[{i}].{k}", f[k], (K, n, *tail))
            _shape(f"bodies[{i}].reaction", f["reaction"], (K, 2))
            self.bodies.append(BodyResult(name, **f, formulation=str(forms.get(name, "plane_strain"))))
        self.timings = {str(k): float(v) for k, v in dict(data["timings"]).items()}
        self.setup_timings = {str(k): float(v) for k, v in dict(setup_timings or {}).items()}
        self.meshes = dict(meshes)
        for b in self.bodies:
            m = self.meshes.get(b.name)
            if m is not None and len(m.coords) != b.T.shape[1]:
                raise ValueError(f"mesh of body '{b.name}' has {len(m.coords)} nodes, "
                                 f"results have {b.T.shape[1]}")
        self.profiles = tuple((str(a), str(c)) for a, c in profiles)
        if layout is not None and layout.n_pairs != p:
            raise ValueError(f"contact layout has {layout.n_pairs} pairs, results have {p}")
        self.layout = layout
        #: :attr:`Scene.fingerprint <thermocontact.scene.Scene.fingerprint>` of the
        #: scene solved (None when the results did not come from a scene)
        self.scene_fingerprint = None if scene_fingerprint is None else str(scene_fingerprint)
        self.extra = {k: v for k, v in data.items() if k not in _KNOWN}

    # the read-only mapping view of the solve dict
    def __getitem__(self, key: str) -> Any:
        return self.to_dict()[key]

    def keys(self):
        return self.to_dict().keys()

    def __iter__(self):
        return iter(self.to_dict())

    def __contains__(self, key: object) -> bool:
        return key in self.to_dict()

    # ------------------------------------------------------------------ access
    @property
    def n_pairs(self) -> int:
        return len(self.pair_x)

    @property
    def formulations(self) -> dict[str, str]:
        """Each body's formulation by name: plane_strain, plane_stress or axisymmetric."""
        return {b.name: b.formulation for b in self.bodies}

    @property
    def force_unit(self) -> str:
        """'N/mm' (per unit thickness: plane strain) or 'N' (totals: plane stress,
        axisymmetric) for the forces of the pairs' bodies; Q's unit is the same
        with W for N."""
        idx = set(self.layout.body.tolist()) if self.layout is not None and self.n_pairs else None
        forms = {b.formulation for i, b in enumerate(self.bodies) if idx is None or i in idx}
        units = {"N/mm" if f == "plane_strain" else "N" for f in forms} or {"N/mm"}
        return units.pop() if len(units) == 1 else "N/mm or N"

    @property
    def heat_unit(self) -> str:
        """Q's unit: 'W/mm' or 'W' (as :attr:`force_unit`)."""
        return self.force_unit.replace("N", "W")

    def body(self, name: str) -> BodyResult:
        for b in self.bodies:
            if b.name == name:
                return b
        raise KeyError(f"no body '{name}' (bodies: {', '.join(b.name for b in self.bodies)})")

    def stage_timings(self) -> dict[str, float]:
        """Seconds per stage: setup stages from ``Problem.setup``, the rest from ``solve``."""
        return {**self.timings, **self.setup_timings}

    def profile(self, body: str, boundary: str, k: int = -1) -> dict[str, np.ndarray]:
        """x, y, u_x, u_y (mm), T (degC) of a boundary's nodes at increment index k
        (default the last), sorted along the boundary starting from its lower-left end."""
        m = self.meshes[body]
        nodes = m.boundary_nodes[boundary]
        X = m.coords[nodes]
        if len(nodes) > 1 and tuple(X[-1]) < tuple(X[0]):
            nodes, X = nodes[::-1], X[::-1]
        b = self.body(body)
        return {"x": X[:, 0], "y": X[:, 1], "u_x": b.u[k, nodes, 0], "u_y": b.u[k, nodes, 1],
                "T": b.T[k, nodes]}

    # ------------------------------------------------------------- derived
    @property
    def total_normal_force(self) -> np.ndarray:
        """Sum of the pair normal forces P per increment, (K,) N/mm."""
        return self.P.sum(axis=1)

    @property
    def resultant_tangential_force(self) -> np.ndarray:
        """Sum of the signed tangential forces S_T per increment, (K,) N/mm."""
        return self.S_T.sum(axis=1)

    @property
    def total_heat_flow(self) -> np.ndarray:
        """Sum of the pair heat flows Q (body 1 into body 2) per increment, (K,) W/mm."""
        return self.Q.sum(axis=1)

    @property
    def s(self) -> np.ndarray:
        """(p,) mm, arc length of each pair's body-1 node along its contact boundary
        from the boundary's first node; NaN without a layout."""
        return self.layout.s if self.layout is not None else np.full(self.n_pairs, np.nan)

    @property
    def pressure_lumped(self) -> np.ndarray:
        """(K,p) MPa, max(P, 0) / area: never negative, exactly 0 where open
        (what ABAQUS and CalculiX report as CPRESS)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            v = np.maximum(self.P, 0.0) / self.area
        return np.where(self.status == 0, 0.0, v)

    @property
    def shear_lumped(self) -> np.ndarray:
        """(K,p) MPa, S_T / area, 0 where open (CSHEAR)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            v = self.S_T / self.area
        return np.where(self.status == 0, 0.0, v)

    @property
    def slip_total(self) -> np.ndarray:
        """(K,p) mm, accumulated signed slip: the sum of ``slip`` over the increments
        up to k at which the pair was closed (an open pair's tangential motion is
        not slip)."""
        return np.cumsum(np.where(self.status != 0, self.slip, 0.0), axis=0)

    @property
    def interface_heat_flux(self) -> np.ndarray:
        """(K,p) W/mm^2, Q / area: the interface heat flux from body 1 into body 2 (either
        sign; not zeroed where open, since a gap conductance conducts across a gap)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.Q / self.area

    @property
    def temperature_jump(self) -> np.ndarray:
        """(K,p) degC, T1 - T2 across each pair (0 at a closed perfect pair)."""
        return self.T1 - self.T2

    @property
    def peak_pressure(self) -> float | None:
        """Largest contact pressure at the final increment, MPa (None without pairs)."""
        return float(self.pressure[-1].max()) if self.n_pairs else None

    @property
    def peak_pressure_x(self) -> float | None:
        """x (mm) of the pair carrying :attr:`peak_pressure`."""
        return float(self.pair_x[np.argmax(self.pressure[-1])]) if self.n_pairs else None

    def stick_extent(self, k: int = -1) -> float | None:
        """Largest x (mm) of the contiguous stick zone that contains the pair at x = 0,
        at increment index k (default the last); None if that pair is not sticking
        or there is no pair at x = 0. Contiguity is along x."""
        if not self.n_pairs:
            return None
        x = self.pair_x
        tol = 1e-9 * max(float(np.ptp(x)), 1.0)
        order = np.argsort(x, kind="stable")
        xs, st = x[order], self.status[k][order]
        at0 = np.flatnonzero(np.abs(xs) <= tol)
        if len(at0) == 0 or not np.all(st[at0] == 1):
            return None
        # first non-stick pair beyond x = 0; the zone ends just before it
        beyond = np.flatnonzero((st != 1) & (np.arange(len(xs)) > at0[-1]))
        end = beyond[0] - 1 if len(beyond) else len(xs) - 1
        return float(xs[end])

    @property
    def first_contact_increment(self) -> int | None:
        """1-based increment at which some pair first closes (status stick or slip)."""
        closed = np.flatnonzero((self.status != 0).any(axis=1))
        return int(closed[0]) + 1 if len(closed) else None

    def to_dict(self) -> dict[str, Any]:
        """The solve dict this object wraps (arrays shared, not copied)."""
        d: dict[str, Any] = {"mu": self.mu, "increments": self.increments,
                             "load_factor": self.load_factor, "pair_x": self.pair_x,
                             "pair_y": self.pair_y, "status": self.status,
                             "timings": dict(self.timings)}
        for k in (*PAIR_KEYS, *INC_KEYS, *OPTIONAL_INC, *OPTIONAL_PAIR, "area"):
            d[k] = getattr(self, k)
        d["bodies"] = [{"name": b.name, "u": b.u, "T": b.T, "stress": b.stress, "flux": b.flux,
                        "reaction": b.reaction} for b in self.bodies]
        d.update(self.extra)
        return d

    # --------------------------------------------------------------- storage
    def save(self, path: str | Path) -> tuple[Path, Path]:
        """Write ``<path>.npz`` (arrays) and ``<path>.json`` (everything else); lossless."""
        base = _base(path)
        arrays: dict[str, np.ndarray] = {}
        d = self.to_dict()
        for k in _ARRAYS:
            arrays[k] = np.asarray(d[k])
        for i, b in enumerate(self.bodies):
            for k in (*BODY_KEYS, "reaction"):
                arrays[f"body{i}.{k}"] = getattr(b, k)
        meshes = []
        for i, (name, m) in enumerate(self.meshes.items()):
            arrays[f"mesh{i}.coords"] = m.coords
            arrays[f"mesh{i}.elements"] = m.elements
            for j, (b, nodes) in enumerate(m.boundary_nodes.items()):
                arrays[f"mesh{i}.boundary{j}"] = nodes
                if m.boundary_edges is not None and b in m.boundary_edges:
                    arrays[f"mesh{i}.edges{j}"] = m.boundary_edges[b]
            meshes.append({"name": name, "kind": m.kind, "boundaries": list(m.boundary_nodes)})
        layout = None
        if self.layout is not None:
            layout, la = self.layout.to_json()
            arrays.update({f"layout.{k}": v for k, v in la.items()})
        extra_json, extra_arrays = {}, []
        for k, v in self.extra.items():
            if isinstance(v, np.ndarray):
                arrays[f"extra.{k}"] = v
                extra_arrays.append(k)
            else:
                extra_json[k] = v
        meta = {"format": _FORMAT, "version": 1, "scene": self.scene, "mu": self.mu,
                "mu_label": self.mu_label, "increments": self.increments,
                "timings": self.timings, "setup_timings": self.setup_timings,
                "bodies": [b.name for b in self.bodies], "meshes": meshes,
                "profiles": [list(p) for p in self.profiles], "layout": layout,
                "formulations": self.formulations,
                "extra": extra_json, "extra_arrays": extra_arrays,
                "scene_fingerprint": self.scene_fingerprint}
        npz, js = base.with_name(base.name + ".npz"), base.with_name(base.name + ".json")
        with open(npz, "wb") as f:
            np.savez_compressed(f, **arrays)
        js.write_text(json.dumps(meta, indent=1, default=_json_default) + "\n")
        return npz, js

    @classmethod
    def load(cls, path: str | Path) -> "Results":
        """Read what :meth:`save` wrote (``path`` with or without ``.npz``/``.json``).

        Raises :class:`~thermocontact.errors.ResultsError` naming the file for a
        missing, truncated or corrupt ``.json`` or ``.npz``, one that is not a
        regular file, or two that do not belong together."""
        base = _base(path)
        js, npz = base.with_name(base.name + ".json"), base.with_name(base.name + ".npz")
        meta = _read_meta(js)
        try:
            check_regular(npz)
            with np.load(npz, allow_pickle=False) as z:
                a = {k: z[k] for k in z.files}
        except Exception as e:  # a truncated zip raises many types (BadZipFile, EOFError, zlib.error)
            raise ResultsError(npz, f"cannot read the results: {_why(e)}") from None
        try:
            return cls._from_saved(meta, a)
        except (KeyError, IndexError, TypeError, ValueError, AttributeError) as e:
            raise ResultsError(npz, f"does not match {js.name} (truncated or corrupt results): "
                                    f"{_why(e)}") from None

    @classmethod
    def _from_saved(cls, meta: dict, a: dict[str, np.ndarray]) -> "Results":
        data: dict[str, Any] = {k: a[k] for k in _ARRAYS if k in a}
        data.update(mu=meta["mu"], increments=meta["increments"], timings=meta["timings"])
        data["bodies"] = [{"name": n, **{k: a[f"body{i}.{k}"] for k in (*BODY_KEYS, "reaction")}}
                          for i, n in enumerate(meta["bodies"])]
        data.update(meta["extra"])
        for k in meta["extra_arrays"]:
            data[k] = a[f"extra.{k}"]
        meshes = {}
        for i, m in enumerate(meta["meshes"]):
            bn = {b: a[f"mesh{i}.boundary{j}"] for j, b in enumerate(m["boundaries"])}
            be = {b: a[f"mesh{i}.edges{j}"] for j, b in enumerate(m["boundaries"])
                  if f"mesh{i}.edges{j}" in a}
            meshes[m["name"]] = MeshInfo(m["kind"], a[f"mesh{i}.coords"], a[f"mesh{i}.elements"],
                                         bn, be or None)
        layout = None
        if meta.get("layout") is not None:
            layout = ContactLayout.from_json(meta["layout"], {k[len("layout."):]: v for k, v in a.items()
                                                              if k.startswith("layout.")})
        return cls(data, meta["scene"], meshes, mu_label=meta["mu_label"],
                   setup_timings=meta["setup_timings"],
                   profiles=[tuple(p) for p in meta["profiles"]], layout=layout,
                   scene_fingerprint=meta.get("scene_fingerprint"),
                   formulations=meta.get("formulations"))

    def __repr__(self) -> str:
        return (f"Results(scene={self.scene!r}, mu={self.mu!r}, increments={self.increments}, "
                f"pairs={self.n_pairs}, bodies={[b.name for b in self.bodies]})")


def _read_meta(js: Path) -> dict:
    """The content of a results ``.json`` (ResultsError naming it if unusable)."""
    try:
        meta = json.loads(read_text(js))
    except FileNotFoundError:
        raise ResultsError(js, "cannot read the results: no such file") from None
    except NotRegularFileError as e:
        raise ResultsError(js, f"cannot read the results: {e.reason}") from None
    except (OSError, ValueError, RecursionError) as e:  # JSON and UTF-8 errors are ValueErrors
        raise ResultsError(js, f"cannot read the results: {_why(e)}") from None
    if not isinstance(meta, dict) or meta.get("format") != _FORMAT:
        raise ResultsError(js, "not a thermocontact results file")
    for key, typ in _META.items():
        if not isinstance(meta.get(key), typ):
            raise ResultsError(js, f"truncated or corrupt results: '{key}' is "
                                   f"{'missing' if key not in meta else 'of the wrong type'}")
    return meta


#: the entries of a results .json that :meth:`Results.load` needs, and their types
_META = {"scene": str, "mu": (int, float), "mu_label": str, "increments": int, "timings": dict,
         "setup_timings": dict, "bodies": list, "meshes": list, "profiles": list,
         "extra": dict, "extra_arrays": list}


def _why(e: BaseException) -> str:
    """An exception as one line without the file name (the caller names the file)."""
    if isinstance(e, FileNotFoundError):
        return "no such file"
    if isinstance(e, NotRegularFileError):
        return e.reason
    if isinstance(e, OSError) and e.strerror:
        return e.strerror
    text = " ".join(str(e).split())
    if isinstance(e, KeyError):
        return f"missing entry {text}"
    return f"{type(e).__name__}: {text}" if text else type(e).__name__


def _arr(d: Mapping[str, Any], k: str, dtype) -> np.ndarray:
    return np.asarray(d[k]).astype(dtype, copy=False)


def _shape(name: str, a: np.ndarray, want: tuple[int, ...]) -> None:
    if a.shape != want:
        raise ValueError(f"solve result '{name}' has shape {a.shape}, expected {want}")


def _base(path: str | Path) -> Path:
    p = Path(path)
    return p.with_suffix("") if p.suffix in (".npz", ".json") else p


def _json_default(x: Any) -> Any:
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"cannot store {type(x).__name__} in results json")


def finite_or_none(x: float | None) -> float | None:
    """JSON has no NaN/inf: map them to null."""
    return None if x is None or not math.isfinite(x) else float(x)
