#!/usr/bin/env bash
# Every test: the Rust suites and the Python analysis package, which also drives the binary on a
# small real campaign. The Rust side is built with the test profile `test-opt` (Cargo.toml:
# optimised like release, so the physics tests that integrate real orbits stay fast, but without
# LTO and with parallel codegen, so the ~25 test binaries build in a fraction of the release
# time); the Python tests use the same build's binary.
# Usage: scripts/test.sh            (from anywhere; needs cargo and python3 with analysis/requirements.txt)
set -euo pipefail
cd "$(dirname "$0")/.."

# The project's rule of at most 120 lines per function (issue 29), kept like a test.
python3 scripts/fn_lengths.py --top 0 src

cargo test --profile test-opt --all-targets
cargo test --profile test-opt --doc

export AEROTETHER_BIN="$PWD/target/test-opt/aerotether"
python3 -m pytest analysis -q
