"""The fuzz tests' budget: a few seconds in ``make test``, as long as wanted in ``make fuzz``.

Fuzz tests are marked ``fuzz`` and take their settings from :func:`budget`. By
default (``make test``) each runs ``quick`` derandomized examples: the same ones on
every run, so the suite stays fast and deterministic. With the hypothesis profile
``fuzz`` (``make fuzz``: ``HYPOTHESIS_PROFILE=fuzz``, registered in
``tests/conftest.py``) they run the profile's many random examples instead.
"""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

__all__ = ["LONG", "budget"]

LONG = os.environ.get("HYPOTHESIS_PROFILE") == "fuzz"
"""Whether this is the long fuzz session."""

_SLOW = [HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much]


def budget(quick: int) -> settings:
    """Settings of a fuzz test: ``quick`` fixed examples, or the fuzz profile's."""
    if LONG:
        return settings(deadline=None, suppress_health_check=_SLOW)
    return settings(
        max_examples=quick,
        derandomize=True,
        deadline=None,
        suppress_health_check=_SLOW,
        database=None,
    )
