#!/usr/bin/env bash
# Writes the tables of every ready scene and campaign with one aerotether binary, so that a
# change meant to keep behaviour can be checked table for table (scripts/compare_ready.sh).
#
# Usage: scripts/ready_tables.sh BIN OUT [--with-10k]
#   BIN  an aerotether binary (e.g. target/release/aerotether)
#   OUT  output directory; gets one subdirectory per scene or campaign
# Ready campaigns: ci_small, trade_study, monte_carlo, stability and every spec under
# campaigns/stability/ (campaign), tether_mass (size); ready scenes: paper_benchmark,
# paper_aerobraking, stiff, paper_aerobraking_campaign (run). --with-10k adds paper_10k (10 000 runs at 32 segments, ~20 min on 2 cores by `aerotether check`'s estimate).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(realpath "$1"); out=$2; shift 2
with10k=0
[[ ${1:-} == --with-10k ]] && with10k=1
mkdir -p "$out"
campaigns=(ci_small trade_study monte_carlo stability)
((with10k)) && campaigns+=(paper_10k)
for c in "${campaigns[@]}"; do
    rm -rf "$out/$c"
    "$bin" campaign "campaigns/$c.toml" --out "$out/$c" --quiet
done
for f in campaigns/stability/*.toml; do
    c=stability_$(basename "$f" .toml)
    rm -rf "$out/$c"
    "$bin" campaign "$f" --out "$out/$c" --quiet
done
rm -rf "$out/tether_mass"
"$bin" size campaigns/tether_mass.toml --out "$out/tether_mass" --quiet
for s in paper_benchmark paper_aerobraking stiff; do
    rm -rf "$out/$s"
    "$bin" run "campaigns/$s.toml" --out "$out/$s" --quiet || [[ $? == 3 ]]
done
# The multi-pass scene (issue 31; ~10 s): summary.parquet and passes.parquet. A binary from
# before [aerobraking] refuses it (exit 2): then there is nothing to compare it with.
rm -rf "$out/paper_aerobraking_campaign"
"$bin" run campaigns/paper_aerobraking_campaign.toml --out "$out/paper_aerobraking_campaign" --quiet \
    || [[ $? == 3 ]] || { echo "paper_aerobraking_campaign: not supported by $bin, skipped"; rm -rf "$out/paper_aerobraking_campaign"; }
echo "ready tables written to $out"
