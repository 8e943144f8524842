"""Reading aerotether output.

Campaign directory layout (as written by ``aerotether campaign ... --out DIR``)::

    DIR/campaign.json          campaign description ("varied", "kind", "samples",
                               "strain_limit", ...)
    DIR/runs/part-00000.parquet  one row per run; part files may be several
    DIR/runs/part-00001.parquet

Every Arrow field may carry its unit in the field metadata under key ``unit``.
"""

from __future__ import annotations

import json
from pathlib import Path

import polars as pl
import pyarrow.parquet as pq

PathLike = str | Path


def run_part_files(directory: PathLike) -> list[Path]:
    """The Parquet part files of a campaign, sorted by name.

    Looks in ``DIR/runs/*.parquet``; a single ``DIR/runs.parquet`` is accepted
    as a fallback.  Hidden and ``_``-prefixed files (writer scratch) are skipped.
    """
    d = Path(directory)
    runs = d / "runs"
    if runs.is_dir():
        files = sorted(
            p for p in runs.glob("*.parquet") if p.is_file() and not p.name.startswith((".", "_"))
        )
        if not files:
            raise FileNotFoundError(f"no *.parquet part files in {runs}")
        return files
    single = d / "runs.parquet"
    if single.is_file():
        return [single]
    raise FileNotFoundError(f"{d} has neither a runs/ directory of Parquet parts nor runs.parquet")


def _categoricals_to_strings(df: pl.DataFrame) -> pl.DataFrame:
    casts = [
        pl.col(name).cast(pl.Utf8)
        for name, dtype in df.schema.items()
        if isinstance(dtype, (pl.Categorical, pl.Enum))
    ]
    return df.with_columns(casts) if casts else df


def read_runs(directory: PathLike) -> pl.DataFrame:
    """All runs of a campaign as one polars DataFrame (``DIR/runs/*.parquet``).

    Part files are concatenated diagonally (a column missing from one part is
    null there); dictionary/categorical columns such as ``status`` come back as
    plain strings.
    """
    frames = [pl.read_parquet(f) for f in run_part_files(directory)]
    df = frames[0] if len(frames) == 1 else pl.concat(frames, how="diagonal_relaxed")
    return _categoricals_to_strings(df)


def read_campaign_meta(directory: PathLike, missing_ok: bool = True) -> dict:
    """``DIR/campaign.json`` as a dict (``{}`` when absent and ``missing_ok``)."""
    path = Path(directory) / "campaign.json"
    if not path.is_file():
        if missing_ok:
            return {}
        raise FileNotFoundError(path)
    with path.open(encoding="utf-8") as fh:
        meta = json.load(fh)
    if not isinstance(meta, dict):
        raise ValueError(f"{path}: expected a JSON object, got {type(meta).__name__}")
    return meta


def read_timeseries(path: PathLike) -> pl.DataFrame:
    """One run's wide time series (``step``, ``time_s``, ``strain_eNNN``,
    ``pos_{x,y,z}_nNNN_m``, ``vel_{x,y,z}_nNNN_m_per_s``), sorted by ``step``.

    ``path`` may be a Parquet file or a directory of Parquet parts.
    """
    p = Path(path)
    if p.is_dir():
        files = sorted(q for q in p.glob("*.parquet") if not q.name.startswith((".", "_")))
        if not files:
            raise FileNotFoundError(f"no *.parquet files in {p}")
        df = pl.concat([pl.read_parquet(f) for f in files], how="diagonal_relaxed")
    else:
        df = pl.read_parquet(p)
    if "step" in df.columns:
        df = df.sort("step")
    elif "time_s" in df.columns:
        df = df.sort("time_s")
    return df


def column_units(parquet_path: PathLike) -> dict[str, str]:
    """Column → unit from each Arrow field's metadata key ``unit``.

    ``parquet_path`` is a Parquet file, a directory of parts, or a campaign
    directory (its ``runs/`` parts are read).  Fields without a ``unit`` key are
    left out.
    """
    p = Path(parquet_path)
    if p.is_dir():
        try:
            files = run_part_files(p)
        except FileNotFoundError:
            files = sorted(q for q in p.glob("*.parquet") if not q.name.startswith((".", "_")))
    else:
        files = [p]
    units: dict[str, str] = {}
    for f in files:
        schema = pq.read_schema(f)
        for field in schema:
            md = field.metadata or {}
            raw = md.get(b"unit", md.get("unit"))
            if raw is None:
                continue
            value = raw.decode("utf-8") if isinstance(raw, bytes) else str(raw)
            units.setdefault(field.name, value)
    return units


__all__ = ["column_units", "read_campaign_meta", "read_runs", "read_timeseries", "run_part_files"]
