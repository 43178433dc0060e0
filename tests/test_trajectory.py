"""Trajectories through time-stamped poses (`trajectory.from_samples`, `from_csv`) against
scipy's quintic spline with the same end conditions, through pickling and chains, and along
the feed-forward and the simulation; and the switch times of short profiles (issue 14,
items 14 and 18)."""

from __future__ import annotations

import copy
import pickle
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import make_interp_spline

import hexapod
from hexapod import tables, trajectory

_ZERO = np.zeros(6)
AT_REST = ([(1, _ZERO), (2, _ZERO)], [(1, _ZERO), (2, _ZERO)])
"""scipy's end conditions for q' = q'' = 0 at both ends (per coordinate)."""


def _samples(n: int, t0: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """A wavy motion about the default machine's home at uneven times from `t0`."""
    rng = np.random.default_rng(14)
    t = t0 + np.concatenate([[0.0], np.cumsum(rng.uniform(0.05, 0.15, n - 1))])
    x = (t - t0) / (t[-1] - t0)
    bump = np.sin(np.pi * x)[:, None] ** 2
    wave = np.column_stack([np.sin(2.0 * np.pi * (k + 1) * x + k) for k in range(6)])
    amp = np.array([0.02, 0.015, 0.01, 0.03, 0.02, 0.04])
    home = np.asarray(hexapod.Machine.ingersoll().home)
    return t, home + amp * bump * (1.0 + 0.5 * wave)


def test_the_spline_is_scipys_quintic_at_rest_at_both_ends() -> None:
    for t0 in (0.0, 100.0):
        t, q = _samples(30, t0)
        traj = trajectory.from_samples(t, q)
        assert traj.duration == t[-1] - t0
        assert traj.switch_times.shape == (0,)  # C4: the jerk does not jump inside
        ref = make_interp_spline(t - t0, q, k=5, bc_type=AT_REST)
        tt = np.concatenate([np.linspace(0.0, traj.duration, 1001)[:-1], t[1:-1] - t0])
        mine = traj.sample(tt)
        # scipy's B-spline gives the jerk near the ends (its repeated end knots) to ~5e-11;
        # an exact rational solve of this case puts ours within 2e-14 there.
        for nu, tol in enumerate((1e-12, 1e-12, 1e-12, 2e-10)):
            want = ref(tt, nu)
            scale = np.max(np.abs(want))
            np.testing.assert_allclose(mine[nu], want, rtol=0, atol=tol * scale, err_msg=nu)
        # The end, from before: at rest, zero acceleration, the last sample.
        end = traj.sample(traj.duration, side="before")
        np.testing.assert_allclose(end[0], q[-1], rtol=0, atol=1e-15)
        assert np.max(np.abs(end[1])) < 1e-14 and np.max(np.abs(end[2])) < 1e-13
        np.testing.assert_allclose(end[3], ref(traj.duration, 3), rtol=1e-10)


def test_it_interpolates_the_samples_exactly_and_rests_outside() -> None:
    t, q = _samples(40)
    traj = trajectory.from_samples(t, q)
    assert np.array_equal(traj.sample(t)[0], q)
    q0, qd0, qdd0, qddd0 = traj.sample(0.0)
    assert np.array_equal(q0, q[0]) and not qd0.any() and not qdd0.any() and qddd0.any()
    assert not traj.sample(0.0, side="before")[3].any()
    after = traj.sample(np.array([traj.duration, traj.duration + 1.0]))
    assert np.array_equal(after[0], [q[-1], q[-1]])
    assert not any(a.any() for a in after[1:])
    assert np.array_equal(traj.sample(-1.0)[0], q[0])


def test_bad_samples_are_named_with_their_index() -> None:
    t, q = _samples(5)
    cases: list[tuple[object, object, str, str]] = [
        (t[:1], q[:1], "t", "at least 2 samples, got 1"),
        (t, q[:4], "q", "has 4 poses for 5 times"),
        (t[[0, 1, 3, 2, 4]], q, "t", r"t\[3\] = .* is not greater than t\[2\]"),
        (t[[0, 1, 1, 2, 3]], q, "t", r"t\[2\] = .* is not greater than t\[1\]"),
        (np.where(np.arange(5) == 3, np.nan, t), q, "t", r"\[3\] is not finite"),
        (t, np.where(np.arange(30).reshape(5, 6) == 16, np.inf, q), "q", r"q\[2\] is not finite"),
        (1.0, q, "t", "shape \\(N,\\)"),
        (t.reshape(5, 1), q, "t", "shape \\(N,\\)"),
        (t, q[0], "q", "shape \\(N, 6\\)"),
        (t, q[:, :5], "q", "shape \\(6,\\) or \\(N, 6\\), got \\(5, 5\\)"),
    ]
    for tt, qq, argument, message in cases:
        with pytest.raises(hexapod.HexapodError, match=message) as e:
            trajectory.from_samples(tt, qq)  # type: ignore[arg-type]
        assert e.value.argument == argument, message


def test_chains_through_samples_join_at_rest() -> None:
    t, q = _samples(20)
    traj = trajectory.from_samples(t, q)
    chain = trajectory.dwell(q[0], 0.5).then(traj).then(trajectory.dwell(q[-1], 0.3))
    t1 = 0.5 + traj.duration
    np.testing.assert_array_equal(chain.switch_times, [0.5, t1])
    assert chain.duration == t1 + 0.3
    for tj, moving in ((0.5, "after"), (t1, "before")):
        resting = "before" if moving == "after" else "after"
        m, r = chain.sample(tj, side=moving), chain.sample(tj, side=resting)  # type: ignore[arg-type]
        for k in range(3):  # q, qd, qdd continuous: from rest, with zero acceleration
            np.testing.assert_allclose(m[k], r[k], rtol=0, atol=1e-13)
        assert np.abs(m[3]).max() > 1e-3 and not r[3].any()  # the jerk jumps
    s = np.linspace(0.0, traj.duration, 101)
    np.testing.assert_allclose(chain.sample(0.5 + s)[0], traj.sample(s)[0], rtol=0, atol=1e-12)
    with pytest.raises(hexapod.HexapodError, match=r"^other: starts"):
        traj.then(trajectory.dwell(q[0] + 0.01, 1.0))


def test_a_sampled_trajectory_pickles_bit_for_bit() -> None:
    t, q = _samples(50)
    mine = q.copy()
    traj = trajectory.from_samples(t, mine)
    mine[:] = 0.0  # the trajectory and its recipe keep their own copy
    chain = trajectory.dwell(q[0], 0.25).then(traj.then(trajectory.dwell(q[-1], 0.5)))
    for tr in (traj, chain):
        times = np.concatenate([np.linspace(-0.1, tr.duration + 0.1, 777), t, tr.switch_times])
        for back in (pickle.loads(pickle.dumps(tr)), copy.deepcopy(tr)):
            assert back.duration == tr.duration
            np.testing.assert_array_equal(back.switch_times, tr.switch_times)
            for side in ("before", "after"):
                for x, y in zip(tr.sample(times, side), back.sample(times, side), strict=True):
                    np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(traj)).sample(t)[0], q)


def test_feedforward_and_simulation_follow_the_samples() -> None:
    """Open loop on the default machine: the feed-forward of the spline drives the platform
    along it to the integration error, from rest, with a current that does not jump."""
    m = hexapod.Machine.ingersoll()
    t, q = _samples(25)
    traj = trajectory.from_samples(t, q)
    # From rest: the current at the start is the one that holds the first pose.
    start = m.feedforward(traj, 0.0, side="after").current
    hold = m.feedforward(trajectory.dwell(q[0], 1.0), 0.0).current
    np.testing.assert_allclose(start, hold, rtol=1e-12)
    # No switch times, no Dirac impulse: current and voltage are continuous at the knots.
    inner = t[1:-1]
    before = m.feedforward(traj, inner, side="before")
    after = m.feedforward(traj, inner, side="after")
    np.testing.assert_allclose(before.current, after.current, rtol=0, atol=1e-12)
    np.testing.assert_allclose(before.voltage, after.voltage, rtol=0, atol=1e-10)
    errs = []
    for dt in (2e-3, 1e-3):
        r = m.simulate(traj.duration, dt, traj, record_every=5)
        assert r.status == "ok", r.message
        errs.append(float(np.max(np.abs(r.q - traj.sample(r.t)[0]))))
    # Measured: 4.1e-10 m at 2 ms, 1.8e-11 m at 1 ms (and 1.2e-12 m at 0.5 ms).
    assert errs[1] < 1e-10, errs
    assert errs[0] / errs[1] > 12.0, errs  # fourth order: the knots cost no order


def test_from_csv_reads_columns_by_name(tmp_path: Path) -> None:
    t, q = _samples(12)
    want = trajectory.from_samples(t, q)
    tt = np.linspace(0.0, want.duration, 57)
    named = tmp_path / "poses.csv"
    # Any case and order, an alias for t and the angles' names, a column not needed.
    lines = ["# exported by hand", "Z,time,x,Y,psi,Theta,PHI,feed"]
    lines += [
        ",".join(f"{x:.17g}" for x in (r[2], s, r[0], r[1], r[5], r[4], r[3], 1.0))
        for s, r in zip(t, q, strict=True)
    ]
    named.write_text("\n".join(lines) + "\n")
    plain = tmp_path / "plain.csv"
    body = "".join(",".join(f"{x:.17g}" for x in [s, *r]) + "\n" for s, r in zip(t, q, strict=True))
    plain.write_text(body)
    for path in (named, plain, str(plain)):
        got = trajectory.from_csv(path)
        for x, y in zip(got.sample(tt), want.sample(tt), strict=True):
            np.testing.assert_array_equal(x, y)
    # Roll, pitch, yaw for a machine in "xyz".
    d = hexapod.Machine.ingersoll().to_dict()
    d["orientation"] = "xyz"
    desk = hexapod.Machine.from_dict(d)
    rpy = tmp_path / "rpy.csv"
    rpy.write_text("t,X,Y,Z,roll,pitch,yaw\n" + body)
    got = trajectory.from_csv(rpy, desk)
    np.testing.assert_array_equal(got.sample(tt)[0], want.sample(tt)[0])
    with pytest.raises(tables.TableError, match="no column a1"):
        trajectory.from_csv(rpy)  # roll is no name of a z-x-z angle
    # In mm and degrees: the same trajectory, to the rounding of the conversion.
    mm = tmp_path / "mm.csv"
    q_mm = np.column_stack([q[:, :3] * 1e3, np.degrees(q[:, 3:])])
    mm.write_text(
        "t,X,Y,Z,a1,a2,a3\n"
        + "".join(
            ",".join(f"{x:.17g}" for x in [s, *r]) + "\n" for s, r in zip(t, q_mm, strict=True)
        )
    )
    got = trajectory.from_csv(mm, units="mm", degrees=True)
    np.testing.assert_allclose(got.sample(t)[0], q, rtol=1e-15, atol=1e-16)
    inch = trajectory.from_csv(plain, units="in").sample(t)[0]
    np.testing.assert_allclose(inch[:, :3], q[:, :3] * 0.0254, rtol=1e-15)
    assert np.array_equal(inch[:, 3:], q[:, 3:])
    with pytest.raises(hexapod.HexapodError, match=r"^units: expected one of m, mm, in") as e:
        trajectory.from_csv(plain, units="ft")
    assert e.value.argument == "units"


def test_from_csv_refuses_what_is_not_a_motion(tmp_path: Path) -> None:
    path = tmp_path / "bad.csv"
    cases = [
        (
            "t,X,Y,Z,a1,a2,a3\n0,0,0,0,0,0,0\n1,1,0,0,0,0,0\n1,2,0,0,0,0,0\n",
            r"line 4: column t: the times must increase, got 1.0 then 1.0$",
        ),
        ("t,X,Y,Z,a1,a2,a3\n0,0,0,0,0,0,0\n", "at least 2 rows"),
        ("t,X,Y,Z,a1,a2\n0,0,0,0,0,0\n1,0,0,0,0,0\n", "no column a3"),
        ("t,l1,l2,l3,l4,l5,l6\n0,1,1,1,1,1,1\n", "the columns of strut lengths"),
        ("t,X,Y,Z,a1,a2,a3\n0,0,0,0,nan,0,0\n1,0,0,0,0,0,0\n", "line 2: column a1 is not finite"),
    ]
    for text, message in cases:
        path.write_text(text)
        with pytest.raises(tables.TableError, match=message) as e:
            trajectory.from_csv(path)
        assert str(path) in str(e.value)
    path.write_bytes(b"\xff\xfe\x00t")
    with pytest.raises(tables.TableError, match="not a text file"):
        trajectory.from_csv(path)
    with pytest.raises(FileNotFoundError):
        trajectory.from_csv(tmp_path / "missing.csv")


def test_short_profiles_have_one_switch_time_per_phase_boundary() -> None:
    """Issue 14, item 18: no two switch times a rounding apart."""
    a = np.array([0.0, 0.3, 0.0, 0.0, -1.5, 0.0])
    along_x = np.eye(6)[0]
    tri = trajectory.line(a, a + 0.05 * along_x, 1.0, 1.0)
    np.testing.assert_allclose(tri.switch_times, [np.sqrt(0.05)], rtol=1e-15)
    tri = trajectory.line(a, a + 0.5 * along_x, 1.0, 1.0)
    np.testing.assert_allclose(tri.switch_times, [np.sqrt(0.5)], rtol=1e-15)
    # Double-S (a = 1, j = 20): no cruise; no holds; neither.
    for speed, length, count in ((0.2, 0.03, 5), (0.04, 1.0, 4), (0.2, 1e-3, 3)):
        tr = trajectory.line(a, a + length * along_x, speed, 1.0, 20.0)
        assert len(tr.switch_times) == count, (speed, length, tr.switch_times)
        assert np.all(np.diff(tr.switch_times) > 1e-12)
