# Runtime tests (issue 4). test_runtime_unit: one process, no network.
# test_runtime_lcm: recognizer processes over LCM in a private network
# namespace the test makes itself (unshare -n).
RT_TEST_DIR  := $(BUILD)/tests/runtime
RT_SUPPORT   := $(RT_TEST_DIR)/support.o
RT_TESTS     := $(RT_TEST_DIR)/test_auth $(RT_TEST_DIR)/test_runtime_unit $(RT_TEST_DIR)/test_runtime_lcm
RT_TEST_OBJS := $(RT_TESTS:%=%.o) $(RT_SUPPORT)

$(RT_TEST_OBJS): CFLAGS_ALL += $(REC_CFLAGS) $(TEACHER_CFLAGS) -DREC_BIN='"$(REC_BIN)"' -DTEACHER_BIN='"$(TEACHER_BIN)"' \
    -DDATASET_BIN='"$(BUILD)/hdp-dataset"' -DDICT_BIN='"$(BUILD)/hdp-dict"' -DBOW_BIN='"$(BUILD)/hdp-bow"' \
    -DKEYS_BIN='"$(KEYS_BIN)"'
$(RT_TEST_OBJS): | $(LCMTYPES_STAMP)

$(RT_TEST_DIR)/%: $(RT_TEST_DIR)/%.o $(RT_SUPPORT) $(LIBTEACHER) $(LIBREC) $(LIBHDPMSG) $(LIBHDP_FEATURES) $(LIBHDP) $(AUTH_LIB)
	$(CXX) -o $@ $(filter %.o,$^) $(LIBTEACHER) $(REC_LIBS)

# The unit test counts allocations on the serving path with the core tests'
# counting allocator.
$(RT_TEST_DIR)/test_runtime_unit: $(BUILD)/tests/support/heapcount.o
$(RT_TEST_DIR)/test_runtime_unit.o: CFLAGS_ALL += -fno-builtin -Itests/support

# The LCM test runs the recognizer, the teacher and the dataset tools.
$(RT_TEST_DIR)/test_runtime_lcm: | $(REC_BIN) $(TEACHER_BIN) $(BUILD)/hdp-dataset $(BUILD)/hdp-dict $(BUILD)/hdp-bow $(KEYS_BIN)
$(RT_TEST_DIR)/test_runtime_unit: | $(KEYS_BIN)

TEST_PROGS  += $(RT_TESTS)
ALL_TARGETS += $(RT_TESTS)

# The generated Python types against the recognizer (no Python LCM binding needed).
TEST_PROGS += tests/runtime/test_lcmtypes_python.sh
