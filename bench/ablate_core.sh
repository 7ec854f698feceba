#!/usr/bin/env bash
# Ablations of the core's shortcuts and choices on the core benchmark's data
# (V=90): each row is the median over three seeds of accuracy and latencies.
set -euo pipefail
cd "$(dirname "$0")/.."
make -s build/bench/core_bench
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
row() {
    local name=$1; shift
    for seed in 51 52 53; do
        env "$@" build/bench/core_bench 90 "$tmp/views.tsv" "$tmp/$seed.json" "$seed"
    done
    python3 - "$name" "$tmp" <<'PY'
import json, statistics, sys
name, d = sys.argv[1], sys.argv[2]
runs = [json.load(open("%s/%d.json" % (d, s))) for s in (51, 52, 53)]
med = lambda k: statistics.median(r[k] for r in runs)
print("%-44s %8.4f %10.0f %10.0f %10.0f %10.0f" % (name, med("accuracy"), med("ask_p50_us"),
      med("ask_p99_us"), med("teach_p50_us"), med("teach_p99_us")))
PY
}
printf '%-44s %8s %10s %10s %10s %10s\n' "configuration (V=90, 51 categories)" accuracy ask_p50 ask_p99 teach_p50 teach_p99
row "defaults" HDP_BENCH_NONE=1
row "ask: exact (no pruning, gensim's stop only)" HDP_BENCH_ASK_PRUNE=0 HDP_BENCH_ASK_SCORE_TOL=0
row "ask: prune weight 1e-3" HDP_BENCH_ASK_PRUNE=1e-3
row "ask: view-level HDP bound instead of LDA" HDP_BENCH_SCORE=hdp_bound
row "teach: no replay" HDP_BENCH_REPLAY=0
row "teach: replay 6 views" HDP_BENCH_REPLAY=6
row "teach: exact E-step (all K topics)" HDP_BENCH_ESTEP_PRUNE=0
row "learning rate: tau0 1, kappa 0.6" HDP_BENCH_TAU0=1 HDP_BENCH_KAPPA=0.6
row "learning rate: tau0 256, kappa 1" HDP_BENCH_TAU0=256 HDP_BENCH_KAPPA=1
