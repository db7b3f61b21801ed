#!/usr/bin/env bash
# Calibration round trips through a camera that films part of the plate: fig1a.toml (map detail)
# with kicks.fraction 0.35 and retention 0.8 filmed for 30 s at 125 fps by a 1000 x 1000 px camera
# of 1e-4 m per pixel (the central 10 cm of the 30 cm plate, a third of its width), one "video"
# per seed 1-5; each calibrated through the same view (simulation seeds from 1001, so that no fit
# sees the video's own realisation). Prints one line per seed and whether the truth lies within
# 2 sigma. Usage: contrib/measure/calibration-round-trip.sh [BIN] [OUTDIR]
set -euo pipefail
BIN=${1:-target/release/leidenfrost}
OUT=${2:-$(mktemp -d)}
HERE=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$OUT"
FRACTION=0.35 RETENTION=0.8
CAMERA=(--fps 125 --width 1000 --height 1000 --metres-per-pixel 1e-4)
SEARCH=(--duration 30 --grid 5 --iterations 20 --repeats 3 --seed 1001)
for seed in 1 2 3 4 5; do
    scene="$OUT/truth-$seed.toml"
    sed -e 's/^fidelity = "chain".*/fidelity = "map"/' -e 's/^duration = 20.0.*/duration = 30.0/' \
        -e "s/^seed = 1 .*/seed = $seed/" "$HERE/scenes/fig1a.toml" | sed '/^\[output\]/,$d' > "$scene"
    printf '\n[kicks]\nfraction = %s\nretention = %s\n' "$FRACTION" "$RETENTION" >> "$scene"
    "$BIN" run "$scene" --tracks "$OUT/video-$seed.csv" --tracks-format trackpy "${CAMERA[@]}" > /dev/null
    "$BIN" calibrate-kicks --video-tracks "$OUT/video-$seed.csv" "${CAMERA[@]}" "${SEARCH[@]}" \
        --json > "$OUT/fit-$seed.json" 2> "$OUT/fit-$seed.err"
    python3 - "$OUT/fit-$seed.json" "$seed" "$FRACTION" "$RETENTION" <<'PY'
import json, sys
fit = json.load(open(sys.argv[1]))["fit"]
seed, f0, r0 = sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
f, sf, r, sr = fit["fraction"], fit["fraction_uncertainty"], fit["retention"], fit["retention_uncertainty"]
g, c = fit["goodness"], fit["consistent"]
inside = abs(f - f0) <= 2 * sf and abs(r - r0) <= 2 * sr
print(f"seed {seed}: fraction {f:.3f} +- {sf:.3f} ({(f - f0) / sf:+.1f} sigma), "
      f"retention {r:.3f} +- {sr:.3f} ({(r - r0) / sr:+.1f} sigma), truth within 2 sigma: {inside}; "
      f"goodness ratio {g['objective']['ratio']:.2f} (ln-MSD {g['msd_log_rms']['ratio']:.2f}, "
      f"g(r) {g['pair_correlation_rms']['ratio']:.2f}), matches {g['matches']}, "
      f"{fit['evaluations']} runs; consistent kicks fraction {c['fraction'][0]:.2f}-{c['fraction'][1]:.2f}, "
      f"retention {c['retention'][0]:.2f}-{c['retention'][1]:.2f}; spread-only sigma "
      f"{fit['fraction_std']:.3f}, {fit['retention_std']:.3f}")
PY
done
