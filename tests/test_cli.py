"""The thermocontact command: exit codes, one-line errors, outputs."""

from __future__ import annotations

import os
from pathlib import Path
import subprocess
import sys

import pytest

import thermocontact

from conftest import ROOT, SCENES
from thermocontact.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    o = capsys.readouterr()
    return code, o.out, o.err


def test_check_prints_summary(capsys):
    code, out, err = run(capsys, "check", str(SCENES / "example2.toml"))
    assert code == 0, err
    text = " ".join(out.split())
    assert "2 bodies" in text and "181 nodes" in text and "266 nodes" in text
    assert "50 elements" in text and "75 elements" in text and "21 contact pairs" in text
    assert "mu = 0, 0.1, 0.3" in text


def test_check_bad_scene_one_line_error(capsys, tmp_path):
    f = tmp_path / "bad.toml"
    text = (SCENES / "example1.toml").read_text().replace('boundary = "bottom"\ny = 0.0',
                                                          'boundary = "tpo"\ny = 0.0')
    f.write_text(text)
    code, out, err = run(capsys, "check", str(f))
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("error: ")
    assert f"{f}: bodies.plate.displacement[1].boundary: unknown boundary 'tpo'" in err


def test_missing_file(capsys, tmp_path):
    code, out, err = run(capsys, "check", str(tmp_path / "nope.toml"))
    assert code == 2 and err.startswith("error: ") and err.count("\n") == 1


def test_debug_reraises(tmp_path):
    from thermocontact import SceneError

    f = tmp_path / "bad.toml"
    f.write_text("[scene]\nname = 1\n")
    with pytest.raises(SceneError):
        main(["--debug", "check", str(f)])
    with pytest.raises(SceneError):
        main(["check", str(f), "--debug"])


def test_bad_mu(capsys):
    code, out, err = run(capsys, "run", str(SCENES / "example1.toml"), "--mu", "-1")
    assert code == 2 and "contact.friction.mu" in err and err.count("\n") == 1


def test_run_writes_case_folder(capsys, tmp_path):
    out_dir = tmp_path / "out"
    code, out, err = run(capsys, "run", str(SCENES / "example1.toml"), "--mu", "0.10",
                         "--out", str(out_dir), "--no-figures")
    assert code == 0, err
    case = out_dir / "mu_0.10"
    assert (case / "contact.csv").exists() and (case / "summary.json").exists()
    assert (case / "results.npz").exists() and (case / "fields.pvd").exists()
    assert not list(out_dir.rglob("*.png"))
    assert "mu=0.10" in out
    code, out, err = run(capsys, "plot", str(out_dir))
    assert code == 0, err
    assert (out_dir / "pressure.png").exists() and (case / "deformed.png").exists()


def test_run_without_out_prints_summary(capsys):
    code, out, err = run(capsys, "run", str(SCENES / "example2.toml"), "--mu", "0")
    assert code == 0, err
    assert out.startswith("mu=0:")


def test_plot_empty_dir(capsys, tmp_path):
    code, out, err = run(capsys, "plot", str(tmp_path))
    assert code == 2 and "no results" in err


def test_usage_error_exit_code(capsys):
    with pytest.raises(SystemExit) as e:
        main(["frobnicate"])
    assert e.value.code == 2


def test_python_m_thermocontact(tmp_path):
    # the package under test is the installed one (a source tree has no compiled core)
    env = dict(os.environ, PYTHONPATH=str(Path(thermocontact.__file__).resolve().parents[1]))
    p = subprocess.run([sys.executable, "-m", "thermocontact", "check",
                        str(SCENES / "example1.toml")], capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stderr
    assert "199 nodes" in p.stdout
    p = subprocess.run([sys.executable, "-m", "thermocontact", "check", str(tmp_path / "x.toml")],
                       capture_output=True, text=True, env=env)
    assert p.returncode == 2 and p.stderr.startswith("error: ")


def test_paper(capsys, tmp_path):
    code, out, err = run(capsys, "paper", "--out", str(tmp_path))
    assert code == 0, err
    for name, profile in (("example1", None), ("example2", "profile_body2_top.png")):
        d = tmp_path / name
        assert sorted(p.name for p in d.glob("mu_*")) == ["mu_0", "mu_0.1", "mu_0.3"]
        for f in ("pressure.png", "stick_slip.png", "shear.png") + ((profile,) if profile else ()):
            assert (d / f).exists(), f
        for case in d.glob("mu_*"):
            assert (case / "temperature.png").exists() and (case / "deformed.png").exists()
            assert len(list(case.glob("fields_*.vtu"))) == 10 * (2 if name == "example2" else 1)
    assert (tmp_path / "example2" / "mu_0.3" / "profile_body2_top.csv").exists()
