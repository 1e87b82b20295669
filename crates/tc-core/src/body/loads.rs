//! From boundary conditions to nodal data: prescribed values (eqs 7, 9),
//! consistent nodal forces of tractions and pressures (eq 8), heat inputs of
//! fluxes (eq 10) and the convection matrix and load (eqs 11, 19, 27), each
//! split by amplitude channel ([`Load`]): f = Σ_c a_c f_c.

use faer::sparse::Triplet;

use super::spec::{Bc, BodySpec, Load};
use crate::error::{Error, Result};
use crate::fe::element::{edge_mass, edge_shape, gauss_1d};

/// Nodal data of one body's boundary conditions.
pub struct NodalLoads {
    /// External mechanical loads (2n) of each amplitude channel.
    pub f: Vec<Vec<f64>>,
    /// Heat inputs (n) of each amplitude channel.
    pub q: Vec<Vec<f64>>,
    /// Convection's contribution to K_θθ: ∫ h N Nᵀ ds.
    pub convection: Vec<Triplet<usize, usize, f64>>,
    /// Prescribed displacement of each DOF (2n) and temperature of each node (n).
    pub u_prescribed: Vec<Option<Load>>,
    pub t_prescribed: Vec<Option<Load>>,
}

impl NodalLoads {
    pub fn new(spec: &BodySpec) -> Result<Self> {
        let name = &spec.name;
        let mesh = &spec.mesh;
        let n = mesh.n_nodes();
        let k = mesh.kind().edge_nodes();
        let channels = spec.max_channel().max(Load::RAMP) + 1;
        let mut out = NodalLoads {
            f: vec![vec![0.0; 2 * n]; channels],
            q: vec![vec![0.0; n]; channels],
            convection: Vec::new(),
            u_prescribed: vec![None; 2 * n],
            t_prescribed: vec![None; n],
        };
        let edge_x = |ed: &[usize]| ed.iter().map(|&v| mesh.coords()[v]).collect::<Vec<_>>();
        for bc in &spec.bcs {
            match bc {
                Bc::Displacement { nodes, comp, value } => {
                    for &v in nodes {
                        set_once(&mut out.u_prescribed[2 * v + comp], value, || {
                            format!("body '{name}': node {v}: displacement {} prescribed twice with different values", ["x", "y"][*comp])
                        })?;
                    }
                }
                Bc::Temperature { nodes, value } => {
                    for &v in nodes {
                        set_once(&mut out.t_prescribed[v], value, || {
                            format!("body '{name}': node {v}: temperature prescribed twice with different values")
                        })?;
                    }
                }
                Bc::Traction { boundary, tx, ty } => {
                    for ed in mesh.boundary(name, boundary)?.chunks(k) {
                        let (_, fe) = edge_mass(&edge_x(ed), &spec.formulation);
                        for (a, &v) in ed.iter().enumerate() {
                            for (c, l) in [tx, ty].iter().enumerate() {
                                for &(ch, val) in l.terms() {
                                    out.f[ch][2 * v + c] += fe[a] * val;
                                }
                            }
                        }
                    }
                }
                Bc::Pressure { boundary, p } => {
                    let normals = mesh.boundary_normals(name, boundary)?;
                    let nodes = mesh.boundary_nodes(name, boundary)?;
                    for ed in mesh.boundary(name, boundary)?.chunks(k) {
                        let x = edge_x(ed);
                        // ∫ N_a (−p n) w ds with n ds = s·(dy, −dx) dξ; s orients it outward
                        let sgn = orient(&x, &nodes, &normals, ed);
                        for &(xi, w) in gauss_1d(3) {
                            let (nsh, dn) = edge_shape(k, xi);
                            let (mut dx, mut dy) = (0.0, 0.0);
                            for a in 0..k {
                                dx += dn[a] * x[a][0];
                                dy += dn[a] * x[a][1];
                            }
                            // the formulation's weight: 1, t or 2πr
                            let w = w * spec.formulation.weight((0..k).map(|a| nsh[a] * x[a][0]).sum());
                            for (a, &v) in ed.iter().enumerate() {
                                for &(ch, val) in p.terms() {
                                    out.f[ch][2 * v] -= val * nsh[a] * sgn * dy * w;
                                    out.f[ch][2 * v + 1] += val * nsh[a] * sgn * dx * w;
                                }
                            }
                        }
                    }
                }
                Bc::HeatFlux { boundary, q } => {
                    for ed in mesh.boundary(name, boundary)?.chunks(k) {
                        let (_, fe) = edge_mass(&edge_x(ed), &spec.formulation);
                        for (a, &v) in ed.iter().enumerate() {
                            for &(ch, val) in q.terms() {
                                out.q[ch][v] += fe[a] * val;
                            }
                        }
                    }
                }
                Bc::Convection { boundary, h, t_inf } => {
                    for ed in mesh.boundary(name, boundary)?.chunks(k) {
                        let (me, fe) = edge_mass(&edge_x(ed), &spec.formulation);
                        for (a, &v) in ed.iter().enumerate() {
                            for &(ch, val) in t_inf.terms() {
                                out.q[ch][v] += h * fe[a] * val;
                            }
                            for (b, &w) in ed.iter().enumerate() {
                                out.convection.push(Triplet::new(v, w, h * me[a][b]));
                            }
                        }
                    }
                }
            }
        }
        Ok(out)
    }
}

fn set_once(slot: &mut Option<Load>, v: &Load, msg: impl Fn() -> String) -> Result<()> {
    match slot {
        Some(old) if old != v => Err(Error::Input { what: msg() }),
        _ => {
            *slot = Some(v.clone());
            Ok(())
        }
    }
}

/// +1 when (dy, −dx) along the edge points outward, else −1.
fn orient(x: &[[f64; 2]], nodes: &[usize], normals: &[[f64; 2]], ed: &[usize]) -> f64 {
    let k = x.len();
    let (dx, dy) = (x[k - 1][0] - x[0][0], x[k - 1][1] - x[0][1]);
    let i = nodes.iter().position(|&v| v == ed[0]).unwrap_or(0);
    if dy * normals[i][0] - dx * normals[i][1] >= 0.0 {
        1.0
    } else {
        -1.0
    }
}
