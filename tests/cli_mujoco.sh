#!/usr/bin/env bash
# The MuJoCo engine at the command line (issue #12): `model --mjcf` writes a file that MuJoCo's own
# tools compile (mujoco-compile from libmujoco-samples), a short simulate on the MuJoCo plant, and
# bad input (unknown engine or integrator, a timestep that does not divide the period, a model
# MuJoCo rejects) gives exit code 2 and one line naming the file, the field and the value.
# Usage: cli_mujoco.sh <smctune binary> <work dir> <data dir>
set -u
bin=$1
work=$2
data=$3
lib_dir=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
expect_timeout=120
source "$lib_dir/cli_lib.sh"

# the MJCF of two shipped DH sets and of the shipped URDF arms, compiled by MuJoCo's own
# command-line compiler
for set in paper ur-official panda iiwa14 gen3; do
  expect 0 "wrote $set.xml" -- "$bin" model --params $set --mjcf $set.xml --mjcf-integrator implicit
  grep -q '<site name="tool"' $set.xml || fail "$set.xml has no tool site"
  grep -q 'integrator="implicit"' $set.xml || fail "$set.xml: integrator not written"
  if command -v mujoco-compile > /dev/null; then
    mujoco-compile $set.xml $set.mjb > compile.txt 2>&1 || fail "mujoco-compile rejects $set.xml: $(cat compile.txt)"
    [ -s $set.mjb ] || fail "mujoco-compile wrote no $set.mjb"
  else
    fail "mujoco-compile is missing (.ci/setup installs libmujoco-samples)"
  fi
done
expect 2 "--mjcf-integrator: .*implicitfast" -- "$bin" model --mjcf x.xml --mjcf-integrator implicitfast
expect 2 "--mjcf-timestep: must be in \(0, 1\] \(got 0\)" -- "$bin" model --mjcf x.xml --mjcf-timestep 0
[ -e x.xml ] && fail "a rejected --mjcf wrote x.xml"

# a parameter set that we accept and MuJoCo rejects (a link lighter than MuJoCo's mjMINVAL)
sed 's/"mass": 0.1879/"mass": 1e-20/; s/8.06248e-05, 0, 0/1e-20, 0, 0/; s/0, 8.06248e-05, 0/0, 1e-20, 0/; s/0, 0, 0.000132117/0, 0, 1e-20/' \
  "$data/robots/paper.json" > tiny.json
grep -q '1e-20' tiny.json || fail "tiny.json was not made"
expect 2 "tiny.json: parameter set: MuJoCo rejected the model: .*\(got parameter set \"paper\"\)" -- \
  "$bin" model --params tiny.json --mjcf tiny.xml
[ -e tiny.xml ] && fail "a model MuJoCo rejects was written"

# experiments on the MuJoCo plant
exp() {  # exp FILE PLANT-JSON
  printf '{"name": "mj", "reference": {"duration": 0.2}, "metrics": {"steady_after": 0.1}, "plant": %s}\n' "$2" > "$1"
}
exp ok.json '{"engine": "mujoco", "integrator": "euler", "timestep": 0.0005}'
expect 0 "" -- "$bin" simulate -e ok.json -c ctc -o out
grep -q '"engine": "mujoco"' out/mj_ctc.json || fail "simulate's JSON does not record the engine"
grep -q '"integrator": "euler"' out/mj_ctc.json || fail "simulate's JSON does not record the integrator"
exp engine.json '{"engine": "ode"}'
expect 2 "engine.json: plant.engine: unknown plant engine \(valid: smctune, mujoco\) \(got \"ode\"\)" -- \
  "$bin" simulate -e engine.json -c ctc -o out
exp integ.json '{"engine": "mujoco", "integrator": "implicitfast"}'
expect 2 "integ.json: plant.integrator: is not in MuJoCo 2.2.2 \(valid: euler, rk4, implicit\) \(got \"implicitfast\"\)" -- \
  "$bin" simulate -e integ.json -c ctc -o out
exp step.json '{"engine": "mujoco", "timestep": 0.0007}'
expect 2 "step.json: plant.timestep: must divide the control period \(0.001 s\) to 1e-9 relative \(got 0.0007\)" -- \
  "$bin" simulate -e step.json -c ctc -o out
exp tiny-exp.json '{"engine": "mujoco", "params": "tiny.json"}'
expect 2 "tiny-exp.json: plant: MuJoCo rejected the model" -- "$bin" simulate -e tiny-exp.json -c ctc -o out

# a job scenario's plant override on MuJoCo, with a bad timestep
cat > job.json <<'EOF'
{"name": "mjjob", "controller": "ctc", "space": {"tune": ["Kp"]},
 "cost": {"scenarios": [{"experiment": "circle-uniform", "duration": 0.2, "steady_after": 0.1,
                         "plant": {"engine": "mujoco", "timestep": 0.00035}}]},
 "pipeline": [{"algorithm": "ln_sbplx", "max_evaluations": 2}]}
EOF
expect 2 "job.json: scenario 0 .*: plant.timestep: must divide the control period" -- \
  "$bin" optimise job.json -q -o jobout

# tune on ours, hold out on MuJoCo, and verify the result (which reruns the MuJoCo scenarios)
cat > mixed.json <<'EOF'
{"name": "mixed", "controller": "ctc", "space": {"tune": ["Kp"]},
 "cost": {"scenarios": [{"experiment": "circle-uniform", "duration": 0.2, "steady_after": 0.1}],
          "held_out": [{"experiment": "circle-uniform-mujoco", "duration": 0.2, "steady_after": 0.1},
                       {"experiment": "circle-disturbed", "duration": 0.2, "steady_after": 0.1,
                        "plant": {"engine": "mujoco", "integrator": "implicit", "armature": 0.1,
                                  "friction": {"viscous": 0.5, "coulomb": 0.2}}}]},
 "pipeline": [{"algorithm": "ln_sbplx", "max_evaluations": 3}]}
EOF
expect 0 "" -- "$bin" optimise mixed.json -q -t 2 -o mixed
grep -q '"engine": "mujoco"' mixed/mixed.tuned.json || fail "the result does not record the held-out engine"
expect 0 "" -- "$bin" verify mixed/mixed.tuned.json
grep -q "reproduces" out.txt || fail "verify of a mixed-engine result: $(cat out.txt)"
sed 's/"integrator": "implicit"/"integrator": "euler"/' mixed/mixed.tuned.json > tampered.json
expect 1 "" -- "$bin" verify tampered.json

finish cli_mujoco
