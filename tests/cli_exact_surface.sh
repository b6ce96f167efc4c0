#!/usr/bin/env bash
# molmesh mesh --volume-mesher paper on lysozyme (2lzt, 1 Å), whose flowed surface is thinner than
# a cell in places: by default the only vertices off the flowed surface are those that gave way
# there to keep every angle at 10° or more; with --exact-surface none is off it (the volume mesh's
# surface triangles are the flowed surface exactly) and the mesh still passes every invariant.
# That surface is `molmesh surface --contour octree`'s: the same triangles on the same points.
set -u
molmesh="$1"
structure="$2"
if [ ! -r "$structure" ]; then
  echo "SKIP: $structure not found (provide ../shared/data/pdb)"
  exit 0
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
common=(--C -0.26 --spacing 1.0 --volume-mesher paper --threads 2)
"$molmesh" mesh "$structure" "${common[@]}" -o "$work/default" >/dev/null || { echo "FAIL paper mesh"; exit 1; }
"$molmesh" mesh "$structure" "${common[@]}" --exact-surface -o "$work/exact" >/dev/null ||
  { echo "FAIL paper mesh with --exact-surface"; exit 1; }
"$molmesh" surface "$structure" --C -0.26 --spacing 1.0 --threads 2 --contour octree --formats msh -o "$work/surface" \
  >/dev/null || { echo "FAIL molmesh surface --contour octree"; exit 1; }
python3 - "$work/exact.msh" "$work/surface.msh" <<'PY' || exit 1
import sys
# The triangles of physical surface 1 (molecular_surface) of a Gmsh 4.1 ASCII file, each as the
# set of its corners' coordinates as written (Gmsh writes equal doubles as equal text).
def molecular_triangles(path):
    lines = open(path).read().split("\n")
    section = {}
    for i, line in enumerate(lines):
        if line.startswith("$") and not line.startswith("$End"): section[line[1:]] = i + 1
    i = section["Entities"]
    points, curves, surfaces, _ = map(int, lines[i].split())
    molecular = set()
    for line in lines[i + 1 + points + curves:i + 1 + points + curves + surfaces]:
        f = line.split()
        if 1 in [int(t) for t in f[8:8 + int(f[7])]]: molecular.add(int(f[0]))
    i = section["Nodes"]
    blocks = int(lines[i].split()[0]); i += 1
    where = {}
    for _ in range(blocks):
        count = int(lines[i].split()[3])
        tags = lines[i + 1:i + 1 + count]
        for tag, xyz in zip(tags, lines[i + 1 + count:i + 1 + 2 * count]): where[tag.strip()] = xyz.strip()
        i += 1 + 2 * count
    i = section["Elements"]
    blocks = int(lines[i].split()[0]); i += 1
    triangles = set()
    for _ in range(blocks):
        dim, entity, kind, count = map(int, lines[i].split())
        if dim == 2 and entity in molecular:
            for line in lines[i + 1:i + 1 + count]:
                triangles.add(frozenset(where[n] for n in line.split()[1:]))
        i += 1 + count
    return triangles
volume, surface = (molecular_triangles(p) for p in sys.argv[1:3])
print(f"molecular surface: {len(volume)} triangles in the volume mesh, {len(surface)} from molmesh surface --contour octree")
if not volume or volume != surface:
    print("FAIL --exact-surface: the volume mesh's surface is not molmesh surface --contour octree's",
          f"({len(volume - surface)} and {len(surface - volume)} triangles apart)")
    sys.exit(1)
PY
python3 - "$work/default.json" "$work/exact.json" <<'PY'
import json, sys
failures = []
for path, exact in ((sys.argv[1], False), (sys.argv[2], True)):
    mesh = json.load(open(path))
    volume = mesh["volume"]
    placed = volume["octree"]["placement"]["molecular_surface_after_improvement"]
    gave_way = sum(volume["improvement"]["surface_vertices_giving_way"])
    name = "--exact-surface" if exact else "default"
    print(f"{name}: {placed['short_of_target']} of {placed['vertices']} vertices off the flowed surface "
          f"(by at most {placed['max_shortfall_A']:.2f} Å), {gave_way} gave way; min dihedral "
          f"{volume['quality']['min_dihedral_deg']:.2f}°")
    if not volume["checks"]["ok"]: failures.append(f"{name}: invariant checks fail")
    if mesh["parameters"]["exact_surface"] != exact: failures.append(f"{name}: the summary's exact_surface is wrong")
    if exact and (placed["short_of_target"] != 0 or gave_way != 0):
        failures.append("--exact-surface: vertices off the flowed surface")
    if not exact:
        if placed["short_of_target"] > gave_way: failures.append("default: vertices short that did not give way")
        if volume["quality"]["min_dihedral_deg"] < 10.0: failures.append("default: a tetrahedron below 10°")
for f in failures: print("FAIL", f)
sys.exit(1 if failures else 0)
PY
