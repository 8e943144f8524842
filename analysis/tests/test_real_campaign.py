"""End-to-end check against the real binary.

Skipped unless ``AEROTETHER_BIN`` names an existing executable, e.g.::

    cargo build --release
    AEROTETHER_BIN=target/release/aerotether python -m pytest analysis -q

Runs ``$AEROTETHER_BIN campaign campaigns/ci_small.toml --out TMP --threads 2 --quiet``
from the repository root, then ``python -m analysis.report TMP``, and checks
the figures and the README query examples on that output.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from analysis import io as aio
from analysis import report
from analysis.examples import lightest_design_pandas, lightest_design_polars

from .conftest import REPO_ROOT

SPEC = "campaigns/ci_small.toml"


def _binary() -> Path | None:
    value = os.environ.get("AEROTETHER_BIN")
    if not value:
        return None
    path = Path(value)
    if not path.is_absolute():
        path = REPO_ROOT / path
    return path if path.is_file() and os.access(path, os.X_OK) else None


pytestmark = pytest.mark.skipif(
    _binary() is None, reason="AEROTETHER_BIN is not set to an existing executable"
)


@pytest.fixture(scope="module")
def campaign_dir(tmp_path_factory) -> Path:
    assert (REPO_ROOT / SPEC).is_file(), f"{SPEC} is missing"
    out = tmp_path_factory.mktemp("real") / "ci_small"
    subprocess.run(
        [str(_binary()), "campaign", SPEC, "--out", str(out), "--threads", "2", "--quiet"],
        cwd=REPO_ROOT, check=True, timeout=1800,
    )
    subprocess.run(
        [sys.executable, "-m", "analysis.report", str(out), "--quiet"],
        cwd=REPO_ROOT, check=True, timeout=600,
    )
    return out


def test_report_on_real_campaign(campaign_dir):
    runs = aio.read_runs(campaign_dir)
    meta = aio.read_campaign_meta(campaign_dir)
    assert runs.height > 0
    expected = report.expected_plots(runs, meta)
    assert "status_counts.png" in expected
    plots = campaign_dir / "plots"
    for name in expected:
        path = plots / name
        assert path.is_file(), f"missing {name}"
        assert path.stat().st_size > 1000, f"{name} is (nearly) empty"
    index = (plots / "index.md").read_text()
    for name in expected:
        assert f"[{name}]({name})" in index
    if report.varied_parameters(runs, meta):
        # something was varied, so at least one figure beyond the status counts
        assert len(expected) > 1


@pytest.mark.parametrize("limit", [0.02, math.inf])
def test_readme_examples_agree_on_real_campaign(campaign_dir, limit):
    pol = lightest_design_polars(campaign_dir, limit)
    pan = lightest_design_pandas(campaign_dir, limit)
    assert pol == pan
