"""Hypothesis tests for malformed scenes beyond tests/test_scene.py: what
passes validation must also build and set up with nothing but typed errors.

tests/test_scene.py checks that random mutations of a scene give SceneError
*or* a valid Scene; here a valid Scene goes on through ``build`` and
``Problem.setup``, where huge numbers used to escape as OverflowError or
abort the process. Also: huge integers at every integer key, unicode and
odd keys at every level, and wrong nesting of whole sections.
"""

from __future__ import annotations

import copy

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from test_scene import GOOD, PATHS, values
from thermocontact import SceneError, ThermocontactError
from thermocontact.build import build_problem
from thermocontact.scene import Scene

INT_KEYS = [("bodies", "plate", "mesh", "nx"), ("bodies", "base", "mesh", "ny"),
            ("load", "increments"), ("solver", "max_pivots"), ("solver", "max_restarts"),
            ("bodies", "plate", "gauss")]


def good():
    return copy.deepcopy(GOOD)


def put(d, path, value):
    cur = d
    for k in path[:-1]:
        cur = cur[k]
    cur[path[-1]] = value


def build_and_setup(d):
    """Scene -> build -> setup; only SceneError / ThermocontactError may come out."""
    try:
        s = Scene.from_dict(d, "h.toml")
    except SceneError as e:
        assert str(e).startswith("h.toml: ")
        return "scene"
    try:
        built = build_problem(s)
        built.problem.setup()
    except ThermocontactError as e:
        assert type(e) is not ThermocontactError, f"internal error: {e}"
        return type(e).__name__
    return "ok"


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(INT_KEYS), st.integers(min_value=2**31, max_value=10**40))
def test_huge_integers_are_scene_errors_naming_the_key(path, n):
    d = good()
    put(d, path, n)
    with pytest.raises(SceneError) as e:
        Scene.from_dict(d, "h.toml")
    assert e.value.key == ".".join(path) and "must be <=" in e.value.reason


big_numbers = (st.floats(min_value=1e100, max_value=1e308) | st.floats(min_value=1e-308, max_value=1e-100)
               | st.floats(min_value=-1e308, max_value=-1e100) | st.integers(-10**40, 10**40))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(PATHS), big_numbers | values), min_size=1, max_size=2))
def test_valid_scenes_build_and_set_up_with_typed_errors_only(edits):
    d = good()
    for path, value in edits:
        try:
            put(d, path, value)
        except (KeyError, IndexError, TypeError):
            continue  # an earlier edit replaced the parent
    build_and_setup(d)


keys = st.text(min_size=0, max_size=8)  # unicode, empty, quotes, dots, newlines


@settings(max_examples=150, deadline=None)
@given(st.sampled_from([p for p in PATHS if isinstance(p[-1], str)]), keys, values)
def test_unknown_unicode_keys_are_scene_errors(path, key, value):
    d = good()
    cur = d
    for k in path[:-1]:
        cur = cur[k]
    if not isinstance(cur, dict) or key in cur:
        return
    cur[key] = value
    try:
        Scene.from_dict(d, "h.toml")
    except SceneError as e:
        assert str(e).startswith("h.toml: ")
        return
    # accepted only where names are free: materials, bodies, rigid bodies
    assert path[0] in ("materials", "bodies", "rigid") and len(path) == 2, (path, key)


SECTIONS = ["scene", "materials", "bodies", "rigid", "contact", "load", "solver", "output"]


@settings(max_examples=100, deadline=None)
@given(st.sampled_from(SECTIONS), st.sampled_from(SECTIONS), st.booleans())
def test_wrong_nesting_of_sections(a, b, wrap):
    """A section moved inside another, or wrapped in a list: SceneError, never a traceback."""
    d = good()
    if a == b:
        return
    moved = d.pop(a)
    d[b] = {a: moved} if not wrap else [d.get(b)]
    build_and_setup(d)
