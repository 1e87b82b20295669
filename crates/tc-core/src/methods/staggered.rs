//! The staggered ("zigzag") method cited in the paper's introduction: with the
//! contact status fixed, the thermal problem is linear (closed pairs Θ = 0,
//! open pairs Q = 0); its heat flows load the mechanical LCP (the rows of
//! eq 60 without the thermal block), whose solution gives a new status; repeat
//! until the status repeats. A status seen before that is not the current one
//! is a cycle: reported as [`Error::StatusOscillation`], never as an answer.

use std::collections::HashSet;

use super::mechanical::MechanicalLcp;
use super::{ContactMethod, Formulation, Step};
use crate::contact::{ContactState, Status};
use crate::error::{Error, Result};
use crate::lcp::{LcpOptions, LcpSolution};

/// The staggered iteration over the mechanical LCP, set up once per solve.
pub struct Staggered<'f> {
    form: &'f Formulation<'f>,
    mech: MechanicalLcp<'f>,
    warm_start: bool,
    max_iter: usize,
}

impl<'f> Staggered<'f> {
    pub fn new(form: &'f Formulation<'f>, options: &LcpOptions, warm_start: bool, max_iter: usize) -> Self {
        Staggered { form, mech: MechanicalLcp::new(form, options), warm_start, max_iter }
    }
}

impl ContactMethod for Staggered<'_> {
    fn solve(&mut self, step: &Step<'_>) -> Result<ContactState> {
        let p = self.form.pairs.len();
        let closed = step.prev.map_or(vec![false; p], |s| s.status.iter().map(|x| *x != Status::Open).collect());
        if !self.warm_start {
            self.mech.forget_basis();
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
        let h = lay.therm.len();
        let mut seen: HashSet<Vec<bool>> = HashSet::new();
        let mut pivots = 0;
        for it in 1..=self.max_iter {
            // thermal solve with the status fixed: closed rows Θ − RQ = 0, open Q = 0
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
            let sol = self.mech.solve(increment, r, &q)?;
            pivots += sol.pivots;
            let new: Vec<bool> = (0..lay.p).map(|i| sol.basis[i]).collect();
            if lay.therm.iter().all(|&i| new[i] == closed[i]) {
                let conducting: Vec<bool> = lay.therm.iter().map(|&i| closed[i]).collect();
                return Ok((self.mech.full_solution(r, &sol, &q, &conducting, pivots, true), it));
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
