import math

import pytest

from analysis.stats import (
    beta_quantile,
    clopper_pearson_interval,
    exceedance_probability,
    regularized_incomplete_beta,
)

Z95 = 1.959963984540054  # standard normal 97.5 % quantile


def wilson_closed_form(k, n, z=Z95):
    p = k / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return centre - half, centre + half


@pytest.mark.parametrize("k,n", [(0, 100), (50, 100), (3, 10), (10, 10), (1, 1), (7, 1000)])
def test_wilson_matches_closed_form(k, n):
    p, lo, hi = exceedance_probability(k, n)
    elo, ehi = wilson_closed_form(k, n)
    assert p == pytest.approx(k / n)
    assert lo == pytest.approx(max(0.0, elo), abs=1e-12)
    assert hi == pytest.approx(min(1.0, ehi), abs=1e-12)
    assert 0.0 <= lo <= p <= hi <= 1.0


def test_wilson_known_values():
    # k=0, n=100: upper bound z^2/(n+z^2)
    _, lo, hi = exceedance_probability(0, 100)
    assert lo == 0.0
    assert hi == pytest.approx(Z95**2 / (100 + Z95**2), rel=1e-12)
    assert hi == pytest.approx(0.036994, abs=1e-6)
    # k=50, n=100: symmetric around 0.5
    p, lo, hi = exceedance_probability(50, 100)
    assert p == 0.5
    assert lo + hi == pytest.approx(1.0, abs=1e-12)
    assert lo == pytest.approx(0.403832, abs=1e-6)
    # k=3, n=10
    _, lo, hi = exceedance_probability(3, 10)
    assert (lo, hi) == pytest.approx((0.107791, 0.603222), abs=1e-6)
    # k=n: upper bound exactly 1, lower bound n/(n+z^2)
    p, lo, hi = exceedance_probability(100, 100)
    assert p == 1.0 and hi == 1.0
    assert lo == pytest.approx(100 / (100 + Z95**2), rel=1e-12)


def test_wilson_other_confidence_is_narrower():
    _, lo95, hi95 = exceedance_probability(3, 10, 0.95)
    _, lo90, hi90 = exceedance_probability(3, 10, 0.90)
    assert lo95 < lo90 < hi90 < hi95


def test_empty_and_invalid():
    p, lo, hi = exceedance_probability(0, 0)
    assert math.isnan(p) and (lo, hi) == (0.0, 1.0)
    with pytest.raises(ValueError):
        exceedance_probability(5, 3)
    with pytest.raises(ValueError):
        exceedance_probability(1, 3, method="bogus")


def binomial_upper_tail(k, n, p):
    """P(X >= k) for X ~ Bin(n, p), by direct summation."""
    return sum(math.comb(n, j) * p**j * (1 - p) ** (n - j) for j in range(k, n + 1))


@pytest.mark.parametrize("k,n", [(0, 10), (3, 10), (10, 10), (1, 50), (25, 60)])
def test_clopper_pearson_against_binomial_tails(k, n):
    _, lo, hi = exceedance_probability(k, n, method="clopper-pearson")
    alpha = 0.05
    if k == 0:
        assert lo == 0.0
        assert hi == pytest.approx(1 - (alpha / 2) ** (1 / n), abs=1e-9)
    else:
        assert binomial_upper_tail(k, n, lo) == pytest.approx(alpha / 2, abs=1e-9)
    if k == n:
        assert hi == 1.0
        assert lo == pytest.approx((alpha / 2) ** (1 / n), abs=1e-9)
    else:
        # P(X <= k | hi) = alpha/2
        assert 1 - binomial_upper_tail(k + 1, n, hi) == pytest.approx(alpha / 2, abs=1e-9)
    # exact interval contains the Wilson one's centre and is at least as wide in total
    _, wlo, whi = exceedance_probability(k, n)
    assert hi - lo >= whi - wlo - 1e-12


def test_clopper_pearson_reference():
    assert clopper_pearson_interval(3, 10) == pytest.approx((0.066739, 0.652453), abs=1e-6)


def test_incomplete_beta_special_cases():
    # I_x(1, 1) = x ; I_x(a, 1) = x^a ; I_x(1, b) = 1 - (1-x)^b
    for x in (0.0, 0.1, 0.5, 0.93, 1.0):
        assert regularized_incomplete_beta(1, 1, x) == pytest.approx(x, abs=1e-13)
        assert regularized_incomplete_beta(3.5, 1, x) == pytest.approx(x**3.5, abs=1e-12)
        assert regularized_incomplete_beta(1, 4, x) == pytest.approx(1 - (1 - x) ** 4, abs=1e-12)
    assert beta_quantile(0.5, 2, 2) == pytest.approx(0.5, abs=1e-10)
