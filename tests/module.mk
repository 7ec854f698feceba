# Every test reaches its harness (check.h), tests/support and the core's
# internals (white-box: libhdp/internal.h) through the include path.
$(BUILD)/tests/%.o: CFLAGS_ALL += -Itests -Ilibhdp
$(BUILD)/tests/%.o: CXXFLAGS_ALL += -Itests -Ilibhdp

# Core tests: each program links the core archive and tests/support.
TEST_SUPPORT_OBJS := $(BUILD)/tests/support/synth.o
CORE_TESTS := $(BUILD)/tests/test_math $(BUILD)/tests/test_core $(BUILD)/tests/test_baselines $(BUILD)/tests/test_noheap \
              $(BUILD)/tests/test_openset $(BUILD)/tests/test_fuse $(BUILD)/tests/test_ask_prune \
              $(BUILD)/tests/test_fleet

$(BUILD)/tests/%: $(BUILD)/tests/%.o $(TEST_SUPPORT_OBJS) $(LIBHDP)
	$(CC) -o $@ $^ -lm

# the counting allocator must not be treated as the builtin malloc
$(BUILD)/tests/test_noheap.o $(BUILD)/tests/support/heapcount.o: CFLAGS_ALL += -fno-builtin
$(BUILD)/tests/test_noheap: $(BUILD)/tests/support/heapcount.o

TEST_PROGS += $(CORE_TESTS) tests/test_gensim_reference.sh tests/test_install.sh tests/test_float_build.sh \
              tests/test_python_bindings.sh tests/test_apidoc.sh tests/test_abi.sh \
              tests/test_layout.sh tests/test_budgets.sh

$(BUILD)/tests/ref/estep_driver: $(BUILD)/tests/ref/estep_driver.o $(LIBHDP)
	$(CC) -o $@ $^ -lm
test-only: $(BUILD)/tests/ref/estep_driver
