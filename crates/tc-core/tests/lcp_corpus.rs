//! The stored corpus of LCPs (`tests/data/lcp/*.lcp`, format of
//! `tc_core::lcp::text`): every solver change runs against it. Each file says
//! what it must give — a verified solution, or a typed failure of a named
//! kind (for problems shown to have no solution, or known refusals that a
//! better solver should turn into solutions; then the file's `expect` line is
//! updated with the change).
//!
//! The files are written from the reference scenes by the ignored tool test
//! `write_corpus` (`cargo test -p tc-core --test lcp_corpus write_corpus -- --ignored`).

use std::path::{Path, PathBuf};

use faer::Mat;
use tc_core::lcp::{self, text, Lcp, LcpFailure, LcpOptions, Start};
use tc_core::{ElementKind, Problem, SolveOptions};

mod common;

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/lcp")
}

fn kind(f: &LcpFailure) -> &'static str {
    match f {
        LcpFailure::RayTermination { .. } => "ray",
        LcpFailure::PivotLimit { .. } => "pivot-limit",
        LcpFailure::Cycling { .. } => "cycling",
        LcpFailure::RestartLimit { .. } => "restart-limit",
        LcpFailure::SingularSwap { .. } => "singular-swap",
        LcpFailure::Input { .. } => "input",
        LcpFailure::Verification { .. } => "verification",
    }
}

#[test]
fn corpus_problems_end_as_expected() {
    let mut files: Vec<PathBuf> =
        std::fs::read_dir(corpus_dir()).unwrap().map(|e| e.unwrap().path()).filter(|p| p.extension().is_some_and(|e| e == "lcp")).collect();
    files.sort();
    assert!(files.len() >= 6, "the corpus is missing: {files:?}");
    let opt = LcpOptions::default();
    for path in files {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let f = text::read(&std::fs::read_to_string(&path).unwrap()).unwrap_or_else(|e| panic!("{name}: {e}"));
        let n = f.r.len();
        let out = lcp::solve(&Lcp { m: &f.m, r: &f.r, groups: &f.groups }, None, &opt);
        match (f.expect.as_str(), &out) {
            ("solved", Ok(sol)) => {
                let followers: Vec<bool> = (0..n).map(|i| f.groups.iter().any(|g| g.1 == i)).collect();
                let (res, _, _) = lcp::verify(&f.m, &f.r, &sol.w, &followers);
                assert!(res <= opt.verify_tol, "{name}: residual {res:e}");
                for &(a, b) in &f.groups {
                    assert_eq!(sol.basis[a], sol.basis[b], "{name}: group ({a}, {b}) split");
                }
                // a warm start from the solution's own basis needs no pivot
                let setup = lcp::Setup::new(&f.m, &f.groups).unwrap();
                let again = setup.solve(&f.r, Start::Factor(sol.factor.as_ref().unwrap()), &opt).unwrap();
                assert_eq!(again.pivots, 0, "{name}: warm start from the solution pivoted");
            }
            (e, Err(fail)) if e.strip_prefix("failure ") == Some(kind(fail)) => {}
            (e, other) => panic!("{name}: expected {e}, got {:?}", other.as_ref().map(|s| s.pivots).map_err(|f| f.to_string())),
        }
    }
}

/// The LCP of increment `k` of `pb.solve(mu, n)`, as the solve builds it.
fn lcp_of(pb: &Problem, mu: f64, n: usize, k: usize) -> (Mat<f64>, Vec<f64>, Vec<(usize, usize)>) {
    let mut got = None;
    let _ = pb.solve_observed(mu, &tc_core::History::ramp(n), &SolveOptions::default(), &mut |i, form, r| {
        if i == k {
            got = Some((form.m().clone(), r.to_vec(), form.layout.groups()));
        }
    });
    got.expect("the solve reached the increment")
}

#[test]
#[ignore = "tool: writes the corpus files from the reference scenes"]
fn write_corpus() {
    let dir = corpus_dir();
    let store = |name: &str, (m, r, g): (Mat<f64>, Vec<f64>, Vec<(usize, usize)>), comments: &[&str]| {
        let out = lcp::solve(&Lcp { m: &m, r: &r, groups: &g }, None, &LcpOptions::default());
        let expect = match &out {
            Ok(_) => "solved".to_string(),
            Err(f) => format!("failure {}", kind(f)),
        };
        std::fs::write(dir.join(name), text::write(&m, &r, &g, &expect, comments)).unwrap();
        println!("{name}: n = {}, {expect}", r.len());
    };
    let e1 = common::example1(10.0, 8, 7, ElementKind::Q8);
    store(
        "example1_mu0.3_inc1.lcp",
        lcp_of(&e1, 0.3, 10, 1),
        &["Example 1 (shared/scenes.md), mu = 0.3, increment 1 of 10: every gap and force zero at the start (degenerate)"],
    );
    store(
        "example1_mu2_inc1.lcp",
        lcp_of(&e1, 2.0, 1, 1),
        &["Example 1, mu = 2, one increment: friction beyond copositivity; the all-stick state of mu = 1 solves it"],
    );
    let e2 = common::example2();
    store(
        "example2_mu0.3_inc8.lcp",
        lcp_of(&e2, 0.3, 10, 8),
        &["Example 2 (shared/scenes.md), mu = 0.3, increment 8 of 10: first contact, with the thermal pairing"],
    );
    store("example2_mu0_inc10.lcp", lcp_of(&e2, 0.0, 10, 10), &["Example 2, mu = 0, increment 10 of 10"]);
    let hz = common::hertz(10, 6, 0.7);
    store(
        "hertz_mu0_inc1.lcp",
        lcp_of(&hz, 0.0, 1, 1),
        &["Hertz check (shared/scenes.md), block held only by its contact: rigid-mode rows V+, V-"],
    );
    let bb = common::barber_block();
    store(
        "barber_mu0_inc1.lcp",
        lcp_of(&bb, 0.0, 1, 1),
        &[
            "Barber's paradox: heated block on a cold rigid conductor, perfect contact; no consistent status",
            "exists (tests/test_thermal_existence.py enumerates them), so a typed failure is the right answer",
        ],
    );
    // small hand-made problems: degenerate r, a P-matrix, an infeasible one
    let m = Mat::from_fn(3, 3, |i, j| if i == j { 2.0 } else { -0.5 });
    store("p_matrix_3.lcp", (m, vec![-1.0, 0.0, 1.0], vec![]), &["a 3x3 P-matrix with a zero entry in r (degenerate)"]);
    let m = Mat::from_fn(2, 2, |i, j| [[-1.0, 0.0], [0.0, 1.0]][i][j]);
    store("infeasible_2.lcp", (m, vec![-1.0, 1.0], vec![]), &["z0 = -w0 - 1 cannot be >= 0: no solution, a ray"]);
}
