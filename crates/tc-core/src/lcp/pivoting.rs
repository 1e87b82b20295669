//! The pivoting rules: the mechanical pivot (one fused sweep over the stored
//! inverse), the forced pairing swap of a follower, the lexicographic
//! minimum-ratio test with Bullet's tie-break in favour of z0, and the
//! feasibility test relative to each row's round-off level.

use super::api::{LcpFailure, Var};
use super::basis::State;

impl State<'_, '_> {
    /// Mechanical pivot on (row, entering) with α = B_mm⁻¹a; the vectors of
    /// `acc` come back transformed by the new B_mm⁻¹ (same sweep).
    pub(super) fn pivot_m(&mut self, row: usize, alpha: &[f64], entering: Var, acc: [Option<&[f64]>; 2]) -> [Option<Vec<f64>>; 2] {
        let slack = |v: Var| match v {
            Var::Z(i) => Some(self.s.loc[i]),
            _ => None,
        };
        let (out_slack, in_slack) = (slack(self.m.basic[row]), slack(entering));
        let p = alpha[row];
        let xr = self.m.x[row] / p;
        for (xk, ak) in self.m.x.iter_mut().zip(alpha) {
            *xk -= ak * xr;
        }
        self.m.x[row] = xr;
        let ys = self.m.inv.pivot(row, alpha, out_slack, in_slack, acc);
        self.m.basic[row] = entering;
        self.pivots += 1;
        self.since_refactor += 1;
        ys
    }

    /// Forced pivot keeping group `g`'s follower on its leader's side (the
    /// follower block only). Returns Δ(B_mf x_f), which moves x_m by −B_mm⁻¹Δ,
    /// or None when the follower is already on that side.
    pub(super) fn swap(&mut self, g: usize, leader_now_basic_w: bool) -> Result<Option<Vec<f64>>, LcpFailure> {
        let fg = self.s.groups[g].1;
        let l = self.s.loc[fg];
        let (enter, leave) = if leader_now_basic_w { (Var::W(fg), Var::Z(fg)) } else { (Var::Z(fg), Var::W(fg)) };
        if self.f.basic[l] != leave {
            return Ok(None);
        }
        let alpha = Self::ftran_col(&self.f.inv, self.col_f(enter));
        let amax = alpha.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if alpha[l].abs() <= 1e-12 * amax.max(1e-300) {
            return Err(LcpFailure::SingularSwap { group: g, pivots: self.pivots });
        }
        let xr = self.f.x[l] / alpha[l];
        for (xk, ak) in self.f.x.iter_mut().zip(&alpha) {
            *xk -= ak * xr;
        }
        self.f.x[l] = xr;
        let (out_slack, in_slack) = if leader_now_basic_w { (Some(l), None) } else { (None, Some(l)) };
        self.f.inv.pivot(l, &alpha, out_slack, in_slack, [None, None]);
        self.f.basic[l] = enter;
        self.pivots += 1;
        self.since_refactor += 1;
        let v = self.follower_load();
        let dv = v.iter().zip(&self.v).map(|(a, b)| a - b).collect();
        self.v = v;
        Ok(Some(dv))
    }

    /// Lexicographic comparison of rows i and j of (x, B_mm⁻¹) divided by a_i, a_j.
    pub(super) fn lex_less(&self, i: usize, ai: f64, j: usize, aj: f64) -> bool {
        let cmp = |a: f64, b: f64| {
            let tol = 1e-11 * (1.0 + a.abs().max(b.abs()));
            if (a - b).abs() <= tol {
                None
            } else {
                Some(a < b)
            }
        };
        if let Some(l) = cmp(self.m.x[i] / ai, self.m.x[j] / aj) {
            return l;
        }
        for c in 0..self.m.x.len() {
            if let Some(l) = cmp(self.m.inv.get(i, c) / ai, self.m.inv.get(j, c) / aj) {
                return l;
            }
        }
        i < j
    }

    /// Minimum-ratio row for a column α, over the mechanical rows with α > tol.
    pub(super) fn ratio_test(&self, alpha: &[f64]) -> Option<usize> {
        let amax = alpha.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let tol = 1e-11 * amax.max(1e-300);
        let x = &self.m.x;
        let ratio = |k: usize| x[k].max(0.0) / alpha[k];
        let mut best = f64::INFINITY;
        for (k, &a) in alpha.iter().enumerate() {
            if a > tol {
                best = best.min(ratio(k));
            }
        }
        if best == f64::INFINITY {
            return None;
        }
        let ties: Vec<usize> = (0..alpha.len()).filter(|&k| alpha[k] > tol && ratio(k) <= best + 1e-11 * (1.0 + best)).collect();
        // Bullet's fix: among tied rows prefer the artificial variable (it terminates)
        if let Some(&k) = ties.iter().find(|&&k| self.m.basic[k] == Var::Z0) {
            return Some(k);
        }
        let mut r = ties[0];
        for &k in &ties[1..] {
            if self.lex_less(k, alpha[k], r, alpha[r]) {
                r = k;
            }
        }
        Some(r)
    }

    /// Every mechanical basic value is ≥ 0 up to its own round-off level
    /// Σ_j |B⁻¹_kj|·(|r_j| + |v_j|) (a tolerance relative to the row, like
    /// [`verify`]'s, so that a tiny but genuine negative entry of r is pivoted on).
    pub(super) fn feasible(&self) -> bool {
        let mut b: Option<Vec<f64>> = None;
        (0..self.m.x.len()).all(|k| self.m.x[k] >= 0.0 || !self.below_roundoff(k, b.get_or_insert_with(|| self.abs_rhs())))
    }

    /// |r_m| + |B_mf x_f|: the magnitude of the mechanical right-hand side.
    pub(super) fn abs_rhs(&self) -> Vec<f64> {
        self.rm.iter().zip(&self.v).map(|(a, v)| a.abs() + v.abs()).collect()
    }

    /// x_k is negative beyond its round-off level 1e-11·Σ_j |B⁻¹_kj|·b_j (b = [`Self::abs_rhs`]).
    pub(super) fn below_roundoff(&self, k: usize, b: &[f64]) -> bool {
        self.m.x[k] < -1e-11 * self.m.inv.row_abs_dot(k, b)
    }
}

#[cfg(test)]
mod tests {
    use faer::Mat;

    use super::super::api::{LcpOptions, Var};
    use super::super::setup::Setup;

    fn m3() -> Mat<f64> {
        Mat::from_fn(3, 3, |i, j| if i == j { 2.0 } else { 0.5 })
    }

    #[test]
    fn ratio_test_takes_the_smallest_ratio_over_positive_entries() {
        let m = m3();
        let s = Setup::new(&m, &[]).unwrap();
        let (mut st, _) = s.state(&[1.0, 1.0, 1.0], &LcpOptions::default());
        st.m.x = vec![1.0, 2.0, 0.5];
        // the negative entry (ratio −0.5) and the zero entry are not candidates
        assert_eq!(st.ratio_test(&[1.0, 4.0, -1.0]), Some(1));
        assert_eq!(st.ratio_test(&[-1.0, 0.0, -2.0]), None, "no positive entry: a ray");
        // a value carried at round-off below 0 is read as 0
        st.m.x = vec![1.0, -1e-17, 0.5];
        assert_eq!(st.ratio_test(&[1.0, 1.0, 1.0]), Some(1));
    }

    #[test]
    fn ties_are_broken_lexicographically_then_in_favour_of_z0() {
        let m = m3();
        let s = Setup::new(&m, &[]).unwrap();
        let (mut st, _) = s.state(&[1.0, 1.0, 1.0], &LcpOptions::default());
        st.m.x = vec![1.0, 2.0, 3.0];
        let alpha = [1.0, 2.0, 0.0];
        // rows 0 and 1 tie at ratio 1; (B⁻¹ row)/α: (1, 0, 0) against (0, ½, 0): row 1 is smaller
        assert!(st.lex_less(1, 2.0, 0, 1.0));
        assert!(!st.lex_less(0, 1.0, 1, 2.0));
        assert_eq!(st.ratio_test(&alpha), Some(1));
        // Bullet's rule: the artificial variable leaves when it is among the tied rows
        st.m.basic[0] = Var::Z0;
        assert_eq!(st.ratio_test(&alpha), Some(0));
    }

    #[test]
    fn feasibility_is_judged_against_each_rows_round_off() {
        let m = m3();
        let s = Setup::new(&m, &[]).unwrap();
        let (mut st, _) = s.state(&[1.0, 1.0, 1.0], &LcpOptions::default());
        st.m.x = vec![-1e-14, 1.0, 1.0];
        assert!(st.feasible(), "−1e-14 is round-off of an O(1) row");
        st.m.x = vec![-1e-3, 1.0, 1.0];
        assert!(!st.feasible());
    }

    #[test]
    fn a_pivot_keeps_the_basis_consistent() {
        let m = m3();
        let s = Setup::new(&m, &[]).unwrap();
        let (mut st, _) = s.state(&[-1.0, 0.5, 0.25], &LcpOptions::default());
        st.solve_x();
        let alpha = st.alpha_m(Var::W(0));
        let [y, _] = st.pivot_m(0, &alpha, Var::W(0), [Some(&[1.0, 2.0, 3.0]), None]);
        assert_eq!(st.m.basic[0], Var::W(0));
        assert_eq!(st.pivots, 1);
        assert!(st.residual_m().iter().all(|v| v.abs() < 1e-14), "r − B x = {:?}", st.residual_m());
        assert!(!st.inverse_drifted());
        // the accumulated vector is B⁻¹ b for the new basis
        let y = y.unwrap();
        let direct = st.m.inv.ftran(&[1.0, 2.0, 3.0]);
        assert!(y.iter().zip(&direct).all(|(a, b)| (a - b).abs() < 1e-14));
    }

    #[test]
    fn a_pairing_swap_moves_the_follower_and_reports_its_load() {
        // leader 0 (P), follower 1 (Q): the follower row depends on the follower column only
        let m = Mat::from_fn(2, 2, |i, j| [[2.0, 1.0], [0.0, -1.0]][i][j]);
        let s = Setup::new(&m, &[(0, 1)]).unwrap();
        let (mut st, _) = s.state(&[-1.0, 0.5], &LcpOptions::default());
        st.solve_x();
        assert_eq!(st.f.basic, vec![Var::Z(1)]);
        let dv = st.swap(0, true).unwrap().expect("the follower changes side");
        assert_eq!(st.f.basic, vec![Var::W(1)]);
        assert!(st.residual_f().iter().all(|v| v.abs() < 1e-14));
        // the mechanical values move by −B_mm⁻¹ Δ(B_mf x_f)
        let y = st.m.inv.ftran(&dv);
        st.m.x.iter_mut().zip(y).for_each(|(x, d)| *x -= d);
        assert!(st.residual_m().iter().all(|v| v.abs() < 1e-14));
        // already on the leader's side: nothing to do
        assert!(st.swap(0, true).unwrap().is_none());
    }
}
