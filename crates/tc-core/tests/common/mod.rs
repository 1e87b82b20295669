//! The reference scenes of shared/scenes.md, built directly in Rust.
#![allow(dead_code)]

pub mod rng;

use tc_core::body::{Bc, BodySpec, Load};
use tc_core::contact::{NodeRef, Pair};
use tc_core::{ElementKind, Material, Mesh, Problem, RigidMode};

pub const STEEL: Material = Material { e: 206_000.0, nu: 0.3, k: 0.052, alpha: 1.7e-5 };

pub fn nodes(mesh: &Mesh, b: &str) -> Vec<usize> {
    mesh.boundary_nodes("", b).unwrap()
}

pub fn fix(spec: &mut BodySpec, b: &str, comp: usize) {
    let nodes = nodes(&spec.mesh, b);
    spec.bcs.push(Bc::Displacement { nodes, comp, value: Load::default() });
}

pub fn temp(spec: &mut BodySpec, b: &str, value: Load) {
    let nodes = nodes(&spec.mesh, b);
    spec.bcs.push(Bc::Temperature { nodes, value });
}

/// Example 1 (quarter plate between rigid bodies); `nx`×`ny` elements on [0, lx]×[0, 10].
pub fn example1(lx: f64, nx: usize, ny: usize, kind: ElementKind) -> Problem {
    example1_graded(lx, nx, ny, 1.0, kind)
}

/// Example 1 with the rows of elements graded toward the contact edge (`grading_y` < 1).
pub fn example1_graded(lx: f64, nx: usize, ny: usize, grading_y: f64, kind: ElementKind) -> Problem {
    let mesh = Mesh::rectangle(0.0, lx, 0.0, 10.0, nx, ny, 1.0, grading_y, kind).unwrap();
    let mut s = BodySpec::new("plate", mesh, STEEL);
    fix(&mut s, "left", 0);
    fix(&mut s, "bottom", 1);
    temp(&mut s, "bottom", Load::new(100.0, true));
    let top = nodes(&s.mesh, "top");
    let pairs = top.iter().map(|&v| Pair::rigid(NodeRef { body: 0, node: v }, [0.0, 1.0], 0.0, Some(Load::new(0.0, false)))).collect();
    Problem::new(vec![s], pairs, 4096.0).unwrap()
}

/// Example 2 (two bodies with an initial gap).
pub fn example2() -> Problem {
    let m1 = Mesh::rectangle(0.0, 10.0, 0.05, 15.05, 10, 5, 1.0, 1.0, ElementKind::Q8).unwrap();
    let m2 = Mesh::rectangle(0.0, 15.0, -25.0, 0.0, 15, 5, 1.0, 1.0, ElementKind::Q8).unwrap();
    let mut b1 = BodySpec::new("body1", m1, STEEL);
    let mut b2 = BodySpec::new("body2", m2, STEEL);
    fix(&mut b1, "left", 0);
    fix(&mut b2, "left", 0);
    fix(&mut b1, "top", 1);
    fix(&mut b2, "bottom", 1);
    temp(&mut b1, "top", Load::new(200.0, true));
    temp(&mut b2, "bottom", Load::new(0.0, false));
    let bot = nodes(&b1.mesh, "bottom");
    let top = nodes(&b2.mesh, "top");
    let pairs = bot
        .iter()
        .map(|&v| {
            let x = b1.mesh.coords()[v][0];
            let w = *top.iter().find(|&&w| (b2.mesh.coords()[w][0] - x).abs() < 1e-9).unwrap();
            Pair::node_to_node(NodeRef { body: 0, node: v }, NodeRef { body: 1, node: w }, [0.0, -1.0], 0.05)
        })
        .collect();
    Problem::new(vec![b1, b2], pairs, 4096.0).unwrap()
}

/// Hertz: elastic block on a rigid cylinder, load-controlled (free mode ty).
pub fn hertz(nx: usize, ny: usize, g: f64) -> Problem {
    let mesh = Mesh::rectangle(0.0, 20.0, 0.0, 20.0, nx, ny, g, g, ElementKind::Q8).unwrap();
    let mut s = BodySpec::new("block", mesh, STEEL);
    fix(&mut s, "left", 0);
    s.bcs.push(Bc::Traction { boundary: "top".into(), tx: Load::default(), ty: Load::new(-10.0, true) });
    s.free_modes = vec![RigidMode::Ty];
    let bot = nodes(&s.mesh, "bottom");
    let pairs = bot
        .iter()
        .filter(|&&v| s.mesh.coords()[v][0] <= 4.0)
        .map(|&v| {
            let x = s.mesh.coords()[v][0];
            Pair::rigid(NodeRef { body: 0, node: v }, [0.0, -1.0], x * x / 200.0, None)
        })
        .collect();
    Problem::new(vec![s], pairs, 4096.0).unwrap()
}

/// Barber's paradox: a block (10 × 5 mm, 4 × 2 Q8) heated on top, pressed on
/// a rigid floor at 0 °C, held only by its contact: no steady state exists.
pub fn barber_block() -> Problem {
    let mesh = Mesh::rectangle(0.0, 10.0, 0.0, 5.0, 4, 2, 1.0, 1.0, ElementKind::Q8).unwrap();
    let mut s = BodySpec::new("block", mesh, STEEL);
    fix(&mut s, "left", 0);
    s.free_modes = vec![RigidMode::Ty];
    s.bcs.push(Bc::Pressure { boundary: "top".into(), p: Load::new(5.0, true) });
    temp(&mut s, "top", Load::new(100.0, true));
    let pairs = nodes(&s.mesh, "bottom")
        .iter()
        .map(|&v| Pair::rigid(NodeRef { body: 0, node: v }, [0.0, -1.0], 0.0, Some(Load::new(0.0, false))))
        .collect();
    Problem::new(vec![s], pairs, 1024.0).unwrap()
}
