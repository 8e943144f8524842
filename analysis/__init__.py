"""Post-processing of aerotether output: campaign reports, time-series figures,
work-precision and stability maps.

The Rust binary writes Parquet (one directory of part files per campaign plus a
``campaign.json`` describing it); this package reads that output with polars and
draws headless (Agg) matplotlib figures.

Modules
-------
``analysis.io``
    ``read_runs``, ``read_campaign_meta``, ``read_timeseries``, ``column_units``.
``analysis.stats``
    ``exceedance_probability`` (Wilson score interval, or exact Clopper-Pearson).
``analysis.theory``
    Stability limits of the one-pass and converged generalized-alpha stepper.
``analysis.units``
    Axis labels and display scaling derived from column-name unit suffixes.
``analysis.report``
    ``python -m analysis.report DIR [--out PLOTS]``: figures + ``index.md`` for a campaign.
``analysis.timeseries``
    ``python -m analysis.timeseries TS.parquet [--out PLOTS]``: trajectory and strain history.
``analysis.precision``
    ``python -m analysis.precision DIR``: work-precision plot and fastest-method table.
``analysis.stability``
    ``python -m analysis.stability DIR``: stable/unstable map over Omega x rho_b.
``analysis.montecarlo``
    Monte-Carlo answers per design: samples grouped by grid point, Clopper–Pearson verdicts.
``analysis.examples``
    Query examples used in the README (lightest design under a strain bound).
"""

__all__ = [
    "examples",
    "io",
    "montecarlo",
    "precision",
    "report",
    "stability",
    "stats",
    "theory",
    "timeseries",
    "units",
]
