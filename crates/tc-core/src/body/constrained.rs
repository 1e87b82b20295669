//! One field of a body (displacement or temperature) with its prescribed DOFs
//! eliminated: for K partitioned into free (f) and prescribed (p) DOFs,
//!
//! ```text
//!   K_ff x_f = b_f − K_fp x_p,        P K_ff Pᵀ = L Lᵀ  ([`Factor`], contact DOFs last)
//! ```
//!
//! factorised once (symbolic and numeric) and reused for every right-hand side
//! of every increment. The free contact DOFs, in the order given, are ordered
//! last, so that the trailing block of L condenses the field onto them
//! (`condensation.rs`); a prescribed contact DOF has no place there
//! ([`Constrained::contact`] is `None` for it). The memory of the numeric
//! factorisation is checked against the [`Budget`] after the symbolic phase,
//! when nnz(L) is known, and before any value of L is allocated.

use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{Mat, Par};

use super::factor::{Analysis, Factor};
use super::spec::Load;
use crate::error::{Error, Result};
use crate::fe::sparse::{self, Sparse};
use crate::memory::{sparse_bytes, Budget};

/// A prescribed DOF: its index, its value, and whether it is an artificial
/// support (one that removes a declared rigid-body mode, eq 1).
#[derive(Debug, Clone, Copy)]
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
    /// P K_ff Pᵀ = L Lᵀ with the free contact DOFs last.
    pub factor: Factor,
    /// Per contact DOF given to [`Constrained::new`], in its order: its
    /// position in the trailing block of L, `None` when it is prescribed.
    pub contact: Vec<Option<usize>>,
}

impl Constrained {
    /// Eliminates `prescribed` from `k` and factorises K_ff with the free ones
    /// of `contact` (DOF indices, distinct) last; `body` and `what` name the
    /// matrix in a factorisation or memory error. `budget` is charged with K,
    /// K_fp and the factor, and checked before the numeric factorisation.
    pub fn new(
        body: &str,
        what: &'static str,
        k: Sparse,
        mut prescribed: Vec<Prescribed>,
        contact: &[usize],
        budget: &mut Budget,
    ) -> Result<Self> {
        prescribed.sort_by_key(|p| p.dof);
        let (free, n_free) = numbering(k.nrows(), &prescribed);
        let (k_ff, k_fp) = split(&k, &free, n_free, prescribed.len(), true);
        budget.hold(sparse_bytes(k.compute_nnz(), k.ncols()) + sparse_bytes(k_fp.compute_nnz(), k_fp.ncols()));
        let fail = |detail: String| Error::Factorization { body: body.to_string(), matrix: what, detail };
        let mut last = Vec::with_capacity(contact.len());
        let mut position = Vec::with_capacity(contact.len());
        for &d in contact {
            match free.get(d) {
                Some(Some(f)) => {
                    position.push(Some(last.len()));
                    last.push(*f);
                }
                Some(None) => position.push(None),
                None => return Err(fail(format!("contact DOF {d} is out of range ({} DOFs)", free.len()))),
            }
        }
        let analysis = Analysis::new(k_ff.as_ref(), &last).map_err(fail)?;
        let par = factor_parallelism(n_free);
        budget.check(sparse_bytes(k_ff.compute_nnz(), n_free) + analysis.peak_bytes(par), || {
            format!("body '{body}': the Cholesky factor of {what} (nnz(L) = {}) and its work space", analysis.nnz_l())
        })?;
        let factor = analysis.factorize(k_ff.as_ref(), par).map_err(fail)?;
        drop(k_ff);
        budget.hold(factor.bytes());
        Ok(Constrained { free, n_free, prescribed, k, k_fp, factor, contact: position })
    }

    /// K_ff, the matrix that was factorised (rebuilt: it is not kept in memory).
    pub fn free_block(&self) -> Sparse {
        split(&self.k, &self.free, self.n_free, self.prescribed.len(), false).0
    }

    /// Values of the prescribed DOFs at load factor λ.
    pub fn prescribed_values(&self, lam: f64) -> Vec<f64> {
        self.prescribed.iter().map(|p| p.value.at(lam)).collect()
    }

    /// Solves K u = f with the prescribed values at λ; `f` has full length.
    pub fn solve(&self, f: &[f64], lam: f64) -> Vec<f64> {
        self.solve_many(&[(f, lam)]).pop().unwrap_or_default()
    }

    /// [`Constrained::solve`] for several (f, λ) at once: one multi-right-hand-side solve.
    pub fn solve_many(&self, cases: &[(&[f64], f64)]) -> Vec<Vec<f64>> {
        let mut rhs = Mat::<f64>::zeros(self.n_free, cases.len());
        let mut ups = Vec::with_capacity(cases.len());
        for (j, &(f, lam)) in cases.iter().enumerate() {
            let up = self.prescribed_values(lam);
            let col = rhs.col_as_slice_mut(j);
            for (d, &fi) in self.free.iter().zip(f) {
                if let Some(d) = d {
                    col[*d] = fi;
                }
            }
            sparse::sub_mul(&self.k_fp, &up, col);
            ups.push(up);
        }
        self.factor.solve_in_place(rhs.as_mut(), Par::Seq);
        cases
            .iter()
            .zip(ups)
            .enumerate()
            .map(|(j, (&(f, _), up))| {
                let col = rhs.col_as_slice(j);
                let mut u = vec![0.0; f.len()];
                for (dof, d) in self.free.iter().enumerate() {
                    if let Some(d) = d {
                        u[dof] = col[*d];
                    }
                }
                for (p, v) in self.prescribed.iter().zip(up) {
                    u[p.dof] = v;
                }
                u
            })
            .collect()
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
    split(k, &free, n_free, prescribed.len(), false).0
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

/// (K_ff, K_fp) of K for the free numbering `free`, K_ff's lower triangle
/// only when `lower` (what the factorisation reads: half the memory). K's
/// columns hold sorted rows and the free numbering is monotonic, so both
/// blocks are read off in CSC order directly.
fn split(k: &Sparse, free: &[Option<usize>], n_free: usize, n_pres: usize, lower: bool) -> (Sparse, Sparse) {
    let sym = k.symbolic();
    let vals = k.val();
    let (mut ff_ptr, mut ff_row, mut ff_val) = (vec![0usize], Vec::new(), Vec::new());
    let (mut fp_ptr, mut fp_row, mut fp_val) = (vec![0usize], Vec::new(), Vec::new());
    for c in 0..k.ncols() {
        let range = sym.col_range(c);
        let (ptr, row, val) =
            if free[c].is_some() { (&mut ff_ptr, &mut ff_row, &mut ff_val) } else { (&mut fp_ptr, &mut fp_row, &mut fp_val) };
        let skip_upper = lower && free[c].is_some();
        for (r, v) in sym.row_idx()[range.clone()].iter().zip(&vals[range]) {
            if let Some(fr) = free[*r] {
                if skip_upper && *r < c {
                    continue;
                }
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

/// faer's parallelism for the numeric factorisation of an n_free × n_free
/// matrix: faer's global setting (docs/formulation.md §2.1 for what it buys).
fn factor_parallelism(n_free: usize) -> Par {
    let _ = n_free;
    faer::get_global_parallelism()
}
