//! A deformable body: its definition ([`spec`]), nodal loads ([`loads`]), the
//! assembled matrices with the prescribed DOFs eliminated and the sparse
//! Cholesky factors of K_uu and K_θθ ([`constrained`]), computed once and
//! reused for every right-hand side and increment, and the artificial supports
//! of its declared rigid-body modes ([`rigid`]). The system of eq 24 is block
//! triangular: K_θθ θ = q first, then K_uu u = f − K_uθ (θ − T_ref 1), T_ref
//! being the body's stress-free temperature (0 °C by default).

pub mod constrained;
pub mod loads;
pub mod rigid;
pub mod spec;

use std::time::Instant;

use crate::error::{Error, Result};
use crate::fe::assembly::{assemble, recover};
use crate::fe::sparse::{self, Sparse};

pub use constrained::{Constrained, Prescribed};
pub use loads::NodalLoads;
pub use rigid::Modes;
pub use spec::{Bc, BodySpec, Load};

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
    /// External mechanical loads (2n) and heat inputs (n) of each amplitude channel.
    pub f_ext: Vec<Vec<f64>>,
    pub q_ext: Vec<Vec<f64>>,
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

/// Recovered nodal quantities of a body's fields.
#[derive(Debug, Clone)]
pub struct Recovered {
    /// [s_xx, s_yy, s_xy, s_out] per node, MPa; s_out is σ_zz (plane strain),
    /// 0 (plane stress) or σ_θθ (axisymmetric, x = r, y = z).
    pub stress: Vec<[f64; 4]>,
    /// Heat flux q = −k ∇θ per node, W/mm².
    pub flux: Vec<[f64; 2]>,
}

/// A single body solved without contact: fields, recovered quantities, the
/// total support reaction and the stage timings.
#[derive(Debug, Clone)]
pub struct Standalone {
    pub fields: Fields,
    pub recovered: Recovered,
    pub reaction: [f64; 2],
    pub timings: SetupTimings,
    pub solve_seconds: f64,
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
        let g = assemble(&name, mesh, &spec.material, &spec.formulation, order)?;
        let loads = NodalLoads::new(&spec)?;
        let assembly = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        // rigid-body modes: the declared ones get artificial supports (eq 1, 45–49)
        let constrained = rigid_constrained(&spec, &loads);
        let supports = rigid::supports(&name, mesh.coords(), &constrained, &spec.free_modes, avoid)?;
        let mech = Constrained::new(&name, "K_uu", g.kuu, mechanical_prescribed(&loads, &supports))?;
        let therm = if thermal {
            if loads.t_prescribed.iter().all(|p| p.is_none()) && loads.convection.is_empty() {
                return Err(Error::FreeTemperature { body: name });
            }
            let ktt =
                if loads.convection.is_empty() { g.ktt } else { sparse::add(&g.ktt, &sparse::from_triplets(n, n, &loads.convection)) };
            Some(Constrained::new(&name, "K_θθ", ktt, prescribed(&loads.t_prescribed))?)
        } else {
            None
        };
        let modes = Modes::new(mesh.coords());
        let factorization = t1.elapsed().as_secs_f64();
        Ok(Body { spec, mech, therm, kut: g.kut, f_ext: loads.f, q_ext: loads.q, modes, timings: SetupTimings { assembly, factorization } })
    }

    /// K_uu with the supports (and the artificial supports of the declared free
    /// modes) eliminated, assembled but not factorised: for export.
    pub fn free_stiffness(spec: BodySpec) -> Result<Sparse> {
        spec.validate()?;
        let mesh = &spec.mesh;
        let g = assemble(&spec.name, mesh, &spec.material, &spec.formulation, spec.gauss.unwrap_or(mesh.kind().default_gauss()))?;
        let loads = NodalLoads::new(&spec)?;
        let constrained = rigid_constrained(&spec, &loads);
        let supports = rigid::supports(&spec.name, mesh.coords(), &constrained, &spec.free_modes, &vec![false; mesh.n_nodes()])?;
        Ok(constrained::free_block_of(&g.kuu, &mechanical_prescribed(&loads, &supports)))
    }

    /// Sets the body up alone (no contact, thermal when it carries a thermal
    /// load) and solves it at load factor λ.
    pub fn solve_standalone(spec: BodySpec, lam: f64) -> Result<Standalone> {
        let n = spec.mesh.n_nodes();
        let thermal = spec.has_thermal_load();
        let b = Body::new(spec, thermal, &vec![false; n])?;
        let t0 = Instant::now();
        let amps = [1.0, lam];
        let fields = b.solve(&amps, None, None);
        let recovered = b.recover(&fields);
        let (reaction, _) = b.reactions(&fields, &amps, None);
        Ok(Standalone { fields, recovered, reaction, timings: b.timings, solve_seconds: t0.elapsed().as_secs_f64() })
    }

    pub fn name(&self) -> &str {
        &self.spec.name
    }
    pub fn n_nodes(&self) -> usize {
        self.spec.mesh.n_nodes()
    }

    /// External loads for the channel amplitudes `amps`: (f, q) = Σ_c a_c (f_c, q_c).
    pub fn loads(&self, amps: &[f64]) -> (Vec<f64>, Vec<f64>) {
        (combine(&self.f_ext, amps), combine(&self.q_ext, amps))
    }

    /// Highest amplitude channel the body's loads use.
    pub fn max_channel(&self) -> usize {
        self.spec.max_channel()
    }

    /// Solves the body for the channel amplitudes `amps` with extra nodal
    /// forces (2n) and heat inputs (n).
    pub fn solve(&self, amps: &[f64], f_extra: Option<&[f64]>, q_extra: Option<&[f64]>) -> Fields {
        let (mut f, mut q) = self.loads(amps);
        if let Some(x) = q_extra {
            q.iter_mut().zip(x).for_each(|(a, b)| *a += b);
        }
        let t = match &self.therm {
            Some(th) => th.solve(&q, amps),
            None => vec![0.0; self.n_nodes()],
        };
        if let Some(x) = f_extra {
            f.iter_mut().zip(x).for_each(|(a, b)| *a += b);
        }
        // f − K_uθ (θ − T_ref 1): the thermal load of eq 24
        sparse::sub_mul(&self.kut, &self.excess(&t), &mut f);
        let u = self.mech.solve(&f, amps);
        Fields { u, t }
    }

    /// Reaction forces at the supports: (sum over real supports (x, y), max |reaction| at artificial supports).
    pub fn reactions(&self, fields: &Fields, amps: &[f64], f_extra: Option<&[f64]>) -> ([f64; 2], f64) {
        let (f, _) = self.loads(amps);
        let mut r = sparse::mul(&self.mech.k, &fields.u);
        let kt = sparse::mul(&self.kut, &self.excess(&fields.t));
        r.iter_mut().zip(&kt).zip(&f).for_each(|((a, b), c)| *a += b - c);
        if let Some(x) = f_extra {
            r.iter_mut().zip(x).for_each(|(a, b)| *a -= b);
        }
        let mut tot = [0.0; 2];
        let mut art: f64 = 0.0;
        for p in &self.mech.prescribed {
            if p.artificial {
                art = art.max(r[p.dof].abs());
            } else {
                tot[p.dof % 2] += r[p.dof];
            }
        }
        (tot, art)
    }

    /// Nodal stresses and heat fluxes of a solution.
    pub fn recover(&self, fields: &Fields) -> Recovered {
        let (stress, flux) = recover(&self.spec.mesh, &self.spec.material, &self.spec.formulation, &fields.u, &self.excess(&fields.t));
        Recovered { stress, flux }
    }

    /// Temperature excess θ − T_ref per node (θ itself when T_ref = 0).
    fn excess(&self, t: &[f64]) -> Vec<f64> {
        t.iter().map(|v| v - self.spec.t_ref).collect()
    }

    /// Generalised external force of each declared free mode: Hᵀ(F + dF) (eq 1).
    pub fn mode_loads(&self, amps: &[f64]) -> Vec<f64> {
        let (f, _) = self.loads(amps);
        self.spec
            .free_modes
            .iter()
            .map(|&m| (0..f.len()).map(|d| f[d] * self.modes.value(m, self.spec.mesh.coords()[d / 2], d % 2)).sum())
            .collect()
    }
}

/// Σ_c a_c v_c over the channels of a per-channel table.
fn combine(per_channel: &[Vec<f64>], amps: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; per_channel[0].len()];
    for (v, a) in per_channel.iter().zip(amps) {
        out.iter_mut().zip(v).for_each(|(o, x)| *o += x * a);
    }
    out
}

/// The DOFs that block rigid-body motion: the prescribed ones, and every u_r
/// of an axisymmetric body (u_r = const strains the hoops: only the axial
/// translation `ty` is rigid there, `fe::formulation`).
fn rigid_constrained(spec: &BodySpec, loads: &NodalLoads) -> Vec<bool> {
    let axi = spec.formulation.is_axisymmetric();
    loads.u_prescribed.iter().enumerate().map(|(dof, p)| p.is_some() || (axi && dof % 2 == 0)).collect()
}

/// The prescribed displacements and the artificial supports, in DOF order.
fn mechanical_prescribed(loads: &NodalLoads, supports: &[usize]) -> Vec<Prescribed> {
    let mut mp = prescribed(&loads.u_prescribed);
    mp.extend(supports.iter().map(|&dof| Prescribed { dof, value: Load::default(), artificial: true }));
    mp.sort_by_key(|p| p.dof);
    mp
}

/// The prescribed entries of a per-DOF table, in DOF order.
fn prescribed(values: &[Option<Load>]) -> Vec<Prescribed> {
    values.iter().enumerate().filter_map(|(dof, v)| v.clone().map(|value| Prescribed { dof, value, artificial: false })).collect()
}
