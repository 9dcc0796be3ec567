#!/usr/bin/env bash
# The flight goal runs (issue 12, re-run for issue 21), end to end (about 30-60 min on a shared
# 2-core machine, most of it training): flights for training (seed 1) and testing (seed 2, other
# flights altogether), the windowed CNN, the trim CNN (issue 11's, averaged per piece), the
# reports at light and moderate turbulence with typical and conservative noise, the paired
# bootstraps, and the result file the flight README prints: results/flight_goals.json
# (python -m evaluation.flight_goals --json results/flight_goals.json --markdown prints its tables).
# Outputs under ${OUT:-runs/flight_goals}; RESULT=${RESULT:-results/flight_goals.json}.
# TEST_FLIGHTS (default 20) sets the test flights' number; TRIM_CNN=0 leaves the trim CNN out;
# CONDITIONS (default "light_typical moderate_typical light_conservative moderate_conservative").
# STRICT=1: exit 1 when a goal is missed (python -m evaluation.flight_goals --strict).
set -euo pipefail
OUT=${OUT:-runs/flight_goals}
RESULT=${RESULT:-results/flight_goals.json}
PY=${PY:-.venv/bin/python}
W=${WORKERS:-2}
N=${TEST_FLIGHTS:-20}
TRIM_CNN=${TRIM_CNN:-1}
EPOCHS=${EPOCHS:-30}
CONDITIONS=${CONDITIONS:-light_typical moderate_typical light_conservative moderate_conservative}
common="--workers $W --wind-random 8 1.5 --rotate-mission"
mkdir -p "$OUT"
$PY benchmarks/bench_flight.py --json "$OUT/speed.json" | tee "$OUT/speed.txt"
first=0
for t in none light moderate; do
  $PY scripts/simulate_flight.py --flights 20 --first-flight $first --seed 1 $common --turbulence $t \
      --out "$OUT/train" --overwrite
  first=$((first + 20))
done
for t in $(for c in $CONDITIONS; do echo "${c%_*}"; done | sort -u); do
  $PY scripts/simulate_flight.py --flights "$N" --seed 2 $common --turbulence "$t" --out "$OUT/test_$t" --overwrite
done
$PY scripts/train_flight_cnn.py --flights "$OUT/train" --out "$OUT/windowed" --epochs "$EPOCHS" --stride-s 1
models="--model $OUT/windowed/model.onnx"
methods="windowed_cnn wind_triangle"
if [ "$TRIM_CNN" = 1 ]; then
  # issue 12 item 3(a): the trim CNN of issue 11, trained the way a user would for these flights: trims
  # of what the autopilot flies (JSBSim full, crab, any track, the mission's airspeed 22-30 m/s and
  # altitude 150-240 m with a margin), the autopilot input set (heading frame), typical noise
  $PY scripts/build_dataset.py --samples 25000 --workers $W --lateral crab --track-mode uniform \
      --airspeed-range 20 32 --altitude-range 100 300 --out "$OUT/trims_crab_mission.parquet" --overwrite
  $PY scripts/train_cnn.py --data "$OUT/trims_crab_mission.parquet" --inputs autopilot --noise typical \
      --out "$OUT/trim_cnn"
  models="$models --model $OUT/trim_cnn/model.onnx"
  methods="trim_cnn $methods"
fi
printf '{"test_flights": %s, "test_seed": 2, "train_flights": 60, "train_seed": 1, "windowed_epochs": %s, "trim_cnn": %s, "command": "TEST_FLIGHTS=%s EPOCHS=%s TRIM_CNN=%s bash benchmarks/flight_goals.sh"}\n' \
    "$N" "$EPOCHS" "$([ "$TRIM_CNN" = 1 ] && echo true || echo false)" "$N" "$EPOCHS" "$TRIM_CNN" > "$OUT/run.json"
for c in $CONDITIONS; do
  t=${c%_*}; noise=${c#*_}
  R="$OUT/report_$c"
  $PY scripts/estimate_wind.py --log "$OUT/test_$t" $models --noise "$noise" --out "$R"
  for truth in total steady; do
    $PY benchmarks/segment_bootstrap.py "$R/segments.parquet" --methods $methods --truth $truth \
        --json "$R/bootstrap_$truth.json" | tee "$R/bootstrap_$truth.txt"
  done
  $PY benchmarks/segment_bootstrap.py "$R/segments.parquet" --methods windowed_cnn wind_triangle --pool-flight \
      --json "$R/bootstrap_steady_pool.json" | tee "$R/bootstrap_steady_pool.txt"
done
mkdir -p "$(dirname "$RESULT")"
strict=""
[ "${STRICT:-0}" = 1 ] && strict="--strict"
$PY -m evaluation.flight_goals "$OUT" --out "$RESULT" $strict
