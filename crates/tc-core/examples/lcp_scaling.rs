//! Time per increment of the paired LCP on refined Example 1 meshes (a cold start).
//! `cargo run --release -p tc-core --example lcp_scaling -- 25 50 100`
use std::time::Instant;
use tc_core::{ElementKind, SolveOptions};

#[path = "../tests/common/mod.rs"]
mod common;

fn main() {
    for arg in std::env::args().skip(1) {
        let nx: usize = arg.parse().unwrap();
        let t0 = Instant::now();
        let pb = common::example1_graded(10.0, nx, 8, 0.7, ElementKind::Q8);
        let ts = t0.elapsed().as_secs_f64();
        let sol = pb.solve(0.3, 1, &SolveOptions { warm_start: false, ..Default::default() }).unwrap();
        let inc = &sol.increments[0];
        println!(
            "pairs {} n {} setup {ts:.2}s lcp {:.3}s pivots {} restarts {}",
            2 * nx + 1,
            sol.lcp_size,
            inc.lcp_seconds,
            inc.contact.stats.pivots,
            inc.contact.stats.restarts
        );
    }
}
