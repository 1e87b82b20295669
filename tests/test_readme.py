"""The README's Python example runs and gives Example 1's pressure profile."""

import re

import numpy as np

from conftest import ROOT


def test_readme_example_runs():
    code = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)[0]
    ns: dict = {}
    exec(compile(code.replace("print(", "_ = ("), "README.md", "exec"), ns)
    res = ns["res"]
    assert isinstance(res, ns["tc"].Results)
    for p in (res.pressure[-1], res.pressure_lumped[-1]):
        assert p.shape == (17,) and np.all(p > 150.0) and p[-1] == p.max()


def test_python_api_example_runs(tmp_path, monkeypatch):
    """examples/python_api.py is an example and a test: it solves, writes and plots."""
    import runpy

    monkeypatch.chdir(tmp_path)
    runpy.run_path(str(ROOT / "examples" / "python_api.py"), run_name="__main__")
    out = tmp_path / "results" / "python_api"
    assert sorted(p.name for p in out.glob("mu_*")) == ["mu_0.0", "mu_0.3"]
    assert list(out.glob("*.png"))
