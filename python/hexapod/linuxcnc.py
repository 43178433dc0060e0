"""Import a LinuxCNC hexapod (the `genhexkins` kinematics) as a machine file.

LinuxCNC describes a hexapod by twelve points in a HAL file (`setp genhexkins.base.N.x V`,
`setp genhexkins.platform.N.x V`, ...) and its units, home pose and joint limits in the
machine's INI file. `read_linuxcnc(hal_text, ini_text)` turns the two texts, and
`import_linuxcnc(hal_path, ini_path)` the two files, into a `LinuxCNCImport`: `.machine`,
a machine-file dict (`hexapod.Machine.from_dict(result.machine)` loads it), `.notes`, what
was assumed or taken from a default, one sentence each, and `.to_toml_str()`, the machine
file as TOML with the notes as comments at its top.

What is read, and how it maps (details in docs/linuxcnc.md):

- HAL: `setp PIN VALUE` and `PIN = VALUE` lines of the genhexkins pins; comments (`#`),
  blank lines, backslash continuations and every other command are skipped. A joint whose
  three coordinates are all unset takes genhexkins' default (`GENHEXKINS_BASE`,
  `GENHEXKINS_PLATFORM`); `genhexkins.spindle-offset` and `genhexkins.tool-offset` are added
  to every joint's z, as genhexkins does. A joint with only some coordinates set, a pin set
  twice, a value that is not a finite decimal number, an index outside 0..5 or an unknown or
  output genhexkins pin is a `LinuxCNCError` naming the file, the line and the pin.
- INI: `[TRAJ] LINEAR_UNITS` (the file's `units`: `"in"` or `"mm"`), `[TRAJ] HOME`
  (X Y Z in machine units, A B C in degrees: the machine file's `home`, its angles in
  radians), `[JOINT_0]` .. `[JOINT_5]` `MIN_LIMIT` / `MAX_LIMIT` (the stroke: the machine
  file has one range for all six struts, so the tightest common one, the largest
  `MIN_LIMIT` to the smallest `MAX_LIMIT`), and `[JOINT_N] HOME` (strut lengths at home,
  checked against the home pose; a difference is a note). `[KINS] KINEMATICS`, when given,
  must be genhexkins, and `[EMC] MACHINE` is the default name.
- Conventions: genhexkins' pose is X Y Z, then A B C in degrees with
  R = Rz(C) Ry(B) Rx(A) (LinuxCNC's `pmRpyMatConvert`): the machine file's
  `orientation = "xyz"`. genhexkins has no joint types: every strut is taken `"SS"`. It has
  no gravity either: Z up, `[0, 0, -9.81]` m/s^2, is assumed.
- Without an INI the lengths are taken in inches (the unit of genhexkins' defaults, whose
  sample config says `LINEAR_UNITS = inch`), and the home is the reference pose below.
- Defaults, each recorded in `.notes`: without `[TRAJ] HOME`, the platform level
  (A = B = C = 0) with its joints' centroid straight above the base joints' centroid, at
  the base's radius (the largest distance of a base joint from that centroid); a stroke end
  the INI does not give, or gives at or below 0 (LinuxCNC's sample config has
  `MIN_LIMIT = -1000`, which switches the soft limit off rather than stating a stroke), is
  75 % of the shortest strut at home (`length_min`) or 125 % of the longest (`length_max`).
"""

from __future__ import annotations

import math
import os
import re
import shlex
import textwrap
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ._core import Machine, __version__

__all__ = [
    "GENHEXKINS_BASE",
    "GENHEXKINS_PLATFORM",
    "LinuxCNCError",
    "LinuxCNCImport",
    "import_linuxcnc",
    "read_linuxcnc",
]

# genhexkins' defaults, DEFAULT_BASE_N_X .. DEFAULT_PLATFORM_N_Z of LinuxCNC's
# src/emc/kinematics/genhexkins.h: the same numbers in v2.7.15, v2.8.4, v2.9.10 and master
# (5c41560e, 2026); they are also what configs/sim/axis/vismach/hexapod-sim/kinematics.hal
# sets. The base joints coincide in pairs (0 and 5, 1 and 2, 3 and 4).
GENHEXKINS_BASE: tuple[tuple[float, float, float], ...] = (
    (-22.950, 13.250, 0.0),
    (22.950, 13.250, 0.0),
    (22.950, 13.250, 0.0),
    (0.000, -26.500, 0.0),
    (0.000, -26.500, 0.0),
    (-22.950, 13.250, 0.0),
)
"""genhexkins' default base joints b_0 .. b_5 in world coordinates (machine units: inches in
LinuxCNC's sample config)."""

GENHEXKINS_PLATFORM: tuple[tuple[float, float, float], ...] = (
    (-1.000, 11.500, 0.0),
    (1.000, 11.500, 0.0),
    (10.459, -4.884, 0.0),
    (9.459, -6.616, 0.0),
    (-9.459, -6.616, 0.0),
    (-10.459, -4.884, 0.0),
)
"""genhexkins' default platform joints a_0 .. a_5 in platform coordinates."""

GRAVITY = (0.0, 0.0, -9.81)
"""m/s^2: Z up, as LinuxCNC's machines are; genhexkins itself has no gravity."""

STROKE_FRACTION = 0.25
"""A stroke end the INI does not give is the strut lengths at home times 1 -+ this."""

JOINT_HOME_TOLERANCE = 1e-4
"""Relative difference between `[JOINT_N] HOME` and the strut length at `[TRAJ] HOME` above
which a note says they disagree (LinuxCNC's sample config writes 6 digits)."""

_LINEAR_UNITS = {"mm": "mm", "metric": "mm", "in": "in", "inch": "in", "imperial": "in"}
"""`[TRAJ] LINEAR_UNITS` names, as LinuxCNC's `IniFile::mapLinearUnits` (caseless)."""
_UNIT_WORDS = {"in": "inches", "mm": "millimetres"}
_ANGULAR_DEGREES = ("deg", "degree")

_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
# halcmd's INI reference: [SECTION]VAR or [SECTION](VAR); an empty section means any.
_INI_REFERENCE = re.compile(r"\[([^\]]*)\](?:\(([^)]*)\)|([0-9A-Za-z._-]+))")

# Input pins of genhexkins (genhexKinematicsSetup in genhexkins.c) that the geometry does not
# depend on: the forward-kinematics iteration's controls and the GUI's pose.
_IGNORED_PINS = frozenset(
    {"convergence-criterion", "limit-iterations", "max-error", "x", "y", "z", "a", "b", "c"}
)
_OFFSET_PINS = ("spindle-offset", "tool-offset")
_OUTPUT_PINS = frozenset({"last-iterations", "max-iterations", "fwd-kins-fail"})
_POINT_KINDS = ("base", "platform")
_AXIS_KINDS = ("base-n", "platform-n")  # joint axes, used only with screw-lead
_AXES = "xyz"
_LINK_COMMANDS = frozenset({"net", "linkps", "linksp", "linkpp"})


class LinuxCNCError(ValueError):
    """A HAL or INI file that cannot be imported. The message starts with `file:line:` (or
    `file:` when no line is to blame) and names the pin or INI key; `file`, `line` (1-based,
    or None) and `item` (the pin, or `[SECTION] KEY`) say the same as attributes."""

    def __init__(self, file: str, line: int | None, item: str, message: str) -> None:
        self.file = file
        self.line = line
        self.item = item
        where = file if line is None else f"{file}:{line}"
        super().__init__(f"{where}: {item}: {message}")


@dataclass(frozen=True)
class LinuxCNCImport:
    """The result of an import: `machine`, a machine-file dict in the INI's unit (its
    `units` key), and `notes`, every assumption and default used, one sentence each."""

    machine: dict[str, Any]
    notes: tuple[str, ...]
    sources: tuple[str, ...]

    def to_toml_str(self) -> str:
        """The machine file as TOML, its first lines comments naming the sources and giving
        the notes. Raises `hexapod.MachineFileError` when the machine does not load."""
        text = Machine.from_dict(self.machine).to_toml_str()
        lines = [f"# Imported from LinuxCNC (genhexkins) by hexapod {__version__}:"]
        lines.append(f"#   {', '.join(self.sources)}")
        for note in self.notes:
            lines.append(
                textwrap.fill(note, width=99, initial_indent="# - ", subsequent_indent="#   ")
            )
        return "\n".join(lines) + "\n\n" + text


def import_linuxcnc(
    hal_path: str | os.PathLike[str],
    ini_path: str | os.PathLike[str] | None = None,
    *,
    name: str | None = None,
) -> LinuxCNCImport:
    """`read_linuxcnc` of the files at `hal_path` and `ini_path` (UTF-8 text); error messages
    name the files as given. `OSError` when a file cannot be read, `UnicodeDecodeError` (a
    ValueError) when it is not UTF-8 text."""
    hal_text = Path(hal_path).read_text(encoding="utf-8")
    ini_text = None if ini_path is None else Path(ini_path).read_text(encoding="utf-8")
    return read_linuxcnc(
        hal_text,
        ini_text,
        name=name,
        hal_file=os.fspath(hal_path),
        ini_file="hexapod.ini" if ini_path is None else os.fspath(ini_path),
    )


def read_linuxcnc(
    hal_text: str,
    ini_text: str | None = None,
    *,
    name: str | None = None,
    hal_file: str = "kinematics.hal",
    ini_file: str = "hexapod.ini",
) -> LinuxCNCImport:
    """The machine described by a genhexkins HAL text and, optionally, the machine's INI
    text (see the module's docstring for what is read). `name` defaults to the INI's
    `[EMC] MACHINE`, else "genhexkins"; `hal_file` and `ini_file` are the names the error
    messages and the notes use. Raises `LinuxCNCError`. The machine is not validated here:
    `hexapod.Machine.from_dict(result.machine)` does that."""
    notes: list[str] = []
    ini = None if ini_text is None else _Ini(ini_text, ini_file)
    base, platform = _read_hal(hal_text, hal_file, ini, notes)

    if ini is None:
        settings = _IniSettings(units="in")
        notes.append(
            "No INI: lengths taken in inches, the unit of genhexkins' defaults and of "
            "LinuxCNC's sample hexapod config (LINEAR_UNITS = inch)."
        )
    else:
        settings = _read_ini(ini)
        notes.append(
            f"Lengths in {_UNIT_WORDS[settings.units]}: [TRAJ] LINEAR_UNITS = "
            f"{settings.units_word}."
        )
    units = settings.units

    if settings.home is None:
        home = _reference_home(base, platform)
        where = "no INI" if ini is None else "no [TRAJ] HOME in the INI"
        notes.append(
            f"Home ({where}): the platform level, its joints' centroid above the base joints' "
            f"centroid at the base's radius, X Y Z = {_fmt(home[:3])} {units}."
        )
    else:
        home = settings.home
        notes.append(
            f"Home from [TRAJ] HOME = {_fmt(home[:3])} {units}, A B C = {_fmt(home[3:])} deg "
            "(written in radians)."
        )

    lengths = _strut_lengths(base, platform, home)
    if float(np.min(lengths)) <= 0.0:
        strut = int(np.argmin(lengths))
        raise LinuxCNCError(
            ini_file if settings.home is not None else hal_file,
            None,
            "home",
            f"strut {strut} has length 0 at the home pose {_fmt(home)}",
        )
    stroke = _stroke(settings, lengths, ini_file, units, notes)
    _check_joint_homes(settings, lengths, units, notes)

    notes.append(
        'Angles: orientation "xyz", genhexkins\' A B C (R = Rz(C) Ry(B) Rx(A)), in radians.'
    )
    notes.append("Joints: genhexkins has no joint types; every strut taken SS (spherical).")
    notes.append("Gravity: genhexkins has none; Z up taken, [0, 0, -9.81] m/s^2.")

    machine: dict[str, Any] = {
        "name": name if name is not None else settings.name or "genhexkins",
        "units": units,
        "orientation": "xyz",
        "gravity": list(GRAVITY),
        "home": [*map(float, home[:3]), *(math.radians(float(v)) for v in home[3:])],
        "platform": {"points": [list(map(float, p)) for p in platform]},
        "base": {"points": [list(map(float, p)) for p in base]},
        "struts": {"joints": "SS", "length_min": stroke[0], "length_max": stroke[1]},
    }
    sources = (hal_file,) if ini is None else (hal_file, ini_file)
    return LinuxCNCImport(machine, tuple(notes), sources)


# --- HAL ------------------------------------------------------------------------------------


def _logical_lines(text: str, rstrip: bool = False) -> Iterator[tuple[int, str]]:
    """(first line number, line) with backslash continuations joined: the backslash last on
    the line for halcmd, last but for trailing blanks (`rstrip`) for LinuxCNC's INI reader."""
    pending: list[str] = []
    start = 0
    for number, line in enumerate(text.splitlines(), start=1):
        if not pending:
            start = number
        if rstrip:
            line = line.rstrip()
        if line.endswith("\\"):
            pending.append(line[:-1])
            continue
        pending.append(line)
        yield start, "".join(pending)
        pending = []
    if pending:
        yield start, "".join(pending)


def _strip_hal_comment(line: str) -> str | None:
    """`line` up to a `#` outside quotes (halcmd's strip_comments), or None when a quote
    is left open."""
    quote = ""
    for i, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = ""
        elif ch in "'\"":
            quote = ch
        elif ch == "#":
            return line[:i]
    return None if quote else line


def _read_hal(
    text: str, file: str, ini: _Ini | None, notes: list[str]
) -> tuple[np.ndarray, np.ndarray]:
    """The base and platform joints of a genhexkins HAL text, each (6, 3), defaults filled."""
    points: dict[tuple[str, int, str], tuple[float, int]] = {}
    scalars: dict[str, tuple[float, int]] = {}
    seen: dict[str, int] = {}
    for number, raw in _logical_lines(text):
        line = _strip_hal_comment(raw)
        if line is None:
            raise LinuxCNCError(file, number, raw.strip(), "unterminated quoted string")
        try:
            tokens = shlex.split(line, posix=True)
        except ValueError as e:
            raise LinuxCNCError(file, number, line.strip(), str(e)) from None
        if not tokens:
            continue
        if tokens[0] in _LINK_COMMANDS:
            _check_link(tokens, file, number, notes)
            continue
        if tokens[0] == "source" and len(tokens) > 1:
            notes.append(f"{file}:{number}: `source {tokens[1]}` not followed.")
            continue
        if tokens[0] == "setp" and len(tokens) >= 2:
            pin, values = tokens[1], tokens[2:]
        elif len(tokens) >= 2 and tokens[1] == "=":
            pin, values = tokens[0], tokens[2:]
        else:
            continue
        if not pin.startswith("genhexkins."):
            continue
        if len(values) != 1:
            raise LinuxCNCError(
                file, number, pin, f"needs exactly one value, got {len(values)}: {line.strip()!r}"
            )
        kind = _classify(pin, file, number)
        value = _hal_value(values[0], pin, file, number, ini)
        if pin in seen:
            raise LinuxCNCError(file, number, pin, f"set again (first set on line {seen[pin]})")
        seen[pin] = number
        if kind is None:
            continue
        if isinstance(kind, str):
            scalars[kind] = (value, number)
        else:
            points[kind] = (value, number)

    missing: list[str] = []
    result = []
    for kind_name, defaults in zip(
        _POINT_KINDS, (GENHEXKINS_BASE, GENHEXKINS_PLATFORM), strict=True
    ):
        rows = np.array(defaults, dtype=float)
        for i in range(6):
            given = [
                (axis, points[(kind_name, i, axis)])
                for axis in _AXES
                if (kind_name, i, axis) in points
            ]
            if not given:
                missing.append(f"{kind_name}.{i}")
                continue
            if len(given) < 3:
                axis0, (_, line0) = given[0]
                unset = [a for a in _AXES if a not in dict(given)]
                raise LinuxCNCError(
                    file,
                    line0,
                    f"genhexkins.{kind_name}.{i}.{unset[0]}",
                    f"not set, while genhexkins.{kind_name}.{i}.{axis0} is (line {line0}): "
                    "set all three coordinates of a joint, or none of them for genhexkins' "
                    "default",
                )
            for axis, (value, _) in given:
                rows[i, _AXES.index(axis)] = value
        result.append(rows)
    if missing:
        which = "all twelve joints" if len(missing) == 12 else ", ".join(missing)
        notes.append(f"genhexkins' defaults (genhexkins.h) for {which}: not set in {file}.")
    base, platform = result

    offset = 0.0
    for pin in _OFFSET_PINS:
        if pin in scalars:
            value, number = scalars[pin]
            offset += value
            if value != 0.0:
                notes.append(
                    f"genhexkins.{pin} = {value:g} ({file}:{number}) added to every joint's z, "
                    "as genhexkins does."
                )
    base[:, 2] += offset
    platform[:, 2] += offset
    if "screw-lead" in scalars and scalars["screw-lead"][0] != 0.0:
        value, number = scalars["screw-lead"]
        notes.append(
            f"genhexkins.screw-lead = {value:g} ({file}:{number}) not modelled: genhexkins then "
            "corrects its joint values for the joints' turn, hexapod's strut lengths are the "
            "distances between the joint centres."
        )
    return base, platform


def _classify(pin: str, file: str, line: int) -> tuple[str, int, str] | str | None:
    """A genhexkins input pin as (kind, index, axis) for a joint coordinate, its name for an
    offset or the screw lead, None for one the geometry does not use; LinuxCNCError for a pin
    genhexkins does not have or one it writes."""
    parts = pin.split(".")[1:]
    if len(parts) == 1:
        (rest,) = parts
        if rest in _OFFSET_PINS or rest == "screw-lead":
            return rest
        if rest in _IGNORED_PINS:
            return None
        if rest in _OUTPUT_PINS:
            raise LinuxCNCError(file, line, pin, "an output pin of genhexkins: it cannot be set")
    elif len(parts) == 3 and parts[0] in (*_POINT_KINDS, *_AXIS_KINDS):
        kind, index, axis = parts
        if not re.fullmatch(r"0|[1-9]\d*", index):
            raise LinuxCNCError(file, line, pin, f"joint index {index!r} is not a number 0..5")
        if int(index) > 5:
            raise LinuxCNCError(file, line, pin, f"joint index {index} is outside 0..5")
        if axis not in _AXES:
            raise LinuxCNCError(file, line, pin, f"coordinate {axis!r} is not x, y or z")
        if kind in _POINT_KINDS:
            return kind, int(index), axis
        return None
    elif len(parts) == 2 and parts[0] == "correction":
        raise LinuxCNCError(file, line, pin, "an output pin of genhexkins: it cannot be set")
    elif len(parts) == 2 and parts[0] in (*_POINT_KINDS, *_AXIS_KINDS):
        raise LinuxCNCError(
            file, line, pin, f"no such pin: genhexkins.{parts[0]}.N.x, .y or .z (N = 0..5)"
        )
    raise LinuxCNCError(file, line, pin, "genhexkins has no such pin")


def _hal_value(text: str, pin: str, file: str, line: int, ini: _Ini | None) -> float:
    """A pin's value: a finite decimal number, after halcmd's INI substitution."""
    if "$" in text:
        raise LinuxCNCError(
            file, line, pin, f"{text!r}: environment variables are not read, write the number"
        )
    if _INI_REFERENCE.search(text):
        if ini is None:
            raise LinuxCNCError(
                file, line, pin, f"{text!r} is an INI variable: give the INI file too"
            )

        def lookup(match: re.Match[str]) -> str:
            section, key = match.group(1), match.group(2) or match.group(3)
            found = ini.get(section, key) if section else ini.get_any(key)
            if found is None:
                raise LinuxCNCError(
                    file, line, pin, f"INI variable [{section}]{key} is not in {ini.file}"
                )
            return found[0]

        text = _INI_REFERENCE.sub(lookup, text)
    value = _number(text)
    if value is None:
        raise LinuxCNCError(file, line, pin, f"not a finite decimal number: {text!r}")
    return value


def _check_link(tokens: list[str], file: str, line: int, notes: list[str]) -> None:
    """A joint coordinate connected to a signal has no value in the file; an offset
    connected to one (the sample config connects tool-offset to motion) is taken as 0."""
    for token in tokens[1:]:
        if not token.startswith("genhexkins."):
            continue
        parts = token.split(".")[1:]
        if len(parts) == 3 and parts[0] in _POINT_KINDS:
            raise LinuxCNCError(
                file, line, token, "connected to a signal: its value is not in the file"
            )
        if len(parts) == 1 and parts[0] in (*_OFFSET_PINS, "screw-lead"):
            notes.append(
                f"genhexkins.{parts[0]} is connected to a signal ({file}:{line}): taken as 0."
            )


def _number(text: str) -> float | None:
    """A finite decimal number (what strtod reads, without hex, inf, nan or Python's `_`)."""
    text = text.strip()
    if not _NUMBER.fullmatch(text):
        return None
    value = float(text)
    return value if math.isfinite(value) else None


# --- INI ------------------------------------------------------------------------------------


class _Ini:
    """A LinuxCNC INI text (src/emc/ini/inifile.cc): `[SECTION]` headers, `KEY = VALUE`,
    comments on their own lines (`#`, `;`; none inline), backslash continuations, repeated
    sections merged, the first of repeated keys found."""

    def __init__(self, text: str, file: str) -> None:
        self.file = file
        self.sections: dict[str, dict[str, tuple[str, int]]] = {}
        section: dict[str, tuple[str, int]] | None = None
        for number, line in _logical_lines(text, rstrip=True):
            stripped = line.strip()
            if not stripped:
                continue
            if stripped.upper().startswith("#INCLUDE"):
                raise LinuxCNCError(file, number, "#INCLUDE", "not followed: expand it first")
            if stripped[0] in "#;":
                continue
            if stripped[0] == "[":
                end = stripped.find("]")
                name = stripped[1:end].strip() if end > 0 else ""
                if not name:
                    raise LinuxCNCError(file, number, stripped, "not a section header")
                section = self.sections.setdefault(name, {})
                continue
            key, eq, value = stripped.partition("=")
            key = key.strip()
            if not eq or not key:
                raise LinuxCNCError(file, number, stripped, "expected KEY = VALUE")
            if section is None:
                raise LinuxCNCError(file, number, key, "before any [SECTION]")
            section.setdefault(key, (value.strip(), number))

    def get(self, section: str, key: str) -> tuple[str, int] | None:
        return self.sections.get(section, {}).get(key)

    def get_any(self, key: str) -> tuple[str, int] | None:
        for entries in self.sections.values():
            if key in entries:
                return entries[key]
        return None

    def number(self, section: str, key: str) -> float | None:
        found = self.get(section, key)
        if found is None:
            return None
        value = _number(found[0])
        if value is None:
            raise LinuxCNCError(
                self.file, found[1], f"[{section}] {key}", f"not a number: {found[0]!r}"
            )
        return value


@dataclass(frozen=True)
class _IniSettings:
    """What the import takes from the INI (or, without one, its defaults)."""

    units: str  # the machine file's units, "in" or "mm"
    units_word: str = ""  # [TRAJ] LINEAR_UNITS as written
    mins: tuple[tuple[int, float], ...] = ()  # (joint, MIN_LIMIT) of the joints giving one
    maxs: tuple[tuple[int, float], ...] = ()  # (joint, MAX_LIMIT)
    joint_homes: tuple[tuple[int, float], ...] = ()  # (joint, HOME): strut lengths
    home: np.ndarray | None = None  # [TRAJ] HOME's X Y Z A B C as written (degrees)
    name: str | None = None  # [EMC] MACHINE


def _read_ini(ini: _Ini) -> _IniSettings:
    file = ini.file
    found = ini.get("TRAJ", "LINEAR_UNITS")
    if found is None:
        raise LinuxCNCError(
            file, None, "[TRAJ] LINEAR_UNITS", "missing (LinuxCNC needs it: inch or mm)"
        )
    word, line = found
    units = _LINEAR_UNITS.get(word.lower())
    if units is None:
        # Older LinuxCNC also read a number: machine units per mm.
        per_mm = _number(word)
        if per_mm is not None and abs(per_mm - 1.0) <= 1e-6:
            units = "mm"
        elif per_mm is not None and abs(per_mm * 25.4 - 1.0) <= 1e-3:
            units = "in"
        else:
            raise LinuxCNCError(
                file,
                line,
                "[TRAJ] LINEAR_UNITS",
                f"{word!r}: expected inch, in, imperial, mm or metric",
            )

    angular = ini.get("TRAJ", "ANGULAR_UNITS")
    if angular is not None and angular[0].lower() not in _ANGULAR_DEGREES:
        raise LinuxCNCError(
            file,
            angular[1],
            "[TRAJ] ANGULAR_UNITS",
            f"{angular[0]!r}: genhexkins reads A, B, C in degrees, only degree is supported",
        )
    kinematics = ini.get("KINS", "KINEMATICS")
    if kinematics is not None and kinematics[0].split()[:1] != ["genhexkins"]:
        raise LinuxCNCError(
            file, kinematics[1], "[KINS] KINEMATICS", f"{kinematics[0]!r}, not genhexkins"
        )
    joints = ini.get("KINS", "JOINTS")
    if joints is not None and _number(joints[0]) != 6:
        raise LinuxCNCError(file, joints[1], "[KINS] JOINTS", f"{joints[0]!r}, not 6")

    home = None
    found = ini.get("TRAJ", "HOME")
    if found is not None:
        values = []
        for token in found[0].split()[:6]:
            value = _number(token)
            if value is None:
                raise LinuxCNCError(file, found[1], "[TRAJ] HOME", f"not a number: {token!r}")
            values.append(value)
        home = np.array(values + [0.0] * (6 - len(values)))  # LinuxCNC: missing ones are 0

    def per_joint(key: str) -> tuple[tuple[int, float], ...]:
        values = ((i, ini.number(f"JOINT_{i}", key)) for i in range(6))
        return tuple((i, v) for i, v in values if v is not None)

    machine = ini.get("EMC", "MACHINE")
    return _IniSettings(
        units=units,
        units_word=word,
        mins=per_joint("MIN_LIMIT"),
        maxs=per_joint("MAX_LIMIT"),
        joint_homes=per_joint("HOME"),
        home=home,
        name=None if machine is None else machine[0],
    )


# --- geometry -------------------------------------------------------------------------------


def _rotation_deg(a: float, b: float, c: float) -> np.ndarray:
    """genhexkins' R = Rz(C) Ry(B) Rx(A), angles in degrees (pmRpyMatConvert)."""
    a, b, c = (math.radians(v) for v in (a, b, c))
    ca, sa, cb, sb, cc, sc = (
        math.cos(a),
        math.sin(a),
        math.cos(b),
        math.sin(b),
        math.cos(c),
        math.sin(c),
    )
    rx = np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])
    ry = np.array([[cb, 0.0, sb], [0.0, 1.0, 0.0], [-sb, 0.0, cb]])
    rz = np.array([[cc, -sc, 0.0], [sc, cc, 0.0], [0.0, 0.0, 1.0]])
    rotation: np.ndarray = rz @ ry @ rx
    return rotation


def _strut_lengths(base: np.ndarray, platform: np.ndarray, home: np.ndarray) -> np.ndarray:
    """genhexkins' inverse kinematics: |R a_i + x - b_i|, in machine units."""
    r = _rotation_deg(*home[3:])
    lengths: np.ndarray = np.linalg.norm(platform @ r.T + home[:3] - base, axis=1)
    return lengths


def _reference_home(base: np.ndarray, platform: np.ndarray) -> np.ndarray:
    """The platform level, its joints' centroid above the base joints' centroid at the base's
    radius (X Y Z, then A B C = 0 degrees)."""
    centre = base.mean(axis=0)
    radius = float(np.max(np.linalg.norm(base - centre, axis=1)))
    position = centre - platform.mean(axis=0) + np.array([0.0, 0.0, radius])
    return np.concatenate([position, np.zeros(3)])


def _stroke(
    settings: _IniSettings, lengths: np.ndarray, file: str, units: str, notes: list[str]
) -> tuple[float, float]:
    """(length_min, length_max): the INI's tightest common joint limits, else derived."""
    derived_lo = (1.0 - STROKE_FRACTION) * float(np.min(lengths))
    derived_hi = (1.0 + STROKE_FRACTION) * float(np.max(lengths))
    pct_lo, pct_hi = f"{1.0 - STROKE_FRACTION:.0%}", f"{1.0 + STROKE_FRACTION:.0%}"
    if settings.mins and max(v for _, v in settings.mins) > 0.0:
        joint, lo = max(settings.mins, key=lambda jv: jv[1])
        notes.append(
            f"length_min = {lo:g} {units}: the largest [JOINT_N] MIN_LIMIT (JOINT_{joint})."
        )
    else:
        lo = derived_lo
        why = (
            "no [JOINT_N] MIN_LIMIT"
            if not settings.mins
            else f"[JOINT_N] MIN_LIMIT {max(v for _, v in settings.mins):g} is not a strut length"
        )
        notes.append(
            f"length_min = {lo:.6g} {units} ({why}): {pct_lo} of the shortest strut at home."
        )
    if settings.maxs:
        joint, hi = min(settings.maxs, key=lambda jv: jv[1])
        notes.append(
            f"length_max = {hi:g} {units}: the smallest [JOINT_N] MAX_LIMIT (JOINT_{joint})."
        )
    else:
        hi = derived_hi
        notes.append(
            f"length_max = {hi:.6g} {units} (no [JOINT_N] MAX_LIMIT): {pct_hi} of the longest "
            "strut at home."
        )
    if not lo < hi:
        raise LinuxCNCError(
            file,
            None,
            "[JOINT_N] MIN_LIMIT, MAX_LIMIT",
            f"no common stroke: length_min {lo:g} >= length_max {hi:g} {units}",
        )
    outside = [i for i, l in enumerate(lengths) if not lo <= l <= hi]
    if outside:
        i = outside[0]
        item = "[TRAJ] HOME" if settings.home is not None else "home (no [TRAJ] HOME)"
        raise LinuxCNCError(
            file,
            None,
            item,
            f"strut {i} (JOINT_{i}) is {lengths[i]:.6g} {units} long at home, outside the "
            f"stroke [{lo:g}, {hi:g}] {units} of [JOINT_N] MIN_LIMIT, MAX_LIMIT",
        )
    return float(lo), float(hi)


def _check_joint_homes(
    settings: _IniSettings, lengths: np.ndarray, units: str, notes: list[str]
) -> None:
    """[JOINT_N] HOME is the strut length LinuxCNC homes to: it should be the length at the
    home pose (LinuxCNC's sample README asks for the two to match)."""
    off = [
        f"JOINT_{i} HOME {h:g} vs {lengths[i]:.6g}"
        for i, h in settings.joint_homes
        if abs(h - lengths[i]) > JOINT_HOME_TOLERANCE * max(abs(h), 1.0)
    ]
    if off:
        notes.append(
            f"[JOINT_N] HOME differs from the strut length at home ({units}): "
            + "; ".join(off)
            + "."
        )
    elif settings.joint_homes:
        notes.append(
            f"[JOINT_N] HOME agrees with the strut lengths at home to {JOINT_HOME_TOLERANCE:g} "
            "(relative)."
        )


def _fmt(values: Any) -> str:
    return " ".join(f"{float(v):g}" for v in values)
