#!/usr/bin/env bash
# The open-ended demo without the robot: views rendered from Debian's
# sweethome3d-furniture meshes, spin-image bags of words, and the simulated
# teacher (teach 3 views, ask, correct, add a category when the window's
# accuracy passes 0.67) against an in-process Local-HDP.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${DEMO_DIR:-build/demo-open-ended}
mkdir -p "$dir"
if [ ! -f "$dir/bow-90.tsv" ]; then
    echo "demo: rendering views of 8 classes from the sweethome3d meshes..."
    build/hdp-dataset --out "$dir/views" --views 8 --max-instances 6 --seed 1 --jobs 2 \
        --only chair,table,sofa,lamp,bed,plant,shelf,cabinet
    build/hdp-dict --manifest "$dir/views/manifest.tsv" --words 90 --out "$dir/dict-90.bin"
    build/hdp-bow --manifest "$dir/views/manifest.tsv" --dict "$dir/dict-90.bin" --out "$dir/bow-90.tsv"
fi
echo "demo: simulated teacher against an in-process model"
exec build/runtime/hdp-teacher simulate "$dir/bow-90.tsv" --seed 1 --inproc
