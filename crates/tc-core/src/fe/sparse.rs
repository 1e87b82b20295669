//! Sparse matrices in faer's CSC format and the few kernels the core needs
//! beyond faer: building from triplets, y −= A x, and the sum of two patterns.

use faer::sparse::{SparseColMat, Triplet};

/// A real sparse matrix in compressed-column form.
pub type Sparse = SparseColMat<usize, f64>;

/// Builds a sparse matrix from triplets (duplicates are summed).
pub fn from_triplets(nrows: usize, ncols: usize, t: &[Triplet<usize, usize, f64>]) -> Sparse {
    SparseColMat::try_new_from_triplets(nrows, ncols, t).expect("triplet indices are in range by construction")
}

/// Visits the stored entries (row, column, value) column by column.
pub fn for_each(a: &Sparse, mut f: impl FnMut(usize, usize, f64)) {
    let sym = a.symbolic();
    for c in 0..a.ncols() {
        let range = sym.col_range(c);
        for (r, v) in sym.row_idx()[range.clone()].iter().zip(&a.val()[range]) {
            f(*r, c, *v);
        }
    }
}

/// y −= A x.
pub fn sub_mul(a: &Sparse, x: &[f64], y: &mut [f64]) {
    let sym = a.symbolic();
    for (c, &xc) in x.iter().enumerate() {
        if xc == 0.0 {
            continue;
        }
        let range = sym.col_range(c);
        for (r, v) in sym.row_idx()[range.clone()].iter().zip(&a.val()[range]) {
            y[*r] -= v * xc;
        }
    }
}

/// y = A x.
pub fn mul(a: &Sparse, x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; a.nrows()];
    let neg: Vec<f64> = x.iter().map(|v| -v).collect();
    sub_mul(a, &neg, &mut y);
    y
}

/// A + B (same shape).
pub fn add(a: &Sparse, b: &Sparse) -> Sparse {
    let mut t = Vec::new();
    for m in [a, b] {
        for_each(m, |r, c, v| t.push(Triplet::new(r, c, v)));
    }
    from_triplets(a.nrows(), a.ncols(), &t)
}
