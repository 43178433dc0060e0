"""The two studies' limits and what they say about the paper (issue 14, items 9 and 11): the
0.3 kN comparison only on the paper's setup, the friction fixed point's range of
r mu / sqrt(1 + mu^2) and what a number out of it probably meant, the caps on --samples,
and the progress bar through the study, its CSV and its figure. No matplotlib needed (the
figures are tested in test_figures.py)."""

from __future__ import annotations

import math
import re
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import hexapod
from cli_helpers import EagerProgress, run_cli
from hexapod import cli, tables
from hexapod.cli import study as study_command
from hexapod.studies import circle as cstudy
from hexapod.studies import friction as fstudy

ROOT = Path(__file__).resolve().parent.parent


def desk() -> hexapod.Machine:
    """The desk-size example machine (Z up, xyz angles, every table), where it is shipped."""
    example = getattr(hexapod.Machine, "example", None)
    if example is not None:
        return example("desk")  # type: ignore[no-any-return]
    for path in (
        ROOT / "crates" / "hexa-core" / "machines" / "desk.toml",
        ROOT / "crates/hexa-core/machines/desk.toml",
    ):
        if path.exists():
            return hexapod.Machine.from_toml(path)
    raise FileNotFoundError("the desk example machine")


# --- the paper's setup ------------------------------------------------------------------


def test_the_papers_setup_is_its_geometry_joints_gravity_home_and_circle() -> None:
    paper = hexapod.Machine.ingersoll()
    assert fstudy.papers_setup(paper, 0.40) is None
    # Mass properties and friction are free: the paper gives none (only mu = 0.1).
    d = paper.to_dict()
    d["platform"]["mass"] *= 2
    d["friction"]["coefficient"] = 0.3
    d["name"] = "mine"
    assert fstudy.papers_setup(hexapod.Machine.from_dict(d), 0.40) is None
    # Anything else is not the paper's, and the reason says what differs.
    assert "US" in str(fstudy.papers_setup(hexapod.Machine.ingersoll("US"), 0.40))
    assert "Table I" in str(fstudy.papers_setup(desk(), 0.40))
    assert "radius is 0.3 m" in str(fstudy.papers_setup(paper, 0.3))
    d = paper.to_dict()
    d["base"]["points"][2][0] += 0.01
    assert "Table II" in str(fstudy.papers_setup(hexapod.Machine.from_dict(d), 0.40))
    d = paper.to_dict()
    d["gravity"] = [0.0, -9.80, 0.0]
    assert "gravity" in str(fstudy.papers_setup(hexapod.Machine.from_dict(d), 0.40))
    d = paper.to_dict()
    d["home"] = [0.0, 0.35, 0.0, 0.0, -1.5707963267948966, 0.0]
    assert "home" in str(fstudy.papers_setup(hexapod.Machine.from_dict(d), 0.40))


def test_the_03_kn_comparison_and_its_reruns_only_on_the_papers_setup(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    reruns: list[float] = []
    peak = fstudy._peak

    def counted(*args: object) -> float:
        reruns.append(1.0)
        return peak(*args)  # type: ignore[arg-type]

    monkeypatch.setattr(fstudy, "_peak", counted)
    seen: list[float] = []
    r = fstudy.friction_study(desk(), samples=41, radius=0.02, progress=seen.append)
    assert reruns == []
    assert r.papers_setup is not None and "Table I" in r.papers_setup
    assert np.isnan(r.ball_radius_for_paper) and np.isnan(r.peak_at_that_radius)
    assert np.isnan(r.coefficient_for_paper)
    text = fstudy.format_summary(r)
    assert "the paper's 0.3 kN is not tested (nor rerun for)" in text
    assert "needs a ball radius" not in text and "no mu up to 3" not in text
    # Without reruns the samples take the whole bar.
    assert any(0.6 < x < 1.0 for x in seen) and seen[-1] == 1.0
    # The study itself stands: the reading and the power check are there.
    assert "verdict" in text and np.all(r.supplied_power >= -1e-9)

    r = fstudy.friction_study(hexapod.Machine.ingersoll(), samples=41)
    assert len(reruns) > 5 and r.papers_setup is None
    assert 0.15 < r.ball_radius_for_paper < 0.25
    text = fstudy.format_summary(r)
    assert "the paper's machine and circle (Tables I and II, S-S struts" in text
    assert "its 0.3 kN needs a ball radius of" in text


def test_study_friction_on_another_machine_prints_no_03_kn_verdict(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "desk.toml"
    desk().to_toml(path)
    argv = ["study", "friction", "--machine", str(path), "--radius", "0.02", "--samples", "41"]
    code, out, err = run_cli([*argv, "--out", str(tmp_path)], capsys)
    assert code == 0, err
    assert "0.3 kN needs" not in out and "rerun:" not in out
    assert "the paper's 0.3 kN is not tested" in out
    assert "the machine's platform joints are not those of the paper's Table I" in out
    argv = ["study", "friction", "--radius", "0.3", "--samples", "41", "--out", str(tmp_path)]
    code, out, err = run_cli(argv, capsys)
    assert code == 0 and "the circle's radius is 0.3 m, not the paper's 0.4 m" in out


# --- the range of the friction fixed point ----------------------------------------------


# The machine file's own plausibility check warns of such balls too (MachineWarning); here
# the study's error is tested.
@pytest.mark.filterwarnings("ignore::hexapod.MachineWarning")
def test_a_ball_radius_given_in_millimetres_is_named_with_what_was_meant(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = str(tmp_path)
    code, _, err = run_cli(["study", "friction", "--ball-radius", "15", "--out", out], capsys)
    assert code == 1
    assert "see max_iterations" not in err
    assert "r mu/sqrt(1 + mu^2) = 1.49 m is past the 0.08" in err, err
    assert err.rstrip().endswith("--ball-radius 15 is 15 m; 15 mm is --ball-radius 0.015"), err
    # A percentage for mu.
    argv = ["study", "friction", "--coefficient", "10", "--ball-radius", "0.1", "--out", out]
    code, _, err = run_cli(argv, capsys)
    assert code == 1
    assert err.rstrip().endswith("--coefficient 10 is mu = 10; 10 % is --coefficient 0.1"), err
    # Plausible numbers past the range: the bound, and no guess.
    argv = ["study", "friction", "--coefficient", "0.3", "--ball-radius", "0.4", "--out", out]
    code, _, err = run_cli(argv, capsys)
    assert code == 1 and "past the 0.08" in err and " is mu = " not in err and " mm is" not in err
    # From the machine file, the file's key is named.
    d = hexapod.Machine.ingersoll().to_dict()
    d["friction"]["ball_radius"] = 25.0
    path = tmp_path / "big.toml"
    hexapod.Machine.from_dict(d).to_toml(path)
    code, _, err = run_cli(["study", "friction", "--machine", str(path), "--out", out], capsys)
    assert code == 1
    assert f"[friction] ball_radius = 25 in {path} is 25 m; 25 mm is " in err, err
    assert f"[friction] ball_radius = 0.025 in {path}" in err


def test_the_measured_range_is_where_the_fixed_point_stops_converging() -> None:
    """The bound the error gives is the one measured: just inside it the study runs, past it
    it fails; and it is a bound on r mu / sqrt(1 + mu^2), the same at mu = 0.1 and 0.3."""
    m = hexapod.Machine.ingersoll()
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        with pytest.raises(fstudy.FrictionRangeError) as info:
            fstudy.friction_study(m, samples=101, ball_radius=15.0)
    # The machine's plausibility check warns of the user's 15 m balls once; the study's
    # bisection through 7.5, 3.75, ... m does not warn again.
    assert [str(w.message) for w in seen if issubclass(w.category, hexapod.MachineWarning)] == [
        "friction.ball_radius: balls of 15 m radius on a machine 4.2 m across: in mm the radius "
        "would be 0.015 m"
    ]
    e = info.value
    assert isinstance(e, hexapod.NotConvergedError) and e.meant == ("ball_radius", 0.015)
    assert str(e).endswith("ball_radius=15 is 15 m; 15 mm is ball_radius=0.015")
    assert 0.07 < e.limit < 0.09 and 0.7 < e.largest_ball_radius < 0.9
    ok = fstudy.friction_study(m, samples=101, ball_radius=0.99 * e.largest_ball_radius)
    assert np.all(np.isfinite(ok.force_friction))
    with pytest.raises(hexapod.NotConvergedError):
        fstudy.friction_study(m, samples=101, ball_radius=1.03 * e.largest_ball_radius)
    with pytest.raises(fstudy.FrictionRangeError) as info:
        fstudy.friction_study(m, samples=101, coefficient=0.3, ball_radius=0.5)
    assert info.value.meant is None and abs(info.value.limit - e.limit) < 0.05 * e.limit
    assert abs(info.value.largest_ball_radius - e.limit * np.sqrt(1 + 0.09) / 0.3) < 0.01


# --- the caps on --samples --------------------------------------------------------------


@pytest.mark.parametrize(
    ("study", "cap", "why"),
    [("circle", cstudy.MAX_SAMPLES, "every 0.13 ms"), ("friction", fstudy.MAX_SAMPLES, "0.64 ms")],
)
def test_samples_over_the_cap_exit_2_saying_the_cap_and_why(
    study: str, cap: int, why: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["study", study, "--samples", str(cap + 1), "--out", str(tmp_path / "o")]
    code, _, err = run_cli(argv, capsys)
    assert code == 2
    assert f"argument --samples: at most {cap}, got {cap + 1}: " in err and why in err, err
    assert not (tmp_path / "o").exists()
    code, _, err = run_cli([*argv[:3], "1000000", *argv[4:]], capsys)
    assert code == 2 and "got 1000000" in err
    # The cap itself is accepted (not run here: seconds).
    module = cstudy if study == "circle" else fstudy
    assert study_command._samples(module)(str(cap)) == cap
    # The Python API has the same cap.
    run = cstudy.circle_study if study == "circle" else fstudy.friction_study
    with pytest.raises(ValueError, match=f"samples: at most {cap}, got {cap + 1}: "):
        run(hexapod.Machine.ingersoll(), samples=cap + 1)
    with pytest.raises(ValueError, match="samples: must be at least 2, got 1"):
        run(hexapod.Machine.ingersoll(), samples=1)


def test_the_help_states_the_caps(capsys: pytest.CaptureFixture[str]) -> None:
    for study, cap in (("circle", cstudy.MAX_SAMPLES), ("friction", fstudy.MAX_SAMPLES)):
        assert cli.main(["study", study, "--help"]) == 0
        assert f"at most {cap}" in re.sub(r"\s+", " ", capsys.readouterr().out)


# --- progress through every phase -------------------------------------------------------


def test_the_bar_runs_through_the_study_the_csv_and_the_figure(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(study_command, "Progress", EagerProgress)
    monkeypatch.setattr(tables, "_CSV_BLOCK", 100)  # the CSV in blocks of 100 rows
    plotted: list[str] = []
    monkeypatch.setattr(study_command.studies, "plotting_available", lambda: True)
    for name in ("plot_fig8", "plot_fig10"):
        for module in (cstudy, fstudy):
            if hasattr(module, name):
                monkeypatch.setattr(
                    module, name, lambda result, path, name=name: plotted.append(name)
                )
    for study, figure, samples in (("circle", "fig8", "5001"), ("friction", "fig10", "801")):
        argv = ["study", study, "--samples", samples, "--out", str(tmp_path)]
        code, _, err = run_cli(argv, capsys)
        assert code == 0, err
        shown = [float(x) for x in re.findall(rf"\rstudy {study} \[[#-]+\] +([\d.]+) %", err)]
        assert shown == sorted(shown) and shown[-1] == 100.0 and err.endswith("100.0 %\n")
        # The study's share, then the CSV's blocks (85 to 95 %), then the figure (95 %).
        assert any(0.0 < x < 85.0 for x in shown)
        assert len([x for x in shown if 85.0 < x < 95.0]) >= 5, shown
        assert 95.0 in shown and (tmp_path / f"{figure}.csv").exists()
    assert plotted == ["plot_fig8", "plot_fig10"]
    # The CSV written in blocks is the one the study's numbers give.
    table = np.loadtxt(tmp_path / "fig10.csv", delimiter=",", skiprows=1)
    assert table.shape == (801, len(fstudy.csv_columns()))
    header = (tmp_path / "fig10.csv").read_text().splitlines()[0]
    assert header == ",".join(fstudy.csv_columns())


# The machine file's own plausibility check warns of such balls too (MachineWarning); here
# the study's error is tested.
@pytest.mark.filterwarnings("ignore::hexapod.MachineWarning")
def test_a_quick_study_draws_no_bar_and_an_error_starts_its_own_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from hexapod.cli._io import Progress

    class Terminal(Progress):  # a terminal, with the usual 1 s before a bar appears
        def __init__(self, label: str) -> None:
            super().__init__(label)
            self.tty = True

    monkeypatch.setattr(study_command, "Progress", Terminal)
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    code, _, err = run_cli(["study", "circle", "--samples", "50", "--out", str(tmp_path)], capsys)
    assert code == 0 and "\r" not in err and err.startswith("hexapod: matplotlib is not")

    monkeypatch.setattr(study_command, "Progress", EagerProgress)
    argv = ["study", "friction", "--ball-radius", "15", "--out", str(tmp_path)]
    code, _, err = run_cli(argv, capsys)
    assert code == 1 and "\nhexapod: study friction failed" in err


def test_the_mu_for_the_papers_03_kn_is_bracketed_from_either_side() -> None:
    """The review of issue 14: "no mu up to 3 reaches it" was printed where a mu does (a mu
    above the given one beyond 3, or below it). A model peak change, saturating in mu as
    mu / sqrt(1 + mu^2) does."""

    def peak_at(scale: float) -> Any:
        return lambda mu: scale * mu / math.sqrt(1 + mu * mu)

    mu = fstudy._coefficient_for(peak_at(400.0), 0.1, peak_at(400.0)(0.1))
    assert mu[1] == "" and abs(400 * mu[0] / math.sqrt(1 + mu[0] ** 2) - 300) < 1.0
    # Given a mu past the answer: bracketed below it.
    high = fstudy._coefficient_for(peak_at(400.0), 5.0, peak_at(400.0)(5.0))
    assert high[1] == "" and abs(high[0] - mu[0]) < 2e-3 * mu[0]
    # Given a small mu, the answer past 3 is found.
    far = fstudy._coefficient_for(peak_at(310.0), 0.1, peak_at(310.0)(0.1))
    assert far[0] > 3.0 and abs(310 * far[0] / math.sqrt(1 + far[0] ** 2) - 300) < 1.0
    # Saturating below 0.3 kN: said so.
    short = fstudy._coefficient_for(peak_at(250.0), 0.1, peak_at(250.0)(0.1))
    assert math.isnan(short[0]) and short[1].startswith("falls short")

    def failing(mu: float) -> float:
        if mu > 0.6:
            raise hexapod.NotConvergedError("friction: not converged")
        return 400.0 * mu

    out = fstudy._coefficient_for(failing, 0.1, 40.0)
    assert math.isnan(out[0]) and "out of its range" in out[1], out

    # A fixed point that stalls at one odd mu (the bisection's 1.5 here) is stepped around.
    def stalls_at_one_mu(mu: float) -> float:
        if abs(mu - 1.5) < 1e-9:
            raise hexapod.NotConvergedError("friction: not converged")
        return float(peak_at(360.0)(mu))

    mu, why = fstudy._coefficient_for(stalls_at_one_mu, 0.1, stalls_at_one_mu(0.1))
    assert why == "" and abs(360 * mu / math.sqrt(1 + mu * mu) - 300) < 1.0, (mu, why)


def test_the_friction_study_on_a_machine_in_mm_is_the_study_in_m() -> None:
    """The review of issue 14: the study wrote SI ball radii into the file-unit dict, so on a
    machine written in mm its balls were 1000 times too small."""
    m = desk()
    d = m.to_dict(units="mm")
    assert d["units"] == "mm" and d["friction"]["ball_radius"] == pytest.approx(5.0)  # 5 mm balls
    mm = hexapod.Machine.from_dict(d)
    assert mm.units == "mm" and mm.friction["ball_radius"] == pytest.approx(
        m.friction["ball_radius"]
    )
    si, si_mm = (
        fstudy.friction_study(x, samples=21, radius=0.02, ball_radius=0.01) for x in (m, mm)
    )
    np.testing.assert_allclose(si_mm.difference, si.difference, rtol=1e-9, atol=1e-9)
    assert np.abs(si.difference).max() > 0.1  # friction does act
    assert m.to_dict(units="m") == m.to_dict() and "units" not in m.to_dict(units="m")
    with pytest.raises(hexapod.HexapodError, match='units: expected "m", "mm" or "in"'):
        m.to_dict(units="cm")
