"""Section 10 through Python: `friction=True` on every dynamics method, its errors, the
machine file's `[friction]` keys, the simulation with friction, and the Fig. 10 study with
its reading of the paper. (The numbers are compared with the independent oracle in
test_oracle_friction.py.)"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import hexapod
from hexapod import trajectory
from hexapod.cli import main
from hexapod.studies import COMPONENTS
from hexapod.studies import friction as fstudy
from paper import JOINT_CODES


def _states(m: hexapod.Machine, n: int, seed: int, slow: bool = False):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    q = np.asarray(m.home) + rng.uniform(-1, 1, (n, 6)) * [0.1, 0.1, 0.1, 0.2, 0.2, 0.2]
    qd = rng.uniform(-1, 1, (n, 6)) * (1e-3 if slow else 0.3)
    qdd = rng.uniform(-1, 1, (n, 6)) * 2.0
    return q, qd, qdd


def _with_table(m: hexapod.Machine, **table: float) -> hexapod.Machine:
    d = m.to_dict()
    d["friction"] = {**d["friction"], **table}
    return hexapod.Machine.from_dict(d)


@pytest.mark.parametrize("joints", JOINT_CODES)
def test_dissipation_and_the_power_the_actuators_supply(joints: str) -> None:
    """At every ball tau . omega_r <= 0, and (F - F0) . ldot = -P_friction >= 0, on 1000
    random states per joint code (a fifth of them slow, within the slip band)."""
    m = hexapod.Machine.ingersoll(joints)
    q, qd, qdd = _states(m, 800, 1)
    q2, qd2, qdd2 = _states(m, 200, 2, slow=True)
    q, qd, qdd = np.vstack([q, q2]), np.vstack([qd, qd2]), np.vstack([qdd, qdd2])
    f0 = m.inverse_dynamics(q, qd, qdd)
    ldot = np.einsum("nij,nj->ni", m.jacobian_inv(q), qd)
    worst = 0.0
    for k in range(len(q)):
        d = m.inverse_dynamics_details(q[k], qd[k], qdd[k], friction=True)
        for tau, w in (("friction_platform", "slip_platform"), ("friction_base", "slip_base")):
            p = np.sum(getattr(d, tau) * getattr(d, w), axis=1)
            bound = (
                1e-13
                * np.linalg.norm(getattr(d, tau), axis=1)
                * np.linalg.norm(getattr(d, w), axis=1)
            )
            assert np.all(p <= bound), (k, p)
        supplied = float((d.F - f0[k]) @ ldot[k])
        scale = float(np.abs(d.F) @ np.abs(ldot[k])) + 1e-9
        worst = max(worst, abs(supplied + d.friction_power) / scale)
        assert d.friction_power <= 0.0 and supplied >= -1e-9 * scale
    assert worst < 1e-9, worst


@pytest.mark.parametrize("joints", JOINT_CODES)
def test_fd_of_id_batches_and_the_details(joints: str) -> None:
    m = hexapod.Machine.ingersoll(joints)
    q, qd, qdd = _states(m, 300, 3)
    f = m.inverse_dynamics(q, qd, qdd, friction=True)
    back = m.forward_dynamics(q, qd, f, friction=True)
    assert np.max(np.abs(back - qdd)) <= 1e-9 * (1 + np.max(np.abs(qdd)))
    tau = m.cartesian_forces(q, qd, qdd, friction=True)
    back = m.forward_dynamics_cartesian(q, qd, tau, friction=True)
    assert np.max(np.abs(back - qdd)) <= 1e-9 * (1 + np.max(np.abs(qdd)))
    # A batch is the loop over its rows, to the bit; friction changes the numbers.
    for k in range(0, 300, 37):
        d = m.inverse_dynamics_details(q[k], qd[k], qdd[k], friction=True)
        assert np.array_equal(d.F, f[k]) and np.array_equal(d.tau, tau[k])
        assert np.array_equal(m.inverse_dynamics(q[k], qd[k], qdd[k], friction=True), f[k])
        for key in ("friction_platform", "friction_base", "slip_platform", "slip_base"):
            assert getattr(d, key).shape == (6, 3)
        assert d.axial_residual.shape == (6,) and d.T_f.shape == (6,)
        assert isinstance(d.iterations, int) and 1 <= d.iterations <= 8
        assert 0.0 <= d.reaction_change <= 1e-10
        # U joints are frictionless and carry the axial moment: no residual.
        for i, code in enumerate(m.joints):
            if code[0] == "U":
                assert not np.any(d.friction_base[i])
            if code[1] == "U":
                assert not np.any(d.friction_platform[i])
            if code != "SS":
                assert d.axial_residual[i] == 0.0
        # T_f = tau - tau0 (eq. 108), and the same by virtual work from the slips alone.
        tau0 = m.cartesian_forces(q[k], qd[k], qdd[k])
        np.testing.assert_allclose(d.T_f, tau[k] - tau0, rtol=0, atol=1e-9 * np.abs(tau).max())
        g_a = np.stack(
            [
                m.inverse_dynamics_details(q[k], e, np.zeros(6), True).slip_platform
                for e in np.eye(6)
            ],
            axis=-1,
        )
        g_b = np.stack(
            [m.inverse_dynamics_details(q[k], e, np.zeros(6), True).slip_base for e in np.eye(6)],
            axis=-1,
        )
        virtual = -np.einsum("ixj,ix->j", g_a, d.friction_platform) - np.einsum(
            "ixj,ix->j", g_b, d.friction_base
        )
        np.testing.assert_allclose(virtual, d.T_f, rtol=0, atol=1e-9 * np.abs(tau).max())
    assert np.max(np.abs(f - m.inverse_dynamics(q, qd, qdd))) > 1.0


def test_mu_zero_and_friction_off_give_the_frictionless_numbers_to_the_bit() -> None:
    m = hexapod.Machine.ingersoll()
    z = _with_table(m, coefficient=0.0)
    q, qd, qdd = _states(m, 50, 4)
    f0 = m.inverse_dynamics(q, qd, qdd)
    assert np.array_equal(m.inverse_dynamics(q, qd, qdd, friction=False), f0)
    assert np.array_equal(z.inverse_dynamics(q, qd, qdd, friction=True), f0)
    assert np.array_equal(
        z.forward_dynamics(q, qd, f0, friction=True), m.forward_dynamics(q, qd, f0)
    )
    x = np.hstack([q, qd, np.full((50, 6), 2.0)])
    v = np.full((50, 6), 3.0)
    assert np.array_equal(z.state_derivative(x, v, friction=True), m.state_derivative(x, v))
    d0 = m.inverse_dynamics_details(q[0], qd[0], qdd[0])
    d1 = z.inverse_dynamics_details(q[0], qd[0], qdd[0], friction=True)
    rigid = ("F", "tau", "f_normal", "f_axial", "u_moment", "u_normal", "reaction_platform")
    rigid += ("reaction_base", "strut_omega", "strut_alpha", "part1_acceleration")
    for key in (*rigid, "part2_acceleration"):
        assert np.array_equal(getattr(d0, key), getattr(d1, key)), key
    assert not np.any(d1.friction_platform) and not np.any(d1.friction_base)
    # The frictionless details are as before: no friction attributes.
    assert d0.friction_platform is None and d0.T_f is None and d0.iterations is None
    tr = trajectory.tilted_circle("scurve")
    t = np.linspace(0, 2, 9)
    assert np.array_equal(z.feedforward(tr, t, friction=True).voltage, m.feedforward(tr, t).voltage)


def test_missing_table_and_non_convergence_are_errors_that_say_so() -> None:
    d = hexapod.Machine.ingersoll().to_dict()
    del d["friction"]
    bare = hexapod.Machine.from_dict(d)
    q = np.asarray(bare.home)
    z = np.zeros(6)
    x = np.concatenate([q, z, z])
    tr = trajectory.tilted_circle("scurve")
    calls = {
        "inverse_dynamics": lambda: bare.inverse_dynamics(q, z, z, friction=True),
        "cartesian_forces": lambda: bare.cartesian_forces(q, z, z, friction=True),
        "inverse_dynamics_details": lambda: bare.inverse_dynamics_details(q, z, z, friction=True),
        "forward_dynamics": lambda: bare.forward_dynamics(q, z, z, friction=True),
        "state_derivative": lambda: bare.state_derivative(x, z, friction=True),
        "feedforward": lambda: bare.feedforward(tr, 0.5, friction=True),
        "simulate": lambda: bare.simulate(0.01, 1e-3, tr, friction=True),
    }
    for method, call in calls.items():
        with pytest.raises(hexapod.MissingTableError) as e:
            call()
        assert e.value.table == "[friction]" and e.value.method == method, method
    bare.inverse_dynamics(q, z, z)  # frictionless still works
    # A fixed point stopped at its cap: the count and the last change, never a result.
    capped = _with_table(hexapod.Machine.ingersoll(), max_iterations=1)
    qd = np.array([0.2, -0.1, 0.15, 0.2, -0.3, 0.1])
    with pytest.raises(hexapod.NotConvergedError) as e:
        capped.inverse_dynamics(q, qd, z, friction=True)
    assert e.value.iterations == 1 and 1e-10 < e.value.residual < 1e-1
    assert "joint friction" in str(e.value) and "max_iterations" in str(e.value)
    with pytest.raises(hexapod.NotConvergedError) as e:
        capped.inverse_dynamics(np.vstack([q, q]), np.vstack([z, qd]), np.zeros((2, 6)), True)
    assert e.value.row == 1  # the first row is at rest: no slip, converged at once


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("coefficient", -0.1, ">= 0"),
        ("ball_radius", 0.0, "> 0"),
        ("slip_band", 0.0, "> 0"),
        ("slip_band", float("nan"), "not finite"),
        ("tolerance", 1.0, "< 1"),
        ("tolerance", -1e-10, "> 0"),
        ("max_iterations", 0, "1 to 1000"),
        ("max_iterations", 5000, "1 to 1000"),
        ("bogus", 1.0, "bogus"),
    ],
)
def test_bad_friction_tables_name_the_key(key: str, value: float, message: str) -> None:
    d = hexapod.Machine.ingersoll().to_dict()
    d["friction"][key] = value
    with pytest.raises(hexapod.MachineFileError) as e:
        hexapod.Machine.from_dict(d)
    assert f"friction.{key}" in str(e.value) and message in str(e.value)


def test_the_optional_friction_keys_and_their_defaults(tmp_path: Path) -> None:
    d = hexapod.Machine.ingersoll().to_dict()
    d["friction"] = {"coefficient": 0.2, "ball_radius": 0.03}
    m = hexapod.Machine.from_dict(d)
    assert m.friction == {
        "coefficient": 0.2,
        "ball_radius": 0.03,
        "slip_band": 1e-3,
        "tolerance": 1e-10,
        "max_iterations": 50,
    }
    d["friction"].update(slip_band=0.01, tolerance=1e-12, max_iterations=80)
    m = hexapod.Machine.from_dict(d)
    path = tmp_path / "m.toml"
    m.to_toml(path)
    assert hexapod.Machine.from_toml(path).friction == m.friction
    # The band is the machine's: outside it the torque is the Coulomb one, whatever the
    # band; inside it, smaller (the exact x (2 - x) is compared with the oracle).
    q = np.asarray(m.home)
    w = np.array([0.3, -0.5, 0.2, 0.6, -0.4, 0.3])
    wide, narrow = m, _with_table(m, slip_band=1e-6)
    fast = [x.inverse_dynamics_details(q, w, np.zeros(6), friction=True) for x in (wide, narrow)]
    assert np.min(np.linalg.norm(fast[0].slip_base, axis=1)) > 0.01
    assert np.array_equal(fast[0].F, fast[1].F)
    slow = [
        x.inverse_dynamics_details(q, w * 1e-2, np.zeros(6), friction=True) for x in (wide, narrow)
    ]
    assert np.max(np.linalg.norm(slow[0].slip_base, axis=1)) < 0.01
    small, full = (np.linalg.norm(s.friction_base, axis=1) for s in slow)
    assert np.all(small < 0.5 * full)


def test_feedforward_and_simulation_with_friction() -> None:
    m = hexapod.Machine.ingersoll()
    tr = trajectory.tilted_circle("scurve")
    t = np.linspace(0.05, tr.duration - 0.05, 40)
    ff = m.feedforward(tr, t, friction=True)
    assert set(ff.components) == {*COMPONENTS, "friction"}
    assert "friction" not in m.feedforward(tr, t).components
    total = sum(ff.components.values())
    k_a = m.actuator_model().K_a
    np.testing.assert_allclose(
        total, ff.motor_torque / k_a, rtol=0, atol=1e-9 * np.abs(total).max()
    )
    np.testing.assert_allclose(
        ff.force, m.inverse_dynamics(ff.q, ff.qd, ff.qdd, friction=True), rtol=0, atol=1e-9
    )
    np.testing.assert_allclose(
        ff.components["friction"], ff.force - m.feedforward(tr, t).force, rtol=0, atol=1e-9
    )
    # The friction feed-forward tracks the friction plant; the frictionless one does not.
    exact = m.simulate(1.0, 1e-3, tr, friction=True)
    err = np.max(np.abs(exact.q[:, :3] - tr.sample(exact.t)[0][:, :3]))
    assert exact.status == "ok" and err <= 1e-9, err
    open_loop = m.simulate(1.0, 1e-3, tr, friction=True, feedforward_friction=False)
    err = np.max(np.abs(open_loop.q[:, :3] - tr.sample(open_loop.t)[0][:, :3]))
    assert 1e-3 < err < 1e-2, err  # 1.7 mm after one second
    with pytest.raises(hexapod.HexapodError, match="feedforward_friction"):
        m.simulate(0.01, 1e-3, np.zeros((10, 6)), feedforward_friction=True)
    # The record's voltage is the friction feed-forward's.
    np.testing.assert_allclose(
        exact.voltage[:-1], m.feedforward(tr, exact.t[:-1], friction=True).voltage, atol=1e-9
    )


@pytest.fixture(scope="module")
def fig10() -> fstudy.FrictionStudy:
    return fstudy.friction_study(hexapod.Machine.ingersoll(), samples=401)


def test_fig10_and_the_papers_reading(fig10: fstudy.FrictionStudy) -> None:
    """The paper: friction raises the forces where the platform moves up and lowers them
    where it moves down, by up to about 0.3 kN. On the default machine (mu 0.1, 0.025 m
    balls) the change is tens of newtons, the aggregate statement holds at every sample and
    the per-strut one does not: it holds on struts 2 and 3, is reversed on struts 1 and 4."""
    r = fig10
    assert np.all((r.peak > 20.0) & (r.peak < 60.0)), r.peak
    assert np.all(r.friction_power <= 0.0)
    assert np.all(r.supplied_power >= 0.0)
    scale = np.sum(np.abs(r.force_friction) * np.abs(r.ldot), axis=1)
    assert np.all(np.abs(r.supplied_power + r.friction_power) <= 1e-9 * scale)
    verdicts = [fstudy.reading(a, b) for a, b in zip(r.raised_up, r.lowered_down, strict=True)]
    assert verdicts == ["reversed", "holds", "holds", "reversed", "unclear", "unclear"], verdicts
    # Clear of the thresholds (2/3, 1/3), so that the verdicts are no accident of sampling.
    both = np.stack([r.raised_up, r.lowered_down])
    assert np.all(both[:, [1, 2]] > 2 / 3 + 0.02) and np.all(both[:, [0, 3]] < 1 / 3 - 0.05), both
    # The working part of the torques (along each slip axis) carries the change.
    assert np.all(np.max(np.abs(r.working - r.difference), axis=0) < 0.1 * r.peak)
    assert int(r.iterations.max()) <= 8 and np.median(r.iterations) <= 6
    # The paper's 0.3 kN needs balls of about 0.2 m, or mu of about 1.6.
    assert 0.15 < r.ball_radius_for_paper < 0.25
    assert abs(r.peak_at_that_radius - 300.0) < 15.0
    assert 1.2 < r.coefficient_for_paper < 2.0


def test_the_study_needs_no_actuator_table() -> None:
    d = hexapod.Machine.ingersoll().to_dict()
    del d["actuator"]
    r = fstudy.friction_study(hexapod.Machine.from_dict(d), samples=21)
    assert r.force_friction.shape == (21, 6)


def test_the_study_runs_on_a_small_machine_without_the_papers_comparison() -> None:
    """On the desk machine the paper's 0.3 kN is not the question (issue 14, item 9): the
    comparison and its reruns are skipped, said so, and the study itself stands."""
    m = hexapod.Machine.example("desk")
    r = fstudy.friction_study(m, samples=41, radius=0.02)
    assert r.papers_setup is not None  # the reason it is not the paper's setup
    assert np.isnan(r.ball_radius_for_paper) and np.isnan(r.peak_at_that_radius)
    assert np.isnan(r.coefficient_for_paper)
    assert np.all(np.isfinite(r.difference)) and r.iterations.max() < 20
    text = fstudy.format_summary(r)
    assert "the paper's 0.3 kN is not tested" in text and "needs a ball radius" not in text


def test_study_friction_on_the_command_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "fig10"
    code = main(["study", "friction", "--samples", "101", "--out", str(out)])
    text, err = capsys.readouterr()
    assert code == 0, err
    header = (out / "fig10.csv").read_text().splitlines()[0].split(",")
    assert header == fstudy.csv_columns()
    table = np.loadtxt(out / "fig10.csv", delimiter=",", skiprows=1)
    assert table.shape == (101, len(header))
    col = {name: table[:, k] for k, name in enumerate(header)}
    d = np.column_stack([col[f"F_{k}"] - col[f"F0_{k}"] for k in range(1, 7)])
    np.testing.assert_allclose(d, np.column_stack([col[f"dF_{k}"] for k in range(1, 7)]), atol=1e-9)
    for phrase in (
        "Largest change",
        "Paper's reading",
        "verdict",
        "iterations per sample",
        "0.3 kN",
    ):
        assert phrase in text
    # Overrides, and the errors.
    code = main(["study", "friction", "--samples", "21", "--coefficient", "0", "--out", str(out)])
    text, _ = capsys.readouterr()
    assert code == 0 and "mu = 0," in text
    assert np.all(np.loadtxt(out / "fig10.csv", delimiter=",", skiprows=1)[:, 15:21] == 0.0)
    assert main(["study", "friction", "--coefficient", "-1", "--out", str(out)]) == 2
    assert "--coefficient" in capsys.readouterr().err
    d = hexapod.Machine.ingersoll().to_dict()
    del d["friction"]
    path = tmp_path / "bare.toml"
    hexapod.Machine.from_dict(d).to_toml(path)
    assert main(["study", "friction", "--machine", str(path), "--out", str(out)]) == 2
    assert "[friction]" in capsys.readouterr().err
    code = main(
        [
            "study",
            "friction",
            "--machine",
            str(path),
            "--coefficient",
            "0.1",
            "--ball-radius",
            "0.025",
            "--samples",
            "21",
            "--out",
            str(out),
        ]
    )
    assert code == 0
