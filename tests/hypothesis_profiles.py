"""Example budgets of the safe-side property tests: fast by default, many in CI.

Two Hypothesis profiles, both derived from the suite's deterministic "msea"
profile of conftest.py (derandomized: the same examples every run, no
database, no deadline):

- ``fast`` (the default): each test's own example count, a few seconds a test;
- ``ci``: ``CI_FACTOR`` times as many examples.

The environment selects the profile: ``HYPOTHESIS_PROFILE=ci`` (or ``fast``);
without it, ``CI=true`` (what ``.ci/run`` is run with) selects ``ci``. Use
:func:`safe_side` as a test's ``@settings``::

    @safe_side(200)  # 200 examples, 2000 in CI
    @given(...)
    def test_...(...):
"""

import os

from hypothesis import settings

#: Examples in the ``ci`` profile per example of the ``fast`` one.
CI_FACTOR = 10

settings.register_profile("fast", derandomize=True, deadline=None, database=None, print_blob=True)
settings.register_profile("ci", settings.get_profile("fast"))


def profile_name() -> str:
    """``fast`` or ``ci``, from HYPOTHESIS_PROFILE, else from CI (module doc)."""
    name = os.environ.get("HYPOTHESIS_PROFILE", "").strip().lower()
    if name in ("fast", "ci"):
        return name
    return "ci" if os.environ.get("CI", "").strip().lower() in ("1", "true", "yes") else "fast"


def safe_side(max_examples: int) -> settings:
    """The selected profile with ``max_examples`` (times ``CI_FACTOR`` in ``ci``)."""
    factor = CI_FACTOR if profile_name() == "ci" else 1
    return settings(settings.get_profile(profile_name()), max_examples=max_examples * factor)
