# The robot benchmark (issue 5): bench/control_bench writes bench/out/control.json.
# Included from tests/robot/module.mk (the top Makefile reads only module.mk files).
CONTROL_PROBE := $(BUILD)/bench/control_probe
$(BUILD)/bench/control_probe.o: CFLAGS_ALL += $(LCMTYPES_CFLAGS)
$(BUILD)/bench/control_probe.o: $(BUILD)/libhdpmsg.a
$(CONTROL_PROBE): $(BUILD)/bench/control_probe.o $(BUILD)/libhdpmsg.a
	$(CC) -o $@ $^ $(LCM_LIBS)

PLATFORM_PROBE := $(BUILD)/bench/platform_probe
$(PLATFORM_PROBE): $(BUILD)/bench/platform_probe.o
	$(CC) -o $@ $^

ALL_TARGETS += $(CONTROL_PROBE) $(PLATFORM_PROBE)
.PHONY: bench-control
bench-control: $(CONTROL_PROBE) $(PLATFORM_PROBE) $(ROBOT_PROCS)
	BUILD=$(BUILD) bench/control_bench
BENCHES += bench-control
