#!/usr/bin/env bash
# End-to-end checks of `pareto`, `pick` and `verify` through the command line: the quick pareto job
# writes its result, front, figure data; verify reproduces it and rejects a tampered one; a picked
# point is a gains file simulate accepts and verify re-checks; SIGINT keeps the fronts so far and a
# checkpoint, --resume finishes the same result; bad jobs and picks are one-line errors, exit 2.
# Usage: cli_pareto.sh <smctune binary> <work dir>
set -u
bin=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }

"$bin" pareto pareto-quick -o "$work/p" --quiet --no-figures > "$work/p.out" 2> "$work/p.err" || fail "pareto exited $?: $(cat "$work/p.err")"
for f in pareto-quick.pareto.json pareto-quick.front.csv pareto-quick.points.csv pareto-quick.gp; do
  [ -s "$work/p/$f" ] || fail "no $f"
done
[ ! -e "$work/p/pareto-quick.checkpoint.json" ] || fail "checkpoint left after a complete run"
grep -q "share of the row's front dominated" "$work/p.out" || fail "no dominance table printed"
head -1 "$work/p/pareto-quick.front.csv" | grep -q '^controller,index,tracking,chattering,parameters$' || fail "front.csv header"
"$bin" verify "$work/p/pareto-quick.pareto.json" > "$work/v.out" || fail "verify of a pareto result: $(cat "$work/v.out")"
mkdir -p "$work/alone" && cp "$work/p/pareto-quick.pareto.json" "$work/alone/"
(cd "$work/alone" && SMCTUNE_DATA_DIR="$work/no-data-here" "$bin" verify pareto-quick.pareto.json > ../alone.out) \
  || fail "a copied pareto result does not verify on its own: $(cat "$work/alone.out")"
sed 's/"hypervolume_share": 0\.\([0-9]\)/"hypervolume_share": 0.9\1/' "$work/p/pareto-quick.pareto.json" > "$work/t.json"
"$bin" verify "$work/t.json" > "$work/t.out"
[ $? -eq 1 ] && grep -q MISMATCH "$work/t.out" || fail "a tampered pareto result verified"

# a point of the front as gains
"$bin" pick "$work/p/pareto-quick.pareto.json" --controller smc-ierl --index 0 -o "$work/pick0.tuned.json" > /dev/null 2>&1 \
  || fail "pick --index"
"$bin" pick "$work/p/pareto-quick.pareto.json" --controller ctc --max-chattering 400 > "$work/pk.out" 2>&1 || fail "pick --max-chattering: $(cat "$work/pk.out")"
"$bin" verify "$work/pick0.tuned.json" > /dev/null || fail "verify of a picked point"
"$bin" simulate -e circle-uniform -g "$work/pick0.tuned.json" -o "$work/sim" > /dev/null 2>&1 || fail "simulate -g a picked point"
"$bin" pick "$work/p/pareto-quick.pareto.json" --index 0 > /dev/null 2> "$work/e1"
[ $? -eq 2 ] && grep -q -- '--controller: required' "$work/e1" || fail "pick without --controller on two fronts"
"$bin" pick "$work/p/pareto-quick.pareto.json" --controller ctc --max-chattering 0.001 > /dev/null 2> "$work/e2"
[ $? -eq 2 ] && grep -q 'no front point has chattering <= 0.001' "$work/e2" || fail "pick with an impossible bound"
"$bin" pick "$work/p/pareto-quick.pareto.json" --controller ctc > /dev/null 2> "$work/e3"
[ $? -eq 2 ] || fail "pick without a choice"

# interrupted and resumed: the same fronts as the uninterrupted run
"$bin" pareto pareto-quick -o "$work/i" --quiet --no-figures --max-evaluations 400 > /dev/null 2> "$work/i.err" &
pid=$!
for _ in $(seq 1 2400); do [ -e "$work/i/pareto-quick.checkpoint.json" ] && break; sleep 0.05; done  # up to 120 s: a loaded or sanitized machine starts slowly
kill -INT $pid
wait $pid
[ $? -eq 130 ] || fail "interrupted pareto: exit code ($(cat "$work/i.err"))"
grep -q '"interrupted": true' "$work/i/pareto-quick.pareto.json" || fail "interrupted result not marked"
"$bin" pareto pareto-quick -o "$work/i" --quiet --no-figures --max-evaluations 400 --resume > /dev/null 2> "$work/r.err" \
  || fail "resume exited $?: $(cat "$work/r.err")"
grep -q "resuming pareto-quick" "$work/r.err" || fail "resume did not say so"
"$bin" pareto pareto-quick -o "$work/w" --quiet --no-figures --max-evaluations 400 > /dev/null 2>&1 || fail "whole run"
strip() { grep -v '"seconds"\|"created_utc"\|"threads"' "$1"; }
cmp -s <(strip "$work/i/pareto-quick.pareto.json") <(strip "$work/w/pareto-quick.pareto.json") \
  || fail "a resumed pareto run differs from an uninterrupted one"

# bad jobs: one line, exit 2, naming the field
printf '{"name": "b", "controllers": ["ctc"], "cost": {"scenarios": [{"experiment": "circle-uniform"}]}, "search": {"population": 10}}' > "$work/bad.json"
"$bin" pareto "$work/bad.json" > /dev/null 2> "$work/bad.err"
[ $? -eq 2 ] && grep -q 'search.population: must be a multiple of 4' "$work/bad.err" || fail "bad population: $(cat "$work/bad.err")"
[ "$(wc -l < "$work/bad.err")" -eq 1 ] || fail "bad job message is not one line"
"$bin" pareto pareto-quick --resume -o "$work/none" > /dev/null 2> "$work/nr.err"
[ $? -eq 2 ] || fail "resume without a checkpoint"
echo "cli_pareto: all checks passed"
