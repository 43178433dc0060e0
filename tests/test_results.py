"""The typed results that replaced dicts: `InverseDynamicsDetails`, `WorkspaceReport`,
`Limits`, `SingularityReport`, `ActuatorModel`, `StepLimit`. Their attributes (the old keys,
the same values), repr, pickling, equality, the deprecated dict interface kept for one
release, and the stub's agreement with the classes."""

from __future__ import annotations

import ast
import inspect
import pickle
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import hexapod
from paper import Q_EQ30

STUB = Path(hexapod.__file__).with_name("_core.pyi")
QD = np.array([0.2, -0.1, 0.15, 0.2, -0.3, 0.1])
QDD = np.array([0.5, 0.3, -0.2, 0.4, 0.1, -0.3])

# The keys of the dicts these classes replace, in the dicts' order.
RIGID = (
    "F",
    "tau",
    "f_normal",
    "f_axial",
    "u_moment",
    "reaction_platform",
    "reaction_base",
    "strut_omega",
    "strut_alpha",
    "part1_acceleration",
    "part2_acceleration",
    "u_normal",
)
FRICTION = (
    "friction_platform",
    "friction_base",
    "slip_platform",
    "slip_base",
    "axial_residual",
    "friction_power",
    "T_f",
    "iterations",
    "reaction_change",
)
KEYS: dict[str, tuple[str, ...]] = {
    "InverseDynamicsDetails": RIGID + FRICTION,
    "WorkspaceReport": (
        "in_workspace",
        "reason",
        "strut",
        "lengths",
        "stroke_margin",
        "cone_angles",
        "cone_margin",
        "u_angles",
        "u_margin",
        "cond_j1inv",
        "cond_margin",
        "formulation_margin",
    ),
    "Limits": ("spherical_cone", "u_base", "u_platform", "cond_j1inv_max"),
    "SingularityReport": (
        "det_j1inv",
        "cond_j1inv",
        "formulation_margin",
        "det_jinv",
        "near_configuration_singularity",
        "near_formulation_singularity",
    ),
    "ActuatorModel": ("M_a", "V_a", "K_a", "motor_per_length", "K_t", "K_b", "R", "L"),
    "StepLimit": ("dt_max", "eigenvalue"),
}


def _limited() -> hexapod.Machine:
    d = hexapod.Machine.ingersoll("US").to_dict()
    d["limits"] = {"spherical_cone": 0.5, "u_base": [[-0.4, 0.4], [-0.3, 0.3]]}
    return hexapod.Machine.from_dict(d)


def _outside(m: hexapod.Machine) -> np.ndarray:
    return m.home + np.array([1.5, 0.0, 0.0, 0.0, 0.0, 0.0])  # strut 3 past its stroke


def _results() -> dict[str, Callable[[], Any]]:
    """One way to get each result, by a name for the test ids."""
    m = hexapod.Machine.ingersoll()
    return {
        "details": lambda: m.inverse_dynamics_details(Q_EQ30, QD, QDD),
        "details_friction": lambda: m.inverse_dynamics_details(Q_EQ30, QD, QDD, friction=True),
        "workspace_inside": lambda: m.workspace_report(m.home),
        "workspace_outside": lambda: m.workspace_report(_outside(m)),
        "workspace_u_joints": lambda: _limited().workspace_report(_limited().home),
        "limits": lambda: _limited().limits,
        "singularity": lambda: m.singularity(Q_EQ30),
        "singularity_batch": lambda: m.singularity(np.stack([Q_EQ30, m.home])),
        "actuator_model": m.actuator_model,
        "step_limit": m.step_limit,
    }


RESULTS = _results()


def _present(r: Any) -> list[str]:
    """The keys the dict had: every attribute but those that are None for want of a key."""
    optional = FRICTION + KEYS["Limits"]
    return [k for k in KEYS[type(r).__name__] if not (k in optional and getattr(r, k) is None)]


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return type(a) is type(b) and a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)
    if isinstance(a, float) and isinstance(b, float) and np.isnan(a) and np.isnan(b):
        return True
    return type(a) is type(b) and bool(a == b)


# --- the values ----------------------------------------------------------------------------


def test_inverse_dynamics_details_are_the_dynamics() -> None:
    m = hexapod.Machine.ingersoll()
    for friction in (False, True):
        d = m.inverse_dynamics_details(Q_EQ30, QD, QDD, friction=friction)
        assert isinstance(d, hexapod.InverseDynamicsDetails)
        np.testing.assert_array_equal(d.F, m.inverse_dynamics(Q_EQ30, QD, QDD, friction))
        np.testing.assert_array_equal(d.tau, m.cartesian_forces(Q_EQ30, QD, QDD, friction))
        for name in RIGID:
            value = getattr(d, name)
            assert isinstance(value, np.ndarray) and value.dtype == np.float64, name
            assert value.shape == ((6,) if name in ("F", "tau", "f_axial") else (6, 3)), name
    plain = m.inverse_dynamics_details(Q_EQ30, QD, QDD)
    assert all(getattr(plain, name) is None for name in FRICTION)
    d = m.inverse_dynamics_details(Q_EQ30, QD, QDD, friction=True)
    for name in ("friction_platform", "friction_base", "slip_platform", "slip_base"):
        assert getattr(d, name).shape == (6, 3), name
    assert d.axial_residual is not None and d.axial_residual.shape == (6,)
    assert d.T_f is not None and d.T_f.shape == (6,)
    assert isinstance(d.friction_power, float) and d.friction_power < 0.0
    assert isinstance(d.iterations, int) and d.iterations >= 1
    assert isinstance(d.reaction_change, float)
    tau0 = m.cartesian_forces(Q_EQ30, QD, QDD)
    np.testing.assert_allclose(d.T_f, d.tau - tau0, rtol=0, atol=1e-9 * np.abs(d.tau).max())


def test_workspace_report_and_limits() -> None:
    m = hexapod.Machine.ingersoll()
    inside = m.workspace_report(m.home)
    assert isinstance(inside, hexapod.WorkspaceReport)
    assert inside.in_workspace is True and inside.reason is None and inside.strut is None
    np.testing.assert_array_equal(inside.lengths, m.ik(m.home))
    assert inside.cone_angles.shape == (6, 2) and inside.u_angles.shape == (6, 2)
    assert np.all(np.isnan(inside.u_angles))  # S-S struts have no U joint
    assert inside.cone_margin == np.inf and inside.u_margin == np.inf  # no [limits]
    assert inside.cond_j1inv == pytest.approx(m.singularity(m.home).cond_j1inv)
    out = m.workspace_report(_outside(m))
    assert out.in_workspace is False and out.reason == "stroke" and out.stroke_margin < 0
    assert out.strut == 2 and isinstance(out.strut, int)
    assert m.limits is None
    limits = _limited().limits
    assert isinstance(limits, hexapod.Limits)
    assert limits.spherical_cone == 0.5 and limits.u_base == [[-0.4, 0.4], [-0.3, 0.3]]
    assert limits.u_platform is None and limits.cond_j1inv_max is None  # not set
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert limits  # truthy, without a warning: `if m.limits:` as with the dict


def test_singularity_actuator_model_and_step_limit() -> None:
    m = hexapod.Machine.ingersoll()
    one = m.singularity(Q_EQ30)
    assert isinstance(one, hexapod.SingularityReport)
    assert isinstance(one.det_j1inv, float) and isinstance(one.near_formulation_singularity, bool)
    batch = m.singularity(np.stack([Q_EQ30, m.home]))
    for name in KEYS["SingularityReport"]:
        column = getattr(batch, name)
        assert isinstance(column, np.ndarray) and column.shape == (2,), name
        assert column[0] == getattr(one, name), name
    assert batch.near_configuration_singularity.dtype == np.bool_
    drive = m.actuator_model()
    assert isinstance(drive, hexapod.ActuatorModel)
    assert all(isinstance(getattr(drive, k), float) for k in KEYS["ActuatorModel"])
    actuator = m.actuator
    assert actuator is not None
    assert drive.K_t == actuator["torque_constant"] and drive.K_b == actuator["back_emf_constant"]
    assert actuator["resistance"] == drive.R
    assert actuator["inductance"] == drive.L
    limit = m.step_limit()
    assert isinstance(limit, hexapod.StepLimit)
    assert isinstance(limit.dt_max, float) and 0.0 < limit.dt_max < np.inf
    assert isinstance(limit.eigenvalue, complex) and limit.eigenvalue.real < 0.0


# --- repr, pickling, equality, immutability ------------------------------------------------


@pytest.mark.parametrize("name", sorted(RESULTS))
def test_repr_names_every_attribute_the_dict_had(name: str) -> None:
    r = RESULTS[name]()
    text = repr(r)
    assert text.startswith(type(r).__name__ + "(") and text.endswith(")")
    present = _present(r)
    for key in KEYS[type(r).__name__]:
        assert (f"{key}=" in text) == (key in present), key
    first = present[0]
    assert f"{first}={getattr(r, first)!r}" in text


@pytest.mark.parametrize("name", sorted(RESULTS))
def test_pickle_round_trip(name: str) -> None:
    r = RESULTS[name]()
    for protocol in range(pickle.HIGHEST_PROTOCOL + 1):
        back = pickle.loads(pickle.dumps(r, protocol))
        assert type(back) is type(r)
        for key in KEYS[type(r).__name__]:
            assert _same(getattr(back, key), getattr(r, key)), (protocol, key)
        assert back == r


@pytest.mark.parametrize("name", sorted(RESULTS))
def test_equality_and_immutability(name: str) -> None:
    r, again = RESULTS[name](), RESULTS[name]()
    assert r is not again and r == again  # NaN equal to NaN too
    assert not r != again  # noqa: SIM202 (`!=` is a slot of its own)
    assert r != object() and r != dict(zip(_present(r), _present(r), strict=True))
    with pytest.raises(TypeError, match="unhashable"):
        hash(r)
    with pytest.raises(AttributeError):
        setattr(r, KEYS[type(r).__name__][0], 0.0)


def test_equality_sees_every_attribute() -> None:
    m = hexapod.Machine.ingersoll()
    a = m.inverse_dynamics_details(Q_EQ30, QD, QDD, friction=True)
    kwargs = {k: getattr(a, k) for k in KEYS["InverseDynamicsDetails"]}
    assert hexapod.InverseDynamicsDetails(**kwargs) == a
    for key in ("F", "u_normal", "T_f", "iterations"):
        changed = dict(kwargs)
        changed[key] = changed[key] + 1
        assert hexapod.InverseDynamicsDetails(**changed) != a, key
    missing = dict(kwargs, T_f=None)
    assert hexapod.InverseDynamicsDetails(**missing) != a
    assert m.workspace_report(m.home) != m.workspace_report(_outside(m))
    assert m.singularity(Q_EQ30) != m.singularity(m.home)


# --- the dict interface, deprecated --------------------------------------------------------


@pytest.mark.parametrize("name", sorted(RESULTS))
def test_getitem_still_works_with_a_deprecation_warning(name: str) -> None:
    r = RESULTS[name]()
    cls = type(r).__name__
    for key in _present(r):
        with pytest.warns(DeprecationWarning, match=rf"use the attribute \.{key}\b") as got:
            value = r[key]
        assert value is getattr(r, key)
        assert len(got) == 1 and cls in str(got[0].message)
        assert got[0].filename == __file__  # the warning points at the caller's line
    for key in [*set(KEYS[cls]) - set(_present(r)), "no_such_key"]:
        with (
            pytest.warns(DeprecationWarning, match=rf'{cls}\["{key}"\] is deprecated'),
            pytest.raises(KeyError, match=key),
        ):
            r[key]


@pytest.mark.parametrize("name", sorted(RESULTS))
def test_in_keys_and_iteration_still_work_with_a_deprecation_warning(name: str) -> None:
    r = RESULTS[name]()
    present = _present(r)
    for key in KEYS[type(r).__name__]:
        with pytest.warns(DeprecationWarning, match=rf"use the attribute \.{key}\b"):
            assert (key in r) == (key in present), key
    with pytest.warns(DeprecationWarning, match="read its attributes"):
        assert "no_such_key" not in r
    with pytest.warns(DeprecationWarning, match="read its attributes"):
        assert 0 not in r
    with pytest.warns(DeprecationWarning, match=r"\.keys\(\) is deprecated"):
        keys = r.keys()
    assert list(keys) == present and keys == set(present)  # a dict's keys view, as before
    with pytest.warns(DeprecationWarning, match=r"iter\(\w+\) is deprecated"):
        assert list(r) == present
    with pytest.warns(DeprecationWarning, match="is deprecated"):
        as_dict = dict(r)  # what a caller that copied the dict does: keys() and []
    assert list(as_dict) == present
    assert all(as_dict[k] is getattr(r, k) for k in present)


def test_friction_keys_appear_only_with_friction() -> None:
    m = hexapod.Machine.ingersoll()
    plain = m.inverse_dynamics_details(Q_EQ30, QD, QDD)
    rough = m.inverse_dynamics_details(Q_EQ30, QD, QDD, friction=True)
    with pytest.warns(DeprecationWarning, match="friction_power"):
        assert "friction_power" not in plain and "friction_power" in rough
    with pytest.warns(DeprecationWarning, match="T_f"), pytest.raises(KeyError):
        plain["T_f"]
    with pytest.warns(DeprecationWarning, match="T_f"):
        assert rough["T_f"] is rough.T_f


# --- the stub and the exports --------------------------------------------------------------


def _stub_classes() -> dict[str, ast.ClassDef]:
    tree = ast.parse(STUB.read_text())
    return {n.name: n for n in tree.body if isinstance(n, ast.ClassDef) and n.name in KEYS}


@pytest.mark.parametrize("cls", sorted(KEYS))
def test_stub_and_exports_match_the_class(cls: str) -> None:
    runtime = getattr(hexapod, cls)
    assert runtime is getattr(hexapod._core, cls) and cls in hexapod.__all__
    assert runtime.__module__ == "hexapod"  # where pickle looks for it
    attrs = [
        k
        for k, v in vars(runtime).items()
        if inspect.ismemberdescriptor(v) or inspect.isgetsetdescriptor(v)
    ]
    assert sorted(attrs) == sorted(KEYS[cls])
    assert all(vars(runtime)[k].__doc__ for k in attrs)  # each attribute documented
    assert runtime.__doc__
    stub = _stub_classes()[cls]
    properties = [
        f.name
        for f in stub.body
        if isinstance(f, ast.FunctionDef)
        and any(isinstance(d, ast.Name) and d.id == "property" for d in f.decorator_list)
    ]
    assert properties == list(KEYS[cls])
    new = next(f for f in stub.body if isinstance(f, ast.FunctionDef) and f.name == "__new__")
    params = [a.arg for a in new.args.args[1:]]
    assert params == list(inspect.signature(runtime).parameters) == list(KEYS[cls])
