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

for command in select-c volume surface bench; do
  if "$molmesh" "$command" --help | grep -q "Usage"; then echo "ok   help-$command"; else echo "FAIL help-$command"; failures=$((failures + 1)); fi
done
exit "$failures"
