//! The a-priori equilibrium check of bodies with free rigid modes (eq 1):
//! the external load on the modes, −h, must lie in the cone of loads the
//! contact can carry,
//!
//! ```text
//!   −h ∈ { Aᵀ(−P, S) : P ≥ 0, |S| ≤ μP },
//! ```
//!
//! decided as the non-negative least-squares LCP min ½‖G c + h‖², c ≥ 0, by
//! the same solver. A load beyond the friction capacity is reported as
//! [`Error::NoEquilibrium`] naming the body, increment and pairs.

use std::collections::{BTreeSet, HashSet};

use faer::Mat;

use super::Problem;
use crate::error::{Error, Result};
use crate::lcp::{self, Lcp, LcpOptions};

impl Problem {
    /// Necessary condition for equilibrium of the free rigid modes (eq 1):
    /// −h must lie in the cone of contact loads with |S| ≤ μP, P ≥ 0. Solved as
    /// the non-negative least-squares LCP min ½‖G c + h‖², c ≥ 0.
    pub(super) fn check_equilibrium(&self, k: usize, mu: f64, h: &[f64]) -> Result<()> {
        let nm = self.modes.len();
        let p = self.pairs.len();
        let mut cols: Vec<(usize, Vec<f64>)> = Vec::new();
        for i in 0..p {
            for sgn in [-1.0, 1.0] {
                let g: Vec<f64> = (0..nm).map(|m| -self.ops.a[(2 * i, m)] + sgn * mu * self.ops.a[(2 * i + 1, m)]).collect();
                if g.iter().any(|v| *v != 0.0) {
                    cols.push((i, g));
                }
                if mu == 0.0 {
                    break;
                }
            }
        }
        let hn = h.iter().map(|v| v * v).sum::<f64>().sqrt();
        if hn == 0.0 {
            return Ok(());
        }
        let nc = cols.len();
        let fail = |detail: String| {
            let mut bodies: Vec<usize> = self.modes.iter().map(|m| m.0).collect();
            bodies.dedup();
            Error::NoEquilibrium {
                increment: k,
                body: bodies.iter().map(|&b| self.bodies[b].name().to_string()).collect::<Vec<_>>().join(", "),
                pairs: cols.iter().map(|c| c.0).collect::<HashSet<_>>().into_iter().collect::<BTreeSet<_>>().into_iter().collect(),
                detail,
            }
        };
        if nc == 0 {
            return Err(fail(format!("an external load {hn:.4e} acts on free rigid-body modes that no contact pair can resist")));
        }
        let gm = Mat::<f64>::from_fn(nc, nc, |a, b| {
            (0..nm).map(|m| cols[a].1[m] * cols[b].1[m]).sum::<f64>() + if a == b { 1e-14 } else { 0.0 }
        });
        let gr: Vec<f64> = (0..nc).map(|a| (0..nm).map(|m| cols[a].1[m] * h[m] / hn).sum()).collect();
        let Ok(sol) = lcp::solve(&Lcp { m: &gm, r: &gr, groups: &[] }, None, &LcpOptions { verify_tol: 1e-7, ..Default::default() }) else {
            return Ok(()); // inconclusive; the main LCP decides
        };
        let res: f64 = (0..nm).map(|m| (h[m] / hn + (0..nc).map(|a| cols[a].1[m] * sol.w[a]).sum::<f64>()).powi(2)).sum::<f64>().sqrt();
        if res > 1e-6 {
            return Err(fail(format!(
                "the applied load on the free rigid-body modes exceeds what the contact can carry with mu = {mu} (unbalanced fraction {res:.3e})"
            )));
        }
        Ok(())
    }
}
