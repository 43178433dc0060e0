"""The control study (issues 16, 18): seven controllers in the loop on the tilted circle, its CSV,
table, figure and command, on a short stretch of the motion so that it takes seconds."""

from __future__ import annotations

import dataclasses
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest

import hexapod
from cli_helpers import run_cli
from hexapod import studies
from hexapod.studies import control as cstudy

ROOT = Path(__file__).resolve().parent.parent
DURATION = 0.25  # s of the 12.8 s motion: through the S-curve's first jerk phases


@pytest.fixture(scope="module")
def study() -> cstudy.ControlStudy:
    return cstudy.control_study(duration=DURATION)


def test_the_seven_controllers_run_in_order_to_the_end(study: cstudy.ControlStudy) -> None:
    names = ["pid", "pid_ff", "ct", "ct_fc", "ct_mm", "ct_fc_mm", "lqr"]
    assert list(cstudy.CONTROLLERS) == names and list(study.runs) == names
    assert study.skipped == ()
    for name, run in study.runs.items():
        assert run.name == name and run.label == cstudy.LABELS[name]
        assert run.finished and run.status == "ok", (name, run.message)
        # A row per 1 ms sample from 0 to the end.
        assert run.t[0] == 0.0 and run.t[-1] == pytest.approx(DURATION, abs=1e-12)
        assert run.t.size == round(DURATION / 1e-3) + 1
        np.testing.assert_allclose(np.diff(run.t), 1e-3, rtol=1e-9)
    assert study.duration == DURATION and study.motion_duration == pytest.approx(12.8164, abs=1e-4)


def test_the_summary_is_the_records(study: cstudy.ControlStudy) -> None:
    for run in study.runs.values():
        e, o = run.position_error, run.orientation_error
        assert e.shape == o.shape == run.t.shape
        assert run.voltage.shape == run.current.shape == run.saturated.shape == (run.t.size, 6)
        assert run.peak_position_error == e.max() and run.peak_orientation_error == o.max()
        assert run.rms_position_error == pytest.approx(math.sqrt(np.mean(e**2)), rel=1e-12)
        assert run.peak_voltage == np.abs(run.voltage).max()
        assert run.peak_current == np.abs(run.current).max()
        assert run.samples_saturated == np.count_nonzero(run.saturated.any(axis=1))
        numbers = (
            run.peak_position_error,
            run.rms_position_error,
            run.peak_orientation_error,
            run.peak_voltage,
            run.peak_current,
        )
        assert all(math.isfinite(x) and x > 0 for x in numbers), (run.name, numbers)
        # Tracking, not drifting: every controller holds the circle to a few mm at worst.
        assert run.peak_position_error < 5e-3, run.name
    runs = study.runs
    assert study.friction_gain == runs["ct"].peak_position_error / runs["ct_fc"].peak_position_error
    assert (
        study.mismatched_friction_gain
        == runs["ct_mm"].peak_position_error / runs["ct_fc_mm"].peak_position_error
    )


def test_feed_forward_and_friction_compensation_lower_the_error(
    study: cstudy.ControlStudy,
) -> None:
    # What the study is for: on the friction plant, the model's feed-forward cuts the PID's
    # error by over an order of magnitude, and friction compensation computed torque's by a
    # factor (3.6 over these 0.25 s; 3.2 over the whole motion). A ct_fc run without the
    # friction in its model would give a gain of 1.
    runs = study.runs
    assert runs["pid_ff"].peak_position_error < 0.1 * runs["pid"].peak_position_error
    assert study.friction_gain > 2.0
    assert runs["ct_fc"].rms_position_error < 0.5 * runs["ct"].rms_position_error


def test_progress_runs_from_0_to_1_through_every_run() -> None:
    seen: list[float] = []
    cstudy.control_study(duration=0.01, progress=seen.append)
    assert seen == sorted(seen) and seen[-1] == 1.0 and 0.0 <= seen[0] < 0.1
    # Each run reports its own part: values inside every run's share of the bar.
    n = len(cstudy.CONTROLLERS)
    for k in range(n):
        lo, hi = 0.02 + 0.98 * k / n, 0.02 + 0.98 * (k + 1) / n
        assert any(lo <= x <= hi for x in seen), (k, seen)


def test_without_scipy_the_lqr_is_skipped_and_said(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "scipy", None)
    monkeypatch.setitem(sys.modules, "scipy.linalg", None)
    short = cstudy.control_study(duration=0.01)
    assert list(short.runs) == [n for n in cstudy.CONTROLLERS if n != "lqr"]
    assert short.skipped == ("lqr",)
    assert re.search(r"^lqr\s+not run: its design needs scipy", cstudy.format_summary(short), re.M)


def test_the_amplifier_is_added_and_never_exceeded(study: cstudy.ControlStudy) -> None:
    # The default machine's [actuator] has no limits: the study adds 80 V and 10 A.
    assert study.amplifier_added == ("voltage_max", "current_max")
    assert (study.voltage_max, study.current_max) == (80.0, 10.0)
    for run in study.runs.values():
        assert np.abs(run.voltage).max() <= 80.0 * (1 + 1e-12)
    # Exact tracking fits inside it (the paper's feed-forward peaks near 61 V and 6.7 A over
    # the whole motion; less over its start).
    assert 0 < study.feedforward_voltage < 80.0 and 0 < study.feedforward_current < 10.0
    text = cstudy.format_summary(study)
    assert "voltage_max and current_max added by the study" in text


def test_a_machines_own_amplifier_is_kept() -> None:
    m = hexapod.Machine.ingersoll().replace(actuator={"voltage_max": 90.0})
    plant, added = cstudy._plant(m)
    assert added == ("current_max",)
    assert plant.actuator is not None
    assert plant.actuator["voltage_max"] == 90.0 and plant.actuator["current_max"] == 10.0


def test_the_mismatched_model_is_heavier_and_has_half_the_friction(
    study: cstudy.ControlStudy,
) -> None:
    plant, _ = cstudy._plant(hexapod.Machine.ingersoll())
    wrong = cstudy._mismatched(plant)
    assert plant.platform_mass is not None and wrong.platform_mass is not None
    assert wrong.platform_mass == pytest.approx(1.2 * plant.platform_mass, rel=1e-12)
    np.testing.assert_allclose(wrong.platform_com, plant.platform_com, atol=1e-15)
    np.testing.assert_allclose(
        wrong.platform_inertia, 1.2 * np.asarray(plant.platform_inertia), rtol=1e-12
    )
    assert wrong.friction is not None and wrong.friction["coefficient"] == pytest.approx(0.05)
    assert study.model_payload == pytest.approx(60.0) and study.model_coefficient == 0.05
    # The wrong model shows: computed torque on it tracks worse than on the exact one.
    runs = study.runs
    assert runs["ct_mm"].peak_position_error > runs["ct"].peak_position_error


def test_the_table_names_every_controller_and_the_pid_design(study: cstudy.ControlStudy) -> None:
    text = cstudy.format_summary(study)
    for name, run in study.runs.items():
        row = re.search(
            rf"^{name}\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)"
            rf"\s+(\d+)\s+yes$",
            text,
            re.M,
        )
        assert row is not None, (name, text)
        assert float(row.group(1)) == pytest.approx(run.peak_position_error * 1e6, abs=1e-3)
        assert int(row.group(6)) == run.samples_saturated
    assert text.count(study.pid_assumptions) == 1 and "linearized at home" in text
    assert "friction compensation" in text and f"{study.friction_gain:.2f}x" in text


def test_the_csv_is_every_record_row_by_row(study: cstudy.ControlStudy, tmp_path: Path) -> None:
    path = tmp_path / "control.csv"
    cstudy.write_csv(study, path)
    lines = path.read_text().splitlines()
    assert lines[0].startswith("# control study")
    header = lines[1].split(",")
    assert header == cstudy.csv_columns()
    assert header[:4] == ["controller", "t", "position_error", "orientation_error"]
    assert header[4:] == [
        f"{k}_{j}" for k in ("voltage", "current", "saturated") for j in range(1, 7)
    ]
    rows = [line.split(",") for line in lines[2:]]
    per_run = study.runs["pid"].t.size
    assert len(rows) == sum(r.t.size for r in study.runs.values()) == len(study.runs) * per_run
    names = [row[0] for row in rows]
    assert names == [n for n, r in study.runs.items() for _ in range(r.t.size)]
    numbers = np.array([[float(x) for x in row[1:]] for row in rows])
    start = 0
    for run in study.runs.values():
        block = numbers[start : start + run.t.size]
        start += run.t.size
        np.testing.assert_allclose(block[:, 0], run.t, rtol=1e-14)
        np.testing.assert_allclose(block[:, 1], run.position_error, rtol=1e-14)
        np.testing.assert_allclose(block[:, 3:9], run.voltage, rtol=1e-14, atol=1e-300)
        np.testing.assert_array_equal(block[:, 15:21], run.saturated)


def test_the_figure_is_drawn(study: cstudy.ControlStudy, tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    fig = cstudy.plot(study, tmp_path / "control.png")
    assert (tmp_path / "control.png").stat().st_size > 10_000
    axes = fig.get_axes()
    n = len(cstudy.CONTROLLERS)
    assert len(axes) == 2 + n
    assert axes[0].get_yscale() == "log" and axes[1].get_yscale() == "log"
    assert len(axes[0].get_lines()) == n  # one error curve per controller


def test_a_bad_duration_is_refused_naming_it() -> None:
    for bad in (-1.0, 0.0, math.nan, math.inf, 1e-4, 20.0):
        with pytest.raises(ValueError, match=r"^duration: "):
            cstudy.control_study(duration=bad)


def test_a_machine_without_friction_is_refused_naming_the_table() -> None:
    d = hexapod.Machine.ingersoll().to_dict()
    del d["friction"]
    with pytest.raises(hexapod.MissingTableError) as e:
        cstudy.control_study(hexapod.Machine.from_dict(d), duration=0.01)
    assert e.value.table == "[friction]"


def test_a_circle_off_the_stroke_is_refused_before_any_run_with_what_fits() -> None:
    desk = hexapod.Machine.example("desk")
    with pytest.raises(hexapod.StrutOutOfRangeError, match="the largest radius that fits is"):
        cstudy.control_study(desk, duration=0.01)
    small = cstudy.control_study(desk, duration=0.01, radius=0.05)
    assert small.radius == 0.05 and all(r.finished for r in small.runs.values())


def test_peaks_skip_the_nan_of_a_run_stopped_at_its_start() -> None:
    assert cstudy._peak(np.array([np.nan, -2.0, 1.0])) == 2.0
    assert math.isnan(cstudy._peak(np.full((1, 6), np.nan)))


def test_the_package_exports_the_study() -> None:
    assert studies.control_study is cstudy.control_study
    assert studies.ControlStudy is cstudy.ControlStudy


# --- the command ------------------------------------------------------------------------


def test_study_control_writes_its_csv_and_prints_the_table(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # the CSV alone, and the hint
    out = tmp_path / "o"
    code, stdout, err = run_cli(
        ["study", "control", "--duration", "0.05", "--out", str(out)], capsys
    )
    assert code == 0, err
    assert "control.png was not drawn" in err
    lines = (out / "control.csv").read_text().splitlines()
    assert lines[1] == ",".join(cstudy.csv_columns())
    assert len(lines) == 2 + len(cstudy.CONTROLLERS) * 51
    for name in cstudy.CONTROLLERS:
        assert re.search(rf"^{name}\s+\d", stdout, re.M), stdout
    assert f"wrote {out / 'control.csv'}" in stdout
    assert not (out / "control.png").exists()


def test_a_run_that_stopped_is_written_and_said_and_exits_1(
    study: cstudy.ControlStudy,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    why = "stopped at t = 0.25: strut 0 length 3.9 m is outside the stroke [2.1, 3.6] m"
    stopped = dataclasses.replace(study.runs["ct"], status="stopped", message=why)
    broken = dataclasses.replace(study, runs={**study.runs, "ct": stopped}, friction_gain=math.nan)
    monkeypatch.setattr(cstudy, "control_study", lambda *args, **kwargs: broken)
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    out = tmp_path / "o"
    code, stdout, err = run_cli(["study", "control", "--out", str(out)], capsys)
    assert code == 1
    # The table and the files have it; stderr says why, struts counted from 1.
    assert re.search(r"^ct .* no \(stopped at t = 0\.2500 s\)$", stdout, re.M), stdout
    assert "exact model n/a (a run did not finish)" in stdout
    assert (
        "hexapod: study control: run ct stopped at t = 0.25 s: stopped at t = 0.25: strut 1 " in err
    )
    assert (out / "control.csv").exists()


def test_ctrl_c_during_the_study_exits_130_in_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from hexapod.cli._io import Progress

    def interrupt(self: Progress, fraction: float) -> None:
        if fraction > 0.5:  # inside the fourth run
            raise KeyboardInterrupt

    monkeypatch.setattr(Progress, "__call__", interrupt)
    out = tmp_path / "o"
    code, stdout, err = run_cli(
        ["study", "control", "--duration", "0.02", "--out", str(out)], capsys
    )
    assert code == 130 and stdout == ""
    assert "Traceback" not in err and err.strip().endswith("hexapod: interrupted")
    assert not (out / "control.csv").exists()


@pytest.mark.parametrize(
    ("value", "says"),
    [
        ("-0.1", "must be > 0, got -0.1"),
        ("nan", "must be finite, got nan"),
        ("0", "must be > 0"),
        ("30", "at most the motion's 12.8164 s, got 30"),
    ],
)
def test_a_bad_duration_exits_2_naming_it(
    value: str, says: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "o"
    code, stdout, err = run_cli(
        ["study", "control", "--duration", value, "--out", str(out)], capsys
    )
    assert code == 2 and stdout == ""
    assert "--duration" in err and says in err, err
    assert not out.exists()


def test_study_control_needs_the_friction_table(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    d = hexapod.Machine.ingersoll().to_dict()
    del d["friction"]
    path = tmp_path / "bare.toml"
    hexapod.Machine.from_dict(d).to_toml(path)
    argv = [
        "study",
        "control",
        "--machine",
        str(path),
        "--duration",
        "0.01",
        "--out",
        str(tmp_path / "o"),
    ]
    code, _, err = run_cli(argv, capsys)
    assert code == 2 and "--machine: study control needs [friction]" in err, err


def test_the_control_doc_examples_run() -> None:
    """The first example, the LQR's, then the Python controller's in the first's scope."""
    text = (ROOT / "docs" / "control.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert len(blocks) == 3 and "control.Lqr" in blocks[1]
    assert "class FeedForwardAndP" in blocks[2]
    scope: dict[str, object] = {}
    for block in (blocks[0], blocks[2]):
        exec(compile(block, "docs/control.md", "exec"), scope)
    for name in ("r", "r2"):
        r = scope[name]
        assert r.status == "ok"  # type: ignore[attr-defined]
        assert float(np.max(r.position_error)) < 1e-4  # type: ignore[attr-defined]
    lqr: dict[str, object] = {}
    exec(compile(blocks[1], "docs/control.md", "exec"), lqr)
    r = lqr["r"]
    assert r.status == "ok"  # type: ignore[attr-defined]
    # The 1 mm offset regulated away within the 0.3 s shown.
    assert float(np.asarray(r.position_error)[-1]) < 1e-8  # type: ignore[attr-defined]
