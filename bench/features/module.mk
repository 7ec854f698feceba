# make bench-features: the feature pipeline and dataset-build benchmark (issue 3);
# writes bench/out/features.json. See docs/features.md.
$(BUILD)/bench/features/%.o: CXXFLAGS_ALL += -Itools/dataset $(FEATURES_TEST_CXXFLAGS) -Wno-deprecated-declarations -DHDP_BUILD_DIR='"$(BUILD)"'

$(BUILD)/bench/features/features_bench: $(BUILD)/bench/features/features_bench.o $(BUILD)/tools/dataset/tsv.o $(LIBHDP_FEATURES) | $(HDP_DATASET)
	$(CXX) -o $@ $(filter-out $(HDP_DATASET),$^) $(FEATURES_LIBS)

BENCH_PROGS += $(BUILD)/bench/features/features_bench
.PHONY: bench-features
bench-features: $(BUILD)/bench/features/features_bench $(HDP_DATASET)
	$(BUILD)/bench/features/features_bench
BENCHES += bench-features
