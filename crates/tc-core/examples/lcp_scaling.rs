//! Time per increment of the paired LCP on refined Example 1 meshes.
//! `cargo run --release -p tc-core --example lcp_scaling -- 25 50 100`
use std::time::Instant;
use tc_core::body::{Bc, BodySpec, Load};
use tc_core::contact::{NodeRef, Pair};
use tc_core::{ElementKind, Material, Mesh, Problem, SolveOptions};

fn main() {
    let steel = Material { e: 206_000.0, nu: 0.3, k: 0.052, alpha: 1.7e-5 };
    for arg in std::env::args().skip(1) {
        let nx: usize = arg.parse().unwrap();
        let mesh = Mesh::rectangle(0.0, 10.0, 0.0, 10.0, nx, 8, 1.0, 0.7, ElementKind::Q8).unwrap();
        let mut s = BodySpec::new("plate", mesh, steel);
        let nodes = |m: &Mesh, b: &str| m.boundary_nodes("", b).unwrap();
        s.bcs.push(Bc::Displacement { nodes: nodes(&s.mesh, "left"), comp: 0, value: Load::default() });
        s.bcs.push(Bc::Displacement { nodes: nodes(&s.mesh, "bottom"), comp: 1, value: Load::default() });
        s.bcs.push(Bc::Temperature { nodes: nodes(&s.mesh, "bottom"), value: Load::new(100.0, true) });
        let pairs: Vec<Pair> = nodes(&s.mesh, "top")
            .iter()
            .map(|&v| Pair {
                a: NodeRef { body: 0, node: v },
                b: None,
                normal: [0.0, 1.0],
                gap0: 0.0,
                rigid_temperature: Some(Load::new(0.0, false)),
            })
            .collect();
        let np = pairs.len();
        let t0 = Instant::now();
        let pb = Problem::new(vec![s], pairs, 1e5).unwrap();
        let ts = t0.elapsed().as_secs_f64();
        let sol = pb.solve(0.3, 1, &SolveOptions { warm_start: false, ..Default::default() }).unwrap();
        let inc = &sol.increments[0];
        println!(
            "pairs {np} n {} setup {ts:.2}s lcp {:.3}s pivots {} restarts {}",
            sol.lcp_size, inc.lcp_seconds, inc.pivots, inc.restarts
        );
    }
}
