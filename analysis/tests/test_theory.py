import math

import numpy as np
import pytest

from analysis import theory


def test_reference_values():
    assert theory.omega_iter(0.0) == pytest.approx(1.6330, abs=5e-5)
    assert theory.omega_iter(0.0) == pytest.approx(math.sqrt(8 / 3), rel=1e-12)
    assert theory.omega_iter(0.5) == pytest.approx(1.9298, abs=5e-5)
    assert theory.omega_one_pass(0.0) == pytest.approx(1.5492, abs=5e-5)
    assert theory.omega_one_pass(0.0) == pytest.approx(math.sqrt(2.4), rel=1e-12)
    assert theory.omega_b(0.0) == pytest.approx(math.sqrt(2), rel=1e-12)


def test_parameters():
    am, af, g, b = theory.generalized_alpha_parameters(0.0)
    assert (am, af, g, b) == pytest.approx((-1.0, 0.5, 2.0, 1.5))
    am, af, g, b = theory.generalized_alpha_parameters(1.0)
    assert (am, af, g, b) == pytest.approx((0.5, 0.5, 0.5, 0.25))


def test_all_limits_meet_at_rho_one():
    for f in (theory.omega_one_pass, theory.omega_b, theory.omega_iter):
        assert f(1.0) == pytest.approx(2.0, rel=1e-12)


def test_vectorised_and_ordering():
    rho = np.linspace(0.0, 0.99, 50)
    s, b, it = theory.omega_one_pass(rho), theory.omega_b(rho), theory.omega_iter(rho)
    assert s.shape == b.shape == it.shape == rho.shape
    assert np.all(np.isfinite(s)) and np.all(np.isfinite(it))
    # in [0, 1) the converged limit lies above the one-pass limit, which lies above Omega_b
    assert np.all(it > s) and np.all(s > b)
    assert np.all(np.diff(it) > 0)


def test_out_of_domain_is_nan():
    assert math.isnan(theory.omega_b(3.0))
