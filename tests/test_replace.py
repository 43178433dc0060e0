"""`Machine.replace`: one table changed without a dict round trip, validated once."""

from __future__ import annotations

import pickle
import warnings

import numpy as np
import pytest

import hexapod
from hexapod import Machine, MachineFileError, MachineWarning


@pytest.fixture
def m() -> Machine:
    return Machine.ingersoll("US")


def test_a_partial_table_changes_only_its_keys(m: Machine) -> None:
    r = m.replace(friction={"coefficient": 0.3})
    assert r.friction["coefficient"] == 0.3
    assert r.friction["ball_radius"] == m.friction["ball_radius"]
    # The same machine as the dict round trip gives, and nothing else changed.
    d = m.to_dict(units="m")
    d["friction"]["coefficient"] = 0.3
    assert r == Machine.from_dict(d)
    assert m.friction["coefficient"] == 0.1
    q, z = m.home, np.zeros(6)
    assert np.array_equal(r.inverse_dynamics(q, z, z), m.inverse_dynamics(q, z, z))


def test_each_table_and_its_errors_name_the_field(m: Machine) -> None:
    a = m.replace(actuator={"resistance": 2.0})
    assert a.actuator["resistance"] == 2.0 and a.actuator["inductance"] == m.actuator["inductance"]
    assert m.limits is None
    assert m.replace(limits={"spherical_cone": 0.5}).limits is not None
    for kwargs, field in [
        ({"friction": {"coefficient": -1.0}}, "friction.coefficient"),
        ({"friction": {"nonsense": 1.0}}, "friction.nonsense"),
        ({"actuator": {"resistance": "high"}}, "actuator.resistance"),
        ({"limits": {"spherical_cone": -0.1}}, "limits.spherical_cone"),
        ({"payload": {"mass": -3.0}}, "payload.mass"),
        ({"payload": {"com": [0.0, 0.0, 0.0]}}, "payload.mass"),
        ({"friction": 0.2}, "friction"),
    ]:
        with pytest.raises(MachineFileError) as e:
            m.replace(**kwargs)  # type: ignore[arg-type]
        assert e.value.field == field, (kwargs, e.value)


def test_a_payload_adds_its_weight_to_the_struts(m: Machine) -> None:
    # At rest the struts carry the weight: a payload on the platform's centre of mass adds
    # its weight to the vertical force the struts exert (tau_y = J^-T F along world Y).
    q, z = m.home, np.zeros(6)
    loaded = m.replace(payload={"mass": 100.0, "com": [0.05, 0.02, -0.1]})
    assert loaded.platform_mass == m.platform_mass + 100.0
    extra = loaded.cartesian_forces(q, z, z) - m.cartesian_forces(q, z, z)
    assert extra[1] == pytest.approx(100.0 * 9.81, rel=1e-12)
    assert pickle.loads(pickle.dumps(loaded)) == loaded


def test_replace_warns_as_loading_does(m: Machine) -> None:
    with pytest.warns(MachineWarning, match="ball_radius"):
        m.replace(friction={"ball_radius": 5.0})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m.replace(friction={"ball_radius": 0.03})
    assert isinstance(m.replace(), hexapod.Machine)
