#!/usr/bin/env bash
# Every test: the Rust suites (release profile: the physics tests integrate real orbits) and the
# Python analysis package, which also drives the release binary on a small real campaign.
# Usage: scripts/test.sh            (from anywhere; needs cargo and python3 with analysis/requirements.txt)
set -euo pipefail
cd "$(dirname "$0")/.."

cargo test --release --all-targets
cargo test --release --doc

export AEROTETHER_BIN="$PWD/target/release/aerotether"
cargo build --release --bin aerotether
python3 -m pytest analysis -q
