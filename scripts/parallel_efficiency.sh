#!/usr/bin/env bash
# Parallel efficiency of `aerotether campaign` on 1 vs 2 threads, with CPU time beside wall time
# (benches/README.md, "Campaign throughput"). The campaign is the bench's (benches/campaign.rs):
# the paper's aerobraking scene, periapse altitude linspace 190-210 km, but RUNS runs (default
# 320) so that one repetition lasts about a second; rows are written (Parquet) as in production.
# Threads 1 and 2 alternate, REPS times each (default 7), each under /usr/bin/time.
#
#   scripts/parallel_efficiency.sh                 # one-pass, 320 runs, 7 repetitions
#   MODE=converged RUNS=100 scripts/parallel_efficiency.sh
#
# Prints per repetition: threads, wall s, user+sys s, load average; then medians and
#   efficiency  = median wall(1) / (2 x median wall(2))        (target >= 0.90)
#   cpu ratio   = median cpu(2) / median cpu(1)                  (1.00: no extra work on 2 threads)
#   cpu-bound efficiency = cpu(2) / (2 x wall(2))                (how much of 2 cores the run got)
# On a machine shared with other jobs the wall efficiency drops when the second core is taken
# by someone else; the CPU ratio and the CPU share say whether that, and not the program, is why.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="$root/target/release/aerotether"
runs="${RUNS:-320}"
reps="${REPS:-7}"
mode="${MODE:-one-pass}"
[[ -x /usr/bin/time ]] || { echo "needs /usr/bin/time (apt-get install -y time)" >&2; exit 1; }
(cd "$root" && cargo build --release --quiet --bin aerotether)
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cp "$root/campaigns/paper_aerobraking.toml" "$work/"
cat > "$work/eff.toml" <<TOML
name = "efficiency"
base = "paper_aerobraking.toml"
[set]
"integrator.mode" = "$mode"
[[axes]]
path = "orbit.periapse_altitude_m"
linspace = { start = 190e3, stop = 210e3, num = $runs }
TOML
echo "campaign: $runs runs of paper_aerobraking ($mode), $reps repetitions per thread count; $(nproc) cores"
printf "%4s %8s %8s %8s  %s\n" rep threads wall_s cpu_s "load (1 5 15 min)"
for ((i = 1; i <= reps; i++)); do
  for t in 1 2; do
    rm -rf "$work/out"
    load=$(cut -d' ' -f1-3 /proc/loadavg)
    /usr/bin/time -f "%e %U %S" -o "$work/t.txt" "$bin" campaign "$work/eff.toml" --out "$work/out" \
      --threads "$t" --quiet
    read -r wall user sys < "$work/t.txt"
    cpu=$(awk -v u="$user" -v s="$sys" 'BEGIN { printf "%.2f", u + s }')
    printf "%4d %8d %8.2f %8.2f  %s\n" "$i" "$t" "$wall" "$cpu" "$load" | tee -a "$work/rows.txt"
  done
done
awk '
  function median(a, n,   i, j, t) { for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++) if (a[j] < a[i]) { t = a[i]; a[i] = a[j]; a[j] = t }
    return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2 }
  $2 == 1 { w1[++n1] = $3; c1[n1] = $4 } $2 == 2 { w2[++n2] = $3; c2[n2] = $4 }
  END {
    mw1 = median(w1, n1); mc1 = median(c1, n1); mw2 = median(w2, n2); mc2 = median(c2, n2)
    printf "medians: 1 thread wall %.2f s cpu %.2f s; 2 threads wall %.2f s cpu %.2f s\n", mw1, mc1, mw2, mc2
    printf "efficiency wall(1)/(2 wall(2)) = %.3f; cpu(2)/cpu(1) = %.3f; cpu share on 2 threads cpu(2)/(2 wall(2)) = %.3f\n", mw1 / (2 * mw2), mc2 / mc1, mc2 / (2 * mw2)
    printf "runs/s: 1 thread %.0f, 2 threads %.0f\n", '"$runs"' / mw1, '"$runs"' / mw2
  }' "$work/rows.txt"
