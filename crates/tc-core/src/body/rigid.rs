//! Rigid-body modes of a body (eq 1): which motions the supports leave free,
//! and the artificial supports that remove exactly the declared free modes so
//! that the stiffness can be factorised; the modes' amplitudes φ then enter the
//! LCP as unknowns (eqs 45–49).

use nalgebra::{Matrix3, Vector3};

use crate::error::{Error, Result};
use crate::mode::RigidMode;

/// The three rigid modes of a node set: value of mode `m` at DOF (node, comp).
#[derive(Debug, Clone)]
pub struct Modes {
    center: [f64; 2],
    scale: f64,
}

impl Modes {
    pub fn new(coords: &[[f64; 2]]) -> Self {
        let n = coords.len() as f64;
        let c = coords.iter().fold([0.0, 0.0], |s, p| [s[0] + p[0] / n, s[1] + p[1] / n]);
        let scale =
            coords.iter().map(|p| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
        Modes { center: c, scale }
    }
    /// Displacement component `comp` (0 = x, 1 = y) at point `p` for a unit amplitude of `m`.
    pub fn value(&self, m: RigidMode, p: [f64; 2], comp: usize) -> f64 {
        match (m, comp) {
            (RigidMode::Tx, 0) | (RigidMode::Ty, 1) => 1.0,
            (RigidMode::Tx, _) | (RigidMode::Ty, _) => 0.0,
            (RigidMode::Rz, 0) => -(p[1] - self.center[1]) / self.scale,
            (RigidMode::Rz, _) => (p[0] - self.center[0]) / self.scale,
        }
    }
    fn row(&self, p: [f64; 2], comp: usize) -> Vector3<f64> {
        Vector3::from_fn(|i, _| self.value(RigidMode::ALL[i], p, comp))
    }
}

/// Checks that the constrained DOFs (`constrained[2*node+comp]`) leave free
/// exactly the `declared` modes, and picks one artificial support DOF per
/// declared mode (preferring nodes not flagged in `avoid`).
pub fn supports(body: &str, coords: &[[f64; 2]], constrained: &[bool], declared: &[RigidMode], avoid: &[bool]) -> Result<Vec<usize>> {
    let modes = Modes::new(coords);
    let mut g = Matrix3::<f64>::zeros();
    let mut nc = 0usize;
    for (dof, _) in constrained.iter().enumerate().filter(|(_, c)| **c) {
        let r = modes.row(coords[dof / 2], dof % 2);
        g += r * r.transpose();
        nc += 1;
    }
    let tol = 1e-10 * (nc.max(1) as f64);
    for &m in declared {
        if g[(m.index(), m.index())] > tol {
            return Err(Error::ConstrainedRigidMode { body: body.to_string(), mode: m });
        }
    }
    let eig = g.symmetric_eigen();
    let n_free = eig.eigenvalues.iter().filter(|&&l| l <= tol).count();
    if n_free > declared.len() {
        let undeclared: Vec<&str> =
            RigidMode::ALL.iter().filter(|m| !declared.contains(m) && g[(m.index(), m.index())] <= tol).map(|m| m.name()).collect();
        let modes = if undeclared.is_empty() { "a combination of tx, ty and rz".to_string() } else { undeclared.join(", ") };
        return Err(Error::FreeRigidModes { body: body.to_string(), modes });
    }
    // Greedy Gram–Schmidt on the declared components: each support must add
    // an independent direction within the free subspace.
    let d: Vec<usize> = declared.iter().map(|m| m.index()).collect();
    let mut basis: Vec<Vec<f64>> = Vec::new();
    let mut chosen = Vec::new();
    let n_avoid = avoid.iter().filter(|a| **a).count().max(1) as f64;
    let ac = coords.iter().zip(avoid).filter(|(_, a)| **a).fold([0.0, 0.0], |s, (p, _)| [s[0] + p[0] / n_avoid, s[1] + p[1] / n_avoid]);
    for _ in 0..d.len() {
        let mut best: Option<(f64, usize)> = None;
        for dof in 0..constrained.len() {
            if constrained[dof] || chosen.contains(&dof) {
                continue;
            }
            let p = coords[dof / 2];
            let (_, norm) = orthogonal_part(&modes, p, dof % 2, &d, &basis);
            let dist = ((p[0] - ac[0]).powi(2) + (p[1] - ac[1]).powi(2)).sqrt() / modes.scale;
            // independence first, then keep away from contact nodes
            let score = norm * if avoid[dof / 2] { 0.5 } else { 1.0 } + 1e-3 * dist;
            if norm > 1e-6 && best.is_none_or(|(s, _)| score > s) {
                best = Some((score, dof));
            }
        }
        let Some((_, dof)) = best else {
            return Err(Error::FreeRigidModes { body: body.to_string(), modes: "modes that no support can remove".into() });
        };
        let (v, norm) = orthogonal_part(&modes, coords[dof / 2], dof % 2, &d, &basis);
        basis.push(v.iter().map(|x| x / norm).collect());
        chosen.push(dof);
    }
    Ok(chosen)
}

/// The declared components `d` of the modes at DOF (p, comp), minus their
/// projection on the orthonormal `basis` (one Gram–Schmidt step), and its norm.
fn orthogonal_part(modes: &Modes, p: [f64; 2], comp: usize, d: &[usize], basis: &[Vec<f64>]) -> (Vec<f64>, f64) {
    let full = modes.row(p, comp);
    let mut v: Vec<f64> = d.iter().map(|&i| full[i]).collect();
    for b in basis {
        let dot: f64 = v.iter().zip(b).map(|(x, y)| x * y).sum();
        v.iter_mut().zip(b).for_each(|(x, y)| *x -= dot * y);
    }
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    (v, norm)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Vec<[f64; 2]> {
        vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
    }

    #[test]
    fn symmetry_line_leaves_ty_free() {
        let c = square();
        let mut con = vec![false; 8];
        con[0] = true; // node 0 x
        con[6] = true; // node 3 x
        assert!(
            supports("b", &c, &con, &[], &[false; 4]).is_err_and(|e| matches!(e, Error::FreeRigidModes { ref modes, .. } if modes == "ty"))
        );
        let s = supports("b", &c, &con, &[RigidMode::Ty], &[true, true, false, false]).unwrap();
        assert_eq!(s.len(), 1);
        assert_eq!(s[0] % 2, 1);
        assert!(s[0] / 2 >= 2, "support placed away from the avoided nodes");
        let e = supports("b", &c, &con, &[RigidMode::Tx], &[false; 4]).unwrap_err();
        assert!(matches!(e, Error::ConstrainedRigidMode { mode: RigidMode::Tx, .. }));
    }

    #[test]
    fn fully_free_body_needs_three_supports() {
        let c = square();
        let con = vec![false; 8];
        let s = supports("b", &c, &con, &RigidMode::ALL, &[false; 4]).unwrap();
        assert_eq!(s.len(), 3);
        let e = supports("b", &c, &con, &[RigidMode::Tx, RigidMode::Ty], &[false; 4]).unwrap_err();
        assert!(matches!(e, Error::FreeRigidModes { ref modes, .. } if modes == "rz"));
    }
}
