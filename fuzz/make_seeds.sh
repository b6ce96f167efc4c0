#!/usr/bin/env bash
# Makes the seed corpora of the fuzzers in OUT/{pdb,mmcif,pqr,dx,msh,prm} from the real files at
# hand, plus a few small hand-written ones, so nothing generated is ever committed.
#   make_seeds.sh OUT
# Sources (each optional; what is missing is skipped):
#   MOLMESH_TEST_DATA_DIR       real PDB/PQR/mmCIF files (default ../shared/data/pdb)
#   MOLMESH_APBS_EXAMPLES_DIR   APBS examples, for PQR files (default /usr/share/apbs/examples)
#   MOLMESH_PARAMETERS_DIR      .prm files (default parameters/)
#   MOLMESH_FUZZ_SEED_MOLMESH   a molmesh executable: adds the .msh, .dx and .prm it writes
set -euo pipefail
out="$1"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
data="${MOLMESH_TEST_DATA_DIR:-$root/../shared/data/pdb}"
apbs="${MOLMESH_APBS_EXAMPLES_DIR:-/usr/share/apbs/examples}"
parameters="${MOLMESH_PARAMETERS_DIR:-$root/parameters}"
molmesh="${MOLMESH_FUZZ_SEED_MOLMESH:-}"
mkdir -p "$out"/{pdb,mmcif,pqr,dx,msh,prm}

# Big structures slow every execution down without teaching the fuzzer more: keep the first
# lines of each, cut at a line boundary so the seed itself stays well formed.
max_seed_bytes=24000
add_seed() {  # add_seed FILE KIND
  local name
  name="$(basename "$1")"
  head -c "$max_seed_bytes" "$1" | sed '$d' > "$out/$2/$name"
  [ -s "$out/$2/$name" ] || rm -f "$out/$2/$name"
}

# PDB entries open with many kilobytes of header records: keep some of those and the first
# atoms, in file order.
add_pdb_seed() {  # add_pdb_seed FILE
  awk '/^(ATOM|HETATM|ANISOU)/ { if (atoms++ < 200) print; next } { if (others++ < 100) print }' \
    "$1" > "$out/pdb/$(basename "$1")"
}

shopt -s nullglob
for file in "$data"/*.pdb; do add_pdb_seed "$file"; done
for file in "$data"/*.cif; do add_seed "$file" mmcif; done
for file in "$data"/*.pqr; do add_seed "$file" pqr; done
# The APBS examples hold dozens of PQR files; the smallest few cover their dialects.
if [ -d "$apbs" ]; then
  find "$apbs" -name '*.pqr' -size -40k | sort | head -n 12 | while read -r file; do add_seed "$file" pqr; done
fi
for file in "$parameters"/*.prm; do cp "$file" "$out/prm/"; done

# Hand-written seeds: the smallest well-formed input of each kind, and the dialect variants the
# readers accept (gzip, CRLF, PQR without chain ids, MODEL records, float DX arrays).
cat > "$out/pdb/two_models.pdb" <<'PDB'
MODEL        1
ATOM      1  N   ALA A   1      11.104   6.134  -6.504  1.00  0.00           N
ATOM      2  CA  ALA A   1      11.639   6.071  -5.147  1.00  0.00           C
HETATM    3 ZN    ZN A 101      10.000   5.000  -4.000  1.00  0.00          ZN
ENDMDL
MODEL        2
ATOM      1  N   ALA A   1      11.204   6.234  -6.404  1.00  0.00           N
ENDMDL
END
PDB
gzip -c "$out/pdb/two_models.pdb" > "$out/pdb/two_models.pdb.gz"
sed 's/$/\r/' "$out/pdb/two_models.pdb" > "$out/pdb/crlf.pdb"

cat > "$out/mmcif/small.cif" <<'CIF'
data_small
loop_
_atom_site.group_PDB
_atom_site.id
_atom_site.type_symbol
_atom_site.label_atom_id
_atom_site.label_alt_id
_atom_site.label_comp_id
_atom_site.label_asym_id
_atom_site.label_entity_id
_atom_site.label_seq_id
_atom_site.Cartn_x
_atom_site.Cartn_y
_atom_site.Cartn_z
_atom_site.occupancy
_atom_site.B_iso_or_equiv
_atom_site.auth_seq_id
_atom_site.auth_asym_id
_atom_site.pdbx_PDB_model_num
ATOM 1 N N . ALA A 1 1 11.104 6.134 -6.504 1.00 0.00 1 A 1
ATOM 2 C CA A ALA A 1 1 11.639 6.071 -5.147 0.60 0.00 1 A 1
ATOM 3 C CA B ALA A 1 1 11.739 6.171 -5.047 0.40 0.00 1 A 1
CIF

cat > "$out/pqr/apbs_style.pqr" <<'PQR'
ATOM      1  N   ALA     1      11.104   6.134  -6.504 -0.3000 1.8240
ATOM      2  H   ALA     1      11.904   6.134  -6.504  0.3300 0.0000
ATOM      3  CA  ALA    52A     11.639   6.071  -5.147  0.0337 1.9080
PQR
cat > "$out/pqr/pdb2pqr_style.pqr" <<'PQR'
MODEL 1
ATOM      1  N   ALA A   1      11.104   6.134  -6.504 -0.3000 1.8240
HETATM    2 CL    CL B   2      12.000   7.000  -6.000 -1.0000 1.9370
ENDMDL
PQR

write_dx() {  # write_dx FILE TYPE: a 2x2x3 map
  cat > "$1" <<DX
# a small map
object 1 class gridpositions counts 2 2 3
origin -1.5 -1.5 -2.0
delta 1.5 0 0
delta 0 1.5 0
delta 0 0 1.5
object 2 class gridconnections counts 2 2 3
object 3 class array type $2 rank 0 items 12 data follows
0.1 0.2 0.3
-0.4 -0.5 1e-3
2.5E+01 0 -0
7 8 9
attribute "dep" string "positions"
object "regular positions regular connections" class field
component "positions" value 1
component "connections" value 2
component "data" value 3
DX
}
write_dx "$out/dx/small.dx" double
write_dx "$out/dx/float.dx" float

# One solvent tetrahedron whose faces are the outer boundary and a reactive patch.
cat > "$out/msh/one_tetrahedron.msh" <<'MSH'
$MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
3
2 2 "outer_boundary"
2 10 "active_site_0"
3 1 "solvent"
$EndPhysicalNames
$Entities
0 0 2 1
1 0 0 0 1 1 1 1 2 0
2 0 0 0 1 1 1 1 10 0
1 0 0 0 1 1 1 1 1 0
$EndEntities
$Nodes
1 4 1 4
3 1 0 4
1
2
3
4
0 0 0
1 0 0
0 1 0
0 0 1
$EndNodes
$Elements
3 5 1 5
2 1 2 3
1 1 2 4
2 1 3 4
3 1 2 3
2 2 2 1
4 2 3 4
3 1 4 1
5 1 2 3 4
$EndElements
MSH

# The same tetrahedron in binary MSH: ints for dimensions, tags and types, 8-byte counts and
# element and node tags, doubles for coordinates, in this machine's byte order.
python3 - "$out/msh/one_tetrahedron_binary.msh" <<'PY' || echo "make_seeds.sh: python3 failed; no binary .msh seed" >&2
import struct, sys
def sizes(*values): return struct.pack(f"={len(values)}Q", *values)
def ints(*values): return struct.pack(f"={len(values)}i", *values)
def doubles(*values): return struct.pack(f"={len(values)}d", *values)
box = doubles(0, 0, 0, 1, 1, 1)
entities = sizes(0, 0, 2, 1)
for tag, physical in ((1, 2), (2, 10), (1, 1)):
    entities += ints(tag) + box + sizes(1) + ints(physical) + sizes(0)
nodes = sizes(1, 4, 1, 4) + ints(3, 1, 0) + sizes(4) + sizes(1, 2, 3, 4)
nodes += doubles(0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1)
elements = sizes(3, 5, 1, 5)
elements += ints(2, 1, 2) + sizes(3) + sizes(1, 2, 4, 3) + sizes(2, 1, 3, 4) + sizes(3, 1, 2, 3)
elements += ints(2, 2, 2) + sizes(1) + sizes(4, 2, 3, 4)
elements += ints(3, 1, 4) + sizes(1) + sizes(5, 1, 2, 3, 4)
names = b'$PhysicalNames\n3\n2 2 "outer_boundary"\n2 10 "active_site_0"\n3 1 "solvent"\n$EndPhysicalNames\n'
with open(sys.argv[1], "wb") as out:
    out.write(b"$MeshFormat\n4.1 1 8\n" + ints(1) + b"\n$EndMeshFormat\n" + names)
    out.write(b"$Entities\n" + entities + b"\n$EndEntities\n")
    out.write(b"$Nodes\n" + nodes + b"\n$EndNodes\n")
    out.write(b"$Elements\n" + elements + b"\n$EndElements\n")
PY

if [ -n "$molmesh" ] && [ -x "$molmesh" ]; then
  scratch="$(mktemp -d)"
  trap 'rm -rf "$scratch"' EXIT
  printf 'ATOM      1  CA  ALA A   1      1.000   2.000   3.000  1.00  0.00           C\n' > "$scratch/one.pdb"
  "$molmesh" mesh "$scratch/one.pdb" --C -0.5 --spacing 0.8 --formats msh -o "$scratch/mesh" >/dev/null 2>&1 &&
    cp "$scratch/mesh.msh" "$out/msh/molmesh_mesh.msh" || echo "make_seeds.sh: molmesh mesh failed; no .msh seed from it" >&2
  "$molmesh" mesh "$scratch/one.pdb" --C -0.5 --spacing 0.8 --formats msh --msh-binary -o "$scratch/binary" >/dev/null 2>&1 &&
    cp "$scratch/binary.msh" "$out/msh/molmesh_mesh_binary.msh" ||
    echo "make_seeds.sh: molmesh mesh --msh-binary failed; no binary .msh seed from it" >&2
  "$molmesh" volume "$scratch/one.pdb" --C -0.5 --spacing 1.0 -o "$scratch/volume" >/dev/null 2>&1 &&
    cp "$scratch/volume.dx" "$out/dx/molmesh_volume.dx" || echo "make_seeds.sh: molmesh volume failed; no .dx seed from it" >&2
  "$molmesh" run --print-parameters > "$out/prm/defaults.prm" 2>/dev/null ||
    { rm -f "$out/prm/defaults.prm"; echo "make_seeds.sh: molmesh run --print-parameters failed" >&2; }
fi
