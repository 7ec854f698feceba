# make bench-fleet: recognizers sharing categories over LCM and a real
# mosquitto broker (issue 31); writes bench/out/fleet.json. docs/fleet.md
FLEET_BENCH := $(BUILD)/bench/fleet/fleet_bench
$(BUILD)/bench/fleet/fleet_bench.o: CFLAGS_ALL += $(REC_CFLAGS) $(TEACHER_CFLAGS) -Itests/runtime \
    -DFLEET_BRIDGE_BIN='"$(FLEET_BRIDGE_BIN)"' -DKEYS_BIN='"$(KEYS_BIN)"'
$(BUILD)/bench/fleet/fleet_bench.o: | $(LCMTYPES_STAMP)

$(FLEET_BENCH): $(BUILD)/bench/fleet/fleet_bench.o $(RT_SUPPORT) $(LIBTEACHER) $(LIBREC) $(LIBHDPMSG) $(LIBHDP_FEATURES) $(LIBHDP) $(AUTH_LIB) | $(REC_BIN) $(FLEET_BRIDGE_BIN) $(KEYS_BIN)
	$(CXX) -o $@ $< $(RT_SUPPORT) $(LIBTEACHER) $(REC_LIBS)

BENCH_PROGS += $(FLEET_BENCH)
.PHONY: bench-fleet
bench-fleet: $(FLEET_BENCH)
	@[ -f data/views/bow-90.tsv ] || $(MAKE) --no-print-directory dataset
	$(FLEET_BENCH)
BENCHES += bench-fleet
