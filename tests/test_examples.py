"""Every script in examples/ runs, and says what it is meant to say, so none can rot."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXPECT = {
    "own_machine.py": ["fk: converged True", "actuator forces at rest (N)"],
    "fk_loop.py": ["worst pose error", "batch: all converged True"],
    "fig8.py": ["Peak-to-peak over the whole motion (N)", "gravity"],
    "fig10.py": [
        "largest force change per strut (N)",
        "pay the friction loss at every sample: True",
    ],
    "simulation.py": ["compensated:", "peak motor current (A)"],
}


def test_every_example_is_listed() -> None:
    assert {p.name for p in (ROOT / "examples").glob("*.py")} == set(EXPECT)


@pytest.mark.parametrize("script", sorted(EXPECT))
def test_example_runs(script: str, tmp_path: Path) -> None:
    r = subprocess.run(
        [sys.executable, str(ROOT / "examples" / script), str(tmp_path / "out")],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert r.returncode == 0, r.stderr
    for phrase in EXPECT[script]:
        assert phrase in r.stdout, (phrase, r.stdout)


def test_the_simulation_example_shows_what_friction_does(tmp_path: Path) -> None:
    r = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "simulation.py")],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    errors = [float(x) for x in re.findall(r"error ([\d.e+-]+) m", r.stdout)]
    assert len(errors) == 3, r.stdout
    exact, uncompensated, compensated = errors
    assert exact < 1e-9 and compensated < 1e-8 and uncompensated > 1e-4, errors
