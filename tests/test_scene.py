"""Scene validation: every error is a SceneError naming the file and the key path."""

from __future__ import annotations

import copy
import math
import tomllib

import meshio
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import SCENES
from thermocontact import SceneError, ThermocontactError, load_scene
from thermocontact.scene import FileMesh, RigidCylinder, RigidPlane, Scene

GOOD = {
    "scene": {"name": "t", "description": "test scene"},
    "materials": {"steel": {"E": 206000.0, "nu": 0.3, "k": 0.052, "alpha": 1.7e-5}},
    "bodies": {
        "plate": {
            "material": "steel",
            "free_modes": ["ty"],
            "mesh": {"type": "rectangle", "x": [0.0, 10.0], "y": [0.0, 10.0], "nx": 4, "ny": 2,
                     "grading_x": 1.0, "grading_y": 1.0, "element": "Q8"},
            "displacement": [{"boundary": "left", "x": 0.0}, {"boundary": "bottom", "y": 0.0}],
            "temperature": [{"boundary": "bottom", "value": 100.0}],
            "traction": [{"boundary": "right", "tx": 1.0}, {"boundary": "top", "pressure": 2.0}],
            "heat_flux": [{"boundary": "left", "q": 0.1}],
            "convection": [{"boundary": "right", "h": 1e-5, "t_inf": 20.0}],
        },
        "base": {
            "material": "steel",
            "mesh": {"type": "rectangle", "x": [0.0, 10.0], "y": [-5.0, 0.0], "nx": 4, "ny": 2},
            "displacement": [{"boundary": "bottom", "x": 0.0, "y": 0.0}],
        },
    },
    "rigid": {
        "upper": {"shape": "plane", "point": [0.0, 10.0], "normal": [0.0, -2.0],
                  "temperature": 0.0},
        "roll": {"shape": "cylinder", "center": [5.0, 30.0], "radius": 20.0},
    },
    "contact": {
        "pairs": [{"body1": "plate", "boundary1": "top", "rigid": "upper"},
                  {"body1": "plate", "boundary1": "bottom", "body2": "base",
                   "boundary2": "top", "tolerance": 1e-6}],
        "friction": {"mu": [0.0, 0.1]},
    },
    "load": {"increments": 3},
    "solver": {"method": "lemke", "max_pivots": 1000, "max_restarts": 5, "warm_start": True,
               "pairing": True, "memory_limit_mb": 512.0, "verify_tol": 1e-8},
    "output": {"profiles": ["base.top"], "fields": False, "figures": True},
}


def good():
    return copy.deepcopy(GOOD)


def err(d, source="scene.toml") -> SceneError:
    with pytest.raises(SceneError) as e:
        Scene.from_dict(d, source)
    assert str(e.value).startswith(f"{source}: ")
    return e.value


def set_(d, path, value):
    cur = d
    for k in path[:-1]:
        cur = cur[k]
    cur[path[-1]] = value
    return d


def delete(d, path):
    cur = d
    for k in path[:-1]:
        cur = cur[k]
    del cur[path[-1]]
    return d


# ---------------------------------------------------------------------------
def test_good_scene_loads():
    s = Scene.from_dict(good())
    assert s.name == "t"
    assert [b.name for b in s.bodies] == ["plate", "base"]
    assert s.body("plate").free_modes == ("ty",)
    assert s.rigid["upper"].normal == (0.0, -1.0)  # normalised
    assert isinstance(s.rigid["roll"], RigidCylinder)
    assert s.rigid["roll"].approximation == "parabolic"
    assert s.contact.friction.mu == (0.0, 0.1)
    assert s.contact.friction.labels == ("0.0", "0.1")
    assert s.body("plate").traction[0].ty == 0.0
    assert s.body("plate").traction[1].pressure == 2.0
    # ramp = true is every load's default (ABAQUS's static step), docs/scene_format.md
    assert s.body("plate").temperature[0].ramp is True
    assert s.body("plate").displacement[0].ramp is True
    assert s.body("plate").convection[0].ramp is True
    assert s.rigid["upper"].temperature_ramp is True
    assert s.solver.options() == {"method": "lemke", "warm_start": True, "pairing": True, "max_pivots": 1000,
                                  "max_restarts": 5, "verify_tol": 1e-8}
    assert s.solver.memory_limit_mb == 512.0  # a Problem constructor argument
    assert s.output.profiles == (("base", "top"),)


def test_defaults():
    d = good()
    for k in ("load", "solver", "output", "rigid"):
        del d[k]
    d["contact"] = {"pairs": [d["contact"]["pairs"][1]]}
    s = Scene.from_dict(d)
    assert s.load.increments == 1
    assert s.solver.options() == {"method": "lemke", "warm_start": True, "pairing": True}
    assert s.contact.friction.mu == (0.0,)
    assert s.output.fields and s.output.figures and s.output.profiles == ()


@pytest.mark.parametrize("name", ["example1", "example1_long", "example2", "hertz"])
def test_package_scenes_load(name):
    s = load_scene(SCENES / f"{name}.toml")
    assert s.name == name
    assert s.load.increments == 10
    m = s.materials["steel"]
    assert (m.E, m.nu, m.k, m.alpha) == (206000.0, 0.3, 0.052, 1.7e-5)


def test_example_numbers():
    e1 = load_scene(SCENES / "example1.toml")
    mesh = e1.body("plate").mesh
    assert (mesh.x, mesh.y, mesh.nx, mesh.ny, mesh.element) == ((0, 10), (0, 10), 8, 7, "Q8")
    assert e1.contact.friction.labels == ("0", "0.1", "0.3")
    assert e1.rigid["upper"].temperature == 0.0 and not e1.rigid["upper"].temperature_ramp
    t = e1.body("plate").temperature[0]
    assert (t.boundary, t.value, t.ramp) == ("bottom", 100.0, True)
    e2 = load_scene(SCENES / "example2.toml")
    b1, b2 = e2.body("body1").mesh, e2.body("body2").mesh
    assert (b1.x, b1.y, b1.nx, b1.ny) == ((0, 10), (0.05, 15.05), 10, 5)
    assert (b2.x, b2.y, b2.nx, b2.ny) == ((0, 15), (-25, 0), 15, 5)
    assert e2.output.profiles == (("body2", "top"),)
    long = load_scene(SCENES / "example1_long.toml")
    assert (long.body("plate").mesh.x, long.body("plate").mesh.nx) == ((0, 100), 80)
    assert long.contact.friction.mu == (0.0,)
    hz = load_scene(SCENES / "hertz.toml")
    assert hz.body("block").free_modes == ("ty",)
    assert hz.rigid["cylinder"].radius == 100.0
    assert hz.body("block").traction[0].pressure == 10.0


# --------------------------------------------------------------- key paths
CASES = [
    # (mutation, expected key path, words in the reason)
    (lambda d: set_(d, ["foo"], 1), "foo", "unknown key"),
    (lambda d: set_(d, ["bodies", "plate", "colour"], "red"), "bodies.plate.colour", "allowed:"),
    (lambda d: set_(d, ["bodies", "plate", "mesh", "nz"], 3), "bodies.plate.mesh.nz", "allowed:"),
    (lambda d: set_(d, ["materials", "steel", "E"], 0.0), "materials.steel.E", "> 0"),
    (lambda d: set_(d, ["materials", "steel", "E"], -1), "materials.steel.E", "> 0"),
    (lambda d: set_(d, ["materials", "steel", "k"], 0), "materials.steel.k", "> 0"),
    (lambda d: set_(d, ["materials", "steel", "nu"], 0.5), "materials.steel.nu", "(-1, 0.5)"),
    (lambda d: set_(d, ["materials", "steel", "nu"], -1.0), "materials.steel.nu", "(-1, 0.5)"),
    (lambda d: set_(d, ["materials", "steel", "nu"], "0.3"), "materials.steel.nu", "number"),
    (lambda d: set_(d, ["materials", "steel", "alpha"], math.inf), "materials.steel.alpha", "finite"),
    (lambda d: set_(d, ["materials", "steel", "E"], math.nan), "materials.steel.E", "finite"),
    (lambda d: set_(d, ["materials", "steel", "E"], True), "materials.steel.E", "number"),
    (lambda d: delete(d, ["materials", "steel", "alpha"]), "materials.steel.alpha", "missing"),
    (lambda d: set_(d, ["bodies", "plate", "material"], "stele"), "bodies.plate.material",
     "unknown material 'stele' (known: steel)"),
    (lambda d: set_(d, ["bodies", "plate", "displacement", 1, "boundary"], "tpo"),
     "bodies.plate.displacement[1].boundary", "unknown boundary 'tpo' (known: bottom, left, right, top)"),
    (lambda d: set_(d, ["bodies", "plate", "displacement", 0], {"boundary": "left"}),
     "bodies.plate.displacement[0]", "x and/or y"),
    (lambda d: set_(d, ["bodies", "plate", "displacement"], {"boundary": "left", "x": 0}),
     "bodies.plate.displacement", "array of tables"),
    (lambda d: set_(d, ["bodies", "plate", "temperature", 0, "boundary"], "middle"),
     "bodies.plate.temperature[0].boundary", "unknown boundary"),
    (lambda d: delete(d, ["bodies", "plate", "temperature", 0, "value"]),
     "bodies.plate.temperature[0].value", "missing"),
    (lambda d: set_(d, ["bodies", "plate", "temperature", 0, "ramp"], 1),
     "bodies.plate.temperature[0].ramp", "true or false"),
    (lambda d: set_(d, ["bodies", "plate", "traction", 1, "tx"], 1.0),
     "bodies.plate.traction[1]", "not both"),
    (lambda d: set_(d, ["bodies", "plate", "traction", 0], {"boundary": "right"}),
     "bodies.plate.traction[0]", "tx and/or ty"),
    (lambda d: set_(d, ["bodies", "plate", "heat_flux", 0, "q"], [1]),
     "bodies.plate.heat_flux[0].q", "number"),
    (lambda d: set_(d, ["bodies", "plate", "convection", 0, "h"], 0.0),
     "bodies.plate.convection[0].h", "> 0"),
    (lambda d: set_(d, ["bodies", "plate", "free_modes"], ["tz"]),
     "bodies.plate.free_modes[0]", "tx, ty, rz"),
    (lambda d: set_(d, ["bodies", "plate", "free_modes"], ["ty", "ty"]),
     "bodies.plate.free_modes[1]", "duplicate"),
    (lambda d: set_(d, ["bodies", "plate", "mesh", "nx"], 0), "bodies.plate.mesh.nx", ">= 1"),
    (lambda d: set_(d, ["bodies", "plate", "mesh", "nx"], 4.0), "bodies.plate.mesh.nx", "integer"),
    (lambda d: set_(d, ["bodies", "plate", "mesh", "x"], [10.0, 0.0]), "bodies.plate.mesh.x",
     "increasing"),
    (lambda d: set_(d, ["bodies", "plate", "mesh", "y"], [0.0]), "bodies.plate.mesh.y", "2 numbers"),
    (lambda d: set_(d, ["bodies", "plate", "mesh", "y"], [0.0, math.inf]), "bodies.plate.mesh.y[1]",
     "finite"),
    (lambda d: set_(d, ["bodies", "plate", "mesh", "grading_x"], -1.1),
     "bodies.plate.mesh.grading_x", "> 0"),
    (lambda d: set_(d, ["bodies", "plate", "mesh", "element"], "Q9"), "bodies.plate.mesh.element",
     "Q8, Q4"),
    (lambda d: set_(d, ["bodies", "plate", "mesh", "type"], "disc"), "bodies.plate.mesh.type",
     "rectangle, file"),
    (lambda d: delete(d, ["bodies", "plate", "mesh"]), "bodies.plate.mesh", "missing"),
    (lambda d: set_(d, ["bodies"], {}), "bodies", "at least one"),
    (lambda d: set_(d, ["bodies", "my plate"], d["bodies"]["plate"]), 'bodies."my plate"', "name"),
    (lambda d: delete(d, ["scene", "name"]), "scene.name", "missing"),
    (lambda d: delete(d, ["scene"]), "scene", "missing"),
    (lambda d: set_(d, ["scene", "name"], 3), "scene.name", "string"),
    (lambda d: set_(d, ["rigid", "upper", "shape"], "cone"), "rigid.upper.shape", "plane, cylinder"),
    (lambda d: set_(d, ["rigid", "upper", "normal"], [0.0, 0.0]), "rigid.upper.normal", "non-zero"),
    (lambda d: set_(d, ["rigid", "upper", "radius"], 1.0), "rigid.upper.radius", "allowed:"),
    (lambda d: set_(d, ["rigid", "roll", "radius"], 0.0), "rigid.roll.radius", "> 0"),
    (lambda d: set_(d, ["rigid", "roll", "approximation"], "cubic"), "rigid.roll.approximation",
     "parabolic, exact"),
    (lambda d: set_(d, ["rigid", "roll", "temperature_ramp"], "yes"), "rigid.roll.temperature_ramp",
     "true or false"),
    (lambda d: set_(d, ["contact", "pairs", 0, "rigid"], "lower"), "contact.pairs[0].rigid",
     "unknown rigid body 'lower' (known: roll, upper)"),
    (lambda d: set_(d, ["contact", "pairs", 0, "body1"], "plat"), "contact.pairs[0].body1",
     "unknown body 'plat' (known: base, plate)"),
    (lambda d: set_(d, ["contact", "pairs", 1, "boundary2"], "tpo"), "contact.pairs[1].boundary2",
     "unknown boundary 'tpo'"),
    (lambda d: set_(d, ["contact", "pairs", 1, "body2"], "plate"), "contact.pairs[1].body2",
     "differ"),
    (lambda d: delete(d, ["contact", "pairs", 1, "boundary2"]), "contact.pairs[1].boundary2",
     "missing"),
    (lambda d: set_(d, ["contact", "pairs", 0, "body2"], "base"), "contact.pairs[0]", "not both"),
    (lambda d: delete(d, ["contact", "pairs", 0, "rigid"]), "contact.pairs[0]", "give rigid"),
    (lambda d: set_(d, ["contact", "pairs", 0, "normal"], [0.0, 1.0]), "contact.pairs[0].normal",
     "not allowed"),
    (lambda d: set_(d, ["contact", "pairs", 1, "tolerance"], 0.0), "contact.pairs[1].tolerance",
     "> 0"),
    (lambda d: set_(d, ["contact", "pairs", 1, "gap"], math.nan), "contact.pairs[1].gap", "finite"),
    (lambda d: set_(d, ["contact", "friction", "mu"], -0.1), "contact.friction.mu", ">= 0"),
    (lambda d: set_(d, ["contact", "friction", "mu"], [0.0, -0.1]), "contact.friction.mu[1]", ">= 0"),
    (lambda d: set_(d, ["contact", "friction", "mu"], []), "contact.friction.mu", "at least one"),
    (lambda d: set_(d, ["contact", "friction", "mu"], [0.1, 0.1]), "contact.friction.mu[1]",
     "duplicate"),
    (lambda d: set_(d, ["contact", "friction", "nu"], 0.1), "contact.friction.nu", "allowed: mu"),
    (lambda d: set_(d, ["load", "increments"], 0), "load.increments", ">= 1"),
    (lambda d: set_(d, ["load", "increments"], -3), "load.increments", ">= 1"),
    (lambda d: set_(d, ["load", "increments"], 2.5), "load.increments", "integer"),
    (lambda d: set_(d, ["solver", "method"], "pgs"), "solver.method", "lemke"),
    (lambda d: set_(d, ["solver", "max_pivots"], 0), "solver.max_pivots", ">= 1"),
    (lambda d: set_(d, ["solver", "max_restarts"], -1), "solver.max_restarts", ">= 0"),
    (lambda d: set_(d, ["solver", "memory_limit_mb"], 0), "solver.memory_limit_mb", "> 0"),
    (lambda d: set_(d, ["solver", "verify_tol"], -1e-9), "solver.verify_tol", "> 0"),
    (lambda d: set_(d, ["solver", "warm_start"], "true"), "solver.warm_start", "true or false"),
    (lambda d: set_(d, ["output", "profiles"], ["base"]), "output.profiles[0]", "body.boundary"),
    (lambda d: set_(d, ["output", "profiles"], ["bass.top"]), "output.profiles[0]", "unknown body"),
    (lambda d: set_(d, ["output", "profiles"], ["base.tpo"]), "output.profiles[0]",
     "unknown boundary"),
    (lambda d: set_(d, ["output", "figures"], 1), "output.figures", "true or false"),
    (lambda d: set_(d, ["output"], []), "output", "table"),
]


@pytest.mark.parametrize("mutate,path,words", CASES, ids=[c[1] for c in CASES])
def test_validation_errors(mutate, path, words):
    e = err(mutate(good()))
    assert str(e).startswith(f"scene.toml: {path}: "), str(e)
    assert e.key == path
    assert words in e.reason, str(e)
    assert isinstance(e, ThermocontactError) and isinstance(e, ValueError)


def test_not_a_table():
    e = err([1, 2])
    assert e.key == "<root>"


def test_message_of_brief_example(tmp_path):
    d = good()
    d["bodies"]["plate"]["displacement"][1]["boundary"] = "tpo"
    del d["contact"], d["output"]
    text = _to_toml(d)
    f = tmp_path / "example1.toml"
    f.write_text(text)
    with pytest.raises(SceneError) as e:
        load_scene(f)
    assert str(e.value) == (f"{f}: bodies.plate.displacement[1].boundary: unknown boundary 'tpo' "
                            "(known: bottom, left, right, top)")


def test_toml_syntax_error(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[scene\nname = 1\n")
    with pytest.raises(SceneError) as e:
        load_scene(f)
    assert str(e.value).startswith(f"{f}: <toml>: invalid TOML")


def test_not_utf8(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_bytes(b"\xff\xfe[scene]")
    with pytest.raises(SceneError, match="not UTF-8"):
        load_scene(f)


def test_missing_file_is_oserror(tmp_path):
    with pytest.raises(OSError):
        load_scene(tmp_path / "nope.toml")


def test_scene_error_pickles():
    import pickle

    e = SceneError("a.toml", "load.increments", "must be >= 1, got 0")
    e2 = pickle.loads(pickle.dumps(e))
    assert str(e2) == str(e) and e2.key == e.key


# ------------------------------------------------------------- mu labels
def _to_toml(d, prefix=""):
    """Tiny TOML writer for the test dicts (tables, arrays of tables, scalars, arrays)."""
    def val(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return '"' + v + '"'
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {val(x)}" for k, x in v.items()) + " }"
        return repr(v)

    out, subs = [], []
    for k, v in d.items():
        if isinstance(v, dict) and k != "mesh":
            subs.append((k, v))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            subs.append((k, v))
        else:
            out.append(f"{k} = {val(v)}")
    text = "\n".join(out) + "\n"
    for k, v in subs:
        name = f"{prefix}{k}"
        if isinstance(v, list):
            for x in v:
                text += f"\n[[{name}]]\n" + _to_toml(x, name + ".")
        else:
            text += f"\n[{name}]\n" + _to_toml(v, name + ".")
    return text


@pytest.mark.parametrize("mu_text,labels", [
    ("mu = 0", ("0",)),
    ("mu = 0.0", ("0.0",)),
    ("mu = [0, 0.10, 3e-1]  # comment", ("0", "0.10", "3e-1")),
    ("mu = [\n  0.05,   # low\n  0.5,\n]", ("0.05", "0.5")),
])
def test_mu_literal_labels(tmp_path, mu_text, labels):
    d = good()
    del d["contact"]["friction"]
    f = tmp_path / "s.toml"
    f.write_text(_to_toml(d) + "\n[contact.friction]\n" + mu_text + "\n")
    assert load_scene(f).contact.friction.labels == labels


def test_mu_dotted_key_label(tmp_path):
    d = good()
    del d["contact"]["friction"]
    text = _to_toml(d)
    text = text.replace("[contact]\n", "[contact]\nfriction.mu = [0.10, 1]\n")
    f = tmp_path / "s.toml"
    f.write_text(text)
    s = load_scene(f)
    assert s.contact.friction.mu == (0.1, 1.0)
    assert s.contact.friction.labels == ("0.10", "1")


def test_with_mu_and_values():
    s = Scene.from_dict(good())
    assert s.with_mu("0.30").contact.friction.labels == ("0.30",)
    assert s.with_mu([0, 0.2]).contact.friction.labels == ("0", "0.2")
    assert s.with_mu(0.0).contact.friction.labels == ("0.0",)
    s2 = s.with_values({"load.increments": 20, "contact.friction.mu": 0.3,
                        "bodies.plate.displacement[0].x": 0.01})
    assert s2.load.increments == 20
    assert s2.contact.friction.mu == (0.3,)
    assert s2.body("plate").displacement[0].x == 0.01
    assert s.load.increments == 3  # the original is untouched
    e = pytest.raises(SceneError, s.with_values, {"load.increments": 0}).value
    assert e.key == "load.increments"
    e = pytest.raises(SceneError, s.with_mu, "abc").value
    assert e.key == "contact.friction.mu"
    e = pytest.raises(SceneError, s.with_values, {"bodies.plate.displacement[7].x": 0}).value
    assert e.key == "bodies.plate.displacement[7].x"


def test_with_values_keeps_literal_labels():
    s = load_scene(SCENES / "example1.toml")
    assert s.with_values({"load.increments": 2}).contact.friction.labels == ("0", "0.1", "0.3")


# ------------------------------------------------------------- mesh files
def _q8_unit(tmp_path, name="block.msh", extra_cells=(), phys_names=("bottom", "top")):
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0, 0], [1, .5, 0],
                    [.5, 1, 0], [0, .5, 0], [5, 5, 0]], float)  # last: unused geometry point
    cells = [("quad8", np.array([[0, 1, 2, 3, 4, 5, 6, 7]])),
             ("line3", np.array([[0, 1, 4], [2, 3, 6]]))] + list(extra_cells)
    phys = [np.array([3]), np.array([1, 2])] + [np.array([9] * len(c[1])) for c in extra_cells]
    field = {phys_names[0]: np.array([1, 1]), phys_names[1]: np.array([2, 1]),
             "body": np.array([3, 2])}
    m = meshio.Mesh(pts, cells, cell_data={"gmsh:physical": phys, "gmsh:geometrical": phys},
                    field_data=field)
    f = tmp_path / name
    meshio.write(f, m, file_format="gmsh22", binary=False)
    return f


def _file_scene(boundary="bottom"):
    return {"scene": {"name": "f"},
            "materials": {"m": {"E": 1.0, "nu": 0.0, "k": 1.0, "alpha": 0.0}},
            "bodies": {"b": {"material": "m", "mesh": {"type": "file", "path": "block.msh"},
                             "displacement": [{"boundary": boundary, "y": 0.0}]}}}


def test_mesh_file(tmp_path):
    _q8_unit(tmp_path)
    s = Scene.from_dict(_file_scene(), str(tmp_path / "s.toml"))
    mesh = s.body("b").mesh
    assert isinstance(mesh, FileMesh) and mesh.element == "Q8"
    assert mesh.boundary_names == ("bottom", "top")
    assert mesh.data.coords.shape == (8, 2)  # unused point dropped
    np.testing.assert_array_equal(mesh.data.boundaries["bottom"], [[0, 4, 1]])  # [start, mid, end]


def test_mesh_file_relative_to_scene(tmp_path):
    (tmp_path / "sub").mkdir()
    _q8_unit(tmp_path / "sub")
    f = tmp_path / "sub" / "s.toml"
    f.write_text(_to_toml(_file_scene()))
    assert isinstance(load_scene(f).body("b").mesh, FileMesh)


def test_mesh_file_unknown_boundary(tmp_path):
    _q8_unit(tmp_path)
    e = err(_file_scene("left"), str(tmp_path / "s.toml"))
    assert e.key == "bodies.b.displacement[0].boundary"
    assert "unknown boundary 'left' (known: bottom, top)" in e.reason


def test_mesh_file_bad_cell_type(tmp_path):
    _q8_unit(tmp_path, extra_cells=[("triangle", np.array([[0, 1, 8]]))])
    e = err(_file_scene(), str(tmp_path / "s.toml"))
    assert e.key == "bodies.b.mesh.path" and "'triangle'" in e.reason


def test_mesh_file_missing(tmp_path):
    e = err(_file_scene(), str(tmp_path / "s.toml"))
    assert e.key == "bodies.b.mesh.path" and "cannot read" in e.reason


def test_mesh_file_q4(tmp_path):
    pts = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    m = meshio.Mesh(pts, [("quad", np.array([[0, 1, 2, 3]])), ("line", np.array([[0, 1]]))],
                    cell_data={"gmsh:physical": [np.array([3]), np.array([1])],
                               "gmsh:geometrical": [np.array([3]), np.array([1])]},
                    field_data={"bottom": np.array([1, 1])})
    meshio.write(tmp_path / "block.msh", m, file_format="gmsh22", binary=False)
    s = Scene.from_dict(_file_scene(), str(tmp_path / "s.toml"))
    assert s.body("b").mesh.element == "Q4"
    np.testing.assert_array_equal(s.body("b").mesh.data.boundaries["bottom"], [[0, 1]])


# ------------------------------------------------------------- hypothesis
def _leaf_paths(d, prefix=()):
    out = []
    items = d.items() if isinstance(d, dict) else enumerate(d)
    for k, v in items:
        p = prefix + (k,)
        out.append(p)
        if isinstance(v, (dict, list)):
            out += _leaf_paths(v, p)
    return out


PATHS = _leaf_paths(GOOD)
scalars = (st.none() | st.booleans() | st.integers(-10**30, 10**30)
           | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=8))
values = st.recursive(scalars, lambda c: st.lists(c, max_size=3)
                      | st.dictionaries(st.text(max_size=6), c, max_size=3), max_leaves=6)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(PATHS), values, st.booleans()), min_size=1, max_size=3))
def test_random_mutations_give_scene_error(edits):
    d = good()
    for path, value, remove in edits:
        cur = d
        try:
            for k in path[:-1]:
                cur = cur[k]
            if remove:
                del cur[path[-1]]
            else:
                cur[path[-1]] = value
        except (KeyError, IndexError, TypeError):
            continue  # an earlier edit removed or replaced the parent
    try:
        Scene.from_dict(d, "h.toml")
    except SceneError as e:
        assert str(e).startswith("h.toml: ")


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=200))
def test_random_toml_text_gives_scene_error(tmp_path_factory, text):
    f = tmp_path_factory.mktemp("h") / "h.toml"
    f.write_bytes(text.encode("utf-8", errors="replace"))  # lone surrogates -> '?'
    try:
        load_scene(f)
    except SceneError as e:
        assert str(e).startswith(f"{f}: ")


@settings(max_examples=200, deadline=None)
@given(st.sampled_from(PATHS), st.sampled_from(["nan", "inf", "-inf", "0", "-1", "1e400", "\"x\"",
                                                 "[]", "{}", "true", "[1, \"a\"]", "0.5"]))
def test_random_toml_values_give_scene_error(tmp_path_factory, path, literal):
    """Replace one value in the TOML text of the good scene by a literal."""
    d = good()
    cur = d
    for k in path[:-1]:
        cur = cur[k]
    marker = "__REPLACE__"
    cur[path[-1]] = marker
    text = _to_toml(d).replace(f'"{marker}"', literal)
    f = tmp_path_factory.mktemp("v") / "v.toml"
    f.write_text(text)
    try:
        tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        with pytest.raises(SceneError):
            load_scene(f)
        return
    try:
        load_scene(f)
    except SceneError as e:
        assert str(e).startswith(f"{f}: ")


def test_solver_options_go_through_the_core_validator():
    """The scene loader and the bindings share one validator of solver options
    (the core's SolveOptions::validate): its verdict lands on the key."""
    import copy

    from thermocontact import Scene, SceneError, _core

    d = {"scene": {"name": "s"}, "materials": {"m": {"E": 1e5, "nu": 0.3, "k": 0.05, "alpha": 1e-5}},
         "bodies": {"b": {"material": "m", "mesh": {"type": "rectangle", "x": [0, 1], "y": [0, 1],
                                                   "nx": 1, "ny": 1}}},
         "solver": {"method": "penalty", "penalty_factor": 1e300}}
    Scene.from_dict(d)
    _core.check_options({"penalty_factor": 1e300})
    with pytest.raises(_core.InputError, match="'kn'"):
        _core.check_options({"kn": 0.0})
    bad = copy.deepcopy(d)
    bad["solver"]["max_iterations"] = 0
    with pytest.raises(SceneError, match=r"solver\.max_iterations"):
        Scene.from_dict(bad)
