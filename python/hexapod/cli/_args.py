"""The command line's arguments: the parser, a command's own parser (`add_command`),
argparse's number types, the options several commands share (--machine, --csv/--json/--out,
--units/--degrees, --pose) and the units these set."""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypeAlias

import numpy as np
from numpy.typing import NDArray

from .. import tables
from .._core import EXAMPLES, Machine

Array = NDArray[np.float64]

Commands: TypeAlias = "argparse._SubParsersAction[argparse.ArgumentParser]"
"""The subcommands of a parser, to which each command module adds its own."""

EPILOG = (
    "Exit status: 0 success, 1 the computation did not succeed (the reason on stderr), "
    "2 bad usage or a bad input file, 130 interrupted (Ctrl-C; simulate writes its record "
    "up to there first)."
)

MACHINE_HELP = (
    "machine file (TOML, or JSON by its suffix), or the name of one that ships with hexapod "
    f"({', '.join(EXAMPLES)}); default: the paper's Ingersoll hexapod"
)


class Parser(argparse.ArgumentParser):
    """argparse's parser, with negative numbers in exponent form (`--pose 0 0 -1e-3 ...`)
    read as numbers: argparse alone takes `-1e-3` for an option and says the argument
    before it is short. `-inf` and `-nan` are numbers too, so that the argument's own
    check names them."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(
            r"^-((\d+\.?\d*|\.\d+)([eE][-+]?\d+)?|inf|infinity|nan)$", re.IGNORECASE
        )


def add_command(
    commands: Commands,
    name: str,
    help: str,
    description: str,
    run: Callable[[argparse.Namespace], int] | None = None,
    options: Sequence[Callable[[argparse.ArgumentParser], None]] = (),
    epilog: str | None = EPILOG,
) -> argparse.ArgumentParser:
    """The parser of command `name` among `commands`, with the shared `options` (`common_options`,
    `unit_options`, ...) first, and `run` as what `main` runs (`args.run(args)`, its exit
    status); a command made of subcommands has no `run` of its own."""
    p = commands.add_parser(name, help=help, description=description, epilog=epilog)
    for option in options:
        option(p)
    if run is not None:
        p.set_defaults(run=run)
    return p


# --- number types -------------------------------------------------------------------------


def finite_float(text: str) -> float:
    """argparse type: a finite number."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text}")
    return value


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value


def non_negative_float(text: str) -> float:
    """argparse type: a finite number >= 0."""
    value = finite_float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return value


def integer_at_least(minimum: int) -> Callable[[str], int]:
    """argparse type: an integer of at least `minimum`."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be at least {minimum}, got {value}")
        return value

    return parse


# --- shared options -----------------------------------------------------------------------


def machine_option(p: argparse.ArgumentParser) -> None:
    """--machine FILE|NAME."""
    p.add_argument("--machine", metavar="FILE|NAME", type=Path, help=MACHINE_HELP)


def common_options(p: argparse.ArgumentParser) -> None:
    """--machine, and the output's format and place: --csv or --json, --out FILE."""
    machine_option(p)
    fmt = p.add_mutually_exclusive_group()
    fmt.add_argument("--csv", action="store_true", help="write CSV")
    fmt.add_argument("--json", action="store_true", help="write JSON")
    p.add_argument(
        "--out",
        metavar="FILE",
        type=Path,
        help="write to FILE, not stdout: CSV if it ends in .csv, JSON if in .json, the "
        "text table otherwise (unless --csv or --json)",
    )


def pose_option(
    p: argparse.ArgumentParser, help: str = "X Y Z a1 a2 a3", flag: str = "--pose"
) -> None:
    """`flag` with a pose's six numbers, in the units of --units and --degrees."""
    p.add_argument(flag, nargs=6, type=finite_float, metavar="N", help=help)


def unit_options(p: argparse.ArgumentParser) -> None:
    """--units and --degrees: the units of every pose and length the command reads and
    writes (the library itself is SI)."""
    p.add_argument(
        "--units",
        choices=tuple(tables.LENGTH_UNITS),
        help="unit of the lengths and positions the command reads and writes (default: the "
        "machine file's `units`, else m)",
    )
    p.add_argument(
        "--degrees",
        action="store_true",
        help="angles in degrees, in and out (default: radians)",
    )


class Units:
    """The command line's units of lengths and angles: `--units` (default: the machine
    file's `units`, else m) and `--degrees` (default: radians). Poses, strut lengths and
    every other length a command reads or writes are in them; the library is SI."""

    def __init__(self, args: argparse.Namespace, m: Machine) -> None:
        self.length: str = getattr(args, "units", None) or m.units or "m"
        self.degrees: bool = bool(getattr(args, "degrees", False))
        self.scale = tables.LENGTH_UNITS[self.length]
        self.angle = math.pi / 180.0 if self.degrees else 1.0

    @property
    def si(self) -> bool:
        return self.length == "m" and not self.degrees

    def pose_in(self, q: Array) -> Array:
        """Poses (or their rates), (N, 6), from these units to SI."""
        out = np.array(q, dtype=np.float64, copy=True)
        out[..., :3] *= self.scale
        out[..., 3:] *= self.angle
        return out

    def pose_out(self, q: Array) -> Array:
        out = np.array(q, dtype=np.float64, copy=True)
        out[..., :3] /= self.scale
        out[..., 3:] /= self.angle
        return out

    def length_in(self, x: Any) -> Any:
        return None if x is None else np.asarray(x, dtype=np.float64) * self.scale

    def length_out(self, x: Any) -> Any:
        return np.asarray(x, dtype=np.float64) / self.scale

    def radius(self, given: float | None) -> float:
        """The circle's radius in m: `--radius` in these units, or the paper's 0.40 m."""
        return 0.40 if given is None else float(given) * self.scale

    def note(self) -> str:
        """The units in words, for summaries: "lengths in mm, angles in degrees"."""
        return f"lengths in {self.length}, angles in {'degrees' if self.degrees else 'rad'}"
