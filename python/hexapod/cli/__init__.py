"""The `hexapod` command (also `python -m hexapod`): `main` parses the arguments and runs one
command, each in a module of its own:

    hexapod ik | fk                    inverse and forward kinematics       (cli.ik, cli.fk)
    hexapod machine show | validate | convert | example | import-linuxcnc  (cli.machine)
    hexapod simulate                   the platform with its drives         (cli.simulate)
    hexapod workspace                  the reachable set, rotation ranges   (cli.workspace)
    hexapod draw                       a picture of the machine at a pose   (cli.draw)
    hexapod study circle | friction    the paper's Fig. 8 and Fig. 10       (cli.study)
    hexapod study control              seven controllers on the tilted circle (cli.study)
    hexapod study calibration          calibration of a synthetic built machine (cli.study)
    hexapod calibrate                  fit joints and offsets to measurements (cli.calibrate)

What they share is below them: `cli._args` (the parser, number types, shared options, units),
`cli._io` (exit statuses, messages, progress bar, reading and writing) and `cli._motion` (the
trajectories `--trajectory` names). Every command takes --help.

Exit status: 0 success, 1 a computation that did not succeed (not converged, out of the
stroke, singular, a simulation that stopped) with the reason on stderr, 2 bad usage or a bad
input file (the message names the file, row, field or argument), 130 interrupted (Ctrl-C).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from .._core import __version__
from . import _args, _io, calibrate, draw, fk, ik, machine, simulate, study, workspace

__all__ = ["main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Run the `hexapod` command with `argv` (default `sys.argv[1:]`); returns the exit
    status (0 done, 1 the computation failed, 2 bad usage or machine file)."""
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # --help, --version (0) and usage errors (2)
        return e.code if isinstance(e.code, int) else _io.EXIT_USAGE
    try:
        status: int = args.run(args)
    except _io.UsageError as e:  # a bad argument or input file, found by the command
        _io.error(str(e))
        return _io.EXIT_USAGE
    except KeyboardInterrupt:  # Ctrl-C: one line, no traceback (simulate saves its record first)
        print(file=sys.stderr)
        _io.error("interrupted")
        return _io.EXIT_INTERRUPTED
    except BrokenPipeError:  # stdout closed early (`hexapod ... | head`); the files are written
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())  # no second error when Python flushes it
        except (OSError, ValueError):
            pass
        return _io.EXIT_FAILED
    return status


def _parser() -> argparse.ArgumentParser:
    parser = _args.Parser(
        prog="hexapod",
        description="Kinematics, dynamics and the studies of Stewart-platform machine tools "
        "(Harib & Srinivasan, 2003). Every command takes --help.",
        epilog="Exit status: 0 success, 1 a computation that did not succeed (the reason on "
        "stderr), 2 bad usage or a bad input file, 130 interrupted (Ctrl-C).",
    )
    parser.add_argument("--version", action="version", version=f"hexapod {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for command in (
        study,
        ik,
        fk,
        machine,
        simulate,
        workspace,
        draw,
        calibrate,
    ):  # the order of --help
        command.add_parser(commands)
    return parser
