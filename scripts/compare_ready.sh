#!/usr/bin/env bash
# Compares the ready tables of two directories written by scripts/ready_tables.sh: every
# column but wall_time_s must be identical (scripts/compare_tables.py). Extra arguments go to
# compare_tables.py (e.g. --rtol 1e-8 --columns delta_apoapse_m,peak_strain_pass).
# Usage: scripts/compare_ready.sh OLD NEW [compare_tables.py options]
set -uo pipefail
cd "$(dirname "$0")/.."
old=$1; new=$2; shift 2
fail=0; n=0
for d in "$old"/*/; do
    name=$(basename "$d")
    if [[ -d $d/runs ]]; then a=$d; b=$new/$name
    elif [[ -f $d/sizing.parquet ]]; then a=$d/sizing.parquet; b=$new/$name/sizing.parquet
    else a=$d/summary.parquet; b=$new/$name/summary.parquet; fi
    printf '%-34s ' "$name"
    python3 scripts/compare_tables.py "$a" "$b" "$@" || fail=$((fail + 1))
    n=$((n + 1))
    # A multi-pass scene's passes table too (one row per pass).
    if [[ -f $d/passes.parquet ]]; then
        printf '%-34s ' "$name/passes"
        python3 scripts/compare_tables.py "$d/passes.parquet" "$new/$name/passes.parquet" "$@" || fail=$((fail + 1))
        n=$((n + 1))
    fi
done
echo "compare_ready: $((n - fail)) of $n tables match"
((fail == 0))
