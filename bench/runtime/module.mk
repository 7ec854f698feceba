# make bench-runtime: the recognizer over LCM (issue 4); writes
# bench/out/runtime.json. ask_cost prints what one ask costs inside the
# recognizer, part by part (issue 29). See docs/runtime.md.
RT_BENCH_BINS := $(BUILD)/bench/runtime/runtime_bench $(BUILD)/bench/runtime/ask_cost
RT_BENCH_OBJS := $(RT_BENCH_BINS:%=%.o)
$(RT_BENCH_OBJS): CFLAGS_ALL += $(REC_CFLAGS) $(TEACHER_CFLAGS) \
    -Itests/runtime -DDATASET_BIN='"$(BUILD)/hdp-dataset"' -DDICT_BIN='"$(BUILD)/hdp-dict"'
$(RT_BENCH_OBJS): | $(LCMTYPES_STAMP)

$(RT_BENCH_BINS): %: %.o $(RT_SUPPORT) $(LIBTEACHER) $(LIBREC) $(LIBHDPMSG) $(LIBHDP_FEATURES) $(LIBHDP) $(AUTH_LIB) | $(REC_BIN) $(BUILD)/hdp-dataset $(BUILD)/hdp-dict
	$(CXX) -o $@ $< $(RT_SUPPORT) $(LIBTEACHER) $(REC_LIBS)

BENCH_PROGS += $(RT_BENCH_BINS)
.PHONY: bench-runtime
bench-runtime: $(RT_BENCH_BINS)
	$(BUILD)/bench/runtime/ask_cost
	$(BUILD)/bench/runtime/runtime_bench
BENCHES += bench-runtime
