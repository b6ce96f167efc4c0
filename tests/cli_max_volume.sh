#!/usr/bin/env bash
# molmesh mesh --max-volume on mAChE (TetGen path): every tetrahedron keeps to the bound, within
# the few percent the improvement may add, and the mesh passes its invariant checks. With TetGen's
# -a alone, mAChE kept tetrahedra of 1,906 Å³ under a bound of 5 Å³; with its sizes shrunk but
# not S0's triangles, of 1,642 Å³ under this bound of 200 Å³.
source "$(dirname "${BASH_SOURCE[0]}")/structure_case.sh"
bound=200
"$molmesh" mesh "$structure" --C -0.262346 --spacing 1.0 --max-volume "$bound" --threads 2 -o "$work/bounded" >/dev/null ||
  { echo "FAIL mesh with --max-volume"; exit 1; }
python3 - "$work/bounded.json" "$bound" <<'PY'
import json, sys
volume = json.load(open(sys.argv[1]))["volume"]
bound = float(sys.argv[2])
largest = volume["quality"]["max_volume_A3"]
print(f"{volume['tetrahedra']} tetrahedra, the largest {largest:.1f} Å³ under a bound of {bound:.0f} Å³")
failures = []
if not volume["checks"]["ok"]: failures.append("invariant checks fail")
if largest > 1.15 * bound: failures.append(f"a tetrahedron of {largest:.1f} Å³ exceeds the bound by over 15%")
for f in failures: print("FAIL", f)
sys.exit(1 if failures else 0)
PY
