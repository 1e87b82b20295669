"""Load histories in scene files: steps, amplitudes, start values, rigid motion,
interference and gap tables (docs/scene_format.md, "Load histories"), their
channels and history dict, the contact state carried across steps, and the
errors of bad input."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import SCENES
from history_run import solve
from thermocontact import SceneError, build_problem, checks, load_scene
from thermocontact.catalogue import STEEL, pressed_block
from thermocontact.scene import Scene


def steps(*spec):
    return [dict(name=n, increments=k, time=t) for n, k, t in spec]


# --------------------------------------------------------------- channels
@pytest.mark.parametrize("name", ["example1", "example2"])
def test_scene_without_steps_solves_exactly_as_before(name):
    """No [[steps]]: the history is the single-step ramp (t = k/N, amplitudes [1, k/N]),
    and solving with it gives bit for bit what solving without it gives."""
    sc = load_scene(SCENES / f"{name}.toml")
    b = build_problem(sc)
    N = sc.load.increments
    lam = np.arange(1, N + 1) / N
    h = b.history
    np.testing.assert_array_equal(h["time"], lam)
    np.testing.assert_array_equal(h["step"], np.ones(N))
    np.testing.assert_array_equal(h["amplitudes"], np.column_stack([np.ones(N), lam]))
    assert b.increments == N and sc.history()["amplitudes"].shape == (N, 2)
    plain = b.problem.solve(0.3, N, sc.solver.options())
    hist = b.problem.solve(0.3, b.increments, sc.solver.options(), history=h)
    for k in ("P", "S_T", "Q", "gap", "slip", "T1", "T2", "status", "load_factor"):
        np.testing.assert_array_equal(plain[k], hist[k], err_msg=k)
    for x, y in zip(plain["bodies"], hist["bodies"]):
        np.testing.assert_array_equal(x["u"], y["u"])
        np.testing.assert_array_equal(x["T"], y["T"])


def test_channels_of_steps_presets_and_tables():
    d = pressed_block()
    del d["load"]
    d["steps"] = steps(("a", 2, 1.0), ("b", 4, 2.0), ("c", 2, 1.0))
    d["amplitudes"] = {"tot": {"time": [0.0, 3.0], "value": [0.0, 3.0]},
                       "loc": {"time": [0.0, 1.0, 2.0], "value": [0.0, 1.0, 0.5], "reference": "step"}}
    d["bodies"]["plate"]["traction"] = [
        {"boundary": "right", "tx": -1.0, "step": "b", "ramp": False},
        {"boundary": "left", "tx": 1.0, "step": "b"},
        {"boundary": "right", "pressure": 1.0, "amplitude": "tot"},
        {"boundary": "left", "pressure": 1.0, "amplitude": "loc", "step": "b"},
    ]
    b = build_problem(Scene.from_dict(d))
    h = b.history
    np.testing.assert_allclose(h["time"], [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(h["step"], [1, 1, 2, 2, 2, 2, 3, 3])
    cols = dict(zip(b.plan.channels.keys, h["amplitudes"].T))
    expect = {
        ("constant", 0): [1, 1, 1, 1, 1, 1, 1, 1],
        ("ramp", 0): [0.5, 1, 1, 1, 1, 1, 1, 1],
        ("constant", 1): [0, 0, 1, 1, 1, 1, 1, 1],
        ("ramp", 1): [0, 0, 0.25, 0.5, 0.75, 1, 1, 1],
        ("tot", 0): [0.5, 1, 1.5, 2, 2.5, 3, 3, 3],          # total time, held past its end
        ("loc", 1): [0, 0, 0.5, 1, 0.75, 0.5, 0.5, 0.5],     # step time, held after its step
    }
    assert set(cols) == set(expect)
    for key, col in expect.items():
        np.testing.assert_allclose(cols[key], col, rtol=0, atol=1e-15, err_msg=str(key))
    assert b.plan.channels.keys[:2] == [("constant", 0), ("ramp", 0)]


def test_step_increments_by_key_path():
    d = pressed_block()
    del d["load"]
    d["steps"] = steps(("a", 2, 1.0), ("b", 3, 1.0))
    sc = Scene.from_dict(d).with_values({"steps[1].increments": 5})
    assert sc.load.increments == sc.increments == 7
    assert [s.increments for s in sc.load.steps] == [2, 5]
    assert "in 2 steps [a: 2 over time 1; b: 5 over time 1]" in build_problem(sc).summary()


# --------------------------------------------------------------- values
def _thermal_block(temperature, floor_temperature=0.0):
    d = pressed_block(temperature=temperature)
    d["contact"]["pairs"][0]["gap"] = 0.0   # closed from the first increment
    d["contact"]["friction"]["mu"] = 0.0
    d["rigid"]["floor"]["temperature"] = floor_temperature
    d["load"]["increments"] = 4
    return Scene.from_dict(d)


def test_start_value_and_two_entries_that_add():
    """T = T0 + dT lambda on one boundary: `start = T0, value = T0 + dT`, or two
    entries (T0 constant, dT ramped) that add up; the rigid body's likewise."""
    a = _thermal_block([{"boundary": "top", "value": 100.0, "start": 20.0}],
                       {"value": 50.0, "start": 10.0})
    b = _thermal_block([{"boundary": "top", "value": 20.0, "ramp": False},
                        {"boundary": "top", "value": 80.0}], {"value": 50.0, "start": 10.0})
    ba, (ra,) = solve(a)
    _, (rb,) = solve(b)
    lam = np.arange(1, 5) / 4
    top = ba.bodies[0].mesh.boundary_nodes("top")
    np.testing.assert_allclose(ra.bodies[0].T[:, top], (20.0 + 80.0 * lam)[:, None] * np.ones(len(top)),
                               rtol=0, atol=1e-12)
    closed = ra.status > 0
    assert closed.all()
    np.testing.assert_allclose(ra.T2, (10.0 + 40.0 * lam)[:, None] * np.ones(ra.n_pairs), rtol=0, atol=1e-12)
    for k in ("P", "Q", "T1", "T2"):
        np.testing.assert_allclose(getattr(ra, k), getattr(rb, k), rtol=1e-12, atol=1e-12, err_msg=k)
    np.testing.assert_allclose(ra.bodies[0].T, rb.bodies[0].T, rtol=0, atol=1e-11)
    assert checks.violations(ra, ba) == []


def test_two_step_scene_equals_one_step_scene_when_the_second_holds():
    """The contact state carries across steps: a second step with no load of its
    own holds the first step's end state."""
    one = pressed_block(temperature=[{"boundary": "top", "value": 100.0}])
    one["rigid"]["floor"]["temperature"] = 0.0
    one["load"]["increments"] = 4
    two = copy.deepcopy(one)
    del two["load"]
    two["steps"] = steps(("load", 4, 1.0), ("hold", 3, 1.0))
    _, (r1,) = solve(Scene.from_dict(one))
    b2, (r2,) = solve(Scene.from_dict(two))
    assert r2.increments == 7 and list(r2.step) == [1] * 4 + [2] * 3
    scale = np.abs(r1.P).max()
    for k in ("P", "S_T", "Q", "slip", "T1", "T2"):
        a, b = getattr(r1, k), getattr(r2, k)
        np.testing.assert_allclose(b[:4], a, rtol=0, atol=1e-12 * scale, err_msg=k)
        for j in range(4, 7):
            np.testing.assert_allclose(b[j], a[-1] if k != "slip" else 0.0 * a[-1],
                                       rtol=0, atol=1e-12 * scale, err_msg=f"{k} at {j + 1}")
    np.testing.assert_array_equal(r2.status[:4], r1.status)
    np.testing.assert_allclose(r2.bodies[0].u[-1], r1.bodies[0].u[-1], rtol=0, atol=1e-15)
    assert checks.violations(r2, b2) == []


def test_frictionless_load_then_unload_returns_to_zero():
    """Every load on one amplitude 0 -> 1 -> 0: forces, displacements and
    temperatures all come back to zero."""
    d = pressed_block(
        displacement=[{"boundary": "top", "x": 0.0, "y": -0.02, "amplitude": "cycle"}],
        temperature=[{"boundary": "top", "value": 100.0, "amplitude": "cycle"}],
        traction=[{"boundary": "right", "tx": -5.0, "amplitude": "cycle"}])
    d["rigid"]["floor"]["temperature"] = {"value": 30.0, "amplitude": "cycle"}
    d["contact"]["friction"]["mu"] = 0.0
    del d["load"]
    d["steps"] = steps(("load", 4, 1.0), ("unload", 4, 1.0))
    d["amplitudes"] = {"cycle": {"time": [0.0, 1.0, 2.0], "value": [0.0, 1.0, 0.0]}}
    b, (r,) = solve(Scene.from_dict(d))
    assert r.status[3].all() and r.P[3].sum() > 100.0    # closed at the peak
    for k in ("P", "S_T", "Q"):
        assert np.abs(getattr(r, k)[-1]).max() <= 1e-10, k
    body = r.bodies[0]
    assert np.abs(body.u[-1]).max() <= 1e-10
    assert np.abs(body.T[-1]).max() <= 1e-10
    assert np.abs(body.reaction[-1]).max() <= 1e-10
    assert checks.violations(r, b) == []


def _shear_cycle(n_shear: int, *, warm_start: bool = False) -> Scene:
    """A plate pressed on a rigid floor (step press), then sheared by its top there
    and back (step shear, an amplitude 0 -> 1 -> 0 over the step's time), mu = 0.3."""
    return Scene.from_dict({
        "scene": {"name": "shear_cycle"}, "materials": {"steel": dict(STEEL)},
        "bodies": {"plate": {
            "material": "steel",
            "mesh": {"type": "rectangle", "x": [0.0, 4.0], "y": [0.0, 2.0], "nx": 8, "ny": 4},
            "displacement": [{"boundary": "top", "y": -0.01, "step": "press"},
                             {"boundary": "top", "x": 0.004, "step": "shear",
                              "amplitude": "there_and_back"}]}},
        "rigid": {"floor": {"shape": "plane", "point": [0.0, 0.0], "normal": [0.0, 1.0]}},
        "contact": {"pairs": [{"body1": "plate", "boundary1": "bottom", "rigid": "floor"}],
                    "friction": {"mu": 0.3}},
        "amplitudes": {"there_and_back": {"time": [0.0, 0.5, 1.0], "value": [0.0, 1.0, 0.0],
                                          "reference": "step"}},
        "steps": steps(("press", 2, 1.0), ("shear", n_shear, 1.0)),
        "solver": {"warm_start": warm_start},
    })


def test_frictional_load_then_unload_locks_in_forces_and_slips():
    """After the tangential load is taken off again, tangential forces and slips
    stay locked in; they satisfy Coulomb and equilibrium at every increment and
    agree with a run of four times the increments (observed: 1.5e-11 N/mm in the
    forces, 1e-16 mm in the accumulated slips)."""
    b, (r,) = solve(_shear_cycle(10))
    _, (fine,) = solve(_shear_cycle(40))
    assert checks.violations(r, b) == []
    S, slip = r.S_T[-1], r.slip.sum(axis=0)
    assert np.abs(S).max() > 50.0                 # locked in, N/mm
    assert np.abs(slip).max() > 1e-4              # permanent slip, mm
    assert (r.status[-1] > 0).all()
    scale = np.abs(r.P[-1]).max()
    np.testing.assert_allclose(fine.S_T[-1], S, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(fine.P[-1], r.P[-1], rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(fine.slip.sum(axis=0), slip, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fine.bodies[0].u[-1], r.bodies[0].u[-1], rtol=0, atol=1e-12)


def test_warm_start_after_a_load_reversal():
    """At the first increment after the tangential motion reverses, the warm-started
    Lemke ends on a pair slipping 3.3e-7 mm with its friction force along the slip
    (an LCP residual of 7.7e-10, under verify_tol): the check on the model refuses
    it and Lemke from a cold start gives the sticking pair."""
    b, (r,) = solve(_shear_cycle(40, warm_start=True))
    assert checks.violations(r, b) == []


# --------------------------------------------------------------- motion
def test_punch_slide_saturates_at_mu_p():
    """examples/punch_slide.toml: pressed, then slid until every closed pair slips:
    the total tangential force is mu times the total normal force."""
    sc = load_scene(SCENES / "punch_slide.toml")
    b, (r,) = solve(sc)
    assert r.increments == 15 and list(r.step) == [1] * 5 + [2] * 10
    closed = r.status[-1] > 0
    assert closed.sum() > 10 and (r.status[-1][closed] == 2).all()
    P, S = r.P[-1].sum(), r.S_T[-1].sum()
    assert abs(abs(S) - 0.3 * P) <= 1e-9 * P
    assert abs(r.S_T[4].sum()) <= 1e-9 * r.P[4].sum()    # pressed only: no net shear
    assert checks.violations(r, b) == []


def test_rotation_about_another_centre_is_a_rotation_plus_a_translation():
    def scene(motion):
        d = pressed_block()
        d["rigid"]["floor"]["motion"] = motion
        d["bodies"]["plate"]["displacement"] = [{"boundary": "top", "x": 0.0, "y": 0.0}]
        return Scene.from_dict(d)

    one = scene({"uy": 0.015, "rotation": -4e-3, "center": [2.0, 0.0]})
    two = scene([{"uy": 0.015}, {"rotation": -4e-3, "center": [2.0, 0.0]}])
    m = build_problem(two).plan.rigid_motion["floor"]
    # centre: the floor's point (0, 0); a rotation w about (2, 0) adds uy = -2 w there
    assert m["center"] == [0.0, 0.0] and m["ux"] == [] and m["rotation"] == [[1, -4e-3]]
    assert m["uy"][0][0] == 1 and m["uy"][0][1] == pytest.approx(0.023, rel=1e-15)
    _, (r1,) = solve(one)
    _, (r2,) = solve(two)
    assert (r1.status[-1] > 0).any() and not (r1.status[-1] > 0).all()  # tilted: partly closed
    np.testing.assert_allclose(r2.P, r1.P, rtol=0, atol=1e-9 * np.abs(r1.P).max())
    np.testing.assert_array_equal(r2.status, r1.status)


# --------------------------------------------------------------- gaps
def _interference_block(**pair):
    d = pressed_block(displacement=[{"boundary": "top", "y": 0.0}, {"boundary": "left", "x": 0.0}])
    d["bodies"]["plate"]["mesh"]["y"] = [0.0, 2.0]
    d["contact"]["friction"]["mu"] = 0.0
    d["contact"]["pairs"][0].update(pair)
    d["load"]["increments"] = 4
    return Scene.from_dict(d)


def test_interference_resolved_at_once_or_ramped():
    _, (once,) = solve(_interference_block(interference={"value": 1e-3, "ramp": False}))
    _, (ramped,) = solve(_interference_block(interference=1e-3))
    _, (negative,) = solve(_interference_block(gap=-1e-3))
    P = once.P[-1]
    assert P.min() > 0.0
    scale = np.abs(P).max()
    for k in range(4):
        np.testing.assert_allclose(once.P[k], P, rtol=0, atol=1e-10 * scale)
        np.testing.assert_allclose(ramped.P[k], (k + 1) / 4 * P, rtol=0, atol=1e-10 * scale)
        np.testing.assert_allclose(negative.P[k], P, rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(once.bodies[0].u[-1], ramped.bodies[0].u[-1], rtol=0, atol=1e-14)


def test_gap_tables_over_x_s_and_node():
    def gaps(gap):
        d = pressed_block()
        d["contact"]["pairs"][0]["gap"] = gap
        b = build_problem(Scene.from_dict(d))
        return b, b.pairs[0]

    b, ps = gaps({"x": [0.0, 4.0], "value": [0.01, 0.03]})
    x = b.bodies[0].mesh.coords[ps.nodes1, 0]
    np.testing.assert_allclose(ps.gaps, 0.01 + 0.005 * x, rtol=0, atol=1e-15)
    _, ps_s = gaps({"s": [0.0, 4.0], "value": [0.01, 0.03]})   # s from the end of smallest x
    np.testing.assert_allclose(ps_s.gaps, ps.gaps, rtol=0, atol=1e-15)
    ids = ps.nodes1[::-1].tolist()
    _, ps_n = gaps({"node": ids, "value": [float(i) * 1e-3 for i in range(len(ids))]})
    np.testing.assert_allclose(ps_n.gaps, (np.arange(len(ids)) * 1e-3)[::-1], rtol=0, atol=0)
    d = pressed_block()
    d["contact"]["pairs"][0]["gap"] = {"x": [0.0, 2.0, 4.0], "value": [0.0, 0.02, 0.0]}
    bb, (r,) = solve(Scene.from_dict(d))
    assert r.status[-1][0] > 0 and r.status[-1][len(ps.nodes1) // 2] == 0  # the ends touch first
    assert checks.violations(r, bb) == []


# --------------------------------------------------------------- bad input
def history_scene():
    """A valid scene using every history key."""
    d = pressed_block()
    del d["load"]
    d["steps"] = steps(("press", 2, 1.0), ("slide", 2, 2.0))
    d["amplitudes"] = {"cycle": {"time": [0.0, 1.0, 3.0], "value": [0.0, 1.0, 0.0]}}
    d["bodies"]["plate"]["displacement"][0]["step"] = "press"
    d["bodies"]["plate"]["temperature"] = [{"boundary": "top", "value": 100.0, "start": 20.0,
                                            "amplitude": "cycle"}]
    d["rigid"]["floor"]["temperature"] = {"value": 10.0, "step": "slide", "ramp": False}
    d["rigid"]["floor"]["motion"] = [{"ux": 0.001, "step": "slide"}]
    d["contact"]["pairs"][0]["interference"] = {"value": 0.001, "step": "press"}
    d["contact"]["pairs"][0]["gap"] = {"x": [0.0, 4.0], "value": [0.01, 0.02]}
    return d


def test_history_scene_is_valid():
    b, (r,) = solve(Scene.from_dict(history_scene()))
    assert r.increments == 4
    assert checks.violations(r, b) == []


def _set(path, value):
    def f(d):
        cur = d
        for k in path[:-1]:
            cur = cur[k]
        cur[path[-1]] = value
        return d
    return f


def _del(path):
    def f(d):
        cur = d
        for k in path[:-1]:
            cur = cur[k]
        del cur[path[-1]]
        return d
    return f


def _no_steps(d):
    d = pressed_block()
    d["bodies"]["plate"]["displacement"][0]["step"] = "press"
    return d


def _repeat_displacement(d):
    d["bodies"]["plate"]["displacement"].append(dict(d["bodies"]["plate"]["displacement"][0]))
    return d


BAD = [
    (_set(["steps"], []), "steps", "at least one step"),
    (_set(["steps"], {"name": "a", "increments": 2}), "steps", "array of tables"),
    (_del(["steps", 1, "increments"]), "steps[1].increments", "missing required key"),
    (_set(["steps", 0, "increments"], 0), "steps[0].increments", ">= 1"),
    (_set(["steps", 0, "increments"], 1.5), "steps[0].increments", "integer"),
    (_set(["steps", 1, "name"], "press"), "steps[1].name", "duplicate step name 'press'"),
    (_set(["steps", 0, "time"], 0.0), "steps[0].time", "> 0"),
    (_set(["steps", 0, "time"], -1.0), "steps[0].time", "> 0"),
    (_set(["steps", 0, "colour"], 1), "steps[0].colour", "unknown key"),
    (_set(["load"], {"increments": 3}), "load.increments", "not allowed with [[steps]]"),
    (_set(["amplitudes", "cycle", "time"], [0.0, 2.0, 1.0]), "amplitudes.cycle.time[2]",
     "must increase: 1 after 2"),
    (_set(["amplitudes", "cycle", "time"], [0.0, 0.0, 1.0]), "amplitudes.cycle.time[1]", "must increase"),
    (_set(["amplitudes", "cycle", "time"], []), "amplitudes.cycle.time", "at least 1"),
    (_set(["amplitudes", "cycle", "value"], [0.0, 1.0]), "amplitudes.cycle.value",
     "has 2 entries but time has 3"),
    (_del(["amplitudes", "cycle", "value"]), "amplitudes.cycle.value", "missing"),
    (_set(["amplitudes", "cycle", "reference"], "local"), "amplitudes.cycle.reference", "total, step"),
    (_set(["amplitudes", "ramp"], {"time": [0.0], "value": [1.0]}), "amplitudes.ramp", "preset"),
    (_set(["amplitudes", "cycle", "value"], [0.0, float("nan"), 0.0]), "amplitudes.cycle.value[1]", "finite"),
    (_set(["bodies", "plate", "displacement", 0, "step"], "pres"), "bodies.plate.displacement[0].step",
     "unknown step 'pres' (known: press, slide)"),
    (_set(["bodies", "plate", "temperature", 0, "amplitude"], "cylce"),
     "bodies.plate.temperature[0].amplitude", "unknown amplitude 'cylce' (known: ramp, constant, cycle)"),
    (_set(["bodies", "plate", "temperature", 0, "ramp"], True), "bodies.plate.temperature[0]",
     "give ramp or amplitude, not both"),
    (_set(["bodies", "plate", "temperature", 0, "start"], "20"), "bodies.plate.temperature[0].start", "number"),
    (_set(["bodies", "plate", "traction"], [{"boundary": "right", "tx": 1.0, "start": 0.5}]),
     "bodies.plate.traction[0].start", "pressure only"),
    (_repeat_displacement, "bodies.plate.displacement[1]", "repeats bodies.plate.displacement[0]"),
    (_no_steps, "bodies.plate.displacement[0].step", "the scene has no [[steps]]"),
    (_del(["rigid", "floor", "temperature", "value"]), "rigid.floor.temperature.value", "missing"),
    (_set(["rigid", "floor", "temperature_ramp"], False), "rigid.floor.temperature_ramp", "not allowed"),
    (_set(["rigid", "floor", "temperature", "step"], 2), "rigid.floor.temperature.step", "string"),
    (_set(["rigid", "floor", "motion"], [{}]), "rigid.floor.motion[0]", "ux, uy and/or rotation"),
    (_set(["rigid", "floor", "motion"], {"ux": 1e-3, "spin": 1.0}), "rigid.floor.motion.spin", "unknown key"),
    (_set(["rigid", "floor", "motion"], [{"ux": 1e-3, "step": "later"}]), "rigid.floor.motion[0].step",
     "unknown step 'later'"),
    (_set(["rigid", "floor", "motion"], [{"rotation": 1e-3, "center": [0.0]}]),
     "rigid.floor.motion[0].center", "2 numbers"),
    (_set(["contact", "pairs", 0, "interference"], -0.001), "contact.pairs[0].interference", ">= 0"),
    (_set(["contact", "pairs", 0, "interference"], {"step": "press"}), "contact.pairs[0].interference.value",
     "missing"),
    (_set(["contact", "pairs", 0, "gap"], {"x": [0.0, 4.0], "y": [0.0, 1.0], "value": [0.0, 0.0]}),
     "contact.pairs[0].gap", "exactly one of x, y, s"),
    (_set(["contact", "pairs", 0, "gap"], {"x": [4.0, 0.0], "value": [0.0, 0.0]}), "contact.pairs[0].gap.x[1]",
     "must increase"),
    (_set(["contact", "pairs", 0, "gap"], {"x": [0.0, 4.0], "value": [0.0]}), "contact.pairs[0].gap.value",
     "has 1 entries but x has 2"),
    (_set(["contact", "pairs", 0, "gap"], {"node": [1, 1], "value": [0.0, 0.0]}),
     "contact.pairs[0].gap.node[1]", "duplicate node 1"),
    (_set(["contact", "pairs", 0, "gap"], {"node": [-1], "value": [0.0]}), "contact.pairs[0].gap.node[0]", ">= 0"),
    (_set(["contact", "pairs", 0, "gap"], {"value": [0.0]}), "contact.pairs[0].gap", "exactly one"),
]


@pytest.mark.parametrize("mutate,key,words", BAD, ids=[f"{c[1]}-{i}" for i, c in enumerate(BAD)])
def test_bad_history_input_names_the_key(mutate, key, words):
    with pytest.raises(SceneError) as e:
        Scene.from_dict(mutate(history_scene()), "h.toml")
    assert e.value.key == key, str(e.value)
    assert words in e.value.reason, str(e.value)
    assert str(e.value).startswith(f"h.toml: {key}: ")


@pytest.mark.parametrize("gap,key,words", [
    ({"x": [1.0, 4.0], "value": [0.0, 0.0]}, "contact.pairs[0].gap.x", "covers [1, 4] but boundary"),
    ({"s": [0.0, 3.0], "value": [0.0, 0.0]}, "contact.pairs[0].gap.s", "covers [0, 3]"),
    ({"node": [0, 1], "value": [0.0, 0.0]}, "contact.pairs[0].gap.node", "missing"),
    ({"node": list(range(200, 209)), "value": [0.0] * 9}, "contact.pairs[0].gap.node",
     "not on boundary 'bottom'"),
])
def test_gap_tables_that_do_not_fit_the_boundary(gap, key, words):
    d = pressed_block()
    d["contact"]["pairs"][0]["gap"] = gap
    sc = Scene.from_dict(d, "g.toml")
    with pytest.raises(SceneError) as e:
        build_problem(sc)
    assert e.value.key == key and words in e.value.reason, str(e.value)


PATHS = []


def _paths(d, prefix=()):
    items = d.items() if isinstance(d, dict) else enumerate(d)
    for k, v in items:
        PATHS.append(prefix + (k,))
        if isinstance(v, (dict, list)):
            _paths(v, prefix + (k,))


_paths({k: history_scene()[k] for k in ("steps", "amplitudes", "rigid", "contact")})
_values = st.none() | st.booleans() | st.integers(-3, 3) | st.floats(allow_nan=True) | st.text(max_size=6) \
    | st.lists(st.floats(-2, 2), max_size=3) | st.dictionaries(st.sampled_from(["value", "x", "step"]),
                                                               st.integers(0, 2), max_size=2)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(PATHS), _values, st.booleans())
def test_random_history_edits_give_scene_errors(path, value, remove):
    d = history_scene()
    cur = d
    for k in path[:-1]:
        cur = cur[k]
    if remove:
        del cur[path[-1]]
    else:
        cur[path[-1]] = value
    try:
        Scene.from_dict(d, "r.toml")
    except SceneError as e:
        assert str(e).startswith("r.toml: ")


def test_scene_format_toml_snippets_parse():
    import re
    import tomllib

    from conftest import ROOT

    blocks = re.findall(r"```toml\n(.*?)```", (ROOT / "docs" / "scene_format.md").read_text(), re.S)
    assert len(blocks) >= 3
    for b in blocks:
        tomllib.loads(b)
