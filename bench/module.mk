# make bench: the core benchmark (budgets in bench/report_core.py).
$(BUILD)/bench/core_bench.o: CFLAGS_ALL += -fno-builtin -Itests
$(BUILD)/bench/core_bench: $(BUILD)/bench/core_bench.o $(BUILD)/tests/support/heapcount.o $(TEST_SUPPORT_OBJS) $(LIBHDP)
	$(CC) -o $@ $^ -lm

BENCH_PROGS += $(BUILD)/bench/core_bench
.PHONY: bench-core
bench-core: $(BUILD)/bench/core_bench
	bench/core_bench.sh
BENCHES += bench-core
