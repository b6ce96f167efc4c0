#!/usr/bin/env bash
# First set-up command: installs every dependency, builds, and runs the main job on the embedded
# default input, mouse acetylcholinesterase (mache.pqr from the Debian package apbs).
#
# The pipeline so far ends at the molecular surface: it chooses the Gaussian decay constant C for
# a probe radius of 2 Å (paper section 3), writes the density map of mAChE with C = C_max, and
# meshes its surface. Volume meshing and the rate-constant solve join this job as they are built.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup.sh"
bash "$root/scripts/build.sh"

input="${1:-/usr/share/apbs/examples/misc/mache.pqr}"
out="$root/output/mache"
mkdir -p "$out"
molmesh="$root/build/app/molmesh"

"$molmesh" select-c "$input" --sigma 2 -o "$out/select_c"
c_max="$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["C_max"])' "$out/select_c.json")"
"$molmesh" volume "$input" --C "$c_max" --spacing 0.5 -o "$out/density"
"$molmesh" surface "$input" --C "$c_max" --spacing 1.0 -o "$out/surface"
echo "main job done: results in $out"
