//! Set-up once per M: validation of M and the groups, Ruiz equilibration,
//! and the split into the mechanical and follower blocks
//!
//! ```text
//!   M̃ = D_r M D_c,   M̃ = [M̃_mm M̃_mf; 0 M̃_ff]   (followers last)
//! ```
//!
//! Complementarity is invariant under positive diagonal scalings, so the
//! scaled LCP has the solutions of the original one, w = D_c w̃.

use std::borrow::Cow;

use faer::Mat;

use super::api::LcpFailure;
use super::verify::column_scales;

/// M and the groups, validated, equilibrated and split into the mechanical and
/// follower blocks once for every right-hand side (O(n²) work and memory).
/// M is borrowed ([`Setup::new`]) or owned ([`Setup::owned`]); verification
/// always uses it unscaled.
pub struct Setup<'a> {
    pub(super) m: Cow<'a, Mat<f64>>,
    pub(super) n: usize,
    pub(super) groups: Vec<(usize, usize)>,
    pub(super) follower: Vec<bool>,
    pub(super) leader_group: Vec<Option<usize>>,
    /// Global index of each mechanical / follower local index.
    pub(super) mech: Vec<usize>,
    pub(super) fol: Vec<usize>,
    /// Local index of each global index within its block.
    pub(super) loc: Vec<usize>,
    pub(super) dr: Vec<f64>,
    pub(super) dc: Vec<f64>,
    /// Scaled blocks: mechanical rows × mechanical columns; the loaded
    /// mechanical rows `mf_rows` × follower columns; follower × follower.
    pub(super) mm: Mat<f64>,
    pub(super) mf: Mat<f64>,
    pub(super) mf_rows: Vec<usize>,
    pub(super) ff: Mat<f64>,
    /// Column scales of the original M for [`verify`].
    pub(super) kappa: Vec<f64>,
}

pub(super) fn col_slice(m: &Mat<f64>, j: usize) -> &[f64] {
    m.col(j).try_as_col_major().expect("contiguous columns").as_slice()
}

impl<'a> Setup<'a> {
    pub fn new(m: &'a Mat<f64>, groups: &[(usize, usize)]) -> Result<Self, LcpFailure> {
        Self::build(Cow::Borrowed(m), groups)
    }

    fn build(mc: Cow<'a, Mat<f64>>, groups: &[(usize, usize)]) -> Result<Self, LcpFailure> {
        let m: &Mat<f64> = &mc;
        let n = m.nrows();
        if m.ncols() != n {
            return Err(LcpFailure::Input { reason: format!("M is {}×{}, not square", m.nrows(), m.ncols()) });
        }
        for j in 0..n {
            if let Some(i) = col_slice(m, j).iter().position(|v| !v.is_finite()) {
                return Err(LcpFailure::Input { reason: format!("M[{i},{j}] is not finite") });
            }
        }
        let mut follower = vec![false; n];
        let mut leader_group = vec![None; n];
        let mut seen = vec![false; n];
        for (g, &(a, b)) in groups.iter().enumerate() {
            if a >= n || b >= n || a == b || seen[a] || seen[b] {
                return Err(LcpFailure::Input { reason: format!("group {g} ({a}, {b}) is out of range or overlaps another") });
            }
            seen[a] = true;
            seen[b] = true;
            follower[b] = true;
            leader_group[a] = Some(g);
        }
        let mech: Vec<usize> = (0..n).filter(|&i| !follower[i]).collect();
        let fol: Vec<usize> = (0..n).filter(|&i| follower[i]).collect();
        for &j in &mech {
            let col = col_slice(m, j);
            if let Some(&i) = fol.iter().find(|&&i| col[i] != 0.0) {
                return Err(LcpFailure::Input {
                    reason: format!("follower row {i} depends on non-follower column {j} (pairing needs block-triangular rows)"),
                });
            }
        }
        let mut loc = vec![0; n];
        for (l, &i) in mech.iter().enumerate() {
            loc[i] = l;
        }
        for (l, &i) in fol.iter().enumerate() {
            loc[i] = l;
        }
        let (dr, dc) = equilibrate(m);
        let scaled = |rows: &[usize], cols: &[usize]| {
            let mut out = Mat::<f64>::zeros(rows.len(), cols.len());
            for (jl, &j) in cols.iter().enumerate() {
                let src = col_slice(m, j);
                for (il, &i) in rows.iter().enumerate() {
                    out[(il, jl)] = dr[i] * src[i] * dc[j];
                }
            }
            out
        };
        // the followers load only some mechanical rows (no T⁻ row, say): B_mf x_f
        // is formed over those
        let mf_rows: Vec<usize> = (0..mech.len()).filter(|&l| fol.iter().any(|&j| col_slice(m, j)[mech[l]] != 0.0)).collect();
        let loaded: Vec<usize> = mf_rows.iter().map(|&l| mech[l]).collect();
        let (mm, mf, ff) = (scaled(&mech, &mech), scaled(&loaded, &fol), scaled(&fol, &fol));
        let kappa = column_scales(m);
        Ok(Setup { m: mc, n, groups: groups.to_vec(), follower, leader_group, mech, fol, loc, dr, dc, mm, mf, mf_rows, ff, kappa })
    }

    /// The same, owning M (for a matrix built only for the solver, as the staggered method's block).
    pub fn owned(m: Mat<f64>, groups: &[(usize, usize)]) -> Result<Setup<'static>, LcpFailure> {
        Setup::build(Cow::Owned(m), groups)
    }

    /// LCP size n.
    pub fn n(&self) -> usize {
        self.n
    }
}

/// Ruiz equilibration: row scale `dr`, column scale `dc` with D_r M D_c ≈ unit max-norm rows and columns.
fn equilibrate(m: &Mat<f64>) -> (Vec<f64>, Vec<f64>) {
    let n = m.nrows();
    let (mut dr, mut dc) = (vec![1.0; n], vec![1.0; n]);
    for _ in 0..6 {
        let mut rmax = vec![0.0f64; n];
        let mut cmax = vec![0.0f64; n];
        for j in 0..n {
            let cj = dc[j];
            let mut cm = 0.0f64;
            for ((rm, &v), &ri) in rmax.iter_mut().zip(col_slice(m, j)).zip(&dr) {
                let a = (v * ri * cj).abs();
                *rm = rm.max(a);
                cm = cm.max(a);
            }
            cmax[j] = cm;
        }
        for i in 0..n {
            if rmax[i] > 0.0 {
                dr[i] /= rmax[i].sqrt();
            }
            if cmax[i] > 0.0 {
                dc[i] /= cmax[i].sqrt();
            }
        }
    }
    (dr, dc)
}
