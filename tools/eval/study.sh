#!/usr/bin/env bash
# `make study`: the learner study of docs/core.md, on the selection seeds
# (open-ended experiments 101..110, offline permutations from seed 101), which
# the reported tables of docs/results.md (seeds 1..10) never use. Each row
# changes one setting from the shipped defaults (hdp_config_default), or says
# which it restores (the paper's score, the paper's features).
# Sizes (environment): STUDY_PERMUTATIONS (offline, default 3),
# STUDY_EXPERIMENTS (open-ended, default 10), STUDY_OFFLINE (1: also offline,
# default 1), STUDY_ROWS (names of rows to run, default all), STUDY_INPUT,
# STUDY_JOBS. Output: build/eval/study/<row>.{open,offline}.out and the table
# on stdout.
set -euo pipefail
cd "$(dirname "$0")/../.."
B=${BUILD:-build}
OUT=$B/eval/study
IN=${STUDY_INPUT:-data/views/manifest.tsv}
PERMS=${STUDY_PERMUTATIONS:-3}
EXPS=${STUDY_EXPERIMENTS:-10}
JOBS=${STUDY_JOBS:-2}
SEED=101
mkdir -p "$OUT"

# name | the options that make the row (empty: the shipped defaults)
ROWS=(
    "defaults|"
    "paper_score|--score lda"
    "hdp_bound|--score hdp_bound"
    "nearest_1|--nearest-weight 1"
    "nearest_10|--nearest-weight 10"
    "exact_ask|--ask-prune 0 --ask-score-tol 0"
    "prune_0.1|--ask-prune 0.1"
    "replay_0|--replay 0"
    "replay_6|--replay 6"
    "replay_all|--replay 20"
    "replay_random|--replay 20 --replay-order random"
    "new_last|--replay-order new_last"
    "passes_3|--passes 3"
    "rate_per_view|--rate per_view"
    "gensim_rate|--tau0 64 --kappa 1"
    "init_10|--init-mass 10"
    "init_1000|--init-mass 1000"
    "eta_0.5|--eta 0.5"
    "gamma_5|--gamma 5"
    "V2000_IW4|--words 2000 --iw 4"
)

# The last local_hdp row of a tool's output (its summary table): the numbers.
cells() { grep "^| local_hdp |" "$1" | tail -n 1 | cut -d'|' -f3- ; }

echo "| row | options | open-ended: #QCI | #LC | all learned | AIC | GCA % | APA % | s | offline: % by view | % by instance | s by view | s by instance |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for r in "${ROWS[@]}"; do
    name=${r%%|*}
    opts=${r#*|}
    case " ${STUDY_ROWS:-$name} " in *" $name "*) ;; *) continue ;; esac
    # shellcheck disable=SC2086
    [ -s "$OUT/$name.open.out" ] || "$B/hdp-eval-open-ended" --input "$IN" --work "$B/eval/work" --jobs "$JOBS" \
        --methods local_hdp --seed $SEED --experiments "$EXPS" --out "$OUT/$name" $opts >"$OUT/$name.open.out"
    off=" - | - | - | - |"
    if [ "${STUDY_OFFLINE:-1}" = 1 ]; then
        # shellcheck disable=SC2086
        [ -s "$OUT/$name.offline.out" ] || "$B/hdp-eval-offline" --input "$IN" --work "$B/eval/work" --jobs "$JOBS" \
            --methods local_hdp --seed $SEED --permutations "$PERMS" $opts >"$OUT/$name.offline.out"
        off=$(cells "$OUT/$name.offline.out")
    fi
    echo "| $name | \`${opts:-(defaults)}\` |$(cells "$OUT/$name.open.out")$off"
done
