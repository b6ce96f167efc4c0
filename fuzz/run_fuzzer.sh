#!/usr/bin/env bash
# Runs one fuzzer for a bounded time on seeds made afresh (make_seeds.sh), as ctest does.
#   run_fuzzer.sh FUZZER KIND SECONDS [EXTRA LIBFUZZER FLAGS...]
# KIND names the seed folder and dictionary: pdb, mmcif, pqr, dx, msh or prm. Inputs that crash,
# hang or break the error rule are saved as ./fuzz-artifacts/KIND-crash-*, -timeout-*, -oom-*.
# Set MOLMESH_FUZZ_CORPUS to a folder to keep the corpus between runs.
set -euo pipefail
fuzzer="$1" kind="$2" seconds="$3"
shift 3
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

bash "$here/make_seeds.sh" "$work/seeds"
corpus="${MOLMESH_FUZZ_CORPUS:-$work/corpus}"
mkdir -p "$corpus" fuzz-artifacts
# Room for the molmesh-written mesh seed; other inputs stay small for speed.
max_len=65536
[ "$kind" = msh ] && max_len=196608
options=(
  -max_total_time="$seconds"
  -timeout=10             # seconds per input: slower is a hang
  -rss_limit_mb=2048
  -max_len="$max_len"
  -print_final_stats=1
  -artifact_prefix="$PWD/fuzz-artifacts/$kind-"
)
[ -f "$here/dictionaries/$kind.dict" ] && options+=(-dict="$here/dictionaries/$kind.dict")

# The temporary input file goes to a private folder, removed with the rest.
export TMPDIR="$work"
# Leaks count as findings too; reports come with symbols.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1:suppressions=$here/ubsan.supp}"
"$fuzzer" "${options[@]}" "$@" "$corpus" "$work/seeds/$kind"
