"""Forward kinematics and assembly modes (issue 14, item 5): `hexapod fk --guess 0 0 -0.4 0 0 0`
on a Z-up machine answered with the platform below the base, `converged 1`, exit 0."""

from __future__ import annotations

import json
import pickle

import numpy as np
import pytest

import hexapod
from hexapod.cli import main

DESK = hexapod.Machine.example("desk")  # Z up, base and platform joints each in a plane


def _mirror_case() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A pose of the desk machine, its lengths, and a guess on the other side of the base."""
    q = np.asarray(DESK.home) + np.array([0.004, -0.003, 0.002, 0.02, -0.01, 0.03])
    guess = np.array([0.0, 0.0, -DESK.home[2], 0.0, 0.0, 0.0])
    return q, DESK.ik(q), guess


def test_the_mirror_image_below_the_base_is_not_an_answer() -> None:
    q, l, guess = _mirror_case()
    r = DESK.fk(l, guess=guess)
    # Newton found a true solution of the lengths ...
    assert r.residual < 1e-10
    np.testing.assert_allclose(DESK.ik(r.q, check_limits=False), l, atol=1e-10)
    # ... below the base, in another assembly mode: no answer by default.
    assert r.q[2] < 0 and not r.branch_ok and not r.converged
    anyr = DESK.fk(l, guess=guess, branch="any")
    assert anyr.converged and not anyr.branch_ok
    np.testing.assert_array_equal(anyr.q, r.q)
    home = DESK.fk(l)
    assert home.converged and home.branch_ok and np.max(np.abs(home.q - q)) < 1e-10
    with pytest.raises(hexapod.HexapodError, match='branch: expected "home" or "any"'):
        DESK.fk(l, branch="mirror")


def test_a_batch_reports_each_row_and_warm_starts_only_from_answers() -> None:
    _, l, guess = _mirror_case()
    ls = np.vstack([l, l, l])
    guesses = np.vstack([np.asarray(DESK.home), guess, np.asarray(DESK.home)])
    r = DESK.fk(ls, guess=guesses)
    assert r.branch_ok.dtype == np.bool_ and r.branch_ok.tolist() == [True, False, True]
    assert r.converged.tolist() == [True, False, True]
    # A warm-started batch never starts a row from a rejected answer.
    r = DESK.fk(ls)
    assert bool(np.all(r.converged & r.branch_ok))


def test_every_method_reports_the_mode_and_results_pickle() -> None:
    _, l, guess = _mirror_case()
    for method in ("newton", "damped", "euler"):
        try:
            r = DESK.fk(l, guess=guess, method=method)
        except hexapod.SingularError:
            continue  # the paper's Euler iteration cannot start on its singular set
        if r.residual < 1e-10:
            assert r.branch_ok == (r.q[2] > 0), (method, r)
            assert r.converged == r.branch_ok, (method, r)
    r = DESK.fk(l, guess=guess)
    back = pickle.loads(pickle.dumps(r))
    assert back.branch_ok is False and back.converged is False
    assert "branch_ok=False" in repr(r)


def test_the_command_line_exits_1_for_another_mode_unless_any_branch(
    capsys: pytest.CaptureFixture[str],
) -> None:
    _, l, guess = _mirror_case()
    lengths = [repr(float(x)) for x in l]
    argv = ["fk", "--machine", "desk", "--lengths", *lengths, "--guess", *map(str, guess)]
    assert main([*argv, "--json"]) == 1
    out, err = capsys.readouterr()
    row = json.loads(out)[0]
    assert row["converged"] is False and row["branch_ok"] is False and row["Z"] < 0
    assert "another assembly mode than home's" in err and "--any-branch" in err, err
    assert main([*argv, "--json", "--any-branch"]) == 0
    row = json.loads(capsys.readouterr()[0])[0]
    assert row["converged"] is True and row["branch_ok"] is False
    # The default guess, home, finds home's mode.
    assert main(["fk", "--machine", "desk", "--lengths", *lengths]) == 0
