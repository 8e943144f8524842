"""Binomial exceedance probabilities with confidence intervals.

``exceedance_probability(k, n)`` returns the point estimate ``k/n`` and a
two-sided confidence interval.  The default is the **Wilson score interval**
(closed form, good coverage even for k = 0 or k = n).  ``method="clopper-pearson"``
gives the exact (conservative) Clopper–Pearson interval, computed without scipy:
the beta quantile is found by bisection on the regularized incomplete beta
function, which is evaluated from ``math.lgamma`` and a continued fraction
(modified Lentz).
"""

from __future__ import annotations

import math
from statistics import NormalDist


def _z(confidence: float) -> float:
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    return NormalDist().inv_cdf(0.5 + confidence / 2.0)


def _check(k: int, n: int) -> None:
    if n < 0 or k < 0 or k > n:
        raise ValueError(f"need 0 <= k <= n, got k={k}, n={n}")


def wilson_interval(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion; ``(0, 1)`` when n = 0."""
    _check(k, n)
    if n == 0:
        return 0.0, 1.0
    z = _z(confidence)
    p = k / n
    z2n = z * z / n
    centre = (p + z2n / 2.0) / (1.0 + z2n)
    half = z / (1.0 + z2n) * math.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n))
    lo = 0.0 if k == 0 else max(0.0, centre - half)
    hi = 1.0 if k == n else min(1.0, centre + half)
    return lo, hi


def _beta_continued_fraction(a: float, b: float, x: float) -> float:
    """Continued fraction of the incomplete beta function (modified Lentz)."""
    tiny = 1e-300
    qab, qap, qam = a + b, a + 1.0, a - 1.0
    c = 1.0
    d = 1.0 - qab * x / qap
    if abs(d) < tiny:
        d = tiny
    d = 1.0 / d
    h = d
    for m in range(1, 10_000):
        m2 = 2 * m
        aa = m * (b - m) * x / ((qam + m2) * (a + m2))
        d = 1.0 + aa * d
        d = tiny if abs(d) < tiny else d
        c = 1.0 + aa / c
        c = tiny if abs(c) < tiny else c
        d = 1.0 / d
        h *= d * c
        aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))
        d = 1.0 + aa * d
        d = tiny if abs(d) < tiny else d
        c = 1.0 + aa / c
        c = tiny if abs(c) < tiny else c
        d = 1.0 / d
        delta = d * c
        h *= delta
        if abs(delta - 1.0) < 1e-15:
            break
    return h


def regularized_incomplete_beta(a: float, b: float, x: float) -> float:
    """I_x(a, b) for a, b > 0 and 0 <= x <= 1."""
    if a <= 0 or b <= 0:
        raise ValueError("a and b must be positive")
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    log_front = (
        math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    )
    front = math.exp(log_front)
    # The continued fraction converges fast for x < (a+1)/(a+b+2); use symmetry otherwise.
    if x < (a + 1.0) / (a + b + 2.0):
        return front * _beta_continued_fraction(a, b, x) / a
    return 1.0 - front * _beta_continued_fraction(b, a, 1.0 - x) / b


def beta_quantile(q: float, a: float, b: float, tol: float = 1e-13) -> float:
    """x with I_x(a, b) = q, by bisection (I_x is monotone in x)."""
    if not 0.0 <= q <= 1.0:
        raise ValueError("q must be in [0, 1]")
    lo, hi = 0.0, 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if regularized_incomplete_beta(a, b, mid) < q:
            lo = mid
        else:
            hi = mid
        if hi - lo < tol:
            break
    return 0.5 * (lo + hi)


def clopper_pearson_interval(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Exact Clopper–Pearson interval; ``(0, 1)`` when n = 0."""
    _check(k, n)
    if n == 0:
        return 0.0, 1.0
    alpha = 1.0 - confidence
    lo = 0.0 if k == 0 else beta_quantile(alpha / 2.0, k, n - k + 1)
    hi = 1.0 if k == n else beta_quantile(1.0 - alpha / 2.0, k + 1, n - k)
    return lo, hi


def clopper_pearson_upper(k: int, n: int, confidence: float = 0.95) -> float:
    """One-sided Clopper–Pearson upper bound of a binomial proportion at ``confidence``.

    ``p_u = I⁻¹_c(k + 1, n − k)`` for k < n, 1 for k = n (and for n = 0): the proportion at
    which k or fewer successes would be seen with probability 1 − c.  At k = 0 it is
    ``1 − (1 − c)^(1/n)``.  Exact, hence conservative: its coverage is at least c for every
    true proportion.  This is the bound ``aerotether size`` accepts a design on.
    """
    _check(k, n)
    _z(confidence)  # validates the confidence
    if k == n:
        return 1.0
    return beta_quantile(confidence, k + 1, n - k)


def clopper_pearson_lower(k: int, n: int, confidence: float = 0.95) -> float:
    """One-sided Clopper–Pearson lower bound at ``confidence``: ``I⁻¹_{1−c}(k, n − k + 1)``
    for k > 0, 0 for k = 0 (and n = 0); at k = n it is ``(1 − c)^(1/n)``.  Symmetric to the
    upper bound: ``lower(k, n) = 1 − upper(n − k, n)``."""
    _check(k, n)
    _z(confidence)
    if k == 0:
        return 0.0
    return beta_quantile(1.0 - confidence, k, n - k + 1)


def exceedance_probability(
    k: int, n: int, confidence: float = 0.95, method: str = "wilson"
) -> tuple[float, float, float]:
    """``(p_hat, lo, hi)``: estimate ``k/n`` of an exceedance probability with a
    two-sided confidence interval at ``confidence``.

    ``method`` is ``"wilson"`` (default, Wilson score interval) or
    ``"clopper-pearson"`` (exact).  With ``n == 0`` the estimate is NaN and the
    interval is ``[0, 1]``.
    """
    k, n = int(k), int(n)
    m = method.lower().replace("_", "-")
    if m == "wilson":
        lo, hi = wilson_interval(k, n, confidence)
    elif m in ("clopper-pearson", "exact"):
        lo, hi = clopper_pearson_interval(k, n, confidence)
    else:
        raise ValueError(f"unknown method {method!r} (wilson or clopper-pearson)")
    p_hat = k / n if n > 0 else math.nan
    return p_hat, lo, hi


__all__ = [
    "beta_quantile",
    "clopper_pearson_interval",
    "clopper_pearson_lower",
    "clopper_pearson_upper",
    "exceedance_probability",
    "regularized_incomplete_beta",
    "wilson_interval",
]
