#!/usr/bin/env bash
# MPI end to end: a tiny sampled CVaR job and a robustness set under mpirun with 1, 2 and 3 ranks
# (and 1 or 2 threads) give the same bytes as one plain process, apart from the recorded rank and
# thread counts and timings; a signal to one rank stops every rank with a valid checkpoint that
# resumes on another rank count; a killed rank ends the job (no hang); bad input exits 2.
# Usage: cli_mpi.sh <smctune binary> <mpirun> <work dir> identity|signals (two halves, two tests)
set -u
bin=$1
mpirun=$2
work=$3
part=$4
rm -rf "$work" && mkdir -p "$work" && cd "$work"
fail() { echo "FAIL: $*"; exit 1; }
run() { local n=$1; shift; "$mpirun" --allow-run-as-root --oversubscribe -np "$n" "$bin" "$@"; }

cat > tiny.json <<'JOB'
{"name": "tiny", "controller": "smc-ierl",
 "space": {"tune": ["mu1", "K1", "K2"]},
 "cost": {"scenarios": [{"sample": {"count": 6, "seed": 3, "experiment": "circle-disturbed", "duration": 0.3,
                                    "steady_after": 0.1, "mass_scale": {"distribution": "uniform", "min": 0.8, "max": 1.2},
                                    "armature": {"distribution": "uniform", "min": 0, "max": 0.05},
                                    "disturbance_seeds": true}}],
          "held_out": [{"sample": {"count": 4, "seed": 4, "experiment": "circle-disturbed", "duration": 0.3,
                                   "steady_after": 0.1, "mass_scale": {"distribution": "uniform", "min": 0.8, "max": 1.2},
                                   "disturbance_seeds": true}}],
          "aggregation": "cvar", "cvar_alpha": 0.5},
 "pipeline": [{"algorithm": "gn_esch", "max_evaluations": 12, "seed": 1}, {"algorithm": "ln_bobyqa", "max_evaluations": 8}],
 "threads": 1, "checkpoint_every": 5}
JOB
# the second block runs the real loop (ur-e-series: latency, sensor noise, actuator lag), whose
# results carry the applied torque's chattering as an optional part
cat > set.json <<'SET'
{"name": "tinyset", "scenarios": [{"sample": {"count": 7, "seed": 9, "experiment": "circle-disturbed", "duration": 0.3,
   "steady_after": 0.1, "payload_mass": {"distribution": "uniform", "min": 0, "max": 1}, "disturbance_seeds": true}},
  {"sample": {"count": 3, "seed": 5, "experiment": "circle-disturbed-ur-e-series", "duration": 0.3,
   "steady_after": 0.1, "payload_mass": {"distribution": "uniform", "min": 0, "max": 1}, "disturbance_seeds": true}}]}
SET
# what describes the run, not its result: timings, thread and rank counts, provenance
norm_tuned() { jq -S 'del(.timings, .threads, .ranks, .provenance) | .stages[].seconds = 0 | .job.threads = 0' "$1"; }
norm_rob() { jq -S 'del(.timings, .threads, .ranks, .provenance)' "$1"; }
norm_par() { jq -S 'del(.timings, .threads, .ranks, .provenance) | .job.threads = 0' "$1"; }

if [ "$part" = identity ]; then
# 1. the reference: one plain process, one thread
"$bin" optimise tiny.json -o ref -q -t 1 > /dev/null 2> ref.err || fail "reference job: $(cat ref.err)"
"$bin" robustness -g smc-ierl -g ctc --set set.json -o rref -t 1 --no-figures > /dev/null 2> rref.err || fail "reference robustness: $(cat rref.err)"
norm_tuned ref/tiny.tuned.json > ref.tuned
cut -d, -f1,2,4- ref/tiny.convergence.csv > ref.log  # without the seconds column
norm_rob rref/tinyset.robustness.json > ref.rob

# 2. R = 1, 2, 3 ranks, 2, 1, 2 threads: the same bytes; only rank 0 wrote, and recorded the ranks
for R in 1 2 3; do
  t=$((R % 2 + 1))
  run $R optimise tiny.json -o r$R -q -t $t > r$R.out 2> r$R.err || fail "$R ranks: exit $? ($(cat r$R.err))"
  norm_tuned r$R/tiny.tuned.json | cmp -s - ref.tuned || fail "$R ranks x $t threads: the tuned result differs"
  cut -d, -f1,2,4- r$R/tiny.convergence.csv | cmp -s - ref.log || fail "$R ranks: the convergence log differs"
  [ "$(jq .ranks r$R/tiny.tuned.json)" = "$R" ] || fail "$R ranks: ranks not recorded"
  [ "$(grep -c 'tuning scenarios' r$R.out)" = 1 ] || fail "$R ranks: the table was not printed once"
  run $R robustness -g smc-ierl -g ctc --set set.json -o rr$R -t $t --no-figures > /dev/null 2> rr$R.err \
    || fail "$R ranks robustness: $(cat rr$R.err)"
  norm_rob rr$R/tinyset.robustness.json | cmp -s - ref.rob || fail "$R ranks: the robustness result differs"
  cmp -s rr$R/tinyset.runs.csv rref/tinyset.runs.csv || fail "$R ranks: the robustness runs CSV differs"
  cmp -s rr$R/tinyset.summary.csv rref/tinyset.summary.csv || fail "$R ranks: the summary CSV differs"
done
"$bin" verify r3/tiny.tuned.json > /dev/null || fail "a 3-rank result does not verify in one process"
# pagmo2's batches too (NSGA-II populations): a Pareto job on 2 ranks writes the plain run's bytes
"$bin" pareto pareto-quick -o pref -q -t 1 --no-figures > /dev/null 2> pref.err || fail "pareto: $(cat pref.err)"
run 2 pareto pareto-quick -o p2 -q -t 2 --no-figures > /dev/null 2> p2.err || fail "pareto on 2 ranks: $(cat p2.err)"
for f in pareto-quick.front.csv pareto-quick.points.csv pareto-quick.gp; do cmp -s pref/$f p2/$f || fail "pareto: $f differs"; done
norm_par pref/pareto-quick.pareto.json > a && norm_par p2/pareto-quick.pareto.json | cmp -s - a || fail "pareto: the result differs"

fi

if [ "$part" = signals ]; then
# 3. SIGTERM to one rank: every rank stops at the same evaluation, rank 0 writes the interrupted
#    result and the checkpoint; resumed on 3 ranks (and interrupted by SIGINT to another rank) it
#    continues, and what it writes verifies
# (mpirun itself in the background, not a function's subshell: $! is mpirun, its children the ranks)
"$mpirun" --allow-run-as-root --oversubscribe -np 2 "$bin" optimise tiny.json -o i -q -t 1 --max-evaluations 3000 \
  > /dev/null 2> i.err &
mp=$!
for _ in $(seq 1 2400); do [ -e i/tiny.checkpoint.json ] && break; sleep 0.05; done  # up to 120 s: a loaded or sanitized machine starts slowly
[ -e i/tiny.checkpoint.json ] || fail "no checkpoint under mpirun"
kill -TERM "$(pgrep -P $mp | tail -1)"
wait $mp
rc=$?
[ $rc -eq 130 ] || fail "interrupted job under mpirun exited $rc, expected 130"
[ "$(jq .interrupted i/tiny.tuned.json)" = true ] || fail "interrupted result not marked"
"$bin" verify i/tiny.tuned.json > /dev/null || fail "the interrupted result does not verify"
"$mpirun" --allow-run-as-root --oversubscribe -np 3 "$bin" optimise tiny.json -o i -q -t 1 --max-evaluations 3000 \
  --resume > /dev/null 2> ir.err &
mp=$!
for _ in $(seq 1 200); do grep -q resuming ir.err 2> /dev/null && break; sleep 0.05; done
sleep 0.5
kill -INT "$(pgrep -P $mp | head -1)"
wait $mp
rc=$?
[ $rc -eq 130 ] || fail "resumed and interrupted job exited $rc ($(cat ir.err))"
grep -q "resuming tiny" ir.err || fail "the resume did not say so"
"$bin" verify i/tiny.tuned.json > /dev/null || fail "the resumed result does not verify"

# 3b. Ctrl-C reaches mpirun, which passes SIGTERM to every rank: the same clean stop (mpirun itself
#     then exits 1, Open MPI's code for a job it ended)
"$mpirun" --allow-run-as-root --oversubscribe -np 2 "$bin" optimise tiny.json -o c -q -t 1 --max-evaluations 3000 \
  > /dev/null 2> c.err &
mp=$!
for _ in $(seq 1 2400); do [ -e c/tiny.checkpoint.json ] && break; sleep 0.05; done  # up to 120 s: a loaded or sanitized machine starts slowly
kill -INT $mp
wait $mp
[ "$(jq .interrupted c/tiny.tuned.json)" = true ] || fail "Ctrl-C on mpirun: no interrupted result"
"$bin" verify c/tiny.tuned.json > /dev/null || fail "Ctrl-C on mpirun: the result does not verify"

# 4. a rank killed outright ends the whole job with an error, never a hang (60 s guard)
timeout 60 "$mpirun" --allow-run-as-root --oversubscribe -np 2 "$bin" optimise tiny.json -o k -q -t 1 \
  --max-evaluations 3000 > /dev/null 2> k.err &
tp=$!
for _ in $(seq 1 2400); do [ -e k/tiny.checkpoint.json ] && break; sleep 0.05; done  # up to 120 s: a loaded or sanitized machine starts slowly
mp=$(pgrep -P $tp)
kill -KILL "$(pgrep -P "$mp" | tail -1)"
wait $tp
rc=$?
[ $rc -ne 0 ] && [ $rc -ne 124 ] || fail "a killed rank gave exit $rc (124: the job hung)"
grep -q "exited on signal 9" k.err || fail "mpirun did not name the dead rank: $(cat k.err)"

# 5. bad input: one line from rank 0 naming file, field and value; exit 2
jq '.cost.scenarios[0].sample.mass_scale.max = 0.5' tiny.json > bad.json
run 3 optimise bad.json -o b -q > /dev/null 2> b.err
rc=$?
[ $rc -eq 2 ] || fail "bad input under mpirun exited $rc"
[ "$(grep -c '^smctune: ' b.err)" = 1 ] || fail "the error was not printed once: $(cat b.err)"
grep -q "^smctune: error: bad.json: cost.scenarios\[0\].sample.mass_scale.max: must be above min (0.8): the range is empty or inverted (got 0.5)$" b.err \
  || fail "bad message: $(cat b.err)"
# and nothing of Open MPI's abort machinery (issue 18): every rank finalises and exits 2; mpirun's
# own notice that a rank exited non-zero may stay
! grep -Eq "ORTE_ERROR_LOG|MPI_ABORT|show_help" b.err || fail "Open MPI's abort lines after a bad input: $(cat b.err)"
# a wall-clock stage budget would stop each rank's optimiser at another evaluation: refused
jq '.pipeline[0].max_seconds = 5' tiny.json > timed.json
run 2 optimise timed.json -o tm -q > /dev/null 2> tm.err
[ $? -eq 2 ] && grep -q "timed.json: pipeline\[0\].max_seconds: not available under mpirun" tm.err || fail "max_seconds under mpirun: $(cat tm.err)"
fi
echo "cli_mpi $part: all checks passed"
