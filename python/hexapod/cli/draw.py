"""`hexapod draw`: a 3-D picture of the machine at a pose, and the numbers behind it."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from .. import tables
from .._core import HexapodError
from ..studies import plotting_available
from . import _args, _io, _motion


def add_parser(commands: _args.Commands) -> None:
    draw = _args.add_command(
        commands,
        "draw",
        "a 3-D picture of the machine at a pose",
        "Draws the machine at --pose (default: home): base and platform, the "
        "struts coloured by the share of the stroke they use (--color stroke) or by their "
        "force at rest (--color force, N). With --trajectory the path is drawn on it and "
        "the struts are coloured by their worst along it instead (the share of the stroke "
        "used farthest from mid-stroke, or the peak |F| of the motion's rigid-body "
        "actuator forces), the path by the worst strut at each point. Writes the PNG and, "
        "beside it, FILE.csv, the numbers behind it (joint centres, lengths, stroke used, "
        "forces at the pose) and with --trajectory FILE_path.csv (t, the pose, the "
        "lengths, the stroke used and the forces at 400 times); the forces only for a "
        "machine with mass properties. --json prints them. Exit 1 if a strut is outside "
        "the stroke at the pose or the path leaves the workspace.",
        run,
        options=(_args.machine_option, _args.unit_options, _args.pose_option),
    )
    draw.add_argument(
        "--color",
        choices=("stroke", "force"),
        default="stroke",
        help="stroke: the share of the stroke used; force: the rigid-body actuator force "
        "(needs the machine's mass properties)",
    )
    _motion.motion_options(
        draw, "draw a path: circle, circle-scurve, or a CSV of time-stamped poses"
    )
    draw.add_argument("--out", metavar="FILE.png", type=Path, required=True)
    draw.add_argument("--json", action="store_true", help="print the numbers as JSON")


def run(args: argparse.Namespace) -> int:
    from .. import pictures

    m, units = _io.machine_and_units(args)
    if args.color == "force" and not m.has_mass_properties:
        raise _io.UsageError(
            f"--color force needs the machine's mass properties (platform.mass, platform.com, "
            f"platform.inertia, [struts.part1] and [struts.part2]), which machine {m.name!r} "
            "does not have; --color stroke needs none"
        )
    q = _io.pose_or_home(units, args.pose, m)
    try:
        g = pictures.machine_geometry(m, q)
    except HexapodError as e:
        return _io.failed(e, units)
    along = None
    if args.trajectory is not None:
        try:
            along = pictures.path_numbers(m, _motion.motion(m, units, args))
        except HexapodError as e:
            return _io.failed(e, units)
    out: Path = args.out
    if out.suffix.lower() != ".png":
        raise _io.UsageError(f"--out {out}: expected a .png file")
    if out.is_dir():
        raise _io.UsageError(f"--out {out}: is a directory")
    numbers = out.with_suffix(".csv")
    path_csv = out.with_name(f"{out.stem}_path.csv")
    # Forces only where the machine has the mass properties to compute them (no NaN columns).
    forces = m.has_mass_properties
    rows = np.column_stack(
        [
            np.arange(1, 7),
            units.length_out(g["base"]),
            units.length_out(g["platform"]),
            units.length_out(g["lengths"]),
            g["stroke_used"],
            *([g["force"]] if forces else []),
        ]
    )
    header = ["strut", "bx", "by", "bz", "ax", "ay", "az", "length", "stroke_used"]
    header += ["force"] if forces else []
    written = [numbers]
    with _io.writing_to(out):
        out.parent.mkdir(parents=True, exist_ok=True)
        tables.write_csv(numbers, header, rows, digits=12)
        if along is not None:
            columns = ["t", *_io.COORDS, *_io.LENGTHS]
            columns += [f"stroke_used_{k}" for k in range(1, 7)]
            columns += [f"force_{k}" for k in range(1, 7)] if forces else []
            table = np.column_stack(
                [
                    along["t"],
                    units.pose_out(along["q"]),
                    units.length_out(along["lengths"]),
                    along["stroke_used"],
                    *([along["force"]] if forces else []),
                ]
            )
            tables.write_csv(path_csv, columns, table, digits=12)
            written.append(path_csv)
        if plotting_available():
            shown = np.where(np.abs(q) < 1e-9, 0.0, q)  # no 3e-18 from rounding in the title
            title = f"machine {m.name} at q = ({', '.join(f'{x:.3g}' for x in shown)})"
            up = ("x", "y", "z")[int(np.argmax(np.abs(np.asarray(m.gravity))))]
            pictures.plot_machine(
                g,
                out,
                color=args.color,
                trajectory=None if along is None else along["q"][:, :3],
                title=title,
                vertical=up,  # type: ignore[arg-type]
                along=along,
            )
            written.append(out)
        else:
            _io.error(_io.PLOT_HINT.format(png=out.name))
    if args.json:
        struts = [
            {
                "strut": i + 1,
                "base": [float(x) for x in units.length_out(g["base"][i])],
                "platform": [float(x) for x in units.length_out(g["platform"][i])],
                "length": float(units.length_out(g["lengths"][i])),
                "stroke_used": float(g["stroke_used"][i]),
                "force": _finite_or_none(g["force"][i]),
            }
            for i in range(6)
        ]
        path = None
        if along is not None:
            path = {
                "trajectory": args.trajectory,
                "samples": int(along["t"].size),
                "duration": float(along["t"][-1]),
                **{
                    key: [_finite_or_none(x) for x in along[key]]
                    for key in ("stroke_used_min", "stroke_used_max", "force_peak")
                },
            }
        summary = {
            "machine": m.name,
            "units": units.length,
            "pose": [float(x) for x in units.pose_out(q)],
            "struts": struts,
            "path": path,
            "files": [str(p) for p in written],
        }
        print(json.dumps(summary, indent=2))
    else:
        for p in written:
            print(f"wrote {p}")
    lo, hi = m.stroke
    outside = np.flatnonzero((g["lengths"] < lo) | (g["lengths"] > hi))
    if outside.size:
        _io.error(
            f"struts {', '.join(str(i + 1) for i in outside)} are outside the stroke at this pose"
        )
        return _io.EXIT_FAILED
    if along is not None:
        off = (along["lengths"] < lo) | (along["lengths"] > hi)
        if off.any():
            k = int(np.flatnonzero(off.any(axis=1))[0])
            struts_off = ", ".join(str(i + 1) for i in np.flatnonzero(off.any(axis=0)))
            _io.error(
                f"the path leaves the stroke: struts {struts_off}, first at t = "
                f"{along['t'][k]:.4g} s (sample {k + 1}){_motion.radius_hint(m, units, args)}"
            )
            return _io.EXIT_FAILED
        if not along["inside"].all():  # within the stroke, but past another limit
            k = int(np.argmin(along["inside"]))
            _io.error(
                f"the path leaves the workspace, first at t = {along['t'][k]:.4g} s (sample "
                f"{k + 1}): {along['outside_reason']}"
            )
            return _io.EXIT_FAILED
    return _io.EXIT_OK


def _finite_or_none(x: float) -> float | None:
    """A JSON number, or null for NaN (JSON has no NaN)."""
    return float(x) if np.isfinite(x) else None
