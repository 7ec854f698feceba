# make bench-fleet-merge (issue 31): the merge rule of category blobs on the
# default data, and bytes_per_category; writes bench/out/fleet_merge.json
# (bench/out/fleet.json is the runtime's fleet bench). docs/core.md "Fleet"
.PHONY: bench-fleet-merge
bench-fleet-merge:
	[ -f data/views/bow-90.tsv ] || $(MAKE) --no-print-directory dataset
	python=$$(tools/pyenv) && "$$(dirname "$$python")/pip" install --disable-pip-version-check --force-reinstall \
	    --no-deps -q ./bindings/python && "$$python" bench/fleet/merge/merge_bench.py --out bench/out/fleet_merge.json
BENCHES += bench-fleet-merge
