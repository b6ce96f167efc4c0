#!/usr/bin/env bash
# A mesh that would not fit is refused before the work, with the estimate, exit status 2 and no
# output file: TetGen's volume mesh, the octree's volume mesh (--volume-mesher paper), the
# octree's surface (--contour octree) and the dual-contoured surface of mAChE under memory limits
# below their estimates (measured peaks: 0.27 GB for the paper mesh, 0.2 GB for the octree's
# surface, 0.09 GB for the dual-contoured one).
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
expect_refusal paper-volume 0.2 \
  "the volume mesh of 8279 atoms needs about 0\.2[0-9]* GB \(about [0-9]+ tetrahedra from [0-9]+ crossings.*--no-interior" \
  mesh "${common[@]}" --volume-mesher paper
expect_refusal paper-solvent 0.1 "the volume mesh of 8279 atoms needs about 0\.1[0-9]* GB.*--spacing .* or a smaller structure$" \
  mesh "${common[@]}" --volume-mesher paper --no-interior
expect_refusal octree-surface 0.15 "the octree's mesh of 8279 atoms needs about 0\.1[0-9]* GB" \
  surface "${common[@]}" --contour octree
expect_refusal dual-contoured-surface 0.06 \
  "the surface of 8279 atoms at spacing 1 Å needs about 0\.09[0-9]* GB \([0-9]+ crossings of the grid's edges" \
  surface "${common[@]}"
exit $failures
