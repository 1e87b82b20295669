//! Lemke's complementary pivoting with pairing (the paper's modified Lemke):
//! one phase from a complementary basis with a covering vector d, the
//! restart loop after infeasible pairing swaps, the cold-start retries with
//! other covering vectors, and the verified result.
//!
//! ```text
//!   z = M w + r + d z0:  z0 enters, then complementary pivots until z0 leaves
//! ```

use std::collections::HashSet;

use super::api::{BasisFactor, LcpFailure, LcpOptions, LcpSolution, Start, StartKind, Var};
use super::basis::{Block, PhaseEnd, State};
use super::inverse::SlackInverse;
use super::setup::{col_slice, Setup};
use super::verify::verify_with;

/// Covering vectors a cold start tries before reporting a ray termination.
const COLD_ATTEMPTS: u32 = 4;

/// What a run is for: the original right-hand side, its scale, the tolerance
/// the answer must meet and the pivot budget shared by every attempt.
struct Target<'r> {
    r: &'r [f64],
    rnorm: f64,
    verify_tol: f64,
    max_pivots: usize,
}

impl Setup<'_> {
    /// Solves z = M w + r from `start`; a failed warm start falls back to a cold one.
    pub fn solve(&self, r: &[f64], start: Start<'_>, opt: &LcpOptions) -> Result<LcpSolution, LcpFailure> {
        let n = self.n;
        if r.len() != n {
            return Err(LcpFailure::Input { reason: format!("M is {n}×{n} but r has {} entries", r.len()) });
        }
        if let Some(i) = r.iter().position(|v| !v.is_finite()) {
            return Err(LcpFailure::Input { reason: format!("r[{i}] is not finite") });
        }
        match start {
            Start::Basis(s) if s.len() != n => {
                return Err(LcpFailure::Input { reason: format!("warm-start basis has {} entries, expected {n}", s.len()) });
            }
            Start::Factor(f) if f.n != n || f.mech.len() != self.mech.len() => {
                return Err(LcpFailure::Input { reason: format!("warm-start factor has size {}, expected {n}", f.n) });
            }
            _ => {}
        }
        let (mut st, rnorm) = self.state(r, opt);
        let target = Target { r, rnorm, verify_tol: opt.verify_tol, max_pivots: opt.max_pivots.unwrap_or(50 * n + 100) };
        let warm_ok = match start {
            Start::Cold => false,
            Start::Basis(s) => st.set_basis(s),
            Start::Factor(f) => st.load_factor(f),
        };
        if warm_ok {
            let kind = if st.feasible() {
                StartKind::Warm
            } else if st.predict() {
                StartKind::Predicted
            } else {
                StartKind::WarmLemke
            };
            match st.run(kind, &target) {
                Ok(sol) => return Ok(sol),
                Err(LcpFailure::Input { reason }) => return Err(LcpFailure::Input { reason }),
                Err(_) => {}
            }
        }
        // Friction makes M non-copositive, so a ray does not prove that no solution
        // exists: a cold start retries with other covering vectors before giving up.
        let cold = vec![false; n];
        let mut last = None;
        for covering in 0..COLD_ATTEMPTS {
            st.covering = covering;
            st.set_basis(&cold);
            match st.run(StartKind::Cold, &target) {
                Err(e @ LcpFailure::RayTermination { .. }) => last = Some(e),
                other => return other,
            }
        }
        Err(last.expect("at least one attempt"))
    }
}

impl<'a> Setup<'a> {
    /// The all-slack state for `r`, scaled by ‖D_r r‖∞ (returned): the LCP is
    /// homogeneous in (w, z, r), so solving with r/‖r‖∞ makes every tolerance
    /// relative to O(1) values whatever the scale of the loads.
    pub(super) fn state(&self, r: &[f64], opt: &LcpOptions) -> (State<'_, 'a>, f64) {
        let rs: Vec<f64> = r.iter().zip(&self.dr).map(|(a, b)| a * b).collect();
        let rnorm = rs.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let rnorm = if rnorm > 0.0 { rnorm } else { 1.0 };
        let nm = self.mech.len();
        let st = State {
            s: self,
            rm: self.mech.iter().map(|&i| rs[i] / rnorm).collect(),
            rf: self.fol.iter().map(|&i| rs[i] / rnorm).collect(),
            m: Block::slacks(&self.mech),
            f: Block::slacks(&self.fol),
            v: vec![0.0; nm],
            d: vec![0.0; nm],
            pivots: 0,
            restarts: 0,
            max_restarts: opt.max_restarts.unwrap_or(4 * self.groups.len() + 10),
            since_refactor: 0,
            refactor_every: opt.refactor_every.max(1),
            covering: 0,
        };
        (st, rnorm)
    }
}

impl State<'_, '_> {
    /// Lemke phases from the current basis, restarting from a complementary
    /// basis after each infeasible pairing swap, until a verified solution or
    /// a typed failure (a restart that revisits a basis is cycling).
    fn run(&mut self, kind: StartKind, target: &Target<'_>) -> Result<LcpSolution, LcpFailure> {
        let n = self.s.n;
        let mut seen: HashSet<Vec<bool>> = HashSet::new();
        let mut kind = kind;
        self.restarts = 0;
        loop {
            let before = self.pivots;
            // one budget for the warm attempt and every cold retry
            match self.phase(target.max_pivots)? {
                PhaseEnd::Solved => {
                    if kind == StartKind::WarmLemke && self.pivots == before {
                        kind = StartKind::Warm;
                    }
                    return self.finish(kind, target);
                }
                PhaseEnd::Infeasible => {
                    self.restarts += 1;
                    let restarts = self.restarts;
                    if restarts > self.max_restarts {
                        return Err(LcpFailure::RestartLimit { restarts, pivots: self.pivots });
                    }
                    if !self.make_complementary() && !self.set_basis(&vec![false; n]) {
                        // fall back: restart from the all-z basis (it cannot be singular)
                        return Err(LcpFailure::SingularSwap { group: 0, pivots: self.pivots });
                    }
                    if !seen.insert(self.basis_bits()) {
                        return Err(LcpFailure::Cycling { restarts, pivots: self.pivots });
                    }
                }
            }
        }
    }

    /// The verified solution of the current basis: refined once, and
    /// re-factorised once more when that does not pass; the best residual of
    /// the attempts is reported otherwise.
    fn finish(&mut self, start: StartKind, target: &Target<'_>) -> Result<LcpSolution, LcpFailure> {
        let s = self.s;
        let mut best = None;
        for attempt in 0..2 {
            if attempt == 0 {
                self.refine();
            } else if !self.refactor() {
                break;
            }
            let (ws, _) = self.values();
            let w: Vec<f64> = ws.iter().zip(&s.dc).map(|(a, b)| a * b * target.rnorm).collect();
            let (res, z, viol) = verify_with(&s.m, &s.kappa, target.r, &w, &s.follower);
            if res <= target.verify_tol {
                let basis = self.basis_bits();
                let n_m = self.m.basic.len();
                let n_f = self.f.basic.len();
                let factor = BasisFactor {
                    n: s.n,
                    mech: std::mem::take(&mut self.m.basic),
                    mech_inv: std::mem::replace(&mut self.m.inv, SlackInverse::identity(n_m)),
                    fol: std::mem::take(&mut self.f.basic),
                    fol_inv: std::mem::replace(&mut self.f.inv, SlackInverse::identity(n_f)),
                };
                return Ok(LcpSolution {
                    factor: Some(factor),
                    w,
                    z,
                    basis,
                    pivots: self.pivots,
                    restarts: self.restarts,
                    start,
                    residual: res,
                    follower_violations: viol,
                });
            }
            best = Some(best.map_or(res, |b: f64| b.min(res)));
        }
        Err(LcpFailure::Verification { residual: best.unwrap_or(f64::INFINITY) })
    }

    /// One Lemke phase from the current complementary basis.
    pub(super) fn phase(&mut self, max_pivots: usize) -> Result<PhaseEnd, LcpFailure> {
        if self.feasible() {
            return Ok(PhaseEnd::Solved);
        }
        if self.pivots >= max_pivots {
            return Err(LcpFailure::PivotLimit { pivots: self.pivots });
        }
        let nm = self.m.x.len();
        let dt = self.covering_vector();
        // z0 enters: the lexicographically most negative row leaves
        let mut alpha: Vec<f64> = dt.iter().map(|v| -v).collect();
        let mut row = None;
        for k in 0..nm {
            if self.m.x[k] >= 0.0 {
                continue;
            }
            row = match row {
                None => Some(k),
                Some(r) => Some(if self.lex_less(k, dt[k], r, dt[r]) { k } else { r }),
            };
        }
        let mut row = row.expect("an infeasible row exists");
        let mut entering = Var::Z0;
        loop {
            let out = self.m.basic[row];
            // a leader leaves: its follower follows its new side first (follower
            // block only); the mechanical pivot's sweep also carries Δ(B_mf x_f)
            // and, unless the solve ends here, the next entering column
            let dv = match self.leader_group(out) {
                Some(g) => self.swap(g, matches!(out, Var::Z(_)))?,
                None => None,
            };
            if entering != Var::Z0 {
                // the ratio test read this row as max(x, 0): a value carried within its
                // round-off tolerance below 0 must not make the entering variable negative
                self.m.x[row] = self.m.x[row].max(0.0);
            }
            let a_next = if out == Var::Z0 { None } else { self.dense_w(Self::complement(out)) };
            let [y_next, y_dv] = self.pivot_m(row, &alpha, entering, [a_next.as_deref(), dv.as_deref()]);
            if let Some(y) = y_dv {
                self.m.x.iter_mut().zip(y).for_each(|(x, d)| *x -= d);
            }
            if out == Var::Z0 {
                return Ok(PhaseEnd::Solved);
            }
            // a swap can leave rows negative (formulation.md §6, item 7): restart from a
            // complementary basis (restarting after every pivot that leaves a row
            // at round-off level below 0 was tried: it turned a soak scene into a
            // false verification alarm)
            if dv.is_some() && !self.feasible() {
                return Ok(PhaseEnd::Infeasible);
            }
            if self.pivots >= max_pivots {
                return Err(LcpFailure::PivotLimit { pivots: self.pivots });
            }
            entering = Self::complement(out);
            let mut next = y_next;
            if self.since_refactor >= self.refactor_every && self.check_drift() {
                next = None;
                // the re-factorised values may show rows that the updates had
                // carried as ≥ 0 (ill-conditioned bases): restart from there
                // rather than go on with them clamped at 0
                if !self.feasible() {
                    return Ok(PhaseEnd::Infeasible);
                }
            }
            alpha = next.unwrap_or_else(|| self.alpha_m(entering));
            let Some(r) = self.ratio_test(&alpha) else {
                return Err(LcpFailure::RayTermination { entering, pivots: self.pivots });
            };
            row = r;
        }
    }

    /// The covering vector of a phase: d̃ > 0 in basis coordinates (d̃ = 1
    /// first, other positive vectors when a cold start retries after a ray);
    /// sets d = B_mm·d̃, z0's column, and returns d̃.
    fn covering_vector(&mut self) -> Vec<f64> {
        let nm = self.m.x.len();
        let xmax = self.m.x.iter().fold(1.0f64, |a, v| a.max(v.abs()));
        let dt: Vec<f64> = (0..nm)
            .map(|k| match self.covering {
                0 => 1.0,
                1 => 1.0 + (-self.m.x[k]).max(0.0) / xmax,
                c => {
                    // deterministic pseudo-random weights in [0.5, 1.5)
                    let h =
                        (k as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(u64::from(c).wrapping_mul(0xBF58_476D_1CE4_E5B9));
                    0.5 + ((h >> 11) as f64) / ((1u64 << 53) as f64)
                }
            })
            .collect();
        let mut d = vec![0.0; nm];
        for (k, &v) in self.m.basic.iter().enumerate() {
            match v {
                Var::Z(i) => d[self.s.loc[i]] += dt[k],
                Var::W(i) => d.iter_mut().zip(col_slice(&self.s.mm, self.s.loc[i])).for_each(|(di, ai)| *di -= dt[k] * ai),
                Var::Z0 => unreachable!("a phase starts from a complementary basis"),
            }
        }
        self.d = d;
        dt
    }

    /// Drops z0 from the basis in favour of the driving variable, leaving a complementary basis.
    fn make_complementary(&mut self) -> bool {
        let Some(r0) = self.m.basic.iter().position(|&v| v == Var::Z0) else { return true };
        let mut has = vec![false; self.s.n];
        for v in &self.m.basic {
            if let Var::W(i) | Var::Z(i) = v {
                has[*i] = true;
            }
        }
        // the mechanical index with neither variable basic
        let Some(&i) = self.s.mech.iter().find(|&&i| !has[i]) else { return false };
        for v in [Var::W(i), Var::Z(i)] {
            let alpha = self.alpha_m(v);
            let amax = alpha.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            if alpha[r0].abs() > 1e-9 * amax.max(1e-300) {
                let dv = match self.s.leader_group[i] {
                    Some(g) => self.swap(g, matches!(v, Var::W(_))).ok().flatten(),
                    None => None,
                };
                let [_, y] = self.pivot_m(r0, &alpha, v, [None, dv.as_deref()]);
                if let Some(y) = y {
                    self.m.x.iter_mut().zip(y).for_each(|(x, d)| *x -= d);
                }
                return true;
            }
        }
        false
    }
}
