//! Checks of the contact geometry before anything is factorised: the
//! linearised contact (fixed normals, small sliding, initial gaps small
//! against the bodies) must be valid for every pair, and its data must not
//! contradict itself.
//!
//! * the pair normal points out of body 1: n · n_out > 0 at the slave node
//!   (n_out the mesh outline's outward normal there) — a flipped rigid
//!   normal would put the body inside the obstacle;
//! * |D_n⁰| ≤ 10·L (L the diagonal of the bodies' bounding box): a gap or an
//!   overclosure larger than the bodies cannot be resolved by small
//!   displacements, and an obstacle that far away is not in contact;
//! * with perfect thermal contact, a pair whose two sides both have their
//!   temperature prescribed must have the same one (else closing it is a
//!   contradiction: T1 = T2 is required and impossible).

use crate::body::{Bc, BodySpec};
use crate::contact::{Pair, Partner, ThermalLaw};
use crate::error::{Error, Result};
use crate::load::Load;

/// How far the initial gap may be, in bounding-box diagonals of the bodies.
pub const MAX_GAP_SIZES: f64 = 10.0;

/// Checks every pair against the bodies' geometry and thermal conditions.
pub fn check_pairs(specs: &[BodySpec], pairs: &[Pair], thermal: bool) -> Result<()> {
    let normals: Vec<Vec<Option<[f64; 2]>>> = specs.iter().map(|s| s.mesh.outline_normals()).collect();
    let size = bounding_diagonal(specs);
    let prescribed_t: Vec<Vec<Option<&Load>>> = specs.iter().map(prescribed_temperatures).collect();
    for (i, q) in pairs.iter().enumerate() {
        let spec = &specs[q.a.body];
        let x = spec.mesh.coords()[q.a.node];
        let at = || format!("slave node {} of body '{}' at ({:.6}, {:.6})", q.a.node, spec.name, x[0], x[1]);
        let Some(n_out) = normals[q.a.body][q.a.node] else {
            return Err(Error::Pair { pair: i, reason: format!("{} is not on the mesh's outline", at()) });
        };
        let dot = q.normal[0] * n_out[0] + q.normal[1] * n_out[1];
        if dot <= 0.0 {
            return Err(Error::Pair {
                pair: i,
                reason: format!(
                    "the contact normal ({:.4}, {:.4}) points into body '{}' at {} (its outward normal there is ({:.4}, {:.4})): \
                     the body would start inside its partner; a rigid plane's normal is its outward normal, pointing at the body",
                    q.normal[0],
                    q.normal[1],
                    spec.name,
                    at(),
                    n_out[0],
                    n_out[1]
                ),
            });
        }
        if q.gap0.abs() > MAX_GAP_SIZES * size {
            return Err(Error::Pair {
                pair: i,
                reason: format!(
                    "the initial gap {:.4e} mm at {} is more than {MAX_GAP_SIZES} times the bodies' size ({size:.4e} mm): \
                     beyond the linearised (small-sliding) contact geometry — the partner is not near this node \
                     (for a rigid cylinder: is its radius larger than the contact zone?)",
                    q.gap0,
                    at()
                ),
            });
        }
        if thermal && q.thermal == ThermalLaw::Perfect {
            let t1 = prescribed_t[q.a.body][q.a.node];
            let t2 = match &q.partner {
                Partner::Rigid { temperature, .. } => temperature.as_ref(),
                // a stencil of nodes all prescribed alike
                Partner::Nodes(v) => {
                    let ts: Vec<Option<&Load>> = v.iter().map(|(r, _)| prescribed_t[r.body][r.node]).collect();
                    if ts.iter().all(|t| t.is_some() && *t == ts[0]) {
                        ts[0]
                    } else {
                        None
                    }
                }
            };
            if let (Some(a), Some(b)) = (t1, t2) {
                if a != b {
                    return Err(Error::Pair {
                        pair: i,
                        reason: format!(
                            "{} has its temperature prescribed ({}) and so has its partner ({}): with perfect thermal \
                             contact a closed pair must have one temperature, which is impossible here; prescribe one \
                             side only, or give the pair a conductance law",
                            at(),
                            describe(a),
                            describe(b)
                        ),
                    });
                }
            }
        }
    }
    Ok(())
}

/// The diagonal of the bounding box of every body's nodes.
fn bounding_diagonal(specs: &[BodySpec]) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for s in specs {
        for p in s.mesh.coords() {
            for d in 0..2 {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        }
    }
    ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2)).sqrt()
}

/// The prescribed temperature of each node of a body, if any.
fn prescribed_temperatures(spec: &BodySpec) -> Vec<Option<&Load>> {
    let mut t = vec![None; spec.mesh.n_nodes()];
    for bc in &spec.bcs {
        if let Bc::Temperature { nodes, value } = bc {
            for &v in nodes {
                t[v] = Some(value);
            }
        }
    }
    t
}

/// A load in words: "20 + 80·λ degC" style, by channel.
fn describe(l: &Load) -> String {
    let parts: Vec<String> = l
        .terms()
        .iter()
        .map(|&(c, v)| match c {
            Load::CONSTANT => format!("{v} degC"),
            Load::RAMP => format!("{v} degC on the ramp"),
            c => format!("{v} degC on amplitude channel {c}"),
        })
        .collect();
    if parts.is_empty() {
        "0 degC".into()
    } else {
        parts.join(" + ")
    }
}
