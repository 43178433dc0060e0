"""`hexapod workspace`: the reachable set on a plane through a pose, and the rotation ranges
there."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from .. import tables
from .._core import HexapodError, Machine
from ..studies import plotting_available
from . import _args, _io


def add_parser(commands: _args.Commands) -> None:
    ws = _args.add_command(
        commands,
        "workspace",
        "map the workspace and the rotation ranges at home or at --pose",
        "The reachable set on a plane (--plane; default: the horizontal one) "
        "through --pose (default: home), at the pose's orientation, limited by the stroke, "
        "the [limits] table's joint limits, the conditioning of J1^-1 and the angle "
        "convention's singular set, on an N x N grid; and the reachable rotation about "
        "the world X, Y, Z axes at the pose. Writes DIR/workspace.csv, "
        "DIR/rotation_ranges.csv and, with matplotlib, DIR/workspace.png. Exit 1 if the "
        "pose itself is outside.",
        run,
        options=(_args.machine_option, _args.unit_options),
    )
    _args.pose_option(
        ws,
        "X Y Z a1 a2 a3: the plane's point and the orientation held over it, where the "
        "rotation ranges are taken (default: home)",
    )
    ws.add_argument("--plane", choices=("xy", "xz", "yz"), help="default: horizontal")
    ws.add_argument(
        "--half-width", type=_args.positive_float, help="in --units (default: half the base radius)"
    )
    ws.add_argument("--n", type=_grid, default=101, help="grid points a side, 2 to 2001 (101)")
    ws.add_argument("--out", metavar="DIR", type=Path, required=True, help="directory")
    ws.add_argument("--json", action="store_true", help="print the summary as JSON")


def run(args: argparse.Namespace) -> int:
    from .. import pictures

    m, units = _io.machine_and_units(args)
    out = _io.out_dir(args.out)
    plane = args.plane or _horizontal_plane(m)
    q = _io.pose_or_home(units, args.pose, m)
    where = "home" if args.pose is None else "the pose"
    bar = _io.Progress("workspace")
    try:
        s = m.workspace_slice(
            plane,  # type: ignore[arg-type]
            units.length_in(args.half_width),  # None: half the base's radius
            args.n,
            center=tuple(q[:3]),
            angles=tuple(q[3:]),
            progress=bar,
        )
    except HexapodError as e:
        return _io.failed(e, units)
    finally:
        bar.close()
    half = float(s["u"][-1] - s["u"][0]) / 2
    axes = {"X": (1, 0, 0), "Y": (0, 1, 0), "Z": (0, 0, 1)}
    ranges = {k: m.rotation_range(q, a) for k, a in axes.items()}
    uu, vv = np.meshgrid(s["u"], s["v"])
    table = np.column_stack(
        [
            units.length_out(uu.ravel()),
            units.length_out(vv.ravel()),
            s["inside"].ravel(),
            s["cond_j1inv"].ravel(),
            s["reason"].ravel(),
        ]
    )
    a, b = s["plane"]
    # The reason codes, said where the numbers are (a comment line, which hexapod's readers
    # and numpy's skip): 0 inside, then the first limit that stops each point.
    codes = ", ".join(f"{k} {name}" for k, name in enumerate(pictures.REASONS))
    comment = (
        f"{a}, {b} in {units.length}; reason: {codes} (the first limit that stops the point, "
        "in that order)"
    )
    angle = "deg" if units.degrees else "rad"
    written = [out / "workspace.csv", out / "rotation_ranges.csv"]
    with _io.writing_to(out):
        tables.write_csv(
            written[0], [a, b, "inside", "cond_j1inv", "reason"], table, digits=12, comment=comment
        )
        rows = [
            [k, *((x / units.angle for x in r) if r else (math.nan, math.nan))]
            for k, r in ranges.items()
        ]
        tables.write_csv(written[1], ["axis", f"lo_{angle}", f"hi_{angle}"], rows, digits=None)
        if plotting_available():
            pictures.plot_workspace(
                s, ranges, out / "workspace.png", title=f"machine {m.name}", machine=m, pose=q
            )
            written.append(out / "workspace.png")
        else:
            _io.error(_io.PLOT_HINT.format(png="workspace.png"))
    inside = s["inside"]
    if args.json:
        cond = s["cond_j1inv"][inside]
        summary = {
            "machine": m.name,
            "plane": [a, b],
            "units": units.length,
            "half_width": half / units.scale,
            "n": args.n,
            "inside_share": float(inside.mean()),
            "outside_share_by_reason": {
                pictures.REASONS[c]: float(np.mean(s["reason"] == c))
                for c in sorted(set(s["reason"][~inside].tolist()))
            },
            "cond_j1inv_inside": [float(cond.min()), float(cond.max())] if cond.size else None,
            "pose": [float(x) for x in units.pose_out(q)],
            f"rotation_ranges_{angle}": {
                k: ([x / units.angle for x in r] if r else None) for k, r in ranges.items()
            },
            "pose_inside": bool(m.in_workspace(q)),
            "files": [str(p) for p in written],
        }
        print(json.dumps(summary, indent=2))
    else:
        print(
            f"workspace of machine {m.name!r} on the {a}{b} plane through {where} "
            f"({', '.join(f'{x:g}' for x in units.pose_out(q))}), {args.n} x {args.n} points "
            f"over +-{half / units.scale:g} {units.length}:"
        )
        _print_summary(s, ranges, where, written)
    why = _io.explain(m, q, units)
    if why is not None:
        _io.error(f"{where} is outside the workspace: {why}")
        return _io.EXIT_FAILED
    return _io.EXIT_OK


def _grid(text: str) -> int:
    value = _args.integer_at_least(1)(text)
    if not 2 <= value <= 2001:
        raise argparse.ArgumentTypeError(f"must be 2 to 2001, got {value}")
    return value


def _horizontal_plane(m: Machine) -> str:
    """The world plane normal to the axis gravity is most along."""
    vertical = int(np.argmax(np.abs(np.asarray(m.gravity))))
    return ("yz", "xz", "xy")[vertical]


def _print_summary(
    s: dict[str, Any], ranges: dict[str, Any], where: str, written: list[Path]
) -> None:
    from .. import pictures

    inside = s["inside"]
    print(f"  inside: {inside.mean() * 100:.1f} % of the grid")
    for c in sorted(set(s["reason"][~inside].tolist())):
        share = np.sum(s["reason"] == c) / inside.size * 100
        print(f"  outside by {pictures.REASONS[c]}: {share:.1f} % of the grid")
    if inside.any():
        cond = s["cond_j1inv"][inside]
        print(f"  cond(J1^-1) inside: {cond.min():.3g} to {cond.max():.3g}")
    for k, r in ranges.items():
        text = (
            f"{where} is outside the workspace"
            if r is None
            else (f"{np.degrees(r[0]):.2f} to {np.degrees(r[1]):.2f} deg")
        )
        print(f"  rotation about {k} at {where}: {text}")
    for p in written:
        print(f"wrote {p}")
