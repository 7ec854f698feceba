#!/usr/bin/env bash
# The core benchmark: ours at V=90 and V=2000, the gensim peer on the same
# V=90 views in the same run, then the report (bench/out/core.json) and the
# budget check. One core each (CPU 0).
set -euo pipefail
cd "$(dirname "$0")/.."
python=$(tools/pyenv)
out=build/bench
mkdir -p "$out" bench/out
for v in 90 2000; do
    build/bench/core_bench "$v" "$out/views_$v.tsv" "$out/ours_$v.json"
done
# ask_agree_exhaustive: every view of one offline run (1 permutation, both
# splits) on the default views and on the metric-size ones (built when absent).
[ -f data/views/bow-90.tsv ] || make --no-print-directory dataset
[ -f data/views-metric/bow-90.tsv ] || make --no-print-directory dataset DATASET_DIR=data/views-metric \
    DATASET_ARGS="--size metric --views 12 --seed 1 --jobs 2"
for d in views views-metric; do
    build/hdp-eval-offline --input "data/$d/bow-90.tsv" --methods local_hdp --permutations 1 --jobs 2 \
        --json "$out/offline_${d#views-}.json" >/dev/null
done
echo "core_bench: gensim peer on the V=90 views (about a minute)..."
OPENBLAS_NUM_THREADS=1 taskset -c 0 "$python" bench/peer_gensim.py "$out/views_90.tsv" "$out/peer_90.json"
exec "$python" bench/report_core.py "$out" bench/out/core.json
