#!/usr/bin/env bash
# make bench's table of every budget (bench/budgets.py): a figure over its
# limit is MISSED, a benchmark that wrote nothing is "not run", either fails
# the table; every figure within its limit passes it.
set -u
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
python3 - "$tmp" <<'PY'
import importlib.util, json, sys
spec = importlib.util.spec_from_file_location("b", "bench/budgets.py")
b = importlib.util.module_from_spec(spec); spec.loader.exec_module(b)
files = {}
for name, key, op, limit, unit, what in b.BUDGETS:
    files.setdefault(name, {})[key] = limit
for name, d in files.items():
    json.dump(d, open("%s/%s" % (sys.argv[1], name), "w"))
PY
if out=$(bench/budgets.py "$tmp") && grep -q "every one met" <<<"$out"; then
    echo "PASS every_figure_at_its_limit_meets_the_table"
else
    echo "FAIL every_figure_at_its_limit_meets_the_table: $(tr '\n' ';' <<<"$out")"
fi
python3 - "$tmp/control.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); d["asks_wrong_rate"] = 0.267; json.dump(d, open(sys.argv[1], "w"))
PY
out=$(bench/budgets.py "$tmp"); rc=$?
if [ "$rc" -eq 1 ] && grep -q "| control.json | asks_wrong_rate | 0.267 | <= 0.05  | MISSED |" <<<"$out" &&
   [ "$(grep -c 'MISSED\|no figure' <<<"$out")" -eq 1 ]; then
    echo "PASS a_figure_over_its_limit_is_missed_and_fails"
else
    echo "FAIL a_figure_over_its_limit_is_missed_and_fails: exit $rc, $(tr '\n' ';' <<<"$out")"
fi
rm "$tmp/runtime.json"
out=$(bench/budgets.py "$tmp"); rc=$?
if [ "$rc" -eq 1 ] && grep -q "| runtime.json | ask_rtt_p99_ms | not run |" <<<"$out"; then
    echo "PASS a_benchmark_without_figures_fails_the_table"
else
    echo "FAIL a_benchmark_without_figures_fails_the_table: exit $rc, $(tr '\n' ';' <<<"$out")"
fi
