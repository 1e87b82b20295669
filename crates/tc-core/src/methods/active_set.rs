//! An exact primal–dual active-set method (semi-smooth Newton) on the
//! condensed contact problem. A guess of the sets — closed pairs C, among
//! them sticking K and slipping L (each with a slip direction s), the rest
//! open — makes the contact conditions linear:
//!
//! ```text
//!   i ∈ C:  D_n,i = 0           i ∉ C:  P_i = S_i = 0
//!   i ∈ K:  D_T,i = 0           i ∈ L:  S_i = −μ s_i P_i
//!   closed thermal pair:  Θ_i − R_i Q_i = 0 (R = 0: perfect)     else Q_i = 0
//!   free modes:  Aᵀ F + h = 0
//!   thermal modes:  −Ψ_θᵀ Q + q_ext = 0   (heat balance of a body whose
//!                   temperature only its contacts fix)
//! ```
//!
//! in the unknowns P_C, S_K, Q (closed thermal pairs), φ and the thermal
//! levels c — a dense system of that size, with δ = W F + C Q + A φ + Ψ c + c
//! and Θ = T Q + Ψ_θ c + c_θ. A thermal-mode body that no conducting pair
//! touches has no balance to solve: its level is held at 0 while the sets
//! change, and if the sets settle so, its heat has nowhere to go
//! ([`Error::HeatTrapped`]). The solution then updates the
//! sets: a closed pair with P < 0 opens, an open one with D_n < 0 closes
//! (sticking); a sticking pair whose |S| exceeds μP slips opposite to S; a
//! slipping pair that moves against its assumed direction sticks. When the
//! sets repeat themselves the state satisfies every condition exactly (it is
//! then verified like any other); a set seen before that is not the current
//! one is a cycle, reported as [`Error::ActiveSet`]. Each iteration costs one
//! dense factorisation of the active unknowns (no pivoting sequence), so at
//! large sizes it can beat Lemke's O(n) pivots; it needs a good start, which
//! the previous increment provides.

use std::cell::RefCell;
use std::collections::HashSet;

use nalgebra::{DMatrix, DVector};

use super::{dense, ContactMethod, Formulation, Step};
use crate::contact::{ContactState, SolveStats, Status, ThermalLaw};
use crate::error::{Error, Result};
use crate::lcp::StartKind;

pub struct ActiveSet<'f> {
    form: &'f Formulation<'f>,
    max_iter: usize,
    friction: Vec<bool>,
    thermal: Vec<bool>,
    /// The factors of recent sets' systems (linear thermal laws).
    factors: RefCell<Option<Factored>>,
}

/// Closed, sticking and slip direction (+1: D_T > 0) of every pair.
#[derive(Clone, PartialEq)]
pub struct Sets {
    pub closed: Vec<bool>,
    pub stick: Vec<bool>,
    pub dir: Vec<f64>,
}

impl Sets {
    /// The sets of a contact state: its statuses and slip directions.
    pub(super) fn of(s: &ContactState) -> Self {
        let p = s.status.len();
        Sets {
            closed: s.status.iter().map(|x| *x != Status::Open).collect(),
            stick: s.status.iter().map(|x| *x != Status::Slip).collect(),
            dir: (0..p).map(|i| if s.slip[i] < 0.0 || (s.slip[i] == 0.0 && s.tangential_force[i] > 0.0) { -1.0 } else { 1.0 }).collect(),
        }
    }

    fn key(&self) -> Vec<u8> {
        (0..self.closed.len())
            .map(|i| u8::from(self.closed[i]) | (u8::from(self.stick[i]) << 1) | (u8::from(self.dir[i] > 0.0) << 2))
            .collect()
    }
}

impl<'f> ActiveSet<'f> {
    pub fn new(form: &'f Formulation<'f>, max_iter: usize) -> Self {
        let p = form.pairs.len();
        let (mut friction, mut thermal) = (vec![false; p], vec![false; p]);
        form.layout.fric.iter().for_each(|&i| friction[i] = true);
        form.layout.therm.iter().for_each(|&i| thermal[i] = true);
        ActiveSet { form, max_iter, friction, thermal, factors: RefCell::new(None) }
    }

    /// The previous increment's sets, or at the first the pairs the external
    /// load alone closes, sticking.
    fn start(&self, step: &Step<'_>) -> Sets {
        let p = self.form.pairs.len();
        match step.prev {
            Some(s) => Sets::of(s),
            None => Sets {
                closed: (0..p).map(|i| step.lt.gap0[i] - step.lt.c[2 * i] <= 0.0).collect(),
                stick: vec![true; p],
                dir: vec![1.0; p],
            },
        }
    }

    /// A thermal-mode body that no conducting pair of `sets` touches: its heat
    /// balance has no unknown (the level was held at 0), so no steady state.
    pub(super) fn trapped(&self, sets: &Sets) -> Option<usize> {
        let (ops, pairs) = (self.form.ops, self.form.pairs);
        let conducts = |i: usize| sets.closed[i] || matches!(&pairs[i].thermal, ThermalLaw::Conductance { open: Some(_), .. });
        (0..ops.n_thermal_modes()).find(|&k| !(0..pairs.len()).any(|i| self.thermal[i] && conducts(i) && ops.psi_theta[(i, k)] != 0.0))
    }

    /// The error of thermal mode `k` trapped at the increment of `step`.
    fn heat_trapped(&self, k: usize, step: &Step<'_>) -> Error {
        Error::HeatTrapped {
            increment: step.increment,
            body: self.form.ops.thermal_mode_names[k].clone(),
            heat_in: step.lt.heat_in.get(k).copied().unwrap_or(0.0),
        }
    }

    /// The open conducting pair of thermal mode `k` whose gap `gap` closes
    /// first as the level moves the way the body's net heat input drives it
    /// (D_n changes by −Ψ_n per unit level); `None` when no gap closes so.
    fn closing_pair(&self, sets: &Sets, k: usize, gap: &[f64], step: &Step<'_>) -> Option<usize> {
        let ops = self.form.ops;
        let heat = step.lt.heat_in.get(k).copied().unwrap_or(0.0);
        if heat == 0.0 {
            return None;
        }
        let scale = (0..ops.psi.nrows()).fold(0.0f64, |m, r| m.max(ops.psi[(r, k)].abs()));
        (0..self.form.pairs.len())
            .filter(|&i| self.thermal[i] && !sets.closed[i] && ops.psi_theta[(i, k)] != 0.0)
            .filter_map(|i| {
                let closing = heat.signum() * ops.psi[(2 * i, k)];
                (closing > 1e-12 * scale).then(|| (gap[i].max(0.0) / closing, i))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, i)| i)
    }

    /// Whether pair `i` has friction.
    pub(super) fn friction(&self, i: usize) -> bool {
        self.friction[i]
    }

    /// The unknowns of `sets`: closed pairs (P), sticking ones (S), conducting
    /// thermal pairs (Q); then come φ and the thermal levels.
    fn indices(&self, sets: &Sets) -> [Vec<usize>; 3] {
        let pairs = self.form.pairs;
        let p = pairs.len();
        let c_idx: Vec<usize> = (0..p).filter(|&i| sets.closed[i]).collect();
        let k_idx: Vec<usize> = c_idx.iter().copied().filter(|&i| self.friction[i] && sets.stick[i]).collect();
        // a gap conductance conducts across an open gap too
        let conducts = |i: usize| sets.closed[i] || matches!(&pairs[i].thermal, ThermalLaw::Conductance { open: Some(_), .. });
        let t_idx: Vec<usize> = (0..p).filter(|&i| self.thermal[i] && conducts(i)).collect();
        [c_idx, k_idx, t_idx]
    }

    /// The linear system of `sets` in its unknowns (P_C, S_K, Q of closed
    /// thermal pairs, φ, levels): the matrix, the right-hand side and the
    /// index lists. `hold`: every thermal mode's level held at 0 instead of
    /// its balance.
    fn system(&self, sets: &Sets, step: &Step<'_>, lin: Option<&Linear>, hold: bool) -> (DMatrix<f64>, DVector<f64>, [Vec<usize>; 3]) {
        let idx = self.indices(sets);
        (self.matrix(sets, lin, hold, &idx), self.rhs(sets, step, lin, hold, &idx), idx)
    }

    /// The matrix of [`Self::system`]: the rows are the unknowns' conditions
    /// in the same order (D_n = 0, D_T = 0, the thermal law, equilibrium of
    /// the free modes, heat balance of the thermal modes).
    fn matrix(&self, sets: &Sets, lin: Option<&Linear>, hold: bool, idx: &[Vec<usize>; 3]) -> DMatrix<f64> {
        let (ops, mu, pairs) = (self.form.ops, self.form.mu, self.form.pairs);
        let nm = ops.a.ncols();
        let npsi = ops.n_thermal_modes();
        let [c_idx, k_idx, t_idx] = idx;
        let (nc, nk, nt) = (c_idx.len(), k_idx.len(), t_idx.len());
        let n = nc + nk + nt + nm + npsi;
        let base = nc + nk + nt + nm;
        let slip = |i: usize| self.friction[i] && !sets.stick[i];
        let mut a = DMatrix::<f64>::zeros(n, n);
        // the δ rows of the system: D_n of closed pairs, D_T of sticking ones
        let rows: Vec<usize> = c_idx.iter().map(|&i| 2 * i).chain(k_idx.iter().map(|&k| 2 * k + 1)).collect();
        // column u of the system over those rows: the column of δ per unit of
        // unknown u (columns of W, C, A, Ψ; a slipping pair's S = −μ s P folded in)
        fn col(m: &faer::Mat<f64>, j: usize) -> &[f64] {
            m.col_as_slice(j)
        }
        let fill = |u: usize, a: &mut DMatrix<f64>, x: &[f64], y: Option<(&[f64], f64)>| {
            let mut dst = a.column_mut(u);
            match y {
                None => rows.iter().enumerate().for_each(|(row, &r)| dst[row] = x[r]),
                Some((y, c)) => rows.iter().enumerate().for_each(|(row, &r)| dst[row] = x[r] + c * y[r]),
            }
        };
        for (u, &i) in c_idx.iter().enumerate() {
            // −W_n − μ s W_T for a slipping pair
            let wt = slip(i).then(|| (col(&ops.w, 2 * i + 1), mu * sets.dir[i]));
            fill(u, &mut a, col(&ops.w, 2 * i), wt);
            a.view_mut((0, u), (rows.len(), 1)).neg_mut();
        }
        for (u, &k) in k_idx.iter().enumerate() {
            fill(nc + u, &mut a, col(&ops.w, 2 * k + 1), None);
        }
        for (u, &t) in t_idx.iter().enumerate() {
            fill(nc + nk + u, &mut a, col(&ops.c, t), None);
        }
        for m in 0..nm {
            fill(nc + nk + nt + m, &mut a, col(&ops.a, m), None);
        }
        for k in 0..npsi {
            fill(base + k, &mut a, col(&ops.psi, k), None);
        }
        for (row, &t) in t_idx.iter().enumerate() {
            let row = nc + nk + row;
            match lin.filter(|_| !pairs[t].thermal.is_linear()) {
                // Q = H(P) Θ linearised at (P⁰, Θ⁰): H⁰ Θ + H'⁰ Θ⁰ (P − P⁰) − Q = 0, Θ = T Q + c_θ
                Some(l) => {
                    for (col, &t2) in t_idx.iter().enumerate() {
                        a[(row, nc + nk + col)] = l.h[t] * ops.t[(t, t2)] - if t == t2 { 1.0 } else { 0.0 };
                    }
                    for k in 0..npsi {
                        a[(row, base + k)] = l.h[t] * ops.psi_theta[(t, k)];
                    }
                    if sets.closed[t] {
                        let u = c_idx.binary_search(&t).expect("a closed pair");
                        a[(row, u)] += l.dh[t] * l.theta[t];
                    }
                }
                None => {
                    for (col, &t2) in t_idx.iter().enumerate() {
                        a[(row, nc + nk + col)] = ops.t[(t, t2)] - if t == t2 { ops.resistance[t] } else { 0.0 };
                    }
                    for k in 0..npsi {
                        a[(row, base + k)] = ops.psi_theta[(t, k)];
                    }
                }
            }
        }
        for m in 0..nm {
            let row = nc + nk + nt + m;
            for (u, &i) in c_idx.iter().enumerate() {
                let mut v = -ops.a[(2 * i, m)];
                if slip(i) {
                    v -= mu * sets.dir[i] * ops.a[(2 * i + 1, m)];
                }
                a[(row, u)] = v;
            }
            for (u, &k) in k_idx.iter().enumerate() {
                a[(row, nc + u)] = ops.a[(2 * k + 1, m)];
            }
        }
        // heat balance of each thermal-mode body: Σ (−Ψ_θ[i, k] Q_i) + q_ext,k = 0;
        // with no conducting pair on it, its level is held at 0 instead
        for k in 0..npsi {
            let row = base + k;
            let touched: Vec<(usize, f64)> =
                t_idx.iter().enumerate().filter(|(_, &t)| ops.psi_theta[(t, k)] != 0.0).map(|(u, &t)| (u, ops.psi_theta[(t, k)])).collect();
            if touched.is_empty() || hold {
                a[(row, row)] = 1.0;
            } else {
                for (u, v) in touched {
                    a[(row, nc + nk + u)] = -v;
                }
            }
        }
        a
    }

    /// The right-hand side of [`Self::system`].
    fn rhs(&self, sets: &Sets, step: &Step<'_>, lin: Option<&Linear>, hold: bool, idx: &[Vec<usize>; 3]) -> DVector<f64> {
        let (ops, pairs) = (self.form.ops, self.form.pairs);
        let nm = ops.a.ncols();
        let npsi = ops.n_thermal_modes();
        let [c_idx, k_idx, t_idx] = idx;
        let (nc, nk, nt) = (c_idx.len(), k_idx.len(), t_idx.len());
        let base = nc + nk + nt + nm;
        let mut b = DVector::<f64>::zeros(base + npsi);
        for (row, &i) in c_idx.iter().enumerate() {
            b[row] = step.lt.gap0[i] - step.lt.c[2 * i];
        }
        for (row, &k) in k_idx.iter().enumerate() {
            b[nc + row] = step.dt_prev[k] - step.lt.c[2 * k + 1];
        }
        for (row, &t) in t_idx.iter().enumerate() {
            b[nc + nk + row] = match lin.filter(|_| !pairs[t].thermal.is_linear()) {
                Some(l) if sets.closed[t] => -l.h[t] * step.lt.c_theta[t] + l.dh[t] * l.theta[t] * l.p[t],
                Some(l) => -l.h[t] * step.lt.c_theta[t],
                None => -step.lt.c_theta[t],
            };
        }
        for m in 0..nm {
            b[nc + nk + nt + m] = -step.lt.h[m];
        }
        for k in 0..npsi {
            let touched = t_idx.iter().any(|&t| ops.psi_theta[(t, k)] != 0.0);
            if touched && !hold {
                b[base + k] = -step.lt.heat_in.get(k).copied().unwrap_or(0.0);
            }
        }
        b
    }

    /// Solves the linear system of `sets`: (P, S, Q, φ) per pair/mode; `None`
    /// when it is singular.
    pub(super) fn solve_sets(&self, sets: &Sets, step: &Step<'_>) -> Option<Forces> {
        self.solve_linearised(sets, step, None).map(|(f, _)| f)
    }

    /// [`Self::solve_sets`] with the conductance laws linearised by `lin`.
    /// With thermal modes whose balance the linearised laws cannot meet yet
    /// (h(p) = 0 at a zero pressure: every heat flow of the body held at 0),
    /// the levels are held at 0 for this step; the bool says so, and such a
    /// solution is never the answer.
    fn solve_linearised(&self, sets: &Sets, step: &Step<'_>, lin: Option<&Linear>) -> Option<(Forces, bool)> {
        let idx = self.indices(sets);
        let b = self.rhs(sets, step, lin, false, &idx);
        // nothing closed and no free mode: every unknown is zero
        if b.is_empty() {
            return Some((self.unpack(sets, &DVector::zeros(0), &idx), false));
        }
        let coupled = lin.is_some() && self.form.nonlinear_thermal();
        let y =
            if coupled { super::dense::solve(&self.matrix(sets, lin, false, &idx), &b) } else { self.solve_cached(sets, false, &idx, &b) };
        if let Some(y) = y {
            return Some((self.unpack(sets, &y, &idx), false));
        }
        if lin.is_none() || self.form.ops.n_thermal_modes() == 0 {
            return None;
        }
        let (a, b, idx) = self.system(sets, step, lin, true);
        let y = super::dense::solve(&a, &b)?;
        Some((self.unpack(sets, &y, &idx), true))
    }

    /// The system of `sets` with linear thermal laws, solved from its factors:
    /// the thermal rows hold no mechanical unknown, so the thermal block (Q,
    /// levels) is solved first and the mechanical one (P, S, φ) after it —
    /// two LUs of a third and two thirds of the size cost a third of one.
    /// The factors are kept: the next iteration's sets differ in a few pairs
    /// (a low-rank update of them), the next increment (same M, new loads)
    /// mostly keeps the sets, and then costs two triangular solves.
    fn solve_cached(&self, sets: &Sets, hold: bool, idx: &[Vec<usize>; 3], b: &DVector<f64>) -> Option<DVector<f64>> {
        let ops = self.form.ops;
        let dims = (self.form.pairs.len(), ops.a.ncols(), ops.n_thermal_modes());
        Factored::solve(&mut self.factors.borrow_mut(), (sets.key(), hold), idx, dims, b, || self.matrix(sets, None, hold, idx))
    }

    /// A solution of a singular system of `sets` (least norm, or with one
    /// null vector the member that meets the contact conditions if one does:
    /// [`Self::solve_singular_family`]), and whether the system is consistent
    /// at all (its least-squares residual at the round-off of its terms).
    pub(super) fn solve_singular(&self, sets: &Sets, step: &Step<'_>) -> (Forces, bool) {
        let (f, consistent, _) = self.solve_singular_family(sets, step, 1e-12);
        (f, consistent)
    }

    /// A singular system's solutions, y₀ + N t (least norm y₀, null space N),
    /// for the enumeration: `(member, consistent, decides)`. With one null
    /// vector (a free rigid mode no closed pair fixes: a free body balanced
    /// on one pair, or sliding along a frictionless plane) every contact
    /// condition is linear in t, so the t that meet them all form an interval:
    /// the member returned is one inside it, or y₀ when it is empty — then no
    /// member is a state, and `decides` says the member's check decides for
    /// the family. With more null vectors it decides only when none of them
    /// moves a force, a gap or a friction pair's slip.
    pub(super) fn solve_singular_family(&self, sets: &Sets, step: &Step<'_>, rel: f64) -> (Forces, bool, bool) {
        let (a, b, idx) = self.system(sets, step, None, false);
        let Some((y, null)) = singular_solve(&a, &b, &idx, self.form.ops.a.ncols()) else {
            return (self.unpack(sets, &DVector::zeros(b.len()), &idx), false, false);
        };
        let f0 = self.unpack(sets, &y, &idx);
        let (mu, p) = (self.form.mu, self.form.pairs.len());
        // what a unit step along z moves: forces, and δ (without its constant part)
        let moves = |z: &DVector<f64>| {
            let fz = self.unpack(sets, z, &idx);
            let dz: Vec<f64> = self.delta(&fz, step).iter().zip(&step.lt.c).map(|(d, c)| d - c).collect();
            (fz, dz)
        };
        if null.len() != 1 {
            // z has unit norm: what it moves, it moves by O(1)
            let small = |v: f64| v.abs() <= 1e-10;
            let invariant = null.iter().all(|z| {
                let (fz, dz) = moves(z);
                fz.pv.iter().chain(&fz.s).chain(&fz.q).all(|v| small(*v))
                    && (0..p).all(|i| small(dz[2 * i]) && (!self.friction[i] || small(dz[2 * i + 1])))
            });
            return (f0, true, invariant);
        }
        let (fz, dz) = moves(&null[0]);
        let c0 = self.check(sets, &f0, step, rel);
        let fscale = f0.pv.iter().chain(&f0.s).fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
        let (tl, tf) = (rel * c0.lscale, rel * fscale);
        // constraints a + b t ≥ 0, with the check's tolerance and without it
        let mut cons: Vec<(f64, f64, f64)> = Vec::new();
        for i in 0..p {
            if sets.closed[i] {
                cons.push((f0.pv[i], tf, fz.pv[i]));
                if self.friction[i] {
                    if sets.stick[i] {
                        cons.push((mu * f0.pv[i] - f0.s[i], tf, mu * fz.pv[i] - fz.s[i]));
                        cons.push((mu * f0.pv[i] + f0.s[i], tf, mu * fz.pv[i] + fz.s[i]));
                    } else {
                        cons.push((sets.dir[i] * c0.slip[i], tl, sets.dir[i] * dz[2 * i + 1]));
                    }
                }
            } else {
                cons.push((c0.gap[i], tl, -dz[2 * i]));
            }
        }
        let interval = |with_tol: bool| {
            let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
            for &(a0, tol, b0) in &cons {
                let a0 = if with_tol { a0 + tol } else { a0 };
                if b0 > 0.0 {
                    lo = lo.max(-a0 / b0);
                } else if b0 < 0.0 {
                    hi = hi.min(-a0 / b0);
                } else if a0 < 0.0 {
                    return None; // violated whatever t
                }
            }
            (lo <= hi).then_some((lo, hi))
        };
        // the smallest rigid motion that meets every condition strictly, else
        // the middle of what meets them within the tolerance
        let t = match (interval(false), interval(true)) {
            (Some((lo, hi)), _) => 0.0f64.clamp(lo, hi),
            (None, Some((lo, hi))) if lo.is_finite() && hi.is_finite() => 0.5 * (lo + hi),
            (None, Some((lo, hi))) => {
                if lo.is_finite() {
                    lo
                } else {
                    hi
                }
            }
            (None, None) => return (f0, true, true),
        };
        // the null vector is exact to round-off only: a far member must still
        // solve the equations
        let member = &y + &null[0] * t;
        let r = &a * &member - &b;
        let size = (&a * &y).amax() + b.amax();
        if r.amax() > 1e-9 * size.max(1e-300) && t != 0.0 {
            return (f0, true, false);
        }
        (self.unpack(sets, &member, &idx), true, true)
    }

    fn unpack(&self, sets: &Sets, y: &DVector<f64>, idx: &[Vec<usize>; 3]) -> Forces {
        let mu = self.form.mu;
        let p = self.form.pairs.len();
        let nm = self.form.ops.a.ncols();
        let npsi = self.form.ops.n_thermal_modes();
        let [c_idx, k_idx, t_idx] = idx;
        let (nc, nk, nt) = (c_idx.len(), k_idx.len(), t_idx.len());
        let slip = |i: usize| self.friction[i] && !sets.stick[i];
        let (mut pv, mut s, mut q) = (vec![0.0; p], vec![0.0; p], vec![0.0; p]);
        for (u, &i) in c_idx.iter().enumerate() {
            pv[i] = y[u];
            if slip(i) {
                s[i] = -mu * sets.dir[i] * y[u];
            }
        }
        for (u, &k) in k_idx.iter().enumerate() {
            s[k] = y[nc + u];
        }
        for (u, &t) in t_idx.iter().enumerate() {
            q[t] = y[nc + nk + u];
        }
        let phi = (0..nm).map(|m| y[nc + nk + nt + m]).collect();
        let c = (0..npsi).map(|k| y[nc + nk + nt + nm + k]).collect();
        Forces { pv, s, q, phi, c }
    }

    /// δ = W F + C Q + A φ + Ψ c + c, as dense mat-vecs (F = (−P, S) per pair).
    fn delta(&self, f: &Forces, step: &Step<'_>) -> Vec<f64> {
        let ops = self.form.ops;
        let p = f.pv.len();
        let fv = faer::Col::<f64>::from_fn(2 * p, |r| if r % 2 == 0 { -f.pv[r / 2] } else { f.s[r / 2] });
        let mut d = &ops.w * &fv + &ops.c * faer::ColRef::from_slice(&f.q);
        if !f.phi.is_empty() {
            d += &ops.a * faer::ColRef::from_slice(&f.phi);
        }
        if !f.c.is_empty() {
            d += &ops.psi * faer::ColRef::from_slice(&f.c);
        }
        (0..2 * p).map(|r| d[r] + step.lt.c[r]).collect()
    }

    /// The conditions `f` violates under `sets`, each with its size relative
    /// to the length or force scale; `rel`: the tolerance relative to those
    /// scales.
    pub(super) fn check(&self, sets: &Sets, f: &Forces, step: &Step<'_>, rel: f64) -> Check {
        let mu = self.form.mu;
        let p = self.form.pairs.len();
        let delta = self.delta(f, step);
        let gap: Vec<f64> = (0..p).map(|i| step.lt.gap0[i] - delta[2 * i]).collect();
        let slip: Vec<f64> = (0..p).map(|i| delta[2 * i + 1] - step.dt_prev[i]).collect();
        let lscale = delta.iter().chain(&step.lt.gap0).fold(0.0f64, |a, v| a.max(v.abs())).max(1e-300);
        let fscale = f.pv.iter().chain(&f.s).fold(0.0f64, |a, v| a.max(v.abs())).max(1e-300);
        let (tl, tf) = (rel * lscale, rel * fscale);
        let mut changes: Vec<(f64, usize, Change)> = Vec::new();
        for i in 0..p {
            if sets.closed[i] {
                if f.pv[i] < -tf {
                    changes.push((-f.pv[i] / fscale, i, Change::Open));
                    continue;
                }
                if self.friction[i] {
                    if sets.stick[i] {
                        if f.s[i].abs() > mu * f.pv[i] + tf {
                            changes.push(((f.s[i].abs() - mu * f.pv[i]) / fscale, i, Change::Slip));
                        }
                    } else if sets.dir[i] * slip[i] < -tl {
                        changes.push((slip[i].abs() / lscale, i, Change::Stick));
                    }
                }
            } else if gap[i] < -tl {
                changes.push((-gap[i] / lscale, i, Change::Close));
            }
        }
        Check { changes, gap, slip, delta, lscale }
    }

    /// The contact state of consistent `sets` and their forces.
    pub(super) fn state(&self, sets: &Sets, f: Forces, c: &Check, iterations: usize) -> ContactState {
        let mu = self.form.mu;
        let p = self.form.pairs.len();
        let status =
            (0..p).map(|i| Status::classify(sets.closed[i], self.friction[i].then_some(!sets.stick[i]), c.slip[i], mu, c.lscale)).collect();
        let heat_reversed = (0..p).filter(|&i| f.q[i] < 0.0).collect();
        let slip = (0..p).map(|i| if sets.closed[i] && self.friction[i] && sets.stick[i] { 0.0 } else { c.slip[i] }).collect();
        ContactState {
            normal_force: f.pv,
            tangential_force: f.s,
            heat_flow: f.q,
            phi: f.phi,
            thermal_modes: f.c,
            gap: (0..p).map(|i| if sets.closed[i] { 0.0 } else { c.gap[i] }).collect(),
            slip,
            delta_t: (0..p).map(|i| c.delta[2 * i + 1]).collect(),
            status,
            heat_reversed,
            stats: SolveStats {
                pivots: 0,
                restarts: 0,
                start: StartKind::Cold,
                residual: 0.0,
                iterations,
                penetration: 0.0,
                elastic_slip: 0.0,
                thermal_change: 0.0,
                method: "",
                sub_increments: 1,
            },
        }
    }
}

/// The conductance laws linearised at (P⁰, Θ⁰), per pair: H = h(p)·A (or
/// h_g(g)·A open), dH/dP, Θ⁰ and P⁰.
pub(super) struct Linear {
    h: Vec<f64>,
    dh: Vec<f64>,
    theta: Vec<f64>,
    p: Vec<f64>,
}

impl ActiveSet<'_> {
    /// Θ = T Q + Ψ_θ c + c_θ of the thermal pairs (0 elsewhere).
    fn theta(&self, q: &[f64], c: &[f64], step: &Step<'_>) -> Vec<f64> {
        let (ops, p) = (self.form.ops, self.form.pairs.len());
        let mut tq = &ops.t * faer::ColRef::from_slice(q);
        if !c.is_empty() {
            tq += &ops.psi_theta * faer::ColRef::from_slice(c);
        }
        (0..p).map(|i| if self.thermal[i] { tq[i] + step.lt.c_theta[i] } else { 0.0 }).collect()
    }

    /// The laws linearised at the forces `pv`, heat flows `q` and gaps `gap`.
    fn linearise(&self, closed: &[bool], pv: &[f64], q: &[f64], c: &[f64], gap: &[f64], step: &Step<'_>) -> Linear {
        let (pairs, areas) = (self.form.pairs, self.form.areas);
        let p = pairs.len();
        let theta = self.theta(q, c, step);
        let pmax = (0..p).map(|i| pv[i].max(0.0) / areas[i]).fold(0.0f64, f64::max);
        let mut h = vec![0.0; p];
        let mut dh = vec![0.0; p];
        for i in (0..p).filter(|&i| self.thermal[i] && !pairs[i].thermal.is_linear()) {
            let law = &pairs[i].thermal;
            let pr = pv[i].max(0.0) / areas[i];
            h[i] = law.conductance(closed[i], pr, gap[i].max(0.0), areas[i]);
            if closed[i] {
                // dH/dP = h'(p): a central difference (one-sided at p = 0)
                let e = (1e-6 * pr).max(1e-9 * pmax).max(1e-300);
                let lo = (pr - e).max(0.0);
                let hi = pr + e;
                dh[i] = (law.conductance(true, hi, 0.0, areas[i]) - law.conductance(true, lo, 0.0, areas[i])) / ((hi - lo) * areas[i]);
            }
        }
        Linear { h, dh, theta, p: pv.to_vec() }
    }

    /// The largest |Q − H(P) Θ| of the nonlinear laws, relative to the heat flows.
    fn law_residual(&self, closed: &[bool], f: &Forces, gap: &[f64], step: &Step<'_>) -> f64 {
        let (pairs, areas) = (self.form.pairs, self.form.areas);
        let theta = self.theta(&f.q, &f.c, step);
        let qs = f.q.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let mut worst = 0.0f64;
        for i in (0..pairs.len()).filter(|&i| self.thermal[i] && !pairs[i].thermal.is_linear()) {
            let h = pairs[i].thermal.conductance(closed[i], f.pv[i].max(0.0) / areas[i], gap[i].max(0.0), areas[i]);
            let hs = (h * theta[i]).abs();
            worst = worst.max((f.q[i] - h * theta[i]).abs() / qs.max(hs).max(1e-300));
        }
        worst
    }
}

/// A solution of a singular set system A y = b (linear thermal laws) and
/// its null space, or `None` when it has no solution. The thermal block is
/// regular (each closed pair's own conduction) and solved by LU; the
/// singular mechanical block, whose rows (gaps, slips, mode equilibrium) and
/// columns (forces, modes) differ in units, is equilibrated (rows and
/// columns to unit max-norm) before its SVD, so that the cut-off of its
/// singular values sees the rigid mode, not the units.
fn singular_solve(a: &DMatrix<f64>, b: &DVector<f64>, idx: &[Vec<usize>; 3], nm: usize) -> Option<(DVector<f64>, Vec<DVector<f64>>)> {
    let n = b.len();
    let npsi = n - idx.iter().map(Vec::len).sum::<usize>() - nm;
    let (mech, therm, _) = blocks(idx, 0, nm, npsi);
    let sub = |r: &[usize], c: &[usize]| DMatrix::from_fn(r.len(), c.len(), |i, j| a[(r[i], c[j])]);
    let pick = |v: &[usize]| DVector::from_fn(v.len(), |i, _| b[v[i]]);
    // the thermal block holds no mechanical unknown (the levels' rows included)
    let xt = dense::solve(&sub(&therm, &therm), &pick(&therm))?;
    let am = sub(&mech, &mech);
    let rhs = pick(&mech) - sub(&mech, &therm) * &xt;
    let nmech = mech.len();
    // an all-zero row or column (a mode no pair sees) keeps scale 1
    let inv = |m: f64| if m > 0.0 { 1.0 / m } else { 1.0 };
    let row: Vec<f64> = (0..nmech).map(|i| inv(am.row(i).amax())).collect();
    let col: Vec<f64> = (0..nmech).map(|j| inv(am.column(j).amax())).collect();
    let scaled = DMatrix::from_fn(nmech, nmech, |i, j| row[i] * am[(i, j)] * col[j]);
    let svd = scaled.svd(true, true);
    let smax = svd.singular_values.amax();
    let pinv = |v: &DVector<f64>| -> Option<DVector<f64>> {
        let ys = svd.solve(&DVector::from_fn(nmech, |i, _| row[i] * v[i]), 1e-12 * smax).ok()?;
        Some(DVector::from_fn(nmech, |j, _| col[j] * ys[j]))
    };
    // one step of refinement: the SVD's solution is good to ~1e-9 here
    let mut ym = pinv(&rhs)?;
    ym -= pinv(&(&am * &ym - &rhs))?;
    // consistent: every row's residual near the round-off of its terms (lenient:
    // an inconsistent set taken for consistent fails the check of its member,
    // while a consistent one taken for inconsistent would be skipped)
    let r = &am * &ym - &rhs;
    let terms: Vec<f64> = (0..nmech).map(|i| rhs[i].abs() + (0..nmech).map(|j| (am[(i, j)] * ym[j]).abs()).sum::<f64>()).collect();
    // rows of one kind share units (gaps, slips, the modes' equilibrium): a row
    // that is round-off of its kind (the x-equilibrium of a vertical load) is
    // measured against the kind's largest terms
    let (nc, nk) = (idx[0].len(), idx[1].len());
    let kind = |i: usize| usize::from(i >= nc) + usize::from(i >= nc + nk);
    let mut kind_max = [0.0f64; 3];
    (0..nmech).for_each(|i| kind_max[kind(i)] = kind_max[kind(i)].max(terms[i]));
    let consistent = (0..nmech).all(|i| r[i].abs() <= 1e-7 * terms[i] + 1e-10 * kind_max[kind(i)]);
    if !consistent {
        return None;
    }
    let mut y = DVector::zeros(n);
    therm.iter().zip(xt.iter()).for_each(|(&k, v)| y[k] = *v);
    mech.iter().zip(ym.iter()).for_each(|(&k, v)| y[k] = *v);
    let vt = svd.v_t.as_ref()?;
    let null = (0..svd.singular_values.len())
        .filter(|&k| svd.singular_values[k] <= 1e-12 * smax)
        .map(|k| {
            let mut z = DVector::zeros(n);
            mech.iter().enumerate().for_each(|(j, &m)| z[m] = col[j] * vt[(k, j)]);
            let norm = z.norm();
            z / norm.max(1e-300)
        })
        .collect();
    Some((y, null))
}

/// The sets (and the hold flag) a matrix was built for.
type SetKey = (Vec<u8>, bool);

/// A set's system (linear thermal laws) in two blocks, each from a kept
/// reference factorisation ([`dense::Reference`]: the sets of the next
/// iteration, or of the next increment, differ from it in a few pairs):
/// thermal unknowns (Q, levels) and mechanical ones (P, S, φ); A_mt couples
/// the thermal unknowns into the mechanical rows.
struct Factored {
    mech: Slot,
    therm: Slot,
    a_mt: DMatrix<f64>,
    a_mt_at: SetKey,
}

/// Positions in a set's unknown vector of its thermal and mechanical
/// unknowns, and every unknown's key (pair i: P 4i, S 4i+1, Q 4i+2; then φ
/// and the levels from 4p on).
fn blocks(idx: &[Vec<usize>; 3], p: usize, nm: usize, npsi: usize) -> (Vec<usize>, Vec<usize>, Vec<u64>) {
    let [c_idx, k_idx, t_idx] = idx;
    let (nc, nk, nt) = (c_idx.len(), k_idx.len(), t_idx.len());
    let n = nc + nk + nt + nm + npsi;
    let therm = (nc + nk..nc + nk + nt).chain(nc + nk + nt + nm..n).collect();
    let mech = (0..nc + nk).chain(nc + nk + nt..nc + nk + nt + nm).collect();
    let p4 = 4 * p as u64;
    let keys = c_idx
        .iter()
        .map(|&i| 4 * i as u64)
        .chain(k_idx.iter().map(|&i| 4 * i as u64 + 1))
        .chain(t_idx.iter().map(|&i| 4 * i as u64 + 2))
        .chain((0..(nm + npsi) as u64).map(|m| p4 + m))
        .collect();
    (mech, therm, keys)
}

/// A block's reference, the sets it was built at, and the sets last solved
/// by an update of it.
type Slot = Option<(dense::Reference, SetKey, Option<SetKey>)>;

/// Solves one block `a` x = `b` over `keys`: from its reference when that
/// was built at `key`, else by a low-rank update of it, else from a new
/// reference (replacing the old one). Sets met a second time get a
/// reference of their own: they are the converged sets, met again at the
/// next increment, whose solves then cost two triangular solves.
fn block_solve(slot: &mut Slot, key: &SetKey, keys: Vec<u64>, a: DMatrix<f64>, b: &DVector<f64>) -> Option<DVector<f64>> {
    if let Some((r, at, last)) = slot.as_mut() {
        if at == key {
            return r.solve(b);
        }
        // an update beyond an eighth of the size costs about a factorisation
        let max_rank = if keys.len() < 64 { 0 } else { keys.len() / 8 };
        if last.as_ref() != Some(key) {
            if let Some(x) = r.solve_updated(&keys, &a, b, max_rank) {
                *last = Some(key.clone());
                return Some(x);
            }
        }
    }
    let r = dense::Reference::new(keys, a)?;
    let x = r.solve(b);
    *slot = Some((r, key.clone(), None));
    x
}

impl Factored {
    /// The solve of `sets` (key `key`, unknowns `idx`, right-hand side `b`)
    /// from `cache`, which it updates; `matrix` builds the set's system when needed.
    fn solve(
        cache: &mut Option<Factored>,
        key: SetKey,
        idx: &[Vec<usize>; 3],
        (p, nm, npsi): (usize, usize, usize),
        b: &DVector<f64>,
        matrix: impl FnOnce() -> DMatrix<f64>,
    ) -> Option<DVector<f64>> {
        let (mech, therm, keys) = blocks(idx, p, nm, npsi);
        let pick = |v: &[usize]| DVector::from_fn(v.len(), |i, _| b[v[i]]);
        let (bm, bt) = (pick(&mech), pick(&therm));
        let mut y = DVector::zeros(b.len());
        let mut scatter = |pos: &[usize], x: &DVector<f64>| pos.iter().zip(x.iter()).for_each(|(&r, v)| y[r] = *v);
        // the same sets as the factors: two triangular solves, no matrix built
        let at = |s: &Slot| s.as_ref().is_some_and(|(_, at, _)| *at == key);
        if let Some(f) = cache.as_ref().filter(|f| at(&f.mech) && at(&f.therm) && f.a_mt_at == key) {
            let (Some((mr, ..)), Some((tr, ..))) = (&f.mech, &f.therm) else { unreachable!("checked above") };
            let xt = tr.solve(&bt)?;
            let xm = mr.solve(&(bm - &f.a_mt * &xt))?;
            scatter(&therm, &xt);
            scatter(&mech, &xm);
            return Some(y);
        }
        let a = matrix();
        let sub = |r: &[usize], c: &[usize]| DMatrix::from_fn(r.len(), c.len(), |i, j| a[(r[i], c[j])]);
        let keys_of = |v: &[usize]| v.iter().map(|&i| keys[i]).collect::<Vec<u64>>();
        let (mut slot_m, mut slot_t) = match cache.take() {
            Some(f) => (f.mech, f.therm),
            None => (None, None),
        };
        let a_mt = sub(&mech, &therm);
        let xt = block_solve(&mut slot_t, &key, keys_of(&therm), sub(&therm, &therm), &bt);
        let xm = xt.as_ref().and_then(|xt| block_solve(&mut slot_m, &key, keys_of(&mech), sub(&mech, &mech), &(bm - &a_mt * xt)));
        *cache = Some(Factored { mech: slot_m, therm: slot_t, a_mt, a_mt_at: key });
        let (xt, xm) = (xt?, xm?);
        scatter(&therm, &xt);
        scatter(&mech, &xm);
        Some(y)
    }
}

/// The unknowns of one set's system, per pair (P, S, Q) and per mode (φ).
pub(super) struct Forces {
    pub pv: Vec<f64>,
    pub s: Vec<f64>,
    pub q: Vec<f64>,
    pub phi: Vec<f64>,
    /// The thermal-mode bodies' levels.
    pub c: Vec<f64>,
}

/// What a set change does to pair i.
#[derive(Clone, Copy)]
pub(super) enum Change {
    Open,
    Slip,
    Stick,
    Close,
}

/// The conditions a set's solution violates, and its kinematics.
pub(super) struct Check {
    /// (size relative to its scale, pair, change)
    pub changes: Vec<(f64, usize, Change)>,
    pub gap: Vec<f64>,
    pub slip: Vec<f64>,
    pub delta: Vec<f64>,
    pub lscale: f64,
}

/// Unknowns up to which a singular set's system is solved by an SVD (least
/// norm) instead of being refused: O(n³) with a large constant.
const SVD_MAX: usize = 1500;

impl ContactMethod for ActiveSet<'_> {
    fn solve(&mut self, step: &Step<'_>) -> Result<ContactState> {
        let sets = self.start(step);
        self.solve_from(step, sets)
    }
}

impl ActiveSet<'_> {
    /// The iteration from the sets `sets` (instead of the previous state's).
    pub fn solve_from(&mut self, step: &Step<'_>, mut sets: Sets) -> Result<ContactState> {
        let p = self.form.pairs.len();
        let nonlinear = self.form.nonlinear_thermal();
        let mut seen = HashSet::new();
        let mut one_at_a_time = false;
        let mut all_closed_tried = sets.closed.iter().all(|c| *c);
        // a pressure- or gap-dependent law: Newton on Q = H(P) Θ within the sets,
        // from the previous state
        let mut lin = nonlinear.then(|| match step.prev {
            Some(s) => self.linearise(&sets.closed, &s.normal_force, &s.heat_flow, &s.thermal_modes, &s.gap, step),
            None => self.linearise(&sets.closed, &vec![0.0; p], &vec![0.0; p], &[], &step.lt.gap0, step),
        });
        // the sets' boundaries (contact and stick-zone ends) move a few pairs per
        // iteration once the large changes are made: measured 21, 35 and over 50
        // iterations at 1001, 2001 and 4001 pairs of a refined Example 1; those
        // late iterations are low-rank updates, so the limit grows with the size
        let max_iter = self.max_iter.max(p / 16);
        let max_iter = if nonlinear { 4 * max_iter } else { max_iter };
        for it in 1..=max_iter {
            // a singular system whose equations are consistent has a family of
            // solutions — a free rigid mode no closed pair restrains (a free body on
            // frictionless contact slides freely along it): the least-norm one holds
            // that mode at its position; the state is verified like any other
            let solved = self.solve_linearised(&sets, step, lin.as_ref()).or_else(|| {
                let n: usize = self.indices(&sets).iter().map(Vec::len).sum();
                if nonlinear || n > SVD_MAX {
                    return None;
                }
                match self.solve_singular(&sets, step) {
                    (f, true) => Some((f, false)),
                    (_, false) => None,
                }
            });
            // no solution at all: the sets leave a free body unsupported (open
            // pairs under a load on a free mode): once, every pair closed instead
            if solved.is_none() && !all_closed_tried {
                all_closed_tried = true;
                sets = Sets { closed: vec![true; p], stick: vec![true; p], dir: vec![1.0; p] };
                continue;
            }
            let Some((f, held)) = solved else {
                return Err(Error::ActiveSet {
                    increment: step.increment,
                    iterations: it,
                    detail: "singular system with no solution (a free rigid mode or a thermal body held by no closed pair?)".into(),
                });
            };
            let check = self.check(&sets, &f, step, 1e-12);
            let law_ok = !nonlinear || (!held && self.law_residual(&sets.closed, &f, &check.gap, step) <= 1e-11);
            let mut changes = check.changes.clone();
            if changes.is_empty() && law_ok {
                let Some(k) = self.trapped(&sets) else {
                    return Ok(self.state(&sets, f, &check, it));
                };
                // a heated body with no way out warms (or cools) without bound, so
                // its expansion closes the pair whose gap its level closes first
                match self.closing_pair(&sets, k, &check.gap, step) {
                    Some(i) => changes = vec![(1.0, i, Change::Close)],
                    None => return Err(self.heat_trapped(k, step)),
                }
            }
            if nonlinear {
                lin = Some(self.linearise(&sets.closed, &f.pv, &f.q, &f.c, &check.gap, step));
                if changes.is_empty() {
                    continue; // Newton within the same sets
                }
            }
            // all at once (semi-smooth Newton); one at a time, the largest, once the
            // sets have cycled (with Newton steps in between: after a quarter of the budget)
            if one_at_a_time && changes.len() > 1 {
                let best = changes.iter().copied().fold(changes[0], |b, c| if c.0 > b.0 { c } else { b });
                changes = vec![best];
            }
            let mut new = sets.clone();
            for &(_, i, what) in &changes {
                match what {
                    Change::Open => {
                        new.closed[i] = false;
                        new.stick[i] = true;
                    }
                    Change::Slip => {
                        new.stick[i] = false;
                        new.dir[i] = -f.s[i].signum();
                    }
                    Change::Stick => new.stick[i] = true,
                    Change::Close => {
                        new.closed[i] = true;
                        new.stick[i] = true;
                    }
                }
            }
            // with Newton steps in between a set may come back at a new linearisation
            if !seen.insert(new.key()) && !nonlinear {
                if one_at_a_time {
                    return Err(Error::ActiveSet { increment: step.increment, iterations: it, detail: "the active sets cycle".into() });
                }
                one_at_a_time = true;
                seen.clear();
            }
            sets = new;
        }
        Err(Error::ActiveSet { increment: step.increment, iterations: max_iter, detail: "iteration limit".into() })
    }
}
