"""The README's Python example runs and gives Example 1's pressure profile."""

import re

import numpy as np

from conftest import ROOT


def test_readme_example_runs():
    code = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)[0]
    ns: dict = {}
    exec(compile(code.replace("print(", "_ = ("), "README.md", "exec"), ns)
    p = ns["res"]["pressure"][-1]
    assert p.shape == (17,) and np.all(p > 150.0) and p[-1] == p.max()
