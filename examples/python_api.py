"""Build a scene in Python, solve it for two friction coefficients and plot the result.

A 10 x 5 mm steel block (half model, x = 0 symmetry), heated on top to 100 degC
and pushed 2 microns down there, rests on a rigid plane held at 0 degC: heat
flows where the block touches the plane, and friction holds back the thermal
expansion. Run from the repository root:

    python examples/python_api.py
"""

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from thermocontact import run_scene
from thermocontact.scene import Scene

scene = Scene.from_dict({
    "scene": {"name": "heated_block", "description": "block on a cold rigid plane"},
    "materials": {"steel": {"E": 206000.0, "nu": 0.3, "k": 0.052, "alpha": 1.7e-5}},
    "bodies": {
        "block": {
            "material": "steel",
            "mesh": {"type": "rectangle", "x": [0.0, 10.0], "y": [0.0, 5.0], "nx": 10, "ny": 5},
            "displacement": [{"boundary": "left", "x": 0.0},                         # symmetry
                             {"boundary": "top", "y": -2e-3, "ramp": True}],         # mm
            "temperature": [{"boundary": "top", "value": 100.0}],                    # degC, ramped
        },
    },
    "rigid": {"floor": {"shape": "plane", "point": [0.0, 0.0], "normal": [0.0, 1.0],
                        "temperature": 0.0}},
    "contact": {"pairs": [{"body1": "block", "boundary1": "bottom", "rigid": "floor"}],
                "friction": {"mu": [0.0, 0.3]}},
    "load": {"increments": 5},
})

out = Path("results") / "python_api"
results = run_scene(scene, out=out)  # also writes out/mu_*/ and the figures

fig = Figure(figsize=(6, 4), layout="constrained")
ax = fig.add_subplot()
for r in results:
    o = np.argsort(r.pair_x)
    ax.plot(r.pair_x[o], r.pressure[-1][o], "o-", label=f"mu = {r.mu_label}")
    print(f"mu = {r.mu_label}: total normal force {r.total_normal_force[-1]:.4g} N/mm, "
          f"peak pressure {r.peak_pressure:.4g} MPa at x = {r.peak_pressure_x:.3g} mm")
ax.set_xlabel("x (mm)")
ax.set_ylabel("contact pressure (MPa)")
ax.legend()
fig.savefig(out / "api_pressure.png", dpi=120)
print(f"figures in {out}")
