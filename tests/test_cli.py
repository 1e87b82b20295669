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


# ---------------------------------------------------------------- check
def test_check_sets_the_problem_up(capsys):
    code, out, err = run(capsys, "check", str(SCENES / "example2.toml"))
    assert code == 0 and err == ""
    text = " ".join(out.split())
    assert "Set up in" in text and "factorization" in text and "condensation" in text
    assert "21 pairs along body1.bottom" in text


def test_check_fails_where_run_fails(capsys, tmp_path):
    import re

    f = tmp_path / "unsupported.toml"
    src = (SCENES / "example1.toml").read_text()
    # no support at all: a scene the loader and the build accept, the set-up rejects
    f.write_text(re.sub(r"\[\[bodies\.plate\.displacement\]\][^\[]*", "", src))
    code, out, err = run(capsys, "run", str(f), "--mu", "0")
    code2, out2, err2 = run(capsys, "check", str(f))
    assert (code2, err2) == (code, err) == (2, err) and out2 == ""
    assert err == ("error: body 'plate': the supports leave rigid-body motion free (tx, ty, rz); "
                   "constrain it or declare it with free_modes\n")


def test_check_takes_run_overrides(capsys):
    code, out, err = run(capsys, "check", str(SCENES / "example2.toml"), "--mu", "0.2",
                         "--method", "penalty")
    assert code == 0, err
    assert "mu = 0.2;" in " ".join(out.split())


# ---------------------------------------------------------------- show
def test_show_case_scene_and_paper_folders(capsys, tmp_path):
    code, out, err = run(capsys, "run", str(SCENES / "example1.toml"), "--out",
                         str(tmp_path / "example1"), "--no-figures")
    assert code == 0, err
    code, out, err = run(capsys, "show", str(tmp_path / "example1"))
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0].split()[:3] == ["case", "mu", "incr"] and len(lines) == 2 + 3
    assert lines[2].split()[:5] == ["mu_0", "0", "10", "1", "2501.43"]
    code, out, err = run(capsys, "show", str(tmp_path))
    assert code == 0 and out.splitlines()[2].startswith("example1/mu_0 ")
    code, out, err = run(capsys, "show", str(tmp_path / "example1" / "mu_0.3"), "--increments")
    assert code == 0, err
    inc = [x for x in out.splitlines() if x.startswith("mu=0.3 increment")]
    assert len(inc) == 10 and "36 pivots" in inc[0] and "0 open, 2 stick, 15 slip" in inc[-1]
    code, out, err = run(capsys, "show", str(tmp_path / "nothing"))
    assert code == 2 and err.startswith("error: ")


def test_show_sweep_folder(capsys, tmp_path):
    from thermocontact.files import SWEEP_FORMAT

    doc = {"format": SWEEP_FORMAT, "version": 1, "sweep": {"name": "s", "keys": ["contact.friction.mu"]},
           "columns": ["point", "contact.friction.mu", "status", "error_class", "error",
                       "total_normal_force", "wall_s"],
           "rows": [{"point": "mu=0", "values": {"contact.friction.mu": 0}, "status": "solved",
                     "error_class": None, "error": None, "total_normal_force": 12.5, "wall_s": 0.1},
                    {"point": "mu=9", "values": {"contact.friction.mu": 9}, "status": "failed",
                     "error_class": "CyclingError", "error": "went round", "total_normal_force": None,
                     "wall_s": 0.2}]}
    import json

    (tmp_path / "sweep.json").write_text(json.dumps(doc))
    code, out, err = run(capsys, "show", str(tmp_path))
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0] == "sweep s: 2 points, 1 solved, 1 failed"
    assert lines[3].split()[:4] == ["mu=0", "0", "solved", "-"]
    assert "CyclingError: went round" in lines[4]


# ---------------------------------------------------------------- run
def test_run_verbose_prints_every_increment(capsys):
    code, out, err = run(capsys, "run", str(SCENES / "example2.toml"), "--mu", "0.1", "-v")
    assert code == 0, err
    inc = [x for x in out.splitlines() if x.startswith("mu=0.1 increment")]
    assert len(inc) == 10
    assert "21 open" in inc[0] and "(step 1, time 0.8)" in inc[7] and "pivots" in inc[7]
    assert out.splitlines()[-1].startswith("mu=0.1: first contact at increment 8")


def test_heat_from_body_2_is_no_warning(capsys, tmp_path):
    """Heat may flow either way: a rigid body hotter than the plate is no warning;
    summary.json still counts the pairs with Q < 0."""
    import json

    f = tmp_path / "hot_lid.toml"
    text = (SCENES / "example1.toml").read_text()
    assert "temperature = 0.0" in text
    f.write_text(text.replace("temperature = 0.0", "temperature = 500.0", 1))
    code, out, err = run(capsys, "run", str(f), "--mu", "0", "--out", str(tmp_path / "o"),
                         "--no-figures")
    assert code == 0 and "warning" not in err
    s = json.loads((tmp_path / "o" / "mu_0" / "summary.json").read_text())
    assert sum(s["thermal_violations"]) > 0


def test_python_warnings_are_one_line(capsys, monkeypatch):
    import warnings

    import thermocontact.cli as cli

    def noisy(args):
        warnings.warn("something\n odd")
        return 0

    monkeypatch.setattr(cli, "_plot", noisy)
    code, out, err = run(capsys, "plot", "x")
    assert code == 0 and err == "warning: something odd\n"
