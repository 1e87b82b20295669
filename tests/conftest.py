"""Shared test set-up: every test runs against the compiled core.

Install the package first (``pip install ".[test]"`` or ``bash .ci/run``); a
source checkout without the built extension is an error, not a skip.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "python" / "thermocontact" / "scenes"
sys.path.insert(0, str(Path(__file__).resolve().parent))

try:
    from thermocontact import _core  # noqa: F401
except ModuleNotFoundError as e:  # pragma: no cover - set-up error
    raise RuntimeError("thermocontact is not installed: run `pip install .[test]` (or `bash .ci/run`) first") from e


def pytest_report_header(config):
    return f"thermocontact._core {_core.__version__}"
