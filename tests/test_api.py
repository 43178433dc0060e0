"""The Python API of hexapod: the paper's reference cases, round trips, the batch convention,
properties and result types."""

from __future__ import annotations

import math
import pickle
import sys

import numpy as np
import pytest

import hexapod
from paper import L_EQ31, Q0_TABLE3, Q_EQ30, Q_HOME, TABLE3, fk_table_iii, near_home


def test_public_names_are_exported() -> None:
    for name in hexapod.__all__:
        if name == "trajectory":  # the pure-Python modules
            assert hexapod.trajectory.Trajectory is hexapod._core.Trajectory
            continue
        if name == "tables":
            assert issubclass(hexapod.tables.TableError, hexapod.HexapodError)
            continue
        if name in ("sweep", "calibration"):
            module = getattr(hexapod, name)
            assert all(hasattr(module, n) for n in module.__all__)
            error = module.SweepError if name == "sweep" else module.CalibrationError
            assert issubclass(error, hexapod.HexapodError)
            continue
        if name == "control":  # its controllers are the native module's, named there only
            for c in hexapod.control.__all__:
                assert c not in hexapod.__all__
                if c in ("Lqr", "holding_state"):  # Python's own, on Machine.linearize
                    assert getattr(hexapod.control, c).__module__ == "hexapod.control"
                    continue
                if c != "Controller":
                    assert getattr(hexapod.control, c) is getattr(hexapod._core, c)
                    assert c not in hexapod.__all__
            continue
        assert getattr(hexapod, name) is getattr(hexapod._core, name)
    assert isinstance(hexapod.__version__, str) and hexapod.__version__.count(".") == 2


# --- the paper's numbers --------------------------------------------------------------------


def test_eq31_from_eq30(ss: hexapod.Machine) -> None:
    l = ss.ik(Q_EQ30)
    assert l.shape == (6,) and l.dtype == np.float64
    np.testing.assert_allclose(l, L_EQ31, rtol=0, atol=1e-4)


def test_table_iii_is_reproduced(ss: hexapod.Machine) -> None:
    # The paper's iteration is Newton-Raphson on the Euler angles (eqs. 27-29).
    fk_table_iii(ss)
    # A looser tolerance stops earlier; the history has one row per iterate either way.
    r2 = ss.fk(ss.ik(Q_EQ30), guess=Q0_TABLE3, tol=1e-2, history=True, method="euler")
    assert r2.iterations == 2 and r2.history is not None and r2.history.shape == (3, 6)
    # The default iteration, on the pose itself, takes other steps (its first iterate is not
    # the table's) but needs as few of them.
    r3 = ss.fk(ss.ik(Q_EQ30), guess=Q0_TABLE3, tol=1e-6, history=True)
    assert r3.converged and r3.iterations == 3 and r3.history is not None
    assert np.max(np.abs(r3.history[1] - TABLE3[0])) > 1e-4
    assert np.max(np.abs(r3.q - Q_EQ30)) < 1e-6


def test_home_pose(ss: hexapod.Machine) -> None:
    l = ss.ik(Q_HOME)
    lo, hi = ss.stroke
    assert np.all((l > lo) & (l < hi))
    # The octahedral layout is symmetric under a third of a turn: struts 1, 3, 5 and 2, 4, 6.
    assert np.ptp(l[::2]) < 1e-4 and np.ptp(l[1::2]) < 1e-4
    q0 = ss.home
    assert q0.shape == (6,)
    np.testing.assert_array_equal(q0, Q_HOME)  # given in the built-in machine file
    r = ss.fk(ss.ik(Q_EQ30), max_iter=1)  # default guess: home
    first = ss.fk(ss.ik(Q_EQ30), guess=Q_HOME, max_iter=1)
    np.testing.assert_array_equal(r.q, first.q)
    # Without the home key, the derived home: horizontal, centred, mean strut mid-stroke.
    d = ss.to_dict()
    del d["home"]
    derived = hexapod.Machine.from_dict(d).home
    assert np.max(np.abs(derived - Q_HOME)) < 0.1
    np.testing.assert_allclose(derived[3:], Q_HOME[3:], rtol=0, atol=1e-15)
    assert np.mean(ss.ik(derived)) == pytest.approx((lo + hi) / 2, abs=1e-9)


# --- round trips ----------------------------------------------------------------------------


@pytest.mark.parametrize("method", ["newton", "damped"])
def test_fk_inverts_ik_near_home(
    machine: hexapod.Machine, rng: np.random.Generator, method: str
) -> None:
    qs = near_home(rng, 200)
    for q in qs:
        guess = q + rng.uniform(-1.0, 1.0, 6) * 0.05
        # tol is on the residual in m; the pose error is up to cond(J^-1) times it, so ask
        # for 1e-12 to be sure of 1e-10 in q.
        r = machine.fk(machine.ik(q), guess=guess, tol=1e-12, method=method)
        assert r.converged, (q, guess, r)
        assert np.max(np.abs(r.q - q)) < 1e-10


def test_damped_fk_converges_where_newton_may_not(ss: hexapod.Machine) -> None:
    q = Q_HOME + np.array([0.15, -0.1, 0.1, 0.2, 0.15, -0.2])
    # A guess 1.5 (m, rad) away, from the basin study: plain Newton converges from it, but to
    # another assembly of the same six lengths (another position and rotation, not just
    # other angles of the same rotation).
    far = Q_HOME + np.array([0.632, -0.724, -0.129, 0.738, 0.578, 0.851])
    r = ss.fk(ss.ik(q), guess=far, method="damped")
    assert r.converged and np.max(np.abs(r.q - q)) < 1e-9
    plain = ss.fk(ss.ik(q), guess=far, branch="any")
    assert plain.converged and np.max(np.abs(plain.q[:3] - q[:3])) > 0.1
    # That assembly is not home's: with the default branch="home" it is no answer.
    home = ss.fk(ss.ik(q), guess=far)
    assert not home.converged and not home.branch_ok and home.residual < 1e-10
    assert np.max(np.abs(plain.rotation - ss.rotation(q))) > 0.1
    np.testing.assert_allclose(ss.ik(plain.q, check_limits=False), ss.ik(q), rtol=0, atol=1e-9)


def test_damped_fk_stops_at_a_local_minimum_without_counting_it(ss: hexapod.Machine) -> None:
    # Lengths within the stroke that no pose has: the damped iteration descends to a local
    # minimum of |l(q) - l| and stops there, before max_iter, when no step decreases it.
    lengths = np.array([3.46, 3.794, 3.36, 4.122, 3.795, 2.631])
    r = ss.fk(lengths, guess=Q_HOME, method="damped", max_iter=200, history=True)
    assert r.converged is False and r.iterations < 200 and r.residual > 0.1
    assert r.history is not None and r.history.shape == (r.iterations + 1, 6)
    assert not np.array_equal(r.history[-1], r.history[-2])  # the last row is a real update


def test_non_convergence_is_reported_not_raised(ss: hexapod.Machine) -> None:
    r = ss.fk(ss.ik(Q_EQ30), guess=Q0_TABLE3, max_iter=1, history=True)
    assert r.converged is False and r.iterations == 1 and r.residual > 1e-4
    assert r.history is not None and r.history.shape == (2, 6)


def test_fk_without_history_has_none(ss: hexapod.Machine) -> None:
    assert ss.fk(ss.ik(Q_EQ30)).history is None


# --- the batch convention -------------------------------------------------------------------


def test_batch_equals_loop_of_single_calls(
    machine: hexapod.Machine, rng: np.random.Generator
) -> None:
    q = near_home(rng, 50)
    qd = rng.uniform(-1.0, 1.0, (50, 6))
    qdd = rng.uniform(-1.0, 1.0, (50, 6))
    cases = [
        ("ik", (q,), (50, 6)),
        ("jacobian_inv", (q,), (50, 6, 6)),
        ("jacobian_inv_dot", (q, qd), (50, 6, 6)),
        ("strut_velocities", (q, qd), (50, 6)),
        ("strut_accelerations", (q, qd, qdd), (50, 6)),
    ]
    for name, args, shape in cases:
        f = getattr(machine, name)
        batch = f(*args)
        assert batch.shape == shape and batch.dtype == np.float64, name
        loop = np.array([f(*row) for row in zip(*args, strict=True)])
        np.testing.assert_array_equal(batch, loop, err_msg=name)


def test_batch_fk_equals_loop(ss: hexapod.Machine, rng: np.random.Generator) -> None:
    q = near_home(rng, 40, 0.1, 0.1)
    l = ss.ik(q)
    guesses = q + rng.uniform(-0.05, 0.05, q.shape)
    batch = ss.fk(l, guess=guesses)
    assert batch.q.shape == (40, 6)
    assert isinstance(batch.iterations, np.ndarray) and batch.iterations.dtype == np.int64
    assert isinstance(batch.residual, np.ndarray) and batch.residual.shape == (40,)
    assert isinstance(batch.converged, np.ndarray) and batch.converged.dtype == np.bool_
    assert batch.history is None
    for i in range(40):
        single = ss.fk(l[i], guess=guesses[i])
        np.testing.assert_array_equal(batch.q[i], single.q)
        assert batch.iterations[i] == single.iterations
        assert batch.residual[i] == single.residual
        assert bool(batch.converged[i]) == single.converged
    # One guess for every row.
    same = ss.fk(l, guess=Q_HOME)
    for i in range(0, 40, 7):
        np.testing.assert_array_equal(same.q[i], ss.fk(l[i], guess=Q_HOME).q)


def test_batch_fk_warm_starts_along_a_trajectory(ss: hexapod.Machine) -> None:
    t = np.linspace(0.0, 1.0, 101)
    q = np.tile(Q_HOME, (101, 1))
    q[:, 0] = 0.3 * np.sin(2 * np.pi * t)
    q[:, 2] = 0.3 * (1.0 - np.cos(2 * np.pi * t))
    q[:, 5] = 0.2 * t
    l = ss.ik(q)
    r = ss.fk(l)
    assert np.all(r.converged) and np.max(np.abs(r.q - q)) < 1e-9
    # Row 0 starts from the home pose, every later row from its predecessor's solution.
    first = ss.fk(l[0], guess=ss.home)
    np.testing.assert_array_equal(r.q[0], first.q)
    for i in (1, 50, 100):
        np.testing.assert_array_equal(r.q[i], ss.fk(l[i], guess=r.q[i - 1]).q)
    # Warm starts need fewer iterations than starting every row from the home pose.
    cold = ss.fk(l, guess=ss.home)
    assert isinstance(r.iterations, np.ndarray) and isinstance(cold.iterations, np.ndarray)
    assert r.iterations.sum() < cold.iterations.sum()


# Enough rows to split across threads (each gets at least 1024 rows).
THREADED_ROWS = 5000


@pytest.mark.parametrize("threads", [2, 3, 0])
def test_threaded_batches_equal_one_thread(
    machine: hexapod.Machine, rng: np.random.Generator, threads: int
) -> None:
    q = near_home(rng, THREADED_ROWS)
    qd = rng.uniform(-1.0, 1.0, q.shape)
    qdd = rng.uniform(-1.0, 1.0, q.shape)
    calls = [
        ("ik", (q,)),
        ("jacobian_inv", (q,)),
        ("strut_accelerations", (q, qd, qdd)),
        ("rotation", (q,)),
        ("in_workspace", (q,)),
    ]
    if machine.has_mass_properties:
        calls += [("inverse_dynamics", (q, qd, qdd)), ("mass_matrix", (q,))]
        calls += [("forward_dynamics", (q, qd, np.full(q.shape, -900.0)))]
    for name, args in calls:
        f = getattr(machine, name)
        np.testing.assert_array_equal(f(*args, threads=threads), f(*args), err_msg=name)
    one = machine.singularity(q)
    many = machine.singularity(q, threads=threads)
    np.testing.assert_array_equal(many.det_jinv, one.det_jinv)
    # fk with one guess per row: the same rows on any number of threads.
    l = machine.ik(q)
    guess = q + 0.01
    a, b = machine.fk(l, guess=guess), machine.fk(l, guess=guess, threads=threads)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.iterations, b.iterations)


def test_threaded_fk_warm_start_restarts_from_home_per_thread(ss: hexapod.Machine) -> None:
    t = np.linspace(0.0, 1.0, THREADED_ROWS)
    q = np.tile(Q_HOME, (THREADED_ROWS, 1))
    q[:, 0] = 0.3 * np.sin(2 * np.pi * t)
    l = ss.ik(q)
    r = ss.fk(l, threads=2)
    assert np.all(r.converged) and np.max(np.abs(r.q - q)) < 1e-9
    # The second thread's first row (2500) starts from home, not from row 2499's answer.
    np.testing.assert_array_equal(r.q[2500], ss.fk(l[2500], guess=ss.home).q)
    np.testing.assert_array_equal(r.q[2501], ss.fk(l[2501], guess=r.q[2500]).q)


@pytest.mark.parametrize("threads", [1, 2])
def test_threaded_batch_reports_the_first_failing_row(ss: hexapod.Machine, threads: int) -> None:
    q = np.tile(Q_HOME, (THREADED_ROWS, 1))
    q[4000, 1] = np.nan  # a failure in the second thread's rows ...
    q[3000, 2] = np.inf  # ... and an earlier one, also in the second thread's
    with pytest.raises(hexapod.HexapodError, match=r"^row 3000: q\[2\] is not finite"):
        ss.ik(q, threads=threads)
    q[100, 0] = np.nan  # the first thread's comes first
    with pytest.raises(hexapod.HexapodError, match=r"^row 100: q\[0\] is not finite"):
        ss.ik(q, threads=threads)


def test_batches_of_changing_sizes_reuse_no_stale_rows(
    ss: hexapod.Machine, rng: np.random.Generator
) -> None:
    # A batch's input copy is kept for the thread's next call: the rows of every call must be
    # its own, whatever the sizes before it, and the sources stay untouched.
    for n in (3000, 10, 5000, 1, 3000, 0, 7):
        q = near_home(rng, n)
        qd, qdd = rng.uniform(-1.0, 1.0, q.shape), rng.uniform(-1.0, 1.0, q.shape)
        before = (q.copy(), qd.copy(), qdd.copy())
        l = ss.ik(q, threads=2)
        f = ss.inverse_dynamics(q, qd, qdd)
        assert l.shape == f.shape == (n, 6)
        for i in sorted({0, n // 2, n - 1} & set(range(n))):
            np.testing.assert_array_equal(l[i], ss.ik(q[i]))
            np.testing.assert_array_equal(f[i], ss.inverse_dynamics(q[i], qd[i], qdd[i]))
        for a, b in zip((q, qd, qdd), before, strict=True):
            np.testing.assert_array_equal(a, b)
    # A list of rows (copied row by row) and a strided view go the same way.
    q = near_home(rng, 40)
    np.testing.assert_array_equal(ss.ik(q.tolist()), ss.ik(q))
    np.testing.assert_array_equal(ss.ik(np.repeat(q, 2, axis=0)[::2]), ss.ik(q))


@pytest.mark.skipif(
    not sys.platform.startswith("linux"), reason="minor page faults are read from getrusage"
)
def test_a_batch_call_in_a_loop_does_not_fault_in_a_fresh_input_copy(
    ss: hexapod.Machine, rng: np.random.Generator
) -> None:
    # Fresh memory is mapped at its first touch, a page fault per 4 KB (about 2 us in a VM,
    # as much as the ik of 40 poses). The input copy is reused from call to call, so a loop
    # of batch calls faults in at most the output arrays' pages, not the copies' too.
    import resource

    q = near_home(rng, 20_000)
    pages = q.nbytes // 4096
    for _ in range(3):
        ss.ik(q)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    calls = 20
    for _ in range(calls):
        ss.ik(q)
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before
    assert faults < 1.5 * pages * calls, f"{faults / calls:.0f} faults per call, {pages} pages"


@pytest.mark.parametrize("threads", [-1, 257, 2**70])
def test_threads_out_of_range_are_refused(ss: hexapod.Machine, threads: int) -> None:
    with pytest.raises((ValueError, OverflowError), match="threads"):
        ss.ik(np.tile(Q_HOME, (3, 1)), threads=threads)


def test_threads_is_keyword_only(ss: hexapod.Machine) -> None:
    with pytest.raises(TypeError):
        ss.jacobian_inv(Q_HOME, 2)  # type: ignore[misc]


def test_empty_batches(ss: hexapod.Machine) -> None:
    empty = np.zeros((0, 6))
    assert ss.ik(empty).shape == (0, 6)
    assert ss.jacobian_inv(empty).shape == (0, 6, 6)
    assert ss.strut_velocities(empty, empty).shape == (0, 6)
    r = ss.fk(empty)
    assert r.q.shape == (0, 6)
    assert isinstance(r.converged, np.ndarray) and r.converged.shape == (0,)


def test_inputs_of_any_real_dtype_and_layout(ss: hexapod.Machine) -> None:
    expected = ss.ik(Q_EQ30)
    np.testing.assert_array_equal(ss.ik(Q_EQ30.tolist()), expected)
    np.testing.assert_array_equal(ss.ik(tuple(Q_EQ30)), expected)
    strided = np.zeros(12)
    strided[::2] = Q_EQ30
    np.testing.assert_array_equal(ss.ik(strided[::2]), expected)
    big_endian = Q_EQ30.astype(">f8")
    np.testing.assert_array_equal(ss.ik(big_endian), expected)
    np.testing.assert_allclose(ss.ik(Q_EQ30.astype(np.float32)), expected, atol=1e-6)
    fortran = np.asfortranarray(np.stack([Q_EQ30, Q_HOME]))
    np.testing.assert_array_equal(ss.ik(fortran), ss.ik(np.stack([Q_EQ30, Q_HOME])))
    # Integers are real numbers too.
    ints = np.array([0, 0, 0, 0, -2, 0])
    ss.jacobian_inv(ints)  # far from the stroke check; must just work
    np.testing.assert_array_equal(ss.jacobian_inv(ints), ss.jacobian_inv(ints.astype(float)))


def test_ik_check_limits(ss: hexapod.Machine) -> None:
    far = Q_HOME + np.array([0.0, -1.5, 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(hexapod.StrutOutOfRangeError):
        ss.ik(far)
    l = ss.ik(far, check_limits=False)
    assert np.all(l > ss.stroke[1])


# --- kinematics relations through the API ----------------------------------------------------


def test_jacobian_and_rates_agree_with_finite_differences(
    machine: hexapod.Machine, rng: np.random.Generator
) -> None:
    q = near_home(rng, 1)[0]
    qd = rng.uniform(-1.0, 1.0, 6)
    qdd = rng.uniform(-1.0, 1.0, 6)
    h = 1e-6
    jinv = machine.jacobian_inv(q)
    fd = (machine.ik(q + h * qd) - machine.ik(q - h * qd)) / (2 * h)
    np.testing.assert_allclose(jinv @ qd, fd, atol=1e-8)
    np.testing.assert_allclose(machine.strut_velocities(q, qd), jinv @ qd, rtol=1e-13, atol=1e-14)
    jdot = machine.jacobian_inv_dot(q, qd)
    fd_j = (machine.jacobian_inv(q + h * qd) - machine.jacobian_inv(q - h * qd)) / (2 * h)
    np.testing.assert_allclose(jdot, fd_j, atol=1e-8)
    # eq. 23: lddot = Jinv qdd + d(Jinv)/dt qd.
    lddot = machine.strut_accelerations(q, qd, qdd)
    np.testing.assert_allclose(lddot, jinv @ qdd + jdot @ qd, rtol=1e-12, atol=1e-13)


def test_singularity_report(ss: hexapod.Machine) -> None:
    r = ss.singularity(Q_HOME)
    assert isinstance(r, hexapod.SingularityReport)
    assert r.near_configuration_singularity is False
    assert r.near_formulation_singularity is False
    assert 1.0 < r.cond_j1inv < 100.0
    assert r.formulation_margin == pytest.approx(1.0)  # |sin theta| for z-x-z
    # det Jinv = det J1inv det T with det T = -sin(theta) = 1 at home.
    assert r.det_jinv == pytest.approx(np.linalg.det(ss.jacobian_inv(Q_HOME)), rel=1e-12)
    flat = Q_HOME.copy()
    flat[4] = 0.0
    s = ss.singularity(flat)
    assert s.near_formulation_singularity is True and abs(s.det_jinv) < 1e-12
    batch = ss.singularity(np.stack([Q_HOME, flat]))
    np.testing.assert_array_equal(batch.near_formulation_singularity, [False, True])
    assert batch.cond_j1inv.shape == (2,)


# --- the Machine object ---------------------------------------------------------------------


def test_properties_of_the_default_machine() -> None:
    m = hexapod.Machine.ingersoll()
    assert m.name == "ingersoll"
    assert m.joints == ["SS"] * 6
    np.testing.assert_array_equal(m.gravity, [0.0, -9.81, 0.0])
    assert m.platform_points.shape == (6, 3) and m.base_points.shape == (6, 3)
    np.testing.assert_array_equal(m.platform_points[1], [0.1125, 0.1949, -0.228])  # Table I
    np.testing.assert_array_equal(m.base_points[5], [0.0, 3.07, 1.85])  # Table II
    assert m.stroke == (2.5, 4.2)
    assert m.platform_mass == 300.0
    np.testing.assert_array_equal(m.platform_com, [0.0, 0.0, -0.10])
    np.testing.assert_array_equal(m.platform_inertia, np.diag([20.0, 20.0, 10.0]))
    np.testing.assert_array_equal(m.u_axes, np.zeros((6, 3)))
    d = m.to_dict()
    assert m.part1 == d["struts"]["part1"] and m.part1["com_from_platform_joint"] == 0.8
    assert m.part2 == d["struts"]["part2"] and m.part2["mass"] == 40.0
    assert m.actuator == d["actuator"] and m.actuator["torque_constant"] == 0.5
    assert m.friction == {
        "coefficient": 0.1,
        "ball_radius": 0.025,
        "slip_band": 1e-3,
        "tolerance": 1e-10,
        "max_iterations": 50,
    }
    # Arrays are copies: changing one does not change the machine.
    p = m.platform_points
    p[0, 0] = 99.0
    assert m.platform_points[0, 0] == 0.225


def test_u_joint_axes_follow_spec() -> None:
    us = hexapod.Machine.ingersoll("US")
    b = us.base_points
    expected = np.stack([b[:, 2], np.zeros(6), -b[:, 0]], axis=1)
    expected /= np.linalg.norm(expected, axis=1, keepdims=True)
    np.testing.assert_allclose(us.u_axes, expected, rtol=0, atol=1e-15)
    su = hexapod.Machine.ingersoll("SU")
    a = su.platform_points
    expected = np.stack([-a[:, 1], a[:, 0], np.zeros(6)], axis=1)
    expected /= np.linalg.norm(expected, axis=1, keepdims=True)
    np.testing.assert_allclose(su.u_axes, expected, rtol=0, atol=1e-15)
    assert us.joints == ["US"] * 6 and su.joints == ["SU"] * 6


def test_equality_repr_pickle() -> None:
    ss, us = hexapod.Machine.ingersoll(), hexapod.Machine.ingersoll("US")
    assert ss == hexapod.Machine.ingersoll()
    assert ss != us
    assert ss != "ingersoll"
    assert "ingersoll" in repr(ss) and '"US"' in repr(us)
    assert pickle.loads(pickle.dumps(us)) == us
    with pytest.raises(TypeError):
        hash(ss)
    with pytest.raises(AttributeError):
        ss.name = "other"  # type: ignore[misc]


def test_fk_result_type(ss: hexapod.Machine) -> None:
    r = ss.fk(ss.ik(Q_EQ30), guess=Q0_TABLE3)
    assert isinstance(r, hexapod.FkResult)
    assert isinstance(r.iterations, int) and isinstance(r.converged, bool)
    assert "FkResult(q=array(" in repr(r)
    assert r.rotation.shape == (3, 3)
    np.testing.assert_allclose(r.rotation, ss.rotation(r.q), rtol=0, atol=1e-15)
    made = hexapod.FkResult(np.zeros(6), np.eye(3), 0, 0.0, True)
    assert made.history is None and made.iterations == 0


def test_batch_calls_release_the_gil(ss: hexapod.Machine) -> None:
    """Another thread runs Python code while a batch computes.

    A thread that holds the GIL can give it away only between bytecodes, i.e. before or after
    the native call; so a tick stamped in the middle of the call proves the call released it.
    """
    import threading
    import time

    rows = 200_000
    l = ss.ik(np.tile(Q_HOME, (rows, 1)))
    guess = Q_HOME + 0.01
    stamps: list[float] = []
    done = threading.Event()

    def tick() -> None:
        while not done.is_set():
            stamps.append(time.perf_counter())

    t = threading.Thread(target=tick)
    t.start()
    try:
        time.sleep(0.01)
        start = time.perf_counter()
        r = ss.fk(l, guess=guess)
        end = time.perf_counter()
    finally:
        done.set()
        t.join()
    assert isinstance(r.converged, np.ndarray) and bool(np.all(r.converged))
    width = end - start
    assert width > 0.05, "batch too fast to observe; make it longer"
    middle = [s for s in stamps if start + 0.4 * width < s < start + 0.6 * width]
    assert len(middle) > 10


def test_angles_are_radians(ss: hexapod.Machine) -> None:
    # A full turn of psi is the same pose.
    q = Q_EQ30.copy()
    q[5] += 2 * math.pi
    np.testing.assert_allclose(ss.ik(q), ss.ik(Q_EQ30), rtol=0, atol=1e-12)


def test_every_public_name_has_a_docstring_and_pose_methods_give_shapes() -> None:
    """help() is the reference: every exported function, class, method and property says
    what it is, and every Machine method on poses or states says their shapes."""
    import inspect
    import re

    import hexapod.pictures
    import hexapod.studies
    import hexapod.studies.calibration
    import hexapod.studies.circle
    import hexapod.studies.friction
    import hexapod.trajectory

    modules = [
        hexapod,
        hexapod.trajectory,
        hexapod.sweep,
        hexapod.calibration,
        hexapod.studies.calibration,
        hexapod.pictures,
        hexapod.studies,
        hexapod.studies.circle,
        hexapod.studies.friction,
    ]
    undocumented = []
    for mod in modules:
        for name in mod.__all__:
            obj = getattr(mod, name)
            if not (inspect.isclass(obj) or callable(obj)):
                continue
            if len(inspect.getdoc(obj) or "") < 20:
                undocumented.append(f"{mod.__name__}.{name}")
            if inspect.isclass(obj) and not issubclass(obj, Exception):
                for key, member in vars(obj).items():
                    if not key.startswith("_") and len(getattr(member, "__doc__", "") or "") < 10:
                        undocumented.append(f"{mod.__name__}.{name}.{key}")
    assert not undocumented, undocumented
    shapes = re.compile(r"\(6,\)|\(N, 6\)|\(18,\)|[Ss]hapes\b[^.]*\bas\b|one (pose|state)|\(6, 3\)")
    for key, member in vars(hexapod.Machine).items():
        signature = getattr(member, "__text_signature__", None) or ""
        if not key.startswith("_") and re.search(r"\b(q|qd|x|lengths|F|tau)\b", signature):
            assert shapes.search(inspect.getdoc(member) or ""), key
