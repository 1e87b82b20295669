//! One increment, solved without giving up on a solvable scene.
//!
//! The chosen method solves first. A state is accepted only when it passes
//! the verification on the model ([`super::verify`]); when the method fails
//! or its state is refused, the fallbacks try in turn — Lemke from a cold
//! start (no basis carried from the previous increment), the exact
//! active-set method, the staggered iteration — each verified like any
//! answer. With the default method and at least `active_set_pairs` contact
//! pairs the active set solves first and Lemke follows (measured: from ~500
//! pairs it is the faster, and past ~1750 Lemke's basis drifts). The
//! fallbacks are built at their first use, each checked against the memory
//! limit then. When every method fails, the increment is cut back: split in two
//! halves (amplitudes interpolated linearly between the increments' ends),
//! each half solved the same way, down to `max_cutbacks` halvings; only the
//! user's increments are reported, with the number of sub-increments they
//! took. Friction is path-dependent, so a cut-back increment follows a finer
//! load path than the user's: its state is the one that path reaches
//! (docs/stability.md). When nothing works, the error is the chosen method's,
//! with what else was tried and, for small thermal problems, whether a
//! consistent contact status exists at all ([`super::diagnosis`]).

use super::options::{Method, SolveOptions};
use super::{Increment, Problem};
use crate::contact::{lcp_rhs, load_terms, ContactState, Formulation, LoadTerms};
use crate::error::{Error, Result};
use crate::load::HistoryPoint;
use crate::memory::Budget;
use crate::methods::active_set::ActiveSet;
use crate::methods::conductance::ConductanceIteration;
use crate::methods::enumeration::{Enumeration, Verdict};
use crate::methods::lemke::Lemke;
use crate::methods::penalty::Penalty;
use crate::methods::seeded::PenaltySeeded;
use crate::methods::staggered::Staggered;
use crate::methods::{ContactMethod, Step};

/// The chosen method and its fallbacks, each built once per solve.
pub(super) struct Chain<'f> {
    methods: Vec<(&'static str, Box<dyn ContactMethod + 'f>)>,
    max_cutbacks: usize,
    /// Whether the fallbacks, the cutbacks and the enumeration run.
    fallback: bool,
    /// Their time per increment (`SolveOptions::fallback_seconds`), counted
    /// from the chosen method's failure; `deadline` is set then.
    budget: f64,
    deadline: Option<std::time::Instant>,
    timed_out: bool,
}

/// What the load loop carries from one (sub-)increment to the next.
pub(super) struct Carry {
    pub prev: Option<ContactState>,
    pub dt_prev: Vec<f64>,
    /// Amplitudes at the end of the last solved (sub-)increment.
    pub amps: Vec<f64>,
    pub time: f64,
}

impl Carry {
    /// The carry after `inc`, solved at `at`.
    fn move_to(&mut self, inc: &Increment, at: &HistoryPoint) {
        self.dt_prev.clone_from(&inc.contact.delta_t);
        self.prev = Some(inc.contact.clone());
        self.amps.clone_from(&at.amps);
        self.time = at.time;
    }
}

/// A method of the chain built at its first call: most increments never
/// reach the fallbacks, and their dense matrices (an LCP matrix and its
/// basis inverse, n² each) are checked against the memory limit only then.
struct Deferred<'f> {
    make: Option<Box<dyn FnOnce() -> Box<dyn ContactMethod + 'f> + 'f>>,
    bytes: f64,
    budget: Budget,
    what: &'static str,
    built: Option<Box<dyn ContactMethod + 'f>>,
}

impl ContactMethod for Deferred<'_> {
    fn solve(&mut self, step: &Step<'_>) -> Result<ContactState> {
        if self.built.is_none() {
            self.budget.check(self.bytes, || format!("the dense matrices of the {} method", self.what))?;
            self.built = self.make.take().map(|make| make());
        }
        self.built.as_mut().expect("built above").solve(step)
    }
}

/// Which method a chain entry is, for its memory estimate.
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    /// Lemke, the conductance iteration, the staggered method: the LCP
    /// matrix (or its mechanical block), its scaled copy and a basis inverse.
    Lcp,
    /// The dense set system, its reference copies and factors.
    ActiveSet,
    /// The penalty's dense Newton system and its factors.
    Penalty,
}

/// Bytes a method's dense matrices take (its own, beyond the set-up's).
fn method_bytes(kind: Kind, form: &Formulation<'_>) -> f64 {
    let p = form.pairs.len();
    let extra = form.ops.a.ncols() + form.ops.n_thermal_modes();
    let sq = |n: usize| 8.0 * (n as f64) * (n as f64);
    match kind {
        Kind::Lcp => 3.0 * sq(form.layout.n()),
        // the system, its two blocks' references and LU factors, one update's work
        Kind::ActiveSet => 4.0 * sq(3 * p + extra),
        Kind::Penalty => 3.0 * sq(3 * p + extra),
    }
}

impl<'f> Chain<'f> {
    /// The methods for `opt`, the chosen one first (built now, within the
    /// memory left by the set-up: `budget`); the fallbacks are built when
    /// first needed. With the default method and the fallback on, a problem
    /// of at least `opt.active_set_pairs` pairs starts with the active set.
    pub fn new(form: &'f Formulation<'f>, opt: &SolveOptions, budget: &Budget) -> Result<Self> {
        let nonlinear = form.nonlinear_thermal();
        let unsupported = |what: &str| Error::Input {
            what: format!(
                "the {what} method supports perfect and constant-conductance thermal contact only; \
                 use lemke or staggered for pressure- or gap-dependent conductances"
            ),
        };
        let (lcp, max_iter) = (opt.lcp.clone(), opt.max_iterations);
        type Make<'f> = Box<dyn FnOnce() -> Box<dyn ContactMethod + 'f> + 'f>;
        let lemke = |warm: bool| -> Make<'f> {
            let (lcp, cond, pairing) = (lcp.clone(), opt.conductance.clone(), opt.pairing);
            if nonlinear {
                Box::new(move || Box::new(ConductanceIteration::new(form, &lcp, &cond, warm)))
            } else {
                Box::new(move || Box::new(Lemke::new(form, &lcp, warm, pairing)))
            }
        };
        let active_set = || -> Make<'f> { Box::new(move || Box::new(ActiveSet::new(form, max_iter))) };
        let staggered = |warm: bool| -> Make<'f> {
            let lcp = lcp.clone();
            Box::new(move || Box::new(Staggered::new(form, &lcp, warm, max_iter)))
        };
        let fallback = opt.fallback && opt.pairing && opt.method != Method::Penalty;
        let large = fallback && opt.method == Method::Lemke && form.pairs.len() >= opt.active_set_pairs;
        let mut entries: Vec<(&'static str, Kind, Make<'f>)> = match opt.method {
            Method::Lemke if large => vec![("active set", Kind::ActiveSet, active_set()), ("lemke", Kind::Lcp, lemke(opt.warm_start))],
            Method::Lemke => vec![("lemke", Kind::Lcp, lemke(opt.warm_start))],
            Method::Staggered if nonlinear => vec![("staggered", Kind::Lcp, lemke(opt.warm_start))],
            Method::Staggered => vec![("staggered", Kind::Lcp, staggered(opt.warm_start))],
            Method::Penalty if nonlinear => return Err(unsupported("penalty")),
            Method::Penalty => {
                let pen = opt.penalty.clone();
                vec![(
                    "penalty",
                    Kind::Penalty,
                    Box::new(move || Box::new(Penalty::new(form, &pen, max_iter)) as Box<dyn ContactMethod + 'f>),
                )]
            }
            Method::ActiveSet => vec![("active set", Kind::ActiveSet, active_set())],
            Method::Enumeration => {
                vec![("enumeration", Kind::Lcp, Box::new(move || Box::new(Enumeration::new(form)) as Box<dyn ContactMethod + 'f>))]
            }
        };
        // the penalty method is an approximation of its own: no exact fallback
        // replaces its answers; without the pairing the answer is meant to show
        // what goes wrong
        if fallback {
            if opt.method != Method::Lemke || opt.warm_start || large {
                entries.push(("lemke from a cold start", Kind::Lcp, lemke(false)));
            }
            if opt.method != Method::ActiveSet && !large {
                entries.push(("active set", Kind::ActiveSet, active_set()));
            }
            if !nonlinear {
                if opt.method != Method::Staggered {
                    entries.push(("staggered", Kind::Lcp, staggered(false)));
                }
                let pen = opt.penalty.clone();
                entries.push((
                    "active set from the penalty's statuses",
                    Kind::Penalty,
                    Box::new(move || Box::new(PenaltySeeded::new(form, &pen, max_iter)) as Box<dyn ContactMethod + 'f>),
                ));
            }
        }
        let mut methods: Vec<(&'static str, Box<dyn ContactMethod + 'f>)> = Vec::with_capacity(entries.len());
        for (k, (name, kind, make)) in entries.into_iter().enumerate() {
            let bytes = method_bytes(kind, form);
            let fits = budget.check(bytes, || format!("the dense matrices of the {name} method"));
            if k == 0 && (fits.is_ok() || !fallback) {
                // the chosen method, built now; alone, it must fit or the solve stops here
                fits?;
                methods.push((name, make()));
            } else {
                // a fallback, or a chosen method too large for the limit: built when
                // reached, and then a failed attempt if it still does not fit
                let d = Deferred { make: Some(make), bytes, budget: budget.clone(), what: name, built: None };
                methods.push((name, Box::new(d)));
            }
        }
        let max_cutbacks = if opt.fallback && opt.pairing { opt.max_cutbacks } else { 0 };
        Ok(Chain { methods, max_cutbacks, fallback, budget: opt.fallback_seconds, deadline: None, timed_out: false })
    }
}

/// How a cut-back attempt failed: an input error ends the solve at once.
enum Fail {
    Input(Error),
    Exhausted,
}

/// The outcome of the chain at one point.
enum Attempt {
    Solved(Increment, &'static str),
    Input(Error),
    Failed,
}

impl Problem {
    /// The load terms and r of the point `at` after `carry`.
    fn point_lcp(
        &self,
        form: &Formulation<'_>,
        affine: &super::solve::AffineLoads,
        at: &HistoryPoint,
        carry: &Carry,
    ) -> (LoadTerms, Vec<f64>) {
        let (ubar, tbar) = affine.values(&at.amps);
        let h: Vec<f64> = self.bodies.iter().flat_map(|b| b.mode_loads(&at.amps)).collect();
        let mut lt = load_terms(&self.pairs, &self.contact, &self.positions, &ubar, &tbar, h, &at.amps);
        lt.heat_in = self.heat_inputs(&at.amps);
        let r = lcp_rhs(&form.layout, &lt, &carry.dt_prev);
        (lt, r)
    }

    /// Tries every method of the chain at `at`; the first verified state wins.
    #[allow(clippy::too_many_arguments)]
    fn try_chain(
        &self,
        k: usize,
        form: &Formulation<'_>,
        chain: &mut Chain<'_>,
        at: &HistoryPoint,
        lt: &LoadTerms,
        r: &[f64],
        carry: &Carry,
        friction: &[bool],
        opt: &SolveOptions,
        tried: &mut Vec<(String, Error)>,
        part: &str,
    ) -> Attempt {
        // the methods' own time, the refused attempts' included: recovery and
        // verification are the load loop's recovery stage (`Timings::recovery`)
        let mut spent = 0.0;
        for (name, method) in chain.methods.iter_mut() {
            if chain.deadline.is_some_and(|d| std::time::Instant::now() > d) {
                chain.timed_out = true;
                return Attempt::Failed;
            }
            let t = std::time::Instant::now();
            let solved = method.solve(&Step { increment: k, lt, r, dt_prev: &carry.dt_prev, prev: carry.prev.as_ref() });
            spent += t.elapsed().as_secs_f64();
            let out = solved.and_then(|state| {
                let mut inc = self.recover(at, state);
                inc.lcp_seconds = spent;
                self.verify_state(k, at, &inc, lt, form.mu, friction, opt.method)?;
                Ok(inc)
            });
            match out {
                Ok(inc) => return Attempt::Solved(inc, name),
                // input errors are the caller's, not the method's; a penalty's
                // penetration is its own at this load, whatever the path
                Err(e @ (Error::Input { .. } | Error::Option { .. } | Error::Penetration { .. })) => return Attempt::Input(e),
                // a fallback too large for the memory limit (`Deferred`) is an
                // attempt that failed: the chosen method was checked before the
                // first increment
                Err(e) => {
                    tried.push((format!("{name}{part}"), e));
                    if chain.deadline.is_none() {
                        chain.deadline = Some(std::time::Instant::now() + std::time::Duration::from_secs_f64(chain.budget));
                    }
                }
            }
        }
        Attempt::Failed
    }

    /// Solves increment `k` from `carry` to the history point `at`: the chain,
    /// then up to `max_cutbacks` halvings; on success `carry` moves to `at`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn solve_increment(
        &self,
        k: usize,
        form: &Formulation<'_>,
        affine: &super::solve::AffineLoads,
        chain: &mut Chain<'_>,
        at: &HistoryPoint,
        carry: &mut Carry,
        friction: &[bool],
        opt: &SolveOptions,
    ) -> Result<Increment> {
        let mut tried = Vec::new();
        let depth = chain.max_cutbacks;
        chain.deadline = None;
        chain.timed_out = false;
        match self.advance(k, form, affine, chain, at, carry, friction, opt, depth, &mut tried) {
            Ok(s) => Ok(s),
            Err(Fail::Input(e)) => Err(e),
            Err(Fail::Exhausted) if !chain.fallback || opt.method == Method::Enumeration || chain.timed_out => {
                let e = self.unsolved(k, form.mu, None, &mut tried);
                Err(if chain.timed_out { timed_out(e, chain.budget) } else { e })
            }
            Err(Fail::Exhausted) => {
                // the last resort, at the user's increment: every contact status
                let (lt, r) = self.point_lcp(form, affine, at, carry);
                let step = Step { increment: k, lt: &lt, r: &r, dt_prev: &carry.dt_prev, prev: carry.prev.as_ref() };
                let t = std::time::Instant::now();
                let found = Enumeration::new(form).search(&step, |state| {
                    let mut inc = self.recover(at, state);
                    inc.lcp_seconds = t.elapsed().as_secs_f64();
                    self.verify_state(k, at, &inc, &lt, form.mu, friction, opt.method).ok().map(|_| inc)
                });
                match found {
                    Ok(mut inc) => {
                        inc.contact.stats.method = "enumeration";
                        carry.move_to(&inc, at);
                        Ok(inc)
                    }
                    Err(verdict) => Err(self.unsolved(k, form.mu, Some(verdict), &mut tried)),
                }
            }
        }
    }

    /// [`Problem::solve_increment`] at cutback depth `depth`.
    #[allow(clippy::too_many_arguments)]
    fn advance(
        &self,
        k: usize,
        form: &Formulation<'_>,
        affine: &super::solve::AffineLoads,
        chain: &mut Chain<'_>,
        at: &HistoryPoint,
        carry: &mut Carry,
        friction: &[bool],
        opt: &SolveOptions,
        depth: usize,
        tried: &mut Vec<(String, Error)>,
    ) -> std::result::Result<Increment, Fail> {
        let (lt, r) = self.point_lcp(form, affine, at, carry);
        if !self.modes.is_empty() {
            self.check_equilibrium(k, form.mu, &lt.h).map_err(Fail::Input)?;
        }
        let part = if depth == chain.max_cutbacks {
            String::new()
        } else {
            format!(" on 1/{} of the increment", 1usize << (chain.max_cutbacks - depth))
        };
        match self.try_chain(k, form, chain, at, &lt, &r, carry, friction, opt, tried, &part) {
            Attempt::Solved(mut inc, name) => {
                inc.contact.stats.method = name;
                carry.move_to(&inc, at);
                return Ok(inc);
            }
            Attempt::Input(e) => return Err(Fail::Input(e)),
            Attempt::Failed => {}
        }
        if depth == 0 || chain.timed_out {
            return Err(Fail::Exhausted);
        }
        // cut back: two halves, amplitudes interpolated linearly
        let mid = HistoryPoint {
            time: 0.5 * (carry.time + at.time),
            step: at.step,
            amps: carry.amps.iter().zip(&at.amps).map(|(a, b)| 0.5 * (a + b)).collect(),
        };
        let saved = (carry.prev.clone(), carry.dt_prev.clone(), carry.amps.clone(), carry.time);
        let halves = self.advance(k, form, affine, chain, &mid, carry, friction, opt, depth - 1, tried).and_then(|a| {
            let b = self.advance(k, form, affine, chain, at, carry, friction, opt, depth - 1, tried)?;
            Ok((a, b))
        });
        match halves {
            Ok((a, mut b)) => {
                let s = &mut b.contact.stats;
                s.sub_increments += a.contact.stats.sub_increments;
                s.pivots += a.contact.stats.pivots;
                b.lcp_seconds += a.lcp_seconds;
                Ok(b)
            }
            Err(e) => {
                (carry.prev, carry.dt_prev, carry.amps, carry.time) = saved;
                Err(e)
            }
        }
    }

    /// The error of an increment nothing solved: the chosen method's, with
    /// what else was tried, the enumeration's verdict and what to try.
    fn unsolved(&self, k: usize, mu: f64, verdict: Option<Verdict>, tried: &mut Vec<(String, Error)>) -> Error {
        if tried.is_empty() {
            return Error::Verification { increment: k, detail: "no method could be tried".into() };
        }
        // a method that cannot take the scene says nothing about it: the first
        // one that tried speaks (a trapped heat first: it is the scene's fault)
        let speaks = tried
            .iter()
            .position(|(_, e)| matches!(e, Error::HeatTrapped { .. }))
            .or_else(|| tried.iter().position(|(_, e)| !matches!(e, Error::Unsupported { .. })))
            .unwrap_or(0);
        let (_, first) = tried.remove(speaks);
        let also = summarise(tried);
        let hint = advice(&first, verdict.as_ref(), !self.modes.is_empty());
        let diagnosis = verdict.map(|v| v.to_string());
        Error::Unsolved { increment: k, mu, primary: Box::new(first), tried: also, diagnosis, hint }
    }
}

/// `e` with the note that the fallbacks stopped at their time limit.
fn timed_out(e: Error, budget: f64) -> Error {
    let budget = if budget >= 0.01 { format!("{budget}") } else { format!("{budget:e}") };
    match e {
        Error::Unsolved { increment, mu, primary, tried, diagnosis, hint } => Error::Unsolved {
            increment,
            mu,
            primary,
            tried,
            diagnosis,
            hint: format!(
                "the fallbacks stopped at their time limit (solver.fallback_seconds = {budget} s) before trying everything; {hint}"
            ),
        },
        e => e,
    }
}

/// The other attempts in a few words: each method's failure at the full
/// increment, then the cutbacks as one line (their messages repeat).
fn summarise(tried: &[(String, Error)]) -> Vec<String> {
    let mut out: Vec<String> =
        tried.iter().filter(|(n, _)| !n.contains(" of the increment")).map(|(n, e)| format!("{n} ({})", short(e))).collect();
    let cut: Vec<&String> = tried.iter().map(|(n, _)| n).filter(|n| n.contains(" of the increment")).collect();
    if let Some(deepest) =
        cut.iter().filter_map(|n| n.rsplit_once(" on 1/")).filter_map(|(_, d)| d.split(' ').next()?.parse::<usize>().ok()).max()
    {
        out.push(format!("every method again on halves of the increment down to 1/{deepest} ({} attempts)", cut.len()));
    }
    out
}

/// What the user can try, from the failure and the verdict.
fn advice(first: &Error, verdict: Option<&Verdict>, free_modes: bool) -> String {
    use crate::lcp::LcpFailure as F;
    // the enumeration as the chosen method carries its verdict in its error
    let barber = matches!(first, Error::NoState { verdict, .. } if verdict.starts_with("proven") && verdict.contains("Barber"));
    let barber = barber || matches!(verdict, Some(Verdict::Proven { thermal: true, .. }));
    match verdict {
        _ if barber => "try a thermal contact law whose conductance vanishes with the pressure \
             (scene: [contact.pairs.thermal] law = \"conductance\" with h0, p0, m; Python: add_pairs(thermal=...); docs/stability.md)"
            .into(),
        Some(Verdict::Proven { .. }) if free_modes => "the loads on the free rigid-body motions cannot be carried by the contact: \
             raise mu, reduce the tangential load, or support the body"
            .into(),
        Some(Verdict::Proven { .. }) => "check the loads and the contact geometry (the normals, the initial gaps)".into(),
        _ => match first {
            // the scene has a pressure- or gap-dependent law already
            Error::ConductanceIteration { .. } => "use more increments (load.increments), a larger solver.max_thermal_iterations, \
                 or a conductance law that varies less steeply with the pressure (contact.pairs.thermal)"
                .into(),
            Error::HeatTrapped { .. } => "check that the body is pressed onto its partner at this load (the initial gaps, the loads), \
                 or fix its temperature somewhere (a prescribed temperature or convection)"
                .into(),
            Error::Lcp { failure: F::PivotLimit { .. }, .. } => "raise solver.max_pivots, or use more increments".into(),
            Error::Lcp { failure: F::RayTermination { .. }, .. } => {
                "check that the bodies are pushed together and not into each other (the normals' direction, the initial gaps); \
                 use more increments or solver.method = \"active_set\""
                    .into()
            }
            _ => "use more increments (load.increments), another solver.method, or, for thermal contact, \
                  a conductance law (contact.pairs.thermal)"
                .into(),
        },
    }
}

/// An error's message without its "increment k: " prefix.
fn short(e: &Error) -> String {
    let s = e.to_string();
    match s.split_once(": ") {
        Some((head, rest)) if head.starts_with("increment ") => rest.to_string(),
        _ => s,
    }
}

/// What the load loop carries before the first increment: no state, no
/// tangential displacement, the history's amplitudes at time 0.
pub(super) fn carry_start(p: usize, amps0: Vec<f64>) -> Carry {
    Carry { prev: None, dt_prev: vec![0.0; p], amps: amps0, time: 0.0 }
}
