"""The short soak: 50 random scenes end to end, no defects.

The full soak is ``python benchmarks/soak.py`` (1000 scenes, report in
docs/robustness.md); this runs the same generator and checks in-process on a
fixed range of seeds. A defect is a crash, an untyped exception, the base
ThermocontactError of a caught panic, or a violated invariant of a solved
scene (residual, Coulomb, stick/slip/open consistency, thermal continuity,
equilibrium); a typed error is an accepted outcome.
"""

from __future__ import annotations

import importlib.util
import time

import pytest

from conftest import ROOT

SEEDS = range(10_000, 10_050)


def _load_soak():
    spec = importlib.util.spec_from_file_location("soak", ROOT / "benchmarks" / "soak.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def cases():
    soak = _load_soak()
    t0 = time.perf_counter()
    out = [soak.run_case(s) for s in SEEDS]
    return out, time.perf_counter() - t0


def test_short_soak_has_no_defects(cases):
    out, seconds = cases
    defects = [c for c in out if c["outcome"] == "defect"]
    report = "\n".join(f"seed {c['seed']} ({c['scene']}): {c.get('defect')} "
                       f"{c.get('error_class', '')} {c.get('message', '')} "
                       f"{c.get('violations', [''])[:3]}" for c in defects)
    assert not defects, f"{len(defects)} defects (re-run one: python benchmarks/soak.py --case SEED):\n{report}"
    solved = sum(c["outcome"] == "solved" for c in out)
    assert solved >= len(out) // 2, f"only {solved} of {len(out)} scenes solved"
    assert seconds < 60.0


def test_short_soak_outcomes_are_classified(cases):
    out, _ = cases
    assert all(c["outcome"] in ("solved", "typed error", "defect") for c in out)
    for c in out:
        if c["outcome"] == "typed error":
            assert c["error_class"] != "ThermocontactError" and c["message"]


def test_short_soak_has_no_false_verification_alarms(cases):
    """VerificationError must not reject a solution that satisfies every check (as it
    did on solvable scenes with round-off entries in r)."""
    out, _ = cases
    fa = [c["seed"] for c in out if c.get("false_alarm")]
    assert not fa, f"VerificationError rejected a valid solution at seeds {fa}"


#: soak scenes (benchmarks/soak.py seeds) that the default chain once refused and
#: that have a verified state: 1, 273, 299 and 592 have increments only the status
#: search finds (the assignments nearest the previous statuses, or Newton per
#: assignment with a conductance law); 226 the active set's Newton with the law
#: continued below P = 0; 316, 429, 515 and 949 the conductance iteration, its
#: statuses read only where a linear law uses them and its change at the
#: pressures' round-off floor (949 also the thermal forces' round-off at a free
#: body's supports)
SOLVED_SINCE = (1, 226, 273, 299, 316, 429, 515, 592, 949)


@pytest.mark.parametrize("seed", SOLVED_SINCE)
def test_once_refused_soak_scenes_solve_and_pass_every_check(seed):
    c = _load_soak().run_case(seed)
    assert c["outcome"] == "solved", (c.get("error_class"), c.get("message"), c.get("violations"))


def test_the_last_barber_case_solves_with_a_pressure_dependent_conductance():
    """docs/robustness.md's conductance rerun: every CyclingError proven to be Barber's
    paradox with perfect contact solves with h = h0 (p/p0); seed 817 was the last one
    (found by the status search with Newton per assignment)."""
    soak = _load_soak()
    (row,) = soak.conductance_rerun([{"seed": 817, "error_class": "CyclingError", "verdict": "proven",
                                      "families": []}])
    assert row["outcome"] == "solved", row.get("message")
