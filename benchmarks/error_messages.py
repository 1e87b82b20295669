"""Trigger every exception class of thermocontact once and print its message.

    python benchmarks/error_messages.py            # markdown list, for docs/errors.md

Each example is a real call (nothing is formatted by hand), so the messages in
docs/errors.md are what a user sees. An example that no longer raises the
expected class is printed as ``UNEXPECTED``.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

import thermocontact as tc
from thermocontact import _core as c
from thermocontact.build import build_problem
from thermocontact import catalogue
from thermocontact.catalogue import pressed_block

STEEL = dict(E=206e3, nu=0.3, k=0.052, alpha=1.7e-5)


def plate(nx=8, ny=7, name="plate"):
    b = c.Body(name, c.Mesh.rectangle(0, 10, 0, 10, nx, ny), c.Material(**STEEL))
    b.fix("left", "x")
    b.fix("bottom", "y")
    return b


def on_rigid(b, gap=0.0, temperature=0.0):
    pb = c.Problem([b])
    top = b.mesh.boundary_nodes("top")
    pb.add_pairs(0, top, None, None, np.tile([0.0, 1.0], (len(top), 1)), np.full(len(top), gap),
                 rigid_temperature=temperature)
    return pb


block_scene = pressed_block


def scene_error():
    d = block_scene()
    d["bodies"]["plate"]["displacement"][0]["boundary"] = "tpo"
    tc.Scene.from_dict(d, "block.toml")


def output_error():
    with tempfile.TemporaryDirectory() as t:
        f = Path(t) / "notes.txt"
        f.write_text("")
        try:
            tc.run_scene(tc.Scene.from_dict(block_scene(), "block.toml"), out=f / "results",
                         progress=False)
        except tc.OutputError as e:
            raise tc.OutputError(str(e.folder).replace(t, "/tmp/x"),
                                 e.reason.replace(t, "/tmp/x")) from None


def output_busy():
    """A second run into a folder that a run (here another thread) is writing into."""
    import threading

    from thermocontact.files import output_lock

    with tempfile.TemporaryDirectory() as t:
        out = Path(t) / "results"
        locked, done = threading.Event(), threading.Event()

        def hold():
            with output_lock(out):
                locked.set()
                done.wait()

        th = threading.Thread(target=hold)
        th.start()
        locked.wait()
        try:
            tc.run_scene(tc.Scene.from_dict(block_scene(), "block.toml"), out=out, progress=False)
        except tc.OutputBusyError as e:
            raise tc.OutputBusyError(e.folder.replace(t, "/tmp/x"), e.reason, e.pid) from None
        finally:
            done.set()
            th.join()


def results_error():
    """`thermocontact plot` on a case folder whose results.npz was cut short."""
    from thermocontact.plots import plot_dir

    with tempfile.TemporaryDirectory() as t:
        out = Path(t) / "results"
        tc.run_scene(tc.Scene.from_dict(block_scene(), "block.toml"), out=out, progress=False,
                     figures=False, fields=False)
        npz = next(out.glob("mu_*/results.npz"))
        npz.write_bytes(npz.read_bytes()[:100])
        try:
            plot_dir(out)
        except tc.ResultsError as e:
            raise tc.ResultsError(e.path.replace(t, "/tmp/x"), e.reason) from None


def slider(mu):
    m = c.Mesh.rectangle(0, 4, 0, 2, 4, 2)
    b = c.Body("slider", m, c.Material(**STEEL))
    b.free_modes(["tx", "ty", "rz"])
    b.traction("top", 3.0, -10.0)
    pb = c.Problem([b])
    bot = m.boundary_nodes("bottom")
    pb.add_pairs(0, bot, None, None, np.tile([0.0, -1.0], (len(bot), 1)), np.zeros(len(bot)))
    return pb.solve(mu, 2)


def ray():
    b = plate()
    b.fix("top", "y")
    on_rigid(b, gap=-0.01, temperature=None).solve(0.0, 1)


def heated():
    b = plate()
    b.temperature("bottom", 100.0)
    return on_rigid(b)


def disconnected():
    xy = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [5, 0], [6, 0], [6, 1], [5, 1.0]])
    m = c.Mesh(xy, np.array([[0, 1, 2, 3], [4, 5, 6, 7]]),
               {"left": np.array([[3, 0]]), "bottom": np.array([[0, 1]])})
    b = c.Body("two parts", m, c.Material(**STEEL))
    b.fix("left", "x")
    b.fix("bottom", "y")
    b.solve()


def cycling():
    """The first soak seed (benchmarks/soak.py) that ends in a CyclingError."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from soak import make_scene

    for seed in range(200):
        d, meta = make_scene(seed)
        if not meta["thermal"]:
            continue
        try:
            tc.run_scene(tc.Scene.from_dict(d, f"soak-{seed}.toml"), progress=False)
        except c.CyclingError:
            raise
        except tc.ThermocontactError:
            pass
    raise RuntimeError("no cycling example among the first 200 soak seeds")


def floating():
    b = c.Body("block", c.Mesh.rectangle(0, 1, 0, 1, 2, 2), c.Material(**STEEL))
    b.fix("left", "x")
    b.solve()


def declared_but_constrained():
    b = c.Body("block", c.Mesh.rectangle(0, 1, 0, 1, 2, 2), c.Material(**STEEL))
    b.fix("left", "x")
    b.free_modes(["tx", "ty"])
    b.solve()


def free_temperature():
    b = plate()
    b.heat_flux("top", 0.1)
    b.solve()


def pair_twice():
    b = plate()
    pb = c.Problem([b])
    top = b.mesh.boundary_nodes("top")
    nodes = np.concatenate([top, top[:1]])
    pb.add_pairs(0, nodes, None, None, np.tile([0.0, 1.0], (len(nodes), 1)), np.zeros(len(nodes)))
    pb.setup()


def not_unit():
    b = plate()
    pb = c.Problem([b])
    pb.add_pairs(0, np.array([5]), None, None, np.array([[0.0, 2.0]]), np.zeros(1))
    pb.setup()


def memory_dense():
    b = plate(nx=40)
    pb = c.Problem([b], memory_limit_mb=0.5)
    top = b.mesh.boundary_nodes("top")
    pb.add_pairs(0, top, None, None, np.tile([0.0, 1.0], (len(top), 1)), np.zeros(len(top)))
    pb.setup()


def memory_factor():
    # a limit the assembly and the dense matrices fit but the factor, known after its symbolic phase, does not
    from thermocontact.build import assembly_mb

    limit = 1.02 * assembly_mb(catalogue.example("example1", r=8).bodies[0].mesh)
    build_problem(catalogue.example("example1", r=8, values={"solver.memory_limit_mb": limit})).problem.setup()


def memory_assembly():
    d = block_scene()
    d["bodies"]["plate"]["mesh"].update(nx=2000, ny=1000)
    build_problem(tc.Scene.from_dict(d, "block.toml"))


def lcp_input():
    d = block_scene()
    d["materials"]["steel"]["E"] = 1e-308
    tc.run_scene(tc.Scene.from_dict(d, "block.toml"), progress=False)


def internal():
    on_rigid(plate(4, 2), gap=1.0).solve(0.1, 2**62)


#: (class name, what triggers it, call)
EXAMPLES = [
    ("SceneError", "a scene naming a boundary its mesh lacks", scene_error),
    ("OutputError", "`run_scene(..., out=...)` with a path under a regular file", output_error),
    ("OutputBusyError", "a run into a folder another run is writing into", output_busy),
    ("ResultsError", "`thermocontact plot` of a case folder whose `results.npz` was cut short",
     results_error),
    ("InputError", "`Problem.solve` with mu < 0", lambda: heated().solve(-0.1, 10)),
    ("InputError", "a NaN in the gaps given to `add_pairs`",
     lambda: on_rigid(plate(), gap=float("nan")).setup()),
    ("InputError", "zero increments", lambda: heated().solve(0.1, 0)),
    ("MaterialError", "nu >= 0.5", lambda: c.Material(**{**STEEL, "nu": 0.5})),
    ("MeshError", "an element node index past the last node",
     lambda: c.Mesh(np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]]), np.array([[0, 1, 2, 9]]))),
    ("MeshError", "an element with zero area",
     lambda: c.Mesh(np.array([[0, 0], [1, 0], [2, 0], [3, 0.0]]), np.array([[0, 1, 2, 3]]))),
    ("BoundaryError", "an unknown boundary", lambda: plate().fix("tpo", "x")),
    ("BoundaryError", "a thermal body without prescribed temperature or convection",
     free_temperature),
    ("ContactError", "a node in two pairs", pair_twice),
    ("ContactError", "a normal that is not a unit vector", not_unit),
    ("RigidBodyError", "a floating body whose free motion is not declared", floating),
    ("RigidBodyError", "a declared free motion that the supports constrain",
     declared_but_constrained),
    ("MemoryLimitError", "dense condensed matrices above `memory_limit_mb` (core, at setup)",
     memory_dense),
    ("MemoryLimitError", "a Cholesky factor above the limit (core, at setup, after the symbolic phase)",
     memory_factor),
    ("MemoryLimitError", "an assembly above the limit (Python side, in `build`)", memory_assembly),
    ("InputError", "E = 1e-308: the condensed flexibility overflows (named at set-up, before any method runs)",
     lcp_input),
    ("FactorizationError", "a mesh of two disconnected parts, one of them unsupported",
     disconnected),
    ("LcpRayTermination", "a body held against a rigid body it already penetrates", ray),
    ("PivotLimit", "`max_pivots = 2` with `fallback = false` (the chain's other methods would solve it)",
     lambda: heated().solve(0.3, 10, {"max_pivots": 2, "fallback": False})),
    ("CyclingError", "a thermal soak scene (no contact status consistent with its thermal field)",
     cycling),
    ("NoEquilibrium", "a free body whose tangential load exceeds the friction capacity",
     lambda: slider(0.2)),
    ("VerificationError", "`verify_tol = 1e-300` with `fallback = false` (Lemke's residual is rounded)",
     lambda: heated().solve(0.3, 10, {"verify_tol": 1e-300, "fallback": False})),
    ("MemoryLimitError", "2**62 increments (the per-increment results could never be stored)", internal),
]


def main() -> int:
    bad = 0
    for cls, what, call in EXAMPLES:
        want = getattr(tc, cls)
        try:
            call()
            line = "UNEXPECTED: no error"
            bad += 1
        except BaseException as e:  # noqa: BLE001
            msg = " ".join(str(e).split())
            if type(e) is not want:
                line = f"UNEXPECTED {type(e).__name__}: {msg}"
                bad += 1
            else:
                line = msg
        print(f"- `{cls}`, {what}:\n  `{line}`")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
