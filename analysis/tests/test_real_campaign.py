"""End-to-end check against the real binary: never skipped.

The binary is ``$AEROTETHER_BIN`` when that is set (``scripts/test.sh`` sets it to its own
``target/test-opt/aerotether``); a value that is not an executable file fails the tests.
Without it the test builds the binary of the repository this file lives in::

    cargo build --profile test-opt --bin aerotether

and fails, with that command in the message, when cargo is missing or the build fails.

Runs ``BIN campaign campaigns/ci_small.toml --out TMP --threads 2 --quiet`` from the
repository root, then ``python -m analysis.report TMP``, and checks the figures and the README
query examples on that output.
"""

from __future__ import annotations

import json
import math
import os
from collections import Counter
import shutil
import subprocess
import sys
from pathlib import Path

import polars as pl
import pyarrow.parquet as pq
import pytest

from analysis import io as aio
from analysis import report
from analysis.examples import lightest_design_pandas, lightest_design_polars

from .conftest import REPO_ROOT

SPEC = "campaigns/ci_small.toml"
BUILD = ["cargo", "build", "--profile", "test-opt", "--bin", "aerotether"]


def _how_to() -> str:
    return (f"build it with `cd {REPO_ROOT} && {' '.join(BUILD)}` and run "
            f"`AEROTETHER_BIN={REPO_ROOT}/target/test-opt/aerotether python3 -m pytest analysis -q` "
            "(scripts/test.sh does both)")


def _given_binary(value: str) -> Path:
    path = Path(value)
    if not path.is_absolute():
        path = REPO_ROOT / path
    if not (path.is_file() and os.access(path, os.X_OK)):
        pytest.fail(f"AEROTETHER_BIN={value} is not an executable file; {_how_to()}", pytrace=False)
    return path


def _built_binary() -> Path:
    """``cargo build`` of this repository's binary; its path from cargo's artifact message."""
    if shutil.which("cargo") is None:
        pytest.fail(f"AEROTETHER_BIN is not set and cargo is not on PATH; {_how_to()}", pytrace=False)
    print(f"AEROTETHER_BIN is not set: building the binary in {REPO_ROOT}: {' '.join(BUILD)}", file=sys.stderr)
    res = subprocess.run([*BUILD, "--message-format=json-render-diagnostics"], cwd=REPO_ROOT,
                         stdout=subprocess.PIPE, text=True, timeout=3600)
    if res.returncode != 0:
        pytest.fail(f"`{' '.join(BUILD)}` failed in {REPO_ROOT} (exit {res.returncode}); {_how_to()}",
                    pytrace=False)
    for line in res.stdout.splitlines():
        msg = json.loads(line) if line.startswith("{") else {}
        if msg.get("reason") == "compiler-artifact" and msg.get("target", {}).get("name") == "aerotether" \
                and msg.get("executable"):
            return Path(msg["executable"])
    pytest.fail(f"`{' '.join(BUILD)}` reported no aerotether executable; {_how_to()}", pytrace=False)


@pytest.fixture(scope="module")
def binary() -> Path:
    value = os.environ.get("AEROTETHER_BIN")
    return _given_binary(value) if value else _built_binary()


@pytest.fixture(scope="module")
def campaign_dir(tmp_path_factory, binary) -> Path:
    assert (REPO_ROOT / SPEC).is_file(), f"{SPEC} is missing"
    out = tmp_path_factory.mktemp("real") / "ci_small"
    subprocess.run(
        [str(binary), "campaign", SPEC, "--out", str(out), "--threads", "2", "--quiet"],
        cwd=REPO_ROOT, check=True, timeout=1800,
    )
    subprocess.run(
        [sys.executable, "-m", "analysis.report", str(out), "--quiet"],
        cwd=REPO_ROOT, check=True, timeout=600,
    )
    return out


def test_report_on_real_campaign(campaign_dir, tmp_path):
    runs = aio.read_runs(campaign_dir)
    # what the status figure draws is the real table's counts
    fig = report.draw_status_counts(runs, tmp_path / "status.png")
    drawn = {t.get_text(): b.get_height() for t, b in zip(fig.axes[0].get_xticklabels(), fig.axes[0].patches)}
    assert drawn == dict(Counter(runs.get_column("status").to_list()))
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


REQUIRED_COLUMNS = [
    "run_id", "grid_index", "sample",
    "periapse_altitude_m", "eccentricity", "tether_length_m", "tether_diameter_m",
    "segments", "rho_b", "mode", "orbiter_mass_kg", "probe_mass_kg",
    "peak_strain", "peak_strain_element", "peak_strain_time_s", "peak_stress_pa",
    "peak_strain_pass", "strain_limit_exceeded", "strength_exceeded",
    "slack_events", "slack_events_pass", "slack_time_s",
    "apoapse_start_m", "apoapse_end_m", "delta_apoapse_m", "periapse_end_m",
    "min_probe_altitude_m", "pass_start_s", "steps", "dt_s",
    "corrector_iterations_mean", "corrector_iterations_max", "wall_time_s",
    "status", "status_detail", "tether_mass_kg",
]


def test_campaign_parquet_schema_metadata_and_readers(campaign_dir):
    """The part files as pyarrow, polars and pandas see them (ci_small: 8 runs)."""
    import pandas as pd
    import pyarrow as pa
    import pyarrow.dataset as ds

    runs = campaign_dir / "runs"
    files = sorted(runs.glob("*.parquet"))
    assert files, "no part files"
    assert not list(runs.glob("*.tmp")), "temporary part files left behind"
    meta = json.loads((campaign_dir / "campaign.json").read_text())
    assert meta["run_count"] == 8 and meta["kind"] == "grid"
    assert meta["spec_text"] == (REPO_ROOT / SPEC).read_text()

    schema = pq.read_schema(files[0])
    missing = [c for c in REQUIRED_COLUMNS if c not in schema.names]
    assert not missing, f"missing columns {missing}"
    assert schema.names[:3] == ["run_id", "grid_index", "sample"]
    assert schema.field("run_id").type == pa.uint64()
    assert schema.field("status").type == pa.string()
    assert schema.field("delta_apoapse_m").type == pa.float64()
    assert schema.field("delta_apoapse_m").metadata[b"unit"] == b"m"
    assert schema.field("peak_strain").metadata[b"unit"] == b"1"
    for f in files:
        kv = pq.read_metadata(f).metadata
        assert kv[b"spec_hash"].decode() == meta["spec_hash"]
        assert kv[b"campaign"].decode() == "ci_small"
        assert b"aerotether_version" in kv
        assert pq.read_schema(f) == schema

    assert pl.scan_parquet(str(runs / "*.parquet")).collect().height == 8
    assert len(pd.read_parquet(runs)) == 8
    table = ds.dataset(runs).to_table()
    assert table.num_rows == 8

    df = table.to_pandas().sort_values("run_id")
    assert list(df["run_id"]) == list(range(8))
    ok = df[df["status"] == "ok"]
    assert len(ok) > 0
    assert (ok["apoapse_end_m"] < ok["apoapse_start_m"]).all()
    # The runs start before the atmospheric pass and end after it.
    assert ok["pass_start_s"].notna().all()
    assert ((ok["pass_start_s"] > 0) & (ok["pass_start_s"] < 2000)).all()
