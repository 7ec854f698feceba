#!/usr/bin/env bash
# `make results`: every evaluation of docs/results.md on the default dataset
# (data/views, rendered by `make dataset`), then docs/results.md itself.
# Sizes (environment): RESULTS_PERMUTATIONS (offline table, default 10: the
# paper's 10 x 10, about 40 min on 2 quiet cores), RESULTS_ABLATION_PERMUTATIONS
# (the feature sweep, default 3; the learner study is `make study`),
# RESULTS_EXPERIMENTS (open-ended, default 10), RESULTS_JOBS (default 2),
# the lab's gensim peer (method gensim_local_hdp, in the method table and the
# open-ended runs): RESULTS_PEER_PERMUTATIONS (default 1), RESULTS_PEER_FOLDS
# (folds tested per permutation, default 10: all), RESULTS_PEER_EXPERIMENTS
# (default 3); RESULTS_PEER=0 leaves it out. It is slow: docs/evaluation.md.
# RESULTS_SWEEP (the sweep's options, or off).
# RESULTS_RESUME=1 keeps the steps already done in build/eval/results.
set -euo pipefail
cd "$(dirname "$0")/../.."
B=${BUILD:-build}
OUT=$B/eval/results
IN=${RESULTS_INPUT:-data/views/manifest.tsv}
PERMS=${RESULTS_PERMUTATIONS:-10}
APERMS=${RESULTS_ABLATION_PERMUTATIONS:-3}
EXPS=${RESULTS_EXPERIMENTS:-10}
JOBS=${RESULTS_JOBS:-2}
PEER_METHODS=()
if [ "${RESULTS_PEER:-1}" = 1 ]; then
    PEER_METHODS=(--methods all,gensim_local_hdp)
fi
PEER_OFFLINE=(--peer-permutations "${RESULTS_PEER_PERMUTATIONS:-1}" --peer-folds "${RESULTS_PEER_FOLDS:-10}")
PEER_OPEN=(--peer-experiments "${RESULTS_PEER_EXPERIMENTS:-3}")
[ "${RESULTS_RESUME:-0}" = 1 ] || rm -rf "$OUT"
mkdir -p "$OUT" bench/out docs/results
PY=$(tools/pyenv)
start=$(date +%s)

# step NAME COMMAND...: runs it once, its output in $OUT/NAME.out, the command in $OUT/NAME.cmd.
step() {
    local name=$1
    shift
    echo "$*" >"$OUT/$name.cmd"
    if [ -f "$OUT/$name.done" ]; then
        echo "results: $name (kept)"
        return
    fi
    echo "results: $name: $*"
    local t0
    t0=$(date +%s)
    "$@" >"$OUT/$name.out"
    echo $(($(date +%s) - t0)) >"$OUT/$name.done"
}

COMMON=(--input "$IN" --jobs "$JOBS" --work "$B/eval/work")
# The open-ended runs of every method (the paper's Table 3 and figures).
step open_ended "$B/hdp-eval-open-ended" "${COMMON[@]}" "${PEER_METHODS[@]}" "${PEER_OPEN[@]}" \
    --experiments "$EXPS" --out "$OUT" --json bench/out/openended.json
"$PY" tools/eval/plot_open_ended.py "$OUT" >/dev/null
cp "$OUT"/*.png docs/results/

# Ablations of Local-HDP, one change each from the defaults: open-ended (all
# experiments) and, for the first few, offline (folds by view).
# The paper's Local-HDP (its score alone) beside the shipped one, same data, folds and orders.
mkdir -p "$OUT/variant_paper"
step variant_paper_open "$B/hdp-eval-open-ended" "${COMMON[@]}" --methods local_hdp --score lda \
    --experiments "$EXPS" --out "$OUT/variant_paper" --json "$OUT/variant_paper/open.json"
step variant_paper_offline "$B/hdp-eval-offline" "${COMMON[@]}" --methods local_hdp --score lda \
    --permutations "$PERMS" --json "$OUT/variant_paper/offline.json"

step offline "$B/hdp-eval-offline" "${COMMON[@]}" "${PEER_METHODS[@]}" "${PEER_OFFLINE[@]}" --permutations "$PERMS" \
    --json bench/out/offline.json

# The feature sweep (the paper's table tbl1) on the selection seed (docs/core.md): no choice looks at
# the reported permutations.
[ "${RESULTS_SWEEP:-}" = off ] || step sweep "$B/hdp-eval-offline" "${COMMON[@]}" --methods local_hdp --splits view --permutations "$APERMS" --seed 101 \
    ${RESULTS_SWEEP:---sweep-iw 4 --sweep-vs 0.05 --sweep-sl 0.2 --sweep-words 200}

echo $(($(date +%s) - start)) >"$OUT/total_seconds"
"$PY" tools/eval/compose_results.py "$OUT" >docs/results.md
echo "results: docs/results.md ($(cat "$OUT/total_seconds") s)"
