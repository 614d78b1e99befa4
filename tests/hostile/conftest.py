"""Hypothesis profiles of the hostile-input tests (robustness to hostile input).

Every property exists twice: ``test_x`` runs in CI with the profile named by the
``PRTV_HOSTILE_PROFILE`` environment variable (default ``hostile-ci``: few examples,
derandomised, no shrinking so that a hang found costs one time-out, not hundreds), and
``test_x_soak`` is marked ``slow`` and runs with ``hostile-slow`` (``pytest -m slow
tests/hostile``: over 2,000 examples in all, random, with shrinking off for the same reason;
use ``hostile-dev`` to get shrunk examples).
"""

from __future__ import annotations

from hypothesis import HealthCheck, Phase, settings

_COMMON = dict(
    deadline=None,
    suppress_health_check=list(HealthCheck),
    print_blob=True,
)
settings.register_profile(
    "hostile-ci", max_examples=20, derandomize=True, database=None,
    phases=(Phase.explicit, Phase.generate), **_COMMON)
settings.register_profile(
    "hostile-slow", max_examples=200, phases=(Phase.explicit, Phase.reuse, Phase.generate),
    **_COMMON)
settings.register_profile("hostile-dev", max_examples=200, **_COMMON)

PROFILE_ENV = "PRTV_HOSTILE_PROFILE"
