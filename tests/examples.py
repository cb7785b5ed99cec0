"""Hypothesis settings shared by the property-based tests: a given number of examples,
derandomized (CI runs the same cases every time), with no per-example deadline (the
first calls load compiled kernels)."""

from hypothesis import HealthCheck, settings


def examples(count):
    return settings(
        max_examples=count,
        deadline=None,
        derandomize=True,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )
