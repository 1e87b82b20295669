"""The driver's progress: a bar over increments, lines off a terminal, and the
per-increment callback taken as soon as the core's solve offers one."""

from __future__ import annotations

import time

import pytest

import thermocontact.driver as driver
from thermocontact import run_scene
from thermocontact.build import build_problem

from conftest import SCENES


def test_bar_counts_increments(capsys):
    run_scene(SCENES / "example1.toml", mu=[0, "0.1"], progress=True)
    err = capsys.readouterr().err
    assert "example1" in err and "/20" in err and "increment" in err


def test_quiet_without_progress(capsys):
    run_scene(SCENES / "example1.toml", mu=0, progress=False)
    assert capsys.readouterr().err == ""


def test_heartbeat_off_a_terminal(capsys, monkeypatch):
    real = driver._solve

    def slow(prep, mu, on_increment):
        time.sleep(1.2)
        return real(prep, mu, on_increment)

    monkeypatch.setattr(driver, "_solve", slow)
    monkeypatch.setattr(driver, "HEARTBEAT_S", 0.4)
    run_scene(SCENES / "example1.toml", mu=0)  # progress=None, stderr is no terminal here
    lines = capsys.readouterr().err.splitlines()
    assert lines and all(x.startswith("example1: mu=0: solving 10 increments, ") for x in lines)


class Reporting:
    """A core Problem whose solve reports each increment, as the core's will."""

    def __init__(self, problem):
        self.problem, self.calls = problem, []

    def __getattr__(self, name):
        return getattr(self.problem, name)

    def solve(self, mu, increments, options=None, *, history=None, on_increment=None):
        d = self.problem.solve(mu, increments, options, history=history)
        for k in range(1, increments + 1):
            on_increment(k, increments, {"pivots": 0})
            self.calls.append(k)
        return d


def test_on_increment_is_passed_when_the_core_has_it(capsys, monkeypatch):
    made = []

    def build(scene):
        b = build_problem(scene)
        b.problem = Reporting(b.problem)
        made.append(b.problem)
        return b

    monkeypatch.setattr(driver, "build_problem", build)
    # the core reports its increments itself now
    assert driver.core_reports_increments(build_problem(driver.load_scene(SCENES / "example1.toml")).problem)
    (r,) = run_scene(SCENES / "example1.toml", mu=0, progress=True)
    assert driver.core_reports_increments(made[0]) and made[0].calls == list(range(1, 11))
    assert r.increments == 10 and "10/10" in capsys.readouterr().err


def test_the_core_reports_every_increment_and_an_exception_stops_it():
    from thermocontact import _core as c

    b = c.Body("plate", c.Mesh.rectangle(0, 10, 0, 10, 4, 4), c.Material(206e3, 0.3, 0.052, 1.7e-5))
    b.fix("left", "x")
    b.fix("bottom", "y")
    b.temperature("bottom", 100.0)
    pb = c.Problem([b])
    pb.add_pairs(0, b.mesh.boundary_nodes("top"), None, None, [0.0, 1.0], 0.0, rigid_temperature=0.0)
    seen = []
    pb.solve(0.3, 5, on_increment=lambda k, n, info: seen.append((k, n, info["open"] + info["stick"] + info["slip"])))
    assert seen == [(k, 5, 9) for k in range(1, 6)]

    def stop(k, n, info):
        if k == 2:
            raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        pb.solve(0.3, 5, on_increment=stop)
