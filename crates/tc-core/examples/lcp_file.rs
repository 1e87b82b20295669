//! Solves an LCP file (the corpus format of `tc_core::lcp::text`) and prints
//! the outcome with the rows that violate complementarity: a debugging aid.
//! `cargo run -p tc-core --example lcp_file -- crates/tc-core/tests/data/lcp/example2_mu0.3_inc8.lcp`
use tc_core::lcp::{solve, text, verify, Lcp, LcpOptions};

fn main() {
    let path = std::env::args().nth(1).expect("an LCP file");
    let f = text::read(&std::fs::read_to_string(&path).expect("readable")).unwrap_or_else(|e| panic!("{path}: {e}"));
    let n = f.r.len();
    println!("{path}: n = {n}, {} groups, expect {}", f.groups.len(), f.expect);
    let opt = LcpOptions { verify_tol: f64::INFINITY, ..Default::default() };
    match solve(&Lcp { m: &f.m, r: &f.r, groups: &f.groups }, None, &opt) {
        Ok(s) => {
            let followers: Vec<bool> = (0..n).map(|i| f.groups.iter().any(|g| g.1 == i)).collect();
            let (res, z, _) = verify(&f.m, &f.r, &s.w, &followers);
            println!("pivots {} restarts {} residual {res:e}", s.pivots, s.restarts);
            for i in 0..n {
                if z[i] < 0.0 || s.w[i] < 0.0 || (z[i] * s.w[i]).abs() > 0.0 {
                    println!("  i={i} w={:e} z={:e} r={:e} basicw={}", s.w[i], z[i], f.r[i], s.basis[i]);
                }
            }
        }
        Err(e) => println!("{e}"),
    }
}
