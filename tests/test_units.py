"""Units (issue 14, items 1-3): machine files in mm or inches, warnings for numbers that look
like another unit's, sizes too large for double precision refused, and the command line's
--units and --degrees."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import hexapod
from hexapod.cli import main

INGERSOLL = hexapod.Machine.ingersoll()


def _in_unit(m: hexapod.Machine, scale: float, units: str | None) -> dict:
    """m's machine-file dict with every length multiplied by `scale` and `units` set."""
    d = m.to_dict()
    d["platform"]["points"] = (np.asarray(d["platform"]["points"]) * scale).tolist()
    d["base"]["points"] = (np.asarray(d["base"]["points"]) * scale).tolist()
    d["platform"]["com"] = (np.asarray(d["platform"]["com"]) * scale).tolist()
    d["home"][:3] = [x * scale for x in d["home"][:3]]
    for key in ("length_min", "length_max"):
        d["struts"][key] *= scale
    d["struts"]["part1"]["com_from_platform_joint"] *= scale
    d["struts"]["part2"]["com_from_base_joint"] *= scale
    d["actuator"]["screw_pitch"] *= scale
    d["friction"]["ball_radius"] *= scale
    if units is not None:
        d["units"] = units
    return d


@pytest.mark.parametrize(("units", "scale"), [("mm", 1000.0), ("in", 1 / 0.0254)])
def test_a_file_in_mm_or_inches_is_the_si_machine(units: str, scale: float) -> None:
    m = hexapod.Machine.from_dict(_in_unit(INGERSOLL, scale, units))
    assert m.units == units and INGERSOLL.units is None
    assert m.warnings == []
    np.testing.assert_allclose(m.base_points, INGERSOLL.base_points, rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(m.home, INGERSOLL.home, rtol=1e-15, atol=1e-15)
    assert m.stroke == pytest.approx(INGERSOLL.stroke, rel=1e-15)
    # The properties are SI, the tables too; only to_dict and to_toml are in the file's unit.
    assert m.actuator["screw_pitch"] == pytest.approx(0.01, rel=1e-15)
    assert m.friction["ball_radius"] == pytest.approx(0.025, rel=1e-15)
    assert m.part1["com_from_platform_joint"] == pytest.approx(0.8, rel=1e-15)
    assert m.to_dict()["actuator"]["screw_pitch"] == pytest.approx(0.01 * scale, rel=1e-15)
    # Every result is SI: the same numbers as the machine in metres.
    q = np.array([0.2, 0.3, -0.4, 0.1, -1.4, 0.1])
    np.testing.assert_allclose(m.ik(q), INGERSOLL.ik(q), rtol=1e-14)
    z = np.zeros(6)
    np.testing.assert_allclose(
        m.inverse_dynamics(q, z + 0.1, z), INGERSOLL.inverse_dynamics(q, z + 0.1, z), rtol=1e-12
    )
    # Written back in its unit; read back bit for bit.
    text = m.to_toml_str()
    assert f'units = "{units}"' in text
    assert hexapod.Machine.from_toml_str(text) == m
    assert hexapod.Machine.from_dict(m.to_dict()) == m


def test_a_millimetre_file_keeps_its_numbers() -> None:
    d = _in_unit(INGERSOLL, 1000.0, "mm")
    d["struts"]["length_min"], d["struts"]["length_max"] = 2500, 4200
    m = hexapod.Machine.from_dict(d)
    assert m.stroke == (2.5, 4.2)
    again = m.to_dict()
    assert again["struts"]["length_min"] == 2500.0 and again["struts"]["length_max"] == 4200.0
    assert again["base"]["points"][0] == [1758.0, 2800.0, -1015.0]


def test_a_bad_unit_is_named() -> None:
    d = INGERSOLL.to_dict()
    d["units"] = "cm"
    with pytest.raises(hexapod.MachineFileError) as e:
        hexapod.Machine.from_dict(d)
    assert e.value.field == "units" and "`mm`" in str(e.value)


def test_a_file_in_mm_without_units_is_warned_about(tmp_path: Path) -> None:
    """Item 3: a file written in mm validated "ok" ("stroke 600 to 900 m") and `study
    circle` printed a 3,141 s duration with exit 0."""
    d = _in_unit(INGERSOLL, 1000.0, None)
    with pytest.warns(hexapod.MachineWarning) as caught:
        m = hexapod.Machine.from_dict(d)
    messages = [str(w.message) for w in caught]
    assert messages == m.warnings and len(messages) == 2, messages
    assert messages[0].startswith("struts.length_max: the longest strut is 4200 m, a machine")
    assert 'in mm (units = "mm") that is 4.2 m' in messages[0]
    assert messages[1].startswith("actuator.screw_pitch:")
    path = tmp_path / "mm.json"
    path.write_text(json.dumps(d))
    with pytest.warns(hexapod.MachineWarning):
        hexapod.Machine.from_toml_str(m.to_toml_str())


def test_gravity_in_mm_per_s2_is_warned_about() -> None:
    d = INGERSOLL.to_dict()
    d["gravity"] = [0.0, -9810.0, 0.0]
    with pytest.warns(hexapod.MachineWarning, match=r"gravity: \|gravity\| = 9810 m/s\^2"):
        hexapod.Machine.from_dict(d)


def test_the_command_line_prints_the_warnings_and_goes_on(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "mm.json"
    path.write_text(json.dumps(_in_unit(INGERSOLL, 1000.0, None)))
    assert main(["machine", "validate", str(path)]) == 0
    out, err = capsys.readouterr()
    assert f"{path}: ok" in out
    assert f"hexapod: warning: {path}: struts.length_max: the longest strut is 4200 m" in err
    assert main(["ik", "--machine", str(path), "--pose", "0", "300", "0", "0", "-1.5708", "0"]) == 0
    _, err = capsys.readouterr()
    assert "warning: --machine" in err and 'units = "mm"' in err


@pytest.mark.parametrize("length_max", [8.98846567431158e307, 1e308, 1e20])
def test_a_stroke_beyond_double_precision_is_refused_by_the_library_and_the_command_line(
    length_max: float, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Items 1 and 2: 8.98846567431158e+307 gave home [nan, nan, inf, 0, 0, 0] (found by the
    fuzzer); 1e308 printed `ok` and then a traceback; 1e20 loaded with home Z = 5e19 m and
    cond(J1^-1) = inf."""
    d = hexapod.Machine.example("desk").to_dict()
    d["struts"]["length_max"] = length_max
    with pytest.raises(hexapod.MachineFileError) as e:
        hexapod.Machine.from_dict(d)
    assert e.value.field == "struts.length_max" and "units" in str(e.value), str(e.value)
    path = tmp_path / "huge.json"
    path.write_text(json.dumps(d))
    for argv in (
        ["machine", "validate", str(path)],
        ["machine", "show", "--machine", str(path)],
        ["fk", "--machine", str(path), "--lengths", "1", "1", "1", "1", "1", "1"],
        ["workspace", "--machine", str(path), "--n", "3", "--out", str(tmp_path / "w")],
    ):
        assert main(argv) == 2, argv
        out, err = capsys.readouterr()
        assert "Traceback" not in err and "struts.length_max" in out + err, (argv, out, err)
        assert ": ok" not in out


def test_a_millimetre_machine_on_the_command_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """--units defaults to the machine file's; --units and --degrees convert in and out."""
    path = tmp_path / "mm.toml"
    path.write_text(hexapod.Machine.from_dict(_in_unit(INGERSOLL, 1000.0, "mm")).to_toml_str())
    q = np.array([0.2, 0.3, -0.4, 0.1, -1.4, 0.1])
    want = INGERSOLL.ik(q)
    pose_mm = [*(q[:3] * 1000), *q[3:]]
    assert (
        main(["ik", "--machine", str(path), "--json", "--pose", *(repr(float(x)) for x in pose_mm)])
        == 0
    )
    got = np.array(list(json.loads(capsys.readouterr()[0])[0].values()))
    np.testing.assert_allclose(got, want * 1000, rtol=1e-14)
    pose_deg = [*q[:3], *np.degrees(q[3:])]
    argv = ["ik", "--machine", str(path), "--units", "m", "--degrees", "--json", "--pose"]
    assert main([*argv, *(repr(float(x)) for x in pose_deg)]) == 0
    got = np.array(list(json.loads(capsys.readouterr()[0])[0].values()))
    np.testing.assert_allclose(got, want, rtol=1e-14)
    # fk in inches and degrees reads and writes both.
    argv = ["fk", "--machine", str(path), "--units", "in", "--degrees", "--json", "--lengths"]
    assert main([*argv, *(repr(float(x)) for x in want / 0.0254)]) == 0
    row = json.loads(capsys.readouterr()[0])[0]
    np.testing.assert_allclose([row[c] for c in ("X", "Y", "Z")], q[:3] / 0.0254, atol=1e-8)
    np.testing.assert_allclose([row[c] for c in ("a1", "a2", "a3")], np.degrees(q[3:]), atol=1e-8)
    assert row["converged"] is True and row["branch_ok"] is True and row["residual"] < 1e-8
    # The unit of --half-width and of the map's coordinates follows --units too.
    out = tmp_path / "ws"
    assert main(["workspace", "--machine", str(path), "--n", "3", "--half-width", "100",
                 "--json", "--out", str(out)]) == 0  # fmt: skip
    summary = json.loads(capsys.readouterr()[0])
    assert summary["units"] == "mm" and summary["half_width"] == pytest.approx(100)
    grid = np.loadtxt(out / "workspace.csv", delimiter=",", skiprows=2)
    assert grid[:, 0].min() == pytest.approx(-100) and grid[:, 0].max() == pytest.approx(100)


def test_angles_in_degrees_with_and_without_the_flag(capsys: pytest.CaptureFixture[str]) -> None:
    """Item 3: `--pose 0 0 0.508 0 0 6` meant 6 degrees and got 6 rad silently."""
    desk = hexapod.Machine.example("desk")
    home = [repr(float(x)) for x in desk.home[:3]]
    # 6 rad of yaw is still within the desk machine's stroke: it answers, and warns.
    assert main(["ik", "--machine", "desk", "--json", "--pose", *home, "0", "0", "6"]) == 0
    out, err = capsys.readouterr()
    assert "a3 = 6 rad is 344 degrees" in err and "--degrees" in err
    rad = np.array(list(json.loads(out)[0].values()))
    np.testing.assert_allclose(rad, desk.ik([*desk.home[:3], 0, 0, 6]), rtol=1e-15)
    argv = ["ik", "--machine", "desk", "--degrees", "--json", "--pose", *home, "0", "0", "6"]
    assert main(argv) == 0
    out, err = capsys.readouterr()
    assert err == ""
    deg = np.array(list(json.loads(out)[0].values()))
    np.testing.assert_allclose(deg, desk.ik([*desk.home[:3], 0, 0, math.radians(6)]), rtol=1e-15)


def test_warnings_are_not_errors_of_their_own_kind() -> None:
    assert issubclass(hexapod.MachineWarning, UserWarning)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        hexapod.Machine.example("desk")  # a plausible machine: no warning


def test_defaults_are_si_whatever_the_units(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The review of issue 14: --radius's default (0.40 m) was read in --units, so on a
    machine file in mm the default circle was 0.4 mm, run with exit 0."""
    path = tmp_path / "desk_mm.toml"
    path.write_text(
        hexapod.Machine.from_dict(hexapod.Machine.example("desk").to_dict(units="mm")).to_toml_str()
    )
    for machine in ("desk", str(path)):
        assert main(["simulate", "--machine", machine, "--trajectory", "circle", "--csv"]) == 1
        _, err = capsys.readouterr()
        assert "the circle of radius 0.4 m does not fit" in err, err
    # --radius itself is in --units: 20 mm.
    argv = ["simulate", "--machine", str(path), "--trajectory", "circle", "--radius", "20"]
    assert main([*argv, "--t-end", "0.05", "--csv"]) == 0
    out, _ = capsys.readouterr()
    table = np.loadtxt(out.splitlines(), delimiter=",", comments="#", skiprows=2)
    home = hexapod.Machine.example("desk").home[:3] * 1000
    assert np.max(np.abs(table[0, 1:4] - home)) == pytest.approx(20.0, rel=1e-9)


def test_messages_files_and_show_speak_the_units(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["ik", "--machine", "desk", "--units", "mm", "--pose", "0", "0", "500", "0", "0", "0"]
    assert main(argv) == 1
    _, err = capsys.readouterr()
    assert "strut 1 would be 526.827 mm long, outside the stroke [250, 350] mm" in err, err
    # Positions in mm read as m: said, with the unit meant.
    assert main(["ik", "--machine", "desk", "--pose", "0", "0", "250", "0", "0", "0"]) == 1
    _, err = capsys.readouterr()
    assert "a position is 250 m from the base of a machine 0.47 m across" in err, err
    assert "If they are in mm (--units mm), that is 0.25 m" in err
    # A file written in mm says so, and is not read in other units.
    out = tmp_path / "l.csv"
    argv = ["ik", "--machine", "desk", "--units", "mm", "--pose", "0", "0", "250", "0", "0", "0"]
    assert main([*argv, "--out", str(out)]) == 0
    assert out.read_text().startswith("# lengths in mm, angles in rad\nl1,")
    capsys.readouterr()
    assert main(["fk", "--machine", "desk", "--input", str(out)]) == 2
    _, err = capsys.readouterr()
    assert "the file says 'lengths in mm, angles in rad'" in err
    # The same with a byte order mark in front, as some editors save it.
    marked = tmp_path / "marked.csv"
    marked.write_bytes(b"\xef\xbb\xbf" + out.read_bytes())
    assert main(["fk", "--machine", "desk", "--input", str(marked)]) == 2
    _, err = capsys.readouterr()
    assert "the file says 'lengths in mm, angles in rad'" in err, err
    assert main(["fk", "--machine", "desk", "--units", "mm", "--input", str(out), "--json"]) == 0
    row = json.loads(capsys.readouterr()[0])[0]
    assert row["Z"] == pytest.approx(250.0) and row["converged"]
    # machine show names the file's unit.
    path = tmp_path / "mm.toml"
    path.write_text(hexapod.Machine.from_dict(_in_unit(INGERSOLL, 1000.0, "mm")).to_toml_str())
    assert main(["machine", "show", "--machine", str(path)]) == 0
    assert "units        mm (the file's lengths; shown here in m)" in capsys.readouterr()[0]
