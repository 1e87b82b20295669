"""Command line: ``thermocontact {run,check,plot,paper}``.

Errors of the input or the solver (ThermocontactError, SceneError) and of the
file system (OSError) print a single line ``error: <message>`` to stderr and
exit with status 2; ``--debug`` re-raises them with the traceback instead.
"""

from __future__ import annotations

import argparse
import sys
import textwrap
from pathlib import Path
from typing import Sequence

from . import __version__
from ._core import ThermocontactError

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
    r.add_argument("--no-figures", action="store_true", help="write no PNG figures")
    r.set_defaults(func=_run)

    c = sub.add_parser("check", parents=[dbg], help="validate a scene and build its problem",
                       description="Validate a scene and build the problem without solving.")
    c.add_argument("scene", type=Path, metavar="SCENE.toml")
    c.set_defaults(func=_check)

    pl = sub.add_parser("plot", parents=[dbg], help="redraw the figures of a results folder")
    pl.add_argument("dir", type=Path, metavar="DIR")
    pl.set_defaults(func=_plot)

    pa = sub.add_parser("paper", parents=[dbg], help="run the paper's two examples",
                        description="Run example1 and example2 (all mu, all figures).")
    pa.add_argument("--out", type=Path, default=Path("results"), metavar="DIR",
                    help="output folder (default: results/)")
    pa.set_defaults(func=_paper)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    debug = getattr(args, "debug", False)
    try:
        return args.func(args)
    except (ThermocontactError, OSError) as e:
        if debug:
            raise
        msg = " ".join(str(e).split()) or type(e).__name__
        print(f"error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        if debug:
            raise
        print("error: interrupted", file=sys.stderr)
        return 130


# ---------------------------------------------------------------------------
def _run(args) -> int:
    _solve(args.scene, args.mu, args.out, figures=False if args.no_figures else None)
    return 0


def _solve(scene: Path, mu, out: Path | None, figures: bool | None) -> None:
    from .driver import run_scene

    def report(r, folder):
        print(_case_line(r) + (f" -> {folder}" if folder else ""))
        bad = r.thermal_violations
        if bad.any():
            ks = ", ".join(str(k + 1) for k in bad.nonzero()[0])
            print(f"warning: mu={r.mu_label}: body 1 is not the hot side at some closed pairs "
                  f"(increments {ks}); the thermal complementarity assumes it is",
                  file=sys.stderr)

    run_scene(scene, mu=mu, out=out, figures=figures, on_case=report)


def _case_line(r) -> str:
    k0 = r.first_contact_increment
    s = [f"mu={r.mu_label}:"]
    if r.n_pairs:
        s.append("no contact" if k0 is None else f"first contact at increment {k0},")
        if k0 is not None:
            s.append(f"total normal force {r.total_normal_force[-1]:.6g} N/mm, "
                     f"peak pressure {r.peak_pressure:.6g} MPa at x = {r.peak_pressure_x:.6g} mm,")
            se = r.stick_extent()
            s.append("no stick zone at x = 0," if se is None else f"stick zone to x = {se:.6g} mm,")
    s.append(f"{int(r.pivots.sum())} pivots, {int(r.restarts.sum())} restarts")
    return " ".join(s)


def _check(args) -> int:
    from .build import build
    from .scene import load_scene

    built = build(load_scene(args.scene))
    print(textwrap.fill(built.summary(), width=88))
    return 0


def _plot(args) -> int:
    from .plots import plot_dir

    files = plot_dir(args.dir)
    print(f"{len(files)} figures redrawn under {args.dir}")
    return 0


def _paper(args) -> int:
    for name in PAPER_SCENES:
        out = args.out / name
        print(f"{name}:")
        _solve(SCENES / f"{name}.toml", None, out, figures=True)
        print(f"figures in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
