#!/usr/bin/env bash
# Mean bounce height against the number of spheres in the paper's hot dish (R_c = 0.819 m, rim
# radius 0.2 m, a 10 cm wall), auto detail, 30 s, spheres spawned at random 2-4 cm up, with its
# sensitivity to the two parts of the world that are not the paper's: kicks.retention (default
# 0.8) and the sphere-sphere restitution (contact.restitution, default 0.5).
# Usage: contrib/measure/dish-density.sh [BIN] [OUTDIR]
set -euo pipefail
BIN=${1:-target/release/leidenfrost}
OUT=${2:-$(mktemp -d)}
mkdir -p "$OUT"
printf '%-8s %-10s %-12s %-16s %-12s\n' spheres retention restitution "mean height [cm]" impacts
for n in 5 20 60; do
    for setting in "0.8 0.5" "0.6 0.5" "0.95 0.5" "0.8 0.2" "0.8 0.8"; do
        set -- $setting
        scene="$OUT/dish-$n-$1-$2.toml"
        cat > "$scene" <<TOML
duration = 30.0
seed = 1
fidelity = "auto"
[plate]
shape = "dish"
radius_of_curvature = 0.819
radius = 0.2
rim_height = 0.1
hot = true
[spawn]
count = $n
region = [-0.13, 0.13, -0.13, 0.13]
drop_height = [0.02, 0.04]
[kicks]
retention = $1
[contact]
restitution = $2
TOML
        "$BIN" run "$scene" --no-scene-outputs --json > "$OUT/run-$n-$1-$2.json"
        python3 - "$OUT/run-$n-$1-$2.json" "$n" "$1" "$2" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print(f"{sys.argv[2]:<8} {sys.argv[3]:<10} {sys.argv[4]:<12} {100 * s['mean_bounce_height']:<16.2f} {s['impacts']:<12}")
PY
    done
done
