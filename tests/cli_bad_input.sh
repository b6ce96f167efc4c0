#!/usr/bin/env bash
# The command line as a user meets it: bad input gets a clear error and exit status 2, and
# leaves no output file behind; good input writes complete files.
set -u
molmesh="$1"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
failures=0

expect_error() {  # expect_error NAME EXPECTED_TEXT ARGS...
  local name="$1" expected="$2"
  shift 2
  "$molmesh" "$@" >"$work/out" 2>"$work/err"
  local status=$?
  if [ "$status" -ne 2 ]; then
    echo "FAIL $name: exit status $status, expected 2"; failures=$((failures + 1))
  elif ! grep -qF -- "$expected" "$work/err"; then
    echo "FAIL $name: message lacks '$expected':"; cat "$work/err"; failures=$((failures + 1))
  elif ls "$work"/result* >/dev/null 2>&1; then
    echo "FAIL $name: left output files:"; ls "$work"/result*; failures=$((failures + 1))
  else
    echo "ok   $name"
  fi
}

printf 'ATOM      1  CA  ALA A   1      1.000   2.000   3.000  1.00  0.00           C\n' > "$work/one.pdb"
printf 'ATOM      1  CA  ALA A   1      1.000   abc     3.000  1.00  0.00           C\n' > "$work/bad.pdb"
printf 'ATOM      1  N   ALA     1       0.000   0.000   0.000  0.100 -1.500\n' > "$work/negative.pqr"
: > "$work/empty.pqr"
printf 'not a structure\n' > "$work/notes.txt"

printf 'ATOM      1  N   ALA     1   20000000.000   0.000   0.000  0.100 1.500\n' > "$work/huge.pqr"
expect_error huge-coordinate "1e6" volume "$work/huge.pqr" --C -0.5 -o "$work/result"
expect_error too-many-threads "--threads" volume "$work/one.pdb" --C -0.5 --threads 5000 -o "$work/result"
expect_error missing-file "cannot open" volume "$work/missing.pdb" --C -0.5 -o "$work/result"
expect_error non-numeric ":1:" volume "$work/bad.pdb" --C -0.5 -o "$work/result"
expect_error negative-radius "radius" volume "$work/negative.pqr" --C -0.5 -o "$work/result"
expect_error empty "no atoms" volume "$work/empty.pqr" --C -0.5 -o "$work/result"
expect_error unknown-format "--format" volume "$work/notes.txt" --C -0.5 -o "$work/result"
expect_error positive-C "must be negative" volume "$work/one.pdb" --C 0.5 -o "$work/result"
expect_error no-C "needs --C, --B or --probe" volume "$work/one.pdb" -o "$work/result"
expect_error no-directory "cannot create output file" volume "$work/one.pdb" --C -0.5 -o "$work/no/such/dir/result"
expect_error negative-sigma "sigma must be a positive" select-c "$work/one.pdb" --sigma -1 -o "$work/result"

# And a good run writes every file whole.
if "$molmesh" volume "$work/one.pdb" --C -0.5 --spacing 0.5 -o "$work/good" >/dev/null 2>"$work/err" &&
   grep -q '"error_bound"' "$work/good.json" && tail -1 "$work/good.dx" | grep -q 'component "data" value 3' &&
   tail -1 "$work/good.vti" | grep -q '</VTKFile>' && ! ls "$work"/*.tmp.* >/dev/null 2>&1; then
  echo "ok   good-run"
else
  echo "FAIL good-run"; cat "$work/err"; failures=$((failures + 1))
fi

# A surface run writes a closed manifold and every requested file.
if "$molmesh" surface "$work/one.pdb" --C -0.5 --spacing 0.3 -o "$work/surface" >/dev/null 2>"$work/err" &&
   grep -q '"closed_oriented_manifold": true' "$work/surface.json" && head -1 "$work/surface.off" | grep -q OFF &&
   head -1 "$work/surface.ply" | grep -q ply && tail -1 "$work/surface.vtu" | grep -q '</VTKFile>' &&
   [ -s "$work/surface.stl" ]; then
  echo "ok   surface-run"
else
  echo "FAIL surface-run"; cat "$work/err"; failures=$((failures + 1))
fi

# Volume meshing: bad options fail before any output; a good run writes a tagged mesh that
# `molmesh quality` reads back.
expect_error mesh-paper-coarsen "does not apply to the octree's contour" mesh "$work/one.pdb" --C -0.5 --volume-mesher paper --coarsen-levels 1 -o "$work/result"
expect_error surface-octree-coarsen "does not apply to the octree's contour" surface "$work/one.pdb" --C -0.5 --contour octree --coarsen-levels 1 -o "$work/result"
expect_error surface-unknown-contour "--contour" surface "$work/one.pdb" --C -0.5 --contour marching -o "$work/result"
expect_error mesh-paper-sphere-cuts "does not enclose the molecule" mesh "$work/one.pdb" --C -0.5 --volume-mesher paper --outer-radius 1 -o "$work/result"
expect_error coarse-grain-level "coarse-grain level 'beads'" surface "$work/one.pdb" --C -0.5 --coarse-grain beads -o "$work/result"
expect_error surface-coarsen-levels "--coarsen-levels" surface "$work/one.pdb" --C -0.5 --coarsen-levels 4 -o "$work/result"
expect_error surface-refine-all "use --coarsen-levels 0" surface "$work/one.pdb" --C -0.5 --coarsen-levels 2 --refine-region all -o "$work/result"
expect_error surface-refine-bad "--refine-region 'sphere:1,2'" surface "$work/one.pdb" --C -0.5 --coarsen-levels 2 --refine-region sphere:1,2 -o "$work/result"
expect_error surface-refine-no-atom "selects no atom" surface "$work/one.pdb" --C -0.5 --coarsen-levels 2 --refine-region residues:B:5 -o "$work/result"
expect_error surface-refine-uniform "only matters with --coarsen-levels" surface "$work/one.pdb" --C -0.5 --refine-region sphere:1,2,3,4 -o "$work/result"
expect_error mesh-bad-site "sphere:x,y,z,r" mesh "$work/one.pdb" --C -0.5 --active-site sphere:1,2 -o "$work/result"
expect_error mesh-empty-site "selects no molecular surface triangle" mesh "$work/one.pdb" --C -0.5 --spacing 0.5 --active-site sphere:90,0,0,1 -o "$work/result"
expect_error mesh-small-sphere "does not enclose" mesh "$work/one.pdb" --C -0.5 --spacing 0.5 --outer-radius 0.5 -o "$work/result"
expect_error mesh-no-directory "cannot create output file" mesh "$work/one.pdb" --C -0.5 -o "$work/no/such/dir/result"
expect_error quality-missing "cannot open" quality "$work/missing.msh" --json "$work/result.json"
expect_error quality-not-a-mesh 'must begin with $MeshFormat' quality "$work/one.pdb" --json "$work/result.json"
expect_error quality-surface-only "no tetrahedra" quality "$work/surface.msh" --json "$work/result.json"
if "$molmesh" mesh "$work/one.pdb" --C -0.5 --spacing 0.4 --active-site sphere:1,2,4.5,1.5 --formats msh vtu tetgen \
     -o "$work/volume" >/dev/null 2>"$work/err" &&
   grep -q '"min_joe_liu"' "$work/volume.json" && grep -q '"active_site_0"' "$work/volume.json" &&
   grep -q '"ok": true' "$work/volume.json" && head -2 "$work/volume.msh" | grep -q '^4.1 0 8' &&
   grep -q '"solvent"' "$work/volume.msh" && tail -1 "$work/volume.vtu" | grep -q '</VTKFile>' &&
   [ -s "$work/volume.node" ] && [ -s "$work/volume.ele" ] && [ -s "$work/volume.face" ] &&
   "$molmesh" quality "$work/volume.msh" --json "$work/quality.json" >/dev/null 2>>"$work/err" &&
   grep -q '"ok": true' "$work/quality.json" && ! ls "$work"/*.tmp.* "$work"/*.staged.* >/dev/null 2>&1; then
  echo "ok   mesh-run"
else
  echo "FAIL mesh-run"; cat "$work/err"; failures=$((failures + 1))
fi

# A binary .msh holds the mesh's own doubles, so `molmesh quality` reads back the very qualities
# the mesh run summarised (ASCII's 16 digits move angles at the bins' edges), and `molmesh solve`
# takes it as it takes ASCII.
if "$molmesh" mesh "$work/one.pdb" --C -0.5 --spacing 0.4 --msh-binary --active-site sphere:1,2,4.5,1.5 \
     --formats msh -o "$work/binary" >/dev/null 2>"$work/err" &&
   head -2 "$work/binary.msh" | grep -q '^4.1 1 8' && grep -q '"msh_encoding": "binary"' "$work/binary.json" &&
   "$molmesh" quality "$work/binary.msh" --json "$work/binary_quality.json" >/dev/null 2>>"$work/err" &&
   python3 - "$work/binary.json" "$work/binary_quality.json" <<'PY' 2>>"$work/err" &&
import json, sys
meshed, read_back = (json.load(open(path))["volume"]["quality"] for path in sys.argv[1:3])
for key in ("inverted", "degenerate", "min_dihedral_deg", "max_dihedral_deg", "min_joe_liu", "min_radius_ratio",
            "max_edge_ratio", "min_volume_A3", "max_volume_A3", "histograms"):
    if meshed[key] != read_back[key]:
        sys.exit(f"{key}: {meshed[key]} meshed, {read_back[key]} read back")
PY
   "$molmesh" solve "$work/binary.msh" --no-fields -o "$work/binary_solve" >/dev/null 2>>"$work/err" &&
   grep -q '"rate_constant"' "$work/binary_solve.json"; then
  echo "ok   mesh-binary-msh"
else
  echo "FAIL mesh-binary-msh"; cat "$work/err"; failures=$((failures + 1))
fi
expect_error paper-max-volume "applies to TetGen's mesh" mesh "$work/one.pdb" --C -0.5 --volume-mesher paper --max-volume 10 -o "$work/result"
expect_error mesh-binary-without-msh "--msh-binary applies to PREFIX.msh" mesh "$work/one.pdb" --C -0.5 --msh-binary --formats vtu -o "$work/result"
head -c 3000 "$work/binary.msh" > "$work/truncated_binary.msh"
printf '\n$EndNodes\n' >> "$work/truncated_binary.msh"
expect_error quality-truncated-binary "truncated_binary.msh: byte " quality "$work/truncated_binary.msh" --json "$work/result.json"

if "$molmesh" mesh "$work/one.pdb" --C -0.5 --spacing 0.5 --no-interior --formats msh -o "$work/hollow" >/dev/null 2>"$work/err" &&
   grep -q '"solvent"' "$work/hollow.msh" && ! grep -q '"molecule"' "$work/hollow.msh" && [ ! -e "$work/hollow.vtu" ]; then
  echo "ok   mesh-no-interior"
else
  echo "FAIL mesh-no-interior"; cat "$work/err"; failures=$((failures + 1))
fi

# Gmsh does not check its writes: past a file size limit (or on a full disk) it leaves a short
# .msh and reports nothing. The summary goes elsewhere here, so nothing else fails first; the
# short file must be caught and removed, not published with exit status 0.
printf '#!/usr/bin/env bash\ntrap "" XFSZ\nulimit -f 64\nexec "%s" "$@"\n' "$molmesh" > "$work/limited_molmesh"
chmod +x "$work/limited_molmesh"
unlimited_molmesh="$molmesh"
molmesh="$work/limited_molmesh"
expect_error mesh-msh-cut-short "failed writing output file $work/result.msh (disk full?)" mesh "$work/one.pdb" --C -0.5 --spacing 0.5 --formats msh \
  -o "$work/result" --json "$work/summary_elsewhere.json"
molmesh="$unlimited_molmesh"
if [ -e "$work/summary_elsewhere.json" ]; then
  echo "FAIL mesh-msh-cut-short: wrote a summary for a failed run"; failures=$((failures + 1))
fi

# Mesh files are read by molmesh itself: Gmsh would run a file that is not a mesh as a .geo
# script (SystemCall, Exit) and crashes on inconsistent counts.
printf 'SystemCall "touch %s";\nExit;\n' "$work/geo_script_ran" > "$work/script.msh"
expect_error solve-geo-script 'must begin with $MeshFormat' solve "$work/script.msh" -o "$work/result"
expect_error quality-geo-script 'must begin with $MeshFormat' quality "$work/script.msh" --json "$work/result.json"
if [ -e "$work/geo_script_ran" ]; then echo "FAIL geo-script: the mesh file ran as a Gmsh script"; failures=$((failures + 1)); fi
head -c 3000 "$work/volume.msh" > "$work/truncated.msh"
expect_error solve-truncated-mesh "is the file truncated" solve "$work/truncated.msh" -o "$work/result"
sed 's/^\$Nodes$/$Nodes\n1 999999999 1 999999999/;/^\$Nodes$/{n;d}' "$work/volume.msh" > "$work/wrong_count.msh"
expect_error solve-wrong-node-count "wrong_count.msh:" solve "$work/wrong_count.msh" -o "$work/result"

for command in select-c volume surface bench mesh quality; do
  if "$molmesh" "$command" --help | grep -q "Usage"; then echo "ok   help-$command"; else echo "FAIL help-$command"; failures=$((failures + 1)); fi
done
exit "$failures"
