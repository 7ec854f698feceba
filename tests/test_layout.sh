#!/usr/bin/env bash
# The dependency rule of docs/architecture.md (tools/layout/check): the tree
# keeps it, and the check fails on tests/layout/fixture, a small tree whose
# core includes PCL, naming that line; the same tree without the line passes.
set -u
cd "$(dirname "$0")/.."
if out=$(tools/layout/check . 2>&1); then
    echo "PASS tree_keeps_the_dependency_rule"
else
    echo "FAIL tree_keeps_the_dependency_rule: $(tr '\n' ';' <<<"$out")"
fi
out=$(tools/layout/check tests/layout/fixture 2>&1)
rc=$?
if [ "$rc" -eq 1 ] && grep -q '^libhdp/model.c:4: #include <pcl/point_cloud.h>.*the core knows no PCL' <<<"$out" &&
   [ "$(wc -l <<<"$out")" -eq 1 ]; then
    echo "PASS check_fails_on_a_forbidden_include"
else
    echo "FAIL check_fails_on_a_forbidden_include: exit $rc, output: $(tr '\n' ';' <<<"$out")"
fi
# PASS NAME when the check of $tmp exits 1 with a line matching PATTERN.
expect_break() {
    local out rc
    out=$(tools/layout/check "$tmp" 2>&1)
    rc=$?
    if [ "$rc" -eq 1 ] && grep -q "$2" <<<"$out"; then
        echo "PASS $1"
    else
        echo "FAIL $1: exit $rc, $(tr '\n' ';' <<<"$out")"
    fi
}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cp -r tests/layout/fixture/. "$tmp"
sed -i '/pcl\/point_cloud.h/d' "$tmp/libhdp/model.c"
printf '#include "../include/hdp/hdp.h"\n' >"$tmp/libhdp/arena.c"
out=$(tools/layout/check "$tmp" 2>&1)
if [ $? -eq 1 ] && grep -q '^libhdp/arena.c:1: #include "../include/hdp/hdp.h": a relative path' <<<"$out" &&
   [ "$(wc -l <<<"$out")" -eq 1 ]; then
    echo "PASS check_fails_on_a_relative_include_and_only_on_it"
else
    echo "FAIL check_fails_on_a_relative_include_and_only_on_it: $(tr '\n' ';' <<<"$out")"
fi
rm "$tmp/libhdp/arena.c"
mkdir -p "$tmp/runtime/teacher"
printf '$(BUILD)/x: $(BUILD)/x.o $(BUILD)/tools/eval/folds.o\n\t$(CC) -o $@ $^\n' >"$tmp/runtime/teacher/module.mk"
expect_break check_fails_on_a_runtime_link_line_naming_a_tool \
    '^runtime/teacher/module.mk: link line.*the runtime needs no offline tool'
rm "$tmp/runtime/teacher/module.mk"
mkdir -p "$tmp/runtime/recognizer"
printf '#define REC_X 1\n' >"$tmp/runtime/recognizer/config.h"
printf '#include "config.h"\n' >"$tmp/runtime/teacher/client.c"
expect_break check_fails_on_a_client_including_the_recognizer \
    '^runtime/teacher/client.c:1: #include "config.h".*reaches the recognizer only through its messages'
rm -r "$tmp/runtime"
if out=$(tools/layout/check "$tmp" 2>&1); then
    echo "PASS check_passes_the_fixture_without_the_forbidden_lines"
else
    echo "FAIL check_passes_the_fixture_without_the_forbidden_lines: $(tr '\n' ';' <<<"$out")"
fi
