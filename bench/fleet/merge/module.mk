# make bench-fleet-merge (issue 31): the merge rule of category blobs on the
# default data, and bytes_per_category; writes bench/out/fleet_merge.json
# (bench/out/fleet.json is the runtime's fleet bench). docs/core.md "Fleet"
BLOB_COST := $(BUILD)/bench/fleet/merge/blob_cost
$(BUILD)/bench/fleet/merge/blob_cost.o: CFLAGS_ALL += -Itests
$(BLOB_COST): $(BUILD)/bench/fleet/merge/blob_cost.o $(TEST_SUPPORT_OBJS) $(LIBHDP)
	$(CC) -o $@ $^ -lm
BENCH_PROGS += $(BLOB_COST)

.PHONY: bench-fleet-merge
bench-fleet-merge: $(BLOB_COST)
	[ -f data/views/bow-90.tsv ] || $(MAKE) --no-print-directory dataset
	python=$$(tools/pyenv) && "$$(dirname "$$python")/pip" install --disable-pip-version-check --force-reinstall \
	    --no-deps -q ./bindings/python && "$$python" bench/fleet/merge/merge_bench.py \
	    --cost $(BLOB_COST) --out bench/out/fleet_merge.json
BENCHES += bench-fleet-merge
