#!/usr/bin/env bash
# The host's outputs under attack and on a full disk (issue 16, items 3, 5,
# 6, 7): a symlink planted at the old fixed temporary names (F.partial) is
# never followed; concurrent writers of one CSV leave one whole CSV; on a full
# disk (RLIMIT_FSIZE: write(2) fails as on ENOSPC) capture and vsnsim --out
# change nothing in an existing folder, and every write error is an exit 1;
# hostile CSVs and a degenerate floor triangle are refused by name.
set -u
BIN=${VSN_BIN:-build/asan/bin}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
ok() { echo "ok - $1"; }
bad() { echo "not ok - $1"; fails=$((fails + 1)); }
check() { if eval "$2"; then ok "$1"; else bad "$1"; fi; }
full() { (trap '' XFSZ; ulimit -f "$1"; shift; "$@"); }  # full KIB CMD...: writes past KIB fail
sums() { (cd "$1" && find . -type f | sort | xargs md5sum); }
no_partial() { [ -z "$(find "$1" -name '.*.partial')" ]; }

"$BIN/vsnsim" --preset paper8:frames=150 --out "$T/sim" --log "$T/run.lcmlog" --quiet >/dev/null 2>&1 ||
  { bad "vsnsim"; exit 1; }
"$BIN/vsnsim" --preset paper8 --rigid-body 5 --frames 300 --log "$T/body.lcmlog" --out "$T/body" \
  --quiet >/dev/null 2>&1 || { bad "vsnsim --rigid-body"; exit 1; }
echo precious >"$T/victim"

# ---- track --csv ----
ln -s "$T/victim" "$T/m.csv.partial"
"$BIN/vsncal" track --calib "$T/body/calibration.yaml" --log "$T/body.lcmlog" --csv "$T/m.csv" \
  --quiet >"$T/t.out" 2>&1
check "track --csv: exit 0, the planted symlink's target untouched" \
  "[ $? -eq 0 ] && [ \"\$(cat '$T/victim')\" = precious ] && [ -s '$T/m.csv' ]"
lines=$(wc -l <"$T/m.csv")
for i in 1 2 3; do
  "$BIN/vsncal" track --calib "$T/body/calibration.yaml" --log "$T/body.lcmlog" --csv "$T/same.csv" \
    --quiet >/dev/null 2>&1 &
done
wait
nul=$(tr -cd '\000' <"$T/same.csv" | wc -c)
check "three concurrent track --csv: one whole CSV ($(wc -l <"$T/same.csv") of $lines lines, $nul NUL bytes)" \
  "[ $nul -eq 0 ] && cmp -s '$T/m.csv' '$T/same.csv'"
check "track: no temporary left" "[ -z \"\$(ls -A '$T' | grep '^\\..*partial')\" ]"

# ---- capture --keep-log ----
ln -s "$T/victim" "$T/kept.lcmlog.partial"
"$BIN/vsncal" capture --cameras "$T/sim" --wand "$T/sim/wand.yaml" --log "$T/run.lcmlog" -o "$T/cap" \
  --keep-log "$T/kept.lcmlog" --quiet >"$T/c.out" 2>&1
rc=$?
check "capture --keep-log: exit 0 (rc $rc), the log kept" "[ $rc -eq 0 ] && [ -s '$T/kept.lcmlog' ] && [ ! -L '$T/kept.lcmlog' ]"
check "capture --keep-log: the planted symlink's target untouched" "[ \"\$(cat '$T/victim')\" = precious ]"
"$BIN/vsncal" capture --cameras "$T/sim" --wand "$T/sim/wand.yaml" --log "$T/kept.lcmlog" -o "$T/cap2" \
  --quiet >/dev/null 2>&1
check "the kept log gives the same dataset" "cmp -s '$T/cap/blobs.csv' '$T/cap2/blobs.csv'"

# ---- capture on a full disk into an existing dataset: nothing changes ----
printf '%%YAML:1.0\n---\nL_AB: 0.25\nL_BC: 0.35\n' >"$T/wand2.yaml"
before=$(sums "$T/cap")
full 64 "$BIN/vsncal" capture --cameras "$T/sim" --wand "$T/wand2.yaml" --log "$T/run.lcmlog" \
  -o "$T/cap" --quiet >"$T/full.out" 2>&1
rc=$?
echo "# capture on a full disk: $(grep -v '^frames' "$T/full.out" | head -2 | tr '\n' ' ')"
check "capture on a full disk: exit 1 naming the file" "[ $rc -eq 1 ] && grep -q 'blobs.csv' '$T/full.out'"
check "capture on a full disk: the existing dataset unchanged (wand.yaml too)" "[ \"\$(sums '$T/cap')\" = \"$before\" ]"
check "capture on a full disk: no temporary left" "no_partial '$T/cap'"

# ---- vsnsim --out on a full disk into an existing folder: nothing changes ----
"$BIN/vsnsim" --preset ring:cameras=4,frames=50 --out "$T/v" --quiet >/dev/null 2>&1
before=$(sums "$T/v")
full 64 "$BIN/vsnsim" --preset paper8:frames=150 --out "$T/v" --quiet >"$T/vfull.out" 2>&1
rc=$?
check "vsnsim --out on a full disk: exit 1" "[ $rc -eq 1 ]"
check "vsnsim --out on a full disk: the existing folder unchanged" "[ \"\$(sums '$T/v')\" = \"$before\" ]"
check "vsnsim --out on a full disk: no temporary left" "no_partial '$T/v'"
full 64 "$BIN/vsnsim" --preset paper8:frames=150 --log "$T/vfull.lcmlog" --quiet >"$T/vlog.out" 2>&1
check "vsnsim --log on a full disk: exit 1, no log" "[ $? -eq 1 ] && [ ! -e '$T/vfull.lcmlog' ] && no_partial '$T'"

# ---- hostile CSVs and triangle ----
mkdir -p "$T/h" && cp -r "$T/sim/cameras" "$T/sim/wand.yaml" "$T/h/"
{ echo "frame,camera,u,v"; head -c 10000000 /dev/zero | tr '\0' ','; echo; } >"$T/h/blobs.csv"
"$BIN/vsncal" calibrate "$T/h" -o "$T/h.yaml" >"$T/h.out" 2>&1
check "a 10 MB line of commas: refused naming blobs.csv:2" "[ $? -eq 1 ] && grep -q 'blobs.csv:2: line longer than' '$T/h.out'"
ln -sf /dev/zero "$T/h/blobs.csv"
timeout 60 "$BIN/vsncal" calibrate "$T/h" -o "$T/h.yaml" >"$T/z.out" 2>&1
check "blobs.csv -> /dev/zero: refused naming blobs.csv" "[ $? -eq 1 ] && grep -q 'blobs.csv: not a regular file' '$T/z.out'"
mkdir -p "$T/tri" && cp -r "$T/sim"/* "$T/tri/"
cat >"$T/tri/triangle.yaml" <<'YAML'
%YAML:1.0
---
markers: !!opencv-matrix
   rows: 4
   cols: 3
   dt: d
   data: [ -5.82, -0.52, 0., -5.42, -0.52, 0., -4.82, -0.52, 0., -5.32, -0.52, 0. ]
names: [ E, F, G, D ]
YAML
"$BIN/vsncal" calibrate "$T/tri" -o "$T/tri.yaml" --quiet >"$T/tri.out" 2>&1
check "D on the E-F-G line: refused by name" "[ $? -eq 1 ] && grep -q 'triangle.yaml: degenerate triangle: D is on the E-F-G line' '$T/tri.out'"
sed -i 's/data: .*/data: [ 0., 0., 0., 0., 0., 0., 0., 0., 0., 0., 0., 0. ]/' "$T/tri/triangle.yaml"
"$BIN/vsncal" calibrate "$T/tri" -o "$T/tri.yaml" --quiet >"$T/tri.out" 2>&1
check "all triangle markers at 0: refused by name" "[ $? -eq 1 ] && grep -q 'triangle.yaml: degenerate triangle' '$T/tri.out'"

[ $fails -eq 0 ]
