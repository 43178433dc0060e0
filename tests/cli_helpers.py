"""What the tests of the `hexapod` command share: running it in-process, and its progress bar
as a terminal shows it."""

from __future__ import annotations

import pytest

from hexapod.cli import main
from hexapod.cli._io import Progress


def run_cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    """`hexapod argv`, in-process: the exit status, stdout and stderr."""
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


class EagerProgress(Progress):
    """The progress bar on a terminal, drawn from the start (not after a second): put in the
    place of a command's `Progress`, it shows every update the command makes."""

    def __init__(self, label: str) -> None:
        super().__init__(label, after=0.0)
        self.tty = True
