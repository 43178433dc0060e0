"""The `hexapod` command (also `python -m hexapod`).

    hexapod study circle [--profile trapezoid|scurve] [--machine FILE] [--radius M]
                         [--samples N] --out DIR
    hexapod study friction [--profile trapezoid|scurve] [--machine FILE] [--radius M]
                           [--samples N] [--coefficient MU] [--ball-radius M] --out DIR

`study circle` runs the section 9.1 study (Fig. 8, `hexapod.studies.circle_study`) and
writes DIR/fig8.csv; `study friction` runs the section 10.1 study (Fig. 10,
`hexapod.studies.friction.friction_study`) and writes DIR/fig10.csv. With matplotlib
(`pip install "hexapod[plot]"`) each also draws its figure (DIR/fig8.png, DIR/fig10.png);
both print a summary. Exit status: 0 done, 1 the computation failed (the reason on stderr),
2 bad usage or a bad machine file, one that lacks a table the command needs included (the
message names the argument or field).
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from . import studies
from ._core import HexapodError, Machine, MissingTableError, __version__
from .cli_tools import (
    PLOT_HINT,
    Progress,
    UsageError,
    add_commands,
    error,
    integer_at_least,
    load_machine,
    non_negative_float,
    one_based,
    positive_float,
)
from .studies import friction as friction_studies

__all__ = ["main"]

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    """argparse's parser, with negative numbers in exponent form (`--pose 0 0 -1e-3 ...`)
    read as numbers: argparse alone takes `-1e-3` for an option and says the argument
    before it is short. `-inf` and `-nan` are numbers too, so that the argument's own
    check names them."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(
            r"^-((\d+\.?\d*|\.\d+)([eE][-+]?\d+)?|inf|infinity|nan)$", re.IGNORECASE
        )


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="hexapod",
        description="Kinematics, dynamics and the studies of Stewart-platform machine tools "
        "(Harib & Srinivasan, 2003). Every command takes --help.",
        epilog="Exit status: 0 success, 1 a computation that did not succeed (the reason on "
        "stderr), 2 bad usage or a bad input file.",
    )
    parser.add_argument("--version", action="version", version=f"hexapod {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    study = commands.add_parser(
        "study", help="run one of the paper's studies", description="Run a study of the paper."
    )
    studies_ = study.add_subparsers(dest="study", metavar="STUDY", required=True)
    circle = studies_.add_parser(
        "circle",
        help="section 9.1, Fig. 8: strut force components along the tilted circle",
        description=(
            "Section 9.1 (Fig. 8): the feed-forward along a circle of 0.40 m radius at "
            "0.2 m/s (12 m/min), in the horizontal plane tilted 30 degrees, centred at the "
            "machine's home, and the five force components each strut's drive produces "
            "(N): rigid-body inertial, actuator inertial, Coriolis/centrifugal, actuator "
            "damping, gravity. Writes DIR/fig8.csv and, with matplotlib, DIR/fig8.png; "
            "prints their peak-to-peak and peak values, the peak currents (A) and "
            "voltages (V), and the Dirac impulses (V s) of the exact voltage at the "
            "switch times."
        ),
        epilog="Exit status: 0 done, 1 the computation failed, 2 bad usage or machine file.",
    )
    circle.add_argument(
        "--profile",
        choices=("trapezoid", "scurve"),
        default="trapezoid",
        help="speed profile: the paper's trapezoid (1.0 m/s^2; the default) or the "
        "jerk-limited S-curve (20 m/s^3)",
    )
    circle.add_argument(
        "--machine",
        metavar="FILE",
        type=Path,
        help="machine file (TOML) with mass properties and [actuator]; default: the "
        "paper's Ingersoll hexapod",
    )
    circle.add_argument(
        "--radius",
        metavar="M",
        type=positive_float,
        default=0.40,
        help="circle radius in m (default 0.40, the paper's)",
    )
    circle.add_argument(
        "--samples",
        metavar="N",
        type=integer_at_least(2),
        default=2001,
        help="uniform samples over the motion (default 2001), plus both limits at every "
        "switch time",
    )
    circle.add_argument(
        "--out", metavar="DIR", type=Path, required=True, help="directory for the files"
    )
    circle.set_defaults(run=_study_circle)

    friction = studies_.add_parser(
        "friction",
        help="section 10.1, Fig. 10: actuator forces with and without joint friction",
        description=(
            "Section 10.1 (Fig. 10): the rigid-body actuator forces (N) along the same "
            "tilted circle with frictionless joints and with Coulomb friction in the "
            "spherical joints (the machine's [friction] table: mu 0.1 and 0.025 m balls on "
            "the default machine). Writes DIR/fig10.csv and, with matplotlib, "
            "DIR/fig10.png; prints per strut the largest change and where on the circle it "
            "occurs, the paper's reading (friction raises |F| moving up, lowers it moving "
            "down) tested per strut, the fixed-point iteration counts, the power check, and "
            "the ball radius or mu that would give the paper's 0.3 kN."
        ),
        epilog="Exit status: 0 done, 1 the computation failed, 2 bad usage or machine file.",
    )
    friction.add_argument(
        "--profile",
        choices=("trapezoid", "scurve"),
        default="trapezoid",
        help="speed profile: the paper's trapezoid (the default) or the S-curve",
    )
    friction.add_argument(
        "--machine",
        metavar="FILE",
        type=Path,
        help="machine file (TOML) with mass properties and [friction]; default: the "
        "paper's Ingersoll hexapod",
    )
    friction.add_argument(
        "--radius",
        metavar="M",
        type=positive_float,
        default=0.40,
        help="circle radius in m (default 0.40, the paper's)",
    )
    friction.add_argument(
        "--samples",
        metavar="N",
        type=integer_at_least(2),
        default=801,
        help="uniform samples strictly inside the motion (default 801)",
    )
    friction.add_argument(
        "--coefficient",
        metavar="MU",
        type=non_negative_float,
        help="Coulomb coefficient, overriding the machine's [friction] table",
    )
    friction.add_argument(
        "--ball-radius",
        metavar="M",
        type=positive_float,
        help="ball radius in m, overriding the machine's [friction] table",
    )
    friction.add_argument(
        "--out", metavar="DIR", type=Path, required=True, help="directory for the files"
    )
    friction.set_defaults(run=_study_friction)
    add_commands(commands, _guarded)
    return parser


def _guarded(command: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    """`command` with its bad-usage and bad-file errors turned into exit status 2."""

    def run(args: argparse.Namespace) -> int:
        try:
            return command(args)
        except UsageError as e:
            error(str(e))
            return EXIT_USAGE

    return run


def _machine_and_out(args: argparse.Namespace) -> Machine | int:
    """The machine of `--machine` (default: the paper's) with `--out` created, or the exit
    status of a bad file or directory."""
    try:
        machine = load_machine(args.machine)  # TOML, or JSON by its suffix
    except UsageError as e:
        error(str(e))
        return EXIT_USAGE
    out: Path = args.out
    existing = out
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir() or not os.access(existing, os.W_OK | os.X_OK):
        reason = "not writable" if existing.is_dir() else "a file is in the way"
        error(f"--out {out}: cannot create the directory: {existing}: {reason}")
        return EXIT_USAGE
    return machine  # the directory is made when there is something to write in it


def _write(
    out: Path,
    name: str,
    write_csv: Callable[[Path], None],
    plot: Callable[[Path], None],
    summary: str,
) -> int:
    """Write out/name.csv and, with matplotlib, out/name.png; print the summary."""
    written = []
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        error(f"--out {out}: cannot create the directory: {e.strerror or e}")
        return EXIT_USAGE
    try:
        csv = out / f"{name}.csv"
        write_csv(csv)
        written.append(csv)
        if studies.plotting_available():
            png = out / f"{name}.png"
            plot(png)
            written.append(png)
        else:
            error(PLOT_HINT.format(png=f"{name}.png"))
    except OSError as e:
        error(f"cannot write to {out}: {e}")
        return EXIT_FAILED
    print(summary)
    print()
    for path in written:
        print(f"wrote {path}")
    return EXIT_OK


def _study_circle(args: argparse.Namespace) -> int:
    machine = _machine_and_out(args)
    if isinstance(machine, int):
        return machine
    bar = Progress("study circle")
    try:
        result = studies.circle_study(
            machine, args.profile, samples=args.samples, radius=args.radius, progress=bar
        )
    except MissingTableError as e:  # the machine file lacks what the study needs
        error(f"--machine: study circle needs {e.table}: {e}")
        return EXIT_USAGE
    except HexapodError as e:
        error(f"study circle failed on machine {machine.name!r}: {one_based(str(e))}")
        return EXIT_FAILED
    finally:
        bar.close()
    return _write(
        args.out,
        "fig8",
        lambda p: studies.write_csv(result, p),
        lambda p: studies.plot_fig8(result, p),
        studies.format_summary(result),
    )


def _study_friction(args: argparse.Namespace) -> int:
    machine = _machine_and_out(args)
    if isinstance(machine, int):
        return machine
    bar = Progress("study friction")
    try:
        result = friction_studies.friction_study(
            machine,
            args.profile,
            samples=args.samples,
            radius=args.radius,
            coefficient=args.coefficient,
            ball_radius=args.ball_radius,
            progress=bar,
        )
    except MissingTableError as e:  # the machine file lacks what the study needs
        error(f"--machine: study friction needs {e.table}: {e}")
        return EXIT_USAGE
    except HexapodError as e:
        error(f"study friction failed on machine {machine.name!r}: {one_based(str(e))}")
        return EXIT_FAILED
    finally:
        bar.close()
    return _write(
        args.out,
        "fig10",
        lambda p: friction_studies.write_csv(result, p),
        lambda p: friction_studies.plot_fig10(result, p),
        friction_studies.format_summary(result),
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Run the `hexapod` command with `argv` (default `sys.argv[1:]`); returns the exit
    status (0 done, 1 the computation failed, 2 bad usage or machine file)."""
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # --help, --version (0) and usage errors (2)
        return e.code if isinstance(e.code, int) else EXIT_USAGE
    try:
        status: int = args.run(args)
    except BrokenPipeError:  # stdout closed early (`hexapod ... | head`); the files are written
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())  # no second error when Python flushes it
        except (OSError, ValueError):
            pass
        return EXIT_FAILED
    return status
