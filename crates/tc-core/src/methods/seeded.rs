//! The exact active-set method started from the penalty method's statuses.
//!
//! The penalty method (regularised, [`super::penalty`]) is robust where the
//! pivoting methods are not — it needs no copositivity and no pairing — but
//! its answer is approximate: it penetrates by P/k_n and slips elastically.
//! Its statuses, though, are usually those of an exact state. Started from
//! them, the active-set method ([`super::active_set`]) solves the exact
//! equations of those sets and corrects the few statuses the regularisation
//! got wrong; what it returns is exact and is verified like every answer. The
//! fallback chain uses it after the exact methods, before cutbacks, for
//! perfect and constant thermal laws (the penalty method supports no other).

use super::active_set::{ActiveSet, Sets};
use super::penalty::{Penalty, PenaltyOptions};
use super::{ContactMethod, Formulation, Step};
use crate::contact::ContactState;
use crate::error::Result;

pub struct PenaltySeeded<'f> {
    penalty: Penalty<'f>,
    exact: ActiveSet<'f>,
}

impl<'f> PenaltySeeded<'f> {
    pub fn new(form: &'f Formulation<'f>, penalty: &PenaltyOptions, max_iter: usize) -> Self {
        // a seed's penetration is no error: only its statuses are used
        let penalty = PenaltyOptions { penetration_tol: None, ..penalty.clone() };
        PenaltySeeded { penalty: Penalty::new(form, &penalty, max_iter), exact: ActiveSet::new(form, max_iter) }
    }
}

impl ContactMethod for PenaltySeeded<'_> {
    fn solve(&mut self, step: &Step<'_>) -> Result<ContactState> {
        let guess = self.penalty.solve(step)?;
        self.exact.solve_from(step, Sets::of(&guess))
    }
}
