#!/usr/bin/env bash
# Are the ready design campaigns on converged meshes? (issue 34 item 2.) For the base design of
# each one (its base scene with the campaign's [set] at a central design), runs at the
# campaign's segment count N and at a finer reference pair, and prints a markdown table of
# Δapoapse and the probe's lowest altitude at N against the order-2 Richardson value of the pair
# (the order is measured in docs/accuracy.md, "Mesh error", and is 1.96-2.06 on these designs
# from N = 32/48/96), and the peak tether temperature at N and the pair (it converges more
# slowly: docs/heating.md). docs/accuracy.md, "Design meshes".
# Usage: scripts/design_meshes.sh BIN OUT
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(realpath "$1"); out=$2
mkdir -p "$out"
newton=(--set integrator.accuracy=0.0 --set 'integrator.mode="converged"' --set 'integrator.solver="newton"')
zylon=(--set 'tether.material="zylon-pbo"')
spectra=(--set 'tether.material="spectra-2000"')
# name | base scene | N | reference pair | overrides (the campaign's [set] and its base design)
designs=(
    "trade_study|paper_aerobraking|40|64 128|--set integrator.rho_b=0.95"
    "trade_study (its worst design at 32)|paper_aerobraking|40|64 128|--set integrator.rho_b=0.95 --set orbit.periapse_altitude_m=220e3 --set tether.diameter_m=3e-3"
    "monte_carlo, paper_10k|paper_aerobraking|32|48 96|"
    "target, target_success|paper_aerobraking|32|48 96|--set orbit.periapse_altitude_m=201.3e3"
    "tether_mass, tether_risk|paper_aerobraking|32|48 96|--set tether.diameter_m=1.7e-3"
    "thermal_trade (100 m²)|paper_aerobraking|48|64 128|--set orbit.periapse_altitude_m=240e3 zylon --set probe.frontal_area_m2=100"
    "thermal_trade (1 m²)|paper_aerobraking|48|64 128|--set orbit.periapse_altitude_m=240e3 zylon --set probe.frontal_area_m2=1"
    "thermal_trade_mean_atmosphere (100 m²)|paper_aerobraking_mean_atmosphere|96|128 256|--set orbit.periapse_altitude_m=210e3 zylon --set probe.frontal_area_m2=100"
    "thermal_trade_mean_atmosphere (1 m²)|paper_aerobraking_mean_atmosphere|96|128 256|--set orbit.periapse_altitude_m=210e3 zylon --set probe.frontal_area_m2=1"
    "thermal_corridor|paper_aerobraking|48|64 128|--set orbit.periapse_altitude_m=248e3 spectra"
    "thermal_corridor_mean_atmosphere|paper_aerobraking_mean_atmosphere|96|128 256|--set orbit.periapse_altitude_m=212e3 spectra"
    "monte_carlo_perturbed|paper_aerobraking_mean_atmosphere|80|128 256|"
)
i=0
for d in "${designs[@]}"; do
    IFS='|' read -r name scene n refs rest <<< "$d"
    sets=()
    for w in $rest; do
        case $w in
            zylon) sets+=("${zylon[@]}") ;;
            spectra) sets+=("${spectra[@]}") ;;
            *) sets+=("$w") ;;
        esac
    done
    dir="$out/$i"; i=$((i + 1))
    mkdir -p "$dir"
    printf '%s\n%s\n%s\n%s\n' "$name" "$scene" "$n" "$refs" > "$dir/design"
    for m in "$n" $refs; do
        "$bin" run "campaigns/$scene.toml" --quiet --out "$dir/n$m" \
            "${newton[@]}" "${sets[@]}" --set tether.segments="$m" || [[ $? == 3 ]]
    done
done
python3 - "$out" <<'PY'
import sys, pathlib, polars as pl
out = pathlib.Path(sys.argv[1])
row = lambda p: pl.read_parquet(p / "summary.parquet").row(0, named=True)
print("| campaigns (base design) | base scene | N | reference pair | Δapoapse at N | Richardson | error at N | lowest probe altitude at N | Richardson | error at N | peak tether temperature at N / pair | status at N |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for d in sorted((p for p in out.iterdir() if p.is_dir()), key=lambda p: int(p.name)):
    name, scene, n, refs = (d / "design").read_text().split("\n")[:4]
    r1, r2 = refs.split()
    cells = [f"{r1}/{r2}"]
    for q in ("delta_apoapse_m", "min_probe_altitude_m"):
        a, b, c = row(d / f"n{n}")[q], row(d / f"n{r1}")[q], row(d / f"n{r2}")[q]
        # order-2 Richardson in h = 1/N from the reference pair
        hb, hc = 1.0 / int(r1), 1.0 / int(r2)
        truth = c + (c - b) * hc**2 / (hb**2 - hc**2)
        cells += [f"{a/1e3:.1f} km", f"{truth/1e3:.1f} km", f"{abs(a - truth)/abs(truth)*100:.2f} %"]
    r = row(d / f"n{n}")
    temps = " / ".join(f"{row(d / f'n{m}')['peak_tether_temperature_k']:.0f}" for m in (n, r1, r2))
    print(f"| {name} | {scene} | {n} | " + " | ".join(cells) + f" | {temps} K | {r['status']} |")
PY
