#!/usr/bin/env bash
# Issue 19's goals for the classical estimators: Maraal `loiter` flights of 10 minutes, light
# turbulence, steady winds up to 8 m/s horizontal and 1.5 m/s vertical, `field` sensors.
# Tuning flights (seed 1, flights 0..TUNE-1, noise seed 1) pick the best method per goal; test
# flights (seed 2, flights 1000.., noise seed 2: other winds, turbulence and sensor draws
# altogether, never seen in tuning) score it (evaluation/loiter_goals.py).
#   bash benchmarks/loiter_goals.sh            # TUNE=10 TEST=120 WORKERS=2 by default (~30 min on
#                                              the shared 2-core machine; ~1.3 GB of logs)
# Writes ${OUT:-runs/loiter_goals} (git-ignored) and results/loiter_goals.json.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-runs/loiter_goals}
PY=${PY:-.venv/bin/python}
W=${WORKERS:-2}
TUNE=${TUNE:-10}
TEST=${TEST:-120}
STRICT=${STRICT:-}
mkdir -p "$OUT"
: > "$OUT/commands.txt"
run() { echo "$*" >> "$OUT/commands.txt"; "$@"; }
common=(--mission loiter --duration 600 --turbulence light --wind-random 8 1.5 --workers "$W" --no-progress)
run $PY scripts/simulate_flight.py "${common[@]}" --seed 1 --flights "$TUNE" --out "$OUT/tune" --overwrite
run $PY scripts/simulate_flight.py "${common[@]}" --seed 2 --first-flight 1000 --flights "$TEST" \
    --out "$OUT/test" --overwrite
run $PY scripts/estimate_wind.py --log "$OUT/tune" --noise field --noise-seed 1 --out "$OUT/report_tune"
run $PY scripts/estimate_wind.py --log "$OUT/test" --noise field --noise-seed 2 --out "$OUT/report_test"
echo "$PY -m evaluation.loiter_goals --tune $OUT/report_tune/segments.parquet --test $OUT/report_test/segments.parquet --commands $OUT/commands.txt --out results/loiter_goals.json $STRICT" >> "$OUT/commands.txt"
$PY -m evaluation.loiter_goals --tune "$OUT/report_tune/segments.parquet" \
    --test "$OUT/report_test/segments.parquet" --commands "$OUT/commands.txt" \
    --out results/loiter_goals.json $STRICT
