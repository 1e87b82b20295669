//! The staggered ("zigzag") method cited in the paper's introduction: with the
//! contact status fixed, the thermal problem is linear (closed pairs Θ = 0,
//! open pairs Q = 0); its heat flows load the mechanical LCP (the rows of
//! eq 60 without the thermal block), whose solution gives a new status; repeat
//! until the status repeats. A status seen before that is not the current one
//! is a cycle: reported as [`Error::StatusOscillation`], never as an answer.

use std::collections::HashSet;

use faer::Mat;

use super::lemke::lcp_error;
use super::{ContactMethod, Formulation, Step};
use crate::contact::{ContactState, Status};
use crate::error::{Error, Result};
use crate::lcp::{self, BasisFactor, LcpFailure, LcpOptions, LcpSolution};

/// The mechanical block of M, extracted and set up for the LCP once per solve
/// (every status iteration of every increment reuses it).
pub struct Staggered<'f> {
    form: &'f Formulation<'f>,
    n_mech: usize,
    setup: std::result::Result<lcp::Setup<'static>, LcpFailure>,
    options: LcpOptions,
    warm_start: bool,
    max_iter: usize,
    /// The mechanical LCP's basis, carried between status iterations and increments.
    basis: Option<BasisFactor>,
}

impl<'f> Staggered<'f> {
    pub fn new(form: &'f Formulation<'f>, options: &LcpOptions, warm_start: bool, max_iter: usize) -> Self {
        let lay = &form.layout;
        let n_mech = lay.n() - lay.therm.len();
        let setup = lcp::Setup::owned(Mat::from_fn(n_mech, n_mech, |i, j| form.m[(i, j)]), &[]);
        Staggered { form, n_mech, setup, options: options.clone(), warm_start, max_iter, basis: None }
    }
}

impl ContactMethod for Staggered<'_> {
    fn solve(&mut self, step: &Step<'_>) -> Result<ContactState> {
        let p = self.form.pairs.len();
        let closed = step.prev.map_or(vec![false; p], |s| s.status.iter().map(|x| *x != Status::Open).collect());
        if !self.warm_start {
            self.basis = None;
        }
        let (sol, it) = self.iterate(step.increment, step.r, closed)?;
        let mut st = self.form.state(&sol, step.lt, step.dt_prev);
        st.stats.iterations = it;
        Ok(st)
    }
}

impl Staggered<'_> {
    /// One increment: `closed` is the starting status per pair (the previous
    /// increment's). Returns the solution in the full layout and the number of
    /// status iterations.
    fn iterate(&mut self, increment: usize, r: &[f64], mut closed: Vec<bool>) -> Result<(LcpSolution, usize)> {
        let (m, lay) = (&self.form.m, &self.form.layout);
        let setup = self.setup.as_ref().map_err(|f| lcp_error(self.form, increment, f.clone()))?;
        let nm = self.n_mech;
        let h = lay.therm.len();
        let mut seen: HashSet<Vec<bool>> = HashSet::new();
        let mut pivots = 0;
        for it in 1..=self.max_iter {
            // thermal solve with the status fixed
            let c: Vec<usize> = (0..h).filter(|&j| closed[lay.therm[j]]).collect();
            let mut q = vec![0.0; h];
            if !c.is_empty() {
                let a = nalgebra::DMatrix::from_fn(c.len(), c.len(), |i, j| m[(lay.q(c[i]), lay.q(c[j]))]);
                let b = nalgebra::DVector::from_fn(c.len(), |i, _| -r[lay.q(c[i])]);
                let x = a
                    .lu()
                    .solve(&b)
                    .ok_or_else(|| Error::Verification { increment, detail: "singular thermal block in the staggered method".into() })?;
                for (i, &j) in c.iter().enumerate() {
                    q[j] = x[i];
                }
            }
            // the mechanical LCP loaded by those heat flows
            let mut rm = r[..nm].to_vec();
            for (j, &qj) in q.iter().enumerate() {
                if qj != 0.0 {
                    for (i, v) in rm.iter_mut().enumerate() {
                        *v += m[(i, lay.q(j))] * qj;
                    }
                }
            }
            let start = self.basis.as_ref().map_or(lcp::Start::Cold, lcp::Start::Factor);
            let mut sol = setup.solve(&rm, start, &self.options).map_err(|failure| Error::Lcp { increment, failure, pairs: Vec::new() })?;
            pivots += sol.pivots;
            self.basis = sol.factor.take();
            let new: Vec<bool> = (0..lay.p).map(|i| sol.basis[i]).collect();
            let thermal_same = lay.therm.iter().all(|&i| new[i] == closed[i]);
            if thermal_same {
                let mut w = vec![0.0; lay.n()];
                w[..nm].copy_from_slice(&sol.w);
                for (j, &qj) in q.iter().enumerate() {
                    w[lay.q(j)] = qj;
                }
                let followers = vec![false; lay.n()];
                let (res, z, _) = lcp::verify(m, r, &w, &followers);
                let mut basis = vec![false; lay.n()];
                basis[..nm].copy_from_slice(&sol.basis);
                for &j in &c {
                    basis[lay.q(j)] = true;
                }
                let viol = (0..h)
                    .filter(|&j| (basis[lay.q(j)] && w[lay.q(j)] < 0.0) || (!basis[lay.q(j)] && z[lay.q(j)] < 0.0))
                    .map(|j| lay.q(j))
                    .collect();
                return Ok((
                    LcpSolution {
                        w,
                        z,
                        basis,
                        pivots,
                        restarts: 0,
                        start: sol.start,
                        residual: res,
                        follower_violations: viol,
                        factor: None,
                    },
                    it,
                ));
            }
            let key: Vec<bool> = lay.therm.iter().map(|&i| new[i]).collect();
            if !seen.insert(key) {
                let flips = lay.therm.iter().copied().filter(|&i| new[i] != closed[i]).collect();
                return Err(Error::StatusOscillation { increment, iterations: it, pairs: flips });
            }
            closed = new;
        }
        Err(Error::StatusOscillation { increment, iterations: self.max_iter, pairs: Vec::new() })
    }
}
