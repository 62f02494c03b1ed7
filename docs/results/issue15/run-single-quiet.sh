#!/bin/bash
# The single-machine collection again, with nothing else running (the first one shared the cores with a test run).
cd /work/runs/i15
start=$(date +%s)
./pickahead collect --db single-quiet.db --actions 2000 --retrain-every 500 --seed 1000 --json > single-quiet.out 2> single-quiet.err
echo "single-quiet $(($(date +%s)-start)) s" >> times.txt
