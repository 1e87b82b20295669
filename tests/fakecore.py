"""Test double of ``thermocontact._core`` for running the Python layer's tests
while the compiled extension is not built.

It follows ``python/thermocontact/_core.pyi``: the exception hierarchy, a real
structured ``Mesh`` (so pairing and output code see genuine coordinates), and
``Body``/``Problem`` classes that record what they are given. ``Problem.solve``
returns arrays of the documented shapes filled with simple deterministic
numbers. They are NOT a solution of anything: tests that check physics must
require the real core (see ``conftest.requires_core``).
"""

from __future__ import annotations

import numpy as np

__version__ = "0.0.0+fake"
FAKE = True


class ThermocontactError(Exception): ...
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


def _graded(a: float, b: float, n: int, r: float) -> np.ndarray:
    """n+1 element-corner positions on [a, b], consecutive sizes in ratio r."""
    i = np.arange(n + 1)
    f = i / n if abs(r - 1.0) < 1e-12 else (r ** i - 1.0) / (r ** n - 1.0)
    return a + (b - a) * f


class Mesh:
    def __init__(self, coords, elements, boundaries=None):
        self._x = np.ascontiguousarray(coords, dtype=float)
        el = np.array(elements, dtype=np.int64)
        if el.ndim != 2 or el.shape[1] not in (4, 8):
            raise MeshError("elements must be (m,4) or (m,8)")
        if el.min() < 0 or el.max() >= len(self._x):
            raise MeshError("element node id out of range")
        # re-orient clockwise elements (signed area of the corner polygon)
        c = self._x[el[:, :4]]
        area = 0.5 * np.sum(c[:, :, 0] * np.roll(c[:, :, 1], -1, 1)
                            - np.roll(c[:, :, 0], -1, 1) * c[:, :, 1], axis=1)
        cw = area < 0
        if np.any(cw):
            flip = [0, 3, 2, 1] + ([7, 6, 5, 4] if el.shape[1] == 8 else [])
            el[cw] = el[cw][:, flip]
        self._el = el
        self._b = {k: np.asarray(v, dtype=np.int64) for k, v in (boundaries or {}).items()}
        w = 3 if el.shape[1] == 8 else 2
        for k, v in self._b.items():
            if v.ndim != 2 or v.shape[1] != w:
                raise BoundaryError(f"boundary '{k}' must be (n,{w})")

    @staticmethod
    def rectangle(x0, x1, y0, y1, nx, ny, grading_x=1.0, grading_y=1.0, kind="Q8"):
        xs, ys = _graded(x0, x1, nx, grading_x), _graded(y0, y1, ny, grading_y)
        if kind == "Q8":
            xg = np.empty(2 * nx + 1); xg[::2] = xs; xg[1::2] = 0.5 * (xs[:-1] + xs[1:])
            yg = np.empty(2 * ny + 1); yg[::2] = ys; yg[1::2] = 0.5 * (ys[:-1] + ys[1:])
            I, J = np.meshgrid(np.arange(2 * nx + 1), np.arange(2 * ny + 1))
            keep = ~((I % 2 == 1) & (J % 2 == 1))
            ids = -np.ones(I.shape, dtype=np.int64)
            ids[keep] = np.arange(keep.sum())
            coords = np.column_stack([xg[I[keep]], yg[J[keep]]])
            ex, ey = np.meshgrid(np.arange(nx), np.arange(ny))
            ex, ey = 2 * ex.ravel(), 2 * ey.ravel()
            el = np.column_stack([ids[ey, ex], ids[ey, ex + 2], ids[ey + 2, ex + 2], ids[ey + 2, ex],
                                  ids[ey, ex + 1], ids[ey + 1, ex + 2], ids[ey + 2, ex + 1],
                                  ids[ey + 1, ex]])
            e = 2 * np.arange(nx); f = 2 * np.arange(ny)
            T, R = 2 * ny, 2 * nx
            b = {
                "bottom": np.column_stack([ids[0, e], ids[0, e + 1], ids[0, e + 2]]),
                "right": np.column_stack([ids[f, R], ids[f + 1, R], ids[f + 2, R]]),
                "top": np.column_stack([ids[T, e + 2], ids[T, e + 1], ids[T, e]]),
                "left": np.column_stack([ids[f + 2, 0], ids[f + 1, 0], ids[f, 0]]),
            }
        else:
            I, J = np.meshgrid(np.arange(nx + 1), np.arange(ny + 1))
            ids = np.arange(I.size).reshape(I.shape)
            coords = np.column_stack([xs[I.ravel()], ys[J.ravel()]])
            ex, ey = np.meshgrid(np.arange(nx), np.arange(ny))
            ex, ey = ex.ravel(), ey.ravel()
            el = np.column_stack([ids[ey, ex], ids[ey, ex + 1], ids[ey + 1, ex + 1], ids[ey + 1, ex]])
            e, f = np.arange(nx), np.arange(ny)
            b = {"bottom": np.column_stack([ids[0, e], ids[0, e + 1]]),
                 "right": np.column_stack([ids[f, nx], ids[f + 1, nx]]),
                 "top": np.column_stack([ids[ny, e + 1], ids[ny, e]]),
                 "left": np.column_stack([ids[f + 1, 0], ids[f, 0]])}
        return Mesh(coords, el, b)

    coords = property(lambda s: s._x.copy())
    elements = property(lambda s: s._el.copy())
    kind = property(lambda s: "Q8" if s._el.shape[1] == 8 else "Q4")
    n_nodes = property(lambda s: len(s._x))
    n_elements = property(lambda s: len(s._el))
    boundary_names = property(lambda s: sorted(s._b))

    def boundary_edges(self, name):
        if name not in self._b:
            raise BoundaryError(f"unknown boundary '{name}'")
        return self._b[name].copy()

    def boundary_nodes(self, name):
        """Chain the edges from the lexicographically smallest free end."""
        e = self.boundary_edges(name)
        ends = np.concatenate([e[:, 0], e[:, -1]])
        u, cnt = np.unique(ends, return_counts=True)
        free = u[cnt == 1]
        cand = free if len(free) else u
        start = cand[np.lexsort((self._x[cand, 1], self._x[cand, 0]))[0]]
        out, cur, left = [start], start, list(range(len(e)))
        while left:
            for j in left:
                a, b = e[j, 0], e[j, -1]
                if cur in (a, b):
                    seq = list(e[j]) if cur == a else list(e[j][::-1])
                    out += seq[1:]
                    cur = seq[-1]
                    left.remove(j)
                    break
            else:
                break
        return np.array(list(dict.fromkeys(out)), dtype=np.int64)


class Material:
    def __init__(self, E, nu, k, alpha):
        if not E > 0 or not -1 < nu < 0.5 or not k > 0:
            raise MaterialError("bad material")
        self.E, self.nu, self.k, self.alpha = E, nu, k, alpha


class Body:
    def __init__(self, name, mesh, material, gauss=None):
        self._name, self._mesh, self.material, self.gauss = name, mesh, material, gauss
        self.calls: list[tuple] = []

    name = property(lambda s: s._name)
    mesh = property(lambda s: s._mesh)

    def _chk(self, b):
        if b not in self._mesh.boundary_names:
            raise BoundaryError(f"unknown boundary '{b}'")

    def fix(self, boundary, dof, value=0.0, ramp=False):
        self._chk(boundary); self.calls.append(("fix", boundary, dof, value, ramp))

    def fix_nodes(self, nodes, dof, value=0.0, ramp=False):
        self.calls.append(("fix_nodes", tuple(nodes), dof, value, ramp))

    def temperature(self, boundary, value, ramp=True):
        self._chk(boundary); self.calls.append(("temperature", boundary, value, ramp))

    def traction(self, boundary, tx, ty, ramp=True):
        self._chk(boundary); self.calls.append(("traction", boundary, tx, ty, ramp))

    def pressure(self, boundary, p, ramp=True):
        self._chk(boundary); self.calls.append(("pressure", boundary, p, ramp))

    def heat_flux(self, boundary, q, ramp=True):
        self._chk(boundary); self.calls.append(("heat_flux", boundary, q, ramp))

    def convection(self, boundary, h, t_inf, ramp=False):
        self._chk(boundary); self.calls.append(("convection", boundary, h, t_inf, ramp))

    def free_modes(self, modes):
        self.calls.append(("free_modes", tuple(modes)))


class Problem:
    def __init__(self, bodies, memory_limit_mb=2048.0):
        if not memory_limit_mb > 0:
            raise InputError("memory_limit_mb must be > 0")
        self.bodies = list(bodies)
        self.memory_limit_mb = memory_limit_mb
        self.pairs: list[dict] = []

    def add_pairs(self, body1, nodes1, body2, nodes2, normals, gaps,
                  rigid_temperature=None, rigid_temperature_ramp=False):
        nodes1 = np.asarray(nodes1, dtype=np.int64)
        normals, gaps = np.asarray(normals, float), np.asarray(gaps, float)
        if normals.shape != (len(nodes1), 2) or gaps.shape != (len(nodes1),):
            raise ContactError("normals (p,2) and gaps (p,) must match nodes1")
        if (body2 is None) != (nodes2 is None):
            raise ContactError("body2 and nodes2 go together")
        self.pairs.append(dict(body1=body1, nodes1=nodes1, body2=body2,
                               nodes2=None if nodes2 is None else np.asarray(nodes2, np.int64),
                               normals=normals, gaps=gaps, rigid_temperature=rigid_temperature,
                               rigid_temperature_ramp=rigid_temperature_ramp))

    @property
    def n_pairs(self):
        return sum(len(p["nodes1"]) for p in self.pairs)

    def setup(self):
        return {"assembly": 0.001, "factorization": 0.002, "condensation": 0.003, "thermal": True}

    def solve(self, mu, increments, options=None):
        known = {"max_pivots", "max_restarts", "warm_start", "pairing", "verify_tol"}
        bad = set(options or {}) - known
        if bad:
            raise InputError(f"unknown solver option '{bad.pop()}'")
        K, p = increments, self.n_pairs
        lf = np.arange(1, K + 1) / K
        X = np.concatenate([self.bodies[g["body1"]].mesh.coords[g["nodes1"]] for g in self.pairs]) \
            if self.pairs else np.zeros((0, 2))
        x, y = X[:, 0], X[:, 1]
        P = np.outer(lf, 1.0 + x)
        status = np.where(x[None, :] < 2.0 * lf[:, None], 1, 2).astype(np.int8)
        status[0, -1:] = 0
        S = mu * P * (status == 2)
        bodies = []
        for b in self.bodies:
            X = b.mesh.coords
            n = len(X)
            bodies.append(dict(
                name=b.name,
                u=lf[:, None, None] * 1e-3 * X[None],
                T=lf[:, None] * (10.0 + X[None, :, 1]),
                stress=np.broadcast_to(-lf[:, None, None], (K, n, 4)).copy(),
                flux=np.zeros((K, n, 2)),
                reaction=np.column_stack([lf, -lf]),
            ))
        return dict(
            mu=float(mu), increments=K, load_factor=lf, pair_x=x.copy(), pair_y=y.copy(),
            P=P, S_T=S, Q=0.01 * P, gap=np.where(status == 0, 0.01, 0.0),
            slip=np.where(status == 2, 1e-4, 0.0), pressure=2.0 * P, shear=2.0 * S,
            T1=np.full((K, p), 50.0), T2=np.full((K, p), 50.0), status=status,
            pivots=np.full(K, 3, dtype=np.int64), restarts=np.zeros(K, dtype=np.int64),
            warm=np.ones(K, dtype=bool), residual=np.full(K, 1e-12),
            thermal_violations=np.zeros(K, dtype=np.int64), bodies=bodies,
            support_residual=np.zeros(K), lcp_size=3 * p, friction_rows=p, thermal_rows=p,
            timings=dict(assembly=0.0, factorization=0.0, condensation=0.0,
                         lcp_build=0.001, lcp=0.002, recovery=0.001),
        )
