# make bench-runtime: the recognizer over LCM (issue 4); writes
# bench/out/runtime.json. See docs/runtime.md.
$(BUILD)/bench/runtime/runtime_bench.o: CFLAGS_ALL += $(REC_CFLAGS) $(TEACHER_CFLAGS) \
    -Itests/runtime -DDATASET_BIN='"$(BUILD)/hdp-dataset"' -DDICT_BIN='"$(BUILD)/hdp-dict"'
$(BUILD)/bench/runtime/runtime_bench.o: | $(LCMTYPES_STAMP)

$(BUILD)/bench/runtime/runtime_bench: $(BUILD)/bench/runtime/runtime_bench.o $(RT_SUPPORT) $(LIBTEACHER) $(LIBREC) $(LIBHDPMSG) $(LIBHDP_FEATURES) $(LIBHDP) | $(REC_BIN) $(BUILD)/hdp-dataset $(BUILD)/hdp-dict
	$(CXX) -o $@ $< $(RT_SUPPORT) $(LIBTEACHER) $(REC_LIBS)

BENCH_PROGS += $(BUILD)/bench/runtime/runtime_bench
.PHONY: bench-runtime
bench-runtime: $(BUILD)/bench/runtime/runtime_bench
	$(BUILD)/bench/runtime/runtime_bench
BENCHES += bench-runtime
