"""The bench's summary statistics: medians, p95, success fractions, ratios, Eq. 6 variance.

Every figure of the tables is computed here from plain lists, so that it can be
checked against hand-computed values. ``None`` stands for "no data" (an empty set,
or a ratio with a missing or zero side) and is printed as "-".
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "eq6_variance",
    "fraction",
    "max_abs_q_deg",
    "max_joint_step_deg",
    "mean",
    "median",
    "p95",
    "ratio",
    "signed_max_angle",
    "summarize",
]


def _array(values):
    return np.asarray(list(values), dtype=float)


def median(values):
    """The median (the mean of the two middle values for an even count); None if empty."""
    v = _array(values)
    return float(np.median(v)) if v.size else None


def p95(values):
    """The 95th percentile, linear between the order statistics (numpy's default)."""
    v = _array(values)
    return float(np.percentile(v, 95.0)) if v.size else None


def mean(values):
    """The arithmetic mean; None if empty."""
    v = _array(values)
    return float(np.mean(v)) if v.size else None


def fraction(flags):
    """The fraction of true values; None if empty."""
    v = [bool(f) for f in flags]
    return sum(v) / len(v) if v else None


def ratio(numerator, denominator):
    """numerator / denominator; None when either is missing or the denominator is 0."""
    if numerator is None or denominator is None or denominator == 0:
        return None
    return float(numerator) / float(denominator)


def eq6_variance(q):
    """Joint-angle sample variance of the paper's Eq. 6 (divides by n), in deg^2."""
    return float(np.var(np.degrees(np.asarray(q, dtype=float))))


def signed_max_angle(q):
    """The joint angle of largest magnitude, with its sign (deg), as Table III reports it."""
    d = np.degrees(np.asarray(q, dtype=float))
    return float(d[int(np.argmax(np.abs(d)))])


def max_abs_q_deg(q):
    """The largest joint angle magnitude (deg)."""
    return float(np.degrees(np.max(np.abs(np.asarray(q, dtype=float)))))


def max_joint_step_deg(results, q_start=None):
    """Largest change of any joint between consecutive results (deg), from ``q_start``
    to the first result too when it is given; 0 for fewer than two configurations."""
    Q = [np.asarray(r.q, dtype=float) for r in results]
    if q_start is not None:
        Q.insert(0, np.asarray(q_start, dtype=float))
    if len(Q) < 2:
        return 0.0
    return float(np.degrees(np.max(np.abs(np.diff(np.array(Q), axis=0)))))


def summarize(results, times, cpu_times=None, **labels):
    """One table row from a set's IkResults and per-solve wall times (s), and optionally
    per-solve process CPU times (s: what a loaded machine's preemption does not inflate).

    Success and errors are over every result, times over every solve; the shape
    figures (largest |q|, Eq. 6 variance) over the successful results only.
    """
    if len(results) != len(times):
        raise ValueError(f"results and times differ in length ({len(results)}, {len(times)})")
    if cpu_times is not None and len(cpu_times) != len(times):
        raise ValueError(f"cpu_times and times differ in length ({len(cpu_times)}, {len(times)})")
    ok = [r for r in results if r.success]
    pe = [1e3 * r.position_error for r in results]
    oe = [math.degrees(r.orientation_error) for r in results]
    t = [1e3 * x for x in times]
    row = dict(labels)
    row.update(
        targets=len(results),
        success=fraction(r.success for r in results),
        pos_err_median_mm=median(pe),
        pos_err_max_mm=max(pe) if pe else None,
        ori_err_median_deg=median(oe),
        ori_err_max_deg=max(oe) if oe else None,
        time_median_ms=median(t),
        time_p95_ms=p95(t),
        time_mean_ms=mean(t),
        iterations_median=median(r.iterations for r in results),
        max_abs_q_median_deg=median(max_abs_q_deg(r.q) for r in ok),
        max_abs_q_worst_deg=max((max_abs_q_deg(r.q) for r in ok), default=None),
        variance_median_deg2=median(eq6_variance(r.q) for r in ok),
    )
    if cpu_times is not None:
        cpu = [1e3 * x for x in cpu_times]
        row.update(cpu_median_ms=median(cpu), cpu_p95_ms=p95(cpu))
    return row
