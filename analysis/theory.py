"""Stability limits of the generalized-alpha stepper, as functions of the
high-frequency spectral radius ρ (``rho_b``), in terms of Ω = ω_max·Δt.

Parameters of the scheme for a given ρ (as used by aerotether)::

    α_m = (2ρ − 1)/(ρ + 1),   α_f = 1/2,   γ = 1/2 − α_m + α_f,
    β   = (5 − 3ρ)/((1 + ρ)²(2 − ρ)) − (1 − α_f)·γ

Limits::

    Ω_s(ρ)    = sqrt(12(1+ρ)(2−ρ)/(10 − 5ρ + ρ²))   one-pass stability limit
    Ω_b(ρ)    = (1+ρ)·sqrt(2−ρ)
    Ω_iter(ρ) = sqrt(2(1 − α_m)/β)                  converged fixed-point limit

Reference values: Ω_s(0) ≈ 1.5492, Ω_b(0) = √2, Ω_iter(0) ≈ 1.6330,
Ω_iter(0.5) ≈ 1.9298; all three equal 2 at ρ = 1.

Functions accept floats or numpy arrays; outside the domain they return NaN.
"""

from __future__ import annotations

import numpy as np


def generalized_alpha_parameters(rho):
    """``(alpha_m, alpha_f, gamma, beta)`` for spectral radius ``rho``."""
    rho = np.asarray(rho, dtype=float)
    alpha_m = (2.0 * rho - 1.0) / (rho + 1.0)
    alpha_f = np.full_like(rho, 0.5)
    gamma = 0.5 - alpha_m + alpha_f
    beta = (5.0 - 3.0 * rho) / ((1.0 + rho) ** 2 * (2.0 - rho)) - (1.0 - alpha_f) * gamma
    return _out(alpha_m), _out(alpha_f), _out(gamma), _out(beta)


def _out(x):
    x = np.asarray(x, dtype=float)
    return float(x) if x.ndim == 0 else x


def _safe_sqrt(x):
    x = np.asarray(x, dtype=float)
    with np.errstate(invalid="ignore"):
        return _out(np.where(x >= 0.0, np.sqrt(np.abs(x)), np.nan))


def omega_one_pass(rho):
    """Ω_s(ρ) = sqrt(12(1+ρ)(2−ρ)/(10 − 5ρ + ρ²)): one-pass stability limit."""
    rho = np.asarray(rho, dtype=float)
    return _safe_sqrt(12.0 * (1.0 + rho) * (2.0 - rho) / (10.0 - 5.0 * rho + rho * rho))


def omega_b(rho):
    """Ω_b(ρ) = (1+ρ)·sqrt(2−ρ)."""
    rho = np.asarray(rho, dtype=float)
    return _out((1.0 + rho) * np.asarray(_safe_sqrt(2.0 - rho)))


def omega_iter(rho):
    """Ω_iter(ρ) = sqrt(2(1−α_m)/β): converged (fixed-point iteration) limit."""
    alpha_m, _, _, beta = generalized_alpha_parameters(rho)
    with np.errstate(divide="ignore", invalid="ignore"):
        return _safe_sqrt(2.0 * (1.0 - np.asarray(alpha_m)) / np.asarray(beta))


#: Name, function and description of each theoretical limit curve.
LIMITS = (
    ("omega_s", omega_one_pass, "Ω_s: one-pass stability limit"),
    ("omega_b", omega_b, "Ω_b = (1+ρ)√(2−ρ)"),
    ("omega_iter", omega_iter, "Ω_iter: converged fixed-point limit"),
)

__all__ = ["LIMITS", "generalized_alpha_parameters", "omega_b", "omega_iter", "omega_one_pass"]
