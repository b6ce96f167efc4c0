#!/usr/bin/env bash
# Hard inputs for `molmesh mesh` and `molmesh surface`: truncated files, binary garbage, extreme
# coordinates and degenerate geometry. Each case must end either in a clear error (exit status
# 2, a message naming the problem, no output file left behind) or in a valid mesh (the JSON
# says the checks passed and the surface is a closed manifold), never in a crash, a hang or a
# partial file.
#   cli_hard_inputs.sh MOLMESH
set -u
molmesh="$1"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
failures=0
time_limit=120  # seconds per run; a run that needs longer counts as a hang
fast=(--C -0.5 --spacing 0.5)

# ---------------------------------------------------------------------------------------------
# Running and judging

run() {  # run COMMAND ARGS...: molmesh under the time limit, writing $work/result.*
  rm -f "$work"/result*
  timeout "$time_limit" "$molmesh" "$@" -o "$work/result" >"$work/out" 2>"$work/err"
  status=$?
}

fail() {  # fail NAME PROBLEM
  echo "FAIL $1: $2"
  sed 's/^/       /' "$work/err" | head -n 5
  failures=$((failures + 1))
}

# Exit status as the shell reports it: timeout gives 124, a signal 128 + its number.
status_problem() {
  case "$status" in
    124) echo "no answer within ${time_limit}s (hang)" ;;
    13[0-9] | 1[4-9][0-9]) echo "killed by signal $((status - 128)) (crash)" ;;
    *) echo "exit status $status" ;;
  esac
}

leftover_files() { ls "$work"/result* "$work"/*.tmp.* 2>/dev/null | tr '\n' ' '; }

expect_error() {  # expect_error NAME EXPECTED_TEXT COMMAND INPUT [ARGS...]
  local name="$1" expected="$2"
  shift 2
  run "$@"
  if [ "$status" -ne 2 ]; then
    fail "$name" "$(status_problem), expected 2"
  elif ! grep -qF -- "$expected" "$work/err"; then
    fail "$name" "message lacks '$expected'"
  elif [ -n "$(leftover_files)" ]; then
    fail "$name" "left output files: $(leftover_files)"
  else
    echo "ok   $name"
  fi
}

# A complete run: status 0, the JSON's verdicts, the mesh file whole, no temporary left over.
expect_valid() {  # expect_valid NAME COMPONENTS COMMAND INPUT [ARGS...]
  local name="$1" components="$2" command="$3"
  shift 3
  run "$command" "$@"
  local json="$work/result.json"
  if [ "$status" -ne 0 ]; then
    fail "$name" "$(status_problem), expected a valid $command"
  elif ! grep -q '"closed_oriented_manifold": true' "$json"; then
    fail "$name" "the surface is not a closed oriented manifold"
  elif ! grep -q "\"components\": $components," "$json"; then
    fail "$name" "expected $components surface components, the JSON says $(grep -o '"components": [0-9]*' "$json")"
  elif [ "$command" = mesh ] && ! grep -q '"ok": true' "$json"; then
    fail "$name" "the volume mesh checks failed"
  elif ! tail -n 1 "$work/result.msh" | grep -q '^\$End'; then
    fail "$name" "result.msh is incomplete"
  elif ls "$work"/*.tmp.* >/dev/null 2>&1; then
    fail "$name" "left temporary files"
  else
    echo "ok   $name"
  fi
}

# ---------------------------------------------------------------------------------------------
# Inputs

pdb_atom() {  # pdb_atom SERIAL X Y Z: a carbon of residue SERIAL in PDB's fixed columns
  printf 'ATOM  %5d  CA  ALA A%4d    %8.3f%8.3f%8.3f  1.00  0.00           C\n' "$1" "$1" "$2" "$3" "$4"
}

pqr_atom() {  # pqr_atom SERIAL X Y Z CHARGE RADIUS
  printf 'ATOM  %5d  C   ALA  %4d    %s %s %s %s %s\n' "$1" "$1" "$2" "$3" "$4" "$5" "$6"
}

# The same pseudo-random bytes every run, so a failure can be reproduced.
garbage() {  # garbage SEED COUNT
  local state="$1" n
  for ((n = 0; n < $2; n++)); do
    state=$(((state * 1103515245 + 12345) & 0x7fffffff))
    printf "\\x$(printf %02x $(((state >> 16) & 255)))"
  done
}

cif_header() {
  printf 'data_test\nloop_\n'
  local column
  for column in group_PDB id type_symbol label_atom_id label_alt_id label_comp_id label_asym_id \
                label_entity_id label_seq_id Cartn_x Cartn_y Cartn_z occupancy B_iso_or_equiv \
                auth_seq_id auth_asym_id pdbx_PDB_model_num; do
    printf '_atom_site.%s\n' "$column"
  done
}

cif_atom() {  # cif_atom SERIAL X Y Z
  printf 'ATOM %d C CA . ALA A 1 %d %s %s %s 1.00 0.00 %d A 1\n' "$1" "$1" "$2" "$3" "$4" "$1"
}

# A short helix-like chain of 12 carbons, for files to cut short.
for n in $(seq 1 12); do pdb_atom "$n" "$((n % 3)).$n" "$((n / 2)).5" "1.$((n * 7 % 10))"; done > "$work/chain.pdb"
for n in $(seq 1 12); do pqr_atom "$n" "$((n % 3)).$n" "$((n / 2)).5" "1.$((n * 7 % 10))" 0.1 1.7; done > "$work/chain.pqr"
{ cif_header; for n in $(seq 1 12); do cif_atom "$n" "$((n % 3)).$n" "$((n / 2)).5" "1.$((n * 7 % 10))"; done; } > "$work/chain.cif"

# Truncated: cut inside the coordinates of an atom record, or inside a compressed stream.
line_bytes=$(head -n 1 "$work/chain.pdb" | wc -c)
head -c $((line_bytes * 6 + 42)) "$work/chain.pdb" > "$work/truncated.pdb"  # in line 7's y
head -c "$(($(wc -c < "$work/chain.pqr") - 20))" "$work/chain.pqr" > "$work/truncated.pqr"
head -c "$(($(wc -c < "$work/chain.cif") - 20))" "$work/chain.cif" > "$work/truncated.cif"
gzip -c "$work/chain.pdb" | head -c 200 > "$work/truncated.pdb.gz"

# Binary garbage, alone and after a plausible start.
garbage 7 1500 > "$work/garbage.bin"
for format in pdb pqr cif; do cp "$work/garbage.bin" "$work/garbage.$format"; done
{ head -n 3 "$work/chain.pdb"; cat "$work/garbage.bin"; } > "$work/half_garbage.pdb"
{ head -n 3 "$work/chain.pqr"; cat "$work/garbage.bin"; } > "$work/half_garbage.pqr"
{ head -n 21 "$work/chain.cif"; cat "$work/garbage.bin"; } > "$work/half_garbage.cif"
{ printf '\x1f\x8b\x08\x00'; cat "$work/garbage.bin"; } > "$work/garbage.pdb.gz"

# Extreme coordinates: beyond the 1e6 Å bound, not finite, or two atoms so far apart that the
# grid spanning them is too large.
{ pdb_atom 1 0 0 0; pdb_atom 2 0 0 0 | sed 's/^\(.\{30\}\).\{8\}/\199999999/'; } > "$work/huge.pdb"
{ pqr_atom 1 0 0 0 0 1.7; pqr_atom 2 1e308 0 0 0 1.7; } > "$work/huge.pqr"
{ pqr_atom 1 0 0 0 0 1.7; pqr_atom 2 inf 0 0 0 1.7; } > "$work/infinite.pqr"
{ pqr_atom 1 0 0 0 0 1.7; pqr_atom 2 999999 0 0 0 1.7; } > "$work/far_apart.pqr"
{ cif_header; cif_atom 1 0 0 0; cif_atom 2 2e6 0 0; } > "$work/huge.cif"

# Degenerate geometry that has a valid mesh.
pdb_atom 1 1 2 3 > "$work/one.pdb"
pqr_atom 1 1 2 3 0.5 1.7 > "$work/one.pqr"
{ cif_header; cif_atom 1 1 2 3; } > "$work/one.cif"
{ pdb_atom 1 0 0 0; pdb_atom 1 0 0 0; } > "$work/duplicate_record.pdb"
{ pdb_atom 1 0 0 0; pdb_atom 2 0 0 0; pdb_atom 3 0 0 0; } > "$work/identical_atoms.pdb"
{ pqr_atom 1 0 0 0 0.1 1.7; pqr_atom 2 0 0 0 -0.1 1.7; } > "$work/identical_atoms.pqr"
for n in 0 1 2 3 4 5; do pdb_atom "$((n + 1))" "$((n * 3 / 2)).$((n * 5 % 10))" 0 0; done > "$work/colinear.pdb"
{ pdb_atom 1 0 0 0; pdb_atom 2 30 0 0; } > "$work/two_apart.pdb"
{ pdb_atom 1 0 0 0; pdb_atom 2 25 0 0; pdb_atom 3 0 25 0; pdb_atom 4 0 0 -25; } > "$work/four_apart.pdb"
{ pqr_atom 1 0 0 0 0.3 0; pqr_atom 2 1 0 0 -0.3 0; } > "$work/radius_zero.pqr"
{ pqr_atom 1 0 0 0 0.3 0; pqr_atom 2 1 0 0 -0.3 1.7; } > "$work/one_radius_zero.pqr"

# ---------------------------------------------------------------------------------------------
# Cases

expect_error truncated-pdb "truncated.pdb:7: ATOM/HETATM record is 42 characters long" mesh "$work/truncated.pdb" "${fast[@]}"
expect_error truncated-pqr "truncated.pqr:12: PQR atom record has" mesh "$work/truncated.pqr" "${fast[@]}"
expect_error truncated-mmcif "is the file complete" mesh "$work/truncated.cif" "${fast[@]}"
expect_error truncated-gzip "truncated" mesh "$work/truncated.pdb.gz" "${fast[@]}"

expect_error garbage-pdb "binary file" mesh "$work/garbage.pdb" "${fast[@]}"
expect_error garbage-pqr "binary file" mesh "$work/garbage.pqr" "${fast[@]}"
expect_error garbage-mmcif "binary file" mesh "$work/garbage.cif" "${fast[@]}"
expect_error garbage-after-atoms-pdb "binary file" mesh "$work/half_garbage.pdb" "${fast[@]}"
expect_error garbage-after-atoms-pqr "binary file" mesh "$work/half_garbage.pqr" "${fast[@]}"
expect_error garbage-after-atoms-mmcif "binary file" mesh "$work/half_garbage.cif" "${fast[@]}"
expect_error garbage-gzip "corrupt .gz" mesh "$work/garbage.pdb.gz" "${fast[@]}"
expect_error garbage-as-surface "binary file" surface "$work/garbage.pdb" "${fast[@]}"

expect_error huge-coordinate-pdb "1e6" mesh "$work/huge.pdb" "${fast[@]}"
expect_error huge-coordinate-pqr "1e6" mesh "$work/huge.pqr" "${fast[@]}"
expect_error huge-coordinate-mmcif "1e6" mesh "$work/huge.cif" "${fast[@]}"
expect_error infinite-coordinate-pqr "not finite" mesh "$work/infinite.pqr" "${fast[@]}"
expect_error atoms-too-far-apart "choose a coarser spacing" mesh "$work/far_apart.pqr" "${fast[@]}"

expect_error only-radius-zero "no atom has a positive radius" mesh "$work/radius_zero.pqr" "${fast[@]}"
expect_error only-radius-zero-surface "no atom has a positive radius" surface "$work/radius_zero.pqr" "${fast[@]}"

expect_valid one-atom-pdb 1 mesh "$work/one.pdb" "${fast[@]}"
expect_valid one-atom-pqr 1 mesh "$work/one.pqr" "${fast[@]}"
expect_valid one-atom-mmcif 1 surface "$work/one.cif" "${fast[@]}"
expect_valid duplicate-record 1 mesh "$work/duplicate_record.pdb" "${fast[@]}"
expect_valid identical-atoms-pdb 1 mesh "$work/identical_atoms.pdb" "${fast[@]}"
expect_valid identical-atoms-pqr 1 surface "$work/identical_atoms.pqr" "${fast[@]}"
expect_valid colinear-atoms 1 mesh "$work/colinear.pdb" "${fast[@]}"
expect_valid two-components 2 mesh "$work/two_apart.pdb" "${fast[@]}"
expect_valid four-components 4 mesh "$work/four_apart.pdb" "${fast[@]}"
expect_valid one-radius-zero-atom 1 mesh "$work/one_radius_zero.pqr" "${fast[@]}"

# A real structure on a hard model: mAChE's characteristic function with a 2 Å probe, whose
# concave creases made the contoured triangles cross and whose sub-resolution necks pinched
# sheets together. The surface stage must give a closed manifold without crossing triangles and
# without needles.
mache=/usr/share/apbs/examples/misc/mache.pqr
if [ ! -r "$mache" ]; then
  echo "skip characteristic-probe-2: $mache is absent (Debian package apbs)"
else
  run surface "$mache" --model characteristic --probe 2 --spacing 1 --formats off
  if [ "$status" -ne 0 ]; then
    fail characteristic-probe-2 "$(status_problem), expected a valid surface"
  elif ! grep -q '"closed_oriented_manifold": true' "$work/result.json"; then
    fail characteristic-probe-2 "the surface is not a closed oriented manifold"
  elif ! grep -q '"self_intersecting_pairs": 0,' "$work/result.json"; then
    fail characteristic-probe-2 "triangles cross: $(grep -o '"self_intersecting_pairs": [0-9]*' "$work/result.json")"
  elif worst=$(awk '/"aspect_ratio": \{/ { inside = 1 } inside && /"min"/ { gsub(/[",]/, ""); print $2; exit }' \
                 "$work/result.json") && ! awk -v w="$worst" 'BEGIN { exit !(w >= 0.02) }'; then
    # Three vertices in a row along a crease gave needles of aspect ratio 4e-4 before each quad
    # was split along its better diagonal; now 0.042.
    fail characteristic-probe-2 "the worst triangle's aspect ratio is $worst, below 0.02"
  else
    echo "ok   characteristic-probe-2"
  fi
  # At 0.9 Å a cavity of about 1 Å³ falls between samples and shows as 8 triangles enclosing
  # 0.001 Å³, which gave 2.5° slivers: it is left out as below the grid's resolution, unless asked.
  run surface "$mache" --C -0.262346 --spacing 0.9 --formats off
  if [ "$status" -ne 0 ] || ! grep -q '"components_dropped_below_resolution": 1' "$work/result.json" ||
     ! grep -q '"components": 4,' "$work/result.json"; then
    fail subresolution-cavity "expected 4 components with one dropped below resolution: $(grep -o '"components[a-z_]*": [0-9]*' "$work/result.json" | tr '\n' ' ')"
  else
    run surface "$mache" --C -0.262346 --spacing 0.9 --formats off --keep-subresolution-components
    if [ "$status" -ne 0 ] || ! grep -q '"components": 5,' "$work/result.json"; then
      fail subresolution-cavity "--keep-subresolution-components did not keep the fifth component"
    else
      echo "ok   subresolution-cavity"
    fi
  fi
fi

exit "$failures"
