"""Outputs that never lose anything (the reliability issue, item 5): the lock of
an output folder, SIGTERM and SIGHUP handled like Ctrl-C, stale temporary
folders of dead processes, files the tool did not write, the scene fingerprint
that keeps `plot` from mixing scenes, injective file names, and the fields of
every N-th increment.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import thermocontact
import thermocontact.plots
from conftest import SCENES
from test_output import MESH, fabricated, results
from thermocontact import OutputError, Results, load_scene, run_scene
from thermocontact.cli import main
from thermocontact.errors import OutputBusyError, ResultsError
from thermocontact.files import (LOCK_NAME, MANIFEST, clean_stale, output_lock, pid_alive,
                                 profile_filename, profile_filenames, read_manifest, safe_name)
from thermocontact.output import field_increments, write_case
from thermocontact.results import MeshInfo

SCENE = SCENES / "example1.toml"  # 8x7 Q8, 10 increments: a fraction of a second per case
PKG = str(Path(thermocontact.__file__).resolve().parents[1])  # the installed package
ENV = dict(os.environ, PYTHONPATH=PKG, RUST_BACKTRACE="0")


def entries(folder: Path) -> list[str]:
    return sorted(os.listdir(folder)) if folder.exists() else []


def run_cli(capsys, *argv):
    code = main([str(a) for a in argv])
    o = capsys.readouterr()
    return code, o.out, o.err


def cli(*argv, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "thermocontact", *map(str, argv)], env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def scene_text(increments: int = 10, mu: str = "[0, 0.1, 0.3]", nx: int = 8, ny: int = 7,
               extra: str = "") -> str:
    t = SCENE.read_text()
    t = t.replace("increments = 10", f"increments = {increments}")
    t = t.replace("mu = [0, 0.1, 0.3]", f"mu = {mu}")
    t = t.replace("nx = 8, ny = 7", f"nx = {nx}, ny = {ny}")
    return t + extra


def dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    assert not pid_alive(p.pid)
    return p.pid


class Holder:
    """Another process holding the lock of ``folder`` until it is stopped."""

    def __init__(self, folder: Path) -> None:
        code = ("import sys; from thermocontact.files import output_lock\n"
                f"with output_lock({str(folder)!r}):\n"
                "    print('locked', flush=True); sys.stdin.read()\n")
        self.p = subprocess.Popen([sys.executable, "-c", code], env=ENV, stdin=subprocess.PIPE,
                                  stdout=subprocess.PIPE, text=True)
        assert self.p.stdout.readline().strip() == "locked"
        self.pid = self.p.pid

    def stop(self) -> None:
        self.p.stdin.close()
        self.p.wait(timeout=30)


# ------------------------------------------------------------------- the lock
def test_a_run_into_a_folder_another_run_holds_is_a_clear_error(tmp_path, monkeypatch):
    out = tmp_path / "out"
    h = Holder(out)
    import thermocontact.driver as drv

    def no_build(*a, **k):
        raise AssertionError("built before the lock was taken")

    monkeypatch.setattr(drv, "build_problem", no_build)
    try:
        with pytest.raises(OutputBusyError) as e:
            run_scene(SCENE, mu=0.1, out=out, progress=False)
    finally:
        h.stop()
    assert e.value.pid == h.pid and isinstance(e.value, OutputError)
    assert str(e.value) == (f"{out}: cannot write the output folder: another thermocontact run "
                            f"(pid {h.pid}) is writing into it (it holds {LOCK_NAME}); wait for "
                            "it to finish or write elsewhere")
    assert entries(out) == []  # the holder removed its lock file, and nothing else was made


def test_cli_busy_folder_is_one_line_exit_2(tmp_path, capsys):
    out = tmp_path / "out"
    h = Holder(out)
    try:
        code, _, err = run_cli(capsys, "run", SCENE, "--mu", "0.1", "--out", out, "--no-figures")
    finally:
        h.stop()
    assert code == 2 and err.count("\n") == 1
    assert err.startswith(f"error: {out}: cannot write the output folder: another thermocontact "
                          f"run (pid {h.pid}) is writing into it")


def test_the_lock_is_released_and_its_file_removed(tmp_path):
    out = tmp_path / "out"
    run_scene(SCENE, mu=0.1, out=out, progress=False, figures=False, fields=False)
    assert entries(out) == ["mu_0.1"]
    with output_lock(out):  # free again
        assert (out / LOCK_NAME).is_file()
        assert json.loads((out / LOCK_NAME).read_text())["pid"] == os.getpid()
    assert entries(out) == ["mu_0.1"]


def test_a_failed_run_leaves_no_folder_it_created(tmp_path):
    from test_bad_input import block

    out = tmp_path / "a" / "b"
    # fails in the set-up, after the lock was taken: a body free to move
    d = block(displacement=[], traction=[{"boundary": "top", "pressure": 1.0}])
    with pytest.raises(thermocontact.RigidBodyError):
        run_scene(thermocontact.Scene.from_dict(d, "bad.toml"), out=out, progress=False)
    assert not (tmp_path / "a").exists()


def test_the_lock_is_reentrant_in_a_thread_and_exclusive_across_threads(tmp_path):
    out = tmp_path / "out"
    errors = []
    with output_lock(out):
        with output_lock(out):  # run_scene holds it while write_case takes it again
            pass
        assert (out / LOCK_NAME).exists()

        def other():
            try:
                with output_lock(out):
                    pass
            except OutputBusyError as e:
                errors.append(e)

        t = threading.Thread(target=other)
        t.start()
        t.join()
    assert len(errors) == 1 and errors[0].pid == os.getpid()
    assert not (out / LOCK_NAME).exists()


def test_a_lock_file_of_a_killed_process_is_taken_over(tmp_path):
    out = tmp_path / "out"
    h = Holder(out)
    h.p.kill()  # SIGKILL: no clean-up; the OS drops the lock
    h.p.wait()
    assert (out / LOCK_NAME).exists()
    run_scene(SCENE, mu=0.1, out=out, progress=False, figures=False, fields=False)
    assert entries(out) == ["mu_0.1"]


def test_a_lock_file_the_tool_did_not_write_is_kept(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / LOCK_NAME).write_text("my notes\n")
    run_scene(SCENE, mu=0.1, out=out, progress=False, figures=False, fields=False)
    assert (out / LOCK_NAME).read_text() == "my notes\n"


def test_concurrent_runs_into_one_folder(tmp_path):
    """Six runs at once, three distinct cases and three identical ones: each run
    either completes or is refused with the one-line busy error; no run loses a
    case another completed, none fails with 'Directory not empty'."""
    f = tmp_path / "s.toml"
    f.write_text(scene_text())
    out = tmp_path / "out"
    mus = ["0", "0.1", "0.3", "0.1", "0.1", "0.1"]
    procs = [cli("run", f, "--mu", m, "--out", out, "--no-figures") for m in mus]
    done = []
    for m, p in zip(mus, procs):
        o, e = p.communicate(timeout=300)
        if p.returncode == 0:
            done.append(m)
        else:
            assert p.returncode == 2 and e.count("\n") == 1, e
            assert "is writing into it" in e and "Directory not empty" not in e, e
    assert done, "no run completed"
    assert entries(out) == sorted(f"mu_{m}" for m in set(done))
    for m in set(done):
        assert read_manifest(out / f"mu_{m}") >= {"contact.csv", "summary.json", "fields.pvd"}


# ---------------------------------------------------------------- signals
def _wait_for(cond, timeout=120.0, what=""):
    t0 = time.monotonic()
    while not cond():
        if time.monotonic() - t0 > timeout:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.005)


@pytest.mark.parametrize("sig,code", [(signal.SIGTERM, 143), (signal.SIGHUP, 129)],
                         ids=["SIGTERM", "SIGHUP"])
def test_signal_while_a_case_folder_is_written(tmp_path, sig, code):
    f = tmp_path / "slow.toml"
    f.write_text(scene_text(increments=1000, mu="0.1"))  # ~3 s of VTU files
    out = tmp_path / "out"
    p = cli("run", f, "--out", out, "--no-figures")
    _wait_for(lambda: any(".tmp-" in n for n in entries(out)), what="the temporary folder")
    p.send_signal(sig)
    o, e = p.communicate(timeout=120)
    assert p.returncode == code, e
    assert e == f"error: terminated by {sig.name}; nothing was written to {out}\n"
    assert entries(out) == [], "a temporary folder or the lock file was left"


def test_sigterm_during_the_solve(tmp_path):
    f = tmp_path / "slow.toml"
    # about 10 s of solving, checked for signals at every increment
    f.write_text(scene_text(increments=20000, mu="0.1", nx=40, ny=4).replace(
        "fields = true", "fields = false"))
    out = tmp_path / "out"
    p = cli("run", f, "--out", out, "--no-figures")
    _wait_for(lambda: (out / LOCK_NAME).exists(), what="the lock")
    time.sleep(1.0)
    p.send_signal(signal.SIGTERM)
    o, e = p.communicate(timeout=120)
    assert p.returncode == 143, e
    assert e == f"error: terminated by SIGTERM; nothing was written to {out}\n"
    assert not out.exists()  # the run created it, and wrote nothing into it


def test_a_signal_ignored_at_start_stays_ignored(tmp_path):
    code = textwrap.dedent(f"""
        import os, signal, sys
        signal.signal(signal.SIGHUP, signal.SIG_IGN)   # as nohup does
        from thermocontact.cli import _signals
        with _signals():
            assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN
            assert signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL
            os.kill(os.getpid(), signal.SIGHUP)
        assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
        print("survived")
    """)
    p = subprocess.run([sys.executable, "-c", code], env=ENV, capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 0 and p.stdout.strip() == "survived", p.stderr


# --------------------------------------------------------- stale temporaries
def test_stale_temporaries_of_dead_processes_are_removed(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    dead = dead_pid()
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        for name in (f".mu_0.1.tmp-{dead}", f".mu_0.3.tmp-{live.pid}"):
            (out / name).mkdir()
            (out / name / "contact.csv").write_text("half")
        (out / f".pressure.png.tmp-{dead}.png").write_text("half")
        (out / f".backup.old-{dead}").mkdir()  # not a name the tool makes
        (out / "mu_0").mkdir()
        (out / "mu_0" / f".temperature.png.tmp-{dead}.png").write_text("half")
        run_scene(SCENE, mu=0.1, out=out, progress=False, figures=False, fields=False)
        assert entries(out) == [f".backup.old-{dead}", f".mu_0.3.tmp-{live.pid}", "mu_0",
                                "mu_0.1"]
        assert entries(out / "mu_0") == []
    finally:
        live.kill()
        live.wait()


def test_a_case_folder_moved_aside_by_a_killed_swap_is_restored(tmp_path):
    out = tmp_path / "out"
    run_scene(SCENE, mu=0.1, out=out, progress=False, figures=False, fields=False)
    (out / "mu_0.1" / "NOTES.txt").write_text("mine")
    dead = dead_pid()
    # killed between moving mu_0.1 aside and renaming the new folder in
    os.rename(out / "mu_0.1", out / f".mu_0.1.old-{dead}")
    (out / f".mu_0.1.tmp-{dead}").mkdir()
    (out / f".mu_0.1.tmp-{dead}" / "contact.csv").write_text("half")
    assert clean_stale(out) == [f".mu_0.1.old-{dead}", f".mu_0.1.tmp-{dead}"]
    assert entries(out) == ["mu_0.1"]
    assert (out / "mu_0.1" / "NOTES.txt").read_text() == "mine"
    assert (out / "mu_0.1" / "contact.csv").read_text().startswith("increment,")


def test_foreign_files_in_a_killed_swap_are_kept(tmp_path):
    out = tmp_path / "out"
    run_scene(SCENE, mu=0.1, out=out, progress=False, figures=False, fields=False)
    dead = dead_pid()
    # killed after the user's file was moved into the new (complete) folder
    new = out / f".mu_0.1.tmp-{dead}"
    new.mkdir()
    (new / MANIFEST).write_text(json.dumps({"format": "thermocontact-files", "version": 1,
                                            "files": ["contact.csv"]}))
    (new / "contact.csv").write_text("new")
    (new / "NOTES.txt").write_text("mine")
    clean_stale(out)
    assert entries(out) == ["mu_0.1"]
    assert (out / "mu_0.1" / "NOTES.txt").read_text() == "mine"


# ---------------------------------------------------------- foreign files
def test_a_rerun_keeps_the_files_the_tool_did_not_write(tmp_path):
    out = tmp_path / "out"
    run_scene(SCENE, mu="0.3", out=out, progress=False, figures=False, fields=False)
    case = out / "mu_0.3"
    written = read_manifest(case)
    assert written == {"contact.csv", "summary.json", "results.npz", "results.json"}
    assert set(os.listdir(case)) == written | {MANIFEST}
    (case / "NOTES.txt").write_text("my notes")
    (case / "mine").mkdir()
    (case / "mine" / "a.csv").write_text("1,2")
    scene = case / "scene.toml"  # the scene run from inside the case folder
    scene.write_text(SCENE.read_text())
    (case / "contact.csv").write_text("edited")  # the tool's own file: replaced
    for _ in range(2):
        run_scene(scene, mu="0.3", out=out, progress=False, figures=False, fields=False)
        assert (case / "NOTES.txt").read_text() == "my notes"
        assert (case / "mine" / "a.csv").read_text() == "1,2"
        assert scene.read_text() == SCENE.read_text()
        assert (case / "contact.csv").read_text().startswith("increment,")
        assert read_manifest(case) == written
    assert entries(out) == ["mu_0.3"]


def test_a_foreign_file_with_a_name_the_new_run_writes_is_kept_renamed(tmp_path):
    out = tmp_path / "out"
    run_scene(SCENE, mu="0.3", out=out, progress=False, figures=False, fields=False)
    case = out / "mu_0.3"
    (case / "temperature.png").write_text("my picture")  # the first run drew no figures
    with pytest.warns(UserWarning, match="temperature.png was not written by thermocontact"):
        run_scene(SCENE, mu="0.3", out=out, progress=False, fields=False)
    assert (case / "temperature.png.orig").read_text() == "my picture"
    assert (case / "temperature.png").read_bytes()[:4] == b"\x89PNG"


def test_a_folder_of_an_older_version_keeps_unknown_files(tmp_path):
    # no manifest: the tool's files are known by their names
    case = tmp_path / "mu_0.1"
    case.mkdir()
    for n in ("contact.csv", "fields_01_plate.vtu", "pressure_history.png", "NOTES.txt"):
        (case / n).write_text("old")
    write_case(results(), tmp_path, fields=False, figures=False)
    assert (case / "NOTES.txt").read_text() == "old"
    assert not (case / "fields_01_plate.vtu").exists()
    assert not (case / "pressure_history.png").exists()


@pytest.mark.parametrize("kind", ["file", "symlink"])
def test_a_case_name_taken_by_something_else_is_refused_before_solving(tmp_path, kind,
                                                                       monkeypatch):
    out = tmp_path / "out"
    out.mkdir()
    target = tmp_path / "elsewhere"
    target.mkdir()
    if kind == "file":
        (out / "mu_0.1").write_text("mine")
    else:
        (out / "mu_0.1").symlink_to(target)
    import thermocontact.driver as drv

    monkeypatch.setattr(drv, "prepare_scene", lambda *a: (_ for _ in ()).throw(
        AssertionError("solved before refusing")))
    with pytest.raises(OutputError, match="mu_0.1: cannot write the output folder: it"):
        run_scene(SCENE, mu=0.1, out=out, progress=False)
    assert (out / "mu_0.1").is_symlink() == (kind == "symlink")
    assert entries(out) == ["mu_0.1"]


def test_plot_records_the_figures_it_adds(tmp_path, capsys):
    out = tmp_path / "out"
    run_scene(SCENE, mu="0.1", out=out, progress=False, figures=False, fields=False)
    code, _, err = run_cli(capsys, "plot", out)
    assert code == 0, err
    assert {"temperature.png", "deformed.png"} <= read_manifest(out / "mu_0.1")
    assert not (out / LOCK_NAME).exists()


# ------------------------------------------------------------ fingerprints
def test_each_case_folder_records_the_scene_fingerprint(tmp_path):
    out = tmp_path / "out"
    sc = load_scene(SCENE)
    run_scene(sc, mu="0.1", out=out, progress=False, figures=False, fields=False)
    s = json.loads((out / "mu_0.1" / "summary.json").read_text())
    assert s["scene_fingerprint"] == sc.fingerprint and len(sc.fingerprint) == 64
    assert Results.load(out / "mu_0.1" / "results").scene_fingerprint == sc.fingerprint


def test_the_fingerprint_is_of_the_content_not_the_text(tmp_path):
    sc = load_scene(SCENE)
    f = tmp_path / "same.toml"
    text = SCENE.read_text().replace("E = 206000.0", "E = 206000").replace("# MPa", "")
    f.write_text("# reformatted\n" + text)
    assert load_scene(f).fingerprint == sc.fingerprint
    # what may differ between the cases of one folder
    assert sc.with_mu(0.5).fingerprint == sc.fingerprint
    assert sc.with_values({"solver.method": "penalty"}).fingerprint == sc.fingerprint
    assert sc.with_values({"output.figures": False}).fingerprint == sc.fingerprint
    # what may not
    for change in ({"load.increments": 11}, {"materials.steel.E": 2e5},
                   {"bodies.plate.mesh.nx": 9}, {"scene.name": "other"}):
        assert sc.with_values(change).fingerprint != sc.fingerprint, change


def test_the_fingerprint_covers_a_mesh_files_content(tmp_path):
    from test_bad_input import _write_msh

    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    cells = [("quad", [[0, 1, 2, 3]], 2), ("line", [[0, 1]], 1)]
    d = {"scene": {"name": "f"}, "materials": {"m": dict(E=1e3, nu=0.3, k=1.0, alpha=0.0)},
         "bodies": {"b": {"material": "m", "mesh": {"type": "file", "path": "m.msh"}}}}
    _write_msh(tmp_path / "m.msh", cells, points=pts)
    a = thermocontact.Scene.from_dict(d, str(tmp_path / "s.toml")).fingerprint
    pts[2, 1] = 1.5
    _write_msh(tmp_path / "m.msh", cells, points=pts)
    b = thermocontact.Scene.from_dict(d, str(tmp_path / "s.toml")).fingerprint
    assert a != b


def test_plot_refuses_to_mix_scenes(tmp_path, capsys):
    out = tmp_path / "out"
    other = tmp_path / "other.toml"
    other.write_text(scene_text(increments=5))  # same name, other load history
    run_scene(SCENE, mu=["0", "0.1"], out=out, progress=False, figures=False, fields=False)
    run_scene(other, mu="0.3", out=out, progress=False, figures=False, fields=False)
    with pytest.raises(ResultsError) as e:
        thermocontact.plots.plot_dir(out)
    msg = str(e.value)
    assert msg.startswith(f"{out}: its case folders come from different scenes: mu_0, mu_0.1 "
                          "(scene example1, fingerprint ")
    assert "; mu_0.3 (scene example1, fingerprint " in msg
    code, _, err = run_cli(capsys, "plot", out)
    assert code == 2 and err.count("\n") == 1 and err.startswith(f"error: {out}: its case folders")
    assert not list(out.glob("*.png"))
    # one scene per folder: fine
    code, _, err = run_cli(capsys, "run", SCENE, "--mu", "0.3", "--out", out, "--no-figures")
    assert code == 0 and run_cli(capsys, "plot", out)[0] == 0


def test_plot_refuses_folders_of_scenes_with_other_names(tmp_path):
    # results without a fingerprint (written by code, or by an older version)
    a = results()
    b = Results(fabricated(mu=0.3), "other", {"slab": MESH}, mu_label="0.3")
    write_case(a, tmp_path, fields=False, figures=False)
    write_case(b, tmp_path, fields=False, figures=False)
    with pytest.raises(ResultsError, match=r"mu_0.1 \(scene fab\); mu_0.3 \(scene other\)"):
        thermocontact.plots.plot_dir(tmp_path)


# ------------------------------------------------------------------- names
def test_safe_names_are_injective_and_keep_todays_safe_names():
    for s in ("plate", "body1", "a_b", "top", "0.10", "1e-05", "x+y", "a-b.c"):
        assert safe_name(s) == s
    assert safe_name("a b") == "a%20b" and safe_name("a/b") == "a%2Fb"
    assert safe_name("100%") == "100%25" and safe_name("é") == "%C3%A9"
    names = ["a b", "a_b", "a%20b", "a/b", "a%2Fb", "a\\b", "a:b", "a\nb", "", "%", "%25", "é"]
    assert len({safe_name(n) for n in names}) == len(names)


def test_profiles_of_boundaries_a_b_and_a_space_b_get_two_files(tmp_path):
    bnd = {"a b": np.array([0, 4, 1]), "a_b": np.array([2, 6, 3])}
    mesh = MeshInfo("Q8", MESH.coords, MESH.elements, bnd)
    r = Results(fabricated(), "fab", {"slab": mesh}, mu_label="0.1",
                profiles=[("slab", "a b"), ("slab", "a_b")])
    case = write_case(r, tmp_path, fields=False, figures=False)
    a, b = case / "profile_slab_a%20b.csv", case / "profile_slab_a_b.csv"
    assert a.read_text() != b.read_text()
    assert a.read_text().splitlines()[1].startswith("0.0,0.0,")  # bottom: y = 0
    assert b.read_text().splitlines()[1].split(",")[1] == "1.0"  # top: y = 1


def test_profile_names_that_would_collide_through_underscores():
    ps = [("a_b", "c"), ("a", "b_c"), ("plate", "top")]
    names = profile_filenames(ps)
    assert len(set(names.values())) == 3
    assert names[("plate", "top")] == "profile_plate_top.csv" == profile_filename("plate", "top")
    assert names[("a", "b_c")] == "profile_a_b_c.csv"
    assert names[("a_b", "c")] == "profile_a%5Fb_c.csv"


def test_bodies_a_slash_b_and_a_b_get_their_own_vtu_files(tmp_path):
    d = fabricated()
    b0 = d["bodies"][0]
    d["bodies"] = [dict(b0, name="a/b"), dict(b0, name="a_b", T=b0["T"] + 1000.0)]
    r = Results(d, "fab", {"a/b": MESH, "a_b": MESH}, mu_label="0.1")
    case = write_case(r, tmp_path, fields=True, figures=False)
    import meshio

    m1 = meshio.read(case / "fields_3_a%2Fb.vtu")
    m2 = meshio.read(case / "fields_3_a_b.vtu")
    assert m2.point_data["temperature"].min() > m1.point_data["temperature"].max()


# -------------------------------------------------------------- fields_every
def test_field_increments():
    assert field_increments(10, 1) == list(range(1, 11))
    assert field_increments(10, 3) == [3, 6, 9, 10]
    assert field_increments(10, 5) == [5, 10]
    assert field_increments(10, 20) == [10]
    assert field_increments(10, "last") == [10]


def _pvd_files(case: Path) -> list[str]:
    import xml.etree.ElementTree as ET

    return [d.get("file") for d in ET.parse(case / "fields.pvd").getroot().iter("DataSet")]


@pytest.mark.parametrize("key,want", [("fields_every = 4", [4, 8, 10]),
                                      ('fields = "last"', [10]),
                                      ('fields_every = "last"', [10])])
def test_scene_key_fields_every(tmp_path, key, want):
    f = tmp_path / "s.toml"
    f.write_text(scene_text(mu="0.1").replace("fields = true", key))
    out = tmp_path / "out"
    run_scene(f, out=out, progress=False, figures=False)
    case = out / "mu_0.1"
    got = sorted(int(p.name.split("_")[1]) for p in case.glob("fields_*_plate.vtu"))
    assert got == want
    assert sorted(int(p.stem.split("_")[1]) for p in case.glob("contact_*.vtu")) == want
    assert _pvd_files(case) == [n for k in want
                                for n in (f"fields_{k:02d}_plate.vtu", f"contact_{k:02d}.vtu")]


def test_cli_fields_every(tmp_path, capsys):
    out = tmp_path / "out"
    code, _, err = run_cli(capsys, "run", SCENE, "--mu", "0.1", "--out", out, "--no-figures",
                           "--fields-every", "last")
    assert code == 0, err
    assert [p.name for p in (out / "mu_0.1").glob("fields_*.vtu")] == ["fields_10_plate.vtu"]
    code, _, err = run_cli(capsys, "run", SCENE, "--mu", "0.1", "--out", out, "--no-figures",
                           "--fields-every", "3")
    assert code == 0, err
    assert sorted(p.name for p in (out / "mu_0.1").glob("fields_*.vtu")) == [
        "fields_03_plate.vtu", "fields_06_plate.vtu", "fields_09_plate.vtu", "fields_10_plate.vtu"]
    with pytest.raises(SystemExit) as e:
        main(["run", str(SCENE), "--fields-every", "0"])
    assert e.value.code == 2


@pytest.mark.parametrize("output,key,words", [
    ({"fields_every": 0}, "output.fields_every", ">= 1"),
    ({"fields_every": 1.5}, "output.fields_every", 'an integer >= 1 or "last"'),
    ({"fields_every": "first"}, "output.fields_every", 'an integer >= 1 or "last"'),
    ({"fields_every": True}, "output.fields_every", 'an integer >= 1 or "last"'),
    ({"fields": "all"}, "output.fields", 'true, false or "last"'),
    ({"fields": "last", "fields_every": 2}, "output.fields_every", "not both"),
])
def test_bad_fields_every(output, key, words):
    from test_bad_input import block, scene_error

    d = block()
    d["output"] = output
    scene_error(d, key, words)
