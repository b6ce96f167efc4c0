#!/usr/bin/env bash
# molmesh mesh on an adaptive surface of mAChE (C = -0.262346, finest level 1 Å, one coarsening
# level at 0.2 Å, the gorge residues 86, 203 and 447 kept at the finest level and marked as the
# active site): fewer surface vertices than the uniform surface of the same spacing, cells of
# both sizes, the region refined, a valid tagged mesh, and no sliver: minimum dihedral angle at
# least 5° and Joe-Liu at least 0.1. (The 10° target of the uniform path is met by some
# adaptive surfaces and missed by others: the worst tetrahedron there joins four surface
# vertices, which the improvement does not move; this one measures 8.6°.)
source "$(dirname "${BASH_SOURCE[0]}")/structure_case.sh"
common=(--C -0.262346 --spacing 1.0)
"$molmesh" surface "$structure" "${common[@]}" -o "$work/uniform" >/dev/null || { echo "FAIL uniform surface"; exit 1; }
"$molmesh" mesh "$structure" "${common[@]}" --coarsen-levels 1 --coarsen-tolerance 0.2 \
  --refine-region residues:86,203,447 --active-site residues:86,203,447 -o "$work/adaptive" >/dev/null ||
  { echo "FAIL adaptive mesh"; exit 1; }
python3 - "$work/uniform.json" "$work/adaptive.json" <<'PY'
import json, sys
uniform = json.load(open(sys.argv[1]))["surface"]
summary = json.load(open(sys.argv[2]))
surface, volume = summary["surface"], summary["volume"]
sizes = {round(c["edge_A"], 6): c["cells"] for c in surface["adaptivity"]["surface_cells_by_size"]}
quality, checks = volume["quality"], volume["checks"]
ratio = surface["vertices"] / uniform["vertices"]
print(f"adaptive surface: {surface['vertices']} vertices against {uniform['vertices']} uniform ({ratio:.2f}); "
      f"cells by edge {sizes}; area {surface['area_A2']:.0f} against {uniform['area_A2']:.0f} Å²")
print(f"volume: dihedral {quality['min_dihedral_deg']:.2f}-{quality['max_dihedral_deg']:.2f}°, "
      f"Joe-Liu min {quality['min_joe_liu']:.3f}")
failures = []
if not ratio < 0.9: failures.append("the adaptive surface has not fewer vertices")
if sizes.get(2.0, 0) == 0 or sizes.get(1.0, 0) == 0: failures.append("cells of 1 and 2 Å expected")
if surface["adaptivity"]["coarse_cells_refined_for_regions"] == 0: failures.append("the region refined nothing")
if abs(surface["area_A2"] / uniform["area_A2"] - 1) > 0.01: failures.append("area off the uniform surface's by > 1%")
if not surface["closed_oriented_manifold"] or surface["self_intersecting_pairs"] != 0: failures.append("surface invalid")
if not checks["ok"]: failures.append("mesh checks failed")
if quality["min_dihedral_deg"] < 5.0 or quality["min_joe_liu"] < 0.1: failures.append("a sliver is left")
for f in failures: print("FAIL", f)
sys.exit(1 if failures else 0)
PY
