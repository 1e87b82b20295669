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

fn solve(st: &Increment<'_>, opt: &PenaltyOptions) -> Result<ContactState> {
    let ops = st.ops;
    let p = st.pairs.len();
    let nm = ops.a.ncols();
    let n = 3 * p + nm;
    let (kn, kt, hc) = stiffness(ops, opt);
    // δ = J y + c with y = (P, S, Q, φ)
    let jrow = |r: usize, col: usize| -> f64 {
        match col {
            c if c < p => -ops.w[(r, 2 * c)],
            c if c < 2 * p => ops.w[(r, 2 * (c - p) + 1)],
            c if c < 3 * p => ops.c[(r, c - 2 * p)],
            c => ops.a[(r, c - 3 * p)],
        }
    };
    // start from the previous status; at the first increment from the pairs whose
    // gap under the external load alone is closed (a body held only by its
    // contacts has no solvable system with every pair open)
    let mut closed: Vec<bool> = (0..p)
        .map(|i| match st.prev {
            Some(s) => s[i] != Status::Open,
            None => st.pairs[i].gap0 - st.lt.c[2 * i] <= 0.0,
        })
        .collect();
    let mut stick: Vec<bool> = (0..p).map(|i| st.prev.is_none_or(|s| s[i] != Status::Slip)).collect();
    let mut sign: Vec<f64> = (0..p).map(|i| if st.s_prev[i] > 0.0 { 1.0 } else { -1.0 }).collect();
    let mut seen = HashSet::new();
    for it in 1..=st.max_iter {
        let mut a = DMatrix::<f64>::zeros(n, n);
        let mut b = DVector::<f64>::zeros(n);
        for i in 0..p {
            let (ci, cn, ct) = (i, 2 * i, 2 * i + 1);
            a[(ci, i)] = 1.0;
            if closed[i] {
                for col in 0..n {
                    a[(ci, col)] -= kn * jrow(cn, col);
                }
                b[ci] = kn * (st.lt.c[cn] - st.pairs[i].gap0);
            }
            let rs = p + i;
            a[(rs, p + i)] = 1.0;
            if closed[i] && st.friction[i] {
                if stick[i] {
                    for col in 0..n {
                        a[(rs, col)] += kt * jrow(ct, col);
                    }
                    b[rs] = st.s_prev[i] - kt * (st.lt.c[ct] - st.dt_prev[i]);
                } else {
                    a[(rs, i)] -= st.mu * sign[i];
                }
            }
            let rq = 2 * p + i;
            a[(rq, 2 * p + i)] = 1.0;
            if closed[i] && ops.thermal[i] {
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
        let y = a.clone().lu().solve(&b).ok_or_else(|| Error::NewtonDivergence {
            increment: st.increment,
            iterations: it,
            detail: "singular penalty system (a free rigid mode with no closed pair?)".into(),
        })?;
        let delta: Vec<f64> = (0..2 * p).map(|r| st.lt.c[r] + (0..n).map(|col| jrow(r, col) * y[col]).sum::<f64>()).collect();
        let gap: Vec<f64> = (0..p).map(|i| st.pairs[i].gap0 - delta[2 * i]).collect();
        let new_closed: Vec<bool> = gap.iter().map(|g| *g < 0.0).collect();
        let mut new_stick = stick.clone();
        let mut new_sign = sign.clone();
        for i in 0..p {
            if new_closed[i] && st.friction[i] {
                let trial = st.s_prev[i] - kt * (delta[2 * i + 1] - st.dt_prev[i]);
                let pi = kn * (-gap[i]);
                new_stick[i] = trial.abs() <= st.mu * pi;
                // a slipping pair whose trial force reverses returns to stick first
                // (flipping straight to the opposite slip makes the active set oscillate)
                if closed[i] && !stick[i] && !new_stick[i] && trial.signum() != sign[i] {
                    new_stick[i] = true;
                }
                if !new_stick[i] {
                    new_sign[i] = trial.signum();
                }
            }
        }
        let same = new_closed == closed
            && (0..p).all(|i| !closed[i] || !st.friction[i] || (new_stick[i] == stick[i] && (stick[i] || new_sign[i] == sign[i])));
        if same {
            let res = (&a * &y - &b).amax() / b.amax().max(1e-300);
            let pv: Vec<f64> = (0..p).map(|i| y[i]).collect();
            let s: Vec<f64> = (0..p).map(|i| y[p + i]).collect();
            let q: Vec<f64> = (0..p).map(|i| y[2 * p + i]).collect();
            let phi: Vec<f64> = (0..nm).map(|m| y[3 * p + m]).collect();
            let slip: Vec<f64> = (0..p).map(|i| delta[2 * i + 1] - st.dt_prev[i]).collect();
            let dscale = delta.iter().fold(1e-300f64, |a, d| a.max(d.abs()));
            let status: Vec<Status> =
                (0..p).map(|i| Status::classify(closed[i], st.friction[i].then_some(!stick[i]), slip[i], st.mu, dscale)).collect();
            let penetration = gap.iter().fold(0.0f64, |a, g| a.max(-g));
            let elastic_slip = (0..p).filter(|&i| status[i] == Status::Stick && st.friction[i]).fold(0.0f64, |a, i| a.max(slip[i].abs()));
            if let Some(tol) = opt.penetration_tol {
                if penetration > tol {
                    let pair = (0..p).max_by(|&i, &j| (-gap[i]).total_cmp(&-gap[j])).unwrap_or(0);
                    return Err(Error::Penetration { increment: st.increment, pair, penetration, tolerance: tol });
                }
            }
            let heat_reversed = (0..p).filter(|&i| closed[i] && ops.thermal[i] && q[i] < 0.0).collect();
            return Ok(ContactState {
                normal_force: pv,
                tangential_force: s,
                heat_flow: q,
                phi,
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
                },
            });
        }
        let key: Vec<u8> =
            (0..p).map(|i| u8::from(new_closed[i]) | (u8::from(new_stick[i]) << 1) | (u8::from(new_sign[i] > 0.0) << 2)).collect();
        if !seen.insert(key) {
            return Err(Error::NewtonDivergence { increment: st.increment, iterations: it, detail: "the active set oscillates".into() });
        }
        closed = new_closed;
        stick = new_stick;
        sign = new_sign;
    }
    Err(Error::NewtonDivergence { increment: st.increment, iterations: st.max_iter, detail: "iteration limit".into() })
}
