"""Fuzzing the machine-file loader: generated and mutated dicts and TOML texts (wrong types,
missing and extra keys, NaN, huge and negative numbers, degenerate geometry) give a clean
`MachineFileError` naming the field, or a machine that works — never another exception, a
hang, or a machine whose results are silently NaN."""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import hexapod
from profiles import examples

# Machines whose numbers are implausible but valid (a 1e20 m point, say) load with a
# MachineWarning; the fuzzing is about errors, and tests/test_units.py about the warnings.
pytestmark = pytest.mark.filterwarnings("ignore::hexapod.MachineWarning")

BASES = {
    "ingersoll": hexapod.Machine.ingersoll().to_dict(),
    "ingersoll-US": hexapod.Machine.ingersoll("US").to_dict(),
    "desk": hexapod.Machine.from_toml("crates/hexa-core/machines/desk.toml").to_dict(),
}


def _leaves(tree: Any, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """The paths of every value (tables, lists and numbers alike)."""
    out: list[tuple[Any, ...]] = [path] if path else []
    if isinstance(tree, dict):
        for k, v in tree.items():
            out += _leaves(v, (*path, k))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            out += _leaves(v, (*path, i))
    return out


def _dotted(path: tuple[Any, ...]) -> str:
    text = ""
    for p in path:
        text += f"[{p}]" if isinstance(p, int) else (f".{p}" if text else p)
    return text


def _set(tree: Any, path: tuple[Any, ...], value: Any) -> None:
    for p in path[:-1]:
        tree = tree[p]
    tree[path[-1]] = value


def _delete(tree: Any, path: tuple[Any, ...]) -> None:
    for p in path[:-1]:
        tree = tree[p]
    del tree[path[-1]]


def _exercise(m: hexapod.Machine) -> None:
    """A machine that loaded must compute: finite numbers or a documented HexapodError."""
    home = np.asarray(m.home, dtype=np.float64)
    assert np.all(np.isfinite(home))
    z = np.zeros(6)
    checks: list[Any] = [
        lambda: m.ik(home, check_limits=False),
        lambda: m.jacobian_inv(home),
        lambda: m.fk(m.ik(home, check_limits=False), check_limits=False).q,
    ]
    if m.has_mass_properties:
        checks += [
            lambda: m.inverse_dynamics(home, z, z),
            lambda: m.mass_matrix(home),
            lambda: m.forward_dynamics(home, z, z),
        ]
        if m.friction is not None:
            checks.append(lambda: m.inverse_dynamics(home, z + 0.1, z, friction=True))
        if m.actuator is not None:
            checks.append(lambda: m.state_derivative(np.concatenate([home, z, z]), z))
    for check in checks:
        try:
            out = np.asarray(check(), dtype=np.float64)
        except hexapod.HexapodError:
            continue
        assert np.all(np.isfinite(out)), out


def _check_error(e: hexapod.MachineFileError) -> hexapod.MachineFileError:
    assert isinstance(e.field, str) and e.field, e
    assert e.field in str(e)
    return e


def _load(d: Any) -> hexapod.Machine | hexapod.MachineFileError:
    try:
        m = hexapod.Machine.from_dict(d)
    except hexapod.MachineFileError as e:
        return _check_error(e)
    _exercise(m)
    return m


BAD_VALUES: list[Any] = [
    math.nan,
    math.inf,
    -math.inf,
    -1.0,
    0.0,
    1e300,
    -1e300,
    10**30,
    "text",
    None,
    [],
    {},
    True,
    [1.0, 2.0],
    [[1.0, 2.0, 3.0]] * 7,
]


@pytest.mark.parametrize("base", sorted(BASES))
def test_every_field_replaced_by_every_bad_value(base: str) -> None:
    """Each value of the machine, replaced by each bad value: the error names that field
    (or, for a value the schema accepts, the machine works)."""
    d0 = BASES[base]
    refused = 0
    for path in _leaves(d0):
        for value in BAD_VALUES:
            d = copy.deepcopy(d0)
            _set(d, path, value)
            got = _load(d)
            if isinstance(got, hexapod.MachineFileError):
                refused += 1
                mutated, named = _dotted(path), got.field
                # The named field is the mutated one, a part of it, or the table or list
                # that holds it (a list that became too short, a table that became a number);
                # the derived checks name the field they check (mass properties as a group,
                # the design's geometry, the stroke against the home).
                related = (
                    named.startswith(mutated)
                    or mutated.startswith(named)
                    or named in ("platform.points", "struts.length_max", "home", "<dict>")
                    or named.startswith(("struts.part", "platform.", "struts.u_axes", "home["))
                )
                assert related, (mutated, value, named, str(got))
    assert refused > 100


@pytest.mark.parametrize("base", sorted(BASES))
def test_missing_and_extra_keys_are_named(base: str) -> None:
    d0 = BASES[base]
    for path in _leaves(d0):
        if isinstance(path[-1], int):
            continue
        d = copy.deepcopy(d0)
        _delete(d, path)
        got = _load(d)
        if isinstance(got, hexapod.MachineFileError):
            assert path[-1] in got.field or got.field.split(".")[0] == path[0], (path, got)
    for table in [(), *(p for p in _leaves(d0) if isinstance(p[-1], str))]:
        d = copy.deepcopy(d0)
        holder: Any = d
        for p in table:
            holder = holder[p]
        if not isinstance(holder, dict):
            continue
        holder["bogus_key"] = 1.0
        got = _load(d)
        assert isinstance(got, hexapod.MachineFileError), table
        assert "bogus_key" in got.field, (table, got.field)


@pytest.mark.parametrize(
    ("geometry", "field"),
    [
        ("collinear platform", "platform.points"),
        ("similar aligned hexagons", "platform.points"),
        ("one point for all", "platform.points[1]"),
    ],
)
def test_degenerate_geometry_is_refused_by_name(geometry: str, field: str) -> None:
    d = copy.deepcopy(BASES["desk"])
    p = np.array(d["platform"]["points"])
    b = np.array(d["base"]["points"])
    if geometry == "collinear platform":
        p = np.column_stack([np.linspace(-0.1, 0.1, 6), np.zeros(6), np.zeros(6)])
    elif geometry == "similar aligned hexagons":
        p = 0.6 * b
    else:
        p[:] = p[0]
    d["platform"]["points"], d["base"]["points"] = p.tolist(), b.tolist()
    with pytest.raises(hexapod.MachineFileError) as e:
        hexapod.Machine.from_dict(d)
    assert e.value.field == field, str(e.value)
    if geometry == "similar aligned hexagons":
        assert "architecturally singular" in str(e.value)


@pytest.mark.parametrize(("where", "i", "j"), [("platform", 1, 0), ("base", 4, 3), ("base", 2, 1)])
def test_two_struts_on_one_joint_load_and_work(where: str, i: int, j: int) -> None:
    """Issue 14, item 13: coincident joints (as in 6-3 designs) were refused ("coincides
    with"); they load wherever the architecture check passes, and compute."""
    d = copy.deepcopy(BASES["desk"])
    pts = d[where]["points"]
    pts[i] = list(pts[j])
    m = hexapod.Machine.from_dict(d)
    np.testing.assert_array_equal(getattr(m, f"{where}_points")[i], pts[j])
    _exercise(m)
    q = np.asarray(m.home) + np.array([0.003, -0.002, 0.001, 0.01, -0.02, 0.015])
    r = m.fk(m.ik(q))
    assert r.converged and r.branch_ok and np.max(np.abs(r.q - q)) < 1e-10


_numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**20), max_value=10**20),
    st.sampled_from([0.0, -0.0, 1e-300, 5e-324, 1e308]),
)
_values = st.one_of(
    _numbers,
    st.text(max_size=5),
    st.none(),
    st.booleans(),
    st.lists(_numbers, max_size=7),
    st.lists(st.lists(_numbers, min_size=3, max_size=3), max_size=7),
)


@settings(
    max_examples=examples(300),
    # (Replaces the profile's list, which holds too_slow.)
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(
    base=st.sampled_from(sorted(BASES)),
    edits=st.lists(st.tuples(st.integers(min_value=0), _values), min_size=1, max_size=4),
)
def test_random_edits_of_valid_machines(base: str, edits: list[tuple[int, Any]]) -> None:
    d = copy.deepcopy(BASES[base])
    for index, value in edits:
        paths = _leaves(d)
        if not paths:
            break
        path = paths[index % len(paths)]
        try:
            _set(d, path, value)
        except (KeyError, IndexError, TypeError):
            continue  # an earlier edit removed the place
    _load(d)


@settings(max_examples=examples(300))
@given(
    base=st.sampled_from(sorted(BASES)),
    cuts=st.lists(
        st.tuples(st.integers(min_value=0), st.integers(0, 4), st.text(max_size=3)),
        min_size=1,
        max_size=4,
    ),
)
def test_mutated_toml_text(base: str, cuts: list[tuple[int, int, str]]) -> None:
    """Characters deleted and inserted at random places of a valid file: a MachineFileError
    (a TOML parse error names `<toml>`) or a machine that works."""
    text = hexapod.Machine.from_dict(BASES[base]).to_toml_str()
    for at, drop, insert in cuts:
        k = at % (len(text) + 1)
        text = text[:k] + insert + text[k + drop :]
    try:
        m = hexapod.Machine.from_toml_str(text)
    except hexapod.MachineFileError as e:
        _check_error(e)
        return
    _exercise(m)


@st.composite
def _machines(draw: st.DrawFn) -> dict[str, Any]:
    """Random 6-6 machines: paired points on two circles, jittered in and out of their
    planes, Z up, random mass properties, joint codes and friction."""
    d = copy.deepcopy(BASES["desk"])
    rb = draw(st.floats(0.15, 0.4))
    rp = draw(st.floats(0.05, 0.9)) * rb
    half_b, half_p = draw(st.floats(0.05, 0.45)), draw(st.floats(0.05, 0.45))
    jitter = st.floats(-0.02, 0.02)
    base, plat = [], []
    for k in range(3):
        for s in (-1, 1):
            a = 2 * math.pi * k / 3 + s * half_b
            base.append(
                [rb * math.cos(a) + draw(jitter), rb * math.sin(a) + draw(jitter), draw(jitter)]
            )
            c = 2 * math.pi * k / 3 + math.pi / 3 - s * half_p
            plat.append(
                [rp * math.cos(c) + draw(jitter), rp * math.sin(c) + draw(jitter), draw(jitter)]
            )
    plat = plat[1:] + plat[:1]  # each base pair to the neighbouring platform pair
    d["base"]["points"], d["platform"]["points"] = base, plat
    d["struts"]["length_min"] = 0.05
    d["struts"]["length_max"] = 2.0
    d["struts"]["joints"] = draw(st.sampled_from(["SS", "US", "SU"]))
    if d["struts"]["joints"] != "SS":
        d["struts"]["u_axes"] = [
            [-math.sin(math.atan2(b[1], b[0])), math.cos(math.atan2(b[1], b[0])), 0.0]
            for b in (base if d["struts"]["joints"] == "US" else plat)
        ]
    d["platform"]["mass"] = draw(st.floats(0.5, 50.0))
    d["friction"] = {
        "coefficient": draw(st.floats(0.0, 0.4)),
        "ball_radius": draw(st.floats(0.005, 0.05)),
        # The friction FD∘ID round trip is as good as the fixed point's tolerance.
        "tolerance": 1e-13,
        "max_iterations": 1000,
    }
    return d


@settings(max_examples=examples(60))
@given(d=_machines(), seed=st.integers(0, 2**31))
def test_random_machines_keep_their_identities(d: dict[str, Any], seed: int) -> None:
    """fk∘ik, FD∘ID (with friction too), friction dissipation and power balance hold on
    random machines and states, or a documented HexapodError is raised; never a silent
    wrong number."""
    got = _load(d)
    if isinstance(got, hexapod.MachineFileError):
        return
    m = got
    rng = np.random.default_rng(seed)
    q = np.asarray(m.home) + rng.uniform(-1, 1, 6) * [0.01, 0.01, 0.01, 0.05, 0.05, 0.05]
    qd = rng.uniform(-1, 1, 6) * 0.1
    qdd = rng.uniform(-1, 1, 6) * 0.5
    try:
        l = m.ik(q)
        r = m.fk(l, guess=m.home)
        if r.converged:
            assert np.max(np.abs(m.ik(r.q, check_limits=False) - l)) < 1e-9
        f = m.inverse_dynamics(q, qd, qdd)
        # FD(ID) is as good as the solves with J1^-1 and M are: near a configuration
        # singularity (a random machine with a tiny platform on near-vertical struts needs
        # forces of 1e8 N to accelerate it by 0.5) the rounding grows with cond(J1^-1).
        cond = float(m.singularity(q).cond_j1inv) * float(np.linalg.cond(m.mass_matrix(q)))
        atol = (1e-8 + 1e-15 * cond) * (1 + np.abs(qdd).max())
        assert np.max(np.abs(m.forward_dynamics(q, qd, f) - qdd)) < atol
        # Power balance: F . ldot = d/dt (T + V) along q(t) = q + qd t + qdd t^2 / 2.
        h = 1e-5

        def e(t: float) -> float:
            kin, pot = m.energy(q + qd * t + qdd * t * t / 2, qd + qdd * t)
            return kin + pot

        ldot = m.jacobian_inv(q) @ qd
        rate = (e(h) - e(-h)) / (2 * h)
        assert abs(f @ ldot - rate) < 1e-5 * (np.abs(f) @ np.abs(ldot) + 1e-3), (f @ ldot, rate)
        dfr = m.inverse_dynamics_details(q, qd, qdd, friction=True)
        # Dissipative, to rounding: +2e-18 W was seen where every slip was near zero.
        scale = np.abs(dfr.F) @ np.abs(ldot) + 1e-9
        assert dfr.friction_power <= 1e-12 * scale, (dfr.friction_power, scale)
        supplied = (dfr.F - f) @ ldot
        assert abs(supplied + dfr.friction_power) < 1e-9 * (np.abs(dfr.F) @ np.abs(ldot) + 1e-9)
        back = m.forward_dynamics(q, qd, dfr.F, friction=True)
        assert np.max(np.abs(back - qdd)) < atol
    except hexapod.HexapodError:
        pass  # documented: out of stroke, singular, not converged
