"""Independent existence check of an LCP: solve it as a mixed-integer feasibility problem.

    TC_DUMP_SEEDS=6,22,50 cargo test -p tc-core --test contact_fuzz dump_lcps -- --ignored
    python benchmarks/lcp_milp.py /tmp/lcp_6.txt /tmp/lcp_22.txt ...

z = M w + r, w >= 0, z >= 0, and for each i a binary y_i with w_i <= U y_i,
z_i <= U (1 - y_i) (pairing groups (a, b): y_a = y_b). The problem is first
equilibrated (row and column max-norms to 1, as the core's solver does), so one
big-M U = 1e6 bounds solutions up to 1e6 times the data's scale. The MILP's
basis is then polished (its basic equations solved exactly). A point whose
residual relative to the problem's scale (max |r|, max |M w|) is ~1e-12
shows that a solution exists (so a ray termination of Lemke's method on it is
a solver failure); the row-by-row residual of lcp::verify is printed too (it
is 1 wherever a round-off entry of r keeps its sign). "No solution" means none
within the bound. Needs scipy (HiGHS).
"""

from __future__ import annotations

import sys

import numpy as np


def read(path):
    with open(path) as f:
        n, ng = map(int, f.readline().split())
        m = np.array([list(map(float, f.readline().split())) for _ in range(n)])
        r = np.array(list(map(float, f.readline().split())))
        groups = [tuple(map(int, f.readline().split())) for _ in range(ng)]
    return m, r, groups


def equilibrate(m, sweeps=8):
    n = len(m)
    dr, dc = np.ones(n), np.ones(n)
    for _ in range(sweeps):
        a = np.abs(m * dr[:, None] * dc[None, :])
        rmax, cmax = a.max(axis=1), a.max(axis=0)
        dr = np.where(rmax > 0, dr / np.sqrt(np.where(rmax > 0, rmax, 1)), dr)
        dc = np.where(cmax > 0, dc / np.sqrt(np.where(cmax > 0, cmax, 1)), dc)
    return dr, dc


def residual(m, r, w):
    """The core's relative residual (lcp::verify, without followers)."""
    z = m @ w + r
    zs = np.abs(r) + np.abs(m * w[None, :]).sum(axis=1)
    kappa = np.abs(m).max(axis=0)
    kappa[kappa == 0] = 1.0
    s = np.maximum(np.maximum(zs, kappa * np.abs(w)), 1e-300)
    comp = np.minimum(np.abs(z), np.abs(w * kappa)) / s
    feas = np.maximum(np.maximum(-z, -w * kappa), 0) / s
    return float(max(comp.max(), feas.max()))


def global_residual(m, r, w):
    """Complementarity and feasibility relative to the problem's scale (max |r|, max |M w|)."""
    z = m @ w + r
    kappa = np.abs(m).max(axis=0)
    kappa[kappa == 0] = 1.0
    wk = w * kappa
    s = max(np.abs(r).max(), np.abs(m * w[None, :]).sum(axis=1).max(), 1e-300)
    comp = np.minimum(np.abs(z), np.abs(wk)).max() / s
    feas = max(float(np.maximum(-z, 0).max()), float(np.maximum(-wk, 0).max())) / s
    return float(max(comp, feas))


def solve_milp(m, r, groups, big=1e6):
    from scipy.optimize import Bounds, LinearConstraint, milp

    n = len(r)
    dr, dc = equilibrate(m)
    ms = m * dr[:, None] * dc[None, :]
    rs = r * dr
    scale = max(np.abs(rs).max(), 1e-300)
    rs = rs / scale  # w scales with r: solve for w / scale
    # variables x = [w (n), z (n), y (n)]
    eye = np.eye(n)
    rows = [np.hstack([ms, -eye, np.zeros((n, n))])]          # M w - z = -r
    lo, hi = [-rs], [-rs]
    rows.append(np.hstack([eye, np.zeros((n, n)), -big * eye]))  # w - U y <= 0
    lo.append(np.full(n, -np.inf)); hi.append(np.zeros(n))
    rows.append(np.hstack([np.zeros((n, n)), eye, big * eye]))   # z + U y <= U
    lo.append(np.full(n, -np.inf)); hi.append(np.full(n, big))
    for a, b in groups:
        g = np.zeros((1, 3 * n))
        g[0, 2 * n + a], g[0, 2 * n + b] = 1.0, -1.0
        rows.append(g); lo.append(np.zeros(1)); hi.append(np.zeros(1))
    cons = LinearConstraint(np.vstack(rows), np.concatenate(lo), np.concatenate(hi))
    integrality = np.concatenate([np.zeros(2 * n), np.ones(n)])
    bounds = Bounds(np.zeros(3 * n), np.concatenate([np.full(2 * n, np.inf), np.ones(n)]))
    res = milp(np.zeros(3 * n), constraints=cons, integrality=integrality, bounds=bounds,
               options={"time_limit": 120, "mip_rel_gap": 0})
    if res.x is None:
        return res.status, None
    w = res.x[:n] * dc * scale
    # polish: keep the basis the MILP chose and re-solve the equations exactly
    y = res.x[2 * n:] > 0.5
    if y.any():
        idx = np.flatnonzero(y)
        try:
            wb = np.linalg.solve(m[np.ix_(idx, idx)], -r[idx])
            w2 = np.zeros(n)
            w2[idx] = wb
            if global_residual(m, r, w2) < global_residual(m, r, w):
                w = w2
        except np.linalg.LinAlgError:
            pass
    return res.status, w


def main(paths) -> int:
    for p in paths:
        m, r, groups = read(p)
        status, w = solve_milp(m, r, groups)
        if w is None:
            print(f"{p}: n={len(r)}: no solution with |w| <= 1e6 x scale (MILP status {status})")
        else:
            print(f"{p}: n={len(r)}: a solution: residual {global_residual(m, r, w):.2e} relative "
                  f"to the problem's scale ({residual(m, r, w):.2e} row by row, as lcp::verify), "
                  f"{int((w > 0).sum())} positive w")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
