//! A deformable body: mesh, material and boundary conditions (eqs 7–11), its
//! assembled matrices with the prescribed DOFs eliminated, and the sparse
//! Cholesky factors of K_uu and K_θθ, computed once and reused for every
//! right-hand side and increment (the system of eq 24 is block triangular:
//! K_θθ θ = q first, then K_uu u = f − K_uθ θ).

use std::time::Instant;

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, SymbolicSparseColMat, Triplet};
use faer::{Mat, Side};

use crate::assembly::{assemble, recover, sparse, Sparse};
use crate::element::edge_mass;
use crate::error::{check_finite, Error, Result};
use crate::material::Material;
use crate::mesh::Mesh;
use crate::rigid::{self, Modes, RigidMode};

/// A load value as a function of the load factor λ ∈ [0, 1]: `constant + ramped·λ`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Load {
    pub constant: f64,
    pub ramped: f64,
}

impl Load {
    pub fn new(value: f64, ramp: bool) -> Self {
        if ramp {
            Load { constant: 0.0, ramped: value }
        } else {
            Load { constant: value, ramped: 0.0 }
        }
    }
    pub fn at(&self, lam: f64) -> f64 {
        self.constant + self.ramped * lam
    }
    pub fn is_zero(&self) -> bool {
        self.constant == 0.0 && self.ramped == 0.0
    }
}

/// A boundary condition. Node lists are mesh node indices; edge-based loads name a boundary.
#[derive(Debug, Clone, PartialEq)]
pub enum Bc {
    /// u_comp = value on the nodes (comp 0 = x, 1 = y) (eq 7).
    Displacement { nodes: Vec<usize>, comp: usize, value: Load },
    /// θ = value on the nodes (eq 9).
    Temperature { nodes: Vec<usize>, value: Load },
    /// Traction (t_x, t_y) on a boundary, N/mm² (eq 8).
    Traction { boundary: String, tx: Load, ty: Load },
    /// Normal pressure on a boundary (positive pushes into the body).
    Pressure { boundary: String, p: Load },
    /// Heat flux into the body, W/mm² (eq 10).
    HeatFlux { boundary: String, q: Load },
    /// Convection h·(θ − T∞) out of the body (eqs 11, 19, 27).
    Convection { boundary: String, h: f64, t_inf: Load },
}

/// Everything that defines a body.
#[derive(Debug, Clone)]
pub struct BodySpec {
    pub name: String,
    pub mesh: Mesh,
    pub material: Material,
    /// Gauss order per direction; `None` = the element's full integration.
    pub gauss: Option<usize>,
    pub bcs: Vec<Bc>,
    /// Rigid-body motions the supports leave free (eq 1).
    pub free_modes: Vec<RigidMode>,
}

impl BodySpec {
    pub fn new(name: &str, mesh: Mesh, material: Material) -> Self {
        BodySpec { name: name.to_string(), mesh, material, gauss: None, bcs: Vec::new(), free_modes: Vec::new() }
    }

    /// Validates material, loads, node indices; cheap, before any assembly.
    pub fn validate(&self) -> Result<()> {
        self.material.validate(&self.name)?;
        if let Some(g) = self.gauss {
            if !(1..=4).contains(&g) {
                return Err(Error::Input { what: format!("body '{}': Gauss order {g} not in 1..=4", self.name) });
            }
        }
        let nn = self.mesh.n_nodes();
        for (i, bc) in self.bcs.iter().enumerate() {
            let what = format!("body '{}': boundary condition {i}", self.name);
            let (nodes, vals): (Option<&Vec<usize>>, Vec<f64>) = match bc {
                Bc::Displacement { nodes, comp, value } => {
                    if *comp > 1 {
                        return Err(Error::Input { what: format!("{what}: displacement component {comp} (expected 0 or 1)") });
                    }
                    (Some(nodes), vec![value.constant, value.ramped])
                }
                Bc::Temperature { nodes, value } => (Some(nodes), vec![value.constant, value.ramped]),
                Bc::Traction { boundary, tx, ty } => {
                    self.mesh.boundary(&self.name, boundary)?;
                    (None, vec![tx.constant, tx.ramped, ty.constant, ty.ramped])
                }
                Bc::Pressure { boundary, p } | Bc::HeatFlux { boundary, q: p } => {
                    self.mesh.boundary(&self.name, boundary)?;
                    (None, vec![p.constant, p.ramped])
                }
                Bc::Convection { boundary, h, t_inf } => {
                    self.mesh.boundary(&self.name, boundary)?;
                    if !(*h >= 0.0) {
                        return Err(Error::Input { what: format!("{what}: convection coefficient h = {h} must be >= 0") });
                    }
                    (None, vec![*h, t_inf.constant, t_inf.ramped])
                }
            };
            check_finite(&what, &vals)?;
            if let Some(nodes) = nodes {
                if let Some(&n) = nodes.iter().find(|&&n| n >= nn) {
                    return Err(Error::Input { what: format!("{what}: node {n} out of range ({nn} nodes)") });
                }
            }
        }
        Ok(())
    }

    /// True when some thermal load of this body is non-zero.
    pub fn has_thermal_load(&self) -> bool {
        self.bcs.iter().any(|bc| match bc {
            Bc::Temperature { value, .. } => !value.is_zero(),
            Bc::HeatFlux { q, .. } => !q.is_zero(),
            Bc::Convection { h, t_inf, .. } => *h > 0.0 && !t_inf.is_zero(),
            _ => false,
        })
    }
}

/// A field (displacement or temperature) with its prescribed DOFs eliminated
/// and the free-free block factorised.
pub struct Constrained {
    /// DOF → index among the free DOFs, or `usize::MAX` when prescribed.
    pub free: Vec<usize>,
    pub n_free: usize,
    /// Prescribed DOFs and their values.
    pub pres: Vec<usize>,
    pub pres_val: Vec<Load>,
    /// Artificial supports among `pres` (rigid-mode supports).
    pub artificial: Vec<bool>,
    /// Full matrix (for reactions), free-prescribed coupling block.
    pub k: Sparse,
    pub k_fp: Sparse,
    pub factor: Llt<usize, f64>,
}

impl Constrained {
    fn new(body: &str, what: &'static str, k: Sparse, pres: Vec<(usize, Load, bool)>) -> Result<Self> {
        let n = k.nrows();
        let mut free = vec![0usize; n];
        for (d, _, _) in &pres {
            free[*d] = usize::MAX;
        }
        let mut n_free = 0;
        for f in free.iter_mut() {
            if *f != usize::MAX {
                *f = n_free;
                n_free += 1;
            }
        }
        // K's columns hold sorted rows and the free numbering is monotonic, so the
        // free-free and free-prescribed blocks are read off in CSC order directly
        let sym = k.symbolic();
        let vals = k.val();
        let (mut ff_ptr, mut ff_row, mut ff_val) = (vec![0usize], Vec::new(), Vec::new());
        let (mut fp_ptr, mut fp_row, mut fp_val) = (vec![0usize], Vec::new(), Vec::new());
        for c in 0..n {
            let range = sym.col_range(c);
            let (ptr, row, val) =
                if free[c] != usize::MAX { (&mut ff_ptr, &mut ff_row, &mut ff_val) } else { (&mut fp_ptr, &mut fp_row, &mut fp_val) };
            for (r, v) in sym.row_idx()[range.clone()].iter().zip(&vals[range]) {
                if free[*r] != usize::MAX {
                    row.push(free[*r]);
                    val.push(*v);
                }
            }
            ptr.push(row.len());
        }
        let kff = SparseColMat::new(SymbolicSparseColMat::new_checked(n_free, n_free, ff_ptr, None, ff_row), ff_val);
        let k_fp = SparseColMat::new(SymbolicSparseColMat::new_checked(n_free, pres.len(), fp_ptr, None, fp_row), fp_val);
        let fail = |detail: String| Error::Factorization { body: body.to_string(), matrix: what, detail };
        let symbolic = SymbolicLlt::try_new(kff.symbolic(), Side::Lower).map_err(|e| fail(format!("{e:?}")))?;
        let factor = Llt::try_new_with_symbolic(symbolic, kff.as_ref(), Side::Lower)
            .map_err(|e| fail(format!("{e:?} (the matrix is not positive definite: an unconstrained or disconnected part?)")))?;
        Ok(Constrained {
            free,
            n_free,
            pres_val: pres.iter().map(|p| p.1).collect(),
            artificial: pres.iter().map(|p| p.2).collect(),
            pres: pres.into_iter().map(|p| p.0).collect(),
            k,
            k_fp,
            factor,
        })
    }

    /// Solves K u = f with the prescribed values at λ; `f` has full length.
    pub fn solve(&self, f: &[f64], lam: f64) -> Vec<f64> {
        let up: Vec<f64> = self.pres_val.iter().map(|l| l.at(lam)).collect();
        let mut rhs = Mat::<f64>::zeros(self.n_free, 1);
        for (d, &fi) in self.free.iter().zip(f) {
            if *d != usize::MAX {
                rhs[(*d, 0)] = fi;
            }
        }
        sub_spmv(&self.k_fp, &up, rhs.col_mut(0).try_as_col_major_mut().unwrap().as_slice_mut());
        self.factor.solve_in_place(rhs.as_mut());
        let mut u = vec![0.0; f.len()];
        for (dof, d) in self.free.iter().enumerate() {
            if *d != usize::MAX {
                u[dof] = rhs[(*d, 0)];
            }
        }
        for (j, &d) in self.pres.iter().enumerate() {
            u[d] = up[j];
        }
        u
    }
}

/// y −= A x (A sparse CSC).
fn sub_spmv(a: &Sparse, x: &[f64], y: &mut [f64]) {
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

/// y = A x (A sparse CSC).
pub fn spmv(a: &Sparse, x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; a.nrows()];
    let neg: Vec<f64> = x.iter().map(|v| -v).collect();
    sub_spmv(a, &neg, &mut y);
    y
}

/// Stage timings of a body's setup, seconds.
#[derive(Debug, Clone, Copy, Default)]
pub struct SetupTimings {
    pub assembly: f64,
    pub factorization: f64,
}

/// A body ready to solve: factorised K_uu (and K_θθ when the problem is thermal).
pub struct Body {
    pub spec: BodySpec,
    pub mech: Constrained,
    /// `None` when the problem carries no thermal load (θ ≡ 0).
    pub therm: Option<Constrained>,
    pub kut: Sparse,
    /// External mechanical loads (2n) and heat inputs (n): constant and ramped parts.
    pub f_ext: [Vec<f64>; 2],
    pub q_ext: [Vec<f64>; 2],
    pub modes: Modes,
    pub timings: SetupTimings,
}

/// Result of a full solve of one body.
#[derive(Debug, Clone)]
pub struct Fields {
    /// Nodal displacements, interleaved (u_x, u_y), 2n.
    pub u: Vec<f64>,
    /// Nodal temperatures, n.
    pub t: Vec<f64>,
}

impl Body {
    /// Assembles and factorises. `thermal`: whether the problem solves for
    /// temperature; `avoid`: nodes (e.g. contact nodes) not to use as artificial supports.
    pub fn new(spec: BodySpec, thermal: bool, avoid: &[bool]) -> Result<Self> {
        spec.validate()?;
        let t0 = Instant::now();
        let name = spec.name.clone();
        let mesh = &spec.mesh;
        let n = mesh.n_nodes();
        let order = spec.gauss.unwrap_or(mesh.kind().default_gauss());
        let g = assemble(&name, mesh, &spec.material, order)?;
        let k = mesh.kind().edge_nodes();
        let mut f_ext = [vec![0.0; 2 * n], vec![0.0; 2 * n]];
        let mut q_ext = [vec![0.0; n], vec![0.0; n]];
        let mut conv = Vec::new();
        let mut upres: Vec<Option<Load>> = vec![None; 2 * n];
        let mut tpres: Vec<Option<Load>> = vec![None; n];
        let edge_x = |ed: &[usize]| ed.iter().map(|&v| mesh.coords()[v]).collect::<Vec<_>>();
        for bc in &spec.bcs {
            match bc {
                Bc::Displacement { nodes, comp, value } => {
                    for &v in nodes {
                        set_once(&mut upres[2 * v + comp], *value, || {
                            format!("body '{name}': node {v}: displacement {} prescribed twice with different values", ["x", "y"][*comp])
                        })?;
                    }
                }
                Bc::Temperature { nodes, value } => {
                    for &v in nodes {
                        set_once(&mut tpres[v], *value, || {
                            format!("body '{name}': node {v}: temperature prescribed twice with different values")
                        })?;
                    }
                }
                Bc::Traction { boundary, tx, ty } => {
                    for ed in mesh.boundary(&name, boundary)?.chunks(k) {
                        let (_, fe) = edge_mass(&edge_x(ed));
                        for (a, &v) in ed.iter().enumerate() {
                            for (c, l) in [tx, ty].iter().enumerate() {
                                f_ext[0][2 * v + c] += fe[a] * l.constant;
                                f_ext[1][2 * v + c] += fe[a] * l.ramped;
                            }
                        }
                    }
                }
                Bc::Pressure { boundary, p } => {
                    let normals = mesh.boundary_normals(&name, boundary)?;
                    let nodes = mesh.boundary_nodes(&name, boundary)?;
                    for ed in mesh.boundary(&name, boundary)?.chunks(k) {
                        let x = edge_x(ed);
                        // ∫ N_a (−p n) ds with n ds = s·(dy, −dx) dξ; s orients it outward
                        let sgn = orient(&x, &nodes, &normals, ed);
                        for &(xi, w) in crate::element::gauss_1d(3) {
                            let (nsh, dn) = crate::element::edge_shape(k, xi);
                            let (mut dx, mut dy) = (0.0, 0.0);
                            for a in 0..k {
                                dx += dn[a] * x[a][0];
                                dy += dn[a] * x[a][1];
                            }
                            for (a, &v) in ed.iter().enumerate() {
                                for (part, val) in [(0, p.constant), (1, p.ramped)] {
                                    f_ext[part][2 * v] -= val * nsh[a] * sgn * dy * w;
                                    f_ext[part][2 * v + 1] += val * nsh[a] * sgn * dx * w;
                                }
                            }
                        }
                    }
                }
                Bc::HeatFlux { boundary, q } => {
                    for ed in mesh.boundary(&name, boundary)?.chunks(k) {
                        let (_, fe) = edge_mass(&edge_x(ed));
                        for (a, &v) in ed.iter().enumerate() {
                            q_ext[0][v] += fe[a] * q.constant;
                            q_ext[1][v] += fe[a] * q.ramped;
                        }
                    }
                }
                Bc::Convection { boundary, h, t_inf } => {
                    for ed in mesh.boundary(&name, boundary)?.chunks(k) {
                        let (me, fe) = edge_mass(&edge_x(ed));
                        for (a, &v) in ed.iter().enumerate() {
                            q_ext[0][v] += h * fe[a] * t_inf.constant;
                            q_ext[1][v] += h * fe[a] * t_inf.ramped;
                            for (b, &w) in ed.iter().enumerate() {
                                conv.push(Triplet::new(v, w, h * me[a][b]));
                            }
                        }
                    }
                }
            }
        }
        let assembly = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        // rigid-body modes: the declared ones get artificial supports (eq 1, 45–49)
        let constrained: Vec<bool> = upres.iter().map(|p| p.is_some()).collect();
        let supports = rigid::supports(&name, mesh.coords(), &constrained, &spec.free_modes, avoid)?;
        let mut mp: Vec<(usize, Load, bool)> = upres.iter().enumerate().filter_map(|(d, p)| p.map(|l| (d, l, false))).collect();
        mp.extend(supports.iter().map(|&d| (d, Load::default(), true)));
        mp.sort_by_key(|p| p.0);
        let mech = Constrained::new(&name, "K_uu", g.kuu, mp)?;
        let therm = if thermal {
            if tpres.iter().all(|p| p.is_none()) && conv.is_empty() {
                return Err(Error::FreeTemperature { body: name });
            }
            let ktt = if conv.is_empty() { g.ktt } else { add(&g.ktt, &sparse(n, n, &conv)) };
            let tp: Vec<(usize, Load, bool)> = tpres.iter().enumerate().filter_map(|(d, p)| p.map(|l| (d, l, false))).collect();
            Some(Constrained::new(&name, "K_θθ", ktt, tp)?)
        } else {
            None
        };
        let modes = Modes::new(mesh.coords());
        let factorization = t1.elapsed().as_secs_f64();
        Ok(Body { spec, mech, therm, kut: g.kut, f_ext, q_ext, modes, timings: SetupTimings { assembly, factorization } })
    }

    pub fn name(&self) -> &str {
        &self.spec.name
    }
    pub fn n_nodes(&self) -> usize {
        self.spec.mesh.n_nodes()
    }

    /// External loads at λ: (f, q).
    pub fn loads(&self, lam: f64) -> (Vec<f64>, Vec<f64>) {
        let f = self.f_ext[0].iter().zip(&self.f_ext[1]).map(|(c, r)| c + r * lam).collect();
        let q = self.q_ext[0].iter().zip(&self.q_ext[1]).map(|(c, r)| c + r * lam).collect();
        (f, q)
    }

    /// Solves the body at load factor λ with extra nodal forces (2n) and heat inputs (n).
    pub fn solve(&self, lam: f64, f_extra: Option<&[f64]>, q_extra: Option<&[f64]>) -> Fields {
        let (mut f, mut q) = self.loads(lam);
        if let Some(x) = q_extra {
            q.iter_mut().zip(x).for_each(|(a, b)| *a += b);
        }
        let t = match &self.therm {
            Some(th) => th.solve(&q, lam),
            None => vec![0.0; self.n_nodes()],
        };
        if let Some(x) = f_extra {
            f.iter_mut().zip(x).for_each(|(a, b)| *a += b);
        }
        // f − K_uθ θ: the thermal load of eq 24
        sub_spmv(&self.kut, &t, &mut f);
        let u = self.mech.solve(&f, lam);
        Fields { u, t }
    }

    /// Reaction forces at the supports: (sum over real supports (x, y), max |reaction| at artificial supports).
    pub fn reactions(&self, fields: &Fields, lam: f64, f_extra: Option<&[f64]>) -> ([f64; 2], f64) {
        let (f, _) = self.loads(lam);
        let mut r = spmv(&self.mech.k, &fields.u);
        let kt = spmv(&self.kut, &fields.t);
        r.iter_mut().zip(&kt).zip(&f).for_each(|((a, b), c)| *a += b - c);
        if let Some(x) = f_extra {
            r.iter_mut().zip(x).for_each(|(a, b)| *a -= b);
        }
        let mut tot = [0.0; 2];
        let mut art: f64 = 0.0;
        for (j, &d) in self.mech.pres.iter().enumerate() {
            if self.mech.artificial[j] {
                art = art.max(r[d].abs());
            } else {
                tot[d % 2] += r[d];
            }
        }
        (tot, art)
    }

    /// Nodal stresses and heat fluxes of a solution.
    pub fn stresses(&self, fields: &Fields) -> (Vec<[f64; 4]>, Vec<[f64; 2]>) {
        recover(&self.spec.mesh, &self.spec.material, &fields.u, &fields.t)
    }

    /// Generalised external force of each declared free mode at λ: Hᵀ(F + dF) (eq 1).
    pub fn mode_loads(&self, lam: f64) -> Vec<f64> {
        let (f, _) = self.loads(lam);
        self.spec
            .free_modes
            .iter()
            .map(|&m| (0..f.len()).map(|d| f[d] * self.modes.value(m, self.spec.mesh.coords()[d / 2], d % 2)).sum())
            .collect()
    }
}

fn set_once(slot: &mut Option<Load>, v: Load, msg: impl Fn() -> String) -> Result<()> {
    match slot {
        Some(old) if *old != v => Err(Error::Input { what: msg() }),
        _ => {
            *slot = Some(v);
            Ok(())
        }
    }
}

fn add(a: &Sparse, b: &Sparse) -> Sparse {
    let mut t = Vec::new();
    for m in [a, b] {
        let sym = m.symbolic();
        for c in 0..m.ncols() {
            let range = sym.col_range(c);
            for (r, v) in sym.row_idx()[range.clone()].iter().zip(&m.val()[range]) {
                t.push(Triplet::new(*r, c, *v));
            }
        }
    }
    sparse(a.nrows(), a.ncols(), &t)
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
