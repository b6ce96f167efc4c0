#!/usr/bin/env bash
# `molmesh solve` under mpirun on two ranks gives the serial rate: the command line reaches MPI
# and the solver through the solver module (solver/solver_module.hpp), which Open MPI's own
# plug-ins must see. The mesh is the one parameters/sphere.prm makes.
#   cli_solve_mpi.sh MOLMESH MPIEXEC SPHERE_PRM
set -u
molmesh="$1" mpiexec="$2" prm="$3"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1

"$molmesh" run "$prm" -o "$work/sphere" >"$work/run.out" 2>&1 || { cat "$work/run.out"; echo "FAIL: molmesh run"; exit 1; }
"$molmesh" solve "$work/sphere.msh" -o "$work/serial" >"$work/serial.out" 2>&1 ||
  { cat "$work/serial.out"; echo "FAIL: serial solve"; exit 1; }
"$mpiexec" --oversubscribe -np 2 "$molmesh" solve "$work/sphere.msh" -o "$work/ranks" >"$work/ranks.out" 2>&1 ||
  { cat "$work/ranks.out"; echo "FAIL: solve on two ranks"; exit 1; }

rate() {  # rate JSON: the total rate and the rank count
  grep -o '"mpi_ranks": *[0-9]*' "$1" | head -n 1 | grep -o '[0-9]*$'
}
ranks=$(rate "$work/ranks.json")
[ "$ranks" = 2 ] || { echo "FAIL: the solve under mpirun ran on $ranks rank(s), not 2"; exit 1; }
serial=$(sed -n 's/^total k = \([^ ]*\) .*/\1/p' "$work/serial.out")
distributed=$(sed -n 's/^total k = \([^ ]*\) .*/\1/p' "$work/ranks.out")
awk -v a="$serial" -v b="$distributed" 'BEGIN {
  d = (a - b) / a; if (d < 0) d = -d
  printf "serial k = %s, two ranks k = %s, relative difference %.2e\n", a, b, d
  exit !(a > 0 && d < 1e-6) }' || { echo "FAIL: the two ranks' rate differs from the serial one"; exit 1; }
echo "ok"
