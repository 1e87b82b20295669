//! Contact pairs and the contact nodes they put into each body's condensation.

use crate::body::{Body, Load};
use crate::mode::RigidMode;

/// A node of a deformable body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct NodeRef {
    pub body: usize,
    pub node: usize,
}

/// A contact pair: node `a` of body 1 against node `b` of body 2, or against
/// a rigid fixed body when `b` is `None` (optionally at a prescribed temperature).
#[derive(Debug, Clone, PartialEq)]
pub struct Pair {
    pub a: NodeRef,
    pub b: Option<NodeRef>,
    /// Body 1's outward unit normal.
    pub normal: [f64; 2],
    /// Initial gap D_n⁰ (mm).
    pub gap0: f64,
    /// Temperature of the rigid body; `None` = adiabatic rigid body (no thermal row).
    pub rigid_temperature: Option<Load>,
}

impl Pair {
    /// Unit tangent with t_x > 0 (or t_y > 0 when t_x = 0).
    pub fn tangent(&self) -> [f64; 2] {
        let t = [-self.normal[1], self.normal[0]];
        if t[0] > 1e-14 || (t[0].abs() <= 1e-14 && t[1] > 0.0) {
            t
        } else {
            [-t[0], -t[1]]
        }
    }
    /// The pair's sides: (node, sign +1 for body 1, −1 for body 2).
    pub fn sides(&self) -> impl Iterator<Item = (NodeRef, f64)> {
        std::iter::once((self.a, 1.0)).chain(self.b.map(|b| (b, -1.0)))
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
