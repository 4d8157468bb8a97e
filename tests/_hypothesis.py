"""Shared hypothesis settings: deterministic (derandomized) runs for CI, no deadlines."""

from hypothesis import HealthCheck, settings


def cfg(n: int):
    """Settings for a property test of ``n`` examples, the same bits on every run."""
    return settings(
        max_examples=n,
        deadline=None,
        derandomize=True,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    )
