#!/usr/bin/env bash
# molmesh mesh --volume-mesher paper on mAChE (C = -0.262346, 1 Å, a spherical active site, the
# extension to 20 x the circumradius): the octree's mesh passes every invariant check, the same
# bytes come out for one and two threads, the molecular surface matches the contoured path's
# area and volume, every surface vertex is on the flowed surface (the volume mesh's surface
# triangles are the flowed surface mesh exactly), and no sliver is
# left: minimum dihedral angle at least 10° (the target; GAMer leaves 1-2°) and Joe-Liu at least 0.2.
# With the improvement in four blocks (subvolume decomposition), the same bytes come out for one
# and two threads, and with --memory low (the .msh written after the checks with the
# tetrahedra on disk); the same checks and target hold and the surface is the same to 0.05%. The tetrahedra estimated before the octree is built, for the
# memory check, are within 10% of those made.
source "$(dirname "${BASH_SOURCE[0]}")/structure_case.sh"
common=(--C -0.262346 --spacing 1.0 --volume-mesher paper --active-site sphere:2.697,1.398,0.170,13
        --extension-factor 20)
for threads in 1 2; do
  "$molmesh" mesh "$structure" "${common[@]}" --threads "$threads" -o "$work/t$threads" >/dev/null ||
    { echo "FAIL paper mesh on $threads thread(s)"; exit 1; }
done
for threads in 1 2; do
  "$molmesh" mesh "$structure" "${common[@]}" --threads "$threads" --improvement-blocks 4 -o "$work/blocks$threads" >/dev/null ||
    { echo "FAIL paper mesh with the improvement in blocks on $threads thread(s)"; exit 1; }
done
"$molmesh" mesh "$structure" "${common[@]}" --threads 2 --improvement-blocks 4 --memory low -o "$work/low" >/dev/null ||
  { echo "FAIL paper mesh with --memory low"; exit 1; }
"$molmesh" surface "$structure" --C -0.262346 --spacing 1.0 -o "$work/surface" >/dev/null ||
  { echo "FAIL surface"; exit 1; }
failures=0
if ! cmp -s "$work/t1.msh" "$work/t2.msh"; then echo "FAIL the mesh differs between 1 and 2 threads"; failures=1; fi
# Writing the .msh with the tetrahedra on disk after the checks changes nothing in it.
if ! cmp -s "$work/low.msh" "$work/blocks2.msh"; then
  echo "FAIL the mesh written under --memory low differs from the one written beside the checks"; failures=1
fi
# The blocks go in waves of as many as there are threads, and still give the same mesh.
if ! cmp -s "$work/blocks1.msh" "$work/blocks2.msh"; then
  echo "FAIL the mesh improved in blocks differs between 1 and 2 threads"; failures=1
fi
python3 - "$work/t2.json" "$work/surface.json" "$work/blocks2.json" "$work/low.json" <<'PY' || failures=1
import json, sys
mesh = json.load(open(sys.argv[1]))
contoured = json.load(open(sys.argv[2]))["surface"]
volume = mesh["volume"]
quality = volume["quality"]
surface = mesh["surface"]
placed = volume["octree"]["placement"]["molecular_surface_after_improvement"]
print(f"paper: {volume['tetrahedra']} tetrahedra, dihedral {quality['min_dihedral_deg']:.2f}-{quality['max_dihedral_deg']:.2f}°, "
      f"Joe-Liu min {quality['min_joe_liu']:.3f}; surface {surface['area_A2']:.1f} Å², {surface['volume_A3']:.1f} Å³ "
      f"(contoured path {contoured['area_A2']:.1f} Å², {contoured['volume_A3']:.1f} Å³); "
      f"{placed['short_of_target']} of {placed['vertices']} vertices short of the flowed surface, by at most "
      f"{placed['max_shortfall_A']:.2f} Å")
failures = []
if not volume["checks"]["ok"]: failures.append("invariant checks fail")
if not surface["closed_oriented_manifold"]: failures.append("molecular surface not a closed oriented manifold")
if abs(surface["area_A2"] / contoured["area_A2"] - 1) > 0.01: failures.append("area differs from the contoured path's by over 1%")
if abs(surface["volume_A3"] / contoured["volume_A3"] - 1) > 0.005: failures.append("volume differs by over 0.5%")
if placed["short_of_target"] > 0: failures.append("surface vertices short of the flowed surface")
if quality["min_dihedral_deg"] < 10.0 or quality["min_joe_liu"] < 0.2: failures.append("a sliver is left")
if mesh["volume"]["extension"]["outer_radius_A"] <= mesh["volume"]["outer_sphere"]["radius_A"]: failures.append("no extension")
# Subvolume decomposition: the same invariants and quality target, the same surface to 0.05%.
blocks = json.load(open(sys.argv[3]))
bq = blocks["volume"]["quality"]
print(f"in 4 blocks: {blocks['volume']['tetrahedra']} tetrahedra, dihedral {bq['min_dihedral_deg']:.2f}°, surface "
      f"{blocks['surface']['area_A2']:.1f} Å², {blocks['surface']['volume_A3']:.1f} Å³")
if not blocks["volume"]["checks"]["ok"]: failures.append("blocks: invariant checks fail")
if bq["min_dihedral_deg"] < 10.0: failures.append("blocks: a sliver is left")
for key in ("area_A2", "volume_A3"):
    if abs(blocks["surface"][key] / surface[key] - 1) > 5e-4: failures.append(f"blocks: surface {key} differs by over 0.05%")
# The up-front memory estimate's count, against the mesh made (the extension's prisms included).
octree = volume["octree"]
print(f"estimated {octree['estimated_tetrahedra']} tetrahedra from {octree['grid_crossing_edges']} grid crossings; "
      f"made {volume['tetrahedra']}")
if abs(octree["estimated_tetrahedra"] / volume["tetrahedra"] - 1) > 0.1: failures.append("the estimate is off by over 10%")
# The run's resources: its wall time covers its stages, and its peak memory holds at least the
# final mesh's corners and region ids (20 bytes per tetrahedron).
resources = mesh["resources"]
stages = sum(v for k, v in mesh["timings_s"].items() if not (k.startswith("write_") and k.endswith("_quality")))
print(f"resources: {resources['wall_s']:.1f} s (stages {stages:.1f} s), peak {resources['peak_memory_MB']:.0f} MB")
if resources["wall_s"] < 0.99 * stages: failures.append("the wall time is shorter than the stages'")
if resources["peak_memory_MB"] * 1e6 < 20 * volume["tetrahedra"]: failures.append("the peak memory is below the mesh's own")
# How the runs held the mesh: fast unless asked (nothing here comes near the memory available).
low = json.load(open(sys.argv[4]))
uses = (volume["memory"]["use"], blocks["volume"]["memory"]["use"], low["volume"]["memory"]["use"])
if uses != ("fast", "fast", "low"): failures.append(f"memory uses {uses}, expected fast, fast, low")
if "write_msh_after_quality" not in low["timings_s"]: failures.append("--memory low did not write the .msh after the checks")
sites = mesh["active_sites"]
if len(sites) != 1 or sites[0]["faces"] == 0: failures.append("active site not marked")
for f in failures: print("FAIL", f)
sys.exit(1 if failures else 0)
PY
exit $failures
