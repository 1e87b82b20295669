//! Dense square solves A x = b of the methods' reduced systems (the active
//! sets', the penalty Newton's, the thermal blocks'): faer's blocked LU with
//! partial pivoting. nalgebra's unblocked LU took ~40 s at n = 4000, where
//! the active-set method needs one such solve per iteration.

use faer::linalg::solvers::{PartialPivLu, Solve};
use faer::{Mat, MatRef};
use nalgebra::{DMatrix, DVector};

/// x with A x = b; `None` when a pivot is exactly zero or the solution is
/// not finite (as nalgebra's LU did). A nearly singular A is not refused
/// here: its units differ between rows (forces, slips, heat), so no pivot
/// ratio tells singular from badly scaled — every state is verified later.
///
/// Shapes: `a` n×n, `b` n.
pub fn solve(a: &DMatrix<f64>, b: &DVector<f64>) -> Option<DVector<f64>> {
    debug_assert_eq!(a.shape(), (b.len(), b.len()));
    Lu::new(a)?.solve(b)
}

/// The LU factors of a square matrix, kept to solve with several right-hand sides.
pub struct Lu {
    n: usize,
    /// `None` for an empty matrix.
    lu: Option<PartialPivLu<f64>>,
}

impl Lu {
    /// `None` when a pivot is exactly zero (see [`solve`]).
    pub fn new(a: &DMatrix<f64>) -> Option<Self> {
        let n = a.nrows();
        debug_assert_eq!(a.ncols(), n);
        if n == 0 {
            return Some(Lu { n, lu: None });
        }
        let lu = MatRef::from_column_major_slice(a.as_slice(), n, n).partial_piv_lu();
        let u = lu.U();
        if (0..n).any(|i| u[(i, i)] == 0.0) {
            return None;
        }
        Some(Lu { n, lu: Some(lu) })
    }

    /// x with A x = b (b of length n); `None` when x is not finite.
    pub fn solve(&self, b: &DVector<f64>) -> Option<DVector<f64>> {
        debug_assert_eq!(b.len(), self.n);
        let Some(lu) = &self.lu else { return Some(DVector::zeros(0)) };
        let mut x = Mat::<f64>::from_fn(self.n, 1, |i, _| b[i]);
        lu.solve_in_place(&mut x);
        let x = DVector::from_fn(self.n, |i, _| x[(i, 0)]);
        x.iter().all(|v| v.is_finite()).then_some(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A matrix over named unknowns: entry (i, j) a function of the keys only,
    /// so that a sub-matrix over other keys is the "same" system restricted.
    fn over(keys: &[u64], slip: &[u64]) -> DMatrix<f64> {
        DMatrix::from_fn(keys.len(), keys.len(), |i, j| {
            let (a, b) = (keys[i] as f64, keys[j] as f64);
            let mut v = if i == j { 5.0 + a * 1e-2 } else { ((a * 7.0 + b * 13.0) % 17.0) / 170.0 - 0.05 };
            if slip.contains(&keys[j]) {
                v += 0.3 * (a - b).cos();
            }
            v
        })
    }

    #[test]
    fn low_rank_updates_solve_the_new_system() {
        let rk: Vec<u64> = (0..200).collect();
        let reference = Reference::new(rk.clone(), over(&rk, &[])).unwrap();
        // unknowns 3, 50 and 51 left, 500 and 501 entered, column 7 changed
        let nk: Vec<u64> = (0..200).filter(|k| ![3, 50, 51].contains(k)).chain([500, 501]).collect();
        let a = over(&nk, &[7]);
        let b = DVector::from_fn(nk.len(), |i, _| (i as f64 * 0.37).sin());
        let x = reference.solve_updated(&nk, &a, &b, 50).expect("rank 11");
        let direct = solve(&a, &b).unwrap();
        assert!((&x - &direct).amax() < 1e-12 * direct.amax(), "{}", (&x - &direct).amax());
        assert!(reference.solve_updated(&nk, &a, &b, 5).is_none(), "the rank exceeds 5");
        // the reference's own system: rank 0
        let b0 = DVector::from_fn(200, |i, _| i as f64);
        let x0 = reference.solve_updated(&rk, &over(&rk, &[]), &b0, 0).unwrap();
        assert!((&x0 - reference.solve(&b0).unwrap()).amax() < 1e-12 * x0.amax());
    }

    #[test]
    fn agrees_with_nalgebra_and_refuses_singular_matrices() {
        let n = 300;
        // a non-symmetric, well-conditioned matrix
        let a = DMatrix::from_fn(n, n, |i, j| if i == j { 4.0 + i as f64 * 1e-3 } else { ((i * 7 + j * 13) % 17) as f64 / 170.0 - 0.05 });
        let b = DVector::from_fn(n, |i, _| (i as f64).sin());
        let x = solve(&a, &b).expect("regular");
        let r = &a * &x - &b;
        assert!(r.amax() < 1e-13 * b.amax(), "residual {}", r.amax());
        let y = a.clone().lu().solve(&b).unwrap();
        assert!((&x - &y).amax() < 1e-13 * y.amax());
        let mut s = a.clone();
        s.row_mut(5).fill(0.0);
        assert!(solve(&s, &b).is_none(), "a zero row");
        assert!(solve(&DMatrix::zeros(3, 3), &DVector::zeros(3)).is_none());
        assert_eq!(solve(&DMatrix::zeros(0, 0), &DVector::zeros(0)).unwrap().len(), 0);
    }
}

/// The LU of a reference matrix A_R, for solving systems A_N x = b whose
/// unknowns (each with its own row, named by a key) mostly coincide with
/// the reference's: the active sets of consecutive iterations differ in a
/// few pairs.
///
/// In the union U of both unknown sets, A_N is embedded as T (an unknown of
/// R only gets the row and column of x = 0) and A_R as M = diag(A_R, I).
/// T − M is nonzero only in the rows CR of unknowns that entered or left,
/// and, in the other rows, in the columns CC whose entries changed (entered,
/// left, or a slipping pair's column). So T = M + U Vᵀ with
/// U = [e_r (r ∈ CR) | y_c (c ∈ CC)], V = [z_r | e_c], and Woodbury's
/// identity gives x = M⁻¹b − M⁻¹U S⁻¹ Vᵀ M⁻¹b, S = I + Vᵀ M⁻¹ U:
/// k = |CR| + |CC| solves with the reference's factors and a k×k LU
/// instead of a new factorisation, O(n²k + k³) against O(n³).
pub struct Reference {
    keys: Vec<u64>,
    pos: std::collections::HashMap<u64, usize>,
    a: DMatrix<f64>,
    lu: Lu,
}

impl Reference {
    /// Factorises `a`, whose unknown j is named `keys[j]`; `None` when singular.
    pub fn new(keys: Vec<u64>, a: DMatrix<f64>) -> Option<Self> {
        debug_assert_eq!(keys.len(), a.nrows());
        let lu = Lu::new(&a)?;
        let pos = keys.iter().enumerate().map(|(j, &k)| (k, j)).collect();
        Some(Reference { keys, pos, a, lu })
    }

    /// x with A_R x = b (the reference's own system).
    pub fn solve(&self, b: &DVector<f64>) -> Option<DVector<f64>> {
        self.lu.solve(b)
    }

    /// x with `a` x = `b`, `a`'s unknown j named `keys[j]`, from the
    /// reference's factors and a correction of rank k ≤ `max_rank`. `None`
    /// when the rank is larger, the correction singular, or the solution's
    /// residual above round-off (then the caller factorises `a` afresh).
    pub fn solve_updated(&self, keys: &[u64], a: &DMatrix<f64>, b: &DVector<f64>, max_rank: usize) -> Option<DVector<f64>> {
        let (nr, nn) = (self.keys.len(), keys.len());
        // U-space: the reference's unknowns, then the entered ones
        let mut u_of = Vec::with_capacity(nn);
        let mut in_n = vec![false; nr];
        let mut entered = Vec::new();
        for (j, k) in keys.iter().enumerate() {
            match self.pos.get(k) {
                Some(&r) => {
                    in_n[r] = true;
                    u_of.push(r);
                }
                None => {
                    u_of.push(nr + entered.len());
                    entered.push(j);
                }
            }
        }
        let nu = nr + entered.len();
        let left: Vec<usize> = (0..nr).filter(|&r| !in_n[r]).collect();
        let kept: Vec<usize> = (0..nn).filter(|&j| u_of[j] < nr).collect();
        if left.len() + entered.len() > max_rank {
            return None;
        }
        // T in U-space: entry (row u, col v) for the unknowns of N
        // kept columns whose entries over the kept rows changed
        let mut cc: Vec<usize> = left.clone();
        cc.extend(entered.iter().map(|&j| u_of[j]));
        for &j in &kept {
            let rj = u_of[j];
            if kept.iter().any(|&i| a[(i, j)] != self.a[(u_of[i], rj)]) {
                cc.push(rj);
            }
            if left.len() + entered.len() + cc.len() > max_rank {
                return None;
            }
        }
        let cr: Vec<usize> = left.iter().copied().chain(entered.iter().map(|&j| u_of[j])).collect();
        let k = cr.len() + cc.len();
        if k > max_rank {
            return None;
        }
        // u-space index → column of `a` (None: an unknown that left)
        let mut j_of = vec![None; nu];
        for (j, &u) in u_of.iter().enumerate() {
            j_of[u] = Some(j);
        }
        let t = |r: usize, c: usize| -> f64 {
            match (j_of[r], j_of[c]) {
                (Some(i), Some(j)) => a[(i, j)],
                (None, None) if r == c => 1.0,
                _ => 0.0,
            }
        };
        let m = |r: usize, c: usize| -> f64 {
            if r < nr && c < nr {
                self.a[(r, c)]
            } else if r == c {
                1.0
            } else {
                0.0
            }
        };
        let is_cr: Vec<bool> = {
            let mut v = vec![false; nu];
            cr.iter().for_each(|&r| v[r] = true);
            v
        };
        // U's columns (n_U × k) and V's (n_U × k)
        let mut uu = DMatrix::<f64>::zeros(nu, k);
        let mut vv = DMatrix::<f64>::zeros(nu, k);
        for (s, &r) in cr.iter().enumerate() {
            uu[(r, s)] = 1.0;
            for c in 0..nu {
                vv[(c, s)] = t(r, c) - m(r, c);
            }
        }
        for (s, &c) in cc.iter().enumerate() {
            let s = cr.len() + s;
            vv[(c, s)] = 1.0;
            for r in (0..nu).filter(|&r| !is_cr[r]) {
                uu[(r, s)] = t(r, c) - m(r, c);
            }
        }
        let minv = |x: &DMatrix<f64>| -> DMatrix<f64> {
            let mut out = x.clone();
            if nr > 0 {
                let mut top = Mat::<f64>::from_fn(nr, x.ncols(), |i, j| x[(i, j)]);
                self.lu.lu.as_ref().expect("a non-empty reference").solve_in_place(&mut top);
                for j in 0..x.ncols() {
                    for i in 0..nr {
                        out[(i, j)] = top[(i, j)];
                    }
                }
            }
            out
        };
        let mut bu = DMatrix::<f64>::zeros(nu, 1);
        for (j, &u) in u_of.iter().enumerate() {
            bu[(u, 0)] = b[j];
        }
        let y0 = minv(&bu);
        let mu = minv(&uu);
        let s = DMatrix::<f64>::identity(k, k) + vv.transpose() * &mu;
        let w = Lu::new(&s)?.solve(&DVector::from_column_slice((vv.transpose() * &y0).as_slice()))?;
        let xu = y0.column(0) - &mu * &w;
        let x = DVector::from_fn(nn, |j, _| xu[u_of[j]]);
        // the identity is exact; its round-off is not bounded: measure it
        let res = a * &x - b;
        let mut size = DVector::<f64>::zeros(nn);
        for j in 0..nn {
            let xj = x[j].abs();
            size.iter_mut().zip(a.column(j).iter()).for_each(|(s, v)| *s += v.abs() * xj);
        }
        let scale = size.amax() + b.amax();
        (x.iter().all(|v| v.is_finite()) && res.amax() <= 1e-11 * scale.max(1e-300)).then_some(x)
    }
}
