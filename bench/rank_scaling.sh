#!/usr/bin/env bash
# Strong scaling of one robustness batch (docs/SCALING.md): 1 rank x 1 thread, 2 MPI ranks x 1
# thread and 1 rank x 2 threads, run in alternation so that a change in the machine's speed hits all
# three alike. The time is each run's own timings.evaluation_seconds (the batch alone, from the
# barrier before the first task to the last result on every rank).
#   bench/rank_scaling.sh [build-dir] [rounds] [gains...]    (defaults: build 11 smc-ierl)
# Prints every round's three times, then the medians, the speedups of the medians and the
# scenarios per second per core.
set -euo pipefail
build=${1:-build}
rounds=${2:-11}
shift $(( $# < 2 ? $# : 2 ))
gains=("${@:-smc-ierl}")
smctune="$build/experiments/smctune"
[[ -x "$smctune" ]] || { echo "error: $smctune not found (build first)" >&2; exit 2; }
[[ "$rounds" =~ ^[1-9][0-9]*$ ]] || { echo "error: rounds must be a positive integer, not '$rounds'" >&2; exit 2; }
command -v mpirun >/dev/null || { echo "error: mpirun not found (install openmpi-bin)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
gflags=()
for g in "${gains[@]}"; do gflags+=(-g "$g"); done

run() {  # run NAME THREADS [LAUNCHER...]: one robustness batch, prints its evaluation seconds
  local name=$1 threads=$2
  shift 2
  "$@" "$smctune" robustness "${gflags[@]}" --set sampled-64 -t "$threads" --no-figures -o "$tmp/$name" \
    >"$tmp/$name.log" 2>&1 ||
    { cat "$tmp/$name.log" >&2; exit 1; }
  jq .timings.evaluation_seconds "$tmp/$name/sampled-64.robustness.json"
}

printf '%-6s %12s %12s %12s\n' round 1x1 2ranks 2threads
for ((i = 1; i <= rounds; ++i)); do
  a=$(run r1 1)
  b=$(run r2 1 mpirun --allow-run-as-root --oversubscribe -np 2)
  c=$(run t2 2)
  printf '%-6s %12s %12s %12s\n' "$i" "$a" "$b" "$c" | tee -a "$tmp/times"
done
python3 - "$tmp/times" "$((64 * ${#gains[@]}))" <<'PY'
import statistics, sys
rows = [list(map(float, line.split()[1:])) for line in open(sys.argv[1])]
tasks = int(sys.argv[2])
one, ranks, threads = (statistics.median(col) for col in zip(*rows))
print(f"median {one:12.4f} {ranks:12.4f} {threads:12.4f}")
print(f"speedup over 1x1: 2 ranks {one / ranks:.2f}x, 2 threads {one / threads:.2f}x")
print(f"scenarios per second per core ({tasks} tasks): 1x1 {tasks / one:.0f}, "
      f"2 ranks {tasks / ranks / 2:.0f}, 2 threads {tasks / threads / 2:.0f}")
PY
