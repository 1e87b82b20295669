//! One field of a body (displacement or temperature) with its prescribed DOFs
//! eliminated: for K partitioned into free (f) and prescribed (p) DOFs,
//!
//! ```text
//!   K_ff x_f = b_f − K_fp x_p,        K_ff = L Lᵀ (faer sparse Cholesky)
//! ```
//!
//! factorised once (symbolic and numeric) and reused for every right-hand side
//! of every increment.

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{Mat, Side};

use super::spec::Load;
use crate::error::{Error, Result};
use crate::fe::sparse::{self, Sparse};

/// A prescribed DOF: its index, its value, and whether it is an artificial
/// support (one that removes a declared rigid-body mode, eq 1).
#[derive(Debug, Clone)]
pub struct Prescribed {
    pub dof: usize,
    pub value: Load,
    pub artificial: bool,
}

/// A field with its prescribed DOFs eliminated and the free-free block factorised.
pub struct Constrained {
    /// DOF → index among the free DOFs; `None` when prescribed.
    pub free: Vec<Option<usize>>,
    pub n_free: usize,
    /// Prescribed DOFs in increasing DOF order.
    pub prescribed: Vec<Prescribed>,
    /// Full matrix (for reactions) and the free-prescribed coupling block K_fp.
    pub k: Sparse,
    pub k_fp: Sparse,
    pub factor: Llt<usize, f64>,
}

impl Constrained {
    /// Eliminates `prescribed` from `k` and factorises K_ff;
    /// `body` and `what` name the matrix in a factorisation error.
    pub fn new(body: &str, what: &'static str, k: Sparse, mut prescribed: Vec<Prescribed>) -> Result<Self> {
        prescribed.sort_by_key(|p| p.dof);
        let (free, n_free) = numbering(k.nrows(), &prescribed);
        let (k_ff, k_fp) = split(&k, &free, n_free, prescribed.len());
        let fail = |detail: String| Error::Factorization { body: body.to_string(), matrix: what, detail };
        let symbolic = SymbolicLlt::try_new(k_ff.symbolic(), Side::Lower).map_err(|e| fail(format!("{e:?}")))?;
        let factor = Llt::try_new_with_symbolic(symbolic, k_ff.as_ref(), Side::Lower)
            .map_err(|e| fail(format!("{e:?} (the matrix is not positive definite: an unconstrained or disconnected part?)")))?;
        Ok(Constrained { free, n_free, prescribed, k, k_fp, factor })
    }

    /// K_ff, the matrix that was factorised (rebuilt: it is not kept in memory).
    pub fn free_block(&self) -> Sparse {
        split(&self.k, &self.free, self.n_free, self.prescribed.len()).0
    }

    /// Values of the prescribed DOFs for the channel amplitudes `amps`.
    pub fn prescribed_values(&self, amps: &[f64]) -> Vec<f64> {
        self.prescribed.iter().map(|p| p.value.at(amps)).collect()
    }

    /// Solves K u = f with the prescribed values for `amps`; `f` has full length.
    pub fn solve(&self, f: &[f64], amps: &[f64]) -> Vec<f64> {
        let up = self.prescribed_values(amps);
        let mut rhs = Mat::<f64>::zeros(self.n_free, 1);
        for (d, &fi) in self.free.iter().zip(f) {
            if let Some(d) = d {
                rhs[(*d, 0)] = fi;
            }
        }
        sparse::sub_mul(&self.k_fp, &up, rhs.col_mut(0).try_as_col_major_mut().expect("contiguous column").as_slice_mut());
        self.factor.solve_in_place(rhs.as_mut());
        let mut u = vec![0.0; f.len()];
        for (dof, d) in self.free.iter().enumerate() {
            if let Some(d) = d {
                u[dof] = rhs[(*d, 0)];
            }
        }
        for (p, v) in self.prescribed.iter().zip(up) {
            u[p.dof] = v;
        }
        u
    }

    /// Free-DOF columns → full-length columns (zeros at prescribed DOFs).
    pub fn expand(&self, x: &Mat<f64>) -> Mat<f64> {
        let mut full = Mat::<f64>::zeros(self.free.len(), x.ncols());
        for (d, f) in self.free.iter().enumerate() {
            if let Some(f) = *f {
                for j in 0..x.ncols() {
                    full[(d, j)] = x[(f, j)];
                }
            }
        }
        full
    }
}

/// K_ff of K with the `prescribed` DOFs eliminated, without factorising it.
pub fn free_block_of(k: &Sparse, prescribed: &[Prescribed]) -> Sparse {
    let (free, n_free) = numbering(k.nrows(), prescribed);
    split(k, &free, n_free, prescribed.len()).0
}

/// Index of each DOF among the free ones (in DOF order), and their count.
fn numbering(n: usize, prescribed: &[Prescribed]) -> (Vec<Option<usize>>, usize) {
    let mut is_prescribed = vec![false; n];
    for p in prescribed {
        is_prescribed[p.dof] = true;
    }
    let mut free = vec![None; n];
    let mut n_free = 0;
    for (f, pres) in free.iter_mut().zip(&is_prescribed) {
        if !pres {
            *f = Some(n_free);
            n_free += 1;
        }
    }
    (free, n_free)
}

/// (K_ff, K_fp) of K for the free numbering `free`. K's columns hold sorted
/// rows and the free numbering is monotonic, so both blocks are read off in
/// CSC order directly.
fn split(k: &Sparse, free: &[Option<usize>], n_free: usize, n_pres: usize) -> (Sparse, Sparse) {
    let sym = k.symbolic();
    let vals = k.val();
    let (mut ff_ptr, mut ff_row, mut ff_val) = (vec![0usize], Vec::new(), Vec::new());
    let (mut fp_ptr, mut fp_row, mut fp_val) = (vec![0usize], Vec::new(), Vec::new());
    for c in 0..k.ncols() {
        let range = sym.col_range(c);
        let (ptr, row, val) =
            if free[c].is_some() { (&mut ff_ptr, &mut ff_row, &mut ff_val) } else { (&mut fp_ptr, &mut fp_row, &mut fp_val) };
        for (r, v) in sym.row_idx()[range.clone()].iter().zip(&vals[range]) {
            if let Some(fr) = free[*r] {
                row.push(fr);
                val.push(*v);
            }
        }
        ptr.push(row.len());
    }
    let k_ff = SparseColMat::new(SymbolicSparseColMat::new_checked(n_free, n_free, ff_ptr, None, ff_row), ff_val);
    let k_fp = SparseColMat::new(SymbolicSparseColMat::new_checked(n_free, n_pres, fp_ptr, None, fp_row), fp_val);
    (k_ff, k_fp)
}
