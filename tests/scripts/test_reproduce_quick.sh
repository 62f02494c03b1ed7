#!/usr/bin/env bash
# `make reproduce QUICK=1` end to end at toy sizes: every stage, every experiment's result.json, the
# report, and resuming (a finished stage is skipped; a stage whose marker is gone runs again).
#   tests/scripts/test_reproduce_quick.sh PICKAHEAD_BINARY OUT_DIR
set -euo pipefail
binary=$1 out=$2
root="$(cd "$(dirname "$0")/../.." && pwd)"
rm -rf "$out"
run() { QUICK=1 OUT="$out" PICKAHEAD="$binary" "$root/scripts/reproduce" > "$out.log" 2>&1 || { tail -n 30 "$out.log"; exit 1; }; }
fail() { echo "FAIL: $*" >&2; exit 1; }

run
# Every experiment the registry gives a reproduce stage, with the fields the registry says it has.
stages=$("$binary" experiment list --reproduce | cut -f1)
[ "$(echo "$stages" | wc -l)" -ge 8 ] || fail "the registry gives fewer than 8 experiment stages: $stages"
for experiment in $(echo "$stages" | sed 's/^exp-//') reproduce; do
  [ -s "$out/results/$experiment/result.json" ] || fail "no result.json for $experiment"
  grep -q "\"experiment\": *\"$experiment\"" "$out/results/$experiment/result.json" || fail "$experiment: wrong experiment name"
  fields=$("$binary" experiment list --fields | awk -F'\t' -v name="$experiment" '$1 == name {print $2}')
  for field in $fields; do
    grep -q "^ *\"$field\":" "$out/results/$experiment/result.json" || fail "$experiment: result.json has no $field"
  done
done
for model in manipulation.pt manipulation-multiple.pt transition-bicycle.pt transition-pix2pix.pt transition-vae.pt prediction.json; do
  [ -s "$out/models/$model" ] || fail "no model $model"
done
page="$out/report/index.html"
for title in "Table I (simulation)" "Grasp rate over the prediction step" "held-out pairs" "three cubes in a row" \
             "Calibration of the estimated reward" "Objects never seen" "Speed" "Learning by itself" "Reproducibility"; do
  grep -q "$title" "$page" || fail "the report has no '$title'"
done
grep -q '"stage":"exp-box-and-blocks"' "$out/results/reproduce/result.json" || fail "no stage times"

# Resume: everything is done, so nothing runs; without its marker one stage runs again, alone.
rm "$out/stages/exp-planning.done"
run
grep -q "== collect-m: done before" "$out.log" || fail "collect-m ran again"
grep -q "== exp-planning (" "$out.log" || fail "exp-planning did not run again"
[ "$(grep -c '^== .*): ' "$out.log")" = 1 ] || fail "more than one stage ran again: $(grep '^== ' "$out.log" | grep -v 'done before')"
echo "reproduce QUICK=1: all stages, experiments and the report; resume runs only the missing stage"
