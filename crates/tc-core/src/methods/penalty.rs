//! The penalty method (the approach of commercial codes' penalty option):
//! P = k_n·⟨−D_n⟩, a tangential spring k_t with a Coulomb return mapping
//! (|S| ≤ μP), and a thermal conductance h_c between closed pairs (open pairs
//! insulated). The equations are piecewise linear in (P, S, Q, φ); the
//! semi-smooth Newton method on them is the active-set iteration below: solve
//! the linear system of the current active set, update the set, stop when it
//! repeats itself. The method's errors — penetration and elastic slip — are
//! reported per increment.

use std::collections::HashSet;

use nalgebra::{DMatrix, DVector};

use super::{ContactMethod, Formulation, Step};
use crate::contact::{ContactState, Operators, SolveStats, Status};
use crate::error::{Error, Result};
use crate::lcp::StartKind;

/// Penalty parameters. Unset stiffnesses are `factor` over the mean diagonal
/// compliance (normal, tangential, thermal), so penetration and elastic slip
/// are about 1/`factor` of the contact's own deflection.
#[derive(Debug, Clone, PartialEq)]
pub struct PenaltyOptions {
    pub factor: f64,
    pub kn: Option<f64>,
    pub kt: Option<f64>,
    pub hc: Option<f64>,
    /// Largest admissible penetration (mm); `None` = report only.
    pub penetration_tol: Option<f64>,
}

impl Default for PenaltyOptions {
    fn default() -> Self {
        PenaltyOptions { factor: 1e4, kn: None, kt: None, hc: None, penetration_tol: None }
    }
}

/// The stiffnesses in use: (k_n, k_t, h_c).
pub fn stiffness(ops: &Operators, opt: &PenaltyOptions) -> (f64, f64, f64) {
    let p = ops.thermal.len();
    let mean = |f: &dyn Fn(usize) -> f64| {
        let v: Vec<f64> = (0..p).map(f).filter(|x| *x > 0.0).collect();
        if v.is_empty() {
            1.0
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    let wn = mean(&|i| ops.w[(2 * i, 2 * i)]);
    let wt = mean(&|i| ops.w[(2 * i + 1, 2 * i + 1)]);
    let tt = mean(&|i| -ops.t[(i, i)]);
    (opt.kn.unwrap_or(opt.factor / wn), opt.kt.unwrap_or(opt.factor / wt), opt.hc.unwrap_or(opt.factor / tt))
}

/// The penalty method for one friction coefficient.
pub struct Penalty<'f> {
    form: &'f Formulation<'f>,
    options: PenaltyOptions,
    max_iter: usize,
    /// Pairs with friction (μ > 0, tangential motion free).
    friction: Vec<bool>,
}

impl<'f> Penalty<'f> {
    pub fn new(form: &'f Formulation<'f>, options: &PenaltyOptions, max_iter: usize) -> Self {
        let mut friction = vec![false; form.pairs.len()];
        form.layout.fric.iter().for_each(|&i| friction[i] = true);
        Penalty { form, options: options.clone(), max_iter, friction }
    }
}

impl ContactMethod for Penalty<'_> {
    fn solve(&mut self, step: &Step<'_>) -> Result<ContactState> {
        if let Some(e) = super::thermal_mode_unsupported(self.form, step.increment, "penalty") {
            return Err(e);
        }
        let zeros = vec![0.0; self.form.pairs.len()];
        let inc = Increment {
            increment: step.increment,
            ops: self.form.ops,
            pairs: self.form.pairs,
            lt: step.lt,
            friction: &self.friction,
            mu: self.form.mu,
            dt_prev: step.dt_prev,
            s_prev: step.prev.map_or(&zeros, |s| &s.tangential_force),
            prev: step.prev.map(|s| s.status.as_slice()),
            max_iter: self.max_iter,
        };
        solve(&inc, &self.options)
    }
}

/// Inputs of one penalty increment.
struct Increment<'a> {
    increment: usize,
    ops: &'a Operators,
    pairs: &'a [crate::contact::Pair],
    lt: &'a crate::contact::LoadTerms,
    /// Pairs with friction (μ > 0, tangential motion free).
    friction: &'a [bool],
    mu: f64,
    dt_prev: &'a [f64],
    s_prev: &'a [f64],
    prev: Option<&'a [Status]>,
    max_iter: usize,
}

/// Which pairs are closed, which stick, and the slip direction of the others.
#[derive(Clone, PartialEq)]
struct ActiveSet {
    closed: Vec<bool>,
    stick: Vec<bool>,
    sign: Vec<f64>,
}

impl ActiveSet {
    /// The previous increment's status; at the first increment the pairs whose
    /// gap under the external load alone is closed (a body held only by its
    /// contacts has no solvable system with every pair open).
    fn start(st: &Increment<'_>) -> Self {
        let p = st.pairs.len();
        ActiveSet {
            closed: (0..p)
                .map(|i| match st.prev {
                    Some(s) => s[i] != Status::Open,
                    None => st.lt.gap0[i] - st.lt.c[2 * i] <= 0.0,
                })
                .collect(),
            stick: (0..p).map(|i| st.prev.is_none_or(|s| s[i] != Status::Slip)).collect(),
            sign: (0..p).map(|i| if st.s_prev[i] > 0.0 { 1.0 } else { -1.0 }).collect(),
        }
    }

    /// The same set for the purpose of convergence: closed pairs agree, and
    /// closed friction pairs agree on stick, or on slip and its direction.
    fn settled(&self, new: &ActiveSet, friction: &[bool]) -> bool {
        new.closed == self.closed
            && (0..self.closed.len()).all(|i| {
                !self.closed[i] || !friction[i] || (new.stick[i] == self.stick[i] && (self.stick[i] || new.sign[i] == self.sign[i]))
            })
    }

    fn key(&self) -> Vec<u8> {
        (0..self.closed.len())
            .map(|i| u8::from(self.closed[i]) | (u8::from(self.stick[i]) << 1) | (u8::from(self.sign[i] > 0.0) << 2))
            .collect()
    }
}

/// The linear system of an active set in y = (P, S, Q, φ), with δ = J y + c.
struct System<'a> {
    st: &'a Increment<'a>,
    k: (f64, f64, f64),
}

impl System<'_> {
    fn p(&self) -> usize {
        self.st.pairs.len()
    }
    fn n(&self) -> usize {
        3 * self.p() + self.st.ops.a.ncols()
    }
    /// ∂δ_r / ∂y_col.
    fn jrow(&self, r: usize, col: usize) -> f64 {
        let (ops, p) = (self.st.ops, self.p());
        match col {
            c if c < p => -ops.w[(r, 2 * c)],
            c if c < 2 * p => ops.w[(r, 2 * (c - p) + 1)],
            c if c < 3 * p => ops.c[(r, c - 2 * p)],
            c => ops.a[(r, c - 3 * p)],
        }
    }
    /// δ = J y + c.
    fn delta(&self, y: &DVector<f64>) -> Vec<f64> {
        let n = self.n();
        (0..2 * self.p()).map(|r| self.st.lt.c[r] + (0..n).map(|col| self.jrow(r, col) * y[col]).sum::<f64>()).collect()
    }
    /// A y = b: P = k_n⟨−D_n⟩, S by the stick spring or ∓μP, Q = h_c Θ, modes in equilibrium.
    fn assemble(&self, set: &ActiveSet) -> (DMatrix<f64>, DVector<f64>) {
        let (st, ops, p, n) = (self.st, self.st.ops, self.p(), self.n());
        let (kn, kt, hc) = self.k;
        let nm = ops.a.ncols();
        let mut a = DMatrix::<f64>::zeros(n, n);
        let mut b = DVector::<f64>::zeros(n);
        for i in 0..p {
            let (ci, cn, ct) = (i, 2 * i, 2 * i + 1);
            a[(ci, i)] = 1.0;
            if set.closed[i] {
                for col in 0..n {
                    a[(ci, col)] -= kn * self.jrow(cn, col);
                }
                b[ci] = kn * (st.lt.c[cn] - st.lt.gap0[i]);
            }
            let rs = p + i;
            a[(rs, p + i)] = 1.0;
            if set.closed[i] && st.friction[i] {
                if set.stick[i] {
                    for col in 0..n {
                        a[(rs, col)] += kt * self.jrow(ct, col);
                    }
                    b[rs] = st.s_prev[i] - kt * (st.lt.c[ct] - st.dt_prev[i]);
                } else {
                    a[(rs, i)] -= st.mu * set.sign[i];
                }
            }
            let rq = 2 * p + i;
            a[(rq, 2 * p + i)] = 1.0;
            if set.closed[i] && ops.thermal[i] {
                // a pair with a constant conductance conducts with its own h·A
                let hc = if ops.resistance[i] > 0.0 { 1.0 / ops.resistance[i] } else { hc };
                for j in 0..p {
                    a[(rq, 2 * p + j)] -= hc * ops.t[(i, j)];
                }
                b[rq] = hc * st.lt.c_theta[i];
            }
        }
        for m in 0..nm {
            let r = 3 * p + m;
            for i in 0..p {
                a[(r, i)] = -ops.a[(2 * i, m)];
                a[(r, p + i)] = ops.a[(2 * i + 1, m)];
            }
            b[r] = -st.lt.h[m];
        }
        (a, b)
    }
    /// The active set the solution δ calls for (the Coulomb return mapping).
    fn next(&self, set: &ActiveSet, delta: &[f64], gap: &[f64]) -> ActiveSet {
        let (st, p) = (self.st, self.p());
        let (kn, kt, _) = self.k;
        let closed: Vec<bool> = gap.iter().map(|g| *g < 0.0).collect();
        let mut stick = set.stick.clone();
        let mut sign = set.sign.clone();
        for i in 0..p {
            if closed[i] && st.friction[i] {
                let trial = st.s_prev[i] - kt * (delta[2 * i + 1] - st.dt_prev[i]);
                let pi = kn * (-gap[i]);
                stick[i] = trial.abs() <= st.mu * pi;
                // a slipping pair whose trial force reverses returns to stick first
                // (flipping straight to the opposite slip makes the active set oscillate)
                if set.closed[i] && !set.stick[i] && !stick[i] && trial.signum() != set.sign[i] {
                    stick[i] = true;
                }
                if !stick[i] {
                    sign[i] = trial.signum();
                }
            }
        }
        ActiveSet { closed, stick, sign }
    }
}

fn solve(st: &Increment<'_>, opt: &PenaltyOptions) -> Result<ContactState> {
    let sys = System { st, k: stiffness(st.ops, opt) };
    let mut set = ActiveSet::start(st);
    let mut seen = HashSet::new();
    for it in 1..=st.max_iter {
        let (a, b) = sys.assemble(&set);
        let y = super::dense::solve(&a, &b).ok_or_else(|| Error::NewtonDivergence {
            increment: st.increment,
            iterations: it,
            detail: "singular penalty system (a free rigid mode with no closed pair?)".into(),
        })?;
        let delta = sys.delta(&y);
        let gap: Vec<f64> = (0..st.pairs.len()).map(|i| st.lt.gap0[i] - delta[2 * i]).collect();
        let new = sys.next(&set, &delta, &gap);
        if set.settled(&new, st.friction) {
            let res = (&a * &y - &b).amax() / b.amax().max(1e-300);
            return state(st, &set, &y, delta, gap, res, it, opt);
        }
        if !seen.insert(new.key()) {
            return Err(Error::NewtonDivergence { increment: st.increment, iterations: it, detail: "the active set oscillates".into() });
        }
        set = new;
    }
    Err(Error::NewtonDivergence { increment: st.increment, iterations: st.max_iter, detail: "iteration limit".into() })
}

/// The contact state of a converged active set, with the method's own error
/// measures; a penetration above `penetration_tol` is an error.
#[allow(clippy::too_many_arguments)]
fn state(
    st: &Increment<'_>,
    set: &ActiveSet,
    y: &DVector<f64>,
    delta: Vec<f64>,
    gap: Vec<f64>,
    res: f64,
    it: usize,
    opt: &PenaltyOptions,
) -> Result<ContactState> {
    let p = st.pairs.len();
    let nm = st.ops.a.ncols();
    let pv: Vec<f64> = (0..p).map(|i| y[i]).collect();
    let s: Vec<f64> = (0..p).map(|i| y[p + i]).collect();
    let q: Vec<f64> = (0..p).map(|i| y[2 * p + i]).collect();
    let phi: Vec<f64> = (0..nm).map(|m| y[3 * p + m]).collect();
    let slip: Vec<f64> = (0..p).map(|i| delta[2 * i + 1] - st.dt_prev[i]).collect();
    let dscale = delta.iter().fold(1e-300f64, |a, d| a.max(d.abs()));
    let status: Vec<Status> =
        (0..p).map(|i| Status::classify(set.closed[i], st.friction[i].then_some(!set.stick[i]), slip[i], st.mu, dscale)).collect();
    let penetration = gap.iter().fold(0.0f64, |a, g| a.max(-g));
    let elastic_slip = (0..p).filter(|&i| status[i] == Status::Stick && st.friction[i]).fold(0.0f64, |a, i| a.max(slip[i].abs()));
    if let Some(tol) = opt.penetration_tol {
        if penetration > tol {
            let pair = (0..p).max_by(|&i, &j| (-gap[i]).total_cmp(&-gap[j])).unwrap_or(0);
            return Err(Error::Penetration { increment: st.increment, pair, penetration, tolerance: tol });
        }
    }
    let heat_reversed = (0..p).filter(|&i| set.closed[i] && st.ops.thermal[i] && q[i] < 0.0).collect();
    Ok(ContactState {
        normal_force: pv,
        tangential_force: s,
        heat_flow: q,
        phi,
        thermal_modes: Vec::new(),
        gap,
        slip,
        delta_t: (0..p).map(|i| delta[2 * i + 1]).collect(),
        status,
        heat_reversed,
        stats: SolveStats {
            pivots: 0,
            restarts: 0,
            start: StartKind::Cold,
            residual: res,
            iterations: it,
            penetration,
            elastic_slip,
            thermal_change: 0.0,
            method: "",
            sub_increments: 1,
        },
    })
}
