//! Global assembly of one body's matrices into faer sparse matrices:
//! K_uu (2n×2n, eq 25), K_uθ (2n×n, eq 26), K_θθ (n×n, eq 27 without the
//! convection term, which the boundary conditions add).

use faer::sparse::{SparseColMat, Triplet};
use nalgebra::SVector;

use crate::element::{element_matrices, stress_flux, Shape, Q4, Q8};
use crate::error::{Error, Result};
use crate::material::Material;
use crate::mesh::{ElementKind, Mesh};

pub type Sparse = SparseColMat<usize, f64>;

/// The assembled (unconstrained) matrices of a body.
pub struct Global {
    pub kuu: Sparse,
    pub kut: Sparse,
    pub ktt: Sparse,
}

/// Builds a sparse matrix from triplets (duplicates are summed).
pub fn sparse(nrows: usize, ncols: usize, t: &[Triplet<usize, usize, f64>]) -> Sparse {
    SparseColMat::try_new_from_triplets(nrows, ncols, t).expect("triplet indices are in range by construction")
}

fn gather<const N: usize>(mesh: &Mesh, e: usize) -> [[f64; 2]; N] {
    let el = mesh.element(e);
    std::array::from_fn(|a| mesh.coords()[el[a]])
}

fn assemble_kind<S: Shape<N>, const N: usize, const M: usize>(body: &str, mesh: &Mesh, mat: &Material, order: usize) -> Result<Global> {
    let n = mesh.n_nodes();
    let ne = mesh.n_elements();
    let mut tu = Vec::with_capacity(ne * M * M);
    let mut tc = Vec::with_capacity(ne * M * N);
    let mut tt = Vec::with_capacity(ne * N * N);
    for e in 0..ne {
        let x = gather::<N>(mesh, e);
        let em =
            element_matrices::<S, N, M>(&x, mat, order).map_err(|det_j| Error::BadElement { body: body.to_string(), element: e, det_j })?;
        let el = mesh.element(e);
        let dof = |i: usize| 2 * el[i / 2] + i % 2;
        for j in 0..M {
            for i in 0..M {
                tu.push(Triplet::new(dof(i), dof(j), em.kuu[(i, j)]));
            }
            for b in 0..N {
                tc.push(Triplet::new(dof(j), el[b], em.kut[(j, b)]));
            }
        }
        for b in 0..N {
            for a in 0..N {
                tt.push(Triplet::new(el[a], el[b], em.ktt[(a, b)]));
            }
        }
    }
    Ok(Global { kuu: sparse(2 * n, 2 * n, &tu), kut: sparse(2 * n, n, &tc), ktt: sparse(n, n, &tt) })
}

/// Assembles K_uu, K_uθ, K_θθ with `order`×`order` Gauss points.
pub fn assemble(body: &str, mesh: &Mesh, mat: &Material, order: usize) -> Result<Global> {
    match mesh.kind() {
        ElementKind::Q8 => assemble_kind::<Q8, 8, 16>(body, mesh, mat, order),
        ElementKind::Q4 => assemble_kind::<Q4, 4, 8>(body, mesh, mat, order),
    }
}

fn recover_kind<S: Shape<N>, const N: usize, const M: usize>(
    mesh: &Mesh,
    mat: &Material,
    u: &[f64],
    t: &[f64],
) -> (Vec<[f64; 4]>, Vec<[f64; 2]>) {
    let n = mesh.n_nodes();
    let mut s = vec![[0.0; 4]; n];
    let mut q = vec![[0.0; 2]; n];
    let mut cnt = vec![0u32; n];
    let nat = S::nodes();
    for e in 0..mesh.n_elements() {
        let x = gather::<N>(mesh, e);
        let el = mesh.element(e);
        let ue = SVector::<f64, M>::from_fn(|i, _| u[2 * el[i / 2] + i % 2]);
        let te = SVector::<f64, N>::from_fn(|a, _| t[el[a]]);
        for a in 0..N {
            let (sa, qa) = stress_flux::<S, N, M>(&x, mat, &ue, &te, nat[a][0], nat[a][1]);
            let v = el[a];
            for c in 0..4 {
                s[v][c] += sa[c];
            }
            q[v][0] += qa[0];
            q[v][1] += qa[1];
            cnt[v] += 1;
        }
    }
    for v in 0..n {
        let c = f64::from(cnt[v].max(1));
        s[v].iter_mut().for_each(|x| *x /= c);
        q[v].iter_mut().for_each(|x| *x /= c);
    }
    (s, q)
}

/// Nodal stresses (σ_xx, σ_yy, σ_xy, σ_zz) and heat fluxes, evaluated at the
/// nodes of each element and averaged over the elements sharing a node.
pub fn recover(mesh: &Mesh, mat: &Material, u: &[f64], t: &[f64]) -> (Vec<[f64; 4]>, Vec<[f64; 2]>) {
    match mesh.kind() {
        ElementKind::Q8 => recover_kind::<Q8, 8, 16>(mesh, mat, u, t),
        ElementKind::Q4 => recover_kind::<Q4, 4, 8>(mesh, mat, u, t),
    }
}
