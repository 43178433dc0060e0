"""Import from LinuxCNC (issue 14, item 15): genhexkins' HAL pins and the machine's INI read
into a machine file. The geometry, units and home are checked against numbers transcribed
here from LinuxCNC itself, and the imported machine's kinematics against genhexkins'
inverse kinematics written here in numpy (degrees, R = Rz(C) Ry(B) Rx(A)), never against the
importer's own arithmetic."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import hexapod
from hexapod.linuxcnc import LinuxCNCError, import_linuxcnc, read_linuxcnc

INCH = 0.0254

# DEFAULT_BASE_N_X/Y/Z and DEFAULT_PLATFORM_N_X/Y/Z of LinuxCNC's
# src/emc/kinematics/genhexkins.h (unchanged from v2.7.15 to master, 2026), which
# configs/sim/axis/vismach/hexapod-sim/kinematics.hal also sets, in inches.
BASE = np.array(
    [
        [-22.950, 13.250, 0.0],
        [22.950, 13.250, 0.0],
        [22.950, 13.250, 0.0],
        [0.000, -26.500, 0.0],
        [0.000, -26.500, 0.0],
        [-22.950, 13.250, 0.0],
    ]
)
PLATFORM = np.array(
    [
        [-1.000, 11.500, 0.0],
        [1.000, 11.500, 0.0],
        [10.459, -4.884, 0.0],
        [9.459, -6.616, 0.0],
        [-9.459, -6.616, 0.0],
        [-10.459, -4.884, 0.0],
    ]
)
# configs/sim/axis/vismach/hexapod-sim/hexapod.ini: [TRAJ] HOME = 0 0 20 0 0 0 and, in every
# [JOINT_N], HOME = 29.7466 (with HOME_OFFSET = 29.7466): the strut length at that pose, to
# the 3 decimals of the joint coordinates.
TRAJ_HOME = "0 0 20 0 0 0"
JOINT_HOME = 29.7466


def hal_setp(base: np.ndarray = BASE, platform: np.ndarray = PLATFORM, fmt: str = "{:.3f}") -> str:
    """`setp` lines for twelve joints, in the layout of LinuxCNC's kinematics.hal."""
    lines = []
    for kind, points in (("base", base), ("platform", platform)):
        for i, point in enumerate(points):
            for axis, value in zip("xyz", point, strict=True):
                lines.append(f"setp genhexkins.{kind}.{i}.{axis} {fmt.format(float(value))}")
            lines.append("")
    return "\n".join(lines)


SAMPLE_HAL = (
    "# Base joints positions in base (world) coordinates, then the platform's\n"
    + hal_setp()
    + "\n# Connect tool offset pin to motion\n"
    + "net tool-offset genhexkins.tool-offset motion.tooloffset.z\n"
    + "# setp genhexkins.convergence-criterion 1e-9\n"
)


def ini_text(
    units: str = "inch",
    home: str | None = TRAJ_HOME,
    limits: tuple[float, float] | None = (-1000.0, 1000.0),
    joint_home: float | None = JOINT_HOME,
    extra: str = "",
) -> str:
    """An INI in the layout of LinuxCNC's hexapod.ini, with the sections the import reads."""
    traj = ["[TRAJ]", "COORDINATES = X Y Z A B C", f"LINEAR_UNITS = {units}"]
    traj += ["ANGULAR_UNITS = degree"] + ([] if home is None else [f"HOME = {home}"])
    text = (
        "[EMC]\nMACHINE = hexapod (switchkins)\n\n[KINS]\nKINEMATICS = genhexkins\nJOINTS = 6\n\n"
    )
    text += "\n".join(traj) + "\n"
    for i in range(6):
        text += f"\n[JOINT_{i}]\nTYPE = LINEAR\n"
        if limits is not None:
            text += f"MIN_LIMIT = {limits[0]}\nMAX_LIMIT = {limits[1]}\n"
        if joint_home is not None:
            text += f"HOME = {joint_home}\n"
    return text + extra


SAMPLE_INI = ini_text()


def rpy(a: float, b: float, c: float) -> np.ndarray:
    """genhexkins' rotation (pmRpyMatConvert): Rz(C) Ry(B) Rx(A), angles in degrees."""
    a, b, c = np.radians([a, b, c])
    rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    rz = np.array([[np.cos(c), -np.sin(c), 0], [np.sin(c), np.cos(c), 0], [0, 0, 1]])
    return rz @ ry @ rx


def genhex_ik(pose: list[float], base: np.ndarray = BASE, platform: np.ndarray = PLATFORM):
    """genhexKinematicsInverse: |R a_i + x - b_i| for a pose X Y Z (machine units), A B C
    (degrees)."""
    r = rpy(*pose[3:])
    return np.linalg.norm(platform @ r.T + np.asarray(pose[:3]) - base, axis=1)


def to_q(pose: list[float], unit: float = INCH) -> np.ndarray:
    """A LinuxCNC pose (machine units, degrees) as the machine's q (m, rad)."""
    return np.array([*(unit * v for v in pose[:3]), *np.radians(pose[3:])])


# LinuxCNC poses (in, deg) about the sample's home, all within the stroke.
POSES = [
    [0.0, 0.0, 20.0, 0.0, 0.0, 0.0],
    [1.5, -2.0, 22.0, 5.0, -3.0, 10.0],
    [-3.0, 1.0, 18.0, -8.0, 6.0, -15.0],
    [0.5, 0.5, 24.0, 12.0, 0.0, 0.0],
    [0.0, -1.0, 21.0, 0.0, -10.0, 30.0],
]


# --- what is read ---------------------------------------------------------------------------


def test_sample_config_reads_the_published_geometry_units_and_home() -> None:
    r = read_linuxcnc(SAMPLE_HAL, SAMPLE_INI)
    d = r.machine
    np.testing.assert_array_equal(d["base"]["points"], BASE)
    np.testing.assert_array_equal(d["platform"]["points"], PLATFORM)
    assert d["name"] == "hexapod (switchkins)"
    assert d["units"] == "in"
    assert d["orientation"] == "xyz"
    assert d["gravity"] == [0.0, 0.0, -9.81]
    assert d["struts"]["joints"] == "SS"
    assert d["home"] == [0.0, 0.0, 20.0, 0.0, 0.0, 0.0]
    assert r.sources == ("kinematics.hal", "hexapod.ini")
    assert any("tool-offset is connected to a signal" in n for n in r.notes)
    assert any("[JOINT_N] HOME agrees" in n for n in r.notes)


def test_empty_hal_gives_genhexkins_defaults_in_inches() -> None:
    r = read_linuxcnc("# nothing set\n")
    np.testing.assert_array_equal(r.machine["base"]["points"], BASE)
    np.testing.assert_array_equal(r.machine["platform"]["points"], PLATFORM)
    assert r.machine["units"] == "in" and r.machine["name"] == "genhexkins"
    assert any("defaults (genhexkins.h) for all twelve joints" in n for n in r.notes)
    assert any("No INI: lengths taken in inches" in n for n in r.notes)


def test_unset_joints_take_the_default_and_are_listed() -> None:
    hal = "setp genhexkins.base.0.x -20\nsetp genhexkins.base.0.y 12\nsetp genhexkins.base.0.z 1\n"
    hal += "genhexkins.platform.5.x = -10\ngenhexkins.platform.5.y = -5\n"
    hal += "genhexkins.platform.5.z = 0.5\n"
    r = read_linuxcnc(hal)
    base, platform = np.array(BASE), np.array(PLATFORM)
    base[0] = [-20, 12, 1]
    platform[5] = [-10, -5, 0.5]
    np.testing.assert_array_equal(r.machine["base"]["points"], base)
    np.testing.assert_array_equal(r.machine["platform"]["points"], platform)
    (note,) = [n for n in r.notes if "defaults (genhexkins.h)" in n]
    assert "base.1, base.2, base.3, base.4, base.5, platform.0," in note
    assert "platform.5" not in note and "base.0" not in note


def test_hal_syntax_halcmd_accepts() -> None:
    """Both setp forms, comments after a command (not inside quotes), quoted values,
    backslash continuations, CRLF line ends, blank lines and other commands."""
    hal = hal_setp(fmt="{:g}").replace(
        "setp genhexkins.base.0.x -22.95", "genhexkins.base.0.x = -21.5   # moved"
    )
    hal = hal.replace("setp genhexkins.base.0.y 13.25", 'setp genhexkins.base.0.y "13.5"')
    hal = hal.replace(
        "setp genhexkins.platform.2.x 10.459", "setp genhexkins.platform.2.x \\\n 10.25"
    )
    hal = "loadrt [KINS]KINEMATICS\naddf motion-command-handler servo-thread\n\n" + hal
    hal = hal.replace("\n", "\r\n") + "setp other.pin 1 # not genhexkins\n"
    base, platform = np.array(BASE), np.array(PLATFORM)
    base[0, :2] = [-21.5, 13.5]
    platform[2, 0] = 10.25
    r = read_linuxcnc(hal)
    np.testing.assert_array_equal(r.machine["base"]["points"], base)
    np.testing.assert_array_equal(r.machine["platform"]["points"], platform)


def test_spindle_and_tool_offsets_are_added_to_every_z() -> None:
    hal = SAMPLE_HAL.replace("net tool-offset", "# net tool-offset")
    hal += "setp genhexkins.spindle-offset 2.5\nsetp genhexkins.tool-offset 0.5\n"
    r = read_linuxcnc(hal, SAMPLE_INI)
    np.testing.assert_array_equal(np.array(r.machine["base"]["points"])[:, 2], 3.0)
    np.testing.assert_array_equal(np.array(r.machine["platform"]["points"])[:, 2], 3.0)
    assert sum("added to every joint's z" in n for n in r.notes) == 2


def test_ignored_pins_and_screw_lead_note() -> None:
    hal = SAMPLE_HAL + (
        "setp genhexkins.base-n.0.x 0.5\nsetp genhexkins.convergence-criterion 1e-9\n"
        "setp genhexkins.limit-iterations 120\nsetp genhexkins.screw-lead 5\n"
    )
    r = read_linuxcnc(hal, SAMPLE_INI)
    np.testing.assert_array_equal(r.machine["base"]["points"], BASE)
    assert any("screw-lead = 5" in n and "not modelled" in n for n in r.notes)


def test_ini_variables_in_the_hal_are_substituted() -> None:
    hal = SAMPLE_HAL.replace("base.0.x -22.950", "base.0.x [HEXAPOD]B0X")
    hal = hal.replace("base.0.y 13.250", "base.0.y [](B0Y)")
    ini = SAMPLE_INI + "\n[HEXAPOD]\nB0X = -21\nB0Y = 14\n"
    r = read_linuxcnc(hal, ini)
    assert r.machine["base"]["points"][0] == [-21.0, 14.0, 0.0]


@pytest.mark.parametrize(
    ("hal", "where", "message"),
    [
        (
            "setp genhexkins.base.0.x 1\n\nsetp genhexkins.base.0.x 2\n",
            "kinematics.hal:3: genhexkins.base.0.x:",
            "set again (first set on line 1)",
        ),
        (
            "setp genhexkins.base.0.x 1\ngenhexkins.base.0.x = 1\n",
            "kinematics.hal:2: genhexkins.base.0.x:",
            "set again",
        ),
        (
            "\nsetp genhexkins.base.6.x 1\n",
            "kinematics.hal:2: genhexkins.base.6.x:",
            "outside 0..5",
        ),
        ("setp genhexkins.platform.-1.x 1\n", ":1: genhexkins.platform.-1.x:", "not a number 0..5"),
        ("setp genhexkins.base.0.w 1\n", ":1: genhexkins.base.0.w:", "not x, y or z"),
        ("setp genhexkins.base.0 1\n", ":1: genhexkins.base.0:", "no such pin"),
        ("setp genhexkins.bse.0.x 1\n", ":1: genhexkins.bse.0.x:", "genhexkins has no such pin"),
        ("setp genhexkins.last-iterations 1\n", ":1: genhexkins.last-iterations:", "output pin"),
        ("setp genhexkins.correction.2 1\n", ":1: genhexkins.correction.2:", "output pin"),
        ("setp genhexkins.base.0.x abc\n", ":1: genhexkins.base.0.x:", "not a finite decimal"),
        ("setp genhexkins.base.0.x 1_000\n", ":1: genhexkins.base.0.x:", "'1_000'"),
        ("setp genhexkins.base.0.x 0x10\n", ":1: genhexkins.base.0.x:", "'0x10'"),
        ("setp genhexkins.base.0.x inf\n", ":1: genhexkins.base.0.x:", "'inf'"),
        ("setp genhexkins.base.0.x nan\n", ":1: genhexkins.base.0.x:", "'nan'"),
        ("setp genhexkins.base.0.x 1e999\n", ":1: genhexkins.base.0.x:", "'1e999'"),
        ("setp genhexkins.base.0.x\n", ":1: genhexkins.base.0.x:", "exactly one value, got 0"),
        ("genhexkins.base.0.x = 1 2\n", ":1: genhexkins.base.0.x:", "exactly one value, got 2"),
        ("setp genhexkins.base.0.x $BX\n", ":1: genhexkins.base.0.x:", "environment variables"),
        ("setp genhexkins.base.0.x [HEX]BX\n", ":1: genhexkins.base.0.x:", "give the INI file"),
        ("setp genhexkins.base.0.x '1\n", "kinematics.hal:1:", "unterminated quoted string"),
        (
            "net geometry genhexkins.base.3.y <= gui.y\n",
            ":1: genhexkins.base.3.y:",
            "connected to a signal",
        ),
        (
            "setp genhexkins.base.2.x 1\nsetp genhexkins.base.2.y 2\n",
            "kinematics.hal:1: genhexkins.base.2.z:",
            "not set, while genhexkins.base.2.x is (line 1)",
        ),
        (
            "\n\nsetp genhexkins.platform.4.z 0\n",
            "kinematics.hal:3: genhexkins.platform.4.x:",
            "set all three coordinates",
        ),
    ],
)
def test_hal_errors_name_the_line_and_the_pin(hal: str, where: str, message: str) -> None:
    with pytest.raises(LinuxCNCError) as e:
        read_linuxcnc(hal)
    text = str(e.value)
    assert text.startswith("kinematics.hal:") and where in text and message in text, text
    assert isinstance(e.value, ValueError) and e.value.file == "kinematics.hal"
    assert isinstance(e.value.line, int) and text.startswith(f"kinematics.hal:{e.value.line}: ")


def test_hal_ini_variable_missing_from_the_ini() -> None:
    hal = "\nsetp genhexkins.base.0.x [HEXAPOD]BX\n"
    with pytest.raises(LinuxCNCError, match=r"^kinematics.hal:2: genhexkins.base.0.x: INI var"):
        read_linuxcnc(hal, SAMPLE_INI)


# --- the INI --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("word", "units"),
    [("inch", "in"), ("in", "in"), ("Imperial", "in"), ("mm", "mm"), ("metric", "mm"),
     ("1.0", "mm"), ("0.03937", "in")],
)  # fmt: skip
def test_linear_units(word: str, units: str) -> None:
    scale = 25.4 if units == "mm" else 1.0
    hal = hal_setp(BASE * scale, PLATFORM * scale, fmt="{!r}")
    home = f"0 0 {20 * scale} 0 0 0"
    ini = ini_text(units=word, home=home, joint_home=JOINT_HOME * scale)
    r = read_linuxcnc(hal, ini)
    assert r.machine["units"] == units
    assert r.machine["home"][2] == 20 * scale
    assert any(f"LINEAR_UNITS = {word}" in n for n in r.notes)


@pytest.mark.parametrize(
    ("ini", "where", "message"),
    [
        (ini_text(units="furlong"), "hexapod.ini:10: [TRAJ] LINEAR_UNITS:", "'furlong'"),
        # LinuxCNC's INI has no inline comments: the whole rest of the line is the value.
        (ini_text(units="inch ; inches"), "hexapod.ini:10: [TRAJ] LINEAR_UNITS:", "'inch ;"),
        (
            ini_text().replace("LINEAR_UNITS = inch\n", ""),
            "hexapod.ini: [TRAJ] LINEAR_UNITS:",
            "missing",
        ),
        (
            ini_text().replace("ANGULAR_UNITS = degree", "ANGULAR_UNITS = radian"),
            "hexapod.ini:11: [TRAJ] ANGULAR_UNITS:",
            "only degree",
        ),
        (ini_text(home="0 0 twenty 0 0 0"), "hexapod.ini:12: [TRAJ] HOME:", "'twenty'"),
        (
            ini_text().replace("KINEMATICS = genhexkins", "KINEMATICS = trivkins"),
            "hexapod.ini:5: [KINS] KINEMATICS:",
            "not genhexkins",
        ),
        (ini_text().replace("JOINTS = 6", "JOINTS = 5"), "hexapod.ini:6: [KINS] JOINTS:", "not 6"),
        (
            ini_text(limits=(10.0, 40.0)).replace("MAX_LIMIT = 40.0", "MAX_LIMIT = 4O", 1),
            "hexapod.ini:17: [JOINT_0] MAX_LIMIT:",
            "'4O'",
        ),
        (ini_text() + "\nJUNK\n", "hexapod.ini:", "expected KEY = VALUE"),
        ("KEY = 1\n", "hexapod.ini:1: KEY:", "before any [SECTION]"),
        ("[]\n", "hexapod.ini:1: []:", "not a section header"),
        ("#INCLUDE more.inc\n", "hexapod.ini:1: #INCLUDE:", "not followed"),
        (
            ini_text(limits=(30.0, 25.0)),
            "hexapod.ini: [JOINT_N] MIN_LIMIT, MAX_LIMIT:",
            "no common stroke: length_min 30 >= length_max 25 in",
        ),
        (
            ini_text(limits=(10.0, 25.0)),
            "hexapod.ini: [TRAJ] HOME:",
            "long at home, outside the stroke [10, 25] in",
        ),
        (
            ini_text(home=None, limits=(10.0, 25.0)),
            "hexapod.ini: home (no [TRAJ] HOME):",
            "outside the stroke [10, 25] in",
        ),
        (
            # platform joint 0 on base joint 0 at home
            ini_text(home="-21.95 1.75 0 0 0 0", limits=None, joint_home=None),
            "hexapod.ini: home:",
            "strut 0 has length 0 at the home pose",
        ),
    ],
)
def test_ini_errors_name_the_line_and_the_key(ini: str, where: str, message: str) -> None:
    with pytest.raises(LinuxCNCError) as e:
        read_linuxcnc(SAMPLE_HAL, ini)
    text = str(e.value)
    assert text.startswith(where) and message in text, text
    assert e.value.file == "hexapod.ini"


def test_ini_reading_follows_linuxcnc() -> None:
    """The first of repeated keys counts, repeated sections merge, comments start a line
    (`#`, `;`), a trailing backslash continues the value."""
    ini = ini_text(home=None) + (
        "\n; a comment\n[TRAJ]\n# another\nHOME = 1 2 \\\n  21 \\\n  0 0 0\nHOME = 9 9 9 9 9 9\n"
    )
    r = read_linuxcnc(SAMPLE_HAL, ini)
    assert r.machine["home"] == [1.0, 2.0, 21.0, 0.0, 0.0, 0.0]


def test_traj_home_angles_in_degrees_become_radians() -> None:
    r = read_linuxcnc(SAMPLE_HAL, ini_text(home="1 -2 22 5 -3 10", joint_home=None))
    assert r.machine["home"] == [1.0, -2.0, 22.0, *(math.radians(v) for v in (5, -3, 10))]


def test_a_tilted_home_is_checked_and_the_stroke_derived_with_genhexkins_lengths() -> None:
    """The strut lengths at a tilted [TRAJ] HOME, which the derived stroke and the
    [JOINT_N] HOME check use, are genhexkins' (R = Rz(C) Ry(B) Rx(A), degrees)."""
    pose = [1.0, -2.0, 22.0, 5.0, -3.0, 10.0]
    lengths = genhex_ik(pose)
    ini = ini_text(home="1 -2 22 5 -3 10", limits=None, joint_home=None)
    for i, length in enumerate(lengths):
        ini = ini.replace(f"[JOINT_{i}]\n", f"[JOINT_{i}]\nHOME = {length:.6f}\n")
    r = read_linuxcnc(SAMPLE_HAL, ini)
    assert any("[JOINT_N] HOME agrees" in n for n in r.notes), r.notes
    assert r.machine["struts"]["length_min"] == pytest.approx(0.75 * lengths.min(), rel=1e-14)
    assert r.machine["struts"]["length_max"] == pytest.approx(1.25 * lengths.max(), rel=1e-14)


def test_traj_home_missing_values_are_zero() -> None:
    r = read_linuxcnc(SAMPLE_HAL, ini_text(home="0 0 20"))
    assert r.machine["home"] == [0.0, 0.0, 20.0, 0.0, 0.0, 0.0]


def test_no_traj_home_gives_the_reference_pose() -> None:
    """Level, centred, at the base's radius (26.5 in: sqrt(22.95^2 + 13.25^2))."""
    r = read_linuxcnc(SAMPLE_HAL, ini_text(home=None, joint_home=None))
    assert r.machine["home"][:2] == [0.0, 0.0] and r.machine["home"][3:] == [0.0, 0.0, 0.0]
    assert r.machine["home"][2] == pytest.approx(math.hypot(22.95, 13.25), rel=1e-12)
    assert any("no [TRAJ] HOME in the INI" in n for n in r.notes)


def test_stroke_is_the_tightest_common_joint_range() -> None:
    ini = ini_text(limits=(20.0, 40.0))
    ini = ini.replace(
        "[JOINT_3]\nTYPE = LINEAR\nMIN_LIMIT = 20.0\nMAX_LIMIT = 40.0",
        "[JOINT_3]\nTYPE = LINEAR\nMIN_LIMIT = 22.5\nMAX_LIMIT = 41.0",
    )
    ini = ini.replace("[JOINT_5]\nTYPE = LINEAR\nMIN_LIMIT = 20.0\nMAX_LIMIT = 40.0",
                      "[JOINT_5]\nTYPE = LINEAR\nMIN_LIMIT = 19.0\nMAX_LIMIT = 38.5")  # fmt: skip
    r = read_linuxcnc(SAMPLE_HAL, ini)
    assert (r.machine["struts"]["length_min"], r.machine["struts"]["length_max"]) == (22.5, 38.5)
    assert any("largest [JOINT_N] MIN_LIMIT (JOINT_3)" in n for n in r.notes)
    assert any("smallest [JOINT_N] MAX_LIMIT (JOINT_5)" in n for n in r.notes)


def test_stroke_without_limits_is_home_lengths_plus_minus_a_quarter() -> None:
    lengths = genhex_ik([0, 0, 20, 0, 0, 0])
    r = read_linuxcnc(SAMPLE_HAL, ini_text(limits=None))
    assert r.machine["struts"]["length_min"] == pytest.approx(0.75 * lengths.min(), rel=1e-14)
    assert r.machine["struts"]["length_max"] == pytest.approx(1.25 * lengths.max(), rel=1e-14)
    r = read_linuxcnc(SAMPLE_HAL)  # no INI: the same rule at the reference pose
    lengths = genhex_ik([0, 0, math.hypot(22.95, 13.25), 0, 0, 0])
    assert r.machine["struts"]["length_min"] == pytest.approx(0.75 * lengths.min(), rel=1e-14)
    assert r.machine["struts"]["length_max"] == pytest.approx(1.25 * lengths.max(), rel=1e-14)


def test_a_lower_limit_at_or_below_zero_is_not_a_stroke() -> None:
    """The sample config's -1000 switches the soft limit off; its 1000 is kept."""
    r = read_linuxcnc(SAMPLE_HAL, SAMPLE_INI)
    lengths = genhex_ik([0, 0, 20, 0, 0, 0])
    assert r.machine["struts"]["length_min"] == pytest.approx(0.75 * lengths.min(), rel=1e-14)
    assert r.machine["struts"]["length_max"] == 1000.0
    assert any("MIN_LIMIT -1000 is not a strut length" in n for n in r.notes)


def test_joint_home_that_disagrees_with_the_pose_is_noted() -> None:
    ini = ini_text().replace("HOME = 29.7466", "HOME = 30.5", 1)
    r = read_linuxcnc(SAMPLE_HAL, ini)
    (note,) = [n for n in r.notes if "[JOINT_N] HOME differs" in n]
    assert "JOINT_0 HOME 30.5 vs 29.7467" in note and "JOINT_1" not in note


def test_import_linuxcnc_reads_files_and_names_them(tmp_path: Path) -> None:
    hal, ini = tmp_path / "kins.hal", tmp_path / "machine.ini"
    hal.write_text(SAMPLE_HAL)
    ini.write_text(SAMPLE_INI)
    r = import_linuxcnc(hal, ini, name="lab hexapod")
    assert r.machine == {**read_linuxcnc(SAMPLE_HAL, SAMPLE_INI).machine, "name": "lab hexapod"}
    assert r.sources == (str(hal), str(ini))
    hal.write_text("setp genhexkins.base.9.x 0\n")
    with pytest.raises(LinuxCNCError, match=f"^{hal}:1: genhexkins.base.9.x: "):
        import_linuxcnc(hal)


# --- the imported machine (needs the machine file's `units` and coincident joints) ----------


@pytest.fixture(scope="module")
def sample() -> hexapod.Machine:
    return hexapod.Machine.from_dict(read_linuxcnc(SAMPLE_HAL, SAMPLE_INI).machine)


def test_default_hexapod_at_home_has_linuxcncs_strut_length(sample: hexapod.Machine) -> None:
    np.testing.assert_allclose(sample.home, to_q([0, 0, 20, 0, 0, 0]), rtol=0, atol=1e-15)
    l = sample.ik(sample.home) / INCH
    np.testing.assert_allclose(l, JOINT_HOME, rtol=0, atol=5e-4)  # the HAL's 3 decimals
    lo, hi = sample.stroke
    assert lo == pytest.approx(0.75 * l.min() * INCH) and hi == pytest.approx(1000 * INCH)


@pytest.mark.parametrize("pose", POSES)
def test_fk_of_ik_round_trips(sample: hexapod.Machine, pose: list[float]) -> None:
    q = to_q(pose)
    r = sample.fk(sample.ik(q))
    assert r.converged
    assert np.max(np.abs(r.q - q)) <= 1e-9


@pytest.mark.parametrize("pose", POSES)
def test_orientation_is_genhexkins_abc(sample: hexapod.Machine, pose: list[float]) -> None:
    """`xyz` in radians is genhexkins' A B C in degrees: the same rotation, and the same
    strut lengths as genhexkins' inverse kinematics."""
    q = to_q(pose)
    np.testing.assert_allclose(sample.rotation(q), rpy(*pose[3:]), rtol=0, atol=1e-15)
    np.testing.assert_allclose(sample.ik(q) / INCH, genhex_ik(pose), rtol=1e-13)


def test_millimetre_config_is_the_same_machine(sample: hexapod.Machine) -> None:
    hal = hal_setp(BASE * 25.4, PLATFORM * 25.4, fmt="{!r}")
    ini = ini_text(units="mm", home=f"0 0 {20 * 25.4!r} 0 0 0", limits=(-25400.0, 25400.0))
    mm = hexapod.Machine.from_dict(read_linuxcnc(hal, ini).machine)
    np.testing.assert_allclose(mm.base_points, sample.base_points, rtol=1e-14)
    np.testing.assert_allclose(mm.platform_points, sample.platform_points, rtol=1e-14)
    np.testing.assert_allclose(mm.home, sample.home, rtol=1e-14, atol=1e-15)
    for pose in POSES:
        np.testing.assert_allclose(mm.ik(to_q(pose)), sample.ik(to_q(pose)), rtol=1e-13)


def test_toml_text_carries_the_notes_and_reloads(sample: hexapod.Machine) -> None:
    r = read_linuxcnc(SAMPLE_HAL, SAMPLE_INI)
    text = r.to_toml_str()
    head = text.split("\nname = ", 1)[0].splitlines()
    assert head[0].startswith("# Imported from LinuxCNC (genhexkins) by hexapod ")
    assert head[1] == "#   kinematics.hal, hexapod.ini"
    assert all(line.startswith("#") for line in head if line)
    assert all(len(line) <= 100 for line in head)
    assert "SS (spherical)" in text and 'orientation "xyz"' in text
    assert hexapod.Machine.from_toml_str(text) == sample
