//! Lemke's complementary pivoting for the LCP (eqs 55–57)
//!
//! ```text
//!     z = M·w + r,   w ≥ 0,   z ≥ 0,   wᵀz = 0        (M: n×n, r: n)
//! ```
//!
//! with the paper's *pairing constraints* (the modified Lemke of the paper):
//! a group (leader a, follower b) requires w_b basic exactly when w_a is
//! basic (P_i with Q_i), hence z_b basic exactly when z_a is (D_n,i with Θ_i).
//!
//! Design (see docs/formulation.md §5):
//! * the problem is equilibrated first (Ruiz row/column scaling, which keeps
//!   complementarity), so every tolerance below is relative to O(1) data;
//! * the basis inverse is kept explicitly and updated by one elimination per
//!   pivot, re-factorised every `refactor_every` pivots and at the end;
//! * lexicographic minimum-ratio rule (no cycling under degeneracy), with
//!   Bullet's tie-break in favour of the artificial variable z0;
//! * followers are slaved to their leaders: follower rows must not depend on
//!   non-follower columns (the block-triangular thermal rows of eq 60); they
//!   are left out of the ratio test and of the covering vector, and swap with
//!   their leader's status by a forced pivot. When a swap leaves the basis
//!   infeasible (ERRATA item 7), the solver restarts from the current
//!   complementary basis with a fresh covering vector; restarts are counted,
//!   and a repeated basis or `max_restarts` stops it with a typed failure;
//! * every returned solution has been verified against the original data.

use std::collections::HashSet;
use std::fmt;

use faer::Mat;

/// A variable of the pivoting scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Var {
    W(usize),
    Z(usize),
    /// The artificial variable.
    Z0,
}

impl fmt::Display for Var {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Var::W(i) => write!(f, "w[{i}]"),
            Var::Z(i) => write!(f, "z[{i}]"),
            Var::Z0 => write!(f, "z0"),
        }
    }
}

/// How a solve started.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StartKind {
    /// From the all-z basis.
    Cold,
    /// The given basis was already feasible.
    Warm,
    /// Lemke from the given (infeasible) basis with a fresh covering vector.
    WarmLemke,
}

/// Why a solve failed.
#[derive(Debug, Clone, PartialEq)]
pub enum LcpFailure {
    /// No blocking variable: the entering variable can grow without bound.
    RayTermination { entering: Var, pivots: usize },
    /// The pivot budget ran out.
    PivotLimit { pivots: usize },
    /// A restart after a pairing swap reached a basis seen before.
    Cycling { restarts: usize, pivots: usize },
    /// Too many restarts after pairing swaps.
    RestartLimit { restarts: usize, pivots: usize },
    /// A forced (pairing) pivot had no usable pivot element.
    SingularSwap { group: usize, pivots: usize },
    /// Malformed input.
    Input { reason: String },
    /// The final solution did not pass verification.
    Verification { residual: f64 },
}

impl fmt::Display for LcpFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LcpFailure::RayTermination { entering, pivots } => {
                write!(f, "LCP ray termination: entering variable {entering} is unbounded after {pivots} pivots")
            }
            LcpFailure::PivotLimit { pivots } => write!(f, "LCP pivot limit reached after {pivots} pivots"),
            LcpFailure::Cycling { restarts, pivots } => {
                write!(f, "LCP cycling: restart {restarts} after a pairing swap reached a basis seen before ({pivots} pivots)")
            }
            LcpFailure::RestartLimit { restarts, pivots } => {
                write!(f, "LCP restart limit: {restarts} restarts after pairing swaps ({pivots} pivots)")
            }
            LcpFailure::SingularSwap { group, pivots } => {
                write!(f, "LCP pairing swap of group {group} has no usable pivot element ({pivots} pivots)")
            }
            LcpFailure::Input { reason } => write!(f, "LCP input: {reason}"),
            LcpFailure::Verification { residual } => {
                write!(f, "LCP solution failed verification (relative residual {residual:.3e})")
            }
        }
    }
}

/// Solver settings, validated plain data with defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct LcpOptions {
    /// Pivot budget; `None` = 50·n + 100.
    pub max_pivots: Option<usize>,
    /// Restart budget after infeasible pairing swaps; `None` = 4·groups + 10.
    pub max_restarts: Option<usize>,
    /// Re-factorise the basis every this many pivots.
    pub refactor_every: usize,
    /// Relative residual a solution must reach.
    pub verify_tol: f64,
}

impl Default for LcpOptions {
    fn default() -> Self {
        LcpOptions { max_pivots: None, max_restarts: None, refactor_every: 64, verify_tol: 1e-9 }
    }
}

/// The final basis and its inverse, for warm-starting an LCP with the same M
/// (the load increments change r only): the warm start then costs O(n²), not a
/// dense factorisation.
#[derive(Debug, Clone)]
pub struct BasisFactor {
    basic: Vec<Var>,
    binv: Mat<f64>,
}

/// A verified solution.
#[derive(Debug, Clone)]
pub struct LcpSolution {
    pub w: Vec<f64>,
    pub z: Vec<f64>,
    /// `basis[i]` is true when w_i is basic (else z_i is).
    pub basis: Vec<bool>,
    pub pivots: usize,
    pub restarts: usize,
    pub start: StartKind,
    /// Largest relative residual (feasibility, complementarity, equations).
    pub residual: f64,
    /// Followers whose value is negative (sign assumption violated, e.g. ERRATA item 9).
    pub follower_violations: Vec<usize>,
    /// Basis inverse of the scaled problem, reusable by [`solve_warm`] for the same M.
    pub factor: Option<BasisFactor>,
}

/// The problem data. `groups` holds (leader, follower) indices.
pub struct Lcp<'a> {
    pub m: &'a Mat<f64>,
    pub r: &'a [f64],
    pub groups: &'a [(usize, usize)],
}

struct State {
    n: usize,
    m: Mat<f64>,
    r: Vec<f64>,
    /// variable at each basis row
    basic: Vec<Var>,
    binv: Mat<f64>,
    x: Vec<f64>,
    d: Vec<f64>,
    follower: Vec<bool>,
    leader_group: Vec<Option<usize>>,
    groups: Vec<(usize, usize)>,
    pivots: usize,
    since_refactor: usize,
    refactor_every: usize,
    /// Which covering vector the next phase uses (see `phase`).
    covering: u32,
}

enum Step {
    Solved,
    Infeasible,
}

impl State {
    fn col(&self, v: Var) -> Vec<f64> {
        match v {
            Var::Z(i) => {
                let mut c = vec![0.0; self.n];
                c[i] = 1.0;
                c
            }
            Var::W(i) => (0..self.n).map(|k| -self.m[(k, i)]).collect(),
            Var::Z0 => self.d.iter().map(|v| -v).collect(),
        }
    }

    fn ftran(&self, a: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.n];
        for (c, &ac) in a.iter().enumerate() {
            if ac != 0.0 {
                let col = self.binv.col(c);
                for (o, b) in out.iter_mut().zip(col.iter()) {
                    *o += b * ac;
                }
            }
        }
        out
    }

    fn row_of(&self, v: Var) -> Option<usize> {
        self.basic.iter().position(|&b| b == v)
    }

    fn is_follower_row(&self, k: usize) -> bool {
        match self.basic[k] {
            Var::W(i) | Var::Z(i) => self.follower[i],
            Var::Z0 => false,
        }
    }

    /// Recomputes B⁻¹ and x from scratch; false when the basis is singular.
    fn refactor(&mut self) -> bool {
        let n = self.n;
        let mut b = Mat::<f64>::zeros(n, n);
        for (k, &v) in self.basic.iter().enumerate() {
            let c = self.col(v);
            for i in 0..n {
                b[(i, k)] = c[i];
            }
        }
        let lu = b.partial_piv_lu();
        let u = lu.U();
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for i in 0..n {
            lo = lo.min(u[(i, i)].abs());
            hi = hi.max(u[(i, i)].abs());
        }
        if n > 0 && !(lo > 1e-13 * hi.max(1e-300)) {
            return false;
        }
        use faer::linalg::solvers::DenseSolveCore;
        self.binv = lu.inverse();
        self.x = self.ftran(&self.r.clone());
        self.since_refactor = 0;
        true
    }

    /// Re-factorises only when the basic solution has drifted: ‖B x − r‖ is
    /// O(n·|non-slack columns|), a dense re-factorisation O(n³).
    /// r − B x for the current basis: O(n·|non-slack columns|).
    fn basis_residual(&self) -> Vec<f64> {
        let mut res = self.r.clone();
        for (k, &v) in self.basic.iter().enumerate() {
            let xk = self.x[k];
            if xk == 0.0 {
                continue;
            }
            match v {
                Var::Z(i) => res[i] -= xk,
                Var::W(i) => {
                    let col = self.m.col(i);
                    for (rr, mv) in res.iter_mut().zip(col.iter()) {
                        *rr += mv * xk;
                    }
                }
                Var::Z0 => {
                    for (rr, dv) in res.iter_mut().zip(&self.d) {
                        *rr += dv * xk;
                    }
                }
            }
        }
        res
    }

    /// Re-factorises only when the basic solution has drifted: ‖r − B x‖ costs
    /// O(n·|non-slack columns|), a dense re-factorisation O(n³).
    fn check_drift(&mut self) -> bool {
        self.since_refactor = 0;
        let res = self.basis_residual();
        let scale = self.r.iter().fold(self.scale_x(), |a, v| a.max(v.abs()));
        if res.iter().any(|v| v.abs() > 1e-11 * scale) {
            self.refactor();
            return true;
        }
        false
    }

    /// One step of iterative refinement of the basic solution, x += B⁻¹(r − B x):
    /// O(n²), it recovers the digits the product-form updates lost.
    fn refine(&mut self) {
        let res = self.basis_residual();
        let dx = self.ftran(&res);
        for (x, d) in self.x.iter_mut().zip(dx) {
            *x += d;
        }
    }

    fn pivot(&mut self, row: usize, alpha: &[f64], entering: Var) {
        self.pivot_fused(row, alpha, entering, None);
    }

    /// Pivots on (row, entering) with column α = B⁻¹a. When the next entering
    /// column `a_next` is known (it is the complement of the leaving variable),
    /// B⁻¹_old·a_next is accumulated in the same pass over B⁻¹ and returned as
    /// the next α = E·(B⁻¹_old a_next): one sweep of the n×n inverse per pivot
    /// instead of two (the solver is memory-bound).
    fn pivot_fused(&mut self, row: usize, alpha: &[f64], entering: Var, a_next: Option<&[f64]>) -> Option<Vec<f64>> {
        let n = self.n;
        let p = alpha[row];
        let xr = self.x[row] / p;
        for (xk, ak) in self.x.iter_mut().zip(alpha) {
            *xk -= ak * xr;
        }
        self.x[row] = xr;
        let mut y = a_next.map(|_| vec![0.0; n]);
        for c in 0..n {
            let col = self.binv.col_mut(c).try_as_col_major_mut().expect("contiguous columns").as_slice_mut();
            if let (Some(a), Some(y)) = (a_next, y.as_mut()) {
                let ac = a[c];
                if ac != 0.0 {
                    for (yk, bk) in y.iter_mut().zip(col.iter()) {
                        *yk += bk * ac;
                    }
                }
            }
            let br = col[row] / p;
            if br != 0.0 {
                // alpha[row] = p, so the row itself becomes 0 before it is set to br
                for (bk, ak) in col.iter_mut().zip(alpha) {
                    *bk -= ak * br;
                }
            }
            col[row] = br;
        }
        self.basic[row] = entering;
        self.pivots += 1;
        self.since_refactor += 1;
        y.map(|mut y| {
            let yr = y[row] / p;
            for (yk, ak) in y.iter_mut().zip(alpha) {
                *yk -= ak * yr;
            }
            y[row] = yr;
            y
        })
    }

    fn scale_x(&self) -> f64 {
        self.x.iter().fold(1.0f64, |a, v| a.max(v.abs()))
    }

    /// Lexicographic comparison of rows i and j of (x, B⁻¹) divided by a_i, a_j.
    fn lex_less(&self, i: usize, ai: f64, j: usize, aj: f64) -> bool {
        let cmp = |a: f64, b: f64| {
            let tol = 1e-11 * (1.0 + a.abs().max(b.abs()));
            if (a - b).abs() <= tol {
                None
            } else {
                Some(a < b)
            }
        };
        if let Some(l) = cmp(self.x[i] / ai, self.x[j] / aj) {
            return l;
        }
        for c in 0..self.n {
            if let Some(l) = cmp(self.binv[(i, c)] / ai, self.binv[(j, c)] / aj) {
                return l;
            }
        }
        i < j
    }

    /// Minimum-ratio row for a column α, over non-follower rows with α > tol.
    fn ratio_test(&self, alpha: &[f64]) -> Option<usize> {
        let amax = alpha.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let tol = 1e-11 * amax.max(1e-300);
        let cand: Vec<usize> = (0..self.n).filter(|&k| alpha[k] > tol && !self.is_follower_row(k)).collect();
        if cand.is_empty() {
            return None;
        }
        let ratio = |k: usize| self.x[k].max(0.0) / alpha[k];
        let best = cand.iter().map(|&k| ratio(k)).fold(f64::INFINITY, f64::min);
        let ties: Vec<usize> = cand.into_iter().filter(|&k| ratio(k) <= best + 1e-11 * (1.0 + best)).collect();
        // Bullet's fix: among tied rows prefer the artificial variable (it terminates)
        if let Some(&k) = ties.iter().find(|&&k| self.basic[k] == Var::Z0) {
            return Some(k);
        }
        let mut r = ties[0];
        for &k in &ties[1..] {
            if self.lex_less(k, alpha[k], r, alpha[r]) {
                r = k;
            }
        }
        Some(r)
    }

    /// Every non-follower basic value is ≥ 0 up to its own round-off level
    /// Σ_j |B⁻¹_kj r_j| (a tolerance relative to the row, like [`verify`]'s, so
    /// that a tiny but genuine negative entry of r is pivoted on, at any scale).
    fn feasible(&self) -> bool {
        (0..self.n).all(|k| {
            if self.x[k] >= 0.0 || self.is_follower_row(k) {
                return true;
            }
            let err: f64 = (0..self.n).map(|j| (self.binv[(k, j)] * self.r[j]).abs()).sum();
            self.x[k] >= -1e-11 * err
        })
    }

    fn complement(v: Var) -> Var {
        match v {
            Var::W(i) => Var::Z(i),
            Var::Z(i) => Var::W(i),
            Var::Z0 => Var::Z0,
        }
    }

    /// Forced pivot keeping group `g`'s follower on its leader's side.
    fn swap(&mut self, g: usize, leader_now_basic_w: bool) -> Result<(), LcpFailure> {
        let f = self.groups[g].1;
        let (enter, leave) = if leader_now_basic_w { (Var::W(f), Var::Z(f)) } else { (Var::Z(f), Var::W(f)) };
        let Some(row) = self.row_of(leave) else { return Ok(()) };
        let alpha = self.ftran(&self.col(enter));
        let amax = alpha.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if alpha[row].abs() <= 1e-12 * amax.max(1e-300) {
            return Err(LcpFailure::SingularSwap { group: g, pivots: self.pivots });
        }
        self.pivot(row, &alpha, enter);
        Ok(())
    }

    /// One Lemke phase from the current complementary basis.
    fn phase(&mut self, max_pivots: usize) -> Result<Step, LcpFailure> {
        if self.feasible() {
            return Ok(Step::Solved);
        }
        // covering vector: d̃ > 0 on non-follower rows in basis coordinates, d = B·d̃;
        // d̃ = 1 first, other positive vectors when a cold start retries after a ray
        let xmax = self.scale_x();
        let mut dt = vec![0.0; self.n];
        for (k, v) in dt.iter_mut().enumerate() {
            if !self.is_follower_row(k) {
                *v = match self.covering {
                    0 => 1.0,
                    1 => 1.0 + (-self.x[k]).max(0.0) / xmax,
                    c => {
                        // deterministic pseudo-random weights in [0.5, 1.5)
                        let h = (k as u64 + 1)
                            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                            .wrapping_add(u64::from(c).wrapping_mul(0xBF58_476D_1CE4_E5B9));
                        0.5 + ((h >> 11) as f64) / ((1u64 << 53) as f64)
                    }
                };
            }
        }
        let mut d = vec![0.0; self.n];
        for k in 0..self.n {
            if dt[k] != 0.0 {
                for (di, ci) in d.iter_mut().zip(self.col(self.basic[k])) {
                    *di += ci;
                }
            }
        }
        self.d = d;
        // z0 enters: the lexicographically most negative row leaves
        let alpha: Vec<f64> = dt.iter().map(|v| -v).collect();
        let mut row = None;
        for k in 0..self.n {
            if dt[k] == 0.0 || self.x[k] >= 0.0 {
                continue;
            }
            row = match row {
                None => Some(k),
                Some(r) => Some(if self.lex_less(k, dt[k], r, dt[r]) { k } else { r }),
            };
        }
        let row = row.expect("an infeasible non-follower row exists");
        let mut leaving = self.basic[row];
        self.pivot(row, &alpha, Var::Z0);
        let mut next_alpha: Option<Vec<f64>> = None;
        loop {
            if self.pivots >= max_pivots {
                return Err(LcpFailure::PivotLimit { pivots: self.pivots });
            }
            // pairing: the follower follows its leader's new side
            let lv = match leaving {
                Var::W(i) | Var::Z(i) => Some(i),
                Var::Z0 => None,
            };
            if let Some(i) = lv {
                if let Some(g) = self.leader_group[i] {
                    self.swap(g, matches!(leaving, Var::Z(_)))?;
                    if !self.feasible() {
                        return Ok(Step::Infeasible);
                    }
                }
            }
            let entering = Self::complement(leaving);
            if self.since_refactor >= self.refactor_every && self.check_drift() {
                next_alpha = None;
            }
            let alpha = match next_alpha.take() {
                Some(a) => a,
                None => self.ftran(&self.col(entering)),
            };
            let Some(row) = self.ratio_test(&alpha) else {
                return Err(LcpFailure::RayTermination { entering, pivots: self.pivots });
            };
            leaving = self.basic[row];
            // fuse the next entering column's transformation into this pivot, unless
            // the solve ends here or a pairing swap comes first
            let swap_next = matches!(leaving, Var::W(i) | Var::Z(i) if self.leader_group[i].is_some());
            if leaving == Var::Z0 || swap_next {
                self.pivot(row, &alpha, entering);
            } else {
                let a_next = self.col(Self::complement(leaving));
                next_alpha = self.pivot_fused(row, &alpha, entering, Some(&a_next));
            }
            if leaving == Var::Z0 {
                return Ok(Step::Solved);
            }
        }
    }

    /// Drops z0 from the basis in favour of the driving variable, leaving a complementary basis.
    fn make_complementary(&mut self) -> bool {
        let Some(r0) = self.row_of(Var::Z0) else { return true };
        let n = self.n;
        // the index with neither variable basic
        let driving = (0..n).find(|&i| self.row_of(Var::W(i)).is_none() && self.row_of(Var::Z(i)).is_none());
        let Some(i) = driving else { return false };
        for v in [Var::W(i), Var::Z(i)] {
            let alpha = self.ftran(&self.col(v));
            let amax = alpha.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            if alpha[r0].abs() > 1e-9 * amax.max(1e-300) {
                self.pivot(r0, &alpha, v);
                if let Some(g) = self.leader_group[i] {
                    let _ = self.swap(g, matches!(v, Var::W(_)));
                }
                return true;
            }
        }
        false
    }

    fn set_basis(&mut self, wb: &[bool]) -> bool {
        let mut wb = wb.to_vec();
        for &(a, b) in &self.groups {
            wb[b] = wb[a];
        }
        self.basic = (0..self.n).map(|i| if wb[i] { Var::W(i) } else { Var::Z(i) }).collect();
        self.refactor()
    }

    fn basis_bits(&self) -> Vec<bool> {
        let mut b = vec![false; self.n];
        for v in &self.basic {
            if let Var::W(i) = v {
                b[*i] = true;
            }
        }
        b
    }

    fn values(&self) -> (Vec<f64>, Vec<f64>) {
        let (mut w, mut z) = (vec![0.0; self.n], vec![0.0; self.n]);
        for (k, v) in self.basic.iter().enumerate() {
            match v {
                Var::W(i) => w[*i] = self.x[k],
                Var::Z(i) => z[*i] = self.x[k],
                Var::Z0 => {}
            }
        }
        (w, z)
    }
}

/// Ruiz equilibration: row scale `dr`, column scale `dc` with D_r M D_c ≈ unit max-norm rows and columns.
fn equilibrate(m: &Mat<f64>) -> (Vec<f64>, Vec<f64>) {
    let n = m.nrows();
    let (mut dr, mut dc) = (vec![1.0; n], vec![1.0; n]);
    for _ in 0..6 {
        let mut rmax = vec![0.0f64; n];
        let mut cmax = vec![0.0f64; n];
        for j in 0..n {
            for i in 0..n {
                let v = (m[(i, j)] * dr[i] * dc[j]).abs();
                rmax[i] = rmax[i].max(v);
                cmax[j] = cmax[j].max(v);
            }
        }
        for i in 0..n {
            if rmax[i] > 0.0 {
                dr[i] /= rmax[i].sqrt();
            }
            if cmax[i] > 0.0 {
                dc[i] /= cmax[i].sqrt();
            }
        }
    }
    (dr, dc)
}

/// Relative residual of a candidate solution on the original data, and the followers with negative values.
pub fn verify(m: &Mat<f64>, r: &[f64], w: &[f64], followers: &[bool]) -> (f64, Vec<f64>, Vec<usize>) {
    let n = r.len();
    let mut z = r.to_vec();
    let mut zs: Vec<f64> = r.iter().map(|v| v.abs()).collect();
    for j in 0..n {
        if w[j] != 0.0 {
            for i in 0..n {
                let t = m[(i, j)] * w[j];
                z[i] += t;
                zs[i] += t.abs();
            }
        }
    }
    let kappa: Vec<f64> = (0..n)
        .map(|j| (0..n).fold(0.0f64, |a, i| a.max(m[(i, j)].abs())).max(if (0..n).all(|i| m[(i, j)] == 0.0) { 1.0 } else { 0.0 }))
        .collect();
    let mut res = 0.0f64;
    let mut viol = Vec::new();
    for i in 0..n {
        let s = zs[i].max(kappa[i] * w[i].abs()).max(1e-300);
        let wi = w[i] * kappa[i];
        let comp = z[i].abs().min(wi.abs()) / s;
        let feas = if followers[i] { 0.0 } else { (-z[i]).max(-wi).max(0.0) / s };
        if followers[i] && (z[i] < -1e-9 * s || wi < -1e-9 * s) {
            viol.push(i);
        }
        res = res.max(comp).max(feas);
    }
    (res, z, viol)
}

/// Solves the LCP, warm-started from `start` (`start[i]` true: w_i basic) when given.
pub fn solve(lcp: &Lcp<'_>, start: Option<&[bool]>, opt: &LcpOptions) -> Result<LcpSolution, LcpFailure> {
    solve_impl(lcp, start.map(Warm::Basis), opt)
}

/// Solves the LCP warm-started from a previous solution's basis and inverse;
/// the caller guarantees `lcp.m` and the groups are those of that solution.
pub fn solve_warm(lcp: &Lcp<'_>, prev: &BasisFactor, opt: &LcpOptions) -> Result<LcpSolution, LcpFailure> {
    solve_impl(lcp, Some(Warm::Factor(prev)), opt)
}

enum Warm<'a> {
    Basis(&'a [bool]),
    Factor(&'a BasisFactor),
}

fn solve_impl(lcp: &Lcp<'_>, start: Option<Warm<'_>>, opt: &LcpOptions) -> Result<LcpSolution, LcpFailure> {
    let n = lcp.r.len();
    if lcp.m.nrows() != n || lcp.m.ncols() != n {
        return Err(LcpFailure::Input { reason: format!("M is {}×{} but r has {n} entries", lcp.m.nrows(), lcp.m.ncols()) });
    }
    if let Some(i) = lcp.r.iter().position(|v| !v.is_finite()) {
        return Err(LcpFailure::Input { reason: format!("r[{i}] is not finite") });
    }
    for j in 0..n {
        for i in 0..n {
            if !lcp.m[(i, j)].is_finite() {
                return Err(LcpFailure::Input { reason: format!("M[{i},{j}] is not finite") });
            }
        }
    }
    let mut follower = vec![false; n];
    let mut leader_group = vec![None; n];
    let mut seen = vec![false; n];
    for (g, &(a, b)) in lcp.groups.iter().enumerate() {
        if a >= n || b >= n || a == b || seen[a] || seen[b] {
            return Err(LcpFailure::Input { reason: format!("group {g} ({a}, {b}) is out of range or overlaps another") });
        }
        seen[a] = true;
        seen[b] = true;
        follower[b] = true;
        leader_group[a] = Some(g);
    }
    for i in (0..n).filter(|&i| follower[i]) {
        if let Some(j) = (0..n).find(|&j| !follower[j] && lcp.m[(i, j)] != 0.0) {
            return Err(LcpFailure::Input {
                reason: format!("follower row {i} depends on non-follower column {j} (pairing needs block-triangular rows)"),
            });
        }
    }
    match &start {
        Some(Warm::Basis(s)) if s.len() != n => {
            return Err(LcpFailure::Input { reason: format!("warm-start basis has {} entries, expected {n}", s.len()) });
        }
        Some(Warm::Factor(f)) if f.basic.len() != n || f.binv.nrows() != n => {
            return Err(LcpFailure::Input { reason: format!("warm-start factor has size {}, expected {n}", f.basic.len()) });
        }
        _ => {}
    }
    let (dr, dc) = equilibrate(lcp.m);
    let mut ms = Mat::<f64>::zeros(n, n);
    for j in 0..n {
        for i in 0..n {
            ms[(i, j)] = dr[i] * lcp.m[(i, j)] * dc[j];
        }
    }
    // the LCP is homogeneous in (w, z, r): solving with r/‖r‖∞ makes every
    // tolerance relative to O(1) values whatever the scale of the loads
    let rs: Vec<f64> = lcp.r.iter().zip(&dr).map(|(a, b)| a * b).collect();
    let rnorm = rs.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let rnorm = if rnorm > 0.0 { rnorm } else { 1.0 };
    let rs: Vec<f64> = rs.iter().map(|v| v / rnorm).collect();
    let max_pivots = opt.max_pivots.unwrap_or(50 * n + 100);
    let max_restarts = opt.max_restarts.unwrap_or(4 * lcp.groups.len() + 10);
    let mut st = State {
        n,
        m: ms,
        r: rs,
        basic: Vec::new(),
        binv: Mat::zeros(n, n),
        x: vec![0.0; n],
        d: vec![0.0; n],
        follower: follower.clone(),
        leader_group,
        groups: lcp.groups.to_vec(),
        pivots: 0,
        since_refactor: 0,
        refactor_every: opt.refactor_every.max(1),
        covering: 0,
    };
    let finish = |st: &mut State, restarts: usize, start: StartKind| -> Result<LcpSolution, LcpFailure> {
        let mut best = None;
        for attempt in 0..2 {
            if attempt == 0 {
                st.refine();
            } else if !st.refactor() {
                break;
            }
            let (ws, _) = st.values();
            let w: Vec<f64> = ws.iter().zip(&dc).map(|(a, b)| a * b * rnorm).collect();
            let (res, z, viol) = verify(lcp.m, lcp.r, &w, &follower);
            if res <= opt.verify_tol {
                return Ok(LcpSolution {
                    factor: Some(BasisFactor { basic: st.basic.clone(), binv: st.binv.clone() }),
                    w,
                    z,
                    basis: st.basis_bits(),
                    pivots: st.pivots,
                    restarts,
                    start,
                    residual: res,
                    follower_violations: viol,
                });
            }
            best = Some(res);
        }
        Err(LcpFailure::Verification { residual: best.unwrap_or(f64::INFINITY) })
    };
    let run = |st: &mut State, kind: StartKind| -> Result<LcpSolution, LcpFailure> {
        let mut restarts = 0;
        let mut seen: HashSet<Vec<bool>> = HashSet::new();
        let mut kind = kind;
        let limit = max_pivots; // one budget for the warm attempt and every cold retry
        loop {
            let before = st.pivots;
            match st.phase(limit)? {
                Step::Solved => {
                    if kind == StartKind::WarmLemke && st.pivots == before {
                        kind = StartKind::Warm;
                    }
                    return finish(st, restarts, kind);
                }
                Step::Infeasible => {
                    restarts += 1;
                    if restarts > max_restarts {
                        return Err(LcpFailure::RestartLimit { restarts, pivots: st.pivots });
                    }
                    if !st.make_complementary() {
                        // fall back: restart from the all-z basis
                        let mut b = vec![false; n];
                        for &(a, f) in &st.groups {
                            b[a] = false;
                            b[f] = false;
                        }
                        if !st.set_basis(&b) {
                            return Err(LcpFailure::SingularSwap { group: 0, pivots: st.pivots });
                        }
                    }
                    if !seen.insert(st.basis_bits()) {
                        return Err(LcpFailure::Cycling { restarts, pivots: st.pivots });
                    }
                }
            }
        }
    };
    if let Some(w) = start {
        let ok = match w {
            Warm::Basis(s) => st.set_basis(s),
            Warm::Factor(f) => {
                st.basic = f.basic.clone();
                st.binv = f.binv.clone();
                st.x = st.ftran(&st.r.clone());
                st.basic.iter().all(|v| *v != Var::Z0)
            }
        };
        if ok {
            let kind = if st.feasible() { StartKind::Warm } else { StartKind::WarmLemke };
            match run(&mut st, kind) {
                Ok(sol) => return Ok(sol),
                Err(LcpFailure::Input { reason }) => return Err(LcpFailure::Input { reason }),
                Err(_) => {}
            }
        }
    }
    // Friction makes M non-copositive, so a ray does not prove that no solution
    // exists: a cold start retries with other covering vectors before giving up.
    let cold = vec![false; n];
    let mut last = None;
    for covering in 0..COLD_ATTEMPTS {
        st.covering = covering;
        st.set_basis(&cold);
        match run(&mut st, StartKind::Cold) {
            Err(e @ LcpFailure::RayTermination { .. }) => last = Some(e),
            other => return other,
        }
    }
    Err(last.expect("at least one attempt"))
}

/// Covering vectors a cold start tries before reporting a ray termination.
const COLD_ATTEMPTS: u32 = 4;

#[cfg(test)]
mod tests;
