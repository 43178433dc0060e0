"""The `hexapod` command (also `python -m hexapod`).

    hexapod study circle [--profile trapezoid|scurve] [--machine FILE] [--radius M]
                         [--samples N] --out DIR
    hexapod study friction [--profile trapezoid|scurve] [--machine FILE] [--radius M]
                           [--samples N] [--coefficient MU] [--ball-radius M] --out DIR

`study circle` runs the section 9.1 study (Fig. 8, `hexapod.studies.circle_study`) and
writes DIR/fig8.csv; `study friction` runs the section 10.1 study (Fig. 10,
`hexapod.studies.friction.friction_study`) and writes DIR/fig10.csv. With matplotlib
(`pip install "hexapod[plot]"`) each also draws its figure (DIR/fig8.png, DIR/fig10.png);
both print a summary. --samples is capped (`studies.circle.MAX_SAMPLES`, 100000;
`studies.friction.MAX_SAMPLES`, 20000: more adds nothing to the figures and only costs
memory and time). On a terminal a progress bar runs through the study, the CSV and the
figure. Exit status: 0 done, 1 the computation failed (the reason on stderr), 2 bad usage
or a bad machine file, one that lacks a table the command needs included (the message
names the argument or field).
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
from ._core import EXAMPLES, HexapodError, Machine, MissingTableError, __version__
from .cli_tools import (
    EXIT_INTERRUPTED,
    PLOT_HINT,
    Progress,
    UsageError,
    add_commands,
    error,
    integer_at_least,
    load_machine,
    machine_warnings,
    non_negative_float,
    one_based,
    out_dir,
    positive_float,
)
from .studies import circle as circle_studies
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
        "stderr), 2 bad usage or a bad input file, 130 interrupted (Ctrl-C).",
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
        epilog="Exit status: 0 done, 1 the computation failed, 2 bad usage or machine file, "
        "130 interrupted (Ctrl-C).",
    )
    _study_options(
        circle,
        "[actuator]",
        circle_studies,
        2001,
        "uniform samples over the motion (default 2001, at most "
        f"{circle_studies.MAX_SAMPLES}), plus both limits at every switch time",
        "speed profile: the paper's trapezoid (1.0 m/s^2; the default) or the "
        "jerk-limited S-curve (20 m/s^3)",
    )
    circle.set_defaults(run=_guarded(_study_circle))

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
            "down) tested per strut, the fixed-point iteration counts, the power check, and, "
            "on the paper's machine and circle only (its Tables I and II, S-S struts, the "
            "0.40 m circle), the ball radius or mu that would give the paper's 0.3 kN; "
            "elsewhere one line says why that comparison is skipped. The friction fixed "
            "point converges only while r mu/sqrt(1 + mu^2) is below a bound of the machine "
            "(0.082 m on the default one): past it the error gives the bound."
        ),
        epilog="Exit status: 0 done, 1 the computation failed, 2 bad usage or machine file, "
        "130 interrupted (Ctrl-C).",
    )
    _study_options(
        friction,
        "[friction]",
        friction_studies,
        801,
        "uniform samples strictly inside the motion (default 801, at most "
        f"{friction_studies.MAX_SAMPLES})",
        "speed profile: the paper's trapezoid (the default) or the S-curve",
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
        help="ball radius in m (15 mm is 0.015), overriding the machine's [friction] table",
    )
    friction.set_defaults(run=_guarded(_study_friction))
    add_commands(commands, _guarded)
    return parser


def _study_options(
    p: argparse.ArgumentParser,
    table: str,
    module: Any,
    samples: int,
    samples_help: str,
    profile_help: str,
) -> None:
    """The options every study takes; `table` is the machine file's table it needs besides
    the mass properties, `module` the study's (its `MAX_SAMPLES` caps --samples)."""
    p.add_argument(
        "--profile", choices=("trapezoid", "scurve"), default="trapezoid", help=profile_help
    )
    p.add_argument(
        "--machine",
        metavar="FILE|NAME",
        type=Path,
        help=f"machine file (TOML or JSON) with mass properties and {table}, or the name of "
        f"one that ships with hexapod ({', '.join(EXAMPLES)}); default: the paper's "
        "Ingersoll hexapod",
    )
    p.add_argument(
        "--radius",
        metavar="M",
        type=positive_float,
        default=0.40,
        help="circle radius in m (default 0.40, the paper's)",
    )
    p.add_argument(
        "--samples", metavar="N", type=_samples(module), default=samples, help=samples_help
    )
    p.add_argument("--out", metavar="DIR", type=Path, required=True, help="directory for the files")


def _samples(module: Any) -> Callable[[str], int]:
    """argparse type of --samples: an integer from 2 to the study `module`'s
    `MAX_SAMPLES`, the message over it saying why (`SAMPLES_WHY`)."""
    at_least_2 = integer_at_least(2)

    def parse(text: str) -> int:
        value = at_least_2(text)
        problem = circle_studies.samples_error(value, module.MAX_SAMPLES, module.SAMPLES_WHY)
        if problem is not None:
            raise argparse.ArgumentTypeError(problem)
        return value

    return parse


def _guarded(command: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    """`command` with its bad-usage and bad-file errors turned into exit status 2."""

    def run(args: argparse.Namespace) -> int:
        try:
            return command(args)
        except UsageError as e:
            error(str(e))
            return EXIT_USAGE

    return run


def _machine_and_out(args: argparse.Namespace) -> Machine:
    """The machine of `--machine` (default: the paper's), after checking that `--out` can
    be made; a bad file or directory is a `UsageError`."""
    machine = load_machine(args.machine)  # TOML, or JSON by its suffix
    out: Path = args.out
    existing = out
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir() or not os.access(existing, os.W_OK | os.X_OK):
        reason = "not writable" if existing.is_dir() else "a file is in the way"
        raise UsageError(f"--out {out}: cannot create the directory: {existing}: {reason}")
    return machine  # the directory is made when there is something to write in it


_COMPUTE, _CSV = 0.85, 0.10
"""The shares of the progress bar: the study, then its CSV, then (the rest) its figure."""


def _study(
    args: argparse.Namespace,
    name: str,
    figure: str,
    compute: Callable[[Machine, Callable[[float], object]], Any],
    module: Any,
    plot: Callable[[Any, Path], object],
) -> int:
    """Run study `name` (`compute(machine, progress)`), then write its CSV (`module`'s
    `write_csv`) and, with matplotlib, its figure (`plot`) as out/figure.csv and .png, and
    print `module`'s summary of it. One progress bar runs through the three."""
    machine = _machine_and_out(args)
    bar = Progress(f"study {name}")
    closed = False

    def close() -> None:  # before any message, so that it starts on a line of its own
        nonlocal closed
        if not closed:
            bar.close()
            closed = True

    try:
        try:
            # The study's own MachineWarnings (the user's --ball-radius 15, say) as the
            # command line's warnings, not Python's.
            with machine_warnings(before=close):
                result = compute(machine, lambda x: bar(_COMPUTE * x))
        except MissingTableError as e:  # the machine file lacks what the study needs
            close()
            raise UsageError(f"--machine: study {name} needs {e.table}: {e}") from None
        except HexapodError as e:
            close()
            error(f"study {name} failed on machine {machine.name!r}: {one_based(str(e))}")
            return EXIT_FAILED
        out: Path = args.out
        out_dir(out)
        written = []
        hint = None
        try:
            csv = out / f"{figure}.csv"
            module.write_csv(result, csv, progress=lambda x: bar(_COMPUTE + _CSV * x))
            written.append(csv)
            if studies.plotting_available():
                png = out / f"{figure}.png"
                bar(_COMPUTE + _CSV)
                plot(result, png)
                written.append(png)
            else:
                hint = PLOT_HINT.format(png=f"{figure}.png")
            if bar.drawn:  # no bar of its own for a run that was quick until now
                bar(1.0)
        except OSError as e:
            close()
            error(f"cannot write to {out}: {e}")
            return EXIT_FAILED
    finally:
        close()
    if hint is not None:
        error(hint)
    print(module.format_summary(result))
    print()
    for path in written:
        print(f"wrote {path}")
    return EXIT_OK


def _study_circle(args: argparse.Namespace) -> int:
    def compute(machine: Machine, bar: Callable[[float], object]) -> Any:
        return circle_studies.circle_study(
            machine, args.profile, samples=args.samples, radius=args.radius, progress=bar
        )

    return _study(args, "circle", "fig8", compute, circle_studies, circle_studies.plot_fig8)


def _study_friction(args: argparse.Namespace) -> int:
    def compute(machine: Machine, bar: Callable[[float], object]) -> Any:
        try:
            return friction_studies.friction_study(
                machine,
                args.profile,
                samples=args.samples,
                radius=args.radius,
                coefficient=args.coefficient,
                ball_radius=args.ball_radius,
                progress=bar,
            )
        except friction_studies.FrictionRangeError as e:
            # The numbers by the names the user gave them: an option, or the machine file.
            source = "the built-in machine" if args.machine is None else str(args.machine)
            e.args = (
                e.describe(
                    {
                        "coefficient": "--coefficient {}"
                        if args.coefficient is not None
                        else f"[friction] coefficient = {{}} in {source}",
                        "ball_radius": "--ball-radius {}"
                        if args.ball_radius is not None
                        else f"[friction] ball_radius = {{}} in {source}",
                    }
                ),
            )
            raise

    return _study(args, "friction", "fig10", compute, friction_studies, friction_studies.plot_fig10)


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
    except KeyboardInterrupt:  # Ctrl-C: one line, no traceback (simulate saves its record first)
        print(file=sys.stderr)
        error("interrupted")
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # stdout closed early (`hexapod ... | head`); the files are written
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())  # no second error when Python flushes it
        except (OSError, ValueError):
            pass
        return EXIT_FAILED
    return status
