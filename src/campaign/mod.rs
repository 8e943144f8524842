//! Campaigns: a spec expands into many runs, executed in parallel and streamed to Parquet.
