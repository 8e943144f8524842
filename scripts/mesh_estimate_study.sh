#!/usr/bin/env bash
# The mesh error estimate against the true mesh error (issue 34 item 1): for the paper scene and
# two designs of the trade study (the full 3.88 h scene, the trade study's converged Newton
# corrector at its automatic step, no accuracy target), the runs at N = 6, 12, 24 with
# integrator.mesh_error_estimate = "fine" and "coarse", against the order-2 Richardson value of
# the 48- and 96-segment runs. Prints one markdown table (docs/accuracy.md, "Mesh error").
# Usage: scripts/mesh_estimate_study.sh BIN OUT
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(realpath "$1"); out=$2
mkdir -p "$out"
common=(--set integrator.accuracy=0.0 --set 'integrator.mode="converged"' --set 'integrator.solver="newton"' --set integrator.rho_b=0.95)
designs=(
    "paper|"
    "walkthrough_pick|--set tether.diameter_m=2.4e-3"
    "long_thin|--set orbit.periapse_altitude_m=220e3 --set tether.length_m=220e3 --set tether.diameter_m=1.5e-3"
    "short_light|--set orbit.periapse_altitude_m=220e3 --set tether.length_m=140e3 --set tether.diameter_m=1.5e-3"
)
for d in "${designs[@]}"; do
    name=${d%%|*}; read -r -a sets <<< "${d#*|}"
    for n in 6 12 24 48 96; do
        "$bin" run campaigns/paper_aerobraking.toml --quiet --out "$out/$name/n$n" \
            "${common[@]}" "${sets[@]}" --set tether.segments=$n || [[ $? == 3 ]]
    done
    for n in 6 12 24; do
        for p in fine coarse; do
            "$bin" run campaigns/paper_aerobraking.toml --quiet --out "$out/$name/n${n}_$p" \
                "${common[@]}" "${sets[@]}" --set tether.segments=$n \
                --set "integrator.mesh_error_estimate=\"$p\"" || [[ $? == 3 ]]
        done
    done
done
python3 - "$out" <<'PY'
import sys, pathlib, polars as pl
out = pathlib.Path(sys.argv[1])
row = lambda p: pl.read_parquet(p / "summary.parquet").row(0, named=True)
print("| design | quantity | N | value | true mesh error | estimate fine (2N) | ratio | estimate coarse (N/2) | ratio |")
print("|---|---|---|---|---|---|---|---|---|")
for d in sorted(p for p in out.iterdir() if p.is_dir()):
    for q, unit in [("delta_apoapse_m", 1e3), ("min_probe_altitude_m", 1e3)]:
        r48, r96 = row(d / "n48")[q], row(d / "n96")[q]
        truth = r96 + (r96 - r48) / 3.0
        for n in (6, 12, 24):
            v = row(d / f"n{n}")[q]
            err = abs(v - truth)
            cells = []
            for p in ("fine", "coarse"):
                e = row(d / f"n{n}_{p}").get(f"{q}_mesh_error_est")
                cells += ["none", "none"] if e is None else [f"{e/unit:.3f} km", f"{e/err:.2f}"]
            print(f"| {d.name} | {q} | {n} | {v/unit:.3f} km | {err/unit:.3f} km | {cells[0]} | {cells[1]} | {cells[2]} | {cells[3]} |")
    print(f"| {d.name} | Richardson reference (48/96) | | Δapoapse {(row(d/'n96')['delta_apoapse_m'] + (row(d/'n96')['delta_apoapse_m']-row(d/'n48')['delta_apoapse_m'])/3)/1e3:.3f} km, lowest probe altitude {(row(d/'n96')['min_probe_altitude_m'] + (row(d/'n96')['min_probe_altitude_m']-row(d/'n48')['min_probe_altitude_m'])/3)/1e3:.3f} km | | | | | |")
PY
