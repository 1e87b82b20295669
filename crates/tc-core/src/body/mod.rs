//! A deformable body: its definition ([`spec`]), nodal loads ([`loads`]), the
//! assembled matrices with the prescribed DOFs eliminated and the sparse
//! Cholesky factors of K_uu and K_θθ ([`constrained`], [`factor`]) with the
//! body's contact DOFs ordered last ([`ordering`]), computed once and reused
//! for every right-hand side and increment and for the condensation, and the
//! artificial supports of its declared rigid-body modes ([`rigid`]). The
//! system of eq 24 is block triangular: K_θθ θ = q first, then
//! K_uu u = f − K_uθ (θ − T_ref 1), T_ref being the body's stress-free
//! temperature (0 °C by default).

pub mod constrained;
pub mod dissection;
pub mod factor;
pub mod loads;
pub mod ordering;
pub mod rigid;
pub mod spec;
pub mod thermal_mode;

use std::time::Instant;

use crate::error::{Error, Result};
use crate::fe::assembly::{assemble, recover, Global};
use crate::fe::sparse::{self, Sparse};
use crate::memory::{sparse_bytes, Budget};

pub use constrained::{Constrained, Pending, Prescribed};
pub use loads::NodalLoads;
pub use rigid::Modes;
pub use spec::{Bc, BodySpec, Load};
pub use thermal_mode::ThermalMode;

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
    /// The thermal mode of a body whose temperature only its contacts fix
    /// ([`thermal_mode`]); `None` otherwise.
    pub thermal_mode: Option<ThermalMode>,
    /// The contact nodes, in the order the factors put them last (and the
    /// condensation returns them).
    pub contact: Vec<usize>,
    pub timings: SetupTimings,
}

/// One load case of [`Body::solve_many`]: the channel amplitudes, extra
/// nodal forces (2n) and heat inputs (n).
#[derive(Debug, Clone, Copy)]
pub struct Case<'a> {
    pub amps: &'a [f64],
    pub f_extra: Option<&'a [f64]>,
    pub q_extra: Option<&'a [f64]>,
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
    /// temperature; `contact`: the contact nodes (distinct), in the order the
    /// condensation wants them: their DOFs are ordered last in both factors,
    /// and no artificial support is placed on them.
    pub fn new(spec: BodySpec, thermal: bool, contact: &[usize]) -> Result<Self> {
        Self::with_budget(spec, thermal, contact, &mut Budget::unlimited())
    }

    /// [`Body::new`], charging `budget` with the assembled matrices and the
    /// factors, and checking it before each numeric factorisation.
    pub fn with_budget(spec: BodySpec, thermal: bool, contact: &[usize], budget: &mut Budget) -> Result<Self> {
        spec.validate()?;
        let t0 = Instant::now();
        let name = spec.name.clone();
        let mesh = &spec.mesh;
        let n = mesh.n_nodes();
        let mut avoid = vec![false; n];
        for &v in contact {
            if v >= n || std::mem::replace(&mut avoid[v], true) {
                return Err(Error::Input { what: format!("body '{name}': contact node {v} is out of range ({n} nodes) or repeated") });
            }
        }
        let order = spec.gauss.unwrap_or(mesh.kind().default_gauss());
        let g = assemble(&name, mesh, &spec.material, &spec.formulation, order)?;
        budget.hold(sparse_bytes(g.kut.compute_nnz(), g.kut.ncols()));
        let loads = NodalLoads::new(&spec)?;
        let assembly = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        // rigid-body modes: the declared ones get artificial supports (eq 1, 45–49)
        let constrained = rigid_constrained(&spec, &loads);
        let supports = rigid::supports(&name, mesh.coords(), &constrained, &spec.free_modes, &avoid)?;
        let udofs: Vec<usize> = contact.iter().flat_map(|&v| [2 * v, 2 * v + 1]).collect();
        let mech_prescribed = mechanical_prescribed(&loads, &supports);
        // one node order for both fields: candidates on the node graph (K_θθ's assembled pattern)
        let nodes = ordering::candidates(g.ktt.symbolic(), contact).map_err(|detail| Error::Factorization {
            body: name.clone(),
            matrix: "K_uu",
            detail,
        })?;
        let pu = Constrained::analyse(&name, "K_uu", &g.kuu, &mech_prescribed, &udofs, &ordering::expand(&nodes, 2))?;
        drop(g.kuu);
        let mut pending = vec![pu];
        let mut support = None;
        if thermal {
            let mut t_prescribed = prescribed(&loads.t_prescribed);
            if t_prescribed.is_empty() && loads.convection.is_empty() {
                // nothing fixes the temperature level: an artificial support, the
                // level c becomes an unknown of the contact problem (thermal_mode.rs)
                let node = thermal_mode::support_node(&avoid);
                t_prescribed.push(Prescribed { dof: node, value: Load::default(), artificial: true });
                support = Some(node);
            }
            let ktt =
                if loads.convection.is_empty() { g.ktt } else { sparse::add(&g.ktt, &sparse::from_triplets(n, n, &loads.convection)) };
            let chosen: Vec<ordering::Candidate> = nodes.into_iter().filter(|c| c.rule == pending[0].rule()).collect();
            pending.push(Constrained::analyse(&name, "K_θθ", &ktt, &t_prescribed, contact, &chosen)?);
        }
        let mut fields = factorize_all(pending, budget)?.into_iter();
        let (Some(mech), therm) = (fields.next(), fields.next()) else {
            return Err(Error::Input { what: format!("body '{name}': a factorisation did not run") });
        };
        let modes = Modes::new(mesh.coords());
        // u_1 = K_uu⁻¹(−K_uθ 1), the supports at zero (all amplitudes 0)
        let thermal_mode = support.map(|support| {
            let mut f = vec![0.0; 2 * n];
            sparse::sub_mul(&g.kut, &vec![1.0; n], &mut f);
            let u1 = mech.solve(&f, &vec![0.0; spec.max_channel() + 1]);
            ThermalMode { support, u1 }
        });
        let factorization = t1.elapsed().as_secs_f64();
        Ok(Body {
            spec,
            mech,
            therm,
            kut: g.kut,
            f_ext: loads.f,
            q_ext: loads.q,
            modes,
            thermal_mode,
            contact: contact.to_vec(),
            timings: SetupTimings { assembly, factorization },
        })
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
        let thermal = spec.has_thermal_load();
        let b = Body::new(spec, thermal, &[])?;
        if b.thermal_mode.is_some() {
            // alone, nothing can fix its temperature level (no contact to do it)
            return Err(Error::FreeTemperature { body: b.spec.name.clone() });
        }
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
        self.solve_many(&[Case { amps, f_extra, q_extra }]).pop().unwrap_or(Fields { u: Vec::new(), t: Vec::new() })
    }

    /// [`Body::solve`] for several load cases at once: one multi-right-hand-side
    /// solve per field (θ first, then u with the thermal loads −K_uθ (θ − T_ref 1)).
    pub fn solve_many(&self, cases: &[Case<'_>]) -> Vec<Fields> {
        let nn = self.n_nodes();
        let loads: Vec<(Vec<f64>, Vec<f64>)> = cases.iter().map(|c| self.loads(c.amps)).collect();
        let ts: Vec<Vec<f64>> = match &self.therm {
            Some(th) => {
                let qs: Vec<Vec<f64>> = cases
                    .iter()
                    .zip(&loads)
                    .map(|(c, (_, q))| {
                        let mut q = q.clone();
                        if let Some(x) = c.q_extra {
                            q.iter_mut().zip(x).for_each(|(a, b)| *a += b);
                        }
                        q
                    })
                    .collect();
                let rhs: Vec<(&[f64], &[f64])> = qs.iter().zip(cases).map(|(q, c)| (q.as_slice(), c.amps)).collect();
                th.solve_many(&rhs)
            }
            None => vec![vec![0.0; nn]; cases.len()],
        };
        let fs: Vec<Vec<f64>> = cases
            .iter()
            .zip(loads)
            .zip(&ts)
            .map(|((c, (mut f, _)), t)| {
                if let Some(x) = c.f_extra {
                    f.iter_mut().zip(x).for_each(|(a, b)| *a += b);
                }
                // f − K_uθ (θ − T_ref 1): the thermal load of eq 24
                sparse::sub_mul(&self.kut, &self.excess(t), &mut f);
                f
            })
            .collect();
        let rhs: Vec<(&[f64], &[f64])> = fs.iter().zip(cases).map(|(f, c)| (f.as_slice(), c.amps)).collect();
        let us = self.mech.solve_many(&rhs);
        us.into_iter().zip(ts).map(|(u, t)| Fields { u, t }).collect()
    }

    /// Reaction forces at the supports: (sum over real supports (x, y), max |reaction| at artificial supports).
    pub fn reactions(&self, fields: &Fields, amps: &[f64], f_extra: Option<&[f64]>) -> ([f64; 2], f64) {
        let (f, _) = self.loads(amps);
        let ku = self.mech.prescribed_rows(&fields.u);
        let kt = sparse::mul(&self.kut, &self.excess(&fields.t));
        let mut tot = [0.0; 2];
        let mut art: f64 = 0.0;
        for (p, ku) in self.mech.prescribed.iter().zip(ku) {
            let mut r = ku + (kt[p.dof] - f[p.dof]);
            if let Some(x) = f_extra {
                r -= x[p.dof];
            }
            if p.artificial {
                art = art.max(r.abs());
            } else {
                tot[p.dof % 2] += r;
            }
        }
        (tot, art)
    }

    /// K_uu, K_uθ and K_θθ (with the convection terms) assembled again: the
    /// body keeps only the blocks it solves with (for tests and exports).
    pub fn assembled(&self) -> Result<Global> {
        let mesh = &self.spec.mesh;
        let g = assemble(
            &self.spec.name,
            mesh,
            &self.spec.material,
            &self.spec.formulation,
            self.spec.gauss.unwrap_or(mesh.kind().default_gauss()),
        )?;
        let loads = NodalLoads::new(&self.spec)?;
        let n = mesh.n_nodes();
        let ktt = if loads.convection.is_empty() { g.ktt } else { sparse::add(&g.ktt, &sparse::from_triplets(n, n, &loads.convection)) };
        Ok(Global { ktt, ..g })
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

/// Factorises the analysed fields, checking the budget first: together (their
/// peaks added) on two threads when faer's global parallelism has two and the
/// body is large enough, else one after the other, each checked on its own.
fn factorize_all(pending: Vec<Pending>, budget: &mut Budget) -> Result<Vec<Constrained>> {
    budget.hold(pending.iter().map(|p| p.held_bytes()).sum());
    let together: f64 = pending.iter().map(|p| p.peak_bytes()).sum();
    let large = pending.first().is_some_and(|p| p.n_free() >= CONCURRENT_MIN_DOFS);
    if pending.len() == 2 && large && faer::get_global_parallelism().degree() >= 2 && budget.check(together, String::new).is_ok() {
        let mut it = pending.into_iter();
        let (Some(a), Some(b)) = (it.next(), it.next()) else { return Ok(Vec::new()) };
        let job = std::sync::Mutex::new(Some(b));
        let take = || job.lock().ok().and_then(|mut p| p.take()).map(Pending::factorize);
        let (a, b) = both(|| a.factorize(), take);
        let a = a?;
        let b = b.ok_or_else(|| Error::Input { what: "a factorisation did not run".into() })??;
        budget.hold(a.factor.bytes() + b.factor.bytes());
        return Ok(vec![a, b]);
    }
    let mut out = Vec::with_capacity(pending.len());
    for p in pending {
        budget.check(p.peak_bytes(), || p.describe())?;
        let c = p.factorize()?;
        budget.hold(c.factor.bytes());
        out.push(c);
    }
    Ok(out)
}

/// Free displacement DOFs from which a body's two fields are factorised at once.
pub const CONCURRENT_MIN_DOFS: usize = 20_000;

/// `a()` and `b()`, `b` on a second thread (here when none can be started).
fn both<A, B: Send>(a: impl FnOnce() -> A, b: impl Fn() -> B + Sync) -> (A, B) {
    std::thread::scope(|s| {
        let h = std::thread::Builder::new().spawn_scoped(s, &b);
        let ra = a();
        let rb = match h {
            Ok(h) => h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)),
            Err(_) => b(),
        };
        (ra, rb)
    })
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
