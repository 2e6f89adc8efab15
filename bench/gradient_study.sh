#!/usr/bin/env bash
# The exact-gradient study of docs/TUNING.md ("Exact gradients against the shipped pipeline"): every
# job of bench/gradient-study/ through `smctune optimise`, 2 threads, into results/gradient-study/.
# (a) and (b): seeds 1-5; (c): seeds 1-3; (d): per seed, the per-joint refinement started from the
# shared tuning of the same seed (SMC-IERL seeds 1-5, CTC 1-3). About 90 min on 2 quiet cores.
#   bench/gradient_study.sh [build-dir]      (default: build; run from the repository's root)
set -euo pipefail
smctune=${1:-build}/experiments/smctune
[[ -x "$smctune" ]] || { echo "error: $smctune not found (build first)" >&2; exit 2; }
dir=bench/gradient-study
for v in a-shipped a-exact a-exact-polish a-exact-r1 a-exact-r1-polish a-mma \
         b-ierl-cmaes-polish b-ierl-cmaes-ceres b-ctc-cmaes-polish b-ctc-cmaes-ceres b-ctc-shared; do
  "$smctune" optimise "$dir/$v.json" --seeds 1-5 -t 2 -q
done
for v in c-real-polish c-real-mma c-real-slsqp; do "$smctune" optimise "$dir/$v.json" --seeds 1-3 -t 2 -q; done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
refine() {  # law tag, shared job, last seed
  for s in $(seq 1 "$3"); do
    for m in ceres polish; do
      sed "s|\"start\": \"[^\"]*\"|\"start\": \"results/gradient-study/$2.seed$s.tuned.json\"|; s|\"name\": \"d-$1-pj-$m\"|\"name\": \"d-$1-pj-$m-s$s\"|" \
        "$dir/d-$1-pj-$m.json" > "$tmp/d-$1-pj-$m-s$s.json"
      "$smctune" optimise "$tmp/d-$1-pj-$m-s$s.json" --seed "$s" -t 2 -q
    done
  done
}
refine ierl a-shipped 5
refine ctc b-ctc-shared 3
