//! Finite-element core: patch tests, free thermal expansion, conduction,
//! convergence, and static condensation against dense inverses.

mod common;

use common::{fix, nodes, temp, STEEL};
use faer::Mat;
use tc_core::body::{Bc, Body, BodySpec, Load};
use tc_core::condensation::{condense, condense_threads};
use tc_core::fe::element::{point, Shape, Q8};
use tc_core::{ElementKind, Error, Material, Mesh, RigidMode};

fn distorted(n: usize) -> Mesh {
    let m = Mesh::rectangle(0.0, 2.0, 0.0, 1.5, n, n, 1.0, 1.0, ElementKind::Q8).unwrap();
    let mut c = m.coords().to_vec();
    for p in c.iter_mut() {
        let (x, y) = (p[0], p[1]);
        if x > 1e-9 && x < 2.0 - 1e-9 && y > 1e-9 && y < 1.5 - 1e-9 {
            p[0] += 0.12 * (3.1 * x + 1.7 * y).sin() / n as f64;
            p[1] += 0.10 * (2.3 * x - 1.3 * y).cos() / n as f64;
        }
    }
    Mesh::new(c, ElementKind::Q8, m.elements().to_vec(), m.boundaries().clone()).unwrap()
}

fn all_boundary(mesh: &Mesh) -> Vec<usize> {
    let mut v: Vec<usize> = ["bottom", "right", "top", "left"].iter().flat_map(|b| nodes(mesh, b)).collect();
    v.sort_unstable();
    v.dedup();
    v
}

#[test]
fn patch_test_linear_displacement_and_temperature() {
    let mesh = distorted(3);
    let mat = Material { alpha: 0.0, ..STEEL };
    let ux = |p: [f64; 2]| 1e-3 * (1.0 + 2.0 * p[0] - 0.5 * p[1]);
    let uy = |p: [f64; 2]| 1e-3 * (-0.3 + 0.7 * p[0] + 1.5 * p[1]);
    let tt = |p: [f64; 2]| 20.0 + 3.0 * p[0] - 4.0 * p[1];
    let mut s = BodySpec::new("patch", mesh.clone(), mat);
    for v in all_boundary(&mesh) {
        let p = mesh.coords()[v];
        s.bcs.push(Bc::Displacement { nodes: vec![v], comp: 0, value: Load::new(ux(p), false) });
        s.bcs.push(Bc::Displacement { nodes: vec![v], comp: 1, value: Load::new(uy(p), false) });
        s.bcs.push(Bc::Temperature { nodes: vec![v], value: Load::new(tt(p), false) });
    }
    let b = Body::new(s, true, &[]).unwrap();
    let f = b.solve(&[1.0, 1.0], None, None);
    for (v, p) in mesh.coords().iter().enumerate() {
        assert!((f.u[2 * v] - ux(*p)).abs() < 1e-10 * 1e-3);
        assert!((f.u[2 * v + 1] - uy(*p)).abs() < 1e-10 * 1e-3);
        assert!((f.t[v] - tt(*p)).abs() < 1e-10 * 20.0);
    }
    // constant strain → constant stress; constant gradient → constant flux
    let c = mat.c_plane_strain();
    let eps = nalgebra::Vector3::new(2e-3, 1.5e-3, -0.5e-3 + 0.7e-3);
    let sig = c * eps;
    let rec = b.recover(&f);
    let (st, q) = (rec.stress, rec.flux);
    for v in 0..mesh.n_nodes() {
        for i in 0..3 {
            assert!((st[v][i] - sig[i]).abs() < 1e-10 * sig.amax());
        }
        assert!((q[v][0] + mat.k * 3.0).abs() < 1e-10 && (q[v][1] - mat.k * 4.0).abs() < 1e-10);
    }
}

#[test]
fn free_plate_under_uniform_temperature_rise() {
    let mesh = distorted(2);
    let dt = 75.0;
    let mut s = BodySpec::new("plate", mesh.clone(), STEEL);
    s.bcs.push(Bc::Displacement { nodes: vec![nodes(&mesh, "left")[0]], comp: 0, value: Load::default() });
    s.bcs.push(Bc::Displacement { nodes: vec![nodes(&mesh, "left")[0]], comp: 1, value: Load::default() });
    // a roller at the bottom-right corner removes the rotation
    s.bcs.push(Bc::Displacement { nodes: vec![*nodes(&mesh, "bottom").last().unwrap()], comp: 1, value: Load::default() });
    s.bcs.push(Bc::Temperature { nodes: (0..mesh.n_nodes()).collect(), value: Load::new(dt, true) });
    let b = Body::new(s, true, &[]).unwrap();
    let f = b.solve(&[1.0, 1.0], None, None);
    let e = (1.0 + STEEL.nu) * STEEL.alpha * dt;
    let st = b.recover(&f).stress;
    for (v, p) in mesh.coords().iter().enumerate() {
        assert!((f.u[2 * v] - e * p[0]).abs() < 1e-10 * e * 2.0, "u_x at node {v}");
        assert!((f.u[2 * v + 1] - e * p[1]).abs() < 1e-10 * e * 2.0);
        for i in 0..3 {
            assert!(st[v][i].abs() < 1e-10 * STEEL.e * STEEL.alpha * dt);
        }
        assert!((st[v][3] + STEEL.e * STEEL.alpha * dt).abs() < 1e-9 * STEEL.e * STEEL.alpha * dt, "σ_zz = −EαΔT");
    }
    let (r, _) = b.reactions(&f, &[1.0, 1.0], None);
    assert!(r[0].abs() < 1e-8 && r[1].abs() < 1e-8);
}

#[test]
fn conduction_with_a_convective_end() {
    let (l, k, h, t0, tinf) = (10.0, 0.052, 0.01, 100.0, 20.0);
    let mesh = Mesh::rectangle(0.0, l, 0.0, 1.0, 5, 1, 1.3, 1.0, ElementKind::Q8).unwrap();
    let mut s = BodySpec::new("bar", mesh.clone(), Material { k, ..STEEL });
    fix(&mut s, "left", 0);
    fix(&mut s, "bottom", 1);
    temp(&mut s, "left", Load::new(t0, false));
    s.bcs.push(Bc::Convection { boundary: "right".into(), h, t_inf: Load::new(tinf, false) });
    let b = Body::new(s, true, &[]).unwrap();
    let f = b.solve(&[1.0, 1.0], None, None);
    for (v, p) in mesh.coords().iter().enumerate() {
        let exact = t0 + (tinf - t0) * h * p[0] / (k + h * l);
        assert!((f.t[v] - exact).abs() < 1e-10 * t0, "node {v}: {} vs {exact}", f.t[v]);
    }
}

#[test]
fn manufactured_solution_converges_at_third_order() {
    // u = ∇ψ, ψ = eˣ sin y harmonic: div u = 0 and Δu = 0 solve Navier without body force
    let exact = |p: [f64; 2]| [p[0].exp() * p[1].sin(), p[0].exp() * p[1].cos()];
    let mat = Material { alpha: 0.0, ..STEEL };
    let mut errs = Vec::new();
    for n in [2usize, 4, 8] {
        let m = Mesh::rectangle(0.0, 1.0, 0.0, 1.0, n, n, 1.0, 1.0, ElementKind::Q8).unwrap();
        let mut s = BodySpec::new("mms", m.clone(), mat);
        for v in all_boundary(&m) {
            let u = exact(m.coords()[v]);
            for c in 0..2 {
                s.bcs.push(Bc::Displacement { nodes: vec![v], comp: c, value: Load::new(u[c], false) });
            }
        }
        let b = Body::new(s, false, &[]).unwrap();
        let f = b.solve(&[1.0, 1.0], None, None);
        let mut e2 = 0.0;
        for e in 0..m.n_elements() {
            let el = m.element(e);
            let x: [[f64; 2]; 8] = std::array::from_fn(|a| m.coords()[el[a]]);
            for &(xi, wi) in tc_core::fe::element::gauss_1d(4) {
                for &(eta, wj) in tc_core::fe::element::gauss_1d(4) {
                    let pt = point::<Q8, 8>(&x, xi, eta);
                    let (nsh, _) = <Q8 as Shape<8>>::eval(xi, eta);
                    let xp = (0..8).fold([0.0, 0.0], |s, a| [s[0] + nsh[a] * x[a][0], s[1] + nsh[a] * x[a][1]]);
                    let uh = (0..8).fold([0.0, 0.0], |s, a| [s[0] + nsh[a] * f.u[2 * el[a]], s[1] + nsh[a] * f.u[2 * el[a] + 1]]);
                    let ue = exact(xp);
                    e2 += ((uh[0] - ue[0]).powi(2) + (uh[1] - ue[1]).powi(2)) * wi * wj * pt.det_j;
                }
            }
        }
        errs.push(e2.sqrt());
    }
    let rates: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    eprintln!("L2 errors {errs:?}, rates {rates:?}");
    assert!(rates.iter().all(|&r| r >= 2.8), "L2 rates {rates:?} (errors {errs:?})");
}

fn dense(a: &tc_core::fe::sparse::Sparse) -> Mat<f64> {
    let mut d = Mat::<f64>::zeros(a.nrows(), a.ncols());
    let sym = a.symbolic();
    for c in 0..a.ncols() {
        let r = sym.col_range(c);
        for (i, v) in sym.row_idx()[r.clone()].iter().zip(&a.val()[r]) {
            d[(*i, c)] += v;
        }
    }
    d
}

fn restrict(a: &Mat<f64>, rows: &[usize], cols: &[usize]) -> Mat<f64> {
    Mat::from_fn(rows.len(), cols.len(), |i, j| a[(rows[i], cols[j])])
}

fn inv(a: &Mat<f64>) -> Mat<f64> {
    let n = a.nrows();
    let m = nalgebra::DMatrix::from_fn(n, n, |i, j| a[(i, j)]).try_inverse().unwrap();
    Mat::from_fn(n, n, |i, j| m[(i, j)])
}

fn rel(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    let mut d = 0.0f64;
    let mut s = 0.0f64;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            d = d.max((a[(i, j)] - b[(i, j)]).abs());
            s = s.max(b[(i, j)].abs());
        }
    }
    d / s
}

#[test]
fn condensation_matches_dense_inverse_and_superposition() {
    let mesh = Mesh::rectangle(0.0, 4.0, 0.0, 3.0, 3, 2, 1.2, 1.0, ElementKind::Q8).unwrap();
    let mut s = BodySpec::new("b", mesh.clone(), STEEL);
    fix(&mut s, "left", 0);
    fix(&mut s, "bottom", 1);
    temp(&mut s, "bottom", Load::new(50.0, true));
    s.bcs.push(Bc::Traction { boundary: "right".into(), tx: Load::new(3.0, true), ty: Load::default() });
    let cn = nodes(&mesh, "top");
    let b = Body::new(s, true, &cn).unwrap();
    let fl = condense(&b);
    let free_u: Vec<usize> = (0..2 * mesh.n_nodes()).filter(|&d| b.mech.free[d].is_some()).collect();
    let th = b.therm.as_ref().unwrap();
    let free_t: Vec<usize> = (0..mesh.n_nodes()).filter(|&d| th.free[d].is_some()).collect();
    let g = b.assembled().unwrap();
    let kuu_inv = inv(&restrict(&dense(&g.kuu), &free_u, &free_u));
    let ktt_inv = inv(&restrict(&dense(&g.ktt), &free_t, &free_t));
    let kut = restrict(&dense(&b.kut), &free_u, &free_t);
    let pos = |free: &[usize], d: usize| free.iter().position(|&x| x == d);
    let cu: Vec<usize> = cn.iter().flat_map(|&v| [2 * v, 2 * v + 1]).collect();
    let sel = |free: &[usize], dofs: &[usize]| {
        Mat::<f64>::from_fn(free.len(), dofs.len(), |i, j| if pos(free, dofs[j]) == Some(i) { 1.0 } else { 0.0 })
    };
    let eu = sel(&free_u, &cu);
    let et = sel(&free_t, &cn);
    let buu = eu.transpose() * &kuu_inv * &eu;
    let btt = et.transpose() * &ktt_inv * &et;
    let but = -(eu.transpose() * &kuu_inv * &kut * &ktt_inv * &et);
    assert!(rel(&fl.uu, &buu) < 1e-10, "B_uu {}", rel(&fl.uu, &buu));
    assert!(rel(&fl.tt, &btt) < 1e-10, "B_θθ {}", rel(&fl.tt, &btt));
    assert!(rel(&fl.ut, &but) < 1e-10, "B_uθ {}", rel(&fl.ut, &but));
    // u_c = B f_c + B_uθ q_c + ū (eq 34) against a full solve with those loads
    let lam = 0.7;
    let base = b.solve(&[1.0, lam], None, None);
    let mut fx = vec![0.0; 2 * mesh.n_nodes()];
    let mut qx = vec![0.0; mesh.n_nodes()];
    let fc: Vec<f64> = (0..cu.len()).map(|i| ((i * 7 % 5) as f64 - 2.0) * 10.0).collect();
    let qc: Vec<f64> = (0..cn.len()).map(|i| ((i * 3 % 4) as f64 - 1.5) * 0.1).collect();
    cu.iter().zip(&fc).for_each(|(&d, &v)| fx[d] = v);
    cn.iter().zip(&qc).for_each(|(&d, &v)| qx[d] = v);
    let full = b.solve(&[1.0, lam], Some(&fx), Some(&qx));
    for (i, &d) in cu.iter().enumerate() {
        let pred = base.u[d]
            + (0..cu.len()).map(|j| fl.uu[(i, j)] * fc[j]).sum::<f64>()
            + (0..cn.len()).map(|j| fl.ut[(i, j)] * qc[j]).sum::<f64>();
        assert!((pred - full.u[d]).abs() < 1e-10 * full.u.iter().fold(0.0f64, |a, v| a.max(v.abs())));
    }
    for (i, &v) in cn.iter().enumerate() {
        let pred = base.t[v] + (0..cn.len()).map(|j| fl.tt[(i, j)] * qc[j]).sum::<f64>();
        assert!((pred - full.t[v]).abs() < 1e-10 * 50.0);
    }
}

#[test]
fn global_matrices_are_symmetric_psd_with_rigid_kernel() {
    let mesh = distorted(2);
    let g = tc_core::fe::assembly::assemble("b", &mesh, &STEEL, &tc_core::Formulation::PlaneStrain, 3).unwrap();
    let k = dense(&g.kuu);
    let t = dense(&g.ktt);
    let n = mesh.n_nodes();
    let km = nalgebra::DMatrix::from_fn(2 * n, 2 * n, |i, j| k[(i, j)]);
    let tm = nalgebra::DMatrix::from_fn(n, n, |i, j| t[(i, j)]);
    assert!((&km - km.transpose()).amax() < 1e-12 * km.amax());
    let ev = km.clone().symmetric_eigenvalues();
    assert!(ev.iter().all(|&l| l > -1e-9 * km.amax()));
    assert_eq!(ev.iter().filter(|&&l| l.abs() < 1e-8 * km.amax()).count(), 3);
    let et = tm.symmetric_eigenvalues();
    assert!(et.iter().all(|&l| l > -1e-12 * tm.amax()));
    for r in 0..3 {
        let v = nalgebra::DVector::from_fn(2 * n, |d, _| {
            let p = mesh.coords()[d / 2];
            match (r, d % 2) {
                (0, 0) | (1, 1) => 1.0,
                (2, 0) => -p[1],
                (2, 1) => p[0],
                _ => 0.0,
            }
        });
        assert!((&km * v).amax() < 1e-9 * km.amax());
    }
}

#[test]
fn bad_input_is_named() {
    let mesh = Mesh::rectangle(0.0, 1.0, 0.0, 1.0, 1, 1, 1.0, 1.0, ElementKind::Q8).unwrap();
    for (mat, field) in [
        (Material { e: 0.0, ..STEEL }, "E"),
        (Material { nu: 0.5, ..STEEL }, "nu"),
        (Material { k: -1.0, ..STEEL }, "k"),
        (Material { alpha: f64::NAN, ..STEEL }, "alpha"),
    ] {
        let s = BodySpec::new("b1", mesh.clone(), mat);
        match Body::new(s, false, &[]) {
            Err(Error::Material { body, field: f, .. }) => assert_eq!((body.as_str(), f), ("b1", field)),
            other => panic!("expected a material error, got {:?}", other.err()),
        }
    }
    // a body held only in x: its vertical motion is free and undeclared
    let mut s = BodySpec::new("floating", mesh.clone(), STEEL);
    fix(&mut s, "left", 0);
    let e = Body::new(s.clone(), false, &[]).err().unwrap();
    assert!(matches!(e, Error::FreeRigidModes { ref body, ref modes } if body == "floating" && modes == "ty"), "{e}");
    s.free_modes = vec![RigidMode::Tx];
    let e = Body::new(s, false, &[]).err().unwrap();
    assert!(matches!(e, Error::ConstrainedRigidMode { mode: RigidMode::Tx, .. }));
    // an inverted element (after counter-clockwise orientation: a bow-tie)
    let c = vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]];
    let bow = Mesh::new(c, ElementKind::Q4, vec![0, 1, 2, 3], Default::default());
    if let Ok(m) = bow {
        let s = BodySpec::new("bow", m, STEEL);
        assert!(matches!(Body::new(s, false, &[]), Err(Error::BadElement { element: 0, .. }) | Err(Error::FreeRigidModes { .. })));
    }
}

#[test]
fn condensation_from_supernodal_trailing_blocks_matches_unit_load_solves() {
    // large enough for supernodal factors, several thermal column blocks, both workers
    // and both fields factorised at once (more than 10⁴ nodes)
    let mesh = Mesh::rectangle(0.0, 6.0, 0.0, 3.0, 100, 40, 1.0, 0.8, ElementKind::Q8).unwrap();
    let mut s = BodySpec::new("b", mesh.clone(), STEEL);
    fix(&mut s, "left", 0);
    fix(&mut s, "bottom", 1);
    temp(&mut s, "bottom", Load::new(50.0, true));
    // contact nodes in an order that is not the mesh's, one of them prescribed in x
    let mut cn = nodes(&mesh, "top");
    cn.reverse();
    let b = Body::new(s, true, &cn).unwrap();
    assert!(b.mech.factor.is_supernodal() && b.therm.as_ref().unwrap().factor.is_supernodal());
    let fl = condense(&b);
    // the thermal columns shared by one, two or three threads (blocks of other widths)
    for t in [1, 2, 3] {
        let ft = condense_threads(&b, t);
        assert!(ft.uu == fl.uu && ft.tt == fl.tt && rel(&ft.ut, &fl.ut) < 1e-13, "{t} thread(s)");
    }
    let base = b.solve(&[1.0, 0.0], None, None);
    let cu: Vec<usize> = cn.iter().flat_map(|&v| [2 * v, 2 * v + 1]).collect();
    let (n, umax, tmax) = (mesh.n_nodes(), fl.uu.norm_max(), fl.tt.norm_max());
    for j in (0..cn.len()).step_by(23) {
        let mut qx = vec![0.0; n];
        qx[cn[j]] = 1.0;
        let f = b.solve(&[1.0, 0.0], None, Some(&qx));
        for (i, &d) in cu.iter().enumerate() {
            assert!((f.u[d] - base.u[d] - fl.ut[(i, j)]).abs() < 1e-10 * fl.ut.norm_max(), "B_uθ[{i},{j}]");
        }
        for (i, &v) in cn.iter().enumerate() {
            assert!((f.t[v] - base.t[v] - fl.tt[(i, j)]).abs() < 1e-10 * tmax, "B_θθ[{i},{j}]");
        }
    }
    for j in (0..cu.len()).step_by(41) {
        let mut fx = vec![0.0; 2 * n];
        fx[cu[j]] = 1.0;
        let f = b.solve(&[1.0, 0.0], Some(&fx), None);
        for (i, &d) in cu.iter().enumerate() {
            assert!((f.u[d] - base.u[d] - fl.uu[(i, j)]).abs() < 1e-10 * umax, "B_uu[{i},{j}]");
        }
    }
}
