#!/bin/bash
# Issue 15 measurement: one collection with background retraining vs. 2 workers + 1 trainer (PostgreSQL).
cd /work/runs/i15
P=./pickahead
DB=postgresql://postgres@127.0.0.1:42692/measure_distributed
start=$(date +%s)
$P collect --db single.db --actions 2000 --retrain-every 500 --seed 1000 --json > single.out 2> single.err
echo "single $(($(date +%s)-start)) s" >> times.txt
start=$(date +%s)
OMP_NUM_THREADS=1 $P collect --db $DB --actions 2000 --seed 1000 --worker 0 --json > w0.out 2> w0.err &
OMP_NUM_THREADS=1 $P collect --db $DB --actions 2000 --seed 1000 --worker 1 --json > w1.out 2> w1.err &
sleep 2
OMP_NUM_THREADS=1 $P train manipulation --db $DB --follow --retrain-every 500 --epochs 8 --json > trainer.out 2> trainer.err &
wait
echo "distributed $(($(date +%s)-start)) s" >> times.txt
