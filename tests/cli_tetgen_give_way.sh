#!/usr/bin/env bash
# molmesh mesh on the TetGen path for a protein-kinase structure from APBS's examples, whose
# surface folds over a short edge at 1 Å: with --exact-surface the volume mesh keeps the
# surface of `molmesh surface` as it is (the same area and volume), and a tetrahedron with its
# four corners on the fold can stay below 10°; by default those corners give way and every angle
# is 10° or more. Both meshes pass every invariant, and the default one is the same bytes on one
# thread as on two.
set -u
molmesh="$1"
structure="$2"
if [ ! -r "$structure" ]; then
  echo "SKIP: $structure not found (Debian package apbs)"
  exit 0
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
common=(--C -0.26 --spacing 1.0)
"$molmesh" surface "$structure" "${common[@]}" --threads 2 -o "$work/surface" >/dev/null || { echo "FAIL surface"; exit 1; }
"$molmesh" mesh "$structure" "${common[@]}" --threads 2 -o "$work/default" >/dev/null || { echo "FAIL TetGen mesh"; exit 1; }
"$molmesh" mesh "$structure" "${common[@]}" --threads 2 --exact-surface -o "$work/exact" >/dev/null ||
  { echo "FAIL TetGen mesh with --exact-surface"; exit 1; }
"$molmesh" mesh "$structure" "${common[@]}" --threads 1 -o "$work/one_thread" >/dev/null ||
  { echo "FAIL TetGen mesh on one thread"; exit 1; }
cmp -s "$work/default.msh" "$work/one_thread.msh" || { echo "FAIL one and two threads give different meshes"; exit 1; }
python3 - "$work/surface.json" "$work/default.json" "$work/exact.json" <<'PY'
import json, sys
surface = json.load(open(sys.argv[1]))["surface"]
default, exact = (json.load(open(p)) for p in sys.argv[2:4])
failures = []
def summary(name, mesh):
    volume = mesh["volume"]
    gave_way = sum(volume["improvement"].get("surface_vertices_giving_way", []))
    print(f"{name}: min dihedral {volume['quality']['min_dihedral_deg']:.2f}°, {gave_way} surface vertices gave way; "
          f"surface {mesh['surface']['area_A2']:.3f} Å², {mesh['surface']['volume_A3']:.3f} Å³")
    if not volume["checks"]["ok"]: failures.append(f"{name}: invariant checks fail")
    return gave_way, volume["quality"]["min_dihedral_deg"]
print(f"molmesh surface: {surface['area_A2']:.3f} Å², {surface['volume_A3']:.3f} Å³")
exact_gave, exact_angle = summary("--exact-surface", exact)
default_gave, default_angle = summary("default", default)
if exact_gave != 0: failures.append("--exact-surface: vertices gave way")
for key in ("area_A2", "volume_A3"):
    if abs(exact["surface"][key] / surface[key] - 1) > 1e-9: failures.append(f"--exact-surface: {key} is not molmesh surface's")
    # A vertex gives way by at most half a cell.
    if abs(default["surface"][key] / surface[key] - 1) > 1e-3: failures.append(f"default: {key} moved by over 0.1%")
if default_angle < 10.0: failures.append("default: a tetrahedron below 10°")
if exact_angle < 10.0 and default_gave == 0: failures.append("default: below 10° with the exact surface, yet nothing gave way")
if exact_angle >= 10.0 and default_gave != 0: failures.append("default: vertices gave way where no angle needed it")
for f in failures: print("FAIL", f)
sys.exit(1 if failures else 0)
PY
