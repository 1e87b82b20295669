//! The shared, public solution check: for a candidate w, recompute z = M w + r
//! on the original (unscaled) data and measure
//!
//! ```text
//!   res = max_i max( |min(z_i, κ_i w_i)|, (−z_i)⁺, (−κ_i w_i)⁺ ) / s_i,
//!   s_i = max(|r_i| + Σ_j |M_ij w_j|, κ_i |w_i|),   κ_i = max_j |M_ji|
//! ```
//!
//! a relative residual whatever the scale of the data. Followers (paired
//! variables) are checked for complementarity only; their sign is free.

use faer::Mat;

use super::setup::col_slice;

/// Relative residual of a candidate solution on the original data, and the followers with negative values.
pub fn verify(m: &Mat<f64>, r: &[f64], w: &[f64], followers: &[bool]) -> (f64, Vec<f64>, Vec<usize>) {
    verify_with(m, &column_scales(m), r, w, followers)
}

/// κ_j = max_i |M_ij|, 1 for a zero column: the scale of w_j in [`verify`].
pub(super) fn column_scales(m: &Mat<f64>) -> Vec<f64> {
    (0..m.ncols())
        .map(|j| {
            let c = col_slice(m, j).iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if c > 0.0 {
                c
            } else {
                1.0
            }
        })
        .collect()
}

/// [`verify`] with the column scales κ_j = max_i |M_ij| (1 for a zero column) given.
pub(super) fn verify_with(m: &Mat<f64>, kappa: &[f64], r: &[f64], w: &[f64], followers: &[bool]) -> (f64, Vec<f64>, Vec<usize>) {
    let n = r.len();
    let mut z = r.to_vec();
    let mut zs: Vec<f64> = r.iter().map(|v| v.abs()).collect();
    for j in 0..n {
        if w[j] != 0.0 {
            for ((zi, si), mij) in z.iter_mut().zip(zs.iter_mut()).zip(col_slice(m, j)) {
                let t = mij * w[j];
                *zi += t;
                *si += t.abs();
            }
        }
    }
    let mut res = 0.0f64;
    let mut viol = Vec::new();
    for i in 0..n {
        let s = zs[i].max(kappa[i] * w[i].abs()).max(1e-300);
        let wi = w[i] * kappa[i];
        let comp = z[i].abs().min(wi.abs()) / s;
        let feas = if followers[i] { 0.0 } else { (-z[i]).max(-wi).max(0.0) / s };
        if followers[i] && (z[i] < -1e-9 * s || wi < -1e-9 * s) {
            viol.push(i);
        }
        res = res.max(comp).max(feas);
    }
    (res, z, viol)
}
