"""Exact derivatives (docs/derivatives.md): inverse and forward dynamics and the coupled
system's linearisation against Richardson-extrapolated central differences of the public
calls, on the three joint types, machines with every mass property changed, machines with
perturbed joint positions and an extrinsic angle convention; the symmetry
dqdd_dF = M^-1 J^-T; batches; and the errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import hexapod
from hexapod import calibration as cal
from machines import odd_dict


def perturbed(joints: str, seed: int) -> hexapod.Machine:
    """The default machine with 1 mm errors in every joint position (seeded)."""
    nominal = hexapod.Machine.ingersoll(joints)
    rng = np.random.default_rng(seed)
    p = cal.parameters_of(nominal)
    p[:36] += rng.uniform(-1e-3, 1e-3, 36)
    return cal.machine_with(nominal, p)


def extrinsic(joints: str) -> tuple[hexapod.Machine, np.ndarray]:
    """The odd machine in roll-pitch-yaw about the fixed axes, and its home in those angles."""
    d = odd_dict(joints)
    d["orientation"] = "xyz"
    d.pop("home", None)
    m = hexapod.Machine.from_dict(d)
    rot = hexapod.Machine.ingersoll(joints).rotation(np.array([0, 0.3, 0, 0.3, -1.2, 0.4]))
    q = m.pose(np.array([0.0, 0.3, 0.0]), rot)
    return m, np.asarray(q)


MACHINES: dict[str, tuple[hexapod.Machine, np.ndarray]] = {}
for _j in ("SS", "US", "SU"):
    MACHINES[_j] = (hexapod.Machine.ingersoll(_j), np.asarray(hexapod.Machine.ingersoll(_j).home))
    MACHINES[f"odd-{_j}"] = (hexapod.Machine.from_dict(odd_dict(_j)), MACHINES[_j][1])
    MACHINES[f"perturbed-{_j}"] = (perturbed(_j, 5), MACHINES[_j][1])
    MACHINES[f"xyz-{_j}"] = extrinsic(_j)
MACHINES["mixed"] = (
    hexapod.Machine.from_dict(odd_dict(["US", "SS", "SU", "SU", "US", "SS"])),
    MACHINES["SS"][1],
)


def richardson(f, x: np.ndarray, h: float) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Columns d f / d x_k by central differences with steps h and h/2, extrapolated."""
    x = np.asarray(x, dtype=float)

    def central(h: float) -> np.ndarray:
        cols = []
        for k in range(x.size):
            e = np.zeros_like(x)
            e[k] = h
            cols.append((np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2 * h))
        return np.stack(cols, axis=-1)

    return (4 * central(h / 2) - central(h)) / 3


def relative(exact: np.ndarray, numeric: np.ndarray, floor: float = 1e-9) -> float:
    """Column by column (each input's derivative on its own scale: N/m beside N/rad),
    max_i |exact - numeric|_ij / max(max_i |numeric_ij|, floor), the worst column."""
    error = np.max(np.abs(exact - numeric), axis=0)
    scale = np.maximum(np.max(np.abs(numeric), axis=0), floor)
    return float(np.max(error / scale))


unit6 = st.lists(st.floats(-1, 1), min_size=6, max_size=6).map(np.array)


@pytest.mark.parametrize("name", list(MACHINES))
@given(dq=unit6, qd=unit6, qdd=unit6)
def test_inverse_dynamics_derivatives_are_richardsons(
    name: str, dq: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> None:
    m, home = MACHINES[name]
    q = home + dq * np.array([0.1, 0.1, 0.1, 0.2, 0.2, 0.2])
    qd, qdd = qd * 0.5, qdd * 2.0
    d_q, d_qd, d_qdd = m.inverse_dynamics_derivatives(q, qd, qdd)
    # Where a derivative vanishes (dF/dqd at rest) it is measured against 1e-4 |F| per unit,
    # the central differences' own rounding being ~1e-14 |F| / h.
    floor = 1e-4 * np.abs(m.inverse_dynamics(q, qd, qdd)).max()
    cases = [
        (d_q, richardson(lambda x: m.inverse_dynamics(x, qd, qdd), q, 1e-4)),
        (d_qd, richardson(lambda x: m.inverse_dynamics(q, x, qdd), qd, 1e-2)),
        (d_qdd, richardson(lambda x: m.inverse_dynamics(q, qd, x), qdd, 1e-1)),
    ]
    for exact, numeric in cases:
        assert relative(exact, numeric, floor) < 1e-8


@pytest.mark.parametrize("name", list(MACHINES))
@given(dq=unit6, qd=unit6, f=unit6)
def test_forward_dynamics_derivatives_are_richardsons(
    name: str, dq: np.ndarray, qd: np.ndarray, f: np.ndarray
) -> None:
    m, home = MACHINES[name]
    q = home + dq * np.array([0.1, 0.1, 0.1, 0.2, 0.2, 0.2])
    qd, f = qd * 0.5, f * 300.0 - 1500.0
    d_q, d_qd, d_f = m.forward_dynamics_derivatives(q, qd, f)
    # dqdd/dF = M^-1 J^-T (eq. 77).
    want = np.linalg.solve(m.mass_matrix(q), m.jacobian_inv(q).T)
    assert relative(d_f, want) < 1e-11
    floor = 1e-4 * max(np.abs(m.forward_dynamics(q, qd, f)).max(), 1.0)
    cases = [
        (d_q, richardson(lambda x: m.forward_dynamics(x, qd, f), q, 1e-4)),
        (d_qd, richardson(lambda x: m.forward_dynamics(q, x, f), qd, 1e-2)),
        (d_f, richardson(lambda x: m.forward_dynamics(q, qd, x), f, 10.0)),
    ]
    for exact, numeric in cases:
        assert relative(exact, numeric, floor) < 1e-8


def _blocks_close(exact: np.ndarray, numeric: np.ndarray, bound: float) -> None:
    for r in range(0, 18, 6):
        assert relative(exact[r : r + 6], numeric[r : r + 6]) < bound, r


@pytest.mark.parametrize("name", ["SS", "US", "SU", "odd-US", "perturbed-SU", "xyz-SS", "mixed"])
def test_linearize_is_richardsons(name: str, rng: np.random.Generator) -> None:
    m, home = MACHINES[name]
    for _ in range(3):
        q = home + rng.uniform(-0.1, 0.1, 6)
        x = np.concatenate([q, rng.uniform(-0.5, 0.5, 6), rng.uniform(-5, 5, 6)])
        v = rng.uniform(-40, 40, 6)
        a, b = m.linearize(x, v)
        assert a.shape == (18, 18) and b.shape == (18, 6)
        np.testing.assert_array_equal(a[:6, 6:12], np.eye(6))
        steps = np.repeat([1e-3, 1e-2, 1e-1], 6)
        cols = []
        for k in range(18):

            def along(
                s: np.ndarray, k: int = k, x: np.ndarray = x, v: np.ndarray = v
            ) -> np.ndarray:
                return np.asarray(m.state_derivative(x + s[0] * np.eye(18)[k], v))

            cols.append(richardson(along, np.zeros(1), steps[k])[:, 0])
        _blocks_close(a, np.stack(cols, axis=1), 1e-8)

        def of_v(u: np.ndarray, x: np.ndarray = x) -> np.ndarray:
            return np.asarray(m.state_derivative(x, u))

        _blocks_close(b, richardson(of_v, v, 0.1), 1e-8)


def test_linearize_with_friction_at_a_moving_state() -> None:
    m = hexapod.Machine.ingersoll("US")
    q = np.asarray(m.home) + np.array([0.01, 0.02, -0.01, 0.05, 0.1, -0.05])
    x = np.concatenate([q, [0.3, -0.2, 0.25, 0.4, 0.3, -0.35], np.ones(6)])
    a, _ = m.linearize(x, np.full(6, 3.0), friction=True)
    free, _ = m.linearize(x, np.full(6, 3.0))
    # Friction changes how q'' responds; the current rows are the drives' alone.
    assert relative(a[6:12], free[6:12]) > 1e-4
    np.testing.assert_allclose(a[12:], free[12:], rtol=0, atol=1e-9 * np.abs(free[12:]).max())


def test_linearize_with_friction_where_the_iteration_meets_its_rounding_floor() -> None:
    """A state of the SS machine where the dual fixed point's change stalls at 1.2e-14,
    above the 1e-14 asked: stopped at the floor, not refused, and within 1e-8 of
    Richardson's differences in every column of the q'' rows."""
    m = hexapod.Machine.ingersoll("SS")
    xv = np.array(
        [-0.011647960666972712, 0.30098869655687766, 0.03292926338282426,
         0.024674346061778263, -1.6143843969539535, -0.028746981777227,
         0.36770481670818134, -0.006920057097155818, 0.1577278338278879,
         0.2775224400074109, 0.13659755894587122, 0.23389494445264714,
         0.2738533200327451, -1.6240343879486536, -1.8774341901011407,
         2.9612318240338276, -2.9369567101220424, 1.1454729475309335,
         15.226169015818776, -10.743671739986741, -18.058392565740974,
         -4.030127220508412, -6.801651612446037, -1.536426759775825]
    )  # fmt: skip
    x, v = xv[:18], xv[18:]
    a, _ = m.linearize(x, v, friction=True)
    # The q'' rows (where friction enters), every column: q, q' and i, each on its own step.
    steps = np.repeat([1e-4, 3e-4, 3e-4], 6)  # near this state, i needs a finer step
    for k in range(18):

        def along(s: np.ndarray, k: int = k) -> np.ndarray:
            return np.asarray(m.state_derivative(x + s[0] * np.eye(18)[k], v, friction=True))

        numeric = richardson(along, np.zeros(1), steps[k])[6:12]
        exact = a[6:12, k : k + 1]
        assert relative(exact, numeric, 1e-9) < 1e-8, k


def test_friction_inside_the_slip_band_is_refused() -> None:
    m = hexapod.Machine.ingersoll("SS")
    x = np.concatenate([m.home, np.zeros(12)])
    with pytest.raises(ValueError, match="slip band"):
        m.linearize(x, np.zeros(6), friction=True)


def test_batches_are_the_single_states(rng: np.random.Generator) -> None:
    # 40 rows: two threads' worth (16 rows or more each), so that the batch is split.
    m = hexapod.Machine.ingersoll("SU")
    q = np.asarray(m.home) + rng.uniform(-0.05, 0.05, (40, 6))
    qd, qdd = rng.uniform(-0.3, 0.3, (40, 6)), rng.uniform(-1, 1, (40, 6))
    batch = m.inverse_dynamics_derivatives(q, qd, qdd, threads=2)
    assert [b.shape for b in batch] == [(40, 6, 6)] * 3
    for k in range(40):
        for got, want in zip(
            batch, m.inverse_dynamics_derivatives(q[k], qd[k], qdd[k]), strict=True
        ):
            np.testing.assert_array_equal(got[k], want)
    f = m.inverse_dynamics(q, qd, qdd)
    fd = m.forward_dynamics_derivatives(q, qd, f)
    fd = m.forward_dynamics_derivatives(q, qd, f, threads=2)
    for k in (1, 39):
        for got, want in zip(fd, m.forward_dynamics_derivatives(q[k], qd[k], f[k]), strict=True):
            np.testing.assert_array_equal(got[k], want)


def test_linearize_batches_are_the_single_states() -> None:
    # 40 rows, split over two threads (16 rows or more each).
    m = hexapod.Machine.ingersoll("US")
    rng = np.random.default_rng(7)
    q = np.asarray(m.home) + rng.uniform(-0.05, 0.05, (40, 6))
    qd = rng.uniform(0.2, 0.4, (40, 6)) * rng.choice([-1, 1], (40, 6))
    x = np.concatenate([q, qd, rng.uniform(0.5, 2.0, (40, 6))], axis=1)
    v = rng.uniform(-5, 5, (40, 6))
    for friction in (False, True):
        a, b = m.linearize(x, v, friction=friction, threads=2)
        assert (a.shape, b.shape) == ((40, 18, 18), (40, 18, 6))
        for k in range(40):
            a1, b1 = m.linearize(x[k], v[k], friction=friction)
            np.testing.assert_array_equal(a[k], a1)
            np.testing.assert_array_equal(b[k], b1)
    # The failing row is named; shapes that do not pair are refused.
    x[1, 6:12] = 0.0
    x[30, 6:12] = 0.0  # the second thread's
    with pytest.raises(ValueError, match=r"^row 1: x: strut 0's .* slip band"):
        m.linearize(x, v, friction=True, threads=2)
    x[1, 6:12] = qd[1]
    with pytest.raises(ValueError, match=r"^row 30: x: strut 0's .* slip band"):
        m.linearize(x, v, friction=True, threads=2)
    with pytest.raises(ValueError, match=r"^v: shape \(2, 6\) does not match x of shape"):
        m.linearize(x, v[:2])


def test_bad_input_is_refused_by_name() -> None:
    m = hexapod.Machine.ingersoll()
    z = np.zeros(6)
    with pytest.raises(ValueError, match=r"^qd\[2\] is not finite"):
        m.inverse_dynamics_derivatives(m.home, [0, 0, np.nan, 0, 0, 0], z)
    with pytest.raises(ValueError, match=r"^q: "):
        m.inverse_dynamics_derivatives(np.zeros(5), z, z)
    with pytest.raises(ValueError, match=r"^x: "):
        m.linearize(np.zeros(17), z)
    with pytest.raises(ValueError, match=r"^v\[5\] is not finite"):
        m.linearize(np.concatenate([m.home, np.zeros(12)]), [0, 0, 0, 0, 0, np.inf])
    bare = m.to_dict()
    for key in ("mass", "com", "inertia"):
        bare["platform"].pop(key, None)
    for key in ("part1", "part2"):
        bare["struts"].pop(key, None)
    with pytest.raises(hexapod.MissingTableError):
        hexapod.Machine.from_dict(bare).forward_dynamics_derivatives(m.home, z, z)
