//! The check that cannot be fooled: after every increment the returned state
//! is verified on the model itself — not as an LCP residual, but as the
//! contact conditions of every pair, recomputed from the forces, the gaps
//! δ = W F + C Q + A φ + c and the recovered temperatures:
//!
//! ```text
//!   open:    P = S = 0, D_n ≥ 0, Q = 0 (or Q = h_g A Θ across the gap)
//!   closed:  P ≥ 0, D_n = 0, |S| ≤ μ P,
//!            stick: D_T = 0;  slip: |S| = μ P, S·D_T ≤ 0 (friction opposes the slip)
//!            perfect: Θ = 0;  conductance: Q = h A Θ
//!   every body: its artificial (rigid-mode) supports carry nothing;
//!   a body whose temperature only its contacts fix: heat in = heat out.
//! ```
//!
//! Tolerances are relative to the increment's own scales (lengths: the gaps
//! and relative displacements; forces: the pair forces and loads;
//! temperatures: the largest one). The penalty method is allowed its
//! penetration and elastic slip, which it reports. A violation is an
//! [`Error::Verification`] naming the increment, the pair, its node and the
//! condition — never an answer.

use super::options::Method;
use super::{Increment, Problem};
use crate::contact::{LoadTerms, Status, ThermalLaw};
use crate::error::{Error, Result};
use crate::load::HistoryPoint;

/// Relative tolerance of the checks: far above round-off (the LCP itself is
/// verified to 1e-9 per row), far below any genuine violation.
const REL: f64 = 1e-7;

impl Problem {
    /// The diagonal of the bounding box of every body.
    pub fn size(&self) -> f64 {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for b in &self.bodies {
            for p in b.spec.mesh.coords() {
                for d in 0..2 {
                    lo[d] = lo[d].min(p[d]);
                    hi[d] = hi[d].max(p[d]);
                }
            }
        }
        ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2)).sqrt()
    }

    /// The largest external nodal force of any body at the amplitudes `amps`.
    fn load_scale(&self, amps: &[f64]) -> f64 {
        self.bodies.iter().map(|b| b.loads(amps).0.iter().fold(0.0f64, |a, f| a.max(f.abs()))).fold(0.0, f64::max)
    }

    /// Verifies an increment's state; `friction[i]`: pair i has a friction law
    /// (μ > 0 and its tangential motion free).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn verify_state(
        &self,
        k: usize,
        at: &HistoryPoint,
        inc: &Increment,
        lt: &LoadTerms,
        mu: f64,
        friction: &[bool],
        method: Method,
    ) -> Result<()> {
        let c = &inc.contact;
        let p = self.pairs.len();
        let amax = |v: &mut dyn Iterator<Item = f64>| v.filter(|x| x.is_finite()).fold(0.0f64, |a, x| a.max(x.abs()));
        let size = self.size();
        // lengths: the gaps, the relative displacements and the bodies' own displacements
        let u_scale = amax(&mut inc.fields.iter().flat_map(|f| f.u.iter().copied()));
        let l_scale =
            amax(&mut lt.gap0.iter().copied().chain(c.gap.iter().copied()).chain(c.delta_t.iter().copied())).max(u_scale).max(1e-12 * size);
        // forces: the pair forces, the loads, the reactions, and at least the
        // round-off level of the stiffest body's internal forces
        let reactions = amax(&mut inc.reactions.iter().flat_map(|r| r.iter().copied()));
        let stiff =
            self.bodies.iter().fold(0.0f64, |a, b| a.max(b.spec.material.e)) * size * 1e-15 * l_scale.max(1e-300) / size.max(1e-300);
        let f_scale = amax(&mut c.normal_force.iter().copied().chain(c.tangential_force.iter().copied()))
            .max(self.load_scale(&at.amps))
            .max(reactions)
            .max(stiff);
        let t_scale = amax(&mut inc.fields.iter().flat_map(|f| f.t.iter().copied()).chain(inc.t2.iter().copied()));
        let q_scale = amax(&mut c.heat_flow.iter().copied());
        let (tol_l, tol_f, tol_t) = (REL * l_scale, REL * f_scale + f64::MIN_POSITIVE, REL * t_scale.max(1e-12));
        let tol_q = REL * q_scale + f64::MIN_POSITIVE;
        let penalty = method == Method::Penalty;
        let fail = |i: usize, what: String| {
            let q = &self.pairs[i];
            let x = self.positions[i];
            Error::Verification {
                increment: k,
                detail: format!(
                    "pair {i} (node {} of body '{}' at ({:.6}, {:.6})): {what}",
                    q.a.node,
                    self.bodies[q.a.body].name(),
                    x[0],
                    x[1]
                ),
            }
        };
        for i in 0..p {
            let (pn, s, g, sl) = (c.normal_force[i], c.tangential_force[i], c.gap[i], c.slip[i]);
            if !(pn.is_finite() && s.is_finite() && g.is_finite() && sl.is_finite() && c.heat_flow[i].is_finite()) {
                return Err(fail(i, "a non-finite force, gap or heat flow".into()));
            }
            match c.status[i] {
                Status::Open => {
                    if pn.abs() > tol_f || s.abs() > tol_f {
                        return Err(fail(i, format!("open but carries P = {pn:.4e}, S = {s:.4e} N/mm")));
                    }
                    if g < -tol_l {
                        return Err(fail(i, format!("open but the gap is {g:.4e} mm (penetration)")));
                    }
                }
                st => {
                    if pn < -tol_f {
                        return Err(fail(i, format!("closed with a tensile normal force P = {pn:.4e} N/mm")));
                    }
                    if !penalty && g.abs() > tol_l {
                        return Err(fail(i, format!("closed but the gap is {g:.4e} mm")));
                    }
                    if s.abs() > mu * pn + tol_f {
                        return Err(fail(i, format!("|S| = {:.6e} exceeds mu P = {:.6e} (Coulomb)", s.abs(), mu * pn)));
                    }
                    if friction[i] && !penalty && st == Status::Stick && sl.abs() > tol_l {
                        return Err(fail(i, format!("sticking but slips by {sl:.4e} mm")));
                    }
                    if friction[i] && st == Status::Slip {
                        if s.abs() < mu * pn - tol_f {
                            return Err(fail(
                                i,
                                format!("slipping below the friction limit: |S| = {:.6e} < mu P = {:.6e}", s.abs(), mu * pn),
                            ));
                        }
                        if sl.abs() > tol_l && s.abs() > tol_f && s * sl > 0.0 {
                            return Err(fail(i, format!("the friction force S = {s:.4e} acts along the slip {sl:.4e} mm")));
                        }
                    }
                }
            }
            if !self.ops.thermal[i] {
                continue;
            }
            let (q, jump) = (c.heat_flow[i], inc.t1[i] - inc.t2[i]);
            let closed = c.status[i] != Status::Open;
            let law = &self.pairs[i].thermal;
            match law {
                ThermalLaw::Perfect if closed && !penalty => {
                    if jump.abs() > tol_t {
                        return Err(fail(i, format!("closed in perfect thermal contact but T1 - T2 = {jump:.4e} degC")));
                    }
                }
                ThermalLaw::Perfect | ThermalLaw::Insulated if !closed => {
                    if q.abs() > tol_q {
                        return Err(fail(i, format!("open (insulated) but Q = {q:.4e} W/mm")));
                    }
                }
                ThermalLaw::Conductance { .. } => {
                    let a = self.areas[i];
                    let h = law.conductance(closed, c.normal_force[i] / a, g, a);
                    let expected = h * jump;
                    // the outer iteration settles to its own tolerance
                    let tol = tol_q + h * tol_t + c.stats.thermal_change.max(REL) * expected.abs() * 10.0;
                    if (q - expected).abs() > tol {
                        return Err(fail(i, format!("Q = {q:.6e} W/mm but the conductance law gives h A (T1 - T2) = {expected:.6e}")));
                    }
                }
                _ => {}
            }
        }
        // a thermal-mode body's artificial temperature support carries nothing:
        // the heat it receives through its contacts balances its external input
        for (m, name) in self.ops.thermal_mode_names.iter().enumerate() {
            let heat_in = lt.heat_in.get(m).copied().unwrap_or(0.0);
            let received: f64 = (0..p).map(|i| -self.ops.psi_theta[(i, m)] * c.heat_flow[i]).sum();
            let scale = heat_in.abs().max(q_scale);
            if (heat_in + received).abs() > REL * scale + f64::MIN_POSITIVE {
                return Err(Error::Verification {
                    increment: k,
                    detail: format!(
                        "body '{name}' (its temperature fixed only through its contacts) is not in heat balance: \
                         {heat_in:.6e} W/mm in from its loads, {received:.6e} through its contacts"
                    ),
                });
            }
        }
        // the supports also see the bodies' thermal forces, E α ΔT per unit
        // length over the body, at their solves' round-off (a free body
        // heated by hundreds of degrees under a light load: 1e-10 of them)
        let thermal = self.bodies.iter().zip(&inc.fields).fold(0.0f64, |a, (b, f)| {
            let m = &b.spec.material;
            let dt = f.t.iter().fold(0.0f64, |d, t| d.max((t - b.spec.t_ref).abs()));
            a.max(m.e * m.alpha * dt * size)
        });
        let residual = inc.support_residual.iter().fold(0.0f64, |a, r| a.max(*r));
        if residual > (REL * f_scale.max(1e-300) * 10.0).max(1e-9 * thermal) {
            return Err(Error::Verification {
                increment: k,
                detail: format!("a body is not in equilibrium: its artificial supports carry {residual:.4e} N/mm"),
            });
        }
        Ok(())
    }
}
