//! Global assembly of one body's matrices into faer sparse matrices:
//! K_uu (2n×2n, eq 25), K_uθ (2n×n, eq 26), K_θθ (n×n, eq 27 without the
//! convection term, which the boundary conditions add), in the body's
//! [`Formulation`]; and the nodal recovery of stresses and heat fluxes.

use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use nalgebra::SVector;

use super::element::{element_matrices, stress_flux, Shape, Q4, Q8};
use super::formulation::Formulation;
use super::material::Material;
use super::mesh::{ElementKind, Mesh};
use super::sparse::Sparse;
use crate::error::{Error, Result};

/// The assembled (unconstrained) matrices of a body.
pub struct Global {
    pub kuu: Sparse,
    pub kut: Sparse,
    pub ktt: Sparse,
}

fn gather<const N: usize>(mesh: &Mesh, e: usize) -> [[f64; 2]; N] {
    let el = mesh.element(e);
    std::array::from_fn(|a| mesh.coords()[el[a]])
}

/// CSC pattern of a node-block matrix: `dr` rows per node, `dc` columns per
/// node, a block wherever two nodes share an element. Built once from the node
/// adjacency, so assembly scatters straight into the values (no triplet sort).
struct Pattern {
    /// sorted neighbours of each node (itself included)
    adj: Vec<Vec<usize>>,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    dr: usize,
    dc: usize,
}

impl Pattern {
    fn new(mesh: &Mesh, dr: usize, dc: usize) -> Self {
        let n = mesh.n_nodes();
        let mut adj: Vec<Vec<usize>> = vec![Vec::new(); n];
        for e in 0..mesh.n_elements() {
            let el = mesh.element(e);
            for &b in el {
                adj[b].extend_from_slice(el);
            }
        }
        for a in adj.iter_mut() {
            a.sort_unstable();
            a.dedup();
        }
        let mut col_ptr = Vec::with_capacity(n * dc + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for (_b, nb) in adj.iter().enumerate() {
            for _cb in 0..dc {
                for &a in nb {
                    for ca in 0..dr {
                        row_idx.push(dr * a + ca);
                    }
                }
                col_ptr.push(row_idx.len());
            }
        }
        Pattern { adj, col_ptr, row_idx, dr, dc }
    }

    /// Offset of row DOF (a, ca) in column DOF (b, cb).
    fn offset(&self, a: usize, ca: usize, b: usize, cb: usize) -> usize {
        let k = self.adj[b].binary_search(&a).expect("nodes of one element are adjacent");
        self.col_ptr[self.dc * b + cb] + self.dr * k + ca
    }

    fn into_sparse(self, nrows: usize, val: Vec<f64>) -> Sparse {
        let ncols = self.col_ptr.len() - 1;
        SparseColMat::new(SymbolicSparseColMat::new_checked(nrows, ncols, self.col_ptr, None, self.row_idx), val)
    }
}

fn assemble_kind<S: Shape<N>, const N: usize, const M: usize>(
    body: &str,
    mesh: &Mesh,
    mat: &Material,
    form: &Formulation,
    order: usize,
) -> Result<Global> {
    let n = mesh.n_nodes();
    let (pu, pc, pt) = (Pattern::new(mesh, 2, 2), Pattern::new(mesh, 2, 1), Pattern::new(mesh, 1, 1));
    let (mut vu, mut vc, mut vt) = (vec![0.0; pu.row_idx.len()], vec![0.0; pc.row_idx.len()], vec![0.0; pt.row_idx.len()]);
    for e in 0..mesh.n_elements() {
        let x = gather::<N>(mesh, e);
        let em = element_matrices::<S, N, M>(&x, mat, form, order).map_err(|det_j| Error::BadElement {
            body: body.to_string(),
            element: e,
            det_j,
        })?;
        // an overflow (E = 1e308, say) would otherwise surface as a factorisation
        // that is "not positive definite"
        if em.kuu.iter().chain(em.kut.iter()).chain(em.ktt.iter()).any(|v| !v.is_finite()) {
            return Err(Error::Input {
                what: format!(
                    "body '{body}': element {e}'s matrices overflow double precision (material E = {:e}, k = {:e}, \
                     alpha = {:e}; element size {:e} mm): rescale the units",
                    mat.e,
                    mat.k,
                    mat.alpha,
                    (x[2][0] - x[0][0]).hypot(x[2][1] - x[0][1])
                ),
            });
        }
        let el = mesh.element(e);
        for b in 0..N {
            for a in 0..N {
                // one adjacency search per node pair, shared by its DOF components
                let (ou, oc, ot) = (pu.offset(el[a], 0, el[b], 0), pc.offset(el[a], 0, el[b], 0), pt.offset(el[a], 0, el[b], 0));
                let du = pu.col_ptr[2 * el[b] + 1] - pu.col_ptr[2 * el[b]];
                for cb in 0..2 {
                    for ca in 0..2 {
                        vu[ou + cb * du + ca] += em.kuu[(2 * a + ca, 2 * b + cb)];
                    }
                }
                for ca in 0..2 {
                    vc[oc + ca] += em.kut[(2 * a + ca, b)];
                }
                vt[ot] += em.ktt[(a, b)];
            }
        }
    }
    Ok(Global { kuu: pu.into_sparse(2 * n, vu), kut: pc.into_sparse(2 * n, vc), ktt: pt.into_sparse(n, vt) })
}

/// Assembles K_uu, K_uθ, K_θθ with `order`×`order` Gauss points.
pub fn assemble(body: &str, mesh: &Mesh, mat: &Material, form: &Formulation, order: usize) -> Result<Global> {
    match mesh.kind() {
        ElementKind::Q8 => assemble_kind::<Q8, 8, 16>(body, mesh, mat, form, order),
        ElementKind::Q4 => assemble_kind::<Q4, 4, 8>(body, mesh, mat, form, order),
    }
}

fn recover_kind<S: Shape<N>, const N: usize, const M: usize>(
    mesh: &Mesh,
    mat: &Material,
    form: &Formulation,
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
            let (sa, qa) = stress_flux::<S, N, M>(&x, mat, form, &ue, &te, nat[a][0], nat[a][1]);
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

/// Nodal stresses [s_xx, s_yy, s_xy, s_out] (s_out = σ_zz in plane strain,
/// 0 in plane stress, σ_θθ when axisymmetric) and heat fluxes, evaluated at
/// the nodes of each element and averaged over the elements sharing a node.
/// `t` holds the temperature excesses θ − T_ref.
pub fn recover(mesh: &Mesh, mat: &Material, form: &Formulation, u: &[f64], t: &[f64]) -> (Vec<[f64; 4]>, Vec<[f64; 2]>) {
    match mesh.kind() {
        ElementKind::Q8 => recover_kind::<Q8, 8, 16>(mesh, mat, form, u, t),
        ElementKind::Q4 => recover_kind::<Q4, 4, 8>(mesh, mat, form, u, t),
    }
}
