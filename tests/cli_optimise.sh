#!/usr/bin/env bash
# End-to-end checks of `optimise` and `verify` through the command line: a quick job, its
# verification, a tampered result, SIGINT with a valid interrupted result, --resume, bad configs.
# Usage: cli_optimise.sh <smctune binary> <work dir>
set -u
bin=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }

# 1. a quick job writes a result that verify reproduces, and simulate accepts it as gains
"$bin" optimise quick -o "$work/q" --quiet > "$work/q.out" 2> "$work/q.err" || fail "quick job exited $?"
result="$work/q/quick.tuned.json"
[ -s "$result" ] || fail "no result file"
[ -s "$work/q/quick.convergence.csv" ] || fail "no convergence log"
[ ! -e "$work/q/quick.checkpoint.json" ] || fail "checkpoint left behind after a complete run"
grep -q '"interrupted": false' "$result" || fail "result not marked complete"
grep -q "tuning scenarios" "$work/q.out" || fail "no before/after table"
"$bin" verify "$result" > "$work/v.out" || fail "verify of an untouched result failed: $(cat "$work/v.out")"
"$bin" simulate -e circle-uniform -g "$result" -o "$work/sim" 2> /dev/null > /dev/null || fail "simulate -g result"

# 1b. a result is self-contained: copied to an empty folder, with no data folder to find files in,
#     it still verifies (its job embeds the experiments and parameter sets it ran)
mkdir -p "$work/alone"
cp "$result" "$work/alone/"
(cd "$work/alone" && SMCTUNE_DATA_DIR="$work/no-data-here" "$bin" verify quick.tuned.json > ../alone.out) \
  || fail "a copied result does not verify on its own: $(cat "$work/alone.out")"

# 2. a tampered result does not verify
sed 's/"tracking": \([0-9]\)/"tracking": 9\1/' "$result" > "$work/tampered.json"
cmp -s "$result" "$work/tampered.json" && fail "tampering changed nothing"
"$bin" verify "$work/tampered.json" > "$work/t.out"
[ $? -eq 1 ] || fail "verify accepted a tampered result"
grep -q MISMATCH "$work/t.out" || fail "verify did not say what differs"

# 3. SIGINT stops cleanly with the best so far, marked interrupted; --resume finishes the job
"$bin" optimise quick -o "$work/i" --max-evaluations 400 --quiet > /dev/null 2> "$work/i.err" &
pid=$!
for _ in $(seq 1 2400); do [ -e "$work/i/quick.checkpoint.json" ] && break; sleep 0.05; done  # up to 120 s: a loaded or sanitized machine starts slowly
kill -INT $pid
wait $pid
rc=$?
[ $rc -eq 130 ] || fail "interrupted job exited $rc, expected 130 ($(cat "$work/i.err"))"
grep -q '"interrupted": true' "$work/i/quick.tuned.json" || fail "interrupted result not marked"
grep -q '"tuned"' "$work/i/quick.tuned.json" || fail "interrupted result has no gains"
[ -s "$work/i/quick.checkpoint.json" ] || fail "no checkpoint after an interruption"
"$bin" optimise quick -o "$work/i" --max-evaluations 400 --quiet --resume > /dev/null 2> "$work/r.err" \
  || fail "resume exited $? ($(cat "$work/r.err"))"
grep -q "resuming quick" "$work/r.err" || fail "resume did not say so"
grep -q '"interrupted": false' "$work/i/quick.tuned.json" || fail "resumed result not complete"
total=$(sed -n 's/^  "evaluations": \([0-9]*\),$/\1/p' "$work/i/quick.tuned.json")
logged=$(($(wc -l < "$work/i/quick.convergence.csv") - 1))
[ "$total" -gt 400 ] || fail "resumed job did not reach its second stage ($total evaluations)"
[ "$logged" -eq "$total" ] || fail "convergence log has $logged rows for $total evaluations"
grep -q '^400,0,' "$work/i/quick.convergence.csv" || fail "the first stage did not use its whole budget"
"$bin" verify "$work/i/quick.tuned.json" > /dev/null || fail "resumed result does not verify"

# 4. a seed study: one result per seed and a summary that verify recomputes; an interrupted study
#    resumes, keeping the complete seeds
"$bin" optimise quick --seeds 1-2 -o "$work/s" --quiet > "$work/s.out" 2> "$work/s.err" || fail "seed study exited $?: $(cat "$work/s.err")"
for f in quick.seed1.tuned.json quick.seed2.tuned.json quick.seeds.json; do [ -s "$work/s/$f" ] || fail "no $f"; done
grep -q 'cost: median' "$work/s.out" || fail "no seed summary printed"
"$bin" verify "$work/s/quick.seeds.json" > "$work/sv.out" || fail "verify of a seed summary failed: $(cat "$work/sv.out")"
sed 's/"median": \([0-9]\)/"median": 9\1/' "$work/s/quick.seeds.json" > "$work/s/tampered.seeds.json"
"$bin" verify "$work/s/tampered.seeds.json" > "$work/st.out"
[ $? -eq 1 ] || fail "verify accepted a tampered seed summary"
sed 's/"tracking": \([0-9]\)/"tracking": 9\1/' "$work/s/quick.seed2.tuned.json" > "$work/s/x" && mv "$work/s/x" "$work/s/quick.seed2.tuned.json"
"$bin" verify "$work/s/quick.seeds.json" > "$work/st2.out"
[ $? -eq 1 ] && grep -q 'quick.seed2.tuned.json: ' "$work/st2.out" || fail "a tampered seed result passed its summary's verify"
"$bin" optimise quick --seeds 1-3 -o "$work/si" --max-evaluations 300 --quiet > /dev/null 2> "$work/si.err" &
pid=$!
for _ in $(seq 1 2400); do [ -e "$work/si/quick.seed1.checkpoint.json" ] && break; sleep 0.05; done  # up to 120 s: a loaded or sanitized machine starts slowly
kill -INT $pid
wait $pid
[ $? -eq 130 ] || fail "interrupted seed study: exit code"
grep -q '"complete": false' "$work/si/quick.seeds.json" || fail "interrupted study not marked incomplete"
"$bin" optimise quick --seeds 1-3 -o "$work/si" --max-evaluations 300 --quiet --resume > /dev/null 2> "$work/sr.err" \
  || fail "resumed seed study exited $?: $(cat "$work/sr.err")"
grep -q "resuming quick seed 1" "$work/sr.err" || fail "the interrupted seed was not resumed"
grep -q '"complete": true' "$work/si/quick.seeds.json" || fail "resumed study not complete"
"$bin" verify "$work/si/quick.seeds.json" > /dev/null || fail "resumed study does not verify"
"$bin" optimise quick --seeds 1-3 -o "$work/si" --max-evaluations 300 --quiet --resume > /dev/null 2> "$work/sk.err"
[ "$(grep -c 'kept' "$work/sk.err")" -eq 3 ] || fail "a complete study was not kept on --resume: $(cat "$work/sk.err")"
"$bin" optimise quick --seeds 1-2,2 > /dev/null 2> "$work/sd.err"
[ $? -eq 2 ] && grep -q 'seed 2 is listed twice' "$work/sd.err" || fail "a repeated seed was accepted"
"$bin" optimise quick --seeds 1-3 --seed 4 > /dev/null 2>&1
[ $? -eq 2 ] || fail "--seed and --seeds together were accepted"

# 5. bad job files: one line, exit 2, naming the field
printf '{"pipeline": [{"algorithm": "gn_magic"}], "cost": {"scenarios": [{"experiment": "circle-uniform"}]}}' > "$work/bad.json"
"$bin" optimise "$work/bad.json" > /dev/null 2> "$work/bad.err"
[ $? -eq 2 ] || fail "bad algorithm: exit code"
grep -q 'pipeline\[0\].algorithm.*gn_esch' "$work/bad.err" || fail "bad algorithm message: $(cat "$work/bad.err")"
[ "$(wc -l < "$work/bad.err")" -eq 1 ] || fail "bad algorithm message is not one line"
"$bin" optimise quick --resume -o "$work/none" > /dev/null 2> "$work/nr.err"
[ $? -eq 2 ] || fail "resume without checkpoint: exit code"
echo "cli_optimise: all checks passed"
