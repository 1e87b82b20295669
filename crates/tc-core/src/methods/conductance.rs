//! Pressure- and gap-dependent thermal contact: an outer iteration on the
//! pairs' conductances H_i (W/°C per unit thickness),
//!
//! ```text
//!   H_i = h(p_i)·A_i (closed, p_i = P_i/A_i),   H_i = h_g(g_i)·A_i (open),
//! ```
//!
//! frozen within an iteration. The thermal problem is then linear: with
//! Θ = T Q + c_θ and, per pair, a_i Θ_i − b_i Q_i = 0,
//!
//! ```text
//!   (a, b) = (H_i, 1)   a conductance law (an insulated pair: H = 0),
//!            (1, R_i)   a closed pair with perfect (R = 0) or constant (R = 1/(hA)) contact,
//!            (0, 1)     an open pair without gap conductance,
//!   (diag(a) T − diag(b)) Q = −diag(a) c_θ,
//! ```
//!
//! and its heat flows load the mechanical LCP ([`MechanicalLcp`]), whose
//! pressures, gaps and statuses give the next H. The iteration is relaxed,
//! H ← H + ω (H_new − H), with ω halved whenever the change grows (the
//! thermo-elastic feedback of Barber's paradox makes plain substitution
//! oscillate); it has converged when the statuses repeat and H changes by
//! less than `tol`·max H. With a conductance that vanishes continuously as the
//! pressure goes to zero a steady state exists where the perfect law has none.

use super::mechanical::MechanicalLcp;
use super::{ContactMethod, Formulation, Step};
use crate::contact::{ContactState, Status, ThermalLaw};
use crate::error::{Error, Result};
use crate::lcp::LcpOptions;

/// Settings of the outer iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct ConductanceOptions {
    /// Relative change of the conductances at convergence.
    pub tol: f64,
    /// Iteration limit per increment.
    pub max_iterations: usize,
}

impl Default for ConductanceOptions {
    fn default() -> Self {
        ConductanceOptions { tol: 1e-10, max_iterations: 200 }
    }
}

pub struct ConductanceIteration<'f> {
    form: &'f Formulation<'f>,
    mech: MechanicalLcp<'f>,
    options: ConductanceOptions,
    warm_start: bool,
    /// Conductance of each thermal row, carried between increments.
    h: Option<Vec<f64>>,
}

impl<'f> ConductanceIteration<'f> {
    pub fn new(form: &'f Formulation<'f>, lcp: &LcpOptions, options: &ConductanceOptions, warm_start: bool) -> Self {
        ConductanceIteration { form, mech: MechanicalLcp::new(form, lcp), options: options.clone(), warm_start, h: None }
    }

    /// The (a, b) of thermal row j for a pair that is `closed` with conductance `h`.
    fn relation(&self, j: usize, closed: bool, h: f64) -> (f64, f64) {
        let i = self.form.layout.therm[j];
        match &self.form.pairs[i].thermal {
            ThermalLaw::Perfect | ThermalLaw::Insulated => {
                if closed {
                    (1.0, 0.0)
                } else {
                    (0.0, 1.0)
                }
            }
            law if law.is_linear() => {
                if closed {
                    (1.0, self.form.ops.resistance[i])
                } else {
                    (0.0, 1.0)
                }
            }
            _ => (h, 1.0),
        }
    }

    /// Heat flows of the frozen relations.
    fn thermal_solve(&self, increment: usize, r: &[f64], closed: &[bool], h: &[f64]) -> Result<Vec<f64>> {
        let (m, lay, ops) = (&self.form.m, &self.form.layout, self.form.ops);
        let nt = lay.therm.len();
        let rel: Vec<(f64, f64)> = (0..nt).map(|j| self.relation(j, closed[lay.therm[j]], h[j])).collect();
        // T from M's thermal block (which carries −R on the diagonal of constant-h pairs)
        let t = |i: usize, j: usize| m[(lay.q(i), lay.q(j))] + if i == j { ops.resistance[lay.therm[j]] } else { 0.0 };
        let a = nalgebra::DMatrix::from_fn(nt, nt, |i, j| rel[i].0 * t(i, j) - if i == j { rel[i].1 } else { 0.0 });
        let b = nalgebra::DVector::from_fn(nt, |i, _| -rel[i].0 * r[lay.q(i)]);
        let x = a.lu().solve(&b).ok_or_else(|| Error::Verification {
            increment,
            detail: "singular thermal system in the conductance iteration (a body thermally held by nothing?)".into(),
        })?;
        Ok(x.iter().copied().collect())
    }

    /// The conductances a state calls for (NaN-free; 0 where no law applies).
    fn conductances(&self, st: &ContactState) -> Vec<f64> {
        let (lay, pairs, areas) = (&self.form.layout, self.form.pairs, self.form.areas);
        lay.therm
            .iter()
            .map(|&i| {
                let closed = st.status[i] != Status::Open;
                let h = pairs[i].thermal.conductance(closed, st.normal_force[i] / areas[i], st.gap[i], areas[i]);
                if h.is_finite() {
                    h
                } else {
                    0.0
                }
            })
            .collect()
    }
}

impl ContactMethod for ConductanceIteration<'_> {
    fn solve(&mut self, step: &Step<'_>) -> Result<ContactState> {
        let lay = &self.form.layout;
        let (p, nt) = (lay.p, lay.therm.len());
        if !self.warm_start {
            self.mech.forget_basis();
        }
        let mut closed: Vec<bool> = match step.prev {
            Some(s) => s.status.iter().map(|x| *x != Status::Open).collect(),
            None => (0..p).map(|i| step.lt.gap0[i] - step.lt.c[2 * i] <= 0.0).collect(),
        };
        let mut h = match (&self.h, step.prev) {
            (Some(h), Some(_)) => h.clone(),
            _ => vec![0.0; nt],
        };
        let mut omega = 1.0f64;
        let mut last_change = f64::INFINITY;
        let mut pivots = 0;
        for it in 1..=self.options.max_iterations {
            let q = self.thermal_solve(step.increment, step.r, &closed, &h)?;
            let sol = self.mech.solve(step.increment, step.r, &q)?;
            pivots += sol.pivots;
            let conducting: Vec<bool> = (0..nt).map(|j| q[j] != 0.0).collect();
            let full = self.mech.full_solution(step.r, &sol, &q, &conducting, pivots, false);
            let mut st = self.form.state(&full, step.lt, step.dt_prev);
            let new_closed: Vec<bool> = st.status.iter().map(|x| *x != Status::Open).collect();
            let h_new = self.conductances(&st);
            let hmax = h_new.iter().chain(&h).fold(0.0f64, |a, v| a.max(v.abs()));
            let change = h_new.iter().zip(&h).fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
            let rel = if hmax > 0.0 { change / hmax } else { 0.0 };
            if new_closed == closed && rel <= self.options.tol {
                st.stats.iterations = it;
                st.stats.thermal_change = rel;
                self.h = Some(h_new);
                return Ok(st);
            }
            // relax; halve the step when the change grows (an oscillating feedback)
            if change > last_change {
                omega = (omega * 0.5).max(1.0 / 64.0);
            } else {
                omega = (omega * 1.25).min(1.0);
            }
            last_change = change;
            h.iter_mut().zip(&h_new).for_each(|(x, y)| *x += omega * (y - *x));
            closed = new_closed;
        }
        Err(Error::ConductanceIteration {
            increment: step.increment,
            iterations: self.options.max_iterations,
            change: if last_change.is_finite() { last_change } else { f64::NAN },
        })
    }
}
