//! Contact pairs and the contact nodes they put into each body's condensation.
//!
//! A pair is one row of the contact problem: a slave node a of body 1 with
//! its normal n, against a partner — a rigid obstacle, or a stencil of body-2
//! nodes with weights w_l (one node with weight 1 for node-to-node contact,
//! the mortar weights M_jl/D_jj for non-matching meshes, docs/formulation.md
//! §8). The relative displacement and temperature jump are
//!
//! ```text
//!   δ = (u_a − Σ_l w_l u_l)·(n, t),   Θ = θ_a − Σ_l w_l θ_l,
//! ```
//!
//! and the pair's forces act on body 1 at a and on body 2 at the nodes l
//! with the weights w_l (the transpose, so the operators stay consistent).

use super::thermal::ThermalLaw;
use crate::body::{Body, Load};
use crate::mode::RigidMode;

/// A node of a deformable body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct NodeRef {
    pub body: usize,
    pub node: usize,
}

/// A prescribed motion of a rigid obstacle: translation (u_x, u_y) and a small
/// rotation ω about `center`; the obstacle's point at x moves by
/// (u_x − ω (y − c_y), u_y + ω (x − c_x)).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RigidMotion {
    pub ux: Load,
    pub uy: Load,
    pub rotation: Load,
    pub center: [f64; 2],
}

impl RigidMotion {
    /// The obstacle's displacement at point x for the channel amplitudes `amps`.
    pub fn displacement(&self, x: [f64; 2], amps: &[f64]) -> [f64; 2] {
        let w = self.rotation.at(amps);
        [self.ux.at(amps) - w * (x[1] - self.center[1]), self.uy.at(amps) + w * (x[0] - self.center[0])]
    }

    pub fn max_channel(&self) -> usize {
        self.ux.max_channel().max(self.uy.max_channel()).max(self.rotation.max_channel())
    }
}

/// What the slave node is in contact with.
#[derive(Debug, Clone, PartialEq)]
pub enum Partner {
    /// A rigid obstacle: optionally at a prescribed temperature (`None`: it is
    /// adiabatic, no heat crosses), optionally moving.
    Rigid { temperature: Option<Load>, motion: Option<RigidMotion> },
    /// Nodes of body 2 with their weights (Σ w = 1 over a fully covered slave node).
    Nodes(Vec<(NodeRef, f64)>),
}

/// A contact pair.
#[derive(Debug, Clone, PartialEq)]
pub struct Pair {
    /// The slave node (body 1's side).
    pub a: NodeRef,
    pub partner: Partner,
    /// Body 1's outward unit normal.
    pub normal: [f64; 2],
    /// Initial gap D_n⁰ (mm).
    pub gap0: f64,
    /// A prescribed change of the gap over the history (mm): D_n⁰(t) = gap0 + gap_load(t).
    pub gap_load: Load,
    /// Tributary area of the slave node (mm per unit thickness; see
    /// [`crate::contact`]); `None`: computed from body 1's contact edges.
    pub area: Option<f64>,
    /// How heat crosses the pair.
    pub thermal: ThermalLaw,
}

impl Pair {
    /// A node-to-node pair with the paper's perfect thermal contact.
    pub fn node_to_node(a: NodeRef, b: NodeRef, normal: [f64; 2], gap0: f64) -> Self {
        Pair {
            a,
            partner: Partner::Nodes(vec![(b, 1.0)]),
            normal,
            gap0,
            gap_load: Load::default(),
            area: None,
            thermal: ThermalLaw::Perfect,
        }
    }

    /// A pair against a fixed rigid obstacle, at `temperature` (None: adiabatic).
    pub fn rigid(a: NodeRef, normal: [f64; 2], gap0: f64, temperature: Option<Load>) -> Self {
        Pair {
            a,
            partner: Partner::Rigid { temperature, motion: None },
            normal,
            gap0,
            gap_load: Load::default(),
            area: None,
            thermal: ThermalLaw::Perfect,
        }
    }

    /// Unit tangent with t_x > 0 (or t_y > 0 when t_x = 0).
    pub fn tangent(&self) -> [f64; 2] {
        let t = [-self.normal[1], self.normal[0]];
        if t[0] > 1e-14 || (t[0].abs() <= 1e-14 && t[1] > 0.0) {
            t
        } else {
            [-t[0], -t[1]]
        }
    }

    /// The pair's sides: (node, +1) for the slave node, (node, −w_l) for each partner node.
    pub fn sides(&self) -> impl Iterator<Item = (NodeRef, f64)> + '_ {
        let partners: &[(NodeRef, f64)] = match &self.partner {
            Partner::Nodes(v) => v,
            Partner::Rigid { .. } => &[],
        };
        std::iter::once((self.a, 1.0)).chain(partners.iter().map(|&(r, w)| (r, -w)))
    }

    /// The rigid obstacle's temperature, if the partner is a rigid body at one.
    pub fn rigid_temperature(&self) -> Option<&Load> {
        match &self.partner {
            Partner::Rigid { temperature, .. } => temperature.as_ref(),
            Partner::Nodes(_) => None,
        }
    }

    /// Whether heat can cross this pair in a thermal problem.
    pub fn conducts(&self) -> bool {
        self.thermal.conducts() && !matches!(self.partner, Partner::Rigid { temperature: None, .. })
    }

    /// D_n⁰ at the channel amplitudes `amps`.
    pub fn gap_at(&self, amps: &[f64]) -> f64 {
        self.gap0 + self.gap_load.at(amps)
    }

    /// Highest amplitude channel the pair's loads use.
    pub fn max_channel(&self) -> usize {
        let rigid = match &self.partner {
            Partner::Rigid { temperature, motion } => {
                temperature.as_ref().map_or(0, Load::max_channel).max(motion.as_ref().map_or(0, RigidMotion::max_channel))
            }
            Partner::Nodes(_) => 0,
        };
        rigid.max(self.gap_load.max_channel())
    }
}

/// The contact nodes of each body (the nodes its condensation keeps), in the
/// order the pairs first name them, and each node's position among them.
#[derive(Debug, Clone)]
pub struct ContactNodes {
    /// Contact nodes of body k.
    pub nodes: Vec<Vec<usize>>,
    position: Vec<Vec<Option<usize>>>,
}

impl ContactNodes {
    /// Empty sets for bodies with the given node counts.
    pub fn new(n_nodes: &[usize]) -> Self {
        ContactNodes { nodes: vec![Vec::new(); n_nodes.len()], position: n_nodes.iter().map(|&n| vec![None; n]).collect() }
    }
    /// Adds `r` if absent; returns whether it was added.
    pub fn insert(&mut self, r: NodeRef) -> bool {
        if self.position[r.body][r.node].is_some() {
            return false;
        }
        self.position[r.body][r.node] = Some(self.nodes[r.body].len());
        self.nodes[r.body].push(r.node);
        true
    }
    /// Position of contact node `r` within its body's contact nodes.
    pub fn local(&self, r: NodeRef) -> usize {
        self.position[r.body][r.node].expect("a contact node")
    }
}

/// The free rigid modes of the problem, in LCP order.
pub fn free_modes(bodies: &[Body]) -> Vec<(usize, RigidMode)> {
    bodies.iter().enumerate().flat_map(|(k, b)| b.spec.free_modes.iter().map(move |&m| (k, m))).collect()
}
