//! Element matrices of the thermo-elastic quadrilaterals (nalgebra
//! fixed-size) in each [`Formulation`] (plane strain, plane stress,
//! axisymmetric): K_uu (eq 25), K_uθ (eq 26), K_θθ (eq 27), nodal stresses,
//! and the edge integrals for tractions, heat flux (eq 10) and convection
//! (eqs 11, 19), all with the formulation's weight (1, t or 2πr).
//!
//! DOF order inside an element: (u_x, u_y) per node — (u_r, u_z) when
//! axisymmetric — nodes in element order.

use nalgebra::{Matrix2, SMatrix, SVector, Vector2, Vector3, Vector4};

use super::formulation::{beta_plane_stress, c_axisymmetric, c_plane_stress, Formulation, AXIS_TOL};
use super::material::Material;

/// Gauss–Legendre points and weights on [-1, 1].
pub fn gauss_1d(order: usize) -> &'static [(f64, f64)] {
    const G1: [(f64, f64); 1] = [(0.0, 2.0)];
    const G2: [(f64, f64); 2] = [(-0.577_350_269_189_625_8, 1.0), (0.577_350_269_189_625_8, 1.0)];
    const G3: [(f64, f64); 3] = [
        (-0.774_596_669_241_483_4, 0.555_555_555_555_555_6),
        (0.0, 0.888_888_888_888_888_9),
        (0.774_596_669_241_483_4, 0.555_555_555_555_555_6),
    ];
    const G4: [(f64, f64); 4] = [
        (-0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
        (-0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
        (0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
        (0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
    ];
    match order {
        1 => &G1,
        2 => &G2,
        3 => &G3,
        _ => &G4,
    }
}

/// Shape functions of a quadrilateral family with `N` nodes.
pub trait Shape<const N: usize> {
    /// Values N_a(ξ, η) and derivatives ∂N_a/∂(ξ, η) (row 0: ξ, row 1: η).
    fn eval(xi: f64, eta: f64) -> (SVector<f64, N>, SMatrix<f64, 2, N>);
    /// Natural coordinates of the nodes.
    fn nodes() -> [[f64; 2]; N];
}

/// 8-node serendipity quadrilateral.
pub struct Q8;
/// 4-node bilinear quadrilateral.
pub struct Q4;

const CORNERS: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];

impl Shape<4> for Q4 {
    fn eval(xi: f64, eta: f64) -> (SVector<f64, 4>, SMatrix<f64, 2, 4>) {
        let mut n = SVector::<f64, 4>::zeros();
        let mut d = SMatrix::<f64, 2, 4>::zeros();
        for (a, c) in CORNERS.iter().enumerate() {
            n[a] = 0.25 * (1.0 + c[0] * xi) * (1.0 + c[1] * eta);
            d[(0, a)] = 0.25 * c[0] * (1.0 + c[1] * eta);
            d[(1, a)] = 0.25 * c[1] * (1.0 + c[0] * xi);
        }
        (n, d)
    }
    fn nodes() -> [[f64; 2]; 4] {
        CORNERS
    }
}

impl Shape<8> for Q8 {
    fn eval(xi: f64, eta: f64) -> (SVector<f64, 8>, SMatrix<f64, 2, 8>) {
        let mut n = SVector::<f64, 8>::zeros();
        let mut d = SMatrix::<f64, 2, 8>::zeros();
        for (a, c) in CORNERS.iter().enumerate() {
            let (xa, ya) = (c[0], c[1]);
            let (p, q) = (1.0 + xa * xi, 1.0 + ya * eta);
            n[a] = 0.25 * p * q * (xa * xi + ya * eta - 1.0);
            d[(0, a)] = 0.25 * xa * q * (2.0 * xa * xi + ya * eta);
            d[(1, a)] = 0.25 * ya * p * (xa * xi + 2.0 * ya * eta);
        }
        // mid-side nodes: 4 (η=-1), 5 (ξ=1), 6 (η=1), 7 (ξ=-1)
        for (a, ya) in [(4usize, -1.0f64), (6, 1.0)] {
            n[a] = 0.5 * (1.0 - xi * xi) * (1.0 + ya * eta);
            d[(0, a)] = -xi * (1.0 + ya * eta);
            d[(1, a)] = 0.5 * ya * (1.0 - xi * xi);
        }
        for (a, xa) in [(5usize, 1.0f64), (7, -1.0)] {
            n[a] = 0.5 * (1.0 + xa * xi) * (1.0 - eta * eta);
            d[(0, a)] = 0.5 * xa * (1.0 - eta * eta);
            d[(1, a)] = -eta * (1.0 + xa * xi);
        }
        (n, d)
    }
    fn nodes() -> [[f64; 2]; 8] {
        [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0], [0.0, -1.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]
    }
}

/// Geometry at a natural point: shape values, Cartesian gradients (2×N), det J.
pub struct Point<const N: usize> {
    pub n: SVector<f64, N>,
    pub grad: SMatrix<f64, 2, N>,
    pub det_j: f64,
}

/// Maps shape derivatives to Cartesian ones at (ξ, η); `x` holds node coordinates.
pub fn point<S: Shape<N>, const N: usize>(x: &[[f64; 2]; N], xi: f64, eta: f64) -> Point<N> {
    let (n, d) = S::eval(xi, eta);
    let mut xm = SMatrix::<f64, N, 2>::zeros();
    for a in 0..N {
        xm[(a, 0)] = x[a][0];
        xm[(a, 1)] = x[a][1];
    }
    let j: Matrix2<f64> = d * xm; // J_ij = ∂x_j/∂ξ_i
    let det_j = j.determinant();
    let grad = j.try_inverse().map(|ji| ji * d).unwrap_or_else(SMatrix::zeros);
    Point { n, grad, det_j }
}

/// Element matrices: `kuu` (M×M, M = 2N), `kut` (M×N), `ktt` (N×N).
pub struct ElementMatrices<const N: usize, const M: usize> {
    pub kuu: SMatrix<f64, M, M>,
    pub kut: SMatrix<f64, M, N>,
    pub ktt: SMatrix<f64, N, N>,
}

/// Strain–displacement matrix B_u (eq 22), Voigt (xx, yy, 2xy), 3×M.
pub fn strain_matrix<const N: usize, const M: usize>(grad: &SMatrix<f64, 2, N>) -> SMatrix<f64, 3, M> {
    debug_assert_eq!(M, 2 * N);
    let mut b = SMatrix::<f64, 3, M>::zeros();
    for a in 0..N {
        let (gx, gy) = (grad[(0, a)], grad[(1, a)]);
        b[(0, 2 * a)] = gx;
        b[(1, 2 * a + 1)] = gy;
        b[(2, 2 * a)] = gy;
        b[(2, 2 * a + 1)] = gx;
    }
    b
}

/// Axisymmetric strain–displacement matrix, Voigt (rr, zz, 2rz, θθ), 4×M,
/// at a point of radius `r` > 0 (ε_θθ = u_r/r).
pub fn strain_matrix_axisymmetric<const N: usize, const M: usize>(
    n: &SVector<f64, N>,
    grad: &SMatrix<f64, 2, N>,
    r: f64,
) -> SMatrix<f64, 4, M> {
    let mut b = SMatrix::<f64, 4, M>::zeros();
    b.fixed_rows_mut::<3>(0).copy_from(&strain_matrix::<N, M>(grad));
    for a in 0..N {
        b[(3, 2 * a)] = n[a] / r;
    }
    b
}

/// The in-plane elasticity matrix, thermal modulus and thickness weight of a
/// plane formulation (plane strain: C, Eα/(1−2ν), 1; plane stress: C_σ, Eα/(1−ν), t).
fn plane_law(form: &Formulation, mat: &Material) -> (nalgebra::Matrix3<f64>, f64, f64) {
    match form {
        Formulation::PlaneStress { thickness } => (c_plane_stress(mat), beta_plane_stress(mat), *thickness),
        _ => (mat.c_plane_strain(), mat.beta(), 1.0),
    }
}

/// Integrates the element matrices with `order`×`order` Gauss points, with
/// the formulation's weight (1, t or 2πr at the Gauss point).
/// Returns `Err(det_j)` with the offending Jacobian if it is not positive at a
/// Gauss point (degenerate or inverted element).
pub fn element_matrices<S: Shape<N>, const N: usize, const M: usize>(
    x: &[[f64; 2]; N],
    mat: &Material,
    form: &Formulation,
    order: usize,
) -> Result<ElementMatrices<N, M>, f64> {
    let mut out = ElementMatrices { kuu: SMatrix::zeros(), kut: SMatrix::zeros(), ktt: SMatrix::zeros() };
    let g = gauss_1d(order);
    let scale = size2(x);
    if form.is_axisymmetric() {
        let c = c_axisymmetric(mat);
        let beta = mat.beta();
        let m = Vector4::new(1.0, 1.0, 0.0, 1.0);
        for &(xi, wi) in g {
            for &(eta, wj) in g {
                let p = point::<S, N>(x, xi, eta);
                if p.det_j <= 1e-12 * scale || !p.det_j.is_finite() {
                    return Err(p.det_j);
                }
                // Gauss points are interior: r > 0 even in an element touching the axis
                let r = (0..N).map(|a| p.n[a] * x[a][0]).sum::<f64>();
                let w = wi * wj * p.det_j * form.weight(r);
                let b = strain_matrix_axisymmetric::<N, M>(&p.n, &p.grad, r);
                out.kuu += b.transpose() * c * b * w;
                out.kut -= b.transpose() * m * p.n.transpose() * (beta * w);
                out.ktt += p.grad.transpose() * p.grad * (mat.k * w);
            }
        }
        return Ok(out);
    }
    let (c, beta, thickness) = plane_law(form, mat);
    let m = Vector3::new(1.0, 1.0, 0.0);
    for &(xi, wi) in g {
        for &(eta, wj) in g {
            let p = point::<S, N>(x, xi, eta);
            if p.det_j <= 1e-12 * scale || !p.det_j.is_finite() {
                return Err(p.det_j);
            }
            let w = wi * wj * p.det_j * thickness;
            let b = strain_matrix::<N, M>(&p.grad);
            out.kuu += b.transpose() * c * b * w;
            // eq 26: K_uθ = −∫ B_uᵀ β m N dV, so that K_uu u + K_uθ θ = f
            out.kut -= b.transpose() * m * p.n.transpose() * (beta * w);
            out.ktt += p.grad.transpose() * p.grad * (mat.k * w);
        }
    }
    Ok(out)
}

fn size2<const N: usize>(x: &[[f64; 2]; N]) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in x {
        for d in 0..2 {
            lo[d] = lo[d].min(p[d]);
            hi[d] = hi[d].max(p[d]);
        }
    }
    (hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2)
}

/// Stress [s_xx, s_yy, s_xy, s_out] at a point from the element's nodal
/// displacements `u` (M) and temperature excesses `t` = θ − T_ref (N):
/// σ = C·ε − β·ΔT·m (eq 4), and s_out = σ_zz = λ·tr ε − β·ΔT (plane strain),
/// 0 (plane stress), σ_θθ (axisymmetric; on the axis with the limit
/// ε_θθ = ∂u_r/∂r, see [`super::formulation`]). Also returns the heat flux
/// q = −k ∇θ (eq 6).
pub fn stress_flux<S: Shape<N>, const N: usize, const M: usize>(
    x: &[[f64; 2]; N],
    mat: &Material,
    form: &Formulation,
    u: &SVector<f64, M>,
    t: &SVector<f64, N>,
    xi: f64,
    eta: f64,
) -> ([f64; 4], [f64; 2]) {
    let p = point::<S, N>(x, xi, eta);
    let b = strain_matrix::<N, M>(&p.grad);
    let eps = b * u;
    let th = p.n.dot(t);
    let q: Vector2<f64> = -(p.grad * t) * mat.k;
    let s = match form {
        Formulation::PlaneStrain => {
            let beta = mat.beta();
            let s = mat.c_plane_strain() * eps - Vector3::new(beta * th, beta * th, 0.0);
            let szz = mat.lambda() * (eps[0] + eps[1]) - beta * th;
            [s[0], s[1], s[2], szz]
        }
        Formulation::PlaneStress { .. } => {
            let beta = beta_plane_stress(mat);
            let s = c_plane_stress(mat) * eps - Vector3::new(beta * th, beta * th, 0.0);
            [s[0], s[1], s[2], 0.0]
        }
        Formulation::Axisymmetric => {
            let r = (0..N).map(|a| p.n[a] * x[a][0]).sum::<f64>();
            let ur = (0..N).map(|a| p.n[a] * u[2 * a]).sum::<f64>();
            // on the axis u_r/r → ∂u_r/∂r (u_r = 0 there by symmetry)
            let ett = if r <= AXIS_TOL * size2(x).sqrt() { eps[0] } else { ur / r };
            let e4 = Vector4::new(eps[0], eps[1], eps[2], ett);
            let beta = mat.beta();
            let s = c_axisymmetric(mat) * e4 - Vector4::new(1.0, 1.0, 0.0, 1.0) * (beta * th);
            [s[0], s[1], s[2], s[3]]
        }
    };
    (s, [q[0], q[1]])
}

/// 1-D shape functions of an edge in `[start, (mid,) end]` order at s ∈ [-1, 1].
pub fn edge_shape(k: usize, s: f64) -> ([f64; 3], [f64; 3]) {
    if k == 2 {
        ([0.5 * (1.0 - s), 0.5 * (1.0 + s), 0.0], [-0.5, 0.5, 0.0])
    } else {
        ([0.5 * s * (s - 1.0), 1.0 - s * s, 0.5 * s * (s + 1.0)], [s - 0.5, -2.0 * s, s + 0.5])
    }
}

/// Consistent edge matrix ∫ N Nᵀ w ds (k×k, k = 2 or 3) and load vector
/// ∫ N w ds for the edge with node coordinates `x`; w is the formulation's
/// weight (1, t, or 2πr with r interpolated along the edge).
pub fn edge_mass(x: &[[f64; 2]], form: &Formulation) -> ([[f64; 3]; 3], [f64; 3]) {
    let k = x.len();
    let mut m = [[0.0; 3]; 3];
    let mut f = [0.0; 3];
    for &(s, w) in gauss_1d(3) {
        let (n, dn) = edge_shape(k, s);
        let (mut dx, mut dy) = (0.0, 0.0);
        for a in 0..k {
            dx += dn[a] * x[a][0];
            dy += dn[a] * x[a][1];
        }
        let r = (0..k).map(|a| n[a] * x[a][0]).sum::<f64>();
        let jw = w * (dx * dx + dy * dy).sqrt() * form.weight(r);
        for a in 0..k {
            f[a] += n[a] * jw;
            for b in 0..k {
                m[a][b] += n[a] * n[b] * jw;
            }
        }
    }
    (m, f)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn distorted_q8() -> [[f64; 2]; 8] {
        let c = [[0.0, 0.0], [2.2, 0.3], [2.5, 2.0], [-0.2, 1.6]];
        let mid = |a: [f64; 2], b: [f64; 2], o: [f64; 2]| [0.5 * (a[0] + b[0]) + o[0], 0.5 * (a[1] + b[1]) + o[1]];
        [
            c[0],
            c[1],
            c[2],
            c[3],
            mid(c[0], c[1], [0.05, -0.1]),
            mid(c[1], c[2], [0.1, 0.0]),
            mid(c[2], c[3], [0.0, 0.08]),
            mid(c[3], c[0], [-0.05, 0.0]),
        ]
    }

    #[test]
    fn partition_of_unity_and_derivative_sums() {
        for &(xi, eta) in &[(0.3, -0.7), (-1.0, 1.0), (0.0, 0.0)] {
            let (n, d) = <Q8 as Shape<8>>::eval(xi, eta);
            assert!((n.sum() - 1.0).abs() < 1e-14);
            assert!(d.row(0).sum().abs() < 1e-14 && d.row(1).sum().abs() < 1e-14);
            let (n4, _) = <Q4 as Shape<4>>::eval(xi, eta);
            assert!((n4.sum() - 1.0).abs() < 1e-14);
        }
        for (a, p) in <Q8 as Shape<8>>::nodes().iter().enumerate() {
            let (n, _) = <Q8 as Shape<8>>::eval(p[0], p[1]);
            for b in 0..8 {
                assert!((n[b] - if a == b { 1.0 } else { 0.0 }).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn rigid_modes_give_zero_forces_and_matrices_are_symmetric_psd() {
        let x = distorted_q8();
        let mat = Material { e: 206000.0, nu: 0.3, k: 0.052, alpha: 1.7e-5 };
        let em = element_matrices::<Q8, 8, 16>(&x, &mat, &Formulation::PlaneStrain, 3).unwrap();
        let kmax = em.kuu.amax();
        assert!((em.kuu - em.kuu.transpose()).amax() < 1e-12 * kmax);
        assert!((em.ktt - em.ktt.transpose()).amax() < 1e-12 * em.ktt.amax());
        let mut modes = vec![SVector::<f64, 16>::zeros(); 3];
        for a in 0..8 {
            modes[0][2 * a] = 1.0;
            modes[1][2 * a + 1] = 1.0;
            modes[2][2 * a] = -x[a][1];
            modes[2][2 * a + 1] = x[a][0];
        }
        for r in &modes {
            assert!((em.kuu * r).amax() < 1e-10 * kmax);
        }
        assert!((em.ktt * SVector::<f64, 8>::repeat(1.0)).amax() < 1e-12 * em.ktt.amax());
        let ev = em.kuu.symmetric_eigenvalues();
        assert!(ev.iter().all(|&l| l > -1e-10 * kmax));
        assert_eq!(ev.iter().filter(|&&l| l.abs() < 1e-8 * kmax).count(), 3);
        let et = em.ktt.symmetric_eigenvalues();
        assert!(et.iter().all(|&l| l > -1e-12 * em.ktt.amax()));
    }

    #[test]
    fn inverted_element_is_reported() {
        let mut x = distorted_q8();
        x.swap(0, 1);
        let mat = Material { e: 1.0, nu: 0.3, k: 1.0, alpha: 0.0 };
        assert!(element_matrices::<Q8, 8, 16>(&x, &mat, &Formulation::PlaneStrain, 3).is_err());
    }

    #[test]
    fn q8_edge_mass_matches_closed_form() {
        let (m, f) = edge_mass(&[[0.0, 0.0], [1.5, 0.0], [3.0, 0.0]], &Formulation::PlaneStrain);
        let l = 3.0 / 30.0;
        let exact = [[4.0, 2.0, -1.0], [2.0, 16.0, 2.0], [-1.0, 2.0, 4.0]];
        for a in 0..3 {
            for b in 0..3 {
                assert!((m[a][b] - l * exact[a][b]).abs() < 1e-14);
            }
        }
        assert!((f[0] - 0.5).abs() < 1e-14 && (f[1] - 2.0).abs() < 1e-14);
    }
}
