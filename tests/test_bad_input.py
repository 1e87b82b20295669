"""Bad input, each a test: the exception class, and that the
message names the key, body, element, node, pair or increment concerned.

Cases that tests elsewhere already cover exactly are not repeated here; the
table in docs/errors.md points to them (e.g. mu < 0 and increments <= 0 in a
scene: tests/test_scene.py CASES; unmatched and unequal contact boundaries:
tests/test_build.py; a floating body through the core: tests/test_bindings.py).
"""

from __future__ import annotations

import copy
import math
import os
import subprocess
import sys
import textwrap
import time

import meshio
import numpy as np
import pytest

from test_scene import GOOD, _to_toml
from thermocontact import (
    InputError,
    MaterialError,
    MemoryLimitError,
    MeshError,
    OutputError,
    RigidBodyError,
    SceneError,
    ThermocontactError,
    _core as c,
    run_scene,
)
from thermocontact.build import build_problem
from thermocontact.catalogue import pressed_block
from thermocontact.cli import main
from thermocontact.scene import MAX_INCREMENTS, Scene

from thermocontact.catalogue import STEEL  # noqa: E402
STEEL_CORE = dict(E=206e3, nu=0.3, k=0.052, alpha=1.7e-5)


#: a small plate above a rigid plane, pushed down by its top (thermocontact.catalogue)
block = pressed_block


def scene_error(d, key: str, *words: str) -> SceneError:
    with pytest.raises(SceneError) as e:
        Scene.from_dict(d, "bad.toml")
    assert e.value.key == key, str(e.value)
    assert str(e.value).startswith(f"bad.toml: {key}: ")
    for w in words:
        assert w in e.value.reason, str(e.value)
    return e.value


def core_plate():
    b = c.Body("plate", c.Mesh.rectangle(0, 10, 0, 10, 4, 2), c.Material(**STEEL_CORE))
    b.fix("left", "x")
    b.fix("bottom", "y")
    return b


def core_problem(gaps=None, normals=None, rigid_temperature=None):
    b = core_plate()
    pb = c.Problem([b])
    top = b.mesh.boundary_nodes("top")
    pb.add_pairs(0, top, None, None,
                 np.tile([0.0, 1.0], (len(top), 1)) if normals is None else normals,
                 np.zeros(len(top)) if gaps is None else gaps,
                 rigid_temperature=rigid_temperature)
    return pb


# --------------------------------------------------------------------------- mu < 0
def test_negative_mu_through_run_scene():
    s = Scene.from_dict(block(), "bad.toml")
    with pytest.raises(SceneError) as e:
        run_scene(s, mu=[0.1, -0.5], progress=False)
    assert e.value.key == "contact.friction.mu[1]" and "got -0.5" in e.value.reason


@pytest.mark.parametrize("mu", [-0.1, math.nan, math.inf])
def test_bad_mu_in_the_core_names_mu(mu):
    with pytest.raises(InputError, match=r"friction coefficient mu = (-0\.1|NaN|inf) must be"):
        core_problem().solve(mu, 2)


# --------------------------------------------------------------------- materials
@pytest.mark.parametrize("field,value", [
    ("E", 0.0), ("E", -1.0), ("E", math.inf), ("E", math.nan),
    ("nu", 0.5), ("nu", 0.75), ("nu", 3.0), ("nu", -1.0), ("nu", math.nan),
    ("k", 0.0), ("k", -0.1), ("k", math.inf),
])
def test_core_material_names_the_constant(field, value):
    with pytest.raises(MaterialError) as e:
        c.Material(**{**STEEL_CORE, field: value})
    assert f"material {field} = " in str(e.value)


@pytest.mark.parametrize("field,value,words", [
    ("nu", 0.75, "(-1, 0.5)"), ("nu", 1.0, "(-1, 0.5)"), ("nu", 0.5000001, "(-1, 0.5)"),
    ("k", -0.1, "> 0"), ("E", -206000.0, "> 0"), ("E", 1e-320 * 0, "> 0"),
])
def test_scene_material_names_the_key(field, value, words):
    d = block()
    d["materials"]["steel"][field] = value
    scene_error(d, f"materials.steel.{field}", words)


def test_core_material_message_does_not_invent_a_body():
    with pytest.raises(MaterialError) as e:
        c.Material(**{**STEEL_CORE, "nu": 0.5})
    assert "body 'material'" not in str(e.value)


# ------------------------------------------------------- NaN / inf in scene values
def _numeric_leaves(d, prefix=""):
    out = []
    items = d.items() if isinstance(d, dict) else enumerate(d)
    for k, v in items:
        p = f"{prefix}[{k}]" if isinstance(k, int) else (f"{prefix}.{k}" if prefix else k)
        if isinstance(v, bool):
            continue
        if isinstance(v, (int, float)):
            out.append(p)
        elif isinstance(v, (dict, list)):
            out += _numeric_leaves(v, p)
    return out


LEAVES = _numeric_leaves(GOOD)


def test_the_good_scene_has_many_numeric_values():
    assert len(LEAVES) > 40


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf], ids=["nan", "inf", "-inf"])
@pytest.mark.parametrize("path", LEAVES)
def test_non_finite_scene_value_names_its_key(path, value):
    s = Scene.from_dict(copy.deepcopy(GOOD), "bad.toml")
    with pytest.raises(SceneError) as e:
        s.with_values({path: value})
    assert e.value.key == path, str(e.value)
    assert any(w in e.value.reason for w in ("finite", "integer")), str(e.value)


def test_non_finite_values_in_toml_text(tmp_path):
    text = _to_toml(copy.deepcopy(GOOD)).replace("nu = 0.3", "nu = nan").replace(
        "value = 100.0", "value = -inf")
    f = tmp_path / "s.toml"
    f.write_text(text)
    from thermocontact import load_scene

    with pytest.raises(SceneError) as e:
        load_scene(f)
    assert e.value.key == "materials.steel.nu" and "finite" in e.value.reason


# ---------------------------------------------------- NaN / inf in arrays to _core
def _mesh_with(coord):
    xy = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])
    xy[2, 1] = coord
    return c.Mesh(xy, np.array([[0, 1, 2, 3]]))


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_core_mesh_coordinates_name_the_node(value):
    with pytest.raises(InputError, match=r"coordinates of node 2: non-finite"):
        _mesh_with(value)


@pytest.mark.parametrize("args", [(0, math.nan, 0, 1, 2, 2), (0, 1, -math.inf, 1, 2, 2),
                                  (0, 1, 0, 1, 2, 2, math.nan)])
def test_core_rectangle_non_finite(args):
    with pytest.raises(InputError, match="rectangle: non-finite"):
        c.Mesh.rectangle(*args)


@pytest.mark.parametrize("call", [
    lambda b: b.fix("left", "x", math.nan),
    lambda b: b.fix_nodes(np.array([0, 1]), "y", math.inf),
    lambda b: b.traction("top", math.inf, 0.0),
    lambda b: b.traction("top", 0.0, math.nan),
    lambda b: b.pressure("top", math.nan),
    lambda b: b.temperature("top", -math.inf),
    lambda b: b.heat_flux("right", math.nan),
    lambda b: b.convection("right", math.nan, 20.0),
    lambda b: b.convection("right", 1e-5, math.inf),
], ids=["fix", "fix_nodes", "traction_tx", "traction_ty", "pressure", "temperature",
        "heat_flux", "convection_h", "convection_t_inf"])
def test_core_boundary_condition_values_name_the_body(call):
    b = core_plate()
    with pytest.raises(InputError, match=r"body 'plate': boundary condition \d+"):
        call(b)


@pytest.mark.parametrize("what", ["gap", "normal", "rigid_temperature"])
def test_core_pair_arrays_name_the_pair(what):
    top = 9  # 4 Q8 elements: 9 top nodes
    gaps, normals, rt = np.zeros(top), np.tile([0.0, 1.0], (top, 1)), None
    if what == "gap":
        gaps[4] = math.nan
    elif what == "normal":
        normals[6, 0] = math.inf
    else:
        rt = math.nan
    pb = core_problem(gaps, normals, rt)
    pair = {"gap": 4, "normal": 6, "rigid_temperature": 0}[what]
    with pytest.raises(InputError, match=rf"contact pair {pair}\b"):
        pb.setup()


def test_core_memory_limit_must_be_a_positive_number():
    with pytest.raises(InputError, match="memory_limit_mb = NaN"):
        c.Problem([core_plate()], memory_limit_mb=math.nan)


@pytest.mark.parametrize("tol", [math.nan, -1.0, 0.0])
def test_core_bad_verify_tol_is_an_input_error(tol):
    with pytest.raises(InputError, match="verify_tol"):
        core_problem().solve(0.1, 1, {"verify_tol": tol})


# -------------------------------------------------------------------- increments
def test_core_negative_increments_name_the_value():
    with pytest.raises(InputError, match=r"increments = -5 must be >= 1"):
        core_problem().solve(0.1, -5)


@pytest.mark.parametrize("n", [MAX_INCREMENTS + 1, 10**9, 10**30])
def test_scene_increments_above_the_limit(n):
    scene_error({**block(), "load": {"increments": n}}, "load.increments", f"<= {MAX_INCREMENTS}")


def test_core_absurd_increment_count_is_a_typed_error():
    with pytest.raises((InputError, MemoryLimitError)):
        core_problem().solve(0.1, 2**62)


def test_core_huge_increment_count_does_not_abort_the_process():
    code = textwrap.dedent("""
        import numpy as np
        from thermocontact import _core as c
        b = c.Body("p", c.Mesh.rectangle(0, 1, 0, 1, 1, 1), c.Material(206e3, 0.3, 0.05, 1e-5))
        b.fix("left", "x"); b.fix("bottom", "y")
        pb = c.Problem([b]); top = b.mesh.boundary_nodes("top")
        pb.add_pairs(0, top, None, None, np.tile([0.0, 1.0], (len(top), 1)), np.ones(len(top)))
        try:
            pb.solve(0.1, 10**9)
        except c.ThermocontactError as e:
            print(type(e).__name__)
    """)
    env = dict(os.environ, RUST_BACKTRACE="0")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       timeout=120)
    assert p.returncode == 0, p.stderr[-500:]
    assert p.stdout.strip() in ("InputError", "MemoryLimitError")


# ------------------------------------------------------------- rigid-body motion
def test_floating_body_without_declared_motion_names_body_and_mode():
    # only the top's y is held: x-translation is free and not declared
    d = block(displacement=[{"boundary": "top", "y": -0.02, "ramp": True}])
    built = build_problem(Scene.from_dict(d, "bad.toml"))
    with pytest.raises(RigidBodyError) as e:
        built.problem.setup()
    msg = str(e.value)
    assert "body 'plate'" in msg and "(tx)" in msg and "free_modes" in msg


def test_fully_free_body_lists_every_mode():
    d = block(displacement=[], traction=[{"boundary": "top", "pressure": 1.0}])
    with pytest.raises(RigidBodyError, match=r"body 'plate'.*\(tx, ty, rz\)"):
        run_scene(Scene.from_dict(d, "bad.toml"), progress=False)


@pytest.mark.parametrize("mode,bc", [
    ("tx", {"boundary": "left", "x": 0.0}),
    ("ty", {"boundary": "bottom", "y": 0.0}),
    ("rz", {"boundary": "top", "y": 0.0}),
])
def test_declared_motion_that_the_supports_block(mode, bc):
    d = block(displacement=[{"boundary": "left", "x": 0.0}, bc], free_modes=[mode])
    if mode == "tx":
        d["bodies"]["plate"]["free_modes"] = ["tx", "ty"]
    with pytest.raises(RigidBodyError) as e:
        run_scene(Scene.from_dict(d, "bad.toml"), progress=False)
    assert "body 'plate'" in str(e.value)
    assert "is declared free but the supports constrain it" in str(e.value)


# ------------------------------------------------------------------- mesh files
def _write_msh(path, cells, phys_names=("bottom",), points=None):
    pts = points if points is not None else np.array(
        [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [.5, 0, 0], [1, .5, 0], [.5, 1, 0],
         [0, .5, 0], [.5, .5, 0]], float)
    blocks, phys = [], []
    for ctype, data, tag in cells:
        blocks.append((ctype, np.asarray(data)))
        phys.append(np.full(len(data), tag))
    field = {name: np.array([i + 1, 1]) for i, name in enumerate(phys_names)}
    m = meshio.Mesh(pts, blocks, cell_data={"gmsh:physical": phys, "gmsh:geometrical": phys},
                    field_data=field)
    meshio.write(path, m, file_format="gmsh22", binary=False)


def _file_scene(boundary="bottom", pair_boundary=None):
    d = {"scene": {"name": "f"}, "materials": {"m": dict(STEEL)},
         "bodies": {"b": {"material": "m", "mesh": {"type": "file", "path": "m.msh"},
                          "displacement": [{"boundary": boundary, "y": 0.0}]}}}
    if pair_boundary is not None:
        d["rigid"] = {"r": {"shape": "plane", "point": [0.0, 2.0], "normal": [0.0, -1.0]}}
        d["contact"] = {"pairs": [{"body1": "b", "boundary1": pair_boundary, "rigid": "r"}]}
    return d


Q8 = ("quad8", [[0, 1, 2, 3, 4, 5, 6, 7]], 3)
BOTTOM3 = ("line3", [[0, 1, 4]], 1)


def _file_error(tmp_path, d, key, *words):
    with pytest.raises(SceneError) as e:
        Scene.from_dict(d, str(tmp_path / "s.toml"))
    assert e.value.key == key, str(e.value)
    for w in words:
        assert w in e.value.reason, str(e.value)
    return e.value


def test_mesh_file_without_the_physical_group_of_a_contact_pair(tmp_path):
    _write_msh(tmp_path / "m.msh", [Q8, BOTTOM3])
    _file_error(tmp_path, _file_scene(pair_boundary="top"), "contact.pairs[0].boundary1",
                "unknown boundary 'top' (known: bottom)")


def test_mesh_file_without_any_physical_group(tmp_path):
    # lines outside any physical group have no name: the mesh has no boundaries at all
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    m = meshio.Mesh(pts, [("quad", np.array([[0, 1, 2, 3]])), ("line", np.array([[0, 1]]))])
    meshio.write(tmp_path / "m.msh", m, file_format="gmsh22", binary=False)
    _file_error(tmp_path, _file_scene(), "bodies.b.displacement[0].boundary",
                "unknown boundary 'bottom' (known: none)")


def test_mesh_file_group_named_in_output_profiles(tmp_path):
    _write_msh(tmp_path / "m.msh", [Q8, BOTTOM3])
    d = _file_scene()
    d["output"] = {"profiles": ["b.top"]}
    _file_error(tmp_path, d, "output.profiles[0]", "unknown boundary 'top' of body 'b'")


@pytest.mark.parametrize("cells,words", [
    ([("triangle", [[0, 1, 2], [0, 2, 3]], 3), ("line", [[0, 1]], 1)], ("'triangle'",)),
    ([("triangle6", [[0, 1, 2, 4, 5, 8]], 3), BOTTOM3], ("'triangle6'",)),
    ([("quad9", [[0, 1, 2, 3, 4, 5, 6, 7, 8]], 3), BOTTOM3],
     ("'quad9'", "Mesh.SecondOrderIncomplete = 1")),
    ([("tetra", [[0, 1, 2, 8]], 3), BOTTOM3], ("'tetra'",)),
    ([Q8, ("quad", [[4, 1, 5, 8]], 3), BOTTOM3], ("mixes quad8 and quad",)),
    ([Q8, ("line", [[0, 4]], 1)], ("quad8 elements but 'line'", "expected 'line3'")),
    ([("line3", [[0, 1, 4]], 1)], ("no quad8 or quad cells",)),
], ids=["triangle", "triangle6", "quad9", "tetra", "mixed", "wrong-lines", "no-elements"])
def test_mesh_file_element_types_other_than_q8_q4(tmp_path, cells, words):
    _write_msh(tmp_path / "m.msh", cells)
    e = _file_error(tmp_path, _file_scene(), "bodies.b.mesh.path", *words)
    assert "m.msh" in e.reason


def test_mesh_file_read_quietly(tmp_path, capfd):
    """meshio prints a blank line per file it reads, and exits on a file it cannot
    read: neither reaches the terminal; the unreadable file is a SceneError."""
    _write_msh(tmp_path / "m.msh", [Q8, BOTTOM3])
    capfd.readouterr()
    Scene.from_dict(_file_scene(), str(tmp_path / "s.toml"))
    assert capfd.readouterr() == ("", "")
    (tmp_path / "m.msh").write_text("not a mesh\n")
    e = _file_error(tmp_path, _file_scene(), "bodies.b.mesh.path", "cannot read mesh file")
    assert "Couldn't read file" in e.reason
    assert capfd.readouterr() == ("", "")


def test_mesh_file_not_planar(tmp_path):
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0.5], [0, 1, 0]], float)
    m = meshio.Mesh(pts, [("quad", np.array([[0, 1, 2, 3]]))])
    meshio.write(tmp_path / "m.msh", m, file_format="gmsh22", binary=False)
    _file_error(tmp_path, _file_scene(), "bodies.b.mesh.path", "not planar")


# -------------------------------------------------------------------- memory limit
def test_scene_memory_limit_rejects_the_condensed_matrices():
    d = block()
    d["bodies"]["plate"]["mesh"]["nx"] = 40
    d["solver"] = {"memory_limit_mb": 0.5}
    t0 = time.perf_counter()
    with pytest.raises(MemoryLimitError) as e:
        run_scene(Scene.from_dict(d, "bad.toml"), progress=False)
    assert time.perf_counter() - t0 < 5.0
    assert "above the memory limit of 0.5 MB" in str(e.value)


def test_default_memory_limit_rejects_90_gb_before_allocating():
    # 20000 Q8 elements: 40001 contact nodes, ~90 GB of dense condensed matrices
    d = block()
    d["bodies"]["plate"]["mesh"].update(x=[0.0, 20000.0], nx=20000, ny=1)
    built = build_problem(Scene.from_dict(d, "bad.toml"))
    t0 = time.perf_counter()
    with pytest.raises(MemoryLimitError) as e:
        built.problem.setup()
    assert time.perf_counter() - t0 < 2.0, "rejected only after allocating"
    needed = float(str(e.value).split("need ")[1].split(" MB")[0])
    assert needed > 80_000 and "memory limit of 2048.0 MB" in str(e.value)


def test_factor_beyond_the_memory_limit_is_rejected_before_its_values():
    # a limit the assembly (Python's check) and the dense condensed matrices fit
    # but the Cholesky factor, known after its symbolic phase, does not
    from thermocontact import catalogue
    from thermocontact.build import assembly_mb

    limit = 1.02 * assembly_mb(catalogue.example("example1", r=8).bodies[0].mesh)
    built = build_problem(catalogue.example("example1", r=8, values={"solver.memory_limit_mb": limit}))
    with pytest.raises(MemoryLimitError) as e:
        built.problem.setup()
    msg = str(e.value)
    assert msg.startswith("body 'plate': the Cholesky factor of K_uu (nnz(L) = ")
    needed = float(msg.split(" need ")[1].split(" MB")[0])
    assert needed > limit and f"above the memory limit of {limit:.1f} MB" in msg


@pytest.mark.parametrize("nx,ny", [(1000, 1000), (1_000_000, 1_000_000)])
def test_assembly_beyond_the_memory_limit_names_the_body(nx, ny):
    d = block()
    d["bodies"]["plate"]["mesh"].update(nx=nx, ny=ny)
    t0 = time.perf_counter()
    with pytest.raises(MemoryLimitError) as e:
        run_scene(Scene.from_dict(d, "bad.toml"), progress=False)
    assert time.perf_counter() - t0 < 2.0
    msg = str(e.value)
    assert msg.startswith("bad.toml: bodies.plate.mesh: assembling ") and "Q8 elements" in msg


# ------------------------------------------------------------ huge integer values
@pytest.mark.parametrize("path,value,words", [
    (["bodies", "plate", "mesh", "nx"], 10**30, "<= 1000000"),
    (["bodies", "plate", "mesh", "ny"], 2**64, "<= 1000000"),
    (["bodies", "plate", "gauss"], 10**30, "<= 4"),
    (["bodies", "plate", "gauss"], 5, "<= 4"),
    (["solver", "max_pivots"], 10**30, "<= 1000000000"),
    (["solver", "max_restarts"], 2**63, "<= 1000000000"),
    (["bodies", "plate", "mesh", "grading_x"], 1e6, "size ratio"),
    (["bodies", "plate", "mesh", "grading_y"], 1e-300, "size ratio"),
])
def test_huge_numbers_are_scene_errors(path, value, words):
    d = block()
    d.setdefault("solver", {})
    cur = d
    for k in path[:-1]:
        cur = cur[k]
    cur[path[-1]] = value
    scene_error(d, ".".join(path), words)


# ------------------------------------------------------------------ output folder
def test_output_folder_under_a_regular_file(tmp_path, monkeypatch):
    f = tmp_path / "results.txt"
    f.write_text("not a folder")
    import thermocontact.driver as drv

    def no_build(*a, **k):
        raise AssertionError("built before checking the output folder")

    monkeypatch.setattr(drv, "build_problem", no_build)
    with pytest.raises(OutputError) as e:
        run_scene(Scene.from_dict(block(), "bad.toml"), out=f / "out", progress=False)
    assert str(e.value) == f"{f / 'out'}: cannot write the output folder: '{f}' is not a folder"
    assert isinstance(e.value, OSError) and isinstance(e.value, ThermocontactError)
    assert f.read_text() == "not a folder"


def test_output_folder_that_is_a_file(tmp_path):
    f = tmp_path / "out"
    f.write_text("x")
    with pytest.raises(OutputError, match="it exists and is not a folder"):
        run_scene(Scene.from_dict(block(), "bad.toml"), out=f, progress=False)


def test_output_folder_error_pickles():
    import pickle

    e = OutputError("/x/y", "'/x' is not a folder")
    e2 = pickle.loads(pickle.dumps(e))
    assert str(e2) == str(e) and e2.folder == "/x/y"


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0,
                    reason="permission bits do not bind root")
def test_output_folder_read_only(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        with pytest.raises(OutputError, match="is not writable"):
            run_scene(Scene.from_dict(block(), "bad.toml"), out=ro / "out", progress=False)
    finally:
        ro.chmod(0o700)


def test_cli_output_folder_under_a_file(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("")
    scene = tmp_path / "s.toml"
    scene.write_text(_to_toml(block()))
    code = main(["run", str(scene), "--out", str(f / "res")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert err.startswith(f"error: {f / 'res'}: cannot write the output folder")


def test_overflowing_flexibility_is_named_at_setup_not_left_to_the_methods():
    """E = 1e-308 makes the condensed flexibility overflow: an InputError naming the
    body and the units, before Lemke or any fallback sees a non-finite LCP."""
    import thermocontact as tc
    from thermocontact.catalogue import pressed_block
    d = pressed_block()
    d["materials"][next(iter(d["materials"]))]["E"] = 1e-308
    with pytest.raises(tc.InputError, match=r"body '.*': the condensed displacement flexibility .* not finite"):
        tc.run_scene(tc.Scene.from_dict(d, "block.toml"), progress=False, figures=False, fields=False)
