"""Machine files (TOML) and dicts: exact round trips and errors that name the field."""

from __future__ import annotations

import copy
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import hexapod
from paper import JOINT_CODES, MIXED_JOINTS, Q_EQ30


def _mixed() -> hexapod.Machine:
    d = hexapod.Machine.ingersoll("US").to_dict()
    d["struts"]["joints"] = list(MIXED_JOINTS)
    su_axes = hexapod.Machine.ingersoll("SU").u_axes
    for i, code in enumerate(MIXED_JOINTS):
        if code == "SU":
            d["struts"]["u_axes"][i] = su_axes[i].tolist()
    return hexapod.Machine.from_dict(d)


MACHINES: list[Callable[[], hexapod.Machine]] = [
    *(lambda j=j: hexapod.Machine.ingersoll(j) for j in JOINT_CODES),
    _mixed,
]
IDS = [*JOINT_CODES, "mixed"]


@pytest.mark.parametrize("make", MACHINES, ids=IDS)
def test_toml_file_round_trip_is_exact(make: Callable[[], hexapod.Machine], tmp_path: Path) -> None:
    m = make()
    path = tmp_path / "machine.toml"
    m.to_toml(path)
    back = hexapod.Machine.from_toml(path)
    assert back == m
    assert back.to_toml_str() == m.to_toml_str() == path.read_text()
    assert hexapod.Machine.from_toml(str(path)) == m  # str paths too
    np.testing.assert_array_equal(back.ik(Q_EQ30), m.ik(Q_EQ30))


@pytest.mark.parametrize("make", MACHINES, ids=IDS)
def test_dict_round_trip_is_exact(make: Callable[[], hexapod.Machine]) -> None:
    m = make()
    d = m.to_dict()
    assert hexapod.Machine.from_dict(d) == m
    assert hexapod.Machine.from_dict(d).to_dict() == d
    assert hexapod.Machine.from_toml_str(m.to_toml_str()).to_dict() == d


def test_mixed_machine_keeps_its_joint_list() -> None:
    m = _mixed()
    assert m.joints == MIXED_JOINTS
    assert m.to_dict()["struts"]["joints"] == MIXED_JOINTS
    # An SS strut does not use its row of u_axes, but keeps it as given (here the US axis).
    np.testing.assert_array_equal(m.u_axes[1], hexapod.Machine.ingersoll("US").u_axes[1])


def test_dict_schema_matches_spec() -> None:
    d = hexapod.Machine.ingersoll().to_dict()
    assert list(d) == [
        "name",
        "orientation",
        "gravity",
        "home",
        "platform",
        "base",
        "struts",
        "actuator",
        "friction",
    ]
    assert d["orientation"] == "ZXZ" and d["home"] == [0.0, 0.3, 0.0, 0.0, -np.pi / 2, 0.0]
    assert set(d["platform"]) == {"points", "mass", "com", "inertia"}
    assert d["struts"]["joints"] == "SS" and "u_axes" not in d["struts"]
    assert d["struts"]["part1"] == {
        "mass": 15.0,
        "com_from_platform_joint": 0.8,
        "inertia_axial": 0.01,
        "inertia_normal": 1.5,
    }
    assert d["actuator"]["screw_pitch"] == 0.010 and d["friction"]["ball_radius"] == 0.025
    assert isinstance(d["platform"]["mass"], float)
    assert "u_axes" in hexapod.Machine.ingersoll("US").to_dict()["struts"]


def test_numpy_values_are_accepted_in_dicts() -> None:
    m = hexapod.Machine.ingersoll("US")
    d = m.to_dict()
    d["base"]["points"] = np.array(d["base"]["points"])
    d["platform"]["inertia"] = np.array(d["platform"]["inertia"])
    d["struts"]["u_axes"] = [np.array(u) for u in d["struts"]["u_axes"]]
    d["platform"]["mass"] = np.float64(300.0)
    d["struts"]["length_min"] = np.float32(2.5)
    d["gravity"] = (0, -9.81, 0)  # tuples and ints too
    assert hexapod.Machine.from_dict(d) == m


def _set(path: str, value: Any) -> Callable[[dict[str, Any]], None]:
    """A mutation of the dict that sets the dotted `path` (list indices in brackets)."""

    def apply(d: dict[str, Any]) -> None:
        keys = path.replace("[", ".").replace("]", "").split(".")
        node: Any = d
        for k in keys[:-1]:
            node = node[int(k)] if k.isdigit() else node[k]
        last = keys[-1]
        if last.isdigit():
            node[int(last)] = value
        else:
            node[last] = value

    return apply


def _delete(path: str) -> Callable[[dict[str, Any]], None]:
    def apply(d: dict[str, Any]) -> None:
        *parents, last = path.split(".")
        node: Any = d
        for k in parents:
            node = node[k]
        del node[last]

    return apply


BAD_FIELDS: list[tuple[str, str, Callable[[dict[str, Any]], None], str]] = [
    # (id, joints of the base machine, mutation, field named by the error)
    ("negative mass", "SS", _set("platform.mass", -300.0), "platform.mass"),
    ("zero mass", "SS", _set("platform.mass", 0.0), "platform.mass"),
    ("negative strut mass", "SS", _set("struts.part1.mass", -1.0), "struts.part1.mass"),
    ("nan", "SS", _set("actuator.resistance", float("nan")), "actuator.resistance"),
    ("inf", "SS", _set("platform.com[2]", float("inf")), "platform.com[2]"),
    ("string for number", "SS", _set("struts.part2.mass", "heavy"), "struts.part2.mass"),
    ("string in points", "SS", _set("base.points[3][1]", "x"), "base.points[3][1]"),
    ("unknown key", "SS", _set("friction.bogus", 1.0), "friction.bogus"),
    ("unknown top-level key", "SS", _set("bogus", 1.0), "bogus"),
    ("missing key", "SS", _delete("friction.ball_radius"), "friction.ball_radius"),
    ("missing table", "SS", _delete("base"), "base"),
    ("bad orientation", "SS", _set("orientation", "ZZX"), "orientation"),
    ("home too short", "SS", _set("home", [0.0] * 5), "home"),
    ("home not finite", "SS", _set("home[1]", float("nan")), "home[1]"),
    ("home out of reach", "SS", _set("home[1]", 5.0), "home"),
    ("part of the mass properties", "SS", _delete("struts.part2"), "struts.part2"),
    ("bad joint code", "SS", _set("struts.joints", "XS"), "struts.joints"),
    ("bad joint in list", "US", _set("struts.joints", ["US"] * 5 + ["QQ"]), "struts.joints[5]"),
    ("short joint list", "US", _set("struts.joints", ["US"] * 5), "struts.joints"),
    ("joint not a string", "SS", _set("struts.joints", 5), "struts.joints"),
    ("all points in one", "SS", _set("base.points", [[1.758, 2.8, -1.015]] * 6), "base.points[1]"),
    (
        "five points",
        "SS",
        _set("platform.points", [[0.0, 0.0, float(i)] for i in range(5)]),
        "platform.points",
    ),
    (
        "non-PD inertia",
        "SS",
        _set("platform.inertia", [[20, 0, 0], [0, -1, 0], [0, 0, 10]]),
        "platform.inertia",
    ),
    (
        "asymmetric inertia",
        "SS",
        _set("platform.inertia", [[20, 1, 0], [0, 20, 0], [0, 0, 10]]),
        "platform.inertia",
    ),
    (
        "triangle inequality",
        "SS",
        _set("platform.inertia", [[1, 0, 0], [0, 1, 0], [0, 0, 10]]),
        "platform.inertia",
    ),
    ("missing u_axes for US", "US", _delete("struts.u_axes"), "struts.u_axes"),
    ("zero u axis", "US", _set("struts.u_axes[2]", [0.0, 0.0, 0.0]), "struts.u_axes[2]"),
    ("length_min >= length_max", "SS", _set("struts.length_min", 4.2), "struts.length_max"),
    ("negative length_min", "SS", _set("struts.length_min", -1.0), "struts.length_min"),
    ("zero pitch", "SS", _set("actuator.screw_pitch", 0.0), "actuator.screw_pitch"),
    ("negative friction", "SS", _set("friction.coefficient", -0.1), "friction.coefficient"),
    ("object value", "SS", _set("platform.com", object()), "platform.com"),
    ("complex value", "SS", _set("platform.mass", 1j), "platform.mass"),
]


@pytest.mark.parametrize(
    ("joints", "mutate", "field"), [c[1:] for c in BAD_FIELDS], ids=[c[0] for c in BAD_FIELDS]
)
def test_bad_dict_field_is_named(
    joints: str, mutate: Callable[[dict[str, Any]], None], field: str
) -> None:
    d = copy.deepcopy(hexapod.Machine.ingersoll(joints).to_dict())
    mutate(d)
    with pytest.raises(hexapod.MachineFileError) as info:
        hexapod.Machine.from_dict(d)
    assert info.value.field == field
    assert str(info.value).startswith(field + ": ")
    assert isinstance(info.value, ValueError)


def test_bad_toml_fields_are_named(tmp_path: Path) -> None:
    good = hexapod.Machine.ingersoll().to_toml_str()
    cases = [
        (good.replace("mass = 300.0", "mass = -300.0"), "platform.mass"),
        (good.replace('joints = "SS"', 'joints = "XS"'), "struts.joints"),
        (good.replace("length_min = 2.5", "length_min = 5.0"), "struts.length_max"),
        (good.replace("resistance = 1.0", "resistance = nan"), "actuator.resistance"),
    ]
    for text, field in cases:
        assert text != good
        path = tmp_path / "bad.toml"
        path.write_text(text)
        with pytest.raises(hexapod.MachineFileError) as info:
            hexapod.Machine.from_toml(path)
        assert info.value.field == field, str(info.value)
    # Unknown keys, missing keys and type errors name the dotted path (and the line).
    with pytest.raises(hexapod.MachineFileError, match="bogus") as info:
        hexapod.Machine.from_toml_str(good.replace("[friction]", "[friction]\nbogus = 1"))
    assert info.value.field == "friction.bogus"
    with pytest.raises(hexapod.MachineFileError, match=r"expected f64 \(line \d+\)") as info:
        hexapod.Machine.from_toml_str(good.replace("mass = 300.0", 'mass = "x"'))
    assert info.value.field == "platform.mass"
    with pytest.raises(hexapod.MachineFileError, match="missing field `coefficient`") as info:
        hexapod.Machine.from_toml_str(good.replace("coefficient = 0.1\n", ""))
    assert info.value.field == "friction.coefficient"
    with pytest.raises(hexapod.MachineFileError):
        hexapod.Machine.from_toml_str("this is not toml = = =")


def test_huge_integer_in_dict_names_the_field() -> None:
    d = hexapod.Machine.ingersoll().to_dict()
    d["platform"]["mass"] = 10**400
    with pytest.raises(hexapod.MachineFileError) as info:
        hexapod.Machine.from_dict(d)
    assert info.value.field == "platform.mass"


def test_ss_u_axes_round_trip() -> None:
    d = hexapod.Machine.ingersoll().to_dict()
    d["struts"]["u_axes"] = [[0.0, 0.0, 1.0]] * 6
    m = hexapod.Machine.from_dict(d)
    assert m.to_dict() == d
    assert m.inverse_dynamics(m.home, [0] * 6, [0] * 6).shape == (6,)


def test_file_errors(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        hexapod.Machine.from_toml(tmp_path / "missing.toml")
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\xff\xfe\x00name")
    with pytest.raises(hexapod.MachineFileError, match="UTF-8"):
        hexapod.Machine.from_toml(binary)
    with pytest.raises(hexapod.MachineFileError) as info:
        hexapod.Machine.from_dict([1, 2, 3])  # type: ignore[arg-type]
    assert info.value.field == "<root>"


def test_ingersoll_rejects_unknown_joint_code() -> None:
    with pytest.raises(hexapod.HexapodError, match="joints") as info:
        hexapod.Machine.ingersoll("XX")  # type: ignore[arg-type]
    assert info.value.argument == "joints"


def test_none_means_absent_for_every_optional_key() -> None:
    d = hexapod.Machine.ingersoll().to_dict()
    d["orientation"] = None
    d["home"] = None
    m = hexapod.Machine.from_dict(d)
    assert m.orientation == "ZXZ" and "home" not in m.to_dict()


def test_home_angles_far_from_the_principal_range_are_refused() -> None:
    d = hexapod.Machine.ingersoll().to_dict()
    d["home"] = [0.0, 0.3, 0.0, 2e6, -np.pi / 2, 0.0]
    with pytest.raises(hexapod.MachineFileError) as info:
        hexapod.Machine.from_dict(d)
    assert info.value.field == "home[3]" and "1e6" in str(info.value)


def test_rounding_in_the_base_plane_does_not_turn_the_derived_home_over() -> None:
    # A base plane through the world origin stands the platform on it, whatever the sign of
    # the rounding residue in the points or in gravity.
    desk = Path(__file__).resolve().parents[1] / "crates/hexa-core/machines/desk.toml"
    base = hexapod.Machine.from_toml(desk).to_dict()
    for residue, tilt in ((1e-12, 0.0), (-1e-12, 0.0), (0.0, 1e-9), (0.0, -1e-9)):
        d = copy.deepcopy(base)
        d["base"]["points"][0][2] = residue
        d["gravity"] = [0.0, tilt, -9.81]
        assert hexapod.Machine.from_dict(d).home[2] > 0.2, (residue, tilt)


@pytest.mark.parametrize(
    "path",
    [
        ("platform",),
        ("base",),
        ("struts",),
        ("struts", "part1"),
        ("struts", "part2"),
        ("actuator",),
        ("friction",),
        ("limits",),
    ],
    ids=lambda p: ".".join(p),
)
def test_a_table_given_as_a_list_of_its_values_is_refused(path: tuple[str, ...]) -> None:
    """serde alone would read `friction = [0.1, 0.025]` by position, silently."""
    d = hexapod.Machine.ingersoll().to_dict()
    d["limits"] = {"spherical_cone": 0.5, "cond_j1inv_max": 1e4}
    parent = d
    for key in path[:-1]:
        parent = parent[key]
    parent[path[-1]] = list(parent[path[-1]].values())
    field = ".".join(path)
    with pytest.raises(hexapod.MachineFileError, match="expected a table") as e:
        hexapod.Machine.from_dict(d)
    assert e.value.field == field
    parent[path[-1]] = []
    with pytest.raises(hexapod.MachineFileError, match="expected a table"):
        hexapod.Machine.from_dict(d)


def test_u_joint_ranges_are_refused_where_no_strut_has_that_u_joint() -> None:
    ranges = [[-0.4, 0.4], [-0.3, 0.3]]
    for joints, key, accepted in (
        ("SS", "u_base", False),
        ("US", "u_base", True),
        ("US", "u_platform", False),
        ("SU", "u_platform", True),
    ):
        d = hexapod.Machine.ingersoll(joints).to_dict()  # type: ignore[arg-type]
        d["limits"] = {key: ranges}
        if accepted:
            assert getattr(hexapod.Machine.from_dict(d).limits, key) == ranges
        else:
            with pytest.raises(hexapod.MachineFileError, match="no strut has a U joint") as e:
                hexapod.Machine.from_dict(d)
            assert e.value.field == f"limits.{key}"
