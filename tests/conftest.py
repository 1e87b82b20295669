"""Shared test set-up.

If the compiled extension ``thermocontact._core`` is not importable (not built
yet), the test double in ``fakecore.py`` is registered in its place so that
the pure-Python layer (scene validation, pairing geometry, output writers,
CLI plumbing) can still be tested. Tests that need real physics use
``requires_core`` and are skipped against the double.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "python" / "thermocontact" / "scenes"
sys.path.insert(0, str(Path(__file__).resolve().parent))

try:
    import thermocontact  # noqa: F401
except ModuleNotFoundError as e:
    if e.name == "thermocontact":
        sys.path.insert(0, str(ROOT / "python"))
    elif e.name != "thermocontact._core":
        raise
    try:
        import thermocontact  # noqa: F401
    except ModuleNotFoundError as e2:
        if e2.name != "thermocontact._core":
            raise
        import fakecore

        sys.modules["thermocontact._core"] = fakecore
        importlib.import_module("thermocontact")

from thermocontact import _core  # noqa: E402

REAL_CORE = not getattr(_core, "FAKE", False)
requires_core = pytest.mark.skipif(not REAL_CORE, reason="needs the compiled thermocontact._core")


def pytest_report_header(config):
    return f"thermocontact._core: {'compiled' if REAL_CORE else 'test double (tests/fakecore.py)'}"
