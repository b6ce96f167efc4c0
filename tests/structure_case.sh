# The start shared by the CLI tests on one structure, sourced with their arguments: `molmesh` and
# `structure` from $1 and $2, a skip (exit 0) where the structure is not installed, and `work`, a
# temporary folder removed on exit.
set -u
molmesh="$1"
structure="$2"
if [ ! -r "$structure" ]; then
  echo "SKIP: $structure not found (install Debian package apbs)"
  exit 0
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
