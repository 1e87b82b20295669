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
//! ```
//!
//! in the unknowns P_C, S_K, Q (closed thermal pairs) and φ — a dense system
//! of that size, with δ = W F + C Q + A φ + c. The solution then updates the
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
use crate::contact::{ContactState, SolveStats, Status};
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
struct Sets {
    closed: Vec<bool>,
    stick: Vec<bool>,
    dir: Vec<f64>,
}

impl Sets {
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
            Some(s) => Sets {
                closed: s.status.iter().map(|x| *x != Status::Open).collect(),
                stick: s.status.iter().map(|x| *x != Status::Slip).collect(),
                dir: (0..p)
                    .map(|i| if s.slip[i] < 0.0 || (s.slip[i] == 0.0 && s.tangential_force[i] > 0.0) { -1.0 } else { 1.0 })
                    .collect(),
            },
            None => Sets {
                closed: (0..p).map(|i| step.lt.gap0[i] - step.lt.c[2 * i] <= 0.0).collect(),
                stick: vec![true; p],
                dir: vec![1.0; p],
            },
        }
    }

    /// Solves the linear system of `sets`: (P, S, Q, φ) per pair/mode.
    fn solve_sets(&self, sets: &Sets, step: &Step<'_>) -> Option<(Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>)> {
        let (ops, mu) = (self.form.ops, self.form.mu);
        let p = self.form.pairs.len();
        let nm = ops.a.ncols();
        let c_idx: Vec<usize> = (0..p).filter(|&i| sets.closed[i]).collect();
        let k_idx: Vec<usize> = c_idx.iter().copied().filter(|&i| self.friction[i] && sets.stick[i]).collect();
        let t_idx: Vec<usize> = c_idx.iter().copied().filter(|&i| self.thermal[i]).collect();
        let (nc, nk, nt) = (c_idx.len(), k_idx.len(), t_idx.len());
        let n = nc + nk + nt + nm;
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
            } else {
                ops.a[(r, u - nc - nk - nt)]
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
            for (col, &t2) in t_idx.iter().enumerate() {
                a[(nc + nk + row, nc + nk + col)] = ops.t[(t, t2)] - if t == t2 { ops.resistance[t] } else { 0.0 };
            }
            b[nc + nk + row] = -step.lt.c_theta[t];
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
        // nothing closed and no free mode: every unknown is zero
        let y = if n == 0 { DVector::zeros(0) } else { a.lu().solve(&b)? };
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
        Some((pv, s, q, phi))
    }

    /// δ = W F + C Q + A φ + c.
    fn delta(&self, pv: &[f64], s: &[f64], q: &[f64], phi: &[f64], step: &Step<'_>) -> Vec<f64> {
        let ops = self.form.ops;
        let p = pv.len();
        let mut d = step.lt.c.clone();
        for (r, dr) in d.iter_mut().enumerate() {
            let mut v = 0.0;
            for j in 0..p {
                v += -ops.w[(r, 2 * j)] * pv[j] + ops.w[(r, 2 * j + 1)] * s[j] + ops.c[(r, j)] * q[j];
            }
            for (m, ph) in phi.iter().enumerate() {
                v += ops.a[(r, m)] * ph;
            }
            *dr += v;
        }
        d
    }
}

impl ContactMethod for ActiveSet<'_> {
    fn solve(&mut self, step: &Step<'_>) -> Result<ContactState> {
        let mu = self.form.mu;
        let p = self.form.pairs.len();
        let mut sets = self.start(step);
        let mut seen = HashSet::new();
        let mut one_at_a_time = false;
        for it in 1..=self.max_iter {
            let Some((pv, s, q, phi)) = self.solve_sets(&sets, step) else {
                return Err(Error::ActiveSet {
                    increment: step.increment,
                    iterations: it,
                    detail: "singular system (a free rigid mode or a thermal body held by no closed pair?)".into(),
                });
            };
            let delta = self.delta(&pv, &s, &q, &phi, step);
            let gap: Vec<f64> = (0..p).map(|i| step.lt.gap0[i] - delta[2 * i]).collect();
            let slip: Vec<f64> = (0..p).map(|i| delta[2 * i + 1] - step.dt_prev[i]).collect();
            let lscale = delta.iter().chain(&step.lt.gap0).fold(0.0f64, |a, v| a.max(v.abs())).max(1e-300);
            let fscale = pv.iter().chain(&s).fold(0.0f64, |a, v| a.max(v.abs())).max(1e-300);
            let (tl, tf) = (1e-12 * lscale, 1e-12 * fscale);
            // every change the solution calls for, with its size relative to the scales
            let mut changes: Vec<(f64, usize, u8)> = Vec::new();
            for i in 0..p {
                if sets.closed[i] {
                    if pv[i] < -tf {
                        changes.push((-pv[i] / fscale, i, 0)); // open
                        continue;
                    }
                    if self.friction[i] {
                        if sets.stick[i] {
                            if s[i].abs() > mu * pv[i] + tf {
                                changes.push(((s[i].abs() - mu * pv[i]) / fscale, i, 1));
                                // slip
                            }
                        } else if sets.dir[i] * slip[i] < -tl {
                            changes.push((slip[i].abs() / lscale, i, 2)); // stick
                        }
                    }
                } else if gap[i] < -tl {
                    changes.push((-gap[i] / lscale, i, 3)); // close
                }
            }
            // all at once (semi-smooth Newton); one at a time, the largest, once the sets have cycled
            if one_at_a_time && changes.len() > 1 {
                let best = changes.iter().copied().fold(changes[0], |b, c| if c.0 > b.0 { c } else { b });
                changes = vec![best];
            }
            let mut new = sets.clone();
            for &(_, i, what) in &changes {
                match what {
                    0 => {
                        new.closed[i] = false;
                        new.stick[i] = true;
                    }
                    1 => {
                        new.stick[i] = false;
                        new.dir[i] = -s[i].signum();
                    }
                    2 => new.stick[i] = true,
                    _ => {
                        new.closed[i] = true;
                        new.stick[i] = true;
                    }
                }
            }
            if new == sets {
                let status = (0..p)
                    .map(|i| Status::classify(sets.closed[i], self.friction[i].then_some(!sets.stick[i]), slip[i], mu, lscale))
                    .collect();
                let heat_reversed = (0..p).filter(|&i| q[i] < 0.0).collect();
                let slip = (0..p).map(|i| if sets.closed[i] && self.friction[i] && sets.stick[i] { 0.0 } else { slip[i] }).collect();
                return Ok(ContactState {
                    normal_force: pv,
                    tangential_force: s,
                    heat_flow: q,
                    phi,
                    gap: (0..p).map(|i| if sets.closed[i] { 0.0 } else { gap[i] }).collect(),
                    slip,
                    delta_t: (0..p).map(|i| delta[2 * i + 1]).collect(),
                    status,
                    heat_reversed,
                    stats: SolveStats {
                        pivots: 0,
                        restarts: 0,
                        start: StartKind::Cold,
                        residual: 0.0,
                        iterations: it,
                        penetration: 0.0,
                        elastic_slip: 0.0,
                        thermal_change: 0.0,
                        method: "",
                        sub_increments: 1,
                    },
                });
            }
            if !seen.insert(new.key()) {
                if one_at_a_time {
                    return Err(Error::ActiveSet { increment: step.increment, iterations: it, detail: "the active sets cycle".into() });
                }
                one_at_a_time = true;
                seen.clear();
            }
            sets = new;
        }
        Err(Error::ActiveSet { increment: step.increment, iterations: self.max_iter, detail: "iteration limit".into() })
    }
}
