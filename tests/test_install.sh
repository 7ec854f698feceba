#!/usr/bin/env bash
# make install into a temporary prefix; the examples of tools/examples build
# against it with nothing but pkg-config --static (their Makefile) and run:
# teach_ask checks its own answers, cloud_bow runs the pipeline on real views
# rendered by the dataset builder.
set -u
cd "$(dirname "$0")/.."
prefix=$(mktemp -d)
trap 'rm -rf "$prefix"' EXIT
if ! make -s install PREFIX="$prefix" >"$prefix/log" 2>&1; then
    echo "FAIL install_puts_headers_libraries_and_pc: make install failed: $(tail -n 3 "$prefix/log")"
    exit 1
fi
missing=""
for f in include/hdp/hdp.h include/hdp/openset.h include/hdp/fuse.h include/hdp/features.h lib/libhdp.a lib/libhdp_features.a lib/pkgconfig/hdp.pc \
         lib/pkgconfig/hdp-features.pc; do
    [ -e "$prefix/$f" ] || missing="$missing $f"
done
[ -z "$missing" ] && echo "PASS install_puts_headers_libraries_and_pc" ||
    echo "FAIL install_puts_headers_libraries_and_pc: missing$missing"
# include/ is exactly what is installed: no header there that make install leaves out
ours=$(cd include && find . -type f | sort)
installed=$(cd "$prefix/include" && find . -type f | sort)
if [ "$ours" = "$installed" ]; then
    echo "PASS include_holds_exactly_what_is_installed"
else
    echo "FAIL include_holds_exactly_what_is_installed: include/ has $(tr '\n' ' ' <<<"$ours"), installed $(tr '\n' ' ' <<<"$installed")"
fi
# the installed core exports its own names only (hdp_ API, hdpi_ internals)
foreign=$(nm -g --defined-only "$prefix/lib/libhdp.a" | awk 'NF == 3 && $3 !~ /^hdpi?_/ {print $3}' | sort -u)
if [ -z "$foreign" ]; then
    echo "PASS core_exports_only_its_prefixes"
else
    echo "FAIL core_exports_only_its_prefixes: $(tr '\n' ' ' <<<"$foreign")"
fi

export PKG_CONFIG_PATH="$prefix/lib/pkgconfig"
if ! make -s -C tools/examples OUT="$prefix" >"$prefix/build.log" 2>&1; then
    echo "FAIL examples_build_with_pkg_config_static: $(grep -m1 -iE 'error|undefined' "$prefix/build.log")"
    exit 1
fi
echo "PASS examples_build_with_pkg_config_static"

if out=$("$prefix/teach_ask" 2>&1) && grep -q "restored model answers alike" <<<"$out"; then
    echo "PASS example_teach_ask_runs"
else
    echo "FAIL example_teach_ask_runs: $(tr '\n' ';' <<<"$out")"
fi

if [ ! -d /usr/share/sweethome3d/furniture ]; then
    echo "SKIP example_cloud_bow_runs: sweethome3d-furniture is not installed (make deps)"
    exit 0
fi
build/hdp-dataset --out "$prefix/views" --views 3 --only chair,lamp --max-instances 1 --min-instances 1 \
    --classes-tsv tools/dataset/classes.tsv >"$prefix/dataset.log" 2>&1
views=$(find "$prefix/views" -name '*.pcd' | sort)
if out=$("$prefix/cloud_bow" 30 $views 2>&1) && grep -qE '^[0-9]+ of [1-9][0-9]* asked views named right' <<<"$out"; then
    echo "PASS example_cloud_bow_runs"
else
    echo "FAIL example_cloud_bow_runs: $(tail -n 3 <<<"$out" | tr '\n' ';')"
fi
