#!/usr/bin/env bash
# Hostile input at the command line (issue #7): names that would run commands or write outside the
# output folder, folders and FIFOs where files belong, overflowing numbers, repeated keys, lists
# with holes, concurrent writers, outputs that cannot be written. Every case must end with exit
# code 2 and one line on stderr naming the file, the field and the value, leave no stray output,
# and never run anything.
# Usage: cli_hostile.sh <smctune binary> <work dir> <data dir>
set -u
bin=$1
work=$2
params=$3/robots/paper.json
lib_dir=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
expect_timeout=60
source "$lib_dir/cli_lib.sh"

experiment() {  # experiment FILE NAME-JSON-STRING [extra members]
  printf '{"name": %s, "reference": {"duration": 0.3}, "metrics": {"steady_after": 0.1}%s}\n' "$2" "${3:-}" > "$1"
}

# ---- a name in a file never runs a command nor leaves the output folder -------------------------
experiment inject.json '"x\n\ny\nsystem(\"touch INJECTED\")\n"'
expect 2 'inject.json: name: must be 1-100 characters.*\\x0a' -- "$bin" compare -e inject.json -o cmp-inject
[ ! -e INJECTED ] && [ ! -e cmp-inject/figures/INJECTED ] || fail "a name ran a command"
# an output folder with quotes and a newline in its name: the scripts never contain the path
hostile_dir=$'out \' "\nsystem("touch INJECTED2")'
experiment ok.json '"ok"'
"$bin" compare -e ok.json -o "$hostile_dir" > /dev/null 2> err.txt || fail "compare into a strange folder: $(cat err.txt)"
[ -s "$hostile_dir/figures/ok_path.png" ] || grep -q "gnuplot not found" err.txt || fail "no figures in a strange folder"
[ -z "$(find . -name 'INJECTED*')" ] || fail "a folder name ran a command"

for name in '"../../evil"' '"/tmp/smctune-pwned"' '""' '".hidden"' '"a/b"'; do
  experiment bad-name.json "$name"
  expect 2 'bad-name.json: name: must be' -- "$bin" simulate -e bad-name.json -o sim-names
done
[ ! -e ../evil_smc-ierl.json ] && [ ! -e /tmp/smctune-pwned_smc-ierl.json ] || fail "wrote outside -o"
[ -z "$(ls -A sim-names 2>/dev/null)" ] || fail "files left in sim-names: $(ls -A sim-names)"
printf '{"name": "../../evil", "pipeline": [{"algorithm": "gn_esch"}], "cost": {"scenarios": [{"experiment": "circle-uniform"}]}}' > evil-job.json
expect 2 'evil-job.json: name: must be' -- "$bin" optimise evil-job.json -o opt-evil
printf '{"name": "j", "out_dir": "/tmp/x", "pipeline": [{"algorithm": "gn_esch"}], "cost": {"scenarios": [{"experiment": "circle-uniform"}]}}' > abs-job.json
expect 2 'abs-job.json: out_dir: must be a relative folder' -- "$bin" optimise abs-job.json

# ---- folders and FIFOs where a file belongs ----------------------------------------------------
mkdir -p a-folder.json
expect 2 'a-folder.json: is a folder' -- "$bin" model --params ./a-folder.json
expect 2 'a-folder.json: is a folder' -- "$bin" simulate -e ./a-folder.json -o sim-dir
expect 2 'a-folder.json: is a folder' -- "$bin" optimise ./a-folder.json
mkfifo fifo.json
expect 2 'fifo.json: is not a regular file' -- "$bin" optimise ./fifo.json
expect 2 'fifo.json: is not a regular file' -- "$bin" simulate -e ./fifo.json -o sim-dir

# ---- numbers that overflow, bounds, budgets, tolerances -----------------------------------------
job() {  # job FILE WEIGHTS-JSON [STAGE-MEMBERS]
  printf '{"name": "j", "pipeline": [{"algorithm": "gn_esch"%s}], "cost": {"scenarios": [{"experiment": "circle-uniform", "duration": 0.2, "steady_after": 0.1}], "weights": %s}}\n' "${3:-}" "$2" > "$1"
}
job w.json '{"tracking": 1e308}'
expect 2 'w.json: cost.weights.tracking: must be in \[0, 1000000\] \(got 1e\+308\)' -- "$bin" optimise w.json -o opt-w
job s.json '{"tracking_scale": 1e-300}'
expect 2 's.json: cost.weights.tracking_scale: must be in' -- "$bin" optimise s.json -o opt-w
job e.json '{}' ', "max_evaluations": 1000000000000'
expect 2 'e.json: pipeline\[0\].max_evaluations: must be in \[1, 100000000\]' -- "$bin" optimise e.json -o opt-w
expect 2 'max-evaluations' -- "$bin" optimise e.json --max-evaluations 1000000000
printf '{"name": "ovf", "reference": {"duration": 1e309}}' > ovf.json
expect 2 'ovf.json:1:[0-9]+: reference.duration: invalid JSON: number out of the range of a double' -- "$bin" simulate -e ovf.json -o sim-ovf
printf '{"name": "long", "reference": {"duration": 1e9}}' > long.json
expect 2 'long.json: reference.duration: must be in \(0, 3600\] \(got 1000000000\)' -- "$bin" simulate -e long.json -o sim-ovf
printf '{"name": "j", "pipeline": [{"algorithm": "gn_esch"}], "cost": {"scenarios": [{"experiment": "circle-uniform", "duration": 1e9}]}}' > dur.json
expect 2 'dur.json: cost.scenarios\[0\].duration: must be in' -- "$bin" optimise dur.json -o opt-w
printf '{"name": "j", "pipeline": [{"algorithm": "gn_esch"}], "cost": {"scenarios": [{"experiment": "circle-uniform", "duration": 1}]}}' > steady.json
expect 2 'steady.json: scenario 0 .*steady_after.*must be below the run.s duration' -- "$bin" optimise steady.json -o opt-w
printf '{"name": "j", "space": {"bounds": {"K1": {"lower": 30, "upper": 10}}}, "pipeline": [{"algorithm": "gn_esch"}], "cost": {"scenarios": [{"experiment": "circle-uniform"}]}}' > b.json
expect 2 'b.json: space.bounds.K1.lower: must be below upper \(10\) \(got 30\)' -- "$bin" optimise b.json -o opt-w
printf '{"name": "j", "space": {"per_joint": ["Delta"]}, "pipeline": [{"algorithm": "gn_esch"}], "cost": {"scenarios": [{"experiment": "circle-uniform"}]}}' > pj.json
expect 2 'pj.json: space.per_joint\[0\]: is one number for all joints and cannot be tuned per joint \(got "Delta"\)' -- "$bin" optimise pj.json -o opt-w
printf '{"name": "j", "space": {"tune": ["K1", "K1"]}, "pipeline": [{"algorithm": "gn_esch"}], "cost": {"scenarios": [{"experiment": "circle-uniform"}]}}' > tw.json
expect 2 'tw.json: space.tune\[1\]: is listed twice' -- "$bin" optimise tw.json -o opt-w
printf '{"name": "j", "start": "nosuch.json", "pipeline": [{"algorithm": "gn_esch"}], "cost": {"scenarios": [{"experiment": "circle-uniform"}]}}' > st.json
expect 2 'st.json: start: cannot use this gains file: nosuch.json: cannot open file.*\(got "nosuch.json"\)' -- "$bin" optimise st.json -o opt-w
printf '{"name": "j", "pipeline": [{"algorithm": "gn_mlsl_lds"}], "cost": {"scenarios": [{"experiment": "circle-uniform"}]}}' > ml.json
expect 2 'ml.json: pipeline\[0\].local: is required' -- "$bin" optimise ml.json -o opt-w
[ -z "$(ls -A opt-w 2>/dev/null)" ] || fail "rejected jobs left files: $(ls -A opt-w)"
expect 2 'rel-tol' -- "$bin" verify w.json --rel-tol nan
expect 2 'rel-tol' -- "$bin" verify w.json --rel-tol -1
expect 2 '--dq\[0\]: must be in \[-1000, 1000\] \(got 1e200\)' -- "$bin" model --dq 1e200,0,0,0,0,0
expect 2 '--q: empty element' -- "$bin" model --q 1,,2,3,4,5,6
# a parameter set with an absurd gravity, and one with a key given twice
sed 's/"gravity": \[[^]]*\]/"gravity": [0, 0, -1e308]/' "$params" > grav.json
grep -q 1e308 grav.json || sed 's/^{/{"gravity": [0, 0, -1e308],/' "$params" > grav.json
expect 2 'grav.json: gravity\[2\]: must be in \[-1000, 1000\] \(got -1e\+308\)' -- "$bin" model --params ./grav.json
sed '0,/"mass": \([0-9.]*\)/s//"mass": \1, "mass": 4/' "$params" > dup.json
expect 2 'dup.json: links\[0\].mass: key given twice in one object \(first 3.7, then 4\)' -- "$bin" model --params ./dup.json
experiment big-error.json '"big-error"' ', "initial_error": 1e300'
expect 2 'big-error.json: initial_error\[0\]: must be in \[-3.14' -- "$bin" simulate -e big-error.json -o sim-ovf

# ---- lists with holes, doubled gains, colliding names -------------------------------------------
expect 2 '-e: empty element in the list "circle-uniform,,circle-uniform"' -- "$bin" compare -e circle-uniform,,circle-uniform --no-figures -o cmp-list
expect 2 '-e: empty element' -- "$bin" compare -e circle-uniform, --no-figures -o cmp-list
expect 2 'is already in the list' -- "$bin" compare -e circle-uniform,circle-uniform --no-figures -o cmp-list
mkdir -p copy && experiment one.json '"same"' && experiment copy/one.json '"same"'
expect 2 'the experiment "same" is already in the list' -- "$bin" compare -e one.json,copy/one.json --no-figures -o cmp-list
printf '{"controller": "ctc", "gains": {"Kp": 50}}' > g1.json
printf '{"controller": "ctc", "gains": {"Kp": 60}}' > g2.json
expect 2 '-g g2.json: a second gains file for ctc \(the first: g1.json\)' -- "$bin" compare -g g1.json -g g2.json --no-figures -o cmp-list
[ ! -e cmp-list/compare.json ] || fail "a rejected compare wrote output"

# ---- issue 18: a value nested 100,000 levels deep, in a field of every kind of input file, is a
#      one-line error at parse time (it used to overflow the stack while the message was formatted)
deep=$(printf '%.0s[' $(seq 100000); printf '%.0s]' $(seq 100000))
printf '{"name": "paper", "gravity": %s}' "$deep" > deep-robot.json
printf '{"controller": "ctc", "gains": {"Kp": %s}}' "$deep" > deep-gains.json
experiment deep-exp.json '"deep"' ", \"description\": $deep"
printf '{"name": "j", "threads": %s}' "$deep" > deep-job.json
printf '{"name": "s", "scenarios": %s}' "$deep" > deep-set.json
printf '{"name": "p", "objectives": %s}' "$deep" > deep-pareto.json
nested='arrays and objects nested more than 64 levels deep'
expect 2 "^smctune: error: ./deep-robot.json: gravity\\[0\\].*: $nested" -- "$bin" model --params ./deep-robot.json
expect 2 "^smctune: error: deep-gains.json: gains.Kp\\[0\\].*: $nested" -- "$bin" simulate -g deep-gains.json -e ok.json -o sim-deep
expect 2 "^smctune: error: deep-exp.json: description\\[0\\].*: $nested" -- "$bin" simulate -e deep-exp.json -o sim-deep
expect 2 "^smctune: error: deep-job.json: threads\\[0\\].*: $nested" -- "$bin" optimise deep-job.json -o opt-deep
expect 2 "^smctune: error: ./deep-set.json: scenarios\\[0\\].*: $nested" -- "$bin" robustness -g ctc --set ./deep-set.json -o rob-deep
expect 2 "^smctune: error: deep-pareto.json: objectives\\[0\\].*: $nested" -- "$bin" pareto deep-pareto.json -o par-deep
expect 2 "^smctune: error: deep-job.json: threads" -- "$bin" verify deep-job.json

# ---- issue 18: an empty flag value never means the default; at most 100 seeds ------------------
expect 2 '^smctune: error: --seeds: must not be empty \(got ""\)$' -- "$bin" optimise quick --seeds '' -o opt-w
expect 2 '^smctune: error: --q: must not be empty \(got ""\)$' -- "$bin" model --q ''
expect 2 '^smctune: error: --q' -- "$bin" model --q=
expect 2 '^smctune: error: --rel-tol: must not be empty' -- "$bin" verify w.json --rel-tol ''
expect 2 '^smctune: error: --out: must not be empty' -- "$bin" simulate -e ok.json -o ''
expect 2 '^smctune: error: --seeds: the range "1-101" has more than 100 seeds$' -- "$bin" optimise quick --seeds 1-101 -o opt-w
expect 2 '^smctune: error: --seeds: more than 100 seeds in "1-60,61-120"$' -- "$bin" optimise quick --seeds 1-60,61-120 -o opt-w
[ -z "$(ls -A opt-w 2>/dev/null)" ] || fail "a refused optimise wrote into opt-w: $(ls -A opt-w)"

# ---- outputs that cannot be written leave the folder as it was ----------------------------------
mkdir -p cmp-blocked/compare.json
expect 2 'compare.json: is a folder' -- "$bin" compare -e ok.json --no-figures -o cmp-blocked
[ "$(ls -A cmp-blocked)" = "compare.json" ] || fail "a failed compare left: $(ls -A cmp-blocked)"
mkdir -p opt-blocked/quick.tuned.json
expect 2 'quick.tuned.json: is a folder' -- "$bin" optimise quick -o opt-blocked -q
[ "$(ls -A opt-blocked)" = "quick.tuned.json" ] || fail "a refused optimise left: $(ls -A opt-blocked)"
# stale hidden temporaries of a dead process are removed by the next write of that file
mkdir -p sim-stale && touch sim-stale/.ok_smc-ierl.json.tmp-999999999
"$bin" simulate -e ok.json -o sim-stale > /dev/null 2>&1 || fail "simulate ok.json"
[ ! -e sim-stale/.ok_smc-ierl.json.tmp-999999999 ] || fail "stale temporary not removed"
[ -s sim-stale/ok_smc-ierl.json ] || fail "no simulate result"

# ---- one writer per output folder ---------------------------------------------------------------
"$bin" optimise quick -o opt-busy -q --max-evaluations 100000 > /dev/null 2> busy.err &
pid=$!
for _ in $(seq 1 2400); do [ -e opt-busy/quick.checkpoint.json ] && break; sleep 0.05; done  # up to 120 s: a loaded or sanitized machine starts slowly
expect 2 'opt-busy: another smctune process is writing into this folder' -- "$bin" optimise quick -o opt-busy -q
expect 2 'opt-busy: another smctune process' -- "$bin" simulate -e ok.json -o opt-busy
kill -TERM $pid; wait $pid
[ -s opt-busy/quick.checkpoint.json ] || fail "the first writer lost its checkpoint"
"$bin" optimise quick -o opt-busy -q --max-evaluations 100000 --resume > /dev/null 2>&1 &
# a background job of a script ignores SIGINT until smctune installs its handler: on a busy machine
# a single SIGINT after 0.3 s can come first and be lost, so repeat it until the job has stopped
pid=$!; sleep 0.3
for _ in $(seq 1 300); do
  case "$(ps -o stat= -p $pid 2>/dev/null)" in ''|Z*) break ;; esac  # gone, or exited (zombie)
  kill -INT $pid 2>/dev/null || break; sleep 0.1
done
wait $pid
[ $? -eq 130 ] || fail "the first writer could not resume its own job"

# ---- status words, version ---------------------------------------------------------------------
sed 's/"name": "circle-disturbed"/"name": "disturbed-short"/; s/"duration": 10\(\.0\)\{0,1\}/"duration": 1.0/' "$(dirname "$params")/../experiments/circle-disturbed.json" > short.json
grep -q '"duration": 1.0' short.json || fail "could not shorten circle-disturbed"
sed -i 's/"chatter_cutoff_hz": 15.0/"chatter_cutoff_hz": 15.0, "steady_after": 0.5/' short.json
"$bin" compare -e short.json --no-figures -o cmp-status > status.out 2>/dev/null
grep -Eq 'disturbed-short +smc-ierl +failed' status.out || fail "no failed status in the table"
grep -q 'disturbed-short smc-ierl: failed: joint 6 speed .* rad/s above the 50 rad/s bound at t = ' status.out \
  || fail "no failure reason: $(cat status.out)"
grep -q '"reason": "joint 6 speed' cmp-status/compare.json || fail "no reason in compare.json"
[ "$("$bin" --version | tail -c 1 | od -An -c | tr -d ' ')" = '\n' ] || fail "--version has no trailing newline"

finish cli_hostile
