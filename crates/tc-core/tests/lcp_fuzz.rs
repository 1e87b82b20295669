//! Fuzzing the LCP solver with proptest (cargo fuzz needs a nightly
//! toolchain; this runs on stable): random M and r — dense, PSD, P-matrices,
//! zero and duplicated rows/columns, rank-deficient, with entries scaled from
//! 1e-12 to 1e12 (whole matrix and row by row), random pairing groups with
//! block-triangular follower rows. Every solve must end, within its pivot
//! limit, in a solution that passes `lcp::verify` again, or in a typed
//! `LcpFailure` — never a panic. Then LCPs that always have a solution
//! (P-matrices at any scale) must solve, and warm starts from a previous
//! basis factor must end verified or typed.
//!
//! Case counts are proptest's defaults or below, so that this file runs in a
//! few seconds within `cargo test -p tc-core`.

use std::panic::{catch_unwind, AssertUnwindSafe};

use faer::Mat;
use proptest::prelude::*;
use tc_core::lcp::{self, solve, Lcp, LcpFailure, LcpOptions, LcpSolution};

mod common;
use common::rng::Rng;

// --------------------------------------------------------------------------
// (a) the LCP solver
// --------------------------------------------------------------------------

/// Matrix families of the fuzzer.
#[derive(Debug, Clone, Copy)]
enum Family {
    Dense,
    Psd,
    PMatrix,
    RankDeficient,
    DuplicateRows,
    DuplicateCols,
    ZeroRowsCols,
    Diagonal,
    /// Contact-like: a PSD flexibility block, friction-cone rows T⁻ = 2μP − T⁺.
    FrictionLike,
}

const FAMILIES: [Family; 9] = [
    Family::Dense,
    Family::Psd,
    Family::PMatrix,
    Family::RankDeficient,
    Family::DuplicateRows,
    Family::DuplicateCols,
    Family::ZeroRowsCols,
    Family::Diagonal,
    Family::FrictionLike,
];

fn matrix(fam: Family, n: usize, g: &mut Rng) -> Mat<f64> {
    let dense = |g: &mut Rng| Mat::from_fn(n, n, |_, _| g.f());
    match fam {
        Family::Dense => dense(g),
        Family::Psd | Family::RankDeficient => {
            let k = if matches!(fam, Family::Psd) { n } else { 1 + g.below(n.max(2) - 1) };
            let a: Vec<f64> = (0..n * k).map(|_| g.f()).collect();
            Mat::from_fn(n, n, |i, j| (0..k).map(|l| a[i * k + l] * a[j * k + l]).sum())
        }
        Family::PMatrix => {
            let mut m = dense(g);
            for i in 0..n {
                let s: f64 = (0..n).filter(|&j| j != i).map(|j| m[(i, j)].abs()).sum();
                m[(i, i)] = s + 0.1 + g.f().abs();
            }
            m
        }
        Family::DuplicateRows => {
            let mut m = dense(g);
            let (a, b) = (g.below(n), g.below(n));
            for j in 0..n {
                m[(b, j)] = m[(a, j)];
            }
            m
        }
        Family::DuplicateCols => {
            let mut m = dense(g);
            let (a, b) = (g.below(n), g.below(n));
            for i in 0..n {
                m[(i, b)] = m[(i, a)];
            }
            m
        }
        Family::ZeroRowsCols => {
            let mut m = dense(g);
            let a = g.below(n);
            for j in 0..n {
                m[(a, j)] = 0.0;
            }
            let b = g.below(n);
            for i in 0..n {
                m[(i, b)] = 0.0;
            }
            m
        }
        Family::Diagonal => Mat::from_fn(n, n, |i, j| if i == j { g.f() } else { 0.0 }),
        Family::FrictionLike => {
            // unknowns [P (p) | T⁺ (p)], rows [D_n (p) | T⁻ (p)] with T⁻ = 2μP − T⁺
            let p = n / 2;
            let a: Vec<f64> = (0..p * p).map(|_| g.f()).collect();
            let mu = g.f().abs();
            let mut m = Mat::<f64>::zeros(n, n);
            for i in 0..p {
                for j in 0..p {
                    m[(i, j)] = (0..p).map(|l| a[i * p + l] * a[j * p + l]).sum::<f64>() + if i == j { 0.05 } else { 0.0 };
                    m[(i, p + j)] = 0.3 * g.f();
                }
                m[(p + i, i)] = 2.0 * mu;
                m[(p + i, p + i)] = -1.0;
            }
            for i in 2 * p..n {
                m[(i, i)] = 1.0; // odd n: one plain row
            }
            m
        }
    }
}

/// Pairing groups (leader, follower) and the block-triangular follower rows they need.
fn pairing(m: &mut Mat<f64>, g: &mut Rng, count: usize) -> Vec<(usize, usize)> {
    let n = m.nrows();
    let mut idx: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        idx.swap(i, g.below(i + 1));
    }
    let groups: Vec<(usize, usize)> = (0..count.min(n / 2)).map(|k| (idx[2 * k], idx[2 * k + 1])).collect();
    let follower: Vec<bool> = (0..n).map(|i| groups.iter().any(|gr| gr.1 == i)).collect();
    for i in (0..n).filter(|&i| follower[i]) {
        for j in (0..n).filter(|&j| !follower[j]) {
            m[(i, j)] = 0.0;
        }
        // the thermal block of the paper is negative definite: keep that shape most of the time
        if g.f() < 0.6 {
            m[(i, i)] = -(m[(i, i)].abs() + 0.5);
        }
    }
    groups
}

#[derive(Debug)]
struct Case {
    m: Mat<f64>,
    r: Vec<f64>,
    groups: Vec<(usize, usize)>,
    opt: LcpOptions,
    start: Option<Vec<bool>>,
}

fn make_case(fam: Family, n: usize, seed: u64, mscale: i32, rscale: i32, row_scales: bool, zero_frac: f64, n_groups: usize) -> Case {
    let mut g = Rng::new(seed);
    let mut m = matrix(fam, n, &mut g);
    let groups = pairing(&mut m, &mut g, n_groups);
    let s = 10f64.powi(mscale);
    for j in 0..n {
        for i in 0..n {
            m[(i, j)] *= s;
        }
    }
    if row_scales {
        // each row (and column) at its own scale in 1e-12..1e12: equilibration must cope
        for i in 0..n {
            let (a, b) = (g.scale(-12, 12), g.scale(-12, 12));
            for j in 0..n {
                m[(i, j)] *= a;
                m[(j, i)] *= b;
            }
        }
    }
    let rs = 10f64.powi(rscale);
    let r: Vec<f64> = (0..n)
        .map(|_| {
            if g.f().abs() < zero_frac {
                0.0
            } else if row_scales {
                g.f() * g.scale(-12, 12)
            } else {
                g.f() * rs
            }
        })
        .collect();
    let opt = LcpOptions {
        max_pivots: if g.f() < -0.8 { Some(1 + g.below(3 * n)) } else { None },
        max_restarts: if g.f() < -0.8 { Some(g.below(4)) } else { None },
        ..Default::default()
    };
    let start = if g.f() < -0.5 { Some((0..n).map(|_| g.f() > 0.0).collect()) } else { None };
    Case { m, r, groups, opt, start }
}

fn pivot_budget(c: &Case) -> usize {
    let n = c.r.len();
    let per_run = c.opt.max_pivots.unwrap_or(50 * n + 100) + 4;
    // a warm start that fails falls back to a cold start with a fresh budget
    if c.start.is_some() {
        2 * per_run
    } else {
        per_run
    }
}

/// Runs one case: Ok(()) when it ended verified or typed; Err(text) on a panic or a wrong answer.
fn run_lcp(c: &Case) -> Result<Option<LcpSolution>, String> {
    let out = catch_unwind(AssertUnwindSafe(|| solve(&Lcp { m: &c.m, r: &c.r, groups: &c.groups }, c.start.as_deref(), &c.opt)));
    let n = c.r.len();
    let budget = pivot_budget(c);
    match out {
        Err(p) => {
            let what = p.downcast_ref::<String>().cloned().or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string())).unwrap_or_default();
            Err(format!("panic: {what}"))
        }
        Ok(Ok(sol)) => {
            let followers: Vec<bool> = (0..n).map(|i| c.groups.iter().any(|g| g.1 == i)).collect();
            let (res, z, _) = lcp::verify(&c.m, &c.r, &sol.w, &followers);
            if !(res <= c.opt.verify_tol) {
                return Err(format!("returned a solution with residual {res:e} on re-verification"));
            }
            if sol.w.len() != n || sol.z.len() != n || sol.basis.len() != n {
                return Err("solution vectors have the wrong length".into());
            }
            if sol.pivots > budget {
                return Err(format!("{} pivots, above the budget {budget}", sol.pivots));
            }
            for &(a, b) in &c.groups {
                if sol.basis[a] != sol.basis[b] {
                    return Err(format!("pairing broken: group ({a}, {b})"));
                }
            }
            for i in 0..n {
                if !sol.w[i].is_finite() || !sol.z[i].is_finite() {
                    return Err(format!("non-finite w or z at {i}"));
                }
                if (z[i] - sol.z[i]).abs()
                    > 1e-6 * (1.0 + z[i].abs().max(sol.z[i].abs())) * (1.0 + c.r.iter().fold(0.0f64, |a, v| a.max(v.abs())))
                {
                    return Err(format!("z[{i}] = {} but M w + r = {}", sol.z[i], z[i]));
                }
            }
            Ok(Some(sol))
        }
        Ok(Err(e)) => {
            let pivots = match &e {
                LcpFailure::RayTermination { pivots, .. }
                | LcpFailure::PivotLimit { pivots }
                | LcpFailure::Cycling { pivots, .. }
                | LcpFailure::RestartLimit { pivots, .. }
                | LcpFailure::SingularSwap { pivots, .. } => Some(*pivots),
                LcpFailure::Input { reason } => return Err(format!("valid input rejected: {reason}")),
                LcpFailure::Verification { .. } => None,
            };
            if let Some(p) = pivots {
                if p > budget {
                    return Err(format!("{e}: {p} pivots, above the budget {budget}"));
                }
            }
            // the message must render (it is what users see)
            let _ = e.to_string();
            Ok(None)
        }
    }
}

fn family() -> impl Strategy<Value = Family> {
    (0usize..FAMILIES.len()).prop_map(|i| FAMILIES[i])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    /// Any LCP: verified solution or typed failure, never a panic, within the pivot budget.
    #[test]
    fn lcp_random_ends_verified_or_typed(
        fam in family(), n in 1usize..11, seed in any::<u64>(),
        mscale in -12i32..=12, rscale in -12i32..=12, row_scales in any::<bool>(),
        zero_frac in 0.0f64..0.7, n_groups in 0usize..4,
    ) {
        let c = make_case(fam, n, seed, mscale, rscale, row_scales, zero_frac, n_groups);
        if let Err(e) = run_lcp(&c) {
            prop_assert!(false, "{fam:?} n={n} seed={seed} mscale={mscale} rscale={rscale} row_scales={row_scales}: {e}\n{c:?}");
        }
    }

    /// Malformed LCP input is an `LcpFailure::Input`, never a panic.
    #[test]
    fn lcp_malformed_input_is_typed(n in 1usize..6, seed in any::<u64>(), what in 0usize..6) {
        let mut g = Rng::new(seed);
        let mut m = matrix(Family::PMatrix, n, &mut g);
        let mut r: Vec<f64> = (0..n).map(|_| g.f()).collect();
        let mut groups = vec![];
        let mut start = None;
        match what {
            0 => m[(g.below(n), g.below(n))] = f64::NAN,
            1 => r[g.below(n)] = if g.f() > 0.0 { f64::INFINITY } else { f64::NEG_INFINITY },
            2 => r.push(1.0),
            3 => groups.push((0, n + g.below(3))),
            4 => {}
            _ => start = Some(vec![true; n + 1]),
        }
        if what == 4 {
            let a = g.below(n);
            groups = vec![(a, a)];
        }
        let out = catch_unwind(AssertUnwindSafe(|| solve(&Lcp { m: &m, r: &r, groups: &groups }, start.as_deref(), &LcpOptions::default())));
        match out {
            Err(_) => prop_assert!(false, "panic on malformed input {what}"),
            Ok(Err(LcpFailure::Input { .. })) => {}
            Ok(other) => prop_assert!(false, "malformed input {what} not rejected: {other:?}"),
        }
    }
}

// --------------------------------------------------------------------------
// probes: LCPs that always have a solution
// --------------------------------------------------------------------------

/// Outcome of `solve` on an LCP that has a solution: Ok, or the failure's text.
fn must_solve(m: &Mat<f64>, r: &[f64]) -> Result<LcpSolution, String> {
    match catch_unwind(AssertUnwindSafe(|| solve(&Lcp { m, r, groups: &[] }, None, &LcpOptions::default()))) {
        Err(_) => Err("panic".into()),
        Ok(Err(e)) => Err(e.to_string()),
        Ok(Ok(s)) => Ok(s),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    /// P-matrix LCPs (unique solution), M at any scale 1e-12..1e12 and r within
    /// 1e6 of sqrt(|M|) (what equilibration brings to O(1)): Lemke must solve them.
    #[test]
    fn lcp_p_matrices_at_one_scale_solve(n in 1usize..11, seed in any::<u64>(), mscale in -12i32..=12, rrel in -6i32..=6) {
        p_matrix_case(n, seed, mscale, mscale / 2 + rrel)?;
    }

    /// The same with r below 1e-8 of sqrt(|M|): a solvable LCP rejected with a
    /// Verification failure. See `lcp_tiny_negative_r_entry_is_rejected`.
    #[test]
    fn lcp_p_matrices_with_small_r_solve(n in 1usize..11, seed in any::<u64>(), mscale in -12i32..=12, rrel in -14i32..=-8) {
        p_matrix_case(n, seed, mscale, mscale / 2 + rrel)?;
    }
}

fn p_matrix_case(n: usize, seed: u64, mscale: i32, rscale: i32) -> Result<(), TestCaseError> {
    {
        let mut g = Rng::new(seed);
        let mut m = matrix(Family::PMatrix, n, &mut g);
        let s = 10f64.powi(mscale);
        for j in 0..n {
            for i in 0..n {
                m[(i, j)] *= s;
            }
        }
        let r: Vec<f64> = (0..n).map(|_| g.f() * 10f64.powi(rscale)).collect();
        let out = must_solve(&m, &r);
        prop_assert!(out.is_ok(), "n={n} seed={seed} mscale={mscale} rscale={rscale}: {}", out.err().unwrap());
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    /// P-matrix LCPs whose rows (and r) have different scales, 1e-12..1e12: they
    /// still have a unique solution, which Lemke must find (equilibration copes).
    #[test]
    fn lcp_p_matrices_at_mixed_scales_solve(n in 1usize..11, seed in any::<u64>()) {
        let mut g = Rng::new(seed);
        let mut m = matrix(Family::PMatrix, n, &mut g);
        let mut r: Vec<f64> = (0..n).map(|_| g.f()).collect();
        for i in 0..n {
            let a = g.scale(-12, 12);
            for j in 0..n { m[(i, j)] *= a; }
            r[i] *= a; // row scaling keeps the P-matrix property and the solution
        }
        let out = must_solve(&m, &r);
        prop_assert!(out.is_ok(), "n={n} seed={seed}: {}", out.err().unwrap());
    }
}

/// Fixed defect (regression test): the 1×1 LCP z = w − 1e-10 has the unique
/// solution w = 1e-10, and with M = I, r = (1, −1e-12) the solution is
/// w = (0, 1e-12). `State::feasible` accepts the starting basis because its
/// tolerance is absolute in the equilibrated units (x = r >= −1e-9·max(1, |x|)),
/// so no pivot is made; `verify` (relative per row) then rejects w = 0 with a
/// relative residual of 1: a `Verification` failure on a trivial LCP.
/// The soak (benchmarks/soak.py) meets it in ~10% of random scenes as
/// "VerificationError ... relative residual 1.000e0", mostly at increment 1
/// of displacement-driven scenes whose pairs are still open: a tangential
/// row's r is a tiny negative number there.
#[test]
fn lcp_tiny_negative_r_entry_is_rejected() {
    let one = Mat::from_fn(1, 1, |_, _| 1.0);
    let sol = must_solve(&one, &[-1e-10]).expect("w = 1e-10 solves it");
    assert!((sol.w[0] - 1e-10).abs() < 1e-22);
    let m = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else { 0.0 });
    let sol = must_solve(&m, &[1.0, -1e-12]).expect("w = (0, 1e-12) solves it");
    assert!((sol.w[1] - 1e-12).abs() < 1e-24 && sol.w[0] == 0.0);
    // the same at every scale of r
    for e in [-300, -100, -12, 0, 12, 100] {
        let s = 10f64.powi(e);
        assert!(must_solve(&m, &[s, -1e-12 * s]).is_ok(), "r scale 1e{e}");
    }
}

/// The same LCP with the small entry at a sane ratio is solved: the failure is
/// about the ratio of r's entries (1e-9 and below), not about the matrix.
#[test]
fn lcp_negative_r_entry_at_moderate_ratio_is_solved() {
    let m = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else { 0.0 });
    let sol = must_solve(&m, &[1.0, -1e-6]).unwrap();
    assert!((sol.w[1] - 1e-6).abs() < 1e-18);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    /// The load path's warm start: solve r1, then r2 with the same M from r1's
    /// basis factor (what `Problem::solve` does between increments): verified
    /// or typed, never a panic.
    #[test]
    fn lcp_warm_factor_with_a_new_r_ends_verified_or_typed(
        fam in family(), n in 1usize..11, seed in any::<u64>(), mscale in -6i32..=6, n_groups in 0usize..3,
    ) {
        let c1 = make_case(fam, n, seed, mscale, mscale / 2, false, 0.3, n_groups);
        let Ok(Some(sol)) = run_lcp(&Case { start: None, ..c1 }) else { return Ok(()) };
        let Some(factor) = sol.factor.clone() else { return Ok(()) };
        let c1 = make_case(fam, n, seed, mscale, mscale / 2, false, 0.3, n_groups);
        let mut g = Rng::new(seed ^ 0x9e37_79b9_7f4a_7c15);
        let r2: Vec<f64> = c1.r.iter().map(|v| v + 0.5 * g.f() * 10f64.powi(mscale / 2)).collect();
        let c2 = Case { r: r2, start: None, ..c1 };
        let out = catch_unwind(AssertUnwindSafe(|| lcp::Setup::new(&c2.m, &c2.groups).and_then(|s| s.solve(&c2.r, lcp::Start::Factor(&factor), &c2.opt))));
        match out {
            Err(_) => prop_assert!(false, "panic in a warm solve: {c2:?}"),
            Ok(Ok(s2)) => {
                let followers: Vec<bool> = (0..n).map(|i| c2.groups.iter().any(|g| g.1 == i)).collect();
                let (res, _, _) = lcp::verify(&c2.m, &c2.r, &s2.w, &followers);
                prop_assert!(res <= c2.opt.verify_tol, "warm solution residual {res:e}");
                for &(a, b) in &c2.groups {
                    prop_assert_eq!(s2.basis[a], s2.basis[b]);
                }
            }
            Ok(Err(LcpFailure::Input { reason })) => prop_assert!(false, "valid warm start rejected: {reason}"),
            Ok(Err(_)) => {}
        }
    }
}

/// A factor of another size is an input error, not a panic.
#[test]
fn lcp_warm_factor_of_another_size_is_typed() {
    let m2 = Mat::from_fn(2, 2, |i, j| if i == j { 2.0 } else { 0.5 });
    let sol = solve(&Lcp { m: &m2, r: &[-1.0, -1.0], groups: &[] }, None, &LcpOptions::default()).unwrap();
    let Some(f) = sol.factor else { return };
    let m3 = Mat::from_fn(3, 3, |i, j| if i == j { 2.0 } else { 0.5 });
    let out = catch_unwind(AssertUnwindSafe(|| {
        lcp::Setup::new(&m3, &[]).and_then(|s| s.solve(&[-1.0, -1.0, -1.0], lcp::Start::Factor(&f), &LcpOptions::default()))
    }));
    assert!(matches!(out, Ok(Err(LcpFailure::Input { .. }))), "{out:?}");
}
