"""The workspace: the optional `[limits]` table, `in_workspace`, `workspace_report`,
`workspace_slice`, `rotation_range`, checked against the definitions computed here from
the strut directions."""

from __future__ import annotations

import numpy as np
import pytest

import hexapod

RANGES = [[-0.4, 0.4], [-0.3, 0.3]]


def _limited(joints: str = "SS", **limits: object) -> hexapod.Machine:
    """The Ingersoll machine with a 0.5 rad cone and 0.4/0.3 rad ranges at each U joint it
    has; "mixed" alternates US and SU struts."""
    if joints == "mixed":
        d = hexapod.Machine.ingersoll("US").to_dict()
        d["struts"]["joints"] = ["US", "SU"] * 3
    else:
        d = hexapod.Machine.ingersoll(joints).to_dict()  # type: ignore[arg-type]
    d["limits"] = {"spherical_cone": 0.5}
    if joints in ("US", "mixed"):
        d["limits"]["u_base"] = RANGES
    if joints in ("SU", "mixed"):
        d["limits"]["u_platform"] = RANGES
    d["limits"].update(limits)
    return hexapod.Machine.from_dict(d)


def _around_home(
    m: hexapod.Machine, seed: int, count: int, turn: float
) -> tuple[tuple[np.ndarray, np.ndarray], list[tuple[np.ndarray, np.ndarray, np.ndarray]]]:
    """Home's strut unit vectors and rotation, and `count` seeded random poses within 0.2 m
    and `turn` rad of home, each with its own: (n0, r0), [(q, n, rot), ...]."""
    rng = np.random.default_rng(seed)
    home = np.asarray(m.home)
    half = [0.2, 0.2, 0.2, turn, turn, turn]
    qs = [home + rng.uniform(-1, 1, 6) * half for _ in range(count)]
    at_home = (m.strut_unit_vectors(home), m.rotation(home))
    return at_home, [(q, m.strut_unit_vectors(q), m.rotation(q)) for q in qs]


def test_the_limits_table_round_trips_and_is_checked(tmp_path) -> None:  # type: ignore[no-untyped-def]
    m = _limited("mixed", cond_j1inv_max=1e4)
    assert m.limits == hexapod.Limits(
        spherical_cone=0.5, u_base=RANGES, u_platform=RANGES, cond_j1inv_max=1e4
    )
    path = tmp_path / "m.toml"
    m.to_toml(path)
    assert hexapod.Machine.from_toml(path) == m
    assert hexapod.Machine.ingersoll().limits is None
    for key, value, message in [
        ("spherical_cone", -0.1, "> 0"),
        ("spherical_cone", 4.0, "at most pi"),
        ("u_base", [[0.4, -0.4], [-0.3, 0.3]], "lo < 0 < hi"),
        ("u_base", [[-0.4, 0.4], [0.1, 0.3]], "lo < 0 < hi"),
        ("u_platform", [[-0.4, 0.4]], "u_platform"),
        ("cond_j1inv_max", 0.5, "exceed 1"),
        ("cone", 0.5, "cone"),
    ]:
        d = m.to_dict()
        d["limits"][key] = value
        with pytest.raises(hexapod.MachineFileError) as e:
            hexapod.Machine.from_dict(d)
        assert e.value.field.startswith(f"limits.{key}") and message in str(e.value), str(e.value)


def test_the_report_matches_the_definitions() -> None:
    """Cone angles are the angles of the strut directions from their directions at home
    (in W at the base, in P at the platform); the margins are the limits minus them."""
    m = _limited()
    (n0, r0), poses = _around_home(m, seed=4, count=50, turn=0.4)
    for q, n, rot in poses:
        r = m.workspace_report(q)
        base = np.arccos(np.clip(np.sum(n * n0, axis=1), -1, 1))
        plat = np.arccos(np.clip(np.sum((n @ rot) * (n0 @ r0), axis=1), -1, 1))
        np.testing.assert_allclose(r.cone_angles[:, 0], base, atol=1e-7)
        np.testing.assert_allclose(r.cone_angles[:, 1], plat, atol=1e-7)
        assert r.cone_margin == pytest.approx(0.5 - max(base.max(), plat.max()), abs=1e-7)
        lo, hi = m.stroke
        l = m.ik(q, check_limits=False)
        np.testing.assert_array_equal(r.lengths, l)
        assert r.stroke_margin == pytest.approx(min((l - lo).min(), (hi - l).min()))
        inside = r.stroke_margin >= 0 and r.cone_margin >= 0
        assert r.in_workspace == (inside and r.cond_margin >= 0), r
        assert m.in_workspace(q) == r.in_workspace
        if not r.in_workspace:
            assert r.reason in ("stroke", "spherical_cone", "conditioning", "formulation")


def test_u_joint_angles_and_the_batch() -> None:
    m = _limited("US", spherical_cone=3.0, u_base=[[-0.02, 0.02], [-0.02, 0.02]])
    q = np.asarray(m.home) + np.array([0, 0, 0, 0, 0, 0.8])
    r = m.workspace_report(q)
    assert r.reason == "u_joint" and r.strut == 0 and r.u_margin < 0
    assert np.all(np.isnan(r.cone_angles[:, 0])) and np.all(np.isfinite(r.u_angles))
    ss = m.workspace_report(hexapod.Machine.ingersoll().home)
    assert np.all(np.isnan(hexapod.Machine.ingersoll().workspace_report(m.home).u_angles))
    assert ss.in_workspace
    qs = np.vstack([m.home, q, np.asarray(m.home) + np.array([0, -1.0, 0, 0, 0, 0])])
    np.testing.assert_array_equal(m.in_workspace(qs), [True, False, False])
    with pytest.raises(hexapod.HexapodError, match="q"):
        m.in_workspace([0, 0, 0, 0, np.nan, 0])
    with pytest.raises(hexapod.HexapodError, match="one pose"):
        m.workspace_report(qs)


def test_slices_and_rotation_ranges() -> None:
    m = _limited()
    s = m.workspace_slice("xz", half_width=1.0, n=41)
    assert s["plane"] == ("X", "Z") and s["inside"].shape == (41, 41)
    k = 20  # the centre is home
    assert s["u"][k] == pytest.approx(m.home[0]) and s["inside"][k, k]
    # The slice is the report on its grid.
    for i, j in [(0, 0), (5, 30), (20, 40), (33, 7)]:
        q = np.array(m.home, dtype=float)
        q[0], q[2] = s["u"][j], s["v"][i]
        assert s["inside"][i, j] == m.in_workspace(q)
        assert s["cond_j1inv"][i, j] == pytest.approx(m.workspace_report(q).cond_j1inv)
    assert 0.2 < s["inside"].mean() < 1.0  # the cone and the stroke cut it
    lo, hi = m.rotation_range(m.home, [0, 1, 0])  # type: ignore[misc]
    assert -1.0 < lo < 0 < hi < 1.0
    assert m.rotation_range(np.asarray(m.home) + np.array([0, -1.0, 0, 0, 0, 0]), [0, 1, 0]) is None
    with pytest.raises(hexapod.HexapodError, match="plane"):
        m.workspace_slice("xw")
    with pytest.raises(hexapod.HexapodError, match="axis"):
        m.rotation_range(m.home, [0, 0, 0])


@pytest.mark.parametrize("joints", ["US", "SU"])
def test_u_joint_angles_match_their_definition(joints: str) -> None:
    """The U joint's angles from home, computed here from the strut directions: the turn
    about the fixed axis u_i (in W for US, in P for SU) of the strut's projection on the
    plane normal to it, and the tilt out of that plane."""
    m = hexapod.Machine.ingersoll(joints)  # type: ignore[arg-type]
    (n0, r0), poses = _around_home(m, seed=11, count=30, turn=0.3)
    for q, n, rot in poses:
        got = m.workspace_report(q).u_angles
        for i in range(6):
            u = np.asarray(m.u_axes[i])
            a, b = (n[i], n0[i]) if joints == "US" else (rot.T @ n[i], r0.T @ n0[i])
            p, p0 = a - (a @ u) * u, b - (b @ u) * u
            turn = np.arctan2(u @ np.cross(p0, p), p0 @ p)
            tilt = np.arcsin(a @ u) - np.arcsin(b @ u)
            np.testing.assert_allclose(got[i], [turn, tilt], atol=1e-12)
