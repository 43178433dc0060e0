"""The parts of `make linuxcnc-test` (b) that need no LinuxCNC (integrations/linuxcnc/test/sim):
the comparison of two runs' joint commands, and the headless copy of the sample config. The
runs themselves, and the module, are `make linuxcnc-test`'s (docs/linuxcnc.md)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest

SIM = Path(__file__).resolve().parents[1] / "integrations" / "linuxcnc" / "test" / "sim"


def load(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, SIM / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


compare_runs = load("compare_runs")
make_config = load("make_config")

HOME = [29.7466] * 6


def trajectory(pauses: tuple[int, int], offset: float = 0.0) -> list[list[float]]:
    """Zeros before homing, the homed joints, a move of 1500 cycles with a stop of pauses[0]
    cycles in the middle, then pauses[1] cycles at rest; `offset` added to joint 3 while
    moving."""
    rows = [[0.0] * 6] * 50 + [HOME] * 30
    for k in range(1500):
        if k == 750:
            rows += [rows[-1]] * pauses[0]
        step = 1e-3 * (k + 1)
        row = [h + step * (j + 1) for j, h in enumerate(HOME)]
        row[3] += offset
        rows.append(row)
    return rows + [rows[-1]] * pauses[1]


def write(path: Path, rows: list[list[float]], overruns: int = 0, skip: int | None = None) -> str:
    lines = [f"# overruns {overruns}"]
    for n, row in enumerate(rows, start=1):
        if n != skip:
            lines.append(" ".join([str(n), *map(repr, row)]))
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def run(monkeypatch: pytest.MonkeyPatch, a: str, b: str) -> int:
    monkeypatch.setattr(sys, "argv", ["compare_runs.py", a, b])
    return int(compare_runs.main())


def test_runs_that_pause_for_different_times_compare_equal(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    a = write(tmp_path / "a.log", trajectory((12, 300)))
    b = write(tmp_path / "b.log", trajectory((40, 120), offset=5e-10))
    assert run(monkeypatch, a, b) == 0
    out = capsys.readouterr().out
    assert "1502 and 1502 moving" in out and "5e-10 in" in out


def test_a_difference_above_1e9_fails(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    a = write(tmp_path / "a.log", trajectory((12, 300)))
    b = write(tmp_path / "b.log", trajectory((12, 300), offset=2e-9))
    assert run(monkeypatch, a, b) == 1
    assert "FAILED" in capsys.readouterr().out


def test_a_run_that_stops_early_fails(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    a = write(tmp_path / "a.log", trajectory((12, 300)))
    b = write(tmp_path / "b.log", trajectory((12, 300))[:1200])
    assert run(monkeypatch, a, b) == 1
    assert "different numbers of moving cycles" in capsys.readouterr().out


def test_a_run_that_never_moves_fails(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    still = [[0.0] * 6] * 50 + [HOME] * 2000
    a, b = write(tmp_path / "a.log", still), write(tmp_path / "b.log", still)
    assert run(monkeypatch, a, b) == 1
    assert "barely moved" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("overruns", "skip", "message"),
    [(3, None, "the sampler overran"), (0, 400, "sample 400 missing")],
)
def test_lost_cycles_are_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, overruns: int, skip: int | None, message: str
) -> None:
    a = write(tmp_path / "a.log", trajectory((12, 300)))
    b = write(tmp_path / "b.log", trajectory((12, 300)), overruns=overruns, skip=skip)
    with pytest.raises(SystemExit, match=message):
        run(monkeypatch, a, b)


SAMPLE_INI = """[DISPLAY]
DISPLAY = axis
PYVCP = hexapod.xml
INTRO_GRAPHIC = linuxcnc.gif

[HAL]
HALUI   = halui
HALFILE = LIB:basic_sim.tcl
HALFILE = kinematics.hal
HALCMD  = loadusr -W hexagui
HALCMD  = net :kinstype-select <= motion.analog-out-03 => motion.switchkins-type
POSTGUI_HALFILE = hexapod_postgui.hal

[KINS]
KINEMATICS = genhexkins
JOINTS = 6
"""
SAMPLE_HAL = "setp genhexkins.base.0.x -22.950\nnet tool-offset genhexkins.tool-offset x.y\n"


@pytest.mark.parametrize("kins", ["genhexkins", "hexakins"])
def test_config_copy_is_headless_and_renames_only_for_hexakins(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, kins: str
) -> None:
    sample = tmp_path / "sample"
    sample.mkdir()
    (sample / "hexapod.ini").write_text(SAMPLE_INI)
    (sample / "kinematics.hal").write_text(SAMPLE_HAL)
    out = tmp_path / kins
    monkeypatch.setattr(sys, "argv", ["make_config.py", str(sample), str(out), kins])
    assert make_config.main() == 0
    ini = (out / "hexapod.ini").read_text()
    hal = (out / "kinematics.hal").read_text()
    for gone in ("PYVCP", "POSTGUI_HALFILE", "INTRO_GRAPHIC", "hexagui", "= axis"):
        assert gone not in ini
    assert f"DISPLAY = {SIM / 'hexa_display.py'}" in ini
    assert "HALFILE = LIB:basic_sim.tcl -no_use_hal_manualtoolchange" in ini
    assert f"HALFILE = kinematics.hal\nHALFILE = {SIM / 'sampler.hal'}" in ini
    assert "motion.switchkins-type" in ini
    assert f"KINEMATICS = {kins}\n" in ini
    assert hal == SAMPLE_HAL.replace("genhexkins.", f"{kins}.")
    assert (sample / "hexapod.ini").read_text() == SAMPLE_INI  # the sample is not touched


def test_config_copy_refuses_another_module(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(sys, "argv", ["make_config.py", str(tmp_path), str(tmp_path / "o"), "x"])
    with pytest.raises(SystemExit, match="KINS must be genhexkins or hexakins, got 'x'"):
        make_config.main()
