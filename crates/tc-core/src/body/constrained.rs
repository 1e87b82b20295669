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
use super::ordering;
use super::spec::Load;
use crate::error::{Error, Result};
use crate::fe::sparse::{self, Sparse};
use crate::memory::{sparse_bytes, Budget};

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
    /// The blocks K_fp (free × prescribed: the loads of prescribed values and,
    /// transposed, the reactions) and K_pp (prescribed × prescribed, reactions);
    /// K itself is not kept (`Body::assembled` rebuilds it).
    pub k_fp: Sparse,
    pub k_pp: Sparse,
    /// P K_ff Pᵀ = L Lᵀ with the free contact DOFs last.
    pub factor: Factor,
    /// Per contact DOF given to [`Constrained::new`], in its order: its
    /// position in the trailing block of L, `None` when it is prescribed.
    pub contact: Vec<Option<usize>>,
}

/// A field analysed (prescribed DOFs eliminated, ordered, symbolic factor)
/// but not yet factorised: what [`Constrained::new`] holds between its memory
/// check and the numeric factorisation, so that a body can check both fields'
/// peaks together and factorise them at once.
pub struct Pending {
    body: String,
    what: &'static str,
    free: Vec<Option<usize>>,
    n_free: usize,
    prescribed: Vec<Prescribed>,
    k_ff: Sparse,
    k_fp: Sparse,
    k_pp: Sparse,
    analysis: Analysis,
    contact: Vec<Option<usize>>,
}

impl Constrained {
    /// Eliminates `prescribed` from `k` and factorises K_ff with the free ones
    /// of `contact` (DOF indices, distinct) last; `body` and `what` name the
    /// matrix in a factorisation or memory error. `budget` is charged with
    /// K_fp, K_pp and the factor, and checked before the numeric factorisation.
    pub fn new(
        body: &str,
        what: &'static str,
        k: Sparse,
        prescribed: Vec<Prescribed>,
        contact: &[usize],
        budget: &mut Budget,
    ) -> Result<Self> {
        let fail = |detail: String| Error::Factorization { body: body.to_string(), matrix: what, detail };
        let orders = ordering::candidates(k.symbolic(), contact).map_err(fail)?;
        let p = Self::analyse(body, what, &k, &prescribed, contact, &orders)?;
        drop(k);
        budget.hold(p.held_bytes());
        budget.check(p.peak_bytes(), || p.describe())?;
        let c = p.factorize()?;
        budget.hold(c.factor.bytes());
        Ok(c)
    }

    /// The steps of [`Constrained::new`] before its memory check: elimination,
    /// the best of the candidate orders of K's DOFs (`orders`, contact DOFs
    /// last; [`ordering::best`]) restricted to the free DOFs, and the
    /// symbolic factorisation.
    pub fn analyse(
        body: &str,
        what: &'static str,
        k: &Sparse,
        prescribed: &[Prescribed],
        contact: &[usize],
        orders: &[ordering::Candidate],
    ) -> Result<Pending> {
        let mut prescribed = prescribed.to_vec();
        prescribed.sort_by_key(|p| p.dof);
        let (free, n_free) = numbering(k.nrows(), &prescribed);
        let fail = |detail: String| Error::Factorization { body: body.to_string(), matrix: what, detail };
        let mut n_last = 0;
        let mut position = Vec::with_capacity(contact.len());
        for &d in contact {
            match free.get(d) {
                Some(Some(_)) => {
                    position.push(Some(n_last));
                    n_last += 1;
                }
                Some(None) => position.push(None),
                None => return Err(fail(format!("contact DOF {d} is out of range ({} DOFs)", free.len()))),
            }
        }
        let (k_ff, k_fp, k_pp) = split(k, &free, n_free, prescribed.len(), true);
        let order = ordering::best(orders, &free, k_ff.symbolic()).map_err(fail)?;
        if order.fwd[n_free - n_last..].iter().ne(contact.iter().filter_map(|&d| free[d]).collect::<Vec<_>>().iter()) {
            return Err(fail("the ordering does not put the contact DOFs last".into()));
        }
        let analysis = Analysis::with_ordering(k_ff.as_ref(), &order, n_last, Default::default()).map_err(fail)?;
        Ok(Pending { body: body.to_string(), what, free, n_free, prescribed, k_ff, k_fp, k_pp, analysis, contact: position })
    }

    /// (K u)_p at the prescribed DOFs (in [`Constrained::prescribed`]'s order):
    /// K_pf u_f + K_pp u_p, for the reactions; `u` has full length.
    pub fn prescribed_rows(&self, u: &[f64]) -> Vec<f64> {
        let uf: Vec<f64> = {
            let mut uf = vec![0.0; self.n_free];
            for (d, f) in self.free.iter().enumerate() {
                if let Some(f) = f {
                    uf[*f] = u[d];
                }
            }
            uf
        };
        let up: Vec<f64> = self.prescribed.iter().map(|p| u[p.dof]).collect();
        let mut r = vec![0.0; self.prescribed.len()];
        for (kp, rp) in r.iter_mut().enumerate() {
            // column kp of K_fp is row kp of K_pf (K symmetric)
            let (fp, pp) = (self.k_fp.symbolic(), self.k_pp.symbolic());
            let a: f64 = fp.row_idx()[fp.col_range(kp)].iter().zip(&self.k_fp.val()[fp.col_range(kp)]).map(|(i, v)| v * uf[*i]).sum();
            let b: f64 = pp.row_idx()[pp.col_range(kp)].iter().zip(&self.k_pp.val()[pp.col_range(kp)]).map(|(i, v)| v * up[*i]).sum();
            *rp = a + b;
        }
        r
    }

    /// Values of the prescribed DOFs for the channel amplitudes `amps`.
    pub fn prescribed_values(&self, amps: &[f64]) -> Vec<f64> {
        self.prescribed.iter().map(|p| p.value.at(amps)).collect()
    }

    /// Solves K u = f with the prescribed values for `amps`; `f` has full length.
    pub fn solve(&self, f: &[f64], amps: &[f64]) -> Vec<f64> {
        self.solve_many(&[(f, amps)]).pop().unwrap_or_default()
    }

    /// [`Constrained::solve`] for several (f, amps) at once: one multi-right-hand-side solve.
    pub fn solve_many(&self, cases: &[(&[f64], &[f64])]) -> Vec<Vec<f64>> {
        let mut rhs = Mat::<f64>::zeros(self.n_free, cases.len());
        let mut ups = Vec::with_capacity(cases.len());
        for (j, &(f, amps)) in cases.iter().enumerate() {
            let up = self.prescribed_values(amps);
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

impl Pending {
    /// Bytes kept from here on besides the factor: K_fp and K_pp.
    pub fn held_bytes(&self) -> f64 {
        sparse_bytes(self.k_fp.compute_nnz(), self.k_fp.ncols()) + sparse_bytes(self.k_pp.compute_nnz(), self.k_pp.ncols())
    }

    /// Peak bytes of the numeric factorisation on top of what is held: K_ff,
    /// the factor's values and structure, faer's scratch.
    pub fn peak_bytes(&self) -> f64 {
        sparse_bytes(self.k_ff.compute_nnz(), self.n_free) + self.analysis.peak_bytes(factor_parallelism(self.n_free))
    }

    /// Free DOFs.
    pub fn n_free(&self) -> usize {
        self.n_free
    }

    /// The ordering rule chosen.
    pub fn rule(&self) -> ordering::Rule {
        self.analysis.rule()
    }

    /// What a memory error names.
    pub fn describe(&self) -> String {
        format!("body '{}': the Cholesky factor of {} (nnz(L) = {}) and its work space", self.body, self.what, self.analysis.nnz_l())
    }

    /// The numeric factorisation; K_ff is dropped.
    pub fn factorize(self) -> Result<Constrained> {
        let Pending { body, what, free, n_free, prescribed, k_ff, k_fp, k_pp, analysis, contact } = self;
        let factor = analysis.factorize(k_ff.as_ref(), factor_parallelism(n_free)).map_err(|detail| Error::Factorization {
            body,
            matrix: what,
            detail,
        })?;
        Ok(Constrained { free, n_free, prescribed, k_fp, k_pp, factor, contact })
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

/// (K_ff, K_fp, K_pp) of K for the free numbering `free` (prescribed DOFs
/// numbered in increasing order), K_ff's lower triangle only when `lower`
/// (what the factorisation reads: half the memory). K's columns hold sorted
/// rows and both numberings are monotonic, so the blocks are read off in CSC
/// order directly.
fn split(k: &Sparse, free: &[Option<usize>], n_free: usize, n_pres: usize, lower: bool) -> (Sparse, Sparse, Sparse) {
    let sym = k.symbolic();
    let vals = k.val();
    let mut pres = vec![usize::MAX; free.len()];
    let mut np = 0;
    for (d, f) in free.iter().enumerate() {
        if f.is_none() {
            pres[d] = np;
            np += 1;
        }
    }
    let (mut ff_ptr, mut ff_row, mut ff_val) = (vec![0usize], Vec::new(), Vec::new());
    let (mut fp_ptr, mut fp_row, mut fp_val) = (vec![0usize], Vec::new(), Vec::new());
    let (mut pp_ptr, mut pp_row, mut pp_val) = (vec![0usize], Vec::new(), Vec::new());
    for c in 0..k.ncols() {
        let range = sym.col_range(c);
        let rows_vals = sym.row_idx()[range.clone()].iter().zip(&vals[range]);
        if free[c].is_some() {
            for (r, v) in rows_vals {
                if let Some(fr) = free[*r] {
                    if !(lower && *r < c) {
                        ff_row.push(fr);
                        ff_val.push(*v);
                    }
                }
            }
            ff_ptr.push(ff_row.len());
        } else {
            for (r, v) in rows_vals {
                match free[*r] {
                    Some(fr) => {
                        fp_row.push(fr);
                        fp_val.push(*v);
                    }
                    None => {
                        pp_row.push(pres[*r]);
                        pp_val.push(*v);
                    }
                }
            }
            fp_ptr.push(fp_row.len());
            pp_ptr.push(pp_row.len());
        }
    }
    let k_ff = SparseColMat::new(SymbolicSparseColMat::new_checked(n_free, n_free, ff_ptr, None, ff_row), ff_val);
    let k_fp = SparseColMat::new(SymbolicSparseColMat::new_checked(n_free, n_pres, fp_ptr, None, fp_row), fp_val);
    let k_pp = SparseColMat::new(SymbolicSparseColMat::new_checked(n_pres, n_pres, pp_ptr, None, pp_row), pp_val);
    (k_ff, k_fp, k_pp)
}

/// faer's parallelism for the numeric factorisation: sequential. On the
/// 2-core machine of docs/benchmarks.md § Scale, faer's parallel supernodal
/// factorisation with two threads was slower than with one at every size
/// from 10³ to 10⁶ DOFs (by 5–25 %), so the second thread goes to the
/// condensation's sweeps instead (`condensation::workers`).
fn factor_parallelism(n_free: usize) -> Par {
    let _ = n_free;
    Par::Seq
}
