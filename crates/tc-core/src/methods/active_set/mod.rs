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

mod laws;
mod solve;
mod system;

use laws::Linear;
pub(super) use laws::PICARD;
use solve::Factored;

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
    pub(super) fn start(&self, step: &Step<'_>) -> Sets {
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
