//! Static condensation onto the contact nodes (eqs 30–35).
//!
//! For body k with contact nodes c (m nodes), the block-triangular system of
//! eq 24 gives, with the prescribed DOFs eliminated,
//!
//! ```text
//!   θ_c = B_θθ q_c + θ̄_c,        B_θθ = E_θᵀ K_θθ⁻¹ E_θ                  (m×m)
//!   u_c = B_uu f_c + B_uθ q_c + ū_c, B_uu = E_uᵀ K_uu⁻¹ E_u              (2m×2m)
//!                                  B_uθ = −E_uᵀ K_uu⁻¹ K_uθ K_θθ⁻¹ E_θ   (2m×m)
//! ```
//!
//! where E selects the contact DOFs: B = K̂⁻¹ of eq 34, formed column block by
//! column block from multi-right-hand-side solves with the body's sparse
//! Cholesky factors — never from a dense inverse of the full matrix. The load
//! terms ū, θ̄ of eq 35 are the contact-node values of a solve with the
//! external loads alone (see [`Body::solve`]).

use faer::linalg::solvers::Solve;
use faer::Mat;

use crate::body::{Body, Constrained};
use crate::fe::sparse;

/// Condensed flexibility of one body at its contact nodes; DOF order
/// (u_x, u_y) per node for `uu`/`ut` rows, node order as given.
#[derive(Debug, Clone)]
pub struct Flexibility {
    pub nodes: Vec<usize>,
    pub uu: Mat<f64>,
    pub ut: Mat<f64>,
    pub tt: Mat<f64>,
}

/// Right-hand-side columns solved at once.
const BLOCK: usize = 64;

/// Solves K X = E for the listed DOFs, in column blocks; `visit(j0, X_block)` sees full-length columns.
fn solve_unit_columns(c: &Constrained, dofs: &[usize], mut visit: impl FnMut(usize, &Mat<f64>)) {
    for j0 in (0..dofs.len()).step_by(BLOCK) {
        let nb = BLOCK.min(dofs.len() - j0);
        let mut rhs = Mat::<f64>::zeros(c.n_free, nb);
        for (j, &d) in dofs[j0..j0 + nb].iter().enumerate() {
            if let Some(f) = c.free[d] {
                rhs[(f, j)] = 1.0;
            }
        }
        c.factor.solve_in_place(rhs.as_mut());
        visit(j0, &c.expand(&rhs));
    }
}

/// Condenses `body` onto `nodes`.
pub fn condense(body: &Body, nodes: &[usize]) -> Flexibility {
    let m = nodes.len();
    let udofs: Vec<usize> = nodes.iter().flat_map(|&v| [2 * v, 2 * v + 1]).collect();
    let mut uu = Mat::<f64>::zeros(2 * m, 2 * m);
    solve_unit_columns(&body.mech, &udofs, |j0, x| {
        for j in 0..x.ncols() {
            for (i, &d) in udofs.iter().enumerate() {
                uu[(i, j0 + j)] = x[(d, j)];
            }
        }
    });
    symmetrize(&mut uu);
    let mut ut = Mat::<f64>::zeros(2 * m, m);
    let mut tt = Mat::<f64>::zeros(m, m);
    if let Some(th) = &body.therm {
        solve_unit_columns(th, nodes, |j0, y| {
            for j in 0..y.ncols() {
                for (i, &v) in nodes.iter().enumerate() {
                    tt[(i, j0 + j)] = y[(v, j)];
                }
            }
            // coupling: Z = K_uθ Y (thermal load of a unit heat input), then u = K_uu⁻¹ Z
            let mut z = Mat::<f64>::zeros(body.mech.n_free, y.ncols());
            sparse::for_each(&body.kut, |r, col, val| {
                if let Some(fr) = body.mech.free[r] {
                    for j in 0..y.ncols() {
                        z[(fr, j)] += val * y[(col, j)];
                    }
                }
            });
            body.mech.factor.solve_in_place(z.as_mut());
            let zu = body.mech.expand(&z);
            for j in 0..y.ncols() {
                for (i, &d) in udofs.iter().enumerate() {
                    ut[(i, j0 + j)] = -zu[(d, j)];
                }
            }
        });
        symmetrize(&mut tt);
    }
    Flexibility { nodes: nodes.to_vec(), uu, ut, tt }
}

fn symmetrize(a: &mut Mat<f64>) {
    let n = a.nrows();
    for j in 0..n {
        for i in 0..j {
            let v = 0.5 * (a[(i, j)] + a[(j, i)]);
            a[(i, j)] = v;
            a[(j, i)] = v;
        }
    }
}

/// Bytes the dense condensed matrices of a body with `m` contact nodes need.
pub fn bytes_needed(m: usize, thermal: bool) -> f64 {
    let m = m as f64;
    8.0 * (4.0 * m * m + if thermal { 3.0 * m * m } else { 0.0 })
}
