"""The scene-level examples of non-matching meshes (dual mortar) and of the body
formulations, each against its analytic answer: the contact patch test, two-body
Hertz on gmsh meshes, Lamé's shrink fit (axisymmetric) with its loosening
temperature, and Example 2 with the interface meshed differently on each side."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conftest import ROOT
from thermocontact import checks, load_scene, run_scene
from thermocontact.build import build_problem

EXAMPLES = ROOT / "examples"
E, NU, ALPHA = 206000.0, 0.3, 1.7e-5


# --------------------------------------------------------------------------
# the contact patch test
# --------------------------------------------------------------------------
def _patch(element: str = "Q8", **pair):
    sc = load_scene(EXAMPLES / "patch_nonmatching.toml")
    vals = {"bodies.upper.mesh.element": element, "bodies.lower.mesh.element": element}
    vals.update({f"contact.pairs[0].{k}": v for k, v in pair.items()})
    return sc.with_values(vals)


@pytest.mark.parametrize("element", ["Q8", "Q4"])
@pytest.mark.parametrize("pair", [{}, {"discretization": "auto"}, {"slave": 1}, {"slave": 2}])
def test_patch_nonmatching_passes_a_uniform_pressure_exactly(element, pair):
    sc = _patch(element, **pair)
    built = build_problem(sc)
    (ps,) = built.pairs
    assert ps.discretization == "mortar"
    # default slave: the finer side, the lower block's top (11 elements against 7)
    assert ps.slave == pair.get("slave", 2)
    n_el = 11 if ps.slave == 2 else 7
    assert len(ps.nodes1) == (2 * n_el + 1 if element == "Q8" else n_el + 1)
    np.testing.assert_allclose(ps.gaps, 0.0, atol=1e-14)
    (r,) = run_scene(sc, progress=False)
    assert r.layout.sets[0].discretization == "mortar"
    assert np.all(r.status[-1] > 0)
    np.testing.assert_allclose(r.pressure_lumped[-1], 100.0, rtol=1e-8)
    np.testing.assert_allclose(r.pressure[-1], 100.0, rtol=1e-8)
    assert r.total_normal_force[-1] == pytest.approx(1000.0, rel=1e-10)
    # uniaxial stress in plane strain: eps_yy = -p (1 - nu^2)/E, eps_xx = p nu (1 + nu)/E
    eyy, exx = -100.0 * (1 - NU ** 2) / E, 100.0 * NU * (1 + NU) / E
    for b in r.bodies:
        X = r.meshes[b.name].coords
        exact = np.column_stack([exx * X[:, 0], eyy * X[:, 1]])
        np.testing.assert_allclose(b.u[-1], exact, rtol=0, atol=1e-8 * abs(eyy) * 20.0)
        np.testing.assert_allclose(b.stress[-1][:, 1], -100.0, rtol=0, atol=1e-6)
    assert checks.violations(r, built) == []


def test_patch_example_writes_its_outputs(tmp_path):
    (r,) = run_scene(EXAMPLES / "patch_nonmatching.toml", out=tmp_path, progress=False, figures=False)
    case = tmp_path / "mu_0"
    s = json.loads((case / "summary.json").read_text())
    assert s["contact_sets"] == [{"label": "lower.top - upper.bottom", "body": "lower", "boundary": "top",
                                  "discretization": "mortar", "pairs": 23}]
    assert s["force_unit"] == "N/mm"
    rows = (case / "contact.csv").read_text().splitlines()
    assert len(rows) == 1 + 23
    # a pair is a slave node: s runs along the slave boundary (the lower block's top)
    np.testing.assert_allclose(r.s, r.pair_x, atol=1e-12)
    assert (case / "contact_1.vtu").is_file() and (case / "fields.pvd").is_file()
    meshio = pytest.importorskip("meshio")
    m = meshio.read(case / "contact_1.vtu")
    assert len(m.points) == 23
    (block,) = m.cells                                       # the slave's 11 quadratic edges
    assert block.type == "line3" and len(block.data) == 11
    np.testing.assert_allclose(m.point_data["pressure_lumped"], 100.0, rtol=1e-8)
    np.testing.assert_allclose(m.point_data["s"], r.s)


# --------------------------------------------------------------------------
# two-body Hertz on independent gmsh meshes
# --------------------------------------------------------------------------
def test_hertz_two_body():
    sc = load_scene(EXAMPLES / "hertz_two_body.toml")
    assert all(b.mesh.element == "Q8" and hasattr(b.mesh, "path") for b in sc.bodies)
    (r,) = run_scene(sc, progress=False, figures=False, fields=False)
    P, R = 2000.0, 100.0
    a = math.sqrt(8 * P * R * (1 - NU ** 2) / (math.pi * E))
    p0 = 2 * P / (math.pi * a)
    assert a == pytest.approx(1.500, abs=5e-4) and p0 == pytest.approx(848.9, abs=0.1)
    assert r.layout.sets[0].discretization == "mortar" and r.layout.sets[0].body_name == "block"
    assert r.total_normal_force[-1] == pytest.approx(P / 2, rel=1e-9)   # q R on the half model
    x = r.pair_x
    closed = r.status[-1] > 0
    last, first_open = x[closed].max(), x[~closed].min()
    assert last < first_open                       # one contiguous contact zone from x = 0
    a_fe = 0.5 * (last + first_open)
    assert a_fe == pytest.approx(a, rel=0.03)
    assert r.pressure_lumped[-1].max() == pytest.approx(p0, rel=0.03)
    assert r.peak_pressure_x == pytest.approx(0.0, abs=0.05)
    # the pressure follows Hertz's ellipse inside the zone (away from its edge)
    inner = closed & (x < 0.8 * a)
    hertz = p0 * np.sqrt(1 - (x[inner] / a) ** 2)
    np.testing.assert_allclose(r.pressure_lumped[-1][inner], hertz, rtol=0.03)


def test_hertz_meshes_are_what_the_script_writes(tmp_path):
    """The committed mesh files are the script's output (when gmsh is installed)."""
    gmsh = pytest.importorskip("gmsh", reason="gmsh is not installed: the committed meshes stand")

    def gmsh_version() -> str:
        return str(gmsh.__version__)
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_hertz", EXAMPLES / "meshes" / "make_hertz_two_body.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    if gmsh_version() != mod.GMSH_VERSION:
        pytest.skip(f"gmsh {gmsh_version()} is not {mod.GMSH_VERSION}, which wrote the committed meshes")
    mod.main(tmp_path)
    from thermocontact.meshfile import read_mesh

    for name in ("hertz_block.msh", "hertz_cylinder.msh"):
        a, b = read_mesh(tmp_path / name), read_mesh(EXAMPLES / "meshes" / name)
        assert a.kind == b.kind and a.elements.shape == b.elements.shape
        np.testing.assert_allclose(a.coords, b.coords, atol=1e-9)


# --------------------------------------------------------------------------
# Lamé's shrink fit, axisymmetric, then heated loose
# --------------------------------------------------------------------------
def test_shrink_fit_lame_pressure_and_loosening():
    sc = load_scene(EXAMPLES / "shrink_fit.toml")
    assert [b.formulation for b in sc.bodies] == ["axisymmetric", "axisymmetric"]
    assert [b.t_ref for b in sc.bodies] == [20.0, 20.0]
    (r,) = run_scene(sc, progress=False, figures=False, fields=False)
    assert checks.violations(r, build_problem(sc)) == []
    a, b, c, delta = 10.0, 20.0, 40.0, 0.02
    p_lame = E * delta * (c * c - b * b) * (b * b - a * a) / (2 * b ** 3 * (c * c - a * a))
    assert p_lame == pytest.approx(61.8, abs=0.01)
    dt_loose = delta / (ALPHA * b)                                  # 58.82 degC
    assert r.force_unit == "N"
    A = r.area.sum()
    assert A == pytest.approx(2 * math.pi * b * 1.0, rel=1e-12)    # the half thickness, 2 pi b h
    p = r.P.sum(axis=1) / A                                         # mean contact pressure
    assert list(r.step[:2]) == [1, 2]
    assert p[0] == pytest.approx(p_lame, rel=0.01)
    np.testing.assert_allclose(r.pressure_lumped[0], p_lame, rtol=0.01)
    # the hoop stress at the bore of the ring and at the hub's outer face (Lame)
    ring, hub = r.body("ring"), r.body("hub")
    assert ring.formulation == "axisymmetric"
    Xr, Xh = r.meshes["ring"].coords, r.meshes["hub"].coords
    s_ring = ring.hoop_stress[0][np.isclose(Xr[:, 0], b)].mean()
    s_hub = hub.hoop_stress[0][np.isclose(Xh[:, 0], b)].mean()
    assert s_ring == pytest.approx(p_lame * (c * c + b * b) / (c * c - b * b), rel=0.02)
    assert s_hub == pytest.approx(-p_lame * (b * b + a * a) / (b * b - a * a), rel=0.02)
    # heating: the ring's temperature rise per increment of step 2, and p(dT) of Lame
    dT = r.T2[:, 0] - 20.0
    assert dT[0] == pytest.approx(0.0, abs=1e-9) and dT[-1] == pytest.approx(90.0, abs=1e-9)
    closed = r.status.max(axis=1) > 0
    for k in range(r.increments):
        if dT[k] < dt_loose:
            assert closed[k] and np.all(r.status[k] > 0)
            assert p[k] == pytest.approx(p_lame * (1 - dT[k] / dt_loose), abs=0.01 * p_lame)
        else:
            assert not closed[k], f"increment {k + 1}: dT = {dT[k]:.3g} >= {dt_loose:.4g}, still closed"
    # the loosening temperature: where the pressure line of the last two closed increments ends
    k1 = int(np.flatnonzero(closed)[-1])
    slope = (p[k1] - p[k1 - 1]) / (dT[k1] - dT[k1 - 1])
    dt_fe = dT[k1] - p[k1] / slope
    assert dt_fe == pytest.approx(dt_loose, rel=0.02)


def test_shrink_fit_outputs(tmp_path):
    run_scene(EXAMPLES / "shrink_fit.toml", out=tmp_path, progress=False)
    case = tmp_path / "mu_0"
    s = json.loads((case / "summary.json").read_text())
    assert s["formulations"] == {"hub": "axisymmetric", "ring": "axisymmetric"}
    assert s["force_unit"] == "N" and s["step"][:2] == [1, 2]
    for f in ("history.png", "pressure.png", "stick_slip.png"):
        assert (tmp_path / f).stat().st_size > 0
    for f in ("pressure_history.png", "status_history.png"):
        assert (case / f).stat().st_size > 0
    meshio = pytest.importorskip("meshio")
    m = meshio.read(case / "fields_01_ring.vtu")
    assert "hoop_stress" in m.point_data and "stress_out_of_plane" in m.point_data
    np.testing.assert_array_equal(m.point_data["hoop_stress"], m.point_data["stress"][:, 3])


# --------------------------------------------------------------------------
# Example 2 with non-matching meshes along its interface
# --------------------------------------------------------------------------
def _example2(nx1, nx2, ny=5):
    sc = load_scene(EXAMPLES / "example2.toml")
    return sc.with_values({"bodies.body1.mesh.nx": nx1, "bodies.body2.mesh.nx": nx2,
                           "bodies.body1.mesh.ny": ny, "bodies.body2.mesh.ny": ny})


def test_example2_nonmatching_against_the_refined_matching_mesh():
    """Body 1's bottom in 15 elements against body 2's top in 23 (over 15 mm): the
    nodes do not match (auto: mortar); the total normal force is within 0.5 % of the
    matching meshes refined 4 times (40 and 60 elements along x, 20 through), and
    the first contact stays at increment 8."""
    sc = _example2(15, 23)
    built = build_problem(sc)
    assert built.pairs[0].discretization == "mortar" and built.pairs[0].slave == 1
    rs = run_scene(sc, progress=False, figures=False, fields=False)
    ref = run_scene(_example2(40, 60, 20), progress=False, figures=False, fields=False)
    assert all(r.layout.sets[0].discretization == "node" for r in ref)
    for r, q in zip(rs, ref):
        assert r.first_contact_increment == 8 == q.first_contact_increment
        assert r.total_normal_force[-1] == pytest.approx(q.total_normal_force[-1], rel=0.005)
        assert np.all(r.thermal_violations == 0)
        assert checks.violations(r, built) == []


def _distorted_block_msh(path, element: str, nx: int = 7, ny: int = 3, seed: int = 3):
    """The upper block x 0-10, y 10-20 as a gmsh file with distorted elements:
    the bottom (contact) nodes unevenly spaced along x, interior vertices moved at
    random, every edge straight (a Q8 midside node at its edge's midpoint), so an
    isoparametric element still reproduces a linear field exactly."""
    import meshio

    rng = np.random.default_rng(seed)
    xs = np.linspace(0.0, 10.0, nx + 1)
    xs[1:-1] += rng.uniform(-0.3, 0.3, nx - 1) * (10.0 / nx)
    ys = np.linspace(10.0, 20.0, ny + 1)
    V = np.array([[x, y] for y in ys for x in xs])           # vertex (i, j) at j (nx + 1) + i
    for j in range(1, ny):
        for i in range(1, nx):
            V[j * (nx + 1) + i] += rng.uniform(-0.25, 0.25, 2) * np.array([10.0 / nx, 10.0 / ny])
    pts = [tuple(v) for v in V]
    mid: dict = {}

    def m(a: int, b: int) -> int:
        key = (min(a, b), max(a, b))
        if key not in mid:
            mid[key] = len(pts)
            pts.append(tuple((V[a] + V[b]) / 2))
        return mid[key]

    vid = lambda i, j: j * (nx + 1) + i  # noqa: E731
    quads, lines = [], {"bottom": [], "top": [], "left": [], "right": []}
    for j in range(ny):
        for i in range(nx):
            a, b, c, d = vid(i, j), vid(i + 1, j), vid(i + 1, j + 1), vid(i, j + 1)
            quads.append([a, b, c, d] + ([m(a, b), m(b, c), m(c, d), m(d, a)] if element == "Q8" else []))
    edge = lambda a, b: [a, b] + ([m(a, b)] if element == "Q8" else [])  # noqa: E731
    for i in range(nx):
        lines["bottom"].append(edge(vid(i, 0), vid(i + 1, 0)))
        lines["top"].append(edge(vid(i, ny), vid(i + 1, ny)))
    for j in range(ny):
        lines["left"].append(edge(vid(0, j), vid(0, j + 1)))
        lines["right"].append(edge(vid(nx, j), vid(nx, j + 1)))
    names = list(lines)
    qt, lt = ("quad8", "line3") if element == "Q8" else ("quad", "line")
    blocks = [(qt, np.array(quads))] + [(lt, np.array(lines[n])) for n in names]
    phys = [np.zeros(len(quads), int)] + [np.full(len(lines[n]), k + 1) for k, n in enumerate(names)]
    P = np.column_stack([np.array(pts), np.zeros(len(pts))])
    meshio.write(path, meshio.Mesh(P, blocks, cell_data={"gmsh:physical": phys, "gmsh:geometrical": phys},
                                   field_data={n: np.array([k + 1, 1]) for k, n in enumerate(names)}),
                 file_format="gmsh22", binary=False)


@pytest.mark.parametrize("element", ["Q8", "Q4"])
def test_patch_with_a_distorted_gmsh_mesh_on_one_side(tmp_path, element):
    """The contact patch test with the upper block read from a gmsh file whose
    elements are distorted and whose contact nodes are unevenly spaced: the mortar
    interface still passes 100 MPa uniformly and the displacements stay linear."""
    _distorted_block_msh(tmp_path / "upper.msh", element)
    sc = _patch(element).with_values({"bodies.upper.mesh": {"type": "file", "path": str(tmp_path / "upper.msh")}})
    built = build_problem(sc)
    assert built.pairs[0].discretization == "mortar"
    (r,) = run_scene(sc, progress=False, figures=False, fields=False)
    assert np.all(r.status[-1] > 0)
    np.testing.assert_allclose(r.pressure[-1], 100.0, rtol=1e-8)
    assert r.total_normal_force[-1] == pytest.approx(1000.0, rel=1e-10)
    eyy, exx = -100.0 * (1 - NU ** 2) / E, 100.0 * NU * (1 + NU) / E
    for b in r.bodies:
        X = r.meshes[b.name].coords
        exact = np.column_stack([exx * X[:, 0], eyy * X[:, 1]])
        np.testing.assert_allclose(b.u[-1], exact, rtol=0, atol=1e-8 * abs(eyy) * 20.0)
    assert checks.violations(r, built) == []
