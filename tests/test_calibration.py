"""Kinematic calibration: the exact parameter Jacobian against Richardson-extrapolated central
differences of `Machine.ik` on perturbed machines, the truth recovered from noise-free data,
the 4-sigma check with a laser tracker's noise, and the combinations one orientation cannot
see."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import hexapod
from hexapod import calibration as cal


def perturbed_truth(m: hexapod.Machine, seed: int) -> np.ndarray:
    """The nominal parameters with 1 mm joint errors and 0.5 mm offsets (uniform)."""
    rng = np.random.default_rng(seed)
    return cal.parameters_of(m) + np.concatenate(
        [rng.uniform(-1e-3, 1e-3, 36), rng.uniform(-5e-4, 5e-4, 6)]
    )


def spread_poses(m: hexapod.Machine, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.asarray(m.home) + rng.uniform(-0.15, 0.15, (n, 6))


def richardson(f, x: np.ndarray, k: int, h: float) -> np.ndarray:  # type: ignore[no-untyped-def]
    def d(h: float) -> np.ndarray:
        up, down = x.copy(), x.copy()
        up[k] += h
        down[k] -= h
        return (f(up) - f(down)) / (2 * h)

    return (4 * d(h / 2) - d(h)) / 3


@pytest.mark.parametrize("joints", ["SS", "US", "SU"])
@pytest.mark.parametrize("perturbed", [False, True])
def test_the_parameter_jacobian_is_the_derivative_of_ik(joints: str, perturbed: bool) -> None:
    nominal = hexapod.Machine.ingersoll(joints)
    x = perturbed_truth(nominal, 3) if perturbed else cal.parameters_of(nominal)
    for q in spread_poses(nominal, 3, seed=11):

        def lengths(p: np.ndarray, q: np.ndarray = q) -> np.ndarray:
            return cal.reported_lengths(cal.machine_with(nominal, p), p[36:], q)

        jac = cal.machine_with(nominal, x).ik_parameter_jacobian(q)
        assert jac.shape == (6, 42)
        for k in range(42):
            fd = richardson(lengths, x, k, 1e-3)
            np.testing.assert_allclose(jac[:, k], fd, rtol=1e-8, atol=1e-8)


def test_the_batch_jacobian_is_the_single_ones(ss: hexapod.Machine) -> None:
    q = spread_poses(ss, 4, seed=2)
    batch = ss.ik_parameter_jacobian(q, threads=2)
    assert batch.shape == (4, 6, 42)
    for k in range(4):
        assert np.array_equal(batch[k], ss.ik_parameter_jacobian(q[k]))
    with pytest.raises(ValueError, match="q"):
        ss.ik_parameter_jacobian([0.0, np.nan, 0.0, 0.0, -1.5, 0.0])


@pytest.mark.parametrize("joints", ["SS", "US", "SU"])
def test_noise_free_measurements_recover_the_truth(joints: str) -> None:
    nominal = hexapod.Machine.ingersoll(joints)
    truth = perturbed_truth(nominal, 1)
    q = spread_poses(nominal, 60, seed=5)
    lengths = cal.reported_lengths(cal.machine_with(nominal, truth), truth[36:], q)
    c = cal.calibrate(nominal, q, lengths)
    assert np.max(np.abs(c.all_parameters() - truth)) < 1e-9
    assert c.residual_rms < 1e-12 < 1e-4 < c.initial_rms
    assert c.unidentifiable == () and np.all(np.isfinite(c.std))
    assert c.parameters == cal.PARAMETER_NAMES
    assert "0 combination" not in c.report() and "base[0].x" in c.report()


def test_with_tracker_noise_every_parameter_is_within_4_sigma(ss: hexapod.Machine) -> None:
    """10 um and 20 urad (1 sigma per axis) on the measured poses, the lengths exact."""
    rng = np.random.default_rng(20)
    truth = perturbed_truth(ss, 4)
    q = spread_poses(ss, 60, seed=6)
    lengths = cal.reported_lengths(cal.machine_with(ss, truth), truth[36:], q)
    turn = Rotation.from_rotvec(rng.normal(0.0, 20e-6, (60, 3))).as_matrix()
    measured = ss.pose(q[:, :3] + rng.normal(0.0, 10e-6, (60, 3)), turn @ ss.rotation(q), q)
    c = cal.calibrate(ss, measured, lengths)
    z = (c.estimate - truth) / c.std
    assert np.max(np.abs(z)) < 4.0
    # The noise shows in the residual at its own scale. Some directions are weakly seen over
    # this workspace (sigma of millimetres), but at new poses within it the calibrated model
    # predicts the lengths the machine reports far better than the nominal one.
    assert 3e-6 < c.residual_rms < 3e-5
    new = spread_poses(ss, 100, seed=7)
    real = cal.reported_lengths(cal.machine_with(ss, truth), truth[36:], new)
    before = np.sqrt(np.mean((cal.reported_lengths(ss, np.zeros(6), new) - real) ** 2))
    after = np.sqrt(np.mean((cal.reported_lengths(c.machine, c.offsets, new) - real) ** 2))
    assert after < 0.05 * before


def test_one_orientation_cannot_separate_base_and_platform(ss: hexapod.Machine) -> None:
    truth = perturbed_truth(ss, 2)
    q = spread_poses(ss, 30, seed=8)
    q[:, 3:] = ss.home[3:]
    lengths = cal.reported_lengths(cal.machine_with(ss, truth), truth[36:], q)
    c = cal.calibrate(ss, q, lengths)
    # Per strut, b_i and p_i moved together (p_i by Rᵀ of b_i's move) change no length.
    assert len(c.unidentifiable) == 18
    assert "base[0].x + platform[0].x" in c.unidentifiable
    assert np.all(np.isinf(c.std[:36])) and np.all(np.isfinite(c.std[36:]))
    # What it can see it fits: the offsets and every length.
    np.testing.assert_allclose(c.offsets, truth[36:], atol=1e-9)
    assert c.residual_rms < 1e-12
    assert "18 combination(s) the measurements cannot see" in c.report()


def test_offsets_alone(ss: hexapod.Machine) -> None:
    truth = cal.parameters_of(ss, offsets=[1e-4, -2e-4, 3e-4, 0.0, 5e-5, -1e-4])
    q = spread_poses(ss, 10, seed=9)
    lengths = cal.reported_lengths(ss, truth[36:], q)
    c = cal.calibrate(ss, q, lengths, parameters="offsets")
    assert c.parameters == cal.PARAMETER_NAMES[36:]
    np.testing.assert_allclose(c.offsets, truth[36:], atol=1e-12)
    np.testing.assert_array_equal(c.machine.base_points, ss.base_points)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"parameters": "all"}, ValueError, "parameters: expected one of"),
        ({"poses": np.zeros((10, 5))}, ValueError, r"poses: expected shape \(N, 6\)"),
        ({"lengths": np.zeros((9, 6))}, ValueError, r"lengths: expected shape \(10, 6\)"),
        ({"n": 6}, cal.CalibrationError, "6 poses give 36 lengths, fewer than the 42"),
        ({"nan": (3, 2)}, ValueError, r"lengths: row 3, column 2 is not finite"),
        ({"offsets": [0.0] * 5}, ValueError, r"offsets: expected shape \(6,\)"),
    ],
)
def test_bad_calibration_input(ss: hexapod.Machine, kwargs: dict, error: type, match: str) -> None:
    n = kwargs.pop("n", 10)
    q = spread_poses(ss, n, seed=1)
    lengths = np.asarray(ss.ik(q))
    if "nan" in kwargs:
        lengths[kwargs.pop("nan")] = np.nan
    args = {"poses": q, "lengths": lengths, **kwargs}
    with pytest.raises(error, match=match):
        cal.calibrate(ss, **args)


# ------------------------------------------------------------------------------------------
# The command line and the study.


def _measurements_csv(path, q: np.ndarray, lengths: np.ndarray) -> None:  # type: ignore[no-untyped-def]
    rows = ["X,Y,Z,a1,a2,a3,l1,l2,l3,l4,l5,l6"]
    rows += [
        ",".join(repr(float(v)) for v in np.concatenate([a, b]))
        for a, b in zip(q, lengths, strict=True)
    ]
    path.write_text("\n".join(rows) + "\n")


def test_the_calibrate_command_writes_the_calibrated_machine(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    from cli_helpers import run_cli

    nominal = hexapod.Machine.ingersoll()
    truth = perturbed_truth(nominal, 5)
    q = spread_poses(nominal, 30, seed=3)
    lengths = cal.reported_lengths(cal.machine_with(nominal, truth), truth[36:], q)
    _measurements_csv(tmp_path / "m.csv", q, lengths)
    out = tmp_path / "calibrated.toml"
    code, stdout, err = run_cli(
        ["calibrate", "--measurements", str(tmp_path / "m.csv"), "--out", str(out)], capsys
    )
    assert code == 0, err
    got = hexapod.Machine.from_toml(out)
    np.testing.assert_allclose(cal.parameters_of(got)[:36], truth[:36], atol=1e-9)
    said = re_offsets(out.read_text())
    np.testing.assert_allclose(said, truth[36:], atol=1e-9)
    assert "residual RMS" in stdout and f"wrote {out}" in stdout


def re_offsets(text: str) -> np.ndarray:
    import re

    m = re.search(r"^# offsets = \[(.*)\]$", text, re.M)
    assert m is not None
    return np.array([float(x) for x in m.group(1).split(",")])


@pytest.mark.parametrize(
    ("body", "match"),
    [
        (
            "X,Y,Z,a1,a2,a3,l1,l2,l3,l4,l5,l6\n" + "0,0.3,0,0,-1.5,0,3,3,3,3,3,oops\n" * 8,
            "line 2: column l6 is not a number ('oops')",
        ),
        (
            "l1,l2,l3,l4,l5,l6,X,Y,Z,a1,a2,a3\n"
            + "3,3,3,3,3,3,0,0.3,0,0,-1.5,0\n" * 4
            + "3,3,3,3,3,3,0,,0,0,-1.5,0\n",
            "line 6: column Y is empty",
        ),
        (
            "X,Y,Z,a1,a2,a3,l1,l2,l3,l4,l5,l6\n" + "0,0.3,0,0,-1.5,0,3,3,inf,3,3,3\n" * 8,
            "line 2: column l3 is not finite",
        ),
        ("X,Y,Z,a1,a2,a3,l1,l2,l3,l4,l5\n" + "0,0.3,0,0,-1.5,0,3,3,3,3,3\n" * 8, "l6"),
        (
            "X,Y,Z,a1,a2,a3,l1,l2,l3,l4,l5,l6\n" + "0,0.3,0,0,-1.5,0,3,3,3,3,3,3\n" * 3,
            "3 poses give 18 lengths",
        ),
    ],
)
def test_bad_measurement_files_are_refused_with_row_and_column(
    tmp_path, capsys, body: str, match: str
) -> None:  # type: ignore[no-untyped-def]
    from cli_helpers import run_cli

    (tmp_path / "m.csv").write_text(body)
    code, _, err = run_cli(
        ["calibrate", "--measurements", str(tmp_path / "m.csv"), "--out", str(tmp_path / "c.toml")],
        capsys,
    )
    assert code == 2 and match in err, err
    assert not (tmp_path / "c.toml").exists()


def test_the_calibration_study() -> None:
    from hexapod.studies import calibration as study

    s = study.calibration_study(seed=1, poses=60, checks=200)
    z = study._error_sigma(s)
    assert np.max(np.abs(z)) < 4.0
    before, after = study.statistics(s.before), study.statistics(s.after)
    # Millimetres of pose error before, micrometres after.
    assert before["position_rms"] > 1e-3 and after["position_rms"] < 2e-5
    assert after["angle_rms"] < 0.01 * before["angle_rms"]
    assert "pose error over 200 workspace poses" in study.format_summary(s)


def test_the_calibration_study_writes_its_csv_and_figure(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from hexapod.studies import calibration as study

    s = study.calibration_study(seed=2, poses=20, checks=50)
    study.write_csv(s, tmp_path / "c.csv")
    rows = (tmp_path / "c.csv").read_text().splitlines()
    assert rows[0].split(",") == study.csv_columns() and len(rows) == 43
    assert rows[1].startswith("base[0].x,")
    pytest.importorskip("matplotlib")
    study.plot(s, tmp_path / "c.png")
    assert (tmp_path / "c.png").stat().st_size > 10_000


def test_a_machine_that_homes_at_a_stroke_end(ss: hexapod.Machine) -> None:
    """Trial geometries leave the stroke there; the fit runs on the geometry alone, and the
    calibrated machine derives its home when the nominal one no longer fits, and says so."""
    home = np.asarray(ss.ik(ss.home))
    d = ss.to_dict()
    d["struts"] = {**d["struts"], "length_min": float(home.min())}
    tight = hexapod.Machine.from_dict(d)
    truth = perturbed_truth(ss, 2)
    q = spread_poses(ss, 30, seed=4)
    lengths = cal.reported_lengths(cal.machine_with(ss, truth, geometry_only=True), truth[36:], q)
    c = cal.calibrate(tight, q, lengths)
    assert np.max(np.abs(c.all_parameters() - truth)) < 1e-9
    assert c.machine.stroke == tight.stroke
    assert c.notes and "derives its home" in c.report()


def test_no_redundancy_gives_no_sigma(ss: hexapod.Machine) -> None:
    q = spread_poses(ss, 7, seed=5)
    c = cal.calibrate(ss, q, np.asarray(ss.ik(q)))
    assert np.all(np.isnan(c.std)) and "no redundancy" in c.report()


def test_nearly_one_orientation(ss: hexapod.Machine) -> None:
    """Orientations within 1e-7 rad and 1 um length noise: the 18 combinations are still
    named, and the offsets keep a finite sigma."""
    rng = np.random.default_rng(3)
    truth = perturbed_truth(ss, 2)
    q = spread_poses(ss, 30, seed=8)
    q[:, 3:] = ss.home[3:] + rng.uniform(-1e-7, 1e-7, (30, 3))
    lengths = cal.reported_lengths(cal.machine_with(ss, truth), truth[36:], q)
    c = cal.calibrate(ss, q, lengths + rng.normal(0.0, 1e-6, lengths.shape))
    assert len(c.unidentifiable) == 18
    assert np.all(np.isinf(c.std[:36])) and np.all(np.isfinite(c.std[36:]))
    assert np.all(np.abs(c.offsets - truth[36:]) < 4 * c.std[36:])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"max_evaluations": 0}, "max_evaluations: expected an integer >= 1"),
        ({"max_evaluations": True}, "max_evaluations: expected an integer >= 1"),
        ({"parameters": ["joints"]}, "parameters: expected one of"),
        ({"offsets": [np.nan] * 6}, "offsets: expected finite values"),
    ],
)
def test_bad_fit_options(ss: hexapod.Machine, kwargs: dict, match: str) -> None:
    q = spread_poses(ss, 10, seed=1)
    with pytest.raises(ValueError, match=match):
        cal.calibrate(ss, q, np.asarray(ss.ik(q)), **kwargs)


def test_the_calibration_study_from_the_command_line(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    from cli_helpers import run_cli
    from hexapod.studies import calibration as study
    from hexapod.studies import plotting_available

    out = tmp_path / "study"
    code, text, err = run_cli(
        ["study", "calibration", "--poses", "20", "--seed", "3", "--out", str(out)], capsys
    )
    assert code == 0, err
    rows = (out / "calibration.csv").read_text().splitlines()
    assert rows[0].split(",") == study.csv_columns() and len(rows) == 1 + 42  # the parameters
    assert "pose error over 500 workspace poses" in text
    if plotting_available():
        assert (out / "calibration.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    code, _, err = run_cli(["study", "calibration", "--poses", "6", "--out", str(out)], capsys)
    assert code == 2 and "--poses" in err, err
