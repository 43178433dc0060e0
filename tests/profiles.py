"""The hypothesis profiles of the suite, registered and loaded by conftest.py.

- ``ci`` (the default: ``make test``, ``.ci/run``): derandomized (the examples are a function
  of the test's source, the same on every run and every machine) and without an example
  database, so a failure found once is not replayed from ``.hypothesis/`` ever after: the
  suite's outcome depends on the checkout alone.
- ``fuzz`` (``make fuzz``, or ``HYPOTHESIS_PROFILE=fuzz``): random, with ten times the
  examples; no database either. Run it with ``--hypothesis-seed=N`` to replay a failure.

Timing never decides an outcome: no deadline, no too-slow health check (on a loaded machine
both would fail tests that are right).
"""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

CI_EXAMPLES = 100
FUZZ_FACTOR = 10

_COMMON: dict[str, object] = {
    "database": None,
    "print_blob": True,
    "deadline": None,
    "suppress_health_check": [HealthCheck.too_slow],
}

settings.register_profile("ci", derandomize=True, max_examples=CI_EXAMPLES, **_COMMON)
settings.register_profile(
    "fuzz", derandomize=False, max_examples=FUZZ_FACTOR * CI_EXAMPLES, **_COMMON
)


def load() -> None:
    """Loads the profile that ``HYPOTHESIS_PROFILE`` names, ``ci`` without it."""
    settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def examples(n: int) -> int:
    """A test's budget: its own `n` examples in the ``ci`` profile, scaled as the loaded
    profile scales ``max_examples`` (``fuzz``: ten times). An explicit ``max_examples`` in
    ``@settings`` overrides the profile's, so a test that wants its own count passes this."""
    return max(1, n * settings().max_examples // CI_EXAMPLES)
