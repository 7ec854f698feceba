#!/usr/bin/env bash
# make install into a temporary prefix; a program builds against it with
# nothing but pkg-config --static and runs.
set -u
cd "$(dirname "$0")/.."
prefix=$(mktemp -d)
trap 'rm -rf "$prefix"' EXIT
if ! make -s install PREFIX="$prefix" >"$prefix/log" 2>&1; then
    echo "FAIL install_puts_headers_library_and_pc: make install failed: $(tail -n 3 "$prefix/log")"
    exit 1
fi
cat > "$prefix/app.c" <<'C'
#include <hdp/hdp.h>
#include <stdio.h>
int main(void)
{
    hdp_config cfg;
    hdp_config_default(&cfg);
    return hdp_arena_bytes(&cfg) > 0 && hdp_config_check(&cfg) == HDP_OK ? 0 : 1;
}
C
flags=$(PKG_CONFIG_PATH="$prefix/lib/pkgconfig" pkg-config --static --cflags --libs hdp) || {
    echo "FAIL install_puts_headers_library_and_pc: pkg-config does not find hdp"; exit 1; }
if cc -std=c11 "$prefix/app.c" -o "$prefix/app" $flags && "$prefix/app"; then
    echo "PASS install_puts_headers_library_and_pc"
else
    echo "FAIL install_puts_headers_library_and_pc: a program built with pkg-config --static hdp did not run"
fi
