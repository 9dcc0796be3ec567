#!/usr/bin/env bash
# The issue-11 goal runs: datasets (headings uniform, sideslip and crab, JSBSim full and the
# in-house model), CNNs of the autopilot and paper input sets with and without noise, one
# wf-evaluate-estimators report per model, and the goal table (evaluation/goals.py), written
# to results/estimation_goals.json (committed; README's figures are checked against it).
#   bash benchmarks/estimation_goals.sh [BACKENDS...]     (default: inhouse jsbsim)
# Smaller runs through the environment (the JSON records what ran):
#   SAMPLES (25000), EPOCHS (train_cnn's default, 100), LATERALS ("sideslip crab"),
#   SPECS (";"-separated "inputs trained-noise eval-noise", default all five below),
#   OUT (where data/, runs/, reports/ go: default the repository, git-ignored),
#   RESULT (results/estimation_goals.json).
# Sequential, one thread each. Exits 1 when a goal is missed (evaluation.goals --strict),
# after writing the table.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
BACKENDS=${*:-inhouse jsbsim}
SAMPLES=${SAMPLES:-25000}
LATERALS=${LATERALS:-sideslip crab}
SPECS=${SPECS:-autopilot none typical;autopilot typical typical;autopilot conservative conservative;paper none typical;paper typical typical}
OUT=${OUT:-.}
RESULT=${RESULT:-results/estimation_goals.json}
EPOCHS_ARG=()
[ -n "${EPOCHS:-}" ] && EPOCHS_ARG=(--epochs "$EPOCHS")
mkdir -p "$OUT/data" "$OUT/runs/goals" "$OUT/reports/goals"
reports=()
for be in $BACKENDS; do
  for lat in $LATERALS; do
    d=$OUT/data/${be}_uniform_${lat}_n${SAMPLES}.parquet
    [ -f "$d" ] || $PY scripts/build_dataset.py --backend "$be" --track-mode uniform --lateral "$lat" \
        --samples "$SAMPLES" --workers 2 --out "$d" --no-progress
    IFS=';' read -ra specs <<< "$SPECS"
    for spec in "${specs[@]}"; do
      set -- $spec; inputs=$1; trained=$2; evalnoise=$3
      name=${be}_${lat}_${inputs}_${trained}
      run=$OUT/runs/goals/$name
      [ -f "$run/model.onnx" ] || $PY scripts/train_cnn.py --data "$d" --out "$run" --inputs "$inputs" \
          --noise "$trained" --no-progress --no-figures "${EPOCHS_ARG[@]}"
      $PY scripts/evaluate_estimators.py --data "$d" --model "$run/model.onnx" --noise "$evalnoise" \
          --noise-scale 0 0.5 1 2 --out "$OUT/reports/goals/$name" > /dev/null
      reports+=("$OUT/reports/goals/$name/report.json")
    done
  done
done
$PY -m evaluation.goals "${reports[@]}" --md "$OUT/reports/goals/goals.md" --json "$RESULT" --strict \
    --run "bash benchmarks/estimation_goals.sh $BACKENDS; SAMPLES=$SAMPLES EPOCHS=${EPOCHS:-100} LATERALS='$LATERALS' SPECS='$SPECS'"
