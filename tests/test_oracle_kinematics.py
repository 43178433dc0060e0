"""The Rust kinematics against the independent numpy oracle (tests/oracle/), to 1e-12
relative, on 1000 random poses near home for every joint code. Both sides see the same
machine: the oracle is built from `Machine.to_dict()`."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

import hexapod
import oracle
from paper import MIXED_JOINTS, Q0_TABLE3, Q_EQ30, near_home

N_POSES = 1000
RTOL = 1e-12


def _machines() -> dict[str, hexapod.Machine]:
    out = {j: hexapod.Machine.ingersoll(j) for j in ("US", "SU", "SS")}
    # A machine whose every number differs from the default, with a mixed joint list.
    d = out["US"].to_dict()
    d["struts"]["joints"] = list(MIXED_JOINTS)
    rng = np.random.default_rng(7)
    d["struts"]["u_axes"] = (rng.normal(size=(6, 3))).tolist()
    d["platform"]["points"] = (np.array(d["platform"]["points"]) * 1.1 + 0.01).tolist()
    d["base"]["points"] = (
        np.array(d["base"]["points"]) + rng.uniform(-0.05, 0.05, (6, 3))
    ).tolist()
    out["mixed, perturbed"] = hexapod.Machine.from_dict(d)
    return out


MACHINES = _machines()


def _rel_err(a: np.ndarray, b: np.ndarray) -> float:
    """Largest per-sample error, relative to the sample's largest entry."""
    n = a.shape[0]
    diff = np.abs(a - b).reshape(n, -1).max(axis=1)
    scale = np.abs(b).reshape(n, -1).max(axis=1)
    return float(np.max(diff / scale))


@pytest.fixture(scope="module")
def samples() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(2003)
    q = near_home(rng, N_POSES, 0.2, 0.2)
    qd = rng.uniform(-1.0, 1.0, (N_POSES, 6))
    qdd = rng.uniform(-3.0, 3.0, (N_POSES, 6))
    return q, qd, qdd


CASES: list[tuple[str, int, Callable[..., np.ndarray]]] = [
    ("ik", 1, oracle.ik),
    ("jacobian_inv", 1, oracle.jacobian_inv),
    ("jacobian_inv_dot", 2, oracle.jacobian_inv_dot),
    ("strut_velocities", 2, oracle.strut_velocities),
    ("strut_accelerations", 3, oracle.strut_accelerations),
]


@pytest.mark.parametrize("name", list(MACHINES))
@pytest.mark.parametrize(("method", "nargs", "reference"), CASES, ids=[c[0] for c in CASES])
def test_kinematics_match_oracle(
    name: str,
    method: str,
    nargs: int,
    reference: Callable[..., np.ndarray],
    samples: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> None:
    m = MACHINES[name]
    om = oracle.machine_from_dict(m.to_dict())
    args = samples[:nargs]
    ours = getattr(m, method)(*args)
    theirs = np.array([reference(om, *row) for row in zip(*args, strict=True)])
    assert ours.shape == theirs.shape
    assert _rel_err(ours, theirs) < RTOL


def test_fk_iterates_match_oracle() -> None:
    m = MACHINES["SS"]
    om = oracle.machine_from_dict(m.to_dict())
    l = m.ik(Q_EQ30)
    q, k, res, hist = oracle.fk(om, l, Q0_TABLE3, tol=1e-6)
    r = m.fk(l, guess=Q0_TABLE3, tol=1e-6, history=True, method="euler")
    assert r.iterations == k == 3
    assert r.history is not None
    np.testing.assert_allclose(r.history, np.array(hist), rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.q, q, rtol=0, atol=1e-12)
    assert abs(r.residual - res) < 1e-12


def _assert_same_tree(ours: object, theirs: object, path: str = "") -> None:
    if isinstance(theirs, dict):
        assert isinstance(ours, dict) and set(ours) == set(theirs), path
        for k in theirs:
            _assert_same_tree(ours[k], theirs[k], f"{path}.{k}")
    elif isinstance(theirs, str):
        assert ours == theirs, path
    else:
        # U axes are normalised by each side in its own arithmetic: allow an ulp or two.
        np.testing.assert_allclose(np.asarray(ours), np.asarray(theirs), rtol=0, atol=1e-15)


@pytest.mark.parametrize("joints", ["SS", "US", "SU"])
def test_default_machine_matches_the_oracles_typed_in_numbers(joints: str) -> None:
    """The oracle types the built-in machine's numbers in by itself (docs/machine-file.md, "A
    complete file, annotated"): every oracle comparison above builds the oracle from the Rust
    machine, so this is what checks `Machine.ingersoll` itself."""
    ours = hexapod.Machine.ingersoll(joints).to_dict()
    # The two keys that issue 6 added (the oracle, like the paper, knows only z-x-z and has
    # no home key): checked against that annotated file here, the rest against the oracle's tree.
    assert ours.pop("orientation") == "ZXZ"
    np.testing.assert_array_equal(ours.pop("home"), [0.0, 0.3, 0.0, 0.0, -np.pi / 2, 0.0])
    _assert_same_tree(ours, oracle.ingersoll_dict(joints))
