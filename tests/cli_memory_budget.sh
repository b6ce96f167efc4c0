#!/usr/bin/env bash
# A mesh that would not fit is refused before the work, with the estimate, exit status 2 and no
# output file: TetGen's volume mesh, the octree's volume mesh (--volume-mesher paper), the
# octree's surface (--contour octree) and the dual-contoured surface of mAChE under memory limits
# below their estimates (measured peaks: 0.27 GB for the paper mesh, 0.2 GB for the octree's
# surface, 0.09 GB for the dual-contoured one). Between the paper mesh's estimates for
# --memory fast and low, it is refused when fast is asked and made the low way by default.
source "$(dirname "${BASH_SOURCE[0]}")/structure_case.sh"
failures=0
expect_refusal() {  # expect_refusal NAME LIMIT_GB EXPECTED_TEXT ARGS...
  local name="$1" limit="$2" expected="$3"
  shift 3
  MOLMESH_MEMORY_LIMIT_GB="$limit" "$molmesh" "$@" -o "$work/result" >"$work/out" 2>"$work/err"
  local status=$?
  if [ "$status" -ne 2 ]; then
    echo "FAIL $name: exit status $status, expected 2"; cat "$work/err"; failures=$((failures + 1))
  elif ! grep -qE -- "$expected" "$work/err"; then
    echo "FAIL $name: message lacks '$expected':"; cat "$work/err"; failures=$((failures + 1))
  elif ls "$work"/result* >/dev/null 2>&1; then
    echo "FAIL $name: left output files:"; ls "$work"/result*; failures=$((failures + 1))
  else
    echo "ok   $name: $(cat "$work/err")"
  fi
}
common=("$structure" --C -0.262346 --spacing 1.0)
expect_refusal tetgen-volume 0.15 "the volume mesh needs about 0\.[0-9]+ GB" mesh "${common[@]}"
expect_refusal paper-volume 0.15 \
  "the volume mesh of 8279 atoms needs about 0\.1[0-9]* GB \(about [0-9]+ tetrahedra from [0-9]+ crossings.*on disk\).*--no-interior" \
  mesh "${common[@]}" --volume-mesher paper
expect_refusal paper-volume-fast 0.21 "the volume mesh of 8279 atoms needs about 0\.2[0-9]* GB.*; use --memory low, or" \
  mesh "${common[@]}" --volume-mesher paper --memory fast
expect_refusal paper-solvent 0.1 "the volume mesh of 8279 atoms needs about 0\.1[0-9]* GB.*--spacing .* or a smaller structure$" \
  mesh "${common[@]}" --volume-mesher paper --no-interior
expect_refusal octree-surface 0.15 "the octree's mesh of 8279 atoms needs about 0\.1[0-9]* GB" \
  surface "${common[@]}" --contour octree
expect_refusal dual-contoured-surface 0.06 \
  "the surface of 8279 atoms at spacing 1 Å needs about 0\.09[0-9]* GB \([0-9]+ crossings of the grid's edges" \
  surface "${common[@]}"
# Between the two estimates the paper mesh is made the low way (in blocks, the .msh written with
# its tetrahedra on disk), with a note saying so, instead of being refused.
MOLMESH_MEMORY_LIMIT_GB=0.21 "$molmesh" mesh "${common[@]}" --volume-mesher paper -o "$work/low" >"$work/out" 2>"$work/err"
status=$?
if [ "$status" -ne 0 ]; then
  echo "FAIL paper-volume-low: exit status $status"; cat "$work/err"; failures=$((failures + 1))
elif ! grep -q "note: the volume mesh of 8279 atoms would need about 0\.2[0-9]* GB held as fast as it goes.*--memory low" "$work/out"; then
  echo "FAIL paper-volume-low: no note of the low way:"; cat "$work/out"; failures=$((failures + 1))
elif ! python3 -c 'import json, sys; v = json.load(open(sys.argv[1]))["volume"]; sys.exit(not (v["memory"]["use"] == "low" and v["memory"]["improvement_blocks"] >= 2 and v["checks"]["ok"]))' "$work/low.json"; then
  echo "FAIL paper-volume-low: the JSON does not say low, blocks and valid"; failures=$((failures + 1))
else
  echo "ok   paper-volume-low: $(grep note: "$work/out")"
fi
exit $failures
