"""Command line: ``thermocontact {run,check,plot,show,paper,export,sweep}``.

Errors of the input or the solver (ThermocontactError, SceneError) and of the
file system (OSError) print a single line ``error: <message>`` to stderr and
exit with status 2; an interrupt (Ctrl-C) prints ``error: interrupted`` and
exits with 130; SIGTERM and SIGHUP are handled like Ctrl-C (the same clean-up:
no temporary folder is left, the lock of the output folder is released) and
print ``error: terminated by SIGTERM`` (``SIGHUP``), exiting with 128 + the
signal number: 143 and 129 (a signal that was ignored when the command started,
as under ``nohup``, stays ignored); any other exception (a bug) prints ``error: internal error:
<type>: <message>`` and exits with 1. When ``run``/``paper`` fail or are
interrupted with ``--out``, the line ends with what was written: case folders
are written atomically, so each ``mu_<label>/`` is complete or absent
(``nothing was written to DIR``, or ``only mu_0 was written to DIR (complete);
mu_0.1 was not``). ``--debug`` re-raises instead, with the traceback. A Python
warning prints one line ``warning: <message>`` to stderr.

``check`` runs everything but the solve (the scene read, the problem built
and set up: assembly, factorisation, condensation), so it fails exactly where
``run`` would before its first increment.
"""

from __future__ import annotations

import argparse
import signal
import sys
import textwrap
import threading
import warnings
from contextlib import contextmanager
from pathlib import Path
from typing import Sequence

from ._core import __version__
from ._core import ThermocontactError
from .errors import OutputError

SCENES = Path(__file__).resolve().parent / "scenes"
PAPER_SCENES = ("example1", "example2")


def _parser() -> argparse.ArgumentParser:
    dbg = argparse.ArgumentParser(add_help=False)
    dbg.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                     help="show tracebacks instead of one-line errors")
    p = argparse.ArgumentParser(
        prog="thermocontact", parents=[dbg],
        description="Thermo-mechanical frictional contact by linear complementarity.")
    p.add_argument("--version", action="version", version=f"thermocontact {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    r = sub.add_parser("run", parents=[dbg], help="solve a scene",
                       description="Solve every friction case of a scene. Without --out only a "
                                   "summary is printed.")
    r.add_argument("scene", type=Path, metavar="SCENE.toml")
    r.add_argument("--mu", action="append", metavar="MU",
                   help="friction coefficient replacing the scene's (repeatable)")
    r.add_argument("--out", type=Path, metavar="DIR", help="write DIR/mu_<mu>/ per case")
    r.add_argument("--method", choices=("lemke", "staggered", "penalty", "active_set", "enumeration"),
                   help="solution method replacing the scene's solver.method (docs/methods.md)")
    r.add_argument("--no-figures", action="store_true", help="write no PNG figures")
    r.add_argument("--fields-every", type=_every, metavar="N|last",
                   help="write the VTU files of every N-th increment and the last one, or of "
                        "the last one only (replacing the scene's output.fields_every)")
    r.add_argument("-v", "--verbose", action="store_true",
                   help="print one line per increment (pivots, restarts, statuses, residual, "
                        "time) after each case")
    r.set_defaults(func=_run)

    c = sub.add_parser("check", parents=[dbg], help="validate a scene and set its problem up",
                       description="Validate a scene, build its problem and set it up (assembly, "
                                   "factorisation, condensation): everything run does but solve.")
    c.add_argument("scene", type=Path, metavar="SCENE.toml")
    c.add_argument("--mu", action="append", metavar="MU",
                   help="friction coefficient replacing the scene's (repeatable), as for run")
    c.add_argument("--method", choices=("lemke", "staggered", "penalty"),
                   help="solution method replacing the scene's solver.method, as for run")
    c.set_defaults(func=_check)

    pl = sub.add_parser("plot", parents=[dbg], help="redraw the figures of a results folder",
                        description="Redraw the figures of a scene folder, of a folder of scene "
                                    "folders, or of a sweep folder (sweep.json).")
    pl.add_argument("dir", type=Path, metavar="DIR")
    pl.set_defaults(func=_plot)

    sh = sub.add_parser("show", parents=[dbg], help="print the summary of a results folder",
                        description="Print the summary table of a finished run: a case folder "
                                    "(mu_<mu>/), a scene folder, a folder of scene folders, or a "
                                    "sweep folder (sweep.json).")
    sh.add_argument("dir", type=Path, metavar="DIR")
    sh.add_argument("--increments", action="store_true",
                    help="also one line per increment of every case")
    sh.set_defaults(func=_show)

    pa = sub.add_parser("paper", parents=[dbg], help="run the paper's two examples",
                        description="Run example1 and example2 (all mu, all figures).")
    pa.add_argument("--out", type=Path, default=Path("results"), metavar="DIR",
                    help="output folder (default: results/)")
    pa.add_argument("-v", "--verbose", action="store_true",
                    help="print one line per increment after each case")
    pa.set_defaults(func=_paper)

    ex = sub.add_parser("export", parents=[dbg], help="write the scene for another FE code",
                        description="Write one CalculiX deck per friction case: DIR/mu_<mu>/<scene>.inp.")
    ex.add_argument("scene", type=Path, metavar="SCENE.toml")
    ex.add_argument("--calculix", type=Path, metavar="DIR", required=True, help="output folder")
    ex.set_defaults(func=_export)

    sw = sub.add_parser("sweep", parents=[dbg], help="run a parameter sweep (dask.distributed)",
                        description="Run every point of a sweep file as a dask task; write "
                                    "DIR/sweep.csv, DIR/sweep.json and DIR/points/<point>/.")
    sw.add_argument("sweep", type=Path, metavar="SWEEP.toml")
    sw.add_argument("--out", type=Path, metavar="DIR",
                    help="output folder (default: results/<sweep file name>)")
    where = sw.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="connect to a running dask scheduler (e.g. tcp://host:8786) instead "
                            "of starting a LocalCluster; its workers must see DIR")
    where.add_argument("--workers", type=int, metavar="N",
                       help="LocalCluster worker processes (default: one per core)")
    sw.add_argument("--resume", action="store_true",
                    help="skip points whose folder is complete; re-read their results")
    sw.add_argument("--no-figures", action="store_true", help="write no per-point PNG figures")
    sw.set_defaults(func=_sweep)
    return p


def _every(text: str) -> int | str:
    """``--fields-every``: an integer >= 1 or ``last``."""
    if text.strip().lower() == "last":
        return "last"
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1 or 'last', got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1 or 'last', got {n}")
    return n


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP arrived: raised in the main thread as Ctrl-C raises
    KeyboardInterrupt, so that every clean-up that runs for Ctrl-C runs for it too."""

    def __init__(self, signum: int) -> None:
        self.signum = int(signum)
        super().__init__(signal.Signals(signum).name)


@contextmanager
def _signals():
    """SIGTERM and SIGHUP raise :class:`Terminated` while the command runs (once:
    a second signal during the clean-up is ignored so that it finishes)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    raised = []

    def handler(signum, frame):
        if not raised:
            raised.append(signum)
            raise Terminated(signum)

    old = {}
    for name in ("SIGTERM", "SIGHUP"):
        sig = getattr(signal, name, None)
        if sig is None:
            continue
        try:
            if signal.getsignal(sig) is signal.SIG_IGN:
                continue  # e.g. SIGHUP under nohup: keep it ignored
            old[sig] = signal.signal(sig, handler)
        except (ValueError, OSError):
            pass
    try:
        yield
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)


def _warning_line(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"warning: {_one_line(message) if isinstance(message, BaseException) else ' '.join(str(message).split())}",
          file=sys.stderr if file is None else file)


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    debug = getattr(args, "debug", False)
    with warnings.catch_warnings(), _signals():
        warnings.showwarning = _warning_line
        return _main(args, debug)


def _main(args, debug: bool) -> int:
    try:
        return args.func(args)
    except (ThermocontactError, OSError) as e:
        if debug:
            raise
        print(f"error: {_one_line(e)}{_written(e)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as e:
        if debug:
            raise
        if isinstance(e, Terminated):
            print(f"error: terminated by {signal.Signals(e.signum).name}{_written(e)}",
                  file=sys.stderr)
            return 128 + e.signum
        print(f"error: interrupted{_written(e)}", file=sys.stderr)
        return 130
    except Exception as e:  # a bug: still one line, and what was written
        if debug:
            raise
        print(f"error: internal error: {type(e).__name__}: {_one_line(e)}{_written(e)} "
              "(please report it; --debug shows the traceback)", file=sys.stderr)
        return 1


def _one_line(e: BaseException) -> str:
    return " ".join(str(e).split()) or type(e).__name__


def _written(e: BaseException) -> str:
    """'; <what was written>' for an exception that ended a run with --out, else ''."""
    note = getattr(e, "thermocontact_written", None)
    return f"; {note}" if note else ""


def _written_note(out: Path, labels: Sequence[str], written: Sequence[Path]) -> str:
    from .files import case_dirname

    names = [case_dirname(lab) for lab in labels]
    done = [p.name for p in written]
    if not done:
        return f"nothing was written to {out}"
    missing = [n for n in names if n not in done]
    if not missing:
        return f"every case folder was written to {out} (complete); the scene figures were not"

    def were(xs):
        return f"{', '.join(xs)} {'was' if len(xs) == 1 else 'were'}"

    return f"only {were(done)} written to {out} (complete); {were(missing)} not"


# ---------------------------------------------------------------------------
def _run(args) -> int:
    _solve(args.scene, args.mu, args.out, figures=False if args.no_figures else None,
           method=args.method, verbose=args.verbose, fields_every=args.fields_every)
    return 0


def _scene(scene: Path, mu, method: str | None):
    """The scene with run's and check's overrides."""
    from .scene import load_scene

    sc = load_scene(scene)
    if mu is not None:
        sc = sc.with_mu(mu)
    if method is not None:
        sc = sc.with_values({"solver.method": method})
    return sc


def _solve(scene: Path, mu, out: Path | None, figures: bool | None, method: str | None = None,
           verbose: bool = False, fields_every: int | str | None = None) -> None:
    from .driver import run_scene

    sc = _scene(scene, mu, method)
    written: list[Path] = []

    def report(r, folder):
        if folder is not None:
            written.append(Path(folder))
        if verbose:
            from .show import increment_lines

            print("\n".join(increment_lines(r)))
        print(_case_line(r) + (f" -> {folder}" if folder else ""))

    try:
        run_scene(sc, out=out, figures=figures, fields_every=fields_every, on_case=report)
    except BaseException as e:
        if out is not None and not isinstance(e, OutputError):
            e.thermocontact_written = _written_note(out, sc.contact.friction.labels, written)
        raise


def _case_line(r) -> str:
    k0 = r.first_contact_increment
    s = [f"mu={r.mu_label}:"]
    if r.n_pairs:
        s.append("no contact" if k0 is None else f"first contact at increment {k0},")
        if k0 is not None:
            s.append(f"total normal force {r.total_normal_force[-1]:.6g} {r.force_unit}, "
                     f"peak pressure {r.peak_pressure:.6g} MPa at x = {r.peak_pressure_x:.6g} mm,")
            se = r.stick_extent()
            s.append("no stick zone at x = 0," if se is None else f"stick zone to x = {se:.6g} mm,")
    s.append(f"{int(r.pivots.sum())} pivots, {int(r.restarts.sum())} restarts")
    return " ".join(s)


def _check(args) -> int:
    from .driver import prepare_scene

    prep = prepare_scene(_scene(args.scene, args.mu, args.method))
    print(textwrap.fill(prep.built.summary(), width=88))
    t = prep.setup_timings
    stages = ", ".join(f"{k} {1e3 * v:.3g} ms" for k, v in t.items())
    sets = prep.layout.sets if prep.layout is not None else ()
    where = "; ".join(f"{s.label}: {len(s.pairs)} {'mortar ' if s.discretization == 'mortar' else ''}"
                      f"pairs along {s.body_name}.{s.boundary}" for s in sets if s.boundary)
    print(textwrap.fill(f"Set up in {1e3 * sum(t.values()):.3g} ms ({stages}); "
                        + (f"contact lines {where}; " if where else "")
                        + "ready to solve.", width=88))
    return 0


def _plot(args) -> int:
    from .plots import plot_dir

    files = plot_dir(args.dir)
    print(f"{len(files)} figures redrawn under {args.dir}")
    return 0


def _show(args) -> int:
    from .show import show_dir

    print(show_dir(args.dir, increments=args.increments))
    return 0


def _paper(args) -> int:
    for name in PAPER_SCENES:
        out = args.out / name
        print(f"{name}:")
        _solve(SCENES / f"{name}.toml", None, out, figures=True, verbose=args.verbose)
        print(f"figures in {out}")
    return 0


def _export(args) -> int:
    from .export_calculix import export_command

    return export_command(args.scene, args.calculix)


def _sweep(args) -> int:
    from .sweep import load_sweep, run_sweep

    if args.workers is not None and args.workers < 1:
        print(f"error: --workers must be >= 1, got {args.workers}", file=sys.stderr)
        return 2
    sweep = load_sweep(args.sweep)
    try:
        import dask.distributed  # noqa: F401
    except ImportError as e:
        print(f"error: thermocontact sweep needs dask.distributed ({e}); "
              "install it with: pip install 'thermocontact[sweep]'", file=sys.stderr)
        return 2
    out = args.out if args.out is not None else Path("results") / args.sweep.stem
    run = run_sweep(sweep, out, scheduler=args.scheduler, workers=args.workers,
                    resume=args.resume, figures=False if args.no_figures else None)
    for r in run.failed:
        print(f"warning: point {r['point']}: {r['error_class']}: {r['error']}", file=sys.stderr)
    where = (f"{run.workers} worker{'s' if run.workers != 1 else ''}" if run.workers
             else "no tasks")
    print(f"{sweep.name}: {len(run.rows)} points, {len(run.solved)} solved, {len(run.failed)} "
          f"failed ({len(run.resumed)} resumed, {len(run.submitted)} run on {where}) in "
          f"{run.wall_s:.1f} s -> {out / 'sweep.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
