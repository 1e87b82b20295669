//! Solves an LCP dumped as text (n groups / n rows of M / r / groups) and
//! prints the outcome with the worst rows: a debugging aid.
//! `cargo run -p tc-core --example lcp_file -- /tmp/lcp_60.txt`
use faer::Mat;
use tc_core::lcp::{solve, verify, Lcp, LcpOptions};

fn main() {
    let path = std::env::args().nth(1).expect("a file");
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<usize> = lines.next().unwrap().split_whitespace().map(|x| x.parse().unwrap()).collect();
    let (n, ng) = (head[0], head[1]);
    let rows: Vec<Vec<f64>> = (0..n).map(|_| lines.next().unwrap().split_whitespace().map(|x| x.parse().unwrap()).collect()).collect();
    let m = Mat::from_fn(n, n, |i, j| rows[i][j]);
    let r: Vec<f64> = lines.next().unwrap().split_whitespace().map(|x| x.parse().unwrap()).collect();
    let groups: Vec<(usize, usize)> = (0..ng)
        .map(|_| {
            let v: Vec<usize> = lines.next().unwrap().split_whitespace().map(|x| x.parse().unwrap()).collect();
            (v[0], v[1])
        })
        .collect();
    let opt = LcpOptions { verify_tol: f64::INFINITY, ..Default::default() };
    match solve(&Lcp { m: &m, r: &r, groups: &groups }, None, &opt) {
        Ok(s) => {
            let (res, z, _) = verify(&m, &r, &s.w, &vec![false; n]);
            println!("pivots {} restarts {} residual {res:e}", s.pivots, s.restarts);
            for i in 0..n {
                if z[i] < 0.0 || s.w[i] < 0.0 || (z[i] * s.w[i]).abs() > 0.0 {
                    println!("  i={i} w={:e} z={:e} r={:e} basicw={}", s.w[i], z[i], r[i], s.basis[i]);
                }
            }
        }
        Err(e) => println!("{e}"),
    }
}
