#!/usr/bin/env bash
# molmesh run end to end on the parameter files parameters/sphere.prm and parameters/coulomb.prm:
# structure -> surface -> TetGen (or octree) solvent mesh -> potential -> Smoluchowski solve -> JSON, with the
# rates checked against the closed forms of a spherical target (radius R, outer sphere b):
#   no potential:        k = 4 pi D / (1/R - 1/b)
#   Coulomb beta W = a/r: k = 4 pi D a e^(a/b) / (e^(a/R) - e^(a/b)),  a = z q l_B,
# with b and the Bjerrum length l_B taken from the run's own summary (what the solver used) and
# R, D, z, q from the parameter and structure files. Also: bad parameter files fail with exit
# status 2 and a message naming the entry, and --print-parameters writes a file that parses.
#
# Tolerance 0.5% on every rate: the P2 solution on curved spherical boundaries (the surface
# vertices are projected onto the exact sphere) is within 1e-3 of the closed forms on these
# meshes (0.01% uncharged, 0.003% attraction, 0.08% repulsion, where e^{-beta W} varies most),
# and 0.5% is the solver's own acceptance level; a wrong b, Bjerrum length, unit or sign in the
# pipeline moves the rate by far more.
set -u
molmesh="$1"
parameters="$2"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd "$work"
failures=0
fail() { echo "FAIL $1"; failures=$((failures + 1)); }

# check_rate NAME JSON R D Z Q: compares rate_constant.total with the closed form.
check_rate() {
  python3 - "$@" <<'PY'
import json, math, sys
name, path, R, D, z, q = sys.argv[1], sys.argv[2], *map(float, sys.argv[3:7])
s = json.load(open(path))
b = s["outer_radius_A"]
a = z * q * s["bjerrum_length_A"]
if a == 0.0:
    expected = 4 * math.pi * D / (1 / R - 1 / b)
else:
    expected = 4 * math.pi * D * a * math.exp(a / b) / (math.exp(a / R) - math.exp(a / b))
k = s["rate_constant"]["total"]["A3_per_us"]
units = s["rate_constant"]["total"]
ok = abs(k / expected - 1) < 5e-3 and abs(units["per_M_per_s"] / (k * 602.214076) - 1) < 1e-6 \
     and abs(units["per_M_per_min"] / (60 * units["per_M_per_s"]) - 1) < 1e-9 and 2 in s["curved_boundaries"] \
     and len(s["rate_table"]) == 1 and "solve" in s["timings_s"] and s["dofs"] > 0 and s["iterations"] > 0
print(("ok  " if ok else "FAIL") + f" {name}: k = {k:.6g} A^3/us, closed form {expected:.6g} (b = {b:g} A, a = {a:.4g} A), "
      f"relative error {k / expected - 1:.2e}, curved boundaries {s['curved_boundaries']}")
sys.exit(0 if ok else 1)
PY
}

is_png() { [ "$(head -c 8 "$1" 2>/dev/null | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ]; }

run_case() {  # run_case NAME PRM [--set ...]
  local name="$1" prm="$2"
  shift 2
  if "$molmesh" run "$prm" -o "$work/$name" "$@" >"$work/$name.out" 2>&1; then
    grep -q "M^-1 min^-1" "$work/$name.out" || fail "$name: no rate with units on the terminal"
    [ -s "$work/$name.msh" ] && [ -s "$work/${name}_rates.tsv" ] || fail "$name: missing .msh or rate table"
    for image in surface mesh_cut quality; do
      is_png "$work/${name}_$image.png" || fail "$name: no PNG ${name}_$image.png"
    done
  else
    fail "$name: molmesh run failed"; cat "$work/$name.out"; return 1
  fi
}

run_case sphere "$parameters/sphere.prm" && { check_rate sphere "$work/sphere.json" 2 78000 0 0 || fail sphere; }
run_case attraction "$parameters/coulomb.prm" &&
  { check_rate coulomb-attraction "$work/attraction.json" 2 78000 -1 1 || fail coulomb-attraction; }
run_case repulsion "$parameters/coulomb.prm" --set "Solver/Ligand charge=1" &&
  { check_rate coulomb-repulsion "$work/repulsion.json" 2 78000 1 1 || fail coulomb-repulsion; }
# The same closed forms on the paper's octree mesh (its surface vertices are projected onto the
# sphere as TetGen's are), written as binary MSH.
run_case sphere_paper "$parameters/sphere.prm" --set "Volume mesh/Mesher=paper" --set "Volume mesh/Binary msh=true" &&
  { check_rate sphere-paper "$work/sphere_paper.json" 2 78000 0 0 || fail sphere-paper; }
sed -n 2p "$work/sphere_paper.msh" | grep -q '^4.1 1 8' || fail "sphere-paper: Binary msh = true did not write a binary .msh"
run_case attraction_paper "$parameters/coulomb.prm" --set "Volume mesh/Mesher=paper" &&
  { check_rate coulomb-attraction-paper "$work/attraction_paper.json" 2 78000 -1 1 || fail coulomb-attraction-paper; }

# Salt screens the attraction, so the rate falls with ionic strength; two or more ionic strengths
# also give the plot of the rate against them.
if run_case salt "$parameters/coulomb.prm" --set "Potential/Ionic strengths=0,0.1"; then
  python3 - "$work/salt.json" <<'PY' || fail "salt: the rate does not fall with ionic strength"
import json, sys
table = json.load(open(sys.argv[1]))["rate_table"]
k = [row["rate_constant"]["total"]["A3_per_us"] for row in table]
print(f"ok   salt: k(0) = {k[0]:.6g}, k(0.1 M) = {k[1]:.6g} A^3/us")
sys.exit(0 if len(k) == 2 and k[1] < 0.95 * k[0] else 1)
PY
  is_png "$work/salt_rates.png" || fail "salt: no PNG of the rate against ionic strength"
fi

# Beads shape the surface: two unit balls at x = -3 and 3, one residue, make one bead of radius
# sqrt(5/3 (3^2 + 3/5 1^2)) = 4 at the origin (the same volume and second moment), so the rate is
# the closed form for R = 4; the two atoms themselves, 4 A apart, would give less than half of it.
printf 'ATOM      1  C   SPH     1    %8.3f%8.3f%8.3f  0.0000 1.0000\n' -3 0 0 3 0 0 > "$work/two.pqr"
if run_case beads "$parameters/sphere.prm" --set "Structure/Input files=$work/two.pqr" --set "Structure/Coarse grain=residues"; then
  check_rate beads "$work/beads.json" 4 78000 0 0 || fail beads
  python3 -c "import json,sys; s=json.load(open(sys.argv[1])); sys.exit(0 if s['molecule']['atoms']==2 and s['beads']['atoms']==1 else 1)" \
    "$work/beads.json" || fail "beads: the summary does not give 2 atoms as 1 bead"
fi

# Bad parameter files: exit status 2, the entry named, no output left behind.
expect_error() {  # expect_error NAME EXPECTED_TEXT ARGS...
  local name="$1" expected="$2"
  shift 2
  "$molmesh" run "$@" >"$work/err.out" 2>&1
  local status=$?
  if [ "$status" -ne 2 ]; then fail "$name: exit status $status, expected 2"; cat "$work/err.out"
  elif ! grep -qF -- "$expected" "$work/err.out"; then fail "$name: message lacks '$expected'"; cat "$work/err.out"
  elif ls "$work"/bad* >/dev/null 2>&1; then fail "$name: left output files"
  else echo "ok   $name"; fi
}
sed 's/set Kind = none/set Knid = none/' "$parameters/sphere.prm" > "$work/misspelled.prm"
expect_error misspelled-entry "Knid" "$work/misspelled.prm" -o "$work/bad"
sed 's/subsection Potential/subsection Potentail/' "$parameters/sphere.prm" > "$work/section.prm"
expect_error misspelled-section "Potentail" "$work/section.prm" -o "$work/bad"
sed 's/set Degree                = 2/set Degree = 3/' "$parameters/sphere.prm" > "$work/degree.prm"
expect_error bad-value "Degree" "$work/degree.prm" -o "$work/bad"
expect_error bad-override "Ionic strenghts" "$parameters/sphere.prm" --set "Potential/Ionic strenghts=0.1" -o "$work/bad"
expect_error no-directory "no directory" "$parameters/sphere.prm" -o "$work/no/such/bad"
expect_error bad-coarse-grain "Structure/Coarse grain" "$parameters/sphere.prm" --set "Structure/Coarse grain=beads" -o "$work/bad"
# A potential needs charges.
expect_error uncharged-apbs "no charged atom" "$parameters/sphere.prm" --set "Potential/Kind=apbs" -o "$work/bad"

# --print-parameters gives a complete file that parses (the run then stops at the missing folder).
"$molmesh" run --print-parameters > "$work/defaults.prm"
grep -q "subsection Volume mesh" "$work/defaults.prm" && grep -q "set Ionic strengths" "$work/defaults.prm" ||
  fail "print-parameters: incomplete file"
expect_error printed-file-parses "no directory" "$work/defaults.prm" -o "$work/no/such/bad"

[ "$failures" -eq 0 ] && echo "all passed" || echo "$failures failure(s)"
[ "$failures" -eq 0 ]
