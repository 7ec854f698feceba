#!/usr/bin/env bash
# The ABI guard: tests/abi_probe.c built against build/libhdp.a as the library
# was, with the other hdp_real, and with a copy of hdp.h of another version.
# hdp_init accepts only the first and refuses the others with HDP_ERR_ABI.
set -u
cd "$(dirname "$0")/.."
lib=${BUILD:-build}/libhdp.a
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# the library's real type: REAL=float for a float build (as make takes it)
same_def="" other_def="-DHDP_REAL_FLOAT=1"
[ "${REAL:-double}" = float ] && same_def="-DHDP_REAL_FLOAT=1" other_def=""
mkdir -p "$tmp/inc/hdp"
sed 's/^#define HDP_HEADER_VERSION \([0-9]*\)u/#define HDP_HEADER_VERSION 99u/' include/hdp/hdp.h >"$tmp/inc/hdp/hdp.h"
if ! grep -q 'HDP_HEADER_VERSION 99u' "$tmp/inc/hdp/hdp.h"; then
    echo "FAIL abi_guard_refuses_another_header: no HDP_HEADER_VERSION in include/hdp/hdp.h"
    exit 1
fi
probe() { # name, expected status, compiler flags...
    local name=$1 want=$2
    shift 2
    if ! cc -std=c11 "$@" tests/abi_probe.c "$lib" -lm -o "$tmp/$name" 2>"$tmp/$name.log"; then
        echo "FAIL $name: the probe does not build: $(head -n 3 "$tmp/$name.log")"
        return
    fi
    local out
    out=$("$tmp/$name")
    case "$out" in
    "$want "*) echo "PASS $name" ;;
    *) echo "FAIL $name: hdp_init returned \"$out\", want $want" ;;
    esac
}
probe abi_guard_accepts_a_caller_built_alike HDP_OK -Iinclude $same_def
probe abi_guard_refuses_another_real_type HDP_ERR_ABI -Iinclude $other_def
probe abi_guard_refuses_another_header HDP_ERR_ABI -I"$tmp/inc" $same_def
