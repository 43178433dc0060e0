"""General machines (issue 6): a Z-up desk machine in two conventions, the derived home pose,
forward kinematics through the z-x-z singular set, a general 6-6 geometry with several assembly
modes, optional tables and the `home` key. Poses and lengths are computed here from the
geometry; the library is not compared with itself where an independent value exists."""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import hexapod
import oracle
from paper import Q0_TABLE3, Q_EQ30, Q_HOME, fk_table_iii

DESK_TOML = Path(__file__).resolve().parents[1] / "crates/hexa-core/machines/desk.toml"


def desk(orientation: str = "xyz", **changes: Any) -> hexapod.Machine:
    """The desk machine of examples/, optionally in another convention or with changed keys."""
    d = hexapod.Machine.from_toml(DESK_TOML).to_dict()
    d["orientation"] = orientation
    d.pop("home", None)
    d.update(changes)
    return hexapod.Machine.from_dict(d)


def lengths_of(m: hexapod.Machine, position: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """Strut lengths |p + R a_i - b_i| of one pose (3,), (3, 3) or a batch (N, 3), (N, 3, 3)."""
    r = np.einsum("...jk,ik->...ij", rot, m.platform_points)
    return np.linalg.norm(np.asarray(position)[..., None, :] + r - m.base_points, axis=-1)


def pose_error(
    position: np.ndarray, rot: np.ndarray, true_p: np.ndarray, true_r: np.ndarray
) -> tuple[float, float]:
    return float(np.max(np.abs(position - true_p))), float(np.max(np.abs(rot - true_r)))


def minimal_rotation(u: np.ndarray) -> np.ndarray:
    """The rotation nearest the identity that takes e_z to the unit vector u (Rodrigues)."""
    k = np.cross([0.0, 0.0, 1.0], u)
    c = float(u[2])
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + kx + kx @ kx / (1.0 + c)


def expected_home(m: hexapod.Machine) -> tuple[np.ndarray, np.ndarray, float]:
    """(position, rotation, signed distance along up) of the derived home, from its definition:
    z axis up, point centroid on the line through the base centroid along up, mean strut
    length mid-stroke, below the base when (base centroid . up) > 0, above otherwise."""
    g = m.gravity
    up = -g / np.linalg.norm(g) if np.linalg.norm(g) > 0 else np.array([0.0, 0.0, 1.0])
    rot = minimal_rotation(up)
    cb = m.base_points.mean(axis=0)
    ca = m.platform_points.mean(axis=0)
    sign = -1.0 if cb @ up > 0 else 1.0
    w = cb + (m.platform_points - ca) @ rot.T - m.base_points
    target = 0.5 * (m.stroke[0] + m.stroke[1])

    def mean_length(d: float) -> float:
        return float(np.mean(np.linalg.norm(w + sign * d * up, axis=1)))

    # The mean length is convex in d and below the target at d = 0: one root with d > 0.
    assert mean_length(0.0) < target
    lo, hi = 0.0, 10.0 * m.stroke[1]
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if mean_length(mid) < target else (lo, mid)
    d = 0.5 * (lo + hi)
    centroid = cb + sign * d * up
    return centroid - rot @ ca, rot, sign * d


# --- the derived home pose -------------------------------------------------------------------


def _ingersoll_without_home(orientation: str) -> hexapod.Machine:
    d = hexapod.Machine.ingersoll().to_dict()
    d.pop("home", None)
    d["orientation"] = orientation
    return hexapod.Machine.from_dict(d)


HOME_CASES = {
    "desk xyz": lambda: desk("xyz"),
    "desk ZXZ": lambda: desk("ZXZ"),
    "desk tilted gravity": lambda: desk("xyz", gravity=[0.6, -0.4, -9.7]),
    "desk ZYX, no gravity": lambda: desk("ZYX", gravity=[0.0, 0.0, 0.0]),
    "hanging Y-up ZXZ": lambda: _ingersoll_without_home("ZXZ"),
    "hanging Y-up xyz": lambda: _ingersoll_without_home("xyz"),
}


@pytest.mark.parametrize("name", list(HOME_CASES))
def test_derived_home(name: str) -> None:
    m = HOME_CASES[name]()
    home = m.home
    assert home.shape == (6,) and home.dtype == np.float64 and np.all(np.isfinite(home))
    position, rot, signed = expected_home(m)
    np.testing.assert_allclose(m.rotation(home), rot, rtol=0, atol=1e-12)
    np.testing.assert_allclose(home[:3], position, rtol=0, atol=1e-9)
    l = m.ik(home)
    np.testing.assert_allclose(l, lengths_of(m, home[:3], rot), rtol=0, atol=1e-12)
    assert abs(np.mean(l) - 0.5 * (m.stroke[0] + m.stroke[1])) < 1e-10
    hanging = name.startswith("hanging")
    assert (signed < 0) is hanging  # the Ingersoll platform hangs below its base
    if name.startswith("desk"):
        # Z up (or no gravity): horizontal, centred above the base, about 0.25 m up.
        if "tilted" not in name:
            np.testing.assert_allclose(m.rotation(home), np.eye(3), rtol=0, atol=1e-15)
            centroid = home[:3] + m.rotation(home) @ m.platform_points.mean(axis=0)
            np.testing.assert_allclose(
                centroid[:2], m.base_points.mean(axis=0)[:2], rtol=0, atol=1e-12
            )
            assert 0.2 < centroid[2] - m.base_points[:, 2].mean() < 0.3
        if name == "desk xyz":
            np.testing.assert_allclose(home[3:], 0.0, rtol=0, atol=1e-15)
    else:
        # z axis of the platform along +Y, the nearest such rotation to I is Rx(-pi/2).
        rx = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
        np.testing.assert_allclose(m.rotation(home), rx, rtol=0, atol=1e-12)
        assert home[1] < m.base_points[:, 1].min()
    # Derived homes are not written to the machine file.
    assert "home" not in m.to_dict() and "home =" not in m.to_toml_str()


def test_desk_example_file() -> None:
    m = hexapod.Machine.from_toml(DESK_TOML)
    assert m.orientation == "xyz" and m.name == "desk"
    np.testing.assert_array_equal(m.gravity, [0.0, 0.0, -9.81])
    tree = tomllib.loads(DESK_TOML.read_text())
    assert tree["orientation"] == "xyz" and "home" not in tree
    assert m.singularity(m.home).near_formulation_singularity is False
    assert desk("ZXZ").singularity(desk("ZXZ").home).near_formulation_singularity is True
    assert hexapod.Machine.from_toml_str(m.to_toml_str()) == m


# --- forward kinematics near home, through the z-x-z singular set ---------------------------


def near_home_poses(m: hexapod.Machine, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """n poses within +-2 cm, +-0.1 rad of home; every tenth exactly horizontal (R = I), and
    the first one home itself. Only poses with every length inside the stroke are kept."""
    rng = np.random.default_rng(seed)
    p = m.home[:3] + rng.uniform(-0.02, 0.02, (n, 3))
    rot = Rotation.from_euler("xyz", rng.uniform(-0.1, 0.1, (n, 3))).as_matrix()
    rot[::10] = np.eye(3)
    p[0] = m.home[:3]
    l = lengths_of(m, p, rot)
    lo, hi = m.stroke
    inside = np.all((l > lo + 1e-6) & (l < hi - 1e-6), axis=1)
    inside[0] = True
    return p[inside], rot[inside]


@pytest.mark.parametrize("seq", ["xyz", "ZXZ"])
def test_desk_fk_from_home_converges_near_home(seq: str) -> None:
    m = desk(seq)
    p, rot = near_home_poses(m, 1300, 21)
    assert len(p) >= 1000
    horizontal = np.all(rot == np.eye(3), axis=(1, 2))
    assert horizontal.sum() >= 100
    l = lengths_of(m, p, rot)
    worst = [0.0, 0.0]
    for k in range(len(p)):
        r = m.fk(l[k])
        assert r.converged is True, (seq, k, r)
        assert r.rotation.shape == (3, 3)
        e_p, e_r = pose_error(r.q[:3], r.rotation, p[k], rot[k])
        _, e_q = pose_error(r.q[:3], m.rotation(r.q), p[k], rot[k])
        worst = [max(worst[0], e_p), max(worst[1], e_r, e_q)]
    assert worst[0] <= 1e-9 and worst[1] <= 1e-9, worst
    # The batch: every row from home when asked, the same as the single calls.
    from_home = m.fk(l, guess=m.home)
    assert isinstance(from_home.converged, np.ndarray) and bool(np.all(from_home.converged))
    assert from_home.rotation.shape == (len(p), 3, 3)
    for k in (0, 1, 10, len(p) - 1):
        single = m.fk(l[k])
        np.testing.assert_array_equal(from_home.q[k], single.q)
        np.testing.assert_array_equal(from_home.rotation[k], single.rotation)
    # The default batch (warm starts along the rows) and the damped method.
    for r in (m.fk(l), m.fk(l, method="damped"), m.fk(l, guess=m.home, method="damped")):
        assert bool(np.all(r.converged))
        assert np.max(np.abs(r.q[:, :3] - p)) <= 1e-9
        assert np.max(np.abs(r.rotation - rot)) <= 1e-9
        assert np.max(np.abs(m.rotation(r.q) - rot)) <= 1e-9
        np.testing.assert_allclose(m.ik(r.q), l, rtol=0, atol=1e-9)
    if seq == "ZXZ":
        # The horizontal solutions lie on the singular set theta = 0 and are still exact.
        q_flat = from_home.q[horizontal]
        assert np.all(m.singularity(q_flat).formulation_margin < 1e-6)


def test_desk_fk_through_the_zxz_singular_set() -> None:
    """Guesses on one side of theta = 0, solutions on the other (and on it)."""
    m = desk("ZXZ")
    home = m.home
    for tilt in (-0.08, -0.01, 0.0, 0.01, 0.08):
        rot = Rotation.from_euler("xyz", [tilt, 0.5 * tilt, 0.0]).as_matrix()
        p = home[:3] + np.array([0.005, -0.01, 0.01])
        l = lengths_of(m, p, rot)
        for guess_tilt in (-0.05, 0.0, 0.05):
            guess = m.pose(home[:3], Rotation.from_euler("x", guess_tilt).as_matrix())
            r = m.fk(l, guess=guess)
            assert r.converged, (tilt, guess_tilt)
            e_p, e_r = pose_error(r.q[:3], m.rotation(r.q), p, rot)
            assert e_p <= 1e-9 and e_r <= 1e-9, (tilt, guess_tilt, e_p, e_r)


def test_euler_method_fails_on_the_zxz_singular_set() -> None:
    m = desk("ZXZ")
    home = m.home
    assert abs(math.sin(home[4])) < 1e-6  # the horizontal home is on theta = 0
    p = home[:3] + np.array([0.01, -0.005, 0.01])
    l = lengths_of(m, p, np.eye(3))
    try:
        r = m.fk(l, guess=np.r_[home[:3], 0.0, 0.0, 0.0], method="euler")
    except hexapod.SingularError:
        pass
    else:
        assert r.converged is False
    # Newton on the pose does not care.
    r = m.fk(l)
    assert r.converged and max(pose_error(r.q[:3], r.rotation, p, np.eye(3))) <= 1e-9
    # In xyz the same pose is far from the singular set: the paper's iteration converges.
    mx = desk("xyz")
    r = mx.fk(l, method="euler", guess=mx.home)
    assert r.converged and max(pose_error(r.q[:3], mx.rotation(r.q), p, np.eye(3))) <= 1e-9
    rot = Rotation.from_euler("xyz", [0.05, -0.07, 0.02]).as_matrix()
    r = mx.fk(lengths_of(mx, p, rot), method="euler")
    assert r.converged and max(pose_error(r.q[:3], r.rotation, p, rot)) <= 1e-9


# --- Table III: the paper's iteration by name ------------------------------------------------


def test_table_iii_with_the_euler_method(ss: hexapod.Machine) -> None:
    l = ss.ik(Q_EQ30)
    r = fk_table_iii(ss)
    # Iterate by iterate the same as the oracle's eq. 29.
    om = oracle.machine_from_dict(ss.to_dict())
    q, k, res, ohist = oracle.fk(om, l, Q0_TABLE3, tol=1e-6)
    assert k == 3
    np.testing.assert_allclose(r.history, np.array(ohist), rtol=0, atol=1e-12)
    assert abs(r.residual - res) < 1e-12
    np.testing.assert_allclose(r.rotation, oracle.rotation(*q[3:]), rtol=0, atol=1e-12)
    r2 = ss.fk(l, guess=Q0_TABLE3, tol=1e-2, history=True, method="euler")
    assert r2.iterations == 2
    # The default (Newton on the pose) reaches the same pose from the same guess.
    rn = ss.fk(l, guess=Q0_TABLE3)
    assert rn.converged
    true_r = Rotation.from_euler("ZXZ", Q_EQ30[3:]).as_matrix()
    assert max(pose_error(rn.q[:3], rn.rotation, Q_EQ30[:3], true_r)) <= 1e-9


# --- a general 6-6 geometry with several assembly modes ------------------------------------


def _disc(rng: np.random.Generator, radius: float) -> np.ndarray:
    # Not even planar: a planar base and platform would give every mode a mirror twin.
    rad = radius * np.sqrt(rng.uniform(0.05, 1.0, 6))
    ang = rng.uniform(0.0, 2 * math.pi, 6)
    z = rng.uniform(-0.2, 0.2, 6) * radius
    return np.column_stack([rad * np.cos(ang), rad * np.sin(ang), z])


def general_machine() -> hexapod.Machine:
    # Seed 5: eight real assembly modes of the lengths below are found from random guesses.
    rng = np.random.default_rng(5)
    d = hexapod.Machine.from_toml(DESK_TOML).to_dict()
    d["name"] = "general 6-6"
    d["orientation"] = "xyz"
    d.pop("home", None)
    d["base"]["points"] = _disc(rng, 1.0).tolist()
    d["platform"]["points"] = _disc(rng, 0.5).tolist()
    d["struts"]["length_min"] = 0.1
    d["struts"]["length_max"] = 5.0
    return hexapod.Machine.from_dict(d)


def _j1inv_cond(m: hexapod.Machine, position: np.ndarray, rot: np.ndarray) -> float:
    r = m.platform_points @ rot.T
    v = position + r - m.base_points
    n = v / np.linalg.norm(v, axis=1)[:, None]
    return float(np.linalg.cond(np.hstack([n, np.cross(r, n)])))


def test_general_6_6_assembly_modes() -> None:
    m = general_machine()
    true_p = np.array([0.1, -0.05, 0.7])
    true_r = Rotation.from_euler("xyz", [0.2, -0.1, 0.3]).as_matrix()
    l = lengths_of(m, true_p, true_r)
    assert np.all((l > 0.1) & (l < 5.0))
    rng = np.random.default_rng(67)
    n = 1500
    guesses = np.empty((n, 6))
    guesses[:, :2] = rng.uniform(-1.5, 1.5, (n, 2))
    guesses[:, 2] = rng.uniform(-2.0, 2.0, n)
    guesses[:, 3:] = Rotation.random(n, random_state=68).as_euler("xyz")
    modes: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []  # (q, p, R)
    for guess in guesses:
        try:
            r = m.fk(l, guess=guess, method="damped", max_iter=100, tol=1e-13, branch="any")
        except hexapod.HexapodError:
            continue
        if not r.converged:
            continue
        p, rot = r.q[:3], m.rotation(r.q)
        np.testing.assert_allclose(r.rotation, rot, rtol=0, atol=1e-14)
        assert np.max(np.abs(lengths_of(m, p, rot) - l)) < 1e-9  # a true solution
        key = np.r_[p, rot.ravel()]
        if all(np.max(np.abs(key - np.r_[mp, mr.ravel()])) > 1e-6 for _, mp, mr in modes):
            modes.append((r.q.copy(), p, rot))
    assert len(modes) >= 4, len(modes)
    assert any(max(pose_error(p, rot, true_p, true_r)) < 1e-9 for _, p, rot in modes)
    # Home's assembly mode is told apart from the others: the side of the base and the sign
    # of det J1^-1 (the mode of the true pose, home's neighbour, among them).
    home_mode = [m.fk(l, guess=q, tol=1e-13).branch_ok for q, _, _ in modes]
    assert any(home_mode) and not all(home_mode), home_mode
    # From a guess near each mode (a fifth of the distance to its nearest neighbour, at most
    # 0.05 m and rad), fk returns that mode, not a neighbour.
    checked = 0
    for q_mode, p_mode, r_mode in modes:
        # tol 1e-13 on the lengths gives <= cond * 1e-13 in the pose.
        if _j1inv_cond(m, p_mode, r_mode) > 1e3:
            continue
        checked += 1
        gap = min(max(pose_error(p_mode, r_mode, p, rot)) for _, p, rot in modes if p is not p_mode)
        spread = min(0.05, gap / 5)
        for seed in range(3):
            guess = q_mode + np.random.default_rng(seed).uniform(-spread, spread, 6)
            for method in ("newton", "damped"):
                r = m.fk(l, guess=guess, method=method, tol=1e-13, branch="any")
                assert r.converged, (method, q_mode)
                e_p, e_r = pose_error(r.q[:3], r.rotation, p_mode, r_mode)
                assert e_p <= 1e-9 and e_r <= 1e-9, (method, q_mode, e_p, e_r)
    assert checked >= 4


# --- optional tables -----------------------------------------------------------------------

MASS_KEYS = ("platform.mass", "platform.com", "platform.inertia", "struts.part1", "struts.part2")


def _without(d: dict[str, Any], *paths: str) -> dict[str, Any]:
    d = copy.deepcopy(d)
    for path in paths:
        *parents, last = path.split(".")
        node = d
        for k in parents:
            node = node[k]
        del node[last]
    return d


def desk_dict() -> dict[str, Any]:
    return hexapod.Machine.from_toml(DESK_TOML).to_dict()


def _assert_round_trips(m: hexapod.Machine, d: dict[str, Any]) -> None:
    assert m.to_dict() == d
    assert hexapod.Machine.from_dict(d) == m
    text = m.to_toml_str()
    back = hexapod.Machine.from_toml_str(text)
    assert back == m and back.to_toml_str() == text and back.to_dict() == d


def test_machine_without_actuator_and_friction() -> None:
    full = hexapod.Machine.from_toml(DESK_TOML)
    d = _without(desk_dict(), "actuator", "friction")
    m = hexapod.Machine.from_dict(d)
    assert m.actuator is None and m.friction is None and m.has_mass_properties is True
    assert "actuator" not in m.to_dict() and "friction" not in m.to_dict()
    text = m.to_toml_str()
    assert "[actuator]" not in text and "[friction]" not in text
    _assert_round_trips(m, d)
    assert m != full
    # Rigid-body dynamics do not use those tables: same numbers as the full machine.
    q = m.home + np.array([0.01, -0.01, 0.005, 0.05, -0.03, 0.02])
    qd, qdd = np.full(6, 0.1), np.full(6, -0.2)
    f = full.inverse_dynamics(q, qd, qdd)
    np.testing.assert_array_equal(m.inverse_dynamics(q, qd, qdd), f)
    np.testing.assert_array_equal(m.forward_dynamics(q, qd, f), full.forward_dynamics(q, qd, f))
    # One of the two only.
    only = _without(desk_dict(), "friction")
    mo = hexapod.Machine.from_dict(only)
    assert mo.friction is None and mo.actuator == full.actuator
    _assert_round_trips(mo, only)


DYNAMICS_CALLS = {
    "inverse_dynamics": lambda m, q, qd: m.inverse_dynamics(q, qd, qd),
    "cartesian_forces": lambda m, q, qd: m.cartesian_forces(q, qd, qd),
    "inverse_dynamics_details": lambda m, q, qd: m.inverse_dynamics_details(q, qd, qd),
    "mass_matrix": lambda m, q, qd: m.mass_matrix(q),
    "bias_forces": lambda m, q, qd: m.bias_forces(q, qd),
    "forward_dynamics": lambda m, q, qd: m.forward_dynamics(q, qd, np.zeros(6)),
    "joint_space_dynamics": lambda m, q, qd: m.joint_space_dynamics(q, qd),
    "energy": lambda m, q, qd: m.energy(q, qd),
}


def test_machine_without_mass_properties() -> None:
    full = hexapod.Machine.from_toml(DESK_TOML)
    d = _without(desk_dict(), *MASS_KEYS, "actuator", "friction")
    m = hexapod.Machine.from_dict(d)
    assert m.has_mass_properties is False
    for prop in ("platform_mass", "platform_com", "platform_inertia", "part1", "part2"):
        assert getattr(m, prop) is None, prop
    assert m.actuator is None and m.friction is None
    tree = m.to_dict()
    assert set(tree["platform"]) == {"points"}
    assert "part1" not in tree["struts"] and "part2" not in tree["struts"]
    text = m.to_toml_str()
    for absent in (
        "[struts.part1]",
        "[struts.part2]",
        "[actuator]",
        "[friction]",
        "mass =",
        "com =",
    ):
        assert absent not in text, absent
    _assert_round_trips(m, d)
    # Kinematics: the same numbers as the full machine (same geometry).
    q = m.home + np.array([0.01, -0.01, 0.005, 0.05, -0.03, 0.02])
    qd = np.full(6, 0.1)
    np.testing.assert_array_equal(m.home, full.home)
    np.testing.assert_array_equal(m.ik(q), full.ik(q))
    np.testing.assert_array_equal(m.jacobian_inv(q), full.jacobian_inv(q))
    np.testing.assert_array_equal(m.strut_velocities(q, qd), full.strut_velocities(q, qd))
    r = m.fk(m.ik(q))
    assert r.converged and np.max(np.abs(r.q - q)) < 1e-9
    for name, call in DYNAMICS_CALLS.items():
        with pytest.raises(hexapod.MissingTableError) as info:
            call(m, q, qd)
        err = info.value
        assert isinstance(err, hexapod.HexapodError) and isinstance(err, ValueError)
        assert err.method == name, (name, err.method)
        assert isinstance(err.table, str) and err.table, name
        message = str(err)
        assert name in message and err.table in message, (name, message)
        call(full, q, qd)  # the full machine has them
    # A batch fails the same way.
    with pytest.raises(hexapod.MissingTableError):
        m.inverse_dynamics(np.tile(q, (3, 1)), np.zeros((3, 6)), np.zeros((3, 6)))


@pytest.mark.parametrize("keep", [*MASS_KEYS, "platform.mass+struts.part1"])
def test_some_but_not_all_mass_properties_is_an_error(keep: str) -> None:
    kept = set(keep.split("+"))
    missing = [k for k in MASS_KEYS if k not in kept]
    with pytest.raises(hexapod.MachineFileError) as info:
        hexapod.Machine.from_dict(_without(desk_dict(), *missing))
    assert info.value.field in missing, (info.value.field, missing)
    # One missing, all others there.
    with pytest.raises(hexapod.MachineFileError) as info:
        hexapod.Machine.from_dict(_without(desk_dict(), missing[0]))
    assert info.value.field == missing[0]


def test_missing_table_error_is_exported() -> None:
    assert issubclass(hexapod.MissingTableError, hexapod.HexapodError)
    assert "MissingTableError" in hexapod.__all__
    assert hexapod.MissingTableError.__module__ == "hexapod"


# --- the home key --------------------------------------------------------------------------


def test_home_key() -> None:
    given = [0.01, -0.02, 0.26, 0.05, -0.03, 0.1]
    d = desk_dict()
    d["home"] = given
    m = hexapod.Machine.from_dict(d)
    assert m.home.dtype == np.float64
    np.testing.assert_array_equal(m.home, given)
    assert m.to_dict()["home"] == given
    back = hexapod.Machine.from_toml_str(m.to_toml_str())
    assert back == m and list(back.home) == given
    assert m != hexapod.Machine.from_toml(DESK_TOML)
    # fk's default guess is home: the history starts there.
    true_p = np.array([0.0, 0.01, 0.25])
    true_r = Rotation.from_euler("xyz", [0.02, 0.03, 0.04]).as_matrix()
    l = lengths_of(m, true_p, true_r)
    r = m.fk(l, history=True)
    assert r.history is not None
    np.testing.assert_array_equal(r.history[0], given)
    assert r.converged and max(pose_error(r.q[:3], r.rotation, true_p, true_r)) <= 1e-9
    explicit = m.fk(l, guess=given)
    np.testing.assert_array_equal(explicit.q, r.q)
    assert explicit.iterations == r.iterations
    # m.pose's default reference is home too.
    rot = Rotation.from_euler("xyz", [0.2, 0.3, -0.1]).as_matrix()
    near = m.pose(true_p, rot)
    np.testing.assert_allclose(near[3:], [0.2, 0.3, -0.1], rtol=0, atol=1e-13)


def test_ingersoll_home_is_given(ss: hexapod.Machine) -> None:
    np.testing.assert_array_equal(ss.home, [0.0, 0.3, 0.0, 0.0, -math.pi / 2, 0.0])
    np.testing.assert_array_equal(ss.home, Q_HOME)
    assert ss.to_dict()["home"] == [0.0, 0.3, 0.0, 0.0, -math.pi / 2, 0.0]
    assert "home = [" in ss.to_toml_str()
    assert not hasattr(ss, "neutral_pose")
    l = ss.ik(Q_EQ30)
    r = ss.fk(l, history=True)
    assert r.history is not None
    np.testing.assert_array_equal(r.history[0], Q_HOME)
    for joints in ("US", "SU"):
        np.testing.assert_array_equal(hexapod.Machine.ingersoll(joints).home, Q_HOME)


@pytest.mark.parametrize(
    "bad",
    [
        [0.0] * 5,
        [0.0] * 7,
        [],
        [0.0, 0.0, 0.25, float("nan"), 0.0, 0.0],
        [0.0, 0.0, float("inf"), 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.25, 0.0, 0.0, -float("inf")],
        "home",
        1.0,
    ],
    ids=["5", "7", "empty", "nan", "inf", "-inf", "string", "scalar"],
)
def test_bad_home_is_named(bad: Any) -> None:
    d = desk_dict()
    d["home"] = bad
    with pytest.raises(hexapod.MachineFileError) as info:
        hexapod.Machine.from_dict(d)
    field = info.value.field
    assert field == "home" or field.startswith("home["), field
    if isinstance(bad, list) and len(bad) != 6:
        assert field == "home"


def test_bad_home_in_toml_is_named() -> None:
    text = hexapod.Machine.ingersoll().to_toml_str()
    line = next(x for x in text.splitlines() if x.startswith("home = "))
    for replacement in ["home = [0.0, 0.3, 0.0]", "home = [0.0, 0.3, 0.0, 0.0, nan, 0.0]"]:
        with pytest.raises(hexapod.MachineFileError) as info:
            hexapod.Machine.from_toml_str(text.replace(line, replacement))
        assert info.value.field.split("[")[0] == "home", str(info.value)


def test_forward_dynamics_on_the_angles_singular_set_says_so() -> None:
    """The desk machine without its "xyz" (so "ZXZ", level at home: on the singular set):
    M(q) in angle rates is singular there because T is, and the error says T, not the
    mass matrix (which would send the user to the mass properties)."""
    desk = Path(__file__).resolve().parents[1] / "crates/hexa-core/machines/desk.toml"
    d = hexapod.Machine.from_toml(desk).to_dict()
    del d["orientation"]
    d.pop("home", None)
    m = hexapod.Machine.from_dict(d)
    z = np.zeros(6)
    for call in (
        lambda: m.forward_dynamics(m.home, z, z),
        lambda: m.forward_dynamics_cartesian(m.home, z, z),
        lambda: m.forward_dynamics(m.home, z, z, friction=True),
    ):
        with pytest.raises(hexapod.SingularError, match="Euler-rate map T") as e:
            call()
        assert "singular set" in str(e.value) and e.value.threshold == 1e-6
    # Just off it the mass matrix's own test can fail first: the error says both.
    near = np.asarray(m.home) + np.array([0, 0, 0, 0, 1.01e-6, 0])
    with pytest.raises(hexapod.SingularError, match="near the angle convention's singular set"):
        m.forward_dynamics(near, z, z)
    # Off the set the same machine's dynamics are regular.
    q = np.asarray(m.home) + np.array([0, 0, 0, 0, 0.2, 0])
    assert np.all(np.isfinite(m.forward_dynamics(q, z, m.inverse_dynamics(q, z, z))))
