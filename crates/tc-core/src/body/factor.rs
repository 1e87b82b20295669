//! The sparse Cholesky factor of a symmetric positive definite matrix A
//! (n×n), with m given indices c ordered last (faer 0.24's low-level API):
//!
//! ```text
//!   P A Pᵀ = L Lᵀ,   P from [`super::ordering`]: (P x)_k = x_fwd[k], fwd[n−m..] = c,
//!   L = [ L_ii   0   ]      L_cc (m×m, lower triangular): the trailing block,
//!       [ L_ci  L_cc ]      S = A_cc − A_ci A_ii⁻¹ A_ic = L_cc L_ccᵀ  (Schur complement),
//!   Eᵀ A⁻¹ E = S⁻¹ = L_cc⁻ᵀ L_cc⁻¹     (E: the columns of I at c, in their order).
//! ```
//!
//! Besides full solves A x = b ([`Factor::solve_in_place`], one or many
//! columns), it offers the two half-solves in the permuted order, x ← L⁻¹ x
//! (forward) and x ← L⁻ᵀ x (backward), for many right-hand sides stored as
//! the *rows* of a k×n matrix ([`Factor::forward_rows`],
//! [`Factor::backward_rows`]): every update of a supernode then touches
//! contiguous k-vectors, which runs 1.3–2× faster than faer's column-major
//! sweep for k ≥ 64 (docs/formulation.md §2.1).
//!
//! faer API: `amd::order_maybe_unsorted` (in [`super::ordering`]),
//! `cholesky::factorize_symbolic_cholesky` with `SymmetricOrdering::Custom`,
//! `SymbolicCholesky::factorize_numeric_llt`, `LltRef::solve_in_place_with_conj`,
//! and for the trailing block and the sweeps the raw factor
//! (`SymbolicCholeskyRaw::{Supernodal, Simplicial}`, `SupernodalLltRef::supernode`).
//! With no trailing set (m = 0) the order is AMD's, as faer's high-level
//! `SymbolicLlt` has it.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::{solve_lower_triangular_in_place, solve_upper_triangular_in_place};
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::supernodal::SupernodalLltRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::SparseColMatRef;
use faer::{Accum, Conj, Mat, MatMut, Par, Side};

use super::ordering::{self, Rule};
use crate::memory::{F64, INDEX};

/// Entries of a supernode (rows × columns) from which the sweeps use threads.
pub const PAR_MIN: usize = 128 * 128;

/// The symbolic factorisation: ordering and structure of L, before any value.
pub struct Analysis {
    symbolic: SymbolicCholesky<usize>,
    fwd: Vec<usize>,
    inv: Vec<usize>,
    n_last: usize,
    rule: Rule,
}

/// The numeric factor.
pub struct Factor {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    fwd: Vec<usize>,
    inv: Vec<usize>,
    n_last: usize,
    rule: Rule,
}

impl Analysis {
    /// Orders `a` (its lower triangle is read; a pattern with both triangles
    /// works too) with `last` last ([`ordering::contact_last`]) and computes
    /// the structure of L.
    pub fn new(a: SparseColMatRef<'_, usize, f64>, last: &[usize]) -> Result<Self, String> {
        let o = ordering::contact_last(a.symbolic(), last)?;
        Self::with_ordering(a, &o, last.len(), CholeskySymbolicParams::default())
    }

    /// The structure of L for `a` in the order `o` (from [`ordering`]), whose
    /// last `n_last` indices are the trailing set; faer's symbolic parameters
    /// `params` (tests force the supernodal or the simplicial kind).
    pub fn with_ordering(
        a: SparseColMatRef<'_, usize, f64>,
        o: &ordering::Ordering,
        n_last: usize,
        params: CholeskySymbolicParams<'_>,
    ) -> Result<Self, String> {
        let n = a.nrows();
        if a.ncols() != n || o.fwd.len() != n || o.inv.len() != n || n_last > n {
            return Err(format!("the matrix is {} × {}, its ordering of {} indices", n, a.ncols(), o.fwd.len()));
        }
        let perm = PermRef::new_checked(&o.fwd, &o.inv, n);
        let symbolic = factorize_symbolic_cholesky(a.symbolic(), Side::Lower, SymmetricOrdering::Custom(perm), params)
            .map_err(|e| format!("symbolic factorisation: {e:?}"))?;
        Ok(Analysis { symbolic, fwd: o.fwd.clone(), inv: o.inv.clone(), n_last, rule: o.rule })
    }

    /// The ordering rule chosen.
    pub fn rule(&self) -> Rule {
        self.rule
    }

    /// Stored entries of L (supernodes padded by faer's relaxation).
    pub fn nnz_l(&self) -> usize {
        self.symbolic.len_val()
    }

    /// Bytes the factor keeps: L's values, its index structure, the permutation.
    pub fn factor_bytes(&self) -> f64 {
        let n = self.symbolic.nrows() as f64;
        let structure = match self.symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(s) => (s.row_idx().len() + 4 * s.n_supernodes()) as f64 * INDEX,
            SymbolicCholeskyRaw::Simplicial(s) => (s.row_idx().len() + s.col_ptr().len()) as f64 * INDEX,
        };
        self.nnz_l() as f64 * F64 + structure + 4.0 * n * INDEX
    }

    /// Bytes the numeric factorisation needs on top of its input: the factor and faer's work space.
    pub fn peak_bytes(&self, par: Par) -> f64 {
        self.factor_bytes() + self.symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()).size_bytes() as f64
    }

    /// The numeric factorisation of `a` (the matrix analysed).
    pub fn factorize(self, a: SparseColMatRef<'_, usize, f64>, par: Par) -> Result<Factor, String> {
        let len = self.symbolic.len_val();
        let mut values = Vec::new();
        values.try_reserve_exact(len).map_err(|_| format!("the factor's {len} values could not be allocated"))?;
        values.resize(len, 0.0);
        let req = self.symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default());
        let mut mem =
            MemBuffer::try_new(req).map_err(|_| format!("work space of {} MB could not be allocated", req.size_bytes() / 1_000_000))?;
        self.symbolic
            .factorize_numeric_llt(&mut values, a, Side::Lower, Default::default(), par, MemStack::new(&mut mem), Default::default())
            .map_err(|e| format!("{e:?} (the matrix is not positive definite: an unconstrained or disconnected part?)"))?;
        let Analysis { symbolic, fwd, inv, n_last, rule } = self;
        Ok(Factor { symbolic, values, fwd, inv, n_last, rule })
    }
}

impl Factor {
    pub fn n(&self) -> usize {
        self.fwd.len()
    }
    /// m: how many indices were ordered last.
    pub fn n_last(&self) -> usize {
        self.n_last
    }
    pub fn nnz_l(&self) -> usize {
        self.values.len()
    }
    /// The ordering rule chosen.
    pub fn rule(&self) -> Rule {
        self.rule
    }
    /// (supernodes, Σ |pattern|) of a supernodal factor ((columns, nnz − n) of a simplicial one).
    pub fn shape(&self) -> (usize, usize) {
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(s) => (s.n_supernodes(), s.row_idx().len()),
            SymbolicCholeskyRaw::Simplicial(s) => (s.nrows(), s.row_idx().len() - s.nrows()),
        }
    }
    pub fn is_supernodal(&self) -> bool {
        matches!(self.symbolic.raw(), SymbolicCholeskyRaw::Supernodal(_))
    }
    /// `fwd[new] = old`.
    pub fn fwd(&self) -> &[usize] {
        &self.fwd
    }
    /// `inv[old] = new`.
    pub fn inv(&self) -> &[usize] {
        &self.inv
    }
    /// Bytes held (as [`Analysis::factor_bytes`]).
    pub fn bytes(&self) -> f64 {
        let n = self.n() as f64;
        let structure = match self.symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(s) => (s.row_idx().len() + 4 * s.n_supernodes()) as f64 * INDEX,
            SymbolicCholeskyRaw::Simplicial(s) => (s.row_idx().len() + s.col_ptr().len()) as f64 * INDEX,
        };
        self.nnz_l() as f64 * F64 + structure + 4.0 * n * INDEX
    }

    /// A X = B in place (B: n×k, original order).
    pub fn solve_in_place(&self, rhs: MatMut<'_, f64>, par: Par) {
        let mut mem = MemBuffer::new(self.symbolic.solve_in_place_scratch::<f64>(rhs.ncols(), par));
        LltRef::new(&self.symbolic, &self.values).solve_in_place_with_conj(Conj::No, rhs, par, MemStack::new(&mut mem));
    }

    /// L_cc, the trailing m×m block of L (dense; zeros above the diagonal).
    pub fn trailing_block(&self) -> Mat<f64> {
        let (n, m) = (self.n(), self.n_last);
        let c0 = n - m;
        let mut l = Mat::<f64>::zeros(m, m);
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(s) => {
                let lr = SupernodalLltRef::new(s, &self.values);
                // supernodes whose column range reaches c0 (supernode_end is increasing)
                let first = s.supernode_end().partition_point(|&e| e <= c0);
                for sn in first..s.n_supernodes() {
                    let node = lr.supernode(sn);
                    let (start, v, pat) = (node.start(), node.val(), node.pattern());
                    let size = v.ncols(); // v: (size + |pattern|) × size, the diagonal block on top
                    for jj in c0.saturating_sub(start)..size {
                        let j = start + jj - c0;
                        for ii in jj..size {
                            l[(start + ii - c0, j)] = v[(ii, jj)];
                        }
                        for (k, &r) in pat.iter().enumerate() {
                            // r > start + jj ≥ c0: below the diagonal block, inside the trailing rows
                            l[(r - c0, j)] = v[(size + k, jj)];
                        }
                    }
                }
            }
            SymbolicCholeskyRaw::Simplicial(s) => {
                let (cp, ri) = (s.col_ptr(), s.row_idx());
                for j in c0..n {
                    for p in cp[j]..cp[j + 1] {
                        if ri[p] >= c0 {
                            l[(ri[p] - c0, j - c0)] = self.values[p];
                        }
                    }
                }
            }
        }
        l
    }

    /// Xᵀ ← (L⁻¹ X)ᵀ for X = `xt`ᵀ: `xt` is k×n, one right-hand side per row,
    /// permuted order. `par` is used inside the supernodes of at least
    /// [`PAR_MIN`] entries (the few large ones near the root); the others run
    /// sequentially, where threads would cost more than they save.
    pub fn forward_rows(&self, xt: &mut Mat<f64>, par: Par) {
        debug_assert_eq!(xt.ncols(), self.n());
        let k = xt.nrows();
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(s) => {
                let lr = SupernodalLltRef::new(s, &self.values);
                let mut tmp = Mat::<f64>::zeros(k, max_pattern(s));
                for sn in 0..s.n_supernodes() {
                    let node = lr.supernode(sn);
                    let (start, v, pat) = (node.start(), node.val(), node.pattern());
                    let size = v.ncols();
                    let (top, bot) = v.split_at_row(size);
                    let par = if size * v.nrows() >= PAR_MIN { par } else { Par::Seq };
                    // x_s ← L_ss⁻¹ x_s
                    solve_lower_triangular_in_place(top, xt.as_mut().subcols_mut(start, size).transpose_mut(), par);
                    if pat.is_empty() {
                        continue;
                    }
                    // x_pattern −= L_ps x_s, as rows: t = x_sᵀ L_psᵀ (k × |pattern|)
                    let mut t = tmp.as_mut().subcols_mut(0, pat.len());
                    matmul(t.as_mut(), Accum::Replace, xt.as_ref().subcols(start, size), bot.transpose(), 1.0, par);
                    for (idx, &i) in pat.iter().enumerate() {
                        sub_assign(xt.col_as_slice_mut(i), tmp.col_as_slice(idx));
                    }
                }
            }
            SymbolicCholeskyRaw::Simplicial(s) => {
                let (cp, ri, val) = (s.col_ptr(), s.row_idx(), &self.values);
                let mut xj = vec![0.0; k];
                for j in 0..self.n() {
                    // the diagonal is the first entry of each column
                    let d = val[cp[j]];
                    xt.col_as_slice_mut(j).iter_mut().for_each(|x| *x /= d);
                    xj.copy_from_slice(xt.col_as_slice(j));
                    for p in cp[j] + 1..cp[j + 1] {
                        let l = val[p];
                        xt.col_as_slice_mut(ri[p]).iter_mut().zip(&xj).for_each(|(x, y)| *x -= l * y);
                    }
                }
            }
        }
    }

    /// Xᵀ ← (L⁻ᵀ X)ᵀ for X = `xt`ᵀ (k×n, one right-hand side per row,
    /// permuted order); `par` as in [`Factor::forward_rows`].
    pub fn backward_rows(&self, xt: &mut Mat<f64>, par: Par) {
        debug_assert_eq!(xt.ncols(), self.n());
        let k = xt.nrows();
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(s) => {
                let lr = SupernodalLltRef::new(s, &self.values);
                let mut tmp = Mat::<f64>::zeros(k, max_pattern(s));
                for sn in (0..s.n_supernodes()).rev() {
                    let node = lr.supernode(sn);
                    let (start, v, pat) = (node.start(), node.val(), node.pattern());
                    let size = v.ncols();
                    let (top, bot) = v.split_at_row(size);
                    let par = if size * v.nrows() >= PAR_MIN { par } else { Par::Seq };
                    if !pat.is_empty() {
                        // x_s −= L_psᵀ x_pattern, as rows: x_sᵀ −= x_patternᵀ L_ps
                        for (idx, &i) in pat.iter().enumerate() {
                            tmp.col_as_slice_mut(idx).copy_from_slice(xt.col_as_slice(i));
                        }
                        let t = tmp.as_ref().subcols(0, pat.len());
                        matmul(xt.as_mut().subcols_mut(start, size), Accum::Add, t, bot, -1.0, par);
                    }
                    // x_s ← L_ss⁻ᵀ x_s
                    solve_upper_triangular_in_place(top.transpose(), xt.as_mut().subcols_mut(start, size).transpose_mut(), par);
                }
            }
            SymbolicCholeskyRaw::Simplicial(s) => {
                let (cp, ri, val) = (s.col_ptr(), s.row_idx(), &self.values);
                let mut acc = vec![0.0; k];
                for j in (0..self.n()).rev() {
                    acc.copy_from_slice(xt.col_as_slice(j));
                    for p in cp[j] + 1..cp[j + 1] {
                        let l = val[p];
                        acc.iter_mut().zip(xt.col_as_slice(ri[p])).for_each(|(a, x)| *a -= l * x);
                    }
                    let d = val[cp[j]];
                    xt.col_as_slice_mut(j).iter_mut().zip(&acc).for_each(|(x, a)| *x = a / d);
                }
            }
        }
    }
}

fn max_pattern(s: &faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky<usize>) -> usize {
    (0..s.n_supernodes()).map(|k| s.supernode(k).pattern().len()).max().unwrap_or(0)
}

fn sub_assign(x: &mut [f64], y: &[f64]) {
    x.iter_mut().zip(y).for_each(|(a, b)| *a -= b);
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::linalg::solvers::DenseSolveCore;
    use faer::sparse::linalg::SupernodalThreshold;
    use faer::sparse::{SparseColMat, Triplet};

    /// A well-conditioned SPD matrix on an nx × ny grid (9-point stencil,
    /// 2 unknowns per point, coupled), lower triangle only.
    fn spd(nx: usize, ny: usize) -> SparseColMat<usize, f64> {
        let id = |i: usize, j: usize, c: usize| 2 * (j * nx + i) + c;
        let mut t = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                for c in 0..2 {
                    let r = id(i, j, c);
                    t.push(Triplet::new(r, r, 20.0 + (r % 7) as f64));
                    if c == 0 {
                        t.push(Triplet::new(id(i, j, 1), r, 0.5));
                    }
                    for (di, dj) in [(1usize, 0usize), (0, 1), (1, 1)] {
                        if i + di < nx && j + dj < ny {
                            for c2 in 0..2 {
                                t.push(Triplet::new(id(i + di, j + dj, c2), r, -1.0 - 0.1 * ((r + c2) % 3) as f64));
                            }
                        }
                    }
                }
            }
        }
        let n = 2 * nx * ny;
        SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    }

    fn full(a: &SparseColMat<usize, f64>) -> Mat<f64> {
        let mut d = Mat::<f64>::zeros(a.nrows(), a.ncols());
        for c in 0..a.ncols() {
            let r = a.symbolic().col_range(c);
            for (i, v) in a.symbolic().row_idx()[r.clone()].iter().zip(&a.val()[r]) {
                d[(*i, c)] = *v;
                d[(c, *i)] = *v;
            }
        }
        d
    }

    fn max_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
        let mut d = 0.0f64;
        for j in 0..a.ncols() {
            for i in 0..a.nrows() {
                d = d.max((a[(i, j)] - b[(i, j)]).abs());
            }
        }
        d
    }

    fn kinds() -> [CholeskySymbolicParams<'static>; 2] {
        [
            CholeskySymbolicParams { supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL, ..Default::default() },
            CholeskySymbolicParams { supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL, ..Default::default() },
        ]
    }

    #[test]
    fn trailing_block_gives_the_inverse_at_the_trailing_set() {
        let a = spd(9, 7);
        let n = a.nrows();
        let last: Vec<usize> = (0..9).rev().flat_map(|i| [2 * (6 * 9 + i) + 1, 2 * (6 * 9 + i)]).collect();
        let ad = full(&a);
        let inv = ad.as_ref().llt(Side::Lower).unwrap().inverse();
        for params in kinds() {
            let o = ordering::contact_last(a.symbolic(), &last).unwrap();
            let f = Analysis::with_ordering(a.as_ref(), &o, last.len(), params).unwrap().factorize(a.as_ref(), Par::Seq).unwrap();
            assert_eq!(f.fwd()[n - last.len()..], last[..]);
            let l = f.trailing_block();
            let w = l.as_ref().partial_piv_lu().inverse(); // L_cc⁻¹
            let b = w.transpose() * &w;
            let want = Mat::<f64>::from_fn(last.len(), last.len(), |i, j| inv[(last[i], last[j])]);
            assert!(max_diff(&b, &want) < 1e-13, "{}", max_diff(&b, &want));
        }
    }

    #[test]
    fn sweeps_by_rows_match_faer_and_compose_to_a_solve() {
        let a = spd(8, 6);
        let n = a.nrows();
        let ad = full(&a);
        let last: Vec<usize> = vec![5, 2, 17, 40];
        for params in kinds() {
            let o = ordering::contact_last(a.symbolic(), &last).unwrap();
            let f = Analysis::with_ordering(a.as_ref(), &o, last.len(), params).unwrap().factorize(a.as_ref(), Par::Seq).unwrap();
            let b = Mat::<f64>::from_fn(n, 5, |i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0);
            // forward then backward in the permuted order = a full solve
            let mut xt = Mat::<f64>::from_fn(5, n, |j, i| b[(f.fwd()[i], j)]);
            f.forward_rows(&mut xt, Par::Seq);
            f.backward_rows(&mut xt, Par::Seq);
            let x = Mat::<f64>::from_fn(n, 5, |i, j| xt[(j, f.inv()[i])]);
            let mut y = b.clone();
            f.solve_in_place(y.as_mut(), Par::Seq);
            assert!(max_diff(&x, &y) < 1e-12, "{}", max_diff(&x, &y));
            assert!(max_diff(&(&ad * &x), &b) < 1e-10);
        }
    }

    #[test]
    fn no_trailing_set_is_plain_amd_and_indefinite_fails() {
        let a = spd(4, 4);
        let f = Analysis::new(a.as_ref(), &[]).unwrap().factorize(a.as_ref(), Par::Seq).unwrap();
        assert_eq!((f.n_last(), f.rule()), (0, Rule::MovedAmd));
        assert_eq!(f.trailing_block().nrows(), 0);
        let mut t = vec![Triplet::new(0usize, 0usize, 1.0), Triplet::new(1, 0, 2.0), Triplet::new(1, 1, 1.0)];
        t.push(Triplet::new(2, 2, 1.0));
        let bad = SparseColMat::try_new_from_triplets(3, 3, &t).unwrap();
        let e = Analysis::new(bad.as_ref(), &[2]).unwrap().factorize(bad.as_ref(), Par::Seq).err().unwrap();
        assert!(e.contains("not positive definite"), "{e}");
    }
}
