use super::*;
use faer::Mat;
use proptest::prelude::*;

fn mat(n: usize, v: &[f64]) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| v[i * n + j])
}

/// All solutions' w found by enumerating the 2^n complementary bases.
fn brute(m: &Mat<f64>, r: &[f64]) -> Vec<Vec<f64>> {
    let n = r.len();
    let mut out = Vec::new();
    for mask in 0u32..(1 << n) {
        let a: Vec<usize> = (0..n).filter(|i| mask & (1 << i) != 0).collect();
        let k = a.len();
        let mut w = vec![0.0; n];
        if k > 0 {
            let maa = nalgebra::DMatrix::from_fn(k, k, |i, j| m[(a[i], a[j])]);
            let sv = maa.clone().singular_values();
            if sv.min() <= 1e-10 * sv.max().max(1e-300) {
                continue; // singular principal block: its solutions are found through a regular one
            }
            let rhs = nalgebra::DVector::from_fn(k, |i, _| -r[a[i]]);
            let Some(sol) = maa.lu().solve(&rhs) else { continue };
            for (i, &ai) in a.iter().enumerate() {
                w[ai] = sol[i];
            }
        }
        let (res, _, _) = verify(m, r, &w, &vec![false; n]);
        if res < 1e-9 {
            out.push(w);
        }
    }
    out
}

fn solve_plain(m: &Mat<f64>, r: &[f64]) -> Result<LcpSolution, LcpFailure> {
    solve(&Lcp { m, r, groups: &[] }, None, &LcpOptions::default())
}

fn rng(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

#[test]
fn p_matrix_lcps_match_brute_force() {
    for seed in 0..60 {
        let mut g = rng(seed);
        let n = 1 + (seed as usize % 8);
        // diagonally dominant with positive diagonal, unsymmetric: a P-matrix
        let mut v: Vec<f64> = (0..n * n).map(|_| g()).collect();
        for i in 0..n {
            let s: f64 = (0..n).filter(|&j| j != i).map(|j| v[i * n + j].abs()).sum();
            v[i * n + i] = s + 0.5 + g().abs();
        }
        let m = mat(n, &v);
        let r: Vec<f64> = (0..n).map(|_| g() * 3.0).collect();
        let sol = solve_plain(&m, &r).unwrap();
        let all = brute(&m, &r);
        assert_eq!(all.len(), 1, "P-matrix LCP has a unique solution");
        for i in 0..n {
            assert!((sol.w[i] - all[0][i]).abs() < 1e-9 * (1.0 + all[0][i].abs()), "seed {seed}");
        }
    }
}

#[test]
fn psd_and_copositive_plus_lcps_agree_with_brute_force_on_solvability() {
    for seed in 0..80 {
        let mut g = rng(1000 + seed);
        let n = 2 + (seed as usize % 8);
        let k = 1 + seed as usize % n;
        // PSD: A Aᵀ (rank k) plus a skew part (still copositive-plus)
        let a: Vec<f64> = (0..n * k).map(|_| g()).collect();
        let s: Vec<f64> = (0..n * n).map(|_| g()).collect();
        let skew = seed % 2 == 1;
        let m = Mat::from_fn(n, n, |i, j| {
            let mut v: f64 = (0..k).map(|l| a[i * k + l] * a[j * k + l]).sum();
            if skew {
                v += s[i * n + j] - s[j * n + i];
            }
            v
        });
        let r: Vec<f64> = (0..n).map(|_| g() * 2.0).collect();
        let all = brute(&m, &r);
        match solve_plain(&m, &r) {
            Ok(sol) => {
                assert!(sol.residual <= 1e-9);
                assert!(!all.is_empty(), "seed {seed}: solver found a solution brute force missed");
                // for PSD/copositive-plus the z (and Mw) part is unique on the solution set's span
            }
            Err(LcpFailure::RayTermination { .. }) => assert!(all.is_empty(), "seed {seed}: ray but a solution exists"),
            Err(e) => panic!("seed {seed}: {e}"),
        }
    }
}

#[test]
fn degenerate_problems_terminate() {
    // zeros in r
    let m = mat(3, &[2.0, 1.0, 0.0, 1.0, 2.0, 1.0, 0.0, 1.0, 2.0]);
    let sol = solve_plain(&m, &[0.0, 0.0, -1.0]).unwrap();
    assert!(sol.residual < 1e-12);
    // duplicated rows (singular M)
    let m = mat(3, &[1.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    let sol = solve_plain(&m, &[-1.0, -1.0, 0.0]).unwrap();
    assert!((sol.w[0] + sol.w[1] - 1.0).abs() < 1e-12);
    // all-zero r
    let sol = solve_plain(&m, &[0.0, 0.0, 0.0]).unwrap();
    assert_eq!(sol.pivots, 0);
    // friction-like degenerate structure: T⁻ = 2μP − T⁺ with zero constant
    let m = mat(3, &[1.0, 0.5, 0.0, 0.5, 1.0, 1.0, 0.6, -1.0, 0.0]);
    let sol = solve_plain(&m, &[-1.0, 0.2, 0.0]).unwrap();
    assert!(sol.residual < 1e-9);
}

#[test]
fn infeasible_lcp_reports_ray_termination() {
    let m = mat(1, &[-1.0]);
    match solve_plain(&m, &[-1.0]) {
        Err(LcpFailure::RayTermination { entering, .. }) => assert_eq!(entering, Var::W(0)),
        other => panic!("expected a ray, got {other:?}"),
    }
    let m = mat(2, &[0.0, 1.0, -1.0, 0.0]);
    assert!(matches!(solve_plain(&m, &[-1.0, -1.0]), Err(LcpFailure::RayTermination { .. })));
}

#[test]
fn pivot_limit_is_typed() {
    let m = mat(3, &[2.0, 1.0, 0.0, 1.0, 2.0, 1.0, 0.0, 1.0, 2.0]);
    let opt = LcpOptions { max_pivots: Some(1), ..Default::default() };
    let e = solve(&Lcp { m: &m, r: &[-1.0, -1.0, -1.0], groups: &[] }, None, &opt).unwrap_err();
    assert!(matches!(e, LcpFailure::PivotLimit { .. }));
}

#[test]
fn warm_start_from_the_solution_needs_no_pivot() {
    let m = mat(3, &[2.0, 1.0, 0.0, 1.0, 2.0, 1.0, 0.0, 1.0, 2.0]);
    let r = [-1.0, 0.5, -2.0];
    let cold = solve_plain(&m, &r).unwrap();
    assert!(cold.pivots > 0);
    let warm = solve(&Lcp { m: &m, r: &r, groups: &[] }, Some(&cold.basis), &LcpOptions::default()).unwrap();
    assert_eq!((warm.pivots, warm.start), (0, StartKind::Warm));
    // a wrong basis is repaired
    let bad = vec![true, true, false];
    let w2 = solve(&Lcp { m: &m, r: &r, groups: &[] }, Some(&bad), &LcpOptions::default()).unwrap();
    for i in 0..3 {
        assert!((w2.w[i] - cold.w[i]).abs() < 1e-12);
    }
}

/// Two contact-like pairs: g_i = D_i + flex·P − c·Q_i (leader P_i, mechanical),
/// Θ_i = θ̄_i − b·Q_i (follower Q_i, thermal, block triangular).
fn paired(theta: [f64; 2], gap: [f64; 2], c: f64) -> (Mat<f64>, Vec<f64>) {
    let m = mat(4, &[1.0, 0.3, -c, 0.0, 0.3, 1.0, 0.0, -c, 0.0, 0.0, -1.0, -0.2, 0.0, 0.0, -0.2, -1.0]);
    (m, vec![gap[0], gap[1], theta[0], theta[1]])
}

#[test]
fn pairing_keeps_thermal_status_on_the_mechanical_one() {
    let groups = [(0, 2), (1, 3)];
    // pair 0 closes (negative gap), pair 1 stays open
    let (m, r) = paired([1.0, 1.0], [-1.0, 2.0], 0.0);
    let sol = solve(&Lcp { m: &m, r: &r, groups: &groups }, None, &LcpOptions::default()).unwrap();
    assert!(sol.basis[0] && sol.basis[2], "closed pair conducts");
    assert!(!sol.basis[1] && !sol.basis[3], "open pair insulated");
    assert!(sol.z[2].abs() < 1e-12 && sol.w[3] == 0.0);
    // without pairing the plain LCP may pick a "closed but insulated" or "open but conducting" state
    let plain = solve_plain(&m, &r).unwrap();
    let q_open = plain.w[3];
    let theta_closed = plain.z[2];
    assert!(q_open.abs() > 1e-9 || theta_closed.abs() > 1e-9 || plain.w[2] == 0.0);
}

#[test]
fn closing_swap_that_breaks_feasibility_restarts() {
    let groups = [(0, 2), (1, 3)];
    // strong thermo-mechanical coupling: conduction at pair 0 pushes pair 1 open and vice versa
    let (m, r) = paired([1.0, 1.0], [-0.5, -0.4], 1.5);
    let sol = solve(&Lcp { m: &m, r: &r, groups: &groups }, None, &LcpOptions::default());
    match sol {
        Ok(s) => {
            assert!(s.residual <= 1e-9);
            for g in groups {
                assert_eq!(s.basis[g.0], s.basis[g.1], "pairing holds");
            }
        }
        Err(e) => {
            assert!(matches!(e, LcpFailure::Cycling { .. } | LcpFailure::RestartLimit { .. } | LcpFailure::RayTermination { .. }), "{e}")
        }
    }
}

#[test]
fn non_triangular_pairing_is_rejected() {
    let mut m = paired([1.0, 1.0], [-1.0, 2.0], 0.0).0;
    m[(2, 0)] = 0.1;
    let r = [0.0; 4];
    let e = solve(&Lcp { m: &m, r: &r, groups: &[(0, 2)] }, None, &LcpOptions::default()).unwrap_err();
    assert!(matches!(e, LcpFailure::Input { .. }));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    #[test]
    fn random_lcps_end_verified_or_typed(n in 1usize..9, seed in 0u64..1_000_000, scale in -8i32..8, zero_frac in 0.0f64..0.6) {
        let mut g = rng(seed);
        let s = 10f64.powi(scale);
        let m = Mat::from_fn(n, n, |_, _| if g().abs() < zero_frac { 0.0 } else { g() * s });
        let r: Vec<f64> = (0..n).map(|_| if g().abs() < zero_frac { 0.0 } else { g() }).collect();
        match solve_plain(&m, &r) {
            Ok(sol) => {
                let (res, z, _) = verify(&m, &r, &sol.w, &vec![false; n]);
                prop_assert!(res <= 1e-9);
                for i in 0..n {
                    prop_assert!(sol.w[i] >= 0.0 || sol.w[i].abs() < 1e-9);
                    prop_assert!((z[i] - sol.z[i]).abs() <= 1e-6 * (1.0 + z[i].abs()));
                }
            }
            Err(LcpFailure::RayTermination { .. }) | Err(LcpFailure::PivotLimit { .. }) | Err(LcpFailure::Verification { .. }) => {}
            Err(e) => prop_assert!(false, "unexpected {e}"),
        }
    }

    #[test]
    fn random_p_matrices_always_solve(n in 1usize..10, seed in 0u64..1_000_000) {
        let mut g = rng(seed);
        let a: Vec<f64> = (0..n * n).map(|_| g()).collect();
        let m = Mat::from_fn(n, n, |i, j| (0..n).map(|k| a[i * n + k] * a[j * n + k]).sum::<f64>() + if i == j { 0.1 } else { 0.0 });
        let r: Vec<f64> = (0..n).map(|_| g()).collect();
        let sol = solve_plain(&m, &r).unwrap();
        prop_assert!(sol.residual <= 1e-9);
    }
}
