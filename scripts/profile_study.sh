#!/usr/bin/env bash
# Release-profile study (benches/README.md, "Release profile"): builds the benches and the
# profiling driver under one profile variant in its own target directory (so variants never
# clobber each other or target/), records the build time, then measures
#   - callgrind instruction counts of examples/profile_step (exactly repeatable under load),
#   - the forces bench (full set, in and above the air) and the stepper bench (in_air, vacuum
#     rows), divan medians and fastest.
#
#   scripts/profile_study.sh build VARIANT     # VARIANT: thin1 (current) | off16 | fat1
#   scripts/profile_study.sh callgrind VARIANT # instructions per step (repeatable under load)
#   scripts/profile_study.sh bench VARIANT     # divan medians (noisy on a shared machine)
#   scripts/profile_study.sh all               # build and measure the three
#
# thin1 = codegen-units 1, lto "thin" (Cargo.toml); off16 = codegen-units 16, lto false;
# fat1 = codegen-units 1, lto "fat". Output: target-VARIANT/study/*.txt
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"

variant_env() {
  case "$1" in
    thin1) lto=thin; cgu=1 ;;
    off16) lto=false; cgu=16 ;;
    fat1) lto=fat; cgu=1 ;;
    *) echo "unknown variant $1 (thin1|off16|fat1)" >&2; exit 2 ;;
  esac
  export CARGO_PROFILE_RELEASE_LTO=$lto CARGO_PROFILE_RELEASE_CODEGEN_UNITS=$cgu
  export CARGO_PROFILE_BENCH_LTO=$lto CARGO_PROFILE_BENCH_CODEGEN_UNITS=$cgu
  export CARGO_TARGET_DIR="$root/target-$1"
  mkdir -p "$CARGO_TARGET_DIR/study"
  out="$CARGO_TARGET_DIR/study"
}

build() {
  variant_env "$1"
  echo "== build $1 (lto=$lto, codegen-units=$cgu) load: $(cut -d' ' -f1-3 /proc/loadavg)" | tee "$out/build.txt"
  /usr/bin/time -f "bench+example build: wall %e s, user %U s, sys %S s" -a -o "$out/build.txt" \
    sh -c 'cargo bench --no-run --bench forces --bench stepper --quiet 2>/dev/null && cargo build --release --quiet --example profile_step'
  tail -1 "$out/build.txt"
}

callgrind() {
  variant_env "$1"
  local ex="$CARGO_TARGET_DIR/release/examples/profile_step"
  : > "$out/callgrind.txt"
  # Instructions per step = (Ir at 1000 steps - Ir at 200 steps) / 800: start-up and scene
  # build cancel.
  for args in "converged 48 air" "one-pass 48 air" "converged 48 vacuum" "one-pass 6 air" "converged 384 air"; do
    set -- $args
    ir() { valgrind --tool=callgrind --callgrind-out-file=/dev/null "$ex" "$1" "$2" "$4" "$3" 1 2>&1 \
      | awk '/Collected/ {print $4}'; }
    a=$(ir "$1" "$2" "$3" 200); b=$(ir "$1" "$2" "$3" 1000)
    awk -v n="$args" -v a="$a" -v b="$b" 'BEGIN { printf "%-22s Ir(200) %d Ir(1000) %d per step %.0f\n", n, a, b, (b - a) / 800 }' \
      | tee -a "$out/callgrind.txt"
  done
}

benches() {
  variant_env "$1"
  echo "load before benches: $(cut -d' ' -f1-3 /proc/loadavg)" | tee "$out/bench.txt"
  cargo bench --quiet --bench forces -- full_set_in_air full_set_above_air 2>/dev/null | tee -a "$out/bench.txt"
  cargo bench --quiet --bench stepper -- in_air vacuum 2>/dev/null | tee -a "$out/bench.txt"
  echo "load after benches: $(cut -d' ' -f1-3 /proc/loadavg)" | tee -a "$out/bench.txt"
}

case "${1:-}" in
  build) build "$2" ;;
  callgrind) callgrind "$2" ;;
  bench) benches "$2" ;;
  all) for v in thin1 off16 fat1; do build "$v"; done
       for v in thin1 off16 fat1; do callgrind "$v"; done
       for v in thin1 off16 fat1; do benches "$v"; done ;;
  *) sed -n 2,16p "$0"; exit 2 ;;
esac
