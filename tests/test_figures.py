"""What the figures show (issue 14, items 7, 9 and 10): forces in N or kN by the data in
every figure, Fig. 10's panel of F - F0, a path the machine cannot follow drawn apart, and a
workspace picture that says where its plane cuts, at which orientation, what stops each
rotation and that the -90 deg one is the angle convention's. The numbers behind the
pictures are tested without matplotlib; the drawings skip without it (CI has none)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import hexapod
from hexapod import pictures, trajectory
from hexapod.studies import circle as cstudy
from hexapod.studies import friction as fstudy
from test_studies import desk

AXES = {"X": (1, 0, 0), "Y": (0, 1, 0), "Z": (0, 0, 1)}


def _ranges(m: hexapod.Machine, q: Any) -> dict[str, tuple[float, float] | None]:
    return {k: m.rotation_range(q, a) for k, a in AXES.items()}


# --- without matplotlib -------------------------------------------------------------------


def test_forces_are_shown_in_n_below_1_kn_and_in_kn_from_it() -> None:
    assert pictures.force_unit(np.array([40.0, 87.0])) == ("N", 1.0)  # the desk's Fig. 10
    assert pictures.force_unit(np.array([-1400.0, 30.0])) == ("kN", 1e3)
    assert pictures.force_unit([999.9], [-12.0]) == ("N", 1.0)
    assert pictures.force_unit([12.0], [-1000.0]) == ("kN", 1e3)  # the largest of all
    assert pictures.force_unit(np.array([np.nan, 5.0])) == ("N", 1.0)
    assert pictures.force_unit(np.full(3, np.nan)) == ("N", 1.0)


def test_the_path_numbers_say_where_the_machine_cannot_follow() -> None:
    m = desk()
    lo, hi = m.stroke
    fits = pictures.path_numbers(m, trajectory.tilted_circle("trapezoid", m, radius=0.03))
    assert fits["inside"].all() and fits["outside_reason"] is None
    assert not fits["off_stroke"].any()
    wide = pictures.path_numbers(m, trajectory.tilted_circle("trapezoid", m, radius=0.07))
    inside = wide["inside"]
    assert inside.any() and not inside.all()
    np.testing.assert_array_equal(inside, m.in_workspace(wide["q"]))
    off = (wide["lengths"] < lo) | (wide["lengths"] > hi)
    np.testing.assert_array_equal(wide["off_stroke"], off)
    assert not off[inside].any()  # a sample off the stroke is outside the workspace
    assert str(wide["outside_reason"]).startswith("stroke (strut ")


def test_what_stops_each_rotation_and_the_angle_conventions_limit() -> None:
    """On the paper's machine at home the turn about X stops at -90 deg: there the ZXZ
    angles reach theta = -180 deg, their singular set, a limit of the coordinates."""
    m = hexapod.Machine.ingersoll()
    ranges = _ranges(m, m.home)
    limits = pictures.rotation_limits(m, m.home, ranges)
    lo_x = ranges["X"][0]  # type: ignore[index]
    assert abs(np.degrees(lo_x) + 90.0) < 1e-3
    assert limits["X"] == ("the ZXZ angles' singular set", "J1^-1 singular")
    assert all(e == "J1^-1 singular" for k in "YZ" for e in limits[k])  # type: ignore[union-attr]
    d = desk()
    limits = pictures.rotation_limits(d, d.home, _ranges(d, d.home))
    assert all(e.startswith("stroke (strut ") for v in limits.values() for e in v)  # type: ignore[union-attr]
    assert pictures.rotation_limits(m, m.home, {"X": None}) == {"X": None}
    assert pictures.convention_singular_set("ZXZ") == "sin a2 = 0"
    assert pictures.convention_singular_set("xyz") == "cos a2 = 0"


# --- the drawings ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def fig10() -> fstudy.FrictionStudy:
    pytest.importorskip("matplotlib")
    return fstudy.friction_study(hexapod.Machine.ingersoll(), samples=61)


def _axes_labelled(fig: Any, prefix: str) -> list[Any]:
    return [ax for ax in fig.axes if ax.get_label().startswith(prefix)]


def test_fig10_draws_f_minus_f0_in_n_under_the_forces_in_kn(
    fig10: fstudy.FrictionStudy, tmp_path: Path
) -> None:
    pytest.importorskip("matplotlib")
    fig = fstudy.plot_fig10(fig10, tmp_path / "fig10.png")
    assert (tmp_path / "fig10.png").stat().st_size > 0
    panels = _axes_labelled(fig, "difference strut ")
    assert [ax.get_label() for ax in panels] == [f"difference strut {k}" for k in range(1, 7)]
    for k, ax in enumerate(panels):
        (line,) = [ln for ln in ax.get_lines() if ln.get_label().startswith("F - F0")]
        np.testing.assert_array_equal(line.get_xdata(), fig10.t)
        np.testing.assert_allclose(line.get_ydata(), fig10.difference[:, k], rtol=1e-15)
    # The change (tens of N) in N, the forces (over 1 kN) in kN, each on its own axis.
    assert {ax.get_ylabel() for ax in panels} == {"F - F0 (N)", ""}
    forces = [ax for ax in fig.axes if ax.get_ylabel().startswith("actuator force")]
    assert {ax.get_ylabel() for ax in forces} == {"actuator force (kN)"}
    np.testing.assert_allclose(
        forces[0].get_lines()[0].get_ydata(), fig10.force_frictionless[:, 0] / 1e3, rtol=1e-15
    )


def test_fig10_of_a_small_machine_is_in_n(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    r = fstudy.friction_study(desk(), samples=41, radius=0.02)
    assert np.abs(r.force_friction).max() < 1e3
    fig = fstudy.plot_fig10(r, tmp_path / "fig10.png")
    labels = {ax.get_ylabel() for ax in fig.axes} - {""}
    assert labels == {"actuator force (N)", "F - F0 (N)"}, labels


def test_fig8_takes_its_unit_from_the_data(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    big = cstudy.circle_study(hexapod.Machine.ingersoll(), samples=101)
    fig = cstudy.plot_fig8(big, tmp_path / "big.png")
    assert {ax.get_ylabel() for ax in fig.axes} - {""} == {"force along the strut (kN)"}
    line = fig.axes[0].get_lines()[0]  # strut 1, rigid-body inertial
    np.testing.assert_allclose(
        line.get_ydata(), big.components["rigid_inertial"][:, 0] / 1e3, rtol=1e-15
    )
    small = cstudy.circle_study(desk(), samples=101, radius=0.02)
    fig = cstudy.plot_fig8(small, tmp_path / "small.png")
    assert {ax.get_ylabel() for ax in fig.axes} - {""} == {"force along the strut (N)"}


def _draw(m: hexapod.Machine, radius: float, color: str, path: Path) -> tuple[Any, Any]:
    along = pictures.path_numbers(m, trajectory.tilted_circle("trapezoid", m, radius=radius))
    fig = pictures.plot_machine(
        pictures.machine_geometry(m, m.home),
        path,
        color=color,  # type: ignore[arg-type]
        trajectory=along["q"][:, :3],
        title=f"machine {m.name}",
        along=along,
    )
    return fig, along


def test_a_path_the_machine_cannot_follow_is_drawn_apart(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    fig, along = _draw(desk(), 0.07, "stroke", tmp_path / "wide.png")
    (ax,) = [a for a in fig.axes if a.name == "3d"]
    (crosses,) = [c for c in ax.collections if c.get_gid() == "infeasible"]
    assert len(crosses.get_offsets()) == int(np.sum(~along["inside"]))
    assert "outside the workspace" in str(crosses.get_label())
    title = ax.get_title()
    assert "the machine cannot follow this path" in title and "stroke (strut " in title
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    leaving = ", ".join(str(i + 1) for i in np.flatnonzero(along["off_stroke"].any(axis=0)))
    assert f"leaves its stroke: {leaving}" in legend
    # The coloured part of the path is only the part it can follow.
    (coloured,) = [c for c in ax.collections if c.get_label() == "path (the worst strut)"]
    assert len(coloured.get_offsets()) == int(np.sum(along["inside"]))
    # A path it can follow has none of that.
    fig, _ = _draw(desk(), 0.03, "stroke", tmp_path / "fits.png")
    (ax,) = [a for a in fig.axes if a.name == "3d"]
    assert not [c for c in ax.collections if c.get_gid() == "infeasible"]
    assert "cannot follow" not in ax.get_title()


def test_the_machine_drawings_colour_bar_takes_its_unit_from_the_data(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    fig, along = _draw(hexapod.Machine.ingersoll(), 0.40, "force", tmp_path / "m.png")
    assert along["force_peak"].max() > 1e3
    labels = [a.get_ylabel() for a in fig.axes if a.name != "3d"]
    assert labels == ["peak |F| (kN) along the path"], labels
    fig, along = _draw(desk(), 0.03, "force", tmp_path / "d.png")
    assert along["force_peak"].max() < 1e3
    assert [a.get_ylabel() for a in fig.axes if a.name != "3d"] == ["peak |F| (N) along the path"]


def _slice(cond_hi: float) -> dict[str, Any]:
    """A made-up 20 x 20 slice: inside a disc with cond from 2 to `cond_hi`, outside it
    stopped by the stroke on the left and by a spherical cone on the right."""
    u = v = np.linspace(-1.0, 1.0, 20)
    uu, vv = np.meshgrid(u, v)
    rho = np.hypot(uu, vv)
    inside = rho < 0.8
    reason = np.where(inside, 0, np.where(uu < 0, 1, 2))
    return {
        "plane": ("X", "Z"),
        "u": u,
        "v": v,
        "inside": inside,
        "cond_j1inv": 2.0 + (cond_hi - 2.0) * rho / 0.8,
        "reason": reason,
    }


def test_the_workspace_picture_says_where_and_at_which_orientation(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    m = hexapod.Machine.ingersoll()
    s = m.workspace_slice("xz", None, 11)
    ranges = _ranges(m, m.home)
    fig = pictures.plot_workspace(s, ranges, tmp_path / "w.png", title="t", machine=m)
    left, right = (a for a in fig.axes if a.get_label() != "<colorbar>")
    assert left.get_title() == "the XZ plane at Y = 0.3 m, orientation ZXZ angles (0, -90, 0) deg"
    texts = " ".join(t.get_text() for t in right.texts)
    assert "angle convention*" in texts
    note = " ".join(right.get_xlabel().split())
    assert "the ZXZ angles are singular where sin a2 = 0: a limit of the angle convention" in note
    assert "not of the machine" in note
    # Another pose: its height and angles.
    q = np.asarray(m.home) + np.array([0.0, 0.1, 0.0, 0.0, 0.1, 0.0])
    fig = pictures.plot_workspace(s, ranges, tmp_path / "w.png", machine=m, pose=q)
    left = fig.axes[0]
    assert "at Y = 0.4 m" in left.get_title() and "(0, -84.27, 0) deg" in left.get_title()
    # The call without the machine still draws (no pose known, nothing said about it).
    fig = pictures.plot_workspace(s, ranges, tmp_path / "w.png", title="machine ingersoll")
    assert fig.axes[0].get_title() == ""


def test_the_outside_is_a_visible_grey_and_a_narrow_cond_range_is_linear(
    tmp_path: Path,
) -> None:
    pytest.importorskip("matplotlib")
    from matplotlib.colors import LogNorm

    ranges: dict[str, tuple[float, float] | None] = {"X": (-0.1, 0.1)}
    fig = pictures.plot_workspace(_slice(3.0), ranges, tmp_path / "w.png")
    left = fig.axes[0]
    (outside,) = [im for im in left.get_images() if im.get_gid() == "outside"]
    for code in (1, 2):
        r, g, b, a = outside.cmap(outside.norm(code))
        assert r == g == b and r <= 0.7 and a == 1.0, (code, r)
    assert outside.cmap(outside.norm(1)) != outside.cmap(outside.norm(2))
    legend = [t.get_text() for t in left.get_legend().get_texts()]
    assert legend == ["outside: stroke", "outside: spherical cone"]
    (cond,) = [im for im in left.get_images() if im.get_gid() != "outside"]
    assert not isinstance(cond.norm, LogNorm)
    values = _slice(3.0)["cond_j1inv"][_slice(3.0)["inside"]]
    assert (cond.norm.vmin, cond.norm.vmax) == (values.min(), values.max())
    colorbar = [a for a in fig.axes if a.get_label() == "<colorbar>"]
    assert "linear scale" in colorbar[0].get_ylabel()
    fig = pictures.plot_workspace(_slice(500.0), ranges, tmp_path / "w.png")
    (cond,) = [im for im in fig.axes[0].get_images() if im.get_gid() != "outside"]
    assert isinstance(cond.norm, LogNorm)
