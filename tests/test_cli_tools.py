"""The tool subcommands of `hexapod`: ik, fk, machine show|validate|convert, simulate — their
outputs in each format, and exit statuses 0 (done), 1 (computation failed), 2 (bad usage or
input), with messages that name the file, row and argument."""

from __future__ import annotations

import io
import itertools
import json
import re
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import hexapod
from cli_helpers import EagerProgress, run_cli
from hexapod import trajectory

ROOT = Path(__file__).resolve().parent.parent
DESK = str(ROOT / "crates" / "hexa-core" / "machines" / "desk.toml")


def _poses(m: hexapod.Machine, n: int) -> np.ndarray:
    rng = np.random.default_rng(3)
    return np.asarray(m.home) + rng.uniform(-1, 1, (n, 6)) * [0.02, 0.02, 0.02, 0.05, 0.05, 0.05]


def test_ik_from_arguments_and_files_in_every_format(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    m = hexapod.Machine.ingersoll()
    q = _poses(m, 4)
    code, out, _ = run_cli(["ik", "--pose", *(repr(float(x)) for x in q[0]), "--json"], capsys)
    assert code == 0
    (got,) = json.loads(out)  # JSON output is always a list of rows
    assert [got[f"l{i + 1}"] for i in range(6)] == m.ik(q[0]).tolist()
    path = tmp_path / "q.csv"
    np.savetxt(path, q, delimiter=",", header="X,Y,Z,a1,a2,a3", comments="", fmt="%.17g")
    code, out, _ = run_cli(["ik", "--input", str(path), "--csv"], capsys)
    lines = out.strip().splitlines()
    assert code == 0 and lines[0] == "l1,l2,l3,l4,l5,l6"
    np.testing.assert_array_equal(np.loadtxt(lines[1:], delimiter=","), m.ik(q))
    jpath = tmp_path / "q.json"
    jpath.write_text(json.dumps({"q": q.tolist()}))
    out_file = tmp_path / "l.json"
    code, out, _ = run_cli(["ik", "--input", str(jpath), "--out", str(out_file)], capsys)
    assert code == 0 and f"wrote {out_file}" in out
    rows = json.loads(out_file.read_text())
    assert [r["l1"] for r in rows] == m.ik(q)[:, 0].tolist()
    code, out, _ = run_cli(
        ["ik", "--machine", DESK, "--pose", "0", "0", "0.25", "0", "0", "0"], capsys
    )
    assert code == 0 and out.splitlines()[0].split() == [f"l{i + 1}" for i in range(6)]


def test_fk_round_trip_and_failure(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    m = hexapod.Machine.from_toml(DESK)
    q = _poses(m, 5)
    path = tmp_path / "l.csv"
    np.savetxt(path, m.ik(q), delimiter=",", fmt="%.17g")
    code, out, _ = run_cli(["fk", "--machine", DESK, "--input", str(path), "--csv"], capsys)
    assert code == 0
    table = np.loadtxt(out.strip().splitlines()[1:], delimiter=",")
    assert np.max(np.abs(table[:, :6] - q)) < 1e-9
    assert np.all(table[:, 6] == 1) and np.all(table[:, 8] < 1e-10)
    # Not converged within the cap: exit 1, the rows named, the last iterate printed.
    near = m.ik(q[0] + [0.02, 0, 0, 0, 0, 0])
    code, out, err = run_cli(
        ["fk", "--machine", DESK, "--max-iter", "1", "--lengths", *(repr(float(x)) for x in near)],
        capsys,
    )
    assert code == 1 and "fk did not converge; try --guess" in err, err
    rows = tmp_path / "two.csv"
    np.savetxt(rows, [m.ik(m.home), near], delimiter=",", fmt="%.17g")
    code, _, err = run_cli(
        ["fk", "--machine", DESK, "--max-iter", "1", "--input", str(rows)], capsys
    )
    assert code == 1 and "fk did not converge for 1 of 2 rows (rows 2)" in err, err
    # Lengths no pose has: a singular Jacobian on the way, exit 1 with the reason and no pose.
    code, out, err = run_cli(
        [
            "fk",
            "--machine",
            DESK,
            "--no-limits",
            "--lengths",
            "0.3",
            "0.3",
            "0.3",
            "0.3",
            "0.3",
            "0.6",
        ],
        capsys,
    )
    assert code == 1 and "singular" in err
    assert out == ""


@pytest.mark.parametrize(
    ("argv", "code", "message"),
    [
        (["ik"], 2, "give either --pose"),
        (["ik", "--pose", "1", "2"], 2, "--pose"),
        (["ik", "--pose", "0", "nan", "0", "0", "0", "0"], 2, "must be finite"),
        (["ik", "--pose", "0", "9", "0", "0", "-1.5708", "0"], 1, "strut 1 would be"),
        (["ik", "--input", "missing.csv"], 2, "cannot read it"),
        (
            ["ik", "--machine", "missing.toml", "--pose", "0", "0", "0", "0", "0", "0"],
            2,
            "--machine",
        ),
        (["fk", "--lengths", "3", "3", "3", "3", "3", "9"], 1, "strut 6 would be 9 m"),
        (["fk", "--lengths", "3", "3", "3", "3", "3", "3", "--tol", "-1"], 2, "--tol"),
        (["machine"], 2, "required"),
        (["machine", "convert", DESK, "out.yaml"], 2, "suffix must be .toml or .json"),
        (["simulate"], 2, "give either --trajectory"),
        (
            ["simulate", "--trajectory", "square"],
            2,
            "neither a named motion (circle, circle-scurve) nor a file",
        ),
        (["simulate", "--trajectory", "circle", "--dt", "0"], 2, "--dt"),
    ],
)
def test_errors_and_exit_statuses(
    argv: list[str],
    code: int,
    message: str,
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.chdir(tmp_path)
    got, _, err = run_cli(argv, capsys)
    assert got == code and message in err, err


def test_bad_input_files_name_the_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cases = {
        "short.csv": ("0,0.3,0,0,-1.57,0\n0,0.3,0\n", "line 2: expected 6 numbers, got 3"),
        "text.csv": ("0,0.3,0,0,-1.57,0\n0,x,0,0,0,0\n", "line 2: column Y is not a number ('x')"),
        "inf.csv": ("0,0.3,0,0,-1.57,inf\n", "line 1: column a3 is not finite"),
        "bad.json": ("[1, 2", "not valid JSON"),
        "key.json": ('{"l": [1, 2, 3, 4, 5, 6]}', "with the key 'q'"),
        "empty.csv": ("X,Y,Z,a1,a2,a3\n", "expected rows of 6 numbers"),
    }
    for name, (text, message) in cases.items():
        path = tmp_path / name
        path.write_text(text)
        code, _, err = run_cli(["ik", "--input", str(path)], capsys)
        assert code == 2 and str(path) in err and message in err, (name, err)


def test_machine_show_validate_convert(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(["machine", "show"], capsys)
    assert code == 0 and "ingersoll" in out and "[friction]" in out and "cond(J1^-1)" in out
    code, out, _ = run_cli(["machine", "show", "--machine", DESK, "--json"], capsys)
    assert code == 0
    assert hexapod.Machine.from_dict(json.loads(out)) == hexapod.Machine.from_toml(DESK)
    j = tmp_path / "desk.json"
    t = tmp_path / "desk.toml"
    assert run_cli(["machine", "convert", DESK, str(j)], capsys)[0] == 0
    assert run_cli(["machine", "convert", str(j), str(t)], capsys)[0] == 0
    assert hexapod.Machine.from_toml(t) == hexapod.Machine.from_toml(DESK)
    bad = tmp_path / "bad.toml"
    bad.write_text(Path(DESK).read_text().replace("mass = 2.0", "mass = -2.0", 1))
    code, out, _ = run_cli(["machine", "validate", DESK, str(j), str(bad)], capsys)
    assert code == 2
    lines = out.splitlines()
    assert lines[0].endswith("ok (desk, joints SS)") and lines[1].endswith("ok (desk, joints SS)")
    assert str(bad) in lines[2] and "platform.mass" in lines[2]
    assert run_cli(["machine", "validate", DESK], capsys)[0] == 0


def test_simulate_a_trajectory_and_a_voltage_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out_file = tmp_path / "sim.csv"
    code, out, err = run_cli(
        ["simulate", "--trajectory", "circle-scurve", "--t-end", "0.5", "--out", str(out_file)],
        capsys,
    )
    assert code == 0 and "status ok" in err and "position error" in err
    header = out_file.read_text().splitlines()[0].split(",")
    assert header[:7] == ["t", "X", "Y", "Z", "a1", "a2", "a3"] and header[-1] == "v6"
    table = np.loadtxt(out_file, delimiter=",", skiprows=1)
    traj = trajectory.tilted_circle("scurve")
    assert table.shape == (51, 19)
    assert np.max(np.abs(table[:, 1:4] - traj.sample(table[:, 0])[0][:, :3])) < 1e-9
    # The same voltages held on the grid, from a CSV: the run ends near the path.
    m = hexapod.Machine.ingersoll()
    volts = m.feedforward(traj, np.arange(100) * 1e-3).voltage
    vfile = tmp_path / "v.csv"
    np.savetxt(vfile, volts, delimiter=",")
    code, out, err = run_cli(
        ["simulate", "--voltages", str(vfile), "--json", "--record-every", "50"], capsys
    )
    assert code == 0, err
    rows = json.loads(out)
    assert [r["t"] for r in rows] == pytest.approx([0.0, 0.05, 0.1])
    # A run that leaves the stroke stops, exit 1, with the record up to there.
    push = np.full((1000, 6), 800.0)
    pfile = tmp_path / "push.csv"
    np.savetxt(pfile, push, delimiter=",")
    code, out, err = run_cli(["simulate", "--voltages", str(pfile), "--csv"], capsys)
    assert code == 1 and "stopped at t =" in err
    assert len(out.splitlines()) > 2


def test_workspace_writes_the_map_and_the_ranges(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # the PNG is tested below
    out = tmp_path / "ws"
    code, text, err = run_cli(
        ["workspace", "--machine", DESK, "--n", "31", "--out", str(out)], capsys
    )
    assert code == 0 and "matplotlib is not installed" in err
    table = np.loadtxt(out / "workspace.csv", delimiter=",", skiprows=2)
    head = (out / "workspace.csv").read_text().splitlines()
    # The reason codes are said in the file (issue 14, item 11).
    assert head[0].startswith("# X, Y in m; reason: 0 inside, 1 stroke, 2 spherical cone,")
    assert head[1] == "X,Y,inside,cond_j1inv,reason"
    m = hexapod.Machine.from_toml(DESK)
    for row in table[::97]:
        q = np.array(m.home, dtype=float)
        q[:2] = row[:2]
        assert bool(row[2]) == m.in_workspace(q)
    share = float(re.search(r"inside: ([\d.]+) %", text).group(1))  # type: ignore[union-attr]
    assert share == pytest.approx(100 * table[:, 2].mean(), abs=0.05)
    ranges = (out / "rotation_ranges.csv").read_text().splitlines()
    assert ranges[0] == "axis,lo_rad,hi_rad" and len(ranges) == 4
    lo, hi = (float(x) for x in ranges[3].split(",")[1:])
    assert (lo, hi) == pytest.approx(m.rotation_range(m.home, [0, 0, 1]))
    # Home outside its own limits: exit 1 with the reason.
    d = m.to_dict()
    d["limits"] = {"cond_j1inv_max": 2.0}
    tight = tmp_path / "tight.toml"
    hexapod.Machine.from_dict(d).to_toml(tight)
    code, _, err = run_cli(
        ["workspace", "--machine", str(tight), "--n", "5", "--out", str(out)], capsys
    )
    assert code == 1 and "home is outside the workspace: conditioning" in err


def test_draw_writes_the_numbers_behind_the_picture(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("matplotlib")
    png = tmp_path / "m.png"
    code, out, _ = run_cli(["draw", "--trajectory", "circle", "--out", str(png)], capsys)
    assert f"wrote {png}" in out
    assert code == 0 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = np.loadtxt(tmp_path / "m.csv", delimiter=",", skiprows=1)
    m = hexapod.Machine.ingersoll()
    np.testing.assert_allclose(rows[:, 7], m.ik(m.home))
    np.testing.assert_allclose(rows[:, 9], m.inverse_dynamics(m.home, np.zeros(6), np.zeros(6)))
    code, _, err = run_cli(
        ["draw", "--pose", "0", "-2", "0", "0", "-1.5708", "0", "--out", str(png)], capsys
    )
    assert code == 1 and "outside the stroke" in err
    assert run_cli(["draw", "--out", str(tmp_path / "m.jpg")], capsys)[0] == 2


def test_workspace_png(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("matplotlib")
    code, _, _ = run_cli(["workspace", "--n", "21", "--out", str(tmp_path)], capsys)
    png = tmp_path / "workspace.png"
    assert (
        code == 0 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    )


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bars_only_on_a_terminal_after_a_second(monkeypatch: pytest.MonkeyPatch) -> None:
    from hexapod.cli._io import Progress

    quiet = io.StringIO()
    monkeypatch.setattr(sys, "stderr", quiet)
    bar = Progress("run", after=0.0)
    bar(0.5)
    bar.close()
    assert quiet.getvalue() == ""  # not a terminal: nothing, even after the delay
    tty = _Tty()
    monkeypatch.setattr(sys, "stderr", tty)
    bar = Progress("run", after=3600.0)
    bar(0.5)
    assert tty.getvalue() == ""  # a terminal, but the run has been short
    bar = Progress("run", after=0.0)
    bar(0.5)
    bar(1.0)
    bar.close()
    text = tty.getvalue()
    assert "\rrun [" in text and "50.0 %" in text and text.endswith("100.0 %\n")
    # The commands report through it: a long simulation calls it between chunks.
    seen: list[float] = []
    m = hexapod.Machine.ingersoll()
    m.simulate(
        2.5, 1e-4, trajectory.tilted_circle("scurve"), record_every=100, progress=seen.append
    )
    assert seen == pytest.approx([0.4, 0.8, 1.0])


def test_the_studies_report_progress_and_give_the_same_numbers() -> None:
    from hexapod import studies
    from hexapod.studies import friction as friction_studies

    m = hexapod.Machine.ingersoll()
    seen: list[float] = []
    with_bar = studies.circle_study(m, samples=5001, progress=seen.append)
    plain = studies.circle_study(m, samples=5001)
    assert seen == pytest.approx([2000 / 4999, 4000 / 4999, 1.0])  # blocks of 2000
    np.testing.assert_array_equal(with_bar.t, plain.t)
    for key in studies.COMPONENTS:
        np.testing.assert_array_equal(with_bar.components[key], plain.components[key])
    np.testing.assert_array_equal(with_bar.voltage, plain.voltage)

    seen = []
    result = friction_studies.friction_study(m, samples=201, progress=seen.append)
    assert seen[0] == 0.0 and seen[-1] == 1.0
    assert all(b >= a for a, b in itertools.pairwise(seen))
    assert any(0.0 < x < 0.5 for x in seen) and any(0.5 < x < 1.0 for x in seen)
    again = friction_studies.friction_study(m, samples=201)
    np.testing.assert_array_equal(result.difference, again.difference)
    assert result.coefficient_for_paper == again.coefficient_for_paper

    class Stop(Exception):
        pass

    def stop(fraction: float) -> None:
        if fraction > 0.6:
            raise Stop

    with pytest.raises(Stop):
        friction_studies.friction_study(m, samples=201, progress=stop)


def test_a_failing_block_reports_the_row_in_the_whole_run() -> None:
    from hexapod.studies.circle import _in_blocks

    def run(t: np.ndarray) -> hexapod.Record:
        bad = np.flatnonzero(t >= 4500.0)
        if bad.size:
            err = hexapod.SingularError(f"row {bad[0]}: singular")
            raise err
        return hexapod.Record({"t": t, "components": {"a": 2 * t}})

    t = np.arange(5000.0)
    with pytest.raises(hexapod.SingularError, match="row 4500:"):
        _in_blocks(run, t, lambda fraction: None)
    good = _in_blocks(run, t[:4400], lambda fraction: None)
    np.testing.assert_array_equal(good["t"], t[:4400])
    np.testing.assert_array_equal(good.components["a"], 2 * t[:4400])


def test_the_study_commands_draw_a_bar_on_a_terminal(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from hexapod.cli import study

    monkeypatch.setattr(study, "Progress", EagerProgress)  # where `hexapod study` finds it
    for name, samples in (("circle", "5001"), ("friction", "201")):
        argv = ["study", name, "--samples", samples, "--out", str(tmp_path)]
        code, _, err = run_cli(argv, capsys)
        assert code == 0 and f"\rstudy {name} [" in err and "100.0 %\n" in err


def test_outputs_read_back_as_inputs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """ik's output is fk's input and fk's is ik's, in CSV and JSON."""
    m = hexapod.Machine.ingersoll()
    q = _poses(m, 3)
    qfile = tmp_path / "q.csv"
    np.savetxt(qfile, q, delimiter=",", fmt="%.17g")
    for fmt in ("csv", "json"):
        lfile = tmp_path / f"l.{fmt}"
        assert run_cli(["ik", "--input", str(qfile), "--out", str(lfile)], capsys)[0] == 0
        back = tmp_path / f"back.{fmt}"
        assert run_cli(["fk", "--input", str(lfile), "--out", str(back)], capsys)[0] == 0
        again = tmp_path / f"again.{fmt}"
        assert run_cli(["ik", "--input", str(back), "--out", str(again)], capsys)[0] == 0
        if fmt == "json":
            rows = json.loads(back.read_text())
            assert all(r["converged"] is True for r in rows)
            l2 = np.array(
                [[r[f"l{i + 1}"] for i in range(6)] for r in json.loads(again.read_text())]
            )
        else:
            l2 = np.loadtxt(again, delimiter=",", skiprows=1)
        np.testing.assert_allclose(l2, m.ik(q), atol=1e-9)


def test_a_file_that_cannot_be_written_below_out_is_a_usage_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """workspace and draw name --out and the reason, exit 2, no traceback."""
    (tmp_path / "ws" / "workspace.csv").mkdir(parents=True)  # in the way of the file
    (tmp_path / "d" / "p.csv").mkdir(parents=True)
    for argv, out in (
        (["workspace", "--n", "5", "--out", str(tmp_path / "ws")], tmp_path / "ws"),
        (["draw", "--out", str(tmp_path / "d" / "p.png")], tmp_path / "d" / "p.png"),
    ):
        code, stdout, err = run_cli(argv, capsys)
        assert (code, stdout) == (2, ""), err
        assert err == f"hexapod: --out {out}: cannot write there: Is a directory\n"


def test_review_cases_of_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    binary = tmp_path / "bin.json"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    for argv in (
        ["ik", "--machine", str(binary), "--pose", "0", "0", "0", "0", "0", "0"],
        ["ik", "--input", str(binary)],
        ["machine", "validate", str(binary), DESK],
        ["workspace", "--n", "1", "--out", str(tmp_path / "w")],
        ["workspace", "--n", "3000", "--out", str(tmp_path / "w")],
        ["draw", "--out", str(tmp_path)],
    ):
        code, _, err = run_cli(argv, capsys)
        assert code == 2, (argv, err)
    cells = tmp_path / "cells.csv"
    cells.write_text("0,,0.3,0,0,-1.5707963,0\n")
    code, _, err = run_cli(["ik", "--input", str(cells)], capsys)
    assert code == 2 and "line 1: column Y is empty" in err, err
    # Messages count rows and struts from 1.
    bad = tmp_path / "bad.csv"
    bad.write_text("0,0.3,0,0,-1.5707963,0\n0,0.3,0,0,-1.5707963,0\n0,0.3,0,0,nan,0\n")
    code, _, err = run_cli(["ik", "--input", str(bad)], capsys)
    assert code == 2 and "line 3: column a2 is not finite" in err
    code, _, err = run_cli(["simulate", "--trajectory", "circle", "--radius", "1.5"], capsys)
    assert code == 1 and "strut 2 " not in err and "strut 3 length" in err, err
    # A step RK4 cannot take with this motor: the flag and the limit are named.
    code, _, err = run_cli(["simulate", "--trajectory", "circle", "--dt", "5"], capsys)
    assert code == 2 and "--dt: 5e0 s is past RK4's stability limit" in err, err
    # The circle of simulate and draw is the machine's, as in study circle.
    code, _, err = run_cli(
        [
            "simulate",
            "--machine",
            DESK,
            "--trajectory",
            "circle-scurve",
            "--radius",
            "0.02",
            "--t-end",
            "0.5",
            "--csv",
        ],
        capsys,
    )
    assert code == 0, err
    # A kinematics-only machine cannot be coloured by force: issue 14, item 7 (it exited 0
    # with grey struts, an empty colour bar and nan in the CSV).
    d = hexapod.Machine.from_toml(DESK).to_dict()
    for key in ("mass", "com", "inertia"):
        del d["platform"][key]
    del d["struts"]["part1"], d["struts"]["part2"], d["actuator"], d["friction"]
    bare = tmp_path / "bare.json"
    bare.write_text(json.dumps(d))
    for extra in ([], ["--trajectory", "circle", "--radius", "0.01"]):
        png = tmp_path / "b.png"
        code, _, err = run_cli(
            ["draw", "--machine", str(bare), "--color", "force", "--out", str(png), *extra],
            capsys,
        )
        assert code == 2 and "--color force needs the machine's mass properties" in err, err
        assert not png.exists() and not png.with_suffix(".csv").exists()
    code, _, err = run_cli(["draw", "--machine", str(bare), "--out", str(png)], capsys)
    assert code == 0, err
    # Its numbers have no force column rather than one of NaN.
    text = png.with_suffix(".csv").read_text()
    assert text.startswith("strut,bx,by,bz,ax,ay,az,length,stroke_used\n") and "nan" not in text
    # study reads JSON machines too.
    code, _, err = run_cli(
        ["study", "circle", "--machine", str(tmp_path / "bare.json"), "--out", str(tmp_path)],
        capsys,
    )
    assert code == 2 and "[actuator]" in err


def test_workspace_summary_as_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(
        ["workspace", "--machine", DESK, "--n", "21", "--json", "--out", str(tmp_path)], capsys
    )
    assert code == 0
    summary = json.loads(out)
    table = np.loadtxt(tmp_path / "workspace.csv", delimiter=",", skiprows=2)
    assert summary["inside_share"] == pytest.approx(table[:, 2].mean())
    assert summary["pose_inside"] is True and summary["plane"] == ["X", "Y"]
    m = hexapod.Machine.from_toml(DESK)
    assert summary["pose"] == pytest.approx(list(m.home))
    expected = list(m.rotation_range(m.home, [0, 0, 1]))  # type: ignore[arg-type]
    assert summary["rotation_ranges_rad"]["Z"] == pytest.approx(expected)


def test_workspace_at_another_pose(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--pose moves the plane and the orientation held over it, and the rotation ranges."""
    m = hexapod.Machine.from_toml(DESK)
    q = m.home + np.array([0.01, -0.005, 0.01, 0.05, -0.04, 0.03])
    pose = [f"{x:.17g}" for x in q]
    argv = ["workspace", "--machine", DESK, "--n", "21", "--pose", *pose, "--out", str(tmp_path)]
    code, out, err = run_cli([*argv, "--json"], capsys)
    assert code == 0, err
    summary = json.loads(out)
    assert summary["pose"] == pytest.approx(list(q)) and summary["pose_inside"] is True
    s = m.workspace_slice("xy", summary["half_width"], 21, center=q[:3], angles=q[3:])
    table = np.loadtxt(tmp_path / "workspace.csv", delimiter=",", skiprows=2)
    np.testing.assert_array_equal(table[:, 2], s["inside"].ravel())
    np.testing.assert_allclose(table[:, 0], np.meshgrid(s["u"], s["v"])[0].ravel(), rtol=1e-11)
    for key, axis in (("X", [1, 0, 0]), ("Y", [0, 1, 0]), ("Z", [0, 0, 1])):
        expected = list(m.rotation_range(q, axis))  # type: ignore[arg-type]
        assert summary["rotation_ranges_rad"][key] == pytest.approx(expected)
    assert (
        summary["rotation_ranges_rad"]
        != json.loads(run_cli([*argv[:5], "--json", "--out", str(tmp_path)], capsys)[1])[
            "rotation_ranges_rad"
        ]
    )
    code, out, _ = run_cli(argv, capsys)
    assert code == 0 and "through the pose (" in out and "rotation about Z at the pose" in out
    # A pose out of reach: the map is still written, exit 1 with the limit that stops it.
    far = [f"{x:.17g}" for x in m.home + np.array([0.5, 0, 0, 0, 0, 0])]
    code, _, err = run_cli([*argv[:5], "--pose", *far, "--out", str(tmp_path)], capsys)
    assert code == 1 and "the pose is outside the workspace: stroke" in err


def test_negative_numbers_in_exponent_form_are_numbers(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """argparse alone reads `-4e-1` as an option; the command reads it as the number."""
    code, out, err = run_cli(
        ["ik", "--pose", "0.2", "0.3", "-4e-1", "0.1", "-1.4E0", "1e-1"], capsys
    )
    assert code == 0, err
    expected = hexapod.Machine.ingersoll().ik([0.2, 0.3, -0.4, 0.1, -1.4, 0.1])
    np.testing.assert_allclose(np.loadtxt(io.StringIO(out), skiprows=1), expected, rtol=1e-9)
    code, _, err = run_cli(["ik", "--pose", "0.2", "0.3", "-inf", "0.1", "-1.4", "0.1"], capsys)
    assert code == 2 and "--pose: must be finite, got -inf" in err
    code, _, err = run_cli(["ik", "--pose", "0.2", "0.3", "-x", "0.1", "-1.4", "0.1"], capsys)
    assert code == 2  # still an unknown option, not a number


def test_draw_along_a_path(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--trajectory writes the numbers along the path and colours by the worst of them;
    --json prints them; a path that leaves the stroke exits 1 naming the struts."""
    png = tmp_path / "m.png"
    argv = ["draw", "--trajectory", "circle", "--color", "force", "--json", "--out", str(png)]
    code, out, err = run_cli(argv, capsys)
    assert code == 0, err
    summary = json.loads(out)
    m = hexapod.Machine.ingersoll()
    table = np.loadtxt(tmp_path / "m_path.csv", delimiter=",", skiprows=1)
    traj = trajectory.tilted_circle("trapezoid")
    t = np.linspace(0.0, traj.duration, 400)
    q, qd, qdd, _ = traj.sample(t)
    np.testing.assert_allclose(table[:, 0], t, rtol=1e-11)
    np.testing.assert_allclose(table[:, 7:13], m.ik(q), rtol=1e-11)
    force = m.inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(table[:, 19:25], force, rtol=1e-10, atol=1e-9)
    path = summary["path"]
    assert path["samples"] == 400 and path["trajectory"] == "circle"
    np.testing.assert_allclose(path["force_peak"], np.abs(force).max(axis=0), rtol=1e-12)
    lo, hi = m.stroke
    used = (m.ik(q) - lo) / (hi - lo)
    np.testing.assert_allclose(path["stroke_used_max"], used.max(axis=0), rtol=1e-12)
    np.testing.assert_allclose(path["stroke_used_min"], used.min(axis=0), rtol=1e-12)
    assert [s["strut"] for s in summary["struts"]] == [1, 2, 3, 4, 5, 6]
    np.testing.assert_allclose([s["length"] for s in summary["struts"]], m.ik(m.home))
    assert str(tmp_path / "m_path.csv") in summary["files"]
    # Too wide a circle for the desk machine: the files are written, exit 1.
    code, _, err = run_cli(
        ["draw", "--machine", DESK, "--trajectory", "circle", "--radius", "0.2", "--out", str(png)],
        capsys,
    )
    assert code == 1 and "the path leaves the stroke: struts" in err and "first at t =" in err


def test_the_worst_share_of_the_stroke_is_the_one_nearest_an_end() -> None:
    from hexapod.pictures import extreme_share

    used = np.array([[0.5, 0.2, 0.6], [0.4, 0.9, 0.05], [0.55, 0.25, 0.7]])
    np.testing.assert_array_equal(extreme_share(used, axis=0), [0.4, 0.9, 0.05])
    np.testing.assert_array_equal(extreme_share(used, axis=1), [0.2, 0.05, 0.25])


def test_a_file_of_the_other_kind_or_not_comma_separated_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    m = hexapod.Machine.ingersoll()
    lengths = tmp_path / "l.csv"
    assert run_cli(["ik", "--pose", *map(str, m.home), "--out", str(lengths)], capsys)[0] == 0
    code, _, err = run_cli(["ik", "--no-limits", "--input", str(lengths)], capsys)
    assert code == 2 and "the header names the columns of strut lengths" in err, err
    poses = tmp_path / "q.csv"
    row = [repr(float(x)) for x in m.home]
    poses.write_text("X,Y,Z,a1,a2,a3\n" + ",".join(row) + "\n")
    code, _, err = run_cli(["fk", "--input", str(poses)], capsys)
    assert code == 2 and "the header names the columns of poses" in err, err
    spaced = tmp_path / "s.csv"
    spaced.write_text(" ".join(row) + "\n")
    code, _, err = run_cli(["ik", "--input", str(spaced)], capsys)
    assert code == 2 and "line 1: numbers separated by spaces" in err, err
    semi = tmp_path / "semi.csv"
    semi.write_text("X;Y;Z;a1;a2;a3\n" + ";".join(row) + "\n")
    code, _, err = run_cli(["ik", "--input", str(semi)], capsys)
    assert code == 2 and "line 1: a header separated by spaces, tabs or semicolons" in err
    narrow = tmp_path / "n.csv"
    narrow.write_text("x,y,z\n" + ",".join(row) + "\n")
    code, _, err = run_cli(["ik", "--input", str(narrow)], capsys)
    assert code == 2 and "the header has no column a1;" in err, err
    # A header is never read by position: roll-pitch-yaw are not the paper's z-x-z angles.
    own = tmp_path / "o.csv"
    own.write_text("x,y,z,roll,pitch,yaw\n" + ",".join(row) + "\n")
    code, _, err = run_cli(["ik", "--input", str(own), "--json"], capsys)
    assert code == 2, err
    assert "no column a1 (not recognised: 'roll', 'pitch', 'yaw')" in err, err
    assert "a1 or phi, a2 or theta, a3 or psi" in err, err


def test_csv_headers_are_matched_by_name_and_alias_in_any_case(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Issue 14, item 4: `y,x,z,roll,pitch,yaw` was read by position (X and Y swapped, exit
    0); headers are now matched case-insensitively with the aliases of the machine's angle
    convention, and one without a needed column is refused naming it."""
    m = hexapod.Machine.from_toml(DESK)  # orientation "xyz": roll, pitch, yaw
    q = np.asarray(m.home) + np.array([0.004, -0.003, 0.002, 0.01, -0.02, 0.03])
    want = m.ik(q)

    def lengths_of(header: str, order: list[int]) -> tuple[int, Any, str]:
        f = tmp_path / "q.csv"
        f.write_text(header + "\n" + ",".join(repr(float(q[k])) for k in order) + "\n")
        code, out, err = run_cli(["ik", "--machine", DESK, "--input", str(f), "--json"], capsys)
        return code, (np.array(list(json.loads(out)[0].values())) if code == 0 else None), err

    for header, order in [
        ("y,x,z,roll,pitch,yaw", [1, 0, 2, 3, 4, 5]),
        ("Y,X,Z,A1,A2,A3", [1, 0, 2, 3, 4, 5]),
        ("yaw,pitch,roll,z,y,x", [5, 4, 3, 2, 1, 0]),
        ("X,Y,Z,A,B,C", [0, 1, 2, 3, 4, 5]),
        ("c,b,a,x,y,z,comment_free_extra", [5, 4, 3, 0, 1, 2, 0]),
    ]:
        code, got, err = lengths_of(header, order)
        assert code == 0, (header, err)
        np.testing.assert_allclose(got, want, rtol=1e-15, err_msg=header)
    for header, message in [
        ("y,x,z,phi,theta,psi", "no column a1 (not recognised: 'phi', 'theta', 'psi')"),
        ("x,y,z,roll,pitch,heading", "no column a3 (not recognised: 'heading')"),
        ("x,X,y,z,a,b,c", "the header has column X twice ('x', 'X')"),
        ("x,y,z,roll,b,c,a1", "the header has column a1 twice ('roll', 'a1')"),
    ]:
        code, _, err = lengths_of(header, [k % 6 for k in range(len(header.split(",")))])
        assert code == 2 and message in err, (header, err)
    # Strut lengths by name too, in any case, for fk.
    f = tmp_path / "l.csv"
    f.write_text("L6,L5,L4,L3,L2,L1\n" + ",".join(repr(float(x)) for x in want[::-1]) + "\n")
    code, out, err = run_cli(["fk", "--machine", DESK, "--input", str(f), "--json"], capsys)
    assert code == 0, err
    got = json.loads(out)[0]
    np.testing.assert_allclose([got[c] for c in ("X", "Y", "Z", "a1", "a2", "a3")], q, atol=1e-9)


def test_a_level_machine_in_zxz_angles_is_told_to_choose_another_orientation(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The desk machine without its orientation key (so "ZXZ") is valid, but its home is
    on the angles' singular set: validate and show warn, workspace fails, each saying why
    and what to do."""
    d = hexapod.Machine.from_toml(DESK).to_dict()
    del d["orientation"]
    d.pop("home", None)
    d["limits"] = {"spherical_cone": 0.6}
    path = tmp_path / "zxz.json"
    path.write_text(json.dumps(d))
    code, out, err = run_cli(["machine", "validate", str(path)], capsys)
    assert code == 0 and "ok" in out
    assert "warning:" in err and "singular set of its 'ZXZ' angles" in err
    assert 'orientation = "xyz"' in err
    code, out, err = run_cli(["machine", "show", "--machine", str(path)], capsys)
    assert code == 0 and "[limits]" in out and 'orientation = "xyz"' in err
    code, _, err = run_cli(
        ["workspace", "--machine", str(path), "--n", "5", "--out", str(tmp_path)], capsys
    )
    assert code == 1 and "home is outside the workspace: formulation:" in err
    # The desk file itself is fine: no warning.
    code, _, err = run_cli(["machine", "validate", DESK], capsys)
    assert code == 0 and err == ""
    # Other reasons in words.
    from hexapod.cli._io import explain

    m = hexapod.Machine.from_toml(DESK)
    far = np.asarray(m.home) + np.array([0.2, 0, 0, 0, 0, 0])
    assert explain(m, far).startswith("stroke: strut ")  # type: ignore[union-attr]
    assert explain(m, np.asarray(m.home)) is None


def test_a_circle_too_wide_for_the_machine_is_told_the_radius_that_fits(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from hexapod.trajectory import largest_circle_radius as largest_radius

    m = hexapod.Machine.from_toml(DESK)
    fits = largest_radius(m, 0.4)
    assert 0.03 < fits < 0.1
    code, _, err = run_cli(["study", "circle", "--machine", DESK, "--out", str(tmp_path)], capsys)
    assert code == 1 and f"the largest radius that fits is {fits:g} m" in err, err
    assert "strut 0 " not in err  # counted from 1 on the command line
    # The hint is right: the radius it names runs, 1 % more does not.
    argv = ["study", "circle", "--machine", DESK, "--samples", "201", "--out", str(tmp_path)]
    assert run_cli([*argv, "--radius", f"{fits:g}"], capsys)[0] == 0
    assert run_cli([*argv, "--radius", f"{fits * 1.01:g}"], capsys)[0] == 1
    png = str(tmp_path / "d.png")
    code, _, err = run_cli(
        ["draw", "--machine", DESK, "--trajectory", "circle", "--out", png], capsys
    )
    assert code == 1 and f"the largest that does is {fits:g} m" in err
    sim = ["simulate", "--machine", DESK, "--trajectory", "circle", "--dt", "1e-4"]
    code, _, err = run_cli([*sim, "--t-end", "0.01"], capsys)
    assert code == 1 and f"the largest that does is {fits:g} m" in err
    assert largest_radius(m, 0.01) == 0.01  # a radius that fits is returned as it is


def test_angles_given_in_degrees_get_a_reminder(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_cli(
        ["ik", "--machine", DESK, "--pose", "0", "0", "0.25", "5", "0", "0"], capsys
    )
    assert code == 1 and "outside the stroke" in err
    assert (
        "warning: a1 = 5 rad is 286 degrees, beyond half a turn: angles are radians unless "
        "--degrees is given (5 degrees would be 0.08727 rad)" in err
    )
    code, _, err = run_cli(
        ["ik", "--machine", DESK, "--pose", "0", "0", "0.5", "0.1", "0", "0"], capsys
    )
    assert code == 1 and "radians" not in err
    # Issue 14, item 3: `--pose 0 0 0.508 0 0 6` meant 6 degrees and got 6 rad silently, exit
    # 0: now a warning, and --degrees reads them as meant.
    code, out, err = run_cli(
        ["ik", "--machine", DESK, "--pose", "0", "0", "0.25", "0", "0", "6"], capsys
    )
    assert code == 0 and "warning: a3 = 6 rad is 344 degrees" in err, err
    code, out, err = run_cli(
        ["ik", "--machine", DESK, "--degrees", "--json", "--pose", "0", "0", "0.25", "0", "0", "6"],
        capsys,
    )
    assert code == 0 and err == "", err
    m = hexapod.Machine.from_toml(DESK)
    np.testing.assert_allclose(
        list(json.loads(out)[0].values()), m.ik([0, 0, 0.25, 0, 0, np.radians(6)]), rtol=1e-15
    )


def test_the_radians_reminder_is_about_the_row_that_failed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    poses = tmp_path / "p.csv"
    poses.write_text(
        "0,0.3,0,0,-1.5708,0\n0,0.3,0,0,-1.5708,0\n3,0.3,0,0,1,0\n0,0.3,0,0,-1.5708,4\n"
    )
    code, _, err = run_cli(["ik", "--input", str(poses)], capsys)
    assert code == 1 and "row 3: strut" in err
    assert "warning: " + str(poses) + ": row 4: a3 = 4 rad is 229 degrees" in err, err
    poses.write_text("0,0,0.25,0,0,0\n0,0,0.25,0,-90,0\n")
    code, _, err = run_cli(["ik", "--machine", DESK, "--input", str(poses)], capsys)
    assert code == 1 and "row 2: a2 = -90 rad is -5157 degrees" in err, err
    png = str(tmp_path / "d.png")
    code, _, err = run_cli(
        ["draw", "--machine", DESK, "--pose", "0", "0", "0.25", "0", "-90", "0", "--out", png],
        capsys,
    )
    assert code == 1 and "warning: a2 = -90 rad is -5157 degrees" in err, err


def test_simulate_replays_its_own_voltages_from_a_start_state(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A run's CSV fed back as --voltages (its v1..v6 columns) from the same start state
    (--x0) retraces it; --uncompensated shows friction's tracking error."""
    run = tmp_path / "run.csv"
    argv = ["simulate", "--trajectory", "circle-scurve", "--t-end", "0.2", "--record-every", "1"]
    assert run_cli([*argv, "--out", str(run)], capsys)[0] == 0
    table = np.loadtxt(run, delimiter=",", skiprows=1)
    x0 = np.concatenate([table[0, 1:7], np.zeros(6), table[0, 7:13]])
    volts = tmp_path / "v.csv"
    header = run.read_text().splitlines()[0] + "\n"
    volts.write_text(
        header + "".join(",".join(f"{x:.17g}" for x in row) + "\n" for row in table[:-1])
    )
    replay = tmp_path / "replay.csv"
    code, _, err = run_cli(
        [
            "simulate",
            "--voltages",
            str(volts),
            "--record-every",
            "1",
            "--out",
            str(replay),
            "--x0",
            *[f"{x:.17g}" for x in x0],
        ],
        capsys,
    )
    assert code == 0, err
    again = np.loadtxt(replay, delimiter=",", skiprows=1)
    # The zero-order hold of the recorded voltages is not the trajectory's exact voltage:
    # close, not equal.
    assert np.max(np.abs(again[:, 1:4] - table[:, 1:4])) < 1e-4
    assert np.max(np.abs(again[:, 1:4] - table[:, 1:4])) > 0
    # Friction: compensated or not.
    errs = []
    for extra in ([], ["--uncompensated"]):
        code, _, err = run_cli([*argv, "--friction", *extra, "--csv"], capsys)
        assert code == 0, err
        errs.append(float(err.split("trajectory ")[1].split(" m")[0]))
    assert errs[0] < 1e-8 < errs[1]
    code, _, err = run_cli([*argv, "--uncompensated"], capsys)
    assert code == 2 and "--uncompensated needs --friction" in err


# --- issue 14: what a new user hit ----------------------------------------------------------


def _without_tables(tmp_path: Path, *drop: str) -> str:
    """The desk machine's file without the tables `drop` ("mass", "actuator", "friction")."""
    d = hexapod.Machine.example("desk").to_dict()
    if "mass" in drop:
        for key in ("mass", "com", "inertia"):
            del d["platform"][key]
        del d["struts"]["part1"], d["struts"]["part2"]
    for table in ("actuator", "friction"):
        if table in drop:
            del d[table]
    path = tmp_path / f"without-{'-'.join(drop)}.json"
    path.write_text(json.dumps(d))
    return str(path)


def test_every_command_that_needs_a_table_says_which_and_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Item 19: `hexapod simulate --machine <no [actuator]>` exiting 1 instead of 2 failed no
    test: every command that needs a table, with and without --friction."""
    out = str(tmp_path / "out")
    png = str(tmp_path / "m.png")
    sim = ["simulate", "--trajectory", "circle", "--radius", "0.01", "--t-end", "0.01"]
    cases = [
        (("actuator",), [*sim], "[actuator]"),
        (("actuator",), [*sim, "--friction"], "[actuator]"),
        (("friction",), [*sim, "--friction"], "[friction]"),
        (("mass",), [*sim], "mass properties"),
        (("actuator",), ["study", "circle", "--radius", "0.01", "--out", out], "[actuator]"),
        (("mass",), ["study", "circle", "--radius", "0.01", "--out", out], "mass properties"),
        (("friction",), ["study", "friction", "--radius", "0.01", "--out", out], "[friction]"),
        (("mass",), ["study", "friction", "--radius", "0.01", "--out", out], "mass properties"),
        (("mass",), ["draw", "--color", "force", "--out", png], "mass properties"),
        (
            ("mass",),
            [
                "draw",
                "--color",
                "force",
                "--trajectory",
                "circle",
                "--radius",
                "0.01",
                "--out",
                png,
            ],
            "mass properties",
        ),
    ]
    for drop, argv, table in cases:
        machine = _without_tables(tmp_path, *drop)
        code, _, err = run_cli([*argv, "--machine", machine], capsys)
        assert code == 2 and table in err, (drop, argv, code, err)
        assert "Traceback" not in err
    # The same commands run on the machine with every table; the kinematic ones need none.
    bare = _without_tables(tmp_path, "mass", "actuator", "friction")
    for argv in (
        ["ik", "--pose", "0", "0", "0.25", "0", "0", "0"],
        ["fk", "--lengths", *["0.3"] * 6],
        ["workspace", "--n", "5", "--out", out],
        ["draw", "--out", png],
        ["machine", "show"],
    ):
        code, _, err = run_cli([*argv, "--machine", bare], capsys)
        assert code == 0, (argv, err)
    code, _, err = run_cli([*sim, "--friction", "--machine", "desk", "--csv"], capsys)
    assert code == 0, err


def test_ik_says_why_a_pose_is_outside_the_workspace(capsys: pytest.CaptureFixture[str]) -> None:
    """Item 6: `--pose 0 0 0.3 0 0 0` on the built-in Y-up machine is on the ZXZ singular
    set and got lengths with exit 0 and nothing said."""
    pose = ["--pose", "0", "0.3", "0", "0", "0", "0"]
    code, out, err = run_cli(["ik", *pose], capsys)
    assert code == 0 and out.splitlines()[0].split() == list(hexapod.tables.LENGTHS)
    assert err.startswith("hexapod: warning: outside the workspace: formulation:"), err
    code, out, err = run_cli(["ik", "--strict", *pose], capsys)
    assert code == 1 and "hexapod: outside the workspace: formulation:" in err
    # A batch names the rows; a pose inside says nothing.
    code, _, err = run_cli(["ik", "--pose", *map(str, hexapod.Machine.ingersoll().home)], capsys)
    assert code == 0 and err == ""


def test_shipped_machines_load_by_name_anywhere(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Item 12: examples/desk_hexapod.toml, used by the README, was not in the wheel."""
    monkeypatch.chdir(tmp_path)  # not the repository: only what the package holds
    assert hexapod.EXAMPLES == ("ingersoll", "desk")
    desk = hexapod.Machine.example("desk")
    assert desk.name == "desk" and desk.orientation == "xyz"
    assert hexapod.Machine.example("ingersoll") == hexapod.Machine.ingersoll()
    text = hexapod.Machine.example_toml("desk")
    assert (
        text.startswith("# A desk-size 6-6 hexapod") and hexapod.Machine.from_toml_str(text) == desk
    )
    with pytest.raises(hexapod.HexapodError, match='the examples are "ingersoll", "desk"'):
        hexapod.Machine.example("nope")
    code, out, _ = run_cli(["machine", "example", "desk"], capsys)
    assert code == 0 and out == text
    (tmp_path / "mine.toml").write_text(out)
    code, out, _ = run_cli(["machine", "validate", "mine.toml"], capsys)
    assert code == 0 and out.startswith("mine.toml: ok (desk")
    code, out, _ = run_cli(["machine", "show", "--machine", "desk"], capsys)
    assert code == 0 and "name         desk" in out
    code, _, err = run_cli(["ik", "--machine", "nowhere", "--pose", *["0"] * 6], capsys)
    assert code == 2 and "no such file, nor an example machine (ingersoll, desk)" in err
    # A file of that name wins over the example.
    (tmp_path / "desk").write_text(hexapod.Machine.ingersoll().to_toml_str())
    code, out, _ = run_cli(["machine", "show", "--machine", "desk"], capsys)
    assert code == 0 and "name         ingersoll" in out


def test_a_wrong_gravity_sign_is_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Item 11: a wrong gravity sign gave only "home is outside the workspace"."""
    d = hexapod.Machine.example("desk").to_dict()
    d["gravity"] = [0.0, 0.0, 9.81]
    path = tmp_path / "up.json"
    path.write_text(json.dumps(d))
    code, out, err = run_cli(["machine", "validate", str(path)], capsys)
    assert code == 0 and "ok" in out
    assert "home is outside the workspace" in err
    assert "puts the platform on the -Z side of the base" in err
    assert "gravity's sign is wrong (gravity = [0, 0, -9.81])" in err, err


def test_simulate_follows_ones_own_poses_from_a_csv(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Item 14: `hexapod simulate --trajectory poses.csv`."""
    m = hexapod.Machine.example("desk")
    t = np.linspace(0.0, 1.0, 11)
    q = np.tile(np.asarray(m.home), (t.size, 1))
    q[:, 0] += 0.01 * np.sin(np.pi * t) ** 2  # mm, below: the file is in mm and degrees
    q[:, 5] += 0.05 * np.sin(np.pi * t) ** 2
    poses = tmp_path / "poses.csv"
    table = np.column_stack([t, q[:, :3] * 1000, np.degrees(q[:, 3:])])
    np.savetxt(poses, table, delimiter=",", header="time,x,y,z,roll,pitch,yaw", comments="")
    out = tmp_path / "run.csv"
    argv = ["simulate", "--machine", "desk", "--trajectory", str(poses), "--units", "mm"]
    code, _, err = run_cli([*argv, "--degrees", "--record-every", "50", "--out", str(out)], capsys)
    assert code == 0, err
    assert out.read_text().startswith("# lengths in mm, angles in degrees\nt,X,")
    run = np.loadtxt(out, delimiter=",", skiprows=2)
    assert run[-1, 0] == pytest.approx(1.0)
    want, *_ = trajectory.from_samples(t, q).sample(run[:, 0])
    np.testing.assert_allclose(run[:, 1:4] / 1000, want[:, :3], atol=1e-9)
    np.testing.assert_allclose(np.radians(run[:, 4:7]), want[:, 3:], atol=1e-9)
    assert "largest position error against the trajectory" in err and " mm" in err
    # Without --degrees the yaw of up to 2.9 degrees is read as 2.9 rad: out of the stroke.
    code, _, err = run_cli([*argv, "--csv"], capsys)
    assert code == 1 and "outside the stroke" in err, err
    table[:, 6] *= 3  # 8.6 "rad": beyond half a turn, said before the run
    np.savetxt(poses, table, delimiter=",", header="time,x,y,z,roll,pitch,yaw", comments="")
    code, _, err = run_cli([*argv, "--csv"], capsys)
    assert "warning: --trajectory" in err and "a3 reaches 8.594 rad (492 degrees)" in err, err
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x,y,z\n0,0,0,0\n")
    code, _, err = run_cli(["simulate", "--machine", "desk", "--trajectory", str(bad)], capsys)
    assert code == 2 and "--trajectory" in err and "no column a1" in err, err
    png = tmp_path / "d.png"
    code, _, err = run_cli(
        ["draw", "--machine", "desk", "--trajectory", str(poses), "--units", "mm", "--degrees",
         "--out", str(png)],
        capsys,
    )  # fmt: skip
    assert code == 0, err
    path = np.loadtxt(tmp_path / "d_path.csv", delimiter=",", skiprows=1)
    assert path[:, 1].max() == pytest.approx(1000 * q[:, 0].max(), rel=1e-4)  # mm, 400 samples


def test_import_linuxcnc_writes_a_machine_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Item 15: `hexapod machine import-linuxcnc kinematics.hal [--ini hexapod.ini]`."""
    from test_linuxcnc import JOINT_HOME, SAMPLE_HAL, SAMPLE_INI

    hal, ini = tmp_path / "kinematics.hal", tmp_path / "hexapod.ini"
    hal.write_text(SAMPLE_HAL)
    ini.write_text(SAMPLE_INI)
    out = tmp_path / "mine.toml"
    code, text, err = run_cli(
        ["machine", "import-linuxcnc", str(hal), "--ini", str(ini), "--out", str(out)], capsys
    )
    assert code == 0 and f"wrote {out}" in text, err
    assert "note: " in err
    m = hexapod.Machine.from_toml(out)
    assert m.units == "in" and m.orientation == "xyz"
    # LinuxCNC's own numbers: the struts at its HOME are 29.7466 in long.
    code, lengths, err = run_cli(["ik", "--machine", str(out), "--pose", "0", "0", "20", "0", "0",
                               "0", "--json"], capsys)  # fmt: skip
    assert code == 0, err
    np.testing.assert_allclose(list(json.loads(lengths)[0].values()), JOINT_HOME, atol=3e-4)
    code, text, err = run_cli(["machine", "import-linuxcnc", str(hal)], capsys)
    assert code == 0 and text.startswith("#") and hexapod.Machine.from_toml_str(text)
    (tmp_path / "bad.hal").write_text("setp genhexkins.base.7.x 1.0\n")
    code, _, err = run_cli(["machine", "import-linuxcnc", str(tmp_path / "bad.hal")], capsys)
    assert code == 2 and "bad.hal:1" in err and "Traceback" not in err, err
    code, _, err = run_cli(["machine", "import-linuxcnc", str(tmp_path / "none.hal")], capsys)
    assert code == 2 and "none.hal" in err
