"""`hexapod study circle|friction|control|calibration`: the paper's studies of sections 9.1
(Fig. 8) and 10.1 (Fig. 10), control in the loop on the same circle, and kinematic
calibration, each written as a CSV and, with
matplotlib, its figure."""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .. import studies
from .._core import EXAMPLES, HexapodError, Machine, MissingTableError
from ..studies import calibration as calibration_studies
from ..studies import circle as circle_studies
from ..studies import control as control_studies
from ..studies import friction as friction_studies
from ..trajectory import tilted_circle
from . import _args, _io
from ._io import Progress  # by name: the tests put a terminal's bar in its place

EPILOG = (
    "Exit status: 0 done, 1 the computation failed, 2 bad usage or machine file, "
    "130 interrupted (Ctrl-C)."
)


def add_parser(commands: _args.Commands) -> None:
    study = _args.add_command(
        commands,
        "study",
        "run one of the paper's studies",
        "Run a study of the paper.",
        epilog=None,
    )
    studies_ = study.add_subparsers(dest="study", metavar="STUDY", required=True)
    circle = _args.add_command(
        studies_,
        "circle",
        "section 9.1, Fig. 8: strut force components along the tilted circle",
        (
            "Section 9.1 (Fig. 8): the feed-forward along a circle of 0.40 m radius at "
            "0.2 m/s (12 m/min), in the horizontal plane tilted 30 degrees, centred at the "
            "machine's home, and the five force components each strut's drive produces "
            "(N): rigid-body inertial, actuator inertial, Coriolis/centrifugal, actuator "
            "damping, gravity. Writes DIR/fig8.csv and, with matplotlib, DIR/fig8.png; "
            "prints their peak-to-peak and peak values, the peak currents (A) and "
            "voltages (V), and the Dirac impulses (V s) of the exact voltage at the "
            "switch times."
        ),
        _circle,
        epilog=EPILOG,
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

    friction = _args.add_command(
        studies_,
        "friction",
        "section 10.1, Fig. 10: actuator forces with and without joint friction",
        (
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
        _friction,
        epilog=EPILOG,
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
        type=_args.non_negative_float,
        help="Coulomb coefficient, overriding the machine's [friction] table",
    )
    friction.add_argument(
        "--ball-radius",
        metavar="M",
        type=_args.positive_float,
        help="ball radius in m (15 mm is 0.015), overriding the machine's [friction] table",
    )

    control = _args.add_command(
        studies_,
        "control",
        "control in the loop: seven controllers on the tilted circle with joint friction",
        (
            "Control in the loop (docs/control.md): the machine, with Coulomb friction in its "
            "spherical joints (its [friction] table: mu 0.1 and 0.025 m balls on the default "
            "machine), tracks the S-curve tilted circle (12.8 s) under seven controllers "
            "sampled at 1 kHz with a 1 um encoder (rates by backward difference), the plant "
            "integrated by RK4 at 0.1 ms: pid (PID, no feed-forward, gains designed for "
            "5 Hz, damping 0.7), pid_ff (the same with the model's feed-forward), ct "
            "(computed torque, the same 5 Hz and 0.7 per task axis), ct_fc (with friction "
            "compensation), ct_mm and ct_fc_mm (the last two on a model with a 20 % heavier "
            "platform and half the friction), lqr (discrete LQR on the exact linearisation "
            "at home, with the model's feed-forward with friction). Where the "
            "machine's [actuator] has no voltage_max or current_max the study adds 80 V and "
            "10 A (the feed-forward on this circle peaks near 61 V and 6.7 A) and says so. "
            "Writes DIR/control.csv (a row per controller and sample) and, with matplotlib, "
            "DIR/control.png; prints per controller the peak and RMS position error (um), "
            "the peak orientation error (urad), the peak voltage (V) and current (A), the "
            "samples where the amplifier limited, and what friction compensation buys."
        ),
        _control,
        epilog=EPILOG,
    )
    control.add_argument(
        "--machine",
        metavar="FILE|NAME",
        type=Path,
        help="machine file (TOML or JSON) with mass properties, [actuator] and [friction], "
        f"or the name of one that ships with hexapod ({', '.join(EXAMPLES)}); default: the "
        "paper's Ingersoll hexapod",
    )
    control.add_argument(
        "--radius",
        metavar="M",
        type=_args.positive_float,
        default=0.40,
        help="circle radius in m (default 0.40, the paper's)",
    )
    control.add_argument(
        "--duration",
        metavar="S",
        type=_args.positive_float,
        help="simulate the first S seconds of the motion only (default: all of it; at least "
        f"one controller period, {control_studies.PERIOD:g} s)",
    )
    control.add_argument(
        "--out", metavar="DIR", type=Path, required=True, help="directory for the files"
    )

    calib = _args.add_command(
        studies_,
        "calibration",
        "kinematic calibration of a synthetic built machine from tracker measurements",
        (
            "Kinematic calibration (docs/calibration.md): a built machine made from --machine "
            "with 1 mm joint errors and 0.5 mm strut offsets (uniform, seeded by --seed), "
            "--poses measured poses spread over the workspace with a laser tracker's noise "
            "(10 um and 20 urad, 1 sigma per axis) and the lengths the machine reported, "
            "calibrated (42 parameters). Writes DIR/calibration.csv (each parameter's "
            "nominal, true and fitted value, sigma, and the error in sigma) and, with "
            "matplotlib, DIR/calibration.png; prints the pose error over 500 workspace "
            "poses with the nominal and the calibrated model (max, RMS)."
        ),
        _calibration,
        epilog=EPILOG,
    )
    _args.machine_option(calib)
    calib.add_argument(
        "--seed",
        metavar="N",
        type=_args.integer_at_least(0),
        default=1,
        help="seed of the machine's errors, the poses and the noise (default 1)",
    )
    calib.add_argument(
        "--poses",
        metavar="N",
        type=_args.integer_at_least(7),
        default=60,
        help="measured poses (default 60, at least 7)",
    )
    calib.add_argument(
        "--out", metavar="DIR", type=Path, required=True, help="directory for the files"
    )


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
        type=_args.positive_float,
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
    at_least_2 = _args.integer_at_least(2)

    def parse(text: str) -> int:
        value = at_least_2(text)
        problem = circle_studies.samples_error(value, module.MAX_SAMPLES, module.SAMPLES_WHY)
        if problem is not None:
            raise argparse.ArgumentTypeError(problem)
        return value

    return parse


def _calibration(args: argparse.Namespace) -> int:
    def compute(machine: Machine, bar: Callable[[float], object]) -> Any:
        return calibration_studies.calibration_study(
            machine, seed=args.seed, poses=args.poses, progress=bar
        )

    return _study(
        args, "calibration", "calibration", compute, calibration_studies, calibration_studies.plot
    )


def _circle(args: argparse.Namespace) -> int:
    def compute(machine: Machine, bar: Callable[[float], object]) -> Any:
        return circle_studies.circle_study(
            machine, args.profile, samples=args.samples, radius=args.radius, progress=bar
        )

    return _study(args, "circle", "fig8", compute, circle_studies, circle_studies.plot_fig8)


def _friction(args: argparse.Namespace) -> int:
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


def _control(args: argparse.Namespace) -> int:
    def compute(machine: Machine, bar: Callable[[float], object]) -> Any:
        if args.duration is not None:
            motion = float(tilted_circle("scurve", machine, radius=args.radius).duration)
            problem = control_studies.duration_error(args.duration, motion, control_studies.PERIOD)
            if problem is not None:
                raise _io.UsageError(f"--duration {args.duration:g}: {problem}")
        return control_studies.control_study(
            machine, duration=args.duration, radius=args.radius, progress=bar
        )

    def finished(result: control_studies.ControlStudy) -> int:
        # A run the plant left the model in is in the files and the table; the command
        # says why, with struts counted from 1, and that the study is not whole.
        status = _io.EXIT_OK
        for name, run in result.runs.items():
            if not run.finished:
                at = f"{run.status} at t = {run.t[-1]:.6g} s"
                _io.error(f"study control: run {name} {at}: {_io.one_based(run.message)}")
                status = _io.EXIT_FAILED
        return status

    return _study(
        args, "control", "control", compute, control_studies, control_studies.plot, finished
    )


_COMPUTE, _CSV = 0.85, 0.10
"""The shares of the progress bar: the study, then its CSV, then (the rest) its figure."""


def _study(
    args: argparse.Namespace,
    name: str,
    figure: str,
    compute: Callable[[Machine, Callable[[float], object]], Any],
    module: Any,
    plot: Callable[[Any, Path], object],
    finished: Callable[[Any], int] | None = None,
) -> int:
    """Run study `name` (`compute(machine, progress)`), then write its CSV (`module`'s
    `write_csv`) and, with matplotlib, its figure (`plot`) as out/figure.csv and .png, and
    print `module`'s summary of it. One progress bar runs through the three. `finished`,
    if given, is told the result once it is written and printed, and gives the exit
    status (a study whose parts did not all succeed: 1)."""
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
            with _io.machine_warnings(before=close):
                result = compute(machine, lambda x: bar(_COMPUTE * x))
        except MissingTableError as e:  # the machine file lacks what the study needs
            close()
            raise _io.UsageError(f"--machine: study {name} needs {e.table}: {e}") from None
        except HexapodError as e:
            close()
            _io.error(f"study {name} failed on machine {machine.name!r}: {_io.one_based(str(e))}")
            return _io.EXIT_FAILED
        out: Path = args.out
        _io.out_dir(out)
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
                hint = _io.PLOT_HINT.format(png=f"{figure}.png")
            if bar.drawn:  # no bar of its own for a run that was quick until now
                bar(1.0)
        except OSError as e:
            close()
            _io.error(f"cannot write to {out}: {e}")
            return _io.EXIT_FAILED
    finally:
        close()
    if hint is not None:
        _io.error(hint)
    print(module.format_summary(result))
    print()
    for path in written:
        print(f"wrote {path}")
    return _io.EXIT_OK if finished is None else finished(result)


def _machine_and_out(args: argparse.Namespace) -> Machine:
    """The machine of `--machine` (default: the paper's), after checking that `--out` can
    be made; a bad file or directory is a `UsageError`."""
    machine = _io.load_machine(args.machine)  # TOML, or JSON by its suffix
    out: Path = args.out
    existing = out
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir() or not os.access(existing, os.W_OK | os.X_OK):
        reason = "not writable" if existing.is_dir() else "a file is in the way"
        raise _io.UsageError(f"--out {out}: cannot create the directory: {existing}: {reason}")
    return machine  # the directory is made when there is something to write in it
