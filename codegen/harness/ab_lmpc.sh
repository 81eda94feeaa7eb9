#!/bin/sh
# A/B timing of generated directories (e.g. copies of one directory with wqp.c/h before and after a
# change): builds codegen/harness/bench_lmpc.c in each DIR (the binary goes into DIR: pass copies),
# then runs them alternately for ROUNDS rounds on one core; prints each DIR's median/p99 [ns] per
# round. TICKS: a ticks file as walkopt/analysis/bench/c_mpc.py writes it (_write_inputs).
# usage: ab_lmpc.sh TICKS ROUNDS "CFLAGS" DIR1 DIR2 ...
set -e
ticks=$1; rounds=$2; flags=$3; shift 3
harness=$(cd "$(dirname "$0")" && pwd)
for d in "$@"; do
    cc $flags -I"$d" -I"$harness" "$harness/bench_lmpc.c" "$d/walkopt_lmpc.c" "$d/walkopt_qp_data.c" \
        "$d/wqp.c" -o "$d/bench_lmpc" -lm
done
out=$(mktemp)
r=0
while [ $r -lt "$rounds" ]; do
    for d in "$@"; do echo "$d $(taskset -c 1 "$d/bench_lmpc" "$ticks" 20 "$out")"; done
    r=$((r + 1))
done | awk '{runs[$1] = runs[$1] " " $3 "/" $5} END {for (d in runs) print d ":" runs[d]}'
rm -f "$out"
