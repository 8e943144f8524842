#!/usr/bin/env bash
# Peak memory of campaigns of 10^4, 10^5 (and, with --full, 10^6) cheap runs: the paper's
# aerobraking scene (6 segments, air) for 10 s of flight per run, periapse dispersed, under
# /usr/bin/time -v. Prints runs, wall time, runs/s and peak RSS for each size; flat RSS from
# 10^4 to 10^6 runs is the acceptance (issue: <= 200 MB).
#
#   scripts/memory_campaign.sh            # 10^4 and 10^5 (about a minute on 2 cores)
#   scripts/memory_campaign.sh --full     # also 10^6 (about 10 minutes)
#   THREADS=1 scripts/memory_campaign.sh  # worker threads (default: all cores)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="$root/target/release/aerotether"
sizes=(10000 100000)
[[ "${1:-}" == "--full" ]] && sizes+=(1000000)
[[ -x /usr/bin/time ]] || { echo "needs /usr/bin/time (apt-get install -y time)" >&2; exit 1; }
(cd "$root" && cargo build --release --quiet)
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cp "$root/campaigns/paper_aerobraking.toml" "$work/"
printf "%10s %10s %10s %12s\n" runs wall_s runs_per_s peak_rss_MB
for n in "${sizes[@]}"; do
  cat > "$work/mem_$n.toml" <<TOML
name = "memory_$n"
seed = 7
base = "paper_aerobraking.toml"

[set]
"run.duration_s" = 10.0
"integrator.mode" = "one-pass"

[monte_carlo]
samples = $n

[[monte_carlo.dispersions]]
path = "orbit.periapse_altitude_m"
distribution = "normal"
apply = "offset"
mean = 0.0
sigma = 1000.0

[execution]
batch_rows = 10000
TOML
  args=("$work/mem_$n.toml" --out "$work/out_$n" --quiet)
  [[ -n "${THREADS:-}" ]] && args+=(--threads "$THREADS")
  start=$(date +%s.%N)
  /usr/bin/time -v "$bin" campaign "${args[@]}" 2> "$work/time_$n.txt"
  end=$(date +%s.%N)
  rss_kb=$(awk -F: '/Maximum resident set size/ {gsub(/ /, "", $2); print $2}' "$work/time_$n.txt")
  awk -v n="$n" -v s="$start" -v e="$end" -v r="$rss_kb" \
    'BEGIN { w = e - s; printf "%10d %10.1f %10.0f %12.1f\n", n, w, n / w, r / 1024 }'
  rm -rf "$work/out_$n"
done
