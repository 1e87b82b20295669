//! What to say when no method solved an increment: for a thermal problem
//! with few conducting pairs, every contact status of those pairs is checked.
//! A status C (the closed conducting pairs) fixes the thermal problem — closed
//! pairs Θ = 0 (or Θ = R Q), open ones Q = 0 — whose heat flows load the
//! mechanical LCP; C is consistent when that LCP closes exactly C:
//!
//! ```text
//!   consistent(C)  ⇔  closed(LCP_mech(r + M_mq Q(C))) ∩ thermal = C.
//! ```
//!
//! No consistent C among the 2^h statuses proves that the perfect-contact
//! condition admits no steady state here (Barber's paradox); a consistent one
//! shows that a solution exists which the methods missed. With friction the
//! mechanical LCP is not copositive and a status whose LCP ends on a ray
//! leaves the question open ("unproven").

use super::Problem;
use crate::contact::Formulation;
use crate::methods::mechanical::MechanicalLcp;

/// Statuses are enumerated for at most this many conducting pairs (2^12 mechanical LCPs).
pub const MAX_ENUMERATED: usize = 12;

impl Problem {
    /// A sentence on whether a consistent contact status exists at this increment.
    pub(super) fn diagnose(&self, k: usize, form: &Formulation<'_>, r: &[f64]) -> Option<String> {
        let lay = &form.layout;
        let h = lay.therm.len();
        if h == 0 {
            return Some(if lay.fric.is_empty() {
                "unproven: no method solved this frictionless, non-thermal increment".into()
            } else {
                "unproven: with friction the LCP is not copositive, so a ray does not prove that no solution exists".into()
            });
        }
        if h > MAX_ENUMERATED {
            return Some(format!("unproven: {h} conducting pairs are too many to check every contact status (at most {MAX_ENUMERATED})"));
        }
        let mut mech = MechanicalLcp::new(form, &crate::lcp::LcpOptions::default());
        let m = &form.m;
        let mut inconclusive = 0usize;
        let mut found: Option<Vec<usize>> = None;
        for mask in 0u32..(1u32 << h) {
            let closed: Vec<bool> = (0..h).map(|j| mask & (1 << j) != 0).collect();
            // thermal rows with the status fixed: closed Θ − R Q = 0, open Q = 0
            let c: Vec<usize> = (0..h).filter(|&j| closed[j]).collect();
            let mut q = vec![0.0; h];
            if !c.is_empty() {
                let a = nalgebra::DMatrix::from_fn(c.len(), c.len(), |i, j| m[(lay.q(c[i]), lay.q(c[j]))]);
                let b = nalgebra::DVector::from_fn(c.len(), |i, _| -r[lay.q(c[i])]);
                let Some(x) = a.lu().solve(&b) else {
                    inconclusive += 1;
                    continue;
                };
                for (i, &j) in c.iter().enumerate() {
                    q[j] = x[i];
                }
            }
            mech.forget_basis();
            let Ok(sol) = mech.solve(k, r, &q) else {
                inconclusive += 1;
                continue;
            };
            if (0..h).all(|j| sol.basis[lay.therm[j]] == closed[j]) {
                found = Some(c.iter().map(|&j| lay.therm[j]).collect());
                break;
            }
        }
        Some(match (found, inconclusive) {
            (Some(pairs), _) => format!(
                "a consistent contact status exists (closed conducting pairs: {pairs:?}), which the methods missed: \
                 try more increments or another method"
            ),
            (None, 0) => format!(
                "proven: none of the 2^{h} contact statuses of the {h} conducting pairs is consistent with its own \
                 thermal field — with perfect thermal contact no steady state exists here (Barber's paradox); \
                 a conductance that vanishes with the pressure restores one (docs/stability.md)"
            ),
            (None, n) => format!(
                "unproven: no consistent contact status among the 2^{h} statuses of the {h} conducting pairs, \
                 but {n} of them could not be decided (their mechanical LCP failed)"
            ),
        })
    }
}
