"""Shared fixtures: synthetic campaign directories built with pyarrow."""

from __future__ import annotations

from pathlib import Path

import pytest

from . import synthetic

REPO_ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def grid_campaign(tmp_path: Path) -> Path:
    return synthetic.make_grid_campaign(tmp_path / "grid")


@pytest.fixture
def mc_campaign(tmp_path: Path) -> Path:
    return synthetic.make_mc_campaign(tmp_path / "mc")
