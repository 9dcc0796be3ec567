#!/usr/bin/env bash
# The issue-13 goal runs (airframe randomisation): in-house training data, randomised
# (aircraft/maraal/randomise.toml) and nominal, 25,000 trims each (seed 0); test data of other
# seeds: held-out randomised in-house draws (5,000, seed 1), JSBSim full nominal (3,000, seed
# 2) and the neighbour airframe on JSBSim full (aircraft/maraal/neighbour.toml: +15 % mass,
# CG 2 cm aft; 3,000, seed 3) and the out-of-support airframe on JSBSim full
# (aircraft/maraal/out_of_support.toml, from randomise.toml by wind_factory/randomise/support.py;
# 3,000, seed 4); then wf-robustness (both input sets, 100 epochs), which writes the small
# result file results/robustness.json (committed; README's figures are checked against it).
#   bash benchmarks/robustness_goals.sh
# Smaller runs through the environment (the JSON records the command): TRAIN (25000), TEST
# (3000; the held-out randomised set gets 5000 x TEST / 3000), EPOCHS (100), D (data/robustness),
# OUT (reports/robustness), RESULT (results/robustness.json).
# Writes $D and $OUT (git-ignored). Builds on one worker each. Exits 1 when a goal is missed
# (--strict), after writing the report and the result file.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
TRAIN=${TRAIN:-25000}
TEST=${TEST:-3000}
HELD=$(( 5000 * TEST / 3000 ))
EPOCHS=${EPOCHS:-100}
D=${D:-data/robustness}
OUT=${OUT:-reports/robustness}
RESULT=${RESULT:-results/robustness.json}
mkdir -p "$D"
build() { out=$1; shift; [ -f "$D/$out" ] || $PY scripts/build_dataset.py --workers 1 --no-progress --out "$D/$out" "$@"; }
build inhouse_rand_s0_n$TRAIN.parquet --backend inhouse --samples "$TRAIN" --seed 0 --randomise aircraft/maraal/randomise.toml
build inhouse_nominal_s0_n$TRAIN.parquet --backend inhouse --samples "$TRAIN" --seed 0
build inhouse_rand_s1_test_n$HELD.parquet --backend inhouse --samples "$HELD" --seed 1 \
    --randomise aircraft/maraal/randomise.toml
build jsbsim_full_nominal_s2_n$TEST.parquet --backend jsbsim --fidelity full --samples "$TEST" --seed 2
build jsbsim_full_neighbour_s3_n$TEST.parquet --backend jsbsim --fidelity full --samples "$TEST" --seed 3 \
    --randomise aircraft/maraal/neighbour.toml
build jsbsim_full_out_of_support_s4_n$TEST.parquet --backend jsbsim --fidelity full --samples "$TEST" --seed 4 \
    --randomise aircraft/maraal/out_of_support.toml
$PY scripts/robustness.py --train-randomised "$D/inhouse_rand_s0_n$TRAIN.parquet" \
    --train-nominal "$D/inhouse_nominal_s0_n$TRAIN.parquet" --jsbsim-full "$D/jsbsim_full_nominal_s2_n$TEST.parquet" \
    --held-out "$D/inhouse_rand_s1_test_n$HELD.parquet" --neighbour "$D/jsbsim_full_neighbour_s3_n$TEST.parquet" \
    --out-of-support "$D/jsbsim_full_out_of_support_s4_n$TEST.parquet" --inputs paper autopilot \
    --epochs "$EPOCHS" --out "$OUT" --results "$RESULT" --strict
