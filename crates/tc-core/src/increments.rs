//! The load path: a [`Problem`] is set up once (assembly, factorisation,
//! condensation, contact operators), then [`Problem::solve`] runs the load
//! increments k = 1..N at load factor λ = k/N. Each increment builds r (the
//! matrix M depends only on μ and is built once per solve), solves the paired
//! LCP warm-started from the previous increment's basis, and recovers the
//! fields, stresses, contact forces, tractions and statuses. The state carried
//! between increments is the relative tangential displacement δ_t (the slip
//! of eq 38 is incremental), the LCP basis, and through them the totals.

use std::collections::HashSet;
use std::time::Instant;

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::Triplet;
use faer::{Mat, Side};

use crate::assembly::sparse;
use crate::body::{Body, BodySpec, Fields};
use crate::condensation::{bytes_needed, condense, Flexibility};
use crate::contact::{free_modes, lcp_matrix, lcp_rhs, load_terms, operators, Layout, Operators};
use crate::element::edge_mass;
use crate::error::{check_finite, Error, Result};
use crate::lcp::{self, Lcp, LcpFailure, LcpOptions, StartKind};
use crate::rigid::RigidMode;
use crate::staggered::Staggered;

pub use crate::contact::{NodeRef, Pair};

/// Solution method of the contact conditions (docs/methods.md).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Method {
    /// The paper's paired LCP, modified Lemke (the default).
    #[default]
    Lemke,
    /// "Zigzag": thermal solve with the contact status fixed, then the
    /// mechanical LCP, until the status repeats.
    Staggered,
    /// Penalty normal and tangential stiffness, regularised Coulomb friction,
    /// thermal conductance switched by the status; semi-smooth Newton.
    Penalty,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::Lemke => "lemke",
            Method::Staggered => "staggered",
            Method::Penalty => "penalty",
        }
    }
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "lemke" => Ok(Method::Lemke),
            "staggered" => Ok(Method::Staggered),
            "penalty" => Ok(Method::Penalty),
            _ => Err(Error::Input { what: format!("unknown method '{s}' (expected lemke, staggered or penalty)") }),
        }
    }
}

/// Options of a solve; validated plain data with defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveOptions {
    pub method: Method,
    pub lcp: LcpOptions,
    /// Warm-start each increment from the previous basis.
    pub warm_start: bool,
    /// Enforce the pairing constraint (P with Q, D_n with Θ). Off only to
    /// demonstrate what goes wrong without it.
    pub pairing: bool,
    /// Iteration limit of the staggered and penalty methods.
    pub max_iterations: usize,
    pub penalty: crate::penalty::PenaltyOptions,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            method: Method::Lemke,
            lcp: LcpOptions::default(),
            warm_start: true,
            pairing: true,
            max_iterations: 50,
            penalty: Default::default(),
        }
    }
}

/// Contact status of a pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Open = 0,
    Stick = 1,
    Slip = 2,
}

/// Stage timings (seconds).
#[derive(Debug, Clone, Default)]
pub struct Timings {
    pub assembly: f64,
    pub factorization: f64,
    pub condensation: f64,
    pub lcp_build: f64,
    pub lcp: f64,
    pub recovery: f64,
}

/// Result of one increment.
#[derive(Debug, Clone)]
pub struct Increment {
    pub lam: f64,
    pub p: Vec<f64>,
    pub s: Vec<f64>,
    pub q: Vec<f64>,
    pub gap: Vec<f64>,
    pub slip: Vec<f64>,
    /// Contact pressure and shear traction on body 1 (MPa), consistent recovery.
    pub pressure: Vec<f64>,
    pub shear: Vec<f64>,
    pub t1: Vec<f64>,
    pub t2: Vec<f64>,
    pub status: Vec<Status>,
    pub fields: Vec<Fields>,
    /// Total reaction at the real supports of each body (x, y).
    pub reactions: Vec<[f64; 2]>,
    /// Largest |reaction| at an artificial (rigid-mode) support: ~0 at equilibrium.
    pub support_residual: Vec<f64>,
    /// Rigid-mode amplitudes, in [`Problem::modes`] order.
    pub phi: Vec<f64>,
    pub pivots: usize,
    pub restarts: usize,
    pub start: StartKind,
    /// Wall time of this increment's contact solve (s).
    pub lcp_seconds: f64,
    /// Status iterations (staggered) or Newton iterations (penalty); 1 for Lemke.
    pub iterations: usize,
    /// Largest penetration −D_n (mm); 0 for the complementarity methods.
    pub penetration: f64,
    /// Largest tangential displacement of a sticking pair (mm): the penalty's elastic slip.
    pub elastic_slip: f64,
    pub residual: f64,
    /// Pairs where a thermal variable came out negative (body 1 not hotter, ERRATA item 9).
    pub thermal_violations: Vec<usize>,
}

/// Contact quantities of one increment, whatever the method produced them.
#[derive(Debug, Clone)]
pub struct ContactState {
    pub p: Vec<f64>,
    pub s: Vec<f64>,
    pub q: Vec<f64>,
    pub phi: Vec<f64>,
    pub gap: Vec<f64>,
    pub slip: Vec<f64>,
    /// Total relative tangential displacement δ_t, carried to the next increment.
    pub delta_t: Vec<f64>,
    pub status: Vec<Status>,
    pub pivots: usize,
    pub restarts: usize,
    pub start: StartKind,
    pub residual: f64,
    pub violations: Vec<usize>,
    pub iterations: usize,
    pub penetration: f64,
    pub elastic_slip: f64,
}

/// Result of a solve.
#[derive(Debug, Clone)]
pub struct Solution {
    pub mu: f64,
    pub method: Method,
    pub increments: Vec<Increment>,
    pub lcp_size: usize,
    pub friction_rows: usize,
    pub thermal_rows: usize,
    pub timings: Timings,
}

/// Consistent traction recovery on body 1's contact edges (a Q8 edge's
/// nodal forces are ∫ N p ds; lumping would oscillate on quadratic edges).
struct TractionRecovery {
    /// (pair index, row in the edge mass matrix)
    rows: Vec<(usize, usize)>,
    factor: Llt<usize, f64>,
    n: usize,
}

/// A set-up problem: bodies factorised, contact condensed.
pub struct Problem {
    pub bodies: Vec<Body>,
    pub pairs: Vec<Pair>,
    pub thermal: bool,
    pub modes: Vec<(usize, RigidMode)>,
    local: Vec<Vec<usize>>,
    flex: Vec<Flexibility>,
    ops: Operators,
    tractions: Vec<TractionRecovery>,
    pub setup_timings: Timings,
    memory_limit_mb: f64,
}

impl Problem {
    /// Validates, assembles, factorises and condenses. `memory_limit_mb`
    /// bounds the dense condensed and LCP matrices (checked before allocating).
    pub fn new(specs: Vec<BodySpec>, pairs: Vec<Pair>, memory_limit_mb: f64) -> Result<Self> {
        if specs.is_empty() {
            return Err(Error::Input { what: "the problem has no bodies".into() });
        }
        for s in &specs {
            s.validate()?;
        }
        let mut names = HashSet::new();
        for s in &specs {
            if !names.insert(s.name.clone()) {
                return Err(Error::Input { what: format!("two bodies are named '{}'", s.name) });
            }
        }
        let thermal = specs.iter().any(|s| s.has_thermal_load()) || pairs.iter().any(|p| p.rigid_temperature.is_some_and(|t| !t.is_zero()));
        // contact nodes per body
        let mut nodes: Vec<Vec<usize>> = vec![Vec::new(); specs.len()];
        let mut local: Vec<Vec<usize>> = specs.iter().map(|s| vec![usize::MAX; s.mesh.n_nodes()]).collect();
        for (i, q) in pairs.iter().enumerate() {
            check_finite(&format!("contact pair {i}"), &[q.normal[0], q.normal[1], q.gap0])?;
            let nl = (q.normal[0].powi(2) + q.normal[1].powi(2)).sqrt();
            if (nl - 1.0).abs() > 1e-6 {
                return Err(Error::Pair { pair: i, reason: format!("normal ({}, {}) is not a unit vector", q.normal[0], q.normal[1]) });
            }
            if let Some(t) = q.rigid_temperature {
                check_finite(&format!("contact pair {i}: rigid temperature"), &[t.constant, t.ramped])?;
            }
            for (s, _) in q.sides() {
                let Some(spec) = specs.get(s.body) else {
                    return Err(Error::Pair { pair: i, reason: format!("body index {} out of range", s.body) });
                };
                if s.node >= spec.mesh.n_nodes() {
                    return Err(Error::Pair { pair: i, reason: format!("node {} out of range for body '{}'", s.node, spec.name) });
                }
                if local[s.body][s.node] != usize::MAX {
                    return Err(Error::Pair {
                        pair: i,
                        reason: format!("node {} of body '{}' is already in another pair", s.node, spec.name),
                    });
                }
                local[s.body][s.node] = nodes[s.body].len();
                nodes[s.body].push(s.node);
            }
            if q.b.is_some_and(|b| b.body == q.a.body) {
                return Err(Error::Pair { pair: i, reason: "both sides on the same body".into() });
            }
        }
        let n_modes: usize = specs.iter().map(|s| s.free_modes.len()).sum();
        let p = pairs.len();
        let needed: f64 = nodes.iter().map(|n| bytes_needed(n.len(), thermal)).sum::<f64>()
            + 8.0 * ((4 * p * p + 3 * p * p + 2 * p * n_modes) as f64)
            + 8.0 * 3.0 * ((4 * p + 2 * n_modes).pow(2) as f64);
        if needed / 1e6 > memory_limit_mb {
            return Err(Error::MemoryLimit { needed_mb: needed / 1e6, limit_mb: memory_limit_mb });
        }
        let mut timings = Timings::default();
        let mut bodies = Vec::with_capacity(specs.len());
        for (k, s) in specs.into_iter().enumerate() {
            let mut avoid = vec![false; s.mesh.n_nodes()];
            nodes[k].iter().for_each(|&v| avoid[v] = true);
            let b = Body::new(s, thermal, &avoid)?;
            timings.assembly += b.timings.assembly;
            timings.factorization += b.timings.factorization;
            bodies.push(b);
        }
        let t0 = Instant::now();
        let flex: Vec<Flexibility> = bodies.iter().zip(&nodes).map(|(b, n)| condense(b, n)).collect();
        let ops = operators(&bodies, &flex, &local, &pairs, thermal);
        timings.condensation = t0.elapsed().as_secs_f64();
        let tractions = traction_recovery(&bodies, &pairs)?;
        let modes = free_modes(&bodies);
        Ok(Problem { bodies, pairs, thermal, modes, local, flex, ops, tractions, setup_timings: timings, memory_limit_mb })
    }

    /// Solves increments 1..=n at λ = k/n.
    pub fn solve(&self, mu: f64, n: usize, opt: &SolveOptions) -> Result<Solution> {
        if !(mu >= 0.0) || !mu.is_finite() {
            return Err(Error::Input { what: format!("friction coefficient mu = {mu} must be finite and >= 0") });
        }
        if n == 0 {
            return Err(Error::Input { what: "the number of increments must be >= 1".into() });
        }
        // every increment keeps its fields: bound the results before running
        let nodes: usize = self.bodies.iter().map(|b| b.n_nodes()).sum();
        let per_increment = 8.0 * (3 * nodes + 12 * self.pairs.len()) as f64;
        if n as f64 * per_increment / 1e6 > self.memory_limit_mb {
            return Err(Error::MemoryLimit { needed_mb: n as f64 * per_increment / 1e6, limit_mb: self.memory_limit_mb });
        }
        let vt = opt.lcp.verify_tol;
        if !(vt > 0.0 && vt.is_finite()) {
            return Err(Error::Input { what: format!("verify_tol = {vt} must be finite and > 0") });
        }
        if opt.method == Method::Penalty && !(opt.penalty.factor > 0.0 && opt.penalty.factor.is_finite()) {
            return Err(Error::Input { what: format!("penalty factor = {} must be finite and > 0", opt.penalty.factor) });
        }
        let mut timings = self.setup_timings.clone();
        let t0 = Instant::now();
        let lay = Layout::new(&self.ops, mu, self.modes.len());
        let m = lcp_matrix(&self.ops, &lay, mu);
        let groups = if opt.pairing { lay.groups() } else { Vec::new() };
        // validated, equilibrated and split once: the increments change r only
        let setup = (opt.method == Method::Lemke).then(|| lcp::Setup::new(&m, &groups));
        timings.lcp_build += t0.elapsed().as_secs_f64();
        let p = self.pairs.len();
        let mut dt_prev = vec![0.0; p];
        let mut basis: Option<lcp::BasisFactor> = None;
        let mut prev: Option<(Vec<Status>, Vec<f64>)> = None;
        let staggered = (opt.method == Method::Staggered).then(|| Staggered::new(&m, &lay));
        let mut friction = vec![false; p];
        lay.fric.iter().for_each(|&i| friction[i] = true);
        let mut out = Vec::with_capacity(n.min(4096)); // n comes from the user: no blind preallocation
                                                       // every load is constant + ramped·λ, so ū, θ̄ (eq 35) are affine in λ: two
                                                       // solves per body serve every increment
        let t1 = Instant::now();
        let contact_values = |lam: f64| -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
            let ext: Vec<Fields> = self.bodies.iter().map(|b| b.solve(lam, None, None)).collect();
            let u =
                ext.iter().zip(&self.flex).map(|(f, fl)| fl.nodes.iter().flat_map(|&v| [f.u[2 * v], f.u[2 * v + 1]]).collect()).collect();
            let t = ext.iter().zip(&self.flex).map(|(f, fl)| fl.nodes.iter().map(|&v| f.t[v]).collect()).collect();
            (u, t)
        };
        let (u0, th0) = contact_values(0.0);
        let (u1, th1) = contact_values(1.0);
        let at = |a: &[Vec<f64>], b: &[Vec<f64>], lam: f64| -> Vec<Vec<f64>> {
            a.iter().zip(b).map(|(x, y)| x.iter().zip(y).map(|(p, q)| p + lam * (q - p)).collect()).collect()
        };
        timings.lcp_build += t1.elapsed().as_secs_f64();
        for k in 1..=n {
            let lam = k as f64 / n as f64;
            let t1 = Instant::now();
            let ubar = at(&u0, &u1, lam);
            let tbar = at(&th0, &th1, lam);
            let h: Vec<f64> = self.bodies.iter().flat_map(|b| b.mode_loads(lam)).collect();
            let lt = load_terms(&self.pairs, &self.local, &ubar, &tbar, h, lam);
            let r = lcp_rhs(&lay, &self.pairs, &lt, &dt_prev);
            timings.lcp_build += t1.elapsed().as_secs_f64();
            if !self.modes.is_empty() {
                self.check_equilibrium(k, mu, &lt.h)?;
            }
            let t2 = Instant::now();
            let state = match opt.method {
                Method::Lemke => {
                    let setup = match &setup {
                        Some(Ok(s)) => s,
                        Some(Err(failure)) => return Err(self.lcp_error(k, &lay, failure.clone(), mu, &lt.h)),
                        None => unreachable!("set up for this method"),
                    };
                    let start = match (&basis, opt.warm_start) {
                        (Some(f), true) => lcp::Start::Factor(f),
                        _ => lcp::Start::Cold,
                    };
                    let mut sol = setup.solve(&r, start, &opt.lcp).map_err(|failure| self.lcp_error(k, &lay, failure, mu, &lt.h))?;
                    basis = sol.factor.take();
                    self.lcp_state(mu, &lay, &sol, &lt, &dt_prev)
                }
                Method::Staggered => {
                    let closed = prev.as_ref().map_or(vec![false; p], |(s, _)| s.iter().map(|x| *x != Status::Open).collect());
                    if !opt.warm_start {
                        basis = None;
                    }
                    let stag = match &staggered {
                        Some(Ok(s)) => s,
                        Some(Err(failure)) => return Err(self.lcp_error(k, &lay, failure.clone(), mu, &lt.h)),
                        None => unreachable!("built for this method"),
                    };
                    let (sol, it) = stag.solve(k, &m, &r, &lay, closed, &opt.lcp, opt.max_iterations, &mut basis)?;
                    let mut st = self.lcp_state(mu, &lay, &sol, &lt, &dt_prev);
                    st.iterations = it;
                    st
                }
                Method::Penalty => {
                    let zeros = vec![0.0; p];
                    let step = crate::penalty::Step {
                        increment: k,
                        ops: &self.ops,
                        pairs: &self.pairs,
                        lt: &lt,
                        friction: &friction,
                        mu,
                        dt_prev: &dt_prev,
                        s_prev: prev.as_ref().map_or(&zeros, |(_, s)| s),
                        prev: prev.as_ref().map(|(s, _)| s.as_slice()),
                        max_iter: opt.max_iterations,
                    };
                    crate::penalty::solve(&step, &opt.penalty)?
                }
            };
            let lcp_seconds = t2.elapsed().as_secs_f64();
            timings.lcp += lcp_seconds;
            let t3 = Instant::now();
            dt_prev.clone_from(&state.delta_t);
            prev = Some((state.status.clone(), state.s.clone()));
            let mut inc = self.finish(lam, state);
            inc.lcp_seconds = lcp_seconds;
            timings.recovery += t3.elapsed().as_secs_f64();
            out.push(inc);
        }
        Ok(Solution {
            mu,
            method: opt.method,
            increments: out,
            lcp_size: lay.n(),
            friction_rows: lay.fric.len(),
            thermal_rows: lay.therm.len(),
            timings,
        })
    }

    fn lcp_error(&self, k: usize, lay: &Layout, failure: LcpFailure, mu: f64, h: &[f64]) -> Error {
        if !self.modes.is_empty() {
            if let Err(e) = self.check_equilibrium(k, mu, h) {
                return e;
            }
        }
        let pairs = match &failure {
            LcpFailure::RayTermination { entering: lcp::Var::W(i) | lcp::Var::Z(i), .. } => lay.pair_of(*i).into_iter().collect(),
            LcpFailure::SingularSwap { group, .. } => lay.therm.get(*group).copied().into_iter().collect(),
            _ => Vec::new(),
        };
        Error::Lcp { increment: k, failure, pairs }
    }

    /// Necessary condition for equilibrium of the free rigid modes (eq 1):
    /// −h must lie in the cone of contact loads with |S| ≤ μP, P ≥ 0. Solved as
    /// the non-negative least-squares LCP min ½‖G c + h‖², c ≥ 0.
    fn check_equilibrium(&self, k: usize, mu: f64, h: &[f64]) -> Result<()> {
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
                pairs: cols
                    .iter()
                    .map(|c| c.0)
                    .collect::<HashSet<_>>()
                    .into_iter()
                    .collect::<std::collections::BTreeSet<_>>()
                    .into_iter()
                    .collect(),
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

    #[allow(clippy::too_many_arguments)]
    /// Contact quantities from an LCP solution in the layout of `lay`.
    pub(crate) fn lcp_state(
        &self,
        mu: f64,
        lay: &Layout,
        sol: &lcp::LcpSolution,
        lt: &crate::contact::LoadTerms,
        dt_prev: &[f64],
    ) -> ContactState {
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
                v += self.ops.w[(r, c)] * fvec[c];
            }
            for c in 0..p {
                v += self.ops.c[(r, c)] * q[c];
            }
            for (m, ph) in phi.iter().enumerate() {
                v += self.ops.a[(r, m)] * ph;
            }
            delta[r] += v;
        }
        let gap: Vec<f64> = (0..p).map(|i| self.pairs[i].gap0 - delta[2 * i]).collect();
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
        let dscale = delta.iter().chain(self.pairs.iter().map(|q| &q.gap0)).fold(0.0f64, |a, v| a.max(v.abs())).max(1e-300);
        let status: Vec<Status> = (0..p)
            .map(|i| {
                if !sol.basis[i] {
                    Status::Open
                } else if let Some(v) = fric_slip[i] {
                    if v.abs() > 1e-12 * dscale {
                        Status::Slip
                    } else {
                        Status::Stick
                    }
                } else if mu > 0.0 || slip[i].abs() <= 1e-12 * dscale {
                    Status::Stick
                } else {
                    Status::Slip
                }
            })
            .collect();
        let delta_t = (0..p).map(|i| delta[2 * i + 1]).collect();
        let violations = sol.follower_violations.iter().filter_map(|&v| lay.pair_of(v)).collect();
        ContactState {
            p: pv,
            s,
            q,
            phi,
            gap,
            slip,
            delta_t,
            status,
            pivots: sol.pivots,
            restarts: sol.restarts,
            start: sol.start,
            residual: sol.residual,
            violations,
            iterations: 1,
            penetration: 0.0,
            elastic_slip: 0.0,
        }
    }

    /// Fields, reactions, temperatures and tractions of a contact state.
    pub(crate) fn finish(&self, lam: f64, st: ContactState) -> Increment {
        let ContactState {
            p: pv,
            s,
            q,
            phi,
            gap,
            slip,
            status,
            pivots,
            restarts,
            start,
            residual,
            violations,
            iterations,
            penetration,
            elastic_slip,
            ..
        } = st;
        // full fields: contact forces and heat as extra loads, plus rigid modes
        let mut fields = Vec::with_capacity(self.bodies.len());
        let mut reactions = Vec::new();
        let mut support_residual = Vec::new();
        for (kb, b) in self.bodies.iter().enumerate() {
            let nn = b.n_nodes();
            let mut fx = vec![0.0; 2 * nn];
            let mut qx = vec![0.0; nn];
            for (i, pr) in self.pairs.iter().enumerate() {
                let (nv, tv) = (pr.normal, pr.tangent());
                for (sd, sg) in pr.sides() {
                    if sd.body != kb {
                        continue;
                    }
                    for x in 0..2 {
                        fx[2 * sd.node + x] += sg * (-pv[i] * nv[x] + s[i] * tv[x]);
                    }
                    qx[sd.node] += -sg * q[i];
                }
            }
            let mut fl = b.solve(lam, Some(&fx), Some(&qx));
            for (m, &(mk, mode)) in self.modes.iter().enumerate() {
                if mk == kb {
                    for v in 0..nn {
                        let x = b.spec.mesh.coords()[v];
                        fl.u[2 * v] += phi[m] * b.modes.value(mode, x, 0);
                        fl.u[2 * v + 1] += phi[m] * b.modes.value(mode, x, 1);
                    }
                }
            }
            let (rt, art) = b.reactions(&fl, lam, Some(&fx));
            reactions.push(rt);
            support_residual.push(art);
            fields.push(fl);
        }
        let t1: Vec<f64> = self.pairs.iter().map(|pr| fields[pr.a.body].t[pr.a.node]).collect();
        let t2: Vec<f64> = self
            .pairs
            .iter()
            .map(|pr| match pr.b {
                Some(b) => fields[b.body].t[b.node],
                None => pr.rigid_temperature.map_or(f64::NAN, |t| t.at(lam)),
            })
            .collect();
        let (pressure, shear) = self.tractions(&pv, &s);
        Increment {
            lam,
            p: pv,
            s,
            q,
            gap,
            slip,
            pressure,
            shear,
            t1,
            t2,
            status,
            fields,
            reactions,
            support_residual,
            phi,
            pivots,
            restarts,
            start,
            lcp_seconds: 0.0,
            iterations,
            penetration,
            elastic_slip,
            residual,
            thermal_violations: violations,
        }
    }

    fn tractions(&self, pv: &[f64], s: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let p = self.pairs.len();
        let (mut pr, mut sh) = (vec![f64::NAN; p], vec![f64::NAN; p]);
        for tr in &self.tractions {
            let mut rhs = Mat::<f64>::zeros(tr.n, 2);
            for &(i, r) in &tr.rows {
                rhs[(r, 0)] = pv[i];
                rhs[(r, 1)] = s[i];
            }
            tr.factor.solve_in_place(rhs.as_mut());
            for &(i, r) in &tr.rows {
                pr[i] = rhs[(r, 0)];
                sh[i] = rhs[(r, 1)];
            }
        }
        (pr, sh)
    }

    /// Condensed flexibility of body k (for tests and diagnostics).
    pub fn flexibility(&self, k: usize) -> &Flexibility {
        &self.flex[k]
    }
}

/// The edge mass matrices of body-1 sides: edges of any boundary whose nodes are all paired.
fn traction_recovery(bodies: &[Body], pairs: &[Pair]) -> Result<Vec<TractionRecovery>> {
    let mut out = Vec::new();
    let mut sides: Vec<usize> = pairs.iter().map(|q| q.a.body).collect();
    sides.sort_unstable();
    sides.dedup();
    for kb in sides {
        let mesh = &bodies[kb].spec.mesh;
        let mut pair_of = vec![usize::MAX; mesh.n_nodes()];
        for (i, q) in pairs.iter().enumerate() {
            if q.a.body == kb {
                pair_of[q.a.node] = i;
            }
        }
        let k = mesh.kind().edge_nodes();
        let mut seen = HashSet::new();
        let mut row = vec![usize::MAX; mesh.n_nodes()];
        let mut rows = Vec::new();
        let mut trip = Vec::new();
        for name in mesh.boundary_names() {
            for ed in mesh.boundary("", &name)?.chunks(k) {
                if ed.iter().any(|&v| pair_of[v] == usize::MAX) {
                    continue;
                }
                let mut key = ed.to_vec();
                key.sort_unstable();
                if !seen.insert(key) {
                    continue;
                }
                for &v in ed {
                    if row[v] == usize::MAX {
                        row[v] = rows.len();
                        rows.push((pair_of[v], row[v]));
                    }
                }
                let x: Vec<[f64; 2]> = ed.iter().map(|&v| mesh.coords()[v]).collect();
                let (me, _) = edge_mass(&x);
                for a in 0..k {
                    for b in 0..k {
                        trip.push(Triplet::new(row[ed[a]], row[ed[b]], me[a][b]));
                    }
                }
            }
        }
        if rows.is_empty() {
            continue;
        }
        let n = rows.len();
        let mm = sparse(n, n, &trip);
        let fail = |e: String| Error::Factorization { body: bodies[kb].name().to_string(), matrix: "contact edge mass", detail: e };
        let sym = SymbolicLlt::try_new(mm.symbolic(), Side::Lower).map_err(|e| fail(format!("{e:?}")))?;
        let factor = Llt::try_new_with_symbolic(sym, mm.as_ref(), Side::Lower).map_err(|e| fail(format!("{e:?}")))?;
        out.push(TractionRecovery { rows, factor, n });
    }
    Ok(out)
}
