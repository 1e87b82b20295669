//! The mechanical part of the paired LCP (the rows and columns of eq 60
//! without the thermal block), solved for given heat flows Q:
//!
//! ```text
//!   z_m = M_mm w_m + (r_m + M_mq Q),
//! ```
//!
//! set up once per solve and warm-started across calls. The staggered and
//! the conductance iterations alternate it with a linear thermal solve.

use faer::Mat;

use super::lemke::lcp_error;
use super::Formulation;
use crate::error::{Error, Result};
use crate::lcp::{self, BasisFactor, LcpFailure, LcpOptions, LcpSolution};

pub struct MechanicalLcp<'f> {
    form: &'f Formulation<'f>,
    /// Size of the mechanical block.
    pub n_mech: usize,
    setup: std::result::Result<lcp::Setup<'static>, LcpFailure>,
    options: LcpOptions,
    /// The basis, carried between calls.
    basis: Option<BasisFactor>,
}

impl<'f> MechanicalLcp<'f> {
    pub fn new(form: &'f Formulation<'f>, options: &LcpOptions) -> Self {
        let lay = &form.layout;
        let n_mech = lay.n() - lay.therm.len();
        let setup = lcp::Setup::owned(Mat::from_fn(n_mech, n_mech, |i, j| form.m()[(i, j)]), &[]);
        MechanicalLcp { form, n_mech, setup, options: options.clone(), basis: None }
    }

    /// Forgets the carried basis (the next solve starts cold).
    pub fn forget_basis(&mut self) {
        self.basis = None;
    }

    /// The mechanical LCP of `r` (full layout) loaded by the heat flows `q`
    /// (one per thermal row).
    pub fn solve(&mut self, increment: usize, r: &[f64], q: &[f64]) -> Result<LcpSolution> {
        let (m, lay) = (self.form.m(), &self.form.layout);
        let setup = self.setup.as_ref().map_err(|f| lcp_error(self.form, increment, f.clone()))?;
        let mut rm = r[..self.n_mech].to_vec();
        for (j, &qj) in q.iter().enumerate() {
            if qj != 0.0 {
                for (i, v) in rm.iter_mut().enumerate() {
                    *v += m[(i, lay.q(j))] * qj;
                }
            }
        }
        let start = self.basis.as_ref().map_or(lcp::Start::Cold, lcp::Start::Factor);
        let mut sol = setup.solve(&rm, start, &self.options).map_err(|failure| Error::Lcp { increment, failure, pairs: Vec::new() })?;
        self.basis = sol.factor.take();
        Ok(sol)
    }

    /// The solution in the full layout: the mechanical one, the heat flows `q`
    /// in the thermal w entries, the thermal rows' z recomputed (Θ, or Θ − RQ),
    /// `conducting[j]`: thermal row j's Q counted as basic. The residual is that
    /// of the full paired LCP (Q and Θ free in sign) when `paired` (the thermal
    /// rows obey the pairing), else the mechanical LCP's (the caller checks its
    /// own thermal law).
    pub fn full_solution(&self, r: &[f64], mech: &LcpSolution, q: &[f64], conducting: &[bool], pivots: usize, paired: bool) -> LcpSolution {
        let (m, lay) = (self.form.m(), &self.form.layout);
        let nm = self.n_mech;
        let mut w = vec![0.0; lay.n()];
        w[..nm].copy_from_slice(&mech.w);
        for (j, &qj) in q.iter().enumerate() {
            w[lay.q(j)] = qj;
        }
        // Q and Θ are free in sign (heat either way): the thermal rows are followers
        let mut followers = vec![false; lay.n()];
        (0..q.len()).for_each(|j| followers[lay.q(j)] = true);
        let (residual, z, _) = lcp::verify(m, r, &w, &followers);
        let mut basis = vec![false; lay.n()];
        basis[..nm].copy_from_slice(&mech.basis);
        for (j, &c) in conducting.iter().enumerate() {
            basis[lay.q(j)] = c;
        }
        let heat_reversed = (0..q.len()).filter(|&j| q[j] < 0.0).map(|j| lay.q(j)).collect();
        LcpSolution {
            w,
            z,
            basis,
            pivots,
            restarts: 0,
            start: mech.start,
            residual: if paired { residual } else { mech.residual },
            follower_violations: heat_reversed,
            factor: None,
        }
    }
}
