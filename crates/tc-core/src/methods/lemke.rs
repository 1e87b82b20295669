//! The paper's method: the paired LCP of eqs 55–62 solved by the modified
//! Lemke algorithm ([`crate::lcp`]), warm-started from the previous
//! increment's basis and inverse.

use super::{ContactMethod, Formulation, Step};
use crate::contact::ContactState;
use crate::error::{Error, Result};
use crate::lcp::{self, BasisFactor, LcpFailure, LcpOptions, Var};

/// The paired LCP, set up once per friction coefficient.
pub struct Lemke<'f> {
    form: &'f Formulation<'f>,
    /// Set up once; a failure is reported at the first increment.
    setup: std::result::Result<lcp::Setup<'f>, LcpFailure>,
    options: LcpOptions,
    warm_start: bool,
    basis: Option<BasisFactor>,
}

impl<'f> Lemke<'f> {
    /// `pairing`: impose the pairing (P with Q, D_n with Θ); off only to show
    /// what goes wrong without it.
    pub fn new(form: &'f Formulation<'f>, options: &LcpOptions, warm_start: bool, pairing: bool) -> Self {
        let groups = if pairing { form.layout.groups() } else { Vec::new() };
        Lemke { form, setup: lcp::Setup::new(form.m(), &groups), options: options.clone(), warm_start, basis: None }
    }
}

impl ContactMethod for Lemke<'_> {
    fn solve(&mut self, step: &Step<'_>) -> Result<ContactState> {
        // a free level c in the Θ rows would make them depend on a column that
        // is no follower: the paired LCP (lcp/) cannot hold it
        if let Some(e) = super::thermal_mode_unsupported(self.form, step.increment, "paired LCP (lemke)") {
            return Err(e);
        }
        let setup = self.setup.as_ref().map_err(|f| lcp_error(self.form, step.increment, f.clone()))?;
        let start = match (&self.basis, self.warm_start) {
            (Some(f), true) => lcp::Start::Factor(f),
            _ => lcp::Start::Cold,
        };
        let mut sol = setup.solve(step.r, start, &self.options).map_err(|f| lcp_error(self.form, step.increment, f))?;
        self.basis = sol.factor.take();
        Ok(self.form.state(&sol, step.lt, step.dt_prev))
    }
}

/// An LCP failure at an increment, with the pairs it involves.
pub fn lcp_error(form: &Formulation<'_>, increment: usize, failure: LcpFailure) -> Error {
    let lay = &form.layout;
    let pairs = match &failure {
        LcpFailure::RayTermination { entering: Var::W(i) | Var::Z(i), .. } => lay.pair_of(*i).into_iter().collect(),
        LcpFailure::SingularSwap { group, .. } => lay.therm.get(*group).copied().into_iter().collect(),
        _ => Vec::new(),
    };
    Error::Lcp { increment, failure, pairs }
}
