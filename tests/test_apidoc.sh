#!/usr/bin/env bash
# docs/api.md is what tools/apidoc/apidoc generates from the public headers,
# and every declaration in them has a comment.
cd "$(dirname "$0")/.."
if why=$(tools/apidoc/apidoc --check docs/api.md 2>&1); then
    echo "PASS api_reference_matches_the_headers"
else
    echo "FAIL api_reference_matches_the_headers: $why"
fi
