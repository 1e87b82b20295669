"""Outputs are atomic: an error or an interrupt while a case
folder is written leaves no ``mu_*`` folder and no temporary folder, and the
command line says, in one line, that the run failed and what was written.

(tests/test_output.py covers ``write_case`` replacing an older folder and
restoring it when the final rename fails.)
"""

from __future__ import annotations

import os

import pytest

from conftest import SCENES
from thermocontact import output as out_mod
from thermocontact import run_scene
from thermocontact.cli import main

SCENE = SCENES / "example1.toml"  # 8x7 Q8, 10 increments: a fraction of a second per case


def patch_writer(monkeypatch, name: str, exc: BaseException, after: int = 0):
    real = getattr(out_mod, name)
    calls = []

    def writer(*a, **k):
        calls.append(1)
        if len(calls) > after:
            raise exc
        return real(*a, **k)

    monkeypatch.setattr(out_mod, name, writer)
    return calls


def entries(folder):
    return sorted(os.listdir(folder)) if folder.exists() else []


@pytest.mark.parametrize("exc", [KeyboardInterrupt(), RuntimeError("disk on fire"),
                                 OSError(28, "No space left on device")],
                         ids=["interrupt", "error", "disk-full"])
@pytest.mark.parametrize("writer", ["write_contact_csv", "write_summary", "write_fields"])
def test_failure_mid_way_leaves_nothing(tmp_path, monkeypatch, exc, writer):
    out = tmp_path / "out"
    patch_writer(monkeypatch, writer, exc)
    with pytest.raises(type(exc)):
        run_scene(SCENE, mu=0.1, out=out, progress=False, figures=False)
    assert not [e for e in entries(out) if e.startswith("mu_")]
    assert not [e for e in entries(out) if e.startswith(".")], "a temporary folder was left"


def test_the_folder_is_written_under_a_temporary_name(tmp_path, monkeypatch):
    out = tmp_path / "out"
    seen = []
    real = out_mod.write_summary

    def spy(res, path):
        seen.append((path.parent.name, entries(out)))
        return real(res, path)

    monkeypatch.setattr(out_mod, "write_summary", spy)
    run_scene(SCENE, mu=0.1, out=out, progress=False, figures=False, fields=False)
    (tmpname, listing), = seen
    # while it runs, the run also holds the folder's lock file (tests/test_safe_output.py)
    assert tmpname == f".mu_0.1.tmp-{os.getpid()}" and listing == [tmpname, ".thermocontact.lock"]
    assert entries(out) == ["mu_0.1"]


def test_interrupt_in_the_second_case_keeps_the_first_complete(tmp_path, monkeypatch):
    out = tmp_path / "out"
    patch_writer(monkeypatch, "write_summary", KeyboardInterrupt(), after=1)
    with pytest.raises(KeyboardInterrupt):
        run_scene(SCENE, mu=["0", "0.1"], out=out, progress=False, figures=False, fields=False)
    assert entries(out) == ["mu_0"]
    assert {p.name for p in (out / "mu_0").iterdir()} >= {"contact.csv", "summary.json",
                                                         "results.npz", "results.json"}


# ------------------------------------------------------------------------ CLI
def run_cli(capsys, *argv):
    code = main(list(argv))
    o = capsys.readouterr()
    return code, o.out, o.err


def test_cli_interrupt_says_nothing_was_written(tmp_path, monkeypatch, capsys):
    out = tmp_path / "out"
    patch_writer(monkeypatch, "write_contact_csv", KeyboardInterrupt())
    code, _, err = run_cli(capsys, "run", str(SCENE), "--mu", "0.1", "--out", str(out),
                           "--no-figures")
    assert code == 130
    assert err == f"error: interrupted; nothing was written to {out}\n"
    assert entries(out) == []


def test_cli_error_mid_way_says_nothing_was_written(tmp_path, monkeypatch, capsys):
    out = tmp_path / "out"
    patch_writer(monkeypatch, "write_summary", OSError(28, "No space left on device"))
    code, _, err = run_cli(capsys, "run", str(SCENE), "--mu", "0.1", "--out", str(out),
                           "--no-figures")
    assert code == 2 and err.count("\n") == 1
    assert err.startswith("error: [Errno 28] No space left on device")
    assert err.endswith(f"; nothing was written to {out}\n")
    assert entries(out) == []


def test_cli_unexpected_error_is_one_line_too(tmp_path, monkeypatch, capsys):
    out = tmp_path / "out"
    patch_writer(monkeypatch, "write_fields", RuntimeError("disk on fire"))
    code, _, err = run_cli(capsys, "run", str(SCENE), "--mu", "0.1", "--out", str(out))
    assert code == 1 and err.count("\n") == 1
    assert err.startswith("error: internal error: RuntimeError: disk on fire; "
                          f"nothing was written to {out} (please report it")
    assert entries(out) == []


def test_cli_interrupt_in_the_second_case(tmp_path, monkeypatch, capsys):
    out = tmp_path / "out"
    patch_writer(monkeypatch, "write_summary", KeyboardInterrupt(), after=1)
    code, stdout, err = run_cli(capsys, "run", str(SCENE), "--mu", "0", "--mu", "0.1",
                                "--mu", "0.3", "--out", str(out), "--no-figures")
    assert code == 130
    assert err == (f"error: interrupted; only mu_0 was written to {out} (complete); "
                   "mu_0.1, mu_0.3 were not\n")
    assert entries(out) == ["mu_0"] and stdout.startswith("mu=0:")


def test_cli_interrupt_in_the_scene_figures(tmp_path, monkeypatch, capsys):
    import thermocontact.plots as plots

    def stop(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(plots, "scene_figures", stop)
    monkeypatch.setattr(plots, "case_figures", lambda *a, **k: [])
    out = tmp_path / "out"
    code, _, err = run_cli(capsys, "run", str(SCENE), "--mu", "0", "--out", str(out))
    assert code == 130
    assert err == (f"error: interrupted; every case folder was written to {out} (complete); "
                   "the scene figures were not\n")
    assert entries(out) == ["mu_0"]


def test_cli_debug_still_reraises(tmp_path, monkeypatch):
    patch_writer(monkeypatch, "write_summary", RuntimeError("disk on fire"))
    with pytest.raises(RuntimeError, match="disk on fire"):
        main(["--debug", "run", str(SCENE), "--mu", "0.1", "--out", str(tmp_path / "o"),
              "--no-figures"])
