"""Ctrl-C during a simulation (issue 14, item 8): it printed a traceback and saved nothing. Now
the KeyboardInterrupt carries the record up to the last step done, and `hexapod simulate`
writes it, says so in one line and exits 130."""

from __future__ import annotations

import os
import signal
import threading
from pathlib import Path

import numpy as np
import pytest

import hexapod
from hexapod import trajectory
from hexapod.cli import main
from hexapod.cli._io import Progress

M = hexapod.Machine.ingersoll()


def _check_partial(record: hexapod.Record, t_end: float) -> None:
    assert record.status == "interrupted", record.status
    assert "interrupted at t = " in record.message
    t = np.asarray(record.t)
    assert 0.0 < t[-1] < t_end and np.all(np.diff(t) > 0)
    for key in ("q", "qd", "current", "l"):
        assert np.all(np.isfinite(np.asarray(record[key]))), key
    assert np.asarray(record.q).shape == (t.size, 6)


def test_a_keyboard_interrupt_from_the_voltage_callable_keeps_the_record() -> None:
    hold = M.feedforward(trajectory.dwell(M.home, 1.0), [0.0]).voltage[0]

    def v(t: float) -> np.ndarray:
        if t > 0.3:
            raise KeyboardInterrupt
        return hold

    with pytest.raises(KeyboardInterrupt) as e:
        M.simulate(1.0, 1e-3, v)
    _check_partial(e.value.record, 1.0)
    # The record is the run's, as far as it went: the platform held at home.
    assert np.max(np.abs(np.asarray(e.value.record.q) - M.home)) < 1e-9


def test_a_keyboard_interrupt_from_progress_keeps_the_record() -> None:
    traj = trajectory.tilted_circle("scurve")
    calls = []

    def progress(fraction: float) -> None:
        calls.append(fraction)
        if fraction > 0:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt) as e:
        M.simulate(traj.duration, 1e-4, traj, record_every=100, progress=progress)
    _check_partial(e.value.record, traj.duration)
    assert len(calls) == 1
    q, *_ = traj.sample(np.asarray(e.value.record.t))
    assert np.max(np.abs(np.asarray(e.value.record.q) - q)) < 1e-8  # it tracked to there


def test_sigint_during_the_run_interrupts_it_between_chunks() -> None:
    """A real SIGINT, sent while the run is in Rust with the GIL released, is seen between
    chunks of steps (the signal is sent once the run has done its first chunk)."""
    traj = trajectory.tilted_circle("scurve")
    started = threading.Event()

    def send() -> None:
        started.wait(30)
        os.kill(os.getpid(), signal.SIGINT)

    # Python turns SIGINT into KeyboardInterrupt only if it was not ignored when it started
    # (a shell's background job starts with SIGINT ignored): say so for this test.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    sender = threading.Thread(target=send)
    sender.start()
    try:
        with pytest.raises(KeyboardInterrupt) as e:
            # 1.3e6 steps with friction: far longer than the signal takes to arrive.
            M.simulate(traj.duration, 1e-5, traj, record_every=1000, friction=True,
                       progress=lambda f: started.set())  # fmt: skip
    finally:
        sender.join()
        signal.signal(signal.SIGINT, previous)
    _check_partial(e.value.record, traj.duration)


def test_the_command_line_writes_the_record_and_exits_130(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    def interrupt(self: Progress, fraction: float) -> None:
        if fraction > 0:
            raise KeyboardInterrupt

    monkeypatch.setattr(Progress, "__call__", interrupt)
    out = tmp_path / "run.csv"
    argv = ["simulate", "--trajectory", "circle-scurve", "--dt", "1e-4", "--out", str(out)]
    assert main(argv) == 130
    _, err = capsys.readouterr()
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1].startswith("hexapod: interrupted at t = ")
    assert "status interrupted" in err
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    assert table.shape[1] == 19 and 0 < table[-1, 0] < 12.8
    # The file itself says it is not the whole run.
    last = out.read_text().rstrip().splitlines()[-1]
    assert last.startswith("# status interrupted: interrupted at t = "), last
    assert np.all(np.isfinite(table[:, 1:13]))
    # Any other command: one line, exit 130.
    monkeypatch.setattr(Progress, "__call__", interrupt)
    assert main(["study", "circle", "--samples", "50000", "--out", str(tmp_path / "s")]) == 130
    _, err = capsys.readouterr()
    assert "Traceback" not in err and err.strip().endswith("hexapod: interrupted")
