#!/usr/bin/env bash
# The issue-13 goal runs (airframe randomisation): in-house training data, randomised
# (aircraft/maraal/randomise.toml) and nominal, 25,000 trims each (seed 0); test data of other
# seeds: held-out randomised in-house draws (5,000, seed 1), JSBSim full nominal (3,000, seed
# 2) and the neighbour airframe on JSBSim full (aircraft/maraal/neighbour.toml: +15 % mass,
# CG 2 cm aft; 3,000, seed 3); then wf-robustness (both input sets, 100 epochs).
#   bash benchmarks/robustness_goals.sh
# Writes data/robustness/ and reports/robustness/ (git-ignored). Builds on one worker each.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
D=data/robustness
mkdir -p "$D"
build() { out=$1; shift; [ -f "$D/$out" ] || $PY scripts/build_dataset.py --workers 1 --no-progress --out "$D/$out" "$@"; }
build inhouse_rand_s0.parquet      --backend inhouse --samples 25000 --seed 0 --randomise aircraft/maraal/randomise.toml
build inhouse_nominal_s0.parquet   --backend inhouse --samples 25000 --seed 0
build inhouse_rand_s1_test.parquet --backend inhouse --samples 5000 --seed 1 --randomise aircraft/maraal/randomise.toml
build jsbsim_full_nominal_s2.parquet   --backend jsbsim --fidelity full --samples 3000 --seed 2
build jsbsim_full_neighbour_s3.parquet --backend jsbsim --fidelity full --samples 3000 --seed 3 \
    --randomise aircraft/maraal/neighbour.toml
$PY scripts/robustness.py --train-randomised "$D/inhouse_rand_s0.parquet" --train-nominal "$D/inhouse_nominal_s0.parquet" \
    --jsbsim-full "$D/jsbsim_full_nominal_s2.parquet" --held-out "$D/inhouse_rand_s1_test.parquet" \
    --neighbour "$D/jsbsim_full_neighbour_s3.parquet" --inputs paper autopilot --epochs 100 --out reports/robustness
