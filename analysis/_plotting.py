"""Matplotlib set-up shared by the plotting modules: always the headless Agg backend."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=True)

import matplotlib.pyplot as plt
from matplotlib.figure import Figure

DPI = 120


def save(fig, path) -> None:
    """Write ``fig`` as PNG to ``path`` and release it from pyplot (the Figure object and its
    artists stay readable: the draw functions return it so that tests can check what is drawn)."""
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)


__all__ = ["DPI", "Figure", "plt", "save"]
