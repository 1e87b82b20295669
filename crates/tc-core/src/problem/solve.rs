//! The load loop: the increments of a load [`History`] for one friction
//! coefficient.
//!
//! Every load is a sum over amplitude channels (`crate::load`), so the
//! contact-node values ū, θ̄ of a solve with the external loads alone (eq 35)
//! are affine in the amplitudes: one multi-right-hand-side solve per body (a
//! column per channel) serves every increment. Per increment: the load terms
//! and r (eq 61), the equilibrium check of free rigid modes, the method's
//! contact state, and its recovery (`robust.rs`: each attempt's state is
//! verified on its recovered fields before it is accepted).

use std::time::Instant;

use super::options::SolveOptions;
use super::robust::{carry_start, Chain};
use super::{Problem, Solution};
use crate::body::{Case, Fields};
use crate::contact::{lcp_rhs, load_terms, Formulation};
use crate::error::{Error, Result};
use crate::load::History;
use crate::memory::Budget;

/// Contact-node values of each body: the response `base` to the constant
/// channel, and per further channel c the change `per_channel[c−1]` that a
/// unit amplitude adds: ū = base + Σ_c a_c·Δ_c.
pub(super) struct AffineLoads {
    base: (Vec<Vec<f64>>, Vec<Vec<f64>>),
    per_channel: Vec<(Vec<Vec<f64>>, Vec<Vec<f64>>)>,
}

impl AffineLoads {
    /// (ū, θ̄) for the channel amplitudes `amps`.
    pub(super) fn values(&self, amps: &[f64]) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        let (mut u, mut t) = self.base.clone();
        for ((du, dt), &a) in self.per_channel.iter().zip(&amps[1..]) {
            if a == 0.0 {
                continue;
            }
            for (x, d) in u.iter_mut().zip(du).chain(t.iter_mut().zip(dt)) {
                x.iter_mut().zip(d).for_each(|(p, q)| *p += a * q);
            }
        }
        (u, t)
    }
}

impl Problem {
    /// Solves increments 1..=n at λ = k/n (one step, every load on its ramp or constant).
    pub fn solve(&self, mu: f64, n: usize, opt: &SolveOptions) -> Result<Solution> {
        if n == 0 {
            return Err(Error::Input { what: "the number of increments must be >= 1".into() });
        }
        // checked before the history of n points is built
        self.check_result_memory(n)?;
        self.solve_history(mu, &History::ramp(n), opt)
    }

    /// Solves the increments of a load history.
    pub fn solve_history(&self, mu: f64, history: &History, opt: &SolveOptions) -> Result<Solution> {
        self.solve_inner(mu, history, opt, false, &mut |_, _, _| {}, &mut |_, _| true)
    }

    /// [`Problem::solve_history`], telling `on_increment(k, increment)` after
    /// each increment; when it returns false the solve stops with
    /// [`Error::Stopped`] (a user's interrupt, say).
    pub fn solve_reporting(
        &self,
        mu: f64,
        history: &History,
        opt: &SolveOptions,
        on_increment: &mut dyn FnMut(usize, &super::Increment) -> bool,
    ) -> Result<Solution> {
        self.solve_inner(mu, history, opt, false, &mut |_, _, _| {}, on_increment)
    }

    /// [`Problem::solve_history`], showing `observe(k, formulation, r)` each
    /// increment's LCP before it is solved (to store test problems, say).
    pub fn solve_observed(
        &self,
        mu: f64,
        history: &History,
        opt: &SolveOptions,
        observe: &mut dyn FnMut(usize, &Formulation<'_>, &[f64]),
    ) -> Result<Solution> {
        self.solve_inner(mu, history, opt, true, observe, &mut |_, _| true)
    }

    fn solve_inner(
        &self,
        mu: f64,
        history: &History,
        opt: &SolveOptions,
        observing: bool,
        observe: &mut dyn FnMut(usize, &Formulation<'_>, &[f64]),
        on_increment: &mut dyn FnMut(usize, &super::Increment) -> bool,
    ) -> Result<Solution> {
        if !(mu >= 0.0) || !mu.is_finite() {
            return Err(Error::Input { what: format!("friction coefficient mu = {mu} must be finite and >= 0") });
        }
        history.check().map_err(|what| Error::Input { what })?;
        let needed = self.max_channel() + 1;
        if history.channels() < needed {
            return Err(Error::Input {
                what: format!("the loads use {needed} amplitude channels but the history gives {}", history.channels()),
            });
        }
        opt.validate()?;
        let n = history.len();
        self.check_result_memory(n)?;
        let mut timings = self.setup_timings.clone();
        let t0 = Instant::now();
        let form = Formulation::new(&self.pairs, &self.ops, &self.areas, mu, self.modes.len());
        let mut budget = Budget::new(self.memory_limit_mb);
        budget.hold(self.held_bytes);
        let mut chain = Chain::new(&form, opt, &budget)?;
        timings.lcp_build += t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let affine = self.affine_loads(history.channels());
        timings.lcp_build += t1.elapsed().as_secs_f64();
        let p = self.pairs.len();
        let mut friction = vec![false; p];
        form.layout.fric.iter().for_each(|&i| friction[i] = true);
        let mut carry = carry_start(p, history.initial_amps());
        let mut out = Vec::with_capacity(n.min(4096)); // n comes from the user: no blind preallocation
        for (k, at) in (1..=n).zip(&history.points) {
            if observing {
                let (ubar, tbar) = affine.values(&at.amps);
                let h: Vec<f64> = self.bodies.iter().flat_map(|b| b.mode_loads(&at.amps)).collect();
                let mut lt = load_terms(&self.pairs, &self.contact, &self.positions, &ubar, &tbar, h, &at.amps);
                lt.heat_in = self.heat_inputs(&at.amps);
                observe(k, &form, &lcp_rhs(&form.layout, &lt, &carry.dt_prev));
            }
            let t2 = Instant::now();
            let mut inc = self.solve_increment(k, &form, &affine, &mut chain, at, &mut carry, &friction, opt)?;
            let seconds = t2.elapsed().as_secs_f64();
            timings.lcp += inc.lcp_seconds;
            timings.recovery += (seconds - inc.lcp_seconds).max(0.0);
            inc.lcp_seconds = inc.lcp_seconds.min(seconds);
            if !on_increment(k, &inc) {
                return Err(Error::Stopped { increment: k });
            }
            out.push(inc);
        }
        Ok(Solution {
            mu,
            history: history.clone(),
            method: opt.method,
            increments: out,
            lcp_size: form.layout.n(),
            friction_rows: form.layout.fric.len(),
            thermal_rows: form.layout.therm.len(),
            timings,
        })
    }

    /// Every increment keeps its fields: the results of `n` increments, on
    /// top of what the set-up holds (`memory::Budget`), are bounded by the
    /// memory limit before anything is run.
    pub fn check_result_memory(&self, n: usize) -> Result<()> {
        let nodes: usize = self.bodies.iter().map(|b| b.n_nodes()).sum();
        let per_increment = 8.0 * (3 * nodes + 12 * self.pairs.len()) as f64;
        let mut budget = Budget::new(self.memory_limit_mb);
        budget.hold(self.held_bytes);
        budget.check(n as f64 * per_increment, || format!("the results of {n} increments"))
    }

    /// The total external heat input (W/mm) of each thermal-mode body at the
    /// amplitudes `amps`: the load of its heat balance.
    pub fn heat_inputs(&self, amps: &[f64]) -> Vec<f64> {
        self.ops.thermal_modes.iter().map(|&k| self.bodies[k].loads(amps).1.iter().sum()).collect()
    }

    /// Highest amplitude channel of any load of the problem.
    pub fn max_channel(&self) -> usize {
        let b = self.bodies.iter().map(|b| b.max_channel()).max().unwrap_or(0);
        b.max(self.pairs.iter().map(|q| q.max_channel()).max().unwrap_or(0))
    }

    /// ū, θ̄ at the contact nodes: for the constant channel alone, and the
    /// change each further channel's unit amplitude adds (channels above the
    /// highest one the bodies' loads use need no solve). The amplitude vectors
    /// (1, 0, …) and (1, …, 1 at c, …) of every used channel c are the columns
    /// of one multi-right-hand-side solve per body.
    fn affine_loads(&self, channels: usize) -> AffineLoads {
        let used = self.bodies.iter().map(|b| b.max_channel()).max().unwrap_or(0).min(channels - 1);
        let amps: Vec<Vec<f64>> = (0..=used)
            .map(|c| {
                let mut a = vec![0.0; channels];
                a[0] = 1.0;
                a[c] = 1.0;
                a
            })
            .collect();
        let cases: Vec<Case<'_>> = amps.iter().map(|a| Case { amps: a, f_extra: None, q_extra: None }).collect();
        let ext: Vec<Vec<Fields>> = self.bodies.iter().map(|b| b.solve_many(&cases)).collect();
        let contact_values = |c: usize| -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
            let u = ext
                .iter()
                .zip(&self.contact.nodes)
                .map(|(f, nodes)| nodes.iter().flat_map(|&v| [f[c].u[2 * v], f[c].u[2 * v + 1]]).collect())
                .collect();
            let t = ext.iter().zip(&self.contact.nodes).map(|(f, nodes)| nodes.iter().map(|&v| f[c].t[v]).collect()).collect();
            (u, t)
        };
        let base = contact_values(0);
        let per_channel = (1..channels)
            .map(|c| {
                if c > used {
                    let zero = |v: &Vec<Vec<f64>>| v.iter().map(|x| vec![0.0; x.len()]).collect::<Vec<_>>();
                    return (zero(&base.0), zero(&base.1));
                }
                let (u, t) = contact_values(c);
                let diff = |a: Vec<Vec<f64>>, b: &Vec<Vec<f64>>| -> Vec<Vec<f64>> {
                    a.into_iter().zip(b).map(|(x, y)| x.iter().zip(y).map(|(p, q)| p - q).collect()).collect()
                };
                (diff(u, &base.0), diff(t, &base.1))
            })
            .collect();
        AffineLoads { base, per_channel }
    }
}
