"""Run a scene: build the problem once, set it up once, solve it once per
friction coefficient.

:func:`prepare_scene` is everything but the solve (the scene's problem built,
assembled, factorised and condensed, the contact layout found): what
``thermocontact check`` runs and what :func:`run_scene` starts with, so both
report the same errors.

Progress: the core reports an increment only when its ``Problem.solve`` has
an ``on_increment`` callback (then the bar advances per increment); until it
has, the bar advances by a whole case when it is solved and shows the time
spent on the current one, and off a terminal a line goes to stderr every
:data:`HEARTBEAT_S` seconds of a case that is still solving.
"""

from __future__ import annotations

import inspect
import os
import sys
import threading
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

from .build import Built, BuiltProblem, build, build_problem  # noqa: F401  (Built, build: re-exported)
from .contact_line import ContactLayout, contact_layout
from .errors import OutputError
from .results import MeshInfo, Results
from .scene import Scene, load_scene

__all__ = ["run_scene", "check_output_dir", "prepare_scene", "Prepared", "layout_of",
           "HEARTBEAT_S"]

#: seconds between the progress lines printed off a terminal
HEARTBEAT_S = 10.0


@dataclass(eq=False)
class Prepared:
    """A scene ready to solve: the built problem (set up), the stage times of
    ``Problem.setup``, the meshes and the contact layout."""

    scene: Scene
    built: BuiltProblem
    setup_timings: dict[str, float]
    meshes: dict[str, MeshInfo]
    layout: ContactLayout | None

    @property
    def cases(self) -> list[tuple[float, str]]:
        fr = self.scene.contact.friction
        return list(zip(fr.mu, fr.labels))

    def results(self, data: dict, label: str) -> Results:
        sc = self.scene
        data = {**data, "initial_overclosure": self.built.initial_overclosure()}
        return Results(data, sc.name, self.meshes, mu_label=label, setup_timings=self.setup_timings,
                       profiles=sc.output.profiles, layout=self.layout,
                       scene_fingerprint=sc.fingerprint,
                       formulations={b.name: b.formulation for b in sc.bodies})


def prepare_scene(scene: Scene) -> Prepared:
    """Build the scene's problem and set it up (assembly, factorisation,
    condensation): every check short of solving."""
    built: BuiltProblem = build_problem(scene)
    # setup() may also report non-timing facts (e.g. 'thermal': bool): keep the seconds
    setup_t = {k: v for k, v in built.problem.setup().items() if isinstance(v, float)}
    meshes = {b.name: MeshInfo.from_core(b.mesh) for b in built.bodies}
    warn_overclosure(built)
    return Prepared(scene, built, setup_t, meshes, layout_of(built, meshes))


#: An initial overlap above this elastic strain (overlap over the smaller body's
#: size) is reported as a warning: beyond the yield strain of most metals, so
#: rarely meant (a shrink fit is ~1e-3).
OVERCLOSURE_WARNING_STRAIN = 2e-3


def warn_overclosure(built: BuiltProblem) -> None:
    """A warning per pair set that starts overclosed by more than
    :data:`OVERCLOSURE_WARNING_STRAIN` of its smaller body (summary.json's
    ``initial_overclosure`` has every set's numbers)."""
    for label, o in built.initial_overclosure().items():
        if o["strain"] > OVERCLOSURE_WARNING_STRAIN:
            what = f"{o['mm']:.4g} mm at pair {o['index']}" if o["mm"] > 0 else "0 mm"
            if o["interference"]:
                what += f", plus an interference of {o['interference']:.4g} mm"
            warnings.warn(f"{built.scene.source}: pair set {label} starts overclosed ({what}): a strain of "
                          f"{o['strain']:.2%} of the smaller body to resolve, above "
                          f"{OVERCLOSURE_WARNING_STRAIN:.1%}; intended (a shrink fit)? Otherwise check the "
                          "bodies' positions and the gaps' sign", stacklevel=3)


def layout_of(built: BuiltProblem, meshes: dict[str, MeshInfo]) -> ContactLayout | None:
    """Where the built problem's pairs lie (None if its pair sets do not account
    for every pair of the problem)."""
    if sum(len(ps.nodes1) for ps in built.pairs) != built.problem.n_pairs:
        return None
    return contact_layout([meshes[b.name] for b in built.bodies], [b.name for b in built.bodies],
                          [(ps.body1, ps.nodes1, ps.label, ps.discretization) for ps in built.pairs])


def run_scene(scene_or_path: Scene | str | Path,
              mu: float | str | Sequence[float | str] | None = None,
              out: str | Path | None = None,
              progress: bool | None = None, *,
              figures: bool | None = None,
              fields: bool | None = None,
              fields_every: int | str | None = None,
              on_case: Callable[[Results, Path | None], None] | None = None) -> list[Results]:
    """Solve every friction case of a scene and return one :class:`Results` each.

    ``mu`` replaces the scene's friction coefficients (strings keep their text
    as the folder label). ``out``: write ``out/mu_<label>/`` per case (as soon
    as it is solved) and the multi-mu figures into ``out``. ``progress``: a tqdm
    bar over the increments of every case; None shows it on a TTY once the run
    lasts over a second, and off a TTY prints a line every :data:`HEARTBEAT_S`
    seconds of a long case; False shows nothing.
    ``figures``/``fields``/``fields_every`` override the scene's ``[output]``
    settings (``fields_every``: the VTU files of every N-th increment and the
    last, or ``"last"``). ``on_case(results, folder)`` is called after each case.

    An ``out`` that cannot be written raises :class:`OutputError` before
    anything is built or solved, and so does one that another run is writing
    into (:class:`~thermocontact.errors.OutputBusyError`): the run holds
    ``out``'s lock (``out/.thermocontact.lock``, :class:`~thermocontact.files.output_lock`)
    from before the set-up to the end, and a run that wrote nothing leaves
    nothing (not even ``out`` if it created it). Each case folder appears
    complete or not at all; files in it that the tool did not write survive a
    rerun."""
    if out is not None:
        check_output_dir(out)
    scene = scene_or_path if isinstance(scene_or_path, Scene) else load_scene(scene_or_path)
    if mu is not None:
        scene = scene.with_mu(mu)
    if out is None:
        return _run(scene, None, figures, fields, fields_every, progress, on_case)
    from .files import case_dirname, check_case_target, output_lock

    with output_lock(out):
        for label in scene.contact.friction.labels:
            check_case_target(Path(out) / case_dirname(label))
        return _run(scene, Path(out), figures, fields, fields_every, progress, on_case)


def _run(scene: Scene, out: Path | None, figures: bool | None, fields: bool | None,
         fields_every: int | str | None, progress: bool | None,
         on_case: Callable[[Results, Path | None], None] | None) -> list[Results]:
    figures = scene.output.figures if figures is None else figures
    fields = scene.output.fields if fields is None else fields
    every = scene.output.fields_every if fields_every is None else fields_every

    prep = prepare_scene(scene)
    cases = prep.cases
    n = prep.built.increments
    bar = _Progress(scene.name, len(cases), n, progress)
    results = []
    try:
        for m, label in cases:
            with bar.case(label) as on_increment:
                data = _solve(prep, m, on_increment)
            r = prep.results(data, label)
            folder = None
            if out is not None:
                from .output import write_case

                folder = write_case(r, out, fields=fields, figures=figures, fields_every=every)
            results.append(r)
            if on_case is not None:
                with bar.printing():
                    on_case(r, folder)
    finally:
        bar.close()
    if out is not None and figures:
        from .plots import scene_figures

        scene_figures(results, out)
    return results


def _solve(prep: Prepared, mu: float, on_increment: Callable | None) -> dict:
    """One friction case: the core's solve dict."""
    sc = prep.scene
    live = on_increment is not None and core_reports_increments(prep.built.problem)
    kw = {"on_increment": on_increment} if live else {}
    return prep.built.problem.solve(mu, prep.built.increments, sc.solver.options(),
                                    history=prep.built.history, **kw)


def core_reports_increments(problem: Any) -> bool:
    """Whether ``problem.solve`` takes an ``on_increment`` callback."""
    try:
        return "on_increment" in inspect.signature(problem.solve).parameters
    except (TypeError, ValueError):
        return False


class _Progress:
    """Progress over the increments of every case (see the module docstring)."""

    def __init__(self, name: str, n_cases: int, increments: int, progress: bool | None) -> None:
        self.name, self.n = name, increments
        tty = sys.stderr.isatty()
        self.bar = None
        self.heartbeat = progress is None and not tty
        if progress or (progress is None and tty):
            from tqdm import tqdm

            # delay: a run that finishes within a second draws no bar at all
            self.bar = tqdm(total=n_cases * increments, desc=name, unit="increment",
                            delay=0.0 if progress else 1.0, file=sys.stderr, leave=False)

    def case(self, label: str):
        return _Case(self, label)

    def printing(self):
        """Keep printed lines off the bar."""
        if self.bar is not None:
            return self.bar.external_write_mode()
        from contextlib import nullcontext

        return nullcontext()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


class _Case:
    def __init__(self, p: _Progress, label: str) -> None:
        self.p, self.label = p, label
        self.done = 0
        self.stop = threading.Event()
        self.thread: threading.Thread | None = None

    def __enter__(self) -> Callable | None:
        self.t0 = time.perf_counter()
        self.start = self.p.bar.n if self.p.bar is not None else 0
        if self.p.bar is None and not self.p.heartbeat:
            return None
        self.thread = threading.Thread(target=self._tick, daemon=True)
        self.thread.start()
        return self._on_increment

    def _on_increment(self, k: int, n: int, *_: Any) -> None:
        """Called by a core that reports increments (k of n, 1-based)."""
        self.done = int(k)
        if self.p.bar is not None:
            self.p.bar.update(self.start + self.done - self.p.bar.n)

    def _status(self) -> str:
        el = time.perf_counter() - self.t0
        what = (f"increment {self.done}/{self.p.n}" if self.done else f"solving {self.p.n} increments")
        return f"mu={self.label}: {what}, {el:.0f} s"

    def _tick(self) -> None:
        beat = HEARTBEAT_S
        while not self.stop.wait(0.5):
            if self.p.bar is not None:
                self.p.bar.set_postfix_str(self._status(), refresh=True)
            elif time.perf_counter() - self.t0 >= beat:
                print(f"{self.p.name}: {self._status()}", file=sys.stderr, flush=True)
                beat += HEARTBEAT_S

    def __exit__(self, et, ev, tb) -> bool:
        self.stop.set()
        if self.thread is not None:
            self.thread.join()
        if self.p.bar is not None and et is None:
            self.p.bar.update(self.start + self.p.n - self.p.bar.n)
            self.p.bar.set_postfix_str(f"mu={self.label}")
        return False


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
