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

use std::collections::HashSet;

use nalgebra::{DMatrix, DVector};

use super::{ContactMethod, Formulation, Step};
use crate::contact::{ContactState, SolveStats, Status, ThermalLaw};
use crate::error::{Error, Result};
use crate::lcp::StartKind;

pub struct ActiveSet<'f> {
    form: &'f Formulation<'f>,
    max_iter: usize,
    friction: Vec<bool>,
    thermal: Vec<bool>,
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
        ActiveSet { form, max_iter, friction, thermal }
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

    /// The linear system of `sets` in its unknowns (P_C, S_K, Q of closed
    /// thermal pairs, φ): the matrix, the right-hand side and the index lists.
    /// `hold`: every thermal mode's level held at 0 instead of its balance.
    fn system(&self, sets: &Sets, step: &Step<'_>, lin: Option<&Linear>, hold: bool) -> (DMatrix<f64>, DVector<f64>, [Vec<usize>; 3]) {
        let (ops, mu, pairs) = (self.form.ops, self.form.mu, self.form.pairs);
        let p = pairs.len();
        let nm = ops.a.ncols();
        let npsi = ops.n_thermal_modes();
        let c_idx: Vec<usize> = (0..p).filter(|&i| sets.closed[i]).collect();
        let k_idx: Vec<usize> = c_idx.iter().copied().filter(|&i| self.friction[i] && sets.stick[i]).collect();
        // a gap conductance conducts across an open gap too
        let conducts = |i: usize| sets.closed[i] || matches!(&pairs[i].thermal, ThermalLaw::Conductance { open: Some(_), .. });
        let t_idx: Vec<usize> = (0..p).filter(|&i| self.thermal[i] && conducts(i)).collect();
        let (nc, nk, nt) = (c_idx.len(), k_idx.len(), t_idx.len());
        let n = nc + nk + nt + nm + npsi;
        let base = nc + nk + nt + nm;
        let slip = |i: usize| self.friction[i] && !sets.stick[i];
        // coefficient of unknown u in δ_r
        let coef = |r: usize, u: usize| -> f64 {
            if u < nc {
                let i = c_idx[u];
                let mut v = -ops.w[(r, 2 * i)];
                if slip(i) {
                    v -= mu * sets.dir[i] * ops.w[(r, 2 * i + 1)];
                }
                v
            } else if u < nc + nk {
                ops.w[(r, 2 * k_idx[u - nc] + 1)]
            } else if u < nc + nk + nt {
                ops.c[(r, t_idx[u - nc - nk])]
            } else if u < base {
                ops.a[(r, u - nc - nk - nt)]
            } else {
                ops.psi[(r, u - base)]
            }
        };
        let mut a = DMatrix::<f64>::zeros(n, n);
        let mut b = DVector::<f64>::zeros(n);
        for (row, &i) in c_idx.iter().enumerate() {
            for u in 0..n {
                a[(row, u)] = coef(2 * i, u);
            }
            b[row] = step.lt.gap0[i] - step.lt.c[2 * i];
        }
        for (row, &k) in k_idx.iter().enumerate() {
            for u in 0..n {
                a[(nc + row, u)] = coef(2 * k + 1, u);
            }
            b[nc + row] = step.dt_prev[k] - step.lt.c[2 * k + 1];
        }
        for (row, &t) in t_idx.iter().enumerate() {
            let row = nc + nk + row;
            match lin.filter(|_| !pairs[t].thermal.is_linear()) {
                // Q = H(P) Θ linearised at (P⁰, Θ⁰): H⁰ Θ + H'⁰ Θ⁰ (P − P⁰) − Q = 0, Θ = T Q + c_θ
                Some(l) => {
                    for (col, &t2) in t_idx.iter().enumerate() {
                        a[(row, nc + nk + col)] = l.h[t] * ops.t[(t, t2)] - if t == t2 { 1.0 } else { 0.0 };
                    }
                    b[row] = -l.h[t] * step.lt.c_theta[t];
                    for k in 0..npsi {
                        a[(row, base + k)] = l.h[t] * ops.psi_theta[(t, k)];
                    }
                    if sets.closed[t] {
                        let u = c_idx.binary_search(&t).expect("a closed pair");
                        a[(row, u)] += l.dh[t] * l.theta[t];
                        b[row] += l.dh[t] * l.theta[t] * l.p[t];
                    }
                }
                None => {
                    for (col, &t2) in t_idx.iter().enumerate() {
                        a[(row, nc + nk + col)] = ops.t[(t, t2)] - if t == t2 { ops.resistance[t] } else { 0.0 };
                    }
                    b[row] = -step.lt.c_theta[t];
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
            b[row] = -step.lt.h[m];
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
                b[row] = -step.lt.heat_in.get(k).copied().unwrap_or(0.0);
            }
        }
        (a, b, [c_idx, k_idx, t_idx])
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
        let (a, b, idx) = self.system(sets, step, lin, false);
        // nothing closed and no free mode: every unknown is zero
        if b.is_empty() {
            return Some((self.unpack(sets, &DVector::zeros(0), &idx), false));
        }
        if let Some(y) = a.lu().solve(&b) {
            return Some((self.unpack(sets, &y, &idx), false));
        }
        if lin.is_none() || self.form.ops.n_thermal_modes() == 0 {
            return None;
        }
        let (a, b, idx) = self.system(sets, step, lin, true);
        let y = a.lu().solve(&b)?;
        Some((self.unpack(sets, &y, &idx), true))
    }

    /// The solution of a singular system of `sets` of least norm, and whether
    /// the system is consistent at all (its least-squares residual at the
    /// round-off of its terms).
    pub(super) fn solve_singular(&self, sets: &Sets, step: &Step<'_>) -> (Forces, bool) {
        let (a, b, idx) = self.system(sets, step, None, false);
        let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
        let svd = a.clone().svd(true, true);
        let y = svd.solve(&b, 1e-12 * scale).unwrap_or_else(|_| DVector::zeros(b.len()));
        let res = (&a * &y - &b).amax();
        let bscale = b.amax() + (a.abs() * y.abs()).amax();
        (self.unpack(sets, &y, &idx), res <= 1e-9 * bscale.max(1e-300))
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

    /// δ = W F + C Q + A φ + c.
    fn delta(&self, f: &Forces, step: &Step<'_>) -> Vec<f64> {
        let ops = self.form.ops;
        let p = f.pv.len();
        let mut d = step.lt.c.clone();
        for (r, dr) in d.iter_mut().enumerate() {
            let mut v = 0.0;
            for j in 0..p {
                v += -ops.w[(r, 2 * j)] * f.pv[j] + ops.w[(r, 2 * j + 1)] * f.s[j] + ops.c[(r, j)] * f.q[j];
            }
            for (m, ph) in f.phi.iter().enumerate() {
                v += ops.a[(r, m)] * ph;
            }
            for (k, ck) in f.c.iter().enumerate() {
                v += ops.psi[(r, k)] * ck;
            }
            *dr += v;
        }
        d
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
        let level = |i: usize| c.iter().enumerate().map(|(k, ck)| ops.psi_theta[(i, k)] * ck).sum::<f64>();
        (0..p)
            .map(|i| if self.thermal[i] { (0..p).map(|j| ops.t[(i, j)] * q[j]).sum::<f64>() + level(i) + step.lt.c_theta[i] } else { 0.0 })
            .collect()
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
        // a pressure- or gap-dependent law: Newton on Q = H(P) Θ within the sets,
        // from the previous state
        let mut lin = nonlinear.then(|| match step.prev {
            Some(s) => self.linearise(&sets.closed, &s.normal_force, &s.heat_flow, &s.thermal_modes, &s.gap, step),
            None => self.linearise(&sets.closed, &vec![0.0; p], &vec![0.0; p], &[], &step.lt.gap0, step),
        });
        let max_iter = if nonlinear { 4 * self.max_iter } else { self.max_iter };
        for it in 1..=max_iter {
            let Some((f, held)) = self.solve_linearised(&sets, step, lin.as_ref()) else {
                return Err(Error::ActiveSet {
                    increment: step.increment,
                    iterations: it,
                    detail: "singular system (a free rigid mode or a thermal body held by no closed pair?)".into(),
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
