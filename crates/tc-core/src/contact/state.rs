//! The contact state of one increment, whatever method produced it: forces,
//! heat flows, gaps, slips and the status of every pair, with one status
//! classifier for all methods.

use faer::Mat;

use super::layout::Layout;
use super::lcp_form::{lcp_matrix, LoadTerms};
use super::operators::Operators;
use super::pair::Pair;
use crate::lcp::{LcpSolution, StartKind};

/// Contact status of a pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Open = 0,
    Stick = 1,
    Slip = 2,
}

impl Status {
    /// The status of a pair: open unless `closed`; a closed pair with a
    /// friction law slips when `sliding` says so; a closed pair without one
    /// (μ = 0, or its tangential motion blocked) sticks when μ > 0 or when its
    /// incremental slip is within `1e-12·scale` of zero.
    pub fn classify(closed: bool, sliding: Option<bool>, slip: f64, mu: f64, scale: f64) -> Status {
        if !closed {
            Status::Open
        } else if let Some(s) = sliding {
            if s {
                Status::Slip
            } else {
                Status::Stick
            }
        } else if mu > 0.0 || slip.abs() <= 1e-12 * scale {
            Status::Stick
        } else {
            Status::Slip
        }
    }
}

/// What a method reports about its own work in one increment.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveStats {
    pub pivots: usize,
    pub restarts: usize,
    pub start: StartKind,
    /// Largest relative residual of the returned state (LCP or Newton system).
    pub residual: f64,
    /// Status iterations (staggered) or Newton iterations (penalty); 1 for Lemke.
    pub iterations: usize,
    /// Largest penetration −D_n (mm); 0 for the complementarity methods.
    pub penetration: f64,
    /// Largest tangential displacement of a sticking pair (mm): the penalty's elastic slip.
    pub elastic_slip: f64,
    /// Relative change of the pairs' conductances in the last outer iteration
    /// (pressure- or gap-dependent thermal laws); 0 otherwise.
    pub thermal_change: f64,
    /// The method whose state was accepted (the chosen one, or a fallback).
    pub method: &'static str,
    /// Sub-increments the increment was solved in (1 without cutback).
    pub sub_increments: usize,
}

/// Contact quantities of one increment.
#[derive(Debug, Clone)]
pub struct ContactState {
    /// P: normal force per pair (N/mm, compressive > 0).
    pub normal_force: Vec<f64>,
    /// S_T: tangential force on body 1 along the pair tangent (N/mm).
    pub tangential_force: Vec<f64>,
    /// Q: heat flowing from body 1 into body 2 (W/mm).
    pub heat_flow: Vec<f64>,
    /// φ: amplitudes of the free rigid modes, in the problem's mode order.
    pub phi: Vec<f64>,
    /// c: the temperature level of each thermal-mode body (°C above its
    /// supported field; the operators' `thermal_modes` order).
    pub thermal_modes: Vec<f64>,
    /// D_n: gap per pair (mm).
    pub gap: Vec<f64>,
    /// D_T: incremental slip of body 1 relative to body 2 along t (mm).
    pub slip: Vec<f64>,
    /// δ_t: total relative tangential displacement, carried to the next increment.
    pub delta_t: Vec<f64>,
    pub status: Vec<Status>,
    /// Pairs whose heat flows from body 2 into body 1 (Q < 0).
    pub heat_reversed: Vec<usize>,
    pub stats: SolveStats,
}

/// The contact problem of one friction coefficient: the pairs, their
/// operators, the LCP layout and M (built once; the increments change r only).
pub struct Formulation<'a> {
    pub pairs: &'a [Pair],
    pub ops: &'a Operators,
    /// Tributary area of each pair (for conductances and lumped pressures).
    pub areas: &'a [f64],
    pub layout: Layout,
    /// The LCP matrix of eqs 55–62, built at its first use: the active-set
    /// and penalty methods never need it (4·p² … 16·p² numbers).
    m: std::cell::OnceCell<Mat<f64>>,
    pub mu: f64,
}

impl<'a> Formulation<'a> {
    pub fn new(pairs: &'a [Pair], ops: &'a Operators, areas: &'a [f64], mu: f64, n_modes: usize) -> Self {
        let layout = Layout::new(ops, mu, n_modes);
        Formulation { pairs, ops, areas, layout, m: std::cell::OnceCell::new(), mu }
    }

    /// The LCP matrix M (n×n, n = `layout.n()`), built on the first call.
    pub fn m(&self) -> &Mat<f64> {
        self.m.get_or_init(|| lcp_matrix(self.ops, &self.layout, self.mu))
    }

    /// True when some pair's thermal law is not linear (pressure- or
    /// gap-dependent): the problem then needs an outer iteration.
    pub fn nonlinear_thermal(&self) -> bool {
        self.layout.therm.iter().any(|&i| !self.pairs[i].thermal.is_linear())
    }

    /// The contact state of an LCP solution in this layout; `dt_prev` is the
    /// previous increment's δ_t.
    pub fn state(&self, sol: &LcpSolution, lt: &LoadTerms, dt_prev: &[f64]) -> ContactState {
        let (ops, lay, mu) = (self.ops, &self.layout, self.mu);
        let p = self.pairs.len();
        let nm = lay.n_modes;
        let f = lay.fric.len();
        let w = &sol.w;
        let pv: Vec<f64> = w[..p].to_vec();
        let mut s = vec![0.0; p];
        let mut q = vec![0.0; p];
        for (j, &i) in lay.fric.iter().enumerate() {
            s[i] = w[lay.tplus(j)] - mu * pv[i];
        }
        for (j, &i) in lay.therm.iter().enumerate() {
            q[i] = w[lay.q(j)];
        }
        let phi: Vec<f64> = (0..nm).map(|m| w[lay.phi(m)] - w[lay.phi(m) + nm]).collect();
        // δ = W F + C Q + A φ + c
        let fvec: Vec<f64> = (0..p).flat_map(|i| [-pv[i], s[i]]).collect();
        let mut delta = lt.c.clone();
        for r in 0..2 * p {
            let mut v = 0.0;
            for c in 0..2 * p {
                v += ops.w[(r, c)] * fvec[c];
            }
            for c in 0..p {
                v += ops.c[(r, c)] * q[c];
            }
            for (m, ph) in phi.iter().enumerate() {
                v += ops.a[(r, m)] * ph;
            }
            delta[r] += v;
        }
        let gap: Vec<f64> = (0..p).map(|i| lt.gap0[i] - delta[2 * i]).collect();
        let mut slip: Vec<f64> = (0..p).map(|i| delta[2 * i + 1] - dt_prev[i]).collect();
        let mut fric_slip = vec![None; p];
        let dmax = delta.iter().fold(1e-300f64, |a, d| a.max(d.abs()));
        for (j, &i) in lay.fric.iter().enumerate() {
            // strictly inside the friction cone (T⁺, T⁻ > 0) complementarity
            // makes D_T⁺ = D_T⁻ = 0: what remains is round-off of a degenerate basis
            let (tp, tm) = (w[lay.tplus(j)], sol.z[p + f + j]);
            let inside = tp > 1e-9 * mu * pv[i] && tm > 1e-9 * mu * pv[i];
            let mut v = sol.z[p + j] - w[lay.sminus(j)];
            if inside || v.abs() <= 1e-12 * dmax {
                v = 0.0;
            }
            slip[i] = v;
            fric_slip[i] = Some(v);
        }
        let dscale = delta.iter().chain(&lt.gap0).fold(0.0f64, |a, v| a.max(v.abs())).max(1e-300);
        let status: Vec<Status> = (0..p)
            .map(|i| Status::classify(sol.basis[i], fric_slip[i].map(|v: f64| v.abs() > 1e-12 * dscale), slip[i], mu, dscale))
            .collect();
        let delta_t = (0..p).map(|i| delta[2 * i + 1]).collect();
        let heat_reversed = sol.follower_violations.iter().filter_map(|&v| lay.pair_of(v)).collect();
        ContactState {
            normal_force: pv,
            tangential_force: s,
            heat_flow: q,
            phi,
            thermal_modes: Vec::new(),
            gap,
            slip,
            delta_t,
            status,
            heat_reversed,
            stats: SolveStats {
                pivots: sol.pivots,
                restarts: sol.restarts,
                start: sol.start,
                residual: sol.residual,
                iterations: 1,
                penetration: 0.0,
                elastic_slip: 0.0,
                thermal_change: 0.0,
                method: "lemke",
                sub_increments: 1,
            },
        }
    }
}
