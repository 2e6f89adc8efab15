#!/usr/bin/env bash
# Instructions per control period of the closed loop, per controller (circle-uniform, paper gains,
# one 10 s run = 10,000 periods; the *_e_series ones: group 1 under the ur-e-series loop, 5,000
# periods of 2 ms, against the ideal loop at that period), counted by callgrind inside smctune::simulate only (the reference,
# built once per experiment, and the benchmark harness are not counted; the run's metrics are).
# Instruction counts do not depend on the machine's load, unlike wall times.
#   bench/instructions_per_period.sh [build-dir]      (default: build; BENCHMARKS="ctc ..." picks)
# Needs valgrind. Prints one line per benchmark of bench_simulate.
set -euo pipefail
build=${1:-build}
bench="$build/bench/bench_simulate"
[[ -x "$bench" ]] || { echo "error: $bench not found (build first)" >&2; exit 2; }
command -v valgrind >/dev/null || { echo "error: valgrind not found" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf '%-20s %14s %8s %9s %12s\n' benchmark instructions runs periods per_period
for name in ${BENCHMARKS:-ctc smc_erl smc_ierl smc_ierl_adaptive smc_ierl_e_series_ideal smc_ierl_e_series smc_ierl_e_series_fractional}; do
  valgrind --tool=callgrind --callgrind-out-file="$tmp/$name.cg" \
    '--toggle-collect=smctune::simulate(smctune::PreparedExperiment const&, smctune::BasicController<smctune::UrArm>&, smctune::Trace&)' \
    "$bench" "--benchmark_filter=^run/$name\$" --benchmark_min_time=0 \
    --benchmark_out_format=json "--benchmark_out=$tmp/$name.json" >"$tmp/$name.log" 2>&1 ||
    { cat "$tmp/$name.log" >&2; exit 1; }
  python3 - "$name" "$tmp/$name.cg" "$tmp/$name.json" <<'PY'
import json, sys
name, cg, js = sys.argv[1:]
instructions = None
for line in open(cg):
    if line.startswith(("summary:", "totals:")):
        instructions = int(line.split()[1])
entry = [b for b in json.load(open(js))["benchmarks"] if b.get("run_type") == "iteration"][-1]
# simulate() calls, all of Google Benchmark's runs included (older binaries: the reported iterations)
runs = int(entry.get("simulate_calls", entry["iterations"]))
periods = int(entry["periods"])
print(f"{name:<20} {instructions:>14,} {runs:>8} {periods:>9,} {instructions / (runs * periods):>12,.0f}")
PY
done
