"""Input files (the reliability issue, item 6): what is not a regular file,
binary garbage, deep nesting, unreadable meshes, truncated or corrupt results;
each is a one-line error naming the file (exit 2), never a hang, a traceback or
a SystemExit. And allocations sized before they are made.

A FIFO that a buggy reader opened would block it until a writer comes: every
FIFO here gets a writer after :data:`UNBLOCK_S` seconds, so such a bug fails
the test instead of hanging it.
"""

from __future__ import annotations

import copy
import json
import os
import subprocess
import sys
import threading
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

import thermocontact
from conftest import SCENES
from test_bad_input import BOTTOM3, Q8, _file_scene, _write_msh, block
from thermocontact import (MemoryLimitError, ResultsError, Results, Scene, SceneError,
                           load_scene, run_scene)
from thermocontact import _core as c
from thermocontact.cli import main
from thermocontact.scene_model import MAX_NESTING

SCENE = SCENES / "example1.toml"
PKG = str(Path(thermocontact.__file__).resolve().parents[1])
ENV = dict(os.environ, PYTHONPATH=PKG, RUST_BACKTRACE="0")
UNBLOCK_S = 20.0


def run_cli(capsys, *argv):
    code = main([str(a) for a in argv])
    o = capsys.readouterr()
    return code, o.out, o.err


def one_line_error(capsys, *argv, names: Path | str) -> str:
    code, _, err = run_cli(capsys, *argv)
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("error: "), err
    assert str(names) in err, err
    return err


def fifo(path: Path) -> Path:
    os.mkfifo(path)

    def unblock():  # a reader that wrongly opened the FIFO gets EOF instead of hanging
        time.sleep(UNBLOCK_S)
        try:
            fd = os.open(path, os.O_WRONLY | os.O_NONBLOCK)
            os.close(fd)
        except OSError:
            pass

    threading.Thread(target=unblock, daemon=True).start()
    return path


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    assert time.perf_counter() - t0 < UNBLOCK_S / 2, "it blocked"
    return out


needs_fifo = pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs")


# ------------------------------------------------------------ not regular files
@needs_fifo
def test_a_fifo_as_the_scene_file(tmp_path, capsys):
    f = fifo(tmp_path / "scene.toml")
    with pytest.raises(SceneError) as e:
        timed(lambda: load_scene(f))
    assert str(e.value) == f"{f}: <file>: not a regular file: it is a FIFO (named pipe)"
    timed(lambda: one_line_error(capsys, "check", f, names=f))
    timed(lambda: one_line_error(capsys, "run", f, names=f))


@pytest.mark.parametrize("dev", ["/dev/zero", "/dev/null", "/dev/urandom"])
def test_a_device_as_the_scene_file(capsys, dev):
    if not os.path.exists(dev):
        pytest.skip(f"no {dev}")
    with pytest.raises(SceneError, match="not a regular file: it is a character device"):
        timed(lambda: load_scene(dev))
    timed(lambda: one_line_error(capsys, "run", dev, names=dev))


def test_a_folder_as_the_scene_file(tmp_path):
    with pytest.raises(SceneError, match="not a regular file: it is a folder"):
        load_scene(tmp_path)


def test_a_symbolic_link_to_a_scene_is_read(tmp_path):
    (tmp_path / "s.toml").symlink_to(SCENE)
    assert load_scene(tmp_path / "s.toml").name == "example1"


@needs_fifo
def test_a_fifo_as_the_mesh_file(tmp_path, capsys):
    fifo(tmp_path / "m.msh")
    with pytest.raises(SceneError) as e:
        timed(lambda: Scene.from_dict(_file_scene(), str(tmp_path / "s.toml")))
    assert e.value.key == "bodies.b.mesh.path"
    assert e.value.reason == (f"cannot read mesh file '{tmp_path / 'm.msh'}': not a regular "
                              "file: it is a FIFO (named pipe)")
    f = tmp_path / "s.toml"
    f.write_text(_toml(_file_scene()))
    timed(lambda: one_line_error(capsys, "check", f, names=tmp_path / "m.msh"))


def test_a_device_as_the_mesh_file(tmp_path):
    if not os.path.exists("/dev/zero"):
        pytest.skip("no /dev/zero")
    d = _file_scene()
    d["bodies"]["b"]["mesh"]["path"] = "/dev/zero"
    with pytest.raises(SceneError, match="'/dev/zero': not a regular file: it is a character"):
        timed(lambda: Scene.from_dict(d, str(tmp_path / "s.toml")))


def test_a_folder_as_the_mesh_file(tmp_path):
    (tmp_path / "m.msh").mkdir()
    with pytest.raises(SceneError, match="m.msh': not a regular file: it is a folder"):
        Scene.from_dict(_file_scene(), str(tmp_path / "s.toml"))


@needs_fifo
def test_a_fifo_as_the_sweep_file_or_its_scene(tmp_path):
    from thermocontact.sweep import load_sweep

    f = fifo(tmp_path / "sweep.toml")
    with pytest.raises(SceneError, match="not a regular file: it is a FIFO"):
        timed(lambda: load_sweep(f))
    fifo(tmp_path / "scene.toml")
    g = tmp_path / "s2.toml"
    g.write_text('[sweep]\nscene = "scene.toml"\n[axes]\n"contact.friction.mu" = [0, 0.1]\n')
    with pytest.raises(SceneError) as e:
        timed(lambda: load_sweep(g))
    assert e.value.key == "sweep.scene"
    assert e.value.reason == f"{tmp_path / 'scene.toml'}: not a regular file: it is a FIFO (named pipe)"


@needs_fifo
def test_a_fifo_as_saved_results(tmp_path, capsys):
    out = tmp_path / "out"
    run_scene(SCENE, mu="0.1", out=out, progress=False, figures=False, fields=False)
    case = out / "mu_0.1"
    for name in ("results.json", "results.npz", "summary.json"):
        saved = (case / name).read_bytes()
        (case / name).unlink()
        fifo(case / name)
        verb = ("show", case) if name == "summary.json" else ("plot", out)
        err = timed(lambda: one_line_error(capsys, *verb, names=case / name))
        assert "not a regular file: it is a FIFO" in err
        (case / name).unlink()
        (case / name).write_bytes(saved)
    assert run_cli(capsys, "plot", out)[0] == 0


# ------------------------------------------------------------- binary garbage
GARBAGE = {
    "random": bytes(np.random.default_rng(1).integers(0, 256, 4096, dtype=np.uint8)),
    "png": b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR" + bytes(64),
    "nul": b"[scene]\nname = \"x\0y\"\n",
    "utf16": "[scene]\nname = \"x\"\n".encode("utf-16"),
    "zip": b"PK\x03\x04" + bytes(100),
    "latin1": "[scene]\nname = \"caf\xe9\"\n".encode("latin-1"),
}


@pytest.mark.parametrize("kind", list(GARBAGE))
def test_binary_garbage_as_the_scene(tmp_path, capsys, kind):
    f = tmp_path / "scene.toml"
    f.write_bytes(GARBAGE[kind])
    with pytest.raises(SceneError) as e:
        load_scene(f)
    assert e.value.key == "<toml>" and e.value.file == str(f)
    assert e.value.reason.startswith(("not UTF-8 text", "invalid TOML"))
    one_line_error(capsys, "check", f, names=f)


@pytest.mark.parametrize("kind", ["random", "png", "zip"])
@pytest.mark.parametrize("ext", ["msh", "vtk", "vtu", "xdmf", "med", "inp", "obj", "xyz", ""])
def test_binary_garbage_as_the_mesh_file(tmp_path, kind, ext):
    """meshio raises many types and sys.exit()s on files none of its readers
    takes: every one is a SceneError naming the mesh file, nothing is printed."""
    name = f"m.{ext}" if ext else "m"
    (tmp_path / name).write_bytes(GARBAGE[kind])
    d = _file_scene()
    d["bodies"]["b"]["mesh"]["path"] = name
    with pytest.raises(SceneError) as e:
        Scene.from_dict(d, str(tmp_path / "s.toml"))
    assert e.value.key == "bodies.b.mesh.path"
    # unreadable, or read as nothing usable
    assert e.value.reason.startswith((f"cannot read mesh file '{tmp_path / name}': ",
                                      f"mesh file '{tmp_path / name}' has no"))


def test_meshio_exit_does_not_escape_the_command(tmp_path):
    """In a fresh process: exit 2 with one 'error:' line (SystemExit would be
    exit 1 with meshio's own message)."""
    (tmp_path / "m.msh").write_text("not a mesh\n")
    f = tmp_path / "s.toml"
    f.write_text(_toml(_file_scene()))
    p = subprocess.run([sys.executable, "-m", "thermocontact", "check", str(f)], env=ENV,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and p.stdout == "", (p.stdout, p.stderr)
    assert p.stderr.count("\n") == 1 and p.stderr.startswith(f"error: {f}: bodies.b.mesh.path: "
                                                             "cannot read mesh file")


def test_a_scene_file_above_the_size_limit(tmp_path, monkeypatch):
    import thermocontact.validation as val

    monkeypatch.setattr(val, "MAX_TOML_BYTES", 100)
    f = tmp_path / "s.toml"
    f.write_text("# " + "x" * 200 + "\n")
    with pytest.raises(SceneError, match=r"<file>: too large: 203 bytes, above the limit of 100"):
        load_scene(f)


# ------------------------------------------------------------- deep nesting
@pytest.mark.parametrize("text", [
    "a = " + "[" * 5000 + "]" * 5000,
    "a = " + "{b = " * 5000 + "1" + "}" * 5000,
    "[scene]\nname = 'x'\nx = " + "[" * 600 + "1" + "]" * 600,
], ids=["arrays", "inline-tables", "600"])
def test_a_5000_deep_toml_is_a_scene_error(tmp_path, capsys, text):
    f = tmp_path / "deep.toml"
    f.write_text(text)
    with pytest.raises(SceneError) as e:
        load_scene(f)
    assert e.value.key == "<toml>"
    assert e.value.reason == f"arrays or tables nested too deeply (more than {MAX_NESTING} levels)"
    one_line_error(capsys, "check", f, names=f)


def test_nesting_below_the_parsers_limit_names_the_key(tmp_path):
    f = tmp_path / "deep.toml"
    f.write_text(SCENE.read_text().replace("alpha = 1.7e-5", "alpha = " + "[" * 40 + "]" * 40))
    with pytest.raises(SceneError) as e:
        load_scene(f)
    assert e.value.key == "materials.steel.alpha" + "[0]" * (MAX_NESTING - 2)
    assert "nested too deeply" in e.value.reason


def test_a_deep_dict_from_code_is_a_scene_error():
    d = block()
    x: list = []
    d["materials"]["steel"]["alpha"] = x
    for _ in range(100_000):  # far beyond Python's recursion limit
        y: list = []
        x.append(y)
        x = y
    with pytest.raises(SceneError, match="nested too deeply"):
        Scene.from_dict(d, "deep.toml")


def test_a_deep_sweep_file_is_a_scene_error(tmp_path):
    from thermocontact.sweep import load_sweep

    f = tmp_path / "sweep.toml"
    f.write_text('[sweep]\nscene = "x.toml"\n[axes]\n"load.increments" = '
                 + "[" * 5000 + "]" * 5000 + "\n")
    with pytest.raises(SceneError, match="nested too deeply"):
        load_sweep(f)


# ---------------------------------------------------- truncated or corrupt results
@pytest.fixture
def saved(tmp_path):
    out = tmp_path / "out"
    run_scene(SCENE, mu=["0", "0.1"], out=out, progress=False, figures=False, fields=False)
    return out


def _truncate(p: Path, frac: float = 0.5) -> None:
    b = p.read_bytes()
    p.write_bytes(b[:int(len(b) * frac)])


@pytest.mark.parametrize("damage", [
    "npz-half", "npz-tail", "npz-empty", "npz-garbage", "npz-missing", "npz-member",
    "json-half", "json-empty", "json-list", "json-format", "json-keys", "json-missing",
    "json-binary", "mismatch",
])
def test_plot_with_truncated_or_corrupt_results(saved, capsys, damage):
    case = saved / "mu_0.1"
    npz, js = case / "results.npz", case / "results.json"
    which, how = damage.split("-", 1) if damage != "mismatch" else ("npz", "mismatch")
    target = npz if which == "npz" else js
    if how == "half":
        _truncate(target)
    elif how == "tail":
        _truncate(target, 0.97)
    elif how == "empty":
        target.write_bytes(b"")
    elif how == "garbage":
        target.write_bytes(GARBAGE["random"])
    elif how == "missing":
        target.unlink()
    elif how == "member":  # a zip whose arrays are not the results'
        with zipfile.ZipFile(npz, "w") as z:
            z.writestr("x.npy", b"not an array")
    elif how == "list":
        js.write_text("[1, 2]")
    elif how == "format":
        js.write_text('{"format": "something else"}')
    elif how == "keys":
        meta = json.loads(js.read_text())
        del meta["bodies"]
        js.write_text(json.dumps(meta))
    elif how == "binary":
        js.write_bytes(GARBAGE["png"])
    elif how == "mismatch":  # the arrays of another run (other increments)
        other = saved.parent / "other"
        f = saved.parent / "s.toml"
        f.write_text(SCENE.read_text().replace("increments = 10", "increments = 4"))
        run_scene(f, mu="0.1", out=other, progress=False, figures=False, fields=False)
        npz.write_bytes((other / "mu_0.1" / "results.npz").read_bytes())
    with pytest.raises(ResultsError) as e:
        Results.load(case / "results")
    assert e.value.path == str(target)
    err = one_line_error(capsys, "plot", saved, names=target)
    assert "internal error" not in err
    err = one_line_error(capsys, "show", saved, "--increments", names=target)


@pytest.mark.parametrize("damage", ["half", "empty", "list", "types"])
def test_show_with_a_corrupt_summary(saved, capsys, damage):
    s = saved / "mu_0.1" / "summary.json"
    if damage == "half":
        _truncate(s)
    elif damage == "empty":
        s.write_text("")
    elif damage == "list":
        s.write_text("[]")
    else:
        d = json.loads(s.read_text())
        d["pivots"] = "many"
        s.write_text(json.dumps(d))
    one_line_error(capsys, "show", saved, names=s)
    one_line_error(capsys, "show", saved / "mu_0.1", names=s)


@pytest.mark.parametrize("damage", ["half", "format", "rows"])
def test_show_and_plot_with_a_corrupt_sweep_json(tmp_path, capsys, damage):
    f = tmp_path / "sweep.json"
    if damage == "half":
        f.write_text('{"format": "thermocontact-sweep", "rows": [')
    elif damage == "format":
        f.write_text('{"format": "other"}')
    else:
        f.write_text(json.dumps({"format": "thermocontact-sweep", "rows": [1, 2], "columns": [],
                                 "sweep": {"keys": []}}))
    one_line_error(capsys, "show", tmp_path, names=f)
    one_line_error(capsys, "plot", tmp_path, names=f)


# --------------------------------------------------------- sized before made
def test_mesh_rectangle_of_a_trillion_elements_is_refused_before_allocating():
    t0 = time.perf_counter()
    with pytest.raises(MemoryLimitError, match=r"Mesh.rectangle: 1000000 x 1000000 Q8 elements "
                                               r"need about .* above the memory limit of 2048 MB"):
        c.Mesh.rectangle(0, 1, 0, 1, 10**6, 10**6)
    with pytest.raises(MemoryLimitError, match="Q4 elements"):
        c.Mesh.rectangle(0, 1, 0, 1, 10**6, 10**6, element="Q4")
    assert time.perf_counter() - t0 < 1.0


@pytest.mark.parametrize("element", ["Q8", "Q4"])
def test_a_ten_million_element_scene_is_refused_before_allocating(capsys, tmp_path, element):
    d = block()
    d["bodies"]["plate"]["mesh"].update(nx=10_000, ny=1_000, element=element)
    t0 = time.perf_counter()
    with pytest.raises(MemoryLimitError) as e:
        run_scene(Scene.from_dict(d, "big.toml"), progress=False)
    assert time.perf_counter() - t0 < 2.0
    assert str(e.value).startswith(f"big.toml: bodies.plate.mesh: assembling 10000000 {element} "
                                   "elements needs at least ")
    f = tmp_path / "big.toml"
    f.write_text(_toml(d))
    one_line_error(capsys, "check", f, names=f)


def test_the_scenes_memory_limit_reaches_the_mesh():
    """The scene's memory_limit_mb bounds its rectangle meshes too, not the
    core's default of 2048 MB."""
    from thermocontact.build import make_mesh

    d = block()
    d["bodies"]["plate"]["mesh"].update(nx=10_000, ny=1_000, element="Q4")
    spec = Scene.from_dict(d, "big.toml").bodies[0].mesh
    with pytest.raises(MemoryLimitError, match="above the memory limit of 2500 MB"):
        make_mesh(spec, 2500.0)
    with pytest.raises(MemoryLimitError, match="above the memory limit of 2048 MB"):
        make_mesh(spec)


def _toml(d) -> str:
    from test_scene import _to_toml

    return _to_toml(copy.deepcopy(d))
