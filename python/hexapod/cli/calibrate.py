"""`hexapod calibrate`: the joint positions and strut length offsets of a built machine,
fitted to measured poses and the lengths it reported (hexapod.calibration)."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from .. import calibration, tables
from .._core import HexapodError
from . import _args, _io

EPILOG = (
    "Exit status: 0 done, 1 the fit failed, 2 bad usage, machine or measurement file, "
    "130 interrupted (Ctrl-C)."
)


def add_parser(commands: _args.Commands) -> None:
    p = _args.add_command(
        commands,
        "calibrate",
        "fit the joint positions and strut offsets to measured poses",
        (
            "Kinematic calibration: fits the base and platform joint positions and the six "
            "strut length offsets (42 parameters; --parameters for fewer) of --machine to "
            "the platform poses a laser tracker measured and the strut lengths the machine "
            "reported at each (--measurements: a CSV with the columns X Y Z a1 a2 a3 l1 .. "
            "l6, one row per pose, in --units and --degrees; the header names the columns, "
            "in any order). Writes the calibrated machine file to --out, with the offsets "
            "in its comment, and prints the report: the residual, each parameter's change "
            "and sigma, and the combinations of parameters the poses cannot see."
        ),
        _run,
        epilog=EPILOG,
    )
    _args.machine_option(p)
    p.add_argument(
        "--measurements", metavar="FILE", type=Path, required=True, help="the measurements CSV"
    )
    p.add_argument(
        "--out", metavar="FILE", type=Path, required=True, help="the calibrated machine (TOML)"
    )
    p.add_argument(
        "--parameters",
        choices=tuple(calibration.PARAMETER_SETS),
        default="joints+offsets",
        help="which parameters to fit (default: joints+offsets, all 42)",
    )
    _args.unit_options(p)


def read_measurements(
    path: Path, units: _args.Units, orientation: str
) -> tuple[np.ndarray, np.ndarray]:
    """The poses (SI) and reported lengths (SI) of the measurements file."""
    columns = {**tables.pose_columns(orientation), **tables.plain_columns(tables.LENGTHS)}
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        raise _io.UsageError(f"{path}: not a text file (not UTF-8)") from None
    except OSError as e:
        raise _io.UsageError(f"{path}: cannot read it: {e.strerror or e}") from None
    try:
        rows = tables.read_table(text, str(path), columns, kinds={})
    except tables.TableError as e:
        raise _io.UsageError(str(e)) from None
    return units.pose_in(rows[:, :6]), np.asarray(units.length_in(rows[:, 6:]), dtype=np.float64)


def _run(args: argparse.Namespace) -> int:
    m, units = _io.machine_and_units(args)
    poses, lengths = read_measurements(args.measurements, units, m.orientation)
    needed = len(calibration.PARAMETER_SETS[args.parameters])
    if 6 * len(poses) < needed:
        raise _io.UsageError(
            f"{args.measurements}: {len(poses)} poses give {6 * len(poses)} lengths, fewer "
            f"than the {needed} parameters of --parameters {args.parameters}: measure at "
            f"least {-(-needed // 6)} poses"
        )
    try:
        result = calibration.calibrate(m, poses, lengths, args.parameters)
    except ImportError as e:
        raise _io.UsageError(str(e)) from None
    except calibration.CalibrationError as e:
        _io.error(f"{args.measurements}: {e}")
        return _io.EXIT_FAILED
    except HexapodError as e:
        return _io.failed(e, units)
    offsets = ", ".join(f"{x:.9g}" for x in result.offsets)
    header = (
        "# Calibrated by `hexapod calibrate` from "
        f"{args.measurements.name} ({len(poses)} poses, residual RMS "
        f"{result.residual_rms:.3g} m).\n"
        "# Strut length offsets (m; each strut is this much longer than it reports):\n"
        f"# offsets = [{offsets}]\n"
    )
    with _io.writing_to(args.out):
        args.out.write_text(header + result.machine.to_toml_str())
    print(result.report())
    print(f"\nwrote {args.out}; strut length offsets (m): [{offsets}]")
    return _io.EXIT_OK
