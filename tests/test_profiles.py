"""The suite's outcome depends on the checkout alone: `make test` draws the same hypothesis
examples on every run and keeps no example database; `make fuzz` draws new ones, more of
them; every test has a time limit."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st


def _draws(profile: settings) -> list[float]:
    seen: list[float] = []

    @settings(profile, max_examples=20)
    @given(st.floats(allow_nan=False))
    def probe(x: float) -> None:
        seen.append(x)

    probe()
    return seen


def test_make_test_draws_the_same_examples_on_every_run(pytestconfig: pytest.Config) -> None:
    ci = settings.get_profile("ci")
    assert ci.derandomize and ci.database is None and ci.deadline is None
    first = _draws(ci)
    assert len(set(first)) > 5 and _draws(ci) == first
    # The profile this run loaded: ci unless HYPOTHESIS_PROFILE or --hypothesis-profile say
    # otherwise; none keeps a database, so nothing found once is replayed ever after.
    name = pytestconfig.getoption("--hypothesis-profile") or os.environ.get(
        "HYPOTHESIS_PROFILE", "ci"
    )
    assert settings.default is settings.get_profile(name)
    assert settings.default.database is None


def _budget_under(profile: str | None) -> int:
    """`profiles.examples(300)` in a fresh interpreter, as `make test` (None) and `make fuzz`
    (HYPOTHESIS_PROFILE=fuzz) load it."""
    env = {k: v for k, v in os.environ.items() if k != "HYPOTHESIS_PROFILE"}
    if profile is not None:
        env["HYPOTHESIS_PROFILE"] = profile
    code = "import profiles; profiles.load(); print(profiles.examples(300))"
    out = subprocess.run(
        [sys.executable, "-c", code],
        cwd=Path(__file__).parent,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return int(out.stdout)


def test_the_fuzz_profile_is_random_and_ten_times_larger() -> None:
    fuzz = settings.get_profile("fuzz")
    assert not fuzz.derandomize and fuzz.database is None
    assert fuzz.max_examples == 10 * settings.get_profile("ci").max_examples
    # A test's own budget (an explicit max_examples) scales with the loaded profile.
    assert _budget_under(None) == 300
    assert _budget_under("fuzz") == 3000


def test_every_test_has_a_time_limit(pytestconfig: pytest.Config) -> None:
    # A hang in the extension (an iteration whose cap failed) must fail the run, not stall
    # it: the thread method works while Rust holds the GIL, where a signal would wait.
    assert pytestconfig.pluginmanager.hasplugin("timeout")
    assert float(pytestconfig.getini("timeout")) == 300
    assert pytestconfig.getini("timeout_method") == "thread"
