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
//! pressures, gaps and statuses give the next H = G(H). The fixed point is
//! accelerated by Anderson mixing (the thermo-elastic feedback of Barber's
//! paradox makes plain substitution oscillate, and damped substitution
//! crawl); it has converged when the statuses repeat and H changes by less
//! than `tol`·max H, and the state returned is that of the converged H
//! itself. Each increment starts from the conductances of the previous
//! state. A body whose temperature only its contacts fix adds its level c and
//! its heat balance to the thermal solve (formulation.md §9.1). With a conductance that vanishes continuously as the
//! pressure goes to zero a steady state exists where the perfect law has none.

use super::mechanical::MechanicalLcp;
use super::{ContactMethod, Formulation, Step};
use crate::contact::{rhs_with_levels, with_levels, ContactState, Status, ThermalLaw};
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
}

impl<'f> ConductanceIteration<'f> {
    pub fn new(form: &'f Formulation<'f>, lcp: &LcpOptions, options: &ConductanceOptions, warm_start: bool) -> Self {
        ConductanceIteration { form, mech: MechanicalLcp::new(form, lcp), options: options.clone(), warm_start }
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

    /// Heat flows of the frozen relations, and the thermal modes' levels: each
    /// level's balance −Ψ_θᵀ Q + q_ext = 0 joins the live rows (a body that no
    /// live row touches is held at c = 0; [`Self::trapped`] says so).
    fn thermal_solve(&self, step: &Step<'_>, closed: &[bool], h: &[f64]) -> Result<(Vec<f64>, Vec<f64>)> {
        let (increment, r) = (step.increment, step.r);
        let (m, lay, ops) = (self.form.m(), &self.form.layout, self.form.ops);
        let nt = lay.therm.len();
        let rel: Vec<(f64, f64)> = (0..nt).map(|j| self.relation(j, closed[lay.therm[j]], h[j])).collect();
        // T from M's thermal block (which carries −R on the diagonal of constant-h pairs)
        let t = |i: usize, j: usize| m[(lay.q(i), lay.q(j))] + if i == j { ops.resistance[lay.therm[j]] } else { 0.0 };
        // a row with a = 0 says Q = 0: left out of the solve, so that an open
        // pair's heat flow is exactly 0 and not the round-off of an LU
        let live: Vec<usize> = (0..nt).filter(|&j| rel[j].0 != 0.0).collect();
        let (nl, npsi) = (live.len(), ops.n_thermal_modes());
        let psi_t = |j: usize, k: usize| ops.psi_theta[(lay.therm[j], k)];
        let mut a = nalgebra::DMatrix::from_fn(nl + npsi, nl + npsi, |row, col| match (row < nl, col < nl) {
            (true, true) => {
                let (i, j) = (live[row], live[col]);
                rel[i].0 * t(i, j) - if i == j { rel[i].1 } else { 0.0 }
            }
            (true, false) => rel[live[row]].0 * psi_t(live[row], col - nl),
            (false, true) => -psi_t(live[col], row - nl),
            (false, false) => 0.0,
        });
        let mut b = nalgebra::DVector::from_fn(nl + npsi, |row, _| {
            if row < nl {
                -rel[live[row]].0 * r[lay.q(live[row])]
            } else {
                -step.lt.heat_in.get(row - nl).copied().unwrap_or(0.0)
            }
        });
        for k in 0..npsi {
            if live.iter().all(|&j| psi_t(j, k) == 0.0) {
                a[(nl + k, nl + k)] = 1.0;
                b[nl + k] = 0.0;
            }
        }
        let mut q = vec![0.0; nt];
        if nl + npsi == 0 {
            return Ok((q, Vec::new())); // every pair insulated or open: no heat crosses
        }
        let x = super::dense::solve(&a, &b).ok_or_else(|| Error::Verification {
            increment,
            detail: "singular thermal system in the conductance iteration (a body thermally held by nothing?)".into(),
        })?;
        for (k, &j) in live.iter().enumerate() {
            q[j] = x[k];
        }
        Ok((q, (0..npsi).map(|k| x[nl + k]).collect()))
    }

    /// A thermal-mode body that no live relation (a ≠ 0) of the statuses
    /// `closed` and conductances `h` touches: its heat has nowhere to go.
    fn trapped(&self, increment: usize, lt: &crate::contact::LoadTerms, closed: &[bool], h: &[f64]) -> Option<Error> {
        let (ops, lay) = (self.form.ops, &self.form.layout);
        let live = |j: usize| self.relation(j, closed[lay.therm[j]], h[j]).0 != 0.0;
        let k = (0..ops.n_thermal_modes()).find(|&k| !(0..lay.therm.len()).any(|j| live(j) && ops.psi_theta[(lay.therm[j], k)] != 0.0))?;
        let (body, heat_in) = (ops.thermal_mode_names[k].clone(), lt.heat_in.get(k).copied().unwrap_or(0.0));
        // an open pair whose gap the level closes as the heat drives it: the body
        // would expand onto it, a step this iteration does not take (the active set does)
        let closes = (0..lay.therm.len())
            .map(|j| lay.therm[j])
            .any(|i| ops.psi_theta[(i, k)] != 0.0 && !closed[i] && heat_in.signum() * ops.psi[(2 * i, k)] > 0.0 && heat_in != 0.0);
        Some(if closes {
            Error::Unsupported {
                increment,
                method: "conductance iteration",
                reason: format!(
                    "body '{body}' is heated across open gaps that its own expansion would close; the iteration cannot close them"
                ),
            }
        } else {
            Error::HeatTrapped { increment, body, heat_in }
        })
    }

    /// Whether the thermal solve reads pair i's status: a thermal pair of a
    /// linear law (perfect, insulated, constant conductance).
    fn reads_status(&self, i: usize) -> bool {
        self.form.layout.therm.contains(&i) && self.form.pairs[i].thermal.is_linear()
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

impl ConductanceIteration<'_> {
    /// The state of frozen conductances `h` (statuses `closed` for the linear
    /// laws): the thermal solve, then the mechanical LCP; the new statuses and
    /// the pivots so far.
    fn evaluate(&mut self, step: &Step<'_>, closed: &[bool], h: &[f64], pivots: usize) -> Result<(ContactState, Vec<bool>, usize)> {
        let nt = self.form.layout.therm.len();
        let (q, levels) = self.thermal_solve(step, closed, h)?;
        let r = if levels.is_empty() { step.r.to_vec() } else { rhs_with_levels(&self.form.layout, self.form.ops, step.r, &levels) };
        let sol = self.mech.solve(step.increment, &r, &q)?;
        let pivots = pivots + sol.pivots;
        let conducting: Vec<bool> = (0..nt).map(|j| q[j] != 0.0).collect();
        let full = self.mech.full_solution(&r, &sol, &q, &conducting, pivots, false);
        let st = if levels.is_empty() {
            self.form.state(&full, step.lt, step.dt_prev)
        } else {
            let mut st = self.form.state(&full, &with_levels(step.lt, self.form.ops, &levels), step.dt_prev);
            st.thermal_modes = levels;
            st
        };
        let new_closed = st.status.iter().map(|x| *x != Status::Open).collect();
        Ok((st, new_closed, pivots))
    }
}

/// Iterations with settled statuses and no progress after which the change is
/// taken for the round-off floor of the pressures — if it is below STALL_MAX.
const STALL: usize = 10;
const STALL_MAX: f64 = 1e-6;

/// Depth of the Anderson acceleration (the last DEPTH differences).
const DEPTH: usize = 5;

/// Anderson acceleration of a fixed point x = G(x) (Walker & Ni, SIAM J.
/// Numer. Anal. 49, 2011): with the residuals f = G(x) − x of the last steps,
/// x⁺ = G(x) − Σ γ_j (ΔG_j), γ minimising |f − Σ γ_j Δf_j|. It turns the
/// oscillation of the thermo-elastic feedback, which plain or damped
/// substitution follows slowly or not at all, into a few steps; when its
/// residual grows it restarts from a damped step.
struct Anderson {
    depth: usize,
    xs: Vec<Vec<f64>>,
    gs: Vec<Vec<f64>>,
    last_norm: f64,
    damping: f64,
}

impl Anderson {
    fn new(depth: usize) -> Self {
        Anderson { depth, xs: Vec::new(), gs: Vec::new(), last_norm: f64::INFINITY, damping: 1.0 }
    }

    fn next(&mut self, x: &[f64], g: &[f64]) -> Vec<f64> {
        let f: Vec<f64> = g.iter().zip(x).map(|(a, b)| a - b).collect();
        let norm = f.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if norm > 2.0 * self.last_norm {
            // the accelerated step went astray: forget, and damp
            self.xs.clear();
            self.gs.clear();
            self.damping = (self.damping * 0.5).max(1.0 / 64.0);
        }
        self.last_norm = norm;
        self.xs.push(x.to_vec());
        self.gs.push(g.to_vec());
        if self.xs.len() > self.depth + 1 {
            self.xs.remove(0);
            self.gs.remove(0);
        }
        let k = self.xs.len();
        let damped = |x: &[f64], g: &[f64], w: f64| -> Vec<f64> { x.iter().zip(g).map(|(a, b)| a + w * (b - a)).collect() };
        if k < 2 {
            return damped(x, g, self.damping);
        }
        let n = x.len();
        let fk = |j: usize| -> Vec<f64> { (0..n).map(|i| self.gs[j][i] - self.xs[j][i]).collect() };
        let fl = fk(k - 1);
        // columns Δf_j = f_(j+1) − f_j
        let df = nalgebra::DMatrix::from_fn(n, k - 1, |i, j| fk(j + 1)[i] - fk(j)[i]);
        let rhs = nalgebra::DVector::from_fn(n, |i, _| fl[i]);
        let Ok(gamma) = df.clone().svd(true, true).solve(&rhs, 1e-12 * df.amax().max(1e-300)) else {
            return damped(x, g, self.damping);
        };
        let w = self.damping;
        (0..n)
            .map(|i| {
                let mut xn = x[i] + w * fl[i];
                for j in 0..k - 1 {
                    let dx = self.xs[j + 1][i] - self.xs[j][i];
                    let dfi = df[(i, j)];
                    xn -= gamma[j] * (dx + w * dfi);
                }
                xn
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
        // the conductances the previous state calls for (its converged ones), cold or warm
        let mut h = match step.prev {
            Some(prev) => self.conductances(prev),
            None => vec![0.0; nt],
        };
        let mut acc = Anderson::new(DEPTH);
        let mut last_change = f64::INFINITY;
        let mut pivots = 0;
        let mut calm: Vec<f64> = Vec::new();
        let reads: Vec<bool> = (0..p).map(|i| self.reads_status(i)).collect();
        for it in 1..=self.options.max_iterations {
            let (mut st, new_closed, p_it) = self.evaluate(step, &closed, &h, pivots)?;
            pivots = p_it;
            let h_new = self.conductances(&st);
            let hmax = h_new.iter().chain(&h).fold(0.0f64, |a, v| a.max(v.abs()));
            let change = h_new.iter().zip(&h).fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
            let rel = if hmax > 0.0 { change / hmax } else { 0.0 };
            // a status counts only where the thermal solve reads it (a linear law's
            // relation): a nonlinear law's pair enters by its conductance alone, so
            // one at P ≈ 0 = g that flips status with h(0) ≈ h_g(0) has settled too
            let same = |a: &[bool], b: &[bool]| (0..p).all(|i| a[i] == b[i] || !reads[i]);
            // the statuses settled and the change at the round-off floor of the
            // pressures (it stopped falling, far below any physical effect): as
            // converged as this state can be; its change is reported and verified
            if same(&new_closed, &closed) {
                calm.push(rel);
            } else {
                calm.clear();
            }
            let floor = calm.len() >= STALL && {
                let (old, recent) = calm.split_at(calm.len() - STALL);
                let best_old = old.iter().copied().fold(f64::INFINITY, f64::min);
                recent.iter().all(|&r| r <= STALL_MAX && r >= 0.5 * best_old)
            };
            if same(&new_closed, &closed) && (rel <= self.options.tol || floor) {
                // the state of the converged conductances themselves (an open pair
                // of a law that vanishes at p = 0 then carries exactly no heat)
                let (polished, again, p_it) = self.evaluate(step, &closed, &h_new, pivots)?;
                if same(&again, &closed) {
                    st = polished;
                    pivots = p_it;
                }
                if let Some(e) = self.trapped(step.increment, step.lt, &closed, &h_new) {
                    return Err(e);
                }
                st.stats.pivots = pivots;
                st.stats.iterations = it;
                st.stats.thermal_change = rel;
                return Ok(st);
            }
            last_change = change;
            // Anderson-accelerated fixed point H = G(H); conductances stay ≥ 0
            h = acc.next(&h, &h_new);
            h.iter_mut().for_each(|x| *x = x.max(0.0));
            closed = new_closed;
        }
        Err(Error::ConductanceIteration {
            increment: step.increment,
            iterations: self.options.max_iterations,
            change: if last_change.is_finite() { last_change } else { f64::NAN },
        })
    }
}
