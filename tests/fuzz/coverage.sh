#!/usr/bin/env bash
# Line coverage of a fuzz target's reader functions (tests/fuzz/readers.txt), per function and in
# all, from a profile of the target's run over its corpus (.ci/fuzz writes one per target).
#
#   tests/fuzz/coverage.sh TARGET BINARY PROFDATA
set -euo pipefail
cd "$(dirname "$0")/../.."
target=$1 binary=$2 profile=$3
total=0 missed=0
while read -r t file regex; do
  [ "$t" = "$target" ] || continue
  while read -r lines miss name; do
    total=$((total + lines)) missed=$((missed + miss))
    printf '  %-60s %4d/%d\n' "$(basename "$file"): ${name#smctune::}" $((lines - miss)) "$lines"
  done < <(llvm-cov-14 report -show-functions "$binary" -instr-profile="$profile" "$file" 2>/dev/null | c++filt |
           sed 's/(anonymous namespace)/anon/g; s/\[abi:cxx11\]//g' |
           awk 'NF > 8 && $1 != "Name" && $1 != "TOTAL" && !/operator\(\)|\$_|lambda|omp_outlined/ {
                  n = $0; sub(/\(.*/, "", n); sub(/^[a-z_]+\.cpp:/, "", n); sub(/^void /, "", n)
                  print $(NF-5), $(NF-4), n }' |
           grep -E " ${regex#^}" || true)
done < <(grep -v '^#' tests/fuzz/readers.txt)
[ "$total" -gt 0 ] || { echo "coverage: no reader functions of $target in $profile" >&2; exit 1; }
awk -v t="$target" -v c=$((total - missed)) -v n="$total" \
  'BEGIN { printf "fuzz: %s: reader functions, lines covered %d/%d (%.1f %%)\n", t, c, n, 100 * c / n }'
