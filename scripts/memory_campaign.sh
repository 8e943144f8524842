#!/usr/bin/env bash
# Peak memory of campaigns of 10^4, 10^5 (and, with --full, 10^6) cheap runs: the paper's
# aerobraking scene (6 segments, air) for 10 s of flight per run, periapse dispersed, under
# /usr/bin/time -v. Prints runs, wall time, runs/s and peak RSS for each size; flat RSS from
# 10^4 to 10^6 runs is the acceptance (issue: <= 200 MB).
#
# --huge does the same campaign with 10^8 and 10^9 runs, which cannot be run to the end: for
# each size it measures `check`, the campaign for HUGE_SECONDS then Ctrl-C (SIGINT: the runs in
# progress finish and are written), a `--resume` of that directory for HUGE_SECONDS then
# Ctrl-C, one shard (`--shard 1/4 --resume`) likewise, and `status` of the directory. Prints
# runs, phase, wall s, runs finished in the phase, exit code and peak RSS (issue 16: flat and
# below 200 MB from 10^4 to 10^9 runs). Wall s is the program's (from time -v); done is the runs
# finished in a campaign phase, and for status the runs the directory holds.
#
#   scripts/memory_campaign.sh            # 10^4 and 10^5 (about a minute on 2 cores)
#   scripts/memory_campaign.sh --full     # also 10^6 (about 10 minutes)
#   scripts/memory_campaign.sh --huge     # 10^8 and 10^9, 3 intervals each (about 7 minutes)
#   HUGE_SECONDS=20 scripts/memory_campaign.sh --huge   # interval before Ctrl-C (default 60)
#   HUGE_SIZES="100000000" scripts/memory_campaign.sh --huge   # sizes of --huge
#   THREADS=1 scripts/memory_campaign.sh  # worker threads (default: all cores)
#   AEROTETHER_BIN=path scripts/memory_campaign.sh --huge  # another binary (not rebuilt)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="${AEROTETHER_BIN:-$root/target/release/aerotether}"
mode="${1:-}"
sizes=(10000 100000)
[[ "$mode" == "--full" ]] && sizes+=(1000000)
[[ -x /usr/bin/time ]] || { echo "needs /usr/bin/time (apt-get install -y time)" >&2; exit 1; }
[[ -n "${AEROTETHER_BIN:-}" ]] || (cd "$root" && cargo build --release --quiet)
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cp "$root/campaigns/paper_aerobraking.toml" "$work/"

# The campaign file of n runs.
write_spec() {
  cat > "$work/mem_$1.toml" <<TOML
name = "memory_$1"
seed = 7
base = "paper_aerobraking.toml"

[set]
"run.duration_s" = 10.0
"integrator.mode" = "one-pass"
# The paper scene's 1 % accuracy target would refine every run (several runs per row):
# these are the cheap runs whose count is under test.
"integrator.accuracy" = 0.0

[monte_carlo]
samples = $1

[[monte_carlo.dispersions]]
path = "orbit.periapse_altitude_m"
distribution = "normal"
apply = "offset"
mean = 0.0
sigma = 1000.0

[execution]
batch_rows = 10000
TOML
}

# Peak RSS in MB from a /usr/bin/time -v report.
peak_mb() {
  awk -F: '/Maximum resident set size/ {gsub(/ /, "", $2); printf "%.1f", $2 / 1024}' "$1"
}

threads=()
[[ -n "${THREADS:-}" ]] && threads=(--threads "$THREADS")

if [[ "$mode" == "--huge" ]]; then
  secs="${HUGE_SECONDS:-60}"
  read -r -a huge <<< "${HUGE_SIZES:-100000000 1000000000}"
  printf "%12s %-10s %8s %10s %5s %12s\n" runs phase wall_s done exit peak_rss_MB
  # phase n label seconds(0: to the end) args...: runs the binary under /usr/bin/time, sends
  # SIGINT after `seconds` to the program itself (GNU time ignores SIGINT), prints a row.
  phase() {
    local n=$1 label=$2 secs=$3; shift 3
    local t="$work/time_${n}_${label//\//-}.txt" o="$work/out_${n}_${label//\//-}.txt" rc=0 pid child i state
    /usr/bin/time -v -o "$t" "$bin" "$@" > "$o" 2> "$o.err" &
    pid=$!
    if (( secs > 0 )); then
      # Wait `secs` (less if the program ends first: a refused spec), then Ctrl-C it.
      for ((i = 0; i < secs; i++)); do
        read -r _ _ state _ 2>/dev/null < "/proc/$pid/stat" || break
        [[ "$state" =~ ^[RSD]$ ]] || break
        sleep 1
      done
      child=$(awk '{print $1}' "/proc/$pid/task/$pid/children" 2>/dev/null || true)
      [[ -n "$child" ]] && kill -INT "$child" 2>/dev/null || true
    fi
    wait "$pid" || rc=$?
    # Runs finished in the phase: the campaign's summary line, or status's `done`.
    local done
    done=$(sed -n 's/.*: ran \([0-9]*\) of .*/\1/p; s/^done  *\([0-9]*\) .*/\1/p' "$o" | head -1)
    awk -v n="$n" -v l="$label" -v d="${done:--}" -v rc="$rc" -v r="$(peak_mb "$t")" '
      /Elapsed \(wall clock\)/ { k = split($NF, p, ":"); w = 0; for (i = 1; i <= k; i++) w = 60 * w + p[i] }
      END { printf "%12d %-10s %8.1f %10s %5d %12s\n", n, l, w, d, rc, r }' "$t"
  }
  for n in "${huge[@]}"; do
    write_spec "$n"
    spec="$work/mem_$n.toml" dir="$work/out_$n"
    phase "$n" check 0 check "$spec" "${threads[@]}"
    phase "$n" campaign "$secs" campaign "$spec" --out "$dir" "${threads[@]}"
    phase "$n" resume "$secs" campaign "$spec" --out "$dir" --resume "${threads[@]}"
    phase "$n" shard1/4 "$secs" campaign "$spec" --out "$dir" --resume --shard 1/4 "${threads[@]}"
    phase "$n" status 0 status "$dir"
    rm -rf "$dir"
  done
  exit 0
fi

printf "%10s %10s %10s %12s\n" runs wall_s runs_per_s peak_rss_MB
for n in "${sizes[@]}"; do
  write_spec "$n"
  args=("$work/mem_$n.toml" --out "$work/out_$n" --quiet "${threads[@]}")
  start=$(date +%s.%N)
  /usr/bin/time -v "$bin" campaign "${args[@]}" 2> "$work/time_$n.txt"
  end=$(date +%s.%N)
  awk -v n="$n" -v s="$start" -v e="$end" -v r="$(peak_mb "$work/time_$n.txt")" \
    'BEGIN { w = e - s; printf "%10d %10.1f %10.0f %12s\n", n, w, n / w, r }'
  rm -rf "$work/out_$n"
done
