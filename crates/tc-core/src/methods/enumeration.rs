//! Enumeration of the contact statuses: the last resort of an increment no
//! other method solved, and the proof that none could.
//!
//! Every pair is open, or closed and — with friction — sticking or slipping
//! in either direction. Such an assignment makes the contact conditions
//! linear (the system of [`super::active_set`]); its solution is a state of
//! the increment when it satisfies every inequality:
//!
//! ```text
//!   closed: P ≥ 0,  sticking: |S| ≤ μP,  slipping along s: s·ΔD_T ≥ 0,  open: D_n ≥ 0.
//! ```
//!
//! Every state of the increment satisfies the equations of at least one
//! assignment, so when no assignment yields one, no state exists: a proof.
//! A singular system is solved in the least-squares sense: inconsistent, it
//! has no state; consistent, it has a family of them, and unless its
//! least-norm member satisfies the inequalities the assignment stays
//! undecided (and the verdict unproven). The 2^p or 4^p assignments are
//! enumerated up to [`MAX_ASSIGNMENTS`]; beyond that, for thermal problems
//! with up to [`MAX_THERMAL`] conducting pairs, the thermal statuses alone:
//! each fixes the heat flows, the mechanical LCP (by Lemke's method) gives
//! the mechanical state, which must close exactly the assumed pairs. Without
//! friction that LCP has one solution, so no consistent status is again a
//! proof; with friction it may have several, and the verdict is unproven.

use super::active_set::{ActiveSet, Sets, PICARD};
use super::mechanical::MechanicalLcp;
use super::{ContactMethod, Formulation, Step};
use crate::contact::ContactState;
use crate::error::{Error, Result};
use crate::lcp::LcpOptions;

/// The full enumeration stops being tried above this many assignments (each
/// one dense solve of at most 2p + modes unknowns).
pub const MAX_ASSIGNMENTS: u64 = 1 << 18;
/// With a pressure- or gap-dependent conductance each assignment is a
/// nonlinear system (Newton, up to 60 dense solves): at most this many.
pub const MAX_NONLINEAR: u64 = 1 << 12;
/// Assignments the local search around the previous statuses tries (linear
/// laws: one dense solve each) where the full enumeration is too large.
pub const MAX_LOCAL: usize = 1 << 14;
/// The local search's work limit (flops of its dense solves, a few seconds).
const LOCAL_FLOPS: f64 = 2e10;
/// The thermal statuses are enumerated for at most this many conducting pairs.
pub const MAX_THERMAL: usize = 12;
/// The inequalities' tolerance, relative to the length and force scales:
/// looser than the methods' so that the proof does not rest on round-off.
const REL: f64 = 1e-9;

/// Why no state was returned.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// No assignment of `count` statuses yields a state.
    Proven { count: u64, thermal: bool, friction: bool, pairs: usize },
    /// The enumeration could not decide; the reason says why.
    Unproven(String),
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Verdict::Proven { count, thermal, friction, pairs } => {
                let what = if *friction { "open, sticking or slipping either way" } else { "open or closed" };
                write!(f, "proven: none of the {count} assignments of the contact statuses ({what}) of the {pairs} pairs satisfies the contact conditions")?;
                if *thermal {
                    write!(f, " — with this thermal contact law (closed pairs conduct, open ones insulate) no steady state exists here (Barber's paradox)")?;
                } else {
                    write!(f, ": no state exists at this increment")?;
                }
                Ok(())
            }
            Verdict::Unproven(why) => write!(f, "unproven: {why}"),
        }
    }
}

pub struct Enumeration<'f> {
    form: &'f Formulation<'f>,
    sets: ActiveSet<'f>,
    mech: MechanicalLcp<'f>,
}

impl<'f> Enumeration<'f> {
    pub fn new(form: &'f Formulation<'f>) -> Self {
        Enumeration { form, sets: ActiveSet::new(form, 1), mech: MechanicalLcp::new(form, &LcpOptions::default()) }
    }

    /// The number of assignments of the full enumeration (saturating).
    fn assignments(&self) -> u64 {
        self.radix().iter().fold(1u64, |n, &r| n.saturating_mul(r))
    }

    /// The statuses per pair: 4 with friction (open, stick, slip±), else 2.
    fn radix(&self) -> Vec<u64> {
        (0..self.form.pairs.len()).map(|i| if self.sets.friction(i) { 4 } else { 2 }).collect()
    }

    /// Searches the statuses for a state `accept` takes (it verifies the
    /// state on the model); the first accepted is returned, else the verdict.
    pub fn search<T>(&mut self, step: &Step<'_>, mut accept: impl FnMut(ContactState) -> Option<T>) -> std::result::Result<T, Verdict> {
        let count = self.assignments();
        if self.form.nonlinear_thermal() {
            if count > MAX_NONLINEAR {
                let why = format!(
                    "{} pairs have {count} status assignments, too many to search with a pressure- or gap-dependent conductance (at most {MAX_NONLINEAR})",
                    self.form.pairs.len()
                );
                return self.near(step, MAX_NONLINEAR as usize, why, &mut accept);
            }
            return self.full_nonlinear(step, count, &mut accept);
        }
        if count <= MAX_ASSIGNMENTS {
            return self.full(step, count, &mut accept);
        }
        let h = self.form.layout.therm.len();
        let p = self.form.pairs.len();
        let why = if self.form.ops.n_thermal_modes() > 0 {
            // the thermal statuses' enumeration solves the paired LCP's rows, which have no level c
            format!("{p} pairs have {count} status assignments, too many to enumerate with a body whose temperature only its contacts fix")
        } else if h == 0 {
            format!("{p} pairs have {count} status assignments, too many to enumerate (at most {MAX_ASSIGNMENTS})")
        } else if h > MAX_THERMAL {
            format!("{h} conducting pairs are too many to check every contact status (at most {MAX_THERMAL})")
        } else {
            match self.thermal(step, &mut accept) {
                Err(Verdict::Unproven(why)) => why,
                done => return done,
            }
        };
        self.near(step, MAX_LOCAL, why, &mut accept)
    }

    /// A body whose temperature only its contacts fix, with a net heat input,
    /// that no conducting pair of `sets` touches: its heat balance
    /// −Ψ_θᵀ Q + q_ext = 0 cannot hold (every Q it sees is 0), so the
    /// assignment has no state — whatever a least-squares solve returns.
    fn heat_cannot_leave(&self, sets: &Sets, step: &Step<'_>) -> bool {
        self.sets.trapped(sets).is_some_and(|k| step.lt.heat_in.get(k).is_some_and(|q| *q != 0.0))
    }

    /// The assignments nearest the previous state's statuses (at the first
    /// increment: the pairs the load alone closes, sticking) — those that
    /// differ in one pair, then in two, … — up to `budget` of them: where a
    /// problem is too large to enumerate, the state of a small increment
    /// usually lies within a few status changes of the last one. A search,
    /// not a proof: `why` (the reason the full enumeration was not made)
    /// stays the verdict when nothing is found.
    fn near<T>(
        &mut self,
        step: &Step<'_>,
        budget: usize,
        why: String,
        accept: &mut impl FnMut(ContactState) -> Option<T>,
    ) -> std::result::Result<T, Verdict> {
        let p = self.form.pairs.len();
        let nonlinear = self.form.nonlinear_thermal();
        // each assignment one dense solve of up to 3p + modes unknowns (Newton:
        // some twenty): no more of them than LOCAL_FLOPS buys
        let n = (3 * p + self.form.ops.a.ncols() + self.form.ops.n_thermal_modes()) as f64;
        let per = n.powi(3) / 3.0 * if nonlinear { 20.0 } else { 1.0 };
        let budget = budget.min((LOCAL_FLOPS / per).max(1.0) as usize);
        let radix = self.radix();
        let reference = self.sets.start(step);
        let digits: Vec<u64> = (0..p)
            .map(|i| match (reference.closed[i], reference.stick[i] || radix[i] == 2, reference.dir[i] > 0.0) {
                (false, _, _) => 0,
                (true, true, _) => 1,
                (true, false, true) => 2,
                (true, false, false) => 3,
            })
            .collect();
        let (mut visited, mut refused, mut found) = (0usize, 0usize, None);
        let mut digit = digits.clone();
        for dist in 0..=p {
            let stopped = for_each_change(&digits, &radix, dist, &mut digit, &mut |d: &[u64]| {
                visited += 1;
                let sets = from_digits(d);
                if let Some((f, check)) = self.solve_assignment(&sets, step, nonlinear) {
                    match accept(self.sets.state(&sets, f, &check, 1)) {
                        Some(t) => found = Some(t),
                        None => refused += 1,
                    }
                }
                found.is_some() || visited >= budget
            });
            if stopped {
                break;
            }
        }
        if let Some(t) = found {
            return Ok(t);
        }
        let also = if refused > 0 { format!(", {refused} of them fail the verification on the model") } else { String::new() };
        Err(Verdict::Unproven(format!(
            "{why}; none of the {visited} assignments nearest the previous statuses satisfies the contact conditions{also}"
        )))
    }

    /// One assignment's state if its equations' solution meets every
    /// inequality (to [`REL`]): linear laws by one solve (a singular system by
    /// its family's member that meets them), nonlinear ones by Newton's method.
    fn solve_assignment(
        &self,
        sets: &Sets,
        step: &Step<'_>,
        nonlinear: bool,
    ) -> Option<(super::active_set::Forces, super::active_set::Check)> {
        if self.heat_cannot_leave(sets, step) {
            return None;
        }
        if nonlinear {
            let starts = [(step.prev, PICARD), (None, PICARD), (None, 0)];
            for (k, &(start, picard)) in starts.iter().enumerate() {
                if k == 1 && step.prev.is_none() {
                    continue;
                }
                let Some(f) = self.sets.solve_fixed_nonlinear(sets, step, start, picard) else { continue };
                let check = self.sets.check(sets, &f, step, REL);
                if check.changes.is_empty() {
                    return Some((f, check));
                }
            }
            return None;
        }
        let f = match self.sets.solve_sets(sets, step) {
            Some(f) => f,
            None => match self.sets.solve_singular_family(sets, step, REL) {
                (f, true, _) => f,
                (_, false, _) => return None,
            },
        };
        let check = self.sets.check(sets, &f, step, REL);
        check.changes.is_empty().then_some((f, check))
    }

    /// Every assignment of open / stick / slip± to every pair.
    fn full<T>(
        &mut self,
        step: &Step<'_>,
        count: u64,
        accept: &mut impl FnMut(ContactState) -> Option<T>,
    ) -> std::result::Result<T, Verdict> {
        let p = self.form.pairs.len();
        let radix = self.radix();
        let (mut undecided, mut refused) = (0u64, 0u64);
        for code in 0..count {
            let sets = assignment(code, &radix);
            if self.heat_cannot_leave(&sets, step) {
                continue; // its heat balance has no solution: no state here
            }
            let (f, exact) = match self.sets.solve_sets(&sets, step) {
                Some(f) => (f, true),
                // a family of solutions: decided by the member it returns when
                // the conditions along its null space can be solved for
                None => match self.sets.solve_singular_family(&sets, step, REL) {
                    (_, false, _) => continue, // no solution of the equations: no state here
                    (f, true, invariant) => (f, invariant),
                },
            };
            let check = self.sets.check(&sets, &f, step, REL);
            if !check.changes.is_empty() {
                undecided += u64::from(!exact);
                continue;
            }
            match accept(self.sets.state(&sets, f, &check, 1)) {
                Some(t) => return Ok(t),
                None => refused += 1,
            }
        }
        let friction = !self.form.layout.fric.is_empty();
        let thermal = !self.form.layout.therm.is_empty();
        match (undecided, refused) {
            (0, 0) => Err(Verdict::Proven { count, thermal, friction, pairs: p }),
            (u, 0) => Err(Verdict::Unproven(format!(
                "{u} of the {count} status assignments have singular equations whose solutions could not all be checked"
            ))),
            (_, r) => Err(Verdict::Unproven(format!(
                "{r} of the {count} status assignments satisfy the contact conditions to {REL:.0e} but fail the verification on the model"
            ))),
        }
    }

    /// Every assignment as in [`Self::full`], each solved by Newton's method
    /// on the conductance laws within its fixed statuses (from the previous
    /// state and from zero, after fixed-point steps; from zero without). A search, not a proof: a fixed assignment's
    /// equations are nonlinear and may have roots Newton does not reach.
    fn full_nonlinear<T>(
        &mut self,
        step: &Step<'_>,
        count: u64,
        accept: &mut impl FnMut(ContactState) -> Option<T>,
    ) -> std::result::Result<T, Verdict> {
        let radix = self.radix();
        let mut refused = 0u64;
        for code in 0..count {
            let sets = assignment(code, &radix);
            let Some((f, check)) = self.solve_assignment(&sets, step, true) else { continue };
            match accept(self.sets.state(&sets, f, &check, 1)) {
                Some(t) => return Ok(t),
                None => refused += 1,
            }
        }
        Err(Verdict::Unproven(if refused > 0 {
            format!("{refused} of the {count} status assignments satisfy the contact conditions to {REL:.0e} but fail the verification on the model")
        } else {
            format!(
                "no root of the {count} status assignments' equations that Newton's method found satisfies the contact conditions; \
                 with a pressure- or gap-dependent conductance an assignment's equations are nonlinear and may have other roots, \
                 so this is no proof"
            )
        }))
    }

    /// Every status of the conducting pairs, the mechanical state by Lemke.
    fn thermal<T>(&mut self, step: &Step<'_>, accept: &mut impl FnMut(ContactState) -> Option<T>) -> std::result::Result<T, Verdict> {
        let (m, lay, r) = (self.form.m(), &self.form.layout, step.r);
        let h = lay.therm.len();
        let (mut inconclusive, mut refused) = (0usize, 0usize);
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
            self.mech.forget_basis();
            let Ok(sol) = self.mech.solve(step.increment, r, &q) else {
                inconclusive += 1;
                continue;
            };
            // closed by the values, so that a degenerate pair (P = 0 = D_n) fits either status
            let zs = sol.z[..lay.p].iter().chain(&step.lt.gap0).fold(0.0f64, |a, v| a.max(v.abs())).max(1e-300);
            let ws = sol.w[..lay.p].iter().fold(0.0f64, |a, v| a.max(v.abs())).max(1e-300);
            let fits = (0..h).all(|j| {
                let i = lay.therm[j];
                if closed[j] {
                    sol.z[i] <= REL * zs
                } else {
                    sol.w[i] <= REL * ws
                }
            });
            if !fits {
                continue;
            }
            let full = self.mech.full_solution(r, &sol, &q, &closed, sol.pivots, true);
            match accept(self.form.state(&full, step.lt, step.dt_prev)) {
                Some(t) => return Ok(t),
                None => refused += 1,
            }
        }
        let friction = !lay.fric.is_empty();
        if inconclusive == 0 && refused == 0 && !friction {
            return Err(Verdict::Proven { count: 1u64 << h, thermal: true, friction: false, pairs: h });
        }
        Err(Verdict::Unproven(if refused > 0 {
            format!("{refused} thermal statuses give states that fail the verification on the model")
        } else if inconclusive > 0 {
            format!("no consistent contact status among the 2^{h} statuses of the {h} conducting pairs, but {inconclusive} of them could not be decided (their mechanical LCP failed)")
        } else {
            format!(
                "no consistent contact status among the 2^{h} statuses of the {h} conducting pairs; with friction a status's \
                 mechanical state need not be unique, so this is no proof"
            )
        }))
    }
}

/// Assignment number `code`: per pair, in mixed radix (2 without friction,
/// 4 with), 0 open, 1 stick, 2 slip forward, 3 slip backward.
fn assignment(code: u64, radix: &[u64]) -> Sets {
    let mut c = code;
    let digits: Vec<u64> = radix
        .iter()
        .map(|&r| {
            let d = c % r;
            c /= r;
            d
        })
        .collect();
    from_digits(&digits)
}

/// Pair i's status as a digit (0 open, 1 stick, 2 slip forward, 3 backward).
fn from_digits(d: &[u64]) -> Sets {
    Sets {
        closed: d.iter().map(|&x| x > 0).collect(),
        stick: d.iter().map(|&x| x <= 1).collect(),
        dir: d.iter().map(|&x| if x == 3 { -1.0 } else { 1.0 }).collect(),
    }
}

/// Calls `f` with every assignment that differs from `reference` in exactly
/// `dist` pairs (each changed pair through its other digits), in `buf`,
/// until `f` returns true.
fn for_each_change(reference: &[u64], radix: &[u64], dist: usize, buf: &mut Vec<u64>, f: &mut impl FnMut(&[u64]) -> bool) -> bool {
    fn go(reference: &[u64], radix: &[u64], from: usize, left: usize, buf: &mut Vec<u64>, f: &mut impl FnMut(&[u64]) -> bool) -> bool {
        if left == 0 {
            return f(buf);
        }
        for i in from..reference.len() {
            if reference.len() - i < left {
                break;
            }
            for d in (0..radix[i]).filter(|&d| d != reference[i]) {
                buf[i] = d;
                if go(reference, radix, i + 1, left - 1, buf, f) {
                    buf[i] = reference[i];
                    return true;
                }
            }
            buf[i] = reference[i];
        }
        false
    }
    buf.copy_from_slice(reference);
    go(reference, radix, 0, dist, buf, f)
}

/// As a method of its own (`solver.method = "enumeration"`): the first
/// consistent assignment; the chain verifies it like any answer.
impl ContactMethod for Enumeration<'_> {
    fn solve(&mut self, step: &Step<'_>) -> Result<ContactState> {
        self.search(step, Some).map_err(|v| Error::NoState { increment: step.increment, verdict: v.to_string() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every assignment at distance d from the reference, each once: C(p, d)
    /// pair choices times the other digits of each chosen pair.
    #[test]
    fn changes_at_each_distance_are_every_assignment_once() {
        let radix = [4u64, 2, 4, 4, 2];
        let reference = [1u64, 0, 3, 2, 1];
        let mut seen = std::collections::HashSet::new();
        let mut buf = vec![0; radix.len()];
        for dist in 0..=radix.len() {
            let mut count = 0usize;
            for_each_change(&reference, &radix, dist, &mut buf, &mut |d: &[u64]| {
                let differ = d.iter().zip(&reference).filter(|(a, b)| a != b).count();
                assert_eq!(differ, dist);
                assert!(d.iter().zip(&radix).all(|(x, r)| x < r));
                assert!(seen.insert(d.to_vec()), "{d:?} twice");
                count += 1;
                false
            });
            assert_eq!(buf, reference, "the buffer is restored");
            assert!(count > 0);
        }
        assert_eq!(seen.len() as u64, radix.iter().product::<u64>(), "all distances together: every assignment");
        // stopping early
        let mut calls = 0;
        assert!(for_each_change(&reference, &radix, 2, &mut buf, &mut |_: &[u64]| {
            calls += 1;
            calls == 5
        }));
        assert_eq!(calls, 5);
    }

    #[test]
    fn assignment_digits_decode_in_mixed_radix() {
        let radix = [4u64, 2, 4];
        // code = d0 + 4 d1 + 8 d2: (3, 1, 2)
        let s = assignment(3 + 4 + 8 * 2, &radix);
        assert_eq!(s.closed, vec![true, true, true]);
        assert_eq!(s.stick, vec![false, true, false]);
        assert_eq!(s.dir, vec![-1.0, 1.0, 1.0]);
        let s = assignment(0, &radix);
        assert_eq!(s.closed, vec![false; 3]);
    }
}
