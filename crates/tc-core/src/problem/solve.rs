//! The load loop: increments k = 1..N at λ = k/N for one friction coefficient.
//!
//! Every load is `constant + ramped·λ`, so the contact-node values ū, θ̄ of a
//! solve with the external loads alone (eq 35) are affine in λ: two solves per
//! body serve every increment. Per increment: the load terms and r (eq 61),
//! the equilibrium check of free rigid modes and the method's contact state;
//! the recovery of all increments follows the loop (`recovery.rs`: one
//! multi-right-hand-side solve per body and field instead of one per increment).

use std::time::Instant;

use super::options::{Method, SolveOptions};
use super::recovery::Solved;
use super::{Problem, Solution};
use crate::body::{Case, Fields};
use crate::contact::{lcp_rhs, load_terms, ContactState, Formulation};
use crate::error::{Error, Result};
use crate::memory::Budget;
use crate::methods::lemke::Lemke;
use crate::methods::penalty::Penalty;
use crate::methods::staggered::Staggered;
use crate::methods::{ContactMethod, Step};

/// Contact-node values of each body at two load factors, interpolated in between.
struct AffineLoads {
    u: [Vec<Vec<f64>>; 2],
    t: [Vec<Vec<f64>>; 2],
}

impl AffineLoads {
    fn at(a: &[Vec<f64>], b: &[Vec<f64>], lam: f64) -> Vec<Vec<f64>> {
        a.iter().zip(b).map(|(x, y)| x.iter().zip(y).map(|(p, q)| p + lam * (q - p)).collect()).collect()
    }
    /// (ū, θ̄) at λ.
    fn values(&self, lam: f64) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        (Self::at(&self.u[0], &self.u[1], lam), Self::at(&self.t[0], &self.t[1], lam))
    }
}

impl Problem {
    /// Solves increments 1..=n at λ = k/n.
    pub fn solve(&self, mu: f64, n: usize, opt: &SolveOptions) -> Result<Solution> {
        self.solve_observed(mu, n, opt, &mut |_, _, _| {})
    }

    /// [`Problem::solve`], showing `observe(k, formulation, r)` each
    /// increment's LCP before it is solved (to store test problems, say).
    pub fn solve_observed(
        &self,
        mu: f64,
        n: usize,
        opt: &SolveOptions,
        observe: &mut dyn FnMut(usize, &Formulation<'_>, &[f64]),
    ) -> Result<Solution> {
        if !(mu >= 0.0) || !mu.is_finite() {
            return Err(Error::Input { what: format!("friction coefficient mu = {mu} must be finite and >= 0") });
        }
        if n == 0 {
            return Err(Error::Input { what: "the number of increments must be >= 1".into() });
        }
        opt.validate()?;
        // every increment keeps its fields; recovery adds their loads and right-hand sides
        let nodes: usize = self.bodies.iter().map(|b| b.n_nodes()).sum();
        let per_increment = 8.0 * (6 * nodes + 12 * self.pairs.len()) as f64;
        let mut budget = Budget::new(self.memory_limit_mb);
        budget.hold(self.held_bytes);
        budget.check(n as f64 * per_increment, || format!("the results of {n} increments"))?;
        let mut timings = self.setup_timings.clone();
        let t0 = Instant::now();
        let form = Formulation::new(&self.pairs, &self.ops, mu, self.modes.len());
        let mut method: Box<dyn ContactMethod + '_> = match opt.method {
            Method::Lemke => Box::new(Lemke::new(&form, &opt.lcp, opt.warm_start, opt.pairing)),
            Method::Staggered => Box::new(Staggered::new(&form, &opt.lcp, opt.warm_start, opt.max_iterations)),
            Method::Penalty => Box::new(Penalty::new(&form, &opt.penalty, opt.max_iterations)),
        };
        timings.lcp_build += t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let affine = self.affine_loads();
        timings.lcp_build += t1.elapsed().as_secs_f64();
        let p = self.pairs.len();
        let mut dt_prev = vec![0.0; p];
        let mut prev: Option<ContactState> = None;
        let mut solved = Vec::with_capacity(n.min(4096)); // n comes from the user: no blind preallocation
        for k in 1..=n {
            let lam = k as f64 / n as f64;
            let t1 = Instant::now();
            let (ubar, tbar) = affine.values(lam);
            let h: Vec<f64> = self.bodies.iter().flat_map(|b| b.mode_loads(lam)).collect();
            let lt = load_terms(&self.pairs, &self.contact, &ubar, &tbar, h, lam);
            let r = lcp_rhs(&form.layout, &self.pairs, &lt, &dt_prev);
            timings.lcp_build += t1.elapsed().as_secs_f64();
            if !self.modes.is_empty() {
                self.check_equilibrium(k, mu, &lt.h)?;
            }
            observe(k, &form, &r);
            let t2 = Instant::now();
            let state = method.solve(&Step { increment: k, lt: &lt, r: &r, dt_prev: &dt_prev, prev: prev.as_ref() })?;
            let lcp_seconds = t2.elapsed().as_secs_f64();
            timings.lcp += lcp_seconds;
            dt_prev.clone_from(&state.delta_t);
            prev = Some(state.clone());
            solved.push(Solved { lam, contact: state, lcp_seconds });
        }
        let t3 = Instant::now();
        let out = self.recover_all(solved);
        timings.recovery += t3.elapsed().as_secs_f64();
        Ok(Solution {
            mu,
            method: opt.method,
            increments: out,
            lcp_size: form.layout.n(),
            friction_rows: form.layout.fric.len(),
            thermal_rows: form.layout.therm.len(),
            timings,
        })
    }

    /// ū, θ̄ at the contact nodes for λ = 0 and 1 (one two-column solve per body).
    fn affine_loads(&self) -> AffineLoads {
        let cases = [Case { lam: 0.0, f_extra: None, q_extra: None }, Case { lam: 1.0, f_extra: None, q_extra: None }];
        let ext: Vec<Vec<Fields>> = self.bodies.iter().map(|b| b.solve_many(&cases)).collect();
        let at = |i: usize| -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
            let u = ext
                .iter()
                .zip(&self.contact.nodes)
                .map(|(f, nodes)| nodes.iter().flat_map(|&v| [f[i].u[2 * v], f[i].u[2 * v + 1]]).collect())
                .collect();
            let t = ext.iter().zip(&self.contact.nodes).map(|(f, nodes)| nodes.iter().map(|&v| f[i].t[v]).collect()).collect();
            (u, t)
        };
        let (u0, t0) = at(0);
        let (u1, t1) = at(1);
        AffineLoads { u: [u0, u1], t: [t0, t1] }
    }
}
