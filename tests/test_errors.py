"""Bad input raises the documented exception, naming the argument; exceptions are ValueError
subclasses carrying their numbers; fuzzed input never crashes."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import hexapod
from paper import Q0_TABLE3, Q_EQ30, Q_HOME
from profiles import examples

ERROR_CLASSES = [
    hexapod.MachineFileError,
    hexapod.StrutOutOfRangeError,
    hexapod.SingularError,
    hexapod.DegenerateStrutError,
    hexapod.NotConvergedError,
    hexapod.UJointSingularError,
]


def test_exception_hierarchy() -> None:
    assert issubclass(hexapod.HexapodError, ValueError)
    for cls in ERROR_CLASSES:
        assert issubclass(cls, hexapod.HexapodError), cls
        assert cls.__module__ == "hexapod"
        assert cls.__doc__


@pytest.mark.parametrize(
    ("bad", "shape"),
    [
        (np.zeros(5), "(5,)"),
        (np.zeros(7), "(7,)"),
        (np.zeros((3, 5)), "(3, 5)"),
        (np.zeros((2, 3, 6)), "(2, 3, 6)"),
        (np.float64(1.0), "()"),
        ([1.0, 2.0, 3.0], "(3,)"),
        ([[1.0] * 6, [2.0] * 6, [3.0] * 5 + [4.0]], None),  # fine: (3, 6)
    ],
)
def test_wrong_shapes_name_argument_and_shape(
    ss: hexapod.Machine, bad: Any, shape: str | None
) -> None:
    if shape is None:
        assert ss.ik(bad, check_limits=False).shape == (3, 6)
        return
    for call, name in [
        (lambda: ss.ik(bad), "q"),
        (lambda: ss.jacobian_inv(bad), "q"),
        (lambda: ss.strut_velocities(Q_HOME, bad), "qd"),
        (lambda: ss.strut_accelerations(Q_HOME, Q_HOME, bad), "qdd"),
        (lambda: ss.fk(bad), "l"),
        (lambda: ss.fk(ss.ik(Q_HOME), guess=bad), "guess"),
    ]:
        with pytest.raises(hexapod.HexapodError) as info:
            call()
        assert str(info.value) == f"{name}: expected shape (6,) or (N, 6), got {shape}"
        assert info.value.argument == name


@pytest.mark.parametrize(
    "bad",
    [
        "abcdef",
        ["a", "b", "c", "d", "e", "f"],
        [1.0, 2.0, "x", 4.0, 5.0, 6.0],
        np.ones(6, dtype=complex),
        [1j] * 6,
        np.ones(6, dtype=bool),
        np.array([object()] * 6),
        None,
        {"q": 1.0},
        [[1.0, 2.0], [3.0]],
        object(),
    ],
)
def test_non_numeric_input_names_argument(ss: hexapod.Machine, bad: Any) -> None:
    with pytest.raises(hexapod.HexapodError, match=r"^q: ") as info:
        ss.ik(bad)
    assert info.value.argument == "q"
    with pytest.raises(hexapod.HexapodError, match=r"^qd: "):
        ss.strut_velocities(Q_HOME, bad)


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_non_finite_input_names_argument_and_index(ss: hexapod.Machine, value: float) -> None:
    q = Q_HOME.copy()
    q[4] = value
    with pytest.raises(hexapod.HexapodError, match=r"^q\[4\] is not finite") as info:
        ss.ik(q)
    assert (info.value.argument, info.value.index) == ("q", 4)
    assert info.value.row is None
    qd = np.zeros(6)
    qd[2] = value
    with pytest.raises(hexapod.HexapodError, match=r"^qd\[2\] is not finite"):
        ss.jacobian_inv_dot(Q_HOME, qd)
    l = ss.ik(Q_HOME)
    l[0] = value
    with pytest.raises(hexapod.HexapodError, match=r"^l\[0\] is not finite"):
        ss.fk(l)
    guess = Q_HOME.copy()
    guess[5] = value
    with pytest.raises(hexapod.HexapodError, match=r"^guess\[5\] is not finite"):
        ss.fk(ss.ik(Q_HOME), guess=guess)
    batch = np.tile(Q_HOME, (20, 1))
    batch[17, 1] = value
    with pytest.raises(hexapod.HexapodError, match=r"^row 17: q\[1\] is not finite") as info:
        ss.ik(batch)
    assert (info.value.row, info.value.index) == (17, 1)


def test_mismatched_batches(ss: hexapod.Machine) -> None:
    q = np.tile(Q_HOME, (10, 1))
    with pytest.raises(
        hexapod.HexapodError, match=r"^qd: expected shape \(10, 6\) to match q, got \(9, 6\)$"
    ):
        ss.strut_velocities(q, np.zeros((9, 6)))
    with pytest.raises(
        hexapod.HexapodError, match=r"^qd: expected shape \(10, 6\) to match q, got \(6,\)$"
    ):
        ss.jacobian_inv_dot(q, np.zeros(6))
    with pytest.raises(
        hexapod.HexapodError, match=r"^qdd: expected shape \(6,\) to match q, got \(3, 6\)$"
    ):
        ss.strut_accelerations(Q_HOME, np.zeros(6), np.zeros((3, 6)))
    l = ss.ik(q)
    with pytest.raises(hexapod.HexapodError, match=r"^guess: expected shape \(6,\) or \(10, 6\)"):
        ss.fk(l, guess=np.tile(Q_HOME, (4, 1)))
    with pytest.raises(hexapod.HexapodError, match=r"^guess: expected shape \(6,\) to match l"):
        ss.fk(l[0], guess=q)


def test_out_of_stroke_lengths(ss: hexapod.Machine) -> None:
    l = ss.ik(Q_EQ30)
    l[3] = 5.0
    with pytest.raises(hexapod.StrutOutOfRangeError) as info:
        ss.fk(l)
    e = info.value
    assert (e.strut, e.length, e.min, e.max) == (3, 5.0, 2.5, 4.2)
    assert "strut 3" in str(e) and e.row is None
    batch = np.tile(ss.ik(Q_EQ30), (30, 1))
    batch[17, 0] = 2.0
    with pytest.raises(hexapod.StrutOutOfRangeError, match=r"^row 17: strut 0 ") as info:
        ss.fk(batch)
    assert info.value.row == 17 and info.value.strut == 0
    # check_limits=False lets such lengths through to the solver.
    low = Q_HOME + np.array([0.0, -1.2, 0.0, 0.0, 0.0, 0.0])
    r = ss.fk(ss.ik(low, check_limits=False), check_limits=False)
    assert r.converged


def test_singular_guess_raises(ss: hexapod.Machine) -> None:
    guess = Q_EQ30.copy()
    guess[4] = 0.0  # theta = 0: the z-x-z formulation singularity, det T = 0
    with pytest.raises(hexapod.SingularError) as info:
        ss.fk(ss.ik(Q_EQ30), guess=guess, method="euler")
    e = info.value
    assert "Jacobian" in e.what and e.measure < e.threshold
    # The default iteration works on the pose, where theta = 0 is nothing special.
    r = ss.fk(ss.ik(Q_EQ30), guess=guess)
    assert r.converged and np.max(np.abs(r.q - Q_EQ30)) < 1e-9


def test_degenerate_strut(ss: hexapod.Machine) -> None:
    # Put platform joint a_1 on base joint b_1 with the platform horizontal.
    theta = -np.pi / 2
    rot = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])  # R(0, -pi/2, 0)
    x = ss.base_points[0] - rot @ ss.platform_points[0]
    q = np.array([*x, 0.0, theta, 0.0])
    with pytest.raises(hexapod.DegenerateStrutError) as info:
        ss.ik(q, check_limits=False)
    assert info.value.strut == 0 and info.value.length < 1e-9


def test_bad_fk_options(ss: hexapod.Machine) -> None:
    l = ss.ik(Q_EQ30)
    for kwargs, name in [
        ({"tol": 0.0}, "tol"),
        ({"tol": float("nan")}, "tol"),
        ({"max_iter": 0}, "max_iter"),
        ({"max_iter": -3}, "max_iter"),
        ({"max_step": -1.0}, "max_step"),
        ({"method": "bisection"}, "method"),
    ]:
        with pytest.raises(hexapod.HexapodError, match=rf"^{name}: ") as info:
            ss.fk(l, guess=Q0_TABLE3, **kwargs)
        assert info.value.argument == name
    with pytest.raises(hexapod.HexapodError, match=r"^history: "):
        ss.fk(np.tile(l, (2, 1)), history=True)


# --- fuzzing --------------------------------------------------------------------------------

DTYPES = st.sampled_from(
    [np.float64, np.float32, np.int64, np.int8, np.uint16, np.bool_, np.complex128, ">f8"]
)
SHAPES = hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=7)


@st.composite
def arrays_or_junk(draw: st.DrawFn) -> Any:
    kind = draw(st.sampled_from(["array", "pose-like", "list", "junk"]))
    if kind == "array":
        return draw(hnp.arrays(DTYPES, SHAPES))
    if kind == "pose-like":
        rows = draw(st.sampled_from([(6,), (1, 6), (3, 6)]))
        values = st.floats(allow_nan=True, allow_infinity=True, width=64)
        return draw(hnp.arrays(np.float64, rows, elements=values))
    if kind == "list":
        item = st.one_of(st.floats(), st.integers(-(10**20), 10**20), st.text(max_size=2))
        return draw(st.lists(st.one_of(item, st.lists(item, max_size=7)), max_size=7))
    return draw(
        st.one_of(st.none(), st.text(max_size=8), st.binary(max_size=8), st.complex_numbers())
    )


def test_huge_poses_overflow_into_an_error_not_nan() -> None:
    # Found by the fuzz test below: m1 l^2 overflows for strut lengths near 1e154 m.
    m = hexapod.Machine.ingersoll()
    x = np.full(6, 1.998718e153)
    with pytest.raises(hexapod.HexapodError, match="not finite") as info:
        m.mass_matrix(x)
    assert info.value.what == "mass matrix M(q)"
    with pytest.raises(hexapod.HexapodError):
        m.mass_matrix(x, method="unit_acceleration")


@settings(max_examples=examples(300))
@given(x=arrays_or_junk())
def test_fuzzed_q_never_crashes(x: Any) -> None:
    m = hexapod.Machine.ingersoll()
    calls = [
        lambda: m.ik(x),
        lambda: m.ik(x, check_limits=False),
        lambda: m.jacobian_inv(x),
        lambda: m.singularity(x),
        lambda: m.strut_velocities(x, x),
        lambda: m.jacobian_inv_dot(x, x),
        lambda: m.strut_accelerations(x, x, x),
        lambda: m.fk(x, max_iter=5),
        lambda: m.fk(x, check_limits=False, max_iter=5, method="damped"),
        lambda: m.inverse_dynamics(x, x, x),
        lambda: m.cartesian_forces(x, x, x),
        lambda: m.mass_matrix(x),
        lambda: m.bias_forces(x, x),
        lambda: m.forward_dynamics(x, x, x),
        lambda: m.forward_dynamics_cartesian(x, x, x),
        lambda: m.inverse_dynamics_details(x, x, x),
        lambda: m.joint_space_dynamics(x, x),
        lambda: m.energy(x, x),
    ]
    for call in calls:
        try:
            out = call()
        except hexapod.HexapodError:
            continue
        if isinstance(out, np.ndarray):
            assert out.dtype == np.float64 and out.shape[-1] in (3, 6)
            # Never a silent NaN or inf: finite inputs give finite outputs or an error.
            assert np.all(np.isfinite(out))


def test_reference_angles_far_from_the_principal_range_are_refused(ss: hexapod.Machine) -> None:
    # Matching an angle to a reference of 1e12 rad would lose its digits: refused instead.
    far = Q_HOME.copy()
    far[5] = 1e12
    with pytest.raises(hexapod.HexapodError, match=r"reference.*1e6") as info:
        ss.pose(Q_HOME[:3], ss.rotation(Q_HOME), reference=far)
    assert info.value.argument == "reference"
    with pytest.raises(hexapod.HexapodError, match=r"guess") as info:
        ss.fk(ss.ik(Q_HOME), guess=far)
    assert info.value.argument == "guess"
    # The paper's iteration works on the angles themselves and takes them as they are.
    r = ss.fk(ss.ik(Q_HOME), guess=Q_HOME + np.array([0, 0, 0, 0, 0, 4 * np.pi]), method="euler")
    assert r.converged and r.q[5] == pytest.approx(4 * np.pi, abs=1e-9)
    # Within the limit, the branch is matched to the reference, however many turns away.
    turned = Q_HOME + np.array([0, 0, 0, 0, 0, 2e5 * np.pi])
    q = ss.pose(Q_HOME[:3], ss.rotation(Q_HOME), reference=turned)
    assert q[5] == pytest.approx(2e5 * np.pi, abs=1e-9)


def test_missing_tables_blame_the_machine_not_a_row() -> None:
    d = hexapod.Machine.ingersoll().to_dict()
    for key in ("mass", "com", "inertia"):
        del d["platform"][key]
    del d["struts"]["part1"], d["struts"]["part2"]
    m = hexapod.Machine.from_dict(d)
    batch = np.tile(Q_HOME, (3, 1))
    with pytest.raises(hexapod.MissingTableError) as info:
        m.gravity_forces(batch)
    assert info.value.row is None and not str(info.value).startswith("row")
    assert info.value.method == "gravity_forces"
    with pytest.raises(hexapod.MissingTableError) as info:
        m.mass_matrix(Q_HOME, method="unit_acceleration")
    assert info.value.method == "mass_matrix" and info.value.table == "mass properties"
    assert str(info.value).startswith("mass_matrix needs the machine's mass properties")


def test_the_boundarys_own_checks_set_the_documented_attributes(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """Non-finite inputs caught before the core still set argument, row, index and value;
    a voltage callable's bad return is described as such; files are named."""
    from hexapod import trajectory

    m = hexapod.Machine.ingersoll()
    v = np.ones((3, 6))
    v[2, 4] = np.inf
    with pytest.raises(hexapod.HexapodError, match=r"^voltage: \[2\]\[4\] is not finite") as e:
        m.simulate(3e-3, 1e-3, v)
    assert (e.value.argument, e.value.row, e.value.index, e.value.value) == (
        "voltage",
        2,
        4,
        np.inf,
    )
    x0 = np.zeros(18)
    x0[7] = np.nan
    with pytest.raises(hexapod.HexapodError) as e:
        m.simulate(3e-3, 1e-3, np.ones((3, 6)), x0=x0)
    assert (e.value.argument, e.value.row, e.value.index) == ("x0", None, 7)
    traj = trajectory.tilted_circle("scurve")
    with pytest.raises(hexapod.HexapodError) as e:
        m.feedforward(traj, [0.0, np.nan])
    assert (e.value.argument, e.value.index) == ("t", 1) and np.isnan(e.value.value)
    with pytest.raises(hexapod.HexapodError, match=r"v\(t\) returned a non-finite value") as e:
        m.simulate(3e-3, 1e-3, lambda t: np.full(6, np.nan))
    assert e.value.argument == "voltage"
    with pytest.raises(hexapod.HexapodError, match=r"^voltage: v\(t\) at t = 0: expected shape"):
        m.simulate(3e-3, 1e-3, lambda t: np.zeros(5))
    with pytest.raises(hexapod.HexapodError, match=r"returned shape \(2, 6\) at t = 0"):
        m.simulate(3e-3, 1e-3, lambda t: np.zeros((2, 6)))
    with pytest.raises(hexapod.HexapodError, match="non-finite") as e:
        m.simulate(3e-3, 1e-3, lambda t: np.array([0, 0, np.inf, 0, 0, 0]))
    assert (e.value.index, e.value.value) == (2, np.inf)
    with pytest.raises(hexapod.HexapodError, match="rotation_range takes one pose") as e:
        m.rotation_range(np.tile(m.home, (2, 1)), [0, 0, 1])
    assert e.value.argument == "q"
    missing = tmp_path / "nope.toml"
    with pytest.raises(FileNotFoundError) as f:
        hexapod.Machine.from_toml(missing)
    assert f.value.filename == str(missing) and str(missing) in str(f.value)
