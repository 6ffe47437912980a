#!/usr/bin/env bash
# Benchmark of vsncal calibrate (release binaries in $VSN_BIN, JSON in
# $VSN_BENCH_DIR):
#   1. speed: paper8 with 6000 frames, the whole calibration and its stages;
#      same-run baseline: the paper's method without partially seen wands
#      (--no-partial), with its accuracy
#   2. noise sweep on paper8 (sigma 0.2 .. 2 px): per-coordinate reprojection
#      RMS against the ML value sigma*sqrt(1 - p/n), centre errors (reference
#      camera frame) against the Cramer-Rao bound -> calibrate_noise.json
#   3. scaling: random rigs up to 64 cameras x 50000 frames, time and peak
#      memory -> calibrate_scale.json
# VSN_BENCH_QUICK=1 runs a reduced set.
set -u
BIN=${VSN_BIN:-build/bin}
OUT=${VSN_BENCH_DIR:-build/bench}
mkdir -p "$OUT"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
QUICK=${VSN_BENCH_QUICK:-0}

yaml_num() { grep -m1 "^$2:" "$1" | awk '{print $2}'; }
total_time() { grep '^time:' "$1" | sed 's/.*total \([0-9.]*\) s.*/\1/'; }
peak_mb() { grep 'Maximum resident' "$1" | awk '{printf "%.0f", $6 / 1024}'; }

# ---- 1. speed on paper8 ----
# Baselines in the same run: the global BA by Ceres (--ceres-ba, the same
# optimum) and the paper's method without partially seen wands.
wall() { grep 'Elapsed (wall' "$1" | awk '{print $NF}'; }
"$BIN/vsnsim" --preset paper8 --seed 1 --out "$T/p8" --quiet >/dev/null
for v in full ceres nopartial; do
  case $v in
    full) flags="" ;;
    ceres) flags="--ceres-ba" ;;
    nopartial) flags="--no-partial" ;;
  esac
  # shellcheck disable=SC2086
  /usr/bin/time -v "$BIN/vsncal" calibrate "$T/p8" -o "$T/p8$v.yaml" $flags >"$T/p8$v.txt" 2>"$T/p8$v.time"
  "$BIN/vsncal" evaluate "$T/p8$v.yaml" "$T/p8/truth" --in-reference --json "$T/e$v.json" >/dev/null
done
t_full=$(total_time "$T/p8full.txt")
t_c=$(total_time "$T/p8ceres.txt")
t_np=$(total_time "$T/p8nopartial.txt")
e_full=$(grep rms_error_mm "$T/efull.json" | tr -dc '0-9.')
e_c=$(grep rms_error_mm "$T/eceres.json" | tr -dc '0-9.')
e_np=$(grep rms_error_mm "$T/enopartial.json" | tr -dc '0-9.')
echo "paper8 6000 frames: whole calibration $t_full s (target < 2 s; process wall" \
  "$(wall "$T/p8full.time")), peak $(peak_mb "$T/p8full.time") MB; centre error RMS $e_full mm (reference frame)"
echo "  baseline, global BA by Ceres (--ceres-ba): $t_c s (process wall $(wall "$T/p8ceres.time")), centre error RMS $e_c mm"
echo "  baseline, no partially seen wands (--no-partial): $t_np s, centre error RMS $e_np mm"
grep '^time:' "$T/p8full.txt" | sed 's/^time:/  stages:/'
grep '^time:' "$T/p8ceres.txt" | sed 's/^time:/  stages (Ceres BA):/'
stages=$(grep '^time:' "$T/p8full.txt" | sed 's/^time: //; s/; total.*//' |
  awk -F'; ' '{for (i = 1; i <= NF; i++) {n = split($i, a, " "); s = a[n-1]; name = ""; for (j = 1; j < n - 1; j++) name = name (j > 1 ? " " : "") a[j]; printf "%s\"%s\": %s", (i > 1 ? ", " : ""), name, s}}')
cat >"$OUT/calibrate_speed.json" <<EOF
{"paper8_frames": 6000, "total_s": $t_full, "target_s": 2.0, "peak_mb": $(peak_mb "$T/p8full.time"),
 "centre_rms_error_mm": $e_full, "stages_s": {$stages},
 "baseline_ceres_ba": {"total_s": $t_c, "centre_rms_error_mm": $e_c},
 "baseline_no_partial": {"total_s": $t_np, "centre_rms_error_mm": $e_np}}
EOF

# ---- 2. noise sweep ----
# Three scenes (seeds) per sigma; the CRB ratio pools them (RMS error over
# RMS bound), so one lucky or unlucky scene does not decide.
echo
echo "noise sweep (paper8, 3000 frames, reference frame, seeds 2-4, CRB ratio pooled):"
printf "%8s %6s %12s %12s %8s %12s %12s %8s\n" sigma seed rms/coord ML ratio err_mm crb_mm ratio
sweep=""
for s in 0 0.2 0.5 1.0 2.0; do
  se2=0
  sc2=0
  for seed in 2 3 4; do
    "$BIN/vsnsim" --preset "paper8:frames=3000,noise=$s" --seed "$seed" --out "$T/n" --force --quiet >/dev/null
    "$BIN/vsncal" calibrate "$T/n" -o "$T/n.yaml" >"$T/n.txt" 2>&1
    "$BIN/vsncal" evaluate "$T/n.yaml" "$T/n/truth" --in-reference --json "$T/n.json" >/dev/null
    rc=$(yaml_num "$T/n.yaml" reprojection_rms_coord)
    err=$(grep rms_error_mm "$T/n.json" | tr -dc '0-9.')
    # n and p from the final BA: n = 2 * observations, p = 6 (M - 1) + 5 F.
    nobs=$(yaml_num "$T/n.yaml" num_observations)
    nf=$(yaml_num "$T/n.yaml" num_wand_frames)
    m=$(yaml_num "$T/n.yaml" num_cameras)
    if [ "$s" = "0" ]; then
      crb=0
      ml=0
    else
      crb=$("$BIN/vsncal" crb "$T/n" --sigma "$s" | grep '^RMS over' | awk '{print $5}')
      ml=$(awk -v s="$s" -v n="$nobs" -v f="$nf" -v m="$m" 'BEGIN {p = 6 * (m - 1) + 5 * f; printf "%.5f", s * sqrt(1 - p / (2 * n))}')
    fi
    r1=$(awk -v a="$rc" -v b="$ml" 'BEGIN {if (b > 0) printf "%.4f", a / b; else print "-"}')
    r2=$(awk -v a="$err" -v b="$crb" 'BEGIN {if (b > 0) printf "%.3f", a / b; else print "-"}')
    printf "%8s %6s %12s %12s %8s %12s %12s %8s\n" "$s" "$seed" "$rc" "$ml" "$r1" "$err" "$crb" "$r2"
    se2=$(awk -v a="$se2" -v e="$err" 'BEGIN {print a + e * e}')
    sc2=$(awk -v a="$sc2" -v e="$crb" 'BEGIN {print a + e * e}')
    sweep="$sweep${sweep:+, }{\"sigma\": $s, \"seed\": $seed, \"rms_coord_px\": $rc, \"ml_rms_coord_px\": $ml, \"centre_rms_error_mm\": $err, \"crb_rms_mm\": $crb}"
  done
  pooled=$(awk -v a="$se2" -v b="$sc2" 'BEGIN {if (b > 0) printf "%.3f", sqrt(a / b); else print "-"}')
  printf "%8s %6s %12s %12s %8s %12s %12s %8s\n" "$s" pooled "" "" "" "" "" "$pooled"
done
echo "{\"scene\": \"paper8:frames=3000\", \"sweep\": [$sweep]}" >"$OUT/calibrate_noise.json"

# ---- 3. scaling ----
echo
echo "scaling (random rigs):"
printf "%8s %8s %10s %10s %12s\n" cameras frames total_s peak_mb centre_mm
scale=""
if [ "$QUICK" = "1" ]; then sizes="8:5000 16:10000"; else sizes="8:5000 16:10000 32:25000 64:50000"; fi
for mf in $sizes; do
  m=${mf%%:*}
  f=${mf##*:}
  "$BIN/vsnsim" --preset "random:cameras=$m,frames=$f" --seed 3 --out "$T/s" --force --quiet >/dev/null 2>&1
  /usr/bin/time -v "$BIN/vsncal" calibrate "$T/s" -o "$T/s.yaml" >"$T/s.txt" 2>"$T/s.time"
  "$BIN/vsncal" evaluate "$T/s.yaml" "$T/s/truth" --in-reference --json "$T/s.json" >/dev/null 2>&1
  t=$(total_time "$T/s.txt")
  mb=$(peak_mb "$T/s.time")
  err=$(grep rms_error_mm "$T/s.json" 2>/dev/null | tr -dc '0-9.')
  printf "%8s %8s %10s %10s %12s\n" "$m" "$f" "$t" "$mb" "${err:--}"
  grep '^time:' "$T/s.txt" | sed 's/^time:/    stages:/'
  scale="$scale${scale:+, }{\"cameras\": $m, \"frames\": $f, \"total_s\": ${t:-null}, \"peak_mb\": ${mb:-null}, \"centre_rms_error_mm\": ${err:-null}}"
  rm -rf "$T/s"
done
echo "{\"targets\": {\"64x50000_s\": 60, \"64x50000_mb\": 4096}, \"runs\": [$scale]}" >"$OUT/calibrate_scale.json"
echo
echo "JSON: $OUT/calibrate_speed.json $OUT/calibrate_noise.json $OUT/calibrate_scale.json"
