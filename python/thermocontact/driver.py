"""Run a scene: build the problem once, solve it once per friction coefficient."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Callable, Sequence

from .build import Built, BuiltProblem, build, build_problem  # noqa: F401  (Built, build: re-exported)
from .errors import OutputError
from .results import MeshInfo, Results
from .scene import Scene, load_scene

__all__ = ["run_scene", "check_output_dir"]


def run_scene(scene_or_path: Scene | str | Path,
              mu: float | str | Sequence[float | str] | None = None,
              out: str | Path | None = None,
              progress: bool | None = None, *,
              figures: bool | None = None,
              fields: bool | None = None,
              on_case: Callable[[Results, Path | None], None] | None = None) -> list[Results]:
    """Solve every friction case of a scene and return one :class:`Results` each.

    ``mu`` replaces the scene's friction coefficients (strings keep their text
    as the folder label). ``out``: write ``out/mu_<label>/`` per case (as soon
    as it is solved) and the multi-mu figures into ``out``. ``progress``: a tqdm
    bar over the cases; None shows it on a TTY once the run lasts over a second.
    ``figures``/``fields`` override the scene's ``[output]`` switches.
    ``on_case(results, folder)`` is called after each case.

    An ``out`` that cannot be written raises :class:`OutputError` before
    anything is built or solved; nothing is created until the first case is
    solved, and each case folder appears complete or not at all."""
    if out is not None:
        check_output_dir(out)
    scene = scene_or_path if isinstance(scene_or_path, Scene) else load_scene(scene_or_path)
    if mu is not None:
        scene = scene.with_mu(mu)
    figures = scene.output.figures if figures is None else figures
    fields = scene.output.fields if fields is None else fields

    built: BuiltProblem = build_problem(scene)
    # setup() also reports non-timing facts (e.g. 'thermal': bool): keep the seconds
    setup_t = {k: v for k, v in built.problem.setup().items() if isinstance(v, float)}
    meshes = {b.name: MeshInfo.from_core(b.mesh) for b in built.bodies}
    fr = scene.contact.friction
    cases = list(zip(fr.mu, fr.labels))

    bar = _progress(cases, progress, scene.name)
    results = []
    try:
        for m, label in bar:
            if hasattr(bar, "set_postfix_str"):
                bar.set_postfix_str(f"mu={label}")
            data = built.problem.solve(m, built.increments, scene.solver.options(), history=built.history)
            r = Results(data, scene.name, meshes, mu_label=label, setup_timings=setup_t,
                        profiles=scene.output.profiles)
            folder = None
            if out is not None:
                from .output import write_case

                folder = write_case(r, out, fields=fields, figures=figures)
            results.append(r)
            if on_case is not None:
                if hasattr(bar, "external_write_mode"):
                    with bar.external_write_mode():  # keep printed lines off the bar
                        on_case(r, folder)
                else:
                    on_case(r, folder)
    finally:
        if hasattr(bar, "close"):
            bar.close()
    if out is not None and figures:
        from .plots import scene_figures

        scene_figures(results, Path(out))
    return results


def _progress(cases: list, progress: bool | None, name: str):
    if progress is False or (progress is None and not sys.stderr.isatty()):
        return cases
    from tqdm import tqdm

    # delay: a run that finishes within a second draws no bar at all
    return tqdm(cases, desc=name, unit="case", delay=0.0 if progress else 1.0,
                file=sys.stderr, leave=False)


def check_output_dir(out: str | Path) -> None:
    """Raises :class:`OutputError` unless ``out`` is, or can be created as, a
    writable folder; creates nothing. (Permission bits do not bind root, so a
    read-only folder is only caught for other users or on read-only mounts.)"""
    p = Path(out)
    if p.exists() and not p.is_dir():
        raise OutputError(out, "it exists and is not a folder")
    anc = p
    while not anc.exists():
        if anc.is_symlink():
            raise OutputError(out, f"'{anc}' is a dangling symbolic link")
        if anc.parent == anc:
            break
        anc = anc.parent
    if not anc.is_dir():
        raise OutputError(out, f"'{anc}' is not a folder")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise OutputError(out, f"'{anc}' is not writable")
